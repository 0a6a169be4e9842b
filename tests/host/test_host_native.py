"""A plain C FMI 2.0 host loads every FMU once it is made native-loadable, without LD_PRELOAD.

``fmi_host.c`` (next to this file) is compiled with gcc; it ``dlopen``\\ s the FMU
binary with ``RTLD_LOCAL`` in a process that holds no Python, exactly as a native
simulation tool does.  The FMUs are copies of ``build/fmus`` rewritten by
:func:`native_loader.make_native_loadable`.  The tests show that

* every patched FMU is instantiated, initialised and stepped 100 times, and its
  outputs equal, bit for bit, what fmpy reads from the unpatched FMU, lie within
  their declared ranges, and obey the physics (the plant rests with zero inputs and
  accelerates by F/m under a manipulator force);
* the unpatched FMU, and an FMU that only gains libpython as a needed library,
  fail in the same host (the helper is what makes it work);
* the documented ways to point the embedded interpreter at the environment work;
* the patch changes nothing for Python hosts: ``fmpy validate`` finds no problem,
  all other archive entries are byte-identical and fmpy results are bit-identical.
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
from fmpy.validation import validate_fmu

from cosim.engine.units import FMUUnit
from project_paths import FMU_NAMES, ROOT

sys.path.insert(0, str(ROOT / "fmus"))
import native_loader  # noqa: E402
from native_loader import HELPER_NAME, make_native_loadable, python_runtime  # noqa: E402

pytestmark = pytest.mark.skipif(not sysconfig.get_config_var("Py_ENABLE_SHARED"),
                                reason="this Python has no shared libpython: native hosts cannot load pythonfmu FMUs")

HOST_SOURCE = Path(__file__).with_name("fmi_host.c")
STEPS = 100
DT = 1e-3


# ---------------------------------------------------------------- fixtures and helpers

@pytest.fixture(scope="module")
def host(tmp_path_factory) -> Path:
    """The C host, compiled with gcc."""
    exe = tmp_path_factory.mktemp("host") / "fmi_host"
    subprocess.run(["gcc", "-std=c99", "-O1", "-Wall", "-Wextra", "-Werror",
                    "-o", str(exe), str(HOST_SOURCE), "-ldl"], check=True)
    return exe


def pythonfmu_binary() -> Path:
    """The Linux binary pythonfmu copies, unchanged, into every FMU it builds.

    Found through the installed distribution: once fmpy has run an FMU in this process,
    ``import pythonfmu`` may give the copy bundled in that FMU's resources.
    """
    from importlib.metadata import distribution

    return Path(distribution("pythonfmu").locate_file("pythonfmu/resources/binaries/linux64/libpythonfmu-export.so"))


def unpatch(fmu: Path, out: Path) -> Path:
    """``fmu`` as pythonfmu and fmus/build.py wrote it, before :func:`make_native_loadable`.

    ``build/fmus`` may hold FMUs that are already native-loadable (when the build applies the
    patch): their Linux binary is then replaced by pythonfmu's own and the two added entries
    are dropped.  An FMU that was not patched is copied unchanged.
    """
    with zipfile.ZipFile(fmu) as zin:
        names = zin.namelist()
        if f"binaries/linux64/{HELPER_NAME}" not in names:
            return Path(shutil.copy2(fmu, out))
        with zipfile.ZipFile(out, "w") as zout:
            for info in zin.infolist():
                if info.filename in (f"binaries/linux64/{HELPER_NAME}", native_loader.DOC_NAME):
                    continue
                data = zin.read(info.filename)
                if info.filename == f"binaries/linux64/{fmu.stem}.so":
                    data = pythonfmu_binary().read_bytes()
                zout.writestr(info, data)
    return out


@pytest.fixture(scope="module")
def plain(fmu_dir, tmp_path_factory) -> Dict[str, Path]:
    """Every built FMU as pythonfmu made it (not native-loadable)."""
    out = tmp_path_factory.mktemp("plain")
    return {name: unpatch(fmu_dir / f"{name}.fmu", out / f"{name}.fmu") for name in FMU_NAMES}


@pytest.fixture(scope="module")
def native(plain, tmp_path_factory) -> Dict[str, Path]:
    """Native-loadable copies of every built FMU (``build/fmus`` is left alone)."""
    out = tmp_path_factory.mktemp("native")
    fmus = {}
    for name in FMU_NAMES:
        fmus[name] = Path(shutil.copy2(plain[name], out / f"{name}.fmu"))
        make_native_loadable(fmus[name])
    return fmus


def system_python():
    """Another CPython of the same minor version, as a vendor machine would have: (prefix, libdir) or None."""
    rt = python_runtime()
    out = subprocess.run(["/sbin/ldconfig", "-p"], capture_output=True, text=True).stdout
    for line in out.splitlines():
        if line.strip().startswith(rt["soname"] + " ") and "x86-64" in line:
            lib = Path(line.split("=>")[-1].strip())
            if lib.resolve() != Path(rt["library"]).resolve():
                prefix = Path("/usr")
                if (prefix / "lib" / f"python{rt['version']}" / "os.py").is_file():
                    return prefix, lib.parent
    return None


def native_env(mode: str = "home") -> Dict[str, str]:
    """A host process environment with nothing of this Python in it, plus one documented route.

    ``home``: PYTHONHOME = base installation, PYTHONPATH = the environment's site-packages;
    ``program``: HMI_FMU_PYTHON = the environment's python; ``path``: its bin folder first on PATH.
    """
    rt = python_runtime()
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("PYTHON", "LD_", "VIRTUAL_ENV", "HMI_FMU_"))}
    env["PATH"] = "/usr/local/bin:/usr/bin:/bin"
    if mode == "home":
        env["PYTHONHOME"] = rt["base_prefix"]
        env["PYTHONPATH"] = os.pathsep.join(dict.fromkeys([rt["purelib"], rt["platlib"]]))
    elif mode == "program":
        env["HMI_FMU_PYTHON"] = rt["executable"]
    elif mode == "path":
        env["PATH"] = str(Path(rt["executable"]).parent) + os.pathsep + env["PATH"]
    elif mode != "bare":
        raise ValueError(mode)
    assert "LD_PRELOAD" not in env
    return env


def variables(fmu: Path):
    """modelDescription: GUID, model identifier, variables by name."""
    md = read_model_description(str(fmu))
    return md, {v.name: v for v in md.modelVariables}


def start(vars_, name: str) -> float:
    return float(vars_[name].start)


def outputs(md) -> List:
    return [v for v in md.modelVariables if v.causality == "output" and v.type in ("Real", "Integer", "Boolean")]


def run_host(host: Path, fmu: Path, unzip: Path, names: List[str], sets: Dict[str, float] = None,
             mode: str = "home", steps: int = STEPS, flags: List[str] = ()):
    """Run the C host on ``fmu``; returns (CompletedProcess, rows of [t, values...])."""
    md, vars_ = variables(fmu)
    directory = Path(extract(str(fmu), unzipdir=str(unzip))) if not unzip.exists() else unzip
    specs = [{"Real": "R", "Integer": "I", "Boolean": "B"}[vars_[n].type] + str(vars_[n].valueReference)
             for n in names]
    cmd = [str(host), *flags, "-n", str(steps), "-h", repr(DT)]
    for n, value in (sets or {}).items():
        cmd += ["-s", f"{vars_[n].valueReference}={value!r}"]
    cmd += [str(directory), md.coSimulation.modelIdentifier, md.guid, *specs]
    proc = subprocess.run(cmd, capture_output=True, text=True, env=native_env(mode), timeout=300)
    rows = []
    for line in proc.stdout.splitlines():
        k, t, *vals = line.split()
        rows.append([float(t)] + [int(x) if s[0] in "IB" else float(x) for s, x in zip(specs, vals)])
    return proc, rows


def fmpy_trace(fmu: Path, unzip: Path, steps: int = STEPS, inputs=None) -> List[List]:
    """Outputs of ``fmu`` run by fmpy (cosim.engine.units.FMUUnit): after initialisation, then after each step."""
    unit = FMUUnit(fmu.stem, fmu, {}, unzip, 0.0, 1.0)
    try:
        if inputs:
            unit.bind_inputs(list(range(len(unit.input_names))))
        trace = [unit.outputs()]
        for k in range(steps):
            if inputs:
                unit.set_inputs(inputs(unit, k))
            unit.step(k * DT, DT)
            trace.append(unit.outputs())
    finally:
        unit.terminate()
    return trace


@pytest.fixture(scope="module")
def native_runs(host, native, tmp_path_factory) -> Dict[str, tuple]:
    """Every patched FMU run in the C host with zero/start inputs, all outputs read, 100 steps."""
    runs = {}
    for name, fmu in native.items():
        md, _ = variables(fmu)
        names = [v.name for v in outputs(md)]
        runs[name] = (names, *run_host(host, fmu, tmp_path_factory.mktemp(name) / "x", names))
    return runs


# ---------------------------------------------------------------- the C host runs every FMU

@pytest.mark.parametrize("name", FMU_NAMES)
def test_c_host_steps_native_fmu(native_runs, native, name):
    names, proc, rows = native_runs[name]
    assert proc.returncode == 0, proc.stderr
    assert len(rows) == STEPS + 1
    assert [r[0] for r in rows] == [k * DT for k in range(STEPS + 1)]
    _, vars_ = variables(native[name])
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
def test_c_host_equals_fmpy_on_unpatched_fmu(native_runs, plain, tmp_path, name):
    """Same model, two hosts, two binaries: every output of every step to the last bit."""
    names, proc, rows = native_runs[name]
    assert proc.returncode == 0, proc.stderr
    trace = fmpy_trace(plain[name], tmp_path)
    assert len(trace) == len(rows)
    for k, (row, ref) in enumerate(zip(rows, trace)):
        assert row[1:] == [int(x) if isinstance(x, bool) else x for x in ref], f"step {k}"


@pytest.mark.parametrize("flags", [["-k"], ["-l", "-k"]], ids=["now-no-dlclose", "lazy-no-dlclose"])
@pytest.mark.parametrize("name", FMU_NAMES)
def test_c_host_exits_cleanly_without_dlclose(host, native, native_runs, tmp_path, name, flags):
    """Exit without dlclose, with eager or lazy binding: status 0, same numbers.

    pythonfmu 0.7.0 alone corrupts the heap at every exit (its library destructor touches its
    interpreter owner after the static destructor freed it; dlclose cannot unload the binary,
    which has STB_GNU_UNIQUE symbols); the patch drops that destructor.
    """
    names, _, reference = native_runs[name]
    proc, rows = run_host(host, native[name], tmp_path / "x", names, steps=20, flags=flags)
    assert proc.returncode == 0, proc.stderr
    assert rows == reference[:21]


def _readelf(*args) -> str:
    return subprocess.run(["readelf", "-W", *args], capture_output=True, text=True, check=True).stdout


def test_unload_destructor_is_dropped_and_nothing_else(native, plain, tmp_path):
    """readelf (binutils) confirms: one .fini_array slot less, and it held pythonfmu's onLibraryUnload."""
    paths = {}
    for which, fmu in (("plain", plain["HmiAdmittance"]), ("native", native["HmiAdmittance"])):
        with zipfile.ZipFile(fmu) as z:
            paths[which] = tmp_path / f"{which}.so"
            paths[which].write_bytes(z.read("binaries/linux64/HmiAdmittance.so"))

    def dynamic(path):
        out = {}
        for line in _readelf("-d", str(path)).splitlines():
            parts = line.split()
            if len(parts) >= 3 and parts[1].startswith("("):
                out.setdefault(parts[1].strip("()"), []).append(" ".join(parts[2:]))
        return out

    def symbol(path, name):
        for line in _readelf("-s", str(path)).splitlines():
            if line.split()[-1:] == [name]:
                return int(line.split()[1], 16)

    before, after = dynamic(paths["plain"]), dynamic(paths["native"])
    size = lambda d: int(d["FINI_ARRAYSZ"][0].split()[0])  # noqa: E731
    assert size(after) == size(before) - 8
    fini = int(after["FINI_ARRAY"][0], 16)
    dropped = fini + size(after)  # the slot no longer in the array
    relocs = {int(line.split()[0], 16): int(line.split()[-1], 16)
              for line in _readelf("-r", str(paths["native"])).splitlines()
              if "R_X86_64_RELATIVE" in line}
    assert relocs[dropped] == symbol(paths["native"], native_loader.UNLOAD_DESTRUCTOR)
    assert relocs[fini] == symbol(paths["native"], "__do_global_dtors_aux")
    # the other dynamic entries are pythonfmu's, plus the two needed libraries and the run path
    assert after["NEEDED"] == [f"Shared library: [{HELPER_NAME}]", f"Shared library: [{python_runtime()['soname']}]",
                               *before["NEEDED"]]
    assert after["RUNPATH"] == [f"Library runpath: [$ORIGIN:{python_runtime()['libdir']}]"]
    assert "RUNPATH" not in before and "RPATH" not in after


