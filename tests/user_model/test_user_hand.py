"""Hand goal and arm impedance (F_U = K (x_goal - x_E) + D (v_goal - v_E), saturated)."""
import math

import numpy as np
import pytest

from user_model import HandGoal, UserModel, arm_force


def standing_user(**kw):
    kw = dict(dict(t_stand0=100.0, wander_lat_amp=0.0, wander_fa_amp=0.0), **kw)
    return UserModel(**kw)


def test_hand_goal_ahead_and_to_the_left():
    h = HandGoal(0.45, 0.4, 0.0, 0.0, 0.0, 0.0)
    gx, gy, _, _ = h.at(0.0, 1.0, 1.0, math.pi / 2, 0.0, 0.0)     # facing +y: left is -x
    assert (gx, gy) == pytest.approx((1.0 - 0.4, 1.45))


def test_hand_goal_velocity_is_derivative():
    h = HandGoal(0.45, 0.3, 0.03, 0.5, 0.02, 0.9)
    # a user on a circle of radius 1.5 at 0.8 m/s
    R, v = 1.5, 0.8
    def state(t):
        psi = v * t / R
        return (1.5 * math.sin(psi), -1.5 * math.cos(psi), psi, v, v / R)
    for t in (0.1, 1.3, 2.7):
        g = np.array(h.at(t, *state(t)))
        e = 1e-6
        gp, gm = np.array(h.at(t + e, *state(t + e))), np.array(h.at(t - e, *state(t - e)))
        num = (gp[:2] - gm[:2]) / (2 * e)
        assert g[2:] == pytest.approx(num, abs=1e-6)


def test_held_back_hand_pushes_forward_with_K_arm():
    m = standing_user()
    gx, gy = m.x_hand_goal_x, m.x_hand_goal_y          # 0.45 m ahead, user faces +x
    d = 0.1                                            # handle held 10 cm behind the goal
    m.x_E_x, m.x_E_y, m.v_E_x, m.v_E_y = gx - d, gy, 0.0, 0.0
    m.do_step(0.0, 0.001)
    assert m.F_U_x == pytest.approx(m.K_arm * d) and m.F_U_y == pytest.approx(0.0, abs=1e-12)
    assert m.e_hand == pytest.approx(d) and not m.held_back      # 0.1 < 0.15 m
    # handle moving away at 0.2 m/s: damping adds -D v
    m.v_E_x = 0.2
    m.do_step(0.001, 0.001)
    assert m.F_U_x == pytest.approx(m.K_arm * d - m.D_arm * 0.2)


def test_force_saturates_in_direction_and_flags_held_back():
    m = standing_user()
    gx, gy = m.x_hand_goal_x, m.x_hand_goal_y
    m.x_E_x, m.x_E_y = gx - 0.3, gy - 0.4               # 0.5 m off: 100 N unsaturated
    m.do_step(0.0, 0.001)
    assert math.hypot(m.F_U_x, m.F_U_y) == pytest.approx(m.F_U_max)
    assert m.F_U_x / m.F_U_y == pytest.approx(0.3 / 0.4)
    assert m.F_U_x > 0 and m.F_U_y > 0                  # pulls the handle toward the goal
    assert m.held_back


def test_arm_force_function_signs():
    fx, fy = arm_force(1.0, 0.0, 0.0, 0.0, 0.9, 0.0, 0.0, 0.0, 200.0, 20.0, 60.0)
    assert (fx, fy) == pytest.approx((20.0, 0.0))
    fx, fy = arm_force(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 200.0, 20.0, 0.0)
    assert (fx, fy) == (0.0, 0.0)


def test_no_direct_feedthrough():
    m = standing_user()
    m.do_step(0.0, 0.001)
    before = m.values("output")
    m.x_E_x += 0.2
    m.v_E_y = 1.0
    assert m.values("output") == before                 # inputs act only in the next step
    m.do_step(0.001, 0.001)
    assert m.F_U_x != before["F_U_x"]


def test_yielding_user_stops_when_held_back():
    m = UserModel(t_stand0=0.0, yield_mode=1, wander_lat_amp=0.0, wander_fa_amp=0.0)
    dt, t = 0.01, 0.0
    x_hold = m.x_hand_goal_x, m.x_hand_goal_y           # the device refuses to move
    for _ in range(2000):
        m.x_E_x, m.x_E_y = x_hold
        m.do_step(t, dt)
        t += dt
    # stops where the hand is yield_dist ahead of the handle, well before the path end
    assert m.v_walk_now == pytest.approx(0.0, abs=1e-6)
    assert m.e_hand == pytest.approx(m.yield_dist, abs=0.01)
    assert m.s_walked < 1.0 and not m.walking_done
    # the free-walking user walks on regardless
    f = UserModel(t_stand0=0.0, wander_lat_amp=0.0, wander_fa_amp=0.0)
    t = 0.0
    for _ in range(2000):
        f.x_E_x, f.x_E_y = x_hold
        f.do_step(t, dt)
        t += dt
    assert f.s_walked > 10.0


def test_hand_goal_on_s1_circles_at_radius_sqrt_R2_plus_reach2():
    # a point held rigidly `reach` ahead on the tangent of a circle of radius R
    m = UserModel(wander_lat_amp=0.0, wander_fa_amp=0.0)
    t, dt = 0.0, 0.01
    speeds = []
    while not m.walking_done:
        m.do_step(t, dt)
        t += dt
        r = math.hypot(m.x_hand_goal_x - m.c_x, m.x_hand_goal_y - m.c_y)
        assert r == pytest.approx(math.hypot(m.R, m.hand_reach), abs=1e-12)
        speeds.append((math.hypot(m.v_hand_goal_x, m.v_hand_goal_y), m.v_walk_now))
    # and moves faster than the body by the ratio of the radii
    for vg, v in speeds:
        assert vg == pytest.approx(v * math.hypot(m.R, m.hand_reach) / m.R, abs=1e-12)
