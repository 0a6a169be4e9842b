"""Parameter studies: how well the prepositioner does across user motions, locally or on Dask.

A study file (TOML, see ``docs/studies.md`` and ``studies/*.toml``) names an
``.ssp``, the parameters that vary (a grid, zipped lists and random samples),
the seeds per point, the metrics to keep and the experiment.  :func:`run_study`
expands it into runs, each identified by a run id derived from its varied
parameters and seed, and executes them

* in worker processes on this machine (``workers=N``; pythonfmu embeds one
  interpreter per process, so runs never share a process), or
* on a Dask distributed cluster (``scheduler="tcp://host:8786"`` or a
  ``distributed.Client``); the ``.ssp`` is shipped to the workers, which need
  this project installed.

Every finished run is appended to ``<out>/journal.jsonl`` (one JSON line,
flushed and synced) by the coordinating process, and the results table
(``results.parquet`` and ``results.csv``, one row per run, sorted by run id)
is rebuilt from the journal.  A study started again skips the runs already in
the journal, so an interrupted study loses no finished run and repeats none.
A run that fails (a refused parameter, a path that leaves the floor) is
recorded with its error and the study goes on.

:func:`recommend` turns a finished study into parameter recommendations per
class of user motion (bands of path curvature and walking speed): the tuned
values that maximise the worst-case margin to the workspace limits while
keeping the user clearance positive, as a table and as ``.ssv`` parameter sets.
"""
from __future__ import annotations

import argparse
import hashlib
import itertools
import json
import math
import os
import signal
import socket
import sys
import tempfile
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, Iterable, Iterator, List, Mapping, Optional, Sequence, Tuple

from .errors import CosimError

#: metric parts of :func:`cosim.metrics.compute`
PARTS = ("all", "after_startup")
DEFAULT_METRICS = ("after_startup.margin_m", "after_startup.time_near_workspace_limit_s",
                   "after_startup.min_user_clearance_m", "all.margin_m", "all.min_user_clearance_m",
                   # what the hard stops cannot hide (cosim.metrics)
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


# ----------------------------------------------------------------------------------------------- parameters
def parameter_table() -> Dict[str, Tuple[str, str]]:
    """``"Component.name"`` -> (causality, FMI type) of every signal of every component."""
    from . import system

    out = {}
    for inst in system.COMPONENTS:
        for s in system.component_class(inst).SIGNALS:
            out[f"{inst}.{s.name}"] = (s.causality, s.type)
    return out


def _coerce(name: str, value, type_: str):
    """A TOML value as the parameter's FMI type (1 and 1.0 become the same Real)."""
    try:
        if type_ == "Real":
            if isinstance(value, bool):
                raise ValueError
            v = float(value)
            if not math.isfinite(v):
                raise ValueError
            return v
        if type_ == "Integer":
            if isinstance(value, bool) or (isinstance(value, float) and not value.is_integer()):
                raise ValueError
            return int(value)
        if type_ == "Boolean":
            if isinstance(value, bool):
                return value
            if isinstance(value, int) and value in (0, 1):
                return bool(value)
            raise ValueError
        return str(value)
    except (TypeError, ValueError):
        raise CosimError(f"{name}: {value!r} is not a valid {type_}") from None


def format_override(name: str, value, type_: Optional[str] = None) -> str:
    """``Component.name=value`` with the value written exactly (``repr`` of a float)."""
    if type_ is None:
        type_ = parameter_table()[name][1]
    if type_ == "Real":
        text = repr(float(value))
    elif type_ == "Integer":
        text = str(int(value))
    elif type_ == "Boolean":
        text = "true" if value else "false"
    else:
        text = str(value)
    return f"{name}={text}"


# ----------------------------------------------------------------------------------------------- the study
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
    from .scenarios import SCENARIOS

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
        out = [_coerce(name, v, type_) for v in vals]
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
        from .metrics import METRICS

        known = [f.__name__ for f in METRICS] + ["duration_s"]
        if m.partition(".")[2] not in known:
            raise CosimError(f"{label}: metric {m!r}: no metric {m.partition('.')[2]!r}; metrics: {', '.join(known)}")
    backend = st.get("backend", "direct")
    if backend not in ("direct", "fmu"):
        raise CosimError(f"{label}: backend {backend!r}: use 'direct' or 'fmu'")
    algorithm = st.get("algorithm", "jacobi")
    if algorithm not in ("jacobi", "gauss-seidel"):
        raise CosimError(f"{label}: algorithm {algorithm!r}: use 'jacobi' or 'gauss-seidel'")

    fixed = {n: _coerce(n, v, param(n, "fixed")) for n, v in doc.get("fixed", {}).items()}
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
                 stop_time=None if st.get("stop_time") is None else float(st["stop_time"]),
                 step_size=None if st.get("step_size") is None else float(st["step_size"]),
                 seeds=seeds, seed_parameters=seed_params,
                 startup_distance=float(st.get("startup_distance", 2.0)), metrics=metrics,
                 keep_csv=bool(st.get("keep_csv", False)), fixed=fixed, grid=grid, zips=zips, random=random,
                 link=link, plots=plots, recommend=rec, description=st.get("description", ""))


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
        return {"dist": "choice", "values": [_coerce(name, v, type_) for v in spec["values"]]}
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
    scenario, passed to :func:`cosim.scenarios.consistent_parameters`, which recomputes the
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
    from .scenarios import consistent_parameters

    return consistent_parameters(study.scenario, merged)


def run_overrides(study: Study, point: Mapping[str, object], seed: int) -> List[str]:
    """:func:`run_parameters` as ``Component.name=value`` overrides for :func:`cosim.master.simulate`."""
    types = parameter_table()
    return [format_override(n, v, types[n][1]) for n, v in run_parameters(study, point, seed).items()]


