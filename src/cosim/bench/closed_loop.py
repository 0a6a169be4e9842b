"""``make bench``: speed of the closed loop in every simulator we have, measured side by side in one run.

Writes ``bench.md`` (tables) and ``bench.json`` into the output folder:

* the full closed loop at a 1 ms communication step, S1 and S2: microseconds
  per macro step and the real-time factor, in our fmpy-based runner (Jacobi,
  Gauss-Seidel), the direct in-process runner (the floor of any FMI master),
  fmpy's own ``simulate_ssp`` (given the parameter set explicitly, since it
  ignores bindings), libcosim and Ecos on the same ``.ssp`` where available;
  each repeated, min and median reported, ratios to our Jacobi runner;
* per FMU: instantiation (+ initialisation), ``doStep``, one ``getReal`` of
  all outputs, one ``setReal`` of all inputs (through our runner's ctypes calls),
  and the FMI calls timed in C beside the component's own step
  (:mod:`.fmi_calls`, with the targets of issue 17);
* peak memory (max RSS) of a whole ``python -m cosim run`` process;
* a profile of our runner: the share of time in ctypes/FMI transport, the
  FMU faces, the components' Python code, pymunk, and the master.

No number here is asserted by the tests; they only check that the benchmark
runs on a short horizon and writes every row.
"""
from __future__ import annotations

import contextlib
import cProfile
import json
import os
import platform
import pstats
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Callable, Dict, List

from ..engine import master
from ..ssp.read import open_ssp
from .components import time_do_step
from .fmi_calls import per_fmu_calls

SCENARIOS = ("s1_rope", "s2_virtual")


def _time(fn: Callable[[], object], repeat: int):
    """Wall times of ``repeat`` calls, and the stepping times the calls return (if they do)."""
    out, inner = [], []
    for _ in range(repeat):
        t = time.perf_counter()
        r = fn()
        out.append(time.perf_counter() - t)
        if isinstance(r, float):
            inner.append(r)
    return out, inner


def _ours(ssp: Path, backend: str, algorithm: str, horizon: float, record: bool = True,
          fmt: str = "csv", loop: str = "c") -> Callable[[], float]:
    """A whole run of our master; returns the time spent stepping (without opening and instantiating).

    ``loop="python"`` forces the master's Python loop (the reference) instead of its C loop
    (:mod:`cosim.engine.cloop`; the direct runner always runs the Python loop).
    """
    from ..engine.recording import recorder

    def run():
        with tempfile.TemporaryDirectory() as tmp, _master_loop(loop):
            desc = open_ssp(ssp, tmp)
            units = master.build_units(desc, backend, Path(tmp))
            m = master.Master(units, desc.connections, algorithm)
            rec = recorder(Path(tmp) / f"r.{fmt}", fmt, m.columns, m.column_units, m.boolean_columns,
                           m.integer_columns) if record else None
            try:
                t = time.perf_counter()
                m.run(0.0, horizon, 1e-3, rec)
                return time.perf_counter() - t
            finally:
                if rec:
                    rec.close()
                m.terminate()
    return run


@contextlib.contextmanager
def _master_loop(loop: str):
    """``COSIM_MASTER=python`` inside the block when ``loop == "python"``."""
    old = os.environ.get("COSIM_MASTER")
    os.environ["COSIM_MASTER"] = "python" if loop == "python" else ""
    try:
        yield
    finally:
        if old is None:
            del os.environ["COSIM_MASTER"]
        else:
            os.environ["COSIM_MASTER"] = old


def fmpy_parameter_set(ssp: Path):
    """The archive's bound parameters as an fmpy ``ParameterSet`` (fmpy's ``simulate_ssp`` ignores bindings)."""
    from fmpy.ssp.ssd import Parameter, ParameterSet

    with tempfile.TemporaryDirectory() as tmp:
        desc = open_ssp(ssp, tmp)
    pset = ParameterSet(name=ssp.stem)
    for comp in desc.components.values():
        for name, value in comp.parameters.items():
            p = Parameter(name=f"{comp.name}.{name}")
            p.value = value
            pset.parameters.append(p)
    return pset


