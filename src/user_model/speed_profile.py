"""Walking speed over time: stand, raised-cosine ramp up, cruise, ramp down, stand.

The distance walked is the exact integral of the speed, so ``s(t)`` does not
depend on the step size and reaches the path length exactly when the walk
ends.
"""
from __future__ import annotations

import math
from typing import Tuple


class SpeedProfile:
    """Speed ``v(t)`` and distance ``s(t)`` of a walk of given length.

    Parameters
    ----------
    length : float
        Distance to walk, m.
    v_walk : float
        Cruise speed, m/s (0: the user stands for ever).
    t_acc : float
        Duration of each raised-cosine ramp, s (0: speed steps).
    t_stand0 : float
        Standing time before walking off, s.

    Notes
    -----
    Ramp up ``v = v_peak (1 - cos(pi u / t_acc)) / 2`` for ``0 <= u <= t_acc``
    (``u`` = time since walking off), which covers ``v_peak t_acc / 2``; the
    ramp down mirrors it so that the walk stops exactly at ``length``.  When
    the path is shorter than ``v_walk t_acc`` (no room to cruise) the peak is
    lowered to ``v_peak = length / t_acc`` (assumption U4).  Speed and
    acceleration are continuous; the jerk is bounded.
    """

    def __init__(self, length: float, v_walk: float, t_acc: float, t_stand0: float):
        self.length = float(length)
        self.t0 = float(t_stand0)
        self.t_acc = float(t_acc)
        if v_walk <= 0.0 or self.length <= 0.0:
            self.v_peak = 0.0
            self.t_cruise = 0.0
            self.t_end = math.inf
            return
        v = float(v_walk)
        if self.t_acc > 0.0 and v * self.t_acc > self.length:
            v = self.length / self.t_acc
        self.v_peak = v
        self.t_cruise = (self.length - v * self.t_acc) / v
        if self.t_cruise < 0.0:
            self.t_cruise = 0.0
        #: time at which the walk ends (user stands at the path end)
        self.t_end = self.t0 + 2.0 * self.t_acc + self.t_cruise

    def _up(self, u: float) -> Tuple[float, float]:
        """Distance and speed ``u`` seconds into the ramp up (0 <= u <= t_acc)."""
        ta, vp = self.t_acc, self.v_peak
        if ta <= 0.0:
            return 0.0, 0.0
        a = math.pi * u / ta
        return 0.5 * vp * (u - ta / math.pi * math.sin(a)), 0.5 * vp * (1.0 - math.cos(a))

    def at(self, t: float) -> Tuple[float, float]:
        """Distance walked and speed at time ``t``.

        Parameters
        ----------
        t : float
            Time since the start of the simulation, s.

        Returns
        -------
        s : float
            Distance walked, m, in [0, length].
        v : float
            Walking speed, m/s.
        """
        vp = self.v_peak
        if vp == 0.0 or t <= self.t0:
            return 0.0, 0.0
        if t >= self.t_end:
            return self.length, 0.0
        u = t - self.t0
        ta = self.t_acc
        if u < ta:
            return self._up(u)
        u -= ta
        if u < self.t_cruise:
            return 0.5 * vp * ta + vp * u, vp
        s_down, v_down = self._up(self.t_end - t)
        return self.length - s_down, v_down

    def done(self, t: float) -> bool:
        """True once the walk has ended at time ``t``."""
        return t >= self.t_end