# ----------------------------------------------------------------------------------------------- one run
def _task(study: Study, run: dict, csv_dir: Optional[Path]) -> dict:
    """What a worker needs for one run (plain data, picklable)."""
    return {"run_id": run["run_id"], "point": run["point"], "seed": run["seed"],
            "config_hash": study.config_hash(), "scenario": study.scenario, "fixed": study.fixed,
            "link": study.link, "seed_parameters": study.seed_parameters, "backend": study.backend,
            "algorithm": study.algorithm, "stop_time": study.stop_time, "step_size": study.step_size,
            "startup_distance": study.startup_distance, "csv_dir": str(csv_dir) if csv_dir else None}


def _materialise(ssp) -> Path:
    """An .ssp path from a path or from shipped bytes (cached per content in the temp folder)."""
    if isinstance(ssp, (str, os.PathLike)):
        return Path(ssp)
    data = ssp["data"]
    sha = hashlib.sha256(data).hexdigest()
    folder = Path(tempfile.gettempdir()) / "hmi_study_ssp" / sha[:16]
    target = folder / ssp["name"]
    if not target.is_file():
        folder.mkdir(parents=True, exist_ok=True)
        tmp = folder / f".{ssp['name']}.{os.getpid()}.tmp"
        tmp.write_bytes(data)
        os.replace(tmp, target)
    return target


def execute_run(task: dict, ssp) -> dict:
    """Run one point of a study and return its journal record; never raises for a failed run.

    Parameters
    ----------
    task : dict
        From :func:`_task`.
    ssp : path-like or dict
        The archive, or ``{"name": file name, "data": bytes}`` shipped to a cluster worker.

    Returns
    -------
    dict
        ``run_id, point, seed, config_hash, status ("ok" | "error"), error, error_kind, metrics
        ({"all": ..., "after_startup": ...} or None), steps, wall_time_s, backend, host, pid``.
    """
    from . import master, metrics

    t0 = time.perf_counter()
    rec = {k: task[k] for k in ("run_id", "point", "seed", "config_hash", "backend")}
    rec.update(status="ok", error=None, error_kind=None, metrics=None, steps=None)
    try:
        study = Study(name="", path=None, ssp=Path("."), scenario=task["scenario"], fixed=task["fixed"],
                      link=task["link"], seed_parameters=task["seed_parameters"])
        overrides = run_overrides(study, task["point"], task["seed"])
        path = _materialise(ssp)
        with tempfile.TemporaryDirectory(prefix="hmi_study_") as tmp:
            csv = Path(task["csv_dir"]) / f"{task['run_id']}.csv" if task["csv_dir"] else Path(tmp) / "run.csv"
            res = master.simulate(path, csv, backend=task["backend"], algorithm=task["algorithm"],
                                  stop_time=task["stop_time"], step_size=task["step_size"], overrides=overrides,
                                  workdir=tmp)
            m = metrics.from_csv(csv, startup_distance=task["startup_distance"])
        rec["metrics"] = {p: m[p] for p in PARTS}
        rec["steps"] = res.steps
    except Exception as err:  # recorded, the study goes on
        rec.update(status="error", error=f"{type(err).__name__}: {err}", error_kind="run")
    rec["wall_time_s"] = time.perf_counter() - t0
    rec["host"], rec["pid"] = socket.gethostname(), os.getpid()
    return rec