def _fmpy_simulate_ssp(ssp: Path, horizon: float) -> Callable[[], None]:
    from fmpy.ssp.simulation import simulate_ssp

    pset = fmpy_parameter_set(ssp)

    def run():
        simulate_ssp(str(ssp), stop_time=horizon, step_size=1e-3, parameter_set=pset)
    return run


def _peers(ssp: Path, horizon: float) -> Dict[str, Callable[[], None]]:
    peers = {"fmpy simulate_ssp": _fmpy_simulate_ssp(ssp, horizon)}
    try:
        from .. import thirdparty
    except ImportError:
        return peers
    for label, fn in (("libcosim", getattr(thirdparty, "run_libcosim", None)),
                      ("Ecos", getattr(thirdparty, "run_ecos", None))):
        if fn is not None:
            peers[label] = (lambda fn=fn: _in_tmp(lambda tmp: fn(ssp, Path(tmp) / "r.csv", stop_time=horizon)))
    return peers


def _in_tmp(fn):
    with tempfile.TemporaryDirectory() as tmp:
        fn(tmp)


def closed_loop(ssp_dir: Path, horizon: float, repeat: int) -> List[dict]:
    """Every runner on every scenario, interleaved so machine noise hits all alike."""
    rows = []
    for name in SCENARIOS:
        ssp = ssp_dir / f"{name}.ssp"
        runners = {
            "ours, Jacobi (FMUs)": _ours(ssp, "fmu", "jacobi", horizon),
            "ours, Jacobi (FMUs), Parquet": _ours(ssp, "fmu", "jacobi", horizon, fmt="parquet"),
            "ours, Gauss-Seidel (FMUs)": _ours(ssp, "fmu", "gauss-seidel", horizon),
            "ours, Jacobi, no recording": _ours(ssp, "fmu", "jacobi", horizon, record=False),
            "ours, Python loop, Parquet": _ours(ssp, "fmu", "jacobi", horizon, fmt="parquet", loop="python"),
            "ours, Python loop, no recording": _ours(ssp, "fmu", "jacobi", horizon, record=False, loop="python"),
            "direct (no FMI)": _ours(ssp, "direct", "jacobi", horizon),
            "direct, no recording": _ours(ssp, "direct", "jacobi", horizon, record=False),
        }
        runners.update(_peers(ssp, horizon))
        times: Dict[str, List[float]] = {k: [] for k in runners}
        stepping: Dict[str, List[float]] = {k: [] for k in runners}
        errors: Dict[str, str] = {}
        for _ in range(repeat):
            for label, fn in runners.items():
                if label in errors:
                    continue
                try:
                    whole, inner = _time(fn, 1)
                    times[label] += whole
                    stepping[label] += inner
                except Exception as err:  # a peer that cannot run this system is reported, not fatal
                    errors[label] = f"{type(err).__name__}: {str(err).splitlines()[0][:160]}"
        steps = int(round(horizon / 1e-3))
        base = min(times["ours, Jacobi (FMUs)"])
        for label in runners:
            if label in errors:
                rows.append({"scenario": name, "runner": label, "error": errors[label]})
                continue
            t = times[label]
            row = {"scenario": name, "runner": label, "repeats": len(t),
                   "us_per_step_min": min(t) / steps * 1e6,
                   "us_per_step_median": statistics.median(t) / steps * 1e6,
                   "real_time_factor_best": horizon / min(t),
                   "ratio_to_ours_jacobi": min(t) / base}
            if stepping[label]:
                row["stepping_us_per_step_min"] = min(stepping[label]) / steps * 1e6
                row["stepping_real_time_factor"] = horizon / min(stepping[label])
            rows.append(row)
    return rows


def arm_models(ssp_dir: Path, horizon: float, repeat: int) -> List[dict]:
    """The plant's step with the lumped arm and with the linkage (issue 13), in the S1 closed loop.

    The direct runner, no recording; the Plant's ``do_step`` is timed inside the
    loop, so both models see the same closed-loop inputs.  The linkage is the
    default arm model only if its step costs at most twice the lumped model's.
    """
    ssp = ssp_dir / "s1_rope.ssp"
    best = {}
    for _ in range(repeat):
        for model, label in ((0, "lumped"), (1, "linkage")):
            with tempfile.TemporaryDirectory() as tmp:
                desc = open_ssp(ssp, tmp)
                desc.components["Plant"].parameters["arm_model"] = model
                units = master.build_units(desc, "direct", Path(tmp))
                spent = time_do_step(units["Plant"].model)
                m = master.Master(units, desc.connections, "jacobi")
                try:
                    m.run(0.0, horizon, 1e-3, None)
                finally:
                    m.terminate()
                us = spent[0] / round(horizon / 1e-3) * 1e6
                best[label] = min(best.get(label, us), us)
    return [{"arm_model": label, "plant_step_us_min": us, "ratio_to_lumped": us / best["lumped"]}
            for label, us in best.items()]


