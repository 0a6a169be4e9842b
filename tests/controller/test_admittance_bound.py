"""The admittance bound (AB1): the user held back with the handle exactly at the admittance's reference."""
from __future__ import annotations

import numpy as np
import pytest

from controller.admittance_bound import ideal_arm_run

STRAIGHT = dict(path_kind=1, waypoints="0.6,2.0;3.6,2.0", r_turn=0.1, hand_lateral=0.0, wander_lat_amp=0.0,
                wander_fa_amp=0.0, t_stand0=0.5)


@pytest.mark.parametrize("v, D_m, K_arm", [(1.2, 10.0, 200.0), (0.6, 10.0, 200.0), (1.2, 20.0, 200.0),
                                           (1.2, 10.0, 400.0)])
def test_walking_straight_the_handle_lags_by_the_damping_over_the_arms_stiffness(v, D_m, K_arm):
    # at a constant walking speed the user's force K_arm e balances the admittance's damping D_m v
    # (eq. 1 with K_m = 0; the goal's and the handle's velocities are equal): e = D_m v / K_arm
    from user_model.user import UserModel

    user = dict(STRAIGHT, v_walk=v, K_arm=K_arm)
    stop = 3.0 / v + 1.0
    r = ideal_arm_run(user, stop, 1e-3, dict(D_m=D_m), record=True)
    m = UserModel(**user)
    m.initialize()
    steady = []
    for k, e in enumerate(r["e_hand"]):
        m.step_alone(k * 1e-3, 1e-3)
        steady.append(abs(m.v_walk_now - v) < 1e-9)
    e = np.array(r["e_hand"])[np.array(steady)]
    assert len(e) > 200
    # the last steady samples: the transient of the speed-up has died out (time constant M_m / D_m)
    assert e[len(e) // 2:] == pytest.approx(D_m * v / K_arm, abs=1.5e-3)
    assert r["held_back_s"] == 0.0


def test_the_fast_rectangles_corners_hold_the_user_back_whatever_the_device_and_the_squares_do_not():
    # rectangle_cw_fast turns on r_turn 0.2 m at 1.2 m/s: the hand goal, 0.45 m ahead of the head, sweeps
    # round it at about 2.8 m/s, where the damping alone asks D_m v / K_arm = 14 cm of lag and the mass
    # adds to it: beyond held_back_dist (15 cm) for longer than the 1 % the criteria allow
    from cosim.battery.feasibility import admittance_summary

    rect = admittance_summary("rectangle_cw_fast")
    assert rect["judged"] and rect["infeasible"]
    assert rect["held_back_s"] > rect["allowance_s"] and rect["max_e_hand_m"] > 0.15
    for name in ("square_ccw", "circle_r175_ccw_fast", "square_ccw_fast"):      # the last a probe, 1 m/s
        s = admittance_summary(name)
        assert s["judged"] and not s["infeasible"] and s["held_back_s"] == 0.0, (name, s)
    assert not admittance_summary("s2_inside")["judged"]                          # walls: not modelled


def test_a_wall_in_the_loop_stops_the_handle_short_of_a_goal_beyond_it():
    # with the target environment in the loop (target=), a wall across the path where the head stops
    # stops the handle: the hand's lag grows to about as far as its goal is beyond the wall (the goal is
    # held 0.45 m ahead of the head), while free space leaves the damping's 5 cm at 1 m/s
    walk = dict(STRAIGHT, waypoints="0.6,2.0;3.0,2.0", v_walk=1.0)
    free = ideal_arm_run(walk, 4.5, 1e-3)
    wall = ideal_arm_run(walk, 4.5, 1e-3, target=dict(walls="3.0,0.5,3.0,3.5"))
    assert free["max_e_hand_m"] < 0.06 and free["held_back_s"] == 0.0
    assert wall["max_e_hand_m"] == pytest.approx(0.45, abs=0.06) and wall["held_back_s"] > 0.5


@pytest.mark.parametrize("name, label", [("rectangle_cw_fast", "**rectangle_cw_fast**"),
                                         ("out_and_back", "probe **out_and_back**")])
def test_the_docs_table_of_the_admittance_bound_is_what_it_computes(name, label):
    # docs/prepositioner.md ("Admittance bound") quotes the held-back times, allowances and largest lags at
    # 1 and 10 ms; they must be what ideal_arm_run gives for the walk (the docs cannot go stale)
    import re

    from cosim.model import probes
    from project_paths import ROOT

    text = (ROOT / "docs" / "prepositioner.md").read_text()
    row = next(ln for ln in text.splitlines() if ln.startswith(f"| {label} |"))
    nums = [float(x) for x in re.findall(r"\d+\.\d+", row)]
    held_1, allow_1, held_10, allow_10, lag_1, lag_10 = nums
    for h, held, allow, lag in ((1e-3, held_1, allow_1, lag_1), (1e-2, held_10, allow_10, lag_10)):
        r = ideal_arm_run(probes.walk_entry(name)["user"], probes.stop_time(name), h)
        assert round(r["held_back_s"], 3) == held and round(r["allowance_s"], 2) == allow
        assert round(r["max_e_hand_m"], 3) == lag
