"""Numbers behind the paper's Figs. 6 and 7, computed from a result CSV.

Every metric is computed over the whole run and over the part after the
start-up (once the user has walked ``startup_distance``), because from a
standing start every method needs a few metres before the rope carries the
path's curvature (see docs/prepositioner.md).
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Dict, Optional

import numpy as np

from interface import geometry as g
from interface.criteria import NEAR_BAND

BAND = NEAR_BAND  #: m; "near a workspace limit" means within this distance of r_i or r_e (the criteria's)


def _need(data, *names):
    missing = [n for n in names if n not in data]
    if missing:
        raise KeyError(f"result file lacks column(s) {', '.join(missing)}")


class Run:
    """The columns of one run and the quantities several metrics share.

    Parameters
    ----------
    data : dict of arrays
        Columns as read by :func:`cosim.engine.record.read_csv` (``time``, ``Component.variable``).
    r_i, r_e : float
        Workspace annulus of the manipulator, m.
    floor : (float, float)
        Floor size, m.
    r_body : float
        User's body radius, m.

    Attributes
    ----------
    t : array
        Time, s.
    dt : array
        Time each sample stands for: ``dt[k] = t[k] - t[k-1]`` (``dt[0] = 0``), s; a time metric
        is the sum of ``dt`` over the samples where its condition holds.
    r : array
        ``r = |x_E - x_L|``, the arm's radius (the end-effector relative to the PPU), m.
    """

    def __init__(self, data, r_i, r_e, floor, r_body):
        self.d, self.r_i, self.r_e, self.floor, self.r_body = data, r_i, r_e, floor, r_body
        self.t = data["time"]
        self.dt = np.diff(self.t, prepend=self.t[0])
        self.r = np.hypot(data["Plant.x_E_x"] - data["Plant.x_L_x"], data["Plant.x_E_y"] - data["Plant.x_L_y"])

    def has(self, *names) -> bool:
        return all(n in self.d for n in names)

    def time(self, m, cond) -> float:
        """Time (s) within mask ``m`` where ``cond`` holds."""
        return float(self.dt[m & cond].sum())

    def flag(self, name):
        return self.d[name] > 0.5

    def demanded_radius(self):
        """``|x_hand_goal - x_L|``: where the user wants the hand, relative to the PPU, m."""
        d = self.d
        return np.hypot(d["UserModel.x_hand_goal_x"] - d["Plant.x_L_x"],
                        d["UserModel.x_hand_goal_y"] - d["Plant.x_L_y"])


# -- the metrics: each takes the run and a mask of samples and returns a number (None: not measurable) --

def r_min_m(run, m):
    """Smallest arm radius ``r = |x_E - x_L|`` (m); the inner stop holds it at ``r_i`` or above."""
    return float(run.r[m].min())


def r_max_m(run, m):
    """Largest arm radius ``r`` (m); the outer stop holds it at ``r_e`` or below."""
    return float(run.r[m].max())


def margin_m(run, m):
    """Smallest distance of ``r`` to the nearer limit, ``min(r - r_i, r_e - r)`` (m).

    The stops are hard: ``r`` never leaves ``[r_i, r_e]``, so this reads about 0 both for a run
    that touches a stop once and for one that rides it; see the time and demand metrics.
    """
    return float(np.minimum(run.r[m] - run.r_i, run.r_e - run.r[m]).min())


def time_at_inner_stop_s(run, m):
    """Time (s) the plant reports the arm on its inner stop (``Plant.at_inner_stop``, r at r_i)."""
    return run.time(m, run.flag("Plant.at_inner_stop")) if run.has("Plant.at_inner_stop") else None


def time_at_outer_stop_s(run, m):
    """Time (s) the plant reports the arm on its outer stop (``Plant.at_outer_stop``, r at r_e)."""
    return run.time(m, run.flag("Plant.at_outer_stop")) if run.has("Plant.at_outer_stop") else None


def time_near_workspace_limit_s(run, m):
    """Time (s) with ``r`` within ``BAND`` = 2 cm of a stop: ``r <= r_i + BAND`` or ``r >= r_e - BAND``."""
    return run.time(m, (run.r <= run.r_i + BAND) | (run.r >= run.r_e - BAND))


def time_demand_outside_annulus_s(run, m):
    """Time (s) the demanded radius ``|x_hand_goal - x_L|`` lies outside ``[r_i, r_e]``.

    The hand goal is where the user wants the handle; when its distance to the PPU is outside the
    annulus the stops (not the user) decide where the handle is, however short ``r`` keeps.
    """
    if not run.has("UserModel.x_hand_goal_x"):
        return None
    rd = run.demanded_radius()
    return run.time(m, (rd < run.r_i) | (rd > run.r_e))


def worst_demand_outside_annulus_m(run, m):
    """Largest distance (m) by which the demanded radius leaves the annulus, ``max(r_i - r_d, r_d - r_e, 0)``."""
    if not run.has("UserModel.x_hand_goal_x"):
        return None
    rd = run.demanded_radius()[m]
    return float(np.maximum.reduce([run.r_i - rd, rd - run.r_e, np.zeros_like(rd)]).max())


def time_held_back_s(run, m):
    """Time (s) the user is held back: hand goal farther than ``held_back_dist`` from the handle
    (``UserModel.held_back``)."""
    return run.time(m, run.flag("UserModel.held_back")) if run.has("UserModel.held_back") else None


def max_e_hand_m(run, m):
    """Largest distance (m) between hand goal and handle, ``max |x_hand_goal - x_E|`` (``UserModel.e_hand``)."""
    return float(run.d["UserModel.e_hand"][m].max()) if run.has("UserModel.e_hand") else None


def time_ppu_on_box_limit_s(run, m):
    """Time (s) the PPU carriage is on a limit of its box (``Plant.ppu_at_limit``)."""
    return run.time(m, run.flag("Plant.ppu_at_limit")) if run.has("Plant.ppu_at_limit") else None


def time_user_contact_s(run, m):
    """Time (s) the user's body touches the device (``Plant.user_contact``: clearance <= 0)."""
    return run.time(m, run.flag("Plant.user_contact")) if run.has("Plant.user_contact") else None