def _goals(rows: List[dict]) -> str:
    """The targets of issue 8, checked against this run's numbers, and where the time goes."""
    lines = ["\n### Targets\n"]
    for name in SCENARIOS:
        r = {x["runner"]: x for x in rows if x["scenario"] == name and "error" not in x}
        ours, direct = r.get("ours, Jacobi (FMUs)"), r.get("direct (no FMI)")
        if not ours or not direct:
            continue
        rtf = ours["stepping_real_time_factor"]
        lines.append(f"- {name}: closed loop at 1 kHz through the FMUs {rtf:.1f}x faster than real time "
                     f"(stepping; target 25x: {'met' if rtf >= 25 else 'missed'}); "
                     f"ours / direct = {ours['us_per_step_min'] / direct['us_per_step_min']:.2f} (target <= 3)"
                     + "".join(f"; {peer} / ours = {r[peer]['us_per_step_min'] / ours['us_per_step_min']:.2f}"
                               " (target >= 3)" for peer in ("libcosim",) if peer in r))
        norec = r.get("ours, Jacobi, no recording")
        dnorec = r.get("direct, no recording")
        if norec and dnorec:
            lines.append(f"  where a step's {ours['stepping_us_per_step_min']:.0f} us go: stepping through the FMUs "
                         f"with the C master loop {norec['stepping_us_per_step_min']:.0f} us (no recording; the "
                         f"direct runner, the components under the Python loop, "
                         f"{dnorec['stepping_us_per_step_min']:.0f} us), CSV recording "
                         f"{ours['stepping_us_per_step_min'] - norec['stepping_us_per_step_min']:.0f} us (the "
                         "writer process formatting on the shared cores).")
    return "\n".join(lines) + "\n"


def per_fmu(ssp_dir: Path, n: int = 2000) -> List[dict]:
    """Cost of instantiation, doStep, one getReal of all outputs and one setReal of all inputs, per FMU."""
    from ..engine.units import FMUUnit

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        desc = open_ssp(ssp_dir / "s1_rope.ssp", tmp)
        for name, comp in desc.components.items():
            t = time.perf_counter()
            u = FMUUnit(name, comp.fmu, comp.parameters, Path(tmp) / "bench", 0.0, 10.0)
            t_inst = time.perf_counter() - t
            reals = [k for k, (_, ty) in enumerate(u.input_names) if ty == "Real"]
            u.bind_inputs(reals)
            # the inputs' start values: inside every declared range (0 is not, e.g. the arm's inertia)
            starts = {v.name: v.start for v in u.md.modelVariables}
            values = [float(starts.get(u.input_names[k][0]) or 0.0) for k in reals]
            out = u.outputs()
            t = time.perf_counter()
            for _ in range(n):
                out = u.outputs()
            t_get = (time.perf_counter() - t) / n
            t = time.perf_counter()
            for _ in range(n):
                u.set_inputs(values)
            t_set = (time.perf_counter() - t) / n
            t = time.perf_counter()
            for k in range(n):
                u.step(k * 1e-3, 1e-3)
            t_step = (time.perf_counter() - t) / n
            u.terminate()
            rows.append({"fmu": name, "instantiate_ms": t_inst * 1e3, "doStep_us": t_step * 1e6,
                         "get_outputs_us": t_get * 1e6, "outputs": len(out),
                         "set_real_inputs_us": t_set * 1e6, "real_inputs": len(reals)})
    return rows


