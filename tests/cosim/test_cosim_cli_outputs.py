"""Metrics on synthetic data with known answers; the main job, plots and animation write real files."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from cosim.engine import metrics
from interface import geometry as g


def _synthetic():
    t = np.arange(0, 10.001, 0.01)
    r = np.full_like(t, 0.8)
    r[(t >= 2.0) & (t < 3.0)] = g.R_I          # one second at the inner limit
    x_L = np.c_[np.full_like(t, 2.0), np.full_like(t, 2.0)]
    x_E = x_L + np.c_[r, np.zeros_like(t)]
    return {"time": t, "Plant.x_E_x": x_E[:, 0], "Plant.x_E_y": x_E[:, 1], "Plant.x_L_x": x_L[:, 0],
            "Plant.x_L_y": x_L[:, 1], "Plant.v_L_x": np.where(t > 5, 0.3, 0.0), "Plant.v_L_y": np.zeros_like(t),
            "Plant.at_inner_stop": ((t >= 2.0) & (t < 3.0)).astype(float),
            "UserModel.x_head_x": np.full_like(t, 0.6), "UserModel.x_head_y": np.full_like(t, 2.0),
            "UserModel.s_walked": 0.5 * t}


def test_metrics_on_a_known_trajectory():
    m = metrics.compute(_synthetic())
    a = m["all"]
    assert a["r_min_m"] == pytest.approx(g.R_I) and a["r_max_m"] == pytest.approx(0.8)
    assert a["margin_m"] == pytest.approx(0.0, abs=1e-12)
    assert a["time_at_inner_stop_s"] == pytest.approx(1.0, abs=0.011)
    assert a["time_near_workspace_limit_s"] == pytest.approx(1.0, abs=0.011)
    assert a["min_user_to_floor_edge_m"] == pytest.approx(0.6 - 0.25)
    assert a["max_ppu_speed_m_s"] == pytest.approx(0.3)
    after = m["after_startup"]                  # walked >= 2 m from t = 4 s on: the stop is in the start-up
    assert after["time_at_inner_stop_s"] == 0.0 and after["r_min_m"] == pytest.approx(0.8)


def _cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "cosim", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=600)


def test_main_job_writes_tables_plots_and_animation(ssp_dir, tmp_path):
    proc = _cli("main", "--ssp-dir", str(ssp_dir), "--out", str(tmp_path), "--methods", "maxdist", "rope",
                "--stop-time", "1.5", "--no-progress", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "metric (all)" in proc.stdout and "metric (after_startup)" in proc.stdout
    assert "maxdist" in proc.stdout and "rope" in proc.stdout
    for f in ("s1_maxdist.csv", "s1_rope.csv", "s1_maxdist.metrics.json", "s1_summary.json"):
        assert (tmp_path / f).stat().st_size > 0
    png = (tmp_path / "s1_comparison.png").read_bytes()
    gif = (tmp_path / "s1_rope.gif").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and gif[:6] in (b"GIF89a", b"GIF87a")
    summary = json.loads((tmp_path / "s1_summary.json").read_text())
    assert set(summary) == {"maxdist", "rope"}


def test_metrics_plot_animate_commands(ssp_dir, tmp_path):
    assert _cli("run", str(ssp_dir / "s2_virtual.ssp"), "--out", str(tmp_path), "--stop-time", "0.5",
                "--no-progress", cwd=tmp_path).returncode == 0
    csv = tmp_path / "s2_virtual.csv"
    proc = _cli("metrics", str(csv), "--json", str(tmp_path / "m.json"), cwd=tmp_path)
    assert proc.returncode == 0 and "r_min_m" in proc.stdout
    assert json.loads((tmp_path / "m.json").read_text())["all"]["r_min_m"] > g.R_I
    assert _cli("plot", str(csv), "--out", str(tmp_path / "p.png"), "--walls", "2.65,3.7,2.65,1.15",
                cwd=tmp_path).returncode == 0
    assert _cli("animate", str(csv), "--out", str(tmp_path / "a.gif"), cwd=tmp_path).returncode == 0
    assert (tmp_path / "p.png").read_bytes()[:4] == b"\x89PNG" and (tmp_path / "a.gif").read_bytes()[:3] == b"GIF"
    proc = _cli("list", str(ssp_dir / "s2_virtual.ssp"), "-v", cwd=tmp_path)
    assert proc.returncode == 0 and "parameter sets: s2_virtual" in proc.stdout and "walls =" in proc.stdout
