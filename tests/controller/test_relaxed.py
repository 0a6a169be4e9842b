"""The relaxed level of method 4 (C9): its shortcuts choose what the plain search chooses."""
from __future__ import annotations

import copy
import math
import random

import pytest

from controller import relaxed as R
from controller.prepositioner import Prepositioner
from controller.side_split import box_grid, good_set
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


def test_the_walk_fraction_grades_standing_to_walking_over_dv_a_ref():
    # 0 below v_hold, 1 from v_hold + dv_a_ref, linear between; dv_a_ref 0: a step at v_hold
    pl = _planner()
    dv = pl.dv_walk
    assert dv > 0.0
    for v, f in ((0.0, 0.0), (pl.v_hold, 0.0), (pl.v_hold + 0.5 * dv, 0.5), (pl.v_hold + dv, 1.0), (2.0, 1.0)):
        pl.v_walk = v
        assert pl.walk_fraction() == pytest.approx(f, abs=1e-12)
    pl.dv_walk = 0.0
    pl.v_walk = 0.99 * pl.v_hold
    assert pl.walk_fraction() == 0.0
    pl.v_walk = pl.v_hold
    assert pl.walk_fraction() == 1.0


def test_the_relaxed_levels_margin_to_r_e_moves_from_standing_to_walking_with_the_walk():
    # C9 with C14: r_hi = r_e - margin_r_stand standing, r_e - margin_r_min walking, graded in between (no
    # step at v_hold: a user slowing to a stop at the box edge kept the walking margin to the last)
    pl = _planner()
    stand, walk = g.R_E - 0.03, g.R_E - 0.05
    got = []
    dv = pl.dv_walk
    for v in (0.0, pl.v_hold, pl.v_hold + 0.25 * dv, pl.v_hold + 0.75 * dv, pl.v_hold + dv, 1.0):
        pl.v_walk, pl._last2, pl._full_at = v, None, None
        pl._search(0.35, 2.1, 0.8, 2.1, 0.0, 0.45)
        got.append(pl.r_hi)
    assert got[0] == got[1] == pytest.approx(stand, abs=1e-12)
    assert got[-1] == got[-2] == pytest.approx(walk, abs=1e-12)
    assert got[2] == pytest.approx(stand + 0.25 * (walk - stand), abs=1e-12)
    assert all(a >= b for a, b in zip(got, got[1:]))


@pytest.mark.parametrize("seed", [6, 7])
def test_standing_the_polish_never_lowers_the_margin_and_ends_where_no_step_raises_it(seed):
    # C14: from the search's choice the polish climbs the margin; at its end no step of the finest size in
    # direction or in radius raises it by more than the climb's 1 um
    pl = _planner()
    fine_a, fine_r = R.POLISH_DA / 2 ** (R.POLISH_LEVELS - 1), R.POLISH_DR / 2 ** (R.POLISH_LEVELS - 1)
    n = 0
    for ex, ey, dx, dy, phi_out, _, _ in _scenes(120, seed):
        pl.phi = pl.phi_out = phi_out
        pl.v_walk, pl.psi = 0.0, phi_out + math.pi
        bx, by = ex - dx, ey - dy
        d, body_c = math.hypot(bx, by), math.atan2(by, bx)
        qx, qy, walking = pl._ahead(dx, dy)
        for a in (phi_out, phi_out + 0.5, phi_out - 0.5):
            m0 = pl._margin(a, pl.r_opt, dx, dy, qx, qy, d, body_c, walking)
            if m0 is None:
                continue
            (a1, r1), m1 = pl._polish((a, pl.r_opt), m0, dx, dy, qx, qy, d, body_c, walking, (ex, ey))
            pl.PRUNE = False                          # the pruning skips only steps that cannot win
            assert pl._polish((a, pl.r_opt), m0, dx, dy, qx, qy, d, body_c, walking, (ex, ey)) == ((a1, r1), m1)
            pl.PRUNE = True
            assert m1 >= m0 and pl._margin(a1, r1, dx, dy, qx, qy, d, body_c, walking) == m1
            for sa in (-fine_a, 0.0, fine_a):
                for sr in (-fine_r, 0.0, fine_r):
                    if pl.r_lo <= r1 + sr <= pl.r_top:
                        m = pl._margin(a1 + sa, r1 + sr, dx, dy, qx, qy, d, body_c, walking)
                        assert m is None or m <= m1 + 1e-6 or (sa and sr), (a1, r1, sa, sr)
            n += m1 > m0
    assert n > 50                                   # the polish moved the choice in many scenes