def peak_memory(ssp_dir: Path, horizon: float) -> dict:
    """Max RSS of a whole ``python -m cosim run`` process (a child, measured by the kernel)."""
    with tempfile.TemporaryDirectory() as tmp:
        before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
        proc = subprocess.run([sys.executable, "-m", "cosim", "run", str(ssp_dir / "s1_rope.ssp"), "--out", tmp,
                               "--stop-time", str(horizon), "--no-progress"], capture_output=True, text=True)
        after = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    return {"run": f"s1_rope, {horizon} s, FMUs", "max_rss_MiB": max(after, before) / 1024.0,
            "exit_code": proc.returncode}


def profile(ssp_dir: Path, horizon: float) -> dict:
    """Where our runner's time goes, by category (cProfile self time)."""
    run = _ours(ssp_dir / "s1_rope.ssp", "fmu", "jacobi", horizon)
    prof = cProfile.Profile()
    prof.enable()
    run()
    prof.disable()
    stats = pstats.Stats(prof).stats
    cats = {"pymunk (physics)": 0.0, "components (plain Python physics/control)": 0.0,
            "FMU faces (hmi_fmu_face)": 0.0, "ctypes/FMI transport (C layer, calls)": 0.0,
            "master + CSV recording": 0.0, "numpy/scipy": 0.0, "other": 0.0}
    for (file, _, func), (_, _, tottime, _, _) in stats.items():
        if "pymunk" in file:
            key = "pymunk (physics)"
        elif "hmi_fmu_face" in file:
            key = "FMU faces (hmi_fmu_face)"
        elif any(p in file for p in ("/plant/", "/controller/", "/user_model/", "/environment/", "/interface/")):
            key = "components (plain Python physics/control)"
        elif "/cosim/" in file:
            key = "master + CSV recording"
        elif "numpy" in file or "scipy" in file:
            key = "numpy/scipy"
        elif file == "~" and ("CFuncPtr" in func or "ctypes" in func or "built-in method" not in func):
            key = "ctypes/FMI transport (C layer, calls)"
        else:
            key = "other"
        cats[key] += tottime
    total = sum(cats.values()) or 1.0
    return {k: {"seconds": v, "share": v / total} for k, v in cats.items()}


