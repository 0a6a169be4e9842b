"""What the runner checks in an SSD beyond the schema: causality, types, units, parameter values.

Connections (SSP 1.0, Sec. 5.3.x; FMI 2.0 causalities):

* a connection starts at an ``output`` (or ``calculatedParameter``) and ends at an ``input``,
  both in the SSD's connector kind and in the FMU's variable causality; a connection ending on
  an output or a parameter, or starting at an input or a parameter, is refused;
* both ends have the same type, except Integer into Real (exact); Real into Integer or
  Boolean, and anything into or out of a Boolean or String of another type, is refused;
* both ends have the same unit, or units of the same dimension (the exponents of their SSP
  ``BaseUnit`` definitions): the value is then converted, ``v_end = (f_s v + o_s - o_e) / f_e``
  with the base-unit factors ``f`` and offsets ``o``; units of different dimensions (m into N)
  are refused.  A connection's ``LinearTransformation`` is applied first, in the start
  connector's unit (docs/assumptions.md, "Unit conversion after the linear transformation").

Parameters: every bound value must fit its variable's type (an Integer is an integer in
[-2^31, 2^31 - 1]: ``2.5`` or ``4294967296`` are refused, not truncated or wrapped; a Boolean
is true/false/1/0) and lie in the variable's declared ``[min, max]``.
"""
from __future__ import annotations

import math
from typing import Dict, Optional, Tuple

from ..errors import SSPError
from .namespace import NS

_BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
INT_MIN, INT_MAX = -2 ** 31, 2 ** 31 - 1
_SOURCES = ("output", "calculatedParameter")


def unit_definitions(root) -> Dict[str, Tuple[Tuple[int, ...], float, float]]:
    """``ssd:Units`` as unit name -> (base exponents, factor, offset)."""
    out = {}
    for u in root.iterfind("ssd:Units/ssc:Unit", NS):
        b = u.find("ssc:BaseUnit", NS)
        if b is None:
            continue
        try:
            exps = tuple(int(b.get(k, 0)) for k in _BASE)
            out[u.get("name")] = (exps, float(b.get("factor", 1.0)), float(b.get("offset", 0.0)))
        except ValueError:
            raise SSPError(f"unit '{u.get('name')}': BaseUnit has a non-numeric attribute") from None
    return out


def connector_units(root) -> Dict[Tuple[str, str], str]:
    """(component, connector) -> unit of its Real type in the SSD ("" where none)."""
    out = {}
    for c in root.iterfind("ssd:System/ssd:Elements/ssd:Component", NS):
        for conn in c.iterfind("ssd:Connectors/ssd:Connector", NS):
            real = conn.find("ssc:Real", NS)
            out[(c.get("name"), conn.get("name"))] = (real.get("unit") or "") if real is not None else ""
    return out


def conversion(start_unit: str, end_unit: str, units: dict, what: str) -> Tuple[float, float]:
    """``(factor, offset)`` taking a value in ``start_unit`` to ``end_unit`` (1, 0 when equal or unknown)."""
    if not start_unit or not end_unit or start_unit == end_unit:
        return 1.0, 0.0
    for u in (start_unit, end_unit):
        if u not in units:
            raise SSPError(f"{what}: unit '{u}' has no definition in the SSD's Units")
    (es, fs, os_), (ee, fe, oe) = units[start_unit], units[end_unit]
    if es != ee:
        raise SSPError(f"{what}: unit '{start_unit}' cannot be converted into '{end_unit}' "
                       "(different base units); refused")
    if fe == 0:
        raise SSPError(f"{what}: unit '{end_unit}' has a BaseUnit factor of 0")
    return fs / fe, (os_ - oe) / fe


def check_connections(desc, root, variables: Dict[str, dict], label: str) -> None:
    """Causality, type and unit of every connection; folds unit conversions into the connection.

    ``variables`` maps each component to its FMU's ``{name: ModelVariable}``.
    """
    units = unit_definitions(root)
    cunits = connector_units(root)
    for c in desc.connections:
        what = f"{label}: connection {c.start_element}.{c.start_connector} -> {c.end_element}.{c.end_connector}"
        s_kind, s_type = desc.components[c.start_element].connectors[c.start_connector]
        e_kind, e_type = desc.components[c.end_element].connectors[c.end_connector]
        sv = variables[c.start_element][c.start_connector]
        ev = variables[c.end_element][c.end_connector]
        if s_kind not in _SOURCES or sv.causality not in _SOURCES:
            raise SSPError(f"{what} starts at '{sv.causality if s_kind in _SOURCES else s_kind}' "
                           f"{c.start_element}.{c.start_connector}; a connection must start at an output")
        if e_kind != "input" or ev.causality != "input":
            raise SSPError(f"{what} ends on '{ev.causality if e_kind == 'input' else e_kind}' "
                           f"{c.end_element}.{c.end_connector}; a connection must end on an input")
        for end, kind_type, v in (("start", s_type, sv), ("end", e_type, ev)):
            if kind_type != v.type:
                raise SSPError(f"{what}: the SSD declares the {end} {kind_type}, the FMU's variable is {v.type}")
        if s_type != e_type and not (s_type == "Integer" and e_type == "Real"):
            raise SSPError(f"{what}: a {s_type} cannot drive a {e_type}; refused")
        if (c.factor != 1.0 or c.offset != 0.0) and e_type != "Real":
            raise SSPError(f"{what}: a LinearTransformation needs a Real end, not {e_type}")
        if e_type == "Real":
            f, o = conversion(cunits.get((c.start_element, c.start_connector), ""),
                              cunits.get((c.end_element, c.end_connector), ""), units, what)
            if (f, o) != (1.0, 0.0):
                c.factor, c.offset = c.factor * f, c.offset * f + o


def _declared(v, attr) -> Optional[float]:
    x = getattr(v, attr, None)
    if x in (None, ""):
        return None
    try:
        return float(x)
    except ValueError:
        return None


def typed_parameter(name: str, value, v) -> object:
    """``value`` as the Python value of FMI variable ``v`` (:func:`interface.values.coerce`), then checked:
    an Integer within the FMI range (never wrapped), a Real not NaN, both within the declared [min, max]."""
    from interface import values as codec

    t = v.type
    if t not in ("Real", "Integer", "Boolean"):
        return value
    try:
        x = codec.coerce(t, value)
    except (TypeError, ValueError) as err:
        raise SSPError(f"parameter {name}: {err}") from None
    if t == "Real" and math.isnan(x):
        raise SSPError(f"parameter {name}: NaN is not a value")
    if t == "Integer" and not INT_MIN <= x <= INT_MAX:
        raise SSPError(f"parameter {name}: {x} is outside the FMI Integer range [{INT_MIN}, {INT_MAX}]")
    lo, hi = _declared(v, "min"), _declared(v, "max")
    if t != "Boolean" and ((lo is not None and x < lo) or (hi is not None and x > hi)):
        raise SSPError(f"parameter {name} = {x!r} is outside its declared range [{lo}, {hi}]")
    return x


def check_parameters(desc, variables: Dict[str, dict]) -> None:
    """Type and range of every bound parameter (values replaced by their typed form)."""
    for comp in desc.components.values():
        vs = variables.get(comp.name, {})
        for pname, value in list(comp.parameters.items()):
            v = vs.get(pname)
            if v is None:
                continue
            if v.causality not in ("parameter", "input") or v.variability == "constant":
                raise SSPError(f"{comp.name}.{pname} has causality '{v.causality}' ({v.variability}); "
                               "only parameters can be bound")
            comp.parameters[pname] = typed_parameter(f"{comp.name}.{pname}", value, v)
