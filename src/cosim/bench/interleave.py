"""``make bench``: why a component's step costs about twice as much in the closed loop as alone.

The S1 closed loop runs once on the direct runner with every component's inputs recorded before
each of its steps (and its step timed: ``in_loop_us``).  The recorded inputs are then replayed into
fresh components, without a master, without FMI, twice:

* ``alone_us``: one component at a time, all its steps in a row (what the per-FMU table's
  "component's own step" is: a component whose caches nobody else touches);
* ``interleaved_us``: the five in turn at every step, as the master steps them, on the same inputs.

Both replays reproduce the loop's outputs bit for bit (``same_outputs``), so the work is the same
and the difference ``interleaved - alone`` is what one component's step pays for the four others'
steps between two of its own: the caches, TLB and branch predictors they leave (issue #17,
measured on the 2-core machine: about 24 us a step alone, 40 us interleaved, 43 us in the loop).
It is not the GIL: acquiring and releasing it around a ``fmi2DoStep`` costs about 35 ns.
"""
from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Dict, List, Tuple

from ..engine import master
from .components import _units

_clock = time.perf_counter


def record_loop(ssp: Path, horizon: float, h: float = 1e-3):
    """Run the closed loop; per component its inputs before every step, its mean step (us) and final outputs."""
    with tempfile.TemporaryDirectory() as tmp:
        desc, units = _units(ssp, tmp)
        inputs: Dict[str, List[tuple]] = {n: [] for n in units}
        spent = {n: 0.0 for n in units}
        for n, u in units.items():
            m, names = u.model, [x for x, _ in u.input_names]

            def spy(t, dt, _m=m, _names=names, _step=m.do_step, _log=inputs[n], _n=n):
                _log.append(tuple(getattr(_m, x) for x in _names))
                c = _clock()
                _step(t, dt)
                spent[_n] += _clock() - c
            m.do_step = spy
        loop = master.Master(units, desc.connections, "jacobi")
        try:
            steps = loop.run(0.0, horizon, h, None)
            outs = {n: u.outputs() for n, u in units.items()}
        finally:
            loop.terminate()
    return inputs, {n: v / steps * 1e6 for n, v in spent.items()}, outs


def replay(ssp: Path, inputs: Dict[str, List[tuple]], interleaved: bool,
           h: float = 1e-3) -> Tuple[Dict[str, float], Dict[str, list]]:
    """Step fresh components on recorded inputs; mean us a step per component, and their final outputs."""
    with tempfile.TemporaryDirectory() as tmp:
        desc, units = _units(ssp, tmp)
        master.Master(units, desc.connections, "jacobi")   # inputs bound as in the loop
        order = list(inputs)
        feed = [(n, units[n].model, [x for x, _ in units[n].input_names], inputs[n]) for n in order]
        spent = {n: 0.0 for n in order}
        steps = len(inputs[order[0]])
        if interleaved:
            for k in range(steps):
                t = k * h
                for n, m, names, rows in feed:
                    m.__dict__.update(zip(names, rows[k]))
                    c = _clock()
                    m.do_step(t, h)
                    spent[n] += _clock() - c
        else:
            for n, m, names, rows in feed:
                d = m.__dict__
                for k in range(steps):
                    d.update(zip(names, rows[k]))
                    c = _clock()
                    m.do_step(k * h, h)
                    spent[n] += _clock() - c
        return {n: v / steps * 1e6 for n, v in spent.items()}, {n: units[n].outputs() for n in order}


def interleave_rows(ssp_dir: Path, horizon: float, repeat: int = 3, scenario: str = "s1_rope") -> List[dict]:
    """One row per component (and a total): in the loop, replayed alone, replayed interleaved (best of ``repeat``)."""
    ssp = Path(ssp_dir) / f"{scenario}.ssp"
    best: Dict[str, Dict[str, float]] = {"in_loop_us": {}, "alone_us": {}, "interleaved_us": {}}
    same = True
    for _ in range(repeat):
        inputs, loop_us, outs = record_loop(ssp, horizon)
        alone, outs_a = replay(ssp, inputs, False)
        inter, outs_i = replay(ssp, inputs, True)
        same = same and outs_a == outs and outs_i == outs
        for key, got in (("in_loop_us", loop_us), ("alone_us", alone), ("interleaved_us", inter)):
            for n, us in got.items():
                best[key][n] = min(best[key].get(n, us), us)
    rows = []
    for n in best["alone_us"]:
        rows.append({"scenario": scenario, "component": n, **{k: v[n] for k, v in best.items()}})
    rows.append({"scenario": scenario, "component": "(the five)", **{k: sum(v.values()) for k, v in best.items()}})
    for r in rows:
        r["interleaved_to_alone"] = r["interleaved_us"] / r["alone_us"]
        r["same_outputs"] = same
    return rows
