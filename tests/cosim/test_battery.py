"""The walk battery: every walk x every method runs (short horizon); table, figures, pass summary; consistency."""
from __future__ import annotations

import json
import math
import re
import subprocess
import sys

import numpy as np
import pytest

from cosim.battery import criteria, report
from cosim.battery import run as battery
from cosim.engine import experiment, metrics
from cosim.errors import CosimError
from cosim.model.scenarios import METHODS, SCENARIOS, scenario_parameters
from cosim.model.walks import NOISY_SEEDS, STEP_SIZES, WALKS
from interface import geometry as g

HORIZON = 1.0


def test_the_battery_has_the_walks_the_issue_asks_for():
    assert len(WALKS) >= 16
    users = [w["user"] for w in WALKS.values()]
    circles = [u for u in users if u.get("path_kind", 0) == 0]
    assert {u["direction"] for u in circles} == {1, -1}
    assert min(u["R"] for u in circles) <= 1.2 and max(u["R"] for u in circles) >= 1.8
    assert len({u["phi0"] for u in circles}) >= 4                          # several start points
    assert max(u.get("v_walk", 0.8) for u in users) >= 1.4 and min(u.get("v_walk", 0.8) for u in users) <= 0.5
    assert max(u.get("wander_lat_amp", 0.03) for u in users) >= 0.15
    assert {u.get("t_stand0", 1.0) for u in users} >= {0.0, 3.0}
    assert any(u.get("path_kind") == 2 for u in users)                     # figure-eight
    assert any(u.get("stop_every", 0) > 0 for u in users)                  # stop-and-go
    assert any(u.get("psi_dot_max", 0) > 0 for u in users)                 # turn on the spot
    assert any(u.get("dropout_schedule") for u in users)                   # scheduled tracker loss
    noisy = [w for w in WALKS.values() if w["user"].get("sigma_meas", 0) >= 0.05]
    assert noisy and all(len(w["seeds"]) >= 5 and w["user"]["p_outlier"] >= 0.05 for w in noisy)
    assert 1e-3 in STEP_SIZES and 1e-2 in STEP_SIZES and len(NOISY_SEEDS) >= 5
    assert {"s2_outside", "s2_outside_reverse", "s2_inside", "s2_inside_reverse"} <= set(WALKS)


@pytest.mark.parametrize("walk", list(WALKS))
def test_every_walk_is_a_scenario_whose_start_values_follow_from_the_walk(walk):
    from cosim.engine.consistency import inconsistencies

    assert f"walk_{walk}" in SCENARIOS
    params = scenario_parameters(f"walk_{walk}")
    assert inconsistencies(params) == []
    assert SCENARIOS[f"walk_{walk}"]["stop_time"] > 0


def test_the_battery_takes_every_method_of_the_one_method_table():
    ts = battery.tasks(horizon=HORIZON, step_sizes=[1e-2], seeds=1)
    assert {t["method"] for t in ts} == set(METHODS)
    assert {t["walk"] for t in ts} == set(WALKS)


@pytest.fixture(scope="module")
def short_runs(ssp_dir):
    """Every walk x every method at a 10 ms step for 1 s, and at 1 ms for 0.2 s, in this process."""
    ts = battery.tasks(horizon=HORIZON, step_sizes=[1e-2], seeds=1)
    ts += battery.tasks(horizon=0.2, step_sizes=[1e-3], seeds=1)
    return [battery.run_task(t, ssp_dir) for t in ts]


def test_every_walk_runs_with_every_method(short_runs):
    assert len(short_runs) == 2 * len(WALKS) * len(METHODS)
    for r in short_runs:
        assert r["error"] is None, (r["walk"], r["method"], r["error"])
        a = r["metrics"]["all"]
        assert a["duration_s"] == pytest.approx(r["stop_time"])
        # the stops are hard: the arm's radius never leaves the annulus, whatever the method
        assert g.R_I - 1e-6 <= a["r_min_m"] <= a["r_max_m"] <= g.R_E + 1e-6, (r["walk"], r["method"])
        # the walk starts consistently: the handle at the hand goal, nobody held back at once (where no
        # virtual wall holds the hand: in S2 the hand presses on the walls)
        if not WALKS[r["walk"]]["walls"]:
            assert a["max_e_hand_m"] < 0.15, (r["walk"], r["method"])


