"""Study throughput: runs per minute with 1 and 2 workers, local processes and a Dask LocalCluster."""
from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

from ..errors import CosimError
from ..study.executors import _Dask, _Pool
from ..study.run import run_study
from ..study.spec import study_from_dict


def bench_study(ssp=None, horizon: float = 1.0, runs: int = 6, out=None, cluster: bool = True,
                progress: bool = False) -> dict:
    """Runs per minute with 1 and 2 workers, locally and on a Dask LocalCluster, side by side.

    Every measurement runs the same ``runs`` runs (seeds of one point of S1, ``horizon``
    simulated seconds each) through :func:`run_study` into a fresh folder, with warmed-up
    workers (processes started and modules imported before the clock starts).

    Parameters
    ----------
    ssp : path-like, optional
        Default ``build/ssp/s1_rope.ssp`` of this project.
    horizon : float
        Simulated seconds per run.
    runs : int
        Runs per measurement.
    out : path-like, optional
        Write ``bench_study.json`` here.
    cluster : bool
        Also measure on a ``LocalCluster(processes=True, threads_per_worker=1)``.

    Returns
    -------
    dict
        ``{"local": {"1": rpm, "2": rpm, "ratio": rpm2 / rpm1}, "dask": {...}, "runs", "horizon_s", "cpus"}``.
    """
    root = Path(__file__).resolve().parents[3]
    ssp = Path(ssp) if ssp else root / "build" / "ssp" / "s1_rope.ssp"
    doc = {"study": {"name": "bench", "ssp": str(ssp), "stop_time": float(horizon), "seeds": int(runs),
                     "metrics": ["all.margin_m"]}}
    study = study_from_dict(doc)
    result = {"runs": int(runs), "horizon_s": float(horizon), "cpus": os.cpu_count(), "local": {}}

    def measure(ex, tag):
        with tempfile.TemporaryDirectory(prefix="hmi_bench_") as tmp:
            ex.warm()
            res = run_study(study, tmp, progress=progress, plots=False, _executor_obj=ex)
            if res.failed:
                raise CosimError(f"bench: {res.failed} run(s) failed ({tag})")
            return 60.0 * res.executed / res.elapsed_s

    for n in (1, 2):
        ex = _Pool(n)
        try:
            result["local"][str(n)] = measure(ex, f"local {n}")
        finally:
            ex.close()
    result["local"]["ratio"] = result["local"]["2"] / result["local"]["1"]
    if cluster:
        from distributed import Client, LocalCluster

        result["dask"] = {}
        for n in (1, 2):
            with LocalCluster(n_workers=n, processes=True, threads_per_worker=1, dashboard_address=":0") as lc, \
                    Client(lc) as client:
                result["dask"][str(n)] = measure(_Dask(client), f"dask {n}")
        result["dask"]["ratio"] = result["dask"]["2"] / result["dask"]["1"]
    if out:
        Path(out).mkdir(parents=True, exist_ok=True)
        (Path(out) / "bench_study.json").write_text(json.dumps(result, indent=2) + "\n")
    return result
