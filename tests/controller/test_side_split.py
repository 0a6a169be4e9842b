"""The side of the body a turn on the spot needs (F7, controller.side_split): scripted turns, no simulation."""
import math

import numpy as np
import pytest
from scipy import ndimage

from controller.reachability import elbows_array, feasible_mask
from controller.side_split import box_grid, carried, causal_sides, good_set, lag_offsets, propagate
from interface import geometry as geo
from interface.criteria import CLEARANCE_MIN
from plant.kinematics import elbows
from scripted_walks import turns

MIDDLE_Y = 0.5 * (geo.BOX_Y_MIN + geo.BOX_Y_MAX)


def test_elbows_array_is_the_plants_elbows():
    rng = np.random.default_rng(7)
    px, py = rng.uniform(0.5, 3.5, 200), rng.uniform(0.5, 3.5, 200)
    a = rng.uniform(-math.pi, math.pi, 200)
    r = rng.uniform(geo.R_I + 1e-3, geo.R_E - 1e-3, 200)
    hx, hy = px + r * np.cos(a), py + r * np.sin(a)
    got = np.array(elbows_array(px, py, hx, hy))
    want = np.array([elbows(px[i], py[i], hx[i], hy[i], geo.L1, geo.L2) for i in range(200)]).T
    assert np.allclose(got, want, atol=1e-12, rtol=0.0)


def test_a_turn_on_the_spot_with_the_hand_beyond_the_box_edge_needs_the_side_it_turns_to():
    # head 0.3 m inside x_max, hand 0.15 m beyond it (as the battery's turn_on_spot): the PPU is either
    # left (north) or right (south) of the hand; from the south the left turn leaves no admissible PPU
    # position, whatever the PPU's speed, and from the north the right turn
    head = (geo.BOX_X_MAX - 0.30, 0.5 * (geo.BOX_Y_MIN + geo.BOX_Y_MAX))
    r = causal_sides(turns(head), step=0.015)
    ys = [c["y"] for c in r["components"]]
    assert len(ys) == 2 and min(ys) < head[1] < max(ys)
    north, south = (0, 1) if ys[0] > ys[1] else (1, 0)
    assert r["empty_at_s"]["left"][south] is not None and r["empty_at_s"]["left"][north] is None
    assert r["empty_at_s"]["right"][north] is not None and r["empty_at_s"]["right"][south] is None
    # the wrong side is lost early in the turn (the hand swings back into the box only later)
    assert r["empty_at_s"]["left"][south] - r["t_split_s"] < 0.5 * math.pi / 1.5
    assert r["infeasible"]


@pytest.mark.parametrize("x_head", [0.5 * (geo.BOX_X_MIN + geo.BOX_X_MAX) - 0.3, geo.BOX_X_MAX - 0.6])
def test_the_same_turn_with_the_hand_inside_the_box_can_be_served_from_one_state(x_head):
    # in the middle of the box (the PPU can stay ahead of the hand), and at the edge with the hand 0.15 m
    # inside it (two sides again, but from either the PPU can follow either swing): not infeasible
    head = (x_head, 0.5 * (geo.BOX_Y_MIN + geo.BOX_Y_MAX))
    r = causal_sides(turns(head), step=0.015)
    assert not r["infeasible"]
    assert any(a is None and b is None for a, b in zip(r["empty_at_s"]["left"], r["empty_at_s"]["right"]))


def _left_back_right(head, hand_dist=0.45, rate=1.5, dt=0.01, stand=0.2):
    """One scripted walk: facing +x (hand ``hand_dist`` ahead), the user turns 180 degrees left on the spot,
    back, then 180 degrees right (as :func:`scripted_walks.turns`, the three turns in a row)."""
    n0, n1 = int(round(stand / dt)), int(round(math.pi / rate / dt))
    up = rate * dt * np.arange(1, n1 + 1)
    ang = np.concatenate([np.zeros(n0), up, math.pi - up, -up, np.full(n0, -math.pi)])
    hand = np.stack([head[0] + hand_dist * np.cos(ang), head[1] + hand_dist * np.sin(ang)], axis=1)
    return dict(t=dt * np.arange(len(ang)), hand=hand, head=np.tile(head, (len(ang), 1)), r_body=0.25), n0 + 2 * n1


