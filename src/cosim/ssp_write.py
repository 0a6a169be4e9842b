"""Write SSP 1.0 files: the system structure (.ssd), parameter sets (.ssv), archives (.ssp).

Everything is generated from the signal tables (``src/*/signals.py``), the
wiring (:mod:`cosim.system`) and the scenarios (:mod:`cosim.scenarios`):

* ``ssp/SystemStructure.ssd`` - the closed loop with typed, unit-carrying
  connectors for every FMU variable, and a DefaultExperiment whose step size
  is also given where third-party importers look for it (the OSP annotation
  ``osp:FixedStepAlgorithm baseStepSize`` read by libcosim, and the
  OMSimulator ``oms:FixedStepMaster stepSize``);
* ``ssp/params/<scenario>.ssv`` - one parameter set per scenario x method, with
  the SSP hierarchical names ``Component.parameter``;
* ``build/ssp/<scenario>.ssp`` - an archive with ``SystemStructure.ssd`` at the
  root and the FMUs under ``resources/``.  The scenario's parameter set is
  split per component (``resources/<scenario>/<Component>.ssv``, plain FMU
  variable names) and bound at component level, the form libcosim applies.
"""
from __future__ import annotations

import zipfile
from pathlib import Path
from typing import Dict, Iterable, Mapping, Optional

from lxml import etree

from interface.signals import UNITS
from . import system

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
    "oms": "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd",
}
SYSTEM_NAME = "SemiMobileHapticInterface"
DEFAULT_STEP = 1e-3


def _q(prefix: str, tag: str) -> str:
    return f"{{{NS[prefix]}}}{tag}"


def _num(v: float) -> str:
    return repr(float(v))


def _typed(parent, prefix: str, type_: str, unit: Optional[str] = None, value=None):
    el = etree.SubElement(parent, _q(prefix, type_))
    if value is not None:
        if type_ == "Real":
            el.set("value", _num(value))
        elif type_ == "Boolean":
            el.set("value", "true" if value else "false")
        elif type_ == "Integer":
            el.set("value", str(int(value)))
        else:
            el.set("value", str(value))
    if unit and type_ == "Real":
        el.set("unit", unit)
    return el


def _units_element(parent, units: Iterable[str]):
    units_el = etree.SubElement(parent, _q("ssd", "Units"))
    for u in units:
        unit_el = etree.SubElement(units_el, _q("ssc", "Unit"), name=u)
        etree.SubElement(unit_el, _q("ssc", "BaseUnit"), {k: str(v) for k, v in UNITS[u].items()})


def ssd_tree(stop_time: float, step_size: float = DEFAULT_STEP,
             bindings: Optional[Mapping[str, str]] = None, description: str = "") -> etree._Element:
    """The closed-loop system structure.

    Parameters
    ----------
    stop_time, step_size : float
        DefaultExperiment stop time and fixed communication step, s.
    bindings : mapping, optional
        Component instance -> ``.ssv`` path inside the archive, bound at
        component level.
    description : str
        The system's description (e.g. the scenario).

    Returns
    -------
    lxml.etree._Element
        The ``ssd:SystemStructureDescription`` root.
    """
    root = etree.Element(_q("ssd", "SystemStructureDescription"), nsmap=NS, version="1.0", name=SYSTEM_NAME)
    sys_el = etree.SubElement(root, _q("ssd", "System"), name="ClosedLoop",
                              description=description or "Semi-mobile haptic interface, user and target environment")
    elements = etree.SubElement(sys_el, _q("ssd", "Elements"))
    used_units = []
    for inst, (fmu, _) in system.COMPONENTS.items():
        comp = etree.SubElement(elements, _q("ssd", "Component"), name=inst, source=f"resources/{fmu}.fmu",
                                type="application/x-fmu-sharedlibrary")
        conns = etree.SubElement(comp, _q("ssd", "Connectors"))
        for s in system.component_class(inst).SIGNALS:
            c = etree.SubElement(conns, _q("ssd", "Connector"), name=s.name, kind=s.causality,
                                 description=s.description)
            _typed(c, "ssc", s.type, s.unit)
            if s.type == "Real" and s.unit not in used_units:
                used_units.append(s.unit)
        if bindings and inst in bindings:
            pbs = etree.SubElement(comp, _q("ssd", "ParameterBindings"))
            etree.SubElement(pbs, _q("ssd", "ParameterBinding"), source=bindings[inst],
                             type="application/x-ssp-parameter-set")
    conns_el = etree.SubElement(sys_el, _q("ssd", "Connections"))
    for se, sc, ee, ec in system.connections():
        etree.SubElement(conns_el, _q("ssd", "Connection"), startElement=se, startConnector=sc,
                         endElement=ee, endConnector=ec)
    _units_element(root, used_units)
    de = etree.SubElement(root, _q("ssd", "DefaultExperiment"), startTime="0.0", stopTime=_num(stop_time))
    ann = etree.SubElement(de, _q("ssd", "Annotations"))
    osp = etree.SubElement(ann, _q("ssc", "Annotation"), type="com.opensimulationplatform")
    alg = etree.SubElement(osp, _q("osp", "Algorithm"))
    etree.SubElement(alg, _q("osp", "FixedStepAlgorithm"), baseStepSize=_num(step_size))
    oms = etree.SubElement(ann, _q("ssc", "Annotation"), type="org.openmodelica")
    oms_anns = etree.SubElement(oms, _q("oms", "Annotations"))
    sim = etree.SubElement(oms_anns, _q("oms", "SimulationInformation"))
    etree.SubElement(sim, _q("oms", "FixedStepMaster"), description="oms-ma", stepSize=_num(step_size))
    return root


