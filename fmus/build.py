"""Build the project's FMUs: the project's own C layer plus the component's Python code.

Usage::

    python fmus/build.py [--out build/fmus] [NAME ...]

For each FMU of :data:`CATALOG` this writes an FMI 2.0 co-simulation archive with

* ``modelDescription.xml`` generated from the component's signal table
  (:mod:`model_description`: units, ranges, ``ModelStructure``, the state
  capabilities) and a deterministic GUID derived from the bundled sources;
* ``binaries/linux64/<name>.so``: the C layer ``fmus/native`` built by ``make``
  with the machine's gcc (:func:`native_build.fmi_binary`), the same binary for
  every FMU;
* ``resources/``: ``hmi_fmu_face.py``, the FMU script ``<name>.py``, the ``src/``
  packages it bundles, ``requirements.txt`` (pinned as in ``constraints.txt``)
  and ``hmi_fmu.json`` (GUID, script, default step and the accepted step range);
* ``documentation/index.html`` (the signal table), ``externalDependencies.txt``
  and ``native-hosts.txt``.

No path of the build machine enters the archive (tests/fmus checks it).
"""
from __future__ import annotations

import argparse
import hashlib
import html
import importlib
import importlib.util
import json
import os
import sys
import uuid
import zipfile
from pathlib import Path
from typing import Dict, List

ROOT = Path(__file__).resolve().parent.parent
SRC = ROOT / "src"
FMUS_DIR = ROOT / "fmus"
sys.path.insert(0, str(SRC))

from cosim.model.catalog import FMUS, fmu_class  # noqa: E402 (src/ is put on the path above)
from model_description import model_description  # noqa: E402 (as above)
from native_build import SOURCES as NATIVE_SOURCES, fmi_binary, native_hosts_text  # noqa: E402 (as above)

#: the FMUs and what they bundle: src/cosim/model/catalog.py, the one component catalogue
CATALOG = FMUS

#: step sizes every FMU accepts, s (fmi2DoStep refuses others with fmi2Error): below MIN_STEP the
#: clock snapping of hmi_fmu_face.on_grid loses meaning, above MAX_STEP the plant's sub-steps
#: (dt_sub_max) make one step's work unbounded; an FMU script may override them.
MIN_STEP = 1e-6
MAX_STEP = 0.1
#: steps between two pickles of the component in the C layer's step journal, which undoes a refused
#: step (docs/fmi-layer.md): a pickle costs 0.01-0.4 ms (the plant's most), about 0.1 us a step
JOURNAL_STEPS = 4096


component_class = fmu_class


def check_script(name: str) -> None:
    """Refuse to build when ``fmus/<name>.py`` does not name the catalogue's component class."""
    mod, cls = CATALOG[name].component.split(":")
    text = (FMUS_DIR / f"{name}.py").read_text()
    if f"from {mod} import {cls}" not in text or not ("COMPONENT" in text or "def component(" in text):
        raise SystemExit(f"error: fmus/{name}.py must import {mod}.{cls} and name it COMPONENT (or define "
                         "component(resources)), the component of src/cosim/model/catalog.py")


def bundled_sources(name: str) -> List[Path]:
    """Every file whose change requires rebuilding FMU ``name``."""
    files = [FMUS_DIR / f"{name}.py", FMUS_DIR / "hmi_fmu_face.py", FMUS_DIR / "build.py", ROOT / "constraints.txt",
             FMUS_DIR / "model_description.py", FMUS_DIR / "native_build.py",
             SRC / "cosim" / "model" / "catalog.py", *NATIVE_SOURCES]
    for pkg in CATALOG[name].packages:
        files += sorted(p for p in (SRC / pkg).rglob("*.py") if "__pycache__" not in p.parts)
    return files


def sources_digest(name: str) -> str:
    """sha256 of the paths and contents of every file FMU ``name`` bundles (its GUID derives from it)."""
    digest = hashlib.sha256()
    for f in bundled_sources(name):
        digest.update(f.relative_to(ROOT).as_posix().encode() + b"\0" + f.read_bytes())
    return digest.hexdigest()


def fmu_guid(name: str) -> str:
    """The GUID FMU ``name`` gets from its sources as they are now."""
    return "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, f"hmi-sim/{name}/{sources_digest(name)}")) + "}"


def source_stamp(name: str, folder: Path) -> Path:
    """``folder/.<name>.sources``, made newer than ``folder/<name>.fmu`` when that FMU is stale.

    make decides rebuilds from file times; a file that joins a bundled package with an old time
    (``git mv``) or leaves it changes no bundled file's time.  The FMU also depends on this stamp,
    which is rewritten (time: now) when the GUID the sources give now differs from the built FMU's
    (the GUID derives from the bundled files' paths and contents), else dated back to the FMU's time.
    """
    stamp = folder / f".{name}.sources"
    fmu = folder / f"{name}.fmu"
    guid = fmu_guid(name)
    try:
        with zipfile.ZipFile(fmu) as z:
            built = json.loads(z.read("resources/hmi_fmu.json"))["guid"]
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        built = None
    folder.mkdir(parents=True, exist_ok=True)
    if built != guid:
        stamp.write_text(guid + "\n")
        return stamp
    t = fmu.stat().st_mtime_ns  # up to date: the stamp must not be newer than the FMU
    if not stamp.is_file():
        stamp.write_text(guid + "\n")
    if stamp.stat().st_mtime_ns > t:
        os.utime(stamp, ns=(t, t))
    return stamp


