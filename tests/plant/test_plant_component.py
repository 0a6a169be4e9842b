"""The Plant as a component: signal table, parameters, inputs, outputs, determinism, cost."""
import math

import numpy as np
import pytest

from interface import InputError, ParameterError, UNITS
from interface import geometry as g
from plant import SIGNALS, Plant

REQUIRED = {
    "input": ["F_L_cmd_x", "F_L_cmd_y", "F_E_cmd_x", "F_E_cmd_y", "F_U_x", "F_U_y", "x_head_x", "x_head_y"],
    "output": ["x_L_x", "x_L_y", "v_L_x", "v_L_y", "x_E_x", "x_E_y", "v_E_x", "v_E_y", "F_H_x", "F_H_y",
               "r", "at_inner_stop", "at_outer_stop", "ppu_at_limit", "clearance_user", "user_contact"],
    "parameter": ["l1", "l2", "m_E", "F_E_max", "encoder_resolution", "force_noise_std", "seed", "r_body",
                  "x_L_min", "x_L_max", "y_L_min", "y_L_max", "x_L0_x", "x_L0_y", "x_E0_x", "x_E0_y"],
}


def test_signal_table_is_complete_and_well_formed():
    by = {c: {s.name: s for s in SIGNALS if s.causality == c} for c in REQUIRED}
    for c, names in REQUIRED.items():
        for n in names:
            assert n in by[c], f"missing {c} {n}"
    for s in SIGNALS:
        if s.type == "Real":
            assert s.unit in UNITS and s.min is not None and s.max is not None, s.name
            assert s.min <= s.start <= s.max, s.name
        else:
            assert s.unit == ""
        if s.causality == "parameter":
            assert s.min is not None and s.max is not None, s.name
        assert len(s.description) > 20
    for n in ("at_inner_stop", "at_outer_stop", "ppu_at_limit", "user_contact"):
        assert by["output"][n].type == "Boolean"


def test_defaults_follow_the_paper():
    p = Plant()
    assert (p.l1, p.l2, p.m_E, p.F_E_max, p.encoder_resolution) == (0.285, 0.708, 12.0, 150.0, 1e-4)
    assert p.r_i == pytest.approx(0.423) and p.r_e == pytest.approx(0.993)
    assert (p.x_L_min, p.x_L_max, p.y_L_min, p.y_L_max) == (0.75, 3.25, 0.25, 3.75)
    assert (p.x_L_max - p.x_L_min, p.y_L_max - p.y_L_min) == (2.5, 3.5)     # Sec. IV.B box
    assert p.r == pytest.approx(g.R_OPT_PAPER, abs=1e-4)                      # starts at r_opt
    # F_E_max / m_E is the paper's EE acceleration limit 12.5 m/s^2
    assert p.F_E_max / p.m_E == pytest.approx(g.A_E_MAX)


def test_initial_outputs_from_parameters_and_no_feed_through():
    p = Plant(x_L0_x=1.5, x_L0_y=2.5, x_E0_x=1.5, x_E0_y=3.2)
    assert (p.x_L_x, p.x_L_y) == pytest.approx((1.5, 2.5))
    assert (p.x_E_x, p.x_E_y) == pytest.approx((1.5, 3.2))
    assert p.r == pytest.approx(0.7, abs=2e-4)
    assert (p.v_E_x, p.v_E_y, p.F_H_x, p.F_H_y) == (0.0, 0.0, 0.0, 0.0)
    # setting inputs does not change outputs until a step is taken
    p.F_U_x, p.F_E_cmd_y, p.F_L_cmd_x = 10.0, 50.0, 300.0
    assert (p.F_H_x, p.v_E_y, p.v_L_x) == (0.0, 0.0, 0.0)
    p.do_step(0.0, 1e-3)
    assert p.F_H_x == pytest.approx(-10.0, abs=1.0)
    assert p.v_E_y > 0 and p.v_L_x > 0


def test_encoder_outputs_are_quantised():
    p = Plant()
    p.F_E_cmd_x, p.F_E_cmd_y, p.F_L_cmd_y = 13.0, -7.0, 55.0
    q = p.encoder_resolution
    for k in range(50):
        p.do_step(k * 1e-3, 1e-3)
        s = p.true_state()
        for name, true in (("x_L_x", s["x_L"][0]), ("x_L_y", s["x_L"][1]),
                           ("x_E_x", s["x_E"][0]), ("x_E_y", s["x_E"][1])):
            v = getattr(p, name)
            assert abs(v - true) <= q / 2 + 1e-12
            assert abs(v / q - round(v / q)) < 1e-6
        assert p.r == pytest.approx(math.hypot(p.x_E_x - p.x_L_x, p.x_E_y - p.x_L_y))
        assert abs(p.v_E_x - s["v_E"][0]) <= p.velocity_resolution / 2 + 1e-12


