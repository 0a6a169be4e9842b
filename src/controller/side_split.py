"""Which side of the body the PPU must be on before a turn on the spot shows its direction (F7).

A user who walks head-on to a box edge and stops with the hand beyond it leaves the PPU two places:
beside the body on the left or on the right of the hand (ahead of the hand is outside the box, behind it
is the body).  When the user then turns on the spot, the hand swings round the head towards one of
them; from the other, the PPU would have to pass ahead of the hand (outside the box) or through the
body.  This module makes that precise with **no limit on the PPU's speed**: with the hand exactly at its
goal, the *good set* of PPU positions at a sample is

    G(t) = {p in the PPU box : r_i + band <= |g(t) - p| <= r_e - band,  c(p; g(t), E(t)) >= c_min}   (F7)

(``g`` the hand goal, ``E`` the head, ``c`` the plant's clearance of the body disc to the PPU disc and
the four links, :func:`interface.clearance.clearances_array`) on a grid over the box, and the part of it
a PPU can be in at each sample when it starts in a given connected component ``R_0`` of ``G`` at one time:

    R_k = union of the connected components of G(t_k) that meet R_(k-1).

A continuously moving PPU, however fast, cannot leave the component it is in between two samples
unless the set itself changes (the walk moves a few millimetres per 10 ms sample, the grid is 1 cm),
so ``R_k`` empty means that no prepositioner starting in ``R_0`` keeps the criteria's clearance, stops
and box to the end; and when two walks agree up to a time and each component of the good set then
empties on one of them, **no causal prepositioner passes both**.  On one walk alone (F9,
:func:`carried`), ``R_0 = G(0)`` whole: a passing run is in ``G`` at every sample (or holds the user back,
or breaks a criterion), so ``R_k`` empty means that **no prepositioner, however fast and whatever it knows
of the walk, passes it without holding the user back** (the handle more than ``e_lag`` off its goal).

**Handle lag** (``e_lag``).  The criteria let the handle lag its goal by up to ``held_back_dist`` before
the user counts as held back.  With ``e_lag > 0`` the good set is the projection onto the PPU plane of
the good set of (PPU, handle) pairs with the handle within ``e_lag`` of the goal,

    G_lag(t) = {p : some h with |h - g(t)| <= e_lag has r_i + band <= |h - p| <= r_e - band,
                c(p; h, E(t)) >= c_min},

the handle ``h`` taken on a grid of ``lag_step`` over that disc (the goal itself included).  A PPU and
handle moving continuously stay in one component of the (PPU, handle) set, and the projection of a
connected set is connected, so they stay in one component of ``G_lag``: carrying components of the
projection is still a superset of what a PPU can reach, and an empty ``R_k`` still proves the walk
lost from ``R_0``.  The handle grid samples the disc, so the union can have speckles (single cells
good for one grid handle only); they do not decide the split (components under ``min_cells`` are
left out), and the verdict should not change with a finer ``lag_step`` (checked for the battery's
pair, 0.03 against 0.02 m).  ``e_lag = 0`` is the hand at its goal, as (F7) above.

Only the grid within ``r_e - band + e_lag`` of the goal can be good, and a region moves little between
samples, so :func:`propagate` evaluates the good set only on the region, a ring round it, and as far as
the components meeting it reach (a flood fill): the same ``R_k`` as the whole grid, a fraction of the work.
"""
from __future__ import annotations

from functools import lru_cache
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from interface import geometry as geo
from interface.criteria import CLEARANCE_MIN

from .feasibility import split_sample
from .reachability import feasible_mask

#: Largest number of (PPU, handle) pairs evaluated at once (memory of the vectorised clearance).
_CHUNK = 1 << 17


def box_grid(step: float = 0.01, box: Sequence[float] = (geo.BOX_X_MIN, geo.BOX_X_MAX, geo.BOX_Y_MIN,
                                                           geo.BOX_Y_MAX)):
    """PPU positions on a grid of ``step`` over the (closed) box: ``(PX, PY)``, arrays indexed ``[ix, iy]``."""
    xs = np.arange(box[0], box[1] + 1e-9, step)
    ys = np.arange(box[2], box[3] + 1e-9, step)
    return np.meshgrid(xs, ys, indexing="ij")


