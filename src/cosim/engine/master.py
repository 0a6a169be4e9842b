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

import sys
import tempfile
from dataclasses import dataclass
from itertools import chain
from pathlib import Path
from typing import Callable, Dict, List, Optional, Tuple

from interface import values as codec

from ..errors import CosimError
from ..model import system
from ..ssp.checks import check_parameters
from ..ssp.read import SystemDescription, open_ssp
from .experiment import experiment
from .record import CSVRecorder

ALGORITHMS = ("jacobi", "gauss-seidel")
_chain = chain.from_iterable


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
    metrics: Optional[dict] = None
    #: which loop stepped the run: "c" (:mod:`.cloop`) or "python"; why Python, when it did
    loop: str = ""
    loop_note: Optional[str] = None
    #: wall seconds of the run outside the stepping: ``before_first_step_s`` (open, extract, check,
    #: instantiate, recorder and writer start) and ``after_last_step_s`` (recorder close: the writer's
    #: last rows and footer; terminating the FMUs; removing the extraction folder)
    timing: Optional[dict] = None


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
    try:
        return codec.coerce(type_, value)
    except (TypeError, ValueError):
        raise CosimError(f"value {value!r} is not a valid {type_}") from None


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
            should_stop: Optional[Callable[[], bool]] = None, record_every: int = 1, observer=None,
            first_step: int = 0, checkpoint: Optional[Callable[[int, list], None]] = None,
            checkpoint_every: int = 0, clock: Optional[Callable[[int], Tuple[float, float]]] = None) -> int:
        """Step from ``t0`` to ``stop_time``; returns the number of steps taken.

        ``recorder`` receives the initial row and then every ``record_every``-th row (and the
        last); ``observer`` (the run's metrics) every row.  ``first_step`` > 0 continues a run
        restored from a checkpoint (no initial row).  ``checkpoint(k, outs)`` is called after
        every ``checkpoint_every``-th step.  ``should_stop`` is polled between steps (never
        inside an FMU call); when it returns True the run ends with :class:`Interrupted` after
        the last complete step.
        ``clock`` (``k -> (t_k, dt_k)``, :func:`cosim.thirdparty.compare.clock`) replaces the
        times passed to the units' ``step`` (ours: ``t0 + k h`` and ``h``), to reproduce another
        master; the recorded times stay ``t0 + k h``.
        """
        units = [self.units[n] for n in self.names]
        index = {n: i for i, n in enumerate(self.names)}
        outs = self._outs if first_step and getattr(self, "_outs", None) else [u.outputs() for u in units]
        n_steps = int(round((stop_time - t0) / step_size))
        if max_steps is not None:
            n_steps = min(n_steps, max_steps)
        if not first_step:
            row = [v for o in outs for v in o]
            if recorder:
                recorder.write(t0, row)
            if observer:
                observer.write(t0, row)
        from . import cloop

        self.loop_fallback = cloop.unsupported(self, recorder, observer, clock)
        self.loop_used = "python" if self.loop_fallback else "c"
        if not self.loop_fallback:
            return self._run_c(cloop.CLoop(self), outs, t0, step_size, n_steps, first_step, recorder, observer,
                               progress, should_stop, max(1, int(record_every)), checkpoint, checkpoint_every)
        gs = self.algorithm == "gauss-seidel"
        order = [index[n] for n in self.order]
        every = max(1, int(record_every))
        dt = step_size
        for k in range(first_step, n_steps):
            if clock is None:
                t = t0 + k * step_size
            else:
                t, dt = clock(k)
            if gs:
                for d in order:
                    units[d].set_inputs(self._inputs(d, outs))
                    units[d].step(t, dt)
                    outs[d] = units[d].outputs()
            else:
                for d in order:
                    units[d].set_inputs(self._inputs(d, outs))
                for d in order:
                    units[d].step(t, dt)
                outs = [u.outputs() for u in units]
            if recorder or observer:
                row = list(_chain(outs))
                t_next = t0 + (k + 1) * step_size
                if recorder and (every == 1 or (k + 1) % every == 0 or k + 1 == n_steps):
                    recorder.write(t_next, row)
                if observer:
                    observer.write(t_next, row)
            if (k + 1) % 1000 == 0:
                if progress:
                    progress(1000)
            if checkpoint_every and (k + 1) % checkpoint_every == 0 and k + 1 < n_steps and checkpoint:
                self._outs = outs
                checkpoint(k + 1, outs)
            if should_stop is not None and should_stop():
                raise Interrupted(k + 1)
        return n_steps

    def _run_c(self, loop, outs, t0: float, h: float, n_steps: int, k: int, recorder, observer, progress,
               should_stop, every: int, checkpoint, checkpoint_every: int) -> int:
        """:meth:`run` through the C loop (:mod:`.cloop`): the same steps, a block of steps per call.

        A block ends at :data:`cosim.engine.cloop.BLOCK` steps, at a checkpoint and at the last step;
        its rows go to the observer (all) and the recorder (every ``every``-th and the last) in one
        piece each; then, as after every step in :meth:`run`, progress, checkpoint and the stop.
        ``should_stop`` is polled after every step inside the C loop (a block ends there).
        """
        import numpy as np

        from .cloop import BLOCK

        self.cloop = loop  # (its profile, when asked: COSIM_MASTER_PROFILE)
        loop.load(outs)
        loop.poll(should_stop)
        rows = np.empty((BLOCK, loop.ncols + 1)) if (recorder or observer) else None
        while k < n_steps:
            n = min(BLOCK, n_steps - k)
            if checkpoint_every and checkpoint:
                n = min(n, checkpoint_every - k % checkpoint_every)
            done = loop.run(t0, h, k, n, rows)
            if rows is not None and done:
                block = rows[:done]
                if observer:
                    observer.write_rows(block)
                if recorder:
                    if every == 1:
                        recorder.write_rows(block)
                    else:
                        ks = np.arange(k + 1, k + done + 1)
                        pick = (ks % every == 0) | (ks == n_steps)
                        if pick.any():
                            recorder.write_rows(block[pick])
            if loop.failure is not None:
                raise loop.failure
            if progress:
                for _ in range((k + done) // 1000 - k // 1000):
                    progress(1000)
            k += done
            if checkpoint_every and k % checkpoint_every == 0 and k < n_steps and checkpoint:
                self._outs = loop.outs()
                checkpoint(k, self._outs)
            if loop.stopped:
                raise Interrupted(k)
        self._outs = loop.outs()
        return n_steps

    def terminate(self) -> None:
        for u in self.units.values():
            u.terminate()


def build_units(desc: SystemDescription, backend: str, workdir: Path, on_log=None) -> Dict[str, object]:
    """Instantiate every component of ``desc`` as an FMU (``"fmu"``) or in-process (``"direct"``).

    ``on_log`` receives every :class:`cosim.engine.fmu_log.LogMessage` the FMUs log.
    """
    from .units import DirectUnit, FMUUnit

    units = {}
    try:
        for name, comp in desc.components.items():
            if backend == "fmu":
                units[name] = FMUUnit(name, comp.fmu, comp.parameters, workdir / "fmus", desc.start_time,
                                      desc.stop_time, on_log=on_log, model_description=comp.model_description)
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
             make_recorder: Optional[Callable[["Master"], object]] = None, record: Optional[str] = None,
             record_every: int = 1, fmt: str = "csv", metrics: Optional[dict] = None,
             checkpoint_every: Optional[float] = None, resume: bool = False,
             log_level: str = "none", open_archive: Optional[Callable[..., SystemDescription]] = None) -> RunResult:
    """Run an .ssp end to end and write its result file.

    Parameters
    ----------
    ssp : path-like
        The archive.
    out_csv : path-like
        Result file (CSV or Parquet, see ``fmt``); written as the run goes.
    backend : {"fmu", "direct"}
        FMUs through fmpy, or the same components in-process.
    algorithm : {"jacobi", "gauss-seidel"}
    stop_time, step_size : float, optional
        Override the DefaultExperiment (checked by :func:`cosim.engine.experiment.experiment`).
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
        ``make_recorder(master)`` returns the recorder to use instead of the result file (anything with
        ``write(t, values)`` and ``close()``, e.g. :class:`cosim.battery.run.MemoryRecorder`); ``out_csv``
        is then unused.
    record : str, optional
        Comma-separated patterns of the outputs to record (:mod:`cosim.engine.recording`).
    record_every : int
        Record every N-th step (and the last).
    fmt : {"csv", "parquet"}
    metrics : dict, optional
        When given (keyword arguments of :func:`cosim.engine.metrics.compute`), the metrics
        are computed as the run goes, over every step, in flat memory; in ``RunResult.metrics``.
    checkpoint_every : float, optional
        Write ``<result>.checkpoint`` every this many simulated seconds (:mod:`.checkpoint`).
    resume : bool
        Continue from that checkpoint.
    log_level : {"ok", "warning", "discard", "error", "fatal", "none"}
        FMU log messages of this status and above are printed to stderr as they come
        (``[status] instance (category): text``, formatted with their arguments).  Every
        message of a run that fails, or any warning or worse of a run that succeeds, is kept
        in ``<csv stem>.log`` beside the CSV (see :mod:`cosim.engine.fmu_log`).
    open_archive : callable, optional
        ``open_archive(ssp, folder, parameter_set=...)`` instead of :func:`cosim.ssp.read.open_ssp`
        (a study's worker opens each archive once: :mod:`cosim.study.archive_cache`); it returns a
        description of its own, which the run changes (overrides, experiment).

    Returns
    -------
    RunResult
    """
    import time

    from . import checkpoint as ckpt
    from .consistency import reconcile
    from .recording import recorder as file_recorder

    out_csv = Path(out_csv) if out_csv is not None else None
    if workdir is not None:
        workdir = Path(workdir).resolve()
        workdir.mkdir(parents=True, exist_ok=True)
    if isinstance(record_every, bool) or int(record_every) != record_every or record_every < 1:
        raise CosimError(f"--record-every {record_every!r}: expected a whole number >= 1")
    if (checkpoint_every is not None or resume) and make_recorder is not None:
        raise CosimError("--checkpoint-every and --resume need a result file (CSV or Parquet)")
    now = time.perf_counter
    started = now()
    timing = {}
    from . import parquet_record, record as csv_record
    from .writer_process import started_early

    # the writer process starts its interpreter and imports while the run opens and instantiates
    writer = {"csv": csv_record.__name__, "parquet": parquet_record.__name__}.get(fmt) \
        if make_recorder is None and out_csv is not None else None
    extraction = tempfile.TemporaryDirectory(prefix="hmi_run_", dir=workdir)
    with extraction as tmp, started_early(writer):
        tmp = Path(tmp)
        desc = (open_archive or open_ssp)(ssp, tmp, parameter_set=parameter_set)
        parsed = parse_overrides(overrides)
        apply_overrides(desc, parsed)
        reconcile(desc, parsed, allow_inconsistent)
        check_parameters(desc, {c.name: c.variables for c in desc.components.values()})
        exp = experiment(desc.start_time, desc.stop_time if stop_time is None else stop_time,
                         desc.step_size if step_size is None else step_size,
                         stop_from="stopTime" if stop_time is None else "--stop-time",
                         step_from="baseStepSize" if step_size is None else "--step-size")
        h, t_end = exp.step, exp.stop
        every_steps = 0
        if checkpoint_every is not None:
            if not (0 < checkpoint_every < float("inf")):
                raise CosimError(f"--checkpoint-every {checkpoint_every!r}: expected a time > 0 s")
            every_steps = max(1, int(round(checkpoint_every / h)))
        desc.experiment = exp
        if on_description:
            on_description(desc)
        from . import fmu_log

        shown = fmu_log.level_index(log_level)
        messages: List[fmu_log.LogMessage] = []

        def on_log(msg):
            messages.append(msg)
            if msg.status >= shown:
                print(msg.line(), file=sys.stderr)

        log_file = out_csv.with_suffix(".log") if out_csv is not None else None
        failed = True
        try:
            ck_path = out_csv.with_name(out_csv.name + ".checkpoint") if out_csv is not None else None
            key = {"archive": ckpt.archive_digest(ssp) if (every_steps or resume) else None, "backend": backend,
                   "algorithm": algorithm, "stop": t_end, "step": h, "overrides": sorted(overrides or []),
                   "parameter_set": parameter_set, "record": record, "record_every": record_every, "format": fmt}
            blob = ckpt.load(ck_path, key) if resume else None
            units = build_units(desc, backend, tmp, on_log=on_log)
            master = None
            rec = None
            observer = None
            steps = 0
            try:
                master = Master(units, desc.connections, algorithm)
                if metrics is not None:
                    from .metrics_stream import StreamingMetrics

                    observer = StreamingMetrics(master.columns, **metrics)
                first = 0
                if blob is not None:
                    for n, u in units.items():
                        ckpt.restore_unit(u, blob["states"][n])
                    master._outs = blob["outs"]
                    first = blob["step"]
                    if fmt == "csv":
                        ckpt.cut_csv(out_csv, blob["rows"])  # a Parquet result: its recorder copies the rows
                    if blob["observer"] is not None and observer is not None:
                        import pickle

                        observer = pickle.loads(blob["observer"])
                if make_recorder is not None:
                    rec = make_recorder(master)
                else:
                    rec = file_recorder(out_csv, fmt, master.columns, master.column_units, master.boolean_columns,
                                        master.integer_columns, patterns=record, append=blob is not None,
                                        keep_rows=blob["rows"] if blob is not None else None)

                def save(k, outs):
                    getattr(rec, "flush", lambda: None)()
                    ckpt.save(ck_path, key=key, step=k, outs=outs, units=units, observer=observer,
                              rows=1 + k // int(record_every))

                timing["before_first_step_s"] = now() - started
                steps = master.run(desc.start_time, t_end, h, rec, progress, should_stop=should_stop,
                                   record_every=int(record_every), observer=observer, first_step=first,
                                   checkpoint=save if every_steps else None, checkpoint_every=every_steps)
                timing["stepping_s"] = now() - started - timing["before_first_step_s"]
            finally:
                # The last rows go to the writer first; it writes them (its last row group, the footer) on
                # the other core while the FMUs are freed and the extraction folder removed here.
                try:
                    if rec:
                        getattr(rec, "flush", lambda: None)()
                finally:
                    try:
                        for u in units.values():
                            if not getattr(u, "failed", False):  # after fmi2Fatal only freeing would be allowed
                                u.terminate()
                        extraction.cleanup()
                    finally:
                        if rec:
                            rec.close()
            if every_steps and ck_path.exists():
                ck_path.unlink()  # the run is complete
            result = RunResult(out_csv, steps, t_end, h, loop=master.loop_used, loop_note=master.loop_fallback,
                               timing=timing)
            if observer is not None:
                result.metrics = observer.result()
            failed = False
        finally:
            if make_recorder is None and log_file is not None:
                if failed or any(m.status >= 1 for m in messages):
                    out_csv.parent.mkdir(parents=True, exist_ok=True)
                    log_file.write_text("".join(m.line() + "\n" for m in messages)
                                        or "(the FMUs logged no message)\n")
                elif log_file.exists():
                    log_file.unlink()
    # (the extraction folder is removed by now)
    timing["after_last_step_s"] = now() - started - timing["before_first_step_s"] - timing["stepping_s"]
    return result
