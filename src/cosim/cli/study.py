"""``python -m cosim study run|recommend|bench``: parse, dispatch to :mod:`cosim.study`, :mod:`cosim.bench.study`."""
from __future__ import annotations

import argparse
import json
import signal
import sys
from pathlib import Path


def add_parser(sub) -> argparse.ArgumentParser:
    """Register ``study run|recommend|bench`` on an argparse sub-parser collection."""
    p = sub.add_parser("study", help="parameter studies (local processes or Dask)",
                       description="Parameter studies of the closed loop: run a study file, recommend parameters.")
    ss = p.add_subparsers(dest="study_command", required=True, metavar="study-command")
    r = ss.add_parser("run", help="run or resume a study", description="Run (or resume) a study file; writes "
                      "journal.jsonl, results.parquet, results.csv and plots/ in --out.")
    r.add_argument("file", help="the study file (TOML)")
    r.add_argument("--out", required=True, help="results folder (a rerun resumes it)")
    r.add_argument("--workers", type=int, default=None, help="local worker processes (default: all cores; "
                   "0 = in this process)")
    r.add_argument("--scheduler", default=None, help="Dask scheduler address, e.g. tcp://host:8786")
    r.add_argument("--backend", choices=("direct", "fmu"), default=None, help="override the study's backend")
    r.add_argument("--ssp", default=None, help="use this .ssp instead of the study's")
    r.add_argument("--limit", type=int, default=None, help="execute at most this many unfinished runs")
    r.add_argument("--restart", action="store_true", help="move an existing journal aside and start afresh")
    r.add_argument("--no-progress", dest="progress", action="store_false")
    r.set_defaults(func=_cmd_run)
    c = ss.add_parser("recommend", help="recommend parameters per motion class from a finished study",
                      description="Write recommend/recommendation.{csv,md} and .ssv parameter sets in --out.")
    c.add_argument("file")
    c.add_argument("--out", required=True, help="the study's results folder")
    c.add_argument("--ssp", default=None)
    c.set_defaults(func=_cmd_recommend)
    b = ss.add_parser("bench", help="runs/minute with 1 and 2 workers, local and Dask LocalCluster")
    b.add_argument("--ssp", default=None)
    b.add_argument("--horizon", type=float, default=1.0)
    b.add_argument("--runs", type=int, default=6)
    b.add_argument("--out", default=None)
    b.add_argument("--no-cluster", dest="cluster", action="store_false")
    b.set_defaults(func=_cmd_bench)
    return p


def _interruptible():
    """SIGTERM raises KeyboardInterrupt in the coordinator too, like Ctrl-C, so workers are stopped cleanly."""
    def _raise(*_):
        raise KeyboardInterrupt

    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, _raise)


def _cmd_run(args) -> int:
    from ..study.run import run_study

    _interruptible()
    try:
        res = run_study(args.file, args.out, workers=args.workers, scheduler=args.scheduler,
                        backend=args.backend, limit=args.limit, restart=args.restart, progress=args.progress,
                        ssp=args.ssp)
    except KeyboardInterrupt:
        print("interrupted: the finished runs are in the journal; run the same command again to resume",
              file=sys.stderr)
        return 130
    print(f"{res.study.name}: {res.total} runs, {res.skipped} already done, {res.executed} executed "
          f"({res.failed} failed) in {res.elapsed_s:.1f} s -> {res.parquet}, {res.csv}")
    for f in res.plots:
        print(f"wrote {f}")
    return 0


def _cmd_recommend(args) -> int:
    from ..study.recommend import recommend

    recs = recommend(args.file, args.out, ssp=args.ssp)
    print((Path(args.out) / "recommend" / "recommendation.md").read_text())
    for r in recs:
        if r.ssv:
            print(f"wrote {r.ssv}")
    return 0


def _cmd_bench(args) -> int:
    _interruptible()
    from ..bench.study import bench_study

    res = bench_study(args.ssp, args.horizon, args.runs, args.out, cluster=args.cluster)
    print(json.dumps(res, indent=2))
    return 0
