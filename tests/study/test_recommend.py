"""Recommendations per motion class: the right choice, valid .ssv files that run."""
from __future__ import annotations

import csv

import pytest
from lxml import etree

from cosim.engine import master, metrics_stream
from cosim.ssp.read import open_ssp
from cosim.ssp.pack import bind_parameter_set
from cosim.study.recommend import recommend, ssv_overrides
from cosim.study.run import run_study

TUNE_STUDY = """
[study]
name = "tune"
ssp = "{ssp}"
stop_time = 2.0
seeds = 1
startup_distance = 0.3
metrics = ["after_startup.margin_m", "after_startup.min_user_clearance_m"]

[fixed]
"UserModel.t_stand0" = 0.1
"UserModel.t_acc" = 0.3

[grid]
"UserModel.R" = [1.2, 1.6]
"Prepositioner.L_tail" = [1.0, 5.0]
"Prepositioner.r_opt" = [0.7, 0.805]

[link]
"Target.R" = "UserModel.R"

[recommend]
tune = ["Prepositioner.L_tail", "Prepositioner.r_opt"]
curvature_bands = [0.5, 0.7, 0.9]
speed_bands = [0.0, 2.0]
"""


@pytest.fixture(scope="module")
def tuned(ssp_dir, tmp_path_factory):
    folder = tmp_path_factory.mktemp("tune")
    path = folder / "tune.toml"
    path.write_text(TUNE_STUDY.format(ssp=ssp_dir / "s1_rope.ssp"))
    res = run_study(path, folder / "out", workers=2, progress=False)
    return res, recommend(path, folder / "out")


def test_each_class_gets_the_feasible_candidate_with_the_best_worst_case_margin(tuned):
    res, recs = tuned
    assert [(r.curvature_band, r.speed_band) for r in recs] == [("0.5-0.7", "0-2"), ("0.7-0.9", "0-2")]
    for rec, R in zip(recs, (1.6, 1.2)):       # 1/1.6 = 0.625, 1/1.2 = 0.83
        rows = [r for r in res.rows if r["UserModel.R"] == R]
        assert rec.n_runs == len(rows) == 4 and rec.n_candidates == 4
        feasible = [r for r in rows if r["error"] is None and r["after_startup.min_user_clearance_m"] > 0]
        assert feasible and rec.n_feasible == len(feasible)
        best = max(feasible, key=lambda r: r["after_startup.margin_m"])
        assert rec.values == {"Prepositioner.L_tail": best["Prepositioner.L_tail"],
                              "Prepositioner.r_opt": best["Prepositioner.r_opt"]}
        assert rec.objective == best["after_startup.margin_m"] > 0
        assert rec.motion_points == [{"UserModel.R": R, "Target.R": R}]