def _worker_init() -> None:
    """Pool worker start: leave Ctrl-C to the coordinating process; import the heavy modules once."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _warm()


def _warm(*_) -> int:
    from . import master, metrics, system  # noqa: F401

    for inst in system.COMPONENTS:
        system.component_class(inst)
    return os.getpid()


# ----------------------------------------------------------------------------------------------- executors
class _Serial:
    """In this process, one run after the other (``workers=0``)."""

    def __init__(self):
        self.workers = 1

    def run(self, tasks, ssp) -> Iterator[dict]:
        for task in tasks:
            yield execute_run(task, ssp)

    def warm(self):
        _warm()

    def close(self, cancel=False):
        pass


class _Pool:
    """Worker processes on this machine (spawned: no state inherited from the parent)."""

    def __init__(self, workers: int):
        self.workers = workers
        self.pool = None

    def _start(self):
        from concurrent.futures import ProcessPoolExecutor
        import multiprocessing

        self.pool = ProcessPoolExecutor(self.workers, mp_context=multiprocessing.get_context("spawn"),
                                        initializer=_worker_init)

    def warm(self):
        if self.pool is None:
            self._start()
        list(self.pool.map(_warm, range(self.workers)))

    def run(self, tasks, ssp) -> Iterator[dict]:
        from concurrent.futures import as_completed
        from concurrent.futures.process import BrokenProcessPool

        pending = list(tasks)
        tries: Dict[str, int] = {}
        while pending:
            if self.pool is None:
                self._start()
            futures = {self.pool.submit(execute_run, t, str(ssp)): t for t in pending}
            pending = []
            broken = False
            for fut in as_completed(futures):
                task = futures[fut]
                try:
                    yield fut.result()
                except BrokenProcessPool as err:
                    broken = True
                    tries[task["run_id"]] = tries.get(task["run_id"], 0) + 1
                    if tries[task["run_id"]] <= 1:
                        pending.append(task)        # an innocent bystander, most likely: once more
                    else:
                        yield _lost(task, f"worker process died: {err}")
            if broken:
                self.close()

    def close(self, cancel=False):
        if self.pool is None:
            return
        if cancel:
            procs = list((getattr(self.pool, "_processes", None) or {}).values())
            self.pool.shutdown(wait=False, cancel_futures=True)
            for p in procs:                      # our own workers, by their process object
                if p.is_alive():
                    p.terminate()
            for p in procs:
                p.join(5)
        else:
            self.pool.shutdown(wait=True)
        self.pool = None


class _Dask:
    """A Dask distributed cluster; the .ssp is scattered to every worker once."""

    def __init__(self, scheduler):
        from distributed import Client

        if isinstance(scheduler, Client):
            self.client, self.own = scheduler, False
        else:
            try:
                self.client, self.own = Client(scheduler, timeout="30s"), True
            except (OSError, TimeoutError) as err:
                raise CosimError(f"cannot reach the Dask scheduler {scheduler!r}: {err}") from None
        self.futures = []
        self.workers = max(1, len(self.client.scheduler_info().get("workers", {})))

    def warm(self):
        self.client.run(_warm)

    def run(self, tasks, ssp) -> Iterator[dict]:
        from distributed import as_completed

        ssp = Path(ssp)
        payload = self.client.scatter({"name": ssp.name, "data": ssp.read_bytes()}, broadcast=True, hash=False)
        by_key = {}
        for t in tasks:
            f = self.client.submit(execute_run, t, payload, key=f"hmi-run-{t['run_id']}-{os.urandom(4).hex()}",
                                   pure=False, retries=1)
            by_key[f.key] = t
            self.futures.append(f)
        for fut in as_completed(self.futures):
            task = by_key[fut.key]
            try:
                yield fut.result()
            except Exception as err:  # KilledWorker, lost connection: not the run's own failure
                yield _lost(task, f"{type(err).__name__}: {err}")
            fut.release()
        self.futures = []

    def close(self, cancel=False):
        if cancel and self.futures:
            self.client.cancel(self.futures)
        self.futures = []
        if self.own:
            self.client.close()


def _lost(task: dict, error: str) -> dict:
    rec = {k: task[k] for k in ("run_id", "point", "seed", "config_hash", "backend")}
    rec.update(status="error", error=error, error_kind="worker", metrics=None, steps=None, wall_time_s=None,
               host=None, pid=None)
    return rec


def _executor(workers: Optional[int], scheduler):
    if scheduler is not None:
        return _Dask(scheduler)
    if workers is None:
        workers = os.cpu_count() or 1
    if workers < 0:
        raise CosimError(f"--workers {workers}: must be >= 0")
    return _Serial() if workers == 0 else _Pool(workers)


# ----------------------------------------------------------------------------------------------- journal
def read_journal(path) -> List[dict]:
    """The records of a journal; a torn last line (a run killed while writing) is skipped."""
    path = Path(path)
    if not path.is_file():
        return []
    out = []
    for line in path.read_text().splitlines():
        line = line.strip()
        if not line:
            continue
        try:
            rec = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(rec, dict) and "run_id" in rec:
            out.append(rec)
    return out


def _finished(records: Iterable[dict], config_hash: str) -> Dict[str, dict]:
    """run id -> its record, for runs that need not run again (ok, or failed by themselves)."""
    done = {}
    for r in records:
        if r.get("config_hash") == config_hash and (r["status"] == "ok" or r.get("error_kind") == "run"):
            done[r["run_id"]] = r
    return done


class _Journal:
    def __init__(self, path: Path):
        self.path = path
        path.parent.mkdir(parents=True, exist_ok=True)
        if path.is_file() and path.stat().st_size:
            with open(path, "rb") as f:
                f.seek(-1, os.SEEK_END)
                torn = f.read(1) != b"\n"
        else:
            torn = False
        self.f = open(path, "a", encoding="utf-8")
        if torn:
            self.f.write("\n")

    def append(self, rec: dict) -> None:
        self.f.write(json.dumps(rec, sort_keys=True, allow_nan=True) + "\n")
        self.f.flush()
        os.fsync(self.f.fileno())

    def close(self):
        self.f.close()


# ----------------------------------------------------------------------------------------------- run a study
@dataclass
class StudyRun:
    """What :func:`run_study` did."""

    study: Study
    out_dir: Path
    rows: List[dict]
    columns: List[str]
    total: int
    executed: int
    skipped: int
    failed: int
    elapsed_s: float
    parquet: Path
    csv: Path
    plots: List[Path]


def run_study(study_file, out_dir, workers: Optional[int] = None, scheduler=None, backend: Optional[str] = None,
              limit: Optional[int] = None, restart: bool = False, progress: bool = True, plots: bool = True,
              ssp=None, _executor_obj=None) -> StudyRun:
    """Run (or resume) a study and write its results table and plots.

    Parameters
    ----------
    study_file : path-like or Study
        The TOML study file (or a loaded :class:`Study`).
    out_dir : path-like
        Results folder: ``journal.jsonl``, ``results.parquet``, ``results.csv``, ``plots/``.
    workers : int, optional
        Local worker processes (default: all cores; 0 = in this process).  Ignored with ``scheduler``.
    scheduler : str or distributed.Client, optional
        Run on this Dask cluster instead (``"tcp://host:8786"``).
    backend : {"direct", "fmu"}, optional
        Override the study's backend (the results are the same bit for bit).
    limit : int, optional
        Execute at most this many of the runs not yet finished (a partial study).
    restart : bool
        Move an existing journal aside (``journal.jsonl.<n>``) and start afresh.
    progress : bool
        Show a progress bar (tqdm) on stderr.
    plots : bool
        Write the summary plots of the study's ``[[plot]]`` sections.
    ssp : path-like, optional
        Use this archive instead of the study's.

    Returns
    -------
    StudyRun

    Raises
    ------
    CosimError
        A bad study file, or an output folder holding a journal of a different configuration
        (another ``.ssp``, experiment, fixed values...): use another folder or ``restart``.
    """
    study = study_file if isinstance(study_file, Study) else load_study(study_file, ssp=ssp)
    if backend:
        if backend not in ("direct", "fmu"):
            raise CosimError(f"backend {backend!r}: use 'direct' or 'fmu'")
        study.backend = backend
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    jpath = out_dir / JOURNAL
    chash = study.config_hash()
    if restart and jpath.exists():
        n = 1
        while (out_dir / f"{JOURNAL}.{n}").exists():
            n += 1
        jpath.rename(out_dir / f"{JOURNAL}.{n}")
    records = read_journal(jpath)
    other = {r.get("config_hash") for r in records} - {chash}
    if other:
        raise CosimError(f"{jpath} holds runs of a different study configuration (.ssp, experiment, fixed, "
                         f"seed or link settings changed); use another --out or --restart")
    (out_dir / "study.json").write_text(json.dumps({"name": study.name, "config_hash": chash,
                                                    "config": study.config(), "varied": study.varied,
                                                    "study_file": str(study.path) if study.path else None},
                                                   indent=2, sort_keys=True) + "\n")
    runs = expand(study)
    done = _finished(records, chash)
    todo = [r for r in runs if r["run_id"] not in done]
    if limit is not None:
        todo = todo[:max(0, int(limit))]
    csv_dir = out_dir / "runs" if study.keep_csv else None
    if csv_dir:
        csv_dir.mkdir(exist_ok=True)
    tasks = [_task(study, r, csv_dir) for r in todo]
    executed = failed = 0
    t0 = time.perf_counter()
    if tasks:
        ex = _executor_obj or _executor(workers, scheduler)
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=len(runs), initial=len(runs) - len(todo), unit="run", file=sys.stderr,
                       desc=study.name, dynamic_ncols=True)
        journal = _Journal(jpath)
        t0 = time.perf_counter()
        ok = False
        try:
            for rec in ex.run(tasks, study.ssp):
                journal.append(rec)
                executed += 1
                failed += rec["status"] != "ok"
                if bar:
                    bar.update(1)
                    bar.set_postfix(failed=failed, refresh=False)
            ok = True
        finally:
            elapsed = time.perf_counter() - t0
            journal.close()
            if bar:
                bar.close()
            if _executor_obj is None:
                ex.close(cancel=not ok)
    else:
        elapsed = 0.0
    rows, columns = build_table(study, read_journal(jpath))
    pq, csv = write_table(rows, columns, study, out_dir)
    figs = write_plots(study, rows, out_dir / "plots") if plots and study.plots else []
    return StudyRun(study, out_dir, rows, columns, len(runs), executed, len(runs) - len(todo), failed, elapsed,
                    pq, csv, figs)


# ----------------------------------------------------------------------------------------------- the table
def build_table(study: Study, records: Iterable[dict]) -> Tuple[List[dict], List[str]]:
    """One row per run of the study found in the journal, sorted by run id.

    Columns: ``run_id``, every varied parameter, ``seed``, each kept metric (``part.key``),
    ``wall_time_s``, ``error`` (empty when the run succeeded).
    """
    chash = study.config_hash()
    wanted = {r["run_id"]: r for r in expand(study)}
    best: Dict[str, dict] = {}
    for r in records:
        if r.get("config_hash") != chash or r["run_id"] not in wanted:
            continue
        old = best.get(r["run_id"])
        final = r["status"] == "ok" or r.get("error_kind") == "run"
        if old is None or final or not (old["status"] == "ok" or old.get("error_kind") == "run"):
            best[r["run_id"]] = r
    columns = ["run_id", *study.varied, "seed", *study.metrics, "wall_time_s", "error"]
    rows = []
    for rid in sorted(best):
        r = best[rid]
        row = {"run_id": rid}
        point = wanted[rid]["point"]
        for n in study.varied:
            row[n] = point.get(n)
        row["seed"] = r["seed"]
        for m in study.metrics:
            part, _, key = m.partition(".")
            vals = (r.get("metrics") or {}).get(part) or {}
            v = vals.get(key)
            row[m] = None if v is None else float(v)
        row["wall_time_s"] = r.get("wall_time_s")
        row["error"] = r.get("error")
        rows.append(row)
    return rows, columns


def write_table(rows: List[dict], columns: List[str], study: Study, out_dir: Path) -> Tuple[Path, Path]:
    """``results.parquet`` (pyarrow, typed columns) and ``results.csv`` (exact float text)."""
    import csv as csvmod

    import pyarrow as pa
    import pyarrow.parquet as pq

    types = parameter_table()
    pa_type = {"Real": pa.float64(), "Integer": pa.int64(), "Boolean": pa.bool_(), "String": pa.string()}
    arrays = {}
    for c in columns:
        if c in ("run_id", "error"):
            t = pa.string()
        elif c == "seed":
            t = pa.int64()
        elif c in types:
            t = pa_type[types[c][1]]
        else:
            t = pa.float64()
        arrays[c] = pa.array([r.get(c) for r in rows], type=t)
    table = pa.table(arrays)
    table = table.replace_schema_metadata({"study": study.name, "config_hash": study.config_hash()})
    out_dir = Path(out_dir)
    pq_path, csv_path = out_dir / "results.parquet", out_dir / "results.csv"
    tmp = pq_path.with_suffix(".parquet.tmp")
    pq.write_table(table, tmp)
    os.replace(tmp, pq_path)
    tmp = csv_path.with_suffix(".csv.tmp")
    with open(tmp, "w", newline="") as f:
        w = csvmod.writer(f)
        w.writerow(columns)
        for r in rows:
            w.writerow(["" if r.get(c) is None else (repr(r[c]) if isinstance(r[c], float) else
                                                   (int(r[c]) if isinstance(r[c], bool) else r[c]))
                        for c in columns])
    os.replace(tmp, csv_path)
    return pq_path, csv_path


def read_table(path) -> List[dict]:
    """Rows of a ``results.parquet`` as dicts."""
    import pyarrow.parquet as pq

    return pq.read_table(path).to_pylist()


# ----------------------------------------------------------------------------------------------- plots
def _label(name: str, value) -> str:
    if name == "Prepositioner.method":
        from .scenarios import METHODS

        inv = {v: k for k, v in METHODS.items()}
        return inv.get(value, str(value))
    return f"{value:g}" if isinstance(value, float) else str(value)


def _aggregate(values: List[float], how: str) -> float:
    vals = [v for v in values if v is not None and math.isfinite(v)]
    if not vals:
        return math.nan
    if how == "min":
        return min(vals)
    if how == "max":
        return max(vals)
    return sum(vals) / len(vals)


def write_plots(study: Study, rows: List[dict], folder: Path) -> List[Path]:
    """The study's ``[[plot]]`` figures (PNG): ``lines`` (y over x, one line per ``line`` value, one
    panel per ``panel`` value; mean over seeds and the other parameters, min-max band) and
    ``heatmap`` (``value`` over x and y, one panel per ``panel`` value)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    made = []
    for i, spec in enumerate(study.plots):
        agg = spec.get("aggregate", "mean")
        panel = spec.get("panel")
        panels = sorted({r.get(panel) for r in rows}, key=_sort_key) if panel else [None]
        fig, axes = plt.subplots(1, len(panels), figsize=(4.6 * len(panels), 3.8), squeeze=False)
        for ax, pv in zip(axes[0], panels):
            sub = [r for r in rows if panel is None or r.get(panel) == pv]
            if spec["kind"] == "lines":
                x, y, line = spec["x"], spec["y"], spec.get("line")
                lines = sorted({r.get(line) for r in sub}, key=_sort_key) if line else [None]
                for lv in lines:
                    lr = [r for r in sub if line is None or r.get(line) == lv]
                    xs = sorted({r[x] for r in lr if r.get(x) is not None})
                    vals = [[r.get(y) for r in lr if r.get(x) == xv] for xv in xs]
                    mean = [_aggregate(v, agg) for v in vals]
                    lo = [_aggregate(v, "min") for v in vals]
                    hi = [_aggregate(v, "max") for v in vals]
                    lab = _label(line, lv) if line else y
                    (h,) = ax.plot(xs, mean, marker="o", label=lab)
                    ax.fill_between(xs, lo, hi, color=h.get_color(), alpha=0.15, lw=0)
                ax.set_xlabel(spec.get("xlabel", x))
                ax.set_ylabel(spec.get("ylabel", y))
                ax.grid(alpha=0.3)
                ax.legend(title=spec.get("legend", line), fontsize=8)
            else:
                x, y, v = spec["x"], spec["y"], spec["value"]
                xs = sorted({r[x] for r in sub if r.get(x) is not None})
                ys = sorted({r[y] for r in sub if r.get(y) is not None})
                grid = np.full((len(ys), len(xs)), np.nan)
                for iy, yv in enumerate(ys):
                    for ix, xv in enumerate(xs):
                        grid[iy, ix] = _aggregate([r.get(v) for r in sub if r.get(x) == xv and r.get(y) == yv], agg)
                im = ax.imshow(grid, origin="lower", aspect="auto", cmap=spec.get("cmap", "viridis"))
                ax.set_xticks(range(len(xs)), [_label(x, a) for a in xs])
                ax.set_yticks(range(len(ys)), [_label(y, a) for a in ys])
                for iy in range(len(ys)):
                    for ix in range(len(xs)):
                        if np.isfinite(grid[iy, ix]):
                            ax.text(ix, iy, f"{grid[iy, ix]:.3g}", ha="center", va="center", fontsize=7,
                                    color="w")
                ax.set_xlabel(spec.get("xlabel", x))
                ax.set_ylabel(spec.get("ylabel", y))
                fig.colorbar(im, ax=ax, label=f"{v} ({agg})")
            if panel:
                ax.set_title(f"{panel} = {_label(panel, pv)}", fontsize=9)
        fig.suptitle(spec.get("title", study.name), fontsize=10)
        fig.tight_layout()
        path = folder / f"{spec.get('name', f'{study.name}_{i}')}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        made.append(path)
    return made


