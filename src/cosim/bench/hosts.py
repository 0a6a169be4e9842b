"""``make bench``: libcosim and Ecos on our archives beside their floor (trivial C FMUs, same archives).

For S1 and S2 at a 1 ms step, side by side in one run (interleaved repeats, best of each):

* **whole run** through our driver (:func:`cosim.thirdparty.run_libcosim`, :func:`~cosim.thirdparty.run_ecos`):
  open the archive, load and initialise the FMUs, step, sample every output after each step,
  write our CSV;
* **stepping alone**: the host's own loop (libcosim ``simulate_until``, Ecos ``step(n)``) with no
  observer and no sampling, after initialisation;

each on our archive and on its floor (:mod:`.floor`: the same SSD, connections and parameter
sets, every FMU replaced by a trivial C twin with the same variables).  The floor's stepping is
the host's own cost per step; our archive's stepping minus the floor's is what our FMUs cost
inside that host; the whole run minus the stepping is the driver (sampling, CSV, opening,
loading).  Target (issue 17): the whole run at least 3x faster than real time (the first round
measured about 1x).
"""
from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path
from typing import Callable, Dict, List

#: whole run at least this many times faster than real time (issue 17: 3x the first round's ~1x)
RTF_TARGET = 3.0
HOSTS = ("libcosim", "Ecos")
#: what the table's columns are (bench.md)
DOC = ("Microseconds a 1 ms step, best of the repeats, side by side in one run. *whole*: our driver's whole run "
       "(open, load, initialise, step, sample every output after each step, write our CSV); *stepping*: the "
       "host's own loop alone (libcosim `simulate_until`, Ecos `step(n)`), no observer. *ours*: the archive of "
       "`build/ssp`; *floor*: the same SSD, connections and parameter sets with every FMU replaced by a trivial "
       "C twin with the same variables (`src/cosim/bench/floor.py`): its stepping is the host's own cost.\n")


def _whole(host: str, ssp: Path, horizon: float) -> Callable[[], None]:
    from .. import thirdparty

    fn = thirdparty.run_libcosim if host == "libcosim" else thirdparty.run_ecos

    def run():
        with tempfile.TemporaryDirectory() as tmp:
            fn(ssp, Path(tmp) / "r.csv", stop_time=horizon)
    return run


def _stepping(host: str, ssp: Path, horizon: float) -> Callable[[], float]:
    """The host's own stepping loop, no observer; returns the seconds it took."""
    n = int(round(horizon / 1e-3))

    def libcosim():
        from libcosimpy.CosimExecution import CosimExecution
        from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

        log_output_level(CosimLogLevel.WARNING)
        ex = CosimExecution.from_ssp_file(str(ssp))
        try:
            ex.step(1)  # initialisation and the first step outside the clock
            t = time.perf_counter()
            if not ex.simulate_until((n + 1) * 1_000_000):
                raise RuntimeError("libcosim simulate_until failed")
            return time.perf_counter() - t
        finally:
            del ex

    def ecos():
        from ..thirdparty.ecos import load_ecospy, simulation
        from ..thirdparty.layout import layout

        ecospy = load_ecospy()
        ecospy.EcosLib.set_log_level("warn")
        sets = layout(ssp).parameter_sets
        with simulation(ecospy, ssp, 1e-3) as sim:
            if not sim.init(0.0, sets[0] if sets else None):
                raise RuntimeError("Ecos init failed")
            sim.step(1)
            t = time.perf_counter()
            sim.step(n)
            dt = time.perf_counter() - t
            sim.terminate()
            return dt
    return libcosim if host == "libcosim" else ecos


