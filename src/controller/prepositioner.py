"""PPU prepositioner: reference position of the gantry and its PD force command.

Paper Secs. III.A-D and IV.B.  The PPU reference lies at distance ``r_opt``
from the end-effector (eqs. 2-3); its direction comes from the head angle
``kappa`` of a virtual tail rope (eqs. 5-9), with one of four methods:

0. maximum distance: rope length 0, ``kappa = pi``, measured head;
1. 5 m tail rope behind the measured head;
2. virtual head on a 0.5 m rope from the hand, with a 0.3 m safety region,
   and the tail rope on the virtual head (no head measurement at all);
3. measured and virtual head fused by a gated complementary filter
   (:class:`controller.head_fusion.HeadFusion`).

The reference is clipped to the PPU box, rate limited, and a high-gain PD
turns it into the PPU force command.  See ``docs/prepositioner.md``.
"""
from __future__ import annotations

import math

from interface import Component, ParameterError

from . import rope
from .head_fusion import HeadFusion
from .prepositioner_signals import SIGNALS

_PI = math.pi


class Prepositioner(Component):
    """Prepositioning of the PPU (paper Secs. III.C-D, eqs. 2-9) with a PD position loop.

    Parameters
    ----------
    **params
        Any parameter of :data:`controller.prepositioner_signals.SIGNALS`.

    Notes
    -----
    Step order (all from the inputs held during the step, outputs at t+dt):
    head (measured / virtual / fused) -> tail rope pull (eq. 7) -> kappa bound
    on the rope state -> lambda (start-up blend) -> direction (eq. 3 with
    lambda = kappa) -> box clip -> rate limit -> PD.
    """

    SIGNALS = SIGNALS

    # ------------------------------------------------------------------ checks
    def validate(self) -> None:
        """Refuse inconsistent parameter combinations (raises ParameterError)."""
        r_i, r_e = abs(self.l2 - self.l1), self.l1 + self.l2
        if not (r_i < self.r_opt < r_e):
            raise ParameterError("r_opt", self.r_opt,
                                 f"must lie strictly inside the manipulator workspace "
                                 f"(r_i, r_e) = ({r_i:.3f}, {r_e:.3f}) m")
        if self.method not in (0, 1, 2, 3):
            raise ParameterError("method", self.method, "unknown method; use 0, 1, 2 or 3")
        if self.method in (1, 2, 3) and not self.L_tail > 0.0:
            raise ParameterError("L_tail", self.L_tail,
                                 f"the tail rope must be longer than 0 for method {self.method}")
        if self.method in (2, 3):
            if not self.L_head > 0.0:
                raise ParameterError("L_head", self.L_head,
                                     f"the head rope must be longer than 0 for method {self.method}")
            if not self.r_safety > 0.0:
                raise ParameterError("r_safety", self.r_safety,
                                     f"the safety radius must be positive for method {self.method}")
            if not self.r_safety < self.L_head:
                raise ParameterError("r_safety, L_head", (self.r_safety, self.L_head),
                                     "the safety radius must be smaller than the head rope")
        if not (self.kappa_min < _PI < self.kappa_max):
            raise ParameterError("kappa_min, kappa_max", (self.kappa_min, self.kappa_max),
                                 "the kappa bounds must contain pi (walking straight)")
        m = self.box_margin
        for lo_name, hi_name in (("x_L_min", "x_L_max"), ("y_L_min", "y_L_max")):
            lo, hi = getattr(self, lo_name), getattr(self, hi_name)
            if not hi - lo > 2.0 * m:
                raise ParameterError(f"{lo_name}, {hi_name}", (lo, hi),
                                     f"the PPU box must be wider than twice box_margin = {m}")
        if not (self.x_L_min + m <= self.x_L0_x <= self.x_L_max - m
                and self.y_L_min + m <= self.x_L0_y <= self.y_L_max - m):
            raise ParameterError("x_L0_x, x_L0_y", (self.x_L0_x, self.x_L0_y),
                                 "the initial PPU position must lie inside the box (minus margin)")
        if math.hypot(self.x_L0_x - self.x_E0_x, self.x_L0_y - self.x_E0_y) < 1e-6:
            raise ParameterError("x_L0, x_E0", (self.x_L0_x, self.x_L0_y),
                                 "initial PPU and end-effector positions must differ "
                                 "(they define the initial forward direction)")
        if self.method != 2 and math.hypot(self.x_head0_x - self.x_E0_x,
                                           self.x_head0_y - self.x_E0_y) < 1e-6:
            raise ParameterError("x_head0", (self.x_head0_x, self.x_head0_y),
                                 "the initial head guess must differ from x_E0")

    # ------------------------------------------------------------------ state
    def initialize(self) -> None:
        """Build the rope state from the initial positions and set the t=0 outputs."""
        dx, dy = self.x_E0_x, self.x_E0_y
        fx, fy = self.x_L0_x - dx, self.x_L0_y - dy
        n = math.hypot(fx, fy)
        fwd_x, fwd_y = fx / n, fy / n                 # initial facing direction
        self._dx, self._dy = dx, dy                   # last hand position
        if self.method == 2:
            hx, hy = dx - self.L_head * fwd_x, dy - self.L_head * fwd_y
        else:
            hx, hy = self.x_head0_x, self.x_head0_y
        self._hx, self._hy = hx, hy
        self._fusion = None
        if self.method == 3:
            self._fusion = HeadFusion(hx, hy, dx, dy, self.gate, self.tau_fusion, self.t_hold,
                                      self.t_reacq, self.L_head, self.r_safety)
        # tail: at the head (slack start) or taut straight behind the head
        self._released = self.startup != 2
        self._sx0 = self._sy0 = None                  # head position at the first step
        if self.method == 0 or self.startup == 1:
            self._tx, self._ty = hx, hy
        else:
            ux, uy = dx - hx, dy - hy
            m = math.hypot(ux, uy)
            self._tx, self._ty = hx - self.L_tail * ux / m, hy - self.L_tail * uy / m
        # last valid direction hand -> head (fallback when they coincide)
        bx, by = hx - dx, hy - dy
        m = math.hypot(bx, by)
        self._bx, self._by = (bx / m, by / m) if m > rope.EPS_DIST else (-fwd_x, -fwd_y)
        self._psi = None                               # direction-rate-limit state
        self._rx, self._ry = self.x_L0_x, self.x_L0_y  # reference state (rate limited)
        self._vx = self._vy = 0.0
        self._lo_x, self._hi_x = self.x_L_min + self.box_margin, self.x_L_max - self.box_margin
        self._lo_y, self._hi_y = self.y_L_min + self.box_margin, self.y_L_max - self.box_margin
        self.head_accepted = False
        self._update_geometry()
        self._sx0 = None                               # t = 0 used the initial guess only
        if self.omega_ref_max > 0.0:
            self._psi = self._psi_target
        # t = 0 from parameters only: the PPU is at rest at x_L0, the reference there too
        self.ref_clipped = False
        self.x_L_ref_x, self.x_L_ref_y = self._rx, self._ry
        self.v_L_ref_x = self.v_L_ref_y = 0.0
        self.F_L_cmd_x = self.F_L_cmd_y = 0.0
        self.x_tail_x, self.x_tail_y = self._tx, self._ty
        self.x_head_est_x, self.x_head_est_y = self._hx, self._hy

    # ------------------------------------------------------------------ step
    def step(self, t: float, dt: float) -> None:
        """Advance ropes and reference from t to t+dt with the held inputs."""
        dx, dy = self.x_E_x, self.x_E_y
        method = self.method
        sx = sy = 0.0
        if method == 2:
            self._hx, self._hy, sx, sy = rope.virtual_head_step(
                self._hx, self._hy, self._dx, self._dy, dx, dy, self.L_head, self.r_safety)
            self.head_accepted = False
        elif method == 3:
            f = self._fusion
            sx, sy = f.update(dx, dy, self.x_head_meas_x, self.x_head_meas_y,
                              bool(self.head_valid), dt)
            self._hx, self._hy = f.hx, f.hy
            self.head_accepted = f.accepted
        else:
            if self.head_valid:
                zx, zy = self.x_head_meas_x, self.x_head_meas_y
                if self.tau_head_meas > 0.0:
                    k = dt / (self.tau_head_meas + dt)
                    self._hx += k * (zx - self._hx)
                    self._hy += k * (zy - self._hy)
                else:
                    self._hx, self._hy = zx, zy
                self.head_accepted = True
            else:
                # dropout: keep the last offset between head and hand
                self._hx += dx - self._dx
                self._hy += dy - self._dy
                self.head_accepted = False
        self._tx += sx
        self._ty += sy
        self._dx, self._dy = dx, dy
        self._update_geometry()

        # direction rate limit (optional)
        ux, uy = self._ux, self._uy
        if self.omega_ref_max > 0.0:
            dpsi = self._psi_target - self._psi
            dpsi = (dpsi + _PI) % (2.0 * _PI) - _PI
            lim = self.omega_ref_max * dt
            dpsi = lim if dpsi > lim else (-lim if dpsi < -lim else dpsi)
            self._psi += dpsi
            ux, uy = math.cos(self._psi), math.sin(self._psi)
        tx, ty = dx + self.r_opt * ux, dy + self.r_opt * uy
        cx = self._lo_x if tx < self._lo_x else (self._hi_x if tx > self._hi_x else tx)
        cy = self._lo_y if ty < self._lo_y else (self._hi_y if ty > self._hi_y else ty)
        self.ref_clipped = (cx != tx) or (cy != ty)
        # rate limit of the reference
        ex, ey = cx - self._rx, cy - self._ry
        n = math.sqrt(ex * ex + ey * ey)
        lim = self.v_L_ref_max * dt
        if n > lim:
            ex, ey = ex * lim / n, ey * lim / n
        self._rx += ex
        self._ry += ey
        k = dt / (self.tau_v_ref + dt)
        self._vx += k * (ex / dt - self._vx)
        self._vy += k * (ey / dt - self._vy)
        self._set_outputs(self._rx, self._ry, self._vx, self._vy)

    # ------------------------------------------------------------------ helpers
    def _update_geometry(self) -> None:
        """Tail rope pull, kappa bound, lambda and the unit direction hand -> PPU."""
        hx, hy, dx, dy = self._hx, self._hy, self._dx, self._dy
        bx, by = hx - dx, hy - dy
        m = math.sqrt(bx * bx + by * by)
        if m > rope.EPS_DIST:
            self._bx, self._by = bx / m, by / m
        if self.method == 0:
            self._tx, self._ty = hx, hy
            kappa, lam, slack, bounded = _PI, _PI, False, False
        else:
            if not self._released:
                # start-up 2: the tail is held straight behind the head (kappa = pi) until
                # the head has moved s_release from where it was at the first step
                if self._sx0 is None:
                    self._sx0, self._sy0 = hx, hy
                elif math.hypot(hx - self._sx0, hy - self._sy0) >= self.s_release:
                    self._released = True
                if not self._released:
                    self._tx, self._ty = rope.place_tail(hx, hy, dx, dy, _PI, self.L_tail)
            self._tx, self._ty, taut = rope.pull(hx, hy, self._tx, self._ty, self.L_tail)
            self._tx, self._ty, kappa, bounded = rope.bound_tail(
                hx, hy, dx, dy, self._tx, self._ty, self.kappa_min, self.kappa_max)
            dist = math.hypot(self._tx - hx, self._ty - hy)
            slack = dist < self.L_tail * (1.0 - 1e-9)
            if self.startup == 1:
                w = rope.startup_weight(dist, self.L_blend)
                lam = _PI + w * (kappa - _PI)
            else:
                lam = kappa
        self.kappa, self.lambda_hand = kappa, lam
        self.rope_slack, self.kappa_bounded = slack, bounded
        # unit(D->E) turned counter-clockwise by lambda (inside the curve)
        c, s = math.cos(lam), math.sin(lam)
        self._ux = c * self._bx - s * self._by
        self._uy = s * self._bx + c * self._by
        self._psi_target = math.atan2(self._uy, self._ux)

    def _set_outputs(self, rx, ry, vx, vy) -> None:
        self.x_L_ref_x, self.x_L_ref_y = rx, ry
        self.v_L_ref_x, self.v_L_ref_y = vx, vy
        fmax = self.F_L_max
        fx = self.Kp_L * (rx - self.x_L_x) + self.Kd_L * (vx - self.v_L_x)
        fy = self.Kp_L * (ry - self.x_L_y) + self.Kd_L * (vy - self.v_L_y)
        self.F_L_cmd_x = fmax if fx > fmax else (-fmax if fx < -fmax else fx)
        self.F_L_cmd_y = fmax if fy > fmax else (-fmax if fy < -fmax else fy)
        self.x_tail_x, self.x_tail_y = self._tx, self._ty
        self.x_head_est_x, self.x_head_est_y = self._hx, self._hy
