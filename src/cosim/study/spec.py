"""The study file: its TOML schema, checked into a :class:`Study`."""
from __future__ import annotations

import hashlib
import json
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Mapping, Optional

from ..errors import CosimError
from .params import coerce, parameter_table

#: metric parts of :func:`cosim.engine.metrics.compute`
PARTS = ("all", "after_startup")
DEFAULT_METRICS = ("after_startup.margin_m", "after_startup.time_near_workspace_limit_s",
                   "after_startup.min_user_clearance_m", "all.margin_m", "all.min_user_clearance_m",
                   # what the hard stops cannot hide (cosim.engine.metrics)
                   "all.time_at_inner_stop_s", "all.time_at_outer_stop_s", "all.time_near_workspace_limit_s",
                   "all.time_demand_outside_annulus_s", "all.worst_demand_outside_annulus_m",
                   "all.time_held_back_s", "all.max_e_hand_m", "all.time_ppu_on_box_limit_s",
                   "all.time_user_contact_s", "all.max_ppu_speed_m_s", "all.max_ppu_accel_m_s2")
#: seed parameter -> offset added to the run's seed (seed 1 reproduces the packed scenarios: user 1, plant 2)
DEFAULT_SEED_PARAMETERS = {"UserModel.seed": 0, "Plant.seed": 1}
JOURNAL = "journal.jsonl"
_STUDY_KEYS = {"name", "ssp", "scenario", "backend", "algorithm", "stop_time", "step_size", "seeds",
               "seed_parameters", "startup_distance", "metrics", "keep_csv", "description"}
_TOP_KEYS = {"study", "fixed", "grid", "zip", "random", "link", "plot", "recommend"}



@dataclass
class Study:
    """A parsed study file (see :func:`load_study`)."""

    name: str
    path: Optional[Path]
    ssp: Path
    scenario: Optional[str]
    backend: str = "direct"
    algorithm: str = "jacobi"
    stop_time: Optional[float] = None
    step_size: Optional[float] = None
    seeds: List[int] = field(default_factory=lambda: [1])
    seed_parameters: Dict[str, int] = field(default_factory=lambda: dict(DEFAULT_SEED_PARAMETERS))
    startup_distance: float = 2.0
    metrics: List[str] = field(default_factory=lambda: list(DEFAULT_METRICS))
    keep_csv: bool = False
    fixed: Dict[str, object] = field(default_factory=dict)
    grid: Dict[str, list] = field(default_factory=dict)
    zips: List[Dict[str, list]] = field(default_factory=list)
    random: Optional[dict] = None
    link: Dict[str, str] = field(default_factory=dict)
    plots: List[dict] = field(default_factory=list)
    recommend: dict = field(default_factory=dict)
    description: str = ""

    @property
    def varied(self) -> List[str]:
        """Parameters that vary between runs, in study-file order (links last)."""
        names = list(self.grid)
        for z in self.zips:
            names += [n for n in z if n not in names]
        if self.random:
            names += [n for n in self.random["params"] if n not in names]
        varied = set(names)
        names += [t for t, s in self.link.items() if s in varied and t not in names]
        return names

    def config(self) -> dict:
        """Everything besides the varied parameters and the seed that decides a run's result."""
        return {"ssp_sha256": _sha256_file(self.ssp), "scenario": self.scenario, "algorithm": self.algorithm,
                "stop_time": self.stop_time, "step_size": self.step_size, "fixed": self.fixed,
                "seed_parameters": self.seed_parameters, "link": self.link,
                "startup_distance": self.startup_distance}

    def config_hash(self) -> str:
        return hashlib.sha256(_canonical(self.config()).encode()).hexdigest()[:16]


