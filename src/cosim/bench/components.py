"""``make bench``: each component's own step in the closed loop, and where inside it the time goes.

The S1 and S2 closed loops run on the direct runner (no FMI, no recording).  Every component's
``do_step`` is timed inside the loop (so each sees its real closed-loop inputs); a second run
under :mod:`cProfile` gives, per component, the functions with the most self time in its step
(its own modules, the libraries it calls: pymunk/cffi for the plant, numpy, math).  cProfile's
own overhead inflates small functions, so its shares are for ranking, the timed column for cost.
"""
from __future__ import annotations

import cProfile
import pstats
import tempfile
import time
from pathlib import Path
from typing import Dict, List

from ..engine import master
from ..ssp.read import open_ssp

#: source folder of each component's package (self time of a function is charged by its file)
_OWNER = {"Plant": ("/plant/", "pymunk", "cffi"), "Admittance": ("/controller/admittance",),
          "Prepositioner": ("/controller/",), "UserModel": ("/user_model/",),
          "Target": ("/environment/",)}


def time_do_step(model) -> List[float]:
    """Wrap ``model.do_step`` with a clock; returns the one-element list it adds its seconds to."""
    step = model.do_step
    spent = [0.0]

    def timed(t, dt, _step=step, _acc=spent, _clock=time.perf_counter):
        c = _clock()
        _step(t, dt)
        _acc[0] += _clock() - c
    model.do_step = timed
    return spent


def _units(ssp: Path, tmp: str):
    desc = open_ssp(ssp, tmp)
    units = master.build_units(desc, "direct", Path(tmp))
    return desc, units


def step_times(ssp: Path, horizon: float) -> Dict[str, float]:
    """Microseconds a step of each component's ``do_step`` in the closed loop (direct runner)."""
    with tempfile.TemporaryDirectory() as tmp:
        desc, units = _units(ssp, tmp)
        spent = {name: time_do_step(u.model) for name, u in units.items()}
        m = master.Master(units, desc.connections, "jacobi")
        try:
            m.run(0.0, horizon, 1e-3, None)
        finally:
            m.terminate()
    n = round(horizon / 1e-3)
    return {k: v[0] / n * 1e6 for k, v in spent.items()}


def hot_functions(ssp: Path, horizon: float, top: int = 3) -> Dict[str, List[tuple]]:
    """Per component, the ``top`` functions by cProfile self time: ``(function, us a step)``."""
    with tempfile.TemporaryDirectory() as tmp:
        desc, units = _units(ssp, tmp)
        m = master.Master(units, desc.connections, "jacobi")
        prof = cProfile.Profile()
        try:
            prof.enable()
            m.run(0.0, horizon, 1e-3, None)
            prof.disable()
        finally:
            m.terminate()
    n = round(horizon / 1e-3)
    stats = pstats.Stats(prof).stats
    out: Dict[str, List[tuple]] = {k: [] for k in _OWNER}
    for (file, line, func), (_, _, tottime, _, _) in stats.items():
        for comp, keys in _OWNER.items():
            # the admittance lives in controller/ too: charge controller/ files to the prepositioner
            # only when they are not the admittance's
            if any(k in file for k in keys) and not (comp == "Prepositioner" and "admittance" in file):
                name = f"{Path(file).stem}.{func}" if file != "~" else func
                out[comp].append((name, tottime / n * 1e6))
                break
    return {k: sorted(v, key=lambda x: -x[1])[:top] for k, v in out.items()}


def component_rows(ssp_dir: Path, horizon: float, repeat: int, scenarios=("s1_rope", "s2_virtual")) -> List[dict]:
    """One row per scenario and component: its step (best of ``repeat``) and its hottest functions."""
    rows = []
    for name in scenarios:
        ssp = Path(ssp_dir) / f"{name}.ssp"
        best: Dict[str, float] = {}
        for _ in range(repeat):
            for comp, us in step_times(ssp, horizon).items():
                best[comp] = min(best.get(comp, us), us)
        hot = hot_functions(ssp, min(horizon, 2.0))
        for comp, us in best.items():
            rows.append({"scenario": name, "component": comp, "step_us": us,
                         "hottest (cProfile self us a step)": "; ".join(f"{f} {t:.1f}" for f, t in hot.get(comp, []))})
    return rows
