"""Fixed-step co-simulation master over FMUs (fmpy) or in-process components (the direct runner).

Both runners share this loop, so they perform the same operations in the same
order; the only difference is whether a unit is an FMU behind FMI or the
component itself.  Their CSV results are therefore equal bit for bit, which
tests the FMI faces, and the direct runner is the floor any FMI master can
reach.

Algorithms
----------
jacobi
    Every unit's inputs are set from the outputs at the start of the step,
    then every unit steps.  Order-independent.
gauss-seidel
    Units step one after the other in :data:`cosim.model.system.GAUSS_SEIDEL_ORDER`
    (user, target, admittance, prepositioner, plant; any other unit after
    them in SSD order); each unit's inputs are set from the latest outputs,
    including those computed earlier in the same step.

Time is ``t_k = t0 + k * h`` (never accumulated), so runs with the same
step agree exactly whatever their length.
"""
from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Dict, List, Optional

from ..errors import CosimError
from ..model import system
from ..ssp.read import SystemDescription, open_ssp
from .record import CSVRecorder

ALGORITHMS = ("jacobi", "gauss-seidel")


class Interrupted(KeyboardInterrupt):
    """The run was asked to stop; ``steps`` complete steps are in the results."""

    def __init__(self, steps: int):
        super().__init__(steps)
        self.steps = steps


@dataclass
class RunResult:
    csv: Path
    steps: int
    stop_time: float
    step_size: float


def parse_overrides(items) -> Dict[str, Dict[str, object]]:
    """``["Plant.l1=0.3", ...]`` -> ``{"Plant": {"l1": "0.3"}}`` (values typed later)."""
    out: Dict[str, Dict[str, object]] = {}
    for item in items or []:
        if "=" not in item or "." not in item.split("=", 1)[0]:
            raise CosimError(f"--param {item!r}: expected Component.name=value")
        key, value = item.split("=", 1)
        comp, name = key.split(".", 1)
        out.setdefault(comp, {})[name] = value
    return out


def _typed(value, type_: str):
    if not isinstance(value, str):
        return value
    try:
        if type_ == "Real":
            return float(value)
        if type_ == "Integer":
            return int(value)
        if type_ == "Boolean":
            if value.strip().lower() not in ("0", "1", "true", "false"):
                raise ValueError
            return value.strip().lower() in ("1", "true")
    except ValueError:
        raise CosimError(f"value {value!r} is not a valid {type_}") from None
    return value


def apply_overrides(desc: SystemDescription, overrides: Dict[str, Dict[str, object]]) -> None:
    """Type and merge command-line overrides into the description's parameters."""
    for comp, values in overrides.items():
        if comp not in desc.components:
            raise CosimError(f"--param: no component {comp!r}; components: {', '.join(desc.components)}")
        c = desc.components[comp]
        for name, value in values.items():
            kind_type = c.connectors.get(name)
            if kind_type is None or kind_type[0] != "parameter":
                raise CosimError(f"--param: {comp} has no parameter {name!r}")
            try:
                c.parameters[name] = _typed(value, kind_type[1])
            except CosimError as err:
                raise CosimError(f"--param {comp}.{name}: {err}") from None


