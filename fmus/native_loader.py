"""Make a pythonfmu FMU loadable by a native (non-Python) FMI host on 64-bit Linux.

A pythonfmu binary calls the CPython C API but does not link libpython: loaded by
a C/C++ host it fails with ``undefined symbol: _Py_NoneStruct``.  Adding
libpython as a needed library is not enough either: a host ``dlopen``\\ s the FMU
with ``RTLD_LOCAL``, so libpython's symbols stay invisible to the extension
modules the embedded interpreter imports later (``undefined symbol:
PyExc_SystemError`` from pymunk's ``_cffi_backend``).

:func:`make_native_loadable` rewrites an FMU in place so that it works:

* ``binaries/linux64/libhmi_pyglobal.so`` is added, compiled from
  ``fmus/native/pyglobal.c`` (cached in ``build/native/``); its constructor
  re-opens libpython with ``RTLD_GLOBAL``;
* ``binaries/linux64/<model>.so`` gets two more ``DT_NEEDED`` entries,
  ``libhmi_pyglobal.so`` and the libpython SONAME of the building interpreter
  (``libpython3.11.so.1.0``), and the run path ``$ORIGIN:<LIBDIR>`` (patchelf);
* pythonfmu's library destructor ``onLibraryUnload`` is dropped from the
  binary's ``DT_FINI_ARRAY`` (see :func:`drop_unload_destructor`): at process
  exit it writes into memory that pythonfmu's static destructor has already freed
  (heap corruption; a native host aborts at exit once scipy is loaded);
* ``documentation/native-hosts.txt`` says what the importing machine needs.

Every other entry of the archive keeps its bytes and metadata; the model
description is untouched, so the GUID stays and ``fmpy validate`` still passes.
A Python host (fmpy) is unaffected: libpython is already in its process, the
added needed entry resolves to that copy and the helper only confirms it.

Usage::

    python fmus/native_loader.py FMU [FMU ...]
"""
from __future__ import annotations

import copy
import hashlib
import os
import shutil
import struct
import subprocess
import sys
import sysconfig
import tempfile
import zipfile
from pathlib import Path
from typing import Dict, List
from xml.etree import ElementTree as ET

ROOT = Path(__file__).resolve().parent.parent
HELPER_SOURCE = Path(__file__).resolve().parent / "native" / "pyglobal.c"
CACHE = ROOT / "build" / "native"
HELPER_NAME = "libhmi_pyglobal.so"
DOC_NAME = "documentation/native-hosts.txt"
#: Value of ``HMI_FMU_PYTHON`` the helper understands (see ``pyglobal.c``).
PYTHON_ENV_VAR = "HMI_FMU_PYTHON"


class NativeLoaderError(RuntimeError):
    """The FMU cannot be made native-loadable (missing tool, static Python, bad archive)."""


def python_runtime() -> Dict[str, str]:
    """The CPython runtime the FMUs embed: the interpreter running this code.

    Returns
    -------
    dict
        ``version`` (``"3.11"``), ``soname`` (``libpython3.11.so.1.0``), ``libdir``,
        ``library`` (the full path), ``base_prefix`` (``PYTHONHOME`` for a native host),
        ``purelib``/``platlib`` (the environment's site-packages) and ``executable``.

    Raises
    ------
    NativeLoaderError
        If this Python has no shared libpython (built without ``--enable-shared``).
    """
    soname = sysconfig.get_config_var("INSTSONAME") or ""
    libdir = sysconfig.get_config_var("LIBDIR") or ""
    if not sysconfig.get_config_var("Py_ENABLE_SHARED") or not soname.startswith("libpython"):
        raise NativeLoaderError(
            f"{sys.executable} has no shared libpython (Py_ENABLE_SHARED="
            f"{sysconfig.get_config_var('Py_ENABLE_SHARED')!r}, INSTSONAME={soname!r}); a native FMI host needs "
            "one: use a CPython built with --enable-shared")
    library = Path(libdir) / soname
    if not library.is_file():
        raise NativeLoaderError(f"{library} (sysconfig LIBDIR/INSTSONAME) does not exist")
    paths = sysconfig.get_paths()
    return dict(version=f"{sys.version_info.major}.{sys.version_info.minor}", full_version=sys.version.split()[0],
                soname=soname, libdir=libdir, library=str(library), base_prefix=sys.base_prefix,
                purelib=paths["purelib"], platlib=paths["platlib"],
                executable=str(Path(sysconfig.get_path("scripts")) / f"python{sys.version_info.major}"))


def _tool(name: str) -> str:
    """A build tool: the environment's own scripts folder first (pip's ``patchelf``), then PATH."""
    local = Path(sysconfig.get_path("scripts")) / name
    if local.is_file() and os.access(local, os.X_OK):
        return str(local)
    found = shutil.which(name)
    if not found:
        hint = "pip install patchelf" if name == "patchelf" else "apt-get install gcc"
        raise NativeLoaderError(f"{name} not found (install it: {hint})")
    return found


