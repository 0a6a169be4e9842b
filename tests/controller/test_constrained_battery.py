"""The criteria of issue #15 asserted for method 4 over the full walks of the battery.

Marker ``battery``: deselected by ``make test``, run by ``make battery`` (about 2 minutes on
2 cores).  Every walk runs whole, start-up included, at 1 ms and 10 ms and over all its seeds
(:func:`cosim.battery.run.run_battery`).  A walk on which no prepositioner can meet the criteria is
shown so by the geometric bound of :mod:`controller.reachability` instead; walks the method does
not pass yet are strict expected failures (an unexpected pass fails the test, so the list
cannot go stale), with the reason in :data:`NOT_YET`.
"""
from __future__ import annotations

import numpy as np
import pytest

from cosim.battery import run as battery
from cosim.model.walks import STEP_SIZES, WALKS
from interface import geometry as g

pytestmark = pytest.mark.battery

#: walk -> why no prepositioner can pass it (checked by test_infeasible_walks_are_geometrically_so)
INFEASIBLE = {
    "s2_inside": "the hand goes into the room corner beyond the PPU box: for 4 % of the walk no PPU "
                 "position in the box keeps the hand 2 cm inside [r_i, r_e] with the body 5 cm clear",
}

#: (walk, step in ms) -> why method 4 does not pass it yet (docs/prepositioner.md, where it breaks down)
_CORNER = ("90-degree corners at 1.2 m/s: the hand sweeps round faster than the direction may turn "
           "within the arm's 0.98 m/s (AD8); the user is held back and meets the links")
_EIGHT = "0.8 m lobes: the curvature reverses every lobe faster than the direction follows"
_SPOT = ("the turn on the spot sweeps the hand round the body at 0.7 m/s, the PPU lags and the links "
         "come within 5 cm of the body; at the end the hand stands 0.45 m beyond the box")
_INSIDE_REV = ("no continuous PPU path: the set of good PPU positions (B1) splits after the corner and the "
               "part the PPU can reach from the start vanishes at t = 11 s (report of issue #15)")
NOT_YET = {
    ("s2_outside_reverse", 1.0): "held back 0.23 s (1.5 %) as the hand, on the inside, sweeps round the right turn",
    ("s2_inside_reverse", 1.0): _INSIDE_REV, ("s2_inside_reverse", 10.0): _INSIDE_REV,
    ("rectangle_cw_fast", 1.0): _CORNER, ("rectangle_cw_fast", 10.0): _CORNER,
    ("figure_eight", 1.0): _EIGHT, ("figure_eight", 10.0): _EIGHT,
    ("turn_on_spot", 1.0): _SPOT, ("turn_on_spot", 10.0): _SPOT,
    ("noisy_square", 1.0): ("5 cm noise, 1 m outliers: held back 0.3 s (2 %) and 4 mm clearance at a corner "
                            "(worst seed)"),
}


def _criteria_rows(rows):
    return {(r["walk"], r["step_ms"]): r for r in rows}


@pytest.fixture(scope="module")
def rows(ssp_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("battery_constrained")
    return _criteria_rows(battery.run_battery(ssp_dir, out, method_names=["constrained"], figures=False,
                                              workers=2, log=lambda *a: None))


CASES = [(w, h * 1e3) for w in WALKS if w not in INFEASIBLE for h in STEP_SIZES]


@pytest.mark.parametrize("walk, step_ms", [
    pytest.param(w, s, marks=pytest.mark.xfail(strict=True, reason=NOT_YET[(w, s)])) if (w, s) in NOT_YET
    else (w, s) for w, s in CASES])
def test_constrained_meets_every_criterion_on_the_whole_walk(rows, walk, step_ms):
    r = rows[(walk, step_ms)]
    assert not r["error"], r["error"]
    dur = r["duration_s"]
    assert r["time_at_inner_stop_s"] == 0.0 and r["time_at_outer_stop_s"] == 0.0
    assert r["time_near_workspace_limit_s"] <= 0.01 * dur
    assert r["min_user_clearance_m"] >= 0.05
    assert r["time_ppu_on_box_limit_s"] <= 0.05 * dur
    assert r["time_held_back_s"] <= 0.01 * dur
    assert r["passed"]


@pytest.mark.parametrize("walk", list(INFEASIBLE))
def test_infeasible_walks_are_geometrically_so(walk):
    from cosim.model.scenarios import SCENARIOS, scenario_parameters
    from controller.reachability import infeasible_time
    from user_model.user import UserModel

    p = scenario_parameters(f"walk_{walk}")
    m = UserModel(**{k.split(".", 1)[1]: v for k, v in p.items() if k.startswith("UserModel.")})
    m.initialize()
    dt, every = 1e-3, 50
    t, hand, head = [], [], []
    for k in range(int(round(SCENARIOS[f"walk_{walk}"]["stop_time"] / dt))):
        m.x_E_x, m.x_E_y, m.v_E_x, m.v_E_y = m.x_hand_goal_x, m.x_hand_goal_y, m.v_hand_goal_x, m.v_hand_goal_y
        m.step(k * dt, dt)
        if k % every == 0:
            t.append((k + 1) * dt)
            hand.append((m.x_hand_goal_x, m.x_hand_goal_y))
            head.append((m.x_head_x, m.x_head_y))
    b = infeasible_time(np.array(t), np.array(hand), np.array(head),
                        (g.BOX_X_MIN, g.BOX_X_MAX, g.BOX_Y_MIN, g.BOX_Y_MAX), g.L1, g.L2, r_body=m.r_body)
    # more of the walk than the criteria allow (1 % within 2 cm of a stop) has no good PPU position
    assert b["fraction"] > 0.01
