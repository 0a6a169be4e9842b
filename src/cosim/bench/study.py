"""Study throughput: runs per minute with 1 and 2 workers, local processes and a Dask LocalCluster."""
from __future__ import annotations

import json
import os
import tempfile
import time
from pathlib import Path
from typing import Optional

from ..errors import CosimError
from ..study.executors import _Dask, _Pool
from ..study.journal import JOURNAL, read_journal
from ..study.run import run_study
from ..study.spec import study_from_dict
from .cpu_share import OthersCPU
from .runner_targets import STUDY_RATIO_TARGET


def bench_study(ssp=None, horizon: float = 1.0, runs: int = 6, out=None, cluster: bool = True,
                progress: bool = False) -> dict:
    """Runs per minute with 1 and 2 workers, locally and on a Dask LocalCluster, side by side.

    Every measurement runs the same ``runs`` runs (seeds of one point of S1, ``horizon``
    simulated seconds each) through :func:`run_study` into a fresh folder, with warmed-up
    workers (processes started, modules imported and the archive opened in each before the clock starts:
    what every worker of a study pays once, not per run).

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
        ``{"local": {"1": rpm, "2": rpm, "ratio": rpm2 / rpm1}, "dask": {...}, "runs", "horizon_s", "cpus",
        "load": {"local 1": 1-minute load average, ...}, "parent_cpu": {"local 1": the coordinating process's
        CPU time / the study's wall time, ...}, "others_cores": {"local 1": cores kept busy by processes
        other than this one and its workers, ...}}`` (load: the higher of before and after each measurement;
        others_cores: :class:`cosim.bench.cpu_share.OthersCPU`, None off Linux).
    """
    root = Path(__file__).resolve().parents[3]
    ssp = Path(ssp) if ssp else root / "build" / "ssp" / "s1_rope.ssp"
    doc = {"study": {"name": "bench", "ssp": str(ssp), "stop_time": float(horizon), "seeds": int(runs),
                     "metrics": ["all.margin_m"]}}
    study = study_from_dict(doc)
    result = {"runs": int(runs), "horizon_s": float(horizon), "cpus": os.cpu_count(), "local": {}, "load": {}}

    def measure(ex, tag):
        with tempfile.TemporaryDirectory(prefix="hmi_bench_") as tmp:
            ex.warm(str(ssp))
            before = os.getloadavg()[0]
            cpu0 = time.process_time()
            with OthersCPU() as others:
                res = run_study(study, tmp, progress=progress, plots=False, _executor_obj=ex)
            result.setdefault("others_cores", {})[tag] = others.cores
            # the coordinating process's own CPU (its pool threads, unpickling, the journal's lines):
            # with 2 workers on 2 cores every share of it is taken from a worker
            result.setdefault("parent_cpu", {})[tag] = (time.process_time() - cpu0) / res.elapsed_s
            result["load"][tag] = max(before, os.getloadavg()[0])
            if res.failed:
                raise CosimError(f"bench: {res.failed} run(s) failed ({tag})")
            walls = [r["wall_time_s"] for r in res.rows if r.get("wall_time_s")]
            recs = [r for r in read_journal(Path(tmp) / JOURNAL) if r.get("cpu_time_s") and r.get("wall_time_s")]
            # the share of a run's time its worker had a core (1.0 on a quiet machine)
            result.setdefault("on_cpu", {})[tag] = (sum(r["cpu_time_s"] for r in recs)
                                                    / sum(r["wall_time_s"] for r in recs)) if recs else None
            # how a run's own time and the workers' busy share change with the number of workers:
            # a run slower with 2 workers is the machine (cores, caches); idle workers are the pool
            result.setdefault("run_s", {})[tag] = sum(walls) / len(walls) if walls else None
            result.setdefault("busy", {})[tag] = sum(walls) / (ex.workers * res.elapsed_s) if walls else None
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



#: other processes may keep this much of a core busy, on average, for the machine to count as quiet
QUIET_OTHERS_CORES = 0.1