def _run(cmd: List[str]) -> str:
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise NativeLoaderError(f"{' '.join(cmd)} failed ({proc.returncode}): {proc.stderr.strip()}")
    return proc.stdout


def helper_library(soname: str, cache: Path = CACHE) -> Path:
    """Compile ``pyglobal.c`` for libpython ``soname`` (cached by source, SONAME and compiler).

    Parameters
    ----------
    soname : str
        The libpython SONAME the helper re-opens, e.g. ``libpython3.11.so.1.0``.
    cache : Path
        Folder of the cached build.

    Returns
    -------
    Path
        The compiled ``libhmi_pyglobal.so``.
    """
    gcc = _tool("gcc")
    flags = ["-shared", "-fPIC", "-O2", "-fvisibility=hidden", "-Wall", "-Wextra", "-Werror",
             f'-DHMI_PYTHON_SONAME="{soname}"', f"-Wl,-soname,{HELPER_NAME}", "-Wl,--build-id=sha1"]
    libs = ["-Wl,--no-as-needed", "-l:libdl.so.2"]
    version = _run([gcc, "--version"]).splitlines()[0]
    key = hashlib.sha256("\0".join([HELPER_SOURCE.read_text(), version, *flags, *libs]).encode()).hexdigest()[:16]
    out = cache / key / HELPER_NAME
    if out.is_file():
        return out
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=out.parent) as tmp:
        built = Path(tmp) / HELPER_NAME
        _run([gcc, *flags, "-o", str(built), str(HELPER_SOURCE), *libs])
        os.replace(built, out)  # atomic: parallel builds may race here
    return out


#: pythonfmu 0.7.0's ``__attribute__((destructor))`` (PySlaveInstance.cpp), in ``.symtab``
UNLOAD_DESTRUCTOR = "_ZN12_GLOBAL__N_115onLibraryUnloadEv"
_DT_RELA, _DT_RELASZ, _DT_FINI_ARRAY, _DT_FINI_ARRAYSZ = 7, 8, 26, 28
_R_X86_64_RELATIVE = 8


