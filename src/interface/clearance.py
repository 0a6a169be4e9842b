"""Clearance between the user's body and the robot, plain planar geometry (top view).

The user's body is a circle at the head position; the PPU carriage with the
manipulator base is a circle at ``x_L``; each link is a segment with a half
width (capsule).  The body is a pure sensor: it exerts no force on the robot.
"""
from __future__ import annotations

import math


def _distance(pax: float, pay: float, dx: float, dy: float) -> float:
    """Distance from a point to a segment, given relative to the segment's start ``a``.

    ``(pax, pay) = p - a`` and ``(dx, dy) = b - a``; shared by
    :func:`point_segment_distance` and :func:`clearances` so that both perform
    exactly the same floating-point operations.
    """
    L2 = dx * dx + dy * dy
    if L2 <= 0.0:
        return math.hypot(pax, pay)
    t = (pax * dx + pay * dy) / L2
    if t < 0.0:
        t = 0.0
    elif t > 1.0:
        t = 1.0
    return math.hypot(pax - t * dx, pay - t * dy)


def point_segment_distance(px: float, py: float, ax: float, ay: float,
                           bx: float, by: float) -> float:
    """Euclidean distance from point p to the segment a-b.

    Parameters
    ----------
    px, py : float
        Point, m.
    ax, ay, bx, by : float
        Segment end points, m.

    Returns
    -------
    float
        Distance, m.
    """
    return _distance(px - ax, py - ay, bx - ax, by - ay)


def clearances(hx: float, hy: float, r_body: float,
               xLx: float, xLy: float, r_ppu: float,
               e1x: float, e1y: float, e2x: float, e2y: float,
               xEx: float, xEy: float, r_link: float):
    """Clearance of the body circle to the PPU circle and to the four links.

    Parameters
    ----------
    hx, hy : float
        Centre of the user's body (the head position, top view), m.
    r_body : float
        Body radius, m.
    xLx, xLy : float
        PPU axis, m.
    r_ppu : float
        Radius of the PPU carriage circle, m.
    e1x, e1y, e2x, e2y : float
        Elbow points, m (:func:`plant.kinematics.elbows`).
    xEx, xEy : float
        End-effector, m.
    r_link : float
        Half width of the links, m.

    Returns
    -------
    (c_ppu, c_links) : tuple of float
        Surface-to-surface distances, m; negative means overlap.

    Notes
    -----
    Supports the paper's aim that the PPU "does not interfere with the user
    motion" (Sec. III.B-C); the paper gives no body model (assumption P7).
    The links are x_L -> e1 -> x_E and x_L -> e2 -> x_E; the body-to-PPU
    difference is computed once and shared by the two inner links.
    """
    pLx, pLy = hx - xLx, hy - xLy
    c_ppu = math.hypot(pLx, pLy) - r_body - r_ppu
    d = min(_distance(pLx, pLy, e1x - xLx, e1y - xLy),
            _distance(hx - e1x, hy - e1y, xEx - e1x, xEy - e1y),
            _distance(pLx, pLy, e2x - xLx, e2y - xLy),
            _distance(hx - e2x, hy - e2y, xEx - e2x, xEy - e2y))
    return c_ppu, d - r_body - r_link


def segment_distances(pax, pay, dx, dy):
    """:func:`_distance` over numpy arrays (broadcasting): distance from ``a + (pax, pay)`` to ``a-b``.

    The same formula as the scalar :func:`_distance` (``t = clip((p - a) . d / |d|^2, 0, 1)``,
    ``|p - a - t d|``; a zero-length segment gives ``|p - a|``), for the vectorised feasibility
    bounds (:mod:`controller.feasibility`, :mod:`controller.reachability`); tested against it.
    """
    import numpy as np

    L2 = dx * dx + dy * dy
    t = np.clip((pax * dx + pay * dy) / np.where(L2 > 0.0, L2, 1.0), 0.0, 1.0)
    return np.hypot(pax - t * dx, pay - t * dy)


def clearances_array(hx, hy, r_body, xLx, xLy, r_ppu, e1x, e1y, e2x, e2y, xEx, xEy, r_link):
    """:func:`clearances` over numpy arrays (broadcasting): ``(c_ppu, c_links)``, m.

    Same geometry and order of operations as the scalar :func:`clearances` (tested against it).
    """
    import numpy as np

    pLx, pLy = hx - xLx, hy - xLy
    c_ppu = np.hypot(pLx, pLy) - r_body - r_ppu
    d = np.minimum(np.minimum(segment_distances(pLx, pLy, e1x - xLx, e1y - xLy),
                              segment_distances(hx - e1x, hy - e1y, xEx - e1x, xEy - e1y)),
                   np.minimum(segment_distances(pLx, pLy, e2x - xLx, e2y - xLy),
                              segment_distances(hx - e2x, hy - e2y, xEx - e2x, xEy - e2y)))
    return c_ppu, d - r_body - r_link
