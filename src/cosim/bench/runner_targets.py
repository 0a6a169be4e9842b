"""``make bench``: the runner's rows of issue 17 (recording formats, cost per step against the direct
runner, recording cost alone, memory flat in run length), each with its target and whether it is met.

The closed-loop rows come from :func:`cosim.bench.closed_loop.closed_loop`; this module adds

* :func:`recording_cost`: microseconds a step that recording every output costs on its own
  (a recorder fed rows of the width of a full run, written to disk, including ``close``),
  CSV and Parquet;
* :func:`memory_growth`: the peak RSS of ``cosim run`` processes of two lengths (the metrics
  are computed as the run goes, so the peak must not grow with the run);
* :func:`targets`: the target lines, and where a target is missed, where the time goes.
"""
from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Dict, List

#: Issue 17's targets.
RTF_TARGET, RTF_STRETCH = 15.0, 25.0
COST_RATIO_TARGET = 1.3
RECORD_US_TARGET = 5.0
MEMORY_GROWTH_TARGET = 1.15   # peak RSS of a run 4x as long / of the short one
STUDY_RATIO_TARGET = 1.8      # runs per minute with 2 workers / with 1


def recording_cost(ssp_dir: Path, rows: int = 20000) -> List[dict]:
    """Cost a step of recording every output, in a run: S1 through the FMUs for ``rows`` steps, per format.

    Only the recorder's calls are timed, inside the run, so the rows and their pace are a run's:
    ``us_per_step`` with the master's C loop (a block of rows per ``write_rows`` call: copied into the
    hand-over buffer, handed to the writer process every row group / flush), ``us_per_step_rows``
    with the Python loop (one ``write`` a step); ``us_per_step_with_writer`` adds the C-loop run's
    ``close`` (the writer's remaining work: its last row group and the footer), which shows whether
    the writer keeps up.  The formatting (CSV) and column building (Parquet) run in the writer
    process on the other core.
    """
    import os

    from ..engine import master
    from ..engine.recording import recorder
    from ..ssp.read import open_ssp

    out = []
    for fmt in ("csv", "parquet"):
        spent = {}
        for loop, method in (("c", "write_rows"), ("python", "write")):
            with tempfile.TemporaryDirectory() as tmp:
                desc = open_ssp(ssp_dir / "s1_rope.ssp", tmp)
                units = master.build_units(desc, "fmu", Path(tmp))
                m = master.Master(units, desc.connections)
                rec = recorder(Path(tmp) / f"r.{fmt}", fmt, m.columns, m.column_units, m.boolean_columns,
                               m.integer_columns)
                acc = [0.0]
                call = getattr(rec, method)

                def timed(*args, _call=call, _acc=acc, _clock=time.perf_counter):
                    t = _clock()
                    _call(*args)
                    _acc[0] += _clock() - t
                setattr(rec, method, timed)
                os.environ["COSIM_MASTER"] = "python" if loop == "python" else ""
                try:
                    m.run(0.0, rows * 1e-3, 1e-3, rec)
                    t = time.perf_counter()
                    rec.close()
                    closing = time.perf_counter() - t
                finally:
                    del os.environ["COSIM_MASTER"]
                    m.terminate()
                spent[loop] = acc[0]
                if loop == "c":
                    spent["close"] = closing
                    size = (Path(tmp) / f"r.{fmt}").stat().st_size
        out.append({"format": fmt, "columns": len(m.columns) + 1, "rows": rows,
                    "us_per_step": spent["c"] / rows * 1e6, "us_per_step_rows": spent["python"] / rows * 1e6,
                    "us_per_step_with_writer": (spent["c"] + spent["close"]) / rows * 1e6,
                    "bytes_per_row": size / rows})
    return out


