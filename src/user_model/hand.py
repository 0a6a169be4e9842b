"""The user's hand: where it wants to be (hand goal) and the arm impedance to the handle.

Body frame: ``a`` along the heading (ahead), ``b`` to the left.  The hand goal
is ``x_head + R(psi) (a, b)`` with ``a = hand_reach + fore-aft wander`` and
``b = hand_lateral + lateral wander`` (Sec. III.D: "the user walks forward
while keeping his hand in front of the body"; S2 holds it to the wall side).
"""
from __future__ import annotations

import math
from typing import Tuple

_sin, _cos = math.sin, math.cos


class HandGoal:
    """Hand goal and its velocity from the walk state.

    Parameters
    ----------
    reach : float
        Distance ahead of the body centre, m.
    lateral : float
        Offset to the left, m.
    lat_amp, lat_freq : float
        Lateral wander amplitude (m) and frequency (Hz).
    fa_amp, fa_freq : float
        Fore-aft wander amplitude (m) and frequency (Hz).

    Notes
    -----
    The wander is ``amp sin(2 pi f t)``: zero at ``t = 0``, so the hand goal at
    the start is exactly ``reach`` ahead and ``lateral`` left of the head.
    """

    def __init__(self, reach, lateral, lat_amp, lat_freq, fa_amp, fa_freq):
        self.reach, self.lateral = float(reach), float(lateral)
        self.lat_amp, self.w_lat = float(lat_amp), 2.0 * math.pi * float(lat_freq)
        self.fa_amp, self.w_fa = float(fa_amp), 2.0 * math.pi * float(fa_freq)

    def at(self, t: float, x: float, y: float, psi: float, v: float,
           psi_dot: float) -> Tuple[float, float, float, float]:
        """Hand goal position and velocity.

        Parameters
        ----------
        t : float
            Time, s (drives the wander).
        x, y : float
            Head position, m.
        psi : float
            Heading, rad.
        v : float
            Walking speed along the heading, m/s.
        psi_dot : float
            Heading rate, rad/s (``v`` times the path curvature).

        Returns
        -------
        gx, gy, gvx, gvy : float
            Hand goal position (m) and velocity (m/s), floor frame.
        """
        sin, cos = _sin, _cos
        c, s = cos(psi), sin(psi)
        a, b = self.reach, self.lateral
        da = db = 0.0
        amp = self.fa_amp
        if amp != 0.0:
            ph = self.w_fa * t
            a += amp * sin(ph)
            da = amp * self.w_fa * cos(ph)
        amp = self.lat_amp
        if amp != 0.0:
            ph = self.w_lat * t
            b += amp * sin(ph)
            db = amp * self.w_lat * cos(ph)
        gx = x + a * c - b * s
        gy = y + a * s + b * c
        # d/dt [p + R(psi)(a, b)] = v t_hat + psi_dot R(psi)(-b, a) + R(psi)(da, db)
        gvx = v * c - psi_dot * (a * s + b * c) + da * c - db * s
        gvy = v * s + psi_dot * (a * c - b * s) + da * s + db * c
        return gx, gy, gvx, gvy


def arm_force(gx: float, gy: float, gvx: float, gvy: float, ex: float, ey: float,
              evx: float, evy: float, K: float, D: float, F_max: float) -> Tuple[float, float]:
    """Force the hand applies to the handle through the arm impedance.

    Parameters
    ----------
    gx, gy, gvx, gvy : float
        Hand goal position (m) and velocity (m/s).
    ex, ey, evx, evy : float
        Handle (end-effector) position (m) and velocity (m/s).
    K : float
        Arm stiffness, N/m.
    D : float
        Arm damping, N s/m.
    F_max : float
        Saturation of the force magnitude, N (direction kept).

    Returns
    -------
    fx, fy : float
        ``F_U = K (x_goal - x_E) + D (v_goal - v_E)``, saturated, N.

    Notes
    -----
    The plant's force sensor reads ``F_H = -F_U`` (design assumption A1 on
    eq. 1: ``F_H`` is the force of the handle on the hand).
    """
    fx = K * (gx - ex) + D * (gvx - evx)
    fy = K * (gy - ey) + D * (gvy - evy)
    n = math.hypot(fx, fy)
    if n > F_max:
        if n > 0.0:
            f = F_max / n
            fx *= f
            fy *= f
    return fx, fy
