"""The pymunk world of the plant with the manipulator as a linkage: the coaxial parallel SCARA.

Top view, no gravity.  The PPU is :func:`plant.mechanics.gantry` (bridge on an
x rail, carriage on a y rail of the bridge, the rails' ends the box stops).  On
the carriage (rotation locked: the rails hold its moment) sit the five moving
bodies of the arm (Sec. IV.A):

* ``prox1``, ``prox2``: the proximal (inner) links, uniform rods of length
  ``l1`` and mass ``m_link1``, both pivoted on the carriage at the PPU axis (the
  coaxial motors); their moment includes the drive inertia ``J_motor``
  reflected to the joint.  Body angle = joint angle ``theta_i`` (floor frame);
* ``dist1``, ``dist2``: the distal (outer) links, rods of length ``l2`` and
  mass ``m_link2``, pivoted at the elbows on the proximal tips;
* ``handle`` (mass ``m_handle``, rotation locked), pivoted to both distal tips:
  its position is ``x_E``.

A ``RotaryLimitJoint`` between the proximal links holds the opening
``theta1 - theta2 = 2 delta`` in ``[2 delta_e, 2 delta_i]``: the stretched and
folded stops, placed ``stop_margin`` inside ``r_e`` and ``r_i`` (in radius), so
the singular configurations ``delta = 0`` and ``delta = pi`` are never reached.

Each sub-step, as the device's driver does, the Cartesian command ``F`` is
mapped to joint torques ``tau = J(q)^T F`` with the measured joint angles,
each torque is clipped to ``+-tau_max``, passed through the first-order
actuator lag (``force_bandwidth``), and clipped to the drive's voltage limit:
at joint rate ``w`` the torque lies in
``[-tau_max (omega_max + w), tau_max (omega_max - w)] / (SPEED_KNEE omega_max)``
(and in ``+-tau_max``), so a motor reaches ``omega_max`` only unloaded and
brakes above it.  The torque
acts on the proximal link; its reaction on the carriage is taken by the
carriage's rails (infinite moment), the pivot forces on the carriage are the
reaction forces that move the PPU.
"""
from __future__ import annotations

import math

import pymunk
from pymunk._chipmunk_cffi import lib as _cp

from . import kinematics as kin
from .mechanics import (IMPACT_MAX_PIECES, IMPACT_TRAVEL, RawHandles, gantry, impact_pieces, new_space,
                        set_error_bias)

_get_pos = _cp.cpBodyGetPosition
_get_vel = _cp.cpBodyGetVelocity
_get_angle = _cp.cpBodyGetAngle
_get_angvel = _cp.cpBodyGetAngularVelocity
_set_force = _cp.cpBodySetForce
_set_torque = _cp.cpBodySetTorque
_space_step = _cp.cpSpaceStep
_cos, _sin, _sqrt, _exp, _ceil = math.cos, math.sin, math.sqrt, math.exp, math.ceil

#: A motor's torque range shrinks linearly over the last ``SPEED_KNEE`` of its speed range: at
#: ``omega_max`` it can only brake (the line of a voltage-limited DC drive, stall torque
#: ``tau_max / SPEED_KNEE``).
SPEED_KNEE = 0.2
#: Impact refinement of the arm's stops: largest change of the opening ``theta1 - theta2`` per piece, rad.
IMPACT_ANGLE = 2.0e-3


def stop_angles(l1: float, l2: float, margin: float):
    """Opening angles ``2 delta`` of the stretched and folded stops ``margin`` inside ``r_e`` and ``r_i``.

    Returns
    -------
    (lo, hi) : tuple of float
        ``2 delta(r_e - margin)`` and ``2 delta(r_i + margin)``, rad.
    """
    return (2.0 * kin.delta_of_radius(l1 + l2 - margin, l1, l2),
            2.0 * kin.delta_of_radius(l2 - l1 + margin, l1, l2))


def drive_limit(tau: float, w: float, tk: float, wm: float, tm: float) -> float:
    """The torque a voltage-limited drive delivers for the demand ``tau`` at joint speed ``w``.

    .. math:: \\tau \\in [\\max(-t_m, -t_k (\\omega_m + \\omega)),\\; \\min(t_m, t_k (\\omega_m - \\omega))],
              \\quad t_k = t_m / (k\\,\\omega_m)

    with ``tm`` the torque limit, ``wm`` the speed limit and ``k`` the knee (``SPEED_KNEE``): the
    full torque range up to ``(1 - k) wm``, shrinking to zero at ``wm``, braking only above it.
    """
    hi = tk * (wm - w)
    hi = hi if hi < tm else tm
    hi = hi if hi > -tm else -tm
    lo = -tk * (wm + w)
    lo = lo if lo > -tm else -tm
    lo = lo if lo < tm else tm
    tau = tau if tau < hi else hi
    return tau if tau > lo else lo


