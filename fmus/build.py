"""Build the project's FMUs with pythonfmu and complete their modelDescription.xml.

Usage::

    python fmus/build.py [--out build/fmus] [NAME ...]

For each FMU of :data:`CATALOG` this

1. stages the ``src/`` packages the FMU bundles, the shared face and a
   ``requirements.txt`` (the packages the bundled code imports, pinned as in
   ``constraints.txt``);
2. runs pythonfmu's builder (the same code path as ``pythonfmu build``);
3. completes ``modelDescription.xml`` from the component's signal table:
   ``UnitDefinitions``, ``unit``/``min``/``max`` on every variable,
   ``ModelStructure`` with ``Outputs`` (no direct feed-through) and
   ``InitialUnknowns``, a deterministic GUID derived from the bundled sources;
4. adds ``documentation/index.html`` (the signal table) and
   ``documentation/externalDependencies.txt``;
5. makes the binary loadable by hosts that are not Python (libpython as a
   needed library, a helper that makes its symbols global, the exit fix):
   :func:`native_loader.make_native_loadable`, ``docs/native-hosts.md``.

pythonfmu writes none of the units, ranges or ``InitialUnknowns``; without
step 3 its FMUs fail ``fmpy validate``.
"""
from __future__ import annotations

import argparse
import hashlib
import html
import shutil
import sys
import sysconfig
import tempfile
import uuid
import zipfile
from pathlib import Path
from typing import List
from xml.etree import ElementTree as ET

ROOT = Path(__file__).resolve().parent.parent
SRC = ROOT / "src"
FMUS_DIR = ROOT / "fmus"
sys.path.insert(0, str(SRC))

from cosim.model.catalog import FMUS, fmu_class  # noqa: E402 (src/ is put on the path above)
from interface.signals import UNITS, Signal  # noqa: E402 (as above)
from native_loader import make_native_loadable  # noqa: E402 (as above)

#: the FMUs and what they bundle: src/cosim/model/catalog.py, the one component catalogue
CATALOG = FMUS

FMI_TYPES = ("Real", "Integer", "Boolean", "String")
component_class = fmu_class


def check_script(name: str) -> None:
    """Refuse to build when ``fmus/<name>.py`` does not wrap the catalogue's component class."""
    mod, cls = CATALOG[name].component.split(":")
    text = (FMUS_DIR / f"{name}.py").read_text()
    if f"from {mod} import {cls}" not in text or f"class {name}(" not in text:
        raise SystemExit(f"error: fmus/{name}.py must define class {name} wrapping {mod}.{cls} "
                         "(the component of src/cosim/model/catalog.py)")


def bundled_sources(name: str) -> List[Path]:
    """Every file whose change requires rebuilding FMU ``name``."""
    files = [FMUS_DIR / f"{name}.py", FMUS_DIR / "hmi_fmu_face.py", FMUS_DIR / "build.py", ROOT / "constraints.txt",
             SRC / "cosim" / "model" / "catalog.py",
             FMUS_DIR / "native_loader.py", FMUS_DIR / "native" / "pyglobal.c"]
    for pkg in CATALOG[name].packages:
        files += sorted(p for p in (SRC / pkg).rglob("*.py") if "__pycache__" not in p.parts)
    return files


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


def _fmt(v) -> str:
    return f"{float(v):.16g}"


