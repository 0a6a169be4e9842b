"""The output folder of a run: created and checked, locked, and cleared of what dead runs left.

* :func:`prepare` creates the folder and refuses, with one :class:`~cosim.errors.CosimError` line,
  a path that is a file, a folder that cannot be written, or one already locked by another run.
* The lock is an ``fcntl.flock`` on ``.cosim.lock`` in the folder, held for the whole run: a
  second run into the same folder is refused while the first one lives, and the kernel drops
  the lock when the holder dies, even by SIGKILL, so a stale lock never blocks.
* Holding the lock, :func:`prepare` removes the ``hmi_run_*`` extraction folders that a run
  killed before its own clean-up left behind (extracted archives and FMUs): at the latest the
  next run in that folder removes them.
"""
from __future__ import annotations

import errno
import fcntl
import os
import shutil
from contextlib import contextmanager
from pathlib import Path

from ..errors import CosimError

LOCK_NAME = ".cosim.lock"
#: Prefix of the temporary folders a run extracts its archive and FMUs into.
EXTRACT_PREFIX = "hmi_run_"


def _os_error(path: Path, err: OSError) -> CosimError:
    return CosimError(f"output folder {str(path)!r}: {err.strerror or err}")


@contextmanager
def locked(out_dir) -> Path:
    """Create ``out_dir``, take its lock and clear stale extraction folders; yields the folder."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise CosimError(f"output folder {str(out)!r} is a file, not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise _os_error(out, err) from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise CosimError(f"output folder {str(out)!r} is not writable")
    try:
        fd = os.open(out / LOCK_NAME, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as err:
        raise _os_error(out, err) from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as err:
            if err.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                holder = os.pread(fd, 64, 0).decode("ascii", "replace").strip() or "?"
                raise CosimError(f"output folder {str(out)!r} is in use by another run (pid {holder}); "
                                 "wait for it or choose another --out") from None
            raise _os_error(out, err) from None
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        except OSError:
            pass  # the pid is only for the message; the lock is what counts
        remove_stale(out)
        yield out
    finally:
        os.close(fd)  # releases the lock


def remove_stale(out: Path) -> list:
    """Remove the extraction folders of earlier runs in ``out`` (call only while holding its lock)."""
    removed = []
    for p in out.glob(EXTRACT_PREFIX + "*"):
        if p.is_dir() and not p.is_symlink():
            shutil.rmtree(p, ignore_errors=True)
            removed.append(p)
    return removed
