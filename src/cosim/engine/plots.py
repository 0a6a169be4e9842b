"""Pictures of a run like the paper's Figs. 6 and 7, and an animation.

* :func:`plot_runs` - for one or more runs side by side: the floor with the
  PPU box and the trajectories of user (head), end-effector (hand) and PPU
  (top row), and r(t) = |x_E - x_L| with r_i, r_opt and r_e (bottom row).
* :func:`animate` - a GIF of one run: user, PPU, the manipulator's ring,
  tail, virtual walls.
"""
from __future__ import annotations

from pathlib import Path
from typing import Dict, Optional, Sequence

import numpy as np

from interface import geometry as g


def _mpl():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, out, dpi: int = 110) -> Path:
    """Lay out, write (making the folder) and close a figure; returns the path."""
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi)
    _mpl().close(fig)
    return out


def _floor(ax, box=(g.BOX_X_MIN, g.BOX_X_MAX, g.BOX_Y_MIN, g.BOX_Y_MAX)):
    ax.add_patch(_rect(0, 0, g.FLOOR_X, g.FLOOR_Y, "0.85", "floor 4 x 4 m"))
    ax.add_patch(_rect(box[0], box[2], box[1] - box[0], box[3] - box[2], "tab:gray", "PPU box", ls="--"))
    ax.set_xlim(-0.1, g.FLOOR_X + 0.1)
    ax.set_ylim(-0.1, g.FLOOR_Y + 0.1)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def _rect(x, y, w, h, color, label, ls="-"):
    from matplotlib.patches import Rectangle

    return Rectangle((x, y), w, h, fill=False, edgecolor=color, linestyle=ls, label=label)


def walls_from_string(walls: str):
    """Segments ``[(x1, y1, x2, y2), ...]`` from the ``walls`` parameter string."""
    segs = []
    for part in (walls or "").split(";"):
        part = part.strip()
        if part:
            segs.append(tuple(float(v) for v in part.split(",")))
    return segs


def plot_runs(runs: Dict[str, Dict[str, np.ndarray]], out, r_opt: float = g.R_OPT_PAPER,
              walls: Optional[Sequence] = None) -> Path:
    """Figs. 6/7-style comparison of runs (one column each).

    Parameters
    ----------
    runs : dict
        Title -> result columns (:func:`cosim.engine.record.read_csv`).
    out : path-like
        PNG file.
    r_opt : float
        Reference radius drawn on the r(t) plot, m.
    walls : sequence of segments, optional
        Virtual walls in the user frame, drawn on the floor plot.
    """
    plt = _mpl()
    n = len(runs)
    fig, axes = plt.subplots(2, n, figsize=(5.2 * n, 9.0), squeeze=False,
                             gridspec_kw={"height_ratios": [3, 1.4]})
    for j, (title, d) in enumerate(runs.items()):
        ax = axes[0][j]
        _floor(ax)
        for seg in walls or []:
            ax.plot([seg[0], seg[2]], [seg[1], seg[3]], color="tab:brown", lw=3, label="virtual wall")
        if "UserModel.x_head_x" in d:
            ax.plot(d["UserModel.x_head_x"], d["UserModel.x_head_y"], color="tab:green", lw=1, label="user (head)")
        ax.plot(d["Plant.x_E_x"], d["Plant.x_E_y"], color="tab:blue", lw=1, label="end-effector (hand)")
        ax.plot(d["Plant.x_L_x"], d["Plant.x_L_y"], color="tab:red", lw=1, label="PPU")
        ax.set_title(title)
        if j == 0:
            ax.legend(loc="upper left", fontsize=7)
        ax2 = axes[1][j]
        r = np.hypot(d["Plant.x_E_x"] - d["Plant.x_L_x"], d["Plant.x_E_y"] - d["Plant.x_L_y"])
        ax2.plot(d["time"], r, color="k", lw=1, label="r = |x_E - x_L|")
        for val, name, st in ((g.R_I, "r_i", "--"), (r_opt, "r_opt", ":"), (g.R_E, "r_e", "--")):
            ax2.axhline(val, color="tab:red" if name != "r_opt" else "tab:green", ls=st, lw=1, label=name)
        ax2.set_ylim(g.R_I - 0.05, g.R_E + 0.05)
        ax2.set_xlabel("t [s]")
        ax2.set_ylabel("r [m]")
        if j == 0:
            ax2.legend(loc="lower right", fontsize=7, ncol=4)
    return save_figure(fig, out)


