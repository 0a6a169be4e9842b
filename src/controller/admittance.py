"""Admittance controller of the haptic manipulator (Sec. III.A, eq. 1).

The admittance model

    F_ref - F_H = M_m x'' + D_m x' + K_m x,      x = x_E_ref - x_anchor      (1)

turns the measured hand force ``F_H`` (the force of the handle on the hand,
i.e. minus the user's push; assumption A1 of docs/design.md) and the
target-environment force ``F_ref`` into the end-effector reference
``x_E_ref``.  A computed-torque position controller on the 12 kg moving mass
makes the end-effector follow it.
"""
from __future__ import annotations

import math
from typing import Dict, Tuple

import numpy as np
import scipy.linalg

from interface import Component, ParameterError

from .admittance_signals import SIGNALS

Coeffs = Tuple[float, float, float, float, float, float]
_hypot = math.hypot


def zoh_discretise(M: float, D: float, K: float, dt: float) -> Coeffs:
    """Exact zero-order-hold discretisation of one axis of eq. (1).

    Parameters
    ----------
    M, D, K : float
        Virtual mass (kg, > 0), damping (N s/m), stiffness (N/m).
    dt : float
        Step size, s.

    Returns
    -------
    p00, p01, p10, p11, g0, g1 : float
        ``[x, v](t+dt) = [[p00, p01], [p10, p11]] [x, v](t) + [g0, g1] u`` for a
        force ``u = F_ref - F_H`` held constant over the step.

    Notes
    -----
    State space ``z' = A z + B u`` with ``A = [[0, 1], [-K/M, -D/M]]``,
    ``B = [0, 1/M]``; ``expm([[A, B], [0, 0]] dt) = [[Phi, Gamma], [0, 1]]``
    (Van Loan), valid also for the singular ``A`` of K = 0 and for D = 0.
    Exact for piecewise-constant force at any ``dt``, hence unconditionally
    stable for a stable (M > 0, D, K >= 0) admittance.
    """
    aug = np.zeros((3, 3))
    aug[0, 1] = 1.0
    aug[1, 0] = -K / M
    aug[1, 1] = -D / M
    aug[1, 2] = 1.0 / M
    E = scipy.linalg.expm(aug * dt)
    return (float(E[0, 0]), float(E[0, 1]), float(E[1, 0]), float(E[1, 1]),
            float(E[0, 2]), float(E[1, 2]))


def position_loop_spectral_radius(m_E: float, Kp: float, Kd: float, dt: float) -> float:
    """Spectral radius of the sampled position loop on a point mass (one axis).

    Parameters
    ----------
    m_E : float
        Moving mass, kg.
    Kp, Kd : float
        Position-controller gains, N/m and N s/m.
    dt : float
        Communication step, s.

    Returns
    -------
    float
        Largest eigenvalue modulus; < 1 means the loop is stable.

    Notes
    -----
    Models a Jacobi co-simulation: the force applied during ``[t_k, t_k+1]``
    was computed from the measurement at ``t_k-1`` (one step of delay), with
    the position predicted by ``x + v dt`` as the controller does.  Force
    clipping and feedforward are left out (they do not change stability of the
    linear loop).
    """
    a = dt * dt / (2.0 * m_E)
    b = dt / m_E
    # F_k = -Kp x_{k-1} - (Kp dt + Kd) v_{k-1}
    fx, fv = -Kp, -(Kp * dt + Kd)
    A = np.array([[1.0, dt, a * fx, a * fv],
                  [0.0, 1.0, b * fx, b * fv],
                  [1.0, 0.0, 0.0, 0.0],
                  [0.0, 1.0, 0.0, 0.0]])
    return float(max(abs(np.linalg.eigvals(A))))


