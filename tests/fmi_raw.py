"""One FMU instance driven through its raw FMI 2.0 C functions (ctypes): every status is returned.

fmpy raises on any status above fmi2Warning; the state-machine tests and the fuzzer need the
status itself and the log messages, so this calls the binary directly.
"""
from __future__ import annotations

import ctypes
from ctypes import POINTER, byref, c_char_p, c_double, c_int, c_size_t, c_uint, c_void_p
from pathlib import Path
from typing import List, Optional, Sequence

from fmpy import extract, read_model_description
from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

OK, WARNING, DISCARD, ERROR, FATAL = range(5)
STATUS_NAMES = ("OK", "Warning", "Discard", "Error", "Fatal", "Pending")
CTYPES = {"Real": c_double, "Integer": c_int, "Boolean": c_int, "String": c_char_p}

_SIGS = {
    "fmi2Instantiate": (c_void_p, [c_char_p, c_int, c_char_p, c_char_p, c_void_p, c_int, c_int]),
    "fmi2FreeInstance": (None, [c_void_p]),
    "fmi2SetDebugLogging": (c_int, [c_void_p, c_int, c_size_t, POINTER(c_char_p)]),
    "fmi2SetupExperiment": (c_int, [c_void_p, c_int, c_double, c_double, c_int, c_double]),
    "fmi2EnterInitializationMode": (c_int, [c_void_p]),
    "fmi2ExitInitializationMode": (c_int, [c_void_p]),
    "fmi2Terminate": (c_int, [c_void_p]),
    "fmi2Reset": (c_int, [c_void_p]),
    "fmi2DoStep": (c_int, [c_void_p, c_double, c_double, c_int]),
    "fmi2CancelStep": (c_int, [c_void_p]),
    "fmi2GetRealStatus": (c_int, [c_void_p, c_int, POINTER(c_double)]),
    "fmi2GetBooleanStatus": (c_int, [c_void_p, c_int, POINTER(c_int)]),
    "fmi2GetStatus": (c_int, [c_void_p, c_int, POINTER(c_int)]),
    "fmi2GetFMUstate": (c_int, [c_void_p, POINTER(c_void_p)]),
    "fmi2SetFMUstate": (c_int, [c_void_p, c_void_p]),
    "fmi2FreeFMUstate": (c_int, [c_void_p, POINTER(c_void_p)]),
    "fmi2SerializedFMUstateSize": (c_int, [c_void_p, c_void_p, POINTER(c_size_t)]),
    "fmi2SerializeFMUstate": (c_int, [c_void_p, c_void_p, c_void_p, c_size_t]),
    "fmi2DeSerializeFMUstate": (c_int, [c_void_p, c_void_p, c_size_t, POINTER(c_void_p)]),
}
for _t in ("Real", "Integer", "Boolean", "String"):
    _SIGS[f"fmi2Get{_t}"] = (c_int, [c_void_p, POINTER(c_uint), c_size_t, c_void_p])
    _SIGS[f"fmi2Set{_t}"] = (c_int, [c_void_p, POINTER(c_uint), c_size_t, c_void_p])


def logging_callbacks(messages: list) -> fmi2CallbackFunctions:
    """FMI 2.0 callbacks whose logger appends ``(status, message)`` to ``messages``; no allocator."""

    def log(env, instance, status, category, message):
        messages.append((status, message.decode("utf-8", "replace")))

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(log)
    cb.allocateMemory = ctypes.cast(None, type(cb.allocateMemory))
    cb.freeMemory = ctypes.cast(None, type(cb.freeMemory))
    return cb


