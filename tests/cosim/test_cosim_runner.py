"""The fmpy master and the direct runner on the closed loop."""
from __future__ import annotations

import signal
import subprocess
import sys
import time

import pytest

from cosim.engine import master
from cosim.errors import CosimError
from cosim.engine.record import read_csv
from cosim.model.scenarios import SCENARIOS
from cosim.ssp.read import Connection


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_closed_loop_runs_for_every_scenario(ssp_dir, tmp_path, name):
    res = master.simulate(ssp_dir / f"{name}.ssp", tmp_path / "r.csv", stop_time=0.5, workdir=tmp_path)
    d = read_csv(res.csv)
    assert res.steps == 500 and len(d["time"]) == 501
    assert d["time"][-1] == pytest.approx(0.5)


@pytest.mark.parametrize("name,algorithm", [("s1_rope", "jacobi"), ("s2_virtual", "jacobi"),
                                            ("s1_fused", "gauss-seidel")])
def test_fmu_run_equals_direct_run_bit_for_bit(ssp_dir, tmp_path, name, algorithm):
    a = master.simulate(ssp_dir / f"{name}.ssp", tmp_path / "fmu.csv", backend="fmu", algorithm=algorithm,
                        stop_time=2.0, workdir=tmp_path)
    b = master.simulate(ssp_dir / f"{name}.ssp", tmp_path / "direct.csv", backend="direct", algorithm=algorithm,
                        stop_time=2.0, workdir=tmp_path)
    assert a.csv.read_bytes() == b.csv.read_bytes()


def test_rerun_gives_identical_csv(ssp_dir, tmp_path):
    a = master.simulate(ssp_dir / "s1_fused.ssp", tmp_path / "a.csv", stop_time=1.0, workdir=tmp_path)
    b = master.simulate(ssp_dir / "s1_fused.ssp", tmp_path / "b.csv", stop_time=1.0, workdir=tmp_path)
    assert a.csv.read_bytes() == b.csv.read_bytes()


def test_csv_header_names_components_and_units(ssp_dir, tmp_path):
    res = master.simulate(ssp_dir / "s1_rope.ssp", tmp_path / "a.csv", stop_time=0.01, workdir=tmp_path)
    header = res.csv.read_text().splitlines()[0].split(",")
    assert header[0] == "time [s]"
    assert "Plant.x_E_x [m]" in header and "Plant.F_H_x [N]" in header and "Prepositioner.kappa [rad]" in header


def test_parameter_override_changes_the_run(ssp_dir, tmp_path):
    base = master.simulate(ssp_dir / "s1_rope.ssp", tmp_path / "a.csv", stop_time=0.3, workdir=tmp_path)
    over = master.simulate(ssp_dir / "s1_rope.ssp", tmp_path / "b.csv", stop_time=0.3, workdir=tmp_path,
                           overrides=["Plant.m_Lx=200.0"])
    assert base.csv.read_bytes() != over.csv.read_bytes()
    with pytest.raises(CosimError, match="no parameter"):
        master.simulate(ssp_dir / "s1_rope.ssp", tmp_path / "c.csv", stop_time=0.1, workdir=tmp_path,
                        overrides=["Plant.nonsense=1"])
    with pytest.raises(CosimError, match="not a valid Real"):
        master.simulate(ssp_dir / "s1_rope.ssp", tmp_path / "c.csv", stop_time=0.1, workdir=tmp_path,
                        overrides=["Plant.m_E=heavy"])


def test_refused_parameter_is_reported(ssp_dir, tmp_path):
    from cosim.errors import SimulationError

    with pytest.raises(SimulationError, match="l1"):
        master.simulate(ssp_dir / "s1_rope.ssp", tmp_path / "c.csv", stop_time=0.1, workdir=tmp_path,
                        overrides=["Plant.l1=0.9"])


class _Source:
    output_names = [("y", "Real")]
    input_names = []
    units = {"y": "m"}

    def __init__(self):
        self.t = 0.0

    def outputs(self):
        return [1.0 + self.t]

    def bind_inputs(self, positions):
        pass

    def set_inputs(self, values):
        pass

    def step(self, t, dt):
        self.t = t + dt

    def terminate(self):
        pass


class _Sink(_Source):
    output_names = [("seen", "Real")]
    input_names = [("u", "Real")]

    def __init__(self):
        super().__init__()
        self.u = 0.0
        self.log = []

    def outputs(self):
        return [self.u]

    def set_inputs(self, values):
        self.u = values[0]
        self.log.append(values[0])


def test_linear_transformation_and_algorithms():
    """A connection's factor and offset are applied; Jacobi lags one step behind Gauss-Seidel."""
    conn = [Connection("A", "y", "B", "u", factor=2.0, offset=-0.5)]
    for algorithm, first in (("jacobi", 2.0 * 1.0 - 0.5), ("gauss-seidel", 2.0 * 1.001 - 0.5)):
        units = {"A": _Source(), "B": _Sink()}
        m = master.Master(units, conn, algorithm)
        m.run(0.0, 0.003, 0.001)
        assert units["B"].log[0] == first
    # Gauss-Seidel steps A before B (SSD order for unknown names), so B sees A's new output in the same step
    units = {"A": _Source(), "B": _Sink()}
    master.Master(units, conn, "gauss-seidel").run(0.0, 0.002, 0.001)
    assert units["B"].log[1] == 2.0 * (1.0 + 0.002) - 0.5
    units = {"A": _Source(), "B": _Sink()}
    master.Master(units, conn, "jacobi").run(0.0, 0.002, 0.001)
    assert units["B"].log[1] == 2.0 * (1.0 + 0.001) - 0.5


def test_interrupted_run_keeps_a_readable_partial_csv(ssp_dir, tmp_path):
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "cosim", "run", str(ssp_dir / "s1_rope.ssp"), "--out", str(out),
                             "--no-progress"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    csv = out / "s1_rope.csv"
    deadline = time.time() + 120
    while time.time() < deadline and (not csv.exists() or csv.stat().st_size < 200_000):
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "kept" in err
    d = read_csv(csv)
    assert 100 < len(d["time"]) < 32_001
    assert (d["time"][1:] > d["time"][:-1]).all()


def test_cli_help_for_every_command():
    from cosim.cli import parser

    commands = parser()._subparsers._group_actions[0].choices
    for name in commands:
        proc = subprocess.run([sys.executable, "-m", "cosim", name, "--help"], capture_output=True, text=True)
        assert proc.returncode == 0 and "usage:" in proc.stdout, name


def test_background_writer_and_in_process_writer_give_the_same_file(tmp_path):
    import math

    from cosim.engine.record import CSVRecorder

    rows = [(k * 1e-3, [math.sin(k) * 1e3, 1.0 / (k + 3), k % 2 == 0, k]) for k in range(1234)]
    for background in (True, False):
        rec = CSVRecorder(tmp_path / f"{background}.csv", ["a", "b", "flag", "count"], ["m", "N", "", ""],
                          flush_every=100, boolean_columns=[2], integer_columns=[3], background=background)
        for t, v in rows:
            rec.write(t, v)
        rec.close()
    a, b = (tmp_path / "True.csv").read_text(), (tmp_path / "False.csv").read_text()
    assert a == b
    lines = a.splitlines()
    assert lines[0] == "time [s],a [m],b [N],flag,count" and len(lines) == 1235
    assert lines[2] == f"{1e-3!r},{math.sin(1) * 1e3!r},{1.0 / 4!r},0,1"
