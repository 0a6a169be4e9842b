"""Results as CSV, written while the run goes so that an interruption keeps what was computed.

The header names every column ``Component.variable [unit]``; values are
written with ``repr`` (shortest exact round trip of a double), so a rerun of
the same system gives a byte-identical file.
"""
from __future__ import annotations

import csv
from pathlib import Path
from typing import Dict, List, Sequence


class CSVRecorder:
    """Append rows to a CSV file, flushing every ``flush_every`` rows.

    Parameters
    ----------
    path : path-like
        Output file (its folder is created).
    columns : sequence of str
        Column names after ``time``.
    units : sequence of str
        Unit of each column ("" where none).
    flush_every : int
        Rows between flushes to disk.
    """

    def __init__(self, path, columns: Sequence[str], units: Sequence[str], flush_every: int = 500,
                 boolean_columns: Sequence[int] = ()):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._f = open(self.path, "w", newline="")
        header = ["time [s]"] + [f"{c} [{u}]" if u else c for c, u in zip(columns, units)]
        csv.writer(self._f).writerow(header)
        self._f.flush()
        self.flush_every = flush_every
        self._bools = list(boolean_columns)
        self._n = 0

    def write(self, t: float, values: List) -> None:
        """One row; ``values`` are floats and ints, Booleans at ``boolean_columns`` (written 0/1)."""
        if self._bools:
            values = list(values)
            for i in self._bools:
                values[i] = 1 if values[i] else 0
        self._f.write(repr(t) + "," + ",".join(map(repr, values)) + "\n")
        self._n += 1
        if self._n % self.flush_every == 0:
            self._f.flush()

    def close(self) -> None:
        if not self._f.closed:
            self._f.flush()
            self._f.close()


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
