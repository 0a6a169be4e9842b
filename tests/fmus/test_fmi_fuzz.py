"""Stateful fuzzer of FMI 2.0 call sequences and values over every FMU (hypothesis).

Each example is a sequence of calls (life cycle, steps with hostile sizes and times, get/set
with wrong value references, types and values, FMU state save/restore/serialise, garbage
states, log categories) run on a fresh instance in a worker subprocess
(fmi_fuzz_worker.py), so that a crash is seen as the worker's death, not the test's.  Every
call must return a defined status, and the status a model of the FMI 2.0 state table predicts:

* a call the standard does not allow in the current state returns fmi2Error;
* no call returns fmi2Fatal (the instance is never broken by its caller);
* a step size that is not finite, not positive or outside the documented range is fmi2Error;
* an Real output read with fmi2OK is finite.

``make test`` runs a short derandomised search (a few hundred calls per FMU); the marker
``fuzz_long`` runs a long random one (``pytest -m fuzz_long tests/fmus/test_fmi_fuzz.py``).
"""
from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
from fmpy import extract, read_model_description
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from project_paths import FMU_NAMES

OK, WARNING, DISCARD, ERROR, FATAL = range(5)
INST, INIT, STEP, TERM, ERR = "instantiated", "initializationMode", "stepComplete", "terminated", "error"
LIVE = {INST, INIT, STEP, TERM, ERR}
ALLOWED = {  # the FMI 2.0 co-simulation state table (only the states this layer can be in)
    "setup": {INST}, "enter": {INST}, "exit": {INIT}, "terminate": {STEP}, "reset": LIVE,
    "cancel": set(), "step": {STEP}, "get": {INIT, STEP, TERM, ERR}, "set": {INST, INIT, STEP},
    "status": {STEP, TERM}, "save": LIVE - {ERR}, "restore": LIVE, "drop": LIVE, "serialize": LIVE,
    "garbage": LIVE, "logging": LIVE, "free": LIVE,
}
MIN_STEP, MAX_STEP = 1e-6, 0.1
SHORT = settings(max_examples=6, deadline=None, derandomize=True, database=None,
                 suppress_health_check=list(HealthCheck))
LONG = settings(max_examples=300, deadline=None, database=None, suppress_health_check=list(HealthCheck))

floats = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([0.0, -0.0, 1e308, -1e308, 5e-324]),
                   st.floats(-3.0, 5.0))
step_sizes = st.one_of(st.sampled_from([1e-3, 1e-3, 1e-3, 1e-2, 0.0, -1e-3, math.nan, math.inf, 1e-9, 0.2, MIN_STEP,
                                        MAX_STEP]), st.floats(allow_nan=True, allow_infinity=True))
TYPES = ("Real", "Integer", "Boolean", "String")


