"""Pure geometry of the virtual ropes of the PPU prepositioner (paper Sec. III.C-D, eqs. 5-9).

Points (paper Figs. 4-5): head ``E``, hand ``D`` (the end-effector ``x_E``),
tail ``F``, PPU ``L``.  All functions work on plain floats (no numpy) so that
the per-step hot path of :class:`controller.prepositioner.Prepositioner` stays
cheap.

Sign convention of the head angle
---------------------------------
``kappa`` is the angle at ``E`` from the rope ``E->F`` to the arm ``E->D``,
measured counter-clockwise and wrapped to ``[0, 2 pi)``.  Walking straight
(tail behind, hand ahead) gives ``kappa = pi``; on a left (counter-clockwise)
curve the tail lies behind-left of the user and ``kappa > pi``; on a right
curve ``kappa < pi`` (Fig. 4).  Equivalently ``E->F = rot(E->D, -kappa)``.

The PPU lies at ``L = D + r_opt * rot(unit(D->E), lambda)`` (counter-clockwise
rotation by ``lambda``), with ``lambda = kappa`` (Sec. III.C).  For
``kappa = pi`` the PPU is on the line head->hand beyond the hand; for
``kappa > pi`` it is turned to the left of the walking direction, i.e. inside a
left curve, and for ``kappa < pi`` to the right, inside a right curve.
"""
from __future__ import annotations

import math

TWO_PI = 2.0 * math.pi
#: Below this distance a direction is taken as undefined, m.
EPS_DIST = 1e-9


def head_angle(ex, ey, dx, dy, fx, fy):
    """Signed head angle kappa at the head E between the rope E->F and the arm E->D.

    Parameters
    ----------
    ex, ey : float
        Head (or virtual head) position E, m.
    dx, dy : float
        Hand / end-effector position D, m.
    fx, fy : float
        Tail position F, m.

    Returns
    -------
    float
        kappa in [0, 2 pi), rad; pi when E->F or E->D is degenerate.

    Notes
    -----
    Paper Sec. III.C, Fig. 4: kappa = pi walking straight, > pi on a left
    curve, < pi on a right curve.
    """
    ax, ay = fx - ex, fy - ey
    bx, by = dx - ex, dy - ey
    if (ax * ax + ay * ay) <= EPS_DIST * EPS_DIST or (bx * bx + by * by) <= EPS_DIST * EPS_DIST:
        return math.pi
    k = math.atan2(ax * by - ay * bx, ax * bx + ay * by)
    return k + TWO_PI if k < 0.0 else k


def pull(leader_x, leader_y, fx, fy, length):
    """One follow-the-leader step of a rope of given length (the tractrix rule).

    When the follower F is farther than ``length`` from the leader, F is pulled
    along the straight line towards the leader until the rope is taut again;
    a slack rope leaves F where it is.

    Parameters
    ----------
    leader_x, leader_y : float
        Position of the end that is dragged (head, or hand for the head rope), m.
    fx, fy : float
        Position of the follower (tail, or virtual head), m.
    length : float
        Rope length, m (0 puts the follower on the leader).

    Returns
    -------
    fx, fy : float
        New follower position, m.
    taut : bool
        True when the rope was pulled (|leader - F| >= length afterwards).

    Notes
    -----
    This is the motion of the tail that eq. (7) expresses: the new tail lies on
    the line from the new head position to the old tail, so the rope turns by
    the angle chi at the old tail (eqs. 5-7).
    """
    vx, vy = fx - leader_x, fy - leader_y
    d = math.sqrt(vx * vx + vy * vy)
    if d <= length:
        return fx, fy, False
    if d <= EPS_DIST:
        return leader_x, leader_y, True
    s = length / d
    return leader_x + vx * s, leader_y + vy * s, True


def place_tail(ex, ey, dx, dy, kappa, dist):
    """Position of the tail at distance ``dist`` from E that makes the head angle ``kappa``.

    Parameters
    ----------
    ex, ey : float
        Head position E, m.
    dx, dy : float
        Hand position D, m (defines the direction E->D; must differ from E).
    kappa : float
        Wanted head angle, rad.
    dist : float
        Distance |E - F| to keep, m.

    Returns
    -------
    fx, fy : float
        Tail position with E->F = dist * rot(unit(E->D), -kappa), m.

    Notes
    -----
    Used to bound kappa on the rope state (Sec. III.D: kappa is bounded).
    """
    bx, by = dx - ex, dy - ey
    n = math.sqrt(bx * bx + by * by)
    if n <= EPS_DIST:
        return ex, ey
    bx, by = bx / n, by / n
    c, s = math.cos(kappa), math.sin(kappa)
    # rotate by -kappa
    return ex + dist * (c * bx + s * by), ey + dist * (-s * bx + c * by)


def bound_tail(ex, ey, dx, dy, fx, fy, kappa_min, kappa_max):
    """Bound the head angle on the rope state by moving the tail around the head.

    Parameters
    ----------
    ex, ey, dx, dy, fx, fy : float
        Head E, hand D, tail F, m.
    kappa_min, kappa_max : float
        Bounds of kappa, rad, with kappa_min <= pi <= kappa_max.

    Returns
    -------
    fx, fy : float
        Tail position (moved, same distance |E - F|, when kappa was out of bounds), m.
    kappa : float
        The head angle of the returned tail, within the bounds, rad.
    bounded : bool
        True when the tail had to be moved.

    Notes
    -----
    Paper Sec. III.D / IV.B: 2 pi/3 < kappa < 4 pi/3.  Bounding only the output
    would let the rope state keep turning, and with a rope longer than the path
    radius kappa then sweeps the whole circle; bounding the state keeps the tail
    where the bounded angle puts it.
    """
    k = head_angle(ex, ey, dx, dy, fx, fy)
    if kappa_min <= k <= kappa_max:
        return fx, fy, k, False
    kb = kappa_min if k < kappa_min else kappa_max
    vx, vy = fx - ex, fy - ey
    dist = math.sqrt(vx * vx + vy * vy)
    nfx, nfy = place_tail(ex, ey, dx, dy, kb, dist)
    return nfx, nfy, kb, True