def test_plant_rests_with_zero_inputs(native_runs, native):
    """No force in, no motion out: x_E and x_L stay at the parameters' start positions."""
    names, proc, rows = native_runs["HmiPlant"]
    assert proc.returncode == 0, proc.stderr
    _, vars_ = variables(native["HmiPlant"])
    q = start(vars_, "encoder_resolution")
    col = {n: [r[1 + names.index(n)] for r in rows] for n in names}
    for axis in "xy":
        assert all(abs(x - start(vars_, f"x_E0_{axis}")) <= q for x in col[f"x_E_{axis}"])
        assert all(abs(x - start(vars_, f"x_L0_{axis}")) <= q for x in col[f"x_L_{axis}"])
        assert all(v == 0.0 for v in col[f"v_E_{axis}"] + col[f"v_L_{axis}"])
    r0 = math.hypot(start(vars_, "x_E0_x") - start(vars_, "x_L0_x"), start(vars_, "x_E0_y") - start(vars_, "x_L0_y"))
    assert all(abs(r - r0) <= 2 * q for r in col["r"])


def test_plant_accelerates_by_force_over_mass(host, native, tmp_path):
    """A constant manipulator force F moves the end-effector by F t^2 / (2 m_E), the PPU backwards."""
    fmu = native["HmiPlant"]
    _, vars_ = variables(fmu)
    m_E, F = start(vars_, "m_E"), 0.5 * start(vars_, "F_E_max")
    names = ["x_E_x", "x_E_y", "x_L_x", "F_E_act_x"]
    proc, rows = run_host(host, fmu, tmp_path / "x", names, sets={"F_E_cmd_x": F})
    assert proc.returncode == 0, proc.stderr
    q = start(vars_, "encoder_resolution")
    for t, x_E_x, x_E_y, x_L_x, F_act in rows[1:]:
        expected = F * t * t / (2 * m_E)
        assert abs((x_E_x - start(vars_, "x_E0_x")) - expected) <= 0.03 * expected + 2 * q, t
        assert abs(x_E_y - start(vars_, "x_E0_y")) <= q
        assert x_L_x <= start(vars_, "x_L0_x") + q  # the reaction pushes the PPU the other way
        assert F_act == F
    t_end, x_L_end = rows[-1][0], rows[-1][3]
    # the PPU's mass is ten times the end-effector's: it moves back, but much less than the end-effector
    assert 0 < start(vars_, "x_L0_x") - x_L_end < F * t_end ** 2 / (2 * start(vars_, "m_Lx")) + 2 * q
    assert start(vars_, "x_L0_x") - x_L_end > 2 * q


