"""The paper's qualitative results (Sec. IV.C) in the closed loop, scenario S1.

The runs use the direct runner, which is bit-identical to the FMU co-simulation
(test_cosim_runner.py::test_fmu_run_equals_direct_run_bit_for_bit), to keep the suite fast.
The plant's slide joint makes leaving [r_i, r_e] physically impossible, so "leaving the
workspace" shows up as time spent on the inner stop (r = r_i), which is what the user feels.
"""
from __future__ import annotations

import pytest

from cosim.engine import master, metrics
from interface import geometry as g

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def s1(ssp_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("s1")
    runs = {}
    for method, overrides in (("maxdist", []), ("rope", []), ("virtual", []), ("fused", []),
                              ("fused_raw", ["Prepositioner.method=1"])):
        name = "fused" if method == "fused_raw" else method
        res = master.simulate(ssp_dir / f"s1_{name}.ssp", out / f"{method}.csv", backend="direct",
                              overrides=overrides, workdir=out)
        runs[method] = metrics.from_csv(res.csv)
    return runs


def test_maximum_distance_reaches_the_inner_singularity_and_sits_on_the_box(s1):
    m = s1["maxdist"]["after_startup"]
    assert m["r_min_m"] <= g.R_I + 1e-3          # the end-effector reaches r_i ...
    assert m["time_at_inner_stop_s"] > 0.1       # ... and stops there (Sec. IV.C)
    # the PPU quickly reaches the Cartesian limits and spends a good part of the walk on them
    assert m["time_ppu_on_box_limit_s"] > 0.25 * m["duration_s"]


@pytest.mark.parametrize("method", ["rope", "virtual", "fused"])
def test_proposed_methods_keep_the_hand_inside_the_workspace(s1, method):
    m = s1[method]["after_startup"]
    assert m["time_at_inner_stop_s"] == 0.0 and m["time_at_outer_stop_s"] == 0.0
    assert m["margin_m"] > 0.05                  # well inside [r_i, r_e] after the start-up
    assert m["time_user_contact_s"] == 0.0 and m["min_user_clearance_m"] > 0.05
    assert m["time_ppu_on_box_limit_s"] < 0.5 * s1["maxdist"]["after_startup"]["time_ppu_on_box_limit_s"]
    whole = s1[method]["all"]                    # the start-up does not touch a stop either
    assert whole["time_at_inner_stop_s"] == 0.0 and whole["time_user_contact_s"] == 0.0


def test_kappa_is_bounded_and_the_ppu_goes_inside_the_left_curve(s1):
    for method in ("rope", "virtual", "fused"):
        m = s1[method]["after_startup"]
        assert 2 * 3.141592653589793 / 3 - 1e-9 <= m["kappa_min_rad"] <= m["kappa_max_rad"] \
            <= 4 * 3.141592653589793 / 3 + 1e-9
        assert m["kappa_max_rad"] > 3.2              # counter-clockwise walk: kappa > pi (Fig. 4(c))
    assert s1["maxdist"]["all"]["kappa_min_rad"] == s1["maxdist"]["all"]["kappa_max_rad"] == pytest.approx(3.14159265)


def test_fusion_makes_the_measured_head_robust_to_outliers(s1):
    """Same noisy tracker (1 m outliers, dropouts): the raw measured head hits the stop, the fused one does not."""
    raw, fused = s1["fused_raw"]["after_startup"], s1["fused"]["after_startup"]
    assert raw["time_at_inner_stop_s"] > 0.1
    assert fused["time_at_inner_stop_s"] == 0.0 and fused["margin_m"] > 0.05
