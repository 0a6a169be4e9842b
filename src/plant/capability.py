"""Output capability of the coaxial parallel SCARA: Cartesian inertia, force, speed, acceleration.

Closed forms for the linkage of :mod:`plant.linkage` (Sec. IV.A), plain floats.
The mechanism is mirror symmetric about the line from the PPU axis to the
handle, so in the (radial, tangential) frame ``(e_r, e_t)`` of the handle

* the Jacobian ``J = [c1 c2]`` has columns ``c1,2 = (r e_t +- r' e_r) / 2``
  (:func:`plant.kinematics.jacobian`), ``r' = dr/d delta``;
* the Cartesian inertia ``Lambda = J^-T M(q) J^-1`` is diagonal:
  ``Lambda = m_r e_r e_r^T + m_t e_t e_t^T``.

With per-motor limits ``|tau_i| <= tau_max`` and ``|dq_i/dt| <= omega_max`` the
largest force, speed and acceleration the handle reaches in its *weakest*
direction are

    F_weak = 2 tau_max / sqrt(r^2 + r'^2)
    v_weak = omega_max r |r'| / sqrt(r^2 + r'^2)
    a_weak = 150 N / lambda_max(Lambda) = F / max(m_r, m_t)   (a force F in any direction)

(the force and speed forms are ``tau_max / max_i |c_i|`` and
``omega_max / max_i |row_i(J^-1)|``, since ``max_u ||A u||_inf`` is the largest
row norm of ``A``).
"""
from __future__ import annotations

import math
from typing import Tuple

from . import kinematics as kin


def arm_masses(r: float, l1: float, l2: float, m1: float, m2: float, m_h: float,
               J_m: float) -> Tuple[float, float]:
    """Radial and tangential Cartesian inertia of the linkage at radius ``r``.

    Parameters
    ----------
    r : float
        Handle radius, m, strictly inside ``(l2 - l1, l1 + l2)``.
    l1, l2 : float
        Link lengths, m.
    m1, m2, m_h : float
        Mass of one proximal link, one distal link (uniform rods) and the handle, kg.
    J_m : float
        Drive inertia reflected to each proximal joint (rotor through the
        transmission of the circular guide), kg m^2.

    Returns
    -------
    m_r, m_t : float
        ``e_r^T Lambda e_r`` and ``e_t^T Lambda e_t``, kg.

    Notes
    -----
    Tangential motion is a rigid rotation of the whole arm about the axis:
    ``m_t = I_axis / r^2`` with ``I_axis = 2 (m1 l1^2/3 + J_m) + 2 (m2 l2^2/12 + m2 |g|^2) + m_h r^2``,
    ``g`` the centre of a distal link.  Radial motion is the opening
    ``delta``: ``theta1' = -theta2' = delta'``, ``r' = dr/d delta``; with the
    centre velocity ``v_g`` and angular rate ``omega`` of a distal link per unit
    ``delta'``, ``m_r = 2 (m1 l1^2/3 + J_m + m2 |v_g|^2 + m2 l2^2 omega^2 / 12) / r'^2 + m_h``.
    """
    d = kin.delta_of_radius(r, l1, l2)
    return arm_masses_at(math.cos(d), math.sin(d), r, kin._drdelta(d, r, l1), l1, l2, m1, m2, m_h, J_m)


def arm_masses_at(cd: float, sd: float, r: float, rp: float, l1: float, l2: float, m1: float, m2: float,
                  m_h: float, J_m: float) -> Tuple[float, float]:
    """:func:`arm_masses` for a configuration already known as ``cos(delta)``, ``sin(delta)``, ``r``, ``r'``.

    The plant's hot path has these from the joint angles (no ``acos``).
    """
    ex, ey = l1 * cd, l1 * sd                      # elbow 1 (phi = 0)
    gx, gy = 0.5 * (ex + r), 0.5 * ey              # distal centre
    j1 = m1 * l1 * l1 / 3.0 + J_m
    j2 = m2 * l2 * l2 / 12.0
    m_t = (2.0 * j1 + 2.0 * (j2 + m2 * (gx * gx + gy * gy))) / (r * r) + m_h
    # per unit delta': elbow velocity l1 (-sd, cd), handle velocity (r', 0)
    vex, vey = -l1 * sd, l1 * cd
    vgx, vgy = 0.5 * (vex + rp), 0.5 * vey
    dx, dy = r - ex, -ey                           # distal link vector elbow -> handle
    ddx, ddy = rp - vex, -vey
    om = (dx * ddy - dy * ddx) / (l2 * l2)
    m_r = 2.0 * (j1 + m2 * (vgx * vgx + vgy * vgy) + j2 * om * om) / (rp * rp) + m_h
    return m_r, m_t


