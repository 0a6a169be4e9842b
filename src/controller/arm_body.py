"""The controller's model of the arm beside the user's body (method 4's constraint C3).

A top view of the parallel SCARA from the hand: the PPU at a distance ``r`` and an angle ``delta``
from the direction hand -> body centre, the elbows where the links of lengths ``l1`` and ``l2``
meet (``cos gamma = (l1^2 + r^2 - l2^2) / (2 l1 r)``), and the clearance of the body disc to the
PPU disc and the four links, the plant's own formula (:func:`interface.clearance.clearances`).
:func:`body_half_angle` tabulates from it the arc of PPU directions the body excludes (C3).
"""
from __future__ import annotations

import math

from interface.clearance import clearances

_PI = math.pi
_TWO_PI = 2.0 * math.pi
_acos, _cos, _sin = math.acos, math.cos, math.sin


def wrap(a: float) -> float:
    """Angle wrapped to ``[-pi, pi)``, rad."""
    return (a + _PI) % _TWO_PI - _PI


def arm_body_clearance(d: float, delta: float, r: float, l1: float, l2: float,
                       r_body: float, r_ppu: float, r_link: float) -> float:
    """The controller's model of the clearance between the user's body and the arm.

    Parameters
    ----------
    d : float
        Distance hand D -> body centre E, m (E at angle 0 seen from D).
    delta : float
        Angle of the PPU seen from the hand, measured from D->E, rad.
    r : float
        Hand-PPU distance, m (clamped into ``[l2 - l1, l1 + l2]``).
    l1, l2 : float
        Link lengths, m.
    r_body, r_ppu, r_link : float
        Body radius, PPU carriage radius, link half width, m.

    Returns
    -------
    float
        Surface distance of the body disc to the PPU disc and the four links
        (PPU -> elbow -> hand, elbows at +-gamma from the PPU->hand line with
        ``cos gamma = (l1^2 + r^2 - l2^2) / (2 l1 r)``), m; negative = overlap.

    Notes
    -----
    The plant's own top view (:func:`interface.clearance.clearances`, docs/plant.md), evaluated here only to
    tabulate :func:`body_half_angle` when the controller starts.
    """
    r = min(max(r, l2 - l1 + 1e-9), l1 + l2 - 1e-9)
    px, py = r * _cos(delta), r * _sin(delta)        # PPU, hand at the origin
    ex, ey = d, 0.0                                  # body centre
    ux, uy = -px / r, -py / r                        # PPU -> hand
    cg = max(-1.0, min(1.0, (l1 * l1 + r * r - l2 * l2) / (2.0 * l1 * r)))
    g = _acos(cg)
    c, s = _cos(g), _sin(g)
    e1x, e1y = px + l1 * (ux * c - uy * s), py + l1 * (ux * s + uy * c)
    e2x, e2y = px + l1 * (ux * c + uy * s), py + l1 * (-ux * s + uy * c)
    c_ppu, c_links = clearances(ex, ey, r_body, px, py, r_ppu, e1x, e1y, e2x, e2y, 0.0, 0.0, r_link)
    return min(c_ppu, c_links)


def body_half_angle(d: float, r: float, clear: float, l1: float, l2: float,
                    r_body: float, r_ppu: float, r_link: float) -> float:
    """Half width ``Delta_min`` of the arc of PPU directions the body excludes (C3).

    Parameters
    ----------
    d, r, l1, l2, r_body, r_ppu, r_link : float
        As :func:`arm_body_clearance`.
    clear : float
        Clearance to keep, m.

    Returns
    -------
    float
        Smallest ``Delta`` in ``[0, pi]`` with clearance >= ``clear`` at ``Delta``
        (bisection; the clearance grows as the PPU turns away from the body), rad.
        When the hand itself is too close to the body for ``clear`` (``d < r_body +
        r_link + clear``), the clearance aimed at is the one of the direction straight
        away from the body less 2 cm, so that an allowed arc always remains.
    """
    c_max = arm_body_clearance(d, _PI, r, l1, l2, r_body, r_ppu, r_link)
    clear = min(clear, c_max - 0.02)

    def ok(a):
        return arm_body_clearance(d, a, r, l1, l2, r_body, r_ppu, r_link) >= clear
    if ok(0.0):
        return 0.0
    lo, hi = 0.0, _PI
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        if ok(mid):
            hi = mid
        else:
            lo = mid
    return hi