def test_actuator_forces_are_clipped():
    p = Plant(arm_model=0)
    p.F_E_cmd_x, p.F_E_cmd_y = 300.0, -400.0       # |F| = 500 N > 150 N
    p.F_L_cmd_x, p.F_L_cmd_y = -2500.0, 700.0
    p.do_step(0.0, 1e-3)
    assert math.hypot(p.F_E_act_x, p.F_E_act_y) == pytest.approx(150.0)
    assert (p.F_E_act_x / 150.0, p.F_E_act_y / 150.0) == pytest.approx((0.6, -0.8))
    assert (p.F_L_act_x, p.F_L_act_y) == (-1000.0, 700.0)


def test_clearance_outputs():
    p = Plant(x_L0_x=2.0, x_L0_y=2.0, x_E0_x=1.195, x_E0_y=2.0)
    p.x_head_x, p.x_head_y = 2.0, 3.0                 # 1 m from the PPU, beside the links
    p.do_step(0.0, 1e-3)
    assert p.clearance_ppu == pytest.approx(1.0 - p.r_body - p.r_ppu_body)
    assert p.clearance_user == min(p.clearance_ppu, p.clearance_links)
    assert p.user_contact is False
    p.x_head_x, p.x_head_y = 1.6, 2.0                 # on the line PPU-EE, between the links
    p.do_step(1e-3, 1e-3)
    assert p.user_contact is True and p.clearance_links < 0


@pytest.mark.parametrize("params, name", [
    ({"l1": 0.708, "l2": 0.708}, "l1"),
    ({"l1": 0.8, "l2": 0.7}, "l1"),
    ({"x_L_max": 4.5}, "x_L_max"),
    ({"y_L_min": -0.1}, "y_L_min"),
    ({"x_L_min": 3.3, "x_L0_x": 3.3}, "x_L_min"),
    ({"y_L_min": 2.0, "y_L_max": 2.0, "x_L0_y": 2.0, "x_E0_y": 2.0}, "y_L_min"),
    ({"m_E": 0.0}, "m_E"),
    ({"m_Lx": -5.0}, "m_Lx"),
    ({"m_Lx": 50.0, "m_Ly": 60.0}, "m_Lx"),
    ({"F_E_max": 0.0}, "F_E_max"),
    ({"F_L_max_y": 0.0}, "F_L_max_y"),
    ({"x_L0_x": 0.5, "x_E0_x": 1.2}, "x_L0_x"),
    ({"x_L0_y": 3.9, "x_E0_y": 3.9}, "x_L0_y"),
    ({"x_E0_x": 2.0 - 0.3}, "x_E0_x"),      # r = 0.3 < r_i
    ({"x_E0_x": 2.0 - 1.0}, "x_E0_x"),      # r = 1.0 > r_e
    ({"encoder_resolution": -1e-4}, "encoder_resolution"),
    ({"c_Lx": 1e5, "dt_sub_max": 0.01}, "c_Lx"),
    ({"nonsense": 1.0}, "nonsense"),
    ({"arm_model": 1, "m_link1": 0.0}, "m_link1"),
    ({"arm_model": 1, "tau_max": 0.0}, "tau_max"),
    ({"arm_model": 1, "m_handle": 0.0}, "m_handle"),       # a massless pymunk body: every step would fail
    ({"arm_model": 1, "stop_margin": 0.05, "l1": 0.04, "l2": 0.1, "x_E0_x": 1.9}, "stop_margin"),
    ({"arm_model": 1, "x_E0_x": 2.0 - 0.9925}, "x_E0_x"),    # r inside r_e but beyond the stretched stop
    ({"arm_model": 1, "J_motor": 0.0, "dt_sub_max": 0.005}, "tau_max"),   # explicit speed limit unstable
    ({"arm_model": 2}, "arm_model"),
])
def test_bad_parameters_raise_parameter_error_naming_the_variable(params, name):
    with pytest.raises(ParameterError) as err:
        Plant(**params)
    assert name in err.value.name
    assert name in str(err.value)


@pytest.mark.parametrize("name", ["F_L_cmd_x", "F_E_cmd_y", "F_U_x", "x_head_y"])
def test_nan_input_raises_input_error_naming_it(name):
    p = Plant()
    setattr(p, name, float("nan"))
    with pytest.raises(InputError) as err:
        p.do_step(0.0, 1e-3)
    assert err.value.name == name and name in str(err.value)


def _trace(seed, n=300):
    p = Plant(seed=seed)
    out = []
    for k in range(n):
        t = k * 1e-3
        p.F_U_x, p.F_U_y = 5.0 * math.sin(3 * t), 2.0
        p.F_E_cmd_x = 20.0 * math.cos(2 * t)
        p.do_step(t, 1e-3)
        out.append(tuple(p.values("output").values()))
    return out


def test_same_seed_gives_identical_outputs():
    assert _trace(3) == _trace(3)
    i = [s.name for s in SIGNALS if s.causality == "output"].index("F_H_x")
    a, b = np.array([o[i:i + 2] for o in _trace(3)]), np.array([o[i:i + 2] for o in _trace(4)])
    assert not np.array_equal(a, b)        # F_H noise differs with the seed
