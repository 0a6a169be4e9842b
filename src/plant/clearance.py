"""Clearance between the user's body and the robot, plain planar geometry (top view).

The user's body is a circle at the head position; the PPU carriage with the
manipulator base is a circle at ``x_L``; each link is a segment with a half
width (capsule).  The body is a pure sensor: it exerts no force on the robot.
"""
from __future__ import annotations

import math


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
    dx, dy = bx - ax, by - ay
    L2 = dx * dx + dy * dy
    if L2 <= 0.0:
        return math.hypot(px - ax, py - ay)
    t = ((px - ax) * dx + (py - ay) * dy) / L2
    if t < 0.0:
        t = 0.0
    elif t > 1.0:
        t = 1.0
    return math.hypot(px - ax - t * dx, py - ay - t * dy)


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

    The four :func:`point_segment_distance` calls are written out here (this
    runs every plant step) with the same floating-point operations; the
    differences ``h - x_L`` and ``h - e_i`` that several of them share are
    computed once.
    """
    hypot = math.hypot
    pLx, pLy = hx - xLx, hy - xLy
    c_ppu = hypot(pLx, pLy) - r_body - r_ppu
    # segment x_L -> e1
    dx, dy = e1x - xLx, e1y - xLy
    L2 = dx * dx + dy * dy
    if L2 <= 0.0:
        d = hypot(pLx, pLy)
    else:
        t = (pLx * dx + pLy * dy) / L2
        if t < 0.0:
            t = 0.0
        elif t > 1.0:
            t = 1.0
        d = hypot(pLx - t * dx, pLy - t * dy)
    # segment e1 -> x_E
    pax, pay = hx - e1x, hy - e1y
    dx, dy = xEx - e1x, xEy - e1y
    L2 = dx * dx + dy * dy
    if L2 <= 0.0:
        d2 = hypot(pax, pay)
    else:
        t = (pax * dx + pay * dy) / L2
        if t < 0.0:
            t = 0.0
        elif t > 1.0:
            t = 1.0
        d2 = hypot(pax - t * dx, pay - t * dy)
    if d2 < d:
        d = d2
    # segment x_L -> e2
    dx, dy = e2x - xLx, e2y - xLy
    L2 = dx * dx + dy * dy
    if L2 <= 0.0:
        d2 = hypot(pLx, pLy)
    else:
        t = (pLx * dx + pLy * dy) / L2
        if t < 0.0:
            t = 0.0
        elif t > 1.0:
            t = 1.0
        d2 = hypot(pLx - t * dx, pLy - t * dy)
    if d2 < d:
        d = d2
    # segment e2 -> x_E
    pax, pay = hx - e2x, hy - e2y
    dx, dy = xEx - e2x, xEy - e2y
    L2 = dx * dx + dy * dy
    if L2 <= 0.0:
        d2 = hypot(pax, pay)
    else:
        t = (pax * dx + pay * dy) / L2
        if t < 0.0:
            t = 0.0
        elif t > 1.0:
            t = 1.0
        d2 = hypot(pax - t * dx, pay - t * dy)
    if d2 < d:
        d = d2
    return c_ppu, d - r_body - r_link