@lru_cache(maxsize=8)
def _handle_grid(e_lag: float, lag_step: float):
    """:func:`lag_offsets` and :func:`_neighbours` of them (computed once per lag)."""
    offs = lag_offsets(e_lag, lag_step)
    offs.setflags(write=False)
    nb = _neighbours(offs)
    nb.setflags(write=False)
    return offs, nb


def lag_offsets(e_lag: float = 0.0, lag_step: float = 0.03) -> np.ndarray:
    """Handle positions relative to the goal: the grid of ``lag_step`` within ``e_lag``, shape ``(K, 2)``, m.

    The goal itself (offset 0) first, then by distance (then direction); only the goal for ``e_lag <= 0``.
    """
    if e_lag <= 0.0:
        return np.zeros((1, 2))
    if lag_step <= 0.0:
        raise ValueError(f"lag_step must be positive, got {lag_step}")
    n = int(np.floor(e_lag / lag_step + 1e-9))
    ox, oy = np.meshgrid(lag_step * np.arange(-n, n + 1), lag_step * np.arange(-n, n + 1), indexing="ij")
    ox, oy = ox.ravel(), oy.ravel()
    d = np.hypot(ox, oy)
    keep = d <= e_lag + 1e-9
    ox, oy, d = ox[keep], oy[keep], d[keep]
    order = np.lexsort((np.arctan2(oy, ox), d))
    return np.stack([ox[order], oy[order]], axis=1)


def _first_good(n, ci, oi, cx, cy, hx, hy, head, r_body, c_min, band, r_ppu, r_link):
    """Per PPU position ``(cx[i], cy[i])`` (``n`` of them), the first handle ``(hx[k], hy[k])`` of the pairs
    ``(ci, oi)`` (sorted by position) that is good (F7's conditions,
    :func:`controller.reachability.feasible_mask`), or -1."""
    r_i, r_e = geo.L2 - geo.L1, geo.L1 + geo.L2
    d = np.hypot(hx[oi] - cx[ci], hy[oi] - cy[ci])        # feasible_mask's annulus test first (cheap)
    f = (d >= r_i + band) & (d <= r_e - band)
    ci, oi = ci[f], oi[f]
    ok = feasible_mask(cx[ci], cy[ci], (hx[oi], hy[oi]), head, geo.L1, geo.L2, r_body, r_ppu, r_link, band, c_min)
    out = np.full(n, -1, dtype=np.int32)
    u, at = np.unique(ci[ok], return_index=True)
    out[u] = oi[ok][at]
    return out


def _neighbours(offs) -> np.ndarray:
    """Per handle offset, the indices of its neighbours on the handle grid (8 at most, -1 padding)."""
    if len(offs) == 1:
        return np.full((1, 1), -1, dtype=np.int64)
    gap = np.hypot(offs[:, None, 0] - offs[None, :, 0], offs[:, None, 1] - offs[None, :, 1])
    near = (gap <= 1.5 * float(np.sort(gap[0])[1])) & ~np.eye(len(offs), dtype=bool)
    out = np.full((len(offs), max(1, int(near.sum(axis=1).max()))), -1, dtype=np.int64)
    for k, row in enumerate(near):
        j = np.flatnonzero(row)
        out[k, :j.size] = j
    return out


