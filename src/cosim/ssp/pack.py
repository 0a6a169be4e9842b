"""Pack ``.ssp`` archives: one per parameter set of ``ssp/params``, with the FMUs, and re-bind a parameter set.

The archive's SSD is the system of ``ssp/SystemStructure.ssd`` with the scenario's DefaultExperiment and
component-level parameter bindings (the form libcosim applies).  Entries carry a fixed date, so the same
sources pack to the same bytes.
"""
from __future__ import annotations

import os
import zipfile
from pathlib import Path
from typing import Dict, Iterable, Optional

from lxml import etree

from ..model import system
from ..model.scenarios import SCENARIOS
from .namespace import NS
from .read import read_ssv_file
from .write import DEFAULT_STEP, signal_types, ssd_tree, ssv_tree, to_bytes


def pack(ssp_dir: Path, fmu_dir: Path, out_dir: Path, names: Optional[Iterable[str]] = None) -> list:
    """Pack one ``.ssp`` per parameter set in ``ssp_dir/params``.

    The archive's SSD is the system of ``ssp_dir/SystemStructure.ssd`` with the
    scenario's DefaultExperiment and component-level parameter bindings.
    """
    ssp_dir, fmu_dir, out_dir = Path(ssp_dir), Path(fmu_dir), Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    made = []
    for ssv in sorted((ssp_dir / "params").glob("*.ssv")):
        name = ssv.stem
        if names and name not in names:
            continue
        set_name, values = read_ssv_file(ssv)
        per_comp: Dict[str, dict] = {inst: {} for inst in system.COMPONENTS}
        for qname, value in values.items():
            inst, _, pname = qname.partition(".")
            per_comp[inst][pname] = value
        meta = SCENARIOS.get(name, {})
        bindings = {inst: f"resources/{name}/{inst}.ssv" for inst, p in per_comp.items() if p}
        ssd = ssd_tree(stop_time=meta.get("stop_time", 30.0), step_size=meta.get("step_size", DEFAULT_STEP),
                       bindings=bindings, description=meta.get("description", name))
        types = signal_types()
        target = out_dir / f"{name}.ssp"
        tmp = target.with_suffix(".ssp.tmp")
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr(zip_entry("SystemStructure.ssd"), to_bytes(ssd))
            for inst, p in per_comp.items():
                if p:
                    ctypes = {k: types[f"{inst}.{k}"] for k in p}
                    z.writestr(zip_entry(bindings[inst]), to_bytes(ssv_tree(set_name, p, ctypes)))
            for fmu in sorted({f for f, _ in system.COMPONENTS.values()}):
                src = fmu_dir / f"{fmu}.fmu"
                if not src.is_file():
                    raise FileNotFoundError(f"{src} is missing: run 'make fmus' first")
                z.writestr(zip_entry(f"resources/{fmu}.fmu"), src.read_bytes())
        tmp.replace(target)
        made.append(target)
    return made


def zip_entry(name: str) -> zipfile.ZipInfo:
    """A deflated archive entry with a fixed date (reproducible archives)."""
    info = zipfile.ZipInfo(name, date_time=(2026, 1, 1, 0, 0, 0))
    info.compress_type = zipfile.ZIP_DEFLATED
    return info


def bind_parameter_set(ssp, ssv, out_ssp) -> Path:
    """A copy of ``ssp`` whose system binds ``ssv`` (hierarchical ``Component.param`` names).

    The binding is added at system level, after the component-level ones, so its values win
    (as in :func:`cosim.ssp.read.open_ssp`).
    """
    ssp, ssv, out_ssp = Path(ssp), Path(ssv), Path(out_ssp)
    entry = f"resources/parameters/{ssv.name}"
    with zipfile.ZipFile(ssp) as zin:
        root = etree.fromstring(zin.read("SystemStructure.ssd"))
        system_el = root.find("ssd:System", NS)
        pbs = system_el.find("ssd:ParameterBindings", NS)
        if pbs is None:
            pbs = etree.Element(f"{{{NS['ssd']}}}ParameterBindings")
            anchor = system_el.find("ssd:Elements", NS)
            anchor.addprevious(pbs)
        etree.SubElement(pbs, f"{{{NS['ssd']}}}ParameterBinding", source=entry,
                         type="application/x-ssp-parameter-set")
        out_ssp.parent.mkdir(parents=True, exist_ok=True)
        tmp = out_ssp.with_suffix(".ssp.tmp")
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zout:
            for info in zin.infolist():
                if info.filename == "SystemStructure.ssd":
                    zout.writestr(zip_entry("SystemStructure.ssd"),
                                  etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True))
                elif info.filename != entry:
                    zout.writestr(info, zin.read(info.filename))
            zout.writestr(zip_entry(entry), ssv.read_bytes())
    os.replace(tmp, out_ssp)
    return out_ssp
