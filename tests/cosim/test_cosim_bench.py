"""`make bench` runs on a short horizon and writes every row (no timing is asserted)."""
from __future__ import annotations

import json

from cosim.bench import closed_loop as bench


def test_bench_writes_every_row(ssp_dir, tmp_path):
    res = bench.run_all(ssp_dir, tmp_path, horizon=0.2, repeat=1)
    data = json.loads((tmp_path / "bench.json").read_text())
    assert data["closed_loop"] == json.loads(json.dumps(res["closed_loop"]))
    runners = {"ours, Jacobi (FMUs)", "ours, Jacobi (FMUs), Parquet", "ours, Gauss-Seidel (FMUs)", "direct (no FMI)",
               "fmpy simulate_ssp"}
    for scenario in bench.SCENARIOS:
        rows = {r["runner"]: r for r in data["closed_loop"] if r["scenario"] == scenario}
        assert runners <= set(rows)
        for label in ("ours, Jacobi (FMUs)", "ours, Gauss-Seidel (FMUs)", "direct (no FMI)"):
            assert rows[label]["us_per_step_min"] > 0 and rows[label]["real_time_factor_best"] > 0
        for r in rows.values():
            assert "us_per_step_min" in r or r.get("error")
    assert [r["arm_model"] for r in data["arm_models"]] == ["lumped", "linkage"]
    assert all(r["plant_step_us_min"] > 0 for r in data["arm_models"])
    assert {r["fmu"] for r in data["per_fmu"]} == {"UserModel", "Plant", "Admittance", "Prepositioner", "Target"}
    calls = {r["fmu"]: r for r in data["fmi_calls"]}
    assert set(calls) == {"UserModel", "Plant", "Admittance", "Prepositioner", "Target"}
    for r in calls.values():
        assert r["getReal_all_outputs_us"] > 0 and r["doStep_us"] > 0 and r["component_step_us"] > 0
        for target in ("target_getReal_lt_1us", "target_doStep_within_2us"):
            assert r[target] in ("met", "missed")
    assert [r["method"] for r in data["prepositioner_corner"]] == ["rope", "constrained"]
    assert all(r["us_per_step"] > 0 for r in data["prepositioner_corner"])
    from cosim.bench.prepositioner import BENCH_WALKS

    assert [r["walk"] for r in data["prepositioner_walks"]] == list(BENCH_WALKS)
    assert all(r["steps"] > 0 and r["rope_us"] > 0 and r["constrained_us"] > 0 for r in data["prepositioner_walks"])
    assert data["memory"]["exit_code"] == 0 and data["memory"]["max_rss_MiB"] > 10
    shares = [v["share"] for v in data["profile"].values()]
    assert abs(sum(shares) - 1.0) < 1e-9
    assert {r["executor"] for r in data["study"]} == {"local", "dask"}
    for r in data["study"]:
        assert r["runs_per_min_1_worker"] > 0 and r["runs_per_min_2_workers"] > 0
    assert {r["format"] for r in data["recording"]} == {"csv", "parquet"}
    assert all(r["us_per_step"] > 0 for r in data["recording"])
    assert data["memory_growth"]["short_MiB"] > 10 and data["memory_growth"]["long_MiB"] > 10
    prof = data["c_loop_profile"]
    assert {r["unit"] for r in prof} == {"UserModel", "Plant", "Admittance", "Prepositioner", "Target", "(master)"}
    assert all(r["doStep_us"] > 0 for r in prof if r["unit"] != "(master)")
    assert "ours, Python loop, Parquet" in {r["runner"] for r in data["closed_loop"]}
    whole = {(r["scenario"], r["loop"], r["format"]) for r in data["whole_runs"]}
    assert whole == {(s, loop, f) for s in bench.SCENARIOS for loop, f in
                     (("c", "parquet"), ("python", "parquet"), ("c", "csv"))}
    md = (tmp_path / "bench.md").read_text()
    assert all(0 < r["before_first_step_s"] < r["wall_s_min"] and 0 < r["after_last_step_s"] < r["wall_s_min"]
               for r in data["whole_runs"])
    for target in ("over the bench's short horizon", "every output in Parquet, metrics as it goes",
                   "setup of that run, outside the stepping",
                   "ours through the FMUs / direct",
                   "recording every output", "memory flat in run length"):
        assert target in md, target
    assert md.count("(target") >= 2 * len(bench.SCENARIOS) + 2
    assert "## Closed loop" in md and "## Per FMU" in md and "## Where our runner's time goes" in md
    assert {r["component"] for r in data["interleave"]} == {"UserModel", "Plant", "Admittance", "Prepositioner",
                                                             "Target", "(the five)"}
    assert "between the others' steps" in md
    assert "FMI calls timed in C" in md and "C master loop against the Python loop" in md


def test_the_corner_replay_puts_method_4_at_its_relaxed_level():
    # the bench's second prepositioner table claims every choice there is made at the relaxed level
    # (C9): replayed into method 4 with S1's parameters, the planner is at level >= 2 after the first
    # choices, and the PPU reference stays inside the box
    from cosim.bench.prepositioner import _INPUTS, _record, corner_rows

    params, _, cls = _record(0.01, 1e-3)
    c = cls(**dict(params, method=4))
    c.initialize()
    levels = []
    for k, vals in enumerate(corner_rows(600)):
        c.__dict__.update(zip(_INPUTS, vals))
        c.step(k * 1e-3, 1e-3)
        levels.append(c._planner.level)
    assert min(levels[20:]) >= 2
    assert c.x_L_min <= c.x_L_ref_x <= c.x_L_max and c.y_L_min <= c.x_L_ref_y <= c.y_L_max


def test_the_whole_walk_replay_records_method_4s_own_inputs():
    # the third table replays what method 4 sees on a walk: the recorded inputs are those of a closed
    # loop with method 4, so the recorded PPU follows the reference method 4 gives when they are replayed
    # into it (the PD's lag), not another method's
    from cosim.bench.prepositioner import _INPUTS, _record

    params, rows, cls = _record(2.0, 1e-3, "walk_square_ccw", method=4)
    assert len(rows) == 2000 and params["method"] == 4
    c = cls(**params)
    c.initialize()
    refs = []
    for k, vals in enumerate(rows):
        c.__dict__.update(zip(_INPUTS, vals))
        c.step(k * 1e-3, 1e-3)
        refs.append((c.x_L_ref_x, c.x_L_ref_y))
    # the PPU (an input) follows the reference the replay gives: within 2 cm (the PD lags 1 cm there;
    # recorded with the rope method, the PPU is 6 cm off it)
    ppu = [(r[_INPUTS.index("x_L_x")], r[_INPUTS.index("x_L_y")]) for r in rows]
    lag = max(((a - x) ** 2 + (b - y) ** 2) ** 0.5 for (a, b), (x, y) in zip(refs[:-1], ppu[1:]))
    assert lag < 0.02
