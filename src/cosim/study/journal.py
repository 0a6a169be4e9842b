"""The study journal: one JSON line per finished run, appended, flushed and synced."""
from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Dict, Iterable, List

JOURNAL = "journal.jsonl"


def read_journal(path) -> List[dict]:
    """The records of a journal; a torn last line (a run killed while writing) is skipped."""
    path = Path(path)
    if not path.is_file():
        return []
    out = []
    for line in path.read_text().splitlines():
        line = line.strip()
        if not line:
            continue
        try:
            rec = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(rec, dict) and "run_id" in rec:
            out.append(rec)
    return out


def _finished(records: Iterable[dict], config_hash: str) -> Dict[str, dict]:
    """run id -> its record, for runs that need not run again (ok, or failed by themselves)."""
    done = {}
    for r in records:
        if r.get("config_hash") == config_hash and (r["status"] == "ok" or r.get("error_kind") == "run"):
            done[r["run_id"]] = r
    return done


class _Journal:
    def __init__(self, path: Path):
        self.path = path
        path.parent.mkdir(parents=True, exist_ok=True)
        if path.is_file() and path.stat().st_size:
            with open(path, "rb") as f:
                f.seek(-1, os.SEEK_END)
                torn = f.read(1) != b"\n"
        else:
            torn = False
        self.f = open(path, "a", encoding="utf-8")
        if torn:
            self.f.write("\n")

    def append(self, rec: dict) -> None:
        self.f.write(json.dumps(rec, sort_keys=True, allow_nan=True) + "\n")
        self.f.flush()
        os.fsync(self.f.fileno())

    def close(self):
        self.f.close()


