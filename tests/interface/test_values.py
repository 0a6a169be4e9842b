"""One FMI value codec: every reader and writer applies the same rule, and written values read back exactly."""
from __future__ import annotations

import math
import random
import struct
import subprocess
import sys

import pytest

from interface import ParameterError, values
from project_paths import ROOT, SSP_DIR

BOOLEAN_OK = [(True, True), (False, False), (1, True), (0, False), ("true", True), ("FALSE", False),
              (" 1 ", True), ("0", False), (1.0, True)]
BOOLEAN_REFUSED = ["yes", "no", "", "2", 2, -1, 0.5, None, "truth"]


@pytest.mark.parametrize("value,expected", BOOLEAN_OK)
def test_boolean_accepts_the_xs_boolean_forms(value, expected):
    assert values.coerce("Boolean", value) is expected


@pytest.mark.parametrize("value", BOOLEAN_REFUSED)
def test_boolean_refuses_everything_else(value):
    with pytest.raises((ValueError, TypeError)):
        values.coerce("Boolean", value)


@pytest.mark.parametrize("type_,value", [("Real", True), ("Integer", False), ("Integer", 2.5), ("Integer", "2.5"),
                                         ("Real", "abc")])
def test_numbers_refuse_bools_and_fractions(type_, value):
    with pytest.raises(ValueError):
        values.coerce(type_, value)


def test_reals_written_read_back_bit_for_bit():
    rng = random.Random(7)
    samples = [0.1, 1e-300, -0.0, 5e-324, 1.7976931348623157e308, math.pi]
    samples += [struct.unpack("<d", rng.getrandbits(64).to_bytes(8, "little"))[0] for _ in range(2000)]
    for x in samples:
        if not math.isfinite(x):
            continue
        back = values.parse("Real", values.format_value("Real", x))
        assert struct.pack("<d", back) == struct.pack("<d", x)


def test_formats_of_xml_and_csv():
    assert values.format_value("Boolean", 1) == "true"
    assert values.csv_cell("Boolean", True) == "1"
    assert values.format_value("Integer", 3.0) == "3"
    assert values.csv_cell("Real", 2) == "2.0"


def test_component_constructor_uses_the_rule():
    from environment.environment import TargetEnvironment

    assert TargetEnvironment(mapping="0").mapping == 0
    with pytest.raises(ParameterError, match="mapping"):
        TargetEnvironment(mapping=True)
    with pytest.raises(ParameterError, match="mapping"):
        TargetEnvironment(mapping=0.5)


def test_command_line_override_refused_with_one_error_line(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "cosim", "run", str(SSP_DIR / "s2_virtual.ssp"), "--backend",
                           "direct", "--stop-time", "0.01", "--no-progress", "--out", str(tmp_path),
                           "--param", "Target.mapping=yes"], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == ["error: --param Target.mapping: value 'yes' is not a valid Integer"]


def test_study_values_follow_the_rule():
    from cosim.errors import CosimError
    from cosim.study.params import coerce

    assert coerce("x", "true", "Boolean") is True
    with pytest.raises(CosimError):
        coerce("x", "yes", "Boolean")
    with pytest.raises(CosimError):
        coerce("x", math.inf, "Real")
