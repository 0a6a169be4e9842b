"""What a run records: which variables (``--record``), how often (``--record-every``), in which format.

Patterns are shell-style (:mod:`fnmatch`) on ``Component.variable`` names, comma-separated:
``--record 'Plant.*,Prepositioner.x_L_ref_*'``.  A pattern that matches no output is refused
(a typo would otherwise record nothing).  The time column is always recorded.
"""
from __future__ import annotations

import fnmatch
import operator
from typing import List, Optional, Sequence

from ..errors import CosimError

FORMATS = ("csv", "parquet")
SUFFIX = {"csv": ".csv", "parquet": ".parquet"}


def select(columns: Sequence[str], patterns: Optional[str]) -> List[int]:
    """Positions in ``columns`` matched by the comma-separated ``patterns`` (all when None or empty)."""
    if not patterns or not patterns.strip():
        return list(range(len(columns)))
    chosen = set()
    for pat in (p.strip() for p in patterns.split(",")):
        if not pat:
            continue
        hits = [i for i, c in enumerate(columns) if fnmatch.fnmatchcase(c, pat)]
        if not hits:
            raise CosimError(f"--record {pat!r} matches no output; outputs are named Component.variable, "
                             f"e.g. {columns[0] if columns else 'Plant.x_E_x'}")
        chosen.update(hits)
    return sorted(chosen)


class Selected:
    """A recorder that passes on only the values at ``positions`` (same interface)."""

    def __init__(self, inner, positions: Sequence[int]):
        self.inner = inner
        self.path = inner.path
        get = operator.itemgetter(*positions)
        self._cols = [0] + [p + 1 for p in positions]  # in a block of rows, time first
        self._get = get if len(positions) > 1 else (lambda v, _g=get: (_g(v),))

    def write(self, t: float, values) -> None:
        self.inner.write(t, list(self._get(values)))

    def write_rows(self, rows) -> None:
        """A block of rows (time first, every column): the chosen columns, in one piece."""
        self.inner.write_rows(rows[:, self._cols])

    def close(self) -> None:
        self.inner.close()

    def flush(self) -> None:
        getattr(self.inner, "flush", lambda: None)()


def recorder(path, fmt: str, columns: Sequence[str], units: Sequence[str], boolean_columns=(),
             integer_columns=(), patterns: Optional[str] = None, append: bool = False):
    """The recorder of a run: CSV or Parquet, of the columns chosen by ``patterns``."""
    from .parquet_record import ParquetRecorder
    from .record import CSVRecorder

    if fmt not in FORMATS:
        raise CosimError(f"unknown format {fmt!r}; choose one of {', '.join(FORMATS)}")
    pos = select(columns, patterns)
    remap = {p: j for j, p in enumerate(pos)}
    cls = CSVRecorder if fmt == "csv" else ParquetRecorder
    rec = cls(path, [columns[p] for p in pos], [units[p] for p in pos],
              boolean_columns=[remap[i] for i in boolean_columns if i in remap],
              integer_columns=[remap[i] for i in integer_columns if i in remap], append=append)
    return rec if len(pos) == len(columns) else Selected(rec, pos)
