"""Results as Parquet (Apache Arrow's columnar file), the fast alternative to :class:`~.record.CSVRecorder`.

One column per recorded variable, named ``Component.variable`` like the CSV header
without its unit; the unit is kept in the field's metadata (``unit``).  Reals are
float64 (the exact doubles, no text round trip), Integers int32, Booleans bool.

Like the CSV recorder, the master only appends raw doubles to a buffer and hands
``row_group`` rows at a time to a writer process (``python -m cosim.engine.parquet_record``),
which builds the columns and writes one row group per hand-over on the other core.
When the run ends, fails or is interrupted :meth:`~ParquetRecorder.close` hands over
the rest and waits; the writer then writes the file's footer.  If the master is
killed (even by SIGKILL) the writer sees its input end and still closes the file:
the result holds every row group it was sent and is readable.

A resumed run (``cosim run --resume``, :mod:`.checkpoint`) cannot append to a Parquet file, whose
footer comes last: the result is moved aside to ``<name>.resume`` and the writer copies its row
groups up to the checkpoint's row into the new file before the new rows, one row group each as
they were; the checkpoint flushed the rows at its step, so a row group ends there, and the
resumed file is byte for byte the uninterrupted run's.
"""
from __future__ import annotations

import json
import os
import sys
from array import array
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from ..errors import CosimError
from .writer_process import RowBuffer, WriterProcess, arguments, chunks, exit_code


