"""Probe walks: walks the battery does not have, to see whether a method holds beyond the walks it was tuned on.

Each probe is a battery walk with some of its user parameters changed: the square walked clockwise,
faster, slower and smaller; a triangle, a zig-zag, an out-and-back U-turn; circles of other radii and
speeds; the figure-eight mirrored.  A probe runs on its battery walk's archive with the changes as
``--param`` overrides (the master re-derives the start values), so it needs no archive of its own.
Random walks (``random_<seed>``, :mod:`cosim.model.random_walks`) are probes too, drawn from a seed instead
of written by hand.  The probes are no pass criteria (the battery's walks are, issue #15); ``python -m cosim battery
--probes`` runs them and prints the same table, with each probe's own bounds (the geometric one and the
admittance bound of :mod:`cosim.battery.feasibility`, computed from the probe's walk by
:mod:`cosim.battery.samples`) and without figures.
"""
from __future__ import annotations

from typing import Dict, List

from .walks import WALKS, stop_time_of


def _probe(base: str, description: str, **user) -> dict:
    entry = dict(WALKS[base])
    merged = dict(entry["user"])
    merged.update(user)
    return dict(entry, description=description, user=merged, base=base, changed=dict(user))


#: name -> probe: a battery walk's entry (``description``, ``user``, ``walls``, ``mapping``, ``seeds``)
#: with ``base`` (the battery walk) and ``changed`` (the UserModel parameters that differ from it).
PROBES: Dict[str, dict] = {
    "square_cw": _probe("square_ccw", "the battery's 2 m square walked clockwise (four right turns)",
                        waypoints="1.0,1.0;1.0,3.0;3.0,3.0;3.0,1.0;1.4,1.0"),
    "square_ccw_slow": _probe("square_ccw", "the 2 m square at 0.6 m/s", v_walk=0.6),
    "square_ccw_fast": _probe("square_ccw", "the 2 m square at 1.0 m/s", v_walk=1.0),
    "square_small": _probe("square_ccw", "a 1 m square about the floor centre, 0.8 m/s",
                           waypoints="1.5,1.5;2.5,1.5;2.5,2.5;1.5,2.5;1.5,1.8"),
    "triangle": _probe("square_ccw", "a triangle with 117 and 127 degree left turns, 0.8 m/s",
                       waypoints="1.0,1.0;3.0,1.0;2.0,3.0;1.0,1.2"),
    "zigzag": _probe("square_ccw", "a zig-zag across the floor, alternate turns of 127 degrees, 0.8 m/s",
                     waypoints="0.9,1.0;1.6,2.5;2.3,1.0;3.0,2.5;3.1,3.2"),
    "out_and_back": _probe("square_ccw", "2 m out, a U-turn on 0.4 m, 2 m back, 0.8 m/s",
                           waypoints="1.0,2.0;3.0,2.0;3.0,2.4;1.0,2.4", r_turn=0.15),
    "circle_r13_fast": _probe("circle_r15_ccw", "1.3 m circle at 1.2 m/s", R=1.3, v_walk=1.2),
    "circle_r14_cw_slow": _probe("circle_r15_cw", "1.4 m clockwise circle at 0.6 m/s", R=1.4, v_walk=0.6),
    "circle_r17_v15": _probe("circle_r15_ccw", "1.7 m circle at 1.5 m/s", R=1.7, v_walk=1.5),
    "figure_eight_mirror": _probe("figure_eight", "the figure-eight turning right first", direction=-1),
}


def is_probe(name: str) -> bool:
    """True for a probe of :data:`PROBES` and for a random walk (``random_<seed>``, :mod:`.random_walks`)."""
    from .random_walks import seed_of

    return name in PROBES or seed_of(name) is not None


def walk_entry(name: str) -> dict:
    """The entry of a battery walk (:data:`cosim.model.walks.WALKS`), of a probe (:data:`PROBES`) or of a random
    walk (``random_<seed>``, drawn from its seed: :func:`cosim.model.random_walks.entry`)."""
    if name in WALKS:
        return WALKS[name]
    if name in PROBES:
        return PROBES[name]
    from .random_walks import entry

    return entry(name)


def order_key(name: str) -> tuple:
    """Where a walk's rows go in a table: the battery's walks, then the probes, in their order; then random
    walks by seed, each at its drawn speed first, then by speed."""
    from .random_walks import seed_of, speed_of

    names = list(WALKS) + list(PROBES)
    if name in names:
        return (0, names.index(name))
    seed = seed_of(name)
    if seed is None:
        return (2, 0)
    v = speed_of(name)
    return (1, seed, -1.0 if v is None else v)


def archive_walk(name: str) -> str:
    """The battery walk whose archive ``walk_<name>.ssp`` a walk or probe runs on."""
    return walk_entry(name).get("base", name)


def overrides(name: str) -> List[str]:
    """The ``UserModel.<name>=<value>`` overrides that make a probe of its battery walk (none for a walk)."""
    return [f"UserModel.{k}={v}" for k, v in walk_entry(name).get("changed", {}).items()]


def stop_time(name: str) -> float:
    """Stop time of a walk or probe: when the user has arrived plus 2 s, rounded up to 1 s (a battery walk's
    from its scenario, which has it already; a probe's from its changed walk)."""
    if name in WALKS:
        from .scenarios import SCENARIOS

        return float(SCENARIOS[f"walk_{name}"]["stop_time"])
    return stop_time_of(walk_entry(name)["user"])
