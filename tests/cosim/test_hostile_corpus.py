"""A corpus of hostile and malformed archives and command lines: each is refused in one line.

For every case the CLI must exit with code 2, print exactly one stderr line starting with
``error:`` and no traceback, and write nothing outside its output folder (the working folder
and the archive's folder are compared before and after).
"""
from __future__ import annotations

import io
import os
import re
import struct
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

S1 = "s1_rope.ssp"


# -- building hostile archives from a good one --------------------------------------------------

def _entries(ssp: Path):
    with zipfile.ZipFile(ssp) as z:
        return [(i, z.read(i.filename)) for i in z.infolist()]


def _write(path: Path, entries) -> Path:
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in entries:
            z.writestr(name if isinstance(name, (str, zipfile.ZipInfo)) else name, data)
    return path


def ssd_edit(fn):
    """An archive whose SystemStructure.ssd text is ``fn(text)``."""
    def make(src: Path, dst: Path) -> Path:
        out = []
        for info, data in _entries(src):
            if info.filename == "SystemStructure.ssd":
                new = fn(data.decode())
                assert new != data.decode(), "the edit changed nothing"
                data = new.encode()
            out.append((info.filename, data))
        return _write(dst, out)
    return make


def entry_edit(fn):
    """An archive whose entries are ``fn(list of (name, bytes))``."""
    def make(src: Path, dst: Path) -> Path:
        return _write(dst, fn([(i.filename, d) for i, d in _entries(src)]))
    return make


def fmu_edit(fmu: str, fn):
    """An archive whose FMU ``resources/<fmu>.fmu`` has entries ``fn(list of (name, bytes))``."""
    def inner(entries):
        out = []
        for name, data in entries:
            if name == f"resources/{fmu}.fmu":
                with zipfile.ZipFile(io.BytesIO(data)) as z:
                    items = fn([(i.filename, z.read(i.filename)) for i in z.infolist()])
                buf = io.BytesIO()
                with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
                    for n, d in items:
                        z.writestr(n, d)
                data = buf.getvalue()
            out.append((name, data))
        return out
    return entry_edit(inner)


def raw(fn):
    """An archive whose bytes are ``fn(bytes of the good one)``."""
    def make(src: Path, dst: Path) -> Path:
        dst.write_bytes(fn(src.read_bytes()))
        return dst
    return make


def _forge_size(data: bytes, which: str) -> bytes:
    """Set the (un)compressed size of the SSD's central-directory record to 10 bytes."""
    i = data.index(b"PK\x01\x02")
    off = {"compressed": 20, "uncompressed": 24}[which]
    return data[:i + off] + struct.pack("<I", 10) + data[i + off + 4:]


def _symlink_entry(entries):
    info = zipfile.ZipInfo("resources/link")
    info.external_attr = (0o120777 << 16)
    return entries + [(info, b"/etc/passwd")]


def _sub(pattern, repl, count=1):
    def fn(text):
        new, n = re.subn(pattern, repl, text, count=count)
        assert n, pattern
        return new
    return fn


def _ssv_edit(part: str, fn):
    def inner(entries):
        return [(n, fn(d.decode()).encode() if n == f"resources/s1_rope/{part}.ssv" else d) for n, d in entries]
    return entry_edit(inner)


CONN = ('<ssd:Connection startElement="Admittance" startConnector="F_E_cmd_x" endElement="Plant" '
        'endConnector="F_E_cmd_x"/>')

