"""How much CPU other processes took while a benchmark ran (Linux ``/proc``; None elsewhere).

The 1-minute load average is a poor witness for a measurement of a few seconds: it lags by a minute
and counts the benchmark's own workers (2 workers and their parent read as a load of 2-3 on a machine
nobody else uses).  Here the machine's busy CPU time (``/proc/stat``) over the measurement, less
the CPU time of this process and all its descendants (``/proc/<pid>/stat``, their waited-for
children included), is what the rest of the machine took:

.. math:: \\text{others} = (\\Delta t_\\text{busy, machine} - \\Delta t_\\text{cpu, own tree})
          / \\Delta t_\\text{wall} \\quad\\text{(cores)}
"""
from __future__ import annotations

import os
import time
from typing import Dict, Optional, Tuple

_TICK = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100


def machine_busy_s() -> Optional[float]:
    """CPU seconds every core has spent not idle since boot (user, nice, system, irq, softirq, steal)."""
    try:
        with open("/proc/stat") as f:
            v = [int(x) for x in f.readline().split()[1:9]]
    except (OSError, ValueError):
        return None
    return (v[0] + v[1] + v[2] + v[5] + v[6] + v[7]) / _TICK


def _procs() -> Dict[int, Tuple[int, float]]:
    """pid -> (parent pid, CPU seconds of the process and its waited-for children)."""
    out = {}
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            with open(f"/proc/{d}/stat") as f:
                st = f.read()
        except OSError:
            continue
        f = st[st.rindex(")") + 2:].split()
        out[int(d)] = (int(f[1]), (int(f[11]) + int(f[12]) + int(f[13]) + int(f[14])) / _TICK)
    return out


def tree_cpu_s(root: Optional[int] = None) -> Optional[float]:
    """CPU seconds of ``root`` (default: this process) and every live descendant."""
    root = os.getpid() if root is None else root
    try:
        procs = _procs()
    except OSError:
        return None
    kids: Dict[int, list] = {}
    for pid, (ppid, _) in procs.items():
        kids.setdefault(ppid, []).append(pid)
    total, todo = 0.0, [root]
    while todo:
        pid = todo.pop()
        if pid in procs:
            total += procs[pid][1]
        todo.extend(kids.get(pid, ()))
    return total


class OthersCPU:
    """``with OthersCPU() as o: ...``; then ``o.cores``: the cores other processes kept busy, on average."""

    def __enter__(self):
        self.t0, self.m0, self.own0 = time.perf_counter(), machine_busy_s(), None
        if self.m0 is not None:
            self.own0 = tree_cpu_s()
        self.cores = self.machine_s = self.own_s = None
        return self

    def __exit__(self, *exc):
        m1 = machine_busy_s()
        if m1 is not None and self.m0 is not None and self.own0 is not None:
            # own descendants that exited meanwhile were waited for: in this process's children's times
            own1 = tree_cpu_s()
            if own1 is not None:
                self.machine_s, self.own_s = m1 - self.m0, own1 - self.own0
                self.cores = max(0.0, (self.machine_s - self.own_s) / (time.perf_counter() - self.t0))
        return False
