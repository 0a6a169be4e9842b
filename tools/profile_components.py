"""Per-component cost of one 1 ms step of the closed loop, direct in-process runner.

Usage::

    PYTHONPATH=src:fmus python tools/profile_components.py [scenario ...] [--steps N] [--repeat R]

For each scenario (default ``s1_rope s2_virtual``; names of ``build/ssp/*.ssp``)
the closed loop is run ``repeat`` times with the direct runner's Jacobi
semantics (no FMI, no recording).  Each component's ``do_step`` is timed on its
own with ``time.perf_counter`` and summed over chunks of ``--chunk`` steps.
The run is deterministic, so chunk ``i`` does the same work in every repeat;
the minimum over the repeats of each chunk, summed over the chunks, filters
out the time lost to other processes on a shared machine.  The table prints
microseconds per step for every component, their sum, and the whole loop
(master overhead included, no per-component timers, same chunked minimum).

Not a test: nothing here is asserted.
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "src"), str(ROOT / "fmus")]

from cosim.engine import master  # noqa: E402
from cosim.ssp.read import open_ssp  # noqa: E402


def _build(ssp: Path, tmp: Path):
    desc = open_ssp(ssp, tmp)
    units = master.build_units(desc, "direct", tmp)
    return master.Master(units, desc.connections, "jacobi")


def _run_timed(m: master.Master, n_steps: int, chunk: int, dt: float = 1e-3):
    """Jacobi loop with one timer per component.

    Returns
    -------
    list of list of float
        Seconds per chunk (rows) and component (columns).
    """
    units = [m.units[n] for n in m.names]
    models = [u.model for u in units]
    outs = [u.outputs() for u in units]
    clock = time.perf_counter
    rng = range(len(units))
    rows = []
    acc = [0.0] * len(units)
    for k in range(n_steps):
        t = k * dt
        for d in rng:
            units[d].set_inputs(m._inputs(d, outs))
        for d in rng:
            step = models[d].do_step
            t0 = clock()
            step(t, dt)
            acc[d] += clock() - t0
        outs = [u.outputs() for u in units]
        if (k + 1) % chunk == 0 or k + 1 == n_steps:
            rows.append(acc)
            acc = [0.0] * len(units)
    return rows


def _run_plain(m: master.Master, n_steps: int, chunk: int, dt: float = 1e-3):
    """The master's own loop, timed per chunk of steps."""
    out = []
    clock = time.perf_counter
    k = 0
    while k < n_steps:
        n = min(chunk, n_steps - k)
        t0 = clock()
        # Master.run starts at k*dt; the components carry their state on
        m.run(k * dt, (k + n) * dt, dt, None)
        out.append(clock() - t0)
        k += n
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="*", default=["s1_rope", "s2_virtual"])
    ap.add_argument("--steps", type=int, default=6000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--chunk", type=int, default=100)
    args = ap.parse_args(argv)
    for sc in args.scenarios:
        ssp = ROOT / "build" / "ssp" / f"{sc}.ssp"
        best = loop = names = None
        for _ in range(args.repeat):
            with tempfile.TemporaryDirectory() as tmp:
                m = _build(ssp, Path(tmp))
                names = m.names
                rows = _run_timed(m, args.steps, args.chunk)
                if best is not None:
                    rows = [[min(a, b) for a, b in zip(r, s)] for r, s in zip(best, rows)]
                best = rows
            with tempfile.TemporaryDirectory() as tmp:
                lp = _run_plain(_build(ssp, Path(tmp)), args.steps, args.chunk)
                loop = lp if loop is None else [min(a, b) for a, b in zip(loop, lp)]
        us = [1e6 * sum(col) / args.steps for col in zip(*best)]
        print(f"{sc}: {args.steps} steps, chunked min of {args.repeat}")
        for n, u in zip(names, us):
            print(f"  {n:<16s} {u:7.2f} us/step")
        print(f"  {'sum':<16s} {sum(us):7.2f} us/step")
        lp = 1e6 * sum(loop) / args.steps
        print(f"  {'whole loop':<16s} {lp:7.2f} us/step ({1e3 / lp:.1f}x real time)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
