"""PPU prepositioner: reference position of the gantry and its PD force command.

Paper Secs. III.A-D and IV.B.  The PPU reference lies at distance ``r_opt``
from the end-effector (eqs. 2-3); its direction comes from the head angle
``kappa`` of a virtual tail rope (eqs. 5-9), with one of four methods:

0. maximum distance: rope length 0, ``kappa = pi``, measured head;
1. 5 m tail rope behind the measured head;
2. virtual head on a 0.5 m rope from the hand, with a 0.3 m safety region,
   and the tail rope on the virtual head (no head measurement at all);
3. measured and virtual head fused by a gated complementary filter
   (:class:`controller.head_fusion.HeadFusion`);
4. constrained predictive (not in the paper): the fused head of method 3 and
   the PPU direction with margins to the box, the body and the annulus around
   the predicted hand (:class:`controller.constrained.ConstrainedPlanner`).

The reference is clipped to the PPU box, rate limited, and a high-gain PD
turns it into the PPU force command.  See ``docs/prepositioner.md``.
"""
from __future__ import annotations

import math

from interface import Component, ParameterError

from . import rope
from .constrained import ConstrainedPlanner
from .head_fusion import HeadFusion
from .prepositioner_signals import SIGNALS, Method, Startup

_PI = math.pi
_EPS = rope.EPS_DIST
_sqrt, _hypot, _atan2, _cos, _sin = math.sqrt, math.hypot, math.atan2, math.cos, math.sin
_virtual_head_step = rope.virtual_head_step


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
        if self.method not in set(Method):
            raise ParameterError("method", self.method, f"unknown method; use {Method.listing()}")
        if self.method in (Method.ROPE, Method.VIRTUAL, Method.FUSED) and not self.L_tail > 0.0:
            raise ParameterError("L_tail", self.L_tail,
                                 f"the tail rope must be longer than 0 for method {self.method}")
        if self.method in (Method.VIRTUAL, Method.FUSED, Method.CONSTRAINED):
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
        if self.method != Method.VIRTUAL and math.hypot(self.x_head0_x - self.x_E0_x,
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
        if self.method == Method.VIRTUAL:
            hx, hy = dx - self.L_head * fwd_x, dy - self.L_head * fwd_y
        else:
            hx, hy = self.x_head0_x, self.x_head0_y
        self._hx, self._hy = hx, hy
        self._fusion = None
        if self.method in (Method.FUSED, Method.CONSTRAINED):
            self._fusion = HeadFusion(hx, hy, dx, dy, self.gate, self.tau_fusion, self.t_hold,
                                      self.t_reacq, self.L_head, self.r_safety)
        # tail: at the head (slack start) or taut straight behind the head
        self._released = self.startup != Startup.HELD
        self._sx0 = self._sy0 = None                  # head position at the first step
        if self.method == Method.MAXDIST or self.startup == Startup.SLACK:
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
        self._aux = self._auy = 0.0                        # reference velocity (acceleration limited)
        # method 4 never commands the PPU onto its end stops: clip at least clip_margin inside
        bm = max(self.box_margin, self.clip_margin) if self.method == Method.CONSTRAINED else self.box_margin
        self._lo_x, self._hi_x = self.x_L_min + bm, self.x_L_max - bm
        self._lo_y, self._hi_y = self.y_L_min + bm, self.y_L_max - bm
        self._slack_length = self.L_tail * (1.0 - 1e-9)
        self._track_psi = self.omega_ref_max > 0.0     # only the rate limit needs psi_target
        self._k_dt = None                              # low-pass gain of the last dt
        self._k_v = 0.0
        self.head_accepted = False
        self._planner = None
        if self.method == Method.CONSTRAINED:
            # facing: from the head to the hand (the hand is held in front of the body)
            m = math.hypot(dx - hx, dy - hy)
            ffx, ffy = ((dx - hx) / m, (dy - hy) / m) if m > 1e-6 else (fwd_x, fwd_y)
            self._planner = ConstrainedPlanner(
                hx, hy, dx, dy, ffx, ffy, math.atan2(fy, fx),
                (self.x_L_min, self.x_L_max, self.y_L_min, self.y_L_max), self)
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
        if method == Method.VIRTUAL:
            self._hx, self._hy, sx, sy = _virtual_head_step(
                self._hx, self._hy, self._dx, self._dy, dx, dy, self.L_head, self.r_safety)
            self.head_accepted = False
        elif method >= Method.FUSED:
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
        if method == Method.CONSTRAINED:
            self._step_constrained(t, dt)
            return
        ux, uy = self._update_geometry()

        # direction rate limit (optional)
        if self.omega_ref_max > 0.0:
            dpsi = self._psi_target - self._psi
            dpsi = (dpsi + _PI) % (2.0 * _PI) - _PI
            lim = self.omega_ref_max * dt
            dpsi = lim if dpsi > lim else (-lim if dpsi < -lim else dpsi)
            self._psi += dpsi
            ux, uy = _cos(self._psi), _sin(self._psi)
        r_opt = self.r_opt
        self._track(dx + r_opt * ux, dy + r_opt * uy, dt)

    def _accel_limited(self, ex, ey, n, a, dt, v_max):
        """The reference's step towards the clipped target ``e = (ex, ey)`` (distance ``n``) with
        speed (``v_max``) and acceleration (``a``) limited.

        The wanted velocity points at the target with speed
        ``min(v_max, a dt (sqrt(1/4 + 2 n / (a dt^2)) - 1/2), n / dt)``: braking in time, the
        discrete form of ``sqrt(2 a n)`` (the speed ``m a dt`` from which steps of ``k a dt^2``,
        ``k = m .. 1``, cover ``n``); the reference velocity ``u`` moves towards it by at most
        ``a dt``, and the step is ``u dt``.
        """
        s = v_max
        adt = a * dt
        b = adt * (_sqrt(0.25 + 2.0 * n / (adt * dt)) - 0.5)
        if b < s:
            s = b
        if n < s * dt:
            s = n / dt
        wx, wy = (ex * s / n, ey * s / n) if n > 0.0 else (0.0, 0.0)
        ux, uy = self._aux, self._auy
        gx, gy = wx - ux, wy - uy
        g = _sqrt(gx * gx + gy * gy)
        lim = a * dt
        if g > lim:
            gx, gy = gx * lim / g, gy * lim / g
        ux += gx
        uy += gy
        self._aux, self._auy = ux, uy
        return ux * dt, uy * dt

    def _track(self, tx, ty, dt, a_max=0.0, v_max=None):
        """Box clip, rate limit (``v_max``, default ``v_L_ref_max``; with acceleration limit ``a_max`` if
        positive), velocity low-pass and PD of the target ``(tx, ty)``; sets the outputs."""
        lo, hi = self._lo_x, self._hi_x
        cx = lo if tx < lo else (hi if tx > hi else tx)
        lo, hi = self._lo_y, self._hi_y
        cy = lo if ty < lo else (hi if ty > hi else ty)
        self.ref_clipped = (cx != tx) or (cy != ty)
        # rate limit of the reference
        rx, ry = self._rx, self._ry
        ex, ey = cx - rx, cy - ry
        n = _sqrt(ex * ex + ey * ey)
        v = self.v_L_ref_max if v_max is None else v_max
        if a_max > 0.0:
            ex, ey = self._accel_limited(ex, ey, n, a_max, dt, v)
        else:
            lim = v * dt
            if n > lim:
                ex, ey = ex * lim / n, ey * lim / n
        rx += ex
        ry += ey
        self._rx, self._ry = rx, ry
        if dt != self._k_dt:
            self._k_dt, self._k_v = dt, dt / (self.tau_v_ref + dt)
        k = self._k_v
        vx, vy = self._vx, self._vy
        vx += k * (ex / dt - vx)
        vy += k * (ey / dt - vy)
        self._vx, self._vy = vx, vy
        # outputs: reference, PD force command (clipped per axis), rope state
        self.x_L_ref_x, self.x_L_ref_y = rx, ry
        self.v_L_ref_x, self.v_L_ref_y = vx, vy
        fmax = self.F_L_max
        Kp, Kd = self.Kp_L, self.Kd_L
        fx = Kp * (rx - self.x_L_x) + Kd * (vx - self.v_L_x)
        fy = Kp * (ry - self.x_L_y) + Kd * (vy - self.v_L_y)
        self.F_L_cmd_x = fmax if fx > fmax else (-fmax if fx < -fmax else fx)
        self.F_L_cmd_y = fmax if fy > fmax else (-fmax if fy < -fmax else fy)
        self.x_tail_x, self.x_tail_y = self._tx, self._ty
        self.x_head_est_x, self.x_head_est_y = self._hx, self._hy

    def _step_constrained(self, t, dt):
        """Method 4: the planner's target, then the common clip, rate limit and PD."""
        pl = self._planner
        dx, dy, hx, hy = self._dx, self._dy, self._hx, self._hy
        tx, ty = pl.step(dx, dy, self.v_E_x, self.v_E_y, hx, hy, dt)
        # outputs of the rope state: the heading rope's end as tail, lambda as kappa
        bx, by = hx - dx, hy - dy
        lam = (pl.phi - _atan2(by, bx)) % rope.TWO_PI
        self.kappa = self.lambda_hand = lam
        self._tx, self._ty = pl.fx, pl.fy
        self.rope_slack = False
        self.kappa_bounded = not pl.feasible
        if pl.edge_fast:
            # towards a box edge and beyond it, fast: the raised limits of the reference (C12)
            self._track(tx, ty, dt, pl.a_L_ref_edge, pl.v_L_ref_edge)
        else:
            # walking, the gantry's acceleration for the transients (a corner at the box edge); standing,
            # a gentler reference (the relaxed level's re-choices, C9); in between, rising with the walk
            lo = min(self.a_L_ref_max, self.a_L_ref_stand)
            self._track(tx, ty, dt, lo + (self.a_L_ref_max - lo) * pl.walk_fraction())

    # ------------------------------------------------------------------ helpers
    def _update_geometry(self):
        """Tail rope pull, kappa bound, lambda and the unit direction hand -> PPU.

        Returns
        -------
        ux, uy : float
            The unit direction hand -> PPU reference (also kept as ``_ux, _uy``).

        Notes
        -----
        :func:`controller.rope.pull` (eqs. 5-7), :func:`controller.rope.bound_tail` (with
        :func:`controller.rope.head_angle`, eq. 8 and the bound of Sec. III.D),
        :func:`controller.rope.startup_weight` and :func:`controller.rope.ppu_direction`
        (eq. 4, lambda = kappa).  Written out, they saved less than 1 us a step
        (``docs/prepositioner.md``), so they are called.
        """
        hx, hy, dx, dy = self._hx, self._hy, self._dx, self._dy
        if self.method == Method.MAXDIST:
            self._tx, self._ty = hx, hy
            kappa = lam = _PI
            slack = bounded = False
        else:
            L = self.L_tail
            if not self._released:
                # start-up 2: the tail is held straight behind the head (kappa = pi) until
                # the head has moved s_release from where it was at the first step
                if self._sx0 is None:
                    self._sx0, self._sy0 = hx, hy
                elif _hypot(hx - self._sx0, hy - self._sy0) >= self.s_release:
                    self._released = True
                if not self._released:
                    self._tx, self._ty = rope.place_tail(hx, hy, dx, dy, _PI, L)
            tx, ty, _ = rope.pull(hx, hy, self._tx, self._ty, L)
            tx, ty, kappa, bounded = rope.bound_tail(hx, hy, dx, dy, tx, ty, self.kappa_min, self.kappa_max)
            self._tx, self._ty = tx, ty
            dist = _hypot(tx - hx, ty - hy)
            slack = dist < self._slack_length
            if self.startup == Startup.SLACK:
                lam = _PI + rope.startup_weight(dist, self.L_blend) * (kappa - _PI)
            else:
                lam = kappa
        self.kappa, self.lambda_hand = kappa, lam
        self.rope_slack, self.kappa_bounded = slack, bounded
        # unit(D->E) turned counter-clockwise by lambda (inside the curve); the last valid
        # direction D->E when hand and head coincide
        ux, uy = rope.ppu_direction(dx, dy, hx, hy, lam, self._bx, self._by)
        bx, by = hx - dx, hy - dy
        m = _sqrt(bx * bx + by * by)
        if m > _EPS:
            self._bx, self._by = bx / m, by / m
        self._ux, self._uy = ux, uy
        if self._track_psi:
            self._psi_target = _atan2(uy, ux)
        return ux, uy
