"""The relaxed level of method 4 (C9): its shortcuts choose what the plain search chooses."""
from __future__ import annotations

import copy
import math
import random

import pytest

from controller import relaxed as R
from controller.prepositioner import Prepositioner
from interface import geometry as g


def _planner():
    p = Prepositioner(method=4)
    p.initialize()
    return p._planner


def _scenes(n, seed):
    """Users at the box's edges and corners with the hand beyond them, and inside the box."""
    rng = random.Random(seed)
    for _ in range(n):
        # the head near an edge or a corner of the PPU box (or anywhere on the floor)
        ex = rng.choice((g.BOX_X_MIN, g.BOX_X_MAX, rng.uniform(0.5, 3.5))) + rng.uniform(-0.2, 0.2)
        ey = rng.choice((g.BOX_Y_MIN, g.BOX_Y_MAX, rng.uniform(0.3, 3.7))) + rng.uniform(-0.2, 0.2)
        a = rng.uniform(-math.pi, math.pi)
        dh = rng.uniform(0.2, 0.6)                   # hand ahead of the head
        yield (ex, ey, ex + dh * math.cos(a), ey + dh * math.sin(a), rng.uniform(-math.pi, math.pi),
               rng.random() < 0.5, rng.uniform(0.0, 1.2))


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_pruning_never_changes_the_relaxed_levels_choice(seed):
    # the upper bound (PPU disc and radius margins) only skips candidates that cannot win, so the
    # search picks the same direction and radius, bit for bit, with and without it: from no last
    # choice (the whole grid) and from the last choice (its neighbourhood), standing and walking
    base = _planner()
    for ex, ey, dx, dy, phi_out, with_last, v in _scenes(150, seed):
        pair = []
        for prune in (False, True):
            pl = copy.copy(base)
            pl.PRUNE = prune
            pl.phi = pl.phi_out = phi_out
            pl.v_walk, pl.psi = v, phi_out + math.pi
            pl._last2 = (phi_out + 0.3, pl.r_opt) if with_last else None
            pl._full_at, pl._t_search = None, 0.0
            bx, by = ex - dx, ey - dy
            d = math.hypot(bx, by)
            out = pl._search(dx, dy, ex, ey, math.atan2(by, bx), d)
            pair.append((out, pl._last2))
        assert pair[0] == pair[1]


def test_the_whole_grid_follows_the_hand_and_comes_at_least_every_half_second():
    # standing still, the relaxed level's whole grid (C9) comes every T_SEARCH_MAX; once the hand
    # moves by more than S_SEARCH it comes at the next T_search
    pl = _planner()
    pl._last2, pl._full_at = (0.0, pl.r_opt), (3.6, 0.15, 3.2, 0.6)
    pl._t_search = pl.T_search
    assert not pl._full_due(3.6, 0.15, 3.2, 0.6)
    assert pl._full_due(3.6 + 1.01 * R.S_SEARCH, 0.15, 3.2, 0.6)
    assert pl._full_due(3.6, 0.15, 3.2, 0.6 - 1.01 * R.S_SEARCH)
    pl._t_search = R.T_SEARCH_MAX
    assert pl._full_due(3.6, 0.15, 3.2, 0.6)
    pl._t_search = 0.5 * pl.T_search                # never more often than T_search
    assert not pl._full_due(3.6 + 1.0, 0.15, 3.2, 0.6)
    # walking at 0.5 m/s or faster the hand moves S_SEARCH within T_search: the whole grid every time
    assert R.S_SEARCH <= 0.5 * pl.T_search + 1e-12


