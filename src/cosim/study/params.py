"""The system's parameters as a study sees them: names, FMI types, values from TOML, exact override text."""
from __future__ import annotations

import math
from typing import Dict, Optional, Tuple

from interface import values

from ..errors import CosimError


def parameter_table() -> Dict[str, Tuple[str, str]]:
    """``"Component.name"`` -> (causality, FMI type) of every signal of every component."""
    from ..model import system

    out = {}
    for inst in system.COMPONENTS:
        for s in system.component_class(inst).SIGNALS:
            out[f"{inst}.{s.name}"] = (s.causality, s.type)
    return out


def coerce(name: str, value, type_: str):
    """A TOML value as the parameter's FMI type (:func:`interface.values.coerce`; Reals finite)."""
    try:
        v = values.coerce(type_, value)
        if type_ == "Real" and not math.isfinite(v):
            raise ValueError
        return v
    except (TypeError, ValueError):
        raise CosimError(f"{name}: {value!r} is not a valid {type_}") from None


def format_override(name: str, value, type_: Optional[str] = None) -> str:
    """``Component.name=value`` with the value written exactly (``repr`` of a float)."""
    if type_ is None:
        type_ = parameter_table()[name][1]
    return f"{name}={values.format_value(type_, value)}"
