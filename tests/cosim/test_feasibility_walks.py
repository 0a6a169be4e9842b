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
    assert "rectangle_cw_fast: INFEASIBLE" in capsys.readouterr().out
    assert main(["bound", "rectangle_cw_fast", "--param", "UserModel.v_walk=0.6", "--cache", str(tmp_path)]) == 0
    assert "rectangle_cw_fast: not shown infeasible" in capsys.readouterr().out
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