def _sort_key(v):
    return (v is None, v if v is not None else 0)


# ----------------------------------------------------------------------------------------------- recommend
def _bands(edges: Sequence[float], label: str) -> List[Tuple[float, float, str]]:
    edges = [float(e) for e in edges]
    if len(edges) < 2 or any(b <= a for a, b in zip(edges, edges[1:])):
        raise CosimError(f"recommend: {label} bands need at least two increasing edges")
    return [(a, b, f"{a:g}-{b:g}") for a, b in zip(edges, edges[1:])]


def _band_of(value: Optional[float], bands) -> Optional[Tuple[float, float, str]]:
    if value is None or not math.isfinite(value):
        return None
    for a, b, lab in bands:
        if a <= value < b or (b == bands[-1][1] and value == b):
            return a, b, lab
    return None


@dataclass
class Recommendation:
    """What :func:`recommend` chose for one motion class."""

    curvature_band: str
    speed_band: str
    n_runs: int
    n_candidates: int
    n_feasible: int
    values: Optional[Dict[str, object]]
    objective: Optional[float]
    constraint: Optional[float]
    ssv: Optional[Path] = None
    motion_points: List[Dict[str, object]] = field(default_factory=list)


def _motion_value(study: Study, row: dict, name: str) -> Optional[float]:
    if name in row and row[name] is not None:
        return float(row[name])
    if name in study.fixed:
        return float(study.fixed[name])
    if study.scenario is not None:
        from .scenarios import scenario_parameters

        v = scenario_parameters(study.scenario).get(name)
        if v is not None:
            return float(v)
    comp, _, pname = name.partition(".")
    from . import system

    for s in system.component_class(comp).SIGNALS:
        if s.name == pname:
            return float(s.start)
    return None


