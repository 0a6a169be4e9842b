"""The two kinds of simulation unit a master steps: an FMU (through fmpy) or a component in-process.

Both expose the same small interface so that one master loop drives either:
``output_names``/``input_names`` (with FMI types), :meth:`outputs` (all
outputs, in order), :meth:`set_inputs`, :meth:`step`, :meth:`terminate`.
The FMU unit makes one ``fmi2GetReal``/``fmi2GetBoolean``/... call per type
and step, with value-reference arrays and ctypes buffers built once.
"""
from __future__ import annotations

import ctypes
import operator
from pathlib import Path
from typing import Dict, List, Sequence, Tuple

from ..errors import CosimError, SimulationError


def _one_line(err: Exception) -> str:
    text = " ".join(str(err).split())
    return text[:300] or type(err).__name__


def _one(k: int):
    """Like ``operator.itemgetter(k)``, but a 1-tuple (one value of a type is still a sequence)."""
    def pick(values):
        return (values[k],)
    return pick


def _bad_input(err: SimulationError) -> SimulationError:
    """A refusal before the first step is a problem of the input (exit code 2), not of the run (3)."""
    err.exit_code = 2
    return err

TYPES = ("Real", "Integer", "Boolean")
# What a value looks like after a round trip through FMI (a C double, int or fmi2Boolean).
_CONVERT = {"Real": float, "Integer": int, "Boolean": bool}


class DirectUnit:
    """A plain-Python component stepped in-process (no FMI).

    Parameters
    ----------
    name : str
        Instance name.
    cls : type
        A subclass of :class:`interface.Component`.
    parameters : dict
        Parameter values; the rest keep their start values.
    """

    def __init__(self, name: str, cls, parameters: Dict[str, object]):
        from interface import ComponentError

        self.name = name
        signals = cls.SIGNALS
        self.output_names = [(s.name, s.type) for s in signals if s.causality == "output" and s.type in TYPES]
        self.input_names = [(s.name, s.type) for s in signals if s.causality == "input" and s.type in TYPES]
        self.units = {s.name: s.unit for s in signals}
        try:
            self.model = cls(**parameters)
        except ComponentError as err:
            raise _bad_input(SimulationError(f"{name}: initialisation refused: {err}")) from None
        self._out_conv = [(n, _CONVERT[t]) for n, t in self.output_names]
        self._in = [n for n, _ in self.input_names]
        # one attrgetter call reads every output; operator.call applies the converters in C
        names = [n for n, _ in self._out_conv]
        self._convs = [c for _, c in self._out_conv]
        if len(names) > 1:
            self._get_outputs = operator.attrgetter(*names)
        else:
            self._get_outputs = lambda m, _n=tuple(names): tuple(getattr(m, n) for n in _n)

    def outputs(self) -> List:
        return list(map(operator.call, self._convs, self._get_outputs(self.model)))

    def bind_inputs(self, positions: Sequence[int]) -> None:
        """Fix which inputs :meth:`set_inputs` receives (positions in ``input_names``), once."""
        self._positions = list(positions)
        self._bound = [self._in[p] for p in positions]
        cls = type(self.model)
        # plain instance attributes (no property or other data descriptor on the class):
        # the values can go straight into the instance dict
        plain = hasattr(self.model, "__dict__") and not any(
            hasattr(type(getattr(cls, n, None)), "__set__") for n in self._bound)
        self._in_dict = self.model.__dict__ if plain else None

    def set_inputs(self, values: Sequence) -> None:
        d = self._in_dict
        if d is not None:
            d.update(zip(self._bound, values))
            return
        m = self.model
        for n, v in zip(self._bound, values):
            setattr(m, n, v)

    def step(self, t: float, dt: float) -> None:
        from interface import ComponentError

        try:
            self.model.do_step(t, dt)
        except ComponentError as err:
            raise SimulationError(f"{self.name}: step at t={t!r} refused: {err}") from None

    def terminate(self) -> None:
        pass


