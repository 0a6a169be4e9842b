"""Results as CSV, written while the run goes so that an interruption keeps what was computed.

The header names every column ``Component.variable [unit]``; values are
written with ``repr`` (shortest exact round trip of a double), so a rerun of
the same system gives a byte-identical file.
"""
from __future__ import annotations

import csv
import os
import struct
import subprocess
import sys
from array import array
from pathlib import Path
from typing import Dict, List, Sequence


class CSVRecorder:
    """Append rows to a CSV file as the run goes.

    Formatting a row of exact doubles costs about 0.5 us a value (shortest
    round-trip ``repr``), as much as stepping all five FMUs.  By default the
    rows are therefore shipped as raw doubles, ``flush_every`` at a time, to a
    small writer process (``python -m cosim.engine.record``) that formats and writes
    them on the other core.  The file is the same, byte for byte, as the one
    written in-process (``background=False``).  When the run ends, fails or is
    interrupted, :meth:`close` hands over the rest and waits for the writer; if
    the master process is killed, the writer still writes every row it was sent.

    Parameters
    ----------
    path : path-like
        Output file (its folder is created).
    columns : sequence of str
        Column names after ``time``.
    units : sequence of str
        Unit of each column ("" where none).
    flush_every : int
        Rows per hand-over (and flush to disk).
    boolean_columns, integer_columns : sequence of int
        Positions (in ``columns``) written as integers (Booleans as 0/1).
    background : bool
        Format in a writer process (default) or in this one.
    """

    def __init__(self, path, columns: Sequence[str], units: Sequence[str], flush_every: int = 500,
                 boolean_columns: Sequence[int] = (), integer_columns: Sequence[int] = (),
                 background: bool = True):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        header = ["time [s]"] + [f"{c} [{u}]" if u else c for c, u in zip(columns, units)]
        with open(self.path, "w", newline="") as f:
            csv.writer(f).writerow(header)
        self.flush_every = flush_every
        self._ints = [i + 1 for i in sorted(set(boolean_columns) | set(integer_columns))]  # 0 is the time
        self._ncols = len(columns) + 1
        self._n = 0
        self._buf = array("d")
        self._proc = None
        self._f = None
        if background:
            self._proc = subprocess.Popen(
                [sys.executable, "-m", "cosim.engine.record", str(self.path), str(self._ncols),
                 ",".join(map(str, self._ints))], stdin=subprocess.PIPE, bufsize=0,
                env={**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)})
        else:
            self._f = open(self.path, "a", newline="")

    def write(self, t: float, values: List) -> None:
        """One row: the time and ``values`` (floats; ints and Booleans at the integer positions)."""
        buf = self._buf
        buf.append(t)
        buf.extend(values)
        self._n += 1
        if self._n % self.flush_every == 0:
            self._hand_over()

    def _hand_over(self) -> None:
        if not self._buf:
            return
        if self._proc is not None:
            rows = len(self._buf) // self._ncols
            self._proc.stdin.write(struct.pack("<Q", rows) + self._buf.tobytes())
        else:
            self._f.write(format_rows(self._buf, self._ncols, self._ints))
            self._f.flush()
        self._buf = array("d")

    def close(self) -> None:
        """Write what is left and wait for the writer."""
        if self._proc is not None:
            if self._proc.stdin.closed:
                return
            try:
                self._hand_over()
            finally:
                self._proc.stdin.close()
                if self._proc.wait() != 0:
                    raise OSError(f"the CSV writer for {self.path} failed (exit code {self._proc.returncode})")
        elif self._f is not None and not self._f.closed:
            self._hand_over()
            self._f.close()


def format_rows(values: array, ncols: int, int_columns: Sequence[int]) -> str:
    """CSV text of rows given as a flat array of doubles; ``int_columns`` (0 = time) as integers."""
    out = []
    ints = list(int_columns)
    for start in range(0, len(values), ncols):
        row = values[start:start + ncols].tolist()
        for i in ints:
            row[i] = int(row[i])
        out.append(",".join(map(repr, row)))
    return "\n".join(out) + "\n" if out else ""


def _writer(argv) -> int:
    """The writer process: read chunks of raw rows from stdin, append them as CSV text."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the whole process group: the master
    signal.signal(signal.SIGTERM, signal.SIG_IGN)  # stops between steps and closes our stdin; we finish
    path, ncols = argv[0], int(argv[1])
    ints = [int(i) for i in argv[2].split(",") if i] if len(argv) > 2 else []
    stream = sys.stdin.buffer
    with open(path, "a", newline="") as f:
        while True:
            head = stream.read(8)
            if len(head) < 8:
                return 0
            rows = struct.unpack("<Q", head)[0]
            data = stream.read(rows * ncols * 8)
            chunk = array("d")
            chunk.frombytes(data[: len(data) - len(data) % (ncols * 8)])
            f.write(format_rows(chunk, ncols, ints))
            f.flush()


def read_csv(path) -> Dict[str, List[float]]:
    """Read a result file into columns keyed by name without unit; a cut-off last row is dropped."""
    import numpy as np

    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise ValueError(f"{path}: empty result file")
    header = [h.split(" [")[0] for h in rows[0]]
    body = [r for r in rows[1:] if len(r) == len(header)]
    data = np.array(body, dtype=float) if body else np.zeros((0, len(header)))
    return {h: data[:, i] for i, h in enumerate(header)}


if __name__ == "__main__":
    sys.exit(_writer(sys.argv[1:]))