def recommend(study_file, out_dir, rows: Optional[List[dict]] = None, ssp=None) -> List[Recommendation]:
    """Per class of user motion, the tuned parameter values with the best worst-case margin.

    The ``[recommend]`` section of the study says: ``tune`` (the parameters to choose, e.g.
    rope lengths, ``r_opt``, gains), ``curvature_bands`` (edges of ``1 / curvature_from``, 1/m;
    ``curvature_from`` defaults to ``UserModel.R``), ``speed_bands`` (edges of ``speed_from``,
    m/s; default ``UserModel.v_walk``), ``objective`` (default ``after_startup.margin_m``,
    maximised), ``constraint`` (default ``after_startup.min_user_clearance_m``, must be > 0),
    and ``aggregate`` (``"min"``: worst case over seeds and motions of a band, default, or
    ``"mean"``).  A candidate qualifies in a band only if every one of its runs there
    succeeded and kept the constraint positive; ties go to the first candidate in sorted order.

    Parameters
    ----------
    study_file : path-like or Study
    out_dir : path-like
        The study's results folder; writes ``recommend/recommendation.{csv,md}`` and one
        ``recommend/<class>.ssv`` per class with a qualifying candidate.
    rows : list of dict, optional
        The results table (default: rebuilt from ``out_dir``'s journal).

    Returns
    -------
    list of Recommendation
    """
    study = study_file if isinstance(study_file, Study) else load_study(study_file, ssp=ssp)
    out_dir = Path(out_dir)
    cfg = study.recommend
    tune = list(cfg.get("tune", []))
    if not tune:
        raise CosimError(f"{study.name}: [recommend] tune (the parameters to choose) is missing")
    objective = cfg.get("objective", "after_startup.margin_m")
    constraint = cfg.get("constraint", "after_startup.min_user_clearance_m")
    how = cfg.get("aggregate", "min")
    if how not in ("min", "mean"):
        raise CosimError(f"{study.name}: [recommend] aggregate must be 'min' or 'mean'")
    k_from = cfg.get("curvature_from", "UserModel.R")
    v_from = cfg.get("speed_from", "UserModel.v_walk")
    k_bands = _bands(cfg.get("curvature_bands", [0.0, 10.0]), "curvature")
    v_bands = _bands(cfg.get("speed_bands", [0.0, 10.0]), "speed")
    if rows is None:
        rows, _ = build_table(study, read_journal(out_dir / JOURNAL))
    if rows and (objective not in rows[0] or constraint not in rows[0]):
        raise CosimError(f"{study.name}: the objective {objective} and constraint {constraint} must be kept "
                         "metrics of the study ([study] metrics)")
    missing = [n for n in tune if n not in study.varied]
    if missing:
        raise CosimError(f"{study.name}: [recommend] tune names {', '.join(missing)}, which the study does not vary")
    motion_names = [n for n in study.varied if n not in tune]
    groups: Dict[Tuple[str, str], Dict[tuple, List[dict]]] = {}
    order: List[Tuple[str, str]] = []
    for r in rows:
        R = _motion_value(study, r, k_from)
        kb = _band_of(1.0 / R if R else math.inf, k_bands)
        vb = _band_of(_motion_value(study, r, v_from), v_bands)
        if kb is None or vb is None:
            continue
        key = (kb[2], vb[2])
        if key not in groups:
            groups[key] = {}
            order.append(key)
        groups[key].setdefault(tuple(r[n] for n in tune), []).append(r)
    order.sort(key=lambda k: ([b[2] for b in k_bands].index(k[0]), [b[2] for b in v_bands].index(k[1])))
    rec_dir = out_dir / "recommend"
    rec_dir.mkdir(parents=True, exist_ok=True)
    results = []
    for key in order:
        cands = groups[key]
        best = None
        n_feasible = 0
        n_runs = sum(len(v) for v in cands.values())
        for values in sorted(cands, key=lambda t: [_sort_key(v) for v in t]):
            rs = cands[values]
            if any(r["error"] for r in rs):
                continue
            obj = [r[objective] for r in rs]
            con = [r[constraint] for r in rs]
            if any(v is None or not math.isfinite(v) for v in obj + con) or not min(con) > 0.0:
                continue
            n_feasible += 1
            score = min(obj) if how == "min" else sum(obj) / len(obj)
            if best is None or score > best[1]:
                best = (values, score, min(con))
        motions = []
        for rs in cands.values():
            for r in rs:
                mp = {n: r[n] for n in motion_names}
                if mp not in motions:
                    motions.append(mp)
        rec = Recommendation(key[0], key[1], n_runs, len(cands), n_feasible,
                             dict(zip(tune, best[0])) if best else None, best[1] if best else None,
                             best[2] if best else None, motion_points=motions)
        if best:
            rec.ssv = write_ssv(rec_dir / f"{_class_name(key)}.ssv", _class_name(key), rec.values)
        results.append(rec)
    _write_recommendation_tables(results, tune, objective, constraint, how, rec_dir, k_from, v_from)
    return results


