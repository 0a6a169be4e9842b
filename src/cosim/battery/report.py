"""What the walk battery writes: the table (text, CSV, JSON), the pass summary, one figure per walk."""
from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Dict, List, Optional

from .criteria import TABLE_METRICS

def format_table(rows: List[dict], step_ms: Optional[float] = None) -> str:
    """A plain-text table: walk, method, step, the table metrics, pass/fail (and the feasibility bound)."""
    short = {"margin_m": "margin_m", "time_at_inner_stop_s": "inner_s", "time_at_outer_stop_s": "outer_s",
             "time_near_workspace_limit_s": "near2cm_s", "time_demand_outside_annulus_s": "dem_out_s",
             "worst_demand_outside_annulus_m": "dem_out_m", "time_held_back_s": "held_s",
             "max_e_hand_m": "e_hand_m", "time_ppu_on_box_limit_s": "box_s", "min_user_clearance_m": "clear_m",
             "time_user_contact_s": "contact_s", "max_ppu_speed_m_s": "v_L_max", "max_ppu_accel_m_s2": "a_L_max"}
    cols = ["walk", "method", "step_ms", "dur_s"] + [short[k] for k in TABLE_METRICS] + ["pass"]
    lines = []
    sel = [r for r in rows if step_ms is None or r["step_ms"] == step_ms]
    wl = max([len(r["walk"]) for r in sel] + [4])
    ml = max([len(r["method"]) for r in sel] + [6])
    bound = any("bound" in r for r in sel)
    head = (f"{'walk':<{wl}} {'method':<{ml}} {'step':>4} {'dur_s':>5} " + " ".join(f"{c:>9}" for c in cols[4:-1])
            + f"  {'pass':<8}" + ("  bound (bad s)" if bound else ""))
    lines.append(head)
    for r in sel:
        cells = []
        for k in TABLE_METRICS:
            v = r[k]
            cells.append(f"{'-' if v is None else f'{v:.3f}':>9}")
        verdict = "yes" if r["passed"] else ("ERROR" if r["error"] else "no")
        if _seeds_passed(r):
            verdict += f" {_seeds_passed(r)}"
        dur = "-" if r["duration_s"] is None else f"{r['duration_s']:.0f}"
        lines.append(f"{r['walk']:<{wl}} {r['method']:<{ml}} {r['step_ms']:>4g} {dur:>5} " + " ".join(cells)
                     + f"  {verdict:<8}" + (f"  {r.get('bound', '-')}" if bound else ""))
    return "\n".join(lines)


def _seeds_passed(r: dict) -> str:
    """``"k/n"``, the seeds of a row that pass on their own, where it has several and no error; else ``""``."""
    if r.get("seeds", 1) > 1 and not r["error"] and "seeds_passed" in r:
        return f"{r['seeds_passed']}/{r['seeds']}"
    return ""


def pass_summary(rows: List[dict]) -> str:
    """Per method and step: which walks it passes."""
    out = []
    steps = sorted({r["step_ms"] for r in rows})
    from ..model.scenarios import METHODS

    for m in [m for m in METHODS if any(r["method"] == m for r in rows)]:
        for h in steps:
            sel = [r for r in rows if r["method"] == m and r["step_ms"] == h]
            ok = [r["walk"] for r in sel if r["passed"]]
            line = f"{m} at {h:g} ms passes {len(ok)}/{len(sel)}: {', '.join(ok) or '-'}"
            multi = [f"{r['walk']} {_seeds_passed(r)}" for r in sel if _seeds_passed(r)]
            if multi:
                line += f" (seeds passing on their own: {', '.join(multi)})"
            out.append(line)
    walks = {r["walk"]: r for r in rows if "bound" in r}
    if walks:
        inf = [w for w, r in walks.items() if r["bound_infeasible"]]
        out.append(f"shown infeasible for any prepositioner (controller.feasibility, controller.admittance_bound): "
                   f"{', '.join(inf) or 'none'} of {len(walks)} walks")
    out += hold_summary(rows)
    out += causal_pair_summary(rows)
    return "\n".join(out)


def hold_summary(rows: List[dict]) -> List[str]:
    """The walks no prepositioner passes without holding the user back (F9, ``hold_needed_at_s``), with the
    handle lag assumed (``hold_e_lag_m``) and which methods pass them all the same (their handle then lagged
    more, within the criteria's allowance); none when the rows lack the column."""
    from .feasibility import hold_words

    walks = {}
    for r in rows:
        if r.get("hold_needed_at_s") not in (None, ""):
            walks.setdefault(r["walk"], r)
    if not walks:
        return []
    out = ["no prepositioner passes these walks without holding the user back (F9, controller.side_split.carried; "
           "PPU speed unlimited; the criteria allow 1 % of holding back, so they are not counted infeasible):"]
    for w, r in walks.items():
        ok = [f"{x['method']} {x['step_ms']:g} ms" for x in rows if x["walk"] == w and x["passed"]]
        out.append(f"  {w}: {hold_words(float(r['hold_e_lag_m']), float(r['hold_needed_at_s']))}; "
                   f"passed by {', '.join(ok) or 'none'}")
    return out


def causal_pairs(rows: List[dict]) -> List[tuple]:
    """The causally infeasible pairs the rows' ``causal_pair`` column names, in the rows' order."""
    seen = {}
    for r in rows:
        for other in (r.get("causal_pair") or "").split():
            seen.setdefault(frozenset((r["walk"], other)), (r["walk"], other))
    return list(seen.values())


