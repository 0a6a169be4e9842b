"""The system's parameters as a study sees them: names, FMI types, values from TOML, exact override text."""
from __future__ import annotations

import math
from typing import Dict, Optional, Tuple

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
    """A TOML value as the parameter's FMI type (1 and 1.0 become the same Real)."""
    try:
        if type_ == "Real":
            if isinstance(value, bool):
                raise ValueError
            v = float(value)
            if not math.isfinite(v):
                raise ValueError
            return v
        if type_ == "Integer":
            if isinstance(value, bool) or (isinstance(value, float) and not value.is_integer()):
                raise ValueError
            return int(value)
        if type_ == "Boolean":
            if isinstance(value, bool):
                return value
            if isinstance(value, int) and value in (0, 1):
                return bool(value)
            raise ValueError
        return str(value)
    except (TypeError, ValueError):
        raise CosimError(f"{name}: {value!r} is not a valid {type_}") from None


def format_override(name: str, value, type_: Optional[str] = None) -> str:
    """``Component.name=value`` with the value written exactly (``repr`` of a float)."""
    if type_ is None:
        type_ = parameter_table()[name][1]
    if type_ == "Real":
        text = repr(float(value))
    elif type_ == "Integer":
        text = str(int(value))
    elif type_ == "Boolean":
        text = "true" if value else "false"
    else:
        text = str(value)
    return f"{name}={text}"


