"""Paths and names the tests share (import this, not conftest: sub-folders have conftests of their own)."""
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
FMU_DIR = ROOT / "build" / "fmus"
SSP_DIR = ROOT / "build" / "ssp"
FMU_NAMES = ("HmiPlant", "HmiAdmittance", "HmiPrepositioner", "HmiUser", "HmiTarget")
