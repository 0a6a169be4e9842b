"""Closed-loop runs on both arm models side by side (docs/plant.md, "Closed loop on both arm models").

    PYTHONPATH=src:fmus .venv/bin/python tools/compare_arm_models.py OUT_DIR s1_rope s2_virtual ...

Runs each scenario with ``Plant.arm_model=0`` (lumped) and ``=1`` (linkage) on the
direct backend (the same components as the FMUs, bit for bit; see tests/fmus), and
prints a Markdown table: the run metrics of cosim plus the arm's own quantities
from the CSV (handle tracking error against the admittance reference, largest motor
torque, how far the command exceeded what the arm renders, force rendering error).
"""
from __future__ import annotations

import csv
import math
import subprocess
import sys
from pathlib import Path

import numpy as np

METRICS = ("r_min_m", "r_max_m", "margin_m", "time_near_workspace_limit_s", "time_at_inner_stop_s",
           "time_at_outer_stop_s", "time_ppu_on_box_limit_s", "min_user_clearance_m", "max_ppu_speed_m_s")


def run(scenario: str, arm_model: int, out: Path, extra=()) -> Path:
    d = out / f"am{arm_model}"
    cmd = [sys.executable, "-m", "cosim", "run", f"build/ssp/{scenario}.ssp", "--backend", "direct",
           "--param", f"Plant.arm_model={arm_model}", *extra, "--out", str(d), "--no-progress"]
    subprocess.run(cmd, check=True, capture_output=True)
    return d / f"{scenario}.csv"


def arm_quantities(path: Path) -> dict:
    with open(path) as f:
        rows = csv.reader(f)
        head = [h.split(" [")[0] for h in next(rows)]
        data = np.array([[float(x) if x not in ("True", "False") else float(x == "True") for x in r] for r in rows])
    c = {h: data[:, i] for i, h in enumerate(head)}
    ex = c["Plant.x_E_x"] - c["Admittance.x_E_ref_x"]
    ey = c["Plant.x_E_y"] - c["Admittance.x_E_ref_y"]
    cmd = np.hypot(c["Admittance.F_E_cmd_x"], c["Admittance.F_E_cmd_y"])
    ferr = np.hypot(c["Plant.F_E_act_x"] - c["Admittance.F_E_cmd_x"], c["Plant.F_E_act_y"] - c["Admittance.F_E_cmd_y"])
    return {"tracking_err_rms_mm": 1e3 * math.sqrt(np.mean(ex ** 2 + ey ** 2)),
            "tracking_err_max_mm": 1e3 * np.max(np.hypot(ex, ey)),
            "F_E_cmd_max_N": float(cmd.max()),
            "F_E_weak_min_N": float(c["Plant.F_E_weak"].min()),
            "tau_max_abs_Nm": float(np.max(np.abs(np.concatenate([c["Plant.tau_1"], c["Plant.tau_2"]])))),
            "force_err_rms_N": math.sqrt(float(np.mean(ferr ** 2))),
            "w_rel_min": float(c["Plant.w_rel"].min())}


def main(argv) -> int:
    import json

    out = Path(argv[0])
    lines = []
    for scenario in argv[1:]:
        cols = {}
        for am in (0, 1):
            p = run(scenario, am, out)
            m = json.loads(p.with_suffix(".metrics.json").read_text())["all"]
            cols[am] = {**{k: m[k] for k in METRICS}, **arm_quantities(p)}
        if not lines:
            lines += ["| scenario | quantity | lumped | linkage |", "|---|---|---|---|"]
        for k in cols[0]:
            lines.append(f"| {scenario} | {k} | {cols[0][k]:.4g} | {cols[1][k]:.4g} |")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
