"""The results table of a study: one row per run, as Parquet and as CSV with exact floats."""
from __future__ import annotations

import os
from pathlib import Path
from typing import Dict, Iterable, List, Tuple

from .expand import expand
from .params import parameter_table
from .spec import Study


def build_table(study: Study, records: Iterable[dict]) -> Tuple[List[dict], List[str]]:
    """One row per run of the study found in the journal, sorted by run id.

    Columns: ``run_id``, every varied parameter, ``seed``, each kept metric (``part.key``),
    ``wall_time_s``, ``error`` (empty when the run succeeded).
    """
    chash = study.config_hash()
    wanted = {r["run_id"]: r for r in expand(study)}
    best: Dict[str, dict] = {}
    for r in records:
        if r.get("config_hash") != chash or r["run_id"] not in wanted:
            continue
        old = best.get(r["run_id"])
        final = r["status"] == "ok" or r.get("error_kind") == "run"
        if old is None or final or not (old["status"] == "ok" or old.get("error_kind") == "run"):
            best[r["run_id"]] = r
    columns = ["run_id", *study.varied, "seed", *study.metrics, "wall_time_s", "error"]
    rows = []
    for rid in sorted(best):
        r = best[rid]
        row = {"run_id": rid}
        point = wanted[rid]["point"]
        for n in study.varied:
            row[n] = point.get(n)
        row["seed"] = r["seed"]
        for m in study.metrics:
            part, _, key = m.partition(".")
            vals = (r.get("metrics") or {}).get(part) or {}
            v = vals.get(key)
            row[m] = None if v is None else float(v)
        row["wall_time_s"] = r.get("wall_time_s")
        row["error"] = r.get("error")
        rows.append(row)
    return rows, columns


def write_table(rows: List[dict], columns: List[str], study: Study, out_dir: Path) -> Tuple[Path, Path]:
    """``results.parquet`` (pyarrow, typed columns) and ``results.csv`` (exact float text)."""
    import csv as csvmod

    import pyarrow as pa
    import pyarrow.parquet as pq

    types = parameter_table()
    pa_type = {"Real": pa.float64(), "Integer": pa.int64(), "Boolean": pa.bool_(), "String": pa.string()}
    arrays = {}
    for c in columns:
        if c in ("run_id", "error"):
            t = pa.string()
        elif c == "seed":
            t = pa.int64()
        elif c in types:
            t = pa_type[types[c][1]]
        else:
            t = pa.float64()
        arrays[c] = pa.array([r.get(c) for r in rows], type=t)
    table = pa.table(arrays)
    table = table.replace_schema_metadata({"study": study.name, "config_hash": study.config_hash()})
    out_dir = Path(out_dir)
    pq_path, csv_path = out_dir / "results.parquet", out_dir / "results.csv"
    tmp = pq_path.with_suffix(".parquet.tmp")
    pq.write_table(table, tmp)
    os.replace(tmp, pq_path)
    tmp = csv_path.with_suffix(".csv.tmp")
    with open(tmp, "w", newline="") as f:
        w = csvmod.writer(f)
        w.writerow(columns)
        for r in rows:
            w.writerow(["" if r.get(c) is None else (repr(r[c]) if isinstance(r[c], float) else
                                                   (int(r[c]) if isinstance(r[c], bool) else r[c]))
                        for c in columns])
    os.replace(tmp, csv_path)
    return pq_path, csv_path


def read_table(path) -> List[dict]:
    """Rows of a ``results.parquet`` as dicts."""
    import pyarrow.parquet as pq

    return pq.read_table(path).to_pylist()


