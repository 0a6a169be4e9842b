"""An output folder the user may not write: one ``error:`` line, exit 2, nothing lost.

The tests run as root, for whom no folder is read-only, so the run is made as the unprivileged
user ``nobody`` (``setpriv --reuid --regid --clear-groups``, util-linux); the folder belongs to
root with mode 0755, which is read-only for ``nobody`` by the kernel's own permission check.
Skipped, with the reason, only when there is no such user or no ``setpriv``.
"""
from __future__ import annotations

import os
import pwd
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from test_hostile_corpus import S1, _refused, _snapshot

SETPRIV = shutil.which("setpriv")


def _nobody():
    try:
        return pwd.getpwnam("nobody")
    except KeyError:
        return None


pytestmark = pytest.mark.skipif(
    SETPRIV is None or _nobody() is None or os.geteuid() != 0,
    reason="needs root, util-linux setpriv and a user 'nobody' to run as an unprivileged user")


@pytest.fixture
def place():
    """A folder tree outside root's private pytest folder: cwd and TMPDIR writable by nobody."""
    top = Path(tempfile.mkdtemp(prefix="hmi_ro_"))
    os.chmod(top, 0o755)
    cwd = top / "cwd"
    cwd.mkdir()
    os.chmod(cwd, 0o777)
    tmp = top / "tmp"
    tmp.mkdir()
    os.chmod(tmp, 0o777)
    ro = top / "readonly"  # root's, 0755: nobody may read it, not write it
    ro.mkdir()
    (ro / "keep.csv").write_text("time,x\n0,1\n")  # an earlier result that must survive
    os.chmod(ro, 0o755)
    yield top, cwd, tmp, ro
    shutil.rmtree(top, ignore_errors=True)


def _as_nobody(args, cwd: Path, tmp: Path):
    user = _nobody()
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p), "TMPDIR": str(tmp),
           "HOME": str(tmp), "PYTHONDONTWRITEBYTECODE": "1"}
    env.pop("HMI_TRACEBACK", None)
    return subprocess.run([SETPRIV, f"--reuid={user.pw_uid}", f"--regid={user.pw_gid}", "--clear-groups",
                           sys.executable, "-m", "cosim", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd, timeout=300, env=env)


def test_nobody_cannot_write_the_folder(place):
    """The mechanism itself: as nobody, creating a file in the folder is refused by the kernel."""
    top, cwd, tmp, ro = place
    user = _nobody()
    proc = subprocess.run([SETPRIV, f"--reuid={user.pw_uid}", f"--regid={user.pw_gid}", "--clear-groups",
                           sys.executable, "-c", f"open({str(ro / 'x')!r}, 'w')"], capture_output=True, text=True)
    assert proc.returncode != 0 and "PermissionError" in proc.stderr


@pytest.mark.parametrize("sub", ["", "new/deeper"])
@pytest.mark.parametrize("fmt", ["csv", "parquet"])
def test_run_into_a_read_only_folder_is_refused_in_one_line(ssp_dir, place, sub, fmt):
    top, cwd, tmp, ro = place
    archive = top / S1  # a copy nobody can read (root's pytest folders are private)
    shutil.copy(ssp_dir / S1, archive)
    os.chmod(archive, 0o644)
    out = ro / sub if sub else ro
    before = _snapshot(top)
    proc = _as_nobody(["run", archive, "--out", out, "--stop-time", "0.05", "--no-progress", "--format", fmt],
                      cwd, tmp)
    line = _refused(proc, top, top / "nothing may change", before)  # nothing changed anywhere under top ...
    assert str(ro) in line or "permission" in line.lower(), line
    assert (ro / "keep.csv").read_text() == "time,x\n0,1\n"  # ... the earlier result included
    assert sorted(p.name for p in ro.iterdir()) == ["keep.csv"]
    assert not any(tmp.iterdir())  # the extracted archive is removed
