"""SSP archives: they validate, ssp/ is in sync with the code, and hostile archives get one clear error."""
from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from fmpy.ssp.ssd import read_ssd

from project_paths import ROOT
from controller.prepositioner_signals import Method
from cosim.model.scenarios import SCENARIOS
from cosim.ssp.read import open_ssp
from cosim.ssp.write import ssv_tree


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_every_ssp_validates_and_binds_its_parameters(ssp_dir, tmp_path, name):
    path = ssp_dir / f"{name}.ssp"
    ssd = read_ssd(str(path), validate=True)  # schema validation of SSD and every referenced SSV
    assert {c.name for c in ssd.system.elements} == {"UserModel", "Plant", "Admittance", "Prepositioner", "Target"}
    desc = open_ssp(path, tmp_path)
    assert desc.step_size == SCENARIOS[name]["step_size"]
    assert desc.stop_time == SCENARIOS[name]["stop_time"]
    assert desc.parameter_sets == [name]
    assert not desc.warnings
    method = int(Method[SCENARIOS[name]["method"].upper()])
    assert desc.components["Prepositioner"].parameters["method"] == method


def _tree(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_ssp_sources_are_in_sync_with_the_code(tmp_path):
    """The generator run into a temporary folder writes exactly the committed ssp/ (no file more or less)."""
    subprocess.run([sys.executable, "-m", "cosim", "generate", "--ssp-dir", str(tmp_path / "ssp")], check=True,
                   capture_output=True, cwd=ROOT, timeout=120)
    generated, committed = _tree(tmp_path / "ssp"), _tree(ROOT / "ssp")
    assert sorted(generated) == sorted(committed), "ssp/ has other files than the generator writes: run 'make generate'"
    stale = [n for n in generated if generated[n] != committed[n]]
    assert not stale, f"stale: {', '.join(stale)}: run 'make generate'"


def _rewrite(src: Path, dst: Path, edit=None, drop=(), extra=()):
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            if item.filename in drop:
                continue
            data = zin.read(item.filename)
            if edit and item.filename == "SystemStructure.ssd":
                data = edit(data)
            zout.writestr(item, data)
        for name, data in extra:
            zout.writestr(name, data)
    return dst


def _cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "cosim", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=300)


HOSTILE = {
    "missing_fmu": (dict(drop=("resources/HmiPlant.fmu",)), "missing"),
    "bad_xml": (dict(edit=lambda d: d.replace(b"</ssd:System>", b"</ssd:Sys>")), "not well-formed"),
    "schema": (dict(edit=lambda d: d.replace(b'kind="output"', b'kind="sideways"', 1)), "does not validate"),
    "unknown_connector": (dict(edit=lambda d: d.replace(b'endConnector="F_U_x"', b'endConnector="F_Q_x"', 1)),
                          "no connector 'F_Q_x'"),
    "traversal": (dict(extra=(("../../escaped.txt", b"gotcha"),)), "path traversal"),
    "absolute": (dict(extra=(("/tmp/hmi_escaped_abs.txt", b"gotcha"),)), "path traversal"),
}


@pytest.mark.parametrize("case", sorted(HOSTILE))
def test_hostile_ssp_gives_one_readable_error(ssp_dir, tmp_path, case):
    kwargs, needle = HOSTILE[case]
    bad = _rewrite(ssp_dir / "s1_rope.ssp", tmp_path / f"{case}.ssp", **kwargs)
    out = tmp_path / "out"
    proc = _cli("run", str(bad), "--out", str(out), "--stop-time", "0.01", "--no-progress", cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    lines = [ln for ln in proc.stderr.strip().splitlines() if ln]
    assert len(lines) == 1 and lines[0].startswith("error:"), proc.stderr
    assert needle in lines[0]
    assert "Traceback" not in proc.stderr
    # nothing written outside the output folder
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["out", f"{case}.ssp"]) or \
        sorted(p.name for p in tmp_path.iterdir()) == [f"{case}.ssp"]
    assert not Path("/tmp/hmi_escaped_abs.txt").exists()
    assert not (tmp_path.parent.parent / "escaped.txt").exists()


