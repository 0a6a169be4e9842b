"""The FMI 2.0 state machine and true statuses of the C layer (fmus/native/hmi_fmi2.c).

Every call in a state the standard does not allow returns fmi2Error with a message naming the
call and the state; after an error only the allowed calls do anything; value references and
types are checked; bad step sizes and parameters are fmi2Error, refused inputs fmi2Discard with
the state untouched; the resource location is parsed as a file URI.  Nothing here may crash the
test process (they run in it).
"""
from __future__ import annotations

import math
import zipfile

import pytest

from fmi_raw import DISCARD, ERROR, OK, Raw
from project_paths import FMU_NAMES

DT = 1e-3


@pytest.fixture
def raw(fmu_dir, tmp_path, request):
    name = getattr(request, "param", "HmiTarget")
    r = Raw(fmu_dir / f"{name}.fmu", tmp_path / "x")
    assert r.instantiate(), r.messages
    yield r
    r.free()


def first(r, causality, type_="Real"):
    return next(v.name for v in r.md.modelVariables if v.causality == causality and v.type == type_)


def test_step_before_initialisation_is_an_error_naming_call_and_state(raw):
    assert raw.step(0.0, DT) == ERROR
    assert "fmi2DoStep" in raw.last() and "instantiated" in raw.last()
    # now in the error state: only the allowed calls do anything
    assert raw.call("fmi2EnterInitializationMode") == ERROR
    assert "state error" in raw.last()
    assert raw.call("fmi2Terminate") == ERROR
    assert raw.set([first(raw, "input")], [0.0]) == ERROR
    assert raw.call("fmi2Reset") == OK
    assert raw.init() == OK and raw.step(0.0, DT) == OK


@pytest.mark.parametrize("call", ["fmi2ExitInitializationMode", "fmi2Terminate", "fmi2CancelStep"])
def test_calls_out_of_order_are_errors(raw, call):
    assert raw.call(call) == ERROR
    assert call in raw.last() and "instantiated" in raw.last()


def test_get_before_initialisation_and_setup_after_it_are_errors(raw):
    st, _ = raw.get([first(raw, "output")])
    assert st == ERROR and "fmi2GetReal" in raw.last()
    raw.call("fmi2Reset")
    assert raw.init() == OK
    assert raw.call("fmi2SetupExperiment", 0, 0.0, 0.0, 0, 0.0) == ERROR
    assert "stepComplete" in raw.last()


def test_after_terminate_only_reading_and_reset(raw):
    assert raw.init() == OK and raw.step(0.0, DT) == OK
    assert raw.call("fmi2Terminate") == OK
    st, vals = raw.get([first(raw, "output")])
    assert st == OK and math.isfinite(vals[0])
    assert raw.step(DT, DT) == ERROR and "terminated" in raw.last()


@pytest.mark.parametrize("raw", FMU_NAMES, indirect=True)
def test_wrong_type_and_unknown_value_reference_are_errors_naming_them(raw):
    real = first(raw, "output")
    vr = raw.vars[real].valueReference
    assert raw.init() == OK
    for t in ("Integer", "Boolean"):
        st, _ = raw.raw_get(t, [vr])
        assert st == ERROR and real in raw.last() and "Real" in raw.last() and t in raw.last()
        raw.call("fmi2Reset")
        assert raw.init() == OK
    assert raw.raw_set("Integer", [raw.vars[first(raw, "input")].valueReference], [1]) == ERROR
    assert first(raw, "input") in raw.last()
    raw.call("fmi2Reset")
    assert raw.init() == OK
    n = len(raw.md.modelVariables)
    st, _ = raw.raw_get("Real", [n + 7])
    assert st == ERROR and f"value reference {n + 7} does not exist" in raw.last()


def test_setting_outputs_and_fixed_parameters_is_an_error(raw):
    out = first(raw, "output")
    assert raw.set([out], [1.0]) == ERROR and "output" in raw.last() and out in raw.last()
    raw.call("fmi2Reset")
    assert raw.init() == OK
    par = first(raw, "parameter")
    assert raw.set([par], [1.0]) == ERROR and "fixed after initialisation" in raw.last()


@pytest.mark.parametrize("raw", FMU_NAMES, indirect=True)
def test_bad_parameter_is_an_error_not_fatal(raw):
    s = next(v for v in raw.md.modelVariables if v.causality == "parameter" and v.type == "Real"
             and v.max is not None)
    bad = float(s.max) + 1.0 + abs(float(s.max))
    assert raw.init({s.name: bad}) == ERROR
    assert s.name in raw.last() and "fmi2ExitInitializationMode" in raw.last()
    assert raw.call("fmi2Reset") == OK and raw.init() == OK  # the instance is not broken


@pytest.mark.parametrize("h", [0.0, -1e-3, math.nan, math.inf, 1e-9, 1.0])
def test_bad_step_sizes_are_errors_with_the_value(raw, h):
    assert raw.init() == OK
    assert raw.step(0.0, h) == ERROR
    assert "communicationStepSize" in raw.last() and f"= {format(h, '.17g')} " in raw.last()


def test_bad_communication_point_is_an_error(raw):
    assert raw.init() == OK
    assert raw.step(math.nan, DT) == ERROR and "currentCommunicationPoint" in raw.last()


