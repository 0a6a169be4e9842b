"""Kinematics of the coaxial parallel SCARA (five-bar) of Sec. IV.A.

Both inner links (length ``l1``) turn about the same axis, the PPU axis; the
two outer links (length ``l2``) meet at the end-effector.  In the PPU frame,
joint angles ``theta1``, ``theta2`` put the elbows at
``e_i = l1 (cos theta_i, sin theta_i)`` and the end-effector at

    x_S = r(delta) (cos phi, sin phi),   phi = (theta1 + theta2) / 2,
    delta = (theta1 - theta2) / 2,
    r(delta) = l1 cos(delta) + sqrt(l2^2 - l1^2 sin(delta)^2),

so the workspace is the annulus ``l2 - l1 <= r <= l1 + l2`` (``delta = pi`` and
``0``).  The paper prints ``r_i = l1 - l2``; with ``l1 < l2`` that is negative,
so it must read ``l2 - l1 = 0.423 m`` (assumption P2 in docs/plant.md).

The Yoshikawa measure ``w = |det J|`` depends only on ``r`` (Sec. III.B):
``w = r |dr/d delta| / 2``.  It vanishes at both workspace radii and peaks at
``r_opt_computed(l1, l2)``, about 0.819 m for the paper's links, near the
paper's ``r_opt = 0.805 m`` (``w(0.805) / w_max = 0.998``).
"""
from __future__ import annotations

import math
from typing import Tuple

import numpy as np
from scipy.optimize import minimize_scalar


def workspace_radii(l1: float, l2: float) -> Tuple[float, float]:
    """Inner and outer radius of the workspace annulus.

    Parameters
    ----------
    l1, l2 : float
        Inner and outer link lengths, m, with ``l1 < l2``.

    Returns
    -------
    r_i, r_e : float
        ``l2 - l1`` and ``l1 + l2``, m.

    Notes
    -----
    Sec. IV.A gives ``r_e = l1 + l2`` and prints ``r_i = l1 - l2``; the latter is
    a sign slip (it would be negative), the coaxial five-bar folds to ``l2 - l1``.
    """
    _check_links(l1, l2)
    return l2 - l1, l1 + l2


def radius_of_delta(delta: float, l1: float, l2: float) -> float:
    """End-effector radius for the half opening angle ``delta = (theta1 - theta2)/2``.

    Parameters
    ----------
    delta : float
        Half the angle between the inner links, rad.
    l1, l2 : float
        Link lengths, m.

    Returns
    -------
    float
        ``r = l1 cos(delta) + sqrt(l2^2 - l1^2 sin(delta)^2)``, m.
    """
    s = l1 * math.sin(delta)
    return l1 * math.cos(delta) + math.sqrt(l2 * l2 - s * s)


def delta_of_radius(r: float, l1: float, l2: float) -> float:
    """Half opening angle of the inner links for radius ``r`` (law of cosines).

    Parameters
    ----------
    r : float
        End-effector radius, m, in ``[l2 - l1, l1 + l2]``.
    l1, l2 : float
        Link lengths, m.

    Returns
    -------
    float
        ``delta`` in ``[0, pi]``, rad: the angle at the PPU axis between the
        line to the end-effector and an inner link.  Radii outside the annulus
        are clamped to it.
    """
    c = (l1 * l1 + r * r - l2 * l2) / (2.0 * l1 * r)
    return math.acos(min(1.0, max(-1.0, c)))


def forward(theta1: float, theta2: float, l1: float, l2: float) -> Tuple[float, float]:
    """Forward kinematics: joint angles to the end-effector position x_S.

    Parameters
    ----------
    theta1, theta2 : float
        Angles of the two inner links about the PPU axis, rad, floor-frame
        directions; ``theta1 >= theta2`` in the working mode used here.
    l1, l2 : float
        Link lengths, m.

    Returns
    -------
    (x, y) : tuple of float
        End-effector position relative to the PPU axis, m (``x_S`` of eq. 2).
    """
    phi = 0.5 * (theta1 + theta2)
    r = radius_of_delta(0.5 * (theta1 - theta2), l1, l2)
    return r * math.cos(phi), r * math.sin(phi)


def inverse(x: float, y: float, l1: float, l2: float) -> Tuple[float, float]:
    """Inverse kinematics: end-effector position x_S to joint angles.

    Parameters
    ----------
    x, y : float
        End-effector position relative to the PPU axis, m (``x_S`` of eq. 2).
    l1, l2 : float
        Link lengths, m.

    Returns
    -------
    (theta1, theta2) : tuple of float
        ``phi + delta`` and ``phi - delta``, rad, with ``phi = atan2(y, x)``.

    Raises
    ------
    ValueError
        When ``r = |x_S|`` lies outside ``[l2 - l1, l1 + l2]``.
    """
    r = math.hypot(x, y)
    r_i, r_e = workspace_radii(l1, l2)
    if not (r_i - 1e-12 <= r <= r_e + 1e-12):
        raise ValueError(f"r = {r!r} m lies outside the workspace [{r_i}, {r_e}] m")
    phi = math.atan2(y, x)
    d = delta_of_radius(r, l1, l2)
    return phi + d, phi - d


