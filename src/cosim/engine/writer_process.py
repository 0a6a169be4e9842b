"""A child process that writes a result file from raw rows of doubles, so the master only buffers them.

Both recorders (CSV, Parquet) hand rows over the same way: a little-endian ``uint64`` row count,
then ``rows x ncols`` doubles, on the child's stdin.  The child ignores SIGINT and SIGTERM (the
master stops between steps and closes the pipe) and writes until its input ends, also when the
master is killed.  A failed write (full disk) ends it with exit code :data:`ERRNO_BASE` + errno,
which the master turns into one readable error.

A writer can be started before its arguments are known (:func:`started_early`: while the run opens
its archive and instantiates its FMUs, the writer starts its interpreter and imports pyarrow on the
other core); it then reads its arguments as one JSON line on stdin (:func:`arguments`), before the
rows.
"""
from __future__ import annotations

import json
import os
import struct
import subprocess
import sys
import threading
from array import array
from contextlib import contextmanager
from typing import Iterator, List, Optional, Sequence

from ..errors import CosimError

#: The writer exits with ``ERRNO_BASE + errno`` when a write fails (ENOSPC, EFBIG, EIO).
ERRNO_BASE = 64
#: The writer's only argument when its arguments follow as a JSON line on stdin.
ARGS_ON_STDIN = "--args-on-stdin"
# The child ignores SIGINT/SIGTERM from its first line (before its imports), then runs the module.
_BOOT = ("import signal, sys, runpy; signal.signal(signal.SIGINT, signal.SIG_IGN); "
         "signal.signal(signal.SIGTERM, signal.SIG_IGN); runpy.run_module(sys.argv.pop(1), run_name='__main__', "
         "alter_sys=True)")
_early = threading.local()


def _spawn(module: str, args: Sequence[str]) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", _BOOT, module, *args], stdin=subprocess.PIPE, bufsize=0,
                            env={**os.environ, "PYTHONPATH": _python_path()})


@contextmanager
def started_early(module: Optional[str]):
    """Start the writer ``python -m module`` now; the :class:`WriterProcess` of ``module`` made in this
    block (in this thread) takes it and sends it its arguments.  One not taken is ended at the end.
    ``module`` None: nothing is started."""
    if module is None:
        yield
        return
    proc = _spawn(module, [ARGS_ON_STDIN])
    _early.spare = (module, proc)
    try:
        yield
    finally:
        if getattr(_early, "spare", None) is not None:  # not taken (the run failed before recording)
            _early.spare = None
            proc.kill()
            proc.stdin.close()
            proc.wait()


