"""Fusion of the measured head position with the virtual head (method 3, paper Sec. III.D).

The paper only says that the virtual head "can easily be merged with the
actual position of the user"; this module is our design of that merge, a
gated complementary filter whose process model is the hand motion:

* **Predict** from the hand motion.  While measurements are recent
  (age < ``t_hold``) the head is assumed to keep its distance from the hand,
  dragged (or pushed) by it like on a rigid rod: ``h = D + |h - D_old|
  unit(h - D)``.  The offset thus turns with the walking direction, which a
  pure translation ``h += dD`` would not do on a curve.  After a dropout longer than ``t_hold`` the estimate
  becomes a virtual head: it is dragged by the hand on the ``L_head`` rope and
  pushed by the ``r_safety`` region (:func:`controller.rope.virtual_head_step`),
  so that it turns with the walking direction like method 2.
* **Gate**: a valid measurement ``z`` is accepted only when
  ``|z - h_pred| <= gate``; ~1 m tracker outliers are thereby discarded.
* **Correct**: ``h = h_pred + k (z - h_pred)``, ``k = dt / (tau + dt)``, a
  first-order low-pass of time constant ``tau`` on the innovation, which
  averages Gaussian tracker noise down by about ``sqrt(dt / (2 tau))``.
* **Re-acquire**: if valid measurements keep falling outside the gate for
  ``t_reacq`` seconds while agreeing with each other (a candidate track that
  is itself predicted with ``dD`` and gated), the estimate jumps to the
  candidate.  This recovers from a virtual head that drifted away from the
  real one during a long dropout (user walked backwards, arm not in front).
"""
from __future__ import annotations

import math

from .rope import virtual_head_step


class HeadFusion:
    """Gated complementary filter of the head position (method 3).

    Parameters
    ----------
    hx0, hy0 : float
        Initial head estimate, m.
    dx0, dy0 : float
        Initial hand position, m.
    gate : float
        Gate radius around the prediction, m.
    tau : float
        Time constant of the measurement correction, s (> 0).
    t_hold : float
        Measurement age after which the prediction switches from "keep the
        offset to the hand" to the virtual-head rope, s.
    t_reacq : float
        Time of consistent out-of-gate measurements after which the estimate
        is re-initialised on them, s.
    length : float
        Rope length hand -> virtual head, m (paper: 0.5 m).
    r_safety : float
        Safety radius around the virtual head, m (paper: 0.3 m).

    Notes
    -----
    Paper Sec. III.D (merging the virtual and the measured head).  Plain
    floats only: one :meth:`update` per simulation step.
    """

    __slots__ = ("hx", "hy", "dx", "dy", "gate", "tau", "t_hold", "t_reacq", "length",
                 "r_safety", "age", "cand", "cand_time", "cand_stale", "cx", "cy", "accepted",
                 "virtual")

    def __init__(self, hx0, hy0, dx0, dy0, gate, tau, t_hold, t_reacq, length, r_safety):
        self.hx, self.hy = float(hx0), float(hy0)
        self.dx, self.dy = float(dx0), float(dy0)
        self.gate, self.tau = float(gate), float(tau)
        self.t_hold, self.t_reacq = float(t_hold), float(t_reacq)
        self.length, self.r_safety = float(length), float(r_safety)
        self.age = 0.0            # time since the last accepted measurement, s
        self.cand = False         # a candidate track of rejected measurements exists
        self.cand_time = 0.0      # support time of the candidate, s
        self.cand_stale = 0.0     # time since the candidate was last supported, s
        self.cx, self.cy = self.hx, self.hy
        self.accepted = False
        self.virtual = False

    def update(self, dx, dy, zx, zy, valid, dt):
        """Advance the estimate by one step.

        Parameters
        ----------
        dx, dy : float
            Hand (end-effector) position at the end of the step, m.
        zx, zy : float
            Measured head position, m.
        valid : bool
            Tracker validity flag; False means no measurement (dropout).
        dt : float
            Step size, s.

        Returns
        -------
        sx, sy : float
            Rigid shift applied by the virtual head's safety region in this
            step (to be applied to the tail too), m.

        Notes
        -----
        Sec. III.D.  After the call, ``hx, hy`` is the fused head, ``accepted``
        tells whether the measurement was used and ``virtual`` whether the
        rope model was the prediction.
        """
        ddx, ddy = dx - self.dx, dy - self.dy
        sx = sy = 0.0
        self.virtual = self.age >= self.t_hold
        if self.virtual:
            self.hx, self.hy, sx, sy = virtual_head_step(
                self.hx, self.hy, self.dx, self.dy, dx, dy, self.length, self.r_safety)
        else:
            # keep the current hand-head distance: the head is dragged (or pushed) by the
            # hand on a rigid rod, so the offset turns with the walking direction
            vx, vy = self.hx - self.dx, self.hy - self.dy
            d_old = math.sqrt(vx * vx + vy * vy)
            wx, wy = self.hx - dx, self.hy - dy
            d_new = math.sqrt(wx * wx + wy * wy)
            if d_new > 1e-9:
                self.hx, self.hy = dx + wx * d_old / d_new, dy + wy * d_old / d_new
            else:
                self.hx += ddx
                self.hy += ddy
        self.dx, self.dy = dx, dy
        self.accepted = False
        if self.cand:
            self.cx += ddx
            self.cy += ddy
        if valid:
            ex, ey = zx - self.hx, zy - self.hy
            g2 = self.gate * self.gate
            k = dt / (self.tau + dt)
            if ex * ex + ey * ey <= g2:
                self.hx += k * ex
                self.hy += k * ey
                self.accepted = True
                self.cand = False
            else:
                # candidate track of the rejected measurements: isolated outliers in
                # random directions do not support it, a real offset does.
                cex, cey = zx - self.cx, zy - self.cy
                if self.cand and cex * cex + cey * cey <= g2:
                    self.cx += k * cex
                    self.cy += k * cey
                    self.cand_time += dt
                    self.cand_stale = 0.0
                else:
                    self.cand_stale += dt
                    if (not self.cand) or self.cand_stale > 0.5 * self.t_reacq:
                        self.cand = True
                        self.cx, self.cy = zx, zy
                        self.cand_time = dt
                        self.cand_stale = 0.0
                if self.cand_time >= self.t_reacq:
                    self.hx, self.hy = self.cx, self.cy
                    self.accepted = True
                    self.cand = False
        elif self.cand:
            self.cand_stale += dt
        if self.accepted:
            self.age = 0.0
        else:
            self.age += dt
        return sx, sy

    def error_to(self, x, y):
        """Distance of the estimate from a point (e.g. the true head), m."""
        return math.hypot(self.hx - x, self.hy - y)
