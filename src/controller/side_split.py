"""Which side of the body the PPU must be on before a turn on the spot shows its direction (F7).

A user who walks head-on to a box edge and stops with the hand beyond it leaves the PPU two places:
beside the body on the left or on the right of the hand (ahead of the hand is outside the box, behind it
is the body).  When the user then turns on the spot, the hand swings round the head towards one of
them; from the other, the PPU would have to pass ahead of the hand (outside the box) or through the
body.  This module makes that precise with the hand exactly at its goal and **no limit on the PPU's
speed**: the *good set* of PPU positions at a sample,

    G(t) = {p in the PPU box : r_i + band <= |g(t) - p| <= r_e - band,  c(p; g(t), E(t)) >= c_min}   (F7)

(``g`` the hand goal, ``E`` the head, ``c`` the plant's clearance of the body disc to the PPU disc and
the four links, :func:`interface.clearance.clearances_array`) on a grid over the box, and the part of it
a PPU can be in at each sample when it starts in a given connected component ``R_0`` of ``G`` at one time:

    R_k = union of the connected components of G(t_k) that meet R_(k-1).

A continuously moving PPU, however fast, cannot leave the component it is in between two samples
unless the set itself changes (the walk moves a few millimetres per 10 ms sample, the grid is 1 cm),
so ``R_k`` empty means that no prepositioner starting in ``R_0`` keeps the criteria's clearance, stops
and box to the end; and when two walks agree up to a time and each component of the good set then
empties on one of them, **no causal prepositioner passes both** with the handle at its goal (the
criteria still let the handle lag its goal by up to 15 cm, which this leaves out).
"""
from __future__ import annotations

from typing import Dict, Optional, Sequence, Tuple

import numpy as np

from interface import geometry as geo
from interface.criteria import CLEARANCE_MIN

from .reachability import feasible_mask


def box_grid(step: float = 0.01, box: Sequence[float] = (geo.BOX_X_MIN, geo.BOX_X_MAX, geo.BOX_Y_MIN,
                                                           geo.BOX_Y_MAX)):
    """PPU positions on a grid of ``step`` over the (closed) box: ``(PX, PY)``, arrays indexed ``[ix, iy]``."""
    xs = np.arange(box[0], box[1] + 1e-9, step)
    ys = np.arange(box[2], box[3] + 1e-9, step)
    return np.meshgrid(xs, ys, indexing="ij")


def good_set(hand, head, r_body: float, PX, PY, c_min: float = CLEARANCE_MIN, band: float = 0.0,
             r_ppu: float = 0.15, r_link: float = 0.02):
    """The good set (F7) at one sample: grid points whose PPU keeps ``c_min`` to the body and the stops.

    Parameters
    ----------
    hand, head : (float, float)
        Hand goal and head (body centre), m.
    r_body, r_ppu, r_link : float
        Body radius, PPU carriage radius, link half width (the plant's), m.
    PX, PY : ndarray
        PPU positions (:func:`box_grid`).
    c_min, band : float
        Clearance to keep, distance to keep from ``r_i`` and ``r_e``, m.

    The static bound's set (:func:`controller.reachability.feasible_mask`) at the box's grid points.
    """
    return feasible_mask(PX, PY, hand, head, geo.L1, geo.L2, r_body, r_ppu, r_link, band, c_min)


def propagate(start, hands, heads, r_body: float, PX, PY, **kw) -> Tuple[Optional[int], np.ndarray]:
    """Carry the region ``start`` (a mask) through the samples: ``R_k`` of (F7), PPU speed unlimited.

    Returns
    -------
    (k_empty, R) : the first sample index at which the region is empty (None if it never is) and the
    last region.
    """
    from scipy import ndimage

    R = np.asarray(start, dtype=bool)
    for k in range(len(hands)):
        G = good_set(hands[k], heads[k], r_body, PX, PY, **kw)
        lab, _ = ndimage.label(G)
        keep = np.unique(lab[R & G])
        R = np.isin(lab, keep[keep > 0])
        if not R.any():
            return k, R
    return None, R


def causal_sides(walks: Dict[str, dict], step: float = 0.01, min_cells: int = 10, **kw) -> dict:
    """Whether one PPU state at the last common sample of two walks can serve both (F7).

    Parameters
    ----------
    walks : dict
        name -> ``dict(t, hand, head, r_body)`` (e.g. :func:`controller.feasibility.walk_samples`),
        two walks that agree up to a sample and differ after it.
    step : float
        Grid step over the box, m.
    min_cells : int
        Components of the good set smaller than this at the split are left out (single cells the
        grid cuts off a larger component's edge).

    Returns
    -------
    dict
        ``t_split_s`` (the last common sample), ``components`` (per component at the split: cells and
        mean position), ``empty_at_s`` (per walk, per component: the time its region empties, or None),
        ``infeasible`` (no component survives both walks).
    """
    (na, a), (nb, b) = walks.items()
    m = min(len(a["t"]), len(b["t"]))
    diff = ((np.hypot(*(np.asarray(a["hand"][:m]) - b["hand"][:m]).T) > 1e-9)
            | (np.hypot(*(np.asarray(a["head"][:m]) - b["head"][:m]).T) > 1e-9))
    ks = int(np.argmax(diff)) if diff.any() else 0
    if ks < 1:
        raise ValueError(f"walks {na} and {nb} must start alike and differ later")
    from scipy import ndimage

    PX, PY = box_grid(step)
    rb = max(a["r_body"], b["r_body"])
    lab, n = ndimage.label(good_set(a["hand"][ks - 1], a["head"][ks - 1], rb, PX, PY, **kw))
    comps = [i for i in range(1, n + 1) if (lab == i).sum() >= min_cells]
    out = dict(t_split_s=float(a["t"][ks - 1]), components=[], empty_at_s={na: [], nb: []})
    both = False
    for i in comps:
        mask = lab == i
        out["components"].append(dict(cells=int(mask.sum()), x=float(PX[mask].mean()), y=float(PY[mask].mean())))
        alive = True
        for name, w in ((na, a), (nb, b)):
            k, _ = propagate(mask, w["hand"][ks:], w["head"][ks:], rb, PX, PY, **kw)
            out["empty_at_s"][name].append(None if k is None else float(w["t"][ks + k]))
            alive = alive and k is None
        both = both or alive
    out["infeasible"] = not both
    return out