class GantryLinkage(RawHandles):
    """Rigid-body model of the PPU and the five-bar arm.

    Parameters
    ----------
    m_Lx, m_Ly : float
        Mass moved by the x axis and by the y axis, kg.
    c_Lx, c_Ly, c_E : float
        Viscous friction of the PPU axes and of the handle, N s/m.
    box : tuple of float
        PPU end stops ``(x_min, x_max, y_min, y_max)``, m.
    l1, l2 : float
        Link lengths, m.
    m1, m2, m_h, J_m : float
        Proximal link, distal link and handle mass, kg; reflected drive inertia, kg m^2.
    tau_max, omega_max : float
        Per-motor torque limit, N m, and speed limit, rad/s.
    force_bandwidth : float
        Corner frequency of the first-order lag of each motor torque, Hz (0: none).
    stop_margin : float
        Stops this far inside ``r_e`` and ``r_i``, m.
    x_L0, x_E0 : tuple of float
        Initial carriage and handle positions, m (working mode ``theta1 > theta2``).
    iterations : int
        pymunk solver iterations.
    stop_correction : float
        Fraction of an end-stop error (rails, arm stops) removed per sub-step.
    chain_correction : float
        Fraction of a pivot error of the closed chain removed per sub-step;
        more than a few percent injects energy near the stretched stop, where the
        chain is nearly singular.
    """

    def __init__(self, m_Lx, m_Ly, c_Lx, c_Ly, c_E, box, l1, l2, m1, m2, m_h, J_m,
                 tau_max, omega_max, force_bandwidth, stop_margin, x_L0, x_E0,
                 iterations=20, stop_correction=0.1, chain_correction=0.02):
        self.c_Lx, self.c_Ly, self.c_E = float(c_Lx), float(c_Ly), float(c_E)
        self.l1, self.l2 = float(l1), float(l2)
        self.tau_max, self.omega_max = float(tau_max), float(omega_max)
        self.force_bandwidth = float(force_bandwidth)
        self.stop_correction = float(stop_correction)
        self.chain_correction = float(chain_correction)
        self.box = tuple(float(b) for b in box)
        space = new_space(iterations)
        inf = float("inf")
        self.bridge, self.carriage, self.rail_x, self.rail_y = gantry(space, m_Lx, m_Ly, box, x_L0)
        # joint angles of the start pose
        Lx, Ly = float(x_L0[0]), float(x_L0[1])
        t1, t2 = kin.inverse(x_E0[0] - Lx, x_E0[1] - Ly, l1, l2)
        self.prox, self.dist = [], []
        for t in (t1, t2):
            p = pymunk.Body(m1, m1 * l1 * l1 / 12.0 + J_m)
            p.center_of_gravity = (0.5 * l1, 0.0)
            p.angle = t                  # the angle first: pymunk turns a body about its centre
            p.position = (Lx, Ly)
            ex, ey = Lx + l1 * math.cos(t), Ly + l1 * math.sin(t)
            d = pymunk.Body(m2, m2 * l2 * l2 / 12.0)
            d.center_of_gravity = (0.5 * l2, 0.0)
            d.angle = math.atan2(x_E0[1] - ey, x_E0[0] - ex)
            d.position = (ex, ey)
            self.prox.append(p)
            self.dist.append(d)
        self.handle = pymunk.Body(m_h, inf)
        self.handle.position = (float(x_E0[0]), float(x_E0[1]))
        pivots = []
        for p, d in zip(self.prox, self.dist):
            pivots.append(pymunk.PivotJoint(self.carriage, p, (0.0, 0.0), (0.0, 0.0)))
            pivots.append(pymunk.PivotJoint(p, d, (l1, 0.0), (0.0, 0.0)))
            pivots.append(pymunk.PivotJoint(d, self.handle, (l2, 0.0), (0.0, 0.0)))
        lo, hi = stop_angles(l1, l2, stop_margin)
        self.stop_lo, self.stop_hi = lo, hi
        self.stops = pymunk.RotaryLimitJoint(self.prox[1], self.prox[0], lo, hi)   # theta1 - theta2
        joints = [self.rail_x, self.rail_y, *pivots, self.stops]
        for j in joints:
            j.collide_bodies = False
        self.pivots = tuple(pivots)
        self.joints = tuple(joints)
        space.add(self.bridge, self.carriage, *self.prox, *self.dist, self.handle, *joints)
        self.space = space
        self.tau_lag = [0.0, 0.0]       # lag states (clipped command through the lag)
        self.tau = [0.0, 0.0]           # torques applied during the last sub-step
        #: the last sub-step's (cos phi, sin phi, r, r', limited): limited when a motor limit or the
        #: lag made tau differ from J^T F_E_cmd (before the first step: no force, "limited")
        self.last_substep = (1.0, 0.0, 1.0, 1.0, True)
        self._h = None
        self._settle = 0                # pieces of the next sub-step after an impact (0: none)
        self._alpha = 1.0
        self._bind_raw()

    _RAW = ("_cp_space", "_cp_bridge", "_cp_carriage", "_cp_handle", "_cp_p1", "_cp_p2", "_cp_d1", "_cp_d2")

    def _bind_raw(self) -> None:
        """Raw Chipmunk handles of the space and the bodies for the hot path."""
        self._cp_space = self.space._space
        self._cp_bridge, self._cp_carriage, self._cp_handle = \
            self.bridge._body, self.carriage._body, self.handle._body
        self._cp_p1, self._cp_p2 = self.prox[0]._body, self.prox[1]._body
        self._cp_d1, self._cp_d2 = self.dist[0]._body, self.dist[1]._body

    def _set_substep(self, h: float) -> None:
        set_error_bias((self.rail_x, self.rail_y, self.stops), self.stop_correction, h)
        set_error_bias(self.pivots, self.chain_correction, h)
        fb = self.force_bandwidth
        self._alpha = 1.0 - _exp(-2.0 * math.pi * fb * h) if fb > 0.0 else 1.0
        self._h = h

    def advance(self, n: int, h: float, fLx: float, fLy: float, fEx: float, fEy: float,
                fUx: float, fUy: float):
        """Integrate ``n`` sub-steps of length ``h`` with the inputs held.

        Parameters
        ----------
        n : int
            Number of sub-steps.
        h : float
            Sub-step, s.
        fLx, fLy : float
            PPU actuator forces (already clipped), N.
        fEx, fEy : float
            Cartesian force command on the handle (not clipped), N; mapped to
            ``tau = J(q)^T F`` every sub-step, clipped per motor.
        fUx, fUy : float
            User's hand force on the handle, N.

        Returns
        -------
        tuple of float
            The new :meth:`state`.

        Notes
        -----
        With ``phi = (theta1 + theta2)/2``, ``delta = (theta1 - theta2)/2`` and
        ``r' = -l1 r sin(delta) / sqrt(l2^2 - l1^2 sin^2 delta)``
        (:func:`plant.kinematics.jacobian`):
        ``tau_1,2 = (r F.e_t +- r' F.e_r) / 2``.
        """
        if h != self._h:
            self._set_substep(h)
        self._steps(n, h, fLx, fLy, fEx, fEy, fUx, fUy, True)
        ca, ha = self._cp_carriage, self._cp_handle
        pL, vL, pE, vE = _get_pos(ca), _get_vel(ca), _get_pos(ha), _get_vel(ha)
        return pL.x, pL.y, vL.x, vL.y, pE.x, pE.y, vE.x, vE.y

    def _steps(self, n, h, fLx, fLy, fEx, fEy, fUx, fUy, check) -> None:
        """``n`` sub-steps of ``h``; with ``check``, a sub-step that would pass a stop is split.

        Impact refinement as in :class:`plant.mechanics.GantryScara`: the carriage
        against the box and the opening ``theta1 - theta2`` against its stops;
        each piece moves the carriage at most :data:`plant.mechanics.IMPACT_TRAVEL`
        and the opening at most :data:`IMPACT_ANGLE`, and the sub-step after an
        impact is split too (pymunk's warm start).
        """
        sp, br, ca, ha, p1, p2 = (self._cp_space, self._cp_bridge, self._cp_carriage, self._cp_handle,
                                  self._cp_p1, self._cp_p2)
        get_vel, get_pos, get_angle, get_angvel = _get_vel, _get_pos, _get_angle, _get_angvel
        set_force, set_torque, step = _set_force, _set_torque, _space_step
        cos, sin, sqrt = _cos, _sin, _sqrt
        cLx, cLy, cE = self.c_Lx, self.c_Ly, self.c_E
        l1, l2l2 = self.l1, self.l2 * self.l2
        tm, wm, alpha = self.tau_max, self.omega_max, self._alpha
        tk = tm / (SPEED_KNEE * wm)
        x_min, x_max, y_min, y_max = self.box
        lo, hi = self.stop_lo, self.stop_hi
        y1, y2 = self.tau_lag
        t1, t2 = self.tau
        geom = None
        for _ in range(n):
            a1, a2 = get_angle(p1), get_angle(p2)
            w1, w2 = get_angvel(p1), get_angvel(p2)
            vL = get_vel(ca)
            if check:
                pL = get_pos(ca)
                on = a1 - a2 + (w1 - w2) * h
                if self._settle or not (x_min < pL.x + vL.x * h < x_max and y_min < pL.y + vL.y * h < y_max
                                        and lo < on < hi):
                    tr = IMPACT_TRAVEL
                    ki = min(IMPACT_MAX_PIECES, max(1, int(_ceil(max(
                        impact_pieces(pL.x, vL.x, h, x_min, x_max, tr),
                        impact_pieces(pL.y, vL.y, h, y_min, y_max, tr),
                        impact_pieces(a1 - a2, w1 - w2, h, lo, hi, IMPACT_ANGLE))))))
                    k = max(self._settle, ki)
                    self._settle = k if ki > 1 else 0
                    if k > 1:
                        self.tau_lag[0], self.tau_lag[1] = y1, y2
                        self._set_substep(h / k)
                        self._steps(k, h / k, fLx, fLy, fEx, fEy, fUx, fUy, False)
                        self._set_substep(h)
                        y1, y2 = self.tau_lag
                        t1, t2 = self.tau
                        continue
            phi, d = 0.5 * (a1 + a2), 0.5 * (a1 - a2)
            cd, sd = cos(d), sin(d)
            s = l1 * sd
            root = sqrt(l2l2 - s * s)
            r = l1 * cd + root
            rp = -l1 * r * sd / root
            cp, spp = cos(phi), sin(phi)
            ft = r * (cp * fEy - spp * fEx)          # r F.e_t
            fr = rp * (cp * fEx + spp * fEy)         # r' F.e_r
            u1, u2 = 0.5 * (ft + fr), 0.5 * (ft - fr)
            u1 = u1 if u1 > -tm else -tm
            u1 = u1 if u1 < tm else tm
            u2 = u2 if u2 > -tm else -tm
            u2 = u2 if u2 < tm else tm
            if alpha < 1.0:
                y1 += alpha * (u1 - y1)
                y2 += alpha * (u2 - y2)
            else:
                y1, y2 = u1, u2
            t1 = drive_limit(y1, w1, tk, wm, tm)
            t2 = drive_limit(y2, w2, tk, wm, tm)
            set_torque(p1, t1)
            set_torque(p2, t2)
            geom = (cp, spp, r, rp, t1 != 0.5 * (ft + fr) or t2 != 0.5 * (ft - fr))
            vE = get_vel(ha)
            set_force(br, (fLx - cLx * vL.x, 0.0))
            set_force(ca, (0.0, fLy - cLy * vL.y))
            set_force(ha, (fUx - cE * vE.x, fUy - cE * vE.y))
            step(sp, h)
        self.tau_lag[0], self.tau_lag[1] = y1, y2
        self.tau[0], self.tau[1] = t1, t2
        if n and geom is not None:
            self.last_substep = geom

    def state(self):
        """Positions and velocities of the carriage (PPU axis) and the handle.

        Returns
        -------
        tuple of float
            ``(x_L_x, x_L_y, v_L_x, v_L_y, x_E_x, x_E_y, v_E_x, v_E_y)``, m and m/s.
        """
        ca, ha = self._cp_carriage, self._cp_handle
        pL, vL, pE, vE = _get_pos(ca), _get_vel(ca), _get_pos(ha), _get_vel(ha)
        return pL.x, pL.y, vL.x, vL.y, pE.x, pE.y, vE.x, vE.y

    def joint_angles(self):
        """``(theta1, theta2)`` of the proximal links, rad (floor frame)."""
        return _get_angle(self._cp_p1), _get_angle(self._cp_p2)

    def elbows(self):
        """``(e1x, e1y, e2x, e2y)``: the distal links' elbow ends, m."""
        e1, e2 = _get_pos(self._cp_d1), _get_pos(self._cp_d2)
        return e1.x, e1.y, e2.x, e2.y

    def momentum(self):
        """Total linear momentum of the PPU and the arm, kg m/s.

        The bridge moves along x only, so its y momentum goes into the static
        rail; without friction and off the stops the x momentum of all bodies
        and the y momentum of all but the bridge are constant.

        Returns
        -------
        (px, py) : tuple of float
        """
        px = self.bridge.mass * self.bridge.velocity.x
        py = 0.0
        for b in (self.carriage, *self.prox, *self.dist, self.handle):
            v = b.velocity_at_local_point(b.center_of_gravity)
            px += b.mass * v.x
            py += b.mass * v.y
        return px, py
