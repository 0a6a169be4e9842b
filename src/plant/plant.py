"""The plant component: PPU gantry + coaxial parallel SCARA + sensors + user clearance.

Secs. II and IV.A of the paper.  See docs/plant.md for the model and its
assumptions, and :mod:`plant.signals` for the variables.
"""
from __future__ import annotations

import math

import numpy as np

from interface import Component, ParameterError
from interface import geometry as g

from . import kinematics as kin
from .capability import arm_masses_at
from interface.clearance import clearances
from .linkage import SPEED_KNEE, GantryLinkage
from .mechanics import GantryScara
from .sensors import ForceSensor
from .signals import SIGNALS

_MIN_SUBSTEPS_EPS = 1e-9
_hypot, _floor, _acos, _cos, _sin = math.hypot, math.floor, math.acos, math.cos, math.sin
_atan2, _sqrt = math.atan2, math.sqrt

#: Values of the ``arm_model`` parameter.
LUMPED, LINKAGE = 0, 1


class Plant(Component):
    """Semi-mobile haptic interface: Cartesian PPU carrying a parallel planar SCARA.

    Inputs ``F_L_cmd``, ``F_E_cmd``, ``F_U``, ``x_head``; outputs the encoder
    readings ``x_L``, ``v_L``, ``x_E``, ``v_E``, the force-sensor reading
    ``F_H = -F_U + noise``, the radius ``r``, stop and limit flags and the
    clearance between the user's body and the robot.  Parameters are listed
    in :data:`plant.signals.SIGNALS`.

    Notes
    -----
    The workspace annulus ``[l2 - l1, l1 + l2]`` (Sec. IV.A, with the sign of
    ``r_i`` corrected) and the PPU box (Sec. IV.B) are hard pymunk constraints.
    Each communication step ``dt`` is split into ``ceil(dt / dt_sub_max)``
    equal pymunk sub-steps with the inputs held.
    """

    SIGNALS = SIGNALS

    # ------------------------------------------------------------------
    def validate(self) -> None:
        """Check parameter combinations; raise :class:`interface.ParameterError`."""
        if not self.l1 < self.l2:
            raise ParameterError("l1, l2", (self.l1, self.l2),
                                 "the coaxial five-bar needs l1 < l2 (inner radius l2 - l1 > 0)")
        for name in ("m_E", "m_Lx", "m_Ly", "F_E_max", "F_L_max_x", "F_L_max_y"):
            v = getattr(self, name)
            if not v > 0.0:
                raise ParameterError(name, v, "must be positive")
        if not self.m_Lx > self.m_Ly:
            raise ParameterError("m_Lx, m_Ly", (self.m_Lx, self.m_Ly),
                                 "the x axis moves the bridge and the carriage, so m_Lx must exceed m_Ly")
        for lo, hi, size in (("x_L_min", "x_L_max", g.FLOOR_X), ("y_L_min", "y_L_max", g.FLOOR_Y)):
            a, b = getattr(self, lo), getattr(self, hi)
            if not a < b:
                raise ParameterError(f"{lo}, {hi}", (a, b), "the box needs min < max")
            if a < 0.0 or b > size:
                raise ParameterError(f"{lo}, {hi}", (a, b), f"the box must lie on the floor [0, {size}] m")
        if not (self.x_L_min <= self.x_L0_x <= self.x_L_max):
            raise ParameterError("x_L0_x", self.x_L0_x,
                                 f"initial PPU must lie in the box [{self.x_L_min}, {self.x_L_max}] m")
        if not (self.y_L_min <= self.x_L0_y <= self.y_L_max):
            raise ParameterError("x_L0_y", self.x_L0_y,
                                 f"initial PPU must lie in the box [{self.y_L_min}, {self.y_L_max}] m")
        r_i, r_e = self.l2 - self.l1, self.l1 + self.l2
        if self.arm_model == LINKAGE:
            for name in ("m_link1", "m_link2", "m_handle", "tau_max", "omega_max"):
                v = getattr(self, name)
                if not v > 0.0:
                    raise ParameterError(name, v, "must be positive for the linkage (arm_model = 1)")
            if not 2.0 * self.stop_margin < r_e - r_i:
                raise ParameterError("stop_margin", self.stop_margin, "the stops would cross")
            r_i, r_e = r_i + self.stop_margin, r_e - self.stop_margin
        r0 = math.hypot(self.x_E0_x - self.x_L0_x, self.x_E0_y - self.x_L0_y)
        if not (r_i <= r0 <= r_e):
            raise ParameterError("x_E0_x, x_E0_y", (self.x_E0_x, self.x_E0_y),
                                 f"initial |x_E0 - x_L0| = {r0:.6g} m lies outside the workspace "
                                 f"[{r_i:.6g}, {r_e:.6g}] m (the stops of arm_model {self.arm_model})")
        h = self.dt_sub_max
        for c, m, name in ((self.c_Lx, self.m_Lx, "c_Lx"), (self.c_Ly, self.m_Ly, "c_Ly"),
                           (self.c_E, self.m_E, "c_E")):
            if c * h / m > 0.5:
                raise ParameterError(name, c, f"explicit friction unstable: {name} * dt_sub_max / mass "
                                              f"= {c * h / m:.3g} > 0.5; lower dt_sub_max")
        if self.arm_model == LINKAGE:
            # the speed limit acts as an explicit damper of slope tau_max / (SPEED_KNEE omega_max)
            b = self.tau_max / (SPEED_KNEE * self.omega_max)
            inertia = self.J_motor + self.m_link1 * self.l1 ** 2 / 3.0
            if b * h / inertia > 1.0:
                raise ParameterError("tau_max, omega_max, J_motor", (self.tau_max, self.omega_max, self.J_motor),
                                     f"explicit speed limit unstable: tau_max / ({SPEED_KNEE} omega_max) * "
                                     f"dt_sub_max / (J_motor + m_link1 l1^2 / 3) = {b * h / inertia:.3g} > 1; "
                                     "lower dt_sub_max or raise omega_max")

    # ------------------------------------------------------------------
    def initialize(self) -> None:
        """Build the pymunk world and the sensors; set the outputs for t = 0."""
        self.r_i, self.r_e = self.l2 - self.l1, self.l1 + self.l2
        self.r_opt_computed = kin.r_opt_computed(self.l1, self.l2)
        self._w_max = kin.manipulability(self.r_opt_computed, self.l1, self.l2)
        box = (self.x_L_min, self.x_L_max, self.y_L_min, self.y_L_max)
        self._linkage = self.arm_model == LINKAGE
        if self._linkage:
            self._mech = GantryLinkage(
                self.m_Lx, self.m_Ly, self.c_Lx, self.c_Ly, self.c_E, box, self.l1, self.l2,
                self.m_link1, self.m_link2, self.m_handle, self.J_motor, self.tau_max, self.omega_max,
                self.force_bandwidth, self.stop_margin, (self.x_L0_x, self.x_L0_y), (self.x_E0_x, self.x_E0_y),
                self.linkage_iterations, self.stop_correction, self.chain_correction)
            self._r_stop_i, self._r_stop_e = self.r_i + self.stop_margin, self.r_e - self.stop_margin
        else:
            self._mech = GantryScara(
                self.m_Lx, self.m_Ly, self.m_E, self.c_Lx, self.c_Ly, self.c_E,
                box, self.r_i, self.r_e, (self.x_L0_x, self.x_L0_y), (self.x_E0_x, self.x_E0_y),
                self.solver_iterations, self.stop_correction)
            self._r_stop_i, self._r_stop_e = self.r_i, self.r_e
        self._rng = np.random.default_rng(self.seed)
        self._force_sensor = ForceSensor(self.force_noise_std, self._rng)
        # per-step constants (the same values the kinematics functions compute inline)
        l1, l2 = self.l1, self.l2
        self._l1l1, self._l2l2, self._2l1, self._nl1 = l1 * l1, l2 * l2, 2.0 * l1, -l1
        self._dt_last = None          # sub-step split of the last dt: (n, h)
        self._n_sub = 1
        self._h_sub = 0.0
        self.F_E_act_x = self.F_E_act_y = 0.0
        self.F_L_act_x = self.F_L_act_y = 0.0
        self.F_H_x = self.F_H_y = 0.0
        # the clearance at t = 0 sees the head where the walk starts, not the input's start value
        self.x_head_x, self.x_head_y = self.x_head0_x, self.x_head0_y
        self._update_outputs(self._mech.state())
        self._update_arm_outputs()

    # ------------------------------------------------------------------
    def step(self, t: float, dt: float) -> None:
        """Advance from ``t`` to ``t + dt`` with the inputs held.

        Parameters
        ----------
        t : float
            Start of the communication step, s (unused: the plant is time invariant).
        dt : float
            Communication step, s.
        """
        if dt != self._dt_last:
            n = max(1, int(math.ceil(dt / self.dt_sub_max - _MIN_SUBSTEPS_EPS)))
            self._n_sub, self._h_sub, self._dt_last = n, dt / n, dt
        # actuator saturation: per axis for the PPU, on the norm for the manipulator
        # (written out: v if v > -l else -l is max(-l, v), m if m < l else l is min(l, m))
        lx, ly = self.F_L_max_x, self.F_L_max_y
        f = float(self.F_L_cmd_x)
        f = f if f > -lx else -lx
        fLx = f if f < lx else lx
        f = float(self.F_L_cmd_y)
        f = f if f > -ly else -ly
        fLy = f if f < ly else ly
        fEx, fEy = float(self.F_E_cmd_x), float(self.F_E_cmd_y)
        fUx, fUy = float(self.F_U_x), float(self.F_U_y)
        if self._linkage:
            # the Cartesian command goes to the motors as J(q)^T F_E_cmd, clipped per motor
            st = self._mech.advance(self._n_sub, self._h_sub, fLx, fLy, fEx, fEy, fUx, fUy)
            self.F_L_act_x, self.F_L_act_y = fLx, fLy
            self.F_H_x, self.F_H_y = self._force_sensor.read(fUx, fUy)
            self._update_outputs(st, self._mech.elbows())
            self._update_arm_outputs()
            return
        nE = _hypot(fEx, fEy)
        if nE > self.F_E_max:
            k = self.F_E_max / nE
            fEx, fEy = fEx * k, fEy * k
        st = self._mech.advance(self._n_sub, self._h_sub, fLx, fLy, fEx, fEy, fUx, fUy)
        self.F_L_act_x, self.F_L_act_y = fLx, fLy
        self.F_E_act_x, self.F_E_act_y = fEx, fEy
        self.F_H_x, self.F_H_y = self._force_sensor.read(fUx, fUy)
        self._update_outputs(st)
        self._update_arm_outputs()

    # ------------------------------------------------------------------
    def _update_outputs(self, state, link_elbows=None) -> None:
        """Sensor readings, flags and clearance from the current pymunk state.

        Parameters
        ----------
        state : tuple of float
            :meth:`plant.mechanics.GantryScara.state`.
        link_elbows : tuple of float, optional
            The linkage's elbows ``(e1x, e1y, e2x, e2y)``; by default they follow
            from ``x_L`` and ``x_E`` (:func:`plant.kinematics.elbows`).

        Notes
        -----
        The hot path: :func:`plant.sensors.quantize`, :func:`plant.kinematics.manipulability`,
        :func:`plant.kinematics.elbows` and :func:`interface.clearance.clearances` written out
        with the same floating-point operations in the same order (one
        ``delta_of_radius`` and one ``cos``/``sin`` pair serve both the
        manipulability and the elbows).
        """
        xLx, xLy, vLx, vLy, xEx, xEy, vEx, vEy = state
        q, qv = self.encoder_resolution, self.velocity_resolution
        floor = _floor
        if q > 0.0:
            qxLx = q * floor(xLx / q + 0.5)
            qxLy = q * floor(xLy / q + 0.5)
            qxEx = q * floor(xEx / q + 0.5)
            qxEy = q * floor(xEy / q + 0.5)
        else:
            qxLx, qxLy, qxEx, qxEy = xLx, xLy, xEx, xEy
        self.x_L_x, self.x_L_y, self.x_E_x, self.x_E_y = qxLx, qxLy, qxEx, qxEy
        if qv > 0.0:
            self.v_L_x, self.v_L_y = qv * floor(vLx / qv + 0.5), qv * floor(vLy / qv + 0.5)
            self.v_E_x, self.v_E_y = qv * floor(vEx / qv + 0.5), qv * floor(vEy / qv + 0.5)
        else:
            self.v_L_x, self.v_L_y, self.v_E_x, self.v_E_y = vLx, vLy, vEx, vEy
        self.r = _hypot(qxEx - qxLx, qxEy - qxLy)
        dx, dy = xEx - xLx, xEy - xLy
        r_true = _hypot(dx, dy)
        l1 = self.l1
        r_i, r_e = self.r_i, self.r_e
        # delta_of_radius(max(r, 1e-12)) of the elbows; the same delta for r inside the annulus
        rr = 1e-12 if 1e-12 > r_true else r_true
        c = (self._l1l1 + rr * rr - self._l2l2) / (self._2l1 * rr)
        c = c if c > -1.0 else -1.0
        c = c if c < 1.0 else 1.0
        d = _acos(c)
        cd, sd = _cos(d), _sin(d)
        # manipulability(r_true) / w_max, capped at 1
        if r_i < r_true < r_e:
            if rr == r_true:
                w = 0.5 * r_true * abs(self._nl1 * r_true * sd / (r_true - l1 * cd)) / self._w_max
            else:
                w = kin.manipulability(r_true, l1, self.l2) / self._w_max
            self.w_rel = w if w < 1.0 else 1.0
        else:
            self.w_rel = 0.0
        tol = self.stop_tol
        self.at_inner_stop = r_true - self._r_stop_i <= tol
        self.at_outer_stop = self._r_stop_e - r_true <= tol
        lt = self.limit_tol
        self.ppu_at_limit = (xLx - self.x_L_min <= lt or self.x_L_max - xLx <= lt
                             or xLy - self.y_L_min <= lt or self.y_L_max - xLy <= lt)
        # elbows
        if r_true <= 0.0:
            ux, uy = 1.0, 0.0
        else:
            ux, uy = dx / r_true, dy / r_true
        # rotate u by +delta and -delta (the four products once; -ux * sd + uy * cd of
        # kinematics.elbows is uy * cd - ux * sd exactly, as IEEE a - b is a + (-b))
        a, b, c, d = ux * cd, uy * sd, ux * sd, uy * cd
        if link_elbows is None:
            e1x, e1y = xLx + l1 * (a - b), xLy + l1 * (c + d)
            e2x, e2y = xLx + l1 * (a + b), xLy + l1 * (d - c)
        else:
            e1x, e1y, e2x, e2y = link_elbows
        c_ppu, c_links = clearances(self.x_head_x, self.x_head_y, self.r_body,
                                    xLx, xLy, self.r_ppu_body, e1x, e1y, e2x, e2y,
                                    xEx, xEy, self.r_link)
        self.clearance_ppu, self.clearance_links = c_ppu, c_links
        c = c_ppu if c_ppu < c_links else c_links
        self.clearance_user = c
        self.user_contact = c <= 0.0

    # ------------------------------------------------------------------
    def _update_arm_outputs(self) -> None:
        """Joint angles, motor torques, Cartesian inertia, weakest-direction force, ``w``.

        Notes
        -----
        Linkage: ``theta_i`` are the proximal bodies' angles, ``phi`` and
        ``delta`` their half sum and difference, ``r = r(delta)``,
        ``r' = -l1 r sin(delta) / sqrt(l2^2 - l1^2 sin^2 delta)``;
        ``F_E_act = J^-T tau`` at the last sub-step's configuration: ``F.e_t = (tau_1 + tau_2) / r``,
        ``F.e_r = (tau_1 - tau_2) / r'`` (``F_E_cmd`` itself when no motor limit and no lag acted);
        ``Lambda = m_r e_r e_r^T + m_t e_t e_t^T``
        (:func:`plant.capability.arm_masses_at`); ``F_E_weak = 2 tau_max / sqrt(r^2 + r'^2)``;
        ``w = r |r'| / 2``.  Lumped model: ``theta`` by inverse kinematics of the
        true ``x_E - x_L``, ``tau = J^T F_E_act``, ``Lambda = m_E I``,
        ``F_E_weak = F_E_max``, ``w`` from the true ``r``.
        """
        l1, l2 = self.l1, self.l2
        m = self._mech
        if self._linkage:
            t1, t2 = m.joint_angles()
            phi, d = 0.5 * (t1 + t2), 0.5 * (t1 - t2)
        else:
            s = m.state()
            dx, dy = s[4] - s[0], s[5] - s[1]
            r0 = _hypot(dx, dy)
            phi = _atan2(dy, dx)
            d = kin.delta_of_radius(max(r0, 1e-12), l1, l2)
            t1, t2 = phi + d, phi - d
        cd, sd = _cos(d), _sin(d)
        sl = l1 * sd
        root = _sqrt(l2 * l2 - sl * sl)
        r = l1 * cd + root
        rp = -l1 * r * sd / root
        c, s_ = _cos(phi), _sin(phi)
        self.theta_1, self.theta_2 = t1, t2
        if self._linkage:
            tau1, tau2 = m.tau
            gc, gs, gr, grp, limited = m.last_substep
            if limited:
                # J^-T tau at the configuration the torques were computed for
                ft, fr = (tau1 + tau2) / gr, (tau1 - tau2) / grp
                self.F_E_act_x, self.F_E_act_y = fr * gc - ft * gs, fr * gs + ft * gc
            else:                                   # tau = J^T F_E_cmd exactly: the command is rendered
                self.F_E_act_x, self.F_E_act_y = float(self.F_E_cmd_x), float(self.F_E_cmd_y)
            m_r, m_t = arm_masses_at(cd, sd, r, rp, l1, l2, self.m_link1, self.m_link2, self.m_handle, self.J_motor)
            self.M_arm_xx = m_r * c * c + m_t * s_ * s_
            self.M_arm_xy = (m_r - m_t) * c * s_
            self.M_arm_yy = m_r * s_ * s_ + m_t * c * c
            self.F_E_weak = 2.0 * self.tau_max / _hypot(r, rp)
        else:
            fx, fy = self.F_E_act_x, self.F_E_act_y
            ft, fr = r * (c * fy - s_ * fx), rp * (c * fx + s_ * fy)
            tau1, tau2 = 0.5 * (ft + fr), 0.5 * (ft - fr)
            self.M_arm_xx = self.M_arm_yy = self.m_E
            self.M_arm_xy = 0.0
            self.F_E_weak = self.F_E_max
        self.tau_1, self.tau_2 = tau1, tau2
        self.w = 0.5 * r * abs(rp)

    # ------------------------------------------------------------------
    def true_state(self):
        """Unquantised state for tests and diagnostics.

        Returns
        -------
        dict
            ``x_L``, ``v_L``, ``x_E``, ``v_E`` as (x, y) tuples of float, m and m/s.
        """
        m = self._mech
        ee = m.handle if self._linkage else m.ee
        return {"x_L": tuple(m.carriage.position), "v_L": tuple(m.carriage.velocity),
                "x_E": tuple(ee.position), "v_E": tuple(ee.velocity)}
