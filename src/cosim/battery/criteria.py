"""Pass criteria of the walk battery and the worst-over-seeds aggregation of its runs."""
from __future__ import annotations

from typing import Dict, List

from interface.criteria import BOX_FRACTION, CLEARANCE_MIN, HELD_BACK_FRACTION, NEAR_FRACTION

#: Pass criteria on the whole run: metric, bound, and whether the bound is a fraction of the run time.
PASS_CRITERIA = (
    ("time_at_inner_stop_s", "<=", 0.0, False),
    ("time_at_outer_stop_s", "<=", 0.0, False),
    ("time_near_workspace_limit_s", "<=", NEAR_FRACTION, True),
    ("min_user_clearance_m", ">=", CLEARANCE_MIN, False),
    ("time_ppu_on_box_limit_s", "<=", BOX_FRACTION, True),
    ("time_held_back_s", "<=", HELD_BACK_FRACTION, True),
)

#: Metrics of the table, in order (whole run); "worst over seeds" is max for these, min for MIN_IS_WORST.
TABLE_METRICS = ("margin_m", "time_at_inner_stop_s", "time_at_outer_stop_s", "time_near_workspace_limit_s",
                 "time_demand_outside_annulus_s", "worst_demand_outside_annulus_m", "time_held_back_s",
                 "max_e_hand_m", "time_ppu_on_box_limit_s", "min_user_clearance_m", "time_user_contact_s",
                 "max_ppu_speed_m_s", "max_ppu_accel_m_s2")
MIN_IS_WORST = {"min_user_clearance_m", "r_min_m", "margin_m", "min_user_to_floor_edge_m"}


def passes(m: dict) -> List[str]:
    """The pass criteria a run fails.

    Parameters
    ----------
    m : dict
        Whole-run metrics of one run (``compute(...)["all"]``, with ``duration_s``).

    Returns
    -------
    list of str
        The metric names of :data:`PASS_CRITERIA` whose bound ``m`` breaks (empty: the run passes);
        a fractional bound is ``bound * duration_s``.
    """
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
    """One row per walk x method x step: the worst value over the seeds; it passes only if every seed does.

    Parameters
    ----------
    results : list of dict
        Runs as :func:`cosim.battery.run.run_task` returns them.

    Returns
    -------
    list of dict
        ``walk, method, step_ms, seeds, error, duration_s``, the :data:`TABLE_METRICS` (max over the seeds,
        min for those in :data:`MIN_IS_WORST`), ``passed`` and ``failed`` (the criteria broken), and
        ``seeds_passed`` (how many seeds pass on their own: the worst-seed row hides how often a noisy walk
        passes), in the order of the walks and of the methods.
    """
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
        row["seeds_passed"] = 0
        for mm in ok:
            f = passes(mm)
            failed.update(f)
            row["seeds_passed"] += not f
        row["duration_s"] = max((mm["duration_s"] for mm in ok), default=None)
        for k in TABLE_METRICS:
            vals = [mm[k] for mm in ok if mm.get(k) is not None]
            row[k] = (min(vals) if k in MIN_IS_WORST else max(vals)) if vals else None
        row["passed"] = bool(ok) and not errors and not failed
        row["failed"] = ",".join(sorted(failed)) if not errors else "error"
        rows.append(row)
    from ..model.probes import order_key
    from ..model.scenarios import METHODS

    mo = {m: i for i, m in enumerate(METHODS)}
    rows.sort(key=lambda r: (order_key(r["walk"]), r["step_ms"], mo.get(r["method"], 99)))
    return rows
