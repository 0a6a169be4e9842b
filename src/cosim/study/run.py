"""Run (or resume) a whole study: expand, skip what the journal holds, execute, tabulate, plot."""
from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import List, Optional

from ..errors import CosimError
from .execute import _task
from .executors import _executor
from .expand import expand
from .journal import JOURNAL, _finished, _Journal, read_journal
from .plots import write_plots
from .spec import Study, load_study
from .tables import build_table, write_table


@dataclass
class StudyRun:
    """What :func:`run_study` did."""

    study: Study
    out_dir: Path
    rows: List[dict]
    columns: List[str]
    total: int
    executed: int
    skipped: int
    failed: int
    elapsed_s: float
    parquet: Path
    csv: Path
    plots: List[Path]


def run_study(study_file, out_dir, workers: Optional[int] = None, scheduler=None, backend: Optional[str] = None,
              limit: Optional[int] = None, restart: bool = False, progress: bool = True, plots: bool = True,
              ssp=None, _executor_obj=None) -> StudyRun:
    """Run (or resume) a study and write its results table and plots.

    Parameters
    ----------
    study_file : path-like or Study
        The TOML study file (or a loaded :class:`Study`).
    out_dir : path-like
        Results folder: ``journal.jsonl``, ``results.parquet``, ``results.csv``, ``plots/``.
    workers : int, optional
        Local worker processes (default: all cores; 0 = in this process).  Ignored with ``scheduler``.
    scheduler : str or distributed.Client, optional
        Run on this Dask cluster instead (``"tcp://host:8786"``).
    backend : {"direct", "fmu"}, optional
        Override the study's backend (the results are the same bit for bit).
    limit : int, optional
        Execute at most this many of the runs not yet finished (a partial study).
    restart : bool
        Move an existing journal aside (``journal.jsonl.<n>``) and start afresh.
    progress : bool
        Show a progress bar (tqdm) on stderr.
    plots : bool
        Write the summary plots of the study's ``[[plot]]`` sections.
    ssp : path-like, optional
        Use this archive instead of the study's.

    Returns
    -------
    StudyRun

    Raises
    ------
    CosimError
        A bad study file, or an output folder holding a journal of a different configuration
        (another ``.ssp``, experiment, fixed values...): use another folder or ``restart``.
    """
    study = study_file if isinstance(study_file, Study) else load_study(study_file, ssp=ssp)
    if backend:
        if backend not in ("direct", "fmu"):
            raise CosimError(f"backend {backend!r}: use 'direct' or 'fmu'")
        study.backend = backend
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    jpath = out_dir / JOURNAL
    chash = study.config_hash()
    if restart and jpath.exists():
        n = 1
        while (out_dir / f"{JOURNAL}.{n}").exists():
            n += 1
        jpath.rename(out_dir / f"{JOURNAL}.{n}")
    records = read_journal(jpath)
    other = {r.get("config_hash") for r in records} - {chash}
    if other:
        raise CosimError(f"{jpath} holds runs of a different study configuration (.ssp, experiment, fixed, "
                         f"seed or link settings changed); use another --out or --restart")
    (out_dir / "study.json").write_text(json.dumps({"name": study.name, "config_hash": chash,
                                                    "config": study.config(), "varied": study.varied,
                                                    "study_file": str(study.path) if study.path else None},
                                                   indent=2, sort_keys=True) + "\n")
    runs = expand(study)
    done = _finished(records, chash)
    todo = [r for r in runs if r["run_id"] not in done]
    if limit is not None:
        todo = todo[:max(0, int(limit))]
    csv_dir = out_dir / "runs" if study.keep_csv else None
    if csv_dir:
        csv_dir.mkdir(exist_ok=True)
    tasks = [_task(study, r, csv_dir) for r in todo]
    executed = failed = 0
    t0 = time.perf_counter()
    if tasks:
        ex = _executor_obj or _executor(workers, scheduler)
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=len(runs), initial=len(runs) - len(todo), unit="run", file=sys.stderr,
                       desc=study.name, dynamic_ncols=True)
        journal = _Journal(jpath)
        t0 = time.perf_counter()
        ok = False
        try:
            for rec in ex.run(tasks, study.ssp):
                journal.append(rec)
                executed += 1
                failed += rec["status"] != "ok"
                if bar:
                    bar.update(1)
                    bar.set_postfix(failed=failed, refresh=False)
            ok = True
        finally:
            elapsed = time.perf_counter() - t0
            journal.close()
            if bar:
                bar.close()
            if _executor_obj is None:
                ex.close(cancel=not ok)
    else:
        elapsed = 0.0
    rows, columns = build_table(study, read_journal(jpath))
    pq, csv = write_table(rows, columns, study, out_dir)
    figs = write_plots(study, rows, out_dir / "plots") if plots and study.plots else []
    return StudyRun(study, out_dir, rows, columns, len(runs), executed, len(runs) - len(todo), failed, elapsed,
                    pq, csv, figs)


