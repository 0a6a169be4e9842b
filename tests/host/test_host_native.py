"""A plain C FMI 2.0 host loads every FMU in a process that holds no Python, with no LD_PRELOAD.

``fmi_host.c`` (next to this file) is compiled with gcc; it ``dlopen``\\ s the FMU binary with
``RTLD_LOCAL`` exactly as a native simulation tool does.  The FMU binary (``fmus/native``) links
glibc only and finds a CPython 3.11 installation itself at ``fmi2Instantiate``
(``fmus/native/pyfind.c``).  The tests show that

* every FMU is instantiated, initialised and stepped, its outputs equal, bit for bit, what fmpy
  reads from the same FMU, lie within their declared ranges and obey the physics;
* each documented way of naming the Python installation works and gives the same numbers,
  including a different CPython 3.11 installation (Debian's) than the one the FMUs were built
  with; an explicit setting that is wrong, and a machine with no usable Python at all, make
  ``fmi2Instantiate`` return NULL after one message that says what to set;
* no path of the build machine is inside any FMU, and the binary refers to no libpython symbol.
"""
from __future__ import annotations

import math
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path
from typing import Dict, List

import pytest
from fmpy import extract, read_model_description

from cosim.engine.units import FMUUnit
from project_paths import FMU_NAMES, ROOT

HOST_SOURCE = Path(__file__).with_name("fmi_host.c")
STEPS = 100
DT = 1e-3
VENV_PYTHON = Path(sysconfig.get_path("scripts")) / f"python{sys.version_info.major}.{sys.version_info.minor}"
SITE = list(dict.fromkeys([sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]]))


# ---------------------------------------------------------------- fixtures and helpers

@pytest.fixture(scope="module")
def host(tmp_path_factory) -> Path:
    """The C host, compiled with gcc."""
    exe = tmp_path_factory.mktemp("host") / "fmi_host"
    subprocess.run(["gcc", "-std=c99", "-O1", "-Wall", "-Wextra", "-Werror",
                    "-o", str(exe), str(HOST_SOURCE), "-ldl"], check=True)
    return exe


def other_python():
    """A CPython 3.11 installation other than the one running the tests (a vendor's), or None."""
    for prefix in (Path("/usr"), Path("/usr/local")):
        if (prefix / "lib" / "python3.11" / "os.py").is_file() and prefix.resolve() != Path(sys.base_prefix).resolve():
            for lib in (prefix / "lib" / "x86_64-linux-gnu", prefix / "lib"):
                if (lib / "libpython3.11.so.1.0").is_file():
                    return prefix
    return None


def native_env(mode: str = "program") -> Dict[str, str]:
    """A host process environment with nothing of this Python in it, plus one documented route.

    ``program``: HMI_FMU_PYTHON = the venv's python; ``home``: PYTHONHOME = the base installation,
    PYTHONPATH = the venv's site-packages; ``path``: the venv's bin first on PATH; ``other``:
    PYTHONHOME = another installation (Debian's /usr) with this venv's packages; ``bare``: none.
    PATH always holds /usr/bin, where Debian's python3.11 (without the packages) lives.
    """
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("PYTHON", "LD_", "VIRTUAL_ENV", "HMI_FMU_"))}
    env["PATH"] = "/usr/local/bin:/usr/bin:/bin"
    if mode == "program":
        env["HMI_FMU_PYTHON"] = str(VENV_PYTHON)
    elif mode == "home":
        env["PYTHONHOME"] = sys.base_prefix
        env["PYTHONPATH"] = os.pathsep.join(SITE)
    elif mode == "path":
        env["PATH"] = str(VENV_PYTHON.parent) + os.pathsep + env["PATH"]
    elif mode == "other":
        env["PYTHONHOME"] = str(other_python())
        env["PYTHONPATH"] = os.pathsep.join(SITE)
    elif mode != "bare":
        raise ValueError(mode)
    return env


def variables(fmu: Path):
    md = read_model_description(str(fmu))
    return md, {v.name: v for v in md.modelVariables}


def start(vars_, name: str) -> float:
    return float(vars_[name].start)


def outputs(md) -> List:
    return [v for v in md.modelVariables if v.causality == "output" and v.type in ("Real", "Integer", "Boolean")]


@pytest.fixture(scope="module")
def unzipped(fmu_dir, tmp_path_factory) -> Dict[str, Path]:
    out = tmp_path_factory.mktemp("unzipped")
    return {n: Path(extract(str(fmu_dir / f"{n}.fmu"), unzipdir=str(out / n))) for n in FMU_NAMES}


