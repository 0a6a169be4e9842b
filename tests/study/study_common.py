"""Helpers shared by the study tests (a module of its own: conftest names collide)."""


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