def test_user_walks_no_faster_than_declared(native_runs, native):
    names, proc, rows = native_runs["HmiUser"]
    assert proc.returncode == 0, proc.stderr
    _, vars_ = variables(native["HmiUser"])
    v_max = float(vars_["v_walk_now"].max)
    s = [r[1 + names.index("s_walked")] for r in rows]
    assert s[0] == 0.0
    assert all(0.0 <= b - a <= v_max * DT * (1 + 1e-12) for a, b in zip(s, s[1:]))


# ---------------------------------------------------------------- the patch is what makes it work

def test_unpatched_fmu_fails_in_c_host(host, plain, tmp_path):
    fmu = plain["HmiPlant"]
    proc, rows = run_host(host, fmu, tmp_path / "x", ["x_E_x"])
    assert proc.returncode != 0
    assert "undefined symbol" in proc.stderr and "Py" in proc.stderr, proc.stderr
    assert rows == []


def test_libpython_as_needed_alone_is_not_enough(host, plain, tmp_path):
    """With libpython needed but not global, the extension modules cannot see the C API."""
    fmu = tmp_path / "HmiPlant.fmu"
    shutil.copy2(plain["HmiPlant"], fmu)
    directory = Path(extract(str(fmu), unzipdir=str(tmp_path / "x")))
    rt = python_runtime()
    binary = directory / "binaries" / "linux64" / "HmiPlant.so"
    subprocess.run([native_loader._tool("patchelf"), "--add-needed", rt["soname"], "--set-rpath", rt["libdir"],
                    str(binary)], check=True)
    proc, rows = run_host(host, fmu, directory, ["x_E_x"])
    assert proc.returncode != 0
    assert "undefined symbol" in proc.stderr, proc.stderr
    assert rows == []