class Master:
    """Fixed-step master.

    Parameters
    ----------
    units : dict
        Instance name -> unit (:class:`cosim.engine.units.FMUUnit` or :class:`cosim.engine.units.DirectUnit`).
    connections : list of :class:`cosim.ssp.read.Connection`
    algorithm : {"jacobi", "gauss-seidel"}
    """

    def __init__(self, units: Dict[str, object], connections, algorithm: str = "jacobi"):
        if algorithm not in ALGORITHMS:
            raise CosimError(f"unknown algorithm {algorithm!r}; choose one of {', '.join(ALGORITHMS)}")
        self.units = units
        self.names = list(units)
        self.algorithm = algorithm
        order = [n for n in system.GAUSS_SEIDEL_ORDER if n in units] + \
                [n for n in self.names if n not in system.GAUSS_SEIDEL_ORDER]
        self.order = order if algorithm == "gauss-seidel" else self.names
        index = {n: i for i, n in enumerate(self.names)}
        out_pos = {n: {v: k for k, (v, _) in enumerate(u.output_names)} for n, u in units.items()}
        in_pos = {n: {v: k for k, (v, _) in enumerate(u.input_names)} for n, u in units.items()}
        # per destination: list of (source unit index, source output position, factor, offset)
        self.feeds: List[list] = [[] for _ in self.names]
        for c in connections:
            d = index[c.end_element]
            positions = [p for p, *_ in self.feeds[d]]
            p = in_pos[c.end_element][c.end_connector]
            if p in positions:
                raise CosimError(f"input {c.end_element}.{c.end_connector} is connected twice")
            self.feeds[d].append((p, index[c.start_element], out_pos[c.start_element][c.start_connector],
                                  c.factor, c.offset))
        for n, feeds in zip(self.names, self.feeds):
            units[n].bind_inputs([p for p, *_ in feeds])
        # per destination: [(source unit, output position)] when no connection scales
        # (factor 1, offset 0: the value is passed on unchanged), else None
        self._plain_feeds = [[(s, k) for _, s, k, _, _ in feeds]
                             if all(f == 1.0 and o == 0.0 for *_, f, o in feeds) else None
                             for feeds in self.feeds]
        self.columns = [f"{n}.{v}" for n in self.names for v, _ in units[n].output_names]
        self.column_units = [units[n].units.get(v, "") for n in self.names for v, _ in units[n].output_names]
        types = [t for n in self.names for _, t in units[n].output_names]
        self.boolean_columns = [i for i, t in enumerate(types) if t == "Boolean"]
        self.integer_columns = [i for i, t in enumerate(types) if t == "Integer"]

    def _inputs(self, d: int, outs: List[list]) -> list:
        plain = self._plain_feeds[d]
        if plain is not None:
            return [outs[s][k] for s, k in plain]
        vals = []
        for _, s, k, factor, offset in self.feeds[d]:
            v = outs[s][k]
            if factor != 1.0 or offset != 0.0:
                v = v * factor + offset
            vals.append(v)
        return vals

    def run(self, t0: float, stop_time: float, step_size: float, recorder: Optional[CSVRecorder] = None,
            progress: Optional[Callable[[int], None]] = None, max_steps: Optional[int] = None,
            should_stop: Optional[Callable[[], bool]] = None) -> int:
        """Step from ``t0`` to ``stop_time``; returns the number of steps taken.

        ``should_stop`` is polled between steps (never inside an FMU call); when it
        returns True the run ends with :class:`Interrupted` after the last complete step.
        """
        units = [self.units[n] for n in self.names]
        index = {n: i for i, n in enumerate(self.names)}
        outs = [u.outputs() for u in units]
        if recorder:
            recorder.write(t0, [v for o in outs for v in o])
        n_steps = int(round((stop_time - t0) / step_size))
        if max_steps is not None:
            n_steps = min(n_steps, max_steps)
        gs = self.algorithm == "gauss-seidel"
        order = [index[n] for n in self.order]
        for k in range(n_steps):
            t = t0 + k * step_size
            if gs:
                for d in order:
                    units[d].set_inputs(self._inputs(d, outs))
                    units[d].step(t, step_size)
                    outs[d] = units[d].outputs()
            else:
                for d in order:
                    units[d].set_inputs(self._inputs(d, outs))
                for d in order:
                    units[d].step(t, step_size)
                outs = [u.outputs() for u in units]
            if recorder:
                recorder.write(t0 + (k + 1) * step_size, [v for o in outs for v in o])
            if (k + 1) % 1000 == 0:
                if progress:
                    progress(1000)
            if should_stop is not None and should_stop():
                raise Interrupted(k + 1)
        return n_steps

    def terminate(self) -> None:
        for u in self.units.values():
            u.terminate()


