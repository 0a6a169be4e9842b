"""The target environment: maps the end-effector into the target frame and renders virtual walls.

Sec. III.A: "the position of the end-effector x_E is transformed with Motion
Compression and sent to the target environment. At the same time, the contact
forces from the target environment are transformed with the inverse Motion
Compression transformation and presented to the operator as F_ref."
"""
from __future__ import annotations

import math

from interface import Component, ParameterError

from .motion_compression import CircleMap, IdentityMapping, MotionCompression, PathFrame
from .signals import SIGNALS, ForceMap, Mapping
from .walls import parse_walls, wall_force


class TargetEnvironment(Component):
    """Target environment with an optional Motion Compression mapping and virtual walls.

    Parameters
    ----------
    **params
        See :data:`environment.signals.SIGNALS` (``mapping``, ``R``, ``c_x``,
        ``c_y``, ``direction``, ``phi0``, ``walls``, ``k_wall``, ``d_wall``,
        ``wall_depth``, ``tau_proxy``, ...).

    Notes
    -----
    Per step ``t -> t+dt`` (inputs ``x_E``, ``v_E`` held, no feed-through):

    1. ``x_E`` is mapped into the target frame (the inverse of Motion
       Compression, unwrapped on the branch nearest the previous step) and
       ``v_E`` with the inverse Jacobian;
    2. the proxy is that point (``tau_proxy = 0``) or follows it with a
       first-order lag ``tau_proxy`` (exact discretisation);
    3. the walls act on the proxy (spring-damper, one-sided);
    4. the force is mapped back to the user frame at the end-effector's point
       (``F_u = J^-T F_t`` or a rotation, see ``force_map``) and output as
       ``F_ref`` of eq. (1);
    5. ``e_drift`` = proxy mapped to the user frame minus ``x_E``.
    """

    SIGNALS = SIGNALS

    def validate(self) -> None:
        """Check the mapping parameters and parse the walls."""
        if self.mapping not in set(Mapping):
            raise ParameterError("mapping", self.mapping,
                                 f"unknown mapping: use {Mapping.describe(' or ')}")
        if self.direction not in (1, -1):
            raise ParameterError("direction", self.direction,
                                 "must be +1 (counter-clockwise) or -1 (clockwise)")
        if not self.R > 0.0:
            raise ParameterError("R", self.R, "the radius of the user path must be positive")
        if self.mapping == Mapping.MOTION_COMPRESSION and not self.rho_min < self.R:
            raise ParameterError("rho_min, R", (self.rho_min, self.R), "rho_min must be below R")
        self._walls = parse_walls(self.walls, "walls")

    def initialize(self) -> None:
        """Build the mapping, place the proxy at the mapped start and set the t = 0 outputs."""
        path = PathFrame(self.target_x0, self.target_y0, self.target_heading)
        if self.mapping == Mapping.MOTION_COMPRESSION:
            circle = CircleMap(self.R, self.c_x, self.c_y, self.direction, self.phi0, self.rho_min)
            self._map = MotionCompression(path, circle, self.phi0,
                                          exact_force=(self.force_map == ForceMap.VIRTUAL_WORK))
        else:
            self._map = IdentityMapping(path)
        self._path = path
        self._tau = float(self.tau_proxy)
        self._lag_dt = None
        self._lag_a = 0.0
        X, Y = self._map.user_to_target(self.x_E0_x, self.x_E0_y)
        self._px, self._py = X, Y
        self._output(X, Y, 0.0, 0.0, self.x_E0_x, self.x_E0_y)

    def step(self, t: float, dt: float) -> None:
        """Advance the proxy to ``t + dt`` and render the walls there."""
        m = self._map
        X, Y = m.user_to_target(self.x_E_x, self.x_E_y)
        vX, vY = m.velocity_to_target(self.v_E_x, self.v_E_y)
        tau = self._tau
        if tau > 0.0:
            if dt != self._lag_dt:
                self._lag_dt, self._lag_a = dt, -math.expm1(-dt / tau)
            a = self._lag_a
            self._px += a * (X - self._px)
            self._py += a * (Y - self._py)
            vX, vY = (X - self._px) / tau, (Y - self._py) / tau
        else:
            self._px, self._py = X, Y
        self._output(self._px, self._py, vX, vY, self.x_E_x, self.x_E_y)

    def _output(self, px: float, py: float, vX: float, vY: float, xe: float, ye: float) -> None:
        FX, FY, contact, pen = wall_force(px, py, vX, vY, self._walls,
                                          self.k_wall, self.d_wall, self.wall_depth)
        self.F_ref_x, self.F_ref_y = self._map.force_to_user(FX, FY)
        self.x_proxy_x, self.x_proxy_y = px, py
        self.s_proxy, self.d_proxy = self._path.to_path(px, py)
        self.contact = contact
        self.penetration = pen
        if self._tau > 0.0:
            ux, uy = self._map.target_to_user(px, py)
            self.e_drift_x, self.e_drift_y = ux - xe, uy - ye
        else:
            self.e_drift_x = self.e_drift_y = 0.0
