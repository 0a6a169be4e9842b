"""The walk alone as the bounds see it (cosim.battery.samples): a probe and an overridden walk are the walks
the battery runs, not the walks they were changed from."""
from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.battery.samples import walk_parameters, walk_samples
from cosim.errors import CosimError
from interface import geometry as g


def _speed(w, t0, t1):
    """The head's mean speed between t0 and t1 (path length / time), m/s."""
    k = (w["t"] >= t0) & (w["t"] <= t1)
    return float(np.hypot(*np.diff(w["head"][k], axis=0).T).sum() / (t1 - t0))


def test_a_probe_is_sampled_on_its_own_path_starting_at_its_own_start():
    # square_small: the battery's 2 m square changed to a 1 m square about the floor centre
    w = walk_samples("square_small")
    base = walk_samples("square_ccw")
    corners = [(1.5, 1.5), (2.5, 1.5), (2.5, 2.5), (1.5, 2.5)]
    for c in corners:       # the head passes each waypoint within the corner's rounding (r_turn 0.3 m)
        assert np.hypot(*(w["head"] - c).T).min() < 0.3
        assert np.hypot(*(base["head"] - c).T).min() > 0.3
    # the user starts holding the handle: the handle's start is the hand goal at t = 0, the PPU r_opt from it
    ppu, handle = map(np.asarray, w["start"])
    assert np.hypot(*(handle - w["hand"][0])) < 1e-9
    assert math.hypot(*(ppu - handle)) == pytest.approx(g.R_OPT_PAPER, abs=1e-9)
    # the battery runs a probe to its own stop time
    from cosim.model.probes import stop_time

    assert w["duration"] == stop_time("square_small") != base["duration"]


def test_an_override_changes_the_walk_the_bound_sees():
    slow = walk_samples("square_ccw", overrides=["UserModel.v_walk=0.4"])
    assert _speed(slow, 3.0, 5.0) == pytest.approx(0.4, rel=0.05)
    assert _speed(walk_samples("square_ccw"), 3.0, 5.0) == pytest.approx(0.8, rel=0.05)
    # the body the bound keeps clear of is the user's: the plant's r_body follows the user's
    fat = walk_samples("square_ccw", overrides={"UserModel": {"r_body": 0.3}})
    assert fat["r_body"] == fat["arm"].r_body == 0.3
    # the device's geometry as the run has it
    p = walk_parameters("square_ccw", ["Plant.l2=0.75", "Plant.x_L_max=3.0"])
    from cosim.battery.samples import arm_of

    a = arm_of(p)
    assert (a.l2, a.box[1]) == (0.75, 3.0)


@pytest.mark.parametrize("bad, named", [
    (["UserModel.no_such=1"], "no_such"),
    (["NoSuch.x=1"], "NoSuch"),
    (["UserModel.v_walk=fast"], "v_walk"),
    (["v_walk=1"], "Component.name=value"),
])
def test_bad_overrides_are_refused_naming_what_is_wrong(bad, named):
    with pytest.raises(CosimError, match=named):
        walk_parameters("square_ccw", bad)


def test_an_unknown_walk_is_refused_with_the_names_there_are():
    with pytest.raises(CosimError, match="square_small"):
        walk_samples("no_such_walk")


def test_a_value_the_user_model_refuses_is_one_error_naming_it_and_its_range():
    with pytest.raises(CosimError, match=r"v_walk = -1.*\[0\.0, 2\.5\]"):
        walk_parameters("square_ccw", ["UserModel.v_walk=-1"])


@pytest.mark.parametrize("bad, named", [
    (["Plant.l1=0"], r"l1 = 0\.0"),                        # outside its range
    (["Plant.l1=0.8"], "l1 < l2"),                         # the five-bar needs l1 < l2
    (["Plant.x_L_max=0.5"], "min < max"),                   # an inverted box
])
def test_a_device_the_plant_refuses_is_refused_for_the_bound_too(bad, named):
    with pytest.raises(CosimError, match=named):
        walk_samples("circle_r15_ccw", overrides=bad)