def test_a_step_that_does_not_divide_the_walk_runs_its_whole_steps(ssp_dir):
    # `--step-ms 3` on a 17 s walk: the battery runs the 5666 whole steps (16.998 s), where a single run
    # refuses the step; a step that divides the walk keeps its end exactly
    assert battery.whole_steps(17.0, 3e-3) == pytest.approx(16.998, abs=1e-12)
    assert battery.whole_steps(15.0, 1e-2) == 15.0 and battery.whole_steps(1.0, 7e-3) < 1.0
    for stop, h in ((17.0, 3e-3), (30.0, 7e-3), (15.0, 1e-2), (0.1, 3e-2), (12.0, 0.007)):
        t = battery.whole_steps(stop, h)
        assert stop - h < t <= stop
        experiment.experiment(0.0, t, h)          # the runner takes it
    t = battery.tasks(walks=["turn_on_spot"], method_names=["constrained"], step_sizes=[7e-3], horizon=0.3)[0]
    r = battery.run_task(t, ssp_dir)
    assert r["error"] is None, r["error"]
    assert r["stop_time"] == pytest.approx(0.294) and r["metrics"]["all"]["duration_s"] == pytest.approx(0.294)


@pytest.mark.parametrize("kw, says", [
    (dict(step_sizes=[0.0]), "step size 0.0 s"), (dict(step_sizes=[-1e-3]), "step size -0.001 s"),
    (dict(step_sizes=[float("nan")]), "step size nan s"), (dict(step_sizes=[1e9]), "longer than the run"),
    (dict(horizon=0.0), "horizon 0.0 s"), (dict(horizon=float("inf")), "horizon inf s"),
    (dict(seeds=0), "seeds 0")])
def test_a_step_horizon_or_seed_count_no_run_can_have_is_refused_before_any_run(kw, says):
    # --step-ms 0 was a ZeroDivisionError ("internal error"), -1 ms and 1e9 ms a table of ERROR rows,
    # --horizon 0 and --seeds 0 an empty table
    with pytest.raises(CosimError, match=re.escape(says)):
        battery.tasks(walks=["square_ccw"], method_names=["constrained"], **kw)


