"""The feasibility bounds of a named walk (cosim.battery.feasibility): battery walks, probes and walks changed
by overrides each get the bound of the walk they are."""
from __future__ import annotations

import pytest

from cosim.battery import feasibility as fb


def test_the_causal_pair_bound_splits_where_the_walks_part_and_agrees_with_each_walks_own_bound():
    # turn_on_spot and turn_on_spot_right are one walk until the user turns at the end of the 2.2 m
    # straight: the last common sample is after the walk-off (2.2 m at 0.8 m/s) and before the end.
    # Forwards over the prefix and backwards over each rest, the least bad time of each walk alone
    # is the one-walk bound's (two programmes, one answer), and sharing the prefix cannot help
    from cosim.battery.feasibility import causal_pair_bound, walk_bound

    r = causal_pair_bound("turn_on_spot", "turn_on_spot_right")
    assert 2.2 / 0.8 <= r["t_split_s"] <= 10.0
    for w in ("turn_on_spot", "turn_on_spot_right"):
        assert r["alone_bad_s"][w] == pytest.approx(walk_bound(w).bad_s, abs=1e-9)
    assert r["best_bad_s"] >= max(r["alone_bad_s"].values()) - 1e-12
    with pytest.raises(ValueError):
        causal_pair_bound("turn_on_spot", "turn_on_spot")


def test_a_probe_gets_the_bound_of_its_own_walk():
    # square_small (10 s) is the battery's square (15 s) made smaller: the criteria's allowance is 2 % of
    # the probe's own run, and the bound is the probe's (the ideal-hand variant: the hand exactly at its goal)
    from cosim.model.probes import stop_time

    s = fb.walk_summary("square_small", None, fb.IDEAL)
    assert s["duration_s"] == pytest.approx(stop_time("square_small"), abs=0.02)
    assert s["allowance_s"] == pytest.approx(0.02 * (stop_time("square_small") + 0.01), abs=1e-9)
    assert not s["infeasible"]


def test_an_overridden_walk_has_its_own_bound_and_cache_key():
    # the rectangle at 1.2 m/s is infeasible by the admittance alone (AB1: 0.6 s held back on its corners);
    # at 0.6 m/s the damping asks half the lag, and the same corners are not
    assert fb.admittance_summary("rectangle_cw_fast")["infeasible"]
    slow = fb.admittance_summary("rectangle_cw_fast", ["UserModel.v_walk=0.6"])
    assert not slow["infeasible"] and slow["max_e_hand_m"] < 0.15
    # a changed walk is cached apart; a parameter of the method (not of the walk) leaves the key alone
    key = fb._walk_params("square_ccw")
    assert fb._walk_params("square_ccw", ["UserModel.v_walk=0.6"]) != key
    assert fb._walk_params("square_ccw", ["Plant.r_body=0.3"]) != key
    assert fb._walk_params("square_ccw", ["Prepositioner.k_dead=0.2"]) == key


def test_the_bound_command_prints_a_line_per_walk_and_refuses_bad_input_in_one_line(tmp_path, capsys):
    from cosim.cli import main

    # the battery's rectangle is infeasible by the admittance alone (AB1); walked at 0.6 m/s it is not
    assert main(["bound", "rectangle_cw_fast", "--cache", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "rectangle_cw_fast: INFEASIBLE" in out
    # F9 (the good set carried): the rectangle leaves a state with the handle within 0.15 m throughout
    assert "passable with the handle within 0.15 m of its goal as far as F9 sees" in out
    assert main(["bound", "rectangle_cw_fast", "--param", "UserModel.v_walk=0.6", "--no-hold",
                 "--cache", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "rectangle_cw_fast: not shown infeasible" in out and "F9" not in out
    # the admittance's own parameters change the admittance bound: less damping, less lag, less held back
    assert main(["bound", "rectangle_cw_fast", "--param", "Admittance.D_m=2", "--cache", str(tmp_path)]) == 0
    out = capsys.readouterr().out.splitlines()
    held = [float(x.split("held back ")[1].split(" s")[0]) for x in out if "held back" in x]
    assert len(held) == 1 and 0.12 < held[0] < fb.admittance_summary("rectangle_cw_fast")["held_back_s"]
    for bad in (["no_such_walk"], ["square_ccw", "--param", "Prepositioner.k_dead=1"],
                ["square_ccw", "--param", "UserModel.v_walk=-3"]):
        assert main(["bound", *bad, "--cache", str(tmp_path)]) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: ") and err.count("\n") == 1 and "Traceback" not in err


@pytest.mark.battery
def test_the_reverse_inside_corner_cannot_be_passed_without_holding_the_user_back_and_the_forward_one_can(tmp_path):
    # F9 on the battery's inside corners (about 10 s each): walking along the box's y_max edge into the x_min
    # corner, the hand beyond the x_min edge, the part of the good set the PPU can be in (beside the body, on
    # the room's side) is squeezed out as the head nears the edge; the one left (behind the body, along the
    # y_max edge) cannot be reached without a state with the handle more than held_back_dist off its goal
    from cosim.battery.samples import walk_samples
    from interface import geometry as geo

    rev = fb.carry_summary("s2_inside_reverse", tmp_path)
    assert rev["e_lag_m"] == fb.held_back_dist("s2_inside_reverse") == 0.15
    t = rev["empty_at_s"]
    assert t is not None and rev["cells_end"] == 0
    w = walk_samples("s2_inside_reverse")
    k = int(round(t / fb.CARRY["dt"]))
    assert w["hand"][k][0] < geo.BOX_X_MIN < w["head"][k][0] < geo.BOX_X_MIN + 0.2
    # the walk the other way round ends in the other corner standing, with a state left
    fwd = fb.carry_summary("s2_inside", tmp_path)
    assert fwd["empty_at_s"] is None and fwd["cells_end"] > 0
    # cached: the same answer from the file
    assert fb.carry_summary("s2_inside_reverse", tmp_path) == rev
    assert len(list(tmp_path.glob("carry-s2_inside_reverse-*.json"))) == 1
