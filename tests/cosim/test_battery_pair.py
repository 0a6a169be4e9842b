"""The battery's causal pairs (F7): two walks alike until a turn shows its direction, in the rows and the summary."""
from __future__ import annotations

import csv
import math
import time

import numpy as np
import pytest

from cosim.battery import feasibility as fb
from cosim.battery.criteria import TABLE_METRICS
from cosim.battery.report import format_table, pass_summary, write_table
from cosim.model.walks import WALKS
from interface import geometry as geo
from scripted_walks import turns

MIDDLE_Y = 0.5 * (geo.BOX_Y_MIN + geo.BOX_Y_MAX)


def _row(walk, method, passed, step_ms=10.0):
    r = dict(walk=walk, method=method, step_ms=step_ms, seeds=1, error="", duration_s=5.0, passed=passed, failed="")
    r.update({k: 0.1 for k in TABLE_METRICS})
    return r


def _by_walk(pair, walks):
    """The bounds of ``walks`` (each alone feasible) with ``pair`` added as :func:`cosim.battery.feasibility.bounds`
    adds it."""
    by_walk = {w: {"sound": dict(bad_s=0.0, allowance_s=0.3, infeasible=False)} for w in walks}
    fb.add_pair(by_walk, pair)
    return by_walk


def test_the_declared_pairs_are_battery_walks_not_probes():
    assert fb.CAUSAL_PAIRS and all(a in WALKS and b in WALKS and a != b for a, b in fb.CAUSAL_PAIRS)
    assert ("turn_on_spot", "turn_on_spot_right") in fb.CAUSAL_PAIRS
    assert fb.pairs_in(["turn_on_spot", "circle_ccw"]) == []
    assert fb.pairs_in(["turn_on_spot_right", "zigzag", "turn_on_spot"]) == [("turn_on_spot", "turn_on_spot_right")]


def test_a_turn_pair_with_the_hand_beyond_the_box_edge_is_a_causal_pair_in_rows_table_and_summary(tmp_path):
    # the scripted turns of test_side_split, hand 0.15 m beyond x_max: each side of the body serves one turn
    pair = fb.sides_summary(turns((geo.BOX_X_MAX - 0.30, MIDDLE_Y)), step=0.015)
    assert pair["walks"] == ["left", "right"] and pair["infeasible"]
    rows = [_row("left", "rope", False), _row("right", "rope", False),
            _row("left", "constrained", True), _row("right", "constrained", False),
            _row("left", "fused", True), _row("right", "fused", True),
            _row("circle", "constrained", True)]
    fb.attach(rows, _by_walk(pair, ["left", "right", "circle"]))
    assert [r.get("causal_pair") for r in rows] == ["right", "left"] * 3 + [None]
    assert not any(r["bound_infeasible"] for r in rows)            # the pair is a fact of its own
    summary = pass_summary(rows)
    assert ("no causal prepositioner passes both left and right with the handle at its goal "
            "(F7, controller.side_split)") in summary
    line = [x for x in summary.splitlines() if x.startswith("  left / right:")]
    assert line == ["  left / right: at least one passed by 2 of 3 method x step: rope 10 ms neither; "
                    "fused 10 ms both (so the handle was off its goal); constrained 10 ms left"]
    assert "pass" in format_table(rows).splitlines()[0]
    write_table(rows, tmp_path)
    with open(tmp_path / "battery.csv", newline="") as f:
        back = list(csv.DictReader(f))
    assert [r["causal_pair"] for r in back] == ["right", "left"] * 3 + [""]
    assert all(set(r) == set(back[0]) for r in back)
    assert summary in (tmp_path / "battery.txt").read_text()


def test_the_same_turns_with_the_hand_inside_the_box_are_no_causal_pair():
    # the hand 0.15 m inside the box edge: one state serves both turns, the column is empty, no line
    pair = fb.sides_summary(turns((geo.BOX_X_MAX - 0.60, MIDDLE_Y)), step=0.015)
    assert not pair["infeasible"]
    rows = [_row("left", "constrained", True), _row("right", "constrained", True)]
    fb.attach(rows, _by_walk(pair, ["left", "right"]))
    assert [r["causal_pair"] for r in rows] == ["", ""]
    assert "causal" not in pass_summary(rows)


