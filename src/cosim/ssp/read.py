"""Read an .ssp archive safely and completely: structure, parameters, experiment.

:func:`open_ssp` refuses, with one readable :class:`~cosim.errors.SSPError`,
an archive that is not a zip, holds entries that would land outside the
extraction folder (absolute paths, ``..``, symbolic links) or is too large,
has no or invalid ``SystemStructure.ssd`` (validated against the SSP 1.0
schema by :func:`fmpy.ssp.ssd.read_ssd`), references an FMU or parameter file
it does not contain, or connects a connector the SSD or the FMU does not have.

Unlike :func:`fmpy.ssp.simulation.simulate_ssp` it applies parameter bindings
(external ``.ssv`` and inline, at component level with plain names and at
system level with hierarchical ``Component.name`` names, in document order),
reads the DefaultExperiment and its step size (the OSP ``baseStepSize`` or the
OMSimulator ``stepSize`` annotation), and the ``LinearTransformation`` of each
connection.
"""
from __future__ import annotations

import math
import stat
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath
from typing import Dict, List, Optional, Tuple

from lxml import etree

from interface import values as codec

from ..errors import SSPError
from . import checks
from .namespace import NS

MAX_ENTRIES = 10_000
MAX_UNCOMPRESSED = 2 * 1024 ** 3


@dataclass
class Connection:
    start_element: str
    start_connector: str
    end_element: str
    end_connector: str
    factor: float = 1.0
    offset: float = 0.0


@dataclass
class ComponentDesc:
    name: str
    source: str                       # path inside the archive
    fmu: Optional[Path] = None        # extracted file
    connectors: Dict[str, Tuple[str, str]] = field(default_factory=dict)   # name -> (kind, type)
    parameters: Dict[str, object] = field(default_factory=dict)            # applied bindings
    variables: Dict[str, object] = field(default_factory=dict)             # FMU's ModelVariables by name
    model_description: Optional[object] = None  # the FMU's, as fmpy read it (read once, passed on to the run)


@dataclass
class SystemDescription:
    path: Path
    name: str
    components: Dict[str, ComponentDesc]
    connections: List[Connection]
    start_time: float = 0.0
    stop_time: Optional[float] = None
    step_size: Optional[float] = None
    parameter_sets: List[str] = field(default_factory=list)
    warnings: List[str] = field(default_factory=list)
    experiment: Optional[object] = None   # the checked cosim.engine.experiment.Experiment of a run


def _parameter_set(el) -> Tuple[str, Dict[str, object]]:
    values = {}
    for p in el.findall("ssv:Parameters/ssv:Parameter", NS):
        for type_ in ("Real", "Integer", "Boolean", "String", "Enumeration"):
            v = p.find(f"ssv:{type_}", NS)
            if v is not None:
                try:
                    values[p.get("name")] = codec.parse(type_, v.get("value"))
                except (TypeError, ValueError):
                    raise SSPError(f"parameter {p.get('name')}: {v.get('value')!r} is not a valid {type_}") from None
                break
    return el.get("name") or "", values


def read_ssv_file(path: Path) -> Tuple[str, Dict[str, object]]:
    """Name and values of a parameter set file."""
    from fmpy.ssp.ssd import validate_tree

    try:
        root = etree.parse(str(path)).getroot()
        validate_tree(root, "SystemStructureParameterValues.xsd")
    except Exception as err:  # lxml or schema
        raise SSPError(f"{path}: not a valid SSP 1.0 parameter set: {_first_line(err)}") from None
    return _parameter_set(root)


def _first_line(err: Exception) -> str:
    text = str(err).strip().splitlines()
    return " ".join(text[:3]) if text else type(err).__name__


def check_archive(zf: zipfile.ZipFile, label: str) -> None:
    """Refuse unsafe or oversized archives before anything is extracted."""
    infos = zf.infolist()
    if len(infos) > MAX_ENTRIES:
        raise SSPError(f"{label}: {len(infos)} entries is more than the {MAX_ENTRIES} allowed")
    total = 0
    seen = set()
    for info in infos:
        name = info.filename
        key = PurePosixPath(name.replace("\\", "/")).as_posix().lower()
        if key in seen:
            raise SSPError(f"{label}: entry '{name}' appears more than once in the archive; refused")
        seen.add(key)
        parts = PurePosixPath(name.replace("\\", "/")).parts
        if name.startswith(("/", "\\")) or (len(name) > 1 and name[1] == ":") or ".." in parts:
            raise SSPError(f"{label}: entry '{name}' points outside the archive (path traversal); refused")
        if stat.S_ISLNK(info.external_attr >> 16):
            raise SSPError(f"{label}: entry '{name}' is a symbolic link; refused")
        total += info.file_size
    if total > MAX_UNCOMPRESSED:
        raise SSPError(f"{label}: unpacks to {total} bytes, more than {MAX_UNCOMPRESSED}; refused")