def min_user_clearance_m(run, m):
    """Smallest distance (m) between the user's body disc and the device's links and carriage
    (``Plant.clearance_user``).

    The sample at the start time is left out: the plant computes it from the start value of its
    ``x_head`` input, before the master has passed it the user's head for the first time.
    """
    if not run.has("Plant.clearance_user"):
        return None
    m = m.copy()
    m[0] = m[0] and len(m) == 1
    return float(run.d["Plant.clearance_user"][m].min()) if m.any() else None


def min_user_to_floor_edge_m(run, m):
    """Closest approach (m) of the user's body disc (radius ``r_body`` about the head) to the floor's edge."""
    if not run.has("UserModel.x_head_x"):
        return None
    hx, hy = run.d["UserModel.x_head_x"][m], run.d["UserModel.x_head_y"][m]
    fx, fy = run.floor
    return float((np.minimum.reduce([hx, fx - hx, hy, fy - hy]) - run.r_body).min())


def max_ppu_speed_m_s(run, m):
    """Peak PPU speed ``max |v_L|`` (m/s)."""
    return float(np.hypot(run.d["Plant.v_L_x"][m], run.d["Plant.v_L_y"][m]).max()) if run.has("Plant.v_L_x") else None


def max_ppu_accel_m_s2(run, m):
    """Peak PPU acceleration (m/s^2): ``max |v_L[k] - v_L[k-1]| / (t[k] - t[k-1])`` over the samples."""
    if not run.has("Plant.v_L_x") or len(run.t) < 2:
        return None
    ax = np.diff(run.d["Plant.v_L_x"]) / run.dt[1:]
    ay = np.diff(run.d["Plant.v_L_y"]) / run.dt[1:]
    a = np.concatenate([[0.0], np.hypot(ax, ay)])
    return float(a[m].max())


def kappa_min_rad(run, m):
    """Smallest head angle kappa (rad) of the prepositioner (eq. 7)."""
    return float(run.d["Prepositioner.kappa"][m].min()) if run.has("Prepositioner.kappa") else None


def kappa_max_rad(run, m):
    """Largest head angle kappa (rad) of the prepositioner (eq. 7)."""
    return float(run.d["Prepositioner.kappa"][m].max()) if run.has("Prepositioner.kappa") else None


#: Every metric in table order; the key in the JSON and tables is the function's name.
METRICS = (r_min_m, r_max_m, margin_m, time_at_inner_stop_s, time_at_outer_stop_s, time_near_workspace_limit_s,
           time_demand_outside_annulus_s, worst_demand_outside_annulus_m, time_held_back_s, max_e_hand_m,
           time_ppu_on_box_limit_s, time_user_contact_s, min_user_clearance_m, min_user_to_floor_edge_m,
           max_ppu_speed_m_s, max_ppu_accel_m_s2, kappa_min_rad, kappa_max_rad)


def compute(data: Dict[str, np.ndarray], r_i: float = g.R_I, r_e: float = g.R_E,
            floor=(g.FLOOR_X, g.FLOOR_Y), r_body: float = 0.25, startup_distance: float = 2.0) -> dict:
    """Metrics of one run: every function of :data:`METRICS`, over the whole run and after the start-up.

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
        ``all`` and ``after_startup`` sub-dicts of metrics (a metric whose columns are missing is
        left out), plus the run length ``duration_s`` and ``samples``.
    """
    _need(data, "time", "Plant.x_E_x", "Plant.x_E_y", "Plant.x_L_x", "Plant.x_L_y")
    run = Run(data, r_i, r_e, floor, r_body)
    t = run.t
    s = data.get("UserModel.s_walked", np.full_like(t, np.inf))
    masks = {"all": np.ones_like(t, dtype=bool), "after_startup": s >= startup_distance}
    out = {"duration_s": float(t[-1] - t[0]) if len(t) else 0.0, "samples": int(len(t))}
    for key, m in masks.items():
        out[key] = _over(run, m)
    return out


def over(data: Dict[str, np.ndarray], mask: np.ndarray, r_i: float = g.R_I, r_e: float = g.R_E,
         floor=(g.FLOOR_X, g.FLOOR_Y), r_body: float = 0.25) -> Optional[dict]:
    """Every metric of :data:`METRICS` over the samples in ``mask`` only (e.g. ``time >= t_from``), as
    :func:`compute`'s ``all``; None when ``mask`` is empty.  A time metric is then the time within the
    window, a minimum the window's minimum."""
    _need(data, "time", "Plant.x_E_x", "Plant.x_E_y", "Plant.x_L_x", "Plant.x_L_y")
    return _over(Run(data, r_i, r_e, floor, r_body), np.asarray(mask, dtype=bool))


def _over(run: Run, m: np.ndarray) -> Optional[dict]:
    if not m.any():
        return None
    res = {}
    for f in METRICS:
        v = f(run, m)
        if v is not None:
            res[f.__name__] = v
    res["duration_s"] = float(run.dt[m].sum())
    return res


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