def ssv_tree(name: str, params: Mapping[str, object], types: Mapping[str, tuple]) -> etree._Element:
    """A parameter set.

    Parameters
    ----------
    name : str
        ParameterSet name (the scenario).
    params : mapping
        Parameter name -> value.
    types : mapping
        Parameter name -> (FMI type, unit).
    """
    root = etree.Element(_q("ssv", "ParameterSet"), nsmap={"ssv": NS["ssv"], "ssc": NS["ssc"]},
                         version="1.0", name=name)
    ps = etree.SubElement(root, _q("ssv", "Parameters"))
    for pname, value in params.items():
        p = etree.SubElement(ps, _q("ssv", "Parameter"), name=pname)
        type_, unit = types[pname]
        _typed(p, "ssv", type_, unit, value)
    return root


def signal_types(qualified: bool = True) -> Dict[str, tuple]:
    """(type, unit) of every parameter, by ``Component.name`` (or plain name per component)."""
    out = {}
    for inst in system.COMPONENTS:
        for s in system.component_class(inst).SIGNALS:
            out[f"{inst}.{s.name}" if qualified else (inst, s.name)] = (s.type, s.unit)
    return out


def to_bytes(tree: etree._Element) -> bytes:
    """Serialise with an XML declaration, pretty-printed."""
    return etree.tostring(tree, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def write_sources(ssp_dir: Path) -> list:
    """(Re)generate ``ssp/SystemStructure.ssd`` and ``ssp/params/*.ssv`` from the code (stale sets removed)."""
    from .scenarios import SCENARIOS, scenario_parameters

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


def pack(ssp_dir: Path, fmu_dir: Path, out_dir: Path, names: Optional[Iterable[str]] = None) -> list:
    """Pack one ``.ssp`` per parameter set in ``ssp_dir/params``.

    The archive's SSD is the system of ``ssp_dir/SystemStructure.ssd`` with the
    scenario's DefaultExperiment and component-level parameter bindings.
    """
    from .ssp_read import read_ssv_file
    from .scenarios import SCENARIOS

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
            z.writestr(_zinfo("SystemStructure.ssd"), to_bytes(ssd))
            for inst, p in per_comp.items():
                if p:
                    ctypes = {k: types[f"{inst}.{k}"] for k in p}
                    z.writestr(_zinfo(bindings[inst]), to_bytes(ssv_tree(set_name, p, ctypes)))
            for fmu in sorted({f for f, _ in system.COMPONENTS.values()}):
                src = fmu_dir / f"{fmu}.fmu"
                if not src.is_file():
                    raise FileNotFoundError(f"{src} is missing: run 'make fmus' first")
                z.writestr(_zinfo(f"resources/{fmu}.fmu"), src.read_bytes())
        tmp.replace(target)
        made.append(target)
    return made


def _zinfo(name: str) -> zipfile.ZipInfo:
    info = zipfile.ZipInfo(name, date_time=(2026, 1, 1, 0, 0, 0))
    info.compress_type = zipfile.ZIP_DEFLATED
    return info