def _table(rows: List[dict], keys: List[str]) -> str:
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    for r in rows:
        cells = []
        for k in keys:
            v = r.get(k, "")
            cells.append(f"{v:.2f}" if isinstance(v, float) else str(v))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def run_all(ssp_dir: Path, out: Path, horizon: float = 5.0, repeat: int = 3) -> dict:
    """Run every benchmark and write ``bench.md`` and ``bench.json``."""
    out.mkdir(parents=True, exist_ok=True)
    result = {"machine": {"python": sys.version.split()[0], "platform": platform.platform(),
                          "cpus": __import__("os").cpu_count()},
              "horizon_s": horizon, "repeat": repeat, "step_size_s": 1e-3}
    result["closed_loop"] = closed_loop(ssp_dir, horizon, repeat)
    result["arm_models"] = arm_models(ssp_dir, horizon, repeat)
    result["per_fmu"] = per_fmu(ssp_dir)
    result["fmi_calls"] = per_fmu_calls(ssp_dir / "s1_rope.ssp")
    result["memory"] = peak_memory(ssp_dir, horizon)
    result["profile"] = profile(ssp_dir, min(horizon, 2.0))
    from .prepositioner import corner_rows, per_method, per_walk
    result["prepositioner"] = per_method(horizon, repeat=repeat)
    # standing at the corner: the first second untimed (the replay's jump to the corner settles)
    corner = corner_rows(1000 + max(200, int(horizon * 400)))
    result["prepositioner_corner"] = per_method(horizon, repeat=repeat, rows=corner,
                                                methods=("rope", "constrained"), warmup=1000)
    result["prepositioner_walks"] = per_walk(horizon=4.0 * horizon, repeat=repeat)

    from . import runner_targets

    result["recording"] = runner_targets.recording_cost(ssp_dir, rows=max(2000, int(horizon * 4000)))
    result["memory_growth"] = runner_targets.memory_growth(ssp_dir, max(0.5, horizon / 2))
    result["c_loop_profile"] = runner_targets.c_loop_profile(ssp_dir, horizon, SCENARIOS, repeat)
    # whole runs to the scenarios' own stop times (32 s, 16 s); a short bench (the tests) runs its horizon
    result["whole_runs"] = runner_targets.whole_runs(ssp_dir, SCENARIOS, repeat, None if horizon >= 1.0 else horizon)
    from . import hosts

    result["hosts"] = hosts.host_rows(ssp_dir, horizon, repeat)
    from .components import component_rows

    result["components"] = component_rows(ssp_dir, horizon, repeat)
    from .interleave import interleave_rows

    result["interleave"] = interleave_rows(ssp_dir, min(horizon, 3.0), repeat)
    extra = _study_rows(ssp_dir, horizon)
    if extra:
        result["study"] = extra
    (out / "bench.json").write_text(json.dumps(result, indent=2) + "\n")
    md = [f"# Benchmarks\n\nPython {result['machine']['python']}, {result['machine']['cpus']} CPUs, "
          f"{result['machine']['platform']}; closed loop at a 1 ms step over {horizon} s, {repeat} repeats "
          "(whole runs: opening the .ssp, instantiating, stepping, recording).\n",
          "## Closed loop\n",
          "Whole runs (open the .ssp, instantiate, step, record) for every runner; for ours also the stepping "
          "alone, which is what a long run approaches.\n",
          _table(result["closed_loop"], ["scenario", "runner", "us_per_step_min", "us_per_step_median",
                                         "real_time_factor_best", "ratio_to_ours_jacobi",
                                         "stepping_us_per_step_min", "stepping_real_time_factor", "error"]),
          _goals(result["closed_loop"]),
          runner_targets.targets(result["closed_loop"], result["recording"], result["memory_growth"], SCENARIOS,
                                 result["fmi_calls"], result["whole_runs"]),
          "\n## Whole runs to the scenario's stop time (`cosim run`: open, instantiate, step, record, metrics)\n",
          _table(result["whole_runs"], ["scenario", "loop", "format", "stop_s", "steps", "wall_s_min", "us_per_step",
                                        "real_time_factor_best", "before_first_step_s", "after_last_step_s"]),
          "\n## libcosim and Ecos: our archives beside their floor (trivial C FMUs, same archives)\n",
          hosts.DOC, hosts.host_table(result["hosts"]), hosts.host_targets(result["hosts"]),
          "\n## Recording every output of S1, in a run through the FMUs (the recorder's calls timed alone)\n",
          _table(result["recording"], ["format", "columns", "rows", "us_per_step", "us_per_step_rows",
                                        "us_per_step_with_writer", "bytes_per_row"]),
          "\n## The C master loop's step, per unit (Jacobi, 1 ms, no recording; calls timed in C)\n",
          _table(result["c_loop_profile"], ["scenario", "unit", "set_inputs_us", "doStep_us", "get_outputs_us",
                                            "outside_calls_us", "step_total_us"]),
          "\n## Memory against run length (S1, direct, Parquet, metrics as the run goes)\n",
          _table([result["memory_growth"]], ["backend", "short_s", "short_MiB", "long_s", "long_MiB", "growth"]),
          "\n## Plant: lumped arm vs linkage (S1 closed loop, direct runner, Plant.do_step alone)\n",
          _table(result["arm_models"], ["arm_model", "plant_step_us_min", "ratio_to_lumped"]),
          "\n## Per FMU (1 ms steps, s1_rope parameters)\n",
          _table(result["per_fmu"], ["fmu", "instantiate_ms", "doStep_us", "get_outputs_us", "outputs",
                                     "set_real_inputs_us", "real_inputs"]),
          "\n## Per FMU, FMI calls timed in C beside the component's own step (1 ms, s1_rope)\n",
          "Targets: one fmi2GetReal of all outputs under 1 us; one fmi2DoStep within 2 us of the "
          "component's own `do_step` (interleaved blocks, best of each).\n",
          _table(result["fmi_calls"], ["fmu", "getReal_all_outputs_us", "real_outputs", "doStep_us",
                                       "component_step_us", "doStep_minus_component_us", "journal_pickle_us_per_step",
                                       "target_getReal_lt_1us", "target_doStep_within_2us"]),
          "\n## Per component: its own step in the closed loop, and its hottest functions (direct runner)\n",
          "`step_us`: `do_step` timed inside the S1/S2 loop, best of the repeats; the hottest functions by "
          "cProfile self time, a second run (cProfile's overhead inflates them: for ranking only).\n",
          _table(result["components"], ["scenario", "component", "step_us", "hottest (cProfile self us a step)"]),
          "\n## Per component: alone and between the others' steps (the loop's inputs replayed, no master, no FMI)\n",
          "Why the closed loop's steps cost about twice the per-FMU table's: the same steps on the same inputs "
          "(`same_outputs`: the replays reproduce the loop bit for bit), one component at a time (`alone_us`) and "
          "the five in turn every step (`interleaved_us`): the difference is what the other four's steps leave "
          "in the caches and predictors, not FMI or the GIL (about 35 ns a doStep).\n",
          _table(result["interleave"], ["scenario", "component", "in_loop_us", "alone_us", "interleaved_us",
                                        "interleaved_to_alone", "same_outputs"]),
          "\n## Memory\n", _table([result["memory"]], ["run", "max_rss_MiB", "exit_code"]),
          "\n## Where our runner's time goes (cProfile self time, s1_rope)\n",
          _table([{"category": k, "share": v["share"], "seconds": v["seconds"]}
                  for k, v in result["profile"].items()], ["category", "share", "seconds"]),
          "\n## Prepositioner step per method (replayed S1 inputs, component only; issue #15: constrained "
          "<= 2x rope)\n",
          _table(result["prepositioner"], ["method", "us_per_step", "ratio_to_rope"]),
          "\n## Prepositioner step at method 4's relaxed level (standing at the box corner, the hand beyond it, "
          "circling by 3 cm; the first second untimed: every choice at the relaxed level, C9; not in S1)\n",
          _table(result["prepositioner_corner"], ["method", "us_per_step", "ratio_to_rope"]),
          "\n## Prepositioner step over whole battery walks (method 4's closed-loop inputs replayed into both "
          "methods, side by side; the relaxed level where the walk needs it)\n",
          _table(result["prepositioner_walks"], ["walk", "steps", "rope_us", "constrained_us", "ratio_to_rope"])]
    if extra:
        from .study import study_targets

        md += ["\n## Studies (runs per minute, 1 vs 2 workers)\n", _table(extra, list(extra[0].keys())),
               "\n" + study_targets(extra)]
    (out / "bench.md").write_text("\n".join(md) + "\n")
    return result


