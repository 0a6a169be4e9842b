"""A 1-hour run at 1 ms finishes with its metrics under 500 MiB (``make slow``; skipped by ``make test``).

The metrics are computed as the run goes (:mod:`cosim.engine.metrics_stream`), so the peak memory of
the run does not grow with its length; ``cosim metrics`` streams the result file the same way.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

pytestmark = [pytest.mark.slow,
              pytest.mark.skipif(os.environ.get("HMI_HOUR") != "1", reason="the 1-hour run: make slow")]

LIMIT_MIB = 500.0


def _run(args, cwd):
    """Exit code, stderr and peak RSS (MiB, of that process alone, from ``wait4``) of a ``cosim`` command."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
    with open(cwd / "stderr.txt", "w") as err:
        p = subprocess.Popen([sys.executable, "-m", "cosim", *map(str, args)], cwd=cwd, env=env,
                             stdout=subprocess.DEVNULL, stderr=err)
        _, status, usage = os.wait4(p.pid, 0)
        p.returncode = os.waitstatus_to_exitcode(status)
    return p.returncode, (cwd / "stderr.txt").read_text(), usage.ru_maxrss / 1024.0


def test_one_hour_run_with_metrics_under_500_mib(ssp_dir, tmp_path):
    backend = os.environ.get("HMI_HOUR_BACKEND", "direct")
    code, err, peak = _run(["run", ssp_dir / "s1_rope.ssp", "--out", tmp_path, "--stop-time", "3600",
                            "--step-size", "0.001", "--no-progress", "--backend", backend, "--format", "parquet",
                            "--record", "Plant.x_*,UserModel.s_walked,UserModel.x_head_*"], tmp_path)
    assert code == 0, err
    m = json.loads((tmp_path / "s1_rope.metrics.json").read_text())
    assert m["duration_s"] == pytest.approx(3600.0) and m["samples"] == 3_600_001
    assert m["all"]["r_min_m"] > 0
    assert peak < LIMIT_MIB, f"the 1-hour run peaked at {peak:.0f} MiB"
    code, err, peak = _run(["metrics", tmp_path / "s1_rope.parquet"], tmp_path)
    assert code == 0, err
    assert peak < LIMIT_MIB, f"cosim metrics of the 1-hour result peaked at {peak:.0f} MiB"
