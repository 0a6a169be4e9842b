"""Shared fixtures: the built FMUs and packed .ssp archives, (re)built here when missing or older than
their sources (so a test never runs a stale FMU or archive, whether or not ``make`` ran first)."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from project_paths import FMU_DIR, ROOT, SSP_DIR

sys.path.insert(0, str(ROOT / "fmus"))
from build import CATALOG, bundled_sources


def _stale(target: Path, sources) -> bool:
    """True when ``target`` is missing or older than any of ``sources``."""
    if not target.is_file():
        return True
    t = target.stat().st_mtime
    return any(s.stat().st_mtime > t for s in sources)


@pytest.fixture(scope="session")
def fmu_dir() -> Path:
    stale = [n for n in CATALOG if _stale(FMU_DIR / f"{n}.fmu", bundled_sources(n))]
    if stale:
        subprocess.run([sys.executable, str(ROOT / "fmus" / "build.py"), "--out", str(FMU_DIR), *stale],
                       check=True)
    return FMU_DIR


@pytest.fixture(scope="session")
def ssp_dir(fmu_dir) -> Path:
    from cosim.ssp.pack import pack

    common = [ROOT / "ssp" / "SystemStructure.ssd", *fmu_dir.glob("*.fmu"),
              *(ROOT / "src" / "cosim" / "ssp").glob("*.py"), *(ROOT / "src" / "cosim" / "model").glob("*.py")]
    names = [ssv.stem for ssv in sorted((ROOT / "ssp" / "params").glob("*.ssv"))
             if _stale(SSP_DIR / f"{ssv.stem}.ssp", [ssv, *common])]
    if names:
        pack(ROOT / "ssp", fmu_dir, SSP_DIR, names=names)
    return SSP_DIR