def host_rows(ssp_dir: Path, horizon: float, repeat: int, scenarios=("s1_rope", "s2_virtual")) -> List[dict]:
    """Whole runs and stepping of libcosim and Ecos on our archives and on their floor."""
    from .floor import floor_archives

    steps = int(round(horizon / 1e-3))
    rows = []
    with tempfile.TemporaryDirectory(prefix="hmi_floor_") as tmp:
        floors = {p.stem: p for p in floor_archives(Path(tmp), scenarios)}
        for name in scenarios:
            archives = {"ours": (Path(ssp_dir) / f"{name}.ssp").resolve(), "floor": floors[name]}
            runs: Dict[tuple, Callable] = {}
            for host in HOSTS:
                for which, ssp in archives.items():
                    runs[(host, which, "whole")] = _whole(host, ssp, horizon)
                    runs[(host, which, "stepping")] = _stepping(host, ssp, horizon)
            best: Dict[tuple, float] = {}
            errors: Dict[tuple, str] = {}
            load = os.getloadavg()[0]
            for _ in range(repeat):
                for key, fn in runs.items():
                    if key in errors:
                        continue
                    try:
                        t = time.perf_counter()
                        inner = fn()
                        dt = inner if isinstance(inner, float) else time.perf_counter() - t
                        best[key] = min(best.get(key, dt), dt)
                    except Exception as err:  # a host missing here is reported, not fatal
                        errors[key] = f"{type(err).__name__}: {str(err).splitlines()[0][:160]}"
            load = max(load, os.getloadavg()[0])
            for host in HOSTS:
                row = {"scenario": name, "host": host, "max_load_1min": load, "cpus": os.cpu_count()}
                for which in archives:
                    for kind in ("whole", "stepping"):
                        key = (host, which, kind)
                        if key in best:
                            row[f"{which}_{kind}_us"] = best[key] / steps * 1e6
                        elif key in errors:
                            row["error"] = errors[key]
                if "ours_whole_us" in row:
                    row["real_time_factor"] = 1e6 * 1e-3 / row["ours_whole_us"]
                rows.append(row)
    return rows


def host_targets(rows: List[dict]) -> str:
    """Target lines: whole-run real-time factor >= 3, met or missed, and where a step's time goes."""
    lines = [f"\n### libcosim and Ecos targets (issue 17: whole run >= {RTF_TARGET:.0f}x real time)\n"]
    for r in rows:
        if "real_time_factor" not in r:
            lines.append(f"- {r['scenario']}, {r['host']}: not measured ({r.get('error', 'no result')})")
            continue
        rtf = r["real_time_factor"]
        mark = "met" if rtf >= RTF_TARGET else "MISSED"
        line = (f"- {r['scenario']}, {r['host']}: whole run {r['ours_whole_us']:.0f} us a step, "
                f"{rtf:.1f}x real time (target >= {RTF_TARGET:.0f}x: {mark})")
        if all(k in r for k in ("ours_stepping_us", "floor_stepping_us", "floor_whole_us")):
            line += (f"; where a step goes: the host's own stepping {r['floor_stepping_us']:.1f} us (floor), "
                     f"our five FMUs inside it {r['ours_stepping_us'] - r['floor_stepping_us']:.1f} us, "
                     f"the driver (sampling every output, CSV, opening and loading over this horizon) "
                     f"{r['ours_whole_us'] - r['ours_stepping_us']:.1f} us; "
                     f"floor whole run {r['floor_whole_us']:.0f} us a step "
                     f"({1e3 / r['floor_whole_us']:.1f}x real time)")
        if r.get("max_load_1min") is not None:
            line += (f"; measured under a 1-minute load of up to {r['max_load_1min']:.1f} on {r.get('cpus')} cores"
                     + (" (a shared machine: compare the rows' ratios, not their times)"
                        if r["max_load_1min"] > (r.get("cpus") or 1) else ""))
        lines.append(line)
    return "\n".join(lines) + "\n"


def host_table(rows: List[dict]) -> str:
    keys = ["scenario", "host", "ours_whole_us", "ours_stepping_us", "floor_whole_us", "floor_stepping_us",
            "real_time_factor", "error"]
    out = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    for r in rows:
        out.append("| " + " | ".join(f"{r[k]:.1f}" if isinstance(r.get(k), float) else str(r.get(k, ""))
                                      for k in keys) + " |")
    return "\n".join(out) + "\n"