class Raw:
    """An FMU binary and at most one live instance of it.

    Parameters
    ----------
    fmu : path-like
        The ``.fmu`` file (or an extracted folder with ``unzipped``).
    unzip_dir : path-like
        Where to extract it (ignored when ``unzipped`` is given).
    unzipped : path-like, optional
        An already extracted FMU.
    """

    def __init__(self, fmu, unzip_dir=None, unzipped=None):
        self.md = read_model_description(str(fmu), validate=False)
        self.dir = Path(unzipped) if unzipped else Path(extract(str(fmu), unzipdir=str(unzip_dir)))
        ident = self.md.coSimulation.modelIdentifier
        self.lib = ctypes.CDLL(str(self.dir / "binaries" / "linux64" / f"{ident}.so"))
        self.f = {}
        for name, (res, args) in _SIGS.items():
            fn = getattr(self.lib, name)
            fn.restype, fn.argtypes = res, args
            self.f[name] = fn
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.messages: List[tuple] = []
        self.c = None
        self._cb = logging_callbacks(self.messages)

    # ------------------------------------------------------------ life
    def instantiate(self, name: str = "x", guid: Optional[str] = None, resources: Optional[str] = None,
                    fmu_type: int = 1) -> bool:
        uri = resources if resources is not None else (self.dir / "resources").as_uri()
        self.c = self.f["fmi2Instantiate"](name.encode(), fmu_type, (guid or self.md.guid).encode(),
                                           uri.encode(), ctypes.cast(byref(self._cb), c_void_p), 0, 0)
        return bool(self.c)

    def free(self) -> None:
        if self.c:
            self.f["fmi2FreeInstance"](self.c)
            self.c = None

    def call(self, name: str, *args) -> int:
        return self.f[name](self.c, *args)

    def init(self, params: Optional[dict] = None) -> int:
        """setupExperiment, parameters, enter/exit initialisation; the last status."""
        for st in (self.call("fmi2SetupExperiment", 0, 0.0, 0.0, 0, 0.0),):
            if st:
                return st
        for n, v in (params or {}).items():
            st = self.set([n], [v])
            if st:
                return st
        st = self.call("fmi2EnterInitializationMode")
        return st or self.call("fmi2ExitInitializationMode")

    # ------------------------------------------------------------ values
    def vr(self, names: Sequence[str]):
        return (c_uint * len(names))(*[self.vars[n].valueReference for n in names])

    def get(self, names: Sequence[str], type_: Optional[str] = None):
        """(status, values) of ``names`` read with fmi2Get<type_> (default: their declared type)."""
        t = type_ or self.vars[names[0]].type
        buf = (CTYPES[t] * len(names))()
        st = self.f[f"fmi2Get{t}"](self.c, self.vr(names), len(names), buf)
        vals = [x.decode() if isinstance(x, bytes) else x for x in buf]
        return st, (vals if t != "Boolean" else [bool(x) for x in vals])

    def set(self, names: Sequence[str], values: Sequence, type_: Optional[str] = None) -> int:
        t = type_ or self.vars[names[0]].type
        conv = (lambda v: str(v).encode()) if t == "String" else (float if t == "Real" else int)
        buf = (CTYPES[t] * len(names))(*[conv(v) for v in values])
        return self.f[f"fmi2Set{t}"](self.c, self.vr(names), len(names), buf)

    def raw_get(self, t: str, vrs: Sequence[int]):
        buf = (CTYPES[t] * max(1, len(vrs)))()
        return self.f[f"fmi2Get{t}"](self.c, (c_uint * max(1, len(vrs)))(*vrs), len(vrs), buf), list(buf)

    def raw_set(self, t: str, vrs: Sequence[int], values: Sequence) -> int:
        if t == "String":
            values = [str(v).encode() for v in values]
        buf = (CTYPES[t] * max(1, len(vrs)))(*values)
        return self.f[f"fmi2Set{t}"](self.c, (c_uint * max(1, len(vrs)))(*vrs), len(vrs), buf)

    def step(self, t: float, h: float) -> int:
        return self.call("fmi2DoStep", t, h, 1)

    def outputs(self) -> list:
        out = []
        for v in self.md.modelVariables:
            if v.causality == "output":
                st, vals = self.get([v.name])
                assert st == OK, (v.name, STATUS_NAMES[st], self.messages[-3:])
                out.append(vals[0])
        return out

    # ------------------------------------------------------------ FMU state
    def get_state(self):
        s = c_void_p()
        st = self.call("fmi2GetFMUstate", byref(s))
        return st, s

    def set_state(self, s) -> int:
        return self.call("fmi2SetFMUstate", s)

    def free_state(self, s) -> int:
        return self.call("fmi2FreeFMUstate", byref(s))

    def serialize(self, s) -> bytes:
        size = c_size_t()
        assert self.call("fmi2SerializedFMUstateSize", s, byref(size)) == OK, self.messages[-2:]
        buf = ctypes.create_string_buffer(size.value)
        assert self.call("fmi2SerializeFMUstate", s, buf, size.value) == OK, self.messages[-2:]
        return buf.raw

    def deserialize(self, data: bytes):
        s = c_void_p()
        buf = ctypes.create_string_buffer(data, len(data))
        st = self.call("fmi2DeSerializeFMUstate", buf, len(data), byref(s))
        return st, s

    def last(self) -> str:
        return self.messages[-1][1] if self.messages else ""