def arguments(argv: List[str]) -> Optional[List[str]]:
    """The writer's arguments: ``argv``, or, when it is ``[ARGS_ON_STDIN]``, the JSON list on the first
    line of stdin (None when stdin ends first: the writer was not needed)."""
    if list(argv) != [ARGS_ON_STDIN]:
        return list(argv)
    line = sys.stdin.buffer.readline()
    return json.loads(line) if line.strip() else None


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

    #: chunks waiting for the sending thread at most (then :meth:`send` waits: the writer sets the pace)
    QUEUE = 2

    def __init__(self, module: str, args: Sequence[str], path, ncols: int, note: str = ""):
        import queue
        import threading

        self.path, self.ncols, self.note = path, ncols, note
        spare = getattr(_early, "spare", None)
        if spare is not None and spare[0] == module:
            _early.spare = None
            self.proc = spare[1]
            try:
                _write_all(self.proc.stdin, (json.dumps(list(args)) + "\n").encode())
            except BrokenPipeError:  # it died starting: finish() says how
                pass
        else:
            self.proc = _spawn(module, args)
        # The pipe is written by a thread: a hand-over (megabytes through a 64 KiB pipe, as fast as the
        # writer reads) then overlaps the stepping (the C loop runs without the GIL) instead of stopping it.
        self._queue: "queue.Queue" = queue.Queue(self.QUEUE)
        self._broken = False
        self._thread = threading.Thread(target=self._pump, name="writer-pipe", daemon=True)
        self._thread.start()

    @property
    def closed(self) -> bool:
        return self.proc.stdin.closed

    def _pump(self) -> None:
        """The sending thread: chunks from the queue into the pipe, until ``None``."""
        while True:
            buf = self._queue.get()
            try:
                if buf is None:
                    return
                if not self._broken:
                    _write_all(self.proc.stdin, struct.pack("<Q", len(buf) // self.ncols))
                    _write_all(self.proc.stdin, buf)
            except (BrokenPipeError, ValueError):  # the writer stopped (full disk): finish() says why
                self._broken = True
            finally:
                self._queue.task_done()

    def send(self, buf: array) -> None:
        """Hand over the rows in ``buf`` (a flat array of doubles; not to be changed afterwards)."""
        if self._broken:
            self.finish()
        self._queue.put(buf)

    def drain(self) -> None:
        """Wait until every chunk handed over is in the pipe (the writer then writes it even if we die)."""
        self._queue.join()
        if self._broken:
            self.finish()

    def finish(self) -> None:
        """Send what is queued, close the pipe and wait for the writer; raise if it failed."""
        if self._thread.is_alive():
            self._queue.put(None)
            self._thread.join()
        if not self.proc.stdin.closed:
            try:
                self.proc.stdin.close()
            except BrokenPipeError:
                pass
        if self.proc.wait() != 0:
            self._failed(self.proc.returncode)
        if self._broken:  # the writer ended well but did not read everything: should not happen
            self._failed(self.proc.returncode)

    def _failed(self, code: int):
        why = os.strerror(code - ERRNO_BASE) if code > ERRNO_BASE else f"exit code {code}"
        raise CosimError(f"writing {self.path} failed: {why}{self.note}")


def _write_all(f, data) -> None:
    """Write every byte (an unbuffered pipe may take part of a write, e.g. when a signal arrives)."""
    view = memoryview(data).cast("B")
    while view:
        view = view[f.write(view):]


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


class RowBuffer:
    """Rows buffered as raw doubles (``_buf``), handed over (``_hand_over``) every ``_every`` rows."""

    def write(self, t: float, values: List) -> None:
        """One row: the time and ``values`` (a list: floats; ints and Booleans at the integer positions)."""
        buf = self._buf
        buf.append(t)
        buf.fromlist(values)
        self._n += 1
        if self._n % self._every == 0:
            self._hand_over()

    def write_rows(self, rows) -> None:
        """A block of rows at once: a float64 array ``(rows, 1 + columns)``, time first (Booleans 0/1).

        The same bytes, handed over at the same rows, as :meth:`write` row by row: the files are equal
        byte for byte (a Parquet row group per hand-over).
        """
        import numpy as np

        rows = np.ascontiguousarray(rows, dtype=np.float64)
        i, n = 0, len(rows)
        while i < n:
            take = min(n - i, self._every - self._n % self._every)
            self._buf.frombytes(rows[i:i + take].tobytes())
            self._n += take
            i += take
            if self._n % self._every == 0:
                self._hand_over()

    def flush(self) -> None:
        """Hand the buffered rows over to the writer now, into its pipe (before a checkpoint)."""
        self._hand_over()
        if self._proc is not None:
            self._proc.drain()

    def _hand_over(self) -> None:
        """Send the buffered rows to the writer process (``_proc``), or write them here (``_write_here``)."""
        if not self._buf:
            return
        buf, self._buf = self._buf, array("d")
        if self._proc is not None:
            self._proc.send(buf)
        else:
            self._write_here(buf)

    def _write_here(self, buf: array) -> None:
        raise NotImplementedError


def _python_path() -> str:
    """This process's ``sys.path`` for the writer: existing folders, each once.

    Every FMU instance puts its extracted ``resources`` folder on ``sys.path`` (5 entries a run,
    removed with the folder, not from the list); a long process (a test session, a study worker)
    would otherwise pass thousands of dead folders and hit the kernel's limit on the environment
    ("Argument list too long").
    """
    return os.pathsep.join(dict.fromkeys(p for p in sys.path if p and os.path.isdir(p)))