def jacobian(theta1: float, theta2: float, l1: float, l2: float) -> np.ndarray:
    """Jacobian d x_S / d (theta1, theta2) of the forward kinematics.

    Parameters
    ----------
    theta1, theta2 : float
        Inner-link angles, rad.
    l1, l2 : float
        Link lengths, m.

    Returns
    -------
    numpy.ndarray, shape (2, 2)
        Columns are ``d x_S / d theta1`` and ``d x_S / d theta2``, m/rad.

    Notes
    -----
    With ``a = r (-sin phi, cos phi)`` and ``b = r'(delta) (cos phi, sin phi)``,
    ``r' = -l1 r sin(delta) / (r - l1 cos(delta))``, the columns are
    ``(a + b)/2`` and ``(a - b)/2``; hence ``det J = -r r' / 2`` (Sec. III.B).
    """
    phi = 0.5 * (theta1 + theta2)
    d = 0.5 * (theta1 - theta2)
    r = radius_of_delta(d, l1, l2)
    rp = _drdelta(d, r, l1)
    c, s = math.cos(phi), math.sin(phi)
    ax, ay = -r * s, r * c
    bx, by = rp * c, rp * s
    return np.array([[0.5 * (ax + bx), 0.5 * (ax - bx)],
                     [0.5 * (ay + by), 0.5 * (ay - by)]])


def manipulability_joint(theta1: float, theta2: float, l1: float, l2: float) -> float:
    """Yoshikawa's velocity manipulability ``w = sqrt(det(J J^T)) = |det J|``.

    Parameters
    ----------
    theta1, theta2 : float
        Inner-link angles, rad.
    l1, l2 : float
        Link lengths, m.

    Returns
    -------
    float
        ``|det J|``, m^2/rad^2 (Sec. III.B, eq. 4).
    """
    return abs(float(np.linalg.det(jacobian(theta1, theta2, l1, l2))))


def manipulability(r: float, l1: float, l2: float) -> float:
    """Yoshikawa's manipulability as a function of the radius only (Sec. III.B).

    Parameters
    ----------
    r : float
        End-effector radius ``|x_E - x_L|``, m.
    l1, l2 : float
        Link lengths, m.

    Returns
    -------
    float
        ``w(r) = r |dr/d delta| / 2 = l1 r^2 sin(delta) / (2 (r - l1 cos(delta)))``,
        m^2/rad^2; 0 at and outside the workspace radii.

    Notes
    -----
    The measure is constant on circles around the PPU, as Sec. III.B states;
    eq. (4) maximises it, see :func:`r_opt_computed`.
    """
    r_i, r_e = l2 - l1, l1 + l2
    if not (r_i < r < r_e):
        return 0.0
    d = delta_of_radius(r, l1, l2)
    return 0.5 * r * abs(_drdelta(d, r, l1))


def r_opt_computed(l1: float, l2: float) -> float:
    """Radius that maximises Yoshikawa's manipulability, eq. (4).

    Parameters
    ----------
    l1, l2 : float
        Link lengths, m, ``l1 < l2``.

    Returns
    -------
    float
        ``argmax_r w(r)`` on ``(l2 - l1, l1 + l2)``, m; about 0.8193 m for the
        paper's links (the paper uses 0.805 m, Sec. IV.B).
    """
    r_i, r_e = workspace_radii(l1, l2)
    res = minimize_scalar(lambda r: -manipulability(r, l1, l2), bounds=(r_i, r_e),
                          method="bounded", options={"xatol": 1e-10})
    return float(res.x)


def elbows(xLx: float, xLy: float, xEx: float, xEy: float,
           l1: float, l2: float) -> Tuple[float, float, float, float]:
    """Elbow points of the two link chains for a PPU and an end-effector position.

    Parameters
    ----------
    xLx, xLy : float
        PPU axis position, m (any frame).
    xEx, xEy : float
        End-effector position, m (same frame).
    l1, l2 : float
        Link lengths, m.

    Returns
    -------
    (e1x, e1y, e2x, e2y) : tuple of float
        Elbows at ``x_L + l1 (cos(phi +- delta), sin(phi +- delta))``, m; the
        links are the segments x_L-e1-x_E and x_L-e2-x_E.  Radii outside the
        annulus are clamped (the plant's constraint keeps them inside).

    Notes
    -----
    Plain floats, no numpy: used in the plant's per-step hot path.
    """
    dx, dy = xEx - xLx, xEy - xLy
    r = math.hypot(dx, dy)
    if r <= 0.0:
        ux, uy = 1.0, 0.0
    else:
        ux, uy = dx / r, dy / r
    d = delta_of_radius(max(r, 1e-12), l1, l2)
    c, s = math.cos(d), math.sin(d)
    # rotate u by +delta and -delta
    e1x, e1y = ux * c - uy * s, ux * s + uy * c
    e2x, e2y = ux * c + uy * s, -ux * s + uy * c
    return xLx + l1 * e1x, xLy + l1 * e1y, xLx + l1 * e2x, xLy + l1 * e2y


def _drdelta(delta: float, r: float, l1: float) -> float:
    """dr/d delta from l2^2 = l1^2 + r^2 - 2 l1 r cos(delta)."""
    den = r - l1 * math.cos(delta)
    return -l1 * r * math.sin(delta) / den


def _check_links(l1: float, l2: float) -> None:
    if not (0.0 < l1 < l2):
        raise ValueError(f"need 0 < l1 < l2, got l1 = {l1!r}, l2 = {l2!r}")