class _Writer:
    """Builds row groups from flat arrays of doubles and writes them (in the writer process)."""

    def __init__(self, path, names: Sequence[str], units: Sequence[str], kinds: Sequence[str]):
        import pyarrow as pa
        import pyarrow.parquet as pq

        self.pa = pa
        types = {"Real": pa.float64(), "Integer": pa.int32(), "Boolean": pa.bool_()}
        self.kinds = list(kinds)
        self.schema = pa.schema([pa.field(n, types[k], metadata={"unit": u or ""})
                                 for n, u, k in zip(names, units, kinds)])
        self.ncols = len(self.kinds)
        self.file = pq.ParquetWriter(str(path), self.schema, compression="lz4", write_statistics=False,
                                     use_dictionary=False)

    def table(self, buf):
        pa = self.pa
        data = np.frombuffer(buf, dtype=np.float64).reshape(-1, self.ncols).T.copy()  # one column a row
        cols = []
        for j, kind in enumerate(self.kinds):
            col = data[j]
            if kind == "Boolean":
                cols.append(pa.array(col != 0.0, type=pa.bool_()))
            elif kind == "Integer":
                cols.append(pa.array(col.astype(np.int32), type=pa.int32()))
            else:
                cols.append(pa.array(col, type=pa.float64()))
        return pa.Table.from_arrays(cols, schema=self.schema)

    def write(self, buf) -> None:
        if len(buf):
            self.file.write_table(self.table(buf), row_group_size=len(buf) // self.ncols)

    def copy_groups(self, source, groups: int) -> None:
        """Write the first ``groups`` row groups of ``source`` as they are, then delete it (resume)."""
        import pyarrow.parquet as pq

        pf = pq.ParquetFile(str(source))
        for i in range(groups):
            t = pf.read_row_group(i)
            self.file.write_table(self.pa.Table.from_arrays(t.columns, schema=self.schema), row_group_size=t.num_rows)
        pf.close()
        Path(source).unlink()

    def close(self) -> None:
        self.file.close()


class ParquetRecorder(RowBuffer):
    """Append rows to a Parquet file as the run goes (same interface as :class:`~.record.CSVRecorder`).

    Parameters
    ----------
    path : path-like
        Output file (its folder is created).
    columns, units : sequence of str
        Column names after ``time`` and their units ("" where none).
    row_group : int
        Rows per Parquet row group (and hand-over to the writer).
    boolean_columns, integer_columns : sequence of int
        Positions (in ``columns``) stored as bool / int32.
    background : bool
        Write in a writer process (default) or in this one.
    append : bool
        Continue the existing result (``--resume``): its first ``keep_rows`` rows are kept.
    keep_rows : int, optional
        With ``append``: the rows of the checkpoint (a row group of the existing file ends there).
    """

    def __init__(self, path, columns: Sequence[str], units: Sequence[str], row_group: int = 16384,
                 boolean_columns: Sequence[int] = (), integer_columns: Sequence[int] = (),
                 background: bool = True, append: bool = False, keep_rows: Optional[int] = None, **_ignored):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        bools, ints = set(boolean_columns), set(integer_columns)
        names = ["time"] + list(columns)
        units = ["s"] + list(units)
        kinds = ["Real"] + ["Boolean" if i in bools else "Integer" if i in ints else "Real"
                            for i in range(len(columns))]
        self._ncols = len(names)
        self._every = row_group
        self._buf = array("d")
        self._n = 0
        self._proc = None
        self._writer = None
        self._closed = False
        copy = None
        if append:
            copy = _resume_source(self.path, names, keep_rows)
            self._n = keep_rows
        if background:
            spec = json.dumps({"path": str(self.path), "names": names, "units": units, "kinds": kinds,
                               "copy": copy})
            self._proc = WriterProcess("cosim.engine.parquet_record", [spec], self.path, self._ncols)
        else:
            self._writer = _Writer(self.path, names, units, kinds)
            if copy:
                self._writer.copy_groups(*copy)

    def _write_here(self, buf: array) -> None:
        try:
            self._writer.write(buf)
        except OSError as err:
            raise CosimError(f"writing {self.path} failed: {err.strerror or err}") from None

    def close(self) -> None:
        """Write what is left and the footer; wait for the writer."""
        if self._closed:
            return
        self._closed = True
        if self._proc is None:
            try:
                self._hand_over()
            finally:
                self._writer.close()
            return
        try:
            self._hand_over()
        finally:
            self._proc.finish()


def _writer_main(argv) -> int:
    """The writer process: chunks of raw rows from stdin, one row group each; the footer at the end."""
    argv = arguments(argv)
    if argv is None:
        return 0
    spec = json.loads(argv[0])
    try:
        w = _Writer(spec["path"], spec["names"], spec["units"], spec["kinds"])
        if spec.get("copy"):
            w.copy_groups(*spec["copy"])
    except OSError as err:
        return exit_code(err)
    code = 0
    try:
        for chunk in chunks(w.ncols):
            w.write(chunk)
    except OSError as err:
        code = exit_code(err)
    try:
        w.close()
    except OSError as err:
        code = code or exit_code(err)
    return code


def _resume_source(path: Path, names: Sequence[str], rows: Optional[int]):
    """``(source, row groups to copy)`` to resume ``path`` at ``rows`` rows; the result is moved aside first.

    The source is ``<name>.resume``: a resume interrupted before its writer copied it finds it again.
    """
    import pyarrow.parquet as pq

    source = path.with_name(path.name + ".resume")
    if not source.is_file():
        if not path.is_file():
            raise CosimError(f"--resume: the result {path} is missing")
        os.replace(path, source)
    try:
        meta = pq.ParquetFile(str(source)).metadata
        have = meta.schema.to_arrow_schema().names
    except Exception as err:
        raise CosimError(f"--resume: {source} is not a readable Parquet result ({err})") from None
    if list(have) != list(names):
        raise CosimError(f"--resume: {source} holds other columns than this run records")
    total, groups = 0, 0
    while total < (rows or 0) and groups < meta.num_row_groups:
        total += meta.row_group(groups).num_rows
        groups += 1
    if rows is None or total != rows:
        raise CosimError(f"--resume: {source} holds {meta.num_rows} rows in {meta.num_row_groups} row groups, "
                         f"none ending at the checkpoint's row {rows}")
    return str(source), groups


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


if __name__ == "__main__":
    sys.exit(_writer_main(sys.argv[1:]))
