"""What each ``python -m cosim`` command does once its arguments are parsed (see :mod:`cosim.cli`)."""
from __future__ import annotations

import json
import signal
import sys
import time
from pathlib import Path

from ..engine.stop_flag import StopFlag
from ..errors import CosimError


def _progress_bar(total_steps: int, enabled: bool):
    if not enabled:
        return None, lambda: None
    from tqdm import tqdm

    bar = tqdm(total=total_steps, unit="step", unit_scale=True, leave=False, file=sys.stderr)
    return bar.update, bar.close


_STOP = StopFlag()  # read by the master's C loop after every step


def _request_stop(*_):
    """SIGINT/SIGTERM: ask the master to stop between steps (an FMU call is never interrupted)."""
    _STOP.set()


def _stop_between_steps() -> None:
    """For the commands whose master polls the stop flag; the others keep Python's default Ctrl-C."""
    signal.signal(signal.SIGTERM, _request_stop)
    signal.signal(signal.SIGINT, _request_stop)


def _run_one(ssp, out_dir: Path, args, label=None) -> dict:
    from ..engine.outdir import locked

    with locked(out_dir):
        return _run_locked(ssp, out_dir, args, label)


def _run_locked(ssp, out_dir: Path, args, label=None) -> dict:
    from ..engine import master, metrics

    from ..engine.recording import SUFFIX

    stem = label or Path(ssp).stem
    fmt = getattr(args, "format", "csv")
    csv = out_dir / f"{stem}{SUFFIX[fmt]}"
    info = {}

    def on_desc(desc):
        info["desc"] = desc
        for w in desc.warnings:
            print(f"warning: {w}", file=sys.stderr)
        update, close = _progress_bar(desc.experiment.steps, args.progress and sys.stderr.isatty())
        info["update"], info["close"] = update, close

    t0 = time.perf_counter()
    try:
        res = master.simulate(ssp, csv, backend=args.backend, algorithm=args.algorithm, stop_time=args.stop_time,
                              step_size=args.step_size, overrides=args.param, parameter_set=args.param_set,
                              workdir=out_dir, progress=lambda n: info["update"] and info["update"](n),
                              on_description=on_desc, should_stop=_STOP,
                              record=getattr(args, "record", None), record_every=getattr(args, "record_every", 1),
                              fmt=fmt, metrics={}, checkpoint_every=getattr(args, "checkpoint_every", None),
                              resume=getattr(args, "resume", False),
                              allow_inconsistent=getattr(args, "allow_inconsistent", False),
                              log_level=getattr(args, "log_level", "warning"))
    finally:
        if "close" in info:
            info["close"]()
    wall = time.perf_counter() - t0
    m = res.metrics
    m["run"] = {"ssp": str(ssp), "backend": args.backend, "algorithm": args.algorithm, "steps": res.steps,
                "step_size_s": res.step_size, "stop_time_s": res.stop_time, "wall_time_s": wall,
                "real_time_factor": res.stop_time / wall if wall > 0 else None}
    metrics.write_json(m, out_dir / f"{stem}.metrics.json")
    print(f"{stem}: {res.steps} steps of {res.step_size} s in {wall:.1f} s "
          f"({m['run']['real_time_factor']:.1f}x real time) -> {csv}")
    return m


def cmd_run(args) -> int:
    from ..engine import metrics

    _stop_between_steps()
    m = _run_one(args.ssp, Path(args.out), args)
    print(metrics.table({Path(args.ssp).stem: m}))
    return 0


def cmd_list(args) -> int:
    import tempfile

    from ..ssp.read import open_ssp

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
    from ..engine import metrics, metrics_stream

    try:
        m = metrics_stream.from_file(args.csv)
    except KeyError as err:
        raise CosimError(f"{args.csv}: {err.args[0]}") from None
    if args.json:
        metrics.write_json(m, args.json)
    print(metrics.table({Path(args.csv).stem: m}, "all"))
    print(metrics.table({Path(args.csv).stem: m}, "after_startup"))
    return 0


def cmd_plot(args) -> int:
    from ..engine import plots
    from ..engine.record import read_csv

    out = plots.plot_runs({Path(c).stem: read_csv(c) for c in args.csv}, args.out,
                          walls=plots.walls_from_string(args.walls))
    print(f"wrote {out}")
    return 0


def cmd_animate(args) -> int:
    from ..engine import plots
    from ..engine.record import read_csv

    out = plots.animate(read_csv(args.csv), args.out, walls=plots.walls_from_string(args.walls))
    print(f"wrote {out}")
    return 0


def cmd_main(args) -> int:
    """S1 with the maximum-distance baseline and the proposed methods, side by side."""
    from ..engine import metrics, plots
    from ..engine.record import read_csv
    from ..model.scenarios import METHOD_TITLES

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
    from ..engine.recording import SUFFIX

    sfx = SUFFIX[getattr(args, "format", "csv")]
    data = {f"{m}: {METHOD_TITLES[m]}": read_csv(out / f"s1_{m}{sfx}") for m in args.methods}
    fig = plots.plot_runs(data, out / "s1_comparison.png")
    print(f"\nwrote {fig}")
    if args.animate:
        gif = plots.animate(read_csv(out / f"s1_{args.methods[-1]}{sfx}"), out / f"s1_{args.methods[-1]}.gif")
        print(f"wrote {gif}")
    (out / "s1_summary.json").write_text(json.dumps(runs, indent=2, sort_keys=True) + "\n")
    print(f"wrote {out / 's1_summary.json'}")
    return 0


def cmd_pack(args) -> int:
    from ..ssp.pack import pack

    for p in pack(Path(args.ssp_sources), Path(args.fmus), Path(args.out)):
        print(f"packed {p}")
    return 0


def cmd_generate(args) -> int:
    from ..ssp.generate import write_sources

    for p in write_sources(Path(args.ssp_dir)):
        print(f"wrote {p}")
    return 0


def cmd_docs(args) -> int:
    from ..model.signal_doc import write_signal_doc

    print(f"wrote {write_signal_doc(Path(args.out))}")
    return 0


def cmd_bench(args) -> int:
    from ..bench.closed_loop import main as bench_main

    return bench_main(args)
