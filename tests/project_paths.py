"""Paths and names the tests share (import this, not conftest: sub-folders have conftests of their own)."""
from pathlib import Path

from cosim.model.catalog import SYSTEM_FMUS

ROOT = Path(__file__).resolve().parent.parent
FMU_DIR = ROOT / "build" / "fmus"
SSP_DIR = ROOT / "build" / "ssp"
#: the FMUs of the closed loop, from the one component catalogue
FMU_NAMES = SYSTEM_FMUS