ARCHIVES = {
    # connections: causality, type, unit
    "connection ends on an output": ssd_edit(lambda t: t.replace(CONN, CONN.replace(
        'endConnector="F_E_cmd_x"', 'endConnector="x_L_x"'))),
    "connection starts at an input": ssd_edit(lambda t: t.replace(CONN, CONN.replace(
        'startElement="Admittance" startConnector="F_E_cmd_x"', 'startElement="Plant" startConnector="F_L_cmd_x"'))),
    "connection drives a parameter": ssd_edit(lambda t: t.replace(CONN, CONN.replace(
        'endConnector="F_E_cmd_x"', 'endConnector="l1"'))),
    "connection starts at a parameter": ssd_edit(lambda t: t.replace(CONN, CONN.replace(
        'startConnector="F_E_cmd_x"', 'startConnector="K_E"'))),
    "Real into Boolean": ssd_edit(_sub(r'startElement="UserModel" startConnector="head_valid"',
                                       'startElement="UserModel" startConnector="x_head_x"')),
    "Boolean into Real": ssd_edit(lambda t: t.replace(CONN, CONN.replace(
        'startElement="Admittance" startConnector="F_E_cmd_x"',
        'startElement="Plant" startConnector="at_inner_stop"'))),
    "m into N": ssd_edit(lambda t: t.replace(CONN, CONN.replace(
        'startElement="Admittance" startConnector="F_E_cmd_x"', 'startElement="Plant" startConnector="x_E_x"'))),
    "unit without definition": ssd_edit(_sub(
        r'(<ssd:Connector name="F_E_cmd_x" kind="input"[^>]*>\s*<ssc:Real unit=")N"', r'\1furlong"')),
    "SSD type disagrees with the FMU": ssd_edit(_sub(
        r'(<ssd:Connector name="F_E_cmd_x" kind="input"[^>]*>\s*)<ssc:Real unit="N"/>', r'\1<ssc:Integer/>')),
    "input connected twice": ssd_edit(lambda t: t.replace(CONN, CONN + CONN.replace(
        'startElement="Admittance"', 'startElement="Prepositioner"').replace('startConnector="F_E_cmd_x"',
                                                                              'startConnector="F_L_cmd_x"'))),
    "connection to an unknown element": ssd_edit(lambda t: t.replace(CONN, CONN.replace(
        'endElement="Plant"', 'endElement="Ghost"'))),
    "connection to an unknown connector": ssd_edit(lambda t: t.replace(CONN, CONN.replace(
        'endConnector="F_E_cmd_x"', 'endConnector="nope"'))),
    "non-finite LinearTransformation": ssd_edit(lambda t: t.replace(CONN, CONN.replace(
        "/>", '><ssc:LinearTransformation factor="INF"/></ssd:Connection>'))),
    # experiment
    "stopTime INF": ssd_edit(_sub(r'stopTime="[^"]*"', 'stopTime="INF"')),
    "stopTime NaN": ssd_edit(_sub(r'stopTime="[^"]*"', 'stopTime="NaN"')),
    "stopTime before startTime": ssd_edit(_sub(r'stopTime="[^"]*"', 'stopTime="-1"')),
    "baseStepSize 0": ssd_edit(_sub(r'baseStepSize="[^"]*"', 'baseStepSize="0"')),
    "baseStepSize negative": ssd_edit(_sub(r'baseStepSize="[^"]*"', 'baseStepSize="-0.001"')),
    "baseStepSize NaN": ssd_edit(_sub(r'baseStepSize="[^"]*"', 'baseStepSize="NaN"')),
    "baseStepSize not dividing the stop time": ssd_edit(_sub(r'baseStepSize="[^"]*"', 'baseStepSize="0.0007"')),
    # parameter sets
    "Integer parameter 2.5": _ssv_edit("UserModel", _sub(r'(name="path_kind">\s*)<ssv:Integer value="\d+"',
                                                        r'\1<ssv:Real value="2.5"')),
    "Integer parameter beyond int32": _ssv_edit("UserModel", _sub(
        r'(name="path_kind">\s*)<ssv:Integer value="\d+"', r'\1<ssv:Real value="4294967296"')),
    "Real parameter outside its range": _ssv_edit("Plant", _sub(r'(<ssv:Real value=")[^"]*(")', r'\1-1e9\2')),
    "parameter set not well-formed": _ssv_edit("Plant", lambda t: t[: len(t) // 2]),
    "binding source missing": entry_edit(lambda es: [(n, d) for n, d in es if not n.endswith("Plant.ssv")]),
    # archive structure
    "duplicate SystemStructure.ssd": entry_edit(lambda es: es + [es[0]]),
    "duplicate FMU entry": entry_edit(lambda es: es + [next(e for e in es if e[0].endswith("HmiPlant.fmu"))]),
    "duplicate differing only in case": entry_edit(lambda es: es + [("systemstructure.SSD", es[0][1])]),
    "SystemStructure.ssd missing": entry_edit(lambda es: es[1:]),
    "SSD not well-formed": ssd_edit(lambda t: t[: len(t) // 2]),
    "SSD against the schema": ssd_edit(_sub(r"<ssd:Elements>", "<ssd:Elements><ssd:Bogus/>")),
    "XXE in the SSD": ssd_edit(lambda t: t.replace("<?xml version='1.0' encoding='UTF-8'?>",
                                                   '<?xml version="1.0"?><!DOCTYPE x [<!ENTITY e SYSTEM '
                                                   '"file:///etc/passwd">]>').replace(
        'name="ClosedLoop"', 'name="&e;"')),
    "billion laughs": ssd_edit(lambda t: t.replace("<?xml version='1.0' encoding='UTF-8'?>",
                                                   '<?xml version="1.0"?><!DOCTYPE x [<!ENTITY a "aaaaaaaaaa">'
                                                   + "".join(f'<!ENTITY {c} "' + f"&{p};" * 10 + '">'
                                                             for p, c in zip("abcdefgh", "bcdefghi"))
                                                   + "]>").replace('name="ClosedLoop"', 'name="&i;"')),
    "component source missing": entry_edit(lambda es: [(n, d) for n, d in es if not n.endswith("HmiPlant.fmu")]),
    "path traversal entry": entry_edit(lambda es: es + [("../../evil.txt", b"x")]),
    "absolute entry": entry_edit(lambda es: es + [("/tmp/evil.txt", b"x")]),
    "symbolic link entry": entry_edit(_symlink_entry),
    "forged uncompressed size": raw(lambda b: _forge_size(b, "uncompressed")),
    "forged compressed size": raw(lambda b: _forge_size(b, "compressed")),
    "truncated archive": raw(lambda b: b[: len(b) // 2]),
    "not a zip": raw(lambda b: b"this is not an archive\n" * 10),
    "empty file": raw(lambda b: b""),
    # FMUs
    "FMU not a zip": entry_edit(lambda es: [(n, b"garbage" if n.endswith("HmiPlant.fmu") else d) for n, d in es]),
    "FMU without modelDescription": fmu_edit("HmiPlant", lambda es: [e for e in es if e[0] != "modelDescription.xml"]),
    "FMU binary missing": fmu_edit("HmiPlant", lambda es: [e for e in es if not e[0].startswith("binaries/linux64/")]),
    "FMU binary corrupt": fmu_edit("HmiPlant", lambda es: [(n, b"\x7fELF garbage" * 100 if n.endswith("HmiPlant.so")
                                                            else d) for n, d in es]),
    "FMU binary for another platform": fmu_edit("HmiPlant", lambda es: [
        (n.replace("binaries/linux64/", "binaries/darwin64/"), d) for n, d in es]),
    "FMU modelDescription not XML": fmu_edit("HmiPlant", lambda es: [
        (n, b"<fmiModelDescription" if n == "modelDescription.xml" else d) for n, d in es]),
}


def _snapshot(*folders):
    out = {}
    for folder in folders:
        for p in Path(folder).rglob("*"):
            st = p.lstat()
            out[str(p)] = (st.st_size, st.st_mtime_ns)
    return out


def _refused(proc, cwd: Path, out: Path, before: dict, *watched):
    err = proc.stderr.strip().splitlines()
    assert proc.returncode == 2, (proc.returncode, proc.stderr[-2000:])
    assert "Traceback" not in proc.stderr, proc.stderr[-2000:]
    assert len([line for line in err if line.startswith("error:")]) == 1, proc.stderr
    after = _snapshot(cwd, *watched)
    outside = {p: v for p, v in after.items() if before.get(p) != v and not p.startswith(str(out))}
    assert not outside, f"written outside the output folder: {sorted(outside)}"
    return err[-1]


def _cli(args, cwd, fsize=None):
    """The CLI in a child process; with ``fsize`` every write past that many bytes fails (RLIMIT_FSIZE)."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
    env.pop("HMI_TRACEBACK", None)

    def limit():
        import resource

        resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))
    return subprocess.run([sys.executable, "-m", "cosim", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=300, env=env, preexec_fn=limit if fsize is not None else None)


@pytest.fixture
def work(tmp_path):
    cwd = tmp_path / "cwd"
    arc = tmp_path / "archives"
    cwd.mkdir()
    arc.mkdir()
    return cwd, arc


@pytest.mark.parametrize("case", sorted(ARCHIVES))
def test_hostile_archive_is_refused_in_one_line(ssp_dir, work, case):
    cwd, arc = work
    ssp = ARCHIVES[case](ssp_dir / S1, arc / "hostile.ssp")
    out = cwd / "out"
    before = _snapshot(cwd, arc)
    stop = [] if case.startswith("stopTime") else ["--stop-time", "0.01"]
    proc = _cli(["run", ssp, "--out", out, *stop, "--no-progress"], cwd)
    line = _refused(proc, cwd, out, before, arc)
    assert len(line) < 600


OPTIONS = {
    "--step-size 0": ["--step-size", "0"],
    "--step-size -1": ["--step-size", "-1"],
    "--step-size nan": ["--step-size", "nan"],
    "--step-size inf": ["--step-size", "inf"],
    "--stop-time inf": ["--stop-time", "inf"],
    "--stop-time nan": ["--stop-time", "nan"],
    "--stop-time 0": ["--stop-time", "0"],
    "--stop-time -1": ["--stop-time", "-1"],
    "--stop-time abc": ["--stop-time", "abc"],
    "step not dividing": ["--stop-time", "0.01", "--step-size", "0.0007"],
    "too many steps": ["--stop-time", "1e12"],
    "Integer 4294967296": ["--param", "UserModel.path_kind=4294967296"],
    "Integer 2.5": ["--param", "UserModel.path_kind=2.5"],
    "Integer abc": ["--param", "UserModel.path_kind=abc"],
    "Real abc": ["--param", "Plant.l1=abc"],
    "Real nan": ["--param", "Plant.l1=nan"],
    "Real outside declared range": ["--param", "Plant.c_E=-5"],
    "unknown component": ["--param", "Nope.x=1"],
    "unknown parameter": ["--param", "Plant.nope=1"],
    "malformed --param": ["--param", "garbage"],
    "unknown parameter set": ["--param-set", "nope"],
    "record pattern matching nothing": ["--record", "Nope.*"],
    "record every 0": ["--record-every", "0"],
    "checkpoint every inf": ["--checkpoint-every", "inf"],
    "resume without checkpoint": ["--resume"],
    "checkpoint every -1": ["--checkpoint-every", "-1"],
    "unknown backend": ["--backend", "nope"],
    "unknown algorithm": ["--algorithm", "nope"],
}


@pytest.mark.parametrize("case", sorted(OPTIONS))
def test_bad_option_is_refused_in_one_line(ssp_dir, work, case):
    cwd, _ = work
    out = cwd / "out"
    before = _snapshot(cwd)
    args = ["run", ssp_dir / S1, "--out", out, "--no-progress"] + OPTIONS[case]
    if "--stop-time" not in args:
        args += ["--stop-time", "0.01"]
    _refused(_cli(args, cwd), cwd, out, before)


def test_output_folder_that_is_a_file(ssp_dir, work):
    cwd, _ = work
    (cwd / "taken").write_text("a file")
    before = _snapshot(cwd)
    line = _refused(_cli(["run", ssp_dir / S1, "--out", cwd / "taken", "--stop-time", "0.01", "--no-progress"], cwd),
                    cwd, cwd / "taken", before)
    assert "is a file" in line and (cwd / "taken").read_text() == "a file"


def test_output_folder_that_cannot_be_created(ssp_dir, work):
    cwd, _ = work
    before = _snapshot(cwd)
    _refused(_cli(["run", ssp_dir / S1, "--out", "/proc/hmi_cosim_out", "--stop-time", "0.01", "--no-progress"],
                  cwd), cwd, Path("/proc/hmi_cosim_out"), before)


def test_second_run_into_a_locked_folder_is_refused(ssp_dir, work):
    import fcntl

    cwd, _ = work
    out = cwd / "out"
    out.mkdir()
    with open(out / ".cosim.lock", "w") as f:
        f.write("4242\n")
        f.flush()
        fcntl.flock(f, fcntl.LOCK_EX)
        before = _snapshot(cwd)
        line = _refused(_cli(["run", ssp_dir / S1, "--out", out, "--stop-time", "0.01", "--no-progress"], cwd),
                        cwd, out, before)
    assert "in use by another run" in line and "4242" in line
    assert not list(out.glob("*.csv"))


@pytest.mark.parametrize("command", ["metrics", "plot", "animate"])
def test_reading_a_missing_result(work, command):
    cwd, _ = work
    before = _snapshot(cwd)
    line = _refused(_cli([command, cwd / "missing.csv"], cwd), cwd, cwd / "nothing", before)
    assert "missing.csv" in line


@pytest.mark.parametrize("text", ["", "time,a\n1,x\n", "\x00\x01\x02 binary", "time [s],x\n0,1\n"])
def test_metrics_of_a_malformed_result(work, text):
    cwd, _ = work
    (cwd / "bad.csv").write_text(text)
    before = _snapshot(cwd)
    _refused(_cli(["metrics", cwd / "bad.csv"], cwd), cwd, cwd / "nothing", before)


@pytest.mark.parametrize("command", ["metrics", "plot", "animate"])
@pytest.mark.parametrize("target", ["/dev/zero", "fifo", "folder"])
def test_reading_a_result_that_is_not_a_regular_file(work, command, target):
    cwd, _ = work
    path = {"/dev/zero": Path("/dev/zero"), "fifo": cwd / "r.csv", "folder": cwd}[target]
    if target == "fifo":
        os.mkfifo(path)
    before = _snapshot(cwd)
    line = _refused(_cli([command, path, "--out", cwd / "o.png"] if command != "metrics" else [command, path], cwd),
                    cwd, cwd / "nothing", before)
    assert "not a regular file" in line


def test_study_with_a_stop_time_that_is_not_a_number(ssp_dir, work):
    cwd, _ = work
    (cwd / "s.toml").write_text(f'[study]\nssp = "{ssp_dir / S1}"\nstop_time = "abc"\n[grid]\n"Plant.l1" = [0.3]\n')
    before = _snapshot(cwd)
    line = _refused(_cli(["study", "run", cwd / "s.toml", "--out", cwd / "out"], cwd), cwd, cwd / "out", before)
    assert "stop_time" in line


def test_full_disk_ends_the_run_with_one_line_and_complete_rows(ssp_dir, work):
    """RLIMIT_FSIZE makes every write past 1.2 MB fail (EFBIG), as a full disk does (ENOSPC)."""
    cwd, _ = work
    out = cwd / "out"
    before = _snapshot(cwd)
    proc = _cli(["run", ssp_dir / S1, "--out", out, "--stop-time", "2", "--no-progress", "--backend", "direct"],
                cwd, fsize=1_200_000)
    line = _refused(proc, cwd, out, before)
    assert "s1_rope.csv" in line
    text = (out / "s1_rope.csv").read_text()
    assert text.endswith("\n") and 0 < len(text) <= 1_200_000
    rows = text.splitlines()
    assert len(rows) > 2 and len({r.count(",") for r in rows}) == 1  # every row complete


def test_full_disk_with_a_parquet_result_is_one_line(ssp_dir, work):
    """As above, the Parquet writer process: its failed write becomes the master's one error line."""
    cwd, _ = work
    out = cwd / "out"
    before = _snapshot(cwd)
    proc = _cli(["run", ssp_dir / S1, "--out", out, "--stop-time", "20", "--no-progress", "--backend", "direct",
                 "--format", "parquet"], cwd, fsize=300_000)
    line = _refused(proc, cwd, out, before)
    assert "s1_rope.parquet" in line and "File too large" in line


def test_corpus_is_large_enough():
    n = len(ARCHIVES) + len(OPTIONS) + 3 + 3 + 4 + 9 + 3 + 4 + 1 + 1  # + the named tests above
    assert n >= 60


def _pythonfmu_build(ssp_dir) -> bool:
    with zipfile.ZipFile(ssp_dir / S1) as z, zipfile.ZipFile(io.BytesIO(z.read("resources/HmiPlant.fmu"))) as f:
        return any(n.endswith("libhmi_pyglobal.so") for n in f.namelist())


@pytest.mark.parametrize("name", ["résultats", "100%done", "run#2", "a%20b"])
def test_output_folder_with_non_ascii_percent_or_hash(ssp_dir, work, name, request):
    """The resource location is a file URI: the FMUs must decode it (pythonfmu's C layer crashed here)."""
    if _pythonfmu_build(ssp_dir):
        request.applymarker(pytest.mark.xfail(reason="pythonfmu 0.7.0's C layer crashes on such resource URIs "
                                              "(issue 16; fixed by the project's own C layer)", strict=True))
    cwd, _ = work
    out = cwd / name
    proc = _cli(["run", ssp_dir / S1, "--out", out, "--stop-time", "0.01", "--no-progress"], cwd)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert len((out / "s1_rope.csv").read_text().splitlines()) == 12


def test_fmu_whose_guid_is_not_its_binarys(ssp_dir, work, request):
    """modelDescription.xml with another GUID than the FMU was built with: refused at fmi2Instantiate."""
    if _pythonfmu_build(ssp_dir):
        request.applymarker(pytest.mark.xfail(reason="pythonfmu 0.7.0 does not check the GUID", strict=True))
    cwd, arc = work

    def forge(entries):
        return [(n, re.sub(rb'guid="\{?[0-9a-fA-F-]+\}?"', b'guid="{00000000-0000-0000-0000-000000000000}"', d)
                 if n == "modelDescription.xml" else d) for n, d in entries]

    ssp = fmu_edit("HmiPlant", forge)(ssp_dir / S1, arc / "guid.ssp")
    out = cwd / "out"
    before = _snapshot(cwd, arc)
    line = _refused(_cli(["run", ssp, "--out", out, "--stop-time", "0.01", "--no-progress"], cwd), cwd, out,
                    before, arc)
    assert "Plant" in line
