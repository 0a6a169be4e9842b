"""Run the project's ``.ssp`` archives unchanged in third-party masters: libcosim and Ecos.

Both write the same CSV as our runner (:func:`cosim.master.simulate`): the
columns of :attr:`cosim.master.Master.columns` (components in SSD order,
outputs in modelDescription order), header ``Component.var [unit]``, values
as ``repr`` floats, Booleans as 0/1, one row per communication point from
``t = 0`` (the outputs after initialisation) to the stop time.  Row ``k`` of
every file is communication point ``k``; its time is written as
``t0 + k h`` like ours, so files compare column by column and row by row.

libcosim (``libcosimpy``)
    :func:`run_libcosim` hands the archive to
    ``CosimExecution.from_ssp_file`` without a step size: libcosim takes it
    from the ``osp:FixedStepAlgorithm baseStepSize`` annotation and applies
    the component-level parameter bindings itself.  Reals and Integers are
    recorded by a time-series observer (exact doubles; its sample of step 0
    is the state after initialisation), Booleans by a file observer
    restricted by a ``LogConfig.xml`` to the Boolean outputs (written 0/1).
Ecos (``ecospy``)
    :func:`run_ecos` opens the archive with ``EcosSimulation(step_size,
    ssp_path)``.  Ecos applies the archive's parameter bindings only for the
    parameter set named in ``init(parameter_set=...)``; the archive's single
    set name (the scenario) is passed.  ecospy has no way to take the step
    size from the SSD, so the annotation's value (read by
    :func:`cosim.ssp_read.open_ssp`) is passed.  ``ecospy``'s library needs
    ``libtbb.so.12``: :func:`load_ecospy` finds it on the system (Debian
    ``libtbb12``) or in the PyPI ``tbb`` wheel (``<prefix>/lib``) and preloads
    it, so no ``LD_LIBRARY_PATH`` is needed.

Clocks
------
The three masters implement the same Jacobi scheme (inputs from the outputs
at ``t_k``, all units step, outputs at ``t_{k+1}``; libcosim transfers the
outputs read after ``exitInitializationMode`` before the first step) but
pass different floating-point times to ``fmi2DoStep``:

* ours: ``t_k = t0 + k h``, ``dt = h``;
* libcosim: integer nanoseconds, ``t_k = (k h_ns) / 1e9`` and
  ``dt = t_{k+1} - t_k`` (an ulp or so off ``h``);
* Ecos: accumulated, ``t_{k+1} = t_k + h``, ``dt = h``.

:func:`reference_run` is our Jacobi master with any of these clocks; with
the third-party master's clock it reproduces that master bit for bit, which
shows that the clock is the only difference.
"""
from __future__ import annotations

import csv
import ctypes
import gc
import math
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

from .errors import CosimError
from .record import CSVRecorder

CLOCKS = ("ours", "libcosim", "ecos")
_TYPES = ("Real", "Integer", "Boolean")


@dataclass
class Layout:
    """What a run of an archive records.

    Attributes
    ----------
    components : list of str
        Instance names in SSD order.
    outputs : dict
        Instance -> list of (variable, FMI type, unit) in modelDescription order.
    start_time, stop_time, step_size : float
        The DefaultExperiment (``stop_time`` may be None).
    parameter_sets : list of str
        Names of the parameter sets bound in the archive.
    """

    components: List[str]
    outputs: Dict[str, List[Tuple[str, str, str]]]
    start_time: float
    stop_time: Optional[float]
    step_size: float
    parameter_sets: List[str] = field(default_factory=list)

    @property
    def columns(self) -> List[str]:
        """``Component.var`` in the order of :attr:`cosim.master.Master.columns`."""
        return [f"{c}.{v}" for c in self.components for v, _, _ in self.outputs[c]]

    @property
    def units(self) -> List[str]:
        return [u for c in self.components for _, _, u in self.outputs[c]]

    def steps(self, stop_time: Optional[float] = None) -> int:
        """Number of communication steps up to ``stop_time`` (default: the DefaultExperiment's)."""
        t_end = stop_time if stop_time is not None else self.stop_time
        if t_end is None:
            raise CosimError("no stop time: the archive's DefaultExperiment has none and none was given")
        n = int(round((t_end - self.start_time) / self.step_size))
        if n < 1:
            raise CosimError(f"stop time {t_end!r} s gives no step of {self.step_size!r} s")
        return n


