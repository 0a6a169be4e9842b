"""Worker process of the FMI call-sequence fuzzer (test_fmi_fuzz.py).

Reads one JSON request per line on stdin, ``{"fmu": path, "dir": unzipped, "ops": [[name, args], ...]}``,
runs the calls on a fresh instance through the raw C functions and answers one JSON line
``[[status, payload], ...]``.  A crash of the FMU ends this process, which the test reports.
"""
from __future__ import annotations

import ctypes
import json
import sys
from pathlib import Path

sys.path[:0] = [str(Path(__file__).resolve().parent.parent)]
from fmi_raw import Raw  # noqa: E402

_RAWS = {}


def run(req):
    key = req["dir"]
    r = _RAWS.get(key)
    if r is None:
        r = _RAWS[key] = Raw(req["fmu"], unzipped=req["dir"])
    r.messages.clear()
    states, results, now = [], [], 0.0
    for name, args in req["ops"]:
        payload = None
        if name == "instantiate":
            if r.c:
                results.append([-1, "skip"])
                continue
            ok = r.instantiate("fuzz", resources=args[0] if args else None)
            now = 0.0
            results.append([0 if ok else 3, None])
            continue
        if not r.c:
            results.append([-1, "skip"])
            continue
        if name == "free":
            for s in states:
                if s is not None:
                    r.free_state(s)
            states = []
            r.free()
            st = 0
        elif name in ("setup",):
            st = r.call("fmi2SetupExperiment", 0, 0.0, args[0], args[1], args[2])
        elif name in ("enter", "exit", "terminate", "reset", "cancel"):
            st = r.call({"enter": "fmi2EnterInitializationMode", "exit": "fmi2ExitInitializationMode",
                         "terminate": "fmi2Terminate", "reset": "fmi2Reset", "cancel": "fmi2CancelStep"}[name])
        elif name == "step":
            t = now if args[0] is None else args[0]
            st = r.step(t, args[1])
            if st == 0:
                now = t + args[1]
        elif name == "get":
            t, vrs = args
            st, vals = r.raw_get(t, vrs)
            if st == 0 and t != "String":
                payload = vals[:len(vrs)]
        elif name == "set":
            t, vrs, vals = args
            st = r.raw_set(t, vrs, vals)
        elif name == "status":
            kind = args[0]
            if kind == 2:
                v = ctypes.c_double()
                st = r.call("fmi2GetRealStatus", 2, ctypes.byref(v))
                payload = v.value
            else:
                v = ctypes.c_int()
                st = r.call("fmi2GetBooleanStatus" if kind == 3 else "fmi2GetStatus", kind, ctypes.byref(v))
                payload = v.value
        elif name == "save":
            st, s = r.get_state()
            states.append(s if st == 0 else None)
        elif name in ("restore", "drop", "serialize"):
            live = [i for i, s in enumerate(states) if s is not None]
            if not live:
                results.append([-1, "skip"])
                continue
            i = live[args[0] % len(live)]
            if name == "restore":
                st = r.set_state(states[i])
            elif name == "drop":
                st = r.free_state(states[i])
                states[i] = None
            else:
                try:
                    blob = r.serialize(states[i])
                except AssertionError:
                    st = 3
                else:
                    st, s = r.deserialize(blob)
                    if st == 0:
                        states.append(s)
        elif name == "garbage":
            st, _ = r.deserialize(bytes.fromhex(args[0]))
        elif name == "logging":
            cats = (ctypes.c_char_p * max(1, len(args)))(*[a.encode() for a in args])
            st = r.call("fmi2SetDebugLogging", 1, len(args), cats)
        else:
            raise ValueError(name)
        results.append([st, payload])
    if r.c:
        for s in states:
            if s is not None:
                r.free_state(s)
        r.free()
    return results


def main():
    for line in sys.stdin:
        req = json.loads(line)
        out = run(req)
        sys.stdout.write(json.dumps(out, allow_nan=True) + "\n")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
