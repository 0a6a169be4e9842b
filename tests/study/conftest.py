"""Small studies (a few runs of 1-2 s) shared by the study tests."""
from __future__ import annotations

from pathlib import Path

import pytest

#: 2 radii x 3 (method, L_tail) x 2 seeds = 12 runs of 1 s; method 1 with L_tail = 0 is refused.
SMALL = """
[study]
name = "small"
ssp = "{ssp}"
stop_time = 1.0
seeds = 2
startup_distance = 0.1
metrics = ["all.r_min_m", "all.r_max_m", "all.margin_m", "after_startup.margin_m",
           "after_startup.min_user_clearance_m", "all.time_near_workspace_limit_s"]

[fixed]
"UserModel.t_stand0" = 0.1
"UserModel.t_acc" = 0.3

[grid]
"UserModel.R" = [1.2, 1.5]

[[zip]]
"Prepositioner.method" = [1, 2, 1]
"Prepositioner.L_tail" = [5.0, 5.0, 0.0]

[link]
"Target.R" = "UserModel.R"

[[plot]]
kind = "lines"
name = "margin"
x = "UserModel.R"
y = "all.margin_m"
line = "Prepositioner.method"

[[plot]]
kind = "heatmap"
name = "heat"
x = "UserModel.R"
y = "Prepositioner.method"
value = "all.margin_m"
"""


def strip_wall(rows):
    """Rows without the wall time (the only column allowed to differ between two executions)."""
    return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows]


@pytest.fixture(scope="session")
def small_study(ssp_dir, tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("study") / "small.toml"
    path.write_text(SMALL.format(ssp=ssp_dir / "s1_rope.ssp"))
    return path


@pytest.fixture(scope="session")
def small_reference(small_study, tmp_path_factory):
    """The small study run once locally on 2 worker processes."""
    from cosim.study import run_study

    return run_study(small_study, tmp_path_factory.mktemp("ref"), workers=2, progress=False)
