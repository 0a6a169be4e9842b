"""``--format parquet`` with ``--checkpoint-every`` / ``--resume``: the resumed file is byte for byte
the uninterrupted run's (same options), and its table that of a run without checkpoints."""
from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import time

import numpy as np
import pytest

from cosim.engine import master
from cosim.engine.master import Interrupted
from cosim.engine.parquet_record import read_parquet
from cosim.errors import CosimError
from test_checkpoint import S2, _stop_after, kill_after_checkpoint


def _sha(path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _readable(path) -> bool:
    import pyarrow.parquet as pq

    try:
        pq.ParquetFile(str(path))
        return True
    except Exception:
        return False


def _same_table(a, b) -> bool:
    ta, tb = read_parquet(a), read_parquet(b)
    return list(ta) == list(tb) and all(np.array_equal(ta[k].view(np.uint64), tb[k].view(np.uint64)) for k in ta)


@pytest.mark.parametrize("backend, algorithm, record_every, stop, every, stop_after",
                         [("direct", "jacobi", 1, 2.0, 0.25, 1300), ("direct", "gauss-seidel", 3, 2.0, 0.3, 700),
                          ("fmu", "jacobi", 1, 1.0, 0.25, 620)])
def test_interrupted_parquet_run_resumes_byte_for_byte(ssp_dir, tmp_path, backend, algorithm, record_every, stop,
                                                       every, stop_after):
    kw = dict(backend=backend, algorithm=algorithm, stop_time=stop, record_every=record_every, fmt="parquet")
    plain = master.simulate(ssp_dir / S2, tmp_path / "plain" / "r.parquet", **kw)
    ref = master.simulate(ssp_dir / S2, tmp_path / "ref" / "r.parquet", checkpoint_every=every, **kw)
    out = tmp_path / "run" / "r.parquet"
    with pytest.raises(Interrupted):
        master.simulate(ssp_dir / S2, out, checkpoint_every=every, should_stop=_stop_after(stop_after), **kw)
    assert (out.parent / "r.parquet.checkpoint").is_file()
    interrupted = read_parquet(out)["time"]
    assert 0 < len(interrupted) < len(read_parquet(ref.csv)["time"])
    master.simulate(ssp_dir / S2, out, checkpoint_every=every, resume=True, **kw)
    assert _sha(out) == _sha(ref.csv)
    assert _same_table(out, plain.csv)  # the checkpoints change the row groups only
    assert not (out.parent / "r.parquet.checkpoint").exists()
    assert not (out.parent / "r.parquet.resume").exists()


def test_a_resume_interrupted_before_its_copy_finds_the_moved_result(ssp_dir, tmp_path):
    kw = dict(backend="direct", stop_time=1.0, fmt="parquet", checkpoint_every=0.2)
    ref = master.simulate(ssp_dir / S2, tmp_path / "ref" / "r.parquet", **kw)
    out = tmp_path / "run" / "r.parquet"
    with pytest.raises(Interrupted):
        master.simulate(ssp_dir / S2, out, should_stop=_stop_after(500), **kw)
    os.replace(out, out.with_name("r.parquet.resume"))  # as a resume killed before its writer copied
    out.write_bytes(b"PAR1 half written")
    master.simulate(ssp_dir / S2, out, resume=True, **kw)
    assert _sha(out) == _sha(ref.csv)


def test_resume_of_a_parquet_result_that_is_not_one_is_refused(ssp_dir, tmp_path):
    kw = dict(backend="direct", stop_time=1.0, fmt="parquet", checkpoint_every=0.2)
    out = tmp_path / "r.parquet"
    with pytest.raises(Interrupted):
        master.simulate(ssp_dir / S2, out, should_stop=_stop_after(500), **kw)
    out.write_bytes(b"not parquet")
    with pytest.raises(CosimError, match="not a readable Parquet result"):
        master.simulate(ssp_dir / S2, out, resume=True, **kw)


def test_parquet_resume_after_sigkill_in_another_process(ssp_dir, tmp_path):
    args = [sys.executable, "-m", "cosim", "run", str(ssp_dir / S2), "--stop-time", "6", "--no-progress",
            "--backend", "direct", "--format", "parquet", "--checkpoint-every", "0.5"]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
    ref = subprocess.run(args + ["--out", str(tmp_path / "ref")], env=env, capture_output=True, text=True,
                         cwd=tmp_path, timeout=600)
    assert ref.returncode == 0, ref.stderr
    out = tmp_path / "run"
    kill_after_checkpoint(args + ["--out", str(out)], env, tmp_path, out / "s2_virtual.parquet.checkpoint", 1500)
    deadline = time.time() + 300
    result = out / "s2_virtual.parquet"
    while time.time() < deadline and not _readable(result):  # the writer process sees its input end and
        time.sleep(0.05)                                      # writes the footer
    proc = subprocess.run(args + ["--out", str(out), "--resume"], env=env, capture_output=True, text=True,
                          cwd=tmp_path, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert _sha(result) == _sha(tmp_path / "ref" / "s2_virtual.parquet")
