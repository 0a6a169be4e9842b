"""Probe walks (cosim.model.probes): battery walks changed, run on their walk's archive with overrides."""
from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from cosim.battery import run as battery
from cosim.model import probes
from cosim.model.walks import WALKS
from user_model.user import UserModel


def _head_path(user: dict, t_end: float, dt: float = 0.01):
    m = UserModel(**user)
    m.initialize()
    out = []
    for k in range(int(round(t_end / dt))):
        m.step_alone(k * dt, dt)
        out.append((m.x_head_x, m.x_head_y))
    return np.array(out)


def test_probes_are_new_walks_not_battery_walks():
    assert not set(probes.PROBES) & set(WALKS)
    for name, pr in probes.PROBES.items():
        assert pr["base"] in WALKS and pr["changed"], name
        assert any(WALKS[pr["base"]]["user"].get(k) != v for k, v in pr["changed"].items()), name


def test_the_clockwise_square_goes_the_other_way_round():
    # the same start; 3 s in, the battery's square is on its bottom edge (y = 1), the probe on its left (x = 1)
    a = _head_path(WALKS["square_ccw"]["user"], 3.0)[-1]
    b = _head_path(probes.PROBES["square_cw"]["user"], 3.0)[-1]
    assert abs(a[1] - 1.0) < 0.05 and a[0] > 1.5
    assert abs(b[0] - 1.0) < 0.05 and b[1] > 1.5


def test_a_faster_probe_ends_sooner():
    assert probes.stop_time("square_ccw_fast") < probes.stop_time("square_ccw") < probes.stop_time("square_ccw_slow")


def test_the_probe_tasks_carry_their_overrides_and_the_walks_none():
    ts = battery.tasks(method_names=["constrained"], step_sizes=[1e-2], probes=True)
    assert {t["walk"] for t in ts} == set(probes.PROBES)
    for t in ts:
        assert t["overrides"] == probes.overrides(t["walk"]) and t["overrides"]
    assert all(t["overrides"] == [] for t in battery.tasks(method_names=["constrained"], step_sizes=[1e-2]))


@pytest.mark.parametrize("name", ["square_cw", "circle_r13_fast"])
def test_a_probe_runs_on_its_walk_archive_and_walks_the_changed_path(ssp_dir, name):
    t = dict(walk=name, method="constrained", code=battery.methods()["constrained"], step_size=1e-2, seed=1,
             stop_time=3.0, overrides=probes.overrides(name))
    r = battery.run_task(t, ssp_dir, keep_data=True)
    assert r["error"] is None
    d = r["data"]
    want = _head_path(probes.PROBES[name]["user"], 3.0)[-1]
    got = d["UserModel.x_head_x"][-1], d["UserModel.x_head_y"][-1]
    assert math.hypot(got[0] - want[0], got[1] - want[1]) < 0.03


def test_the_cli_names_an_unknown_probe_in_one_error_line(ssp_dir):
    p = subprocess.run([sys.executable, "-m", "cosim", "battery", "--probes", "--walks", "nope", "--ssp-dir",
                        str(ssp_dir)], capture_output=True, text=True)
    assert p.returncode == 2
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:") and "nope" in lines[0] and "square_cw" in lines[0]


def test_a_walk_asked_for_among_the_probes_or_a_probe_among_the_walks_is_pointed_to_the_other_list():
    from cosim.errors import CosimError

    with pytest.raises(CosimError, match=r"'square_ccw' is a walk: without --probes"):
        battery.tasks(["square_ccw"], probes=True)
    with pytest.raises(CosimError, match=r"'square_small' is a probe: with --probes"):
        battery.tasks(["square_small"])
    with pytest.raises(CosimError, match=r"^no walk 'nope'; walks: "):
        battery.tasks(["nope"])


def test_the_probes_table_carries_the_admittance_bound(ssp_dir, tmp_path):
    # the out-and-back U-turn holds the user back even with the handle exactly at the admittance's
    # reference (AB1): its rows are marked infeasible; the clockwise square's are not
    rows = battery.run_battery(ssp_dir, tmp_path, walks=["out_and_back", "square_cw"], method_names=["constrained"],
                               step_sizes=[1e-2], workers=1, log=lambda *a: None, probes=True)
    by = {r["walk"]: r for r in rows}
    assert by["out_and_back"]["bound_infeasible"] and by["out_and_back"]["bound"].startswith("adm INFEAS")
    assert not by["square_cw"]["bound_infeasible"] and by["square_cw"]["bound"] == "adm ok 0.00"
    assert "shown infeasible for any prepositioner" in (tmp_path / "battery.txt").read_text()
