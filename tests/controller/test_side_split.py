"""The side of the body a turn on the spot needs (F7, controller.side_split): scripted turns, no simulation."""
import math

import numpy as np
import pytest

from controller.reachability import elbows_array
from controller.side_split import causal_sides
from interface import geometry as geo
from plant.kinematics import elbows
from scripted_walks import turns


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


def test_the_walks_must_part():
    w = turns((2.0, 2.0))
    with pytest.raises(ValueError):
        causal_sides({"a": w["left"], "b": w["left"]})