def run_host(host: Path, fmu: Path, directory: Path, names: List[str], sets: Dict[str, float] = None,
             mode: str = "program", steps: int = STEPS, flags: List[str] = (), env=None, guid=None):
    """Run the C host on the extracted ``fmu``; returns (CompletedProcess, rows of [t, values...])."""
    md, vars_ = variables(fmu)
    specs = [{"Real": "R", "Integer": "I", "Boolean": "B"}[vars_[n].type] + str(vars_[n].valueReference)
             for n in names]
    cmd = [str(host), *flags, "-n", str(steps), "-h", repr(DT)]
    for n, value in (sets or {}).items():
        cmd += ["-s", f"{vars_[n].valueReference}={value!r}"]
    cmd += [str(directory), md.coSimulation.modelIdentifier, guid or md.guid, *specs]
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env or native_env(mode), timeout=300)
    rows = []
    for line in proc.stdout.splitlines():
        k, t, *vals = line.split()
        rows.append([float(t)] + [int(x) if s[0] in "IB" else float(x) for s, x in zip(specs, vals)])
    return proc, rows


def fmpy_trace(fmu: Path, unzip: Path, steps: int = STEPS) -> List[List]:
    """Outputs of ``fmu`` run by fmpy (cosim.engine.units.FMUUnit): after initialisation, then after each step."""
    unit = FMUUnit(fmu.stem, fmu, {}, unzip, 0.0, 1.0)
    try:
        trace = [unit.outputs()]
        for k in range(steps):
            unit.step(k * DT, DT)
            trace.append(unit.outputs())
    finally:
        unit.terminate()
    return trace


@pytest.fixture(scope="module")
def native_runs(host, fmu_dir, unzipped) -> Dict[str, tuple]:
    """Every FMU run in the C host with start inputs, all outputs read, 100 steps."""
    runs = {}
    for name in FMU_NAMES:
        md, _ = variables(fmu_dir / f"{name}.fmu")
        names = [v.name for v in outputs(md)]
        runs[name] = (names, *run_host(host, fmu_dir / f"{name}.fmu", unzipped[name], names))
    return runs


# ---------------------------------------------------------------- the C host runs every FMU

@pytest.mark.parametrize("name", FMU_NAMES)
def test_c_host_steps_every_fmu(native_runs, fmu_dir, name):
    names, proc, rows = native_runs[name]
    assert proc.returncode == 0, proc.stderr
    assert len(rows) == STEPS + 1
    assert [r[0] for r in rows] == [k * DT for k in range(STEPS + 1)]
    _, vars_ = variables(fmu_dir / f"{name}.fmu")
    for j, n in enumerate(names, start=1):
        v = vars_[n]
        for row in rows:
            x = row[j]
            assert math.isfinite(x), f"{n} = {x}"
            if v.type == "Boolean":
                assert x in (0, 1)
            if v.min is not None:
                assert x >= float(v.min), f"{n} = {x} < min {v.min}"
            if v.max is not None:
                assert x <= float(v.max), f"{n} = {x} > max {v.max}"


@pytest.mark.parametrize("name", FMU_NAMES)
def test_c_host_equals_fmpy(native_runs, fmu_dir, tmp_path, name):
    """Same FMU, two hosts (one without Python of its own): every output of every step to the last bit."""
    names, proc, rows = native_runs[name]
    assert proc.returncode == 0, proc.stderr
    trace = fmpy_trace(fmu_dir / f"{name}.fmu", tmp_path)
    assert len(trace) == len(rows)
    for k, (row, ref) in enumerate(zip(rows, trace)):
        assert row[1:] == [int(x) if isinstance(x, bool) else x for x in ref], f"step {k}"


@pytest.mark.parametrize("flags", [["-k"], ["-l", "-k"], ["-l"]], ids=["now-no-dlclose", "lazy-no-dlclose", "lazy"])
@pytest.mark.parametrize("name", FMU_NAMES)
def test_c_host_exits_cleanly(host, fmu_dir, unzipped, native_runs, name, flags):
    """Exit with or without dlclose, eager or lazy binding: status 0, same numbers."""
    names, _, reference = native_runs[name]
    proc, rows = run_host(host, fmu_dir / f"{name}.fmu", unzipped[name], names, steps=20, flags=flags)
    assert proc.returncode == 0, proc.stderr
    assert rows == reference[:21]