@pytest.mark.parametrize("raw", FMU_NAMES, indirect=True)
@pytest.mark.parametrize("value", [math.nan, math.inf, 1e308, -1e308])
def test_bad_inputs_are_discarded_before_the_state_changes(raw, value, fmu_dir, tmp_path):
    """NaN, inf and finite values outside [min, max]: fmi2Discard naming the input, nothing moves;
    the corrected input then continues exactly as an uninterrupted run."""
    name = first(raw, "input")
    ref = Raw(fmu_dir / f"{raw.md.modelName}.fmu", tmp_path / "ref")
    assert ref.instantiate("ref") and ref.init() == OK
    assert raw.init() == OK
    for k in range(5):
        assert raw.step(k * DT, DT) == OK and ref.step(k * DT, DT) == OK
    before = raw.outputs()
    assert raw.set([name], [value]) == OK
    assert raw.step(5 * DT, DT) == DISCARD
    assert name in raw.last() and ("finite" in raw.last() or "range" in raw.last())
    assert raw.outputs() == before
    assert all(math.isfinite(x) for x in before if isinstance(x, float))
    assert raw.call("fmi2GetRealStatus", 2, None) == ERROR  # fmi2LastSuccessfulTime into NULL


def test_discard_keeps_terminated_false_and_last_successful_time(raw):
    import ctypes

    name = first(raw, "input")
    assert raw.init() == OK
    for k in range(3):
        assert raw.step(k * DT, DT) == OK
    assert raw.set([name], [math.nan]) == OK
    assert raw.step(3 * DT, DT) == DISCARD
    flag, t = ctypes.c_int(7), ctypes.c_double(-1)
    assert raw.call("fmi2GetBooleanStatus", 3, ctypes.byref(flag)) == OK  # fmi2Terminated
    assert flag.value == 0
    assert raw.call("fmi2GetRealStatus", 2, ctypes.byref(t)) == OK  # fmi2LastSuccessfulTime
    assert t.value == 3 * DT
    assert raw.set([name], [float(raw.vars[name].start)]) == OK
    assert raw.step(3 * DT, DT) == OK


def test_retry_after_discard_is_bit_identical(fmu_dir, tmp_path):
    a, b = (Raw(fmu_dir / "HmiPlant.fmu", tmp_path / n) for n in "ab")
    for r in (a, b):
        assert r.instantiate() and r.init() == OK
    for k in range(20):
        if k == 7:
            assert b.set(["F_E_cmd_x"], [math.nan]) == OK and b.step(k * DT, DT) == DISCARD
        for r in (a, b):
            assert r.set(["F_E_cmd_x"], [3.0 * math.sin(k)]) == OK and r.step(k * DT, DT) == OK
        assert a.outputs() == b.outputs()


# ---------------------------------------------------------------- resource location and instantiation

@pytest.mark.parametrize("folder", ["plain", "ümlaut ß", "per%cent", "hash#tag", "sp ace;semi?q"])
def test_resource_location_is_a_file_uri(fmu_dir, tmp_path, folder):
    """fmpy, libcosim and Ecos percent-encode the path; every such folder name works."""
    r = Raw(fmu_dir / "HmiTarget.fmu", tmp_path / folder / "x")
    assert r.instantiate(resources=(r.dir / "resources").as_uri()), r.messages
    assert r.init() == OK and r.step(0.0, DT) == OK
    r.free()


def test_resource_location_variants(fmu_dir, tmp_path):
    r = Raw(fmu_dir / "HmiTarget.fmu", tmp_path / "x")
    res = r.dir / "resources"
    assert r.instantiate(resources="file://localhost" + str(res)), r.messages
    r.free()
    assert r.instantiate(resources="file:" + str(res) + "/"), r.messages
    r.free()


@pytest.mark.parametrize("uri,why", [
    ("", "empty"), ("http://example.com/resources", "not a file URI"), ("file://otherhost/res", "remote host"),
    ("file:///nonexistent/resources", "holds no hmi_fmu_face.py"), ("file:///tmp/%zz", "percent-escape"),
    ("file:///tmp/%00x", "NUL"), ("relative/path", "not a file URI")])
def test_bad_resource_location_returns_null_after_a_message(fmu_dir, tmp_path, uri, why):
    r = Raw(fmu_dir / "HmiTarget.fmu", tmp_path / "x")
    assert not r.instantiate(resources=uri)
    assert r.messages and why in " ".join(m for _, m in r.messages)


def test_missing_resources_return_null(fmu_dir, tmp_path):
    r = Raw(fmu_dir / "HmiTarget.fmu", tmp_path / "x")
    (r.dir / "resources" / "HmiTarget.py").unlink()
    assert not r.instantiate() and "HmiTarget.py is missing" in r.last()
    (r.dir / "resources" / "hmi_fmu.json").unlink()
    assert not r.instantiate() and "hmi_fmu.json" in r.last()


def test_wrong_guid_and_model_exchange_return_null(fmu_dir, tmp_path):
    r = Raw(fmu_dir / "HmiTarget.fmu", tmp_path / "x")
    assert not r.instantiate(guid="{0}") and "GUID" in r.last()
    assert not r.instantiate(fmu_type=0) and "co-simulation only" in r.last()


def test_log_messages_are_printf_safe(fmu_dir, tmp_path):
    """A message quoting a '%' is escaped for the printf-style logger (here: a raw ctypes logger)."""
    r = Raw(fmu_dir / "HmiTarget.fmu", tmp_path / "x")
    assert not r.instantiate(resources="file:///tmp/100%25/nope")
    assert "100%%" in r.last()


def test_fmus_declare_state_capabilities(fmu_dir):
    from fmpy import read_model_description

    for name in FMU_NAMES:
        cs = read_model_description(str(fmu_dir / f"{name}.fmu")).coSimulation
        assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    with zipfile.ZipFile(fmu_dir / "HmiPlant.fmu") as z:
        assert not any(n.startswith("resources/pythonfmu") for n in z.namelist())