def complete_model_description(xml: bytes, cls, guid: str, description: str) -> bytes:
    """Add units, ranges, ModelStructure and a deterministic GUID to pythonfmu's XML."""
    root = ET.fromstring(xml)
    root.set("guid", "{" + guid + "}")
    root.set("description", description)
    root.set("version", "0.1.0")
    root.set("generationDateAndTime", "2026-01-01T00:00:00Z")
    table = {s.name: s for s in cls.SIGNALS}
    used_units = []
    variables = root.find("ModelVariables")
    outputs = []
    for index, sv in enumerate(variables.findall("ScalarVariable"), start=1):
        s: Signal = table[sv.get("name")]
        typed = next(el for el in sv if el.tag in FMI_TYPES)
        if s.type == "Real":
            typed.set("unit", s.unit)
            if s.unit not in used_units:
                used_units.append(s.unit)
        if s.type in ("Real", "Integer"):
            fmt = _fmt if s.type == "Real" else (lambda v: str(int(v)))
            if s.min is not None:
                typed.set("min", fmt(s.min))
            if s.max is not None:
                typed.set("max", fmt(s.max))
        if s.causality == "output":
            outputs.append(index)
    # UnitDefinitions go right after CoSimulation (FMI 2.0 schema order).
    units = ET.Element("UnitDefinitions")
    for u in used_units:
        ue = ET.SubElement(units, "Unit", name=u)
        ET.SubElement(ue, "BaseUnit", {k: str(v) for k, v in UNITS[u].items()})
    cosim_at = list(root).index(root.find("CoSimulation"))
    root.insert(cosim_at + 1, units)
    structure = root.find("ModelStructure")
    for child in list(structure):
        structure.remove(child)
    if outputs:
        out_el = ET.SubElement(structure, "Outputs")
        for i in outputs:
            ET.SubElement(out_el, "Unknown", index=str(i), dependencies="")
        init_el = ET.SubElement(structure, "InitialUnknowns")
        for i in outputs:
            ET.SubElement(init_el, "Unknown", index=str(i))
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def build(name: str, out: Path) -> Path:
    """Build FMU ``name`` into folder ``out``; returns the FMU path."""
    from pythonfmu.builder import FmuBuilder

    spec = CATALOG[name]
    check_script(name)
    cls = component_class(name)
    digest = hashlib.sha256()
    for f in bundled_sources(name):
        digest.update(f.relative_to(ROOT).as_posix().encode() + b"\0" + f.read_bytes())
    guid = str(uuid.uuid5(uuid.NAMESPACE_URL, f"hmi-sim/{name}/{digest.hexdigest()}"))
    out.mkdir(parents=True, exist_ok=True)
    target = out / f"{name}.fmu"
    requirements = "\n".join(pinned(list(spec.requires))) + "\n"
    with tempfile.TemporaryDirectory(prefix=f"build_{name}_") as tmp:
        stage = Path(tmp) / "stage"
        stage.mkdir()
        files = [shutil.copy2(FMUS_DIR / "hmi_fmu_face.py", stage)]
        for pkg in spec.packages:
            shutil.copytree(SRC / pkg, stage / pkg, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
            files.append(stage / pkg)
        (stage / "requirements.txt").write_text(requirements)
        files.append(stage / "requirements.txt")
        doc = Path(tmp) / "documentation"
        doc.mkdir()
        (doc / "index.html").write_text(signal_table_html(name, cls))
        (doc / "externalDependencies.txt").write_text(
            "This FMU runs Python code through pythonfmu 0.7.0. The importing process must be able to load\n"
            f"libpython{sys.version_info.major}.{sys.version_info.minor} (CPython "
            f"{sys.version_info.major}.{sys.version_info.minor}, 64-bit Linux) and import these packages:\n"
            + requirements)
        script = Path(tmp) / f"{name}.py"
        shutil.copy2(FMUS_DIR / f"{name}.py", script)
        raw = Path(tmp) / "raw"
        built = FmuBuilder.build_FMU(script, dest=raw, project_files=files, documentation_folder=doc)
        sys.modules.pop(name, None)
        tmp_fmu = Path(tmp) / f"{name}.fmu"
        with zipfile.ZipFile(built) as zin, zipfile.ZipFile(tmp_fmu, "w", zipfile.ZIP_DEFLATED) as zout:
            for item in sorted(zin.infolist(), key=lambda i: i.filename):
                data = zin.read(item.filename)
                if item.filename == "modelDescription.xml":
                    data = complete_model_description(data, cls, guid, script_doc(FMUS_DIR / f"{name}.py"))
                info = zipfile.ZipInfo(item.filename, date_time=(2026, 1, 1, 0, 0, 0))
                info.compress_type = zipfile.ZIP_DEFLATED
                info.external_attr = item.external_attr
                zout.writestr(info, data)
        if sysconfig.get_config_var("Py_ENABLE_SHARED"):
            make_native_loadable(tmp_fmu)  # loadable by non-Python hosts: docs/native-hosts.md
        else:
            print(f"warning: {name}: this Python has no shared libpython; the FMU loads in Python hosts "
                  "only (docs/native-hosts.md)", file=sys.stderr)
        shutil.move(tmp_fmu, target)
    return target


def script_doc(script: Path) -> str:
    """The docstring of the FMU class (its one-line description)."""
    text = script.read_text()
    marker = '    """'
    start = text.index(marker, text.index("class ")) + len(marker)
    return text[start:text.index('"""', start)].strip()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("names", nargs="*", help=f"FMUs to build (default: all of {', '.join(CATALOG)})")
    parser.add_argument("--out", type=Path, default=ROOT / "build" / "fmus", help="output folder")
    parser.add_argument("--list-sources", metavar="NAME", help="print the files FMU NAME bundles and exit")
    parser.add_argument("--list-names", action="store_true", help="print the names of every FMU and exit")
    args = parser.parse_args(argv)
    if args.list_names:
        print(" ".join(CATALOG))
        return 0
    if args.list_sources:
        print(" ".join(str(p.relative_to(ROOT)) for p in bundled_sources(args.list_sources)))
        return 0
    out = args.out.resolve()
    for name in args.names or list(CATALOG):
        if name not in CATALOG:
            parser.error(f"unknown FMU {name!r}; known: {', '.join(CATALOG)}")
        print(f"built {build(name, out)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
