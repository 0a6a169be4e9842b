"""The master's inner loop in C (``native/cmaster.c``): one ctypes call per block of steps.

:meth:`cosim.engine.master.Master.run` hands the stepping of a run over FMUs to :class:`CLoop`
when it can serve (:func:`unsupported` says when not): the connection table is compiled once
into C structures (value references, source columns, factors and offsets, per FMI type), the
FMUs' own ``fmi2SetReal/.../fmi2DoStep/fmi2GetReal/...`` pointers (from the binaries fmpy
loaded, so a vendor's C FMU too) are passed in, and :meth:`CLoop.run` steps a block of
``n`` steps in C, writing one row per step (time and every output as doubles) into a numpy
buffer.  Python then hands that block to the recorder and the metrics in one piece.

The C loop performs the same calls in the same order with the same values as the Python
loop, so results are bit for bit equal (``tests/cosim/test_cloop.py``); the Python loop stays
the reference and serves everything the C loop does not:

* the direct runner (components in-process, no FMI);
* a ``clock`` replacing the step times (:mod:`cosim.thirdparty.compare`);
* a recorder or observer without ``write_rows`` (the chunk entry point);
* ``COSIM_MASTER=python`` in the environment (force the reference loop), or the library
  missing and not buildable (no gcc).

The library is ``build/native/cmaster.so``, built by ``make`` (``src/cosim/engine/native``)
and, when missing or older than its source, on first use.
"""
from __future__ import annotations

import ctypes
import os
import subprocess
from pathlib import Path
from typing import List, Optional, Sequence

import numpy as np

from ..errors import SimulationError

NATIVE = Path(__file__).resolve().parent / "native"
ROOT = Path(__file__).resolve().parents[3]
LIBRARY = ROOT / "build" / "native" / "cmaster.so"
TYPES = ("Real", "Integer", "Boolean")
_STEP, _GET, _SET = 0, 1, 4
#: Steps per call into C at most (the stop flag is polled between blocks).
BLOCK = 512

_P = ctypes.c_void_p
_T3 = _P * 3
_I3 = ctypes.c_int * 3


class _Unit(ctypes.Structure):
    """Mirror of ``cm_unit`` in cmaster.c."""

    _fields_ = [("comp", _P), ("get", _T3), ("set", _T3), ("do_step", _P),
                ("n_out", _I3), ("out_vr", _T3), ("out_col", _T3),
                ("n_in", _I3), ("in_vr", _T3), ("in_src", _T3), ("in_factor", _T3), ("in_offset", _T3),
                ("in_scaled", _T3), ("in_cache", _T3), ("rbuf", _P), ("ibuf", _P), ("discrete_set", ctypes.c_int)]


_STOP_CB = ctypes.CFUNCTYPE(ctypes.c_int)
_lib = None
_lib_error: Optional[str] = None