def ppu_direction(dx, dy, ex, ey, lam, fallback_x=1.0, fallback_y=0.0):
    """Unit vector from the hand D to the PPU reference: unit(D->E) turned by ``lam``.

    Parameters
    ----------
    dx, dy : float
        Hand position D, m.
    ex, ey : float
        Head position E, m.
    lam : float
        Hand angle lambda (= kappa), rad, counter-clockwise.
    fallback_x, fallback_y : float
        Unit direction D->E to use when D and E coincide.

    Returns
    -------
    ux, uy : float
        Unit direction from the hand to the PPU reference.

    Notes
    -----
    Sec. III.C: the PPU is placed so that the angle at the hand is lambda =
    kappa; the counter-clockwise rotation puts it inside the curve (Fig. 4).
    """
    bx, by = ex - dx, ey - dy
    n = math.sqrt(bx * bx + by * by)
    if n <= EPS_DIST:
        bx, by = fallback_x, fallback_y
    else:
        bx, by = bx / n, by / n
    c, s = math.cos(lam), math.sin(lam)
    return c * bx - s * by, s * bx + c * by


def startup_weight(dist, blend_length):
    """Weight in [0, 1] of the rope's curvature during start-up (smoothstep of |E - F|).

    Parameters
    ----------
    dist : float
        Current distance |E - F| between head and tail, m.
    blend_length : float
        Distance over which the weight rises from 0 to 1, m (0: always 1).

    Returns
    -------
    float
        ``3 s^2 - 2 s^3`` with ``s = min(1, dist / blend_length)``.

    Notes
    -----
    Start-up design (not in the paper): the tail starts at the head with a
    slack rope, and lambda = pi + w (kappa - pi) so that a very short chord
    (undefined direction) does not steer the PPU.
    """
    if blend_length <= 0.0:
        return 1.0
    s = dist / blend_length
    if s >= 1.0:
        return 1.0
    return s * s * (3.0 - 2.0 * s)


def virtual_head_step(hx, hy, dx_old, dy_old, dx, dy, length, r_safety):
    """Advance the virtual head attached to the hand by a rope with a safety region.

    Parameters
    ----------
    hx, hy : float
        Virtual head position before the step, m.
    dx_old, dy_old : float
        Hand position before the step, m.
    dx, dy : float
        Hand position after the step, m.
    length : float
        Length L_head of the rope hand -> virtual head, m (paper: 0.5 m).
    r_safety : float
        Radius of the safety region around the virtual head, m (paper: 0.3 m).

    Returns
    -------
    hx, hy : float
        New virtual head position, m.
    sx, sy : float
        Rigid shift applied by the safety region (also to be applied to the
        tail), m; zero when the region was not entered.

    Notes
    -----
    Sec. III.D and IV.B: the virtual head is dragged by the hand like the tail
    by the head (rope rule of eq. 7).  When the hand would enter the safety
    region (closer than r_safety), the virtual head and the tail move parallel
    to the hand, as if rigidly connected, so |hand - virtual head| keeps its
    previous value.
    """
    vx, vy = hx - dx, hy - dy
    if vx * vx + vy * vy < r_safety * r_safety:
        sx, sy = dx - dx_old, dy - dy_old
        return hx + sx, hy + sy, sx, sy
    nhx, nhy, _ = pull(dx, dy, hx, hy, length)
    return nhx, nhy, 0.0, 0.0


def kappa_next_eq5_7(kappa0, dalpha, ds, length):
    """Head angle after one walking increment, by the paper's closed form (eqs. 5-7).

    Parameters
    ----------
    kappa0 : float
        Head angle before the step, rad (taut rope |E0 - F0| = length).
    dalpha : float
        Change of the user's orientation in the step, rad (eq. 6: ds / rho).
    ds : float
        Walked distance, m, along the new heading (the direction of E1->D1).
    length : float
        Rope length L, m (> 0).

    Returns
    -------
    float
        kappa_1 = kappa_0 + dalpha + chi, rad.

    Notes
    -----
    Eq. (7) gives |chi| = arccos((L - ds cos(kappa0 + dalpha)) / (L + dL)),
    with L + dL = |E1 - F0| from the law of cosines.  The paper prints no sign;
    geometrically chi relaxes kappa towards pi, so chi carries the sign of
    sin(kappa0 + dalpha) (assumption A-P2 in docs/prepositioner.md).
    """
    th = kappa0 + dalpha
    c = math.cos(th)
    lp = math.sqrt(max(length * length + ds * ds - 2.0 * length * ds * c, 0.0))
    if lp <= EPS_DIST:
        return math.pi
    arg = (length - ds * c) / lp
    arg = 1.0 if arg > 1.0 else (-1.0 if arg < -1.0 else arg)
    chi = math.copysign(math.acos(arg), math.sin(th))
    return kappa0 + dalpha + chi
