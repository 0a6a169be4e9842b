"""Results as CSV, written while the run goes so that an interruption keeps what was computed.

The header names every column ``Component.variable [unit]``; values are
written with ``repr`` (shortest exact round trip of a double), so a rerun of
the same system gives a byte-identical file.
"""
from __future__ import annotations

import csv
import os
import sys
from array import array
from pathlib import Path
from typing import Dict, List, Sequence

from .writer_process import RowBuffer, WriterProcess, arguments, chunks, exit_code


class CSVRecorder(RowBuffer):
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
                 background: bool = True, append: bool = False):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        header = ["time [s]"] + [f"{c} [{u}]" if u else c for c, u in zip(columns, units)]
        if not append:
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
            self._proc = WriterProcess("cosim.engine.record", [str(self.path), str(self._ncols),
                                                               ",".join(map(str, self._ints))],
                                       self.path, self._ncols, "; the rows written so far are complete")
        else:
            self._f = open(self.path, "a", newline="")

    @property
    def _every(self) -> int:
        return self.flush_every

    def _write_here(self, buf: array) -> None:
        _append_rows(self._f.fileno(), format_rows(buf, self._ncols, self._ints), self.path)

    def close(self) -> None:
        """Write what is left and wait for the writer."""
        if self._proc is not None:
            if self._proc.closed:
                return
            try:
                self._hand_over()
            finally:
                self._proc.finish()
        elif self._f is not None and not self._f.closed:
            try:
                self._hand_over()
            finally:
                self._f.close()



def _append_rows(fd: int, text: str, path) -> None:
    """Append whole rows to ``fd``: on a failed write (full disk) the file is cut back to its last row."""
    data = text.encode()
    start = os.lseek(fd, 0, os.SEEK_END)
    try:
        view = memoryview(data)
        while view:
            n = os.write(fd, view)
            view = view[n:]
    except OSError as err:
        try:
            os.ftruncate(fd, start)
        except OSError:
            pass
        from ..errors import CosimError

        raise CosimError(f"writing {path} failed: {err.strerror or err}; the rows written so far are complete") \
            from None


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
    from ..errors import CosimError

    argv = arguments(argv)
    if argv is None:
        return 0
    path, ncols = argv[0], int(argv[1])
    ints = [int(i) for i in argv[2].split(",") if i] if len(argv) > 2 else []
    fd = os.open(path, os.O_WRONLY | os.O_APPEND)
    for chunk in chunks(ncols):
        try:
            _append_rows(fd, format_rows(chunk, ncols, ints), path)
        except CosimError as err:
            return exit_code(err.__context__)
    return 0


def read_csv(path) -> Dict[str, List[float]]:
    """Read a result file (CSV or Parquet) into columns keyed by name without unit.

    A cut-off last CSV row is dropped.
    """
    import numpy as np

    from .parquet_record import is_parquet, read_parquet

    check_result_file(path)
    if is_parquet(path):
        return read_parquet(path)
    chunks = list(iter_csv(path, rows=1 << 30))
    if len(chunks) == 1:
        return chunks[0]
    return {k: np.concatenate([c[k] for c in chunks]) for k in chunks[0]}


read_result = read_csv


def _header(path, f) -> List[str]:
    from ..errors import CosimError

    first = f.readline()
    if not first.strip():
        raise CosimError(f"{path}: empty result file")
    return [h.split(" [")[0] for h in next(csv.reader([first]))]


def iter_csv(path, rows: int = 65536):
    """Chunks of ``rows`` rows of a result CSV as ``{column: float64 array}``; cut-off rows dropped."""
    import numpy as np

    from ..errors import CosimError

    with open(path, newline="") as f:
        header = _header(path, f)
        n = len(header)
        reader = csv.reader(f)
        while True:
            body = [r for _, r in zip(range(rows), reader)]
            done = len(body) < rows
            body = [r for r in body if len(r) == n]
            try:
                data = np.array(body, dtype=float) if body else np.zeros((0, n))
            except ValueError:
                raise CosimError(f"{path}: a row holds a value that is not a number") from None
            yield {h: data[:, i] for i, h in enumerate(header)}
            if done:
                return


def check_result_file(path) -> None:
    """Refuse what is not a regular file (a device such as /dev/zero, a FIFO, a folder) before reading it."""
    import stat as _stat

    from ..errors import CosimError

    st = os.stat(path)  # a missing file: FileNotFoundError, one line at the command line
    if not _stat.S_ISREG(st.st_mode):
        raise CosimError(f"{path}: not a regular file (a device, FIFO or folder); refused")


def iter_result(path, rows: int = 65536):
    """Chunks of a result file, CSV or Parquet (see :func:`iter_csv`)."""
    from .parquet_record import is_parquet, iter_parquet

    check_result_file(path)
    return iter_parquet(path, rows) if is_parquet(path) else iter_csv(path, rows)


if __name__ == "__main__":
    sys.exit(_writer(sys.argv[1:]))
