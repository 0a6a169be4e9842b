"""Command line of the co-simulation: ``python -m cosim <command>`` (or ``hmi-cosim``).

Exit codes: 0 success, 2 bad input (an option, a parameter, an .ssp),
3 a component refused a call during the run (partial results are kept),
130 interrupted (partial results are kept).
"""
from __future__ import annotations

import argparse
import json
import signal
import sys
import time
from pathlib import Path

from .scenarios import METHODS
from .errors import CosimError


def _progress_bar(total_steps: int, enabled: bool):
    if not enabled:
        return None, lambda: None
    from tqdm import tqdm

    bar = tqdm(total=total_steps, unit="step", unit_scale=True, leave=False, file=sys.stderr)
    return bar.update, bar.close


_STOP = {"requested": False}


def _request_stop(*_):
    """SIGINT/SIGTERM: ask the master to stop between steps (an FMU call is never interrupted)."""
    _STOP["requested"] = True


def _stop_between_steps() -> None:
    """For the commands whose master polls the stop flag; the others keep Python's default Ctrl-C."""
    signal.signal(signal.SIGTERM, _request_stop)
    signal.signal(signal.SIGINT, _request_stop)


def _run_one(ssp, out_dir: Path, args, label=None) -> dict:
    from . import master, metrics

    out_dir.mkdir(parents=True, exist_ok=True)
    stem = label or Path(ssp).stem
    csv = out_dir / f"{stem}.csv"
    info = {}

    def on_desc(desc):
        info["desc"] = desc
        for w in desc.warnings:
            print(f"warning: {w}", file=sys.stderr)
        h = args.step_size or desc.step_size or 1e-3
        t_end = args.stop_time if args.stop_time is not None else desc.stop_time
        update, close = _progress_bar(int(round((t_end - desc.start_time) / h)), args.progress and sys.stderr.isatty())
        info["update"], info["close"] = update, close

    t0 = time.perf_counter()
    try:
        res = master.simulate(ssp, csv, backend=args.backend, algorithm=args.algorithm, stop_time=args.stop_time,
                              step_size=args.step_size, overrides=args.param, parameter_set=args.param_set,
                              workdir=out_dir, progress=lambda n: info["update"] and info["update"](n),
                              on_description=on_desc, should_stop=lambda: _STOP["requested"],
                              allow_inconsistent=getattr(args, "allow_inconsistent", False))
    finally:
        if "close" in info:
            info["close"]()
    wall = time.perf_counter() - t0
    m = metrics.from_csv(csv)
    m["run"] = {"ssp": str(ssp), "backend": args.backend, "algorithm": args.algorithm, "steps": res.steps,
                "step_size_s": res.step_size, "stop_time_s": res.stop_time, "wall_time_s": wall,
                "real_time_factor": res.stop_time / wall if wall > 0 else None}
    metrics.write_json(m, out_dir / f"{stem}.metrics.json")
    print(f"{stem}: {res.steps} steps of {res.step_size} s in {wall:.1f} s "
          f"({m['run']['real_time_factor']:.1f}x real time) -> {csv}")
    return m


def cmd_run(args) -> int:
    from . import metrics

    _stop_between_steps()
    m = _run_one(args.ssp, Path(args.out), args)
    print(metrics.table({Path(args.ssp).stem: m}))
    return 0


def cmd_list(args) -> int:
    import tempfile

    from .ssp_read import open_ssp

    with tempfile.TemporaryDirectory() as tmp:
        desc = open_ssp(args.ssp, tmp)
    print(f"system {desc.name}: start {desc.start_time} s, stop {desc.stop_time} s, step {desc.step_size} s")
    print(f"parameter sets: {', '.join(desc.parameter_sets) or '(none)'}")
    for c in desc.components.values():
        kinds = {}
        for n, (k, _) in c.connectors.items():
            kinds.setdefault(k, []).append(n)
        print(f"component {c.name} ({c.source}): " + ", ".join(f"{len(v)} {k}s" for k, v in kinds.items())
              + f", {len(c.parameters)} parameters bound")
        if args.verbose:
            for k, names in kinds.items():
                print(f"  {k}: {' '.join(names)}")
            for n, v in c.parameters.items():
                print(f"  {n} = {v!r}")
    print(f"connections: {len(desc.connections)}")
    for w in desc.warnings:
        print(f"warning: {w}")
    return 0


