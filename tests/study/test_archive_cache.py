"""A worker's cached archive: the description open_ssp gives, a copy of its own per run, keyed by content."""
import shutil

import pytest

from cosim.engine import master, metrics_stream
from cosim.errors import SSPError
from cosim.ssp.read import open_ssp
from cosim.study import archive_cache
from cosim.study.execute import _Discard, _task, execute_run
from cosim.study.expand import expand, run_overrides
from cosim.study.spec import study_from_dict


def _content(desc):
    return {"name": desc.name, "start": desc.start_time, "stop": desc.stop_time, "step": desc.step_size,
            "sets": desc.parameter_sets, "warnings": desc.warnings,
            "connections": [vars(c) for c in desc.connections],
            "components": {n: (c.source, c.connectors, c.parameters, sorted(c.variables),
                               c.fmu.read_bytes()) for n, c in desc.components.items()}}


@pytest.fixture(autouse=True)
def _fresh_cache():
    archive_cache.clear()
    yield
    archive_cache.clear()


def test_the_cached_description_is_what_open_ssp_reads(ssp_dir, tmp_path):
    for name in ("s1_rope.ssp", "s2_maxdist.ssp"):
        fresh = open_ssp(ssp_dir / name, tmp_path / name)
        assert _content(archive_cache.open_cached(ssp_dir / name)) == _content(fresh)
        assert _content(archive_cache.open_cached(ssp_dir / name)) == _content(fresh)   # the hit


def test_a_run_changing_its_copy_leaves_the_next_copy_alone(ssp_dir, tmp_path):
    ssp = ssp_dir / "s1_rope.ssp"
    first = archive_cache.open_cached(ssp)
    master.apply_overrides(first, master.parse_overrides(["UserModel.R=1.9", "Plant.l1=0.41"]))
    first.warnings.append("a warning of the first run")
    second = archive_cache.open_cached(ssp)
    assert _content(second) == _content(open_ssp(ssp, tmp_path))
    assert second.components["UserModel"].parameters is not first.components["UserModel"].parameters


def test_an_archive_rewritten_in_place_is_read_again(ssp_dir, tmp_path):
    path = tmp_path / "study.ssp"
    shutil.copy(ssp_dir / "s1_rope.ssp", path)
    a = archive_cache.open_cached(path)
    shutil.copy(ssp_dir / "s2_rope.ssp", path)   # same name, other walk and parameters
    b = archive_cache.open_cached(path)
    assert _content(b) == _content(open_ssp(ssp_dir / "s2_rope.ssp", tmp_path / "ref"))
    assert _content(a) != _content(b)


def test_a_bad_archive_fails_as_open_ssp_does_and_is_not_kept(tmp_path):
    bad = tmp_path / "bad.ssp"
    bad.write_bytes(b"not a zip")
    with pytest.raises(SSPError, match="not a zip archive"):
        archive_cache.open_cached(bad)
    with pytest.raises(SSPError, match="no such file"):
        archive_cache.open_cached(tmp_path / "missing.ssp")
    assert not archive_cache._cache


def test_runs_after_other_runs_in_one_worker_equal_runs_in_a_fresh_one(ssp_dir, tmp_path):
    # the same process runs points one after the other, as a pool worker does: each run's metrics
    # must be, bit for bit, those of the same run opened afresh (no override of an earlier run carried over)
    ssp = ssp_dir / "s1_rope.ssp"
    study = study_from_dict({"study": {"name": "c", "ssp": str(ssp), "stop_time": 0.4, "seeds": 2,
                                       "metrics": ["all.margin_m"]},
                             "grid": {"UserModel.R": [1.2, 1.7], "Prepositioner.L_tail": [2.0, 5.0]},
                             "link": {"Target.R": "UserModel.R"}})
    runs = expand(study)
    cached = [execute_run(_task(study, r, None), str(ssp)) for r in runs]
    assert len(archive_cache._cache) == 1
    assert len({repr(rec["metrics"]) for rec in cached}) >= 4   # R and L_tail change the metrics
    for r, rec in zip(runs, cached):
        assert rec["status"] == "ok", rec["error"]
        fresh = master.simulate(ssp, None, backend="direct", stop_time=0.4,
                                overrides=run_overrides(study, r["point"], r["seed"]), workdir=tmp_path,
                                metrics={"startup_distance": study.startup_distance,
                                         "chunk_rows": metrics_stream.FILE_CHUNK_ROWS},
                                make_recorder=lambda _m: _Discard())
        assert rec["metrics"] == {p: fresh.metrics[p] for p in rec["metrics"]}