def _class_name(key: Tuple[str, str]) -> str:
    return f"curvature_{key[0]}_speed_{key[1]}".replace(".", "p")


def write_ssv(path, name: str, values: Mapping[str, object]) -> Path:
    """An SSP 1.0 parameter set with ``Component.param`` names, validated against the schema."""
    from fmpy.ssp.ssd import validate_tree

    from .ssp_write import signal_types, ssv_tree, to_bytes

    types = signal_types()
    unknown = [n for n in values if n not in types]
    if unknown:
        raise CosimError(f"write_ssv: unknown parameter(s) {', '.join(unknown)}")
    tree = ssv_tree(name, dict(values), types)
    validate_tree(tree, "SystemStructureParameterValues.xsd")
    path = Path(path)
    path.write_bytes(to_bytes(tree))
    return path


def _write_recommendation_tables(results, tune, objective, constraint, how, folder: Path, k_from, v_from):
    import csv as csvmod

    cols = ["curvature_band_1_per_m", "speed_band_m_s", "n_runs", "n_candidates", "n_feasible", *tune,
            f"{objective} ({how})", f"{constraint} (min)", "ssv"]
    rows = []
    for r in results:
        vals = r.values or {}
        rows.append([r.curvature_band, r.speed_band, r.n_runs, r.n_candidates, r.n_feasible,
                     *[vals.get(n, "") for n in tune], "" if r.objective is None else r.objective,
                     "" if r.constraint is None else r.constraint, r.ssv.name if r.ssv else "none feasible"])
    with open(folder / "recommendation.csv", "w", newline="") as f:
        w = csvmod.writer(f)
        w.writerow(cols)
        w.writerows([[repr(c) if isinstance(c, float) else c for c in row] for row in rows])
    fmt = lambda c: f"{c:.4g}" if isinstance(c, float) else str(c)  # noqa: E731
    md = [f"Recommendation: curvature = 1/{k_from}, speed = {v_from}; maximise {objective} ({how} over the "
          f"runs of a class) subject to {constraint} > 0 and no failed run.", "",
          "| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    md += ["| " + " | ".join(fmt(c) for c in row) + " |" for row in rows]
    (folder / "recommendation.md").write_text("\n".join(md) + "\n")


def ssv_overrides(ssv, study: Optional[Study] = None, point: Optional[Mapping[str, object]] = None,
                  seed: int = 1) -> List[str]:
    """A parameter set (``Component.param`` names) as ``--param`` overrides.

    Parameters
    ----------
    ssv : path-like
        The ``.ssv`` (validated on reading).
    study : Study, optional
        With a study (and a motion ``point``), the overrides are the full consistent run
        parameters of :func:`run_parameters` with the set applied (start positions recomputed,
        e.g. for a recommended ``r_opt``); without, just the set's values.
    point : mapping, optional
        Motion parameters (e.g. ``{"UserModel.R": 1.2}``).
    seed : int
    """
    from .ssp_read import read_ssv_file

    _, values = read_ssv_file(Path(ssv))
    if study is None:
        types = parameter_table()
        return [format_override(n, v, types[n][1]) for n, v in values.items()]
    merged = dict(point or {})
    merged.update(values)
    return run_overrides(study, merged, seed)


def bind_parameter_set(ssp, ssv, out_ssp) -> Path:
    """A copy of ``ssp`` whose system binds ``ssv`` (hierarchical ``Component.param`` names).

    The binding is added at system level, after the component-level ones, so its values win
    (as in :func:`cosim.ssp_read.open_ssp`).
    """
    import zipfile

    from lxml import etree

    from .ssp_write import NS, _zinfo

    ssp, ssv, out_ssp = Path(ssp), Path(ssv), Path(out_ssp)
    entry = f"resources/parameters/{ssv.name}"
    with zipfile.ZipFile(ssp) as zin:
        root = etree.fromstring(zin.read("SystemStructure.ssd"))
        system_el = root.find("ssd:System", NS)
        pbs = system_el.find("ssd:ParameterBindings", NS)
        if pbs is None:
            pbs = etree.Element(f"{{{NS['ssd']}}}ParameterBindings")
            anchor = system_el.find("ssd:Elements", NS)
            anchor.addprevious(pbs)
        etree.SubElement(pbs, f"{{{NS['ssd']}}}ParameterBinding", source=entry,
                         type="application/x-ssp-parameter-set")
        out_ssp.parent.mkdir(parents=True, exist_ok=True)
        tmp = out_ssp.with_suffix(".ssp.tmp")
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zout:
            for info in zin.infolist():
                if info.filename == "SystemStructure.ssd":
                    zout.writestr(_zinfo("SystemStructure.ssd"),
                                  etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True))
                elif info.filename != entry:
                    zout.writestr(info, zin.read(info.filename))
            zout.writestr(_zinfo(entry), ssv.read_bytes())
    os.replace(tmp, out_ssp)
    return out_ssp


