"""A worker's opened archives: each .ssp is checked, extracted and parsed once per worker process.

A study runs the same archive many times in each worker.  :func:`cosim.ssp.read.open_ssp` costs
about 21 ms of a 0.22 s bench run (3 s at 1 ms): the zip's safety checks, the extraction of the five
FMUs, the SSP schema validation, five ``modelDescription.xml`` parsed by fmpy, and removing the folder
again after the run.  :func:`open_cached` does that once per archive content and hands every run a
copy of the description whose mutable parts (the parameters the overrides change, the warnings,
the experiment) are its own, so that no run sees another's overrides.

The key is the SHA-256 of the archive's bytes (and the parameter set): an archive rewritten in place
is opened afresh.  The extraction lives in a folder of this process (``hmi_ssp_cache_<pid>_*`` in the
temp folder), removed when it exits, or by the next process that opens one when it was killed; a run
must not write into it (the FMU backend extracts each FMU again into the run's own folder).
"""
from __future__ import annotations

import atexit
import dataclasses
import os
import shutil
import sys
import tempfile
import threading
from collections import OrderedDict
from pathlib import Path
from typing import Optional, Tuple

from ..ssp.read import SystemDescription, open_ssp
from .spec import _sha256_file

#: archives kept per process (a study uses one; a few more cost only their extracted files)
KEEP = 4

_cache: "OrderedDict[Tuple[str, Optional[str]], Tuple[SystemDescription, Path]]" = OrderedDict()
_root: Optional[Path] = None
_count = 0
_lock = threading.Lock()   # a Dask worker may run several runs in threads


PREFIX = "hmi_ssp_cache_"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:   # another user's process
        return True
    return True


def _sweep(tmp: Path) -> None:
    """Remove the folders of processes that died without cleaning up (killed workers)."""
    for d in tmp.glob(PREFIX + "*_*"):
        pid = d.name[len(PREFIX):].split("_", 1)[0]
        if pid.isdigit() and int(pid) != os.getpid() and not _alive(int(pid)):
            shutil.rmtree(d, ignore_errors=True)


def _folder() -> Path:
    global _root
    if _root is None or not _root.is_dir():
        tmp = Path(tempfile.gettempdir())
        _sweep(tmp)
        _root = Path(tempfile.mkdtemp(prefix=f"{PREFIX}{os.getpid()}_", dir=tmp))
        atexit.register(shutil.rmtree, str(_root), True)
        util = sys.modules.get("multiprocessing.util")
        if util is not None:  # a pool worker leaves through multiprocessing's exit, which skips atexit
            util.Finalize(None, shutil.rmtree, args=(str(_root), True), exitpriority=0)
    return _root


def copy_description(desc: SystemDescription, path: Path) -> SystemDescription:
    """A description sharing ``desc``'s read-only parts (FMU variables, model descriptions, connectors)."""
    comps = {n: dataclasses.replace(c, parameters=dict(c.parameters)) for n, c in desc.components.items()}
    return dataclasses.replace(desc, path=path, components=comps,
                               connections=[dataclasses.replace(c) for c in desc.connections],
                               parameter_sets=list(desc.parameter_sets), warnings=list(desc.warnings),
                               experiment=None)


def open_cached(ssp, workdir=None, parameter_set: Optional[str] = None) -> SystemDescription:
    """:func:`cosim.ssp.read.open_ssp`, once per archive content in this process; ``workdir`` is unused.

    An archive that does not open raises as :func:`open_ssp` does, and nothing is kept of it.
    """
    path = Path(ssp)
    if not path.is_file():
        return open_ssp(path, workdir, parameter_set=parameter_set)  # its own error
    with _lock:
        return _open_locked(path, (_sha256_file(path), parameter_set))


def _open_locked(path: Path, key) -> SystemDescription:
    global _count
    parameter_set = key[1]
    hit = _cache.get(key)
    if hit is None or not all(c.fmu is not None and c.fmu.is_file() for c in hit[0].components.values()):
        _count += 1
        target = _folder() / f"{key[0][:16]}.{_count}"
        try:
            hit = (open_ssp(path, target, parameter_set=parameter_set), target)
        except Exception:
            shutil.rmtree(target, ignore_errors=True)
            raise
        _cache[key] = hit
        while len(_cache) > KEEP:
            shutil.rmtree(_cache.popitem(last=False)[1][1], ignore_errors=True)
    _cache.move_to_end(key)
    return copy_description(hit[0], path)


def clear() -> None:
    """Forget every opened archive and remove their extractions."""
    global _root
    _cache.clear()
    if _root is not None:
        shutil.rmtree(_root, ignore_errors=True)
        _root = None