def test_not_a_zip_and_missing_file(tmp_path):
    (tmp_path / "x.ssp").write_text("hello")
    for arg, needle in ((str(tmp_path / "x.ssp"), "not a zip"), (str(tmp_path / "nope.ssp"), "no such file")):
        proc = _cli("run", arg, "--out", str(tmp_path / "o"), cwd=tmp_path)
        assert proc.returncode == 2 and needle in proc.stderr and "Traceback" not in proc.stderr


def test_signal_doc_is_in_sync_with_the_code(tmp_path):
    """The generator run into a temporary file writes exactly the committed docs/signals.md."""
    subprocess.run([sys.executable, "-m", "cosim", "docs", "--out", str(tmp_path / "signals.md")], check=True,
                   capture_output=True, cwd=ROOT, timeout=120)
    assert (tmp_path / "signals.md").read_bytes() == (ROOT / "docs" / "signals.md").read_bytes(), \
        "docs/signals.md is stale: run 'make generate'"

def _ssd_with(ssp: Path, dst: Path, transform) -> Path:
    from lxml import etree

    with zipfile.ZipFile(ssp) as z:
        root = etree.fromstring(z.read("SystemStructure.ssd"))
    transform(root)
    return _rewrite(ssp, dst, edit=lambda _: etree.tostring(root, xml_declaration=True, encoding="UTF-8"))


def test_inline_and_system_level_bindings_are_applied(ssp_dir, tmp_path):
    """SSP allows inline ParameterValues and system-level bindings with hierarchical names; both are applied."""
    from lxml import etree

    from cosim.ssp.namespace import NS

    def inline_binding(parent, set_name, name, value):
        pb = etree.SubElement(parent, f"{{{NS['ssd']}}}ParameterBinding")
        pv = etree.SubElement(pb, f"{{{NS['ssd']}}}ParameterValues")
        pv.append(ssv_tree(set_name, {name: value}, {name: ("Real", "")}))

    def transform(root):
        comp = root.find(".//ssd:Component[@name='Plant']", NS)
        inline_binding(comp.find("ssd:ParameterBindings", NS), "inline", "m_E", 13.5)
        system = root.find("ssd:System", NS)
        spbs = etree.Element(f"{{{NS['ssd']}}}ParameterBindings")
        system.insert(list(system).index(system.find("ssd:Elements", NS)), spbs)  # before Elements (schema order)
        inline_binding(spbs, "system", "Prepositioner.L_tail", 3.25)

    bad = _ssd_with(ssp_dir / "s1_rope.ssp", tmp_path / "bind.ssp", transform)
    read_ssd(str(bad), validate=True)
    desc = open_ssp(bad, tmp_path)
    assert desc.components["Plant"].parameters["m_E"] == 13.5                 # inline, after the .ssv
    assert desc.components["Plant"].parameters["x_E0_x"] == \
        open_ssp(ssp_dir / "s1_rope.ssp", tmp_path / "ref").components["Plant"].parameters["x_E0_x"]
    assert desc.components["Prepositioner"].parameters["L_tail"] == 3.25     # system level, hierarchical name
    only = open_ssp(bad, tmp_path / "only", parameter_set="inline")
    assert only.components["Plant"].parameters == {"m_E": 13.5}


@pytest.mark.parametrize("changed,commands", [
    ("ssp/params/s1_rope.ssv", {"pack"}),                       # a parameter set is repacked
    ("ssp/SystemStructure.ssd", {"pack"}),
    ("src/controller/prepositioner_signals.py", {"generate", "docs", "pack"}),   # a signal table
    ("src/cosim/model/scenarios.py", {"generate", "docs", "pack"}),
    ("src/user_model/scenarios.py", {"generate", "docs", "pack"}),
])
def test_make_regenerates_and_repacks_what_a_change_affects(changed, commands):
    """`make -n -W FILE ssp`: what make would redo if FILE changed (nothing is touched)."""
    import shutil

    if shutil.which("make") is None:
        pytest.skip("make is not installed")
    subprocess.run(["make", "-s", "ssp"], cwd=ROOT, check=True, capture_output=True, timeout=900)
    proc = subprocess.run(["make", "-n", "-W", changed, "ssp"], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    done = {cmd for cmd in ("generate", "docs", "pack") if f"-m cosim {cmd}" in proc.stdout}
    assert done == commands
