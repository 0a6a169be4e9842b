"""Write SSP 1.0 files: the system structure (.ssd), parameter sets (.ssv), archives (.ssp).

Everything is generated from the signal tables (``src/*/signals.py``), the
wiring (:mod:`cosim.model.system`) and the scenarios (:mod:`cosim.model.scenarios`):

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

from pathlib import Path
from typing import Dict, Iterable, Mapping, Optional

from lxml import etree

from interface import values
from interface.signals import UNITS

from ..errors import CosimError
from ..model import system
from .namespace import NS, q

SYSTEM_NAME = "SemiMobileHapticInterface"
DEFAULT_STEP = 1e-3


def _num(v: float) -> str:
    return values.format_value("Real", v)


def _typed(parent, prefix: str, type_: str, unit: Optional[str] = None, value=None):
    el = etree.SubElement(parent, q(prefix, type_))
    if value is not None:
        el.set("value", values.format_value(type_, value))
    if unit and type_ == "Real":
        el.set("unit", unit)
    return el


def _units_element(parent, units: Iterable[str]):
    units_el = etree.SubElement(parent, q("ssd", "Units"))
    for u in units:
        unit_el = etree.SubElement(units_el, q("ssc", "Unit"), name=u)
        etree.SubElement(unit_el, q("ssc", "BaseUnit"), {k: str(v) for k, v in UNITS[u].items()})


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
    root = etree.Element(q("ssd", "SystemStructureDescription"), nsmap=NS, version="1.0", name=SYSTEM_NAME)
    sys_el = etree.SubElement(root, q("ssd", "System"), name="ClosedLoop",
                              description=description or "Semi-mobile haptic interface, user and target environment")
    elements = etree.SubElement(sys_el, q("ssd", "Elements"))
    used_units = []
    for inst, (fmu, _) in system.COMPONENTS.items():
        comp = etree.SubElement(elements, q("ssd", "Component"), name=inst, source=f"resources/{fmu}.fmu",
                                type="application/x-fmu-sharedlibrary")
        conns = etree.SubElement(comp, q("ssd", "Connectors"))
        for s in system.component_class(inst).SIGNALS:
            c = etree.SubElement(conns, q("ssd", "Connector"), name=s.name, kind=s.causality,
                                 description=s.description)
            _typed(c, "ssc", s.type, s.unit)
            if s.type == "Real" and s.unit not in used_units:
                used_units.append(s.unit)
        if bindings and inst in bindings:
            pbs = etree.SubElement(comp, q("ssd", "ParameterBindings"))
            etree.SubElement(pbs, q("ssd", "ParameterBinding"), source=bindings[inst],
                             type="application/x-ssp-parameter-set")
    conns_el = etree.SubElement(sys_el, q("ssd", "Connections"))
    for se, sc, ee, ec in system.connections():
        etree.SubElement(conns_el, q("ssd", "Connection"), startElement=se, startConnector=sc,
                         endElement=ee, endConnector=ec)
    _units_element(root, used_units)
    de = etree.SubElement(root, q("ssd", "DefaultExperiment"), startTime="0.0", stopTime=_num(stop_time))
    ann = etree.SubElement(de, q("ssd", "Annotations"))
    osp = etree.SubElement(ann, q("ssc", "Annotation"), type="com.opensimulationplatform")
    alg = etree.SubElement(osp, q("osp", "Algorithm"))
    etree.SubElement(alg, q("osp", "FixedStepAlgorithm"), baseStepSize=_num(step_size))
    oms = etree.SubElement(ann, q("ssc", "Annotation"), type="org.openmodelica")
    oms_anns = etree.SubElement(oms, q("oms", "Annotations"))
    sim = etree.SubElement(oms_anns, q("oms", "SimulationInformation"))
    etree.SubElement(sim, q("oms", "FixedStepMaster"), description="oms-ma", stepSize=_num(step_size))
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
    root = etree.Element(q("ssv", "ParameterSet"), nsmap={"ssv": NS["ssv"], "ssc": NS["ssc"]},
                         version="1.0", name=name)
    ps = etree.SubElement(root, q("ssv", "Parameters"))
    for pname, value in params.items():
        p = etree.SubElement(ps, q("ssv", "Parameter"), name=pname)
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


def write_ssv(path, name: str, values: Mapping[str, object]) -> Path:
    """An SSP 1.0 parameter set with ``Component.param`` names, validated against the schema."""
    from fmpy.ssp.ssd import validate_tree

    types = signal_types()
    unknown = [n for n in values if n not in types]
    if unknown:
        raise CosimError(f"write_ssv: unknown parameter(s) {', '.join(unknown)}")
    tree = ssv_tree(name, dict(values), types)
    validate_tree(tree, "SystemStructureParameterValues.xsd")
    path = Path(path)
    path.write_bytes(to_bytes(tree))
    return path