def test_one_walk_that_turns_left_back_and_right_at_the_box_edge_cannot_be_passed_without_holding_back():
    # F9: the hand beyond x_max, the left turn needs the PPU north of the body and the right turn south of it
    # (F7); facing the edge again between the two, the two sides are apart (hand beyond the edge, body behind),
    # so no PPU, however fast, keeps the criteria through both: the region empties in the right turn, though
    # the good set never does and each turn alone passes
    head = (geo.BOX_X_MAX - 0.30, MIDDLE_Y)
    w, k_right = _left_back_right(head)
    r = carried(w, step=0.015)
    assert r["empty_at_s"] is not None and r["cells_start"] > 0 and r["cells_end"] == 0
    assert w["t"][k_right] < r["empty_at_s"] < w["t"][k_right] + 0.5 * math.pi / 1.5
    PX, PY = box_grid(0.015)
    assert all(good_set(w["hand"][k], w["head"][k], 0.25, PX, PY).any() for k in range(0, len(w["t"]), 5))
    for one in turns(head).values():
        assert carried(one, step=0.015)["empty_at_s"] is None
    # with the hand inside the box edge, the PPU can pass ahead of it from one side to the other
    w_in, _ = _left_back_right((geo.BOX_X_MAX - 0.60, MIDDLE_Y))
    assert carried(w_in, step=0.015)["empty_at_s"] is None


def test_the_walks_must_part():
    w = turns((2.0, 2.0))
    with pytest.raises(ValueError):
        causal_sides({"a": w["left"], "b": w["left"]})


# -- the handle lag (e_lag): the good set of (PPU, handle) pairs projected onto the PPU plane ----------------

def _static(PX, PY, hand, head, r_body=0.25):
    """The hand-at-goal good set straight from the static bound's mask, on the whole grid."""
    return feasible_mask(PX, PY, hand, head, geo.L1, geo.L2, r_body, 0.15, 0.02, 0.0, CLEARANCE_MIN)


def _hand_at_goal_sides(walks, step, min_cells=10):
    """(F7) as first written: the hand at its goal, the good set on the whole grid at every sample."""
    (na, a), (nb, b) = walks.items()
    ks = int(np.argmax(np.any(a["hand"] != b["hand"], axis=1)))
    PX, PY = box_grid(step)
    lab, n = ndimage.label(_static(PX, PY, a["hand"][ks - 1], a["head"][ks - 1]))
    masks = [lab == i for i in range(1, n + 1) if (lab == i).sum() >= min_cells]
    out = dict(t_split_s=float(a["t"][ks - 1]), empty_at_s={})
    for name, w in ((na, a), (nb, b)):
        Rs, empty = [m.copy() for m in masks], [None] * len(masks)
        for k in range(ks, len(w["t"])):
            lab, _ = ndimage.label(_static(PX, PY, w["hand"][k], w["head"][k]))
            for i, R in enumerate(Rs):
                if empty[i] is None:
                    keep = np.unique(lab[R & (lab > 0)])
                    Rs[i] = np.isin(lab, keep)
                    if not Rs[i].any():
                        empty[i] = float(w["t"][k])
        out["empty_at_s"][name] = empty
    out["components"] = [dict(cells=int(m.sum()), x=float(PX[m].mean()), y=float(PY[m].mean())) for m in masks]
    out["infeasible"] = not any(all(out["empty_at_s"][w][i] is None for w in (na, nb)) for i in range(len(masks)))
    return out