def _canonical(obj) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def _sha256_file(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def load_study(path, ssp=None) -> Study:
    """Read and check a study file.

    Parameters
    ----------
    path : path-like
        The TOML file.
    ssp : path-like, optional
        Use this archive instead of the file's ``study.ssp``.

    Returns
    -------
    Study

    Raises
    ------
    CosimError
        On an unknown key or parameter, a wrong type, an empty axis, zipped lists of unequal
        length, an unknown distribution or a missing ``.ssp``.
    """
    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise CosimError(f"{path}: no such study file") from None
    except tomllib.TOMLDecodeError as err:
        raise CosimError(f"{path}: not valid TOML: {err}") from None
    return study_from_dict(doc, path, ssp=ssp)


def study_from_dict(doc: Mapping, path: Optional[Path] = None, ssp=None) -> Study:
    """:func:`load_study` on an already parsed document (``path`` only for messages and relative paths)."""
    label = str(path) if path else "study"
    unknown = set(doc) - _TOP_KEYS
    if unknown:
        raise CosimError(f"{label}: unknown section(s) {', '.join(sorted(unknown))}; "
                         f"known: {', '.join(sorted(_TOP_KEYS))}")
    st = dict(doc.get("study", {}))
    bad = set(st) - _STUDY_KEYS
    if bad:
        raise CosimError(f"{label}: [study] has unknown key(s) {', '.join(sorted(bad))}")
    base = path.parent if path else Path.cwd()
    ssp_path = Path(ssp) if ssp else (Path(st["ssp"]) if "ssp" in st else None)
    if ssp_path is None:
        raise CosimError(f"{label}: [study] ssp is missing")
    if not ssp_path.is_absolute() and not ssp:
        ssp_path = base / ssp_path
    if not ssp_path.is_file():
        raise CosimError(f"{label}: {ssp_path} is missing (run 'make ssp' first?)")
    from ..model.scenarios import SCENARIOS

    scenario = st.get("scenario", ssp_path.stem if ssp_path.stem in SCENARIOS else None)
    if scenario is not None and scenario not in SCENARIOS:
        raise CosimError(f"{label}: unknown scenario {scenario!r}; known: {', '.join(SCENARIOS)}")
    table = parameter_table()

    def param(name: str, where: str) -> str:
        if name not in table:
            raise CosimError(f"{label}: [{where}] {name!r} is not a Component.parameter of the system")
        if table[name][0] != "parameter":
            raise CosimError(f"{label}: [{where}] {name!r} is an {table[name][0]}, not a parameter")
        return table[name][1]

    def values(name: str, vals, where: str, unique: bool = True) -> list:
        type_ = param(name, where)
        if not isinstance(vals, list) or not vals:
            raise CosimError(f"{label}: [{where}] {name}: expected a non-empty list of values")
        out = [coerce(name, v, type_) for v in vals]
        if unique and len(set(map(repr, out))) != len(out):
            raise CosimError(f"{label}: [{where}] {name}: repeated value")
        return out

    seeds = st.get("seeds", 1)
    if isinstance(seeds, int) and not isinstance(seeds, bool):
        if seeds < 1:
            raise CosimError(f"{label}: seeds = {seeds}: need at least 1")
        seeds = list(range(1, seeds + 1))
    elif not (isinstance(seeds, list) and seeds and all(isinstance(s, int) and not isinstance(s, bool)
                                                         for s in seeds)) or len(set(seeds)) != len(seeds):
        raise CosimError(f"{label}: seeds must be a count or a list of distinct integers")
    seed_params = dict(st.get("seed_parameters", DEFAULT_SEED_PARAMETERS))
    for n, off in seed_params.items():
        if param(n, "study.seed_parameters") != "Integer" or not isinstance(off, int):
            raise CosimError(f"{label}: seed_parameters: {n} must be an Integer parameter with an integer offset")
    metrics = list(st.get("metrics", DEFAULT_METRICS))
    for m in metrics:
        if m.partition(".")[0] not in PARTS or not m.partition(".")[2]:
            raise CosimError(f"{label}: metric {m!r}: expected all.<key> or after_startup.<key>")
        from ..engine.metrics import METRICS

        known = [f.__name__ for f in METRICS] + ["duration_s"]
        if m.partition(".")[2] not in known:
            raise CosimError(f"{label}: metric {m!r}: no metric {m.partition('.')[2]!r}; metrics: {', '.join(known)}")
    backend = st.get("backend", "direct")
    if backend not in ("direct", "fmu"):
        raise CosimError(f"{label}: backend {backend!r}: use 'direct' or 'fmu'")
    algorithm = st.get("algorithm", "jacobi")
    if algorithm not in ("jacobi", "gauss-seidel"):
        raise CosimError(f"{label}: algorithm {algorithm!r}: use 'jacobi' or 'gauss-seidel'")

    fixed = {n: coerce(n, v, param(n, "fixed")) for n, v in doc.get("fixed", {}).items()}
    grid = {n: values(n, v, "grid") for n, v in doc.get("grid", {}).items()}
    zips = []
    zdoc = doc.get("zip", [])
    for i, z in enumerate([zdoc] if isinstance(zdoc, dict) else zdoc):
        z = {n: values(n, v, f"zip {i}", unique=False) for n, v in z.items()}
        if len({len(v) for v in z.values()}) > 1:
            raise CosimError(f"{label}: [[zip]] {i}: the lists must have equal lengths")
        rows = list(zip(*(map(repr, v) for v in z.values())))
        if len(set(rows)) != len(rows):
            raise CosimError(f"{label}: [[zip]] {i}: repeated combination")
        if z:
            zips.append(z)
    random = None
    if "random" in doc:
        r = dict(doc["random"])
        n, rseed = r.pop("n", None), r.pop("seed", None)
        if not isinstance(n, int) or n < 1 or not isinstance(rseed, int):
            raise CosimError(f"{label}: [random] needs n (samples, >= 1) and seed (an integer)")
        specs = {}
        for name, spec in r.items():
            specs[name] = _check_distribution(label, name, spec, param(name, "random"))
        random = {"n": n, "seed": rseed, "params": specs}
    link = dict(doc.get("link", {}))
    for target, source in link.items():
        if param(target, "link") != param(source, "link"):
            raise CosimError(f"{label}: [link] {target} = {source}: different types")
    names = list(grid) + [n for z in zips for n in z] + (list(random["params"]) if random else [])
    dup = {n for n in names if names.count(n) > 1} | (set(names) & set(fixed)) | (set(link) & set(names)) \
        | (set(link) & set(fixed)) | (set(seed_params) & (set(names) | set(fixed) | set(link)))
    if dup:
        raise CosimError(f"{label}: parameter(s) {', '.join(sorted(dup))} set in more than one place")
    plots = list(doc.get("plot", []))
    for p in plots:
        if p.get("kind") not in ("lines", "heatmap"):
            raise CosimError(f"{label}: [[plot]] kind must be 'lines' or 'heatmap'")
    rec = dict(doc.get("recommend", {}))
    for n in rec.get("tune", []):
        param(n, "recommend.tune")
    return Study(name=st.get("name", path.stem if path else "study"), path=path, ssp=ssp_path.resolve(),
                 scenario=scenario, backend=backend, algorithm=algorithm,
                 stop_time=_time(label, st, "stop_time"), step_size=_time(label, st, "step_size"),
                 seeds=seeds, seed_parameters=seed_params,
                 startup_distance=_time(label, st, "startup_distance", 2.0, zero=True), metrics=metrics,
                 keep_csv=bool(st.get("keep_csv", False)), fixed=fixed, grid=grid, zips=zips, random=random,
                 link=link, plots=plots, recommend=rec, description=st.get("description", ""))


def _time(label: str, st: dict, key: str, default=None, zero: bool = False):
    """A finite number > 0 (>= 0 with ``zero``) of the [study] table (or ``default`` when absent)."""
    import math

    v = st.get(key)
    if v is None:
        return default
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise CosimError(f"{label}: [study] {key} = {v!r} is not a number")
    if not (math.isfinite(v) and (v >= 0 if zero else v > 0)):
        raise CosimError(f"{label}: [study] {key} = {v!r} must be a finite number {'>=' if zero else '>'} 0")
    return float(v)


_DISTRIBUTIONS = {"uniform": ("low", "high"), "loguniform": ("low", "high"), "normal": ("mean", "sd"),
                  "randint": ("low", "high"), "choice": ("values",)}


def _check_distribution(label, name, spec, type_) -> dict:
    if not isinstance(spec, dict) or spec.get("dist") not in _DISTRIBUTIONS:
        raise CosimError(f"{label}: [random] {name}: expected {{dist = one of {', '.join(_DISTRIBUTIONS)}, ...}}")
    need = _DISTRIBUTIONS[spec["dist"]]
    if set(spec) != {"dist", *need}:
        raise CosimError(f"{label}: [random] {name}: {spec['dist']} takes exactly {', '.join(need)}")
    if spec["dist"] == "choice":
        if not isinstance(spec["values"], list) or not spec["values"]:
            raise CosimError(f"{label}: [random] {name}: choice needs a non-empty list of values")
        return {"dist": "choice", "values": [coerce(name, v, type_) for v in spec["values"]]}
    if spec["dist"] in ("uniform", "loguniform", "normal") and type_ != "Real":
        raise CosimError(f"{label}: [random] {name}: {spec['dist']} needs a Real parameter")
    if spec["dist"] == "randint" and type_ != "Integer":
        raise CosimError(f"{label}: [random] {name}: randint needs an Integer parameter")
    a, b = (float(spec[k]) for k in need)
    if spec["dist"] in ("uniform", "loguniform", "randint") and not a <= b:
        raise CosimError(f"{label}: [random] {name}: low must not exceed high")
    if spec["dist"] == "loguniform" and not a > 0:
        raise CosimError(f"{label}: [random] {name}: loguniform needs low > 0")
    if spec["dist"] == "normal" and not b >= 0:
        raise CosimError(f"{label}: [random] {name}: sd must be >= 0")
    return dict(spec)


