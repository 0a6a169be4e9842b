"""The metrics of :mod:`.metrics`, computed chunk by chunk: memory flat in run length.

:func:`cosim.engine.metrics.compute` holds every column of a run in memory (about
6 MiB per simulated second at 1 ms).  Here the same function runs on chunks of
rows, and the chunk results are combined: every metric is a minimum, a maximum or
a sum over samples (:func:`reduction`), so it is the min / max / sum of its value
over the chunks.  Each chunk starts with the last row of the one before, so
quantities over consecutive samples (``dt = t[k] - t[k-1]``, a finite-difference
acceleration) are those of the whole run; the repeated row counts 0 in every sum
(its ``dt`` is 0) and repeats a value already seen in every min and max.

Minima and maxima are therefore exactly those of :func:`~.metrics.compute`; sums
agree to rounding (they are added in another order).

:class:`StreamingMetrics` takes rows as the master produces them (the run's
metrics, over every step, whatever is recorded); :func:`from_file` reads a CSV or
Parquet result chunk by chunk.
"""
from __future__ import annotations

from array import array
from typing import Dict, Optional, Sequence

import numpy as np

from . import metrics as _metrics

#: Rows per chunk (about 4 MB for the 120 columns of a full run).
CHUNK_ROWS = 4096
#: rows per chunk when a result file is read back (:func:`from_file`)
FILE_CHUNK_ROWS = 65536

_MIN, _MAX, _SUM = "min", "max", "sum"


def reduction(key: str) -> str:
    """How metric ``key`` combines over chunks: ``"min"``, ``"max"`` or ``"sum"``.

    By the naming rule of the metric definitions: times and durations (``time_*``,
    ``duration_s``) are sums; a name with ``min`` or ``margin`` a minimum; with
    ``max`` or ``worst`` a maximum.

    Raises
    ------
    KeyError
        For a metric the rule does not cover (a new kind needs its reduction here).
    """
    if key.startswith("time_") or key == "duration_s":
        return _SUM
    if "min" in key or key.startswith("margin"):
        return _MIN
    if "max" in key or key.startswith("worst"):
        return _MAX
    raise KeyError(f"metric {key!r}: no chunk reduction known (min, max or sum); add it to reduction()")


def _combine(a: Optional[dict], b: Optional[dict]) -> Optional[dict]:
    if a is None:
        return None if b is None else dict(b)
    if b is None:
        return a
    for k, v in b.items():
        if k not in a:
            a[k] = v
            continue
        r = reduction(k)
        a[k] = min(a[k], v) if r == _MIN else max(a[k], v) if r == _MAX else a[k] + v
    return a


class StreamingMetrics:
    """Accumulate :func:`~.metrics.compute` over rows fed one at a time or in chunks.

    Parameters
    ----------
    columns : sequence of str
        Column names after ``time`` (``Component.variable``).
    chunk_rows : int
        Rows per chunk.
    **kwargs
        Passed to :func:`~.metrics.compute` (``startup_distance``, ...).
    """

    def __init__(self, columns: Sequence[str], chunk_rows: int = CHUNK_ROWS, **kwargs):
        self.columns = ["time"] + list(columns)
        self.ncols = len(self.columns)
        self.chunk_rows = chunk_rows
        self.kwargs = kwargs
        self._buf = array("d")
        self._parts: Dict[str, Optional[dict]] = {}
        self._first_t = None
        self._last_t = None
        self._samples = 0
        self._carry: Optional[np.ndarray] = None
        self._seen = False

    def write(self, t: float, values) -> None:
        """One row (the recorder interface)."""
        buf = self._buf
        buf.append(t)
        buf.fromlist(values)
        if len(buf) >= self.chunk_rows * self.ncols:
            self._flush()

    def write_rows(self, rows: np.ndarray) -> None:
        """A block of rows (``(rows, columns)`` float64, time first): the same chunks as :meth:`write`."""
        rows = np.ascontiguousarray(rows, dtype=np.float64)
        i, n, width = 0, len(rows), self.chunk_rows * self.ncols
        while i < n:
            take = min(n - i, (width - len(self._buf)) // self.ncols)
            self._buf.frombytes(rows[i:i + take].tobytes())
            i += take
            if len(self._buf) >= width:
                self._flush()

    def _flush(self) -> None:
        if not self._buf:
            return
        data = np.frombuffer(self._buf, dtype=np.float64).reshape(-1, self.ncols)
        self._buf = array("d")
        self.feed_array(data)

    def feed_array(self, data: np.ndarray) -> None:
        """A chunk as a (rows, columns) array in :attr:`columns` order."""
        if not len(data):
            return
        self._samples += len(data)
        if self._first_t is None:
            self._first_t = float(data[0, 0])
        self._last_t = float(data[-1, 0])
        full = data if self._carry is None else np.vstack([self._carry, data])
        self._carry = data[-1:].copy()
        self.feed({c: full[:, i] for i, c in enumerate(self.columns)})

    def feed(self, chunk: Dict[str, np.ndarray]) -> None:
        """A chunk that already starts with the previous chunk's last row (or is the first)."""
        m = _metrics.compute(chunk, **self.kwargs)
        for part, values in m.items():
            if isinstance(values, dict) or values is None:
                self._parts[part] = _combine(self._parts.get(part), values)
        self._seen = True

    def close(self) -> None:
        self._flush()

    def result(self) -> dict:
        """The metrics, as :func:`~.metrics.compute` returns them."""
        self._flush()
        out = {"duration_s": (self._last_t - self._first_t) if self._first_t is not None else 0.0,
               "samples": self._samples}
        if not self._seen:
            return _metrics.compute({c: np.zeros(0) for c in self.columns}, **self.kwargs)
        out.update(self._parts)
        return out


def from_file(path, chunk_rows: int = FILE_CHUNK_ROWS, **kwargs) -> dict:
    """The metrics of a CSV or Parquet result, read chunk by chunk."""
    from .record import iter_result

    acc = None
    for chunk in iter_result(path, rows=chunk_rows):
        if acc is None:
            acc = StreamingMetrics([c for c in chunk if c != "time"], **kwargs)
        cols = acc.columns
        try:
            arr = np.column_stack([chunk[c] for c in cols]) if len(chunk["time"]) else np.zeros((0, len(cols)))
        except KeyError as err:
            raise KeyError(f"result file lacks column(s) {err.args[0]}") from None
        acc.feed_array(arr)
    if acc is None:
        raise ValueError(f"{path}: empty result file")
    return acc.result()