@pytest.mark.parametrize("seed", [4, 5])
def test_a_direction_out_of_the_box_view_has_no_reachable_candidate(seed):
    # the box seen from a hand outside it (_box_view) bounds the direction of every reference the
    # step can give (clipped or slid into the clip box, C10): a direction the search skips as out of
    # view would have had no candidate _margin accepts (the anti-windup's wind_max, C11)
    pl = _planner()
    skipped = 0
    for ex, ey, dx, dy, phi_out, _, v in _scenes(150, seed):
        pl.v_walk, pl.psi = v, phi_out
        view = pl._box_view(dx, dy)
        x0, x1, y0, y1 = pl.box_clip
        assert (view is None) == (x0 <= dx <= x1 and y0 <= dy <= y1)
        if view is None:
            continue
        bx, by = ex - dx, ey - dy
        d, body_c = math.hypot(bx, by), math.atan2(by, bx)
        qx, qy, walking = pl._ahead(dx, dy)
        for i in range(96):
            a = -math.pi + i * 2.0 * math.pi / 96
            if not pl._out_of_view(a, view):
                continue
            skipped += 1
            for j in range(12):
                rr = pl.r_lo + j * (pl.r_top - pl.r_lo) / 11
                assert pl._margin(a, rr, dx, dy, qx, qy, d, body_c, walking) is None, (dx, dy, a, rr)
    assert skipped > 1000                            # the scenes put the hand beyond the box often


def test_standing_the_relaxed_choice_stands_until_the_hand_or_the_head_moves():
    # standing (slower than v_hold), between two whole grids, the last choice stands while the hand
    # and the head stay within S_FOLLOW of the last search; walking, it never stands
    pl = _planner()
    pl._last2, pl._full_at, pl._t_search = (0.0, pl.r_opt), (3.6, 0.15, 3.2, 0.6), 0.0
    pl._nb_at = (3.6, 0.15, 3.2, 0.6)
    pl.v_walk = 0.5 * pl.v_hold
    assert pl._choice_stands(3.6 + 0.9 * R.S_FOLLOW, 0.15, 3.2, 0.6)
    assert not pl._choice_stands(3.6 + 1.1 * R.S_FOLLOW, 0.15, 3.2, 0.6)
    assert not pl._choice_stands(3.6, 0.15, 3.2, 0.6 + 1.1 * R.S_FOLLOW)
    pl.v_walk = pl.v_hold
    assert not pl._choice_stands(3.6, 0.15, 3.2, 0.6)
    # the plan keeps the last one only between two whole grids: once the grid is due it never waits
    pl.v_walk, pl.level, pl._plan_out = 0.5 * pl.v_hold, 2, "kept"
    assert pl._plan(3.6, 0.15, 3.2, 0.6) == "kept"
    pl._t_search = R.T_SEARCH_MAX
    assert pl._plan(3.6, 0.15, 3.2, 0.6) != "kept"
    # the neighbourhood steps the radius by 1 cm: a hand moved by S_FOLLOW moves its optimum by no more
    assert R.S_FOLLOW <= 0.01


def test_standing_at_the_box_corner_the_reference_keeps_the_annulus_as_the_hand_circles():
    # the bench's corner (the end of s2_inside: head at (3.2, 0.6), the hand circling by 3 cm about
    # (3.6, 0.15) once a second, beyond two box edges): with the choice standing between moves of
    # S_FOLLOW, the settled reference stays out of the criteria's 2 cm bands at both stops
    p = Prepositioner(method=4)
    p.initialize()
    worst = 1.0
    for k in range(3000):
        a = 2.0 * math.pi * k * 1e-3
        p.x_E_x, p.x_E_y = 3.6 + 0.03 * math.cos(a), 0.15 + 0.03 * math.sin(a)
        p.v_E_x, p.v_E_y = -0.06 * math.pi * math.sin(a), 0.06 * math.pi * math.cos(a)
        p.x_head_meas_x, p.x_head_meas_y, p.head_valid = 3.2, 0.6, True
        p.x_L_x, p.x_L_y, p.v_L_x, p.v_L_y = p.x_L_ref_x, p.x_L_ref_y, p.v_L_ref_x, p.v_L_ref_y
        p.step(k * 1e-3, 1e-3)
        if k > 1500:                                 # settled
            r = math.hypot(p.x_L_ref_x - p.x_E_x, p.x_L_ref_y - p.x_E_y)
            worst = min(worst, r - g.R_I, g.R_E - r)
    assert worst > 0.02
