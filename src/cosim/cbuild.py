"""One way to compile the project's small C helpers into shared libraries with the machine's gcc.

Used by the libcosim/Ecos driver loops (:mod:`cosim.thirdparty.host_loop`) and the bench's trivial
floor FMUs (:mod:`cosim.bench.floor`).  The FMI layer (``fmus/native``) and the master's C loop
(``src/cosim/engine/native``) are built by ``make`` from their own Makefiles, which ``make fmus`` runs.
"""
from __future__ import annotations

import shutil
import subprocess
from pathlib import Path
from typing import Iterable

from .errors import CosimError

#: The flags of every helper: C99, optimised, warnings on, position-independent shared object.
CFLAGS = ("-std=c99", "-O2", "-Wall", "-Wextra", "-shared", "-fPIC")


def compile_shared(source: Path, out: Path, includes: Iterable[Path] = (), what: str = "") -> Path:
    """Compile ``source`` into the shared library ``out`` with gcc and :data:`CFLAGS`.

    Parameters
    ----------
    source, out : Path
        The C file and the library to write.
    includes : iterable of Path
        Extra ``-I`` folders.
    what : str
        What the library is for, named in the error when gcc is missing.

    Raises
    ------
    CosimError
        gcc is not on the PATH (with the Debian package to install), or it failed (its messages).
    """
    if shutil.which("gcc") is None:
        raise CosimError(f"gcc not found (Debian: apt-get install gcc): {what or source.name} is compiled C")
    cmd = ["gcc", *CFLAGS, *(f"-I{i}" for i in includes), "-o", str(out), str(source)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise CosimError(f"gcc failed on {source.name}{f' ({what})' if what else ''}:\n{proc.stderr}")
    return Path(out)
