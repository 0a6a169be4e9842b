"""FMU state save/restore and serialisation cover the whole component, through fmpy.

Save at t1, run to t2, restore, run again: the same outputs bit for bit (pymunk space, random
generators, filters and all).  A serialised state restores into a fresh instance in another
process with the same continuation.  Bad states are refused with fmi2Error, never a crash.
"""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import textwrap

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from fmi_raw import ERROR, OK, Raw
from project_paths import FMU_NAMES, ROOT

DT = 1e-3


def inputs(md, k):
    """Varied, in-range input values (deterministic in the step index k)."""
    vals = {}
    for i, v in enumerate(x for x in md.modelVariables if x.causality == "input"):
        if v.type == "Boolean":
            vals[v] = (k // 7 + i) % 3 != 0
        elif v.type == "Real":
            amp = {"m": 0.05, "m/s": 0.2, "N": 5.0}.get(v.unit, 0.0)
            vals[v] = float(v.start) + amp * math.sin(0.37 * k + i)
    return vals


def drive(slave, md, k0, k1, h=DT):
    outs = [v for v in md.modelVariables if v.causality == "output"]
    reals = [v.valueReference for v in outs if v.type == "Real"]
    bools = [v.valueReference for v in outs if v.type == "Boolean"]
    trace = []
    for k in range(k0, k1):
        for v, x in inputs(md, k).items():
            (slave.setReal if v.type == "Real" else slave.setBoolean)([v.valueReference], [x])
        slave.doStep(k * h, h)
        trace.append([x.hex() for x in slave.getReal(reals)] + [bool(b) for b in slave.getBoolean(bools)])
    return trace


def start(fmu, tmp, name="s"):
    md = read_model_description(str(fmu))
    d = extract(str(fmu), unzipdir=str(tmp))
    s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName=name)
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    return md, s


@pytest.mark.parametrize("h", [1e-3, 1e-2])
@pytest.mark.parametrize("name", FMU_NAMES)
def test_restore_replays_bit_for_bit(fmu_dir, tmp_path, name, h):
    md, s = start(fmu_dir / f"{name}.fmu", tmp_path)
    try:
        drive(s, md, 0, 40, h)
        state = s.getFMUstate()
        first = drive(s, md, 40, 120, h)
        s.setFMUstate(state)
        again = drive(s, md, 40, 120, h)
        s.setFMUstate(state)  # a state can be restored more than once
        third = drive(s, md, 40, 120, h)
        s.freeFMUstate(state)
    finally:
        s.terminate()
        s.freeInstance()
    assert first == again == third
    assert len(set(map(tuple, first))) > 1  # the outputs did move


CHILD = textwrap.dedent(r"""
    import json, sys
    sys.path[:0] = [sys.argv[1], sys.argv[1] + "/.."]
    from test_fmu_state import drive
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    fmu, blob, k0, k1 = sys.argv[2], bytes.fromhex(open(sys.argv[3]).read()), int(sys.argv[4]), int(sys.argv[5])
    md = read_model_description(fmu)
    s = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu), modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="fresh")
    s.instantiate()
    s.setFMUstate(s.deSerializeFMUstate(blob))
    print(json.dumps(drive(s, md, k0, k1)))
    s.terminate(); s.freeInstance()
""")


@pytest.mark.parametrize("name", FMU_NAMES)
def test_serialised_state_continues_in_another_process(fmu_dir, tmp_path, name):
    md, s = start(fmu_dir / f"{name}.fmu", tmp_path)
    try:
        drive(s, md, 0, 30)
        state = s.getFMUstate()
        blob = bytes(s.serializeFMUstate(state))
        s.freeFMUstate(state)
        reference = drive(s, md, 30, 90)
    finally:
        s.terminate()
        s.freeInstance()
    (tmp_path / "state.hex").write_text(blob.hex())
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}  # the FMU's own code only
    proc = subprocess.run([sys.executable, "-c", CHILD, str(ROOT / "tests" / "fmus"), str(fmu_dir / f"{name}.fmu"),
                           str(tmp_path / "state.hex"), "30", "90"], capture_output=True, text=True,
                          cwd=tmp_path, timeout=300, env=env)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert json.loads(proc.stdout.strip().splitlines()[-1]) == reference


