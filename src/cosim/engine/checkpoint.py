"""Checkpoints of a long run: ``cosim run --checkpoint-every T`` and ``--resume``.

Every ``T`` simulated seconds the run writes ``<stem>.checkpoint`` next to its
result (written to a temporary name and renamed, so a kill leaves the previous one
whole).  It holds the step reached, every unit's full state, the outputs of that
step, the run's metrics so far and the number of result rows written.  ``--resume``
reopens the same archive with the same options, restores every unit, cuts the CSV
back to the rows of that step and continues: the result is bit for bit that of an
uninterrupted run.

A unit's state is, for an FMU, the bytes of ``fmi2SerializeFMUstate`` (through fmpy's
``getFMUstate`` / ``serializeFMUstate`` / ``deSerializeFMUstate`` / ``setFMUstate``;
the FMU must declare ``canGetAndSetFMUstate`` and ``canSerializeFMUstate``) and, for
the direct runner, the pickled component (pymunk spaces pickle).

A CSV result is cut back to the checkpoint's row and appended to; a Parquet result, which
cannot be appended to, is moved aside and its row groups up to the checkpoint's row are copied
into the resumed file (:class:`.parquet_record.ParquetRecorder`): byte for byte the file of an
uninterrupted run.
"""
from __future__ import annotations

import hashlib
import os
import pickle
from pathlib import Path
from typing import Dict

from ..errors import CosimError

VERSION = 1


def archive_digest(path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def unit_state(unit) -> bytes:
    """The full state of a unit as bytes."""
    if hasattr(unit, "fmu"):
        cs = unit.md.coSimulation
        if not (cs.canGetAndSetFMUstate and cs.canSerializeFMUstate):
            raise CosimError(f"{unit.name}: the FMU does not declare canGetAndSetFMUstate and "
                             "canSerializeFMUstate; checkpoints need both (or use --backend direct)")
        state = unit.fmu.getFMUstate()
        try:
            return bytes(unit.fmu.serializeFMUstate(state))
        finally:
            unit.fmu.freeFMUstate(state)
    try:
        return pickle.dumps(unit.model, protocol=pickle.HIGHEST_PROTOCOL)
    except Exception as err:
        raise CosimError(f"{unit.name}: the component's state cannot be pickled ({err})") from None


def restore_unit(unit, data: bytes) -> None:
    """Put a unit back into the state ``data`` (from :func:`unit_state`)."""
    if hasattr(unit, "fmu"):
        state = unit.fmu.deSerializeFMUstate(data)
        try:
            unit.fmu.setFMUstate(state)
        finally:
            unit.fmu.freeFMUstate(state)
        unit._discrete_set = False  # set every discrete input again at the next step
        return
    unit.model = pickle.loads(data)
    if hasattr(unit, "_positions"):
        unit.bind_inputs(unit._positions)


def save(path: Path, *, key: dict, step: int, outs, units: Dict[str, object], observer, rows: int) -> None:
    """Write the checkpoint atomically."""
    blob = {"version": VERSION, "key": key, "step": step, "outs": outs, "rows": rows,
            "states": {n: unit_state(u) for n, u in units.items()},
            "observer": pickle.dumps(observer) if observer is not None else None}
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as f:
        pickle.dump(blob, f, protocol=pickle.HIGHEST_PROTOCOL)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def load(path: Path, key: dict) -> dict:
    """Read a checkpoint and check that it belongs to this run (same archive and options)."""
    if not path.is_file():
        raise CosimError(f"--resume: no checkpoint {path}; run with --checkpoint-every first")
    try:
        with open(path, "rb") as f:
            blob = pickle.load(f)
    except Exception as err:
        raise CosimError(f"--resume: {path} is not a readable checkpoint ({type(err).__name__})") from None
    if not isinstance(blob, dict) or blob.get("version") != VERSION:
        raise CosimError(f"--resume: {path} is not a checkpoint of this version")
    diff = sorted(k for k in set(key) | set(blob["key"]) if key.get(k) != blob["key"].get(k))
    if diff:
        raise CosimError(f"--resume: the checkpoint was written with another {', '.join(diff)}; "
                         "resume with the same archive and options")
    return blob


def cut_csv(path: Path, rows: int) -> None:
    """Keep the header and the first ``rows`` data rows of a result CSV."""
    if not path.is_file():
        raise CosimError(f"--resume: the result {path} is missing")
    with open(path, "rb+") as f:
        f.readline()
        for i in range(rows):
            line = f.readline()
            if not line.endswith(b"\n"):
                raise CosimError(f"--resume: {path} holds {i} complete rows, the checkpoint needs {rows}")
        f.truncate(f.tell())