def layout(ssp) -> Layout:
    """Read an archive's components, outputs and experiment (with our checked reader).

    Parameters
    ----------
    ssp : path-like
        The ``.ssp`` archive.

    Returns
    -------
    Layout
    """
    from fmpy import read_model_description

    from .ssp_read import open_ssp

    with tempfile.TemporaryDirectory(prefix="hmi_layout_") as tmp:
        desc = open_ssp(ssp, tmp)
        outputs = {}
        for name, comp in desc.components.items():
            md = read_model_description(str(comp.fmu), validate=False)
            outputs[name] = [(v.name, v.type, v.unit or (v.declaredType.unit if v.declaredType else "") or "")
                             for v in md.modelVariables if v.causality == "output" and v.type in _TYPES]
    if not desc.step_size:
        raise CosimError(f"{Path(ssp).name}: no step size annotation (osp:FixedStepAlgorithm baseStepSize)")
    return Layout(list(desc.components), outputs, desc.start_time, desc.stop_time, desc.step_size,
                  list(desc.parameter_sets))


def _header(columns: Sequence[str], units: Sequence[str]) -> List[str]:
    return ["time [s]"] + [f"{c} [{u}]" if u else c for c, u in zip(columns, units)]


def _cell(type_: str, value) -> str:
    if type_ == "Real":
        return repr(float(value))
    if type_ == "Integer":
        return str(int(value))
    return "1" if value else "0"


def _write(out_csv, lay: Layout, n: int, columns: Sequence[Sequence]) -> Path:
    """Write ``columns`` (one sequence of n+1 values per output) in our CSV format.

    The text is that of :class:`cosim.record.CSVRecorder`: ``repr`` floats,
    Integers as decimal, Booleans 0/1, time ``t0 + k h``.
    """
    out_csv = Path(out_csv)
    out_csv.parent.mkdir(parents=True, exist_ok=True)
    types = [t for c in lay.components for _, t, _ in lay.outputs[c]]
    with open(out_csv, "w", newline="") as f:
        csv.writer(f).writerow(_header(lay.columns, lay.units))
        for k in range(n + 1):
            f.write(",".join([repr(lay.start_time + k * lay.step_size)]
                             + [_cell(t, col[k]) for t, col in zip(types, columns)]) + "\n")
    return out_csv


# --------------------------------------------------------------------------- libcosim
def _libcosim_samples(observer, slave: int, ref: int, type_: str, n: int):
    """All n+1 samples (steps 0..n) of one variable from a libcosim time-series observer.

    libcosimpy's ``time_series_*_samples`` drops a sample whenever a step
    number is 0 (it trims by counting zeros), i.e. always the first one; this
    calls the C function and trusts its returned count.
    """
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy._internal import libcosimc, wrap_function

    ctype = ctypes.c_double if type_ == "Real" else ctypes.c_int
    fname = "cosim_observer_slave_get_real_samples" if type_ == "Real" else \
        "cosim_observer_slave_get_integer_samples"
    m = n + 1
    fn = wrap_function(lib=libcosimc(), funcname=fname,
                       argtypes=[ctypes.POINTER(CosimObserver), ctypes.c_int, ctypes.c_uint32, ctypes.c_int64,
                                 ctypes.c_size_t, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p],
                       restype=ctypes.c_int64)
    values, steps, times = (ctype * m)(), (ctypes.c_int64 * m)(), (ctypes.c_int64 * m)()
    got = fn(observer.ptr(), slave, ref, 0, m, values, steps, times)
    if got != m:
        raise CosimError(f"libcosim returned {got} samples of slave {slave} variable {ref}, expected {m}")
    return values[:], steps[:], times[:]


