"""The battery's feasibility column: two bounds per walk that no prepositioner can beat.

* the geometric, speed-aware bound :func:`controller.feasibility.walk_bound` ("sound"): it depends
  only on the walk (not on the method or the step), so it is computed once per walk and kept in
  ``build/feasibility/<walk>-<key>.json`` (``key`` a hash of the walk's user parameters, the bound's
  options and this module's version), a few seconds to a minute a walk;
* the admittance bound :func:`controller.admittance_bound.ideal_arm_run` ("admittance", assumption
  AB1): the user's held-back time with the handle exactly at the admittance's reference, at every step
  of the battery, a fraction of a second a walk (not cached); also for the probe walks.

A walk is shown infeasible when either bound is broken (at every step for the admittance bound).
"""
from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Dict, Optional, Sequence

#: Bump when the bound's definition changes (invalidates the cache).
VERSION = 5

#: The options of the battery's verdict: the sound bound (handle within held_back_dist of the goal,
#: time relaxed: valid for both step sizes); and an idealised one (handle at the goal, judged at the
#: 10 ms instants), reported beside it.
SOUND = dict(dt=0.01, e_tol=None, time_relax=True)
IDEAL = dict(dt=0.01, e_tol=0.0, time_relax=False)
#: Not a bound but a design question: can a prepositioner keep the arm's motion relative to the PPU
#: within the admittance's 0.98 m/s (AD8; joints at 1.2 rad/s, ``r_opt`` 1.2 rad/s = 0.97 m/s) with the
#: hand at its goal?  The lattice step matches the rate (3 degrees per 43 ms = 1.22 rad/s).
AD8 = dict(dt=0.043, e_tol=0.0, time_relax=False, omega_max=1.2, k_omega=1.0)


def _key(walk: str, opts: dict) -> str:
    from ..model.scenarios import scenario_parameters

    p = {k: v for k, v in sorted(scenario_parameters(f"walk_{walk}").items())
         if k.startswith(("UserModel.", "Plant."))}
    blob = json.dumps(dict(p=p, o=opts, v=VERSION), sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:12]


def walk_summary(walk: str, cache_dir="build/feasibility", opts: Optional[dict] = None) -> dict:
    """:meth:`controller.feasibility.Result.summary` of one walk (from the cache when there).

    Parameters
    ----------
    walk : str
        A walk of :data:`cosim.model.walks.WALKS`.
    cache_dir : path-like or None
        Cache folder (None: no cache).
    opts : dict, optional
        Options of :func:`controller.feasibility.walk_bound` (default :data:`SOUND`).
    """
    from controller.feasibility import walk_bound

    opts = dict(SOUND if opts is None else opts)
    path = None
    if cache_dir is not None:
        path = Path(cache_dir) / f"{walk}-{_key(walk, opts)}.json"
        if path.is_file():
            return json.loads(path.read_text())
    s = walk_bound(walk, **opts).summary()
    s = {k: (bool(v) if isinstance(v, bool) else float(v)) for k, v in s.items()}
    s["walk"] = walk
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(s, indent=1, allow_nan=True) + "\n")
    return s


def _fill(args):
    walk, cache_dir, opts = args
    return walk_summary(walk, cache_dir, opts)


def admittance_summary(name: str) -> dict:
    """The admittance bound (AB1) of a battery walk or a probe: ``judged, held_back_s, held_back_by_step_ms,
    allowance_s, max_e_hand_m, infeasible``.

    :func:`controller.admittance_bound.ideal_arm_run` with the walk's user (a probe's changed one) and
    the scenario's admittance parameters, at every step of :data:`cosim.model.walks.STEP_SIZES`; the
    largest held-back time and hand lag, the smallest allowance, infeasible only if it is at every
    step.  A walk with walls is not judged (``judged`` False): with its walls in the loop the ideal arm
    holds the user back longer than the real device does (s2_outside), so there it is no lower bound (AB1).
    """
    from controller.admittance_bound import ideal_arm_run

    from ..model.probes import archive_walk, stop_time, walk_entry
    from ..model.scenarios import scenario_parameters
    from ..model.walks import STEP_SIZES

    e = walk_entry(name)
    if e["walls"]:
        return dict(judged=False, infeasible=False)
    base = archive_walk(name)
    adm = {k.split(".", 1)[1]: v for k, v in scenario_parameters(f"walk_{base}").items()
           if k.startswith("Admittance.") and not k.startswith("Admittance.x_E0")}
    runs = [ideal_arm_run(e["user"], stop_time(name), h, adm) for h in STEP_SIZES]
    return dict(judged=True, held_back_s=max(r["held_back_s"] for r in runs),
                held_back_by_step_ms={h * 1e3: r["held_back_s"] for h, r in zip(STEP_SIZES, runs)},
                allowance_s=min(r["allowance_s"] for r in runs),
                max_e_hand_m=max(r["max_e_hand_m"] for r in runs),
                infeasible=all(r["infeasible"] for r in runs))