class AdmittanceController(Component):
    """Admittance model eq. (1) plus computed-torque end-effector position control.

    Parameters
    ----------
    **params
        See :data:`controller.admittance_signals.SIGNALS`.

    Notes
    -----
    Per step ``t -> t+dt`` (inputs held, no feed-through), per axis with the
    isotropic M_m, D_m, K_m:

    1. ``u = F_ref - F_H``; the admittance state ``(x, v)`` is advanced with
       the exact ZOH discretisation of eq. (1) (:func:`zoh_discretise`).
    2. Limits saturate the state in the arm's frame (``limit_frame`` 1, the
       default; assumption AD8): with ``v_L`` the measured PPU velocity and
       ``a_L`` its low-passed change (``tau_a_L``), the change ``dv`` of the
       admittance velocity is scaled by the largest ``k`` in [0, 1] with
       ``|k dv - a_L dt| <= a_E_max dt``, then ``v + w`` (``w = k_drift *
       e_drift``, the drift feedforward velocity of Sec. III.A) by the largest
       ``k`` with ``|k (v + w) - v_L| <= v_E_max`` (:func:`_scale_into`: the
       limit slows the reference along the user's intent and never adds the
       PPU's motion to it; when no such ``k`` exists the limit leaves the
       reference alone, assumption AD9).  ``limit_frame`` 0 takes ``v_L = a_L = 0``
       (limits over the floor).  When a limit acts, ``x`` is re-integrated
       with the trapezoidal rule from the limited velocities.
    3. ``x += w dt`` (the reference moves toward the proxy).
    4. Anti-windup: ``x_E_ref`` is kept within ``e_track_max`` of the predicted
       end-effector position ``x_E + v_E dt``; the outward velocity
       component is removed when it is clamped.
    5. ``a_ref`` = acceleration of eq. (1) at the new state (outward
       components removed when clamped, scaled so that ``|a_ref - a_L| <= a_E_max``).
    6. ``F_E_cmd = (Lambda / m_E) [m_E a_ref + Kp_E (x_E_ref - x_E - v_E dt)
       + Kd_E (v_E_ref - v_E)] + F_H`` (the last term cancels the user's push
       ``-F_H`` acting on the end-effector), clipped to ``|F| <= F_E_max``.
       ``Lambda`` is the arm's measured Cartesian inertia (inputs ``M_arm_*``;
       ``m_E I`` on the point mass, where the factor is exactly 1): the gains
       are tuned for ``m_E`` and the loop is the same in every direction of
       the linkage (assumption AD10).
    """

    SIGNALS = SIGNALS

    def validate(self) -> None:
        """Refuse non-physical combinations (strictly positive mass, stable position loop)."""
        if not self.M_m > 0.0:
            raise ParameterError("M_m", self.M_m, "the virtual mass of eq. (1) must be positive")
        if self.D_m < 0.0 or self.K_m < 0.0:
            raise ParameterError("D_m, K_m", (self.D_m, self.K_m),
                                 "damping and stiffness of eq. (1) must be non-negative")
        rho = position_loop_spectral_radius(self.m_E, self.Kp_E, self.Kd_E, self.dt_nominal)
        if not rho < 1.0:
            raise ParameterError("Kp_E, Kd_E, m_E, dt_nominal",
                                 (self.Kp_E, self.Kd_E, self.m_E, self.dt_nominal),
                                 f"the sampled position loop is unstable at dt_nominal "
                                 f"(spectral radius {rho:.4f} >= 1): lower the gains or the step")

    def initialize(self) -> None:
        """Precompute the discretisation and set x_E_ref(0) = x_E0, v = 0."""
        if self.anchor_at_start:
            self._ox, self._oy = self.x_E0_x, self.x_E0_y
        else:
            self._ox, self._oy = self.x_anchor_x, self.x_anchor_y
        self._cache: Dict[float, Coeffs] = {}
        self._last_dt = self.dt_nominal        # the coefficients of the last step size
        self._last_c = self._coeffs(self.dt_nominal)
        self._x = self.x_E0_x - self._ox
        self._y = self.x_E0_y - self._oy
        self._vx = self._vy = 0.0
        self._invM = 1.0 / self.M_m
        self.x_E_ref_x, self.x_E_ref_y = self.x_E0_x, self.x_E0_y
        self.v_E_ref_x = self.v_E_ref_y = 0.0
        ax, ay = _clip((0.0 - self.K_m * self._x) * self._invM, (0.0 - self.K_m * self._y) * self._invM,
                       self.a_E_max)
        self.a_E_ref_x, self.a_E_ref_y = ax, ay
        fx, fy = _clip(self.m_E * ax, self.m_E * ay, self.F_E_max)
        self.F_E_cmd_x, self.F_E_cmd_y = fx, fy
        self.ref_limited = False
        self.F_E_saturated = False
        self._vLx = self._vLy = 0.0            # PPU velocity of the last step (the arm's base)
        self._aLx = self._aLy = 0.0            # low-passed PPU acceleration

    def _coeffs(self, dt: float) -> Coeffs:
        c = self._cache.get(dt)
        if c is None:
            if len(self._cache) > 32:   # variable step sizes: do not grow without bound
                self._cache.clear()
            c = self._cache[dt] = zoh_discretise(self.M_m, self.D_m, self.K_m, dt)
        return c

    def step(self, t: float, dt: float) -> None:
        """Advance the admittance and compute the force command valid at ``t + dt``."""
        if dt == self._last_dt:
            p00, p01, p10, p11, g0, g1 = self._last_c
        else:
            c = self._coeffs(dt)
            self._last_dt, self._last_c = dt, c
            p00, p01, p10, p11, g0, g1 = c
        hypot = _hypot
        F_H_x, F_H_y = self.F_H_x, self.F_H_y
        ux = self.F_ref_x - F_H_x
        uy = self.F_ref_y - F_H_y
        x0, y0, vx0, vy0 = self._x, self._y, self._vx, self._vy
        # 1. exact ZOH step of eq. (1)
        x = p00 * x0 + p01 * vx0 + g0 * ux
        y = p00 * y0 + p01 * vy0 + g0 * uy
        vx = p10 * x0 + p11 * vx0 + g1 * ux
        vy = p10 * y0 + p11 * vy0 + g1 * uy
        # 2. acceleration and speed limits on the state, in the arm's frame (relative to the PPU)
        if self.limit_frame == 1:
            vLx, vLy = self.v_L_x, self.v_L_y
            # the PPU's acceleration: the change of the (quantised) v_L, low-passed with tau_a_L
            gam = dt / (self.tau_a_L + dt)
            self._aLx += gam * ((vLx - self._vLx) / dt - self._aLx)
            self._aLy += gam * ((vLy - self._vLy) / dt - self._aLy)
            self._vLx, self._vLy = vLx, vLy
            aLx, aLy = self._aLx, self._aLy
        else:
            vLx = vLy = aLx = aLy = 0.0
        limited = False
        dvx, dvy = vx - vx0, vy - vy0
        a_max = self.a_E_max
        k = _scale_into(dvx, dvy, aLx * dt, aLy * dt, a_max * dt)
        if k < 1.0:
            vx, vy = vx0 + k * dvx, vy0 + k * dvy
            limited = True
        k_drift = self.k_drift
        if k_drift != 0.0:
            wx, wy = k_drift * self.e_drift_x, k_drift * self.e_drift_y
        else:
            wx = wy = 0.0
        vtx, vty = vx + wx, vy + wy
        vmax = self.v_E_max
        k = _scale_into(vtx, vty, vLx, vLy, vmax)
        speed_limited = k < 1.0
        if speed_limited:
            vtx, vty = k * vtx, k * vty
            vx, vy = vtx - wx, vty - wy
            limited = True
        if limited:
            x = x0 + 0.5 * dt * (vx0 + vx)
            y = y0 + 0.5 * dt * (vy0 + vy)
        # 3. drift feedforward moves the reference toward the proxy
        x += wx * dt
        y += wy * dt
        # 4. anti-windup around the predicted end-effector position
        xEx, xEy, vEx, vEy = self.x_E_x, self.x_E_y, self.v_E_x, self.v_E_y
        xpx = xEx + vEx * dt
        xpy = xEy + vEy * dt
        ox, oy = self._ox, self._oy
        rx, ry = ox + x, oy + y
        ex, ey = rx - xpx, ry - xpy
        en = hypot(ex, ey)
        emax = self.e_track_max
        clamped = en > emax
        if clamped:
            nx, ny = ex / en, ey / en
            rx, ry = xpx + emax * nx, xpy + emax * ny
            x, y = rx - ox, ry - oy
            vout = vtx * nx + vty * ny
            if vout > 0.0:
                vx -= vout * nx
                vy -= vout * ny
                vtx -= vout * nx
                vty -= vout * ny
            limited = True
        self._x, self._y, self._vx, self._vy = x, y, vx, vy
        # 5. reference acceleration at the new state
        iM, D, K = self._invM, self.D_m, self.K_m
        ax = (ux - D * vx - K * x) * iM
        ay = (uy - D * vy - K * y) * iM
        if speed_limited:
            ax, ay = _drop_outward(ax, ay, vtx, vty)
        if clamped:
            ax, ay = _drop_outward(ax, ay, nx, ny)
        k = _scale_into(ax, ay, aLx, aLy, a_max)     # |a_ref - a_L| <= a_E_max
        if k < 1.0:
            ax, ay = ax * k, ay * k
        # 6. computed-torque position controller
        m, Kp, Kd = self.m_E, self.Kp_E, self.Kd_E
        fx = m * ax + Kp * (rx - xpx) + Kd * (vtx - vEx)
        fy = m * ay + Kp * (ry - xpy) + Kd * (vty - vEy)
        # ... on the arm's Cartesian inertia Lambda(q): F = (Lambda / m_E) f (AD10; = f on a point mass m_E)
        lxx, lxy, lyy = self.M_arm_xx / m, self.M_arm_xy / m, self.M_arm_yy / m
        fx, fy = lxx * fx + lxy * fy, lxy * fx + lyy * fy
        if self.compensate_F_H:
            fx += F_H_x
            fy += F_H_y
        fn = hypot(fx, fy)
        fmax = self.F_E_max
        sat = fn > fmax
        if sat:
            k = fmax / fn
            fx, fy = k * fx, k * fy
        self.x_E_ref_x, self.x_E_ref_y = rx, ry
        self.v_E_ref_x, self.v_E_ref_y = vtx, vty
        self.a_E_ref_x, self.a_E_ref_y = ax, ay
        self.F_E_cmd_x, self.F_E_cmd_y = fx, fy
        self.ref_limited = limited
        self.F_E_saturated = sat