# ----------------------------------------------------------------------------------------------- benchmark
def bench_study(ssp=None, horizon: float = 1.0, runs: int = 6, out=None, cluster: bool = True,
                progress: bool = False) -> dict:
    """Runs per minute with 1 and 2 workers, locally and on a Dask LocalCluster, side by side.

    Every measurement runs the same ``runs`` runs (seeds of one point of S1, ``horizon``
    simulated seconds each) through :func:`run_study` into a fresh folder, with warmed-up
    workers (processes started and modules imported before the clock starts).

    Parameters
    ----------
    ssp : path-like, optional
        Default ``build/ssp/s1_rope.ssp`` of this project.
    horizon : float
        Simulated seconds per run.
    runs : int
        Runs per measurement.
    out : path-like, optional
        Write ``bench_study.json`` here.
    cluster : bool
        Also measure on a ``LocalCluster(processes=True, threads_per_worker=1)``.

    Returns
    -------
    dict
        ``{"local": {"1": rpm, "2": rpm, "ratio": rpm2 / rpm1}, "dask": {...}, "runs", "horizon_s", "cpus"}``.
    """
    root = Path(__file__).resolve().parents[2]
    ssp = Path(ssp) if ssp else root / "build" / "ssp" / "s1_rope.ssp"
    doc = {"study": {"name": "bench", "ssp": str(ssp), "stop_time": float(horizon), "seeds": int(runs),
                     "metrics": ["all.margin_m"]}}
    study = study_from_dict(doc)
    result = {"runs": int(runs), "horizon_s": float(horizon), "cpus": os.cpu_count(), "local": {}}

    def measure(ex, tag):
        with tempfile.TemporaryDirectory(prefix="hmi_bench_") as tmp:
            ex.warm()
            res = run_study(study, tmp, progress=progress, plots=False, _executor_obj=ex)
            if res.failed:
                raise CosimError(f"bench: {res.failed} run(s) failed ({tag})")
            return 60.0 * res.executed / res.elapsed_s

    for n in (1, 2):
        ex = _Pool(n)
        try:
            result["local"][str(n)] = measure(ex, f"local {n}")
        finally:
            ex.close()
    result["local"]["ratio"] = result["local"]["2"] / result["local"]["1"]
    if cluster:
        from distributed import Client, LocalCluster

        result["dask"] = {}
        for n in (1, 2):
            with LocalCluster(n_workers=n, processes=True, threads_per_worker=1, dashboard_address=":0") as lc, \
                    Client(lc) as client:
                result["dask"][str(n)] = measure(_Dask(client), f"dask {n}")
        result["dask"]["ratio"] = result["dask"]["2"] / result["dask"]["1"]
    if out:
        Path(out).mkdir(parents=True, exist_ok=True)
        (Path(out) / "bench_study.json").write_text(json.dumps(result, indent=2) + "\n")
    return result