def bounds(walks: Sequence[str], cache_dir="build/feasibility", log=None, ideal: bool = False,
           workers: int = 1, sound: bool = True) -> Dict[str, dict]:
    """``walk -> {"sound": summary[, "ideal": summary], "admittance": summary}`` for the battery table.

    With ``workers > 1`` the walks not in the cache are computed on that many processes first;
    ``sound`` False leaves the geometric bound out (the probes: only the admittance bound).
    """
    todo = [(w, cache_dir, o) for w in walks for o in ((SOUND, IDEAL) if ideal else (SOUND,))] if sound else []
    if workers > 1 and cache_dir is not None and len(todo) > 1:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("fork")) as ex:
            list(ex.map(_fill, todo))
    out = {}
    for w in walks:
        out[w] = {"admittance": admittance_summary(w)}
        if sound:
            out[w]["sound"] = walk_summary(w, cache_dir, SOUND)
        if sound and ideal:
            out[w]["ideal"] = walk_summary(w, cache_dir, IDEAL)
        if log:
            a = out[w]["admittance"]
            log(f"  bound {w}: {'INFEASIBLE' if _infeasible(out[w]) else 'not shown infeasible'}"
                + (f" (geometric: bad {out[w]['sound']['bad_s']:.2f} s of {out[w]['sound']['allowance_s']:.2f} s"
                   f" allowed" if sound else " (")
                + (f"{'; ' if sound else ''}admittance: held back {a['held_back_s']:.2f} s of {a['allowance_s']:.2f} s)"
                   if a["judged"] else f"{'; ' if sound else ''}admittance: not judged, walls)")
                + (f"; ideal hand {out[w]['ideal']['bad_s']:.2f} s" if sound and ideal else ""))
    return out


def _infeasible(b: dict) -> bool:
    return any(b[k]["infeasible"] for k in ("sound", "admittance") if k in b)


def attach(rows, by_walk: Dict[str, dict]) -> None:
    """Add the bound's columns to the battery rows (in place)."""
    for r in rows:
        b = by_walk.get(r["walk"])
        if not b:
            continue
        r["bound"] = verdict(b)
        if "sound" in b:
            r["bound_bad_s"] = b["sound"]["bad_s"]
            r["bound_allowance_s"] = b["sound"]["allowance_s"]
        a = b.get("admittance")
        if a is not None and a["judged"]:
            r["bound_admittance_held_s"] = a["held_back_s"]
        r["bound_infeasible"] = _infeasible(b)
        if "ideal" in b:
            r["bound_ideal_bad_s"] = b["ideal"]["bad_s"]


def verdict(b: Optional[dict]) -> str:
    """The table cell: the sound bound's ``INFEAS <bad_s>`` or ``ok <bad_s>``, then the admittance bound's
    ``adm INFEAS <held_back_s>`` where it is broken (``-`` when neither was computed)."""
    if not b:
        return "-"
    cells = []
    if "sound" in b:
        s = b["sound"]
        cells.append(f"{'INFEAS' if s['infeasible'] else 'ok'} {s['bad_s']:.2f}")
    a = b.get("admittance")
    if a is not None and (a["infeasible"] or "sound" not in b):
        cells.append(f"adm {'INFEAS' if a['infeasible'] else 'ok'} {a['held_back_s']:.2f}" if a["judged"]
                     else "adm -")
    return " ".join(cells) or "-"


if __name__ == "__main__":  # python -m cosim.battery.feasibility [walk ...]: fill the cache
    import sys

    from ..model.walks import WALKS

    args = [a for a in sys.argv[1:] if a != "--ideal"]
    bounds(args or list(WALKS), log=lambda *a: print(*a, flush=True), ideal="--ideal" in sys.argv)


def plot_clairvoyant(walk: str, path, opts: Optional[dict] = None) -> Path:
    """Figure of the bound's clairvoyant trajectory on one walk (top view; r and the arm's turn over time).

    Left: the PPU box, the head's and the hand goal's paths and the PPU with the hand at its goal
    (red where the sample is bad, F5).  Right: ``r`` with ``[r_i, r_e]`` and the 2 cm bands, and the
    arm's direction relative to the user's facing (constant: the set-up orbits with the user;
    falling by the user's turn: the PPU translates).
    """
    import numpy as np

    from controller.feasibility import walk_bound, walk_samples
    from interface import geometry as geo
    from interface.criteria import NEAR_BAND

    from ..engine.plots import _floor, _mpl, save_figure

    plt = _mpl()

    opts = dict(SOUND if opts is None else opts)
    w = walk_samples(walk, opts.get("dt", 0.01))
    res = walk_bound(walk, **opts)
    tr = res.trajectory
    fig, (a0, a1) = plt.subplots(1, 2, figsize=(11, 4.6), gridspec_kw=dict(width_ratios=[1, 1.3]))
    _floor(a0)
    a0.plot(*w["head"].T, color="tab:blue", lw=1, label="head")
    a0.plot(*w["hand"].T, color="tab:green", lw=1, label="hand goal")
    a0.plot(*tr["p"].T, color="tab:orange", lw=1, label="PPU (clairvoyant)")
    if tr["bad"].any():
        a0.plot(*tr["p"][tr["bad"]].T, "r.", ms=3, label="bad sample")
    a0.legend(fontsize=7, loc="best")
    a0.set_title(f"{walk}: bad {res.bad_s:.2f} s of {res.allowance_s:.2f} s allowed", fontsize=9)
    r_i, r_e = geo.L2 - geo.L1, geo.L1 + geo.L2
    a1.plot(tr["t"], tr["r"], color="tab:orange", label="r")
    for y in (r_i, r_e):
        a1.axhline(y, color="k", lw=0.8)
    for y in (r_i + NEAR_BAND, r_e - NEAR_BAND):
        a1.axhline(y, color="k", lw=0.5, ls=":")
    a1.set_xlabel("t [s]")
    a1.set_ylabel("r [m]")
    b = a1.twinx()
    beta = np.unwrap(tr["theta"]) - np.unwrap(tr["facing"])
    b.plot(tr["t"], beta - beta[0], color="tab:purple", lw=0.8, label="arm direction - user facing")
    b.set_ylabel("arm direction relative to the user's facing [rad]")
    a1.legend(loc="upper left", fontsize=7)
    b.legend(loc="upper right", fontsize=7)
    return save_figure(fig, path, dpi=90)
