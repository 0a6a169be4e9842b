"""The one declaration of every variable that crosses a component boundary.

Each component (plant, controllers, user model, target environment) lists its
variables once, as a tuple of :class:`Signal`.  The plain-Python component
classes take their parameter defaults from it, the FMU faces in ``fmus/``
register their FMI variables from it, the build completes each
``modelDescription.xml`` (units, min/max, descriptions) from it, and the docs
and SSP connectors are generated from it.

Conventions (see ``docs/signals.md``):

* SI units only; angles in rad.
* A planar vector ``v`` crosses a boundary as two Reals ``v_x`` and ``v_y``,
  expressed in the user-environment frame (floor corner origin) unless the
  description says otherwise.
* Outputs at the end of a step ``t -> t+dt`` depend on the state at ``t+dt``
  and on the inputs held during the step (no direct feed-through), so a
  Jacobi master is well defined.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Optional, Tuple, Union

Value = Union[float, int, bool, str]

CAUSALITIES = ("parameter", "input", "output")
TYPES = ("Real", "Integer", "Boolean", "String")

#: FMI 2.0 unit definitions: unit name -> SI base-unit exponents.
UNITS = {
    "m": {"m": 1},
    "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "s": {"s": 1},
    "1/s": {"s": -1},
    "Hz": {"s": -1},
    "kg": {"kg": 1},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N/m": {"kg": 1, "s": -2},
    "N.s/m": {"kg": 1, "s": -1},
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "rad/s2": {"rad": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "kg.m2": {"kg": 1, "m": 2},
    "m2": {"m": 2},
    "1/m": {"m": -1},
    "1": {},
}


@dataclass(frozen=True)
class Signal:
    """One variable of a component's interface.

    Parameters
    ----------
    name : str
        FMI variable name; follows the paper's symbols (``x_E_x``, ``kappa``).
    causality : {"parameter", "input", "output"}
    type : {"Real", "Integer", "Boolean", "String"}
    unit : str
        A key of :data:`UNITS` for Reals; ``""`` for other types.
    start : float, int, bool or str
        Start value (parameter default, input value before it is connected,
        output value before initialisation).
    description : str
        One sentence, with the frame where it matters and the paper's equation.
    min, max : float, optional
        Allowed range; for parameters it is checked at initialisation, for
        inputs it is documented (inputs are only checked for finiteness).
    """

    name: str
    causality: str
    type: str
    unit: str
    start: Value
    description: str
    min: Optional[float] = None
    max: Optional[float] = None

    def __post_init__(self):
        if self.causality not in CAUSALITIES:
            raise ValueError(f"{self.name}: unknown causality {self.causality!r}")
        if self.type not in TYPES:
            raise ValueError(f"{self.name}: unknown type {self.type!r}")
        if self.type == "Real" and self.unit not in UNITS:
            raise ValueError(f"{self.name}: unit {self.unit!r} is not in UNITS")
        if not self.description:
            raise ValueError(f"{self.name}: a description is required")

    @property
    def variability(self) -> str:
        """FMI variability: parameters are fixed, Reals continuous, others discrete."""
        if self.causality == "parameter":
            return "fixed"
        return "continuous" if self.type == "Real" else "discrete"

    def in_range(self, value: Value) -> bool:
        """True when ``value`` lies in [min, max] (and is finite for Reals)."""
        if self.type == "Real" and not math.isfinite(value):
            return False
        if self.min is not None and value < self.min:
            return False
        if self.max is not None and value > self.max:
            return False
        return True


def P(name, type_, unit, start, description, min=None, max=None) -> Signal:
    """Shorthand for a parameter."""
    return Signal(name, "parameter", type_, unit, start, description, min, max)


def I(name, type_, unit, start, description, min=None, max=None) -> Signal:  # noqa: E743 (I/O: the signal-table shorthands)
    """Shorthand for an input."""
    return Signal(name, "input", type_, unit, start, description, min, max)


def O(name, type_, unit, start, description, min=None, max=None) -> Signal:  # noqa: E743 (I/O: the signal-table shorthands)
    """Shorthand for an output."""
    return Signal(name, "output", type_, unit, start, description, min, max)


def vec(maker, name, unit, start_xy, description, min=None, max=None) -> Tuple[Signal, Signal]:
    """Two Real signals ``name_x`` and ``name_y`` for a planar vector."""
    return (
        maker(f"{name}_x", "Real", unit, float(start_xy[0]), f"{description} (x component)", min, max),
        maker(f"{name}_y", "Real", unit, float(start_xy[1]), f"{description} (y component)", min, max),
    )


def flatten(*items: Iterable) -> Tuple[Signal, ...]:
    """Flatten signals and tuples of signals into one tuple, checking names are unique."""
    out = []
    for item in items:
        if isinstance(item, Signal):
            out.append(item)
        else:
            out.extend(item)
    names = [s.name for s in out]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise ValueError(f"duplicate signal names: {sorted(dup)}")
    return tuple(out)


def by_causality(signals: Iterable[Signal], causality: str) -> Tuple[Signal, ...]:
    """The signals of one causality, in declaration order."""
    return tuple(s for s in signals if s.causality == causality)