def test_plant_rests_with_zero_inputs(native_runs, fmu_dir):
    """No force in, no motion out: x_E and x_L stay at the parameters' start positions."""
    names, proc, rows = native_runs["HmiPlant"]
    assert proc.returncode == 0, proc.stderr
    _, vars_ = variables(fmu_dir / "HmiPlant.fmu")
    q = start(vars_, "encoder_resolution")
    col = {n: [r[1 + names.index(n)] for r in rows] for n in names}
    for axis in "xy":
        assert all(abs(x - start(vars_, f"x_E0_{axis}")) <= q for x in col[f"x_E_{axis}"])
        assert all(abs(x - start(vars_, f"x_L0_{axis}")) <= q for x in col[f"x_L_{axis}"])
        assert all(v == 0.0 for v in col[f"v_E_{axis}"] + col[f"v_L_{axis}"])


def test_plant_accelerates_by_force_over_mass(host, fmu_dir, unzipped):
    """A constant manipulator force F moves the end-effector by F t^2 / (2 m_E), the PPU backwards."""
    fmu = fmu_dir / "HmiPlant.fmu"
    _, vars_ = variables(fmu)
    m_E, F = start(vars_, "m_E"), 0.5 * start(vars_, "F_E_max")
    names = ["x_E_x", "x_E_y", "x_L_x", "F_E_act_x"]
    proc, rows = run_host(host, fmu, unzipped["HmiPlant"], names, sets={"F_E_cmd_x": F})
    assert proc.returncode == 0, proc.stderr
    q = start(vars_, "encoder_resolution")
    for t, x_E_x, x_E_y, x_L_x, F_act in rows[1:]:
        expected = F * t * t / (2 * m_E)
        assert abs((x_E_x - start(vars_, "x_E0_x")) - expected) <= 0.03 * expected + 2 * q, t
        assert abs(x_E_y - start(vars_, "x_E0_y")) <= q
        assert x_L_x <= start(vars_, "x_L0_x") + q
        # the linkage (arm_model 1) realises the command through the motors (J^T mapping, torque
        # lag): the actual force equals it to within 0.1 %; the lumped model passes it exactly
        assert abs(F_act - F) <= 1e-3 * F if start(vars_, "arm_model") == 1 else F_act == F
    t_end, x_L_end = rows[-1][0], rows[-1][3]
    assert 2 * q < start(vars_, "x_L0_x") - x_L_end < F * t_end ** 2 / (2 * start(vars_, "m_Lx")) + 2 * q


def test_user_walks_no_faster_than_declared(native_runs, fmu_dir):
    names, proc, rows = native_runs["HmiUser"]
    assert proc.returncode == 0, proc.stderr
    _, vars_ = variables(fmu_dir / "HmiUser.fmu")
    v_max = float(vars_["v_walk_now"].max)
    s = [r[1 + names.index("s_walked")] for r in rows]
    assert s[0] == 0.0
    assert all(0.0 <= b - a <= v_max * DT * (1 + 1e-12) for a, b in zip(s, s[1:]))


# ---------------------------------------------------------------- finding the Python installation

@pytest.mark.parametrize("mode", ["home", "path", "other"])
@pytest.mark.parametrize("name", ["HmiPlant", "HmiAdmittance"])
def test_documented_routes_agree(host, fmu_dir, unzipped, native_runs, mode, name):
    """HMI_FMU_PYTHON, PYTHONHOME+PYTHONPATH, the venv on PATH, and another CPython 3.11
    installation (Debian's runtime and standard library, this venv's packages): same numbers."""
    if mode == "other" and other_python() is None:
        pytest.skip("no second CPython 3.11 installation on this machine")
    names, _, reference = native_runs[name]
    proc, rows = run_host(host, fmu_dir / f"{name}.fmu", unzipped[name], names, mode=mode)
    assert proc.returncode == 0, proc.stderr
    assert rows == reference
    if mode == "other":
        assert f"PYTHONHOME ({other_python()}/lib" in proc.stderr  # that installation served the FMU


def _one_error(proc) -> str:
    errors = [line for line in proc.stderr.splitlines() if "fmi2Error" in line]
    assert proc.returncode != 0
    assert len(errors) == 1, proc.stderr
    return errors[0]


def test_without_settings_a_python_without_the_packages_is_reported(host, fmu_dir, unzipped):
    """Only Debian's bare python3.11 on PATH: fmi2Instantiate returns NULL naming what to set."""
    proc, rows = run_host(host, fmu_dir / "HmiPlant.fmu", unzipped["HmiPlant"], ["x_E_x"], mode="bare")
    if proc.returncode == 0:
        pytest.skip("the Python installation on PATH itself provides the FMU's packages")
    line = _one_error(proc)
    assert "fmi2Instantiate" in line and "No module named" in line and "HMI_FMU_PYTHON" in line
    assert "fmi2Instantiate returned NULL" in proc.stderr and rows == []


