"""The criteria of issue #15 asserted for method 4 over the full walks of the battery.

Marker ``battery``: deselected by ``make test``, run by ``make battery`` (about 2 minutes on
2 cores).  Every walk runs whole, start-up included, at 1 ms and 10 ms and over all its seeds
(:func:`cosim.battery.run.run_battery`).  A walk on which no prepositioner can meet the criteria is
shown so by the feasibility bound of :mod:`controller.feasibility` instead; walks the method does
not pass yet are strict expected failures (an unexpected pass fails the test, so the list
cannot go stale), with the reason in :data:`NOT_YET`.
"""
from __future__ import annotations

import pytest

from cosim.battery import run as battery
from cosim.model.walks import STEP_SIZES, WALKS

pytestmark = pytest.mark.battery

#: walk -> why no prepositioner can pass it (checked by test_infeasible_walks_are_exactly_those_...).
#: The sound, speed-aware bound (controller.feasibility) finds an admissible arm motion with 0 s bad on
#: every battery walk; the admittance bound (controller.admittance_bound, AB1) does not.  s2_inside was
#: here on the static bound (controller.reachability: 4 % of the walk with no PPU position for the hand
#: exactly at its goal), which is not a proof: the handle may lag the goal by held_back_dist = 0.15 m
#: without the user being held back, and the static margin is 1 cm.
INFEASIBLE: dict = {
    "rectangle_cw_fast": ("admittance bound (AB1): with the handle exactly at the admittance's reference, any "
                          "PPU, the corners' 2.8 m/s sweep of the hand goal holds the user back 0.60/0.62 s "
                          "(1/10 ms) of the 0.12 s allowed, the hand up to 0.20 m behind its goal"),
}

#: (walk, step in ms) -> why method 4 does not pass it yet (docs/prepositioner.md, where it breaks down)
_EIGHT = ("0.8 m lobes near the box edges: the direction must swing about 1.6 rad per lobe (AD8); it reaches "
          "the inside of the lobe too late, the PPU trails along the box edge and the links pass over the body "
          "(no stop since the anti-windup C11, held back 0.9-1.5 s); a guess in practice (F8): the first lobe's "
          "side by 1.3-1.4 s, and at the second crossing no path passes from method 4's state 0.13 s after it")
#: turn_on_spot passes at both steps since C14 (the relaxed choice polished and followed standing).
_SPOT_SIDE = ("walking head-on to the box edge, the user stops with the hand beyond it and turns on the spot: the PPU "
              "must be on the side the hand turns to before the turn shows which (F7, controller.side_split: with the "
              "hand at its goal the admissible PPU positions split into a left and a right part, and from the wrong "
              "one none is left 1.4 s after the two walks part, at any PPU speed); method 4 takes the side by the "
              "room's middle and the tracker's noise (the left at both steps since the curvature's dead band, C4; "
              "the right on some seeds; the walk on the room's centre line), so the links meet the body in the "
              "other turn")
_INSIDE = ("the user stands in the room corner, the hand beyond both box edges and wandering: the best PPU "
           "position (hand at its goal, plant's clearance) keeps 3.7 cm at some instant within method 4's clip box "
           "(2 cm) and r <= r_e - 3 cm, 5.2 cm 5 mm from the box limit and 2.5 cm from r_e; method 4 keeps "
           "4.0/4.0 cm (1/10 ms, with the polish C14): marginal for any prepositioner")
_INSIDE_REV = ("no prepositioner passes it without holding the user back (F9, controller.side_split.carried): the "
               "good set's part beside the body empties as the head nears x_min (11.38 s with the handle within "
               "0.15 m, 11.07 s at its goal), and the strip behind the body that serves the rest is reachable only "
               "with the handle 0.18-0.21 m off its goal; not counted infeasible, the criteria allow 1 % held back")
NOT_YET = {
    ("s2_inside", 1.0): _INSIDE, ("s2_inside", 10.0): _INSIDE,
    ("s2_inside_reverse", 1.0): _INSIDE_REV, ("s2_inside_reverse", 10.0): _INSIDE_REV,
    ("figure_eight", 1.0): _EIGHT, ("figure_eight", 10.0): _EIGHT,
    ("turn_on_spot_right", 1.0): _SPOT_SIDE, ("turn_on_spot_right", 10.0): _SPOT_SIDE,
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


@pytest.mark.parametrize("walk", list(WALKS))
def test_infeasible_walks_are_exactly_those_the_feasibility_bounds_show(walk):
    """INFEASIBLE cannot go stale: a walk is in it iff the sound bound (controller.feasibility:
    minimum over every joint trajectory within the drives' rate limit of the time no state meets the
    criteria, handle within held_back_dist of the goal) exceeds the 2 % the criteria allow, or the
    admittance bound (controller.admittance_bound, AB1: held back with the handle at the admittance's
    reference) exceeds the 1 % the held-back criterion allows, at both steps."""
    from cosim.battery.feasibility import admittance_summary, walk_summary

    s = walk_summary(walk)          # cached in build/feasibility by `make battery`
    a = admittance_summary(walk)
    assert (s["infeasible"] or a["infeasible"]) == (walk in INFEASIBLE), (s, a)
    if s["infeasible"]:
        assert s["bad_s"] > s["allowance_s"]
    if a["infeasible"]:
        assert a["held_back_s"] > a["allowance_s"]


@pytest.mark.parametrize("walk", [w for w in WALKS if not WALKS[w]["walls"]])
def test_the_device_never_holds_the_user_back_less_than_the_ideal_arm(rows, walk):
    """Assumption AB1 on the real closed loop: method 4's held-back time (worst seed) on a walk without
    walls is at least that of the ideal arm (controller.admittance_bound) at the same step."""
    from cosim.battery.feasibility import admittance_summary

    for step_ms, ideal in admittance_summary(walk)["held_back_by_step_ms"].items():
        assert rows[(walk, step_ms)]["time_held_back_s"] >= ideal - 1e-9, (walk, step_ms, ideal)