def causal_pair_summary(rows: List[dict]) -> List[str]:
    """Per causally infeasible pair (F7, ``causal_pair``): the fact, with the handle lag it assumed
    (``causal_pair_e_lag_m``, 0 when the rows lack it), and which of its walks each method passes at each
    step (none when the rows lack the column)."""
    from ..model.scenarios import METHODS
    from .feasibility import lag_words

    out = []
    steps = sorted({r["step_ms"] for r in rows})
    for a, b in causal_pairs(rows):
        lag = max(float(r.get("causal_pair_e_lag_m") or 0.0) for r in rows if r["walk"] in (a, b))
        off = "off its goal" if not lag else f"more than {lag:.2f} m off its goal at times"
        out.append(f"no causal prepositioner passes both {a} and {b} with the handle {lag_words(lag)} "
                   f"(F7, controller.side_split): a method passes at most one of them unless its handle "
                   + ("lags its goal" if not lag else f"is {off}"))
        cells, one = [], 0
        for m in [m for m in METHODS if any(r["method"] == m for r in rows)]:
            for h in steps:
                sel = {r["walk"]: r for r in rows if r["method"] == m and r["step_ms"] == h and r["walk"] in (a, b)}
                if len(sel) < 2:
                    continue
                ok = [w for w in (a, b) if sel[w]["passed"]]
                one += bool(ok)
                cells.append(f"{m} {h:g} ms " + (ok[0] if len(ok) == 1 else "neither" if not ok
                                                 else f"both (so the handle was {off})"))
        out.append(f"  {a} / {b}: at least one passed by {one} of {len(cells)} method x step: " + "; ".join(cells))
    return out


def write_table(rows: List[dict], out_dir: Path) -> List[Path]:
    """``battery.csv`` (one row per walk x method x step), ``battery.json``, ``battery.txt``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    cols = list(dict.fromkeys(k for r in rows for k in r))   # every row's (walls: no admittance bound)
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
    from ..engine import plots
    from ..model.probes import walk_entry
    from ..model.scenarios import METHOD_TITLES, METHODS

    made = []
    by_walk: Dict[str, Dict[str, dict]] = {}
    for r in results:
        if r.get("data") is None:
            continue
        cur = by_walk.setdefault(r["walk"], {}).get(r["method"])
        if cur is None or (r["step_size"], r["seed"]) < (cur["step_size"], cur["seed"]):
            by_walk[r["walk"]][r["method"]] = r
    for w, per in by_walk.items():
        runs = {f"{m}: {METHOD_TITLES.get(m, m)}": per[m]["data"] for m in METHODS if m in per}
        walls = plots.walls_from_string(walk_entry(w)["walls"])
        made.append(plots.plot_runs(runs, out_dir / f"{w}.png", walls=walls))
    return made


def walk_features(walk: str, dt: float = 0.01) -> Dict[str, float]:
    """A battery walk's peak walking speed and path curvature (user model alone, hand at the goal).

    Returns
    -------
    dict
        ``v_max`` (largest walking speed, m/s), ``k_max`` (largest ``|psi_dot| / v`` while walking
        faster than 0.1 m/s, 1/m: the sharpest turn) and ``psi_dot_max`` (largest heading rate, rad/s).
    """
    import numpy as np

    from ..model.scenarios import SCENARIOS
    from .samples import user_model

    m = user_model(walk)
    m.initialize()
    v, w = [], []
    for k in range(int(round(SCENARIOS[f"walk_{walk}"]["stop_time"] / dt))):
        m.step_alone(k * dt, dt)
        v.append(m.v_walk_now)
        w.append(abs(m.psi_dot))
    v, w = np.array(v), np.array(w)
    walking = v > 0.1
    k = w[walking] / v[walking] if walking.any() else np.zeros(1)
    return dict(v_max=float(v.max()), k_max=float(k.max()), psi_dot_max=float(w.max()))


def write_breakdown_plots(rows: List[dict], out_dir: Path, step_ms: float = 10.0) -> List[Path]:
    """Where each method breaks down on the battery: worst margin to [r_i, r_e] against the walk's
    peak speed and its path curvature, one marker series per method (``battery_margin_vs_*.png``).

    A walk the feasibility bound shows infeasible is drawn hollow.
    """
    from ..engine.plots import _mpl, save_figure
    from ..model.scenarios import METHOD_TITLES, METHODS

    plt = _mpl()
    sel = [r for r in rows if r["step_ms"] == step_ms and r.get("margin_m") is not None]
    feats = {w: walk_features(w) for w in sorted({r["walk"] for r in sel})}
    made = []
    for key, label, name in (("v_max", "peak walking speed [m/s]", "speed"),
                             ("k_max", "sharpest path curvature [1/m] (log; 0 drawn at 0.1)", "curvature")):
        fig, ax = plt.subplots(figsize=(7, 4.2))
        for i, m in enumerate(METHODS):
            rs = [r for r in sel if r["method"] == m]
            if not rs:
                continue
            if key == "k_max":
                x = [max(feats[r["walk"]][key], 0.1) * (1.0 + 0.03 * (i - 2)) for r in rs]
            else:
                x = [feats[r["walk"]][key] + 0.006 * (i - 2) for r in rs]
            y = [r["margin_m"] for r in rs]
            ok = [r["passed"] for r in rs]
            ax.scatter(x, y, s=[30 if o else 12 for o in ok], label=f"{m}: {METHOD_TITLES.get(m, m)}",
                       alpha=0.8)
        ax.axhline(0.02, color="k", lw=0.6, ls=":")
        if key == "k_max":
            ax.set_xscale("log")
        ax.set_xlabel(label)
        ax.set_ylabel("worst margin to [r_i, r_e] over the walk [m]")
        ax.set_title(f"battery at {step_ms:g} ms: big markers pass every criterion", fontsize=9)
        ax.legend(fontsize=7)
        made.append(save_figure(fig, Path(out_dir) / f"battery_margin_vs_{name}.png", dpi=90))
    return made