def drop_unload_destructor(so: Path) -> bool:
    """Remove pythonfmu's ``onLibraryUnload`` from the ``DT_FINI_ARRAY`` of ELF file ``so``.

    pythonfmu 0.7.0 owns its interpreter through a static ``std::shared_ptr`` and
    also resets it from a library destructor.  At process exit the static
    destructor (an exit handler) runs first and frees the owner; the library
    destructor (run later by ``_dl_fini``) then writes into the freed block: heap
    corruption, an abort ("free(): corrupted unsorted chunks") once scipy's
    libgfortran frees its buffers.  ``dlclose`` does not avoid it: the binary has
    ``STB_GNU_UNIQUE`` symbols, so glibc never unloads it and every process takes the
    exit path.  On Linux the destructor is redundant (the static destructor releases
    the owner).  It is the last ``.fini_array`` slot, so ``DT_FINI_ARRAYSZ`` is
    shortened by one entry; nothing else in the file changes.

    Parameters
    ----------
    so : Path
        A 64-bit little-endian ELF shared object, edited in place.

    Returns
    -------
    bool
        True if the destructor was dropped now; False if the binary has none (not
        pythonfmu 0.7.0's layout) or it is already outside the array.

    Raises
    ------
    NativeLoaderError
        If the destructor is in the array but not in its last slot.
    """
    data = bytearray(so.read_bytes())
    if data[:4] != b"\x7fELF" or data[4] != 2 or data[5] != 1:
        raise NativeLoaderError(f"{so}: not a 64-bit little-endian ELF file")
    e_phoff, e_shoff = struct.unpack_from("<QQ", data, 0x20)
    e_phentsize, e_phnum, e_shentsize, e_shnum = struct.unpack_from("<HHHH", data, 0x36)
    segments = [struct.unpack_from("<IIQQQQQQ", data, e_phoff + i * e_phentsize) for i in range(e_phnum)]

    def offset(vaddr: int) -> int:
        for p_type, _, p_offset, p_vaddr, _, p_filesz, _, _ in segments:
            if p_type == 1 and p_vaddr <= vaddr < p_vaddr + p_filesz:
                return vaddr - p_vaddr + p_offset
        raise NativeLoaderError(f"{so}: address {vaddr:#x} is not in a loaded segment")

    # the destructor's address, from the static symbol table
    sections = [struct.unpack_from("<IIQQQQIIQQ", data, e_shoff + i * e_shentsize) for i in range(e_shnum)]
    target = None
    for sh_name, sh_type, _, _, sh_offset, sh_size, sh_link, _, _, sh_entsize in sections:
        if sh_type != 2:  # SHT_SYMTAB
            continue
        strtab = sections[sh_link][4]
        for k in range(sh_size // sh_entsize):
            st_name, _, _, _, st_value, _ = struct.unpack_from("<IBBHQQ", data, sh_offset + k * sh_entsize)
            end = data.index(b"\0", strtab + st_name)
            if data[strtab + st_name:end] == UNLOAD_DESTRUCTOR.encode():
                target = st_value
    if target is None:
        return False
    dyn = next(((p_offset, p_filesz) for p_type, _, p_offset, _, _, p_filesz, _, _ in segments if p_type == 2), None)
    if dyn is None:
        raise NativeLoaderError(f"{so}: no PT_DYNAMIC")
    tags, where = {}, {}
    for pos in range(dyn[0], dyn[0] + dyn[1], 16):
        tag, val = struct.unpack_from("<qQ", data, pos)
        if tag == 0:
            break
        tags[tag], where[tag] = val, pos
    if not {_DT_FINI_ARRAY, _DT_FINI_ARRAYSZ, _DT_RELA, _DT_RELASZ} <= set(tags):
        raise NativeLoaderError(f"{so}: no DT_FINI_ARRAY/DT_RELA to inspect")
    relative = {}
    rela = offset(tags[_DT_RELA])
    for pos in range(rela, rela + tags[_DT_RELASZ], 24):
        r_offset, r_info, r_addend = struct.unpack_from("<QQq", data, pos)
        if r_info & 0xFFFFFFFF == _R_X86_64_RELATIVE:
            relative[r_offset] = r_addend
    fini, size = tags[_DT_FINI_ARRAY], tags[_DT_FINI_ARRAYSZ]
    slots = [relative.get(fini + 8 * i, struct.unpack_from("<Q", data, offset(fini + 8 * i))[0])
             for i in range(size // 8)]
    if target not in slots:
        return False
    if slots.index(target) != len(slots) - 1:
        raise NativeLoaderError(f"{so}: {UNLOAD_DESTRUCTOR} is not the last .fini_array slot ({slots})")
    struct.pack_into("<qQ", data, where[_DT_FINI_ARRAYSZ], _DT_FINI_ARRAYSZ, size - 8)
    so.write_bytes(bytes(data))
    return True


def native_hosts_text(model: str, runtime: Dict[str, str], requirements: str) -> str:
    """The FMU's ``documentation/native-hosts.txt``."""
    v = runtime["version"]
    packages = [r.strip() for r in requirements.splitlines() if r.strip()]
    imports = "; ".join(f"import {r.split('==')[0].strip().lower()}" for r in packages)
    return f"""\
Loading {model} in a native (non-Python) FMI 2.0 host on 64-bit Linux
{'=' * (len(model) + 62)}

{model} runs Python code through pythonfmu 0.7.0: binaries/linux64/{model}.so embeds a
CPython {v} interpreter (built against CPython {runtime['full_version']}).  A Python host such as fmpy
only needs the packages below.  A native host dlopen()s the binary and then needs:

1. The CPython {v} shared runtime {runtime['soname']} (x86_64).  The binary lists it as a
   needed library, searched in LD_LIBRARY_PATH, then the run path
   $ORIGIN:{runtime['libdir']} (its place on the build machine), then the system
   (ld.so.cache, /lib, /usr/lib; Debian/Ubuntu: apt-get install libpython{v}).
   binaries/linux64/{HELPER_NAME} (shipped here, found through $ORIGIN) makes its
   symbols global, so that compiled extension modules (numpy, cffi, scipy) import.
   It must belong to the same Python installation as the environment of 2.

2. A Python {v} environment with (resources/requirements.txt):
{''.join('     ' + r + chr(10) for r in packages)}
3. The embedded interpreter must find that environment.  Set ONE of, in the host's
   environment before it loads the FMU:
   a) {PYTHON_ENV_VAR}=/path/to/env/bin/python{v}   (read by {HELPER_NAME}: the
      interpreter configures itself as that executable would: venv, site-packages)
   b) PATH with /path/to/env/bin first (the interpreter looks for "python3" on PATH)
   c) PYTHONHOME=<the base installation, sys.base_prefix> and
      PYTHONPATH=<the environment's site-packages>
   On the build machine: {PYTHON_ENV_VAR}={runtime['executable']}
   or PYTHONHOME={runtime['base_prefix']}
      PYTHONPATH={runtime['purelib']}

Check a machine:
   ldd binaries/linux64/{model}.so          (no "not found"; which {runtime['soname']})
   /path/to/env/bin/python{v} -c "import sys; print(sys.version); {imports}"

One interpreter serves all FMU instances of a process: it starts with the first
fmi2Instantiate and ends at process exit (dlclose() does not unload the binary, which
has STB_GNU_UNIQUE symbols).  pythonfmu's library destructor is removed from this
binary: at exit it wrote into memory already freed (heap corruption, an abort once
scipy is loaded).  Linux only: binaries/win64 is unchanged.
"""


def _model_identifier(md: bytes) -> str:
    cs = ET.fromstring(md).find("CoSimulation")
    if cs is None or not cs.get("modelIdentifier"):
        raise NativeLoaderError("modelDescription.xml has no CoSimulation modelIdentifier")
    return cs.get("modelIdentifier")


def make_native_loadable(fmu_path: Path) -> None:
    """Rewrite ``fmu_path`` in place so that a native FMI host can load its Linux binary.

    Adds ``binaries/linux64/libhmi_pyglobal.so`` and ``documentation/native-hosts.txt``,
    patches ``binaries/linux64/<model>.so`` (needed ``libhmi_pyglobal.so`` and libpython,
    run path ``$ORIGIN:<LIBDIR>``, pythonfmu's library destructor dropped) and keeps every
    other entry byte-identical.  Applying it twice gives the same archive.

    Parameters
    ----------
    fmu_path : Path
        An FMI 2.0 co-simulation FMU built by pythonfmu.

    Raises
    ------
    NativeLoaderError
        If a tool is missing, this Python has no shared libpython, or the FMU has no
        Linux binary.
    """
    fmu_path = Path(fmu_path)
    runtime = python_runtime()
    patchelf = _tool("patchelf")
    helper = helper_library(runtime["soname"])
    with zipfile.ZipFile(fmu_path) as zin:
        infos = zin.infolist()
        entries = {i.filename: (i, zin.read(i.filename)) for i in infos}
    if "modelDescription.xml" not in entries:
        raise NativeLoaderError(f"{fmu_path}: no modelDescription.xml")
    model = _model_identifier(entries["modelDescription.xml"][1])
    binary = f"binaries/linux64/{model}.so"
    if binary not in entries:
        raise NativeLoaderError(f"{fmu_path}: no {binary}")
    bin_info, bin_data = entries[binary]
    rpath = f"$ORIGIN:{runtime['libdir']}"
    with tempfile.TemporaryDirectory(prefix="native_") as tmp:
        so = Path(tmp) / f"{model}.so"
        so.write_bytes(bin_data)
        needed = _run([patchelf, "--print-needed", str(so)]).split()
        missing = [lib for lib in (HELPER_NAME, runtime["soname"]) if lib not in needed]
        if missing or _run([patchelf, "--print-rpath", str(so)]).strip() != rpath:
            # one call: the helper comes first among the needed entries
            _run([patchelf, *[a for lib in missing for a in ("--add-needed", lib)], "--set-rpath", rpath, str(so)])
        drop_unload_destructor(so)
        needed = _run([patchelf, "--print-needed", str(so)]).split()
        got_rpath = _run([patchelf, "--print-rpath", str(so)]).strip()
        if not {HELPER_NAME, runtime["soname"]} <= set(needed) or got_rpath != rpath:
            raise NativeLoaderError(f"patchelf did not take: needed={needed} rpath={got_rpath!r}")
        patched = so.read_bytes()
    requirements = entries.get("resources/requirements.txt", (None, b""))[1].decode()
    added = {
        binary: patched,
        f"binaries/linux64/{HELPER_NAME}": helper.read_bytes(),
        DOC_NAME: native_hosts_text(model, runtime, requirements).encode(),
    }
    out_infos = []
    for name in sorted(set(entries) | set(added)):
        if name in entries:
            info = copy.copy(entries[name][0])
        else:  # a new entry: same date and compression as the FMU's own binary
            info = zipfile.ZipInfo(name, date_time=bin_info.date_time)
            info.compress_type = bin_info.compress_type
            info.create_system = bin_info.create_system
            info.external_attr = ((0o100755 if name.endswith(".so") else 0o100644) << 16)
        out_infos.append((info, added[name] if name in added else entries[name][1]))
    names = [i.filename for i in infos]
    if names != sorted(names):  # keep a foreign archive's order; new entries go last
        rank = {n: k for k, n in enumerate(names)}
        out_infos.sort(key=lambda item: rank.get(item[0].filename, len(rank)))
    tmp_fmu = fmu_path.with_name(fmu_path.name + ".native.tmp")
    try:
        with zipfile.ZipFile(tmp_fmu, "w") as zout:
            for info, data in out_infos:
                zout.writestr(info, data)
        os.replace(tmp_fmu, fmu_path)
    finally:
        tmp_fmu.unlink(missing_ok=True)


def main(argv=None) -> int:
    """Patch the FMUs named on the command line in place."""
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("fmus", nargs="+", type=Path)
    args = parser.parse_args(argv)
    for f in args.fmus:
        make_native_loadable(f)
        print(f"native-loadable: {f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