def _libcosim_file_observer(log_dir: Path, cfg: Path):
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy._internal import libcosimc, wrap_function

    create = wrap_function(lib=libcosimc(), funcname="cosim_file_observer_create_from_cfg",
                           argtypes=[ctypes.c_char_p, ctypes.c_char_p], restype=ctypes.POINTER(CosimObserver))
    ptr = create(str(log_dir).encode(), str(cfg).encode())
    if not ptr:
        raise CosimError("libcosim: could not create the file observer for the Boolean outputs")
    return CosimObserver(CosimObserver._CosimObserver__create_key, ptr)


def run_libcosim(ssp, out_csv, stop_time: Optional[float] = None) -> Path:
    """Run an archive unchanged in libcosim and write our CSV.

    Parameters
    ----------
    ssp : path-like
        The ``.ssp`` archive, given to libcosim as is (step size from its OSP
        annotation, parameter bindings applied by libcosim).
    out_csv : path-like
        Result file.
    stop_time : float, optional
        Default: the archive's DefaultExperiment stop time.

    Returns
    -------
    pathlib.Path
        ``out_csv``.

    Raises
    ------
    CosimError
        When libcosim cannot load or run the archive, or its clock is not the
        annotated step grid.
    """
    from libcosimpy.CosimEnums import CosimVariableCausality, CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    ssp = Path(ssp).resolve()
    lay = layout(ssp)
    n = lay.steps(stop_time)
    h_ns = int(round(lay.step_size * 1e9))
    if abs(h_ns * 1e-9 - lay.step_size) > 1e-15:
        raise CosimError(f"step {lay.step_size!r} s is not a whole number of nanoseconds (libcosim's clock)")
    log_output_level(CosimLogLevel.WARNING)
    with tempfile.TemporaryDirectory(prefix="hmi_libcosim_") as tmp:
        tmp = Path(tmp)
        try:
            ex = CosimExecution.from_ssp_file(str(ssp))
        except AssertionError as err:
            raise CosimError(f"libcosim could not load {ssp.name}: {err}") from None
        ts = fo = None
        try:
            index = {info.name.decode(): info.index for info in ex.slave_infos()}
            refs: Dict[str, Dict[str, int]] = {}
            for comp in lay.components:
                if comp not in index:
                    raise CosimError(f"libcosim has no instance {comp!r} (has {sorted(index)})")
                refs[comp] = {v.name.decode(): v.reference for v in ex.slave_variables(index[comp])
                              if CosimVariableCausality(v.causality) == CosimVariableCausality.OUTPUT}
            ts = CosimObserver.create_time_series(buffer_size=n + 1)  # the default keeps 10000
            ex.add_observer(ts)
            bools = {c: [v for v, t, _ in lay.outputs[c] if t == "Boolean"] for c in lay.components}
            cfg = tmp / "LogConfig.xml"
            cfg.write_text('<?xml version="1.0" encoding="UTF-8"?>\n<simulators>\n' + "".join(
                f'  <simulator name="{c}" decimationFactor="1">'
                + "".join(f'<variable name="{v}"/>' for v in vs) + "</simulator>\n"
                for c, vs in bools.items() if vs) + "</simulators>\n")
            fo = _libcosim_file_observer(tmp / "log", cfg) if any(bools.values()) else None
            if fo is not None:
                ex.add_observer(fo)
            for comp in lay.components:
                for v, t, _ in lay.outputs[comp]:
                    if t != "Boolean":
                        vt = CosimVariableType.REAL if t == "Real" else CosimVariableType.INTEGER
                        if not ts.start_time_series(index[comp], refs[comp][v], vt):
                            raise CosimError(f"libcosim cannot observe {comp}.{v}")
            if not ex.simulate_until(int(round(lay.start_time * 1e9)) + n * h_ns):
                from libcosimpy._internal import get_last_error_message
                raise CosimError(f"libcosim run of {ssp.name} failed: {get_last_error_message()}")
            status = ex.status().current_time
            if status != int(round(lay.start_time * 1e9)) + n * h_ns:
                raise CosimError(f"libcosim stopped at {status} ns, expected {n} steps of {h_ns} ns")
            columns: Dict[str, Sequence] = {}
            for comp in lay.components:
                for v, t, _ in lay.outputs[comp]:
                    if t == "Boolean":
                        continue
                    values, steps, times = _libcosim_samples(ts, index[comp], refs[comp][v], t, n)
                    if steps != list(range(n + 1)) or times[1] - times[0] != h_ns:
                        raise CosimError(f"libcosim's samples of {comp}.{v} are not one per step of {h_ns} ns")
                    columns[f"{comp}.{v}"] = values
        finally:
            # Free the FMUs and the observers (which flushes the file observer) now,
            # not at interpreter exit.
            del ex
            ts = fo = None
            gc.collect()
        for comp, vs in bools.items():
            if not vs:
                continue
            files = sorted((tmp / "log").glob(f"{comp}_*.csv"))
            if len(files) != 1:
                raise CosimError(f"libcosim's file observer wrote {len(files)} files for {comp}")
            with open(files[0], newline="") as f:
                rows = list(csv.reader(f))
            head = rows[0]
            body = rows[1:]
            if len(body) != n + 1 or [int(r[1]) for r in body] != list(range(n + 1)):
                raise CosimError(f"libcosim's Boolean log of {comp} has {len(body)} rows, expected {n + 1}")
            for v in vs:
                j = head.index(v)
                columns[f"{comp}.{v}"] = [r[j].strip() in ("1", "true") for r in body]
    return _write(out_csv, lay, n, [columns[c] for c in lay.columns])


