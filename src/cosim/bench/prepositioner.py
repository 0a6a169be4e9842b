"""Cost of one prepositioner step per method, side by side (``make bench``).

The inputs of the Prepositioner are recorded once from a closed-loop run of S1 with the rope
method (direct backend), then replayed into a fresh component per method; the time of the
replay loop (inputs set + ``step``) per step, in CPU time of this process (robust to other
load on the machine), best of ``repeat``, is reported with its ratio to the rope method.
Issue #15 asks the constrained method to cost at most twice the rope method.
"""
from __future__ import annotations

import time
from typing import Dict, List

_INPUTS = ("x_E_x", "x_E_y", "v_E_x", "v_E_y", "x_head_meas_x", "x_head_meas_y", "head_valid",
           "x_L_x", "x_L_y", "v_L_x", "v_L_y")


def _record(horizon: float, dt: float):
    from controller.prepositioner import Prepositioner
    from ..model.scenarios import consistent_parameters
    from ..model import system
    from ..engine.master import Master
    from ..engine.units import DirectUnit
    from collections import namedtuple

    p = consistent_parameters("s1_rope")
    per: Dict[str, dict] = {}
    for k, v in p.items():
        c, n = k.split(".", 1)
        per.setdefault(c, {})[n] = v
    Conn = namedtuple("Conn", "start_element start_connector end_element end_connector factor offset")
    units = {n: DirectUnit(n, system.component_class(n), per.get(n, {})) for n in system.COMPONENTS}
    m = Master(units, [Conn(a, b, c, d, 1.0, 0.0) for a, b, c, d in system.connections()])
    pp = units["Prepositioner"].model
    rows: List[tuple] = []
    orig = pp.step

    def spy(t, h):
        rows.append(tuple(getattr(pp, n) for n in _INPUTS))
        orig(t, h)

    pp.step = spy
    m.run(0.0, horizon, dt)
    m.terminate()
    return per["Prepositioner"], rows, Prepositioner


def per_method(horizon: float = 5.0, dt: float = 1e-3, repeat: int = 3) -> List[dict]:
    """Prepositioner cost per step for every method of :data:`cosim.scenarios.METHODS`."""
    from ..model.scenarios import METHODS

    params, rows, cls = _record(horizon, dt)
    out = []
    for name, code in METHODS.items():
        best = float("inf")
        for _ in range(repeat):
            c = cls(**dict(params, method=code))
            c.initialize()
            d = c.__dict__
            t0 = time.process_time()
            for k, vals in enumerate(rows):
                d.update(zip(_INPUTS, vals))
                c.step(k * dt, dt)
            best = min(best, (time.process_time() - t0) / len(rows))
        out.append({"method": name, "us_per_step": best * 1e6})
    rope = next((r["us_per_step"] for r in out if r["method"] == "rope"), None)
    for r in out:
        r["ratio_to_rope"] = r["us_per_step"] / rope if rope else None
    return out
