"""One run of a study, as a worker process executes it: plain data in, a journal record out."""
from __future__ import annotations

import hashlib
import os
import signal
import socket
import tempfile
import time
from pathlib import Path
from typing import Optional

from .expand import run_overrides
from .spec import PARTS, Study


def _task(study: Study, run: dict, csv_dir: Optional[Path]) -> dict:
    """What a worker needs for one run (plain data, picklable)."""
    return {"run_id": run["run_id"], "point": run["point"], "seed": run["seed"],
            "config_hash": study.config_hash(), "scenario": study.scenario, "fixed": study.fixed,
            "link": study.link, "seed_parameters": study.seed_parameters, "backend": study.backend,
            "algorithm": study.algorithm, "stop_time": study.stop_time, "step_size": study.step_size,
            "startup_distance": study.startup_distance, "csv_dir": str(csv_dir) if csv_dir else None}


def _materialise(ssp) -> Path:
    """An .ssp path from a path or from shipped bytes (cached per content in the temp folder)."""
    if isinstance(ssp, (str, os.PathLike)):
        return Path(ssp)
    data = ssp["data"]
    sha = hashlib.sha256(data).hexdigest()
    folder = Path(tempfile.gettempdir()) / "hmi_study_ssp" / sha[:16]
    target = folder / ssp["name"]
    if not target.is_file():
        folder.mkdir(parents=True, exist_ok=True)
        tmp = folder / f".{ssp['name']}.{os.getpid()}.tmp"
        tmp.write_bytes(data)
        os.replace(tmp, target)
    return target


class _Discard:
    """The recorder of a run whose rows are not kept (its metrics are computed as it goes)."""

    def write(self, t, values) -> None:
        pass

    def write_rows(self, rows) -> None:
        pass

    def close(self) -> None:
        pass


def execute_run(task: dict, ssp) -> dict:
    """Run one point of a study and return its journal record; never raises for a failed run.

    Parameters
    ----------
    task : dict
        From :func:`_task`.
    ssp : path-like or dict
        The archive, or ``{"name": file name, "data": bytes}`` shipped to a cluster worker.

    Returns
    -------
    dict
        ``run_id, point, seed, config_hash, status ("ok" | "error"), error, error_kind, metrics
        ({"all": ..., "after_startup": ...} or None), steps, wall_time_s, cpu_time_s (the worker process's
        CPU time: below the wall time when it waited for a core), backend, host, pid``.
    """
    from ..engine import master, metrics_stream
    from .archive_cache import open_cached

    t0, c0 = time.perf_counter(), time.process_time()
    rec = {k: task[k] for k in ("run_id", "point", "seed", "config_hash", "backend")}
    rec.update(status="ok", error=None, error_kind=None, metrics=None, steps=None)
    try:
        study = Study(name="", path=None, ssp=Path("."), scenario=task["scenario"], fixed=task["fixed"],
                      link=task["link"], seed_parameters=task["seed_parameters"])
        overrides = run_overrides(study, task["point"], task["seed"])
        path = _materialise(ssp)
        # The metrics are computed as the run goes, in chunks of the rows metrics_stream.from_file
        # reads a result file in (the same numbers, bit for bit, as reading the CSV back); a run
        # whose CSV is not kept writes none (no writer process, no file read back). The archive is
        # opened once per worker (archive_cache: the same description, ~21 ms a run less).
        metrics = {"startup_distance": task["startup_distance"], "chunk_rows": metrics_stream.FILE_CHUNK_ROWS}
        csv = Path(task["csv_dir"]) / f"{task['run_id']}.csv" if task["csv_dir"] else None
        with tempfile.TemporaryDirectory(prefix="hmi_study_") as tmp:
            res = master.simulate(path, csv, backend=task["backend"], algorithm=task["algorithm"],
                                  stop_time=task["stop_time"], step_size=task["step_size"], overrides=overrides,
                                  workdir=tmp, metrics=metrics, open_archive=open_cached,
                                  make_recorder=None if csv else (lambda _master: _Discard()))
        m = res.metrics
        rec["metrics"] = {p: m[p] for p in PARTS}
        rec["steps"] = res.steps
    except Exception as err:  # recorded, the study goes on
        rec.update(status="error", error=f"{type(err).__name__}: {err}", error_kind="run")
    rec["wall_time_s"] = time.perf_counter() - t0
    rec["cpu_time_s"] = time.process_time() - c0   # below the wall time: the worker waited for a core
    rec["host"], rec["pid"] = socket.gethostname(), os.getpid()
    return rec


def _worker_init() -> None:
    """Pool worker start: leave Ctrl-C to the coordinating process; import the heavy modules once."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _warm()


#: what a run imports on first use (:func:`cosim.engine.master.simulate`, the archive's schema check,
#: the units, the streaming metrics): about 55 ms that a cold worker would otherwise pay in its first
#: run, inside the study's clock, once per worker -- twice the share of a 2-worker study's time as of a
#: 1-worker one (tests/study/test_warm_imports.py checks that a run after :func:`_warm` imports nothing)
RUN_MODULES = ("cosim.engine.master", "cosim.engine.metrics", "cosim.engine.metrics_stream",
               "cosim.engine.checkpoint", "cosim.engine.cloop", "cosim.engine.consistency",
               "cosim.engine.fmu_log", "cosim.engine.parquet_record", "cosim.engine.record",
               "cosim.engine.recording", "cosim.engine.stop_flag", "cosim.engine.units",
               "cosim.engine.writer_process", "cosim.study.archive_cache", "cosim.model.scenarios",
               "cosim.model.walks", "fmpy.ssp.ssd", "fmpy.validation", "fmpy.fmi2", "fmpy.simulation", "runpy",
               "encodings.cp437")


def _warm(*_) -> int:
    """Import what a run needs and load every component class (a worker's start, before its first run)."""
    import importlib

    from ..model import system

    for name in RUN_MODULES:
        importlib.import_module(name)
    for inst in system.COMPONENTS:
        system.component_class(inst)
    return os.getpid()


def _warm_hold(hold_s: float, ssp=None) -> int:
    """:func:`_warm` (and open ``ssp`` into this worker's :mod:`.archive_cache`), then keep this worker
    busy ``hold_s`` seconds (so that the next warm-up goes to another)."""
    pid = _warm()
    if ssp is not None:
        from .archive_cache import open_cached

        open_cached(ssp)
    time.sleep(hold_s)
    return pid