def test_helper_names_a_missing_libpython(host, tmp_path):
    """Built for a libpython that is not there, the helper says so on stderr (and the host fails)."""
    lib = tmp_path / "x" / "binaries" / "linux64"
    lib.mkdir(parents=True)
    subprocess.run(["gcc", "-shared", "-fPIC", '-DHMI_PYTHON_SONAME="libpython3.99.so.1.0"', "-o",
                    str(lib / "Missing.so"), str(native_loader.HELPER_SOURCE), "-ldl"], check=True)
    proc = subprocess.run([str(host), str(tmp_path / "x"), "Missing", "{}"], capture_output=True, text=True,
                          env=native_env())
    assert proc.returncode != 0
    assert "hmi_pyglobal: cannot load libpython3.99.so.1.0" in proc.stderr
    assert "LD_LIBRARY_PATH" in proc.stderr


@pytest.mark.parametrize("mode", ["program", "path"])
def test_documented_environment_routes_agree(host, native, native_runs, tmp_path, mode):
    """HMI_FMU_PYTHON, or the environment's bin on PATH, work as PYTHONHOME/PYTHONPATH do."""
    names, _, reference = native_runs["HmiPlant"]
    proc, rows = run_host(host, native["HmiPlant"], tmp_path / "x", names, mode=mode)
    assert proc.returncode == 0, proc.stderr
    assert rows == reference