def cmd_metrics(args) -> int:
    from . import metrics

    m = metrics.from_csv(args.csv)
    if args.json:
        metrics.write_json(m, args.json)
    print(metrics.table({Path(args.csv).stem: m}, "all"))
    print(metrics.table({Path(args.csv).stem: m}, "after_startup"))
    return 0


def cmd_plot(args) -> int:
    from . import plots
    from .record import read_csv

    out = plots.plot_runs({Path(c).stem: read_csv(c) for c in args.csv}, args.out,
                          walls=plots.walls_from_string(args.walls))
    print(f"wrote {out}")
    return 0


def cmd_animate(args) -> int:
    from . import plots
    from .record import read_csv

    out = plots.animate(read_csv(args.csv), args.out, walls=plots.walls_from_string(args.walls))
    print(f"wrote {out}")
    return 0


def cmd_main(args) -> int:
    """S1 with the maximum-distance baseline and the proposed methods, side by side."""
    from . import metrics, plots
    from .record import read_csv
    from .scenarios import METHOD_TITLES

    _stop_between_steps()
    ssp_dir, out = Path(args.ssp_dir), Path(args.out)
    runs = {}
    for method in args.methods:
        ssp = ssp_dir / f"s1_{method}.ssp"
        if not ssp.is_file():
            raise CosimError(f"{ssp} is missing: run 'make ssp' first")
        runs[method] = _run_one(ssp, out, args)
    print()
    print(metrics.table(runs, "all"))
    print()
    print(metrics.table(runs, "after_startup"))
    data = {f"{m}: {METHOD_TITLES[m]}": read_csv(out / f"s1_{m}.csv") for m in args.methods}
    fig = plots.plot_runs(data, out / "s1_comparison.png")
    print(f"\nwrote {fig}")
    if args.animate:
        gif = plots.animate(read_csv(out / f"s1_{args.methods[-1]}.csv"), out / f"s1_{args.methods[-1]}.gif")
        print(f"wrote {gif}")
    (out / "s1_summary.json").write_text(json.dumps(runs, indent=2, sort_keys=True) + "\n")
    print(f"wrote {out / 's1_summary.json'}")
    return 0


def cmd_pack(args) -> int:
    from .ssp_write import pack

    for p in pack(Path(args.ssp_sources), Path(args.fmus), Path(args.out)):
        print(f"packed {p}")
    return 0


def cmd_generate(args) -> int:
    from .ssp_write import write_sources

    for p in write_sources(Path(args.ssp_dir)):
        print(f"wrote {p}")
    return 0


def cmd_docs(args) -> int:
    from .docs import write_signal_doc

    print(f"wrote {write_signal_doc(Path(args.out))}")
    return 0


def cmd_bench(args) -> int:
    from .bench import main as bench_main

    return bench_main(args)


