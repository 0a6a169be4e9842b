"""A child process that writes a result file from raw rows of doubles, so the master only buffers them.

Both recorders (CSV, Parquet) hand rows over the same way: a little-endian ``uint64`` row count,
then ``rows x ncols`` doubles, on the child's stdin.  The child ignores SIGINT and SIGTERM (the
master stops between steps and closes the pipe) and writes until its input ends, also when the
master is killed.  A failed write (full disk) ends it with exit code :data:`ERRNO_BASE` + errno,
which the master turns into one readable error.
"""
from __future__ import annotations

import os
import struct
import subprocess
import sys
from array import array
from typing import Iterator, Sequence

from ..errors import CosimError

#: The writer exits with ``ERRNO_BASE + errno`` when a write fails (ENOSPC, EFBIG, EIO).
ERRNO_BASE = 64


class WriterProcess:
    """The master's side: start ``python -m module *args`` and send it chunks of rows.

    Parameters
    ----------
    module : str
        The writer's module (its ``__main__`` reads :func:`chunks` from stdin).
    args : sequence of str
    path : path-like
        The file it writes (for messages).
    ncols : int
        Doubles per row.
    note : str
        Appended to the message of a failed write.
    """

    def __init__(self, module: str, args: Sequence[str], path, ncols: int, note: str = ""):
        self.path, self.ncols, self.note = path, ncols, note
        self.proc = subprocess.Popen([sys.executable, "-m", module, *args], stdin=subprocess.PIPE, bufsize=0,
                                     env={**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)})

    @property
    def closed(self) -> bool:
        return self.proc.stdin.closed

    def send(self, buf: array) -> None:
        """Hand over the rows in ``buf`` (a flat array of doubles)."""
        try:
            self.proc.stdin.write(struct.pack("<Q", len(buf) // self.ncols) + buf.tobytes())
        except BrokenPipeError:  # the writer stopped (full disk): say why
            self.proc.stdin.close()
            self._failed(self.proc.wait())

    def finish(self) -> None:
        """Close the pipe and wait for the writer; raise if it failed."""
        if not self.proc.stdin.closed:
            try:
                self.proc.stdin.close()
            except BrokenPipeError:
                pass
        if self.proc.wait() != 0:
            self._failed(self.proc.returncode)

    def _failed(self, code: int):
        why = os.strerror(code - ERRNO_BASE) if code > ERRNO_BASE else f"exit code {code}"
        raise CosimError(f"writing {self.path} failed: {why}{self.note}")


def chunks(ncols: int) -> Iterator[array]:
    """The writer's side: the chunks of rows on stdin, until it ends (signals left to the master)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)   # Ctrl-C reaches the whole process group: the master
    signal.signal(signal.SIGTERM, signal.SIG_IGN)  # stops between steps and closes our stdin; we finish
    stream = sys.stdin.buffer
    while True:
        head = stream.read(8)
        if len(head) < 8:
            return
        rows = struct.unpack("<Q", head)[0]
        data = stream.read(rows * ncols * 8)
        chunk = array("d")
        chunk.frombytes(data[: len(data) - len(data) % (ncols * 8)])
        yield chunk


def exit_code(err: OSError) -> int:
    """The writer's exit code for a failed write."""
    return ERRNO_BASE + (getattr(err, "errno", None) or 5)