def test_the_handle_grid_is_the_lattice_in_the_lag_disc_goal_first():
    assert np.array_equal(lag_offsets(0.0, 0.03), np.zeros((1, 2)))
    o = lag_offsets(0.15, 0.05)
    d = np.hypot(*o.T)
    assert np.array_equal(o[0], [0.0, 0.0]) and np.all(np.diff(d) >= 0.0) and d.max() <= 0.15 + 1e-12
    # every point of the 5 cm lattice in the 15 cm disc (the disc's rim included), once
    ij = np.round(o / 0.05).astype(int)
    assert np.allclose(ij * 0.05, o, atol=1e-12, rtol=0.0)
    want = {(i, j) for i in range(-3, 4) for j in range(-3, 4) if i * i + j * j <= 9}
    assert set(map(tuple, ij)) == want and len(ij) == len(want)


def test_without_lag_the_good_set_is_the_static_bounds_set_on_the_whole_grid():
    PX, PY = box_grid(0.015)
    w = turns((geo.BOX_X_MAX - 0.30, MIDDLE_Y))["left"]
    for k in (0, 60, 120, len(w["t"]) - 1):
        want = _static(PX, PY, w["hand"][k], w["head"][k])
        assert want.any()
        assert np.array_equal(good_set(w["hand"][k], w["head"][k], 0.25, PX, PY), want)
        assert np.array_equal(good_set(w["hand"][k], w["head"][k], 0.25, PX, PY, e_lag=0.0, lag_step=0.02), want)


@pytest.mark.parametrize("x_head", [geo.BOX_X_MAX - 0.30, geo.BOX_X_MAX - 0.60])
def test_without_lag_the_sides_are_the_hand_at_goal_ones(x_head):
    # e_lag 0 (the default): the same split, components, times and verdict as the whole grid at every sample
    walks = turns((x_head, MIDDLE_Y))
    want = _hand_at_goal_sides(walks, 0.015)
    for got in (causal_sides(walks, step=0.015), causal_sides(walks, step=0.015, e_lag=0.0, lag_step=0.05)):
        assert got["e_lag_m"] == 0.0
        assert {k: got[k] for k in want} == want


def test_the_lagged_good_set_is_the_union_over_the_handle_grid():
    PX, PY = box_grid(0.015)
    w = turns((geo.BOX_X_MAX - 0.30, MIDDLE_Y))["left"]
    for k in (0, 90, 180):
        g, E = w["hand"][k], w["head"][k]
        want = np.zeros(PX.shape, dtype=bool)
        for o in lag_offsets(0.15, 0.05):
            want |= _static(PX, PY, (g[0] + o[0], g[1] + o[1]), E)
        got = good_set(g, E, 0.25, PX, PY, e_lag=0.15, lag_step=0.05)
        assert np.array_equal(got, want)
        assert (got & ~_static(PX, PY, g, E)).any()        # the lag adds PPU positions