def whole_runs(ssp_dir: Path, scenarios, repeat: int = 3, stop=None) -> List[dict]:
    """Whole runs as ``cosim run`` makes them (:func:`cosim.engine.master.simulate`: open, instantiate,
    step, record every output, metrics as the run goes) to the scenario's stop time (or ``stop``).

    Per scenario: the C loop with Parquet and with CSV, and the Python loop with Parquet, interleaved
    ``repeat`` times; the best wall time of each, with that run's seconds before its first step and after
    its last (:attr:`cosim.engine.master.RunResult.timing`: the setup a run pays besides stepping).
    """
    import os

    from ..engine import master

    cases = [("c", "parquet"), ("python", "parquet"), ("c", "csv")]
    out = []
    for name in scenarios:
        best: Dict[tuple, float] = {}
        steps = {}
        setup: Dict[tuple, dict] = {}
        for _ in range(repeat):
            for loop, fmt in cases:
                with tempfile.TemporaryDirectory() as tmp:
                    os.environ["COSIM_MASTER"] = "python" if loop == "python" else ""
                    try:
                        t = time.perf_counter()
                        res = master.simulate(ssp_dir / f"{name}.ssp", Path(tmp) / f"r.{fmt}", fmt=fmt,
                                              stop_time=stop, metrics={}, workdir=tmp)
                        wall = time.perf_counter() - t
                    finally:
                        del os.environ["COSIM_MASTER"]
                if wall < best.get((loop, fmt), float("inf")):
                    best[loop, fmt] = wall
                    setup[loop, fmt] = res.timing or {}
                steps[loop, fmt] = (res.steps, res.stop_time, res.loop)
        for (loop, fmt), wall in best.items():
            n, t_end, ran = steps[loop, fmt]
            out.append({"scenario": name, "loop": ran, "format": fmt, "stop_s": t_end, "steps": n,
                        "wall_s_min": wall, "us_per_step": wall / n * 1e6, "real_time_factor_best": t_end / wall,
                        "before_first_step_s": setup[loop, fmt].get("before_first_step_s", float("nan")),
                        "after_last_step_s": setup[loop, fmt].get("after_last_step_s", float("nan"))})
    return out


def c_loop_profile(ssp_dir: Path, horizon: float, scenarios, repeat: int = 3) -> List[dict]:
    """Where a step of the C master loop goes, per unit: set inputs, fmi2DoStep, get outputs (timed in C).

    Jacobi, 1 ms, no recording; the best of ``repeat`` runs by total.  The row ``(master)`` is the
    stepping time outside those calls: the loop itself, its timing, and the Python between blocks.
    """
    import os

    from ..engine import master
    from ..ssp.read import open_ssp

    out = []
    for name in scenarios:
        best = None
        for _ in range(repeat):
            with tempfile.TemporaryDirectory() as tmp:
                desc = open_ssp(ssp_dir / f"{name}.ssp", tmp)
                units = master.build_units(desc, "fmu", Path(tmp))
                m = master.Master(units, desc.connections, "jacobi")
                os.environ["COSIM_MASTER_PROFILE"] = "1"
                try:
                    t = time.perf_counter()
                    n = m.run(0.0, horizon, 1e-3, None)
                    total = time.perf_counter() - t
                finally:
                    del os.environ["COSIM_MASTER_PROFILE"]
                    m.terminate()
                if getattr(m, "cloop", None) is None or m.cloop.prof is None:
                    return [{"scenario": name, "unit": "(the C loop did not run)", "note": m.loop_fallback}]
                if best is None or total < best[0]:
                    best = (total, n, m.names, m.cloop.prof.reshape(-1, 3).copy())
        total, n, names, prof = best
        us = prof / n * 1e6
        for unit, (s_, st, g) in zip(names, us):
            out.append({"scenario": name, "unit": unit, "set_inputs_us": s_, "doStep_us": st, "get_outputs_us": g})
        out.append({"scenario": name, "unit": "(master)", "set_inputs_us": 0.0, "doStep_us": 0.0,
                    "get_outputs_us": 0.0, "outside_calls_us": total / n * 1e6 - us.sum(),
                    "step_total_us": total / n * 1e6})
    return out


