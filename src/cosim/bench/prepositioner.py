"""Cost of one prepositioner step per method, side by side (``make bench``).

The inputs of the Prepositioner are recorded once from a closed-loop run of S1 with the rope
method (direct backend), then replayed into a fresh component per method; the time of the
replay loop (inputs set + ``step``) per step, in CPU time of this process (robust to other
load on the machine), best of ``repeat``, is reported with its ratio to the rope method.
Issue #15 asks the constrained method to cost at most twice the rope method.  S1 never needs
method 4's relaxed level (C9), which searches directions and radii at each choice; its cost is
the second table, from a user standing at the box's corner with the hand beyond it (the end of
``s2_inside``, the hand circling by 3 cm), where every choice is made at that level; its first second
is replayed untimed: the fused head settles from the replay's jump to the corner, which the heading
rope first takes for walking (``v_walk`` above ``v_hold`` for 0.75 s).
"""
from __future__ import annotations

import time
from typing import Dict, List

_INPUTS = ("x_E_x", "x_E_y", "v_E_x", "v_E_y", "x_head_meas_x", "x_head_meas_y", "head_valid",
           "x_L_x", "x_L_y", "v_L_x", "v_L_y")


def _record(horizon: float, dt: float, scenario: str = "s1_rope", method=None):
    """The Prepositioner's parameters and inputs per step of a closed-loop run of ``scenario`` (direct
    backend; ``method`` overrides the scenario's), and the class: ``(params, rows, Prepositioner)``."""
    from controller.prepositioner import Prepositioner
    from ..model.scenarios import consistent_parameters
    from ..model import system
    from ..engine.master import Master
    from ..engine.units import DirectUnit
    from collections import namedtuple

    p = consistent_parameters(scenario, None if method is None else {"Prepositioner.method": method})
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


def corner_rows(n: int, dt: float = 1e-3) -> List[tuple]:
    """Inputs of a user standing at the PPU box's corner, the hand beyond two of its edges.

    The end of walk ``s2_inside``: head at (3.2, 0.6) m, the hand circling by 3 cm about
    (3.6, 0.15) m once a second, the PPU at rest at (2.65, 0.27) m, the head tracked.
    """
    import math

    out = []
    for k in range(n):
        a = 2.0 * math.pi * k * dt
        out.append((3.6 + 0.03 * math.cos(a), 0.15 + 0.03 * math.sin(a),
                    -0.03 * 2.0 * math.pi * math.sin(a), 0.03 * 2.0 * math.pi * math.cos(a),
                    3.2, 0.6, True, 2.65, 0.27, 0.0, 0.0))
    return out


def _replay(c, rows, k0: int, dt: float) -> None:
    """Set the inputs of each row into the component ``c`` and step it (row ``k0`` at ``t = k0 dt``)."""
    d = c.__dict__
    for k, vals in enumerate(rows, k0):
        d.update(zip(_INPUTS, vals))
        c.step(k * dt, dt)


def per_method(horizon: float = 5.0, dt: float = 1e-3, repeat: int = 3, rows=None,
               methods=None, warmup: int = 0, params=None) -> List[dict]:
    """Prepositioner cost per step for every method of :data:`cosim.scenarios.METHODS`.

    ``rows`` replaces the recorded S1 inputs (e.g. :func:`corner_rows`), ``params`` S1's parameters of
    the component; ``methods`` limits the methods (names); the first ``warmup`` rows are replayed
    untimed (the component's state settles).
    """
    from ..model.scenarios import METHODS

    s1_params, s1_rows, cls = _record(horizon if rows is None else 0.01, dt)
    rows = s1_rows if rows is None else rows
    params = s1_params if params is None else params
    chosen = [(name, code) for name, code in METHODS.items() if methods is None or name in methods]
    best = {name: float("inf") for name, _ in chosen}
    # the methods take turns within each repeat, so that a change of the machine's load during the
    # bench weighs on all of them alike (the ratios are what the bench reports)
    for _ in range(repeat):
        for name, code in chosen:
            c = cls(**dict(params, method=code))
            c.initialize()
            _replay(c, rows[:warmup], 0, dt)
            t0 = time.process_time()
            _replay(c, rows[warmup:], warmup, dt)
            best[name] = min(best[name], (time.process_time() - t0) / (len(rows) - warmup))
    out = [{"method": name, "us_per_step": best[name] * 1e6} for name, _ in chosen]
    rope = next((r["us_per_step"] for r in out if r["method"] == "rope"), None)
    for r in out:
        r["ratio_to_rope"] = r["us_per_step"] / rope if rope else None
    return out


#: Battery walks whose whole closed-loop inputs the bench replays (:func:`per_walk`): a circle, the
#: square's corners, the rectangle's fast corners and the standing end of an inside corner.
BENCH_WALKS = ("circle_r15_ccw", "square_ccw", "rectangle_cw_fast", "s2_inside")


def per_walk(walks=BENCH_WALKS, horizon: float = 20.0, dt: float = 1e-3, repeat: int = 3) -> List[dict]:
    """Rope and constrained step cost over whole battery walks (the first ``horizon`` seconds).

    The inputs are recorded from a closed-loop run of the walk with method 4 (what method 4 sees,
    relaxed level included where the walk needs it) and replayed into both methods, side by side.
    """
    out = []
    for walk in walks:
        params, rows, _ = _record(horizon, dt, f"walk_{walk}", method=4)
        r = {x["method"]: x for x in per_method(horizon, dt, repeat, rows=rows, methods=("rope", "constrained"),
                                                 params=params)}
        out.append({"walk": walk, "steps": len(rows), "rope_us": r["rope"]["us_per_step"],
                    "constrained_us": r["constrained"]["us_per_step"],
                    "ratio_to_rope": r["constrained"]["ratio_to_rope"]})
    return out