def open_ssp(path, workdir, parameter_set: Optional[str] = None) -> SystemDescription:
    """Check, extract and parse an .ssp.

    Parameters
    ----------
    path : path-like
        The archive.
    workdir : path-like
        Folder to extract into (a sub-folder named after the archive is used).
    parameter_set : str, optional
        Apply only bindings whose ParameterSet has this name (as libcosim does);
        by default every binding is applied, later ones taking priority.

    Returns
    -------
    SystemDescription

    Raises
    ------
    SSPError
        With one readable line for every way the archive can be wrong.
    """
    path = Path(path)
    label = path.name
    if not path.is_file():
        raise SSPError(f"{path}: no such file")
    if not zipfile.is_zipfile(path):
        raise SSPError(f"{label}: not a zip archive (an .ssp is a zip file)")
    target = Path(workdir) / path.stem
    try:
        return _open(path, label, target, parameter_set)
    except (zipfile.BadZipFile, zlib.error, EOFError, NotImplementedError, RuntimeError) as err:
        raise SSPError(f"{label}: corrupt archive: {_first_line(err)}") from None


def _open(path: Path, label: str, target: Path, parameter_set) -> SystemDescription:
    with zipfile.ZipFile(path) as zf:
        check_archive(zf, label)
        names = set(zf.namelist())
        if "SystemStructure.ssd" not in names:
            raise SSPError(f"{label}: SystemStructure.ssd is missing at the archive root")
        try:
            root = etree.fromstring(zf.read("SystemStructure.ssd"))
        except etree.XMLSyntaxError as err:
            raise SSPError(f"{label}: SystemStructure.ssd is not well-formed XML: {err}") from None
        _validate(path, label, root, names)
        target.mkdir(parents=True, exist_ok=True)
        base = target.resolve()
        for info in zf.infolist():
            dest = (target / info.filename).resolve()
            if base not in dest.parents and dest != base:
                raise SSPError(f"{label}: entry '{info.filename}' points outside the archive; refused")
            zf.extract(info, target)
        desc = _parse(path, label, root, zf, parameter_set)
    for comp in desc.components.values():
        comp.fmu = target / comp.source
    _check_against_fmus(desc, label)
    variables = {c.name: c.variables for c in desc.components.values()}
    checks.check_connections(desc, root, variables, label)
    checks.check_parameters(desc, variables)
    return desc


def _validate(path: Path, label: str, root, names) -> None:
    from fmpy.ssp.ssd import read_ssd

    for b in root.iter(f"{{{NS['ssd']}}}ParameterBinding"):
        src = b.get("source")
        if src and src not in names:
            raise SSPError(f"{label}: parameter binding source '{src}' is missing from the archive")
    for c in root.iter(f"{{{NS['ssd']}}}Component"):
        src = c.get("source")
        if src and src not in names:
            raise SSPError(f"{label}: component '{c.get('name')}' references '{src}', "
                           "which is missing from the archive")
    try:
        read_ssd(str(path), validate=True)
    except Exception as err:
        raise SSPError(f"{label}: SystemStructure.ssd does not validate against SSP 1.0: "
                       f"{_first_line(err)}") from None


def _bindings(element, zf, parameter_set) -> List[Dict[str, object]]:
    out = []
    for b in element.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS):
        src = b.get("source")
        if src:
            try:
                ps = etree.fromstring(zf.read(src))
            except etree.XMLSyntaxError as err:
                raise SSPError(f"parameter set '{src}' is not well-formed XML: {_first_line(err)}") from None
            sets = [ps]
        else:
            sets = b.findall("ssd:ParameterValues/ssv:ParameterSet", NS)
        for ps in sets:
            name, values = _parameter_set(ps)
            if parameter_set is None or name == parameter_set:
                out.append((name, values))
    return out