def _raw_functions(fmu) -> dict:
    """The FMU's own ctypes entry points for the per-step calls, without fmpy's Python wrapper."""
    from ctypes import POINTER, c_double, c_int, c_size_t, c_uint, c_void_p

    sig = {
        "fmi2GetReal": [c_void_p, POINTER(c_uint), c_size_t, POINTER(c_double)],
        "fmi2GetInteger": [c_void_p, POINTER(c_uint), c_size_t, POINTER(c_int)],
        "fmi2GetBoolean": [c_void_p, POINTER(c_uint), c_size_t, POINTER(c_int)],
        "fmi2SetReal": [c_void_p, POINTER(c_uint), c_size_t, POINTER(c_double)],
        "fmi2SetInteger": [c_void_p, POINTER(c_uint), c_size_t, POINTER(c_int)],
        "fmi2SetBoolean": [c_void_p, POINTER(c_uint), c_size_t, POINTER(c_int)],
        "fmi2DoStep": [c_void_p, c_double, c_double, c_int],
    }
    out = {}
    for name, argtypes in sig.items():
        f = ctypes.CFUNCTYPE(c_int, *argtypes)((name, fmu.dll))
        out[name] = f
    return out


class FMUUnit:
    """An FMI 2.0 co-simulation FMU loaded by fmpy.

    Parameters
    ----------
    name : str
        Instance name.
    fmu_path : path-like
        The ``.fmu`` file.
    parameters : dict
        Parameter values set before initialisation.
    unzip_dir : path-like
        Where to extract the FMU.
    start_time, stop_time : float
        For ``fmi2SetupExperiment``.
    on_log : callable, optional
        Receives every :class:`cosim.engine.fmu_log.LogMessage`.
    model_description : fmpy ModelDescription, optional
        The FMU's, when already read (:func:`cosim.ssp.read.open_ssp` reads it); else read here.
    """

    def __init__(self, name: str, fmu_path, parameters: Dict[str, object], unzip_dir, start_time: float,
                 stop_time: float, on_log=None, model_description=None):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        from . import fmu_log

        self.name = name
        self.messages: List[str] = []          # the texts, formatted with their arguments
        self.log: List[fmu_log.LogMessage] = []  # with instance, category and status
        md = model_description if model_description is not None else \
            read_model_description(str(fmu_path), validate=False)
        self.md = md
        variables = {v.name: v for v in md.modelVariables}
        self.units = {v.name: (v.unit or (v.declaredType.unit if v.declaredType else "") or "")
                      for v in md.modelVariables}
        self.output_names = [(v.name, v.type) for v in md.modelVariables
                             if v.causality == "output" and v.type in TYPES]
        self.input_names = [(v.name, v.type) for v in md.modelVariables
                            if v.causality == "input" and v.type in TYPES]
        if md.coSimulation is None:
            raise CosimError(f"{name}: {Path(fmu_path).name} is not a co-simulation FMU")
        try:
            directory = extract(str(fmu_path), unzipdir=str(Path(unzip_dir) / name))
            self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=directory,
                                 modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        except Exception as err:  # no binary for this platform, a corrupt one, a broken zip
            raise CosimError(f"{name}: cannot load {Path(fmu_path).name}: {_one_line(err)}") from None

        def log(msg):
            self.messages.append(msg.text)
            self.log.append(msg)
            if on_log is not None:
                on_log(msg)

        # the FMI logger is variadic: fmpy's native proxy formats each message with its arguments
        callbacks, self._log_key = fmu_log.callbacks(log, fmu_log.formats_messages(md.generationTool))
        self._callbacks = callbacks  # keep alive
        self._call("instantiate", lambda: self.fmu.instantiate(callbacks=callbacks, loggingOn=True))
        self._call("setupExperiment", lambda: self.fmu.setupExperiment(startTime=start_time, stopTime=stop_time))
        for pname, value in parameters.items():
            v = variables[pname]
            self._call(f"set parameter {pname}={value!r}", lambda v=v, value=value: self._set_one(v, value))
        self._call("enterInitializationMode", self.fmu.enterInitializationMode)
        self._call("exitInitializationMode", self.fmu.exitInitializationMode)
        self._raw = _raw_functions(self.fmu)
        self._out_arrays = self._arrays(self.output_names, variables)
        self._in_vr = [variables[n].valueReference for n, _ in self.input_names]
        self._in_type = [t for _, t in self.input_names]
        self._in_groups = []

    def _set_one(self, v, value):
        if v.type == "Real":
            self.fmu.setReal([v.valueReference], [float(value)])
        elif v.type == "Integer":
            self.fmu.setInteger([v.valueReference], [int(value)])
        elif v.type == "Boolean":
            self.fmu.setBoolean([v.valueReference], [bool(value)])
        else:
            self.fmu.setString([v.valueReference], [str(value)])

    def _arrays(self, names: List[Tuple[str, str]], variables):
        groups = []
        for t, ctype in (("Real", ctypes.c_double), ("Integer", ctypes.c_int), ("Boolean", ctypes.c_int)):
            vrs = [variables[n].valueReference for n, tt in names if tt == t]
            if vrs:
                getter = self._raw["fmi2Get" + t]
                groups.append((t, getter, (ctypes.c_uint * len(vrs))(*vrs), (ctype * len(vrs))(), len(vrs)))
        # positions: outputs are returned in declaration order, grouped reads are scattered back
        order = []
        for t, *_ in groups:
            order += [i for i, (_, tt) in enumerate(names) if tt == t]
        self._scatter = order
        self._identity_order = order == list(range(len(order)))
        return groups

    def _call(self, what: str, fn):
        """An FMI call of the set-up (instantiate to exitInitializationMode); a refusal is bad input."""
        try:
            return fn()
        except Exception as err:
            detail = "; ".join(m for m in self.messages[-3:]) or _one_line(err)
            raise _bad_input(SimulationError(f"{self.name}: {what} failed: {detail}")) from None

    def outputs(self) -> List:
        values = []
        comp = self.fmu.component
        for t, getter, vr, buf, n in self._out_arrays:
            if getter(comp, vr, n, buf) > 1:
                self._fail_call("fmi2Get" + t)
            values += [x != 0 for x in buf] if t == "Boolean" else buf[:]
        if self._identity_order:
            return values
        out = [None] * len(values)
        for pos, v in zip(self._scatter, values):
            out[pos] = v
        return out

    def _fail_call(self, what: str):
        detail = "; ".join(self.messages[-3:]) or "no message"
        raise SimulationError(f"{self.name}: {what} failed: {detail}")

    def bind_inputs(self, positions: Sequence[int]) -> None:
        """Fix which inputs :meth:`set_inputs` receives (positions in ``input_names``), once.

        Per FMI type: the value references as one ctypes array, a reused value buffer, and
        the picking of that type's values out of the list the master passes (nothing when
        every bound input has that type, else one ``itemgetter`` call in C).
        """
        self._in_groups = []
        self._discrete_set = False
        for t, ctype in (("Real", ctypes.c_double), ("Integer", ctypes.c_int), ("Boolean", ctypes.c_int)):
            idx = [k for k, p in enumerate(positions) if self._in_type[p] == t]
            if idx:
                setter = self._raw["fmi2Set" + t]
                vr = (ctypes.c_uint * len(idx))(*[self._in_vr[positions[k]] for k in idx])
                if idx == list(range(len(positions))):
                    pick = None
                elif len(idx) == 1:
                    pick = _one(idx[0])
                else:
                    pick = operator.itemgetter(*idx)
                self._in_groups.append((t, setter, pick, vr, (ctype * len(idx))(), len(idx)))

    def set_inputs(self, values: Sequence) -> None:
        """Set the bound inputs, one FMI call per type.

        Integer and Boolean inputs rarely change (a tracker's valid flag); their
        call is skipped while the values equal those already set, which the FMU
        holds (FMI 2.0: an input keeps its value until set again).
        """
        comp = self.fmu.component
        for t, setter, pick, vr, buf, n in self._in_groups:
            vals = values if pick is None else pick(values)
            if t == "Real":
                buf[:] = vals
            else:
                new = [int(v) for v in vals]
                if new == buf[:] and self._discrete_set:
                    continue
                buf[:] = new
            if setter(comp, vr, n, buf) > 1:
                self._fail_call("fmi2Set" + t)
        self._discrete_set = True

    failed = False

    def step(self, t: float, dt: float) -> None:
        status = self._raw["fmi2DoStep"](self.fmu.component, t, dt, 1)
        if status != 0:
            self.failed = status == 4  # fmi2Fatal
            detail = "; ".join(self.messages[-3:]) or f"status {status}"
            raise SimulationError(f"{self.name}: step at t={t!r} refused (status {status}): {detail}")

    def terminate(self) -> None:
        from . import fmu_log

        try:
            self.fmu.terminate()
        finally:
            self.fmu.freeInstance()
            fmu_log.release(self._log_key)
