"""The experiment of a run: start, stop and step, checked before anything is stepped.

A fixed-step run takes ``n = (t_stop - t_start) / h`` steps; ``t_k = t_start + k h``.
The runner refuses, with one :class:`~cosim.errors.CosimError` line:

* a step that is not a finite number > 0 (``--step-size 0``, ``baseStepSize="0"``, NaN, inf);
* a stop time that is not finite or not after the start (``stopTime="INF"``, ``--stop-time nan``);
* a step that does not divide ``t_stop - t_start``: ``n`` must be an integer to within
  :data:`DIVIDE_TOLERANCE` (relative), so the last step ends on the stop time exactly and
  no run overshoots it (docs/assumptions.md, "Fixed steps divide the horizon");
* more than :data:`MAX_STEPS` steps (a typo such as ``--stop-time 1e12``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Tuple

from ..errors import CosimError

#: Default communication step when neither the option nor the archive gives one, s.
DEFAULT_STEP = 1e-3
#: Default stop time when neither the option nor the archive gives one, s.
DEFAULT_STOP = 10.0
#: Relative tolerance on ``(t_stop - t_start) / h`` being an integer.
DIVIDE_TOLERANCE = 1e-9
#: Largest number of steps of one run (10^10: about 116 days at 1 ms).
MAX_STEPS = 10 ** 10


@dataclass(frozen=True)
class Experiment:
    start: float
    stop: float
    step: float
    steps: int


def _number(value, what: str) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise CosimError(f"{what} {value!r} is not a number") from None
    return x


def check_step(h: float, what: str = "step size") -> float:
    """``h``, or a :class:`~cosim.errors.CosimError` naming ``what`` where it is not a finite number > 0, s."""
    if not (math.isfinite(h) and h > 0):
        raise CosimError(f"{what} {h!r} s: the step must be a finite number > 0")
    return h


def step_count(span: float, h: float) -> Tuple[int, bool]:
    """``(n, exact)``: the whole steps ``h`` within ``span`` (s), and whether they fill it, to within
    :data:`DIVIDE_TOLERANCE` relative (then ``n`` is the nearest integer, else the floor)."""
    n_real = span / h
    n = round(n_real)
    if abs(n_real - n) <= DIVIDE_TOLERANCE * max(1.0, n_real):
        return int(n), True
    return int(math.floor(n_real)), False


def experiment(start, stop: Optional[float], step: Optional[float], *, stop_from: str = "stop time",
               step_from: str = "step size") -> Experiment:
    """Check and return the experiment.

    Parameters
    ----------
    start : float
        Start time, s.
    stop, step : float or None
        Stop time and step (None: :data:`DEFAULT_STOP`, :data:`DEFAULT_STEP`), s.
    stop_from, step_from : str
        Where the values came from, for the message (``"--stop-time"``, ``"baseStepSize"``).

    Raises
    ------
    CosimError
        See the module docstring.
    """
    t0 = _number(start, "start time")
    t1 = DEFAULT_STOP if stop is None else _number(stop, stop_from)
    h = DEFAULT_STEP if step is None else _number(step, step_from)
    if not math.isfinite(t0):
        raise CosimError(f"start time {t0!r} s is not finite")
    check_step(h, step_from)
    if not math.isfinite(t1):
        raise CosimError(f"{stop_from} {t1!r} s: the stop time must be finite")
    if not t1 > t0:
        raise CosimError(f"{stop_from} {t1!r} s is not after the start time {t0!r} s")
    n_real = (t1 - t0) / h
    if n_real > MAX_STEPS:
        raise CosimError(f"{stop_from} {t1!r} s with a step of {h!r} s is {n_real:.3g} steps, "
                         f"more than the {MAX_STEPS:.0e} allowed")
    n, exact = step_count(t1 - t0, h)
    if n < 1 or not exact:
        raise CosimError(f"{step_from} {h!r} s does not divide the run from {t0!r} s to {t1!r} s "
                         f"({n_real:.6g} steps); choose a step that does, e.g. "
                         f"{(t1 - t0) / max(1, math.ceil(n_real))!r} s")
    return Experiment(t0, t1, h, int(n))
