"""A geometric bound that holds for every prepositioner: is there any PPU position that would do?

For a user's walk alone (the hand exactly at its goal, the head on its path), the set of PPU
positions that meet the battery's geometric criteria at time ``t`` is

    F(t) = { P in box :  r_i + band <= |P - D(t)| <= r_e - band,
                         clearance(body at E(t), arm from P to D(t)) >= c_min }        (B1)

(the box is the PPU's, the clearance that of :func:`interface.clearance.clearances`, the arm's
top view as the plant draws it).  Where ``F(t)`` is empty no prepositioner, however
clever and however fast its PPU, can meet the criteria at ``t``: the walk is infeasible there.
:func:`infeasible_time` evaluates (B1) on a grid of the box (numpy, vectorised).  The bound is
static and takes the hand exactly at its goal: it ignores the arm's speed limits and that the
handle may lag the goal by up to ``held_back_dist`` without the user counting as held back, so it
is a proof only for that idealised hand; the sound, speed-aware bound is
:mod:`controller.feasibility`.
"""
from __future__ import annotations

from typing import Dict

import numpy as np

from interface.clearance import clearances_array
from interface.criteria import CLEARANCE_MIN, NEAR_BAND
from interface.geometry import L1, L2


def elbows_array(px, py, hx, hy, l1: float = L1, l2: float = L2):
    """The elbows of the two link chains for PPU ``(px, py)`` and hand ``(hx, hy)`` over numpy arrays.

    The same geometry as :func:`plant.kinematics.elbows` (tested against it): the elbows at
    ``p + l1 (cos(phi +- gamma), sin(phi +- gamma))``, ``phi`` the direction PPU -> hand and
    ``cos gamma = (l1^2 + r^2 - l2^2) / (2 l1 r)``, radii clamped into the annulus.

    Returns
    -------
    (e1x, e1y, e2x, e2y) : ndarrays, m
    """
    dx, dy = hx - px, hy - py
    r = np.hypot(dx, dy)
    rr = np.where(r > 0.0, r, 1.0)
    ux, uy = np.where(r > 0.0, dx / rr, 1.0), np.where(r > 0.0, dy / rr, 0.0)
    rc = np.clip(r, l2 - l1, l1 + l2)
    c = np.clip((l1 * l1 + rc * rc - l2 * l2) / (2.0 * l1 * np.maximum(rc, 1e-12)), -1.0, 1.0)
    s = np.sqrt(1.0 - c * c)
    return (px + l1 * (ux * c - uy * s), py + l1 * (ux * s + uy * c),
            px + l1 * (ux * c + uy * s), py + l1 * (-ux * s + uy * c))


def feasible_mask(Px, Py, D, E, l1, l2, r_body, r_ppu, r_link, band=NEAR_BAND, c_min=CLEARANCE_MIN):
    """Which grid points ``(Px, Py)`` are in F (B1) for hand ``D`` and head ``E``.

    Parameters
    ----------
    Px, Py : ndarray
        PPU candidates (inside the box), m.
    D, E : (float, float)
        Hand and head (body centre), m.
    l1, l2, r_body, r_ppu, r_link : float
        Links, body and PPU radii, link half width, m.
    band : float
        Distance to keep from r_i and r_e, m.
    c_min : float
        Clearance to keep between body and arm, m.

    Returns
    -------
    ndarray of bool
    """
    r = np.hypot(D[0] - Px, D[1] - Py)
    r_i, r_e = l2 - l1, l1 + l2
    ok = (r >= r_i + band) & (r <= r_e - band)
    e1x, e1y, e2x, e2y = elbows_array(Px, Py, D[0], D[1], l1, l2)
    c_ppu, c_links = clearances_array(E[0], E[1], r_body, Px, Py, r_ppu, e1x, e1y, e2x, e2y, D[0], D[1], r_link)
    return ok & (c_ppu >= c_min) & (c_links >= c_min)


def infeasible_time(t, hand, head, box, l1, l2, r_body=0.25, r_ppu=0.15, r_link=0.02,
                    band=NEAR_BAND, c_min=CLEARANCE_MIN, grid=0.025) -> Dict[str, float]:
    """Time of a walk during which no PPU position in the box meets (B1).

    Parameters
    ----------
    t : ndarray
        Sample times, s (equally spaced).
    hand, head : ndarray, shape (n, 2)
        Hand goal and head at those times, m.
    box : (float, float, float, float)
        ``(x_min, x_max, y_min, y_max)`` of the PPU, m.
    l1, l2, r_body, r_ppu, r_link, band, c_min : float
        As :func:`feasible_mask`.
    grid : float
        Grid spacing of the PPU candidates, m.

    Returns
    -------
    dict
        ``infeasible_s`` (time with F empty), ``fraction`` (of the walk), ``first_s`` (first such
        time or nan), ``worst_margin_m`` (smallest over time of the largest annulus margin among
        the candidates that keep the body clear, negative where none does).
    """
    xs = np.arange(box[0], box[1] + 1e-9, grid)
    ys = np.arange(box[2], box[3] + 1e-9, grid)
    Px, Py = np.meshgrid(xs, ys)
    Px, Py = Px.ravel(), Py.ravel()
    dt = float(t[1] - t[0]) if len(t) > 1 else 0.0
    bad, first = 0, float("nan")
    r_i, r_e = l2 - l1, l1 + l2
    worst = np.inf
    for k in range(len(t)):
        D, E = hand[k], head[k]
        m = feasible_mask(Px, Py, D, E, l1, l2, r_body, r_ppu, r_link, -1.0, c_min)
        r = np.hypot(D[0] - Px[m], D[1] - Py[m])
        margin = float(np.minimum(r - r_i, r_e - r).max()) if m.any() else -1.0
        worst = min(worst, margin)
        if margin < band:
            bad += 1
            if first != first:
                first = float(t[k])
    T = float(t[-1] - t[0]) + dt
    return {"infeasible_s": bad * dt, "fraction": bad * dt / T if T > 0 else 0.0, "first_s": first,
            "worst_margin_m": worst}