def _build() -> None:
    subprocess.run(["make", "-s", "-C", str(NATIVE), f"OUT={LIBRARY.parent}"], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


def library():
    """The loaded ``cmaster.so`` (built when missing or stale), or None with :data:`_lib_error` set."""
    global _lib, _lib_error
    if _lib is not None or _lib_error is not None:
        return _lib
    src = NATIVE / "cmaster.c"
    try:
        if not LIBRARY.exists() or LIBRARY.stat().st_mtime < src.stat().st_mtime:
            _build()
        lib = ctypes.CDLL(str(LIBRARY))  # CDLL: the GIL is released; our FMUs' doStep takes it back
        lib.cm_run.restype = ctypes.c_int64
        lib.cm_run.argtypes = [_P, ctypes.c_int, _P, ctypes.c_int, ctypes.c_double, ctypes.c_double,
                               ctypes.c_int64, ctypes.c_int64, _P, ctypes.c_int, _P, _P, _P, _P, _P]
        lib.cm_unit_size.restype = ctypes.c_size_t
        if lib.cm_unit_size() != ctypes.sizeof(_Unit):
            raise OSError("cm_unit and its ctypes mirror differ in size")
    except (OSError, subprocess.CalledProcessError, FileNotFoundError) as err:
        _lib_error = f"the C master loop is unavailable ({err}); the Python loop runs"
        return None
    _lib = lib
    return lib


def unsupported(master, recorder, observer, clock) -> Optional[str]:
    """Why the C loop cannot run this master (None when it can)."""
    if os.environ.get("COSIM_MASTER", "") == "python":
        return "COSIM_MASTER=python"
    if clock is not None:
        return "a clock replacing the step times"
    for n, u in master.units.items():
        if not hasattr(u, "_raw"):
            return f"{n} is not an FMU (the direct runner)"
    for what, obj in (("recorder", recorder), ("observer", observer)):
        if obj is not None and not hasattr(obj, "write_rows"):
            return f"the {what} has no write_rows"
    if library() is None:
        return _lib_error
    return None


def address(fn) -> int:
    """The address of a ctypes foreign function (to pass it to a C loop)."""
    return ctypes.cast(fn, _P).value


class CLoop:
    """A master's connection table compiled for ``cm_run``.

    Parameters
    ----------
    master : :class:`cosim.engine.master.Master`
        Its units must all be :class:`cosim.engine.units.FMUUnit` (bound inputs).
    """

    def __init__(self, master):
        self.lib = library()
        self.master = master
        units = [master.units[n] for n in master.names]
        self.units = units
        offsets = np.cumsum([0] + [len(u.output_names) for u in units])
        self.ncols = int(offsets[-1])
        self._keep: List[object] = []  # the arrays the C structures point into
        self._c = (_Unit * len(units))()
        self.col_types: List[str] = []
        for i, u in enumerate(units):
            self.col_types += [t for _, t in u.output_names]
            self._compile(self._c[i], u, int(offsets[i]), master.feeds[i], offsets)
        self._order = np.array([master.names.index(n) for n in master.order], dtype=np.intc)
        self.gs = master.algorithm == "gauss-seidel"
        self.vals = np.zeros(self.ncols)
        self._err = np.zeros(4, dtype=np.int64)
        #: when an array of ``3 x units`` zeros (:meth:`profile`), the seconds spent per unit in
        #: setting inputs, fmi2DoStep and getting outputs, accumulated by the C loop
        self.prof: Optional[np.ndarray] = None
        if os.environ.get("COSIM_MASTER_PROFILE"):
            self.profile()

    def profile(self) -> None:
        """Time every call from now on (about 0.1 us a call more; for the bench)."""
        self.prof = np.zeros(3 * len(self.units))

    def _arr(self, values, dtype) -> int:
        a = np.ascontiguousarray(np.array(values, dtype=dtype))
        if a.size == 0:
            a = np.zeros(1, dtype=dtype)
        self._keep.append(a)
        return a.ctypes.data

    def _compile(self, cu: _Unit, u, first_col: int, feeds, offsets) -> None:
        cu.comp = u.fmu.component.value if hasattr(u.fmu.component, "value") else u.fmu.component
        cu.do_step = address(u._raw["fmi2DoStep"])
        variables = {v.name: v for v in u.md.modelVariables}
        largest = 1
        for j, t in enumerate(TYPES):
            cu.get[j] = address(u._raw["fmi2Get" + t])
            cu.set[j] = address(u._raw["fmi2Set" + t])
            out = [(variables[n].valueReference, first_col + p) for p, (n, tt) in enumerate(u.output_names) if tt == t]
            cu.n_out[j] = len(out)
            cu.out_vr[j] = self._arr([vr for vr, _ in out], np.uintc)
            cu.out_col[j] = self._arr([c for _, c in out], np.intc)
            # feeds in connection order, those of this type (as FMUUnit.bind_inputs groups them)
            ins = [(u._in_vr[p], int(offsets[s]) + k, f, o) for p, s, k, f, o in feeds if u._in_type[p] == t]
            cu.n_in[j] = len(ins)
            cu.in_vr[j] = self._arr([x[0] for x in ins], np.uintc)
            cu.in_src[j] = self._arr([x[1] for x in ins], np.intc)
            cu.in_factor[j] = self._arr([x[2] for x in ins], np.float64)
            cu.in_offset[j] = self._arr([x[3] for x in ins], np.float64)
            cu.in_scaled[j] = self._arr([int(f != 1.0 or o != 0.0) for *_, f, o in ins], np.intc)
            cu.in_cache[j] = self._arr([0] * len(ins), np.intc)
            largest = max(largest, len(out), len(ins))
        cu.rbuf = self._arr([0.0] * largest, np.float64)
        cu.ibuf = self._arr([0] * largest, np.intc)
        # the C loop keeps its own copy of the discrete inputs set last: it sets them at its first step
        cu.discrete_set = 0

    def load(self, outs: Sequence[Sequence]) -> None:
        """Set the current outputs (one list per unit, as :meth:`FMUUnit.outputs` gives)."""
        self.vals[:] = [float(v) for o in outs for v in o]

    def outs(self) -> List[list]:
        """The current outputs as the Python loop holds them (per unit; float, int, bool)."""
        conv = {"Real": float, "Integer": int, "Boolean": bool}
        vals = self.vals.tolist()
        out, c = [], 0
        for u in self.units:
            n = len(u.output_names)
            out.append([conv[t](v) for (_, t), v in zip(u.output_names, vals[c:c + n])])
            c += n
        return out

    def poll(self, should_stop) -> None:
        """Poll ``should_stop`` after every step: a :class:`~.stop_flag.StopFlag` is read in C, any
        other callable is called back (once a step, as the Python loop calls it)."""
        from .stop_flag import StopFlag

        self._flag, self._cb = None, None
        if isinstance(should_stop, StopFlag):
            self._flag = should_stop.address
        elif should_stop is not None:
            self._cb = _STOP_CB(lambda: int(bool(should_stop())))

    _flag = _cb = None

    def run(self, t0: float, h: float, k0: int, n: int, rows: Optional[np.ndarray]) -> int:
        """Steps ``k0 .. k0 + n - 1``; rows into ``rows`` (``n x (1 + ncols)``, or None).

        Returns the number of complete steps: ``n``, fewer when a stop was asked (:attr:`stopped`)
        or a call failed (the complete steps are in ``rows[:done]`` and :attr:`failure` holds the
        error to raise after recording them).
        """
        self.failure = None
        done = self.lib.cm_run(ctypes.addressof(self._c), len(self.units), self._order.ctypes.data, int(self.gs),
                               t0, h, k0, n, self.vals.ctypes.data, self.ncols,
                               None if rows is None else rows.ctypes.data, self._err.ctypes.data,
                               self._flag, None if self._cb is None else address(self._cb),
                               None if self.prof is None else self.prof.ctypes.data)
        self.stopped = int(self._err[0]) == -2
        for u in self.units:
            u._discrete_set = False  # the unit's own copy is stale: a later Python loop sets them again
        if int(self._err[0]) >= 0:
            d, what, status, k = (int(x) for x in self._err)
            self.failure = self._error(self.units[d], what, status, t0 + k * h)
        return int(done)

    @staticmethod
    def _error(u, what: int, status: int, t: float) -> SimulationError:
        """The error the Python loop raises for the same failed call (:class:`cosim.engine.units.FMUUnit`)."""
        detail = "; ".join(u.messages[-3:])
        if what == _STEP:
            u.failed = status == 4  # fmi2Fatal
            return SimulationError(f"{u.name}: step at t={t!r} refused (status {status}): "
                                   f"{detail or f'status {status}'}")
        call = ("fmi2Get" if what < _SET else "fmi2Set") + TYPES[(what - _GET) % 3]
        return SimulationError(f"{u.name}: {call} failed: {detail or 'no message'}")