def _scale_into(ux: float, uy: float, wx: float, wy: float, c: float) -> float:
    """Largest ``k`` in [0, 1] with ``|k u - w| <= c``: how far a limit in a moving frame lets ``u`` go.

    Parameters
    ----------
    ux, uy : float
        The wanted vector over the floor (a velocity or a velocity change).
    wx, wy : float
        The same quantity of the frame the limit acts in (the PPU's).
    c : float
        The limit, >= 0.

    Returns
    -------
    float
        1.0 when ``u`` is within the limit; else the largest feasible ``k``; 1.0 when no ``k`` in
        [0, 1] is feasible (assumption AD9).

    Notes
    -----
    The limit only scales ``u`` (never turns it towards ``w``): the reference is slowed along the
    user's intent and does not inherit the PPU's motion, which would feed back through the
    prepositioner.  ``|k u - w|^2 <= c^2`` is the quadratic
    ``|u|^2 k^2 - 2 (u.w) k + |w|^2 - c^2 <= 0`` with roots ``k_-, k_+``.  When it has no root in
    [0, 1] the frame moves (or accelerates) away from every slowed reference faster than the arm
    can follow it: slowing the user's intent cannot make the motion feasible, the arm is dragged
    whatever the reference, and a cut here would be written into the admittance state step after
    step (the PPU's velocity noise winding the user's reference down).  The limit then leaves
    ``u`` alone and the drives' own limits (the plant) decide what the handle does.
    """
    dx, dy = ux - wx, uy - wy
    if dx * dx + dy * dy <= c * c:
        return 1.0
    uu = ux * ux + uy * uy
    if uu <= 0.0:
        return 1.0
    uw = ux * wx + uy * wy
    disc = uw * uw - uu * (wx * wx + wy * wy - c * c)
    if disc < 0.0:                        # infeasible for every k: the limit cannot help
        return 1.0
    sq = math.sqrt(disc)
    k_lo, k_hi = (uw - sq) / uu, (uw + sq) / uu
    if k_lo > 1.0 or k_hi < 0.0:          # feasible only beyond the user's intent or against it
        return 1.0
    return min(1.0, k_hi)


def _clip(ax: float, ay: float, lim: float) -> Tuple[float, float]:
    n = math.hypot(ax, ay)
    if n > lim:
        k = lim / n
        return ax * k, ay * k
    return ax, ay


def _drop_outward(ax: float, ay: float, nx: float, ny: float) -> Tuple[float, float]:
    """Remove the component of (ax, ay) along +(nx, ny) (need not be unit) if it is positive."""
    nn = nx * nx + ny * ny
    if nn <= 0.0:
        return ax, ay
    p = (ax * nx + ay * ny) / nn
    if p > 0.0:
        return ax - p * nx, ay - p * ny
    return ax, ay