def test_state_saved_before_initialisation_restores_the_parameters(fmu_dir, tmp_path):
    r = Raw(fmu_dir / "HmiPlant.fmu", tmp_path / "x")
    assert r.instantiate()
    assert r.set(["m_E"], [3.5]) == OK
    st, saved = r.get_state()
    assert st == OK
    assert r.set(["m_E"], [2.0]) == OK
    assert r.set_state(saved) == OK
    assert r.init() == OK
    assert r.get(["m_E"]) == (OK, [3.5])
    assert r.free_state(saved) == OK
    r.free()


def test_foreign_and_corrupt_states_are_refused(fmu_dir, tmp_path):
    a = Raw(fmu_dir / "HmiTarget.fmu", tmp_path / "a")
    b = Raw(fmu_dir / "HmiUser.fmu", tmp_path / "b")
    assert a.instantiate() and b.instantiate() and a.init() == OK and b.init() == OK
    st, s = a.get_state()
    blob = a.serialize(s)
    # another FMU's state
    st, other = b.deserialize(blob)
    assert st == ERROR and "GUID" in b.last()
    assert b.call("fmi2Reset") == OK and b.init() == OK
    # truncated, flipped, empty
    for bad in (blob[:len(blob) // 2], blob[:8], b"", b"XXXXXXXX" + blob[8:], blob + b"\0"):
        st, _ = a.deserialize(bad)
        assert st == ERROR, len(bad)
        assert a.call("fmi2Reset") == OK and a.init() == OK
    # a corrupt pickle inside a well-formed frame: refused when restored, the instance survives
    st, t = a.deserialize(blob[:-20] + b"\x00" * 20)
    assert st == OK
    assert a.set_state(t) == ERROR and "cannot be restored" in a.last()
    assert a.call("fmi2Reset") == OK and a.init() == OK and a.step(0.0, DT) == OK
    a.free_state(s)
    a.free_state(t)
    a.free()
    b.free()


def test_pymunk_state_refuses_what_it_cannot_save_exactly():
    """A constraint kind the probe does not cover, or a space with shapes: an error, not a silent approximation."""
    import pickle

    import pymunk

    import pymunk_state

    for extra in (lambda a, b: pymunk.DampedSpring(a, b, (0, 0), (0, 0), 1.0, 10.0, 1.0),
                  lambda a, b: pymunk.Circle(a, 0.1)):
        s = pymunk.Space()
        a, b = pymunk.Body(1.0, 1.0), pymunk.Body(1.0, 1.0)
        s.add(a, b, extra(a, b))
        with pytest.raises(pickle.PicklingError):
            pymunk_state.dumps(s)


def test_pymunk_state_restores_a_chain_bit_for_bit():
    """Pivot chain under load: plain pickle loses the warm-start impulses, pymunk_state keeps them."""
    import pickle

    import pymunk

    import pymunk_state

    def world():
        s = pymunk.Space()
        bodies = [pymunk.Body(1.0 + k, 0.5 + k) for k in range(4)]
        for k, b in enumerate(bodies):
            b.position = (0.3 * k, 0.1 * k * k)
        joints = [pymunk.PivotJoint(x, y, (0.15 * (k + 1), 0.05)) for k, (x, y) in enumerate(zip(bodies, bodies[1:]))]
        s.add(*bodies, *joints)
        return s

    def run(s, n):
        out = []
        bodies = sorted(s.bodies, key=lambda b: b.mass)
        for k in range(n):
            bodies[0].force = (3.0 * math.sin(k), 2.0)
            bodies[-1].torque = math.cos(0.3 * k)
            s.step(1e-3)
            out.append([tuple(b.position) + tuple(b.velocity) for b in bodies])
        return out

    s = world()
    run(s, 50)
    exact, plain = pymunk_state.dumps(s), pickle.dumps(s)
    ref = run(s, 200)
    assert run(pymunk_state.loads(exact), 200) == ref
    assert run(pickle.loads(plain), 200) != ref  # what pymunk's own pickling gives: the test can fail