@pytest.mark.parametrize("var,value", [("HMI_FMU_PYTHON", "/nonexistent/bin/python3.11"),
                                       ("PYTHONHOME", "/nonexistent")])
def test_a_wrong_explicit_setting_is_reported_not_replaced(host, fmu_dir, unzipped, var, value):
    env = native_env("bare")
    env[var] = value
    proc, rows = run_host(host, fmu_dir / "HmiPlant.fmu", unzipped["HmiPlant"], ["x_E_x"], env=env)
    line = _one_error(proc)
    assert f"{var}={value} is not usable" in line and rows == []


def test_no_python_at_all_is_reported(host, fmu_dir, unzipped, tmp_path):
    """A machine without CPython 3.11 (hidden in a private mount namespace): NULL and one message."""
    unshare, mount = shutil.which("unshare"), shutil.which("mount")
    if unshare is None or mount is None or os.geteuid() != 0:
        pytest.skip("needs unshare and root to hide this machine's Python installations")
    hide = [p for p in ("/usr/bin/python3.11", "/usr/local/bin/python3.11",
                        "/usr/lib/x86_64-linux-gnu/libpython3.11.so.1.0") if os.path.exists(p)]
    md, vars_ = variables(fmu_dir / "HmiPlant.fmu")
    empty = tmp_path / "bin"
    empty.mkdir()
    script = "".join(f"{mount} --bind /dev/null {p} && " for p in hide) + " ".join(
        [str(host), "-n", "1", str(unzipped["HmiPlant"]), "HmiPlant", f"'{md.guid}'", "R0"])
    env = native_env("bare")
    env["PATH"] = str(empty)
    probe = subprocess.run([unshare, "-m", "true"], capture_output=True)
    if probe.returncode != 0:
        pytest.skip(f"unshare -m is not permitted here: {probe.stderr.decode().strip()}")
    proc = subprocess.run([unshare, "-m", "/bin/sh", "-c", script], capture_output=True, text=True, env=env,
                          timeout=120)
    line = _one_error(proc)
    assert "no usable CPython 3.11 installation found" in line and "HMI_FMU_PYTHON" in line, line


def test_wrong_guid_is_refused(host, fmu_dir, unzipped):
    proc, rows = run_host(host, fmu_dir / "HmiTarget.fmu", unzipped["HmiTarget"], ["F_ref_x"],
                          guid="{00000000-0000-0000-0000-000000000000}")
    line = _one_error(proc)
    assert "is not this FMU's GUID" in line and rows == []


# ---------------------------------------------------------------- portable binaries

def test_no_build_machine_path_in_any_fmu(fmu_dir):
    """Neither the repository, the venv nor the build Python's prefix appears in any archive entry."""
    needles = {str(ROOT).encode(), sys.prefix.encode(), sys.base_prefix.encode(), b"/root/", b"/work/",
               b"/tmp/"}
    for name in FMU_NAMES:
        with zipfile.ZipFile(fmu_dir / f"{name}.fmu") as z:
            for entry in z.namelist():
                data = z.read(entry)
                for needle in needles:
                    assert needle not in data, f"{name}.fmu:{entry} contains {needle!r}"


def _readelf(*args) -> str:
    return subprocess.run(["readelf", "-W", *args], capture_output=True, text=True, check=True).stdout


def test_binary_needs_glibc_only(fmu_dir, tmp_path):
    """No run path, no libpython among the needed libraries, no undefined Python symbol."""
    with zipfile.ZipFile(fmu_dir / "HmiPlant.fmu") as z:
        so = tmp_path / "HmiPlant.so"
        so.write_bytes(z.read("binaries/linux64/HmiPlant.so"))
    dyn = _readelf("-d", str(so))
    needed = sorted(line.split("[")[1].rstrip("]") for line in dyn.splitlines() if "(NEEDED)" in line)
    assert set(needed) <= {"libc.so.6", "libdl.so.2", "libm.so.6"}, needed
    assert "RPATH" not in dyn and "RUNPATH" not in dyn
    undefined = [line.split()[-1] for line in _readelf("--dyn-syms", str(so)).splitlines()
                 if " UND " in line and line.split()[-1].startswith(("Py", "_Py"))]
    assert undefined == []