def _parse(path: Path, label: str, root, zf, parameter_set) -> SystemDescription:
    system = root.find("ssd:System", NS)
    comps: Dict[str, ComponentDesc] = {}
    set_names: List[str] = []
    for c in system.findall("ssd:Elements/ssd:Component", NS):
        comp = ComponentDesc(c.get("name"), c.get("source"))
        for conn in c.findall("ssd:Connectors/ssd:Connector", NS):
            type_ = next((t for t in ("Real", "Integer", "Boolean", "String")
                          if conn.find(f"ssc:{t}", NS) is not None), "Real")
            comp.connectors[conn.get("name")] = (conn.get("kind"), type_)
        for name, values in _bindings(c, zf, parameter_set):
            comp.parameters.update(values)
            set_names.append(name)
        comps[comp.name] = comp
    for name, values in _bindings(system, zf, parameter_set):
        set_names.append(name)
        for qname, value in values.items():
            inst, _, pname = qname.partition(".")
            if inst in comps and pname:
                comps[inst].parameters[pname] = value
    conns = []
    for c in system.findall("ssd:Connections/ssd:Connection", NS):
        lt = c.find("ssc:LinearTransformation", NS)
        if lt is None:
            lt = c.find("ssd:LinearTransformation", NS)
        conn = Connection(c.get("startElement"), c.get("startConnector"), c.get("endElement"),
                          c.get("endConnector"))
        if lt is not None:
            conn.factor = _float(label, "LinearTransformation factor", lt.get("factor", 1.0))
            conn.offset = _float(label, "LinearTransformation offset", lt.get("offset", 0.0))
            if not (math.isfinite(conn.factor) and math.isfinite(conn.offset)):
                raise SSPError(f"{label}: connection {conn.start_element}.{conn.start_connector} -> "
                               f"{conn.end_element}.{conn.end_connector}: non-finite LinearTransformation")
        for el, cn in ((conn.start_element, conn.start_connector), (conn.end_element, conn.end_connector)):
            if el not in comps:
                raise SSPError(f"{label}: connection {conn.start_element}.{conn.start_connector} -> "
                               f"{conn.end_element}.{conn.end_connector} names unknown element '{el}'")
            if cn not in comps[el].connectors:
                raise SSPError(f"{label}: connection {conn.start_element}.{conn.start_connector} -> "
                               f"{conn.end_element}.{conn.end_connector}: '{el}' has no connector '{cn}'")
        conns.append(conn)
    desc = SystemDescription(path, root.get("name"), comps, conns,
                             parameter_sets=sorted(set(set_names)))
    de = root.find("ssd:DefaultExperiment", NS)
    if de is not None:
        desc.start_time = _float(label, "startTime", de.get("startTime", 0.0))
        if de.get("stopTime") is not None:
            desc.stop_time = _float(label, "stopTime", de.get("stopTime"))
        fixed = de.find(".//osp:FixedStepAlgorithm", NS)
        oms = de.find(".//oms:FixedStepMaster", NS)
        if fixed is not None and fixed.get("baseStepSize") is not None:
            desc.step_size = _float(label, "baseStepSize", fixed.get("baseStepSize"))
        elif oms is not None and oms.get("stepSize") is not None:
            desc.step_size = _float(label, "stepSize", oms.get("stepSize"))
    if parameter_set is not None and parameter_set not in set_names:
        raise SSPError(f"{label}: no parameter set named '{parameter_set}'")
    return desc


def _float(label: str, what: str, text) -> float:
    try:
        return float(text)
    except (TypeError, ValueError):
        raise SSPError(f"{label}: {what}={text!r} is not a number") from None


def _check_against_fmus(desc: SystemDescription, label: str) -> None:
    from fmpy import read_model_description

    for comp in desc.components.values():
        if comp.fmu is None or not comp.fmu.is_file():
            raise SSPError(f"{label}: component '{comp.name}': FMU '{comp.source}' is missing")
        try:
            md = read_model_description(str(comp.fmu), validate=False)
        except Exception as err:
            raise SSPError(f"{label}: component '{comp.name}': '{comp.source}' is not a readable FMU: "
                           f"{_first_line(err)}") from None
        comp.model_description = md
        comp.variables = {v.name: v for v in md.modelVariables}
        names = set(comp.variables)
        for conn in desc.connections:
            for el, cn in ((conn.start_element, conn.start_connector), (conn.end_element, conn.end_connector)):
                if el == comp.name and cn not in names:
                    raise SSPError(f"{label}: connector '{el}.{cn}' has no variable in '{comp.source}'")
        unknown = sorted(set(comp.parameters) - names)
        for p in unknown:
            desc.warnings.append(f"{comp.name}: parameter '{p}' of the bindings is not a variable of the FMU; "
                                 "ignored (SSP 1.0, ParameterBinding)")
            del comp.parameters[p]
