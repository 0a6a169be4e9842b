"""A study's runs: the points of its grid, zips and random samples x seeds, and each run's parameters."""
from __future__ import annotations

import hashlib
import itertools
import math
from typing import Dict, List, Mapping

from .params import format_override, parameter_table
from .spec import Study, _canonical


def _sample(random: dict) -> List[dict]:
    """``n`` random points, reproducible from the seed (parameters drawn in sorted-name order)."""
    import numpy as np

    rng = np.random.default_rng(random["seed"])
    names = sorted(random["params"])
    points = []
    for _ in range(random["n"]):
        p = {}
        for name in names:
            s = random["params"][name]
            d = s["dist"]
            if d == "uniform":
                v = float(rng.uniform(s["low"], s["high"]))
            elif d == "loguniform":
                v = float(math.exp(rng.uniform(math.log(s["low"]), math.log(s["high"]))))
            elif d == "normal":
                v = float(rng.normal(s["mean"], s["sd"]))
            elif d == "randint":
                v = int(rng.integers(int(s["low"]), int(s["high"]), endpoint=True))
            else:
                v = s["values"][int(rng.integers(len(s["values"])))]
            p[name] = v
        points.append(p)
    return points


def run_id(point: Mapping[str, object], seed: int) -> str:
    """The id of a run: a hash of its varied parameters and seed (independent of their order)."""
    return hashlib.sha256(_canonical({"p": dict(point), "seed": int(seed)}).encode()).hexdigest()[:16]


def expand(study: Study) -> List[dict]:
    """The runs of a study: ``{"run_id", "point", "seed"}`` for every point x seed.

    The points are the product of every ``[grid]`` axis, every ``[[zip]]`` group (its lists
    taken together) and the ``[random]`` samples; ``[link]`` targets copy their source.
    """
    axes: List[List[dict]] = [[{name: v} for v in vals] for name, vals in study.grid.items()]
    for z in study.zips:
        names = list(z)
        axes.append([dict(zip(names, vals)) for vals in zip(*(z[n] for n in names))])
    if study.random:
        axes.append(_sample(study.random))
    runs, seen = [], set()
    for combo in itertools.product(*axes):
        point: Dict[str, object] = {}
        for part in combo:
            point.update(part)
        for target, source in study.link.items():
            if source in point:
                point[target] = point[source]
        for seed in study.seeds:
            rid = run_id(point, seed)
            if rid in seen:
                continue
            seen.add(rid)
            runs.append({"run_id": rid, "point": point, "seed": seed})
    return runs


def run_parameters(study: Study, point: Mapping[str, object], seed: int) -> Dict[str, object]:
    """Every parameter a run sets, by ``Component.parameter``, consistent across components.

    The study's fixed values, the point, links and seeds are merged and, when the study has a
    scenario, passed to :func:`cosim.model.scenarios.consistent_parameters`, which recomputes the
    start positions (and the Motion Compression circle) from them.
    """
    merged: Dict[str, object] = dict(study.fixed)
    merged.update(point)
    for target, source in study.link.items():
        if source in merged:
            merged[target] = merged[source]
    for name, offset in study.seed_parameters.items():
        merged[name] = int(seed) + int(offset)
    if study.scenario is None:
        return merged
    from ..model.scenarios import consistent_parameters

    return consistent_parameters(study.scenario, merged)


def run_overrides(study: Study, point: Mapping[str, object], seed: int) -> List[str]:
    """:func:`run_parameters` as ``Component.name=value`` overrides for :func:`cosim.engine.master.simulate`."""
    types = parameter_table()
    return [format_override(n, v, types[n][1]) for n, v in run_parameters(study, point, seed).items()]


