"""A step whose outputs would not be finite (or whose component step raises) is refused before the
state changes: fmi2Error with the message, the component as it was before the step.

The shipped components keep their outputs finite for in-range inputs and parameters (the inputs'
declared ranges are checked before a step), so the test provokes the failure with a test-only FMU:
the real HmiPlant archive whose FMU script is replaced by a subclass of the real plant that, after
the plant's real step has changed the pymunk space, sets an output to inf (or raises) when the
in-range input ``F_U_y`` holds a sentinel value.  The C layer, the face and the plant are the
shipped ones; only this script is not shipped.  The refused step runs the plant with a sentinel
force of about 12 kN, so a layer that did not undo it would continue visibly differently.
"""
from __future__ import annotations

import json
import zipfile

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmi_raw import logging_callbacks

from test_fmu_state import drive

SENTINEL_INF = 12345.678
SENTINEL_RAISE = 23456.789

#: resources/hmi_test_hook.py: a module of its own, so that pickle finds the class (FMU state calls)
HOOK = f'''"""TEST ONLY (tests/fmus/test_fmu_step_refusal.py): the real plant, with a failure on a sentinel input."""
from plant.plant import Plant


class HookedPlant(Plant):
    def step(self, t, dt):
        super().step(t, dt)
        if self.F_U_y == {SENTINEL_INF!r}:
            self.v_E_y = float("inf")
        elif self.F_U_y == {SENTINEL_RAISE!r}:
            raise RuntimeError("test hook raised after the step")
'''
SCRIPT = '''"""TEST ONLY: the hooked plant."""
from hmi_test_hook import HookedPlant as COMPONENT  # noqa: F401
from plant.plant import Plant  # noqa: F401 (the build's script check)

DESCRIPTION = "test-only hooked plant"
STEP_SIZE = 1e-3
STOP_TIME = 40.0
'''


@pytest.fixture(scope="module")
def hooked_fmu(fmu_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("hooked") / "HmiPlant.fmu"
    with zipfile.ZipFile(fmu_dir / "HmiPlant.fmu") as zin, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            data = SCRIPT.encode() if item.filename == "resources/HmiPlant.py" else zin.read(item.filename)
            zout.writestr(item, data)
        zout.writestr("resources/hmi_test_hook.py", HOOK)
    return out


class Slave:
    """fmpy's FMU2Slave of one instance, with the FMU's log messages kept."""

    def __init__(self, fmu, tmp, name="s"):
        self.md = read_model_description(str(fmu))
        self.messages = []
        self._cb = logging_callbacks(self.messages)
        d = extract(str(fmu), unzipdir=str(tmp / name))
        self.s = FMU2Slave(guid=self.md.guid, unzipDirectory=d, modelIdentifier=self.md.coSimulation.modelIdentifier,
                           instanceName=name)
        self.s.instantiate(callbacks=self._cb)
        self.s.setupExperiment(startTime=0.0)
        self.s.enterInitializationMode()
        self.s.exitInitializationMode()
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.outs = [v.valueReference for v in self.md.modelVariables if v.causality == "output" and v.type == "Real"]

    def close(self):
        self.s.freeInstance()


def refused_step(sl, k, h, sentinel):
    """Step k with F_U_y = sentinel: must be fmi2Error; returns its message."""
    before = sl.s.getReal(sl.outs)
    sl.s.setReal([sl.vr["F_U_y"]], [sentinel])
    n = len(sl.messages)
    with pytest.raises(FMICallException) as err:
        sl.s.doStep(k * h, h)
    assert err.value.status == 3  # fmi2Error
    assert sl.s.getReal(sl.outs) == before  # nothing committed
    return " ".join(m for st, m in sl.messages[n:] if st == 3)


def journal_steps(fmu) -> int:
    with zipfile.ZipFile(fmu) as z:
        return json.loads(z.read("resources/hmi_fmu.json"))["journal_steps"]


# "past": 4 steps past the layer's journal (a moved base point, then a replay of 4 steps)
@pytest.mark.parametrize("k,h", [(0, 1e-3), (37, 1e-3), ("past", 1e-3), (150, 1e-2)])
@pytest.mark.parametrize("sentinel,expected", [(SENTINEL_INF, "output v_E_y = inf is not finite"),
                                               (SENTINEL_RAISE, "RuntimeError: test hook raised after the step")])
def test_refused_step_leaves_the_state_as_before(hooked_fmu, tmp_path, k, h, sentinel, expected):
    if k == "past":
        k = journal_steps(hooked_fmu) + 4
        assert 100 < k < 20000
    ref = Slave(hooked_fmu, tmp_path, "ref")
    try:
        drive(ref.s, ref.md, 0, k, h)
        reference = drive(ref.s, ref.md, k, k + 60, h)
    finally:
        ref.close()
    bad = Slave(hooked_fmu, tmp_path, "bad")
    try:
        drive(bad.s, bad.md, 0, k, h)
        msg = refused_step(bad, k, h, sentinel)
        assert expected in msg and f"at t = {k * h:.17g}" in msg
        assert "step refused, the component is as before the step" in msg
        with pytest.raises(FMICallException):  # the standard's error state: no further step ...
            bad.s.doStep(k * h, h)
        state = bad.s.getFMUstate()  # ... but the state before the step can be saved and restored
        blob = bytes(bad.s.serializeFMUstate(state))
        bad.s.setFMUstate(state)
        bad.s.freeFMUstate(state)
        again = drive(bad.s, bad.md, k, k + 60, h)
    finally:
        bad.close()
    assert again == reference  # bit for bit the run that never saw the refused step
    assert len(set(map(tuple, reference))) > 1

    fresh = Slave(hooked_fmu, tmp_path, "fresh")  # the saved state in a fresh instance continues the same
    try:
        st = fresh.s.deSerializeFMUstate(blob)
        fresh.s.setFMUstate(st)
        fresh.s.freeFMUstate(st)
        assert drive(fresh.s, fresh.md, k, k + 60, h) == reference
    finally:
        fresh.close()


def test_refused_steps_repeat_and_reset_continues(hooked_fmu, tmp_path):
    """Two refusals in a row (each restored), then fmi2Reset and a fresh initialisation run normally."""
    sl = Slave(hooked_fmu, tmp_path)
    try:
        drive(sl.s, sl.md, 0, 20)
        for _ in range(2):
            assert "is not finite" in refused_step(sl, 20, 1e-3, SENTINEL_INF)
            st = sl.s.getFMUstate()
            sl.s.setFMUstate(st)
            sl.s.freeFMUstate(st)
        first = drive(sl.s, sl.md, 20, 40)
        sl.s.reset()
        sl.s.setupExperiment(startTime=0.0)
        sl.s.enterInitializationMode()
        sl.s.exitInitializationMode()
        drive(sl.s, sl.md, 0, 20)
        assert drive(sl.s, sl.md, 20, 40) == first
    finally:
        sl.close()


def test_the_shipped_plant_is_not_the_hooked_one(fmu_dir, hooked_fmu):
    """The hook is test-only: the shipped archive's script is the plain plant."""
    with zipfile.ZipFile(fmu_dir / "HmiPlant.fmu") as z:
        assert b"HookedPlant" not in z.read("resources/HmiPlant.py")