def test_a_lagged_pair_says_the_lag_it_assumed_in_rows_line_and_summary(tmp_path):
    # the hand 20 cm beyond x_max: with the handle up to 15 cm off its goal still one side per turn (F7 with
    # lag); the rows, the pair's line and the summary say the lag, not "at its goal"
    pair = fb.sides_summary(turns((geo.BOX_X_MAX - 0.25, MIDDLE_Y)), step=0.015, e_lag=0.15, lag_step=0.05)
    assert pair["infeasible"] and pair["e_lag_m"] == 0.15 and pair["lag_step_m"] == 0.05
    assert "INFEASIBLE with the handle within 0.15 m of its goal (F7)" in fb._pair_line(pair)
    rows = [_row("left", "fused", True), _row("right", "fused", True)]
    fb.attach(rows, _by_walk(pair, ["left", "right"]))
    assert [r["causal_pair"] for r in rows] == ["right", "left"]
    assert [r["causal_pair_e_lag_m"] for r in rows] == [0.15, 0.15]
    summary = pass_summary(rows)
    assert ("no causal prepositioner passes both left and right with the handle within 0.15 m of its goal "
            "(F7, controller.side_split)") in summary
    assert "at its goal" not in summary
    assert "fused 10 ms both (so the handle was more than 0.15 m off its goal at times)" in summary
    write_table(rows, tmp_path)
    assert summary in (tmp_path / "battery.txt").read_text()


def test_the_battery_pair_assumes_the_walks_held_back_dist(tmp_path, monkeypatch):
    # SIDES leaves e_lag to the walks: their user's held_back_dist (walk_samples' e_tol less the goal's
    # motion in one 10 ms step), in the cache key; e_lag 0 (the hand at its goal) is another key
    from cosim.battery.samples import walk_samples

    calls = []

    def fake(samples, **kw):
        calls.append(kw)
        return dict(walks=list(samples), kw=kw)

    monkeypatch.setattr(fb, "sides_summary", fake)
    a, b = fb.CAUSAL_PAIRS[0]
    assert fb.SIDES["e_lag"] is None
    p = fb.pair_summary(a, b, tmp_path)
    lag = p["kw"]["e_lag"]
    assert lag == fb.held_back_dist(a) == fb.held_back_dist(b)
    w = walk_samples(a)
    assert 0.0 < w["e_tol"] - lag < 0.02
    assert fb.pair_summary(a, b, tmp_path) == p and len(calls) == 1
    assert fb.pair_summary(a, b, tmp_path, dict(fb.SIDES, e_lag=0.0))["kw"]["e_lag"] == 0.0
    assert len(calls) == 2 and len(list(tmp_path.glob(f"sides-{a}+{b}-*.json"))) == 2


def test_without_the_pair_the_rows_have_no_column_and_the_summary_no_line():
    rows = [_row("turn_on_spot", "constrained", True), _row("turn_on_spot_right", "constrained", False)]
    fb.attach(rows, {w: {"sound": dict(bad_s=0.0, allowance_s=0.3, infeasible=False)} for w in ("turn_on_spot",)})
    assert not any("causal_pair" in r for r in rows)
    assert "causal" not in pass_summary(rows)


def test_the_cache_computes_once_per_key(tmp_path):
    calls = []

    def compute():
        calls.append(1)
        return dict(x=len(calls), none=None)

    a = fb._cached(tmp_path, "sides-a+b", dict(p={"a": 1}, o={"step": 0.01}), compute)
    assert fb._cached(tmp_path, "sides-a+b", dict(p={"a": 1}, o={"step": 0.01}), compute) == a == dict(x=1, none=None)
    assert fb._cached(tmp_path, "sides-a+b", dict(p={"a": 1}, o={"step": 0.005}), compute)["x"] == 2
    assert fb._cached(None, "sides-a+b", dict(p={"a": 1}, o={"step": 0.01}), compute)["x"] == 3
    assert len(list(tmp_path.glob("sides-a+b-*.json"))) == 2