def build_units(desc: SystemDescription, backend: str, workdir: Path) -> Dict[str, object]:
    """Instantiate every component of ``desc`` as an FMU (``"fmu"``) or in-process (``"direct"``)."""
    from .units import DirectUnit, FMUUnit

    units = {}
    try:
        for name, comp in desc.components.items():
            if backend == "fmu":
                units[name] = FMUUnit(name, comp.fmu, comp.parameters, workdir / "fmus", desc.start_time,
                                      desc.stop_time)
            elif backend == "direct":
                if name not in system.COMPONENTS:
                    raise CosimError(f"the direct runner knows no component {name!r}")
                units[name] = DirectUnit(name, system.component_class(name), comp.parameters)
            else:
                raise CosimError(f"unknown backend {backend!r}")
    except Exception:
        for u in units.values():
            u.terminate()
        raise
    return units


def simulate(ssp, out_csv, backend: str = "fmu", algorithm: str = "jacobi", stop_time: Optional[float] = None,
             step_size: Optional[float] = None, overrides=None, parameter_set: Optional[str] = None,
             workdir=None, progress: Optional[Callable[[int], None]] = None,
             on_description: Optional[Callable[[SystemDescription], None]] = None,
             should_stop: Optional[Callable[[], bool]] = None, allow_inconsistent: bool = False,
             make_recorder: Optional[Callable[["Master"], object]] = None) -> RunResult:
    """Run an .ssp end to end and write its CSV.

    Parameters
    ----------
    ssp : path-like
        The archive.
    out_csv : path-like
        Result file; written as the run goes.
    backend : {"fmu", "direct"}
        FMUs through fmpy, or the same components in-process.
    algorithm : {"jacobi", "gauss-seidel"}
    stop_time, step_size : float, optional
        Override the DefaultExperiment.
    overrides : list of str
        ``Component.name=value`` parameter overrides.
    parameter_set : str, optional
        Apply only the bindings of this parameter set.
    workdir : path-like, optional
        Where to extract the archive and FMUs (default: a temporary folder).
    allow_inconsistent : bool
        Run even if start values contradict the walk (:func:`cosim.engine.consistency.reconcile`, which
        otherwise re-derives them after overrides of the walk and refuses contradictions).
    make_recorder : callable, optional
        ``make_recorder(master)`` returns the recorder to use instead of the CSV file (anything with
        ``write(t, values)`` and ``close()``, e.g. :class:`cosim.battery.run.MemoryRecorder`); ``out_csv``
        is then unused.

    Returns
    -------
    RunResult
    """
    out_csv = Path(out_csv) if out_csv is not None else None
    if workdir is not None:
        workdir = Path(workdir).resolve()
        workdir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="hmi_run_", dir=workdir) as tmp:
        tmp = Path(tmp)
        desc = open_ssp(ssp, tmp, parameter_set=parameter_set)
        parsed = parse_overrides(overrides)
        apply_overrides(desc, parsed)
        from .consistency import reconcile

        reconcile(desc, parsed, allow_inconsistent)
        if on_description:
            on_description(desc)
        h = step_size or desc.step_size or 1e-3
        t_end = stop_time if stop_time is not None else (desc.stop_time if desc.stop_time is not None else 10.0)
        if not (h > 0) or not (t_end > desc.start_time):
            raise CosimError(f"invalid experiment: step {h!r} s, from {desc.start_time!r} s to {t_end!r} s")
        units = build_units(desc, backend, tmp)
        master = None
        recorder = None
        steps = 0
        try:
            master = Master(units, desc.connections, algorithm)
            if make_recorder is not None:
                recorder = make_recorder(master)
            else:
                recorder = CSVRecorder(out_csv, master.columns, master.column_units,
                                       boolean_columns=master.boolean_columns,
                                       integer_columns=master.integer_columns)
            steps = master.run(desc.start_time, t_end, h, recorder, progress, should_stop=should_stop)
        finally:
            if recorder:
                recorder.close()
            for u in units.values():
                if not getattr(u, "failed", False):  # after fmi2Fatal only freeing would be allowed
                    u.terminate()
        return RunResult(out_csv, steps, t_end, h)