def animate(d: Dict[str, np.ndarray], out, fps: int = 10, speedup: float = 2.0,
            walls: Optional[Sequence] = None, max_frames: int = 200) -> Path:
    """A GIF of one run: user body, PPU, the manipulator's ring [r_i, r_e], tail and walls.

    Parameters
    ----------
    d : dict of arrays
        Result columns.
    out : path-like
        GIF file.
    fps : int
        Frames per second of the GIF.
    speedup : float
        Simulated seconds per real second.
    walls : sequence of segments, optional
    max_frames : int
        Upper bound on the number of frames.
    """
    plt = _mpl()
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.patches import Circle

    t = d["time"]
    step = max(1, int(round(speedup / fps / max(t[1] - t[0], 1e-9)))) if len(t) > 1 else 1
    frames = list(range(0, len(t), step))
    if len(frames) > max_frames:
        frames = frames[:: int(np.ceil(len(frames) / max_frames))]
    fig, ax = plt.subplots(figsize=(5, 5))
    _floor(ax)
    for seg in walls or []:
        ax.plot([seg[0], seg[2]], [seg[1], seg[3]], color="tab:brown", lw=3)
    body = Circle((0, 0), 0.25, color="tab:green", alpha=0.5)
    ring_o = Circle((0, 0), g.R_E, fill=False, color="tab:red", lw=0.8)
    ring_i = Circle((0, 0), g.R_I, fill=False, color="tab:red", lw=0.8, ls="--")
    for p in (body, ring_o, ring_i):
        ax.add_patch(p)
    ppu, = ax.plot([], [], "s", color="tab:red", ms=8)
    ee, = ax.plot([], [], "o", color="tab:blue", ms=5)
    arm, = ax.plot([], [], "-", color="tab:blue", lw=1)
    tail, = ax.plot([], [], "x", color="tab:purple", ms=7, label="tail")
    rope, = ax.plot([], [], ":", color="tab:purple", lw=1)
    head_est, = ax.plot([], [], "+", color="tab:olive", ms=9, label="head used by the prepositioner")
    label = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top", fontsize=8)
    has_tail = "Prepositioner.x_tail_x" in d and "Prepositioner.x_head_est_x" in d
    has_head = "UserModel.x_head_x" in d

    def draw(i):
        xl, yl = d["Plant.x_L_x"][i], d["Plant.x_L_y"][i]
        xe, ye = d["Plant.x_E_x"][i], d["Plant.x_E_y"][i]
        ppu.set_data([xl], [yl])
        ee.set_data([xe], [ye])
        arm.set_data([xl, xe], [yl, ye])
        ring_o.center = ring_i.center = (xl, yl)
        if has_head:
            hx, hy = d["UserModel.x_head_x"][i], d["UserModel.x_head_y"][i]
            body.center = (hx, hy)
        if has_tail:
            tx, ty = d["Prepositioner.x_tail_x"][i], d["Prepositioner.x_tail_y"][i]
            ex, ey = d["Prepositioner.x_head_est_x"][i], d["Prepositioner.x_head_est_y"][i]
            tail.set_data([tx], [ty])
            head_est.set_data([ex], [ey])
            rope.set_data([tx, ex], [ty, ey])
        label.set_text(f"t = {t[i]:.1f} s")
        return ppu, ee, arm, ring_o, ring_i, body, tail, rope, head_est, label

    ax.legend(handles=[body, ppu, ee, head_est, tail], labels=["user", "PPU (ring: r_i, r_e)", "end-effector",
                                                             "head used", "tail (virtual rope)"],
              loc="upper right", fontsize=6)
    anim = FuncAnimation(fig, draw, frames=frames, blit=False)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    anim.save(out, writer=PillowWriter(fps=fps))
    plt.close(fig)
    return out