def weakest_force(r: float, l1: float, l2: float, tau_max: float) -> float:
    """Largest handle force renderable in every direction, ``2 tau_max / sqrt(r^2 + r'^2)``, N."""
    rp = kin._drdelta(kin.delta_of_radius(r, l1, l2), r, l1)
    return 2.0 * tau_max / math.hypot(r, rp)


def weakest_speed(r: float, l1: float, l2: float, omega_max: float) -> float:
    """Largest handle speed reachable in every direction, ``omega_max r |r'| / sqrt(r^2 + r'^2)``, m/s."""
    rp = kin._drdelta(kin.delta_of_radius(r, l1, l2), r, l1)
    return omega_max * r * abs(rp) / math.hypot(r, rp)


def force_in_direction(r: float, l1: float, l2: float, tau_max: float, angle: float) -> float:
    """Largest force along a direction at ``angle`` from ``e_r`` (towards ``e_t``), N.

    ``tau_max / max_i |c_i . u|`` with ``c_1,2 . u = (r sin(angle) +- r' cos(angle)) / 2``.
    """
    rp = kin._drdelta(kin.delta_of_radius(r, l1, l2), r, l1)
    ur, ut = math.cos(angle), math.sin(angle)
    return 2.0 * tau_max / max(abs(r * ut + rp * ur), abs(r * ut - rp * ur))


def design_motors(r: float, l1: float, l2: float, m1: float, m2: float, m_h: float,
                  F: float, v: float, a: float) -> Tuple[float, float, float]:
    """Per-motor limits and drive inertia that give the paper's figures at radius ``r``.

    Parameters
    ----------
    r : float
        Radius where the figures must hold (the paper's ``r_opt``), m.
    l1, l2, m1, m2, m_h : float
        Links, m, and masses, kg (see :func:`arm_masses`).
    F, v, a : float
        Force in every direction, N; speed in every direction, m/s; acceleration
        under ``F`` in every direction, m/s^2 (Sec. IV.A: 150 N, 0.98 m/s, 12.5 m/s^2).

    Returns
    -------
    tau_max, omega_max, J_m : float
        ``F sqrt(r^2 + r'^2) / 2`` (N m), ``v sqrt(r^2 + r'^2) / (r |r'|)`` (rad/s),
        and the reflected drive inertia that makes ``max(m_r, m_t) = F / a`` (kg m^2;
        0 if the links alone are heavier).
    """
    rp = kin._drdelta(kin.delta_of_radius(r, l1, l2), r, l1)
    h = math.hypot(r, rp)
    tau_max = 0.5 * F * h
    omega_max = v * h / (r * abs(rp))
    m_r, m_t = arm_masses(r, l1, l2, m1, m2, m_h, 0.0)
    target = F / a
    # m_r and m_t grow by 2 J_m / r'^2 and 2 J_m / r^2: the larger reaches the target first
    J = min(max(0.0, 0.5 * (target - m_r) * rp * rp), max(0.0, 0.5 * (target - m_t) * r * r))
    return tau_max, omega_max, J


def table(radii=(0.45, 0.55, 0.65, 0.75, 0.805, 0.8193, 0.85, 0.9, 0.95, 0.98)) -> str:
    """Markdown table of the default linkage's capability across ``r`` (docs/plant.md).

    ``python -c "from plant.capability import table; print(table())"``.
    """
    from .signals import SIGNALS

    d = {s.name: s.start for s in SIGNALS}
    l1, l2 = d["l1"], d["l2"]
    rows = ["| r (m) | F_weak (N) | v_weak (m/s) | a under 150 N, weakest (m/s^2) | m_r (kg) | m_t (kg) | w / w_max |",
            "|---|---|---|---|---|---|---|"]
    w_max = kin.manipulability(kin.r_opt_computed(l1, l2), l1, l2)
    for r in radii:
        m_r, m_t = arm_masses(r, l1, l2, d["m_link1"], d["m_link2"], d["m_handle"], d["J_motor"])
        rows.append(f"| {r:.4g} | {weakest_force(r, l1, l2, d['tau_max']):.1f} | "
                    f"{weakest_speed(r, l1, l2, d['omega_max']):.3f} | {150.0 / max(m_r, m_t):.2f} | "
                    f"{m_r:.2f} | {m_t:.2f} | {kin.manipulability(r, l1, l2) / w_max:.3f} |")
    return "\n".join(rows)
