"""The walk battery: every walk of :data:`cosim.walks.WALKS` x every method x step size x seed.

``python -m cosim battery`` (``make battery``) runs each walk's archive ``build/ssp/walk_<name>.ssp``
with the method set by ``Prepositioner.method`` (every method of :data:`cosim.scenarios.METHODS`, so a
method added there is in the battery), at the step sizes of :data:`cosim.walks.STEP_SIZES` and the
walk's seeds, on ``--workers`` processes.  It writes one table (walk x method x step, the metrics of
:mod:`cosim.metrics`, worst over the seeds), one figure per walk in the layout of the paper's
Figs. 6/7 (one column per method, 1 ms, first seed), and prints which walks each method passes
(:data:`PASS_CRITERIA`).  The runs keep only the columns the metrics and figures need, in memory.
"""
from __future__ import annotations

import csv
import json
import os
import tempfile
import time
from array import array
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Dict, List, Optional, Sequence

import numpy as np

from . import metrics
from .errors import CosimError

#: Columns a battery run keeps (metrics and figures).
COLUMNS = ("Plant.x_E_x", "Plant.x_E_y", "Plant.x_L_x", "Plant.x_L_y", "Plant.v_L_x", "Plant.v_L_y",
           "Plant.at_inner_stop", "Plant.at_outer_stop", "Plant.ppu_at_limit", "Plant.user_contact",
           "Plant.clearance_user", "UserModel.x_head_x", "UserModel.x_head_y", "UserModel.x_hand_goal_x",
           "UserModel.x_hand_goal_y", "UserModel.s_walked", "UserModel.e_hand", "UserModel.held_back",
           "Prepositioner.kappa")

#: Pass criteria on the whole run: metric, bound, and whether the bound is a fraction of the run time.
PASS_CRITERIA = (
    ("time_at_inner_stop_s", "<=", 0.0, False),
    ("time_at_outer_stop_s", "<=", 0.0, False),
    ("time_near_workspace_limit_s", "<=", 0.01, True),
    ("min_user_clearance_m", ">=", 0.05, False),
    ("time_ppu_on_box_limit_s", "<=", 0.05, True),
    ("time_held_back_s", "<=", 0.01, True),
)

#: Metrics of the table, in order (whole run); "worst over seeds" is max for these, min for MIN_IS_WORST.
TABLE_METRICS = ("time_at_inner_stop_s", "time_at_outer_stop_s", "time_near_workspace_limit_s",
                 "time_demand_outside_annulus_s", "worst_demand_outside_annulus_m", "time_held_back_s",
                 "max_e_hand_m", "time_ppu_on_box_limit_s", "min_user_clearance_m", "time_user_contact_s",
                 "max_ppu_speed_m_s", "max_ppu_accel_m_s2")
MIN_IS_WORST = {"min_user_clearance_m", "r_min_m", "margin_m", "min_user_to_floor_edge_m"}


class MemoryRecorder:
    """Keeps the :data:`COLUMNS` of every step in memory (the master's recorder interface)."""

    def __init__(self, columns: Sequence[str], keep: Optional[Sequence[str]] = None):
        self.names = [c for c in (COLUMNS if keep is None else keep) if c in columns]
        self.idx = [list(columns).index(c) for c in self.names]
        self.rows = array("d")
        self.t = array("d")

    def write(self, t, values):
        self.t.append(t)
        self.rows.extend([values[i] for i in self.idx])

    def close(self):
        pass

    def data(self) -> Dict[str, np.ndarray]:
        a = np.frombuffer(self.rows, dtype=float).reshape(len(self.t), len(self.names))
        out = {"time": np.frombuffer(self.t, dtype=float).copy()}
        for j, n in enumerate(self.names):
            out[n] = a[:, j].copy()
        return out


def methods() -> Dict[str, int]:
    """The methods the battery runs: :data:`cosim.scenarios.METHODS` (name -> Prepositioner.method)."""
    from .scenarios import METHODS

    return dict(METHODS)