# --------------------------------------------------------------------------- Ecos
def _tbb_candidates() -> List[Path]:
    """Where a ``libtbb.so.12`` may be: the PyPI ``tbb`` wheel's files, then ``<prefix>/lib``."""
    found = []
    try:
        from importlib.metadata import PackageNotFoundError, distribution

        try:
            dist = distribution("tbb")
            for f in dist.files or []:
                if f.name == "libtbb.so.12":
                    found.append(Path(dist.locate_file(f)).resolve())
        except PackageNotFoundError:
            pass
    except ImportError:  # pragma: no cover
        pass
    for prefix in dict.fromkeys((sys.prefix, sys.base_prefix)):
        found.append(Path(prefix) / "lib" / "libtbb.so.12")
    return [p for p in dict.fromkeys(found) if p.is_file()]


def load_ecospy():
    """Import ``ecospy``, preloading ``libtbb.so.12`` when the system does not provide it.

    ``ecospy``'s ``libecosc.so`` needs ``libtbb.so.12`` (oneTBB) and has no
    RPATH.  If the dynamic loader cannot find it (no Debian ``libtbb12``),
    the copy shipped by the PyPI ``tbb`` wheel is loaded with
    ``RTLD_GLOBAL`` first; the loader then resolves ``libecosc.so``'s
    dependency to it by its soname, without ``LD_LIBRARY_PATH``.

    Returns
    -------
    module
        ``ecospy``.

    Raises
    ------
    CosimError
        When no ``libtbb.so.12`` can be found.
    """
    try:
        ctypes.CDLL("libtbb.so.12", mode=ctypes.RTLD_GLOBAL)
    except OSError:
        candidates = _tbb_candidates()
        if not candidates:
            raise CosimError("Ecos (ecospy) needs libtbb.so.12: install the PyPI package 'tbb' into this "
                             "environment or Debian's libtbb12 (apt-get install libtbb12)") from None
        ctypes.CDLL(str(candidates[0]), mode=ctypes.RTLD_GLOBAL)
    import ecospy

    return ecospy


