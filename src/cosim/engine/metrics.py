"""Numbers behind the paper's Figs. 6 and 7, computed from a result CSV.

Every metric is computed over the whole run and over the part after the
start-up (once the user has walked ``startup_distance``), because from a
standing start every method needs a few metres before the rope carries the
path's curvature (see docs/prepositioner.md).
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Dict

import numpy as np

from interface import geometry as g

BAND = 0.02  #: m; "near a workspace limit" means within this distance of r_i or r_e


def _need(data, *names):
    missing = [n for n in names if n not in data]
    if missing:
        raise KeyError(f"result file lacks column(s) {', '.join(missing)}")


def compute(data: Dict[str, np.ndarray], r_i: float = g.R_I, r_e: float = g.R_E,
            floor=(g.FLOOR_X, g.FLOOR_Y), r_body: float = 0.25, startup_distance: float = 2.0) -> dict:
    """Metrics of one run.

    Parameters
    ----------
    data : dict of arrays
        Columns as read by :func:`cosim.engine.record.read_csv`.
    r_i, r_e : float
        Workspace annulus of the manipulator, m.
    floor : (float, float)
        Floor size, m.
    r_body : float
        User's body radius, m (for the distance to the floor's edge).
    startup_distance : float
        Walked distance after which the start-up is over, m.

    Returns
    -------
    dict
        ``all`` and ``after_startup`` sub-dicts of metrics, plus the run length.
    """
    _need(data, "time", "Plant.x_E_x", "Plant.x_E_y", "Plant.x_L_x", "Plant.x_L_y")
    t = data["time"]
    dt = np.diff(t, prepend=t[0])
    r = np.hypot(data["Plant.x_E_x"] - data["Plant.x_L_x"], data["Plant.x_E_y"] - data["Plant.x_L_y"])
    s = data.get("UserModel.s_walked", np.full_like(t, np.inf))
    masks = {"all": np.ones_like(t, dtype=bool), "after_startup": s >= startup_distance}
    out = {"duration_s": float(t[-1] - t[0]) if len(t) else 0.0, "samples": int(len(t))}
    for key, m in masks.items():
        if not m.any():
            out[key] = None
            continue
        near = (r <= r_i + BAND) | (r >= r_e - BAND)
        res = {
            "r_min_m": float(r[m].min()),
            "r_max_m": float(r[m].max()),
            "margin_m": float(np.minimum(r[m] - r_i, r_e - r[m]).min()),
            "time_near_workspace_limit_s": float(dt[m & near].sum()),
        }
        for flag, name in (("Plant.at_inner_stop", "time_at_inner_stop_s"),
                           ("Plant.at_outer_stop", "time_at_outer_stop_s"),
                           ("Plant.ppu_at_limit", "time_ppu_on_box_limit_s"),
                           ("Plant.user_contact", "time_user_contact_s")):
            if flag in data:
                res[name] = float(dt[m & (data[flag] > 0.5)].sum())
        if "Plant.clearance_user" in data:
            res["min_user_clearance_m"] = float(data["Plant.clearance_user"][m].min())
        if "UserModel.x_head_x" in data:
            hx, hy = data["UserModel.x_head_x"][m], data["UserModel.x_head_y"][m]
            edge = np.minimum.reduce([hx, floor[0] - hx, hy, floor[1] - hy]) - r_body
            res["min_user_to_floor_edge_m"] = float(edge.min())
        if "Plant.v_L_x" in data:
            res["max_ppu_speed_m_s"] = float(np.hypot(data["Plant.v_L_x"][m], data["Plant.v_L_y"][m]).max())
        if "Prepositioner.kappa" in data:
            k = data["Prepositioner.kappa"][m]
            res["kappa_min_rad"], res["kappa_max_rad"] = float(k.min()), float(k.max())
        out[key] = res
    return out


def from_csv(path, **kwargs) -> dict:
    """:func:`compute` on a result file (CSV or Parquet), streamed in chunks (:mod:`.metrics_stream`)."""
    from .metrics_stream import from_file

    return from_file(path, **kwargs)


def table(named: Dict[str, dict], part: str = "all") -> str:
    """A plain-text table with one column per run."""
    names = list(named)
    keys = []
    for m in named.values():
        for k in (m.get(part) or {}):
            if k not in keys:
                keys.append(k)
    width = max([len(k) for k in keys] + [10])
    col = max([len(n) for n in names] + [12])
    lines = [f"{'metric (' + part + ')':<{width}}  " + "  ".join(f"{n:>{col}}" for n in names)]
    for k in keys:
        cells = []
        for n in names:
            v = (named[n].get(part) or {}).get(k)
            cells.append(f"{'-' if v is None else f'{v:.3f}':>{col}}")
        lines.append(f"{k:<{width}}  " + "  ".join(cells))
    return "\n".join(lines)


def write_json(metrics: dict, path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(metrics, indent=2, sort_keys=True) + "\n")
    return path