def test_the_battery_cli_refuses_a_zero_step_in_one_line(ssp_dir, tmp_path):
    proc = subprocess.run([sys.executable, "-m", "cosim", "battery", "--ssp-dir", str(ssp_dir), "--out",
                           str(tmp_path), "--walks", "square_ccw", "--step-ms", "0"],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 2 and proc.stderr.splitlines() == ["error: step size 0.0 s: the step must be a "
                                                                  "finite number > 0"]
    assert not list(tmp_path.iterdir())        # nothing written


def test_table_and_pass_summary_name_every_walk_and_method(short_runs):
    rows = criteria.aggregate(short_runs)
    assert len(rows) == 2 * len(WALKS) * len(METHODS)
    text = report.format_table(rows)
    for w in WALKS:
        assert w in text
    summary = report.pass_summary(rows)
    for m in METHODS:
        assert f"{m} at 10 ms passes" in summary and f"{m} at 1 ms passes" in summary


def _m(**kw):
    base = dict(duration_s=100.0, time_at_inner_stop_s=0.0, time_at_outer_stop_s=0.0,
                time_near_workspace_limit_s=0.0, min_user_clearance_m=0.2, time_ppu_on_box_limit_s=0.0,
                time_held_back_s=0.0)
    base.update(kw)
    return base


@pytest.mark.parametrize("kw,failed", [
    ({}, []),
    (dict(time_at_inner_stop_s=0.001), ["time_at_inner_stop_s"]),
    (dict(time_at_outer_stop_s=0.01), ["time_at_outer_stop_s"]),
    (dict(time_near_workspace_limit_s=1.0), []),
    (dict(time_near_workspace_limit_s=1.01), ["time_near_workspace_limit_s"]),
    (dict(min_user_clearance_m=0.049), ["min_user_clearance_m"]),
    (dict(time_ppu_on_box_limit_s=5.0), []), (dict(time_ppu_on_box_limit_s=5.1), ["time_ppu_on_box_limit_s"]),
    (dict(time_held_back_s=1.5), ["time_held_back_s"]),
])
def test_pass_criteria(kw, failed):
    assert criteria.passes(_m(**kw)) == failed


def test_worst_seed_decides(short_runs):
    a = dict(walk="w", method="rope", step_size=1e-3, seed=1, error=None,
             metrics={"all": _m(time_at_inner_stop_s=0.0, min_user_clearance_m=0.3)})
    b = dict(a, seed=2, metrics={"all": _m(time_at_inner_stop_s=0.2, min_user_clearance_m=0.1)})
    row, = criteria.aggregate([a, b])
    assert row["time_at_inner_stop_s"] == 0.2 and row["min_user_clearance_m"] == 0.1
    assert not row["passed"] and row["seeds"] == 2
    # the worst seed decides the row; how many seeds pass on their own is said beside it
    assert row["seeds_passed"] == 1
    assert report.format_table([row]).splitlines()[1].rstrip().endswith("no 1/2")
    assert "(seeds passing on their own: w 1/2)" in report.pass_summary([row])
    one, = criteria.aggregate([a])
    assert one["seeds_passed"] == 1 and one["passed"] and "/" not in report.format_table([one]).splitlines()[1]


def test_cosim_battery_writes_table_figures_and_prints_the_passes(ssp_dir, tmp_path):
    proc = subprocess.run([sys.executable, "-m", "cosim", "battery", "--ssp-dir", str(ssp_dir), "--out",
                           str(tmp_path), "--walks", "s2_inside", "figure_eight", "--horizon", "1.5",
                           "--workers", "2"], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    for m in METHODS:
        assert f"{m} at 1 ms passes" in proc.stdout and f"{m} at 10 ms passes" in proc.stdout
    rows = json.loads((tmp_path / "battery.json").read_text())
    assert len(rows) == 2 * 2 * len(METHODS)
    assert (tmp_path / "battery.csv").read_text().splitlines()[0].startswith("walk,method,step_ms")
    for w in ("s2_inside", "figure_eight"):
        assert (tmp_path / f"{w}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    bad = subprocess.run([sys.executable, "-m", "cosim", "battery", "--ssp-dir", str(ssp_dir), "--walks", "nope"],
                         capture_output=True, text=True, timeout=600)
    assert bad.returncode == 2 and bad.stderr.startswith("error:") and len(bad.stderr.splitlines()) == 1


def test_the_table_has_every_rows_columns_when_the_first_row_lacks_one(tmp_path):
    # a walk with walls has no admittance bound: its rows lack that column; listed first, it once stopped the
    # battery (csv: "dict contains fields not in fieldnames") after every run had finished
    base = dict(method="constrained", step_ms=1.0, error="", duration_s=20.0, passed=False,
                **{k: 0.0 for k in criteria.TABLE_METRICS}, bound="ok 0.00", bound_infeasible=False)
    rows = [dict(walk="s2_inside", **base), dict(walk="turn_on_spot", **base, bound_admittance_held_s=0.0)]
    report.write_table(rows, tmp_path)
    lines = (tmp_path / "battery.csv").read_text().splitlines()
    assert lines[0].split(",")[-1] == "bound_admittance_held_s"
    assert lines[1].endswith(",") and lines[2].endswith(",0.0")


# -- metrics that hard stops cannot hide, on synthetic data with known answers -----------------------

def _ring(t, r_demand):
    """PPU at rest at (2, 2); the handle on the annulus (clipped), the hand goal at r_demand along +x."""
    r = np.clip(r_demand, g.R_I, g.R_E)
    z = np.zeros_like(t)
    return {"time": t, "Plant.x_E_x": 2.0 + r, "Plant.x_E_y": 2.0 + z, "Plant.x_L_x": 2.0 + z,
            "Plant.x_L_y": 2.0 + z, "UserModel.x_hand_goal_x": 2.0 + r_demand, "UserModel.x_hand_goal_y": 2.0 + z,
            "UserModel.e_hand": np.abs(r_demand - r), "UserModel.held_back": (np.abs(r_demand - r) > 0.15) * 1.0,
            "Plant.v_L_x": np.where(t >= 5.0, 0.5 * (t - 5.0), 0.0), "Plant.v_L_y": z}


def test_demanded_radius_outside_the_annulus_is_seen_although_r_stays_inside():
    t = np.arange(0.0, 10.0 + 1e-9, 0.01)
    rd = np.full_like(t, 0.8)
    rd[(t > 2.0) & (t <= 3.0)] = 0.2                 # 1 s asking for 0.223 m inside r_i
    rd[(t > 6.0) & (t <= 6.5)] = g.R_E + 0.1          # 0.5 s asking 10 cm beyond r_e
    a = metrics.compute(_ring(t, rd))["all"]
    assert a["r_min_m"] >= g.R_I and a["margin_m"] == pytest.approx(0.0, abs=1e-12)
    assert a["time_demand_outside_annulus_s"] == pytest.approx(1.5, abs=1e-9)
    assert a["worst_demand_outside_annulus_m"] == pytest.approx(g.R_I - 0.2)
    assert a["time_held_back_s"] == pytest.approx(1.0, abs=1e-9)      # 0.223 m > 0.15; 0.1 m is not
    assert a["max_e_hand_m"] == pytest.approx(g.R_I - 0.2)
    assert a["max_ppu_accel_m_s2"] == pytest.approx(0.5, rel=1e-6)   # v_L ramps at 0.5 m/s^2
    assert a["time_near_workspace_limit_s"] == pytest.approx(1.5, abs=1e-9)


def test_every_metric_has_a_docstring_saying_what_it_measures():
    for f in metrics.METRICS:
        assert f.__doc__ and len(f.__doc__.strip()) > 20, f.__name__


# -- scenario parameters that stay consistent -------------------------------------------------------

def _cli(*args):
    return subprocess.run([sys.executable, "-m", "cosim", *args], capture_output=True, text=True, timeout=600)


def test_a_path_parameter_from_the_cli_rederives_every_start_value(ssp_dir, tmp_path):
    from cosim.engine.record import read_csv
    from user_model.user import initial_state

    proc = _cli("run", str(ssp_dir / "s1_rope.ssp"), "--backend", "direct", "--stop-time", "0.01", "--out",
                str(tmp_path), "--no-progress", "--param", "UserModel.R=1.2", "--param", "UserModel.phi0=0.5")
    assert proc.returncode == 0, proc.stderr
    d = read_csv(tmp_path / "s1_rope.csv")
    init = initial_state(dict(scenario_parameters_user("s1_rope"), R=1.2, phi0=0.5))
    q = 2e-4                                                                  # the encoders' quantum and more
    assert d["Plant.x_E_x"][0] == pytest.approx(init["x_E_x"], abs=q)        # the plant starts at the new walk
    assert d["Plant.x_E_y"][0] == pytest.approx(init["x_E_y"], abs=q)
    assert math.hypot(d["Plant.x_L_x"][0] - init["x_L_x"], d["Plant.x_L_y"][0] - init["x_L_y"]) < q
    assert d["Admittance.x_E_ref_x"][0] == pytest.approx(init["x_E_x"])
    assert d["UserModel.e_hand"].max() < 0.01                                    # not jerked at t = 0


def scenario_parameters_user(name):
    return {k.split(".", 1)[1]: v for k, v in scenario_parameters(name).items() if k.startswith("UserModel.")}


@pytest.mark.parametrize("param,name", [("Plant.x_E0_x=2.3", "Plant.x_E0_x"), ("Target.R=1.2", "Target.R"),
                                        ("Prepositioner.x_head0_y=1.0", "Prepositioner.x_head0_y"),
                                        ("Plant.r_body=0.3", "Plant.r_body")])
def test_an_inconsistent_run_is_refused_in_one_line_unless_allowed(ssp_dir, tmp_path, param, name):
    args = ["run", str(ssp_dir / "s1_rope.ssp"), "--backend", "direct", "--stop-time", "0.01", "--out",
            str(tmp_path), "--no-progress", "--param", param]
    proc = _cli(*args)
    assert proc.returncode == 2 and proc.stderr.startswith("error:") and name in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert _cli(*args, "--allow-inconsistent").returncode == 0


def test_a_study_style_full_override_passes_the_check(ssp_dir, tmp_path):
    from cosim.engine import master
    from cosim.study.params import format_override, parameter_table
    from cosim.model.scenarios import consistent_parameters

    types = parameter_table()
    params = consistent_parameters("walk_square_ccw", {"UserModel.v_walk": 1.1, "UserModel.r_turn": 0.4})
    ov = [format_override(n, v, types[n][1]) for n, v in params.items()]
    res = master.simulate(ssp_dir / "walk_square_ccw.ssp", tmp_path / "a.csv", backend="direct", stop_time=0.05,
                          overrides=ov, workdir=tmp_path)
    assert res.steps == 50


def test_the_fmu_backend_gives_the_same_battery_rows(ssp_dir):
    t = battery.tasks(walks=["turn_on_spot"], method_names=["fused"], step_sizes=[1e-2], horizon=1.0)[0]
    a = battery.run_task(t, ssp_dir, backend="direct")
    b = battery.run_task(t, ssp_dir, backend="fmu")
    assert a["error"] is None and b["error"] is None
    assert a["metrics"] == b["metrics"]


def test_two_processes_give_the_same_rows_as_one(ssp_dir, tmp_path):
    kw = dict(walks=["noisy_square"], method_names=["rope", "virtual"], step_sizes=[1e-2], horizon=1.0, seeds=2,
              figures=False, log=lambda *_: None)
    one = battery.run_battery(ssp_dir, tmp_path / "a", workers=1, **kw)
    two = battery.run_battery(ssp_dir, tmp_path / "b", workers=2, **kw)
    assert one == two and len(one) == 2 and all(r["seeds"] == 2 for r in one)
    assert (tmp_path / "a" / "battery.csv").read_bytes() == (tmp_path / "b" / "battery.csv").read_bytes()


def test_min_clearance_leaves_out_the_sample_before_the_first_exchange():
    t = np.arange(0.0, 1.0 + 1e-9, 0.01)
    d = _ring(t, np.full_like(t, 0.8))
    d["Plant.clearance_user"] = np.where(t == 0.0, -0.2, 0.1 + t)
    d["Plant.clearance_user"][50] = 0.02
    assert metrics.compute(d)["all"]["min_user_clearance_m"] == pytest.approx(0.02)