def tasks(walks: Optional[Sequence[str]] = None, method_names: Optional[Sequence[str]] = None,
          step_sizes: Optional[Sequence[float]] = None, horizon: Optional[float] = None,
          seeds: Optional[int] = None) -> List[dict]:
    """Every run of the battery, longest first.

    Parameters
    ----------
    walks, method_names, step_sizes : sequence, optional
        Subsets (default: all walks, all methods, :data:`cosim.walks.STEP_SIZES`).
    horizon : float, optional
        Stop every run at this time, s (default: the walk's stop time).
    seeds : int, optional
        Use at most this many of each walk's seeds.
    """
    from .scenarios import SCENARIOS
    from .walks import STEP_SIZES, WALKS

    ms = methods()
    out = []
    for w in walks or list(WALKS):
        if w not in WALKS:
            raise CosimError(f"no walk {w!r}; walks: {', '.join(WALKS)}")
        stop = SCENARIOS[f"walk_{w}"]["stop_time"]
        if horizon is not None:
            stop = min(stop, horizon)
        for m in method_names or list(ms):
            if m not in ms:
                raise CosimError(f"no method {m!r}; methods: {', '.join(ms)}")
            for h in step_sizes or STEP_SIZES:
                for seed in WALKS[w]["seeds"][:seeds]:
                    out.append(dict(walk=w, method=m, code=ms[m], step_size=h, seed=seed, stop_time=stop))
    out.sort(key=lambda t: -t["stop_time"] / t["step_size"])
    return out


def run_task(task: dict, ssp_dir, backend: str = "direct", keep_data: bool = False) -> dict:
    """One battery run: the walk's archive with the method and seed set; metrics, optionally data.

    Returns
    -------
    dict
        The task plus ``metrics`` (:func:`cosim.metrics.compute`), ``wall_s``, ``error`` (None or
        the message) and, with ``keep_data``, ``data`` (the kept columns).
    """
    from .master import Master, apply_overrides, build_units, parse_overrides
    from .ssp_read import open_ssp

    t0 = time.perf_counter()
    res = dict(task, error=None)
    ssp = Path(ssp_dir) / f"walk_{task['walk']}.ssp"
    try:
        if not ssp.is_file():
            raise CosimError(f"{ssp} is missing: run 'make ssp' first")
        with tempfile.TemporaryDirectory(prefix="hmi_battery_") as tmp:
            desc = open_ssp(ssp, Path(tmp))
            apply_overrides(desc, parse_overrides([f"Prepositioner.method={task['code']}",
                                                   f"UserModel.seed={task['seed']}"]))
            units = build_units(desc, backend, Path(tmp))
            try:
                master = Master(units, desc.connections, "jacobi")
                rec = MemoryRecorder(master.columns)
                master.run(desc.start_time, task["stop_time"], task["step_size"], rec)
            finally:
                for u in units.values():
                    if not getattr(u, "failed", False):
                        u.terminate()
        data = rec.data()
        res["metrics"] = metrics.compute(data)
        if keep_data:
            res["data"] = data
    except Exception as err:  # a failed run is a row with its error, the battery goes on
        res["error"] = f"{type(err).__name__}: {err}"
        res["metrics"] = None
    res["wall_s"] = time.perf_counter() - t0
    return res


def _run_star(args):
    return run_task(*args)


def passes(m: dict) -> List[str]:
    """The pass criteria a run's whole-run metrics ``m`` fails (empty: it passes)."""
    failed = []
    dur = m.get("duration_s") or 0.0
    for key, op, bound, frac in PASS_CRITERIA:
        v = m.get(key)
        if v is None:
            continue
        lim = bound * dur if frac else bound
        ok = v <= lim + 1e-12 if op == "<=" else v >= lim
        if not ok:
            failed.append(key)
    return failed