def run_ecos(ssp, out_csv, stop_time: Optional[float] = None, parameter_set: Optional[str] = None) -> Path:
    """Run an archive unchanged in Ecos and write our CSV.

    Parameters
    ----------
    ssp : path-like
        The ``.ssp`` archive, given to Ecos as is.
    out_csv : path-like
        Result file.
    stop_time : float, optional
        Default: the archive's DefaultExperiment stop time.
    parameter_set : str, optional
        The parameter set Ecos applies (it applies no binding without one);
        default: the archive's only set.

    Returns
    -------
    pathlib.Path
        ``out_csv``.

    Raises
    ------
    CosimError
        When Ecos cannot load, initialise or step the archive, or the archive
        has several parameter sets and none was chosen.
    """
    ssp = Path(ssp).resolve()
    lay = layout(ssp)
    n = lay.steps(stop_time)
    if parameter_set is None:
        if len(lay.parameter_sets) > 1:
            raise CosimError(f"{ssp.name} binds parameter sets {lay.parameter_sets}; choose one")
        parameter_set = lay.parameter_sets[0] if lay.parameter_sets else None
    elif parameter_set not in lay.parameter_sets:
        # Ecos silently applies nothing for an unknown name
        raise CosimError(f"{ssp.name} has no parameter set {parameter_set!r} (has {lay.parameter_sets})")
    ecospy = load_ecospy()
    ecospy.EcosLib.set_log_level("warn")
    try:
        sim = ecospy.EcosSimulation(step_size=lay.step_size, ssp_path=str(ssp))
    except Exception as err:
        raise CosimError(f"Ecos could not load {ssp.name}: {err}") from None
    try:
        if not sim.init(lay.start_time, parameter_set):
            raise CosimError(f"Ecos could not initialise {ssp.name}: {ecospy.EcosLib.get_last_error()}")
        readers = []
        for comp in lay.components:
            for v, t, _ in lay.outputs[comp]:
                ident = f"{comp}::{v}".encode()
                if t == "Real":
                    readers.append((sim._get_real, ident, ctypes.c_double()))
                elif t == "Integer":
                    readers.append((sim._get_integer, ident, ctypes.c_int()))
                else:
                    readers.append((sim._get_bool, ident, ctypes.c_bool()))
        handle = sim.sim
        rows = []

        def sample():
            row = []
            for get, ident, buf in readers:
                if not get(handle, ident, ctypes.byref(buf)):
                    raise CosimError(f"Ecos: cannot read {ident.decode()}: {ecospy.EcosLib.get_last_error()}")
                row.append(buf.value)
            rows.append(row)

        sample()
        for k in range(n):
            t = sim.step(1)
            if not math.isfinite(t):
                raise CosimError(f"Ecos step {k} of {ssp.name} failed: {ecospy.EcosLib.get_last_error()}")
            sample()
        end = sim.get_time()
        if abs(end - (lay.start_time + n * lay.step_size)) > 1e-6 * lay.step_size:
            raise CosimError(f"Ecos stopped at {end!r} s, expected {n} steps of {lay.step_size!r} s")
        sim.terminate()
    finally:
        sim.free()
        gc.collect()
    return _write(out_csv, lay, n, list(zip(*rows)))


# --------------------------------------------------------------------------- comparison
def clock(name: str, t0: float, h: float):
    """The ``(t_k, dt_k)`` a master passes to ``fmi2DoStep`` at step ``k``.

    Parameters
    ----------
    name : {"ours", "libcosim", "ecos"}
    t0, h : float
        Start time and step, s.

    Returns
    -------
    callable
        ``k -> (t_k, dt_k)``; for ``"ecos"`` it must be called for k = 0, 1, ... in order.
    """
    if name == "ours":
        return lambda k: (t0 + k * h, h)
    if name == "libcosim":
        t0_ns, h_ns = int(round(t0 * 1e9)), int(round(h * 1e9))

        def ns(k):
            return (t0_ns + k * h_ns) / 1e9

        return lambda k: (ns(k), ns(k + 1) - ns(k))
    if name == "ecos":
        state = {"k": 0, "t": t0}

        def ecos(k):
            if k != state["k"]:
                raise ValueError("the Ecos clock is accumulated: call it for k = 0, 1, ... in order")
            t = state["t"]
            state["t"], state["k"] = t + h, k + 1
            return t, h

        return ecos
    raise CosimError(f"unknown clock {name!r}; choose one of {', '.join(CLOCKS)}")