def test_recommendation_tables_are_written(tuned):
    res, recs = tuned
    folder = res.out_dir / "recommend"
    with open(folder / "recommendation.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(recs)
    for row, rec in zip(rows, recs):
        assert float(row["Prepositioner.r_opt"]) == rec.values["Prepositioner.r_opt"]
        assert row["ssv"] == rec.ssv.name
    md = (folder / "recommendation.md").read_text().splitlines()
    assert md[2].startswith("| curvature_band_1_per_m") and len(md) == 4 + len(recs)


def test_recommended_parameter_sets_validate_and_run(tuned, ssp_dir, tmp_path):
    from fmpy.ssp.ssd import validate_tree

    res, recs = tuned
    rec = recs[1]
    tree = etree.parse(str(rec.ssv)).getroot()
    validate_tree(tree, "SystemStructureParameterValues.xsd")
    names = [p.get("name") for p in tree.iter("{*}Parameter")]
    assert names == ["Prepositioner.L_tail", "Prepositioner.r_opt"]

    # 1. the full consistent overrides for the class's motion reproduce the study's run exactly
    motion = rec.motion_points[0]
    out = master.simulate(ssp_dir / "s1_rope.ssp", tmp_path / "a.csv", backend="direct", stop_time=2.0,
                          overrides=ssv_overrides(rec.ssv, res.study, motion, seed=1), workdir=tmp_path)
    m = metrics_stream.from_file(out.csv, startup_distance=0.3)
    row = next(r for r in res.rows if r["UserModel.R"] == motion["UserModel.R"]
               and all(r[k] == v for k, v in rec.values.items()))
    assert m["after_startup"]["margin_m"] == row["after_startup.margin_m"]

    # 2. bound at system level into the .ssp, the runner applies it over the scenario's values
    bound = bind_parameter_set(ssp_dir / "s1_rope.ssp", rec.ssv, tmp_path / "bound.ssp")
    desc = open_ssp(bound, tmp_path / "x")
    for k, v in rec.values.items():
        comp, _, name = k.partition(".")
        assert desc.components[comp].parameters[name] == v
    b = master.simulate(bound, tmp_path / "b.csv", backend="fmu", stop_time=0.3, workdir=tmp_path)
    c = master.simulate(ssp_dir / "s1_rope.ssp", tmp_path / "c.csv", backend="direct", stop_time=0.3,
                        overrides=ssv_overrides(rec.ssv), workdir=tmp_path)
    assert b.csv.read_bytes() == c.csv.read_bytes()
    d = master.simulate(ssp_dir / "s1_rope.ssp", tmp_path / "d.csv", backend="direct", stop_time=0.3,
                        workdir=tmp_path)
    if rec.values["Prepositioner.r_opt"] != 0.805 or rec.values["Prepositioner.L_tail"] != 5.0:
        assert d.csv.read_bytes() != c.csv.read_bytes()      # the set changed the run


def test_bench_study_measures_both_executors():
    from cosim.bench.study import bench_study

    res = bench_study(horizon=0.2, runs=2)
    for where in ("local", "dask"):
        assert res[where]["1"] > 0 and res[where]["2"] > 0
        assert res[where]["ratio"] == res[where]["2"] / res[where]["1"]


def test_recommend_refuses_a_folder_whose_runs_were_made_with_another_archive(tuned, ssp_dir, tmp_path):
    """The parameter studies' empty tables: the archive was rebuilt after 'study run' (its hash is
    part of a run's configuration), so no journal record matched and recommend wrote nothing.
    Now it says so."""
    from cosim.errors import CosimError
    from cosim.study.journal import JOURNAL

    res, _ = tuned
    out = res.parquet.parent
    path = out.parent / "tune.toml"
    with pytest.raises(CosimError, match="none of the .* runs .* was made with this configuration"):
        recommend(path, out, ssp=ssp_dir / "s1_virtual.ssp")
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(CosimError, match="no runs in"):
        recommend(path, empty)
    assert (out / JOURNAL).is_file()


def test_limits_and_constraint_min_exclude_candidates(tuned, tmp_path):
    """[recommend] limits (largest value of a kept metric in every run) and constraint_min: a limit
    no run can keep leaves every class without a recommendation; a loose one changes nothing."""
    res, recs = tuned
    out = res.parquet.parent
    base = (out.parent / "tune.toml").read_text()
    strict = tmp_path / "strict.toml"
    strict.write_text(base + 'limits = { "after_startup.margin_m" = -1.0 }\n')
    none = recommend(strict, out)
    assert none and all(r.values is None and r.n_feasible == 0 and r.ssv is None for r in none)
    loose = tmp_path / "loose.toml"
    loose.write_text(base + 'constraint_min = 0.0\nlimits = { "after_startup.margin_m" = 10.0 }\n')
    same = recommend(loose, out)
    assert [r.values for r in same] == [r.values for r in recs]
    recommend(out.parent / "tune.toml", out)         # the fixture's folder as it was


def test_a_rerun_recommendation_leaves_no_stale_parameter_set(tuned, tmp_path):
    res, recs = tuned
    out = res.parquet.parent
    strict = tmp_path / "strict2.toml"
    strict.write_text((out.parent / "tune.toml").read_text() + 'limits = { "after_startup.margin_m" = -1.0 }\n')
    recommend(strict, out)
    assert not list((out / "recommend").glob("*.ssv"))
    again = recommend(out.parent / "tune.toml", out)      # the fixture's folder as it was
    assert sorted(p.name for p in (out / "recommend").glob("*.ssv")) == sorted(r.ssv.name for r in again if r.ssv)
