"""The floor of a third-party master on our archives: trivial C FMUs in the same archive structure.

For each FMU of the closed loop, :func:`build_trivial_fmu` writes an FMU with the same name,
modelIdentifier and variables (names, value references, types, causalities, units, ranges:
the ``modelDescription.xml`` is generated from the component's signal table by the generator
our FMUs use, ``fmus/model_description.py``) whose binary is :file:`trivial_fmu.c`, compiled
with gcc against the FMI 2.0 headers fmpy ships: ``fmi2DoStep`` does nothing, ``fmi2Get*``/``Set*``
are C loops over buffers.  :func:`floor_archives` packs them with the same SSDs, connections and
parameter bindings as ``build/ssp`` (:func:`cosim.ssp.pack.pack`).  A master run on these
archives costs only the master: its scheduling, variable transfers and observers.
"""
from __future__ import annotations

import hashlib
import importlib.util
import shutil
import uuid
import zipfile
from pathlib import Path
from typing import Iterable, List

from ..cbuild import compile_shared
from ..model.catalog import INSTANCES, fmu_class

ROOT = Path(__file__).resolve().parents[3]
SOURCE = Path(__file__).resolve().parent / "trivial_fmu.c"
_TYPES = {"Real": 0, "Integer": 1, "Boolean": 2, "String": 3}


def _load(path: Path, name: str):
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _c_string(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def table_header(signals, guid: str) -> str:
    """``trivial_table.h``: the variable table of one FMU (value reference = position in ``signals``)."""
    n = len(signals)
    types = [_TYPES[s.type] for s in signals]
    reals = [repr(float(s.start)) if s.type == "Real" and s.causality != "output" else "0.0" for s in signals]
    ints = [str(int(s.start)) if s.type in ("Integer", "Boolean") and s.causality != "output" else "0"
            for s in signals]
    strings = [_c_string(str(s.start)) if s.type == "String" else '""' for s in signals]
    return (f"#define N_VARS {n}\n#define GUID \"{{{guid}}}\"\n"
            f"static const int VAR_TYPE[N_VARS] = {{{', '.join(map(str, types))}}};\n"
            f"static const double START_REAL[N_VARS] = {{{', '.join(reals)}}};\n"
            f"static const int START_INT[N_VARS] = {{{', '.join(ints)}}};\n"
            f"static const char *const START_STRING[N_VARS] = {{{', '.join(strings)}}};\n")


def _fmi_include() -> str:
    import fmpy

    return str(Path(fmpy.__file__).parent / "c-code")


def build_trivial_fmu(name: str, out_dir: Path) -> Path:
    """Build the trivial twin of FMU ``name`` (``HmiPlant``, ...) into ``out_dir/<name>.fmu``."""
    md_gen = _load(ROOT / "fmus" / "model_description.py", "_hmi_floor_model_description")
    script = _load(ROOT / "fmus" / f"{name}.py", f"_hmi_floor_script_{name}")
    signals = fmu_class(name).SIGNALS
    digest = hashlib.sha256(SOURCE.read_bytes() + repr([(s.name, s.type, s.causality) for s in signals]).encode())
    guid = str(uuid.uuid5(uuid.NAMESPACE_URL, f"hmi-sim/floor/{name}/{digest.hexdigest()}"))
    work = Path(out_dir) / f".{name}"
    shutil.rmtree(work, ignore_errors=True)
    (work / "binaries" / "linux64").mkdir(parents=True)
    (work / "trivial_table.h").write_text(table_header(signals, guid))
    so = work / "binaries" / "linux64" / f"{name}.so"
    compile_shared(SOURCE, so, includes=(_fmi_include(), work), what=f"the floor FMU {name}")
    md = md_gen.model_description(name, signals, guid, "Trivial twin of " + name + " (make bench, floor): "
                                  "same variables, no model.", script.STEP_SIZE, script.STOP_TIME,
                                  generation_tool="hmi-sim src/cosim/bench/floor.py")
    target = Path(out_dir) / f"{name}.fmu"
    with zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("modelDescription.xml", md)
        info = zipfile.ZipInfo(f"binaries/linux64/{name}.so", date_time=(2026, 1, 1, 0, 0, 0))
        info.compress_type = zipfile.ZIP_DEFLATED
        info.external_attr = 0o100755 << 16
        z.writestr(info, so.read_bytes())
    shutil.rmtree(work, ignore_errors=True)
    return target


def floor_archives(out_dir: Path, scenarios: Iterable[str]) -> List[Path]:
    """``out_dir/ssp/<scenario>.ssp``: our archives' SSDs and parameter sets with the trivial FMUs."""
    from ..ssp.pack import pack

    out_dir = Path(out_dir)
    fmu_dir = out_dir / "fmus"
    fmu_dir.mkdir(parents=True, exist_ok=True)
    for name in dict.fromkeys(INSTANCES.values()):
        build_trivial_fmu(name, fmu_dir)
    return pack(ROOT / "ssp", fmu_dir, out_dir / "ssp", names=list(scenarios))
