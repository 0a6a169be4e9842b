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