def aggregate(results: List[dict]) -> List[dict]:
    """One row per walk x method x step: worst value over the seeds, pass only if every seed passes."""
    groups: Dict[tuple, List[dict]] = {}
    for r in results:
        groups.setdefault((r["walk"], r["method"], r["step_size"]), []).append(r)
    rows = []
    for (w, m, h), rs in groups.items():
        row = dict(walk=w, method=m, step_ms=round(h * 1e3, 6), seeds=len(rs))
        errors = [r["error"] for r in rs if r["error"]]
        row["error"] = errors[0] if errors else ""
        ok = [r["metrics"]["all"] for r in rs if not r["error"] and r["metrics"] and r["metrics"]["all"]]
        failed = set()
        for mm in ok:
            failed.update(passes(mm))
        row["duration_s"] = max((mm["duration_s"] for mm in ok), default=None)
        for k in TABLE_METRICS:
            vals = [mm[k] for mm in ok if mm.get(k) is not None]
            row[k] = (min(vals) if k in MIN_IS_WORST else max(vals)) if vals else None
        row["passed"] = bool(ok) and not errors and not failed
        row["failed"] = ",".join(sorted(failed)) if not errors else "error"
        rows.append(row)
    from .walks import WALKS

    order = {w: i for i, w in enumerate(WALKS)}
    mo = {m: i for i, m in enumerate(methods())}
    rows.sort(key=lambda r: (order.get(r["walk"], 99), r["step_ms"], mo.get(r["method"], 99)))
    return rows


def format_table(rows: List[dict], step_ms: Optional[float] = None) -> str:
    """A plain-text table: walk, method, step, the table metrics, pass/fail."""
    short = {"time_at_inner_stop_s": "inner_s", "time_at_outer_stop_s": "outer_s",
             "time_near_workspace_limit_s": "near2cm_s", "time_demand_outside_annulus_s": "dem_out_s",
             "worst_demand_outside_annulus_m": "dem_out_m", "time_held_back_s": "held_s",
             "max_e_hand_m": "e_hand_m", "time_ppu_on_box_limit_s": "box_s", "min_user_clearance_m": "clear_m",
             "time_user_contact_s": "contact_s", "max_ppu_speed_m_s": "v_L_max", "max_ppu_accel_m_s2": "a_L_max"}
    cols = ["walk", "method", "step_ms", "dur_s"] + [short[k] for k in TABLE_METRICS] + ["pass"]
    lines = []
    sel = [r for r in rows if step_ms is None or r["step_ms"] == step_ms]
    wl = max([len(r["walk"]) for r in sel] + [4])
    ml = max([len(r["method"]) for r in sel] + [6])
    head = f"{'walk':<{wl}} {'method':<{ml}} {'step':>4} {'dur_s':>5} " + " ".join(f"{c:>9}" for c in cols[4:-1]) + "  pass"
    lines.append(head)
    for r in sel:
        cells = []
        for k in TABLE_METRICS:
            v = r[k]
            cells.append(f"{'-' if v is None else f'{v:.3f}':>9}")
        verdict = "yes" if r["passed"] else ("ERROR" if r["error"] else "no")
        dur = "-" if r["duration_s"] is None else f"{r['duration_s']:.0f}"
        lines.append(f"{r['walk']:<{wl}} {r['method']:<{ml}} {r['step_ms']:>4g} {dur:>5} " + " ".join(cells)
                     + f"  {verdict}")
    return "\n".join(lines)


def pass_summary(rows: List[dict]) -> str:
    """Per method and step: which walks it passes."""
    out = []
    steps = sorted({r["step_ms"] for r in rows})
    for m in [m for m in methods() if any(r["method"] == m for r in rows)]:
        for h in steps:
            sel = [r for r in rows if r["method"] == m and r["step_ms"] == h]
            ok = [r["walk"] for r in sel if r["passed"]]
            out.append(f"{m} at {h:g} ms passes {len(ok)}/{len(sel)}: {', '.join(ok) or '-'}")
    return "\n".join(out)