def reference_run(ssp, out_csv, clock_name: str = "ours", stop_time: Optional[float] = None) -> Path:
    """Our fmpy-based Jacobi master, passing the times of another master's clock to the FMUs.

    Parameters
    ----------
    ssp : path-like
        The archive.
    out_csv : path-like
        Result file (our format).
    clock_name : {"ours", "libcosim", "ecos"}
        See :func:`clock`; ``"ours"`` equals :func:`cosim.master.simulate`.
    stop_time : float, optional
        Default: the DefaultExperiment stop time.

    Returns
    -------
    pathlib.Path
    """
    from .master import Master, build_units
    from .ssp_read import open_ssp

    with tempfile.TemporaryDirectory(prefix="hmi_ref_") as tmp:
        desc = open_ssp(ssp, tmp)
        h = desc.step_size
        lay = layout(ssp)
        n = lay.steps(stop_time)
        tick = clock(clock_name, desc.start_time, h)
        units = build_units(desc, "fmu", Path(tmp))
        try:
            m = Master(units, desc.connections, "jacobi")
            if m.columns != lay.columns:
                raise CosimError("column layout differs from the master's")
            ordered = [units[x] for x in m.names]
            outs = [u.outputs() for u in ordered]
            rec = CSVRecorder(out_csv, m.columns, m.column_units, boolean_columns=m.boolean_columns,
                              integer_columns=m.integer_columns)

            def row(outs):
                return [v for o in outs for v in o]

            try:
                rec.write(desc.start_time, row(outs))
                for k in range(n):
                    t, dt = tick(k)
                    for d, u in enumerate(ordered):
                        u.set_inputs(m._inputs(d, outs))
                    for u in ordered:
                        u.step(t, dt)
                    outs = [u.outputs() for u in ordered]
                    rec.write(desc.start_time + (k + 1) * h, row(outs))
            finally:
                rec.close()
        finally:
            for u in units.values():
                u.terminate()
    return Path(out_csv)


@dataclass
class Agreement:
    """Column-by-column comparison of two result files.

    Attributes
    ----------
    rows : int
        Rows compared (both files must have the same number).
    max_abs : dict
        Column -> largest absolute difference.
    worst : str
        The column with the largest difference.
    first_row : dict
        Column -> first row index whose difference exceeds ``tol`` (columns within ``tol`` absent).
    tol : float
    """

    rows: int
    max_abs: Dict[str, float]
    worst: str
    first_row: Dict[str, int]
    tol: float

    @property
    def max(self) -> float:
        return self.max_abs[self.worst] if self.worst else 0.0

    @property
    def ok(self) -> bool:
        return not self.first_row


def compare(a_csv, b_csv, tol: float = 1e-9) -> Agreement:
    """Compare two result files of the same layout column by column.

    Parameters
    ----------
    a_csv, b_csv : path-like
    tol : float
        Absolute tolerance for :attr:`Agreement.first_row`.

    Returns
    -------
    Agreement

    Raises
    ------
    CosimError
        If the headers or the number of rows differ.
    """
    import numpy as np

    with open(a_csv, newline="") as fa, open(b_csv, newline="") as fb:
        ha, hb = next(csv.reader(fa)), next(csv.reader(fb))
    if ha != hb:
        diff = [(x, y) for x, y in zip(ha, hb) if x != y][:3]
        raise CosimError(f"headers differ ({len(ha)} vs {len(hb)} columns; first differences {diff})")
    from .record import read_csv

    a, b = read_csv(a_csv), read_csv(b_csv)
    rows = len(a["time"])
    if len(b["time"]) != rows:
        raise CosimError(f"{rows} rows vs {len(b['time'])} rows")
    max_abs, first = {}, {}
    for col in a:
        d = np.abs(a[col] - b[col])
        d = np.where(np.isnan(a[col]) & np.isnan(b[col]), 0.0, d)
        max_abs[col] = float(np.nanmax(np.where(np.isnan(d), np.inf, d))) if rows else 0.0
        bad = np.flatnonzero(~(d <= tol))
        if bad.size:
            first[col] = int(bad[0])
    worst = max(max_abs, key=max_abs.get) if max_abs else ""
    return Agreement(rows, max_abs, worst, first, tol)