# ----------------------------------------------------------------------------------------------- CLI
def add_parser(sub) -> argparse.ArgumentParser:
    """Register ``study run|recommend|bench`` on an argparse sub-parser collection."""
    p = sub.add_parser("study", help="parameter studies (local processes or Dask)",
                       description="Parameter studies of the closed loop: run a study file, recommend parameters.")
    ss = p.add_subparsers(dest="study_command", required=True, metavar="study-command")
    r = ss.add_parser("run", help="run or resume a study", description="Run (or resume) a study file; writes "
                      "journal.jsonl, results.parquet, results.csv and plots/ in --out.")
    r.add_argument("file", help="the study file (TOML)")
    r.add_argument("--out", required=True, help="results folder (a rerun resumes it)")
    r.add_argument("--workers", type=int, default=None, help="local worker processes (default: all cores; "
                   "0 = in this process)")
    r.add_argument("--scheduler", default=None, help="Dask scheduler address, e.g. tcp://host:8786")
    r.add_argument("--backend", choices=("direct", "fmu"), default=None, help="override the study's backend")
    r.add_argument("--ssp", default=None, help="use this .ssp instead of the study's")
    r.add_argument("--limit", type=int, default=None, help="execute at most this many unfinished runs")
    r.add_argument("--restart", action="store_true", help="move an existing journal aside and start afresh")
    r.add_argument("--no-progress", dest="progress", action="store_false")
    r.set_defaults(func=_cmd_run)
    c = ss.add_parser("recommend", help="recommend parameters per motion class from a finished study",
                      description="Write recommend/recommendation.{csv,md} and .ssv parameter sets in --out.")
    c.add_argument("file")
    c.add_argument("--out", required=True, help="the study's results folder")
    c.add_argument("--ssp", default=None)
    c.set_defaults(func=_cmd_recommend)
    b = ss.add_parser("bench", help="runs/minute with 1 and 2 workers, local and Dask LocalCluster")
    b.add_argument("--ssp", default=None)
    b.add_argument("--horizon", type=float, default=1.0)
    b.add_argument("--runs", type=int, default=6)
    b.add_argument("--out", default=None)
    b.add_argument("--no-cluster", dest="cluster", action="store_false")
    b.set_defaults(func=_cmd_bench)
    return p


def _interruptible():
    """SIGTERM raises KeyboardInterrupt in the coordinator too, like Ctrl-C, so workers are stopped cleanly."""
    def _raise(*_):
        raise KeyboardInterrupt

    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, _raise)


def _cmd_run(args) -> int:
    _interruptible()
    try:
        res = run_study(args.file, args.out, workers=args.workers, scheduler=args.scheduler,
                        backend=args.backend, limit=args.limit, restart=args.restart, progress=args.progress,
                        ssp=args.ssp)
    except KeyboardInterrupt:
        print("interrupted: the finished runs are in the journal; run the same command again to resume",
              file=sys.stderr)
        return 130
    print(f"{res.study.name}: {res.total} runs, {res.skipped} already done, {res.executed} executed "
          f"({res.failed} failed) in {res.elapsed_s:.1f} s -> {res.parquet}, {res.csv}")
    for f in res.plots:
        print(f"wrote {f}")
    return 0


def _cmd_recommend(args) -> int:
    recs = recommend(args.file, args.out, ssp=args.ssp)
    print((Path(args.out) / "recommend" / "recommendation.md").read_text())
    for r in recs:
        if r.ssv:
            print(f"wrote {r.ssv}")
    return 0


def _cmd_bench(args) -> int:
    _interruptible()
    res = bench_study(args.ssp, args.horizon, args.runs, args.out, cluster=args.cluster)
    print(json.dumps(res, indent=2))
    return 0


def main(argv=None) -> int:
    """``python -m cosim.study run|recommend|bench ...``: the same as ``python -m cosim study ...``."""
    from .cli import main as cli_main

    return cli_main(["study", *(sys.argv[1:] if argv is None else argv)])

if __name__ == "__main__":
    sys.exit(main())