def _stand(x_head, ahead, seconds=5.0, settle=2.0):
    """Method 4 with a user standing facing the box's x_min edge, the hand ``ahead`` of the head (beyond the
    edge), wandering as the user model's hand does (lateral and fore-aft sines of its default amplitudes and
    frequencies), the PPU on its reference: ``[(hand, reference), ...]`` after ``settle`` s, every 50 ms."""
    from user_model.signals import SIGNALS as USER

    u = {s.name: s.start for s in USER}
    a_l, f_l, a_f, f_f = u["wander_lat_amp"], u["wander_lat_freq"], u["wander_fa_amp"], u["wander_fa_freq"]
    p = Prepositioner(method=4)
    p.initialize()
    out = []
    for k in range(int(round(seconds / 1e-3))):
        t = k * 1e-3
        wl, wf = 2.0 * math.pi * f_l, 2.0 * math.pi * f_f
        p.x_E_x, p.x_E_y = x_head - ahead + a_f * math.sin(wf * t), 2.1 + a_l * math.sin(wl * t)
        p.v_E_x, p.v_E_y = a_f * wf * math.cos(wf * t), a_l * wl * math.cos(wl * t)
        p.x_head_meas_x, p.x_head_meas_y, p.head_valid = x_head, 2.1, True
        p.x_L_x, p.x_L_y, p.v_L_x, p.v_L_y = p.x_L_ref_x, p.x_L_ref_y, p.v_L_ref_x, p.v_L_ref_y
        p.step(t, 1e-3)
        if t >= settle and k % 50 == 0:
            out.append(((p.x_E_x, p.x_E_y), (p.x_L_ref_x, p.x_L_ref_y)))
    return out


@pytest.mark.parametrize("x_head, ahead", [(0.80, 0.45), (0.85, 0.45), (0.90, 0.45), (0.85, 0.50), (0.80, 0.50)])
def test_standing_at_the_box_edge_the_reference_keeps_the_clearance_a_ppu_on_its_side_can(x_head, ahead):
    # the end of turn_on_spot (head 5-15 cm inside x_min, the hand 0.3-0.4 m beyond it, wandering): where some
    # PPU position on the reference's side of the body (in the clip box, r <= r_e - margin_r_stand) keeps
    # 6.5 cm at every instant, method 4's reference keeps 5.5 cm (the criterion's 5 cm with 5 mm to spare).
    # The best position is found apart from the planner (controller.side_split.good_set: the plant's clearance
    # on a grid).  Before C14 (the polish, the graded r_e margin, the choice followed within tau_stand) the
    # first and the third kept 5.4 and 5.45 cm.
    from interface.clearance import clearances
    from plant.kinematics import elbows

    run = _stand(x_head, ahead)
    pl = Prepositioner(method=4)
    clip = pl.clip_margin
    side = run[0][1][1] > 2.1                        # the side the PPU took (above or below the head)
    box = (g.BOX_X_MIN + clip, g.BOX_X_MAX - clip) + ((2.1, g.BOX_Y_MAX - clip) if side else (g.BOX_Y_MIN + clip, 2.1))
    PX, PY = box_grid(0.01, box)
    worst_ref, worst_best = 1.0, 1.0
    for (hx, hy), (px, py) in run[::2]:
        assert (py > 2.1) == side                    # it keeps its side
        c = min(clearances(x_head, 2.1, pl.r_body, px, py, pl.r_ppu_body, *elbows(px, py, hx, hy, g.L1, g.L2),
                           hx, hy, pl.r_link))
        worst_ref = min(worst_ref, c)
        lo, hi = 0.0, 0.2                            # the best clearance any PPU on that side keeps now
        for _ in range(8):
            mid = 0.5 * (lo + hi)
            ok = good_set((hx, hy), (x_head, 2.1), pl.r_body, PX, PY, c_min=mid, band=pl.margin_r_stand).any()
            lo, hi = (mid, hi) if ok else (lo, mid)
        worst_best = min(worst_best, lo)
    assert worst_best >= 0.065
    assert worst_ref >= 0.055


def test_standing_the_polish_follows_a_whole_grid_and_a_move_of_s_polish():
    # C14a: the polish runs at a whole grid, and at a neighbourhood search only once the hand or the head has
    # moved more than S_POLISH since the last polish
    pl = _planner()
    assert pl._polish_due(0.35, 2.1, 0.8, 2.1, False)            # the first one
    assert not pl._polish_due(0.35 + 0.9 * R.S_POLISH, 2.1, 0.8, 2.1, False)
    assert pl._polish_due(0.35, 2.1, 0.8, 2.1, True)              # a whole grid
    assert not pl._polish_due(0.35, 2.1, 0.8, 2.1 - 0.9 * R.S_POLISH, False)
    assert pl._polish_due(0.35, 2.1, 0.8, 2.1 - 1.1 * R.S_POLISH, False)
    assert not pl._polish_due(0.35, 2.1, 0.8, 2.1 - 1.1 * R.S_POLISH, False)   # measured from the last polish
    assert pl._polish_due(0.35 + 1.1 * R.S_POLISH, 2.1, 0.8, 2.1 - 1.1 * R.S_POLISH, False)
    assert R.S_FOLLOW < R.S_POLISH                                 # the neighbourhood follows more often