def test_the_lagged_regions_are_those_of_the_whole_grid():
    # propagate evaluates the good set only round the region (a flood fill): the same regions as labelling
    # the whole grid's good set at every sample; started from one cell of each side, so that the first
    # sample fills the whole component from it
    step, lag = 0.025, dict(e_lag=0.15, lag_step=0.05)
    PX, PY = box_grid(step)
    w = turns((geo.BOX_X_MAX - 0.30, MIDDLE_Y))["left"]
    ks = int(round(0.2 / 0.01))
    lab, n = ndimage.label(good_set(w["hand"][ks - 1], w["head"][ks - 1], 0.25, PX, PY, **lag))
    comps = [lab == i for i in range(1, n + 1) if (lab == i).sum() >= 10]
    assert len(comps) == 2
    starts = []
    for c in comps:
        start = np.zeros_like(c)
        start.flat[np.flatnonzero(c)[c.sum() // 2]] = True
        starts.append(start)
    for start, comp in zip(starts, comps):
        assert np.array_equal(propagate(start, w["hand"][ks - 1:ks], w["head"][ks - 1:ks], 0.25, PX, PY, **lag)[1],
                              comp)
        R, empty = start, None
        for k in range(ks, len(w["t"])):
            lab, _ = ndimage.label(good_set(w["hand"][k], w["head"][k], 0.25, PX, PY, **lag))
            keep = np.unique(lab[R & (lab > 0)])
            R = np.isin(lab, keep)
            if not R.any():
                empty = k - ks
                break
        k_got, R_got = propagate(start, w["hand"][ks:], w["head"][ks:], 0.25, PX, PY, **lag)
        assert k_got == empty and np.array_equal(R_got, R)


def test_a_lag_joins_the_sides_when_the_handle_can_fall_back_to_where_the_ppu_passes_ahead_of_it():
    # the hand goal 5 cm closer to x_max than r_i: at the goal, the annulus round the hand is cut at the
    # box edge ahead of it and the body blocks it behind, two sides; 15 cm back towards the body the handle
    # leaves r_i + 10 cm to the edge and the PPU passes ahead of it: one set
    PX, PY = box_grid(0.015)
    hand = (geo.BOX_X_MAX - geo.R_I + 0.05, MIDDLE_Y)
    head = (hand[0] - 0.45, MIDDLE_Y)

    def parts(G):
        lab, n = ndimage.label(G)
        return [lab == i for i in range(1, n + 1) if (lab == i).sum() >= 10]

    at_goal = parts(good_set(hand, head, 0.25, PX, PY))
    ys = sorted(float(PY[m].mean()) for m in at_goal)
    assert len(at_goal) == 2 and ys[0] < MIDDLE_Y < ys[1]
    lagged = parts(good_set(hand, head, 0.25, PX, PY, e_lag=0.15, lag_step=0.03))
    assert len(lagged) == 1
    ahead = lagged[0] & (np.abs(PY - MIDDLE_Y) < 0.05)
    assert ahead.any() and PX[ahead].min() > hand[0] - 0.15 + geo.R_I - 0.02


def test_with_the_hand_beyond_the_box_edge_a_lag_keeps_the_split_and_loses_the_wrong_side_no_earlier():
    # the hand 20 cm beyond x_max (as the battery's turn_on_spot): 15 cm of lag leaves the handle 5 cm
    # beyond it, nothing ahead of the handle is in the box, so the sides stay apart and the turn still
    # loses the side it turns away from; the lagged good set holds the hand-at-goal one, so a region
    # lasts at least as long
    walks = turns((geo.BOX_X_MAX - 0.25, MIDDLE_Y))
    at_goal = causal_sides(walks, step=0.015)
    lagged = causal_sides(walks, step=0.015, e_lag=0.15, lag_step=0.05)
    assert lagged["e_lag_m"] == 0.15 and lagged["t_split_s"] == at_goal["t_split_s"]
    assert at_goal["infeasible"] and lagged["infeasible"]
    assert len(at_goal["components"]) == len(lagged["components"]) == 2

    def by_side(r):
        north, south = sorted(range(2), key=lambda i: -r["components"][i]["y"])
        return north, south

    def late(t):
        return math.inf if t is None else t

    for r in (at_goal, lagged):
        n_, s_ = by_side(r)
        assert r["components"][s_]["y"] < MIDDLE_Y < r["components"][n_]["y"]
        assert r["empty_at_s"]["left"][s_] is not None and r["empty_at_s"]["left"][n_] is None
        assert r["empty_at_s"]["right"][n_] is not None and r["empty_at_s"]["right"][s_] is None
    for i, j in zip(by_side(at_goal), by_side(lagged)):
        assert lagged["components"][j]["cells"] > at_goal["components"][i]["cells"]
        for w in ("left", "right"):
            assert late(lagged["empty_at_s"][w][j]) >= late(at_goal["empty_at_s"][w][i])
