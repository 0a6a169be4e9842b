"""UserModel as a component: signal table, bad parameters, bad inputs, start state, speed."""
import math

import pytest

from interface import InputError, ParameterError, UNITS
from interface.geometry import BOX_X_MAX, BOX_X_MIN, BOX_Y_MAX, BOX_Y_MIN, R_I, R_E
from user_model import NOISY_TRACKING, SCENARIOS, SIGNALS, UserModel, initial_state

REQUIRED_IN = {"x_E_x", "x_E_y", "v_E_x", "v_E_y"}
REQUIRED_OUT = {"x_head_x", "x_head_y", "x_head_meas_x", "x_head_meas_y", "head_valid",
                "x_hand_goal_x", "x_hand_goal_y", "F_U_x", "F_U_y", "s_walked", "psi",
                "v_walk_now", "walking_done"}
REQUIRED_PAR = {"path_kind", "path_length", "R", "c_x", "c_y", "direction", "phi0", "waypoints",
                "r_turn", "v_walk", "t_acc", "t_stand0", "hand_reach", "hand_lateral",
                "K_arm", "D_arm", "F_U_max", "r_body", "sigma_meas", "p_outlier", "outlier_size",
                "dropout_rate", "dropout_duration", "seed", "tracker_rate"}


def test_signal_table_complete_and_well_formed():
    by = {c: {s.name for s in SIGNALS if s.causality == c} for c in ("parameter", "input", "output")}
    assert REQUIRED_IN == by["input"]
    assert REQUIRED_OUT <= by["output"] and REQUIRED_PAR <= by["parameter"]
    for s in SIGNALS:
        assert len(s.description) > 20
        if s.type == "Real":
            assert s.unit in UNITS and s.min is not None and s.max is not None
            assert s.min <= s.start <= s.max
        elif s.causality == "parameter" and s.type == "Integer":
            assert s.min is not None and s.max is not None
        if s.type != "Real":
            assert s.unit == ""
    assert {s.name for s in SIGNALS if s.type == "Boolean"} >= {"head_valid", "walking_done"}


def test_default_outputs_at_t0_match_start_values():
    m = UserModel()
    for s in SIGNALS:
        if s.causality == "output" and s.name in ("x_head_x", "x_head_y", "x_hand_goal_x",
                                                   "x_hand_goal_y", "psi", "s_walked"):
            assert getattr(m, s.name) == pytest.approx(s.start, abs=1e-12), s.name


@pytest.mark.parametrize("name,value", [
    ("v_walk", -0.1), ("t_acc", -1.0), ("t_stand0", -1.0), ("p_outlier", 1.5),
    ("p_outlier", -0.1), ("dropout_rate", -0.5), ("dropout_duration", -1.0),
    ("sigma_meas", -0.01), ("K_arm", -1.0), ("F_U_max", -1.0), ("path_kind", 3),
    ("R", float("nan")), ("tracker_rate", -1.0), ("seed", -1), ("r_turn", -0.1),
])
def test_out_of_range_parameters_name_the_variable(name, value):
    with pytest.raises(ParameterError) as e:
        UserModel(**{name: value})
    assert e.value.name == name
    assert name in str(e.value)


def test_combination_errors():
    with pytest.raises(ParameterError) as e:
        UserModel(direction=0)
    assert e.value.name == "direction"
    with pytest.raises(ParameterError) as e:
        UserModel(yield_mode=1, yield_dist=0.1, held_back_dist=0.15)
    assert "yield_dist" in e.value.name
    with pytest.raises(ParameterError) as e:
        UserModel(no_such_parameter=1.0)
    assert e.value.name == "no_such_parameter"
    with pytest.raises(ParameterError) as e:
        UserModel(path_kind=1.5)
    assert e.value.name == "path_kind"


@pytest.mark.parametrize("name", sorted(REQUIRED_IN))
def test_nan_input_raises_input_error(name):
    m = UserModel()
    setattr(m, name, float("nan"))
    with pytest.raises(InputError) as e:
        m.do_step(0.0, 0.001)
    assert e.value.name == name


def test_initial_state_places_ee_at_hand_goal_and_ppu_ahead():
    for key, p in SCENARIOS.items():
        st = initial_state(p)
        m = UserModel(**p)
        assert st["x_head_x"] == m.x_head_x and st["x_head_y"] == m.x_head_y
        assert (st["x_E_x"], st["x_E_y"]) == (m.x_hand_goal_x, m.x_hand_goal_y)
        c, s = math.cos(st["psi"]), math.sin(st["psi"])
        lat = p.get("hand_lateral", 0.0)
        # hand goal: reach ahead, lateral to the left, no wander at t = 0
        assert st["x_E_x"] == pytest.approx(st["x_head_x"] + m.hand_reach * c - lat * s)
        assert st["x_E_y"] == pytest.approx(st["x_head_y"] + m.hand_reach * s + lat * c)
        # PPU inside its box and within the manipulator's annulus
        assert BOX_X_MIN <= st["x_L_x"] <= BOX_X_MAX and BOX_Y_MIN <= st["x_L_y"] <= BOX_Y_MAX
        assert R_I < st["r_L"] < R_E
        if not st["x_L_clipped"]:
            assert st["r_L"] == pytest.approx(0.805)
            # ahead: EE between head and PPU, collinear along the heading
            assert (st["x_L_x"] - st["x_E_x"]) * c + (st["x_L_y"] - st["x_E_y"]) * s == pytest.approx(0.805)


def test_scenarios_walk_to_the_end_inside_the_floor():
    for key, p in SCENARIOS.items():
        m = UserModel(**dict(p, **NOISY_TRACKING))
        t, dt = 0.0, 0.01
        while not m.walking_done:
            m.x_E_x, m.x_E_y = m.x_hand_goal_x, m.x_hand_goal_y
            m.do_step(t, dt)
            t += dt
            assert m.r_body <= m.x_head_x <= 4.0 - m.r_body + 1e-9
            assert m.r_body <= m.x_head_y <= 4.0 - m.r_body + 1e-9
        assert m.s_walked == pytest.approx(m.path.length)
