"""``python -m cosim battery``: parse and dispatch to :mod:`cosim.battery.run`."""
from __future__ import annotations

import os


def add_parser(sub) -> None:
    """The ``battery`` sub-command."""
    from ..battery.witness import VARIANTS

    p = sub.add_parser("battery", help="run the walk battery: every walk x method x step size x seed",
                       description="Run every walk of the battery with every method; write a table "
                       "(walk x method x metrics), one figure per walk, and print which walks each method passes.")
    p.add_argument("--ssp-dir", default="build/ssp")
    p.add_argument("--out", help="output folder (default: results/battery, with --probes results/probes)")
    p.add_argument("--walks", nargs="+", help="only these walks (default: all; with --probes, probe names)")
    p.add_argument("--probes", action="store_true",
                   help="run the probe walks (cosim.model.probes: battery walks changed, not pass criteria) "
                   "instead of the battery's, each with its own bounds; no figures")
    p.add_argument("--random", type=int, metavar="N",
                   help="run N random walks (cosim.model.random_walks: polylines drawn from a seed, random_<seed>) "
                   "as probes, instead of the battery's walks; with --walks, after them")
    p.add_argument("--random-from", type=int, default=1, metavar="SEED",
                   help="the first random walk's seed (default 1): --random 20 runs random_1 .. random_20")
    p.add_argument("--random-speed", type=float, nargs="+", metavar="V",
                   help="walk the random walks at these speeds, m/s, instead of the drawn one: each seed at each "
                   "speed (random_<seed>_v<V>), the margin against walking speed on one set of paths")
    p.add_argument("--methods", nargs="+", help="only these methods (default: all of cosim.model.scenarios.METHODS)")
    p.add_argument("--step-ms", nargs="+", type=float,
                   help="step sizes in ms (default: 1 10); a step that does not divide a walk's length runs "
                   "the whole steps within it")
    p.add_argument("--horizon", type=float, help="stop every run at this time, s (default: the walk's)")
    p.add_argument("--seeds", type=int, help="at most this many seeds per walk")
    p.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1), help="processes (default 2)")
    p.add_argument("--backend", choices=("direct", "fmu"), default="direct",
                   help="the components in-process (default, fast) or the FMUs through fmpy")
    p.add_argument("--param", action="append", default=[], metavar="Component.name=value",
                   help="override a parameter in every run (repeatable; a walk parameter re-derives the start values)")
    p.add_argument("--no-figures", dest="figures", action="store_false", help="skip the figures")
    p.add_argument("--bound-cache", default="build/feasibility",
                   help="folder caching each walk's feasibility bound (controller.feasibility; of the walk each "
                   "row runs: a probe's, or one changed by UserModel.* and Plant.* --param)")
    p.add_argument("--no-bound", dest="bound", action="store_false",
                   help="skip the feasibility bound column")
    p.set_defaults(func=cmd_battery)

    p = sub.add_parser("bound", help="the feasibility bounds of walks: can any prepositioner pass them?",
                       description="Print the bounds of battery walks or probes, changed by --param if given: the "
                       "geometric, speed-aware bound (controller.feasibility: handle within held_back_dist, "
                       "joints at 1.5 omega_max), the admittance bound (AB1) and whether any run must hold the user "
                       "back (F9, controller.side_split.carried); no method is run.")
    p.add_argument("walks", nargs="+", metavar="WALK", help="battery walks or probes (cosim.model.walks, .probes)")
    p.add_argument("--param", action="append", default=[], metavar="UserModel.name=value",
                   help="change the walk (UserModel.*), the device (Plant.*) or the admittance (Admittance.*), "
                   "as --param does for a run")
    p.add_argument("--ideal", action="store_true", help="also the bound with the hand exactly at its goal")
    p.add_argument("--ad8", action="store_true",
                   help="also the AD8 variant (hand at its goal, arm about 1 m/s relative to the PPU): a design "
                   "question, not a bound")
    p.add_argument("--no-hold", dest="carry", action="store_false",
                   help="skip F9 (whether the walk needs the user held back: its good set carried with the handle "
                   "within held_back_dist, 2-60 s a walk)")
    p.add_argument("--cache", default="build/feasibility", help="folder caching the bounds (the battery's)")
    p.set_defaults(func=cmd_bound)

    p = sub.add_parser("witness", help="the bound's path in the closed loop: can the plant follow it? (F8)",
                       description="Run method 4 (constrained) on a battery walk or probe until --from, then make the "
                       "feasibility bound's best path from where the PPU and the handle are the planner's target, and "
                       "run the rest of the walk in the closed loop (pymunk plant, direct backend). Passing shows the "
                       "walk passable in the plant by a prepositioner that knows the walk from --from on (clairvoyant, "
                       "no causal method).")
    p.add_argument("walk", metavar="WALK", help="a battery walk or probe (cosim.model.walks, .probes)")
    p.add_argument("--from", dest="t_from", type=float, default=0.0, metavar="T",
                   help="time at which the path takes over from method 4, s (default 0: the walk's start)")
    p.add_argument("--variant", choices=VARIANTS, default=VARIANTS[0],
                   help="the bound the path comes from: ad8 (handle at its goal, joints at 1.2 rad/s; default) or "
                   "sound (handle within held_back_dist, joints at 1.5 omega_max, the gantry free)")
    p.add_argument("--step-ms", type=float, default=10.0, help="step of the closed loop, ms (default 10)")
    p.add_argument("--param", action="append", default=[], metavar="Component.name=value",
                   help="override a parameter of the walk or the device (UserModel.*, Plant.*, Admittance.*)")
    p.add_argument("--ssp-dir", default="build/ssp")
    p.set_defaults(func=cmd_witness)


