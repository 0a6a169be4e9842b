"""Summary plots of a study (its ``[[plot]]`` sections): lines over a parameter, heat maps."""
from __future__ import annotations

import math
from pathlib import Path
from typing import List

from .spec import Study


def _label(name: str, value) -> str:
    if name == "Prepositioner.method":
        from ..model.scenarios import METHODS

        inv = {v: k for k, v in METHODS.items()}
        return inv.get(value, str(value))
    return f"{value:g}" if isinstance(value, float) else str(value)


def _aggregate(values: List[float], how: str) -> float:
    vals = [v for v in values if v is not None and math.isfinite(v)]
    if not vals:
        return math.nan
    if how == "min":
        return min(vals)
    if how == "max":
        return max(vals)
    return sum(vals) / len(vals)


def write_plots(study: Study, rows: List[dict], folder: Path) -> List[Path]:
    """The study's ``[[plot]]`` figures (PNG): ``lines`` (y over x, one line per ``line`` value, one
    panel per ``panel`` value; mean over seeds and the other parameters, min-max band) and
    ``heatmap`` (``value`` over x and y, one panel per ``panel`` value)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    made = []
    for i, spec in enumerate(study.plots):
        agg = spec.get("aggregate", "mean")
        panel = spec.get("panel")
        panels = sorted({r.get(panel) for r in rows}, key=_sort_key) if panel else [None]
        fig, axes = plt.subplots(1, len(panels), figsize=(4.6 * len(panels), 3.8), squeeze=False)
        for ax, pv in zip(axes[0], panels):
            sub = [r for r in rows if panel is None or r.get(panel) == pv]
            if spec["kind"] == "lines":
                x, y, line = spec["x"], spec["y"], spec.get("line")
                lines = sorted({r.get(line) for r in sub}, key=_sort_key) if line else [None]
                for lv in lines:
                    lr = [r for r in sub if line is None or r.get(line) == lv]
                    xs = sorted({r[x] for r in lr if r.get(x) is not None})
                    vals = [[r.get(y) for r in lr if r.get(x) == xv] for xv in xs]
                    mean = [_aggregate(v, agg) for v in vals]
                    lo = [_aggregate(v, "min") for v in vals]
                    hi = [_aggregate(v, "max") for v in vals]
                    lab = _label(line, lv) if line else y
                    (h,) = ax.plot(xs, mean, marker="o", label=lab)
                    ax.fill_between(xs, lo, hi, color=h.get_color(), alpha=0.15, lw=0)
                ax.set_xlabel(spec.get("xlabel", x))
                ax.set_ylabel(spec.get("ylabel", y))
                ax.grid(alpha=0.3)
                ax.legend(title=spec.get("legend", line), fontsize=8)
            else:
                x, y, v = spec["x"], spec["y"], spec["value"]
                xs = sorted({r[x] for r in sub if r.get(x) is not None})
                ys = sorted({r[y] for r in sub if r.get(y) is not None})
                grid = np.full((len(ys), len(xs)), np.nan)
                for iy, yv in enumerate(ys):
                    for ix, xv in enumerate(xs):
                        grid[iy, ix] = _aggregate([r.get(v) for r in sub if r.get(x) == xv and r.get(y) == yv], agg)
                im = ax.imshow(grid, origin="lower", aspect="auto", cmap=spec.get("cmap", "viridis"))
                ax.set_xticks(range(len(xs)), [_label(x, a) for a in xs])
                ax.set_yticks(range(len(ys)), [_label(y, a) for a in ys])
                for iy in range(len(ys)):
                    for ix in range(len(xs)):
                        if np.isfinite(grid[iy, ix]):
                            ax.text(ix, iy, f"{grid[iy, ix]:.3g}", ha="center", va="center", fontsize=7,
                                    color="w")
                ax.set_xlabel(spec.get("xlabel", x))
                ax.set_ylabel(spec.get("ylabel", y))
                fig.colorbar(im, ax=ax, label=f"{v} ({agg})")
            if panel:
                ax.set_title(f"{panel} = {_label(panel, pv)}", fontsize=9)
        fig.suptitle(spec.get("title", study.name), fontsize=10)
        fig.tight_layout()
        path = folder / f"{spec.get('name', f'{study.name}_{i}')}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        made.append(path)
    return made


def _sort_key(v):
    return (v is None, v if v is not None else 0)