def _good_cells(px, py, hand, head, r_body, e_lag, lag_step, first, c_min, band, r_ppu, r_link):
    """Which PPU positions ``(px, py)`` (1-D) are good for some handle ``hand + offs[k]`` (``offs`` the
    :func:`lag_offsets` of ``e_lag``, ``lag_step``).

    ``first`` (per position, an index into ``offs``) is tried first (the offset that worked at the last
    sample), then its neighbours on the handle grid, then the others, each only where the ones before
    fail.  Returns ``(good, which)``: ``which`` the index of an offset that works (-1 where none does).
    ``good`` does not depend on ``first``.
    """
    n = px.size
    which = np.full(n, -1, dtype=np.int32)
    offs, nb = _handle_grid(float(e_lag), float(lag_step))
    K = len(offs)
    e_max = float(np.hypot(offs[:, 0], offs[:, 1]).max())
    r_i, r_e = geo.L2 - geo.L1, geo.L1 + geo.L2
    # necessary whatever the handle: the PPU disc clear of the body (the same expression as
    # clearances_array's), the goal within the annulus widened by the lag
    r0 = np.hypot(hand[0] - px, hand[1] - py)
    live = ((np.hypot(head[0] - px, head[1] - py) - r_body - r_ppu >= c_min)
            & (r0 >= r_i + band - e_max - 1e-9) & (r0 <= r_e - band + e_max + 1e-9))
    idx = np.flatnonzero(live)
    if K == 1:   # the hand at its goal
        which[idx[feasible_mask(px[idx], py[idx], hand, head, geo.L1, geo.L2, r_body, r_ppu, r_link, band,
                                c_min)]] = 0
        return which >= 0, which
    hx, hy = hand[0] + offs[:, 0], hand[1] + offs[:, 1]
    kw = dict(head=head, r_body=r_body, c_min=c_min, band=band, r_ppu=r_ppu, r_link=r_link)
    per = max(1, _CHUNK // K)
    for s in range(0, idx.size, per):
        cells = idx[s:s + per]
        t = np.asarray(first)[cells]
        # 1: the hint
        wh = _first_good(cells.size, np.arange(cells.size), t, px[cells], py[cells], hx, hy, **kw)
        which[cells] = wh
        cells, t = cells[wh < 0], t[wh < 0]
        if not cells.size:
            continue
        # 2: its neighbours on the handle grid
        o = nb[t]
        ci, oi = np.nonzero(o >= 0)
        wh = _first_good(cells.size, ci, o[ci, oi], px[cells], py[cells], hx, hy, **kw)
        which[cells] = wh
        cells, t, o = cells[wh < 0], t[wh < 0], o[wh < 0]
        if not cells.size:
            continue
        # 3: the others
        m = np.ones((cells.size, K), dtype=bool)
        r = np.arange(cells.size)
        m[r, t] = False
        for j in range(o.shape[1]):
            m[r, o[:, j]] &= o[:, j] < 0
        ci, oi = np.nonzero(m)
        which[cells] = _first_good(cells.size, ci, oi, px[cells], py[cells], hx, hy, **kw)
    return which >= 0, which


def good_set(hand, head, r_body: float, PX, PY, c_min: float = CLEARANCE_MIN, band: float = 0.0,
             r_ppu: float = 0.15, r_link: float = 0.02, e_lag: float = 0.0, lag_step: float = 0.03):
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
    e_lag, lag_step : float
        The handle anywhere within ``e_lag`` of the goal, on a grid of ``lag_step`` (:func:`lag_offsets`),
        m; ``e_lag`` 0: the hand at its goal.

    With ``e_lag`` 0, the static bound's set (:func:`controller.reachability.feasible_mask`) at the box's
    grid points; else the union of those sets over the handle positions (the projection of the (PPU,
    handle) good set, ``G_lag`` of the module's docstring).
    """
    PX, PY = np.asarray(PX, dtype=float), np.asarray(PY, dtype=float)
    ok, _ = _good_cells(PX.ravel(), PY.ravel(), hand, head, r_body, e_lag, lag_step,
                        np.zeros(PX.size, dtype=np.int32), c_min, band, r_ppu, r_link)
    return ok.reshape(PX.shape)


def _carry(starts, hands, heads, r_body: float, PX, PY, c_min: float = CLEARANCE_MIN, band: float = 0.0,
           r_ppu: float = 0.15, r_link: float = 0.02, e_lag: float = 0.0,
           lag_step: float = 0.03) -> List[Tuple[Optional[int], np.ndarray]]:
    """:func:`propagate` of several regions through the same samples at once (the good set is shared)."""
    from scipy import ndimage

    cross = ndimage.generate_binary_structure(2, 1)     # ndimage.label's connectivity
    offs, _ = _handle_grid(float(e_lag), float(lag_step))
    xs, ys = PX[:, 0], PY[0, :]
    if not (np.all(PX == xs[:, None]) and np.all(PY == ys[None, :])):
        raise ValueError("PX, PY must be a grid indexed [ix, iy] (box_grid)")
    reach = geo.L1 + geo.L2 - band + float(np.hypot(offs[:, 0], offs[:, 1]).max()) + 1e-9
    Rs = [np.array(s, dtype=bool) for s in starts]
    k_empty: List[Optional[int]] = [None] * len(Rs)
    first = np.zeros(PX.shape, dtype=np.int32)    # per cell, the handle offset that worked last
    for k in range(len(hands)):
        live = [j for j in range(len(Rs)) if k_empty[j] is None]
        if not live:
            break
        g, E = hands[k], heads[k]
        i0, i1 = np.searchsorted(xs, g[0] - reach, "left"), np.searchsorted(xs, g[0] + reach, "right")
        j0, j1 = np.searchsorted(ys, g[1] - reach, "left"), np.searchsorted(ys, g[1] + reach, "right")
        sl = (slice(i0, i1), slice(j0, j1))      # nothing outside it can be good
        U = np.zeros((i1 - i0, j1 - j0), dtype=bool)
        for j in live:
            U |= Rs[j][sl]
        seen = np.zeros_like(U)
        good = np.zeros_like(U)
        need = ndimage.binary_dilation(U, cross, iterations=1) if U.any() else U
        while True:   # flood fill: the components of the good set that meet the regions, and their rim
            a, b = np.nonzero(need & ~seen)
            if a.size:
                ok, wh = _good_cells(xs[i0 + a], ys[j0 + b], g, E, r_body, e_lag, lag_step,
                                     first[i0 + a, j0 + b], c_min, band, r_ppu, r_link)
                seen[a, b] = True
                good[a[ok], b[ok]] = True
                first[i0 + a[ok], j0 + b[ok]] = wh[ok]
            lab, n = ndimage.label(good)
            lut = np.zeros(n + 1, dtype=bool)
            lut[lab[U & good]] = True
            lut[0] = False
            comp = lut[lab]
            if not (ndimage.binary_dilation(comp, cross) & ~seen).any():
                break
            need = ndimage.binary_dilation(comp, cross, iterations=2)
        for j in live:
            lut = np.zeros(n + 1, dtype=bool)
            lut[lab[Rs[j][sl] & good]] = True
            lut[0] = False
            new = lut[lab]
            Rs[j][...] = False
            Rs[j][sl] = new
            if not new.any():
                k_empty[j] = k
    return list(zip(k_empty, Rs))


def propagate(start, hands, heads, r_body: float, PX, PY, e_lag: float = 0.0, lag_step: float = 0.03,
              **kw) -> Tuple[Optional[int], np.ndarray]:
    """Carry the region ``start`` (a mask) through the samples: ``R_k`` of (F7), PPU speed unlimited.

    ``e_lag``, ``lag_step``: the handle within ``e_lag`` of its goal (:func:`good_set`); ``kw``: the other
    options of :func:`good_set`.  The good set is evaluated only where it decides ``R_k`` (the region,
    its rim and the components meeting it): the same regions as on the whole grid.

    Returns
    -------
    (k_empty, R) : the first sample index at which the region is empty (None if it never is) and the
    last region.
    """
    return _carry([start], hands, heads, r_body, np.asarray(PX, dtype=float), np.asarray(PY, dtype=float),
                  e_lag=e_lag, lag_step=lag_step, **kw)[0]


def carried(w: dict, step: float = 0.01, e_lag: float = 0.0, lag_step: float = 0.03, **kw) -> dict:
    """The good set of one walk carried from its start to its end (F9), PPU speed unlimited.

    Parameters
    ----------
    w : dict
        ``dict(t, hand, head, r_body)`` (e.g. :func:`cosim.battery.samples.walk_samples`).
    step : float
        Grid step over the box, m.
    e_lag, lag_step : float
        The handle within ``e_lag`` of its goal, on a grid of ``lag_step`` (:func:`good_set`), m.
    kw
        The other options of :func:`good_set` (``c_min``, ``band``, ``r_ppu``, ``r_link``).

    Returns
    -------
    dict
        ``empty_at_s`` (the first sample at which ``R_k`` is empty, or None: the walk may be passable),
        ``cells_start`` (of ``G(0) = R_0``), ``cells_end`` (of the last ``R_k``), ``e_lag_m``, ``lag_step_m``.

    Notes
    -----
    ``R_0`` is all of ``G(0)``: whatever state a run starts in, it must be in ``G`` at each sample to keep
    the clearance, the stops and the handle within ``e_lag``, and a continuously moving PPU stays in one
    component of it (module docstring).  So an empty ``R_k`` shows that every run holds the user back
    (the handle beyond ``e_lag``) or breaks a hard criterion at some sample up to ``t_k``; whether the
    criteria's held-back allowance (1 % of the run) can bridge it, this does not say (the PPU's speed is
    unlimited, so one held sample could let it jump).  Judged at the sample instants, on the grid
    points, the handle on its grid: a bridge thinner than a cell could be missed (F7's caveats).
    """
    PX, PY = box_grid(step)
    start = good_set(w["hand"][0], w["head"][0], w["r_body"], PX, PY, e_lag=e_lag, lag_step=lag_step, **kw)
    k, R = _carry([start], w["hand"], w["head"], w["r_body"], PX, PY, e_lag=e_lag, lag_step=lag_step, **kw)[0]
    return dict(empty_at_s=None if k is None else float(w["t"][k]), cells_start=int(start.sum()),
                cells_end=int(R.sum()), e_lag_m=float(e_lag), lag_step_m=float(lag_step))


def causal_sides(walks: Dict[str, dict], step: float = 0.01, min_cells: int = 10, e_lag: float = 0.0,
                 lag_step: float = 0.03, **kw) -> dict:
    """Whether one PPU state at the last common sample of two walks can serve both (F7).

    Parameters
    ----------
    walks : dict
        name -> ``dict(t, hand, head, r_body)`` (e.g. :func:`cosim.battery.samples.walk_samples`),
        two walks that agree up to a sample and differ after it.
    step : float
        Grid step over the box, m.
    min_cells : int
        Components of the good set smaller than this at the split are left out (single cells the
        grid cuts off a larger component's edge, or speckles of the handle grid).
    e_lag, lag_step : float
        The handle within ``e_lag`` of its goal, on a grid of ``lag_step`` (:func:`good_set`), m.

    Returns
    -------
    dict
        ``t_split_s`` (the last common sample), ``components`` (per component at the split: cells and
        mean position), ``empty_at_s`` (per walk, per component: the time its region empties, or None),
        ``infeasible`` (no component survives both walks), ``e_lag_m`` and ``lag_step_m`` (the lag assumed).
    """
    (na, a), (nb, b) = walks.items()
    ks = split_sample(a, b)
    if ks < 1:
        raise ValueError(f"walks {na} and {nb} must start alike and differ later")
    from scipy import ndimage

    PX, PY = box_grid(step)
    rb = max(a["r_body"], b["r_body"])
    lag = dict(e_lag=e_lag, lag_step=lag_step)
    lab, n = ndimage.label(good_set(a["hand"][ks - 1], a["head"][ks - 1], rb, PX, PY, **lag, **kw))
    masks = [mask for mask in (lab == i for i in range(1, n + 1)) if mask.sum() >= min_cells]
    out = dict(t_split_s=float(a["t"][ks - 1]),
               components=[dict(cells=int(mask.sum()), x=float(PX[mask].mean()), y=float(PY[mask].mean()))
                           for mask in masks],
               empty_at_s={na: [], nb: []}, e_lag_m=float(e_lag), lag_step_m=float(lag_step))
    alive = [True] * len(masks)
    for name, w in ((na, a), (nb, b)):
        for i, (k, _) in enumerate(_carry(masks, w["hand"][ks:], w["head"][ks:], rb, PX, PY, **lag, **kw)):
            out["empty_at_s"][name].append(None if k is None else float(w["t"][ks + k]))
            alive[i] = alive[i] and k is None
    out["infeasible"] = not any(alive)
    return out
