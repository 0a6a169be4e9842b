"""The master's C loop (cosim.engine.cloop) against the Python loop, the reference: bit for bit.

Every run here is made twice through the FMUs, once by the C loop and once with
``COSIM_MASTER=python``; the result files must be equal byte for byte (CSV and Parquet), and
the streamed metrics equal.  The chunk entry points (``write_rows``) must give the files and
metrics that row-by-row writing gives, whatever the block sizes.
"""
from __future__ import annotations

import hashlib
import math

import numpy as np
import pytest

from cosim.engine import master
from cosim.engine.master import Interrupted

S1, S2 = "s1_rope.ssp", "s2_virtual.ssp"


def _both(monkeypatch, ssp, out, **kw):
    """The same run through the C loop and the Python loop: (C result, Python result)."""
    res = {}
    for loop in ("c", "python"):
        monkeypatch.setenv("COSIM_MASTER", "python" if loop == "python" else "")
        path = out / loop / ("r." + kw.get("fmt", "csv"))
        res[loop] = master.simulate(ssp, path, backend="fmu", **kw)
        assert res[loop].loop == loop, res[loop].loop_note
    return res["c"], res["python"]


def _sha(path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.mark.parametrize("name", [S1, S2])
@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
@pytest.mark.parametrize("step, stop", [(1e-3, 1.2), (1e-2, 6.0)])
def test_c_loop_equals_python_loop_bit_for_bit(ssp_dir, tmp_path, monkeypatch, name, algorithm, step, stop):
    fmt = "parquet" if (algorithm == "jacobi") == (step == 1e-3) else "csv"
    c, py = _both(monkeypatch, ssp_dir / name, tmp_path, algorithm=algorithm, step_size=step, stop_time=stop,
                  fmt=fmt, metrics={})
    assert c.steps == py.steps == round(stop / step)
    assert _sha(c.csv) == _sha(py.csv)
    assert c.metrics == py.metrics
    # the run moved: the end effector is not where it started (a loop that skipped the steps fails here)
    from cosim.engine.record import read_result

    d = read_result(c.csv)
    assert len(d["time"]) == c.steps + 1 and d["time"][-1] == pytest.approx(stop)
    assert np.ptp(d["Plant.x_E_x"]) > 1e-3


@pytest.mark.parametrize("fmt", ["csv", "parquet"])
def test_record_selection_and_every_bit_for_bit(ssp_dir, tmp_path, monkeypatch, fmt):
    """--record and --record-every 7 over 1003 steps (the last row is not a multiple of 7)."""
    c, py = _both(monkeypatch, ssp_dir / S1, tmp_path, stop_time=1.003, record="Plant.*,Prepositioner.x_L_ref_*",
                  record_every=7, fmt=fmt)
    assert _sha(c.csv) == _sha(py.csv)
    from cosim.engine.record import read_result

    d = read_result(c.csv)
    assert len(d["time"]) == 1 + 1003 // 7 + 1 and d["time"][-1] == pytest.approx(1.003)
    assert all(k == "time" or k.startswith(("Plant.", "Prepositioner.x_L_ref_")) for k in d)


def test_interrupted_and_resumed_through_the_c_loop_equals_the_python_loop(ssp_dir, tmp_path, monkeypatch):
    """A stop after step 620 (polled once a step in both loops), then --resume: the same file as uninterrupted."""
    ssp = ssp_dir / S2
    probe = master.simulate(ssp, tmp_path / "probe.csv", stop_time=0.01)
    if probe.loop != "c":
        pytest.skip(probe.loop_note)
    out = {}
    for loop in ("c", "python"):
        monkeypatch.setenv("COSIM_MASTER", "python" if loop == "python" else "")
        path = tmp_path / loop / "r.csv"
        calls = {"n": 0}

        def stop():
            calls["n"] += 1
            return calls["n"] >= 620
        try:
            master.simulate(ssp, path, stop_time=1.0, checkpoint_every=0.25, should_stop=stop)
        except Interrupted as err:
            assert err.steps == 620
        except Exception as err:  # FMUs without the state API: no checkpoint to compare
            pytest.skip(str(err))
        assert calls["n"] == 620
        assert len(path.read_text().splitlines()) == 1 + 621   # header, t0 and 620 steps
        assert _checkpoint(path)["step"] == 500
        master.simulate(ssp, path, stop_time=1.0, checkpoint_every=0.25, resume=True)
        out[loop] = path.read_bytes()
    monkeypatch.setenv("COSIM_MASTER", "python")
    ref = master.simulate(ssp, tmp_path / "ref.csv", stop_time=1.0)
    assert out["c"] == out["python"] == ref.csv.read_bytes()


def _checkpoint(path):
    import pickle

    with open(path.with_name(path.name + ".checkpoint"), "rb") as f:
        return pickle.load(f)


def test_direct_runner_falls_back_to_the_python_loop(ssp_dir, tmp_path):
    res = master.simulate(ssp_dir / S1, tmp_path / "r.csv", backend="direct", stop_time=0.05)
    assert res.loop == "python" and "direct" in res.loop_note


def test_refused_input_stops_both_loops_alike(ssp_dir, tmp_path, monkeypatch):
    """A connection whose offset drives an input out of its declared range: the FMU discards that step.

    Both loops stop with the same error (unit, time, status, the FMU's message naming the input)
    and keep the same rows.
    """
    import cosim.ssp.read as read
    from cosim.errors import SimulationError

    real = read.open_ssp

    def hostile(*a, **kw):
        desc = real(*a, **kw)
        c = next(c for c in desc.connections if c.end_element == "Plant")
        c.offset = 1e300  # far outside any declared range
        return desc
    monkeypatch.setattr(master, "open_ssp", hostile)
    errs, files = {}, {}
    for loop in ("c", "python"):
        monkeypatch.setenv("COSIM_MASTER", "python" if loop == "python" else "")
        with pytest.raises(SimulationError) as err:
            master.simulate(ssp_dir / S1, tmp_path / loop / "r.csv", stop_time=0.05)
        errs[loop], files[loop] = str(err.value), (tmp_path / loop / "r.csv").read_bytes()
    assert errs["c"] == errs["python"]
    assert "Plant: step at t=0.0 refused (status 2)" in errs["c"] and "1e+300" in errs["c"]
    assert files["c"] == files["python"] and len(files["c"].splitlines()) == 2  # header and t0


def _rows(n, ncols, seed):
    rng = np.random.default_rng(seed)
    rows = rng.normal(size=(n, ncols)) * 1e3
    rows[:, 0] = np.arange(n) * 1e-3
    rows[:, 2] = rng.integers(0, 2, n)        # a Boolean column
    rows[:, 3] = rng.integers(-5, 5, n)       # an Integer column
    rows[7, 1] = -0.0
    rows[8, 1] = math.inf
    return rows


def _typed(row):
    return [row[1], bool(row[2]), int(row[3])] + list(row[4:])


@pytest.mark.parametrize("fmt", ["csv", "parquet"])
@pytest.mark.parametrize("background", [False, True])
def test_write_rows_equals_write_row_by_row(tmp_path, fmt, background):
    """Blocks of random sizes across the hand-over boundary (every 7 rows) give the same file, written
    here or by the writer process (its pipe fed by a thread)."""
    from cosim.engine.parquet_record import ParquetRecorder
    from cosim.engine.record import CSVRecorder

    rows = _rows(100, 6, 1)
    cols, units = ["a", "flag", "count", "d", "e"], ["m", "", "", "N", "s"]
    files = []
    for how in ("rows", "blocks"):
        kw = dict(boolean_columns=[1], integer_columns=[2], background=background)
        path = tmp_path / f"{how}.{fmt}"
        rec = CSVRecorder(path, cols, units, flush_every=7, **kw) if fmt == "csv" else \
            ParquetRecorder(path, cols, units, row_group=7, **kw)
        if how == "rows":
            for j, r in enumerate(rows):
                rec.write(float(r[0]), _typed(r))
                if j + 1 == 23:
                    rec.flush()
        else:
            i = 0
            for size in [1, 6, 13, 0, 3, 40, 37]:
                rec.write_rows(rows[i:i + size])
                i += size
                if size == 3:
                    rec.flush()  # as before a checkpoint: a hand-over in the middle of a row group
        rec.close()
        files.append(path.read_bytes())
    assert files[0] == files[1]


def test_streamed_metrics_take_blocks_at_the_same_chunks():
    from cosim.engine.metrics_stream import StreamingMetrics

    class Spy(StreamingMetrics):
        def feed_array(self, data):
            self.seen = getattr(self, "seen", []) + [data.copy()]

    rows = _rows(50, 6, 2)
    a, b = Spy(list("abcde"), chunk_rows=8), Spy(list("abcde"), chunk_rows=8)
    for r in rows:
        a.write(float(r[0]), _typed(r))
    for i in range(0, 50, 11):
        b.write_rows(rows[i:i + 11])
    a.close(), b.close()
    assert [len(x) for x in a.seen] == [len(x) for x in b.seen] == [8] * 6 + [2]
    assert all(np.array_equal(x, y, equal_nan=True) for x, y in zip(a.seen, b.seen))


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_scaled_connections_bit_for_bit(ssp_dir, tmp_path, monkeypatch, algorithm):
    """Every connection given a factor and an offset (a unit conversion's form): the run changes, the
    loops still agree bit for bit."""
    import cosim.ssp.read as read

    real = read.open_ssp

    def scaled(*a, **kw):
        desc = real(*a, **kw)
        for c in desc.connections:
            if c.factor == 1.0 and c.offset == 0.0:
                c.factor, c.offset = 1.0 + 2.0 ** -20, 2.0 ** -30
        return desc
    monkeypatch.setattr(master, "open_ssp", scaled)
    c, py = _both(monkeypatch, ssp_dir / S1, tmp_path, algorithm=algorithm, stop_time=0.5)
    assert c.csv.read_bytes() == py.csv.read_bytes()
    monkeypatch.setattr(master, "open_ssp", real)
    plain = master.simulate(ssp_dir / S1, tmp_path / "plain.csv", algorithm=algorithm, stop_time=0.5)
    assert plain.csv.read_bytes() != c.csv.read_bytes()   # the factors and offsets were applied


def test_without_the_library_the_python_loop_runs(ssp_dir, tmp_path, monkeypatch):
    from cosim.engine import cloop

    monkeypatch.setattr(cloop, "_lib", None)
    monkeypatch.setattr(cloop, "_lib_error", "the C master loop is unavailable (test); the Python loop runs")
    res = master.simulate(ssp_dir / S1, tmp_path / "r.csv", stop_time=0.05)
    assert res.loop == "python" and "unavailable" in res.loop_note and res.steps == 50