def write_table(rows: List[dict], out_dir: Path) -> List[Path]:
    """``battery.csv`` (one row per walk x method x step), ``battery.json``, ``battery.txt``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    cols = list(rows[0]) if rows else []
    p_csv = out_dir / "battery.csv"
    with open(p_csv, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols)
        w.writeheader()
        w.writerows(rows)
    p_json = out_dir / "battery.json"
    p_json.write_text(json.dumps(rows, indent=1) + "\n")
    p_txt = out_dir / "battery.txt"
    p_txt.write_text(format_table(rows) + "\n\n" + pass_summary(rows) + "\n")
    return [p_csv, p_json, p_txt]


def write_figures(results: List[dict], out_dir: Path) -> List[Path]:
    """One PNG per walk: Figs. 6/7 layout, one column per method (smallest step, first seed)."""
    from . import plots
    from .scenarios import METHOD_TITLES
    from .walks import WALKS

    made = []
    by_walk: Dict[str, Dict[str, dict]] = {}
    for r in results:
        if r.get("data") is None:
            continue
        cur = by_walk.setdefault(r["walk"], {}).get(r["method"])
        if cur is None or (r["step_size"], r["seed"]) < (cur["step_size"], cur["seed"]):
            by_walk[r["walk"]][r["method"]] = r
    for w, per in by_walk.items():
        runs = {f"{m}: {METHOD_TITLES.get(m, m)}": per[m]["data"] for m in methods() if m in per}
        walls = plots.walls_from_string(WALKS[w]["walls"])
        made.append(plots.plot_runs(runs, out_dir / f"{w}.png", walls=walls))
    return made


def run_battery(ssp_dir, out_dir, walks=None, method_names=None, step_sizes=None, horizon=None, seeds=None,
                workers: int = 2, backend: str = "direct", figures: bool = True, log=print) -> List[dict]:
    """Run the battery and write table and figures; returns the aggregated rows."""
    out_dir = Path(out_dir)
    ts = tasks(walks, method_names, step_sizes, horizon, seeds)
    log(f"battery: {len(ts)} runs ({len({t['walk'] for t in ts})} walks x {len({t['method'] for t in ts})} "
        f"methods x steps x seeds) on {workers} process(es), backend {backend}")
    smallest = min(t["step_size"] for t in ts) if ts else None
    args = [(t, str(ssp_dir), backend, figures and t["step_size"] == smallest and
             t["seed"] == _first_seed(t["walk"])) for t in ts]
    t0 = time.perf_counter()
    results = []
    if workers <= 1:
        it = map(_run_star, args)
    else:
        import multiprocessing

        ex = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("fork"))
        it = ex.map(_run_star, args)
    try:
        for r in it:
            results.append(r)
            if r["error"]:
                log(f"  {r['walk']} {r['method']} {r['step_size'] * 1e3:g} ms seed {r['seed']}: {r['error']}")
    finally:
        if workers > 1:
            ex.shutdown(cancel_futures=True)
    rows = aggregate(results)
    for p in write_table(rows, out_dir):
        log(f"wrote {p}")
    if figures:
        for p in write_figures(results, out_dir):
            log(f"wrote {p}")
    log(f"battery: {len(results)} runs in {time.perf_counter() - t0:.0f} s wall")
    return rows


def _first_seed(walk: str) -> int:
    from .walks import WALKS

    return WALKS[walk]["seeds"][0]


def cmd_battery(args) -> int:
    """``cosim battery``: run, write, print the table and the pass summary."""
    step_sizes = [s * 1e-3 for s in args.step_ms] if args.step_ms else None
    rows = run_battery(args.ssp_dir, args.out, walks=args.walks, method_names=args.methods, step_sizes=step_sizes,
                       horizon=args.horizon, seeds=args.seeds, workers=args.workers, backend=args.backend,
                       figures=args.figures)
    print()
    print(format_table(rows))
    print()
    print(pass_summary(rows))
    return 0


def add_parser(sub) -> None:
    """The ``battery`` sub-command."""
    p = sub.add_parser("battery", help="run the walk battery: every walk x method x step size x seed",
                       description="Run every walk of the battery with every method; write a table "
                       "(walk x method x metrics), one figure per walk, and print which walks each method passes.")
    p.add_argument("--ssp-dir", default="build/ssp")
    p.add_argument("--out", default="results/battery")
    p.add_argument("--walks", nargs="+", help="only these walks (default: all)")
    p.add_argument("--methods", nargs="+", help="only these methods (default: all of cosim.scenarios.METHODS)")
    p.add_argument("--step-ms", nargs="+", type=float, help="step sizes in ms (default: 1 10)")
    p.add_argument("--horizon", type=float, help="stop every run at this time, s (default: the walk's)")
    p.add_argument("--seeds", type=int, help="at most this many seeds per walk")
    p.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1), help="processes (default 2)")
    p.add_argument("--backend", choices=("direct", "fmu"), default="direct",
                   help="the components in-process (default, fast) or the FMUs through fmpy")
    p.add_argument("--no-figures", dest="figures", action="store_false", help="skip the figures")
    p.set_defaults(func=cmd_battery)