def _study_rows(ssp_dir: Path, horizon: float):
    """Runs per minute of a study with 1 and 2 workers, locally and on a Dask LocalCluster."""
    from .study import bench_study

    h = min(3.0, horizon)
    try:
        # a study has many runs: 8 a worker keep the tail of the 2-worker study short
        res = bench_study(ssp=ssp_dir / "s1_rope.ssp", horizon=h, runs=16 if h >= 3.0 else 2)
    except Exception as err:  # reported, not fatal: the closed-loop rows stand on their own
        return [{"executor": "error", "error": f"{type(err).__name__}: {err}"}]
    rows = []
    for where in ("local", "dask"):
        r = res.get(where)
        if r:
            loads = [v for k, v in res.get("load", {}).items() if k.startswith(where)]
            others = [v for k, v in res.get("others_cores", {}).items() if k.startswith(where)]
            rows.append({"executor": where, "horizon_s": h, "runs": res.get("runs"),
                         "runs_per_min_1_worker": r["1"], "runs_per_min_2_workers": r["2"],
                         "ratio_2_to_1": r["ratio"], "cpus": res.get("cpus"),
                         "max_load_1min": max(loads) if loads else None,
                         "max_others_cores": max(others) if others and None not in others else None,
                         "run_s_1_worker": res.get("run_s", {}).get(f"{where} 1"),
                         "run_s_2_workers": res.get("run_s", {}).get(f"{where} 2"),
                         "busy_2_workers": res.get("busy", {}).get(f"{where} 2"),
                         "on_cpu_1_worker": res.get("on_cpu", {}).get(f"{where} 1"),
                         "on_cpu_2_workers": res.get("on_cpu", {}).get(f"{where} 2"),
                         "parent_cpu_2_workers": res.get("parent_cpu", {}).get(f"{where} 2")})
    return rows


def main(args) -> int:
    res = run_all(Path(args.ssp_dir), Path(args.out), args.horizon, args.repeat)
    print((Path(args.out) / "bench.md").read_text())
    print(f"wrote {Path(args.out) / 'bench.md'} and bench.json ({len(res['closed_loop'])} closed-loop rows)")
    return 0
