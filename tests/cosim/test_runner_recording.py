"""Recording options, Parquet results, streamed metrics, unit conversion and the output folder."""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from cosim.engine import master, metrics, metrics_stream
from cosim.engine.record import read_csv, read_result
from cosim.errors import CosimError, SSPError
from cosim.ssp import checks

S1, S2 = "s1_rope.ssp", "s2_virtual.ssp"


def _cli(*args, cwd):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
    return subprocess.run([sys.executable, "-m", "cosim", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=600, env=env)


@pytest.fixture(scope="module")
def full_run(ssp_dir, tmp_path_factory):
    """S2 for 3 s through the direct runner: CSV of every output and the run's streamed metrics."""
    out = tmp_path_factory.mktemp("full")
    res = master.simulate(ssp_dir / S2, out / "all.csv", backend="direct", stop_time=3.0, metrics={})
    return res, read_csv(res.csv)


def test_parquet_holds_the_same_doubles_as_the_csv(ssp_dir, tmp_path, full_run):
    _, csv = full_run
    res = master.simulate(ssp_dir / S2, tmp_path / "r.parquet", backend="direct", stop_time=3.0, fmt="parquet")
    pq = read_result(res.csv)
    assert res.csv.read_bytes()[:4] == b"PAR1"
    assert list(pq) == list(csv)
    for k in csv:
        assert np.array_equal(pq[k], csv[k]), k


def test_record_patterns_and_every(ssp_dir, tmp_path, full_run):
    _, full = full_run
    res = master.simulate(ssp_dir / S2, tmp_path / "r.csv", backend="direct", stop_time=3.0,
                          record="Plant.x_*,Prepositioner.x_L_ref_*", record_every=7)
    d = read_csv(res.csv)
    assert set(d) == {"time"} | {k for k in full if k.startswith(("Plant.x_", "Prepositioner.x_L_ref_"))}
    n = 3000
    steps = [k for k in range(0, n + 1) if k % 7 == 0] + ([n] if n % 7 else [])
    assert np.array_equal(d["time"], np.array(steps) * 1e-3)
    for k in d:  # the recorded rows are those of the full run, exactly
        assert np.array_equal(d[k], full[k][steps]), k


def test_record_pattern_that_matches_nothing_is_refused(ssp_dir, tmp_path):
    with pytest.raises(CosimError, match="matches no output"):
        master.simulate(ssp_dir / S2, tmp_path / "r.csv", backend="direct", stop_time=0.01, record="Plant.*,Nope.*")


def test_streamed_metrics_equal_the_in_memory_ones(full_run, tmp_path):
    res, data = full_run
    whole = metrics.compute(data)
    for chunk in (37, 1000, 10 ** 6):
        acc = metrics_stream.StreamingMetrics([c for c in data if c != "time"], chunk_rows=chunk)
        cols = list(data)
        for i in range(len(data["time"])):
            acc.write(data["time"][i], [data[c][i] for c in cols[1:]])
        _same_metrics(acc.result(), whole)
    _same_metrics(res.metrics, whole)                              # computed as the run went
    _same_metrics(metrics_stream.from_file(res.csv, chunk_rows=101), whole)   # streamed from the file


def _same_metrics(got, want):
    assert got["samples"] == want["samples"] and got["duration_s"] == pytest.approx(want["duration_s"])
    for part in ("all", "after_startup"):
        assert (got[part] is None) == (want[part] is None)
        if want[part] is None:
            continue
        assert set(got[part]) == set(want[part])
        for k, v in want[part].items():
            if metrics_stream.reduction(k) == "sum":
                assert got[part][k] == pytest.approx(v, rel=1e-12, abs=1e-12), k
            else:
                assert got[part][k] == v, k                       # minima and maxima exactly


def test_every_metric_has_a_chunk_reduction(full_run):
    _, data = full_run
    m = metrics.compute(data)
    for part in ("all", "after_startup"):
        for k in m[part] or {}:
            assert metrics_stream.reduction(k) in ("min", "max", "sum")


def test_metrics_plot_and_animate_read_parquet(ssp_dir, tmp_path):
    proc = _cli("run", ssp_dir / S2, "--out", tmp_path, "--stop-time", "0.5", "--no-progress", "--format",
                "parquet", "--backend", "direct", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    pq = tmp_path / "s2_virtual.parquet"
    run_metrics = json.loads((tmp_path / "s2_virtual.metrics.json").read_text())
    proc = _cli("metrics", pq, "--json", tmp_path / "m.json", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert json.loads((tmp_path / "m.json").read_text())["all"]["r_min_m"] == run_metrics["all"]["r_min_m"]
    assert _cli("plot", pq, "--out", tmp_path / "p.png", cwd=tmp_path).returncode == 0
    assert (tmp_path / "p.png").read_bytes()[:4] == b"\x89PNG"
    assert _cli("animate", pq, "--out", tmp_path / "a.gif", cwd=tmp_path).returncode == 0


def test_unit_conversion_from_base_units():
    units = {"m": ((0, 1, 0, 0, 0, 0, 0, 0), 1.0, 0.0), "mm": ((0, 1, 0, 0, 0, 0, 0, 0), 0.001, 0.0),
             "K": ((0, 0, 0, 0, 1, 0, 0, 0), 1.0, 0.0), "degC": ((0, 0, 0, 0, 1, 0, 0, 0), 1.0, 273.15),
             "N": ((1, 1, -2, 0, 0, 0, 0, 0), 1.0, 0.0)}
    f, o = checks.conversion("mm", "m", units, "c")
    assert (f, o) == (0.001, 0.0)
    f, o = checks.conversion("m", "mm", units, "c")
    assert 1.5 * f + o == pytest.approx(1500.0)
    f, o = checks.conversion("degC", "K", units, "c")
    assert 20.0 * f + o == pytest.approx(293.15)
    with pytest.raises(SSPError, match="cannot be converted"):
        checks.conversion("m", "N", units, "c")


def test_compatible_units_are_converted_in_the_connection(ssp_dir, tmp_path):
    """The plant's force input declared in kN: the admittance's N are divided by 1000 on the way."""
    import re
    import zipfile

    src = ssp_dir / S1
    dst = tmp_path / "kn.ssp"
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for info in zin.infolist():
            data = zin.read(info.filename)
            if info.filename == "SystemStructure.ssd":
                t = data.decode()
                t = re.sub(r'(<ssd:Connector name="F_E_cmd_x" kind="input"[^>]*>\s*<ssc:Real unit=")N"', r'\1kN"',
                           t, count=1)
                t = t.replace("<ssd:Units>", '<ssd:Units><ssc:Unit name="kN"><ssc:BaseUnit kg="1" m="1" s="-2" '
                              'factor="1000"/></ssc:Unit>')
                data = t.encode()
            zout.writestr(info.filename, data)
    from cosim.ssp.read import open_ssp

    desc = open_ssp(dst, tmp_path / "x")
    conv = [c for c in desc.connections if c.end_element == "Plant" and c.end_connector == "F_E_cmd_x"]
    plain = [c for c in desc.connections if c.end_element == "Plant" and c.end_connector == "F_E_cmd_y"]
    assert conv[0].factor == 0.001 and conv[0].offset == 0.0    # 5 N = 0.005 kN
    assert plain[0].factor == 1.0


@pytest.mark.parametrize("value, ok", [("3", 3), ("2.5", None), ("4294967296", None), ("-2147483649", None),
                                       ("abc", None), (3.0, 3), (2.5, None), (True, None)])
def test_integer_parameters_are_neither_truncated_nor_wrapped(value, ok):
    class V:
        type, min, max = "Integer", None, None
    if ok is None:
        with pytest.raises(SSPError):
            checks.typed_parameter("p", value, V)
    else:
        assert checks.typed_parameter("p", value, V) == ok


def test_stale_extraction_folders_are_removed_by_the_next_run(ssp_dir, tmp_path):
    stale = tmp_path / "hmi_run_dead1234" / "s1_rope" / "resources"
    stale.mkdir(parents=True)
    (stale / "HmiPlant.fmu").write_bytes(b"left by a killed run")
    proc = _cli("run", ssp_dir / S1, "--out", tmp_path, "--stop-time", "0.01", "--no-progress", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert not list(tmp_path.glob("hmi_run_*"))
    assert (tmp_path / "s1_rope.csv").is_file()


def test_sigkilled_run_leaves_extraction_that_the_next_run_removes(ssp_dir, tmp_path):
    import signal
    import time

    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
    p = subprocess.Popen([sys.executable, "-m", "cosim", "run", str(ssp_dir / S1), "--out", str(tmp_path),
                          "--stop-time", "30", "--no-progress"], cwd=tmp_path, env=env,
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline and not (tmp_path / "s1_rope.csv").is_file():
        time.sleep(0.2)
    p.send_signal(signal.SIGKILL)
    p.wait()
    assert list(tmp_path.glob("hmi_run_*"))          # the killed run could not clean up
    proc = _cli("run", ssp_dir / S1, "--out", tmp_path, "--stop-time", "0.01", "--no-progress", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert not list(tmp_path.glob("hmi_run_*"))


def test_experiment_checks():
    from cosim.engine.experiment import experiment

    assert experiment(0.0, 30.0, 1e-3).steps == 30000
    assert experiment(0.0, 2.5, 0.01).steps == 250
    for stop, step in ((1.0, 0.0), (1.0, -1e-3), (1.0, math.nan), (1.0, math.inf), (math.inf, 1e-3),
                       (math.nan, 1e-3), (0.0, 1e-3), (1.0, 0.0007), ("abc", 1e-3)):
        with pytest.raises(CosimError):
            experiment(0.0, stop, step)


def test_parquet_result_stays_readable_when_the_master_is_killed(ssp_dir, tmp_path):
    """The writer process closes the file (footer) when the master dies, even by SIGKILL."""
    import signal
    import time

    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
    p = subprocess.Popen([sys.executable, "-m", "cosim", "run", str(ssp_dir / S2), "--out", str(tmp_path),
                          "--stop-time", "60", "--no-progress", "--backend", "direct", "--format", "parquet"],
                         cwd=tmp_path, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    pq = tmp_path / "s2_virtual.parquet"
    deadline = time.time() + 300
    while time.time() < deadline and p.poll() is None and (not pq.is_file() or pq.stat().st_size < 200_000):
        time.sleep(0.1)
    assert p.poll() is None, "the run ended before it could be killed"
    p.send_signal(signal.SIGKILL)
    p.wait()
    time.sleep(0.5)
    for _ in range(100):  # the writer finishes on its own
        try:
            d = read_result(pq)
            break
        except CosimError:
            time.sleep(0.1)
    assert len(d["time"]) >= 16384 and len(d["time"]) % 16384 == 0
    assert np.array_equal(d["time"], np.arange(len(d["time"])) * 1e-3)