def quiet(load: float, cpus: int, others_cores: Optional[float] = None) -> bool:
    """Whether a measurement saw a quiet machine.

    By what other processes took meanwhile (``others_cores``, at most :data:`QUIET_OTHERS_CORES`) when
    known; else by a 1-minute load of at most the bench's own workers + 0.5 (which lags by a minute).
    """
    if others_cores is not None:
        return others_cores <= QUIET_OTHERS_CORES
    return load <= min(2, cpus) + 0.5


def ratio_with_a_core_each(r: dict):
    """The 2/1 ratio the runs' CPU times allow when each worker has a core of its own (None if unknown).

    Runs per minute are ``workers * busy / (wall time a run)``; with a core each, a run's wall time
    is its CPU time, so the ratio is ``2 busy_2 / busy_1 * cpu_1 / cpu_2`` (busy_1 taken as 1).
    """
    keys = ("run_s_1_worker", "run_s_2_workers", "on_cpu_1_worker", "on_cpu_2_workers", "busy_2_workers")
    if not all(r.get(k) for k in keys):
        return None
    cpu1 = r["run_s_1_worker"] * r["on_cpu_1_worker"]
    cpu2 = r["run_s_2_workers"] * r["on_cpu_2_workers"]
    return 2.0 * r["busy_2_workers"] * cpu1 / cpu2


def study_targets(rows) -> str:
    """The studies' scaling target, with the machine load it was measured under."""
    lines = []
    for r in rows or []:
        if "ratio_2_to_1" not in r:
            continue
        g = r["ratio_2_to_1"]
        ok = g >= STUDY_RATIO_TARGET
        load, others = r.get("max_load_1min"), r.get("max_others_cores")
        where = ""
        if load is not None:
            where = f"; 1-minute load up to {load:.1f} on {r.get('cpus')} cores"
            if others is not None:
                where += f", other processes kept up to {others:.2f} cores busy during a measurement"
            where += (": a quiet machine" if quiet(load, r.get("cpus") or 1, others) else
                      ": a shared machine, where 2 workers cannot get 2 cores and the ratio cannot show 1.8")
        why = ""
        if r.get("run_s_1_worker") and r.get("run_s_2_workers") and r.get("busy_2_workers"):
            why = (f"; where it goes: a run takes {r['run_s_1_worker']:.2f} s alone and {r['run_s_2_workers']:.2f} s "
                   f"beside another (x{r['run_s_2_workers'] / r['run_s_1_worker']:.2f}: the machine), the 2 workers "
                   f"are busy {100 * r['busy_2_workers']:.0f}% of the study (the rest: the pool's dispatch, and "
                   "the end, when one worker has done its last run and the other has not)")
            if r.get("on_cpu_1_worker") and r.get("on_cpu_2_workers"):
                why += (f"; a run had a core {100 * r['on_cpu_1_worker']:.0f}% of its time with 1 worker, "
                        f"{100 * r['on_cpu_2_workers']:.0f}% with 2 (CPU / wall time of the worker)")
                est = ratio_with_a_core_each(r)
                if est:
                    why += (f"; with a core for each worker the CPU times give a ratio of about {est:.2f} "
                            "(2 x the workers' busy share x a run's CPU time with 1 worker / with 2: an estimate)")
        if r.get("parent_cpu_2_workers") is not None:
            why += (f"; the coordinating process used {100 * r['parent_cpu_2_workers']:.1f}% of a core "
                    "with 2 workers (taken from them)")
        lines.append(f"- studies ({r['executor']}): {r['runs_per_min_1_worker']:.1f} runs/min with 1 worker, "
                     f"{r['runs_per_min_2_workers']:.1f} with 2, ratio {g:.2f} (target >= {STUDY_RATIO_TARGET} on a "
                     f"quiet machine: {'met' if ok else 'MISSED'}){where}{why}")
    return "\n".join(lines) + ("\n" if lines else "")
