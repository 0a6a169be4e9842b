"""The FMI layer's binary (``fmus/native``) and what a native host needs to know about it.

:func:`fmi_binary` runs ``make -C fmus/native`` with the machine's gcc: one
``hmi_fmi2.so`` for every FMU, which ``fmus/build.py`` copies to
``binaries/linux64/<modelIdentifier>.so``.  The binary links only glibc
(``libdl``, ``libm``); it has no run path and no ``DT_NEEDED`` libpython: it finds
a CPython 3.11 installation on the host at ``fmi2Instantiate``
(``fmus/native/pyfind.c``, ``docs/native-hosts.md``).
"""
from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
NATIVE = Path(__file__).resolve().parent / "native"
SOURCES = sorted(p for p in NATIVE.iterdir() if p.suffix in (".c", ".h") or p.name == "Makefile")
OUT = ROOT / "build" / "native"
#: the variable a native host sets to name the Python environment (pyfind.c)
PYTHON_ENV_VAR = "HMI_FMU_PYTHON"


class NativeBuildError(RuntimeError):
    """The C layer cannot be built (no gcc/make, compiler error)."""


def fmi_binary(out: Path = OUT) -> Path:
    """Build (when stale) and return ``build/native/hmi_fmi2.so``."""
    for tool in ("make", "gcc"):
        if shutil.which(tool) is None:
            raise NativeBuildError(f"{tool} not found (Debian: apt-get install {tool})")
    proc = subprocess.run(["make", "-s", "-C", str(NATIVE), f"OUT={out}", f"PYTHON={sys.executable}"],
                          capture_output=True, text=True)
    if proc.returncode != 0:
        raise NativeBuildError(f"make -C {NATIVE} failed:\n{proc.stdout}{proc.stderr}")
    return out / "hmi_fmi2.so"


def native_hosts_text(model: str, requirements: str) -> str:
    """The FMU's ``documentation/native-hosts.txt`` (no path of the build machine in it)."""
    packages = [r.strip() for r in requirements.splitlines() if r.strip()]
    return f"""\
Loading {model} in an FMI 2.0 host on 64-bit Linux
{'=' * (len(model) + 43)}

binaries/linux64/{model}.so is the project's FMI layer (C, fmus/native in its sources).
It needs glibc only to load; at fmi2Instantiate it runs the model's Python code
(resources/) in an embedded CPython 3.11.  A Python host (fmpy) lends its own
interpreter.  Any other host needs, on its machine:

1. A CPython 3.11 installation with the shared runtime libpython3.11.so.1.0
   (Debian/Ubuntu: apt-get install libpython3.11 python3.11-venv).
2. An environment with (resources/requirements.txt):
{''.join('     ' + r + chr(10) for r in packages)}
The installation is searched, first match wins:
   1. {PYTHON_ENV_VAR}=/path/to/env/bin/python3.11   (recommended: a venv with the packages)
   2. PYTHONHOME=<base installation> (with PYTHONPATH=<the packages' site-packages>)
   3. python3.11, then python3, on PATH
   4. /usr/local/bin/python3.11, /usr/bin/python3.11
   5. libpython3.11.so.1.0 through the dynamic linker (LD_LIBRARY_PATH, ld.so.cache)
When none is usable, fmi2Instantiate returns NULL after one log message that says
what was tried and what to set.
"""


if __name__ == "__main__":
    print(fmi_binary())