def _add_run_options(p):
    p.add_argument("--backend", choices=("fmu", "direct"), default="fmu",
                   help="FMUs through fmpy (default) or the same components in-process")
    p.add_argument("--algorithm", choices=("jacobi", "gauss-seidel"), default="jacobi")
    p.add_argument("--stop-time", type=float, help="override the DefaultExperiment stop time, s")
    p.add_argument("--step-size", type=float, help="override the communication step, s")
    p.add_argument("--param", action="append", metavar="Component.name=value",
                   help="override a parameter (repeatable)")
    p.add_argument("--param-set", help="apply only the bindings of this parameter set")
    p.add_argument("--allow-inconsistent", action="store_true",
                   help="run even if start values contradict the walk (otherwise refused; overrides of the "
                   "walk re-derive them)")
    p.add_argument("--no-progress", dest="progress", action="store_false", help="no progress bar")


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="hmi-cosim", description=__doc__.split("\n\n")[0],
                                 epilog="Exit codes: 0 ok, 2 bad input, 3 simulation refused, 130 interrupted.")
    sub = ap.add_subparsers(dest="command", required=True, metavar="command")

    p = sub.add_parser("run", help="run an .ssp with the fmpy-based master", description="Run an .ssp end to end: "
                       "CSV of every output, metrics JSON, metric table.")
    p.add_argument("ssp", help="the .ssp archive")
    p.add_argument("--out", default="results", help="output folder (default: results)")
    _add_run_options(p)
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("list", help="list components, connectors and parameter sets of an .ssp",
                       description="List what is inside an .ssp.")
    p.add_argument("ssp")
    p.add_argument("-v", "--verbose", action="store_true", help="also every connector and bound parameter")
    p.set_defaults(func=cmd_list)

    p = sub.add_parser("metrics", help="compute the metrics of a result CSV", description="Metrics of a result.")
    p.add_argument("csv")
    p.add_argument("--json", help="also write them to this JSON file")
    p.set_defaults(func=cmd_metrics)

    p = sub.add_parser("plot", help="plot results like the paper's Figs. 6/7 (PNG)",
                       description="Floor with trajectories and r(t), one column per result.")
    p.add_argument("csv", nargs="+")
    p.add_argument("--out", default="results/plot.png")
    p.add_argument("--walls", default="", help="walls to draw: x1,y1,x2,y2;...")
    p.set_defaults(func=cmd_plot)

    p = sub.add_parser("animate", help="animate a result (GIF)", description="GIF of a run.")
    p.add_argument("csv")
    p.add_argument("--out", default="results/run.gif")
    p.add_argument("--walls", default="")
    p.set_defaults(func=cmd_animate)

    p = sub.add_parser("main", help="the main job: S1, baseline vs proposed, metrics and plots",
                       description="Run S1 with the maximum-distance baseline and the proposed methods side by "
                       "side, print both metric tables, write plots.")
    p.add_argument("--ssp-dir", default="build/ssp")
    p.add_argument("--out", default="results")
    p.add_argument("--methods", nargs="+", default=["maxdist", "rope", "virtual", "constrained"],
                   choices=list(METHODS))
    p.add_argument("--no-animate", dest="animate", action="store_false", help="skip the GIF")
    _add_run_options(p)
    p.set_defaults(func=cmd_main)

    p = sub.add_parser("pack", help="pack .ssp archives from ssp/ and built FMUs", description="Pack .ssp files.")
    p.add_argument("--ssp-sources", default="ssp")
    p.add_argument("--fmus", default="build/fmus")
    p.add_argument("--out", default="build/ssp")
    p.set_defaults(func=cmd_pack)

    p = sub.add_parser("generate", help="regenerate ssp/ (SSD and .ssv files) from the code",
                       description="Write ssp/SystemStructure.ssd and ssp/params/*.ssv.")
    p.add_argument("--ssp-dir", default="ssp")
    p.set_defaults(func=cmd_generate)

    p = sub.add_parser("docs", help="write the signal table (Markdown)", description="Write docs/signals.md.")
    p.add_argument("--out", default="docs/signals.md")
    p.set_defaults(func=cmd_docs)

    p = sub.add_parser("bench", help="benchmarks (make bench)", description="Benchmarks.")
    p.add_argument("--ssp-dir", default="build/ssp")
    p.add_argument("--out", default="results/bench")
    p.add_argument("--horizon", type=float, default=5.0, help="simulated seconds per measurement")
    p.add_argument("--repeat", type=int, default=3)
    p.set_defaults(func=cmd_bench)

    from .study import add_parser as add_study_parser

    add_study_parser(sub)   # study run FILE --out DIR [--workers N] [--scheduler ADDR] | recommend | bench
    from .battery import add_parser as add_battery_parser

    add_battery_parser(sub)  # battery [--walks ...] [--methods ...] [--step-ms ...] [--workers N]
    return ap


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    try:
        return args.func(args)
    except CosimError as err:
        print(f"error: {err}", file=sys.stderr)
        return err.exit_code
    except KeyboardInterrupt:
        print("interrupted: the results written so far are kept", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into a command that stopped reading (| head)
        sys.stderr.close()
        return 0