def cmd_battery(args) -> int:
    """``cosim battery``: run, write, print the table and the pass summary."""
    from ..battery.report import format_table, pass_summary
    from ..battery.run import run_battery

    from ..errors import CosimError
    from ..model.random_walks import SPEEDS, seed_of, walk_name

    step_sizes = [s * 1e-3 for s in args.step_ms] if args.step_ms else None
    walks, probes = args.walks, args.probes
    if args.random is not None:
        if args.random < 1 or args.random_from < 0:
            raise CosimError(f"--random {args.random} --random-from {args.random_from}: at least one walk, "
                             "seeds from 0")
        speeds = args.random_speed or [None]
        bad = [v for v in speeds if v is not None and seed_of(walk_name(0, v)) is None]
        if bad:
            raise CosimError(f"--random-speed {bad[0]!r}: a walking speed in [{SPEEDS[0]}, {SPEEDS[1]}] m/s, "
                             "at most three decimals")
        walks = list(walks or []) + [walk_name(args.random_from + i, v) for i in range(args.random) for v in speeds]
        probes = True
    elif args.random_speed:
        raise CosimError("--random-speed: it walks the random walks, so it needs --random N")
    out = args.out or ("results/probes" if probes else "results/battery")
    rows = run_battery(args.ssp_dir, out, walks=walks, method_names=args.methods, step_sizes=step_sizes,
                       horizon=args.horizon, seeds=args.seeds, workers=args.workers, backend=args.backend,
                       figures=args.figures, overrides=args.param,
                       bound_cache=args.bound_cache if args.bound else None, probes=probes)
    print()
    print(format_table(rows))
    print()
    print(pass_summary(rows))
    return 0


def _walk_overrides(command: str, params, walks):
    """The ``--param`` overrides of ``command`` that change the walk, the device or the admittance, checked
    against each of ``walks`` (a bad walk, name or value refused in one line before any work is done)."""
    from ..battery.samples import bound_overrides, walk_parameters
    from ..errors import CosimError

    walk_ov, other = bound_overrides(params)
    if other:
        raise CosimError(f"{command}: --param changes only the walk (UserModel.*), the device (Plant.*) or the "
                         f"admittance (Admittance.*); not {', '.join(other)}")
    for w in walks:
        walk_parameters(w, walk_ov)
    return walk_ov


def cmd_bound(args) -> int:
    """``cosim bound``: one line per walk (and per causal pair of the battery's, when both are named)."""
    from ..battery.feasibility import AD8, bounds, walk_summary

    walk_ov = _walk_overrides("bound", args.param, args.walks)
    bounds(args.walks, args.cache, log=print, ideal=args.ideal, overrides=walk_ov, carry=args.carry)
    if args.ad8:
        for w in args.walks:
            s = walk_summary(w, args.cache, AD8, walk_ov)
            print(f"  AD8 variant {w} (not a bound): bad {s['bad_s']:.2f} s of {s['allowance_s']:.2f} s allowed, "
                  f"PPU up to {s['max_ppu_speed_m_s']:.2f} m/s")
    return 0


def cmd_witness(args) -> int:
    """``cosim witness``: the closed loop's verdict on the bound's path (F8), one line."""
    from ..battery.witness import witness

    walk_ov = _walk_overrides("witness", args.param, [args.walk])
    r = witness(args.walk, args.t_from, args.variant, args.step_ms / 1000.0, args.ssp_dir, walk_ov)
    m = r["metrics"]
    verdict = "PASSES in the plant" if not r["failed"] else "fails in the plant (" + ", ".join(r["failed"]) + ")"
    print(f"{args.walk}: method 4 until {r['t_from_s']:g} s, then the {args.variant} bound's path "
          f"(bad {r['bound_bad_s']:.2f} s of {r['bound_allowance_s']:.2f} s in the bound's model), "
          f"step {args.step_ms:g} ms: {verdict}; clearance >= {m['min_user_clearance_m']:.3f} m, "
          f"held back {m['time_held_back_s']:.2f} s, near a stop {m['time_near_workspace_limit_s']:.2f} s, "
          f"PPU up to {r['ppu_lag_max_m']:.2f} m from the path{_after_words(r)}")
    return 0


def _after_words(r: dict) -> str:
    """The witness line's tail: the part after ``--from`` on its own, where method 4 broke a criterion before it."""
    a = r["metrics_after"]
    if not r["t_from_s"] or not a or not r["failed"]:
        return ""
    verdict = "breaks none" if not r["failed_after"] else "breaks " + ", ".join(r["failed_after"])
    return (f"; after {r['t_from_s']:g} s alone (the whole run's allowances) it {verdict}: clearance >= "
            f"{a['min_user_clearance_m']:.3f} m, held back {a['time_held_back_s']:.2f} s, near a stop "
            f"{a['time_near_workspace_limit_s']:.2f} s")
