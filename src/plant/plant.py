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
from .clearance import clearances
from .mechanics import GantryScara
from .sensors import ForceSensor, quantize
from .signals import SIGNALS

_MIN_SUBSTEPS_EPS = 1e-9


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
        r0 = math.hypot(self.x_E0_x - self.x_L0_x, self.x_E0_y - self.x_L0_y)
        if not (r_i <= r0 <= r_e):
            raise ParameterError("x_E0_x, x_E0_y", (self.x_E0_x, self.x_E0_y),
                                 f"initial |x_E0 - x_L0| = {r0:.6g} m lies outside the workspace "
                                 f"[l2 - l1, l1 + l2] = [{r_i:.6g}, {r_e:.6g}] m")
        h = self.dt_sub_max
        for c, m, name in ((self.c_Lx, self.m_Lx, "c_Lx"), (self.c_Ly, self.m_Ly, "c_Ly"),
                           (self.c_E, self.m_E, "c_E")):
            if c * h / m > 0.5:
                raise ParameterError(name, c, f"explicit friction unstable: {name} * dt_sub_max / mass "
                                              f"= {c * h / m:.3g} > 0.5; lower dt_sub_max")

    # ------------------------------------------------------------------
    def initialize(self) -> None:
        """Build the pymunk world and the sensors; set the outputs for t = 0."""
        self.r_i, self.r_e = self.l2 - self.l1, self.l1 + self.l2
        self.r_opt_computed = kin.r_opt_computed(self.l1, self.l2)
        self._w_max = kin.manipulability(self.r_opt_computed, self.l1, self.l2)
        self._mech = GantryScara(
            self.m_Lx, self.m_Ly, self.m_E, self.c_Lx, self.c_Ly, self.c_E,
            (self.x_L_min, self.x_L_max, self.y_L_min, self.y_L_max), self.r_i, self.r_e,
            (self.x_L0_x, self.x_L0_y), (self.x_E0_x, self.x_E0_y),
            self.solver_iterations, self.stop_correction)
        self._rng = np.random.default_rng(self.seed)
        self._force_sensor = ForceSensor(self.force_noise_std, self._rng)
        self.F_E_act_x = self.F_E_act_y = 0.0
        self.F_L_act_x = self.F_L_act_y = 0.0
        self.F_H_x = self.F_H_y = 0.0
        self._update_outputs()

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
        n = max(1, int(math.ceil(dt / self.dt_sub_max - _MIN_SUBSTEPS_EPS)))
        h = dt / n
        # actuator saturation: per axis for the PPU, on the norm for the manipulator
        lx, ly = self.F_L_max_x, self.F_L_max_y
        fLx = min(lx, max(-lx, float(self.F_L_cmd_x)))
        fLy = min(ly, max(-ly, float(self.F_L_cmd_y)))
        fEx, fEy = float(self.F_E_cmd_x), float(self.F_E_cmd_y)
        nE = math.hypot(fEx, fEy)
        if nE > self.F_E_max:
            k = self.F_E_max / nE
            fEx, fEy = fEx * k, fEy * k
        fUx, fUy = float(self.F_U_x), float(self.F_U_y)
        self._mech.advance(n, h, fLx, fLy, fEx, fEy, fUx, fUy)
        self.F_L_act_x, self.F_L_act_y = fLx, fLy
        self.F_E_act_x, self.F_E_act_y = fEx, fEy
        self.F_H_x, self.F_H_y = self._force_sensor.read(fUx, fUy)
        self._update_outputs()

    # ------------------------------------------------------------------
    def _update_outputs(self) -> None:
        """Sensor readings, flags and clearance from the current pymunk state."""
        m = self._mech
        pL, vL = m.carriage.position, m.carriage.velocity
        pE, vE = m.ee.position, m.ee.velocity
        xLx, xLy, xEx, xEy = pL.x, pL.y, pE.x, pE.y
        q, qv = self.encoder_resolution, self.velocity_resolution
        self.x_L_x, self.x_L_y = quantize(xLx, q), quantize(xLy, q)
        self.x_E_x, self.x_E_y = quantize(xEx, q), quantize(xEy, q)
        self.v_L_x, self.v_L_y = quantize(vL.x, qv), quantize(vL.y, qv)
        self.v_E_x, self.v_E_y = quantize(vE.x, qv), quantize(vE.y, qv)
        r = math.hypot(self.x_E_x - self.x_L_x, self.x_E_y - self.x_L_y)
        self.r = r
        r_true = math.hypot(xEx - xLx, xEy - xLy)
        w = kin.manipulability(r_true, self.l1, self.l2) / self._w_max
        self.w_rel = min(1.0, w)
        tol = self.stop_tol
        self.at_inner_stop = bool(r_true - self.r_i <= tol)
        self.at_outer_stop = bool(self.r_e - r_true <= tol)
        lt = self.limit_tol
        self.ppu_at_limit = bool(xLx - self.x_L_min <= lt or self.x_L_max - xLx <= lt
                                 or xLy - self.y_L_min <= lt or self.y_L_max - xLy <= lt)
        e1x, e1y, e2x, e2y = kin.elbows(xLx, xLy, xEx, xEy, self.l1, self.l2)
        c_ppu, c_links = clearances(self.x_head_x, self.x_head_y, self.r_body,
                                    xLx, xLy, self.r_ppu_body, e1x, e1y, e2x, e2y,
                                    xEx, xEy, self.r_link)
        self.clearance_ppu, self.clearance_links = c_ppu, c_links
        c = c_ppu if c_ppu < c_links else c_links
        self.clearance_user = c
        self.user_contact = bool(c <= 0.0)

    # ------------------------------------------------------------------
    def true_state(self):
        """Unquantised state for tests and diagnostics.

        Returns
        -------
        dict
            ``x_L``, ``v_L``, ``x_E``, ``v_E`` as (x, y) tuples of float, m and m/s.
        """
        m = self._mech
        return {"x_L": tuple(m.carriage.position), "v_L": tuple(m.carriage.velocity),
                "x_E": tuple(m.ee.position), "v_E": tuple(m.ee.velocity)}
