"""Results as Parquet (Apache Arrow's columnar file), the fast alternative to :class:`~.record.CSVRecorder`.

One column per recorded variable, named ``Component.variable`` like the CSV header
without its unit; the unit is kept in the field's metadata (``unit``).  Reals are
float64 (the exact doubles, no text round trip), Integers int32, Booleans bool.
Rows are buffered as raw doubles and written ``row_group`` rows at a time, in a
background thread (pyarrow releases the GIL while encoding and writing, so the
master keeps stepping on the other core).

A Parquet file is readable only once its footer is written: :meth:`close` writes
it when the run ends, fails or is interrupted (Ctrl-C, SIGTERM).  A run killed by
SIGKILL leaves an unreadable file - record CSV when that matters.
"""
from __future__ import annotations

import queue
import threading
from array import array
from pathlib import Path
from typing import Sequence

import numpy as np

from ..errors import CosimError
from .record import RowBuffer


class ParquetRecorder(RowBuffer):
    """Append rows to a Parquet file as the run goes (same interface as :class:`~.record.CSVRecorder`).

    Parameters
    ----------
    path : path-like
        Output file (its folder is created).
    columns, units : sequence of str
        Column names after ``time`` and their units ("" where none).
    row_group : int
        Rows per Parquet row group (and hand-over to the writer thread).
    boolean_columns, integer_columns : sequence of int
        Positions (in ``columns``) stored as bool / int32.
    """

    def __init__(self, path, columns: Sequence[str], units: Sequence[str], row_group: int = 32768,
                 boolean_columns: Sequence[int] = (), integer_columns: Sequence[int] = (), **_ignored):
        import pyarrow as pa
        import pyarrow.parquet as pq

        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._pa = pa
        bools, ints = set(boolean_columns), set(integer_columns)
        fields = [pa.field("time", pa.float64(), metadata={"unit": "s"})]
        self._kinds = ["Real"]
        for i, (c, u) in enumerate(zip(columns, units)):
            t = pa.bool_() if i in bools else pa.int32() if i in ints else pa.float64()
            fields.append(pa.field(c, t, metadata={"unit": u or ""}))
            self._kinds.append("Boolean" if i in bools else "Integer" if i in ints else "Real")
        self.schema = pa.schema(fields)
        self._ncols = len(fields)
        self._every = row_group
        self._buf = array("d")
        self._n = 0
        self._writer = pq.ParquetWriter(str(self.path), self.schema, compression="lz4",
                                        write_statistics=False, use_dictionary=False)
        self._queue: "queue.Queue" = queue.Queue(maxsize=4)
        self._error = None
        self._thread = threading.Thread(target=self._write_loop, name="parquet-writer", daemon=True)
        self._thread.start()
        self._closed = False

    def _table(self, buf: array):
        pa = self._pa
        data = np.frombuffer(buf, dtype=np.float64).reshape(-1, self._ncols).T.copy()  # one column a row
        cols = []
        for j, kind in enumerate(self._kinds):
            col = data[j]
            if kind == "Boolean":
                cols.append(pa.array(col != 0.0, type=pa.bool_()))
            elif kind == "Integer":
                cols.append(pa.array(col.astype(np.int32), type=pa.int32()))
            else:
                cols.append(pa.array(col, type=pa.float64()))
        return pa.Table.from_arrays(cols, schema=self.schema)

    def _write_loop(self) -> None:
        while True:
            buf = self._queue.get()
            if buf is None:
                return
            if self._error is not None:
                continue
            try:
                self._writer.write_table(self._table(buf), row_group_size=len(buf) // self._ncols)
            except Exception as err:  # full disk: reported by the next write or close
                self._error = err

    def _hand_over(self) -> None:
        if self._error is not None:
            self._raise()
        if self._buf:
            self._queue.put(self._buf)
            self._buf = array("d")

    def _raise(self):
        err = self._error
        raise CosimError(f"writing {self.path} failed: {getattr(err, 'strerror', None) or err}")

    def close(self) -> None:
        """Write what is left and the footer; wait for the writer thread."""
        if self._closed:
            return
        self._closed = True
        try:
            if self._buf and self._error is None:
                self._queue.put(self._buf)
                self._buf = array("d")
        finally:
            self._queue.put(None)
            self._thread.join()
            try:
                self._writer.close()
            except Exception as err:
                self._error = self._error or err
        if self._error is not None:
            self._raise()


def is_parquet(path) -> bool:
    """Whether ``path`` starts with Parquet's magic bytes."""
    try:
        with open(path, "rb") as f:
            return f.read(4) == b"PAR1"
    except OSError:
        return False


def iter_parquet(path, rows: int = 65536):
    """Chunks of a Parquet result as ``{column: float64 array}``."""
    import pyarrow.parquet as pq

    try:
        pf = pq.ParquetFile(str(path))
    except Exception as err:
        raise CosimError(f"{path}: not a readable Parquet result ({err}); a run killed by SIGKILL "
                         "leaves no footer") from None
    for batch in pf.iter_batches(batch_size=rows):
        yield {name: batch.column(i).to_numpy(zero_copy_only=False).astype(np.float64, copy=False)
               for i, name in enumerate(batch.schema.names)}


def read_parquet(path) -> dict:
    """A whole Parquet result as ``{column: float64 array}`` (as :func:`~.record.read_csv` gives)."""
    chunks = list(iter_parquet(path, rows=1 << 20))
    if not chunks:
        import pyarrow.parquet as pq

        return {n: np.zeros(0) for n in pq.read_schema(str(path)).names}
    return {k: np.concatenate([c[k] for c in chunks]) for k in chunks[0]}