def test_the_probes_admittance_bound_alone_computes_no_pair():
    # sound False (the probes' bounds): neither the geometric bound nor the pairs, even with both walks listed
    by_walk = fb.bounds(list(fb.CAUSAL_PAIRS[0]), cache_dir=None, sound=False)
    assert all(set(b) == {"admittance"} for b in by_walk.values())


@pytest.fixture(scope="module")
def pair_cache(tmp_path_factory):
    """One cache folder for the module's battery tests (the pair is computed once)."""
    return tmp_path_factory.mktemp("bound_cache")


@pytest.mark.battery
def test_no_causal_prepositioner_passes_both_turns_on_the_spot_with_the_handle_within_held_back_dist(pair_cache):
    # about half a minute on the 2-core machine (every 10 ms sample of both walks on a 1 cm grid, the handle
    # anywhere within held_back_dist of its goal on a 3 cm grid)
    from cosim.battery.samples import walk_samples

    a, b = fb.CAUSAL_PAIRS[0]
    tmp_path = pair_cache / "pair"
    t0 = time.perf_counter()
    p = fb.pair_summary(a, b, tmp_path)
    wall = time.perf_counter() - t0
    assert p["walks"] == [a, b] and p["infeasible"]
    assert p["e_lag_m"] == fb.held_back_dist(a) > 0.0
    # the split is the last sample at which both walks' hand and head agree (the same user model until then)
    wa, wb = walk_samples(a), walk_samples(b)
    k = int(round(p["t_split_s"] / fb.SIDES["dt"]))
    same = [np.array_equal(wa[x][:k + 1], wb[x][:k + 1]) for x in ("hand", "head")]
    then = [np.array_equal(wa[x][k + 1], wb[x][k + 1]) for x in ("hand", "head")]
    assert all(same) and not all(then)
    # two parts, one each side of the body (the hand beyond x_max); each is lost on one turn and serves the other
    # to the end: the left turn (turn_on_spot) needs the left side (y above the head), the right turn the right
    y_head = wa["head"][k][1]
    assert wa["hand"][k][0] > geo.BOX_X_MAX
    ys = [c["y"] for c in p["components"]]
    assert len(ys) == 2 and min(ys) < y_head < max(ys)
    left, right = (0, 1) if ys[0] > ys[1] else (1, 0)
    assert p["empty_at_s"][a][left] is None and p["empty_at_s"][b][right] is None
    lost = p["empty_at_s"][a][right], p["empty_at_s"][b][left]
    assert all(t is not None for t in lost)
    # lost during the turn (180 degrees at the walk's psi_dot_max), not after it
    turn_s = math.pi / WALKS[a]["user"]["psi_dot_max"]
    assert all(p["t_split_s"] < t < p["t_split_s"] + turn_s + 0.5 for t in lost)
    # kept in the cache: the second call reads it
    assert len(list(tmp_path.glob(f"sides-{a}+{b}-*.json"))) == 1
    t0 = time.perf_counter()
    assert fb.pair_summary(a, b, tmp_path) == p
    assert time.perf_counter() - t0 < 0.1 * wall


@pytest.mark.battery
def test_the_bounds_of_the_turn_walks_name_each_other_and_leave_each_walk_feasible(pair_cache):
    a, b = fb.CAUSAL_PAIRS[0]
    by_walk = fb.bounds([a, b, "square_ccw"], pair_cache / "pair")
    assert "pairs" not in by_walk["square_ccw"]
    assert [p["other"] for p in by_walk[a]["pairs"]] == [b] and [p["other"] for p in by_walk[b]["pairs"]] == [a]
    rows = [_row(w, "constrained", w == b) for w in (a, b, "square_ccw")]
    fb.attach(rows, by_walk)
    assert [r.get("causal_pair") for r in rows] == [b, a, None]
    # each walk alone is not shown infeasible (the sound bound and the admittance bound): the pair is what is
    assert not rows[0]["bound_infeasible"] and not rows[1]["bound_infeasible"]
    assert f"no causal prepositioner passes both {a} and {b}" in pass_summary(rows)
    assert f"  {a} / {b}: at least one passed by 1 of 1 method x step: constrained 10 ms {b}" in pass_summary(rows)
