"""The FMU build pipeline: every FMU validates, is fully described, and runs self-contained."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
import zipfile
from xml.etree import ElementTree as ET

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from cosim.model.catalog import FMUS, fmu_class as component_class
from project_paths import FMU_NAMES, ROOT


@pytest.mark.parametrize("name", FMU_NAMES)
def test_fmpy_validate_finds_no_problem(fmu_dir, name):
    assert validate_fmu(str(fmu_dir / f"{name}.fmu")) == []


@pytest.mark.parametrize("name", FMU_NAMES)
def test_model_description_is_complete(fmu_dir, name):
    path = fmu_dir / f"{name}.fmu"
    with zipfile.ZipFile(path) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
        names = set(z.namelist())
    defined = {u.get("name") for u in root.iter("Unit")}
    for sv in root.iter("ScalarVariable"):
        assert sv.get("description"), f"{sv.get('name')} has no description"
        real = sv.find("Real")
        if real is not None:
            assert real.get("unit") in defined, f"{sv.get('name')}: unit {real.get('unit')!r} not in UnitDefinitions"
        typed = real if real is not None else sv.find("Integer")
        if typed is not None and sv.get("causality") == "parameter":
            assert typed.get("min") is not None and typed.get("max") is not None, f"{sv.get('name')} has no range"
    de = root.find("DefaultExperiment")
    assert de is not None and float(de.get("stepSize")) > 0
    assert root.get("description")
    assert {"documentation/index.html", "documentation/externalDependencies.txt",
            "resources/requirements.txt", "binaries/linux64/" + name + ".so"} <= names
    with zipfile.ZipFile(path) as z:
        doc = z.read("documentation/index.html").decode()
    md = read_model_description(str(path))
    for v in md.modelVariables:
        assert f"<td>{v.name}</td>" in doc, f"{v.name} missing from documentation/index.html"


def test_signal_table_matches_model_description(fmu_dir):
    """The XML is generated from the signal table: same names, causalities, starts and units."""
    for name in FMU_NAMES:
        md = read_model_description(str(fmu_dir / f"{name}.fmu"))
        xml = {v.name: v for v in md.modelVariables}
        cls = component_class(name)
        assert [s.name for s in cls.SIGNALS] == [v.name for v in md.modelVariables]
        for s in cls.SIGNALS:
            v = xml[s.name]
            assert v.causality == s.causality and v.type == s.type
            if s.type == "Real":
                assert v.unit == s.unit
                if s.min is not None:
                    assert float(v.min) == s.min
                if s.max is not None:
                    assert float(v.max) == s.max


CHILD = textwrap.dedent(r"""
    import json, sys
    repo = sys.argv[1]
    code = (repo + "/src", repo + "/fmus")
    sys.path[:] = [p for p in sys.path if p not in ("", ".", repo) and not p.startswith(code)]
    from fmpy import read_model_description, extract
    from fmpy.fmi2 import FMU2Slave
    out = {}
    slaves = []
    for path in sys.argv[2:]:
        md = read_model_description(path)
        d = extract(path)
        s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=md.modelName)
        s.instantiate(); s.setupExperiment(startTime=0.0); s.enterInitializationMode(); s.exitInitializationMode()
        slaves.append((md, s, d))
    for k in range(20):
        for md, s, d in slaves:
            s.doStep(k * 1e-3, 1e-3)
    for md, s, d in slaves:
        outs = [v for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
        vals = s.getReal([v.valueReference for v in outs])
        s.terminate(); s.freeInstance()
        out[md.modelName] = {"finite": all(v == v for v in vals), "dir": str(d)}
    mods = {m: getattr(sys.modules.get(m), "__file__", None) for m in
            ("interface", "plant", "controller", "user_model", "environment")}
    out["_modules"] = mods
    out["_repo_on_path"] = any(p == repo or p.startswith(code) for p in sys.path)
    print(json.dumps(out))
""")


def test_all_fmus_load_together_self_contained(fmu_dir, tmp_path):
    """All FMUs in one fresh process whose sys.path does not contain the repo: they use their bundled code."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    paths = [str(fmu_dir / f"{n}.fmu") for n in FMU_NAMES]
    proc = subprocess.run([sys.executable, "-c", CHILD, str(ROOT), *paths], capture_output=True, text=True,
                          env=env, cwd=tmp_path, timeout=300)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["_repo_on_path"] is False
    for n in FMU_NAMES:
        md_name = read_model_description(str(fmu_dir / f"{n}.fmu")).modelName
        assert out[md_name]["finite"]
    dirs = [out[read_model_description(p).modelName]["dir"] for p in paths]
    for mod, file in out["_modules"].items():
        assert file is not None, f"{mod} was not imported"
        assert not file.startswith((str(ROOT / "src"), str(ROOT / "fmus"))), f"{mod} came from the repo: {file}"
        assert any(file.startswith(d) for d in dirs), f"{mod} not from an FMU's resources: {file}"


def test_build_is_reproducible(tmp_path):
    """Two builds from the same sources give the same GUID (derived from the bundled sources) and XML.

    The builds run in fresh processes: in this one, ``pythonfmu`` may already be the copy an
    FMU bundles in its resources (it has no binaries to build with).
    """
    for d in ("a", "b"):
        subprocess.run([sys.executable, str(ROOT / "fmus" / "build.py"), "--out", str(tmp_path / d), "HmiUser"],
                       check=True, capture_output=True, timeout=300)
    with zipfile.ZipFile(tmp_path / "a" / "HmiUser.fmu") as za, zipfile.ZipFile(tmp_path / "b" / "HmiUser.fmu") as zb:
        assert za.read("modelDescription.xml") == zb.read("modelDescription.xml")
        assert za.read("binaries/linux64/HmiUser.so") == zb.read("binaries/linux64/HmiUser.so")


@pytest.mark.parametrize("changed,rebuilt", [
    ("src/environment/walls.py", {"HmiTarget"}),
    ("src/controller/rope.py", {"HmiAdmittance", "HmiPrepositioner"}),
    ("src/interface/signals.py", set(FMUS)),
    ("src/cosim/model/catalog.py", set(FMUS)),
])
def test_make_rebuilds_only_the_fmus_that_bundle_a_changed_file(fmu_dir, changed, rebuilt):
    """`make -n -W FILE fmus`: what make would rebuild if FILE changed (nothing is touched)."""
    import shutil

    if shutil.which("make") is None:
        pytest.skip("make is not installed")
    subprocess.run(["make", "-s", "fmus"], cwd=ROOT, check=True, capture_output=True, timeout=600)
    proc = subprocess.run(["make", "-n", "-W", changed, "fmus"], cwd=ROOT, capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 0, proc.stderr
    built = {line.split()[-1] for line in proc.stdout.splitlines() if "fmus/build.py --out" in line}
    assert built == rebuilt


def test_build_refuses_a_script_that_wraps_another_class_than_the_catalogue(monkeypatch):
    """The catalogue is the one source: an FMU script wrapping another component does not build."""
    sys.path.insert(0, str(ROOT / "fmus"))
    import build
    from cosim.model.catalog import FMU

    build.check_script("HmiPlant")
    monkeypatch.setitem(build.CATALOG, "HmiPlant", FMU("user_model.user:UserModel", ("interface",), ()))
    with pytest.raises(SystemExit,
                       match="fmus/HmiPlant.py must import user_model.user.UserModel and name it COMPONENT"):
        build.check_script("HmiPlant")


def test_make_rebuilds_an_fmu_when_a_file_joins_its_package_with_an_old_time():
    """A file brought in by `git mv` keeps its old time: the stamp of the FMU's sources (build/fmus/.NAME.sources,
    kept by `fmus/build.py --list-sources NAME --stamp`) still makes the FMU that bundles it stale, and only it;
    once the file is gone again the FMU is up to date again (its GUID matches the sources)."""
    import os
    import shutil

    if shutil.which("make") is None:
        pytest.skip("make is not installed")
    subprocess.run(["make", "-s", "fmus"], cwd=ROOT, check=True, capture_output=True, timeout=600)

    def would_build():
        proc = subprocess.run(["make", "-n", "fmus"], cwd=ROOT, capture_output=True, text=True, timeout=120)
        assert proc.returncode == 0, proc.stderr
        return {line.split()[-1] for line in proc.stdout.splitlines() if "fmus/build.py --out" in line}

    assert would_build() == set()
    moved = ROOT / "src" / "environment" / "zz_moved_in_by_git_mv.py"
    try:
        moved.write_text('"""A module moved in with an old time."""\n')
        os.utime(moved, (946684800, 946684800))  # 2000-01-01, older than every FMU
        assert would_build() == {"HmiTarget"}
    finally:
        moved.unlink()
    assert would_build() == set()
