"""``modelDescription.xml`` of an FMU, generated from its component's signal table.

The signal table (``SIGNALS`` of the component, ``src/*/signals.py``) is the
single declaration: value reference = position in the table; names,
causalities, variabilities, types, start values, units, ``min``/``max`` and
descriptions are written from it, with ``UnitDefinitions`` (SI base units of
:data:`interface.signals.UNITS`), ``ModelStructure`` (every output, no direct
feed-through) and the co-simulation capabilities of the C layer
(``fmus/native/hmi_fmi2.c``: FMU state get/set and serialisation).
"""
from __future__ import annotations

from typing import List
from xml.etree import ElementTree as ET

from interface.signals import UNITS

LOG_CATEGORIES = (
    ("logStatusWarning", "Log messages with fmi2Warning status."),
    ("logStatusDiscard", "Log messages with fmi2Discard status."),
    ("logStatusError", "Log messages with fmi2Error status."),
    ("logStatusFatal", "Log messages with fmi2Fatal status."),
    ("logAll", "Log all messages."),
)


def _real(v) -> str:
    return f"{float(v):.16g}"


def _start(s) -> str:
    if s.type == "Real":
        return _real(s.start)
    if s.type == "Integer":
        return str(int(s.start))
    if s.type == "Boolean":
        return "true" if s.start else "false"
    return str(s.start)


def model_description(model: str, signals, guid: str, description: str, step_size: float,
                      stop_time: float, generation_tool: str = "hmi-sim fmus/build.py") -> bytes:
    """The FMI 2.0 model description of FMU ``model``.

    Parameters
    ----------
    model : str
        modelName and modelIdentifier.
    signals : tuple of interface.Signal
        The component's signal table, in value-reference order.
    guid : str
        The GUID without braces.
    description : str
        The FMU's one-line description.
    step_size, stop_time : float
        The DefaultExperiment, s.
    """
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0", "modelName": model, "guid": "{" + guid + "}", "generationTool": generation_tool,
        "generationDateAndTime": "2026-01-01T00:00:00Z", "variableNamingConvention": "structured",
        "description": description, "version": "0.1.0"})
    ET.SubElement(root, "CoSimulation", {
        "modelIdentifier": model, "needsExecutionTool": "true", "canHandleVariableCommunicationStepSize": "true",
        "canInterpolateInputs": "false", "canBeInstantiatedOnlyOncePerProcess": "false",
        "canNotUseMemoryManagementFunctions": "true", "canGetAndSetFMUstate": "true",
        "canSerializeFMUstate": "true", "providesDirectionalDerivative": "false"})
    used: List[str] = []
    for s in signals:
        if s.type == "Real" and s.unit not in used:
            used.append(s.unit)
    units = ET.SubElement(root, "UnitDefinitions")
    for u in used:
        ue = ET.SubElement(units, "Unit", name=u)
        ET.SubElement(ue, "BaseUnit", {k: str(v) for k, v in UNITS[u].items()})
    cats = ET.SubElement(root, "LogCategories")
    for name, text in LOG_CATEGORIES:
        ET.SubElement(cats, "Category", name=name, description=text)
    ET.SubElement(root, "DefaultExperiment", startTime="0.0", stopTime=repr(float(stop_time)),
                  stepSize=repr(float(step_size)))
    variables = ET.SubElement(root, "ModelVariables")
    outputs = []
    for vr, s in enumerate(signals):
        sv = ET.SubElement(variables, "ScalarVariable", {
            "name": s.name, "valueReference": str(vr), "description": s.description, "causality": s.causality,
            "variability": s.variability})
        attrs = {}
        if s.causality != "output":
            attrs["start"] = _start(s)
        if s.type == "Real":
            attrs["unit"] = s.unit
        if s.type in ("Real", "Integer"):
            fmt = _real if s.type == "Real" else (lambda v: str(int(v)))
            if s.min is not None:
                attrs["min"] = fmt(s.min)
            if s.max is not None:
                attrs["max"] = fmt(s.max)
        ET.SubElement(sv, s.type, attrs)
        if s.causality == "output":
            outputs.append(vr + 1)
    structure = ET.SubElement(root, "ModelStructure")
    if outputs:
        out_el = ET.SubElement(structure, "Outputs")
        for i in outputs:
            ET.SubElement(out_el, "Unknown", index=str(i), dependencies="")
        init_el = ET.SubElement(structure, "InitialUnknowns")
        for i in outputs:
            ET.SubElement(init_el, "Unknown", index=str(i))
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)
