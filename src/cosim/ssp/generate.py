"""Write the SSP sources ``ssp/SystemStructure.ssd`` and ``ssp/params/*.ssv`` from the code (``cosim generate``)."""
from __future__ import annotations

from pathlib import Path

from ..model.scenarios import SCENARIOS, scenario_parameters
from .write import signal_types, ssd_tree, ssv_tree, to_bytes


def write_sources(ssp_dir: Path) -> list:
    """(Re)generate ``ssp/SystemStructure.ssd`` and ``ssp/params/*.ssv`` from the code (stale sets removed)."""
    ssp_dir = Path(ssp_dir)
    (ssp_dir / "params").mkdir(parents=True, exist_ok=True)
    written = [ssp_dir / "SystemStructure.ssd"]
    written[0].write_bytes(to_bytes(ssd_tree(stop_time=30.0)))
    types = signal_types()
    for stale in (ssp_dir / "params").glob("*.ssv"):
        if stale.stem not in SCENARIOS:
            stale.unlink()
    for name in SCENARIOS:
        params = scenario_parameters(name)
        path = ssp_dir / "params" / f"{name}.ssv"
        path.write_bytes(to_bytes(ssv_tree(name, params, types)))
        written.append(path)
    return written
