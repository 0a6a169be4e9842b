"""Base class of the plain-Python components (no FMI in here).

A component is built from its parameters, then stepped::

    c = Plant(l1=0.285)          # defaults from SIGNALS; validates; initialises
    c.F_E_cmd_x = 3.0            # inputs are plain attributes
    c.do_step(t, dt)             # checks inputs, advances to t+dt
    c.x_E_x                      # outputs are plain attributes

Every signal of ``SIGNALS`` is an attribute of the instance with the signal's
name.  The FMU faces in ``fmus/`` read and write exactly those attributes, so
a direct run and an FMU run perform the same floating-point operations.
"""
from __future__ import annotations

import keyword
import math
from typing import Dict, Tuple

from . import values
from .errors import InputError, ParameterError
from .signals import Signal, by_causality


class Component:
    """Base of every component.

    Subclasses set ``SIGNALS`` and implement :meth:`validate` (raise
    :class:`ParameterError`), :meth:`initialize` (build the state and set the
    initial outputs) and :meth:`step` (advance by ``dt``).

    Parameters
    ----------
    **params
        Parameter values by signal name; missing ones take their start value.

    Raises
    ------
    ParameterError
        For an unknown parameter name, a value outside [min, max] or of the
        wrong type, or an inconsistent combination (from :meth:`validate`).
    """

    SIGNALS: Tuple[Signal, ...] = ()

    def __init__(self, **params):
        cls = type(self)
        table = {s.name: s for s in cls.SIGNALS}
        for s in cls.SIGNALS:
            setattr(self, s.name, s.start)
        for name, value in params.items():
            s = table.get(name)
            if s is None or s.causality != "parameter":
                raise ParameterError(name, value, f"{cls.__name__} has no parameter of this name")
            setattr(self, name, _coerce(s, value))
        for s in by_causality(cls.SIGNALS, "parameter"):
            value = getattr(self, s.name)
            if not s.in_range(value):
                raise ParameterError(s.name, value, f"must lie in [{s.min}, {s.max}] and be finite")
        self._inputs = tuple(s.name for s in by_causality(cls.SIGNALS, "input") if s.type == "Real")
        self._inputs_finite = _finite_check(self._inputs)
        self.validate()
        self.initialize()

    # -- to be provided by subclasses -------------------------------------
    def validate(self) -> None:
        """Check combinations of parameters; raise :class:`ParameterError`."""

    def initialize(self) -> None:
        """Build the internal state and set the initial outputs."""

    def step(self, t: float, dt: float) -> None:
        """Advance the state from ``t`` to ``t + dt`` with the current inputs."""
        raise NotImplementedError

    # -- shared machinery --------------------------------------------------
    def check_inputs(self) -> None:
        """Raise :class:`InputError` naming the first Real input that is NaN or inf.

        Notes
        -----
        Fast path: the sum of the inputs is finite exactly when no input is NaN
        or inf, unless finite inputs overflow (then the exact per-name check
        finds nothing and the inputs pass).
        """
        if not self._inputs_finite(self):
            self._check_inputs_by_name()

    def _check_inputs_by_name(self) -> None:
        for name in self._inputs:
            v = getattr(self, name)
            if not _isfinite(v):
                raise InputError(name, v)

    def do_step(self, t: float, dt: float) -> None:
        """Check the step size and the inputs (:meth:`check_inputs`), then :meth:`step`.

        Parameters
        ----------
        t : float
            Time at the start of the step, s.
        dt : float
            Step size, s; must be positive.
        """
        if not 0.0 < dt < _INF:
            raise InputError("step_size", dt, "must be positive and finite")
        if not self._inputs_finite(self):   # check_inputs, inlined
            self._check_inputs_by_name()
        self.step(t, dt)

    def __getstate__(self):
        # the generated input check is rebuilt on unpickling (functions made by eval do not pickle)
        state = self.__dict__.copy()
        state.pop("_inputs_finite", None)
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._inputs_finite = _finite_check(self._inputs)

    def values(self, causality: str) -> Dict[str, object]:
        """Current values of all signals of one causality, by name."""
        return {s.name: getattr(self, s.name) for s in by_causality(type(self).SIGNALS, causality)}


_isfinite = math.isfinite
_INF = math.inf


_FINITE_CHECKS: Dict[Tuple[str, ...], object] = {}


def _finite_check(names: Tuple[str, ...]):
    """``obj -> bool``: whether the sum of the attributes ``names`` of ``obj`` is finite.

    A NaN or an infinity among the values makes the sum NaN or infinite, so
    False flags every bad input (and, rarely, finite values whose sum
    overflows).  The function is one generated expression,
    ``isfinite(obj.a + obj.b + ...)``, which is several times cheaper than a
    loop over ``getattr``; it is built once per tuple of names.
    """
    fn = _FINITE_CHECKS.get(names)
    if fn is None:
        if not names:
            fn = lambda obj: True  # noqa: E731 (one of three same-shaped check functions)
        elif all(n.isidentifier() and not keyword.iskeyword(n) for n in names):
            src = "lambda obj: _isfinite(" + " + ".join(f"obj.{n}" for n in names) + ")"
            fn = eval(src, {"_isfinite": _isfinite})
        else:  # names that are not attribute syntax: the same sum, generically
            fn = lambda obj: _isfinite(sum(getattr(obj, n) for n in names))  # noqa: E731 (as above)
        _FINITE_CHECKS[names] = fn
    return fn


def _coerce(s: Signal, value):
    try:
        return values.coerce(s.type, value)
    except (TypeError, ValueError):
        raise ParameterError(s.name, value, f"is not a valid {s.type}") from None
