"""Shared fixtures: the built FMUs and packed .ssp archives (built here if ``make`` has not)."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from project_paths import FMU_DIR, FMU_NAMES, ROOT, SSP_DIR  # noqa: F401


@pytest.fixture(scope="session")
def fmu_dir() -> Path:
    missing = [n for n in FMU_NAMES if not (FMU_DIR / f"{n}.fmu").is_file()]
    if missing:
        subprocess.run([sys.executable, str(ROOT / "fmus" / "build.py"), "--out", str(FMU_DIR), *missing],
                       check=True)
    return FMU_DIR


@pytest.fixture(scope="session")
def ssp_dir(fmu_dir) -> Path:
    from cosim.ssp.pack import pack

    if not list(SSP_DIR.glob("*.ssp")):
        pack(ROOT / "ssp", fmu_dir, SSP_DIR)
    return SSP_DIR