@pytest.mark.parametrize("name", ["HmiPlant", "HmiAdmittance"])
def test_runs_on_another_python_installation(host, native, native_runs, tmp_path, name):
    """A vendor machine: the system's CPython 3.11 runtime (LD_LIBRARY_PATH) and standard library.

    The FMU was built against another 3.11 installation; only the packages come from this
    environment's site-packages.  Same numbers.
    """
    other = system_python()
    if other is None:
        pytest.skip("no second CPython installation with the same libpython SONAME on this machine")
    prefix, libdir = other
    names, _, reference = native_runs[name]
    md, vars_ = variables(native[name])
    directory = Path(extract(str(native[name]), unzipdir=str(tmp_path / "x")))
    env = native_env("home")
    env.update(PYTHONHOME=str(prefix), LD_LIBRARY_PATH=str(libdir), LD_DEBUG="libs")
    specs = [{"Real": "R", "Integer": "I", "Boolean": "B"}[vars_[n].type] + str(vars_[n].valueReference)
             for n in names]
    proc = subprocess.run([str(host), "-n", str(STEPS), "-h", repr(DT), str(directory),
                           md.coSimulation.modelIdentifier, md.guid, *specs],
                          capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert f"calling init: {libdir / python_runtime()['soname']}" in proc.stderr  # that runtime was used
    rows = [[float(x) for x in line.split()[1:]] for line in proc.stdout.splitlines()]
    assert rows == [[float(x) for x in r] for r in reference]


def test_without_environment_the_failure_is_reported(host, native, tmp_path):
    """No route set: the interpreter starts but cannot import the packages; the host is told why."""
    proc, rows = run_host(host, native["HmiPlant"], tmp_path / "x", ["x_E_x"], mode="bare")
    if proc.returncode == 0:  # the base installation happens to hold the packages: nothing to show
        pytest.skip("the base Python installation itself provides the FMU's packages")
    assert "fmi2Instantiate" in proc.stderr and "ModuleNotFoundError" in proc.stderr, proc.stderr


# ---------------------------------------------------------------- nothing changes for Python hosts

@pytest.mark.parametrize("name", FMU_NAMES)
def test_patched_fmu_is_valid_and_otherwise_identical(native, plain, name):
    fmu = native[name]
    assert validate_fmu(str(fmu)) == []
    with zipfile.ZipFile(plain[name]) as a, zipfile.ZipFile(fmu) as b:
        old = {i.filename: i for i in a.infolist()}
        new = {i.filename: i for i in b.infolist()}
        binary = f"binaries/linux64/{name}.so"
        assert set(new) - set(old) == {f"binaries/linux64/{HELPER_NAME}", "documentation/native-hosts.txt"}
        for n, info in old.items():
            assert (new[n].date_time, new[n].external_attr) == (info.date_time, info.external_attr), n
            if n != binary:
                assert b.read(n) == a.read(n), n
        assert b.read(binary) != a.read(binary)
        doc = b.read("documentation/native-hosts.txt").decode()
    rt = python_runtime()
    assert rt["soname"] in doc and "PYTHONHOME" in doc and "HMI_FMU_PYTHON" in doc


def test_make_native_loadable_is_idempotent(native, tmp_path):
    again = Path(shutil.copy2(native["HmiTarget"], tmp_path / "HmiTarget.fmu"))
    make_native_loadable(again)
    assert again.read_bytes() == native["HmiTarget"].read_bytes()


@pytest.mark.parametrize("name", FMU_NAMES)
def test_build_fmus_are_plain_or_exactly_patched(fmu_dir, native, name):
    """``build/fmus`` holds either pythonfmu's FMU or exactly what make_native_loadable makes of it."""
    built = (fmu_dir / f"{name}.fmu").read_bytes()
    with zipfile.ZipFile(fmu_dir / f"{name}.fmu") as z:
        patched = f"binaries/linux64/{HELPER_NAME}" in z.namelist()
        if not patched:
            assert z.read(f"binaries/linux64/{name}.so") == pythonfmu_binary().read_bytes()
    if patched:
        assert built == native[name].read_bytes()


def _inputs(unit, k):
    """Deterministic, varied input values around each input's start value."""
    vals = []
    for i, (name, type_) in enumerate(unit.input_names):
        if type_ == "Boolean":
            vals.append(k % 37 > 5)
            continue
        v = unit.md_vars[name]
        amp = {"m": 0.05, "m/s": 0.2, "N": 5.0}.get(unit.units[name], 0.0)
        vals.append(float(v.start) + amp * math.sin(0.05 * (i + 1) * k + i))
    return vals


@pytest.mark.parametrize("name", FMU_NAMES)
def test_patched_fmu_gives_identical_results_in_fmpy(native, plain, tmp_path, name):
    traces = []
    for which, fmu in (("unpatched", plain[name]), ("patched", native[name])):
        md, vars_ = variables(fmu)

        def inputs(unit, k, vars_=vars_):
            unit.md_vars = vars_
            return _inputs(unit, k)

        traces.append(fmpy_trace(fmu, tmp_path / which, steps=200, inputs=inputs))
    assert traces[0] == traces[1]