def _peak_rss(ssp: Path, stop: float, backend: str, fmt: str) -> float:
    """Max RSS (MiB) of one ``cosim run`` child process (its own rusage, from ``wait4``)."""
    import os

    with tempfile.TemporaryDirectory() as tmp:
        p = subprocess.Popen([sys.executable, "-m", "cosim", "run", str(ssp), "--out", tmp, "--stop-time",
                              str(stop), "--no-progress", "--backend", backend, "--format", fmt],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        _, status, usage = os.wait4(p.pid, 0)
        p.returncode = os.waitstatus_to_exitcode(status)
        if p.returncode != 0:
            raise RuntimeError(f"cosim run exited with {p.returncode}")
    return usage.ru_maxrss / 1024.0


def memory_growth(ssp_dir: Path, horizon: float, backend: str = "direct") -> dict:
    """Peak RSS of S1 runs of ``horizon`` and ``4 horizon`` simulated seconds (Parquet, metrics as it goes)."""
    ssp = ssp_dir / "s1_rope.ssp"
    short = _peak_rss(ssp, horizon, backend, "parquet")
    long = _peak_rss(ssp, 4 * horizon, backend, "parquet")
    return {"backend": backend, "short_s": horizon, "long_s": 4 * horizon, "short_MiB": short, "long_MiB": long,
            "growth": long / short}


def _mark(ok: bool) -> str:
    return "met" if ok else "MISSED"


def _fmu_costs(fmi_calls) -> str:
    """The FMUs' share of a step from :func:`cosim.bench.fmi_calls.per_fmu_calls` (timed in C)."""
    rows = [c for c in fmi_calls or [] if c.get("doStep_us", -1) > 0]
    if not rows:
        return ""
    step = sum(c["doStep_us"] for c in rows)
    own = sum(c["component_step_us"] for c in rows)
    return (f" (of which the five fmi2DoStep calls, timed in C: {step:.0f} us, the components' own do_step "
            f"{own:.0f} us of it, entering Python and the faces {step - own:.0f} us)")


def targets(closed: List[dict], recording: List[dict], memory: dict, scenarios, fmi_calls=None,
            whole: List[dict] = ()) -> str:
    """Markdown lines: each runner target of issue 17, the measured value, met or missed, and why."""
    lines = ["\n### Runner targets (issue 17)\n",
             "Ours runs the master's C loop (cosim.engine.cloop: one ctypes call per block of steps); "
             "\"Python loop\" rows run the reference loop it replaces, in the same run.\n"]
    rec = {r["format"]: r for r in recording}
    for w in [w for w in whole or [] if w["loop"] == "c" and w["format"] == "parquet"]:
        rtf = w["real_time_factor_best"]
        same = {(x["loop"], x["format"]): x for x in whole if x["scenario"] == w["scenario"]}
        csv, py = same.get(("c", "csv")), same.get(("python", "parquet"))
        lines.append(f"- {w['scenario']}: whole run to {w['stop_s']:g} s (as `cosim run --format parquet`: open, "
                     f"instantiate, step, every output in Parquet, metrics as it goes): {rtf:.1f}x real time "
                     f"(target >= {RTF_TARGET:.0f}x: {_mark(rtf >= RTF_TARGET)}; stretch {RTF_STRETCH:.0f}x: "
                     f"{_mark(rtf >= RTF_STRETCH)})"
                     + (f"; with CSV {csv['real_time_factor_best']:.1f}x" if csv else "")
                     + (f"; the Python loop {py['real_time_factor_best']:.1f}x" if py else ""))
        if "before_first_step_s" in w:
            before, after = w["before_first_step_s"], w["after_last_step_s"]
            lines.append(f"  setup of that run, outside the stepping: {before + after:.2f} s of its "
                         f"{w['wall_s_min']:.2f} s "
                         f"({before:.2f} s before the first step: open, extract, check, instantiate, writer start; "
                         f"{after:.2f} s after the last: the writer's last rows and footer, terminate, clean up)")
    for name in scenarios:
        r: Dict[str, dict] = {x["runner"]: x for x in closed if x["scenario"] == name and "error" not in x}
        pq, csv = r.get("ours, Jacobi (FMUs), Parquet"), r.get("ours, Jacobi (FMUs)")
        norec, dnorec = r.get("ours, Jacobi, no recording"), r.get("direct, no recording")
        pypq, pynorec = r.get("ours, Python loop, Parquet"), r.get("ours, Python loop, no recording")
        if pq:
            rtf = pq["real_time_factor_best"]
            with_csv = f"; with CSV {csv['real_time_factor_best']:.1f}x" if csv else ""
            lines.append(f"- {name}: our runner through the FMUs over the bench's short horizon, every output in "
                         f"Parquet: {rtf:.1f}x real time{with_csv} (for comparison only: the set-up weighs several "
                         "times more than in the scenario's whole run, which the target above is about)")
        if norec and dnorec:
            ratio = norec["stepping_us_per_step_min"] / dnorec["stepping_us_per_step_min"]
            lines.append(f"- {name}: cost per step, ours through the FMUs / direct, no recording: {ratio:.2f} "
                         f"(target <= {COST_RATIO_TARGET}: {_mark(ratio <= COST_RATIO_TARGET)})")
        if pq and pypq:
            lines.append(f"- {name}: C master loop against the Python loop, same FMUs, whole run with Parquet: "
                         f"{pq['real_time_factor_best']:.1f}x against {pypq['real_time_factor_best']:.1f}x real time "
                         f"({pypq['us_per_step_min'] / pq['us_per_step_min']:.2f}x faster)"
                         + (f"; stepping alone, no recording: {norec['stepping_us_per_step_min']:.0f} against "
                            f"{pynorec['stepping_us_per_step_min']:.0f} us a step" if norec and pynorec else ""))
        if pq and norec:
            whole = pq["us_per_step_min"]
            stepping = norec["stepping_us_per_step_min"]
            lines.append(f"  where a step's {whole:.0f} us go (whole run, Parquet): stepping through the FMUs "
                         f"{stepping:.0f} us{_fmu_costs(fmi_calls)}, the rest of it the C loop's get/set calls; "
                         f"recording {pq['stepping_us_per_step_min'] - stepping:.0f} us (master and writer process "
                         "share the 2 cores); opening, extracting and instantiating "
                         f"{whole - pq['stepping_us_per_step_min']:.0f} us (spread over the steps of this horizon)"
                         + (f"; the direct runner steps the same components in {dnorec['stepping_us_per_step_min']:.0f}"
                            " us (its loop is the Python one)" if dnorec else ""))
    if "parquet" in rec:
        us = rec["parquet"]["us_per_step"]
        lines.append(f"- recording every output ({rec['parquet']['columns']} columns) in Parquet: {us:.2f} us a step "
                     f"in the master (target < {RECORD_US_TARGET:.0f} us: {_mark(us < RECORD_US_TARGET)}; blocks of "
                     f"rows from the C loop, {rec['parquet'].get('us_per_step_rows', float('nan')):.2f} us row by "
                     "row as the Python loop hands them), "
                     f"{rec['parquet']['us_per_step_with_writer']:.2f} us until the writer process is done; CSV "
                     f"{rec['csv']['us_per_step']:.2f} us in the master, "
                     f"{rec['csv']['us_per_step_with_writer']:.2f} us with its writer "
                     "(the shortest round-trip text of every double)")
    if memory:
        g = memory["growth"]
        lines.append(f"- memory flat in run length: peak RSS {memory['short_MiB']:.0f} MiB over "
                     f"{memory['short_s']:g} s, "
                     f"{memory['long_MiB']:.0f} MiB over {memory['long_s']:g} s, ratio {g:.2f} (target <= "
                     f"{MEMORY_GROWTH_TARGET}: {_mark(g <= MEMORY_GROWTH_TARGET)}); the 1-hour run under 500 MiB "
                     "is `make slow`")
    return "\n".join(lines) + "\n"

