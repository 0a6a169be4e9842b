"""Per-FMU cost of the FMI calls themselves, timed in C, side by side with the component's own step.

A Python loop over ctypes calls measures ctypes (about 0.5 us a call) more than the FMU, so the
calls are timed by a small C loop (compiled with gcc at bench time) that calls the FMU's own
``fmi2GetReal`` / ``fmi2DoStep`` through their function pointers.  The component's own step is
``component.do_step(t, h)`` on the plain-Python component (the floor of any FMI layer), timed in
the same run, interleaved, and the table reports both and their difference.

Targets (issue 17, point 4): one ``fmi2GetReal`` of all outputs under 1 us; one ``fmi2DoStep``
within 2 us of the component's own step.

The C layer's step journal (a refused step is undone, docs/fmi-layer.md) pickles the component
once every ``journal_steps`` steps; the best-of-rounds doStep leaves that step out, so its share,
``journal_pickle_us_per_step`` (a pickle of a separate instance, timed here, over ``journal_steps``),
is reported and counted in the doStep target.
"""
from __future__ import annotations

import ctypes
import shutil
import subprocess
import tempfile
import time
from pathlib import Path
from typing import List

_SOURCE = r"""
#include <stddef.h>
#include <time.h>
typedef int (*get_t)(void *, const unsigned *, size_t, double *);
typedef int (*step_t)(void *, double, double, int);
static double now(void) {
    struct timespec ts; clock_gettime(CLOCK_MONOTONIC, &ts); return ts.tv_sec + 1e-9 * ts.tv_nsec;
}
/* seconds per call of fmi2GetReal(c, vr, n, buf), best of `rounds` rounds of `reps` calls */
double time_get(void *fn, void *c, const unsigned *vr, size_t n, double *buf, int reps, int rounds) {
    double best = 1e9; int r, k;
    for (r = 0; r < rounds; r++) {
        double t = now();
        for (k = 0; k < reps; k++) if (((get_t)fn)(c, vr, n, buf) != 0) return -1.0;
        t = (now() - t) / reps; if (t < best) best = t;
    }
    return best;
}
/* seconds per fmi2DoStep over `reps` steps from t0 */
double time_steps(void *fn, void *c, double t0, double h, int reps) {
    double t = now(); int k;
    for (k = 0; k < reps; k++) if (((step_t)fn)(c, t0 + k * h, h, 1) != 0) return -1.0;
    return (now() - t) / reps;
}
"""


def _helper(tmp: Path) -> ctypes.CDLL:
    src, lib = tmp / "fmi_calls.c", tmp / "fmi_calls.so"
    src.write_text(_SOURCE)
    subprocess.run([shutil.which("gcc") or "gcc", "-O2", "-shared", "-fPIC", "-o", str(lib), str(src)], check=True)
    h = ctypes.CDLL(str(lib))
    h.time_get.restype = h.time_steps.restype = ctypes.c_double
    h.time_get.argtypes = [ctypes.c_void_p] * 5 + [ctypes.c_int, ctypes.c_int]
    h.time_steps.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
    return h


def per_fmu_calls(ssp: Path, steps: int = 200, rounds: int = 25, h: float = 1e-3) -> List[dict]:
    """One row per FMU of ``ssp``: C-timed getReal and doStep, the component's own step, targets."""
    from ..engine.units import DirectUnit, FMUUnit
    from ..model.system import component_class
    from ..ssp.read import open_ssp

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        helper = _helper(tmp)
        desc = open_ssp(ssp, tmp)
        for name, comp in desc.components.items():
            u = FMUUnit(name, comp.fmu, comp.parameters, tmp / "fmu", 0.0, 1e9)
            model = DirectUnit(name, component_class(name), comp.parameters).model
            reals = [v.valueReference for v in u.md.modelVariables if v.causality == "output" and v.type == "Real"]
            vr = (ctypes.c_uint * len(reals))(*reals)
            buf = (ctypes.c_double * len(reals))()
            get = ctypes.cast(u.fmu.dll.fmi2GetReal, ctypes.c_void_p)
            step = ctypes.cast(u.fmu.dll.fmi2DoStep, ctypes.c_void_p)
            comp_ptr = ctypes.c_void_p(u.fmu.component)
            t_get = helper.time_get(get, comp_ptr, vr, len(reals), buf, 20000, 5)
            fmu_steps, own_steps, k = [], [], 0
            do_step = model.do_step
            for _ in range(rounds):  # short interleaved blocks, best of each: the same machine load for both
                fmu_steps.append(helper.time_steps(step, comp_ptr, k * h, h, steps))
                t = time.perf_counter()
                for j in range(steps):
                    do_step((k + j) * h, h)
                own_steps.append((time.perf_counter() - t) / steps)
                k += steps
            u.terminate()
            f, o = min(fmu_steps), min(own_steps)
            j = _journal_share(u, DirectUnit(name, component_class(name), comp.parameters).model)
            rows.append({"fmu": name, "getReal_all_outputs_us": t_get * 1e6, "real_outputs": len(reals),
                         "doStep_us": f * 1e6, "component_step_us": o * 1e6, "doStep_minus_component_us": (f - o) * 1e6,
                         "journal_pickle_us_per_step": j * 1e6,
                         "target_getReal_lt_1us": "met" if 0 <= t_get < 1e-6 else "missed",
                         "target_doStep_within_2us": "met" if f >= 0 and f - o + j <= 2e-6 else "missed"})
    return rows


def _journal_share(unit, model, rounds: int = 5) -> float:
    """Seconds a step of the C layer's journal pickle: best pickle time over ``journal_steps``."""
    import json
    import pickle

    meta = Path(unit.fmu.unzipDirectory) / "resources" / "hmi_fmu.json"
    steps = json.loads(meta.read_text()).get("journal_steps", 0) if meta.is_file() else 0
    if not steps:
        return 0.0
    best = float("inf")
    for _ in range(rounds):
        t = time.perf_counter()
        pickle.dumps(model, protocol=pickle.HIGHEST_PROTOCOL)
        best = min(best, time.perf_counter() - t)
    return best / steps