def ops_strategy(md, n_ops):
    n = len(md.modelVariables)
    by_type = {t: [v.valueReference for v in md.modelVariables if v.type == t] for t in TYPES}
    inputs = {t: [v.valueReference for v in md.modelVariables if v.type == t and v.causality == "input"]
              for t in TYPES}
    vr_any = st.integers(0, n + 3)

    def vrs_for(t):
        good = by_type[t] or [0]
        return st.lists(st.one_of(st.sampled_from(good), st.sampled_from(inputs[t] or good), vr_any),
                        min_size=0, max_size=4)

    def values_for(t, k):
        if t == "Real":
            return st.lists(floats, min_size=k, max_size=k)
        if t == "Integer":
            return st.lists(st.integers(-2**31, 2**31 - 1), min_size=k, max_size=k)
        if t == "Boolean":
            return st.lists(st.sampled_from([0, 1, 2, -1]), min_size=k, max_size=k)
        return st.lists(st.text(max_size=12), min_size=k, max_size=k)

    def set_op(t):
        return vrs_for(t).flatmap(lambda vrs: values_for(t, len(vrs)).map(lambda vals: ["set", [t, vrs, vals]]))

    lifecycle = st.sampled_from([["setup", [0.0, 0, 0.0]], ["setup", [0.0, 1, 1.0]], ["enter", []], ["exit", []],
                                 ["terminate", []], ["reset", []], ["cancel", []], ["free", []],
                                 ["instantiate", []], ["save", []], ["status", [2]], ["status", [3]]])
    op = st.one_of(
        lifecycle,
        st.builds(lambda t, h: ["step", [t, h]], st.one_of(st.just(None), floats), step_sizes),
        st.sampled_from(TYPES).flatmap(lambda t: vrs_for(t).map(lambda v: ["get", [t, v]])),
        st.sampled_from(TYPES).flatmap(set_op),
        st.builds(lambda i: ["restore", [i]], st.integers(0, 5)),
        st.builds(lambda i: ["drop", [i]], st.integers(0, 5)),
        st.builds(lambda i: ["serialize", [i]], st.integers(0, 5)),
        st.binary(max_size=64).map(lambda b: ["garbage", [b.hex()]]),
        st.lists(st.sampled_from(["logAll", "logStatusError", "nonsense"]), max_size=2).map(lambda c: ["logging", c]),
    )
    # a usual run most of the time: initialise, then fuzz
    prefix = st.sampled_from([[], [["setup", [0.0, 0, 0.0]], ["enter", []], ["exit", []]]])
    return st.tuples(prefix, st.lists(op, min_size=n_ops // 2, max_size=n_ops)).map(
        lambda p: [["instantiate", []]] + p[0] + p[1])


class Model:
    """The FMI 2.0 state an instance must be in after each call, and the statuses it may answer.

    The saved FMU states are mirrored (same slot arithmetic as the worker), so a restore puts the
    model into the state the snapshot was taken in.
    """

    def __init__(self, md):
        self.vars = {v.valueReference: v for v in md.modelVariables}
        self.state = None
        self.snaps = []

    def _slot(self, i):
        live = [k for k, s in enumerate(self.snaps) if s is not None]
        return live[i % len(live)] if live else None

    def check(self, op, result):
        name, args = op
        status, payload = result
        where = f"{name}{args} in state {self.state}: status {status}"
        if status == -1:  # the worker skipped it (an instance exists / none exists / no saved state)
            return
        assert status in (OK, WARNING, DISCARD, ERROR, FATAL), where
        assert status != FATAL, where
        if name == "instantiate":
            assert status == OK, where
            self.state, self.snaps = INST, []
            return
        if name == "free":
            self.state, self.snaps = None, []
            return
        slot = self._slot(args[0]) if name in ("restore", "drop", "serialize") else None
        if self.state not in ALLOWED[name]:
            assert status == ERROR, f"not allowed, must be fmi2Error: {where}"
            self.state = ERR
            if name == "save":
                self.snaps.append(None)
            return
        if status == ERROR:
            self.state = ERR
            if name == "save":
                self.snaps.append(None)
            return
        if name in ("setup", "enter", "exit", "reset", "save", "restore", "drop", "serialize"):
            assert status == OK, where
        if name == "enter":
            self.state = INIT
        elif name == "exit":
            self.state = STEP
        elif name == "terminate":
            self.state = TERM
        elif name == "reset":
            self.state = INST
        elif name == "save":
            self.snaps.append(self.state)
        elif name == "restore":
            self.state = self.snaps[slot]
        elif name == "drop":
            self.snaps[slot] = None
        elif name == "serialize":
            self.snaps.append(self.snaps[slot])
        elif name == "step":
            t, h = args
            bad_h = not (math.isfinite(h) and MIN_STEP <= h <= MAX_STEP)
            bad_t = t is not None and not math.isfinite(t)
            assert not (bad_h or bad_t), f"a bad step must be fmi2Error: {where}"
            assert status in (OK, DISCARD), where
        elif name == "get":
            t, vrs = args
            assert all(vr < len(self.vars) and self.vars[vr].type == t for vr in vrs), f"bad vr accepted: {where}"
            if t == "Real":
                for vr, x in zip(vrs, payload or []):
                    if self.vars[vr].causality == "output":
                        assert math.isfinite(x), f"output {self.vars[vr].name} = {x}: {where}"
        elif name == "set":
            t, vrs, _ = args
            for vr in vrs:
                assert vr < len(self.vars) and self.vars[vr].type == t, f"bad vr accepted: {where}"
                v = self.vars[vr]
                assert v.causality != "output", where
                assert v.causality == "input" or self.state in (INST, INIT), where
        elif name == "garbage":
            raise AssertionError(f"a garbage FMU state was accepted: {where}")

    def run_check(self, ops, results):
        assert len(results) == len(ops)
        for op, res in zip(ops, results):
            self.check(op, res)


class Worker:
    def __init__(self):
        self.proc = subprocess.Popen([sys.executable, str(Path(__file__).with_name("fmi_fuzz_worker.py"))],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     text=True)

    def run(self, fmu, directory, ops):
        self.proc.stdin.write(json.dumps({"fmu": str(fmu), "dir": str(directory), "ops": ops}) + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            err = self.proc.stderr.read()
            raise AssertionError(f"the worker died (exit {self.proc.wait()}) on {ops}:\n{err[-3000:]}")
        return json.loads(line)

    def close(self):
        self.proc.stdin.close()
        self.proc.wait(timeout=60)


@pytest.fixture(scope="module")
def worker():
    w = Worker()
    yield w
    w.close()


def _fuzz(fmu_dir, tmp_path_factory, worker, name, n_ops, config):
    fmu = fmu_dir / f"{name}.fmu"
    md = read_model_description(str(fmu))
    directory = Path(extract(str(fmu), unzipdir=str(tmp_path_factory.mktemp(f"fuzz_{name}"))))
    calls = []

    @config
    @given(ops_strategy(md, n_ops))
    def prop(ops):
        results = worker.run(fmu, directory, ops)
        calls.append(len(ops))
        Model(md).run_check(ops, results)

    prop()
    return sum(calls)


@pytest.mark.parametrize("name", FMU_NAMES)
def test_fuzz_fmi_calls(fmu_dir, tmp_path_factory, worker, name):
    assert _fuzz(fmu_dir, tmp_path_factory, worker, name, 80, SHORT) >= 200


@pytest.mark.fuzz_long
@pytest.mark.parametrize("name", FMU_NAMES)
def test_fuzz_fmi_calls_long(fmu_dir, tmp_path_factory, worker, name, request):
    if "fuzz_long" not in (request.config.getoption("markexpr") or ""):
        pytest.skip("the long fuzz run: pytest -m fuzz_long tests/fmus/test_fmi_fuzz.py")
    assert _fuzz(fmu_dir, tmp_path_factory, worker, name, 200, LONG) > 10000
