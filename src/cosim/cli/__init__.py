"""Command line of the co-simulation: ``python -m cosim <command>`` (or ``hmi-cosim``).

This package only parses and dispatches: :mod:`.commands` holds what each command does,
:mod:`.study` the ``study`` sub-commands, :mod:`.battery` the walk battery.

Exit codes: 0 success, 2 bad input (an option, a parameter, an .ssp),
3 a component refused a call during the run (partial results are kept),
130 interrupted (partial results are kept).
"""
from __future__ import annotations

import argparse
import os
import sys

from ..errors import CosimError
from ..model.scenarios import METHODS
from . import commands
from .battery import add_parser as add_battery_parser
from .study import add_parser as add_study_parser
from .vendor import add_parsers as add_vendor_parsers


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
    p.add_argument("--record", metavar="PATTERNS",
                   help="outputs to record, comma-separated shell patterns (default: all), e.g. "
                   "'Plant.*,Prepositioner.x_L_ref_*'")
    p.add_argument("--record-every", type=int, default=1, metavar="N", help="record every N-th step (and the last)")
    p.add_argument("--format", choices=("csv", "parquet"), default="csv", help="result file format")
    p.add_argument("--checkpoint-every", type=float, metavar="T",
                   help="write a checkpoint every T simulated seconds (CSV or Parquet results)")
    p.add_argument("--resume", action="store_true", help="continue an interrupted run from its checkpoint")
    p.add_argument("--log-level", choices=("ok", "warning", "discard", "error", "fatal", "none"), default="warning",
                   help="print FMU log messages of this status and above (default: warning); a failed run "
                   "keeps every message in <name>.log beside the CSV")


class _Parser(argparse.ArgumentParser):
    """Usage errors as one ``error:`` line (exit code 2), like every other refusal."""

    def error(self, message):
        self.exit(2, f"error: {self.prog}: {' '.join(message.split())} (see --help)\n")


def parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="hmi-cosim", description=__doc__.split("\n\n")[0],
                                 epilog="Exit codes: 0 ok, 2 bad input, 3 simulation refused, 130 interrupted.")
    sub = ap.add_subparsers(dest="command", required=True, metavar="command")

    p = sub.add_parser("run", help="run an .ssp with the fmpy-based master", description="Run an .ssp end to end: "
                       "CSV of every output, metrics JSON, metric table.")
    p.add_argument("ssp", help="the .ssp archive")
    p.add_argument("--out", default="results", help="output folder (default: results)")
    _add_run_options(p)
    p.set_defaults(func=commands.cmd_run)

    p = sub.add_parser("list", help="list components, connectors and parameter sets of an .ssp",
                       description="List what is inside an .ssp.")
    p.add_argument("ssp")
    p.add_argument("-v", "--verbose", action="store_true", help="also every connector and bound parameter")
    p.set_defaults(func=commands.cmd_list)

    p = sub.add_parser("metrics", help="compute the metrics of a result CSV", description="Metrics of a result.")
    p.add_argument("csv")
    p.add_argument("--json", help="also write them to this JSON file")
    p.set_defaults(func=commands.cmd_metrics)

    p = sub.add_parser("plot", help="plot results like the paper's Figs. 6/7 (PNG)",
                       description="Floor with trajectories and r(t), one column per result.")
    p.add_argument("csv", nargs="+")
    p.add_argument("--out", default="results/plot.png")
    p.add_argument("--walls", default="", help="walls to draw: x1,y1,x2,y2;...")
    p.set_defaults(func=commands.cmd_plot)

    p = sub.add_parser("animate", help="animate a result (GIF)", description="GIF of a run.")
    p.add_argument("csv")
    p.add_argument("--out", default="results/run.gif")
    p.add_argument("--walls", default="")
    p.set_defaults(func=commands.cmd_animate)

    p = sub.add_parser("main", help="the main job: S1, baseline vs proposed, metrics and plots",
                       description="Run S1 with the maximum-distance baseline and the proposed methods side by "
                       "side, print both metric tables, write plots.")
    p.add_argument("--ssp-dir", default="build/ssp")
    p.add_argument("--out", default="results")
    p.add_argument("--methods", nargs="+", default=["maxdist", "rope", "virtual", "constrained"], choices=list(METHODS))
    p.add_argument("--no-animate", dest="animate", action="store_false", help="skip the GIF")
    _add_run_options(p)
    p.set_defaults(func=commands.cmd_main)

    p = sub.add_parser("pack", help="pack .ssp archives from ssp/ and built FMUs", description="Pack .ssp files.")
    p.add_argument("--ssp-sources", default="ssp")
    p.add_argument("--fmus", default="build/fmus")
    p.add_argument("--out", default="build/ssp")
    p.set_defaults(func=commands.cmd_pack)

    p = sub.add_parser("generate", help="regenerate ssp/ (SSD and .ssv files) from the code",
                       description="Write ssp/SystemStructure.ssd and ssp/params/*.ssv.")
    p.add_argument("--ssp-dir", default="ssp")
    p.set_defaults(func=commands.cmd_generate)

    p = sub.add_parser("docs", help="write the signal table (Markdown)", description="Write docs/signals.md.")
    p.add_argument("--out", default="docs/signals.md")
    p.set_defaults(func=commands.cmd_docs)

    p = sub.add_parser("bench", help="benchmarks (make bench)", description="Benchmarks.")
    p.add_argument("--ssp-dir", default="build/ssp")
    p.add_argument("--out", default="results/bench")
    p.add_argument("--horizon", type=float, default=5.0, help="simulated seconds per measurement")
    p.add_argument("--repeat", type=int, default=3)
    p.set_defaults(func=commands.cmd_bench)

    add_vendor_parsers(sub)  # swap ARCHIVE COMPONENT FMU --out NEW.ssp | check-fmu FMU --as COMPONENT
    add_study_parser(sub)   # study run FILE --out DIR [--workers N] [--scheduler ADDR] | recommend | bench
    add_battery_parser(sub)  # battery [--walks ...] [--methods ...] [--step-ms ...] [--workers N]
    return ap


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    try:
        return args.func(args)
    except CosimError as err:
        print(f"error: {' '.join(str(err).split())}", file=sys.stderr)
        return err.exit_code
    except KeyboardInterrupt:
        print("interrupted: the results written so far are kept", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into a command that stopped reading (| head)
        sys.stderr.close()
        return 0
    except OSError as err:  # a file or folder of the user's: missing, unreadable, full disk
        where = f"{err.filename}: " if getattr(err, "filename", None) else ""
        print(f"error: {where}{err.strerror or err}", file=sys.stderr)
        return 2
    except MemoryError:
        print("error: out of memory", file=sys.stderr)
        return 2
    except Exception as err:  # a bug: one line, the traceback only on request
        if os.environ.get("HMI_TRACEBACK"):
            raise
        print(f"error: internal error ({type(err).__name__}: {err}); set HMI_TRACEBACK=1 for the traceback",
              file=sys.stderr)
        return 1
