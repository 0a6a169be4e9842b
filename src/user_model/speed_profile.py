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


class LegProfile:
    """A walk in legs, each from standstill to standstill: stop-and-go and slow tight turns.

    Parameters
    ----------
    legs : sequence of (float, float, float)
        ``(length, v_walk, t_stand)`` per leg: distance (m), cruise speed (m/s), time standing
        before the leg (s).  Each leg is a :class:`SpeedProfile` with ramps of ``t_acc``.
    t_acc : float
        Ramp duration of every leg, s.

    Notes
    -----
    ``s(t) = S_i + s_i(t - T_i)`` on leg ``i`` with ``S_i`` the length of the legs before it and
    ``T_i`` the time the earlier legs end; the user stands still between legs, so speed and
    acceleration stay continuous.  Evaluated at non-decreasing ``t`` the cursor makes it O(1).
    """

    def __init__(self, legs, t_acc: float):
        self.legs, self.T, self.S = [], [], []
        T = S = 0.0
        for length, v, stand in legs:
            p = SpeedProfile(length, v, t_acc, stand)
            self.legs.append(p)
            self.T.append(T)
            self.S.append(S)
            T += p.t_end
            S += p.length
        self.length = S
        self.t_end = T
        self.v_peak = max(p.v_peak for p in self.legs)
        self._i = 0

    def at(self, t: float) -> Tuple[float, float]:
        """Distance walked and speed at time ``t`` (see :meth:`SpeedProfile.at`)."""
        i, T, n = self._i, self.T, len(self.legs) - 1
        if t < T[i]:
            while i > 0 and t < T[i]:
                i -= 1
        else:
            while i < n and t >= T[i] + self.legs[i].t_end:
                i += 1
        self._i = i
        s, v = self.legs[i].at(t - T[i])
        return self.S[i] + s, v

    def done(self, t: float) -> bool:
        """True once the walk has ended at time ``t``."""
        return t >= self.t_end


def walk_legs(segments, v_walk: float, t_stand0: float, psi_dot_max: float = 0.0,
              stop_every: float = 0.0, stop_for: float = 0.0):
    """Split a path into legs: tight turns walked slowly, stops every ``stop_every`` metres.

    Parameters
    ----------
    segments : sequence of :class:`user_model.paths.Segment`
        The path, with its curvature ``k`` per segment.
    v_walk : float
        Cruise speed, m/s.
    t_stand0 : float
        Standing time before the first leg, s.
    psi_dot_max : float
        Largest heading rate the user turns with, rad/s (0 = no limit).  An arc on which
        ``v_walk |k|`` exceeds it is its own leg at ``psi_dot_max / |k|``: the user stops
        before a tight turn, turns (almost) on the spot and walks off again.
    stop_every : float
        Distance between stops of a stop-and-go walk, m (0 = no stops): a run at ``v_walk``
        is cut into ``max(1, round(L / stop_every))`` equal legs.
    stop_for : float
        Standing time at each stop-and-go stop, s.

    Returns
    -------
    list of (length, v, t_stand)
        Legs for :class:`LegProfile`.
    """
    runs = []   # [length, v]
    for seg in segments:
        if seg.length <= 1e-9:       # a corner's zero-length straight: part of the neighbour
            if runs:
                runs[-1][0] += seg.length
            continue
        v = v_walk
        if psi_dot_max > 0.0 and seg.k != 0.0 and v_walk * abs(seg.k) > psi_dot_max:
            v = psi_dot_max / abs(seg.k)
        if runs and runs[-1][1] == v:
            runs[-1][0] += seg.length
        else:
            runs.append([seg.length, v])
    legs = []
    for length, v in runs:
        stand = t_stand0 if not legs else 0.0
        if stop_every > 0.0 and v == v_walk:
            n = max(1, int(round(length / stop_every)))
            for j in range(n):
                legs.append((length / n, v, stand if j == 0 else stop_for))
        else:
            legs.append((length, v, stand))
    return legs
