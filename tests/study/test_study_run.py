"""A small study locally and on a Dask LocalCluster: the same table; failures recorded; exact agreement."""
from __future__ import annotations

import csv


from cosim.engine import master, metrics
from cosim.study.expand import run_overrides
from cosim.study.journal import read_journal
from cosim.study.run import run_study
from cosim.study.tables import read_table
from interface import geometry as g

from study_common import strip_wall


def test_table_has_every_run_varied_parameter_metric_and_error(small_reference):
    res = small_reference
    s = res.study
    assert res.total == 12 and res.executed == 12 and res.skipped == 0
    assert res.columns == ["run_id", "UserModel.R", "Prepositioner.method", "Prepositioner.L_tail", "Target.R",
                           "seed", *s.metrics, "wall_time_s", "error"]
    rows = res.rows
    assert [r["run_id"] for r in rows] == sorted(r["run_id"] for r in rows)
    assert len({r["run_id"] for r in rows}) == 12
    assert {(r["UserModel.R"], r["Prepositioner.method"], r["Prepositioner.L_tail"], r["seed"]) for r in rows} == \
        {(R, m, L, s) for R in (1.2, 1.5) for m, L in ((1, 5.0), (2, 5.0), (1, 0.0)) for s in (1, 2)}
    for r in rows:
        assert r["Target.R"] == r["UserModel.R"]
        assert r["wall_time_s"] > 0
        if r["Prepositioner.L_tail"] == 0.0:      # refused by the prepositioner; recorded, the rest ran
            assert r["error"].startswith("SimulationError") and "L_tail" in r["error"]
            assert all(r[m] is None for m in s.metrics)
        else:
            assert r["error"] is None
            # the manipulator stays inside its annulus and the margin is the nearer of the two limits
            assert g.R_I <= r["all.r_min_m"] <= r["all.r_max_m"] <= g.R_E
            assert r["all.margin_m"] == min(r["all.r_min_m"] - g.R_I, g.R_E - r["all.r_max_m"])
            assert r["after_startup.margin_m"] >= r["all.margin_m"]
    assert res.failed == 4


def test_parquet_and_csv_hold_the_same_table(small_reference):
    res = small_reference
    pq_rows = read_table(res.parquet)
    assert pq_rows == res.rows
    with open(res.csv, newline="") as f:
        lines = list(csv.reader(f))
    assert lines[0] == res.columns
    for line, row in zip(lines[1:], res.rows):
        for c, text in zip(res.columns, line):
            v = row[c]
            if v is None:
                assert text == ""
            elif isinstance(v, float):
                assert float(text) == v      # exact round trip
            else:
                assert text == str(v)


def test_plots_are_written(small_reference):
    assert [p.name for p in small_reference.plots] == ["margin.png", "heat.png"]
    for p in small_reference.plots:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 5000


def test_a_row_equals_a_direct_run_with_the_same_overrides(small_reference, ssp_dir, tmp_path):
    res = small_reference
    row = next(r for r in res.rows if r["error"] is None and r["Prepositioner.method"] == 1)
    point = {n: row[n] for n in res.study.varied}
    out = master.simulate(ssp_dir / "s1_rope.ssp", tmp_path / "one.csv", backend="fmu", stop_time=1.0,
                          overrides=run_overrides(res.study, point, row["seed"]), workdir=tmp_path)
    m = metrics.from_csv(out.csv, startup_distance=0.1)
    for name in res.study.metrics:
        part, _, key = name.partition(".")
        assert m[part][key] == row[name]


def test_same_table_on_a_dask_local_cluster(small_study, small_reference, tmp_path):
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=":0") as cluster:
        res = run_study(small_study, tmp_path, scheduler=cluster.scheduler_address, progress=False, plots=False)
    assert res.executed == 12
    assert strip_wall(res.rows) == strip_wall(small_reference.rows)
    # the runs really ran in the cluster's worker processes, not here
    import os

    pids = {r["pid"] for r in read_journal(tmp_path / "journal.jsonl")}
    assert os.getpid() not in pids and 1 <= len(pids) <= 2


def test_fmu_backend_gives_the_same_table(small_study, small_reference, tmp_path):
    res = run_study(small_study, tmp_path, workers=2, backend="fmu", progress=False, plots=False)

    def same(rows):  # the error text names the FMI call for the FMU backend; the failure is the same
        return [{**r, "error": r["error"] is not None and "L_tail" in r["error"]} for r in strip_wall(rows)]

    assert same(res.rows) == same(small_reference.rows)
    assert {r["backend"] for r in read_journal(tmp_path / "journal.jsonl")} == {"fmu"}
