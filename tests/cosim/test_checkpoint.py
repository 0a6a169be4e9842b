"""``--checkpoint-every`` and ``--resume``: an interrupted run continues bit for bit."""
from __future__ import annotations

import os
import pickle
import signal
import subprocess
import sys
import time

import pytest

from cosim.engine import master
from cosim.engine.master import Interrupted
from cosim.errors import CosimError

S2 = "s2_virtual.ssp"


def _stop_after(n):
    calls = {"n": 0}

    def should_stop():
        calls["n"] += 1
        return calls["n"] >= n
    return should_stop


@pytest.mark.parametrize("algorithm, record_every", [("jacobi", 1), ("gauss-seidel", 3)])
def test_interrupted_run_resumes_bit_for_bit(ssp_dir, tmp_path, algorithm, record_every):
    kw = dict(backend="direct", algorithm=algorithm, stop_time=2.0, record_every=record_every, metrics={})
    ref = master.simulate(ssp_dir / S2, tmp_path / "ref" / "r.csv", **kw)
    out = tmp_path / "run" / "r.csv"
    with pytest.raises(Interrupted):
        master.simulate(ssp_dir / S2, out, checkpoint_every=0.25, should_stop=_stop_after(1300), **kw)
    assert (out.parent / "r.csv.checkpoint").is_file()
    res = master.simulate(ssp_dir / S2, out, checkpoint_every=0.25, resume=True, **kw)
    assert out.read_bytes() == ref.csv.read_bytes()
    assert res.metrics["all"] == pytest.approx(ref.metrics["all"], rel=1e-12)
    assert res.metrics["samples"] == ref.metrics["samples"]
    assert not (out.parent / "r.csv.checkpoint").exists()   # a complete run removes its checkpoint


def kill_after_checkpoint(args, env, cwd, ck, step: int) -> None:
    """Start ``args``, SIGKILL it once its checkpoint ``ck`` has reached ``step``."""
    p = subprocess.Popen(args, env=env, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 300
    while time.time() < deadline and p.poll() is None:
        if ck.is_file():
            with open(ck, "rb") as f:
                if pickle.load(f)["step"] >= step:
                    break
        time.sleep(0.05)
    assert p.poll() is None, "the run ended before it could be killed"
    p.send_signal(signal.SIGKILL)
    p.wait()


def test_resume_after_sigkill_in_another_process(ssp_dir, tmp_path):
    args = [sys.executable, "-m", "cosim", "run", str(ssp_dir / S2), "--stop-time", "8", "--no-progress",
            "--backend", "direct", "--checkpoint-every", "0.5"]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
    ref = subprocess.run(args[:4] + ["--out", str(tmp_path / "ref")] + args[4:8], env=env, capture_output=True,
                         text=True, cwd=tmp_path, timeout=600)
    assert ref.returncode == 0, ref.stderr
    out = tmp_path / "run"
    kill_after_checkpoint(args + ["--out", str(out)], env, tmp_path, out / "s2_virtual.csv.checkpoint", 1500)
    proc = subprocess.run(args + ["--out", str(out), "--resume"], env=env, capture_output=True, text=True,
                          cwd=tmp_path, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert (out / "s2_virtual.csv").read_bytes() == (tmp_path / "ref" / "s2_virtual.csv").read_bytes()


def test_resume_with_other_options_is_refused(ssp_dir, tmp_path):
    out = tmp_path / "r.csv"
    with pytest.raises(Interrupted):
        master.simulate(ssp_dir / S2, out, backend="direct", stop_time=1.0, checkpoint_every=0.1,
                        should_stop=_stop_after(300))
    with pytest.raises(CosimError, match="another stop"):
        master.simulate(ssp_dir / S2, out, backend="direct", stop_time=2.0, checkpoint_every=0.1, resume=True)


@pytest.mark.parametrize("arm_model", [0, 1])
def test_pickled_plant_continues_bit_for_bit(arm_model):
    """pymunk leaves the solver's warm start and the bodies' exact centres out of its pickles; the
    plant carries them (plant.pymunk_state), for the lumped arm and the linkage."""
    from plant.plant import Plant

    def drive(p, k):
        p.F_E_cmd_x, p.F_E_cmd_y = 40.0 * ((k // 50) % 2) - 20.0, 15.0 * ((k // 70) % 2)
        p.F_L_cmd_x, p.F_L_cmd_y = 30.0, -15.0
        p.do_step(k * 1e-3, 1e-3)

    a = Plant(arm_model=arm_model)
    for k in range(300):
        drive(a, k)
    b = pickle.loads(pickle.dumps(a))
    for k in range(300, 900):
        for p in (a, b):
            drive(p, k)
        assert a.true_state() == b.true_state(), k


def _fmus_save_state(ssp) -> bool:
    import tempfile

    from cosim.ssp.read import open_ssp

    with tempfile.TemporaryDirectory() as tmp:
        desc = open_ssp(ssp, tmp)
        from fmpy import read_model_description

        cs = [read_model_description(str(c.fmu)).coSimulation for c in desc.components.values()]
    return all(c.canGetAndSetFMUstate and c.canSerializeFMUstate for c in cs)


def test_fmu_backend_checkpoints_through_the_fmi_state_api(ssp_dir, tmp_path):
    """FMUs that declare canGetAndSetFMUstate/canSerializeFMUstate resume bit for bit; others are refused."""
    ssp = ssp_dir / S2
    kw = dict(backend="fmu", stop_time=1.0)
    if not _fmus_save_state(ssp):
        with pytest.raises(CosimError, match="canGetAndSetFMUstate"):
            master.simulate(ssp, tmp_path / "r.csv", checkpoint_every=0.25, **kw)
        return
    ref = master.simulate(ssp, tmp_path / "ref.csv", **kw)
    out = tmp_path / "r.csv"
    with pytest.raises(Interrupted):
        master.simulate(ssp, out, checkpoint_every=0.25, should_stop=_stop_after(620), **kw)
    master.simulate(ssp, out, checkpoint_every=0.25, resume=True, **kw)
    assert out.read_bytes() == ref.csv.read_bytes()