def pinned(packages: List[str]) -> List[str]:
    """``name==version`` lines for ``packages`` from ``constraints.txt``."""
    pins = {}
    for line in (ROOT / "constraints.txt").read_text().splitlines():
        line = line.split("#")[0].strip()
        if "==" in line:
            n, v = line.split("==")
            pins[n.strip().lower()] = v.strip()
    return [f"{p}=={pins[p.lower()]}" if p.lower() in pins else p for p in packages]


def signal_table_html(name: str, cls) -> str:
    """The FMU's documentation page: one row per variable, from the signal table."""
    rows = []
    for s in cls.SIGNALS:
        rng = f"[{'' if s.min is None else s.min}, {'' if s.max is None else s.max}]"
        rows.append("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in (
            s.name, s.causality, s.type, s.unit, s.start, rng, s.description)) + "</tr>")
    doc = html.escape((cls.__doc__ or "").strip().split("\n\n")[0])
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{name}</title></head><body>"
            f"<h1>{name}</h1><p>{doc}</p>"
            "<p>Units are SI. Planar vectors are split into <code>_x</code>/<code>_y</code> components in the"
            " user-environment frame (4 x 4 m floor, origin at a corner). Outputs after a step describe the"
            " end of the step and do not depend directly on the inputs of that step.</p>"
            "<table border='1'><tr><th>name</th><th>causality</th><th>type</th><th>unit</th><th>start</th>"
            "<th>range</th><th>description</th></tr>" + "\n".join(rows) + "</table></body></html>\n")


def script(name: str):
    """The FMU script ``fmus/<name>.py`` as a module (DESCRIPTION, STEP_SIZE, STOP_TIME, ...)."""
    spec = importlib.util.spec_from_file_location(f"_hmi_fmu_script_{name}", FMUS_DIR / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def archive_entries(name: str) -> Dict[str, bytes]:
    """Every entry of FMU ``name``'s archive, by path."""
    spec = CATALOG[name]
    check_script(name)
    cls = component_class(name)
    mod = script(name)
    guid = fmu_guid(name)[1:-1]
    requirements = "\n".join(pinned(list(spec.requires))) + "\n"
    meta = {"model": name, "guid": "{" + guid + "}", "script": f"{name}.py", "step_size": mod.STEP_SIZE,
            "min_step": getattr(mod, "MIN_STEP", MIN_STEP), "max_step": getattr(mod, "MAX_STEP", MAX_STEP),
            "journal_steps": getattr(mod, "JOURNAL_STEPS", JOURNAL_STEPS)}
    entries = {
        "modelDescription.xml": model_description(name, cls.SIGNALS, guid, mod.DESCRIPTION, mod.STEP_SIZE,
                                                  mod.STOP_TIME),
        f"binaries/linux64/{name}.so": fmi_binary().read_bytes(),
        "resources/hmi_fmu_face.py": (FMUS_DIR / "hmi_fmu_face.py").read_bytes(),
        f"resources/{name}.py": (FMUS_DIR / f"{name}.py").read_bytes(),
        "resources/requirements.txt": requirements.encode(),
        "resources/hmi_fmu.json": (json.dumps(meta, indent=1, sort_keys=True) + "\n").encode(),
        "documentation/index.html": signal_table_html(name, cls).encode(),
        "documentation/externalDependencies.txt": (
            "This FMU runs Python code in an embedded CPython 3.11 (64-bit Linux); see native-hosts.txt.\n"
            "The Python environment must be able to import these packages:\n" + requirements).encode(),
        "documentation/native-hosts.txt": native_hosts_text(name, requirements).encode(),
    }
    for pkg in spec.packages:
        for p in sorted((SRC / pkg).rglob("*")):
            if p.is_file() and "__pycache__" not in p.parts and p.suffix != ".pyc":
                entries[f"resources/{p.relative_to(SRC).as_posix()}"] = p.read_bytes()
    return entries


def build(name: str, out: Path) -> Path:
    """Build FMU ``name`` into folder ``out``; returns the FMU path."""
    out.mkdir(parents=True, exist_ok=True)
    target = out / f"{name}.fmu"
    entries = archive_entries(name)
    tmp = target.with_name(target.name + ".tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zout:
        for path in sorted(entries):
            info = zipfile.ZipInfo(path, date_time=(2026, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = (0o100755 if path.endswith(".so") else 0o100644) << 16
            zout.writestr(info, entries[path])
    tmp.replace(target)
    return target


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("names", nargs="*", help=f"FMUs to build (default: all of {', '.join(CATALOG)})")
    parser.add_argument("--out", type=Path, default=ROOT / "build" / "fmus", help="output folder")
    parser.add_argument("--list-sources", metavar="NAME", help="print the files FMU NAME bundles and exit")
    parser.add_argument("--list-names", action="store_true", help="print the names of every FMU and exit")
    parser.add_argument("--stamp", type=Path, metavar="FOLDER",
                        help="with --list-sources: also keep FOLDER/.NAME.sources (see source_stamp) and list it")
    args = parser.parse_args(argv)
    if args.list_names:
        print(" ".join(CATALOG))
        return 0
    if args.list_sources:
        files = [str(p.relative_to(ROOT)) for p in bundled_sources(args.list_sources)]
        if args.stamp:
            files.append(str(source_stamp(args.list_sources, args.stamp)))
        print(" ".join(files))
        return 0
    out = args.out.resolve()
    for name in args.names or list(CATALOG):
        if name not in CATALOG:
            parser.error(f"unknown FMU {name!r}; known: {', '.join(CATALOG)}")
        print(f"built {build(name, out)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
