"""Where a study's runs execute: in this process, in local worker processes, or on a Dask cluster."""
from __future__ import annotations

import os
from pathlib import Path
from typing import Dict, Iterator, Optional

from ..errors import CosimError
from .execute import _warm_hold, _worker_init, execute_run


class _Serial:
    """In this process, one run after the other (``workers=0``)."""

    def __init__(self):
        self.workers = 1

    def run(self, tasks, ssp) -> Iterator[dict]:
        for task in tasks:
            yield execute_run(task, ssp)

    def warm(self, ssp=None):
        _warm_hold(0.0, ssp)

    def close(self, cancel=False):
        pass


class _Pool:
    """Worker processes on this machine (spawned: no state inherited from the parent)."""

    def __init__(self, workers: int):
        self.workers = workers
        self.pool = None

    #: one BLAS/OpenMP thread per worker, as Dask's workers have: the components' matrices are 2x2-4x4,
    #: and OpenBLAS's extra thread spins after start-up on the core the other worker needs (a 3 s run
    #: alone: 0.29 s CPU for 0.19 s wall with the default, 0.19 s with one thread, the same results)
    SINGLE_THREADED = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}

    def _start(self):
        from concurrent.futures import ProcessPoolExecutor
        import multiprocessing

        # spawned workers take this process's environment when they start (on demand, also after a
        # crash), so it stays set here; only what the user has not set is set
        for k, v in self.SINGLE_THREADED.items():
            os.environ.setdefault(k, v)
        self.pool = ProcessPoolExecutor(self.workers, mp_context=multiprocessing.get_context("spawn"),
                                        initializer=_worker_init)

    def warm(self, ssp=None, timeout: float = 120.0):
        """Start every worker and import what a run needs in each (and open ``ssp``), before a clock starts.

        One ``map`` of ``workers`` warm-ups is not enough: the first worker up can take them all while
        the other is still starting its interpreter, which then happens inside the measured study
        (a 2-worker study whose second worker came up 0.1-0.2 s late: busy 93 % instead of 99 %).
        Each warm-up holds its worker a moment, and the round repeats until every worker has answered.
        """
        import time

        if self.pool is None:
            self._start()
        seen = set()
        until = time.monotonic() + timeout
        while len(seen) < self.workers and time.monotonic() < until:
            seen.update(self.pool.map(_warm_hold, [0.05] * self.workers, [ssp] * self.workers))

    def run(self, tasks, ssp) -> Iterator[dict]:
        from concurrent.futures import as_completed
        from concurrent.futures.process import BrokenProcessPool

        pending = list(tasks)
        tries: Dict[str, int] = {}
        while pending:
            if self.pool is None:
                self._start()
            futures = {self.pool.submit(execute_run, t, str(ssp)): t for t in pending}
            pending = []
            broken = False
            for fut in as_completed(futures):
                task = futures[fut]
                try:
                    yield fut.result()
                except BrokenProcessPool as err:
                    broken = True
                    tries[task["run_id"]] = tries.get(task["run_id"], 0) + 1
                    if tries[task["run_id"]] <= 1:
                        pending.append(task)        # an innocent bystander, most likely: once more
                    else:
                        yield _lost(task, f"worker process died: {err}")
            if broken:
                self.close()

    def close(self, cancel=False):
        if self.pool is None:
            return
        if cancel:
            procs = list((getattr(self.pool, "_processes", None) or {}).values())
            self.pool.shutdown(wait=False, cancel_futures=True)
            for p in procs:                      # our own workers, by their process object
                if p.is_alive():
                    p.terminate()
            for p in procs:
                p.join(5)
        else:
            self.pool.shutdown(wait=True)
        self.pool = None


class _Dask:
    """A Dask distributed cluster; the .ssp is scattered to every worker once."""

    def __init__(self, scheduler):
        from distributed import Client

        if isinstance(scheduler, Client):
            self.client, self.own = scheduler, False
        else:
            try:
                self.client, self.own = Client(scheduler, timeout="30s"), True
            except (OSError, TimeoutError) as err:
                raise CosimError(f"cannot reach the Dask scheduler {scheduler!r}: {err}") from None
        self.futures = []
        self.workers = max(1, len(self.client.scheduler_info().get("workers", {})))

    def warm(self, ssp=None):
        """Import what a run needs on every worker (and open ``ssp``, a path the workers can read)."""
        self.client.run(_warm_hold, 0.0, ssp)

    def run(self, tasks, ssp) -> Iterator[dict]:
        from distributed import as_completed

        ssp = Path(ssp)
        payload = self.client.scatter({"name": ssp.name, "data": ssp.read_bytes()}, broadcast=True, hash=False)
        by_key = {}
        for t in tasks:
            f = self.client.submit(execute_run, t, payload, key=f"hmi-run-{t['run_id']}-{os.urandom(4).hex()}",
                                   pure=False, retries=1)
            by_key[f.key] = t
            self.futures.append(f)
        for fut in as_completed(self.futures):
            task = by_key[fut.key]
            try:
                yield fut.result()
            except Exception as err:  # KilledWorker, lost connection: not the run's own failure
                yield _lost(task, f"{type(err).__name__}: {err}")
            fut.release()
        self.futures = []

    def close(self, cancel=False):
        if cancel and self.futures:
            self.client.cancel(self.futures)
        self.futures = []
        if self.own:
            self.client.close()


def _lost(task: dict, error: str) -> dict:
    rec = {k: task[k] for k in ("run_id", "point", "seed", "config_hash", "backend")}
    rec.update(status="error", error=error, error_kind="worker", metrics=None, steps=None, wall_time_s=None,
               host=None, pid=None)
    return rec


def _executor(workers: Optional[int], scheduler):
    if scheduler is not None:
        return _Dask(scheduler)
    if workers is None:
        workers = os.cpu_count() or 1
    if workers < 0:
        raise CosimError(f"--workers {workers}: must be >= 0")
    return _Serial() if workers == 0 else _Pool(workers)


