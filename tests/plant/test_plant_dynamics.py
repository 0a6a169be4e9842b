"""Closed-box physics of the plant, lumped arm model: end stops, rest, momentum, step-size independence.

Secs. II, IV.A.  The linkage (the default arm model) has its own tests in test_plant_linkage.py;
the box stops are tested here on both.
"""
import functools
import math

import numpy as np
import pytest

from interface import geometry as g
from plant import Plant

Lumped = functools.partial(Plant, arm_model=0)


def kinetic_energy(p):
    s = p.true_state()
    vL, vE = s["v_L"], s["v_E"]
    return 0.5 * (p.m_Lx * vL[0] ** 2 + p.m_Ly * vL[1] ** 2 + p.m_E * (vE[0] ** 2 + vE[1] ** 2))


def true_r(p):
    s = p.true_state()
    return math.hypot(s["x_E"][0] - s["x_L"][0], s["x_E"][1] - s["x_L"][1])


def run(p, T, dt, inputs=None, record=None):
    """Step ``p`` from 0 to T; ``inputs(p, t_mid)`` sets inputs, ``record(p)`` samples after each step."""
    n = int(round(T / dt))
    out = []
    for k in range(n):
        t = k * dt
        if inputs is not None:
            inputs(p, t + 0.5 * dt)
        p.do_step(t, dt)
        if record is not None:
            out.append(record(p))
    return out


@pytest.mark.parametrize("dt", [1e-3, 1e-2])
@pytest.mark.parametrize("direction, stop", [(-1.0, "outer"), (+1.0, "inner")])
def test_radial_force_drives_ee_to_the_stop_and_it_stays(dt, direction, stop):
    # EE starts at r = 0.805 towards -x; F = 100 N along -x pushes outward, along +x inward
    p = Lumped()
    F = p.F_E_max                                   # the largest force the actuator gives (150 N)
    p.F_E_cmd_x = direction * F
    T = 3.0
    rec = run(p, T, dt, record=lambda q: (true_r(q), kinetic_energy(q), q.at_outer_stop, q.at_inner_stop,
                                          math.hypot(*q.true_state()["v_E"])))
    r = np.array([x[0] for x in rec])
    ke = np.array([x[1] for x in rec])
    speed = np.array([x[4] for x in rec])
    target = p.r_e if stop == "outer" else p.r_i
    # never beyond the stop by more than one sub-step of travel at the impact speed
    travel = abs(target - g.R_OPT_PAPER)
    v_impact = math.sqrt(2.0 * F * (1.0 / p.m_E + 1.0 / p.m_Ly) * travel)   # upper bound, no friction
    if stop == "outer":
        assert r.max() <= p.r_e + min(v_impact * p.dt_sub_max, 1e-3)      # hard stops: at most 1 mm past
    else:
        assert r.min() >= p.r_i - min(v_impact * p.dt_sub_max, 1e-3)
    # the last second: at the stop within 1 mm, flag set
    last = slice(int(2.0 / dt), None)
    assert np.all(np.abs(r[last] - target) < 1e-3)
    assert all(x[2] for x in rec[last]) if stop == "outer" else all(x[3] for x in rec[last])
    # no energy blow-up: the actuator does at most F * travel of work (the stop is inelastic)
    assert ke.max() <= F * travel * 1.01
    # once on the stop the motion decays (PPU friction)
    i_hit = int(np.argmax(np.abs(r - target) < 1e-3))
    assert speed[-1] < 0.2 * speed[i_hit:].max()
    assert ke[-1] < ke[int(1.5 / dt)]


@pytest.mark.parametrize("arm_model", [0, 1])
@pytest.mark.parametrize("dt", [1e-3, 1e-2])
def test_ppu_commanded_beyond_its_box_stops_at_the_box(dt, arm_model):
    p = Plant(arm_model=arm_model)
    p.F_L_cmd_x, p.F_L_cmd_y = 5000.0, -5000.0       # clipped to +-1000 N
    xs = run(p, 3.0, dt, record=lambda q: (q.true_state()["x_L"], q.ppu_at_limit, q.x_L_x, q.x_L_y))
    x = np.array([s[0] for s in xs])
    # hard stops: at most 1 mm past the box under the PPU's force limit (the impact speed is ~4 m/s,
    # one 1 ms sub-step of travel would be 4 mm)
    assert x[:, 0].max() <= p.x_L_max + 1e-3
    assert x[:, 1].min() >= p.y_L_min - 1e-3
    assert x[-1, 0] == pytest.approx(p.x_L_max, abs=5e-4)
    assert x[-1, 1] == pytest.approx(p.y_L_min, abs=5e-4)
    assert xs[-1][1] is True
    assert xs[-1][2] == pytest.approx(p.x_L_max, abs=5e-4)   # encoder reading
    assert p.F_L_act_x == 1000.0 and p.F_L_act_y == -1000.0
    # released: the PPU leaves the stop again and the flag clears
    p.F_L_cmd_x, p.F_L_cmd_y = -300.0, 300.0
    run(p, 0.5, dt)
    assert p.ppu_at_limit is False
    assert p.x_L_min < p.x_L_x < p.x_L_max and p.y_L_min < p.x_L_y < p.y_L_max


def test_ppu_started_on_a_corner_flags_the_limit():
    p = Lumped(x_L0_x=g.BOX_X_MIN, x_L0_y=g.BOX_Y_MAX, x_E0_x=g.BOX_X_MIN + 0.805, x_E0_y=g.BOX_Y_MAX)
    assert p.ppu_at_limit is True
    run(p, 0.2, 1e-3)
    assert p.true_state()["x_L"] == (g.BOX_X_MIN, g.BOX_Y_MAX)


@pytest.mark.parametrize("dt", [1e-3, 1e-2])
def test_zero_commands_leave_everything_exactly_at_rest(dt):
    p = Lumped()
    s0 = p.true_state()
    out0 = {k: v for k, v in p.values("output").items() if not k.startswith("F_H")}
    run(p, 1.0, dt)
    assert p.true_state() == s0
    assert s0["v_L"] == (0.0, 0.0) and s0["v_E"] == (0.0, 0.0)
    out1 = {k: v for k, v in p.values("output").items() if not k.startswith("F_H")}
    assert out1 == out0


def test_user_body_is_a_sensor_not_an_obstacle():
    p = Lumped(force_noise_std=0.0)
    s0 = p.true_state()
    p.x_head_x, p.x_head_y = 2.0, 2.0          # body right on the PPU
    run(p, 0.1, 1e-3)
    assert p.true_state() == s0
    assert p.user_contact is True and p.clearance_ppu < 0.0


def test_static_hand_force_read_back_by_the_force_sensor():
    std, n = 0.1, 3000
    p = Lumped(force_noise_std=std, seed=11)
    p.F_U_x, p.F_U_y = 8.0, -5.0
    p.F_E_cmd_x, p.F_E_cmd_y = -8.0, 5.0        # controller holds the handle still
    f = np.array(run(p, n * 1e-3, 1e-3, record=lambda q: (q.F_H_x, q.F_H_y)))
    mean = f.mean(axis=0)
    assert abs(mean[0] - (-8.0)) < 3 * std / math.sqrt(n)
    assert abs(mean[1] - 5.0) < 3 * std / math.sqrt(n)
    assert f.std(axis=0) == pytest.approx([std, std], rel=0.1)
    assert p.true_state()["v_E"] == (0.0, 0.0)


def test_internal_actuator_force_conserves_momentum():
    # zero friction, no stop hit: the manipulator force and its reaction are internal
    p = Lumped(c_Lx=0.0, c_Ly=0.0, c_E=0.0)

    def inputs(q, t):
        q.F_E_cmd_x = 20.0 * math.cos(2 * math.pi * 0.8 * t)
        q.F_E_cmd_y = 15.0 * math.cos(2 * math.pi * 1.1 * t)

    def momentum(q):
        s = q.true_state()
        return (q.m_E * s["v_E"][0] + q.m_Lx * s["v_L"][0],
                q.m_E * s["v_E"][1] + q.m_Ly * s["v_L"][1], true_r(q), q.m_E * math.hypot(*s["v_E"]))

    rec = np.array(run(p, 2.0, 1e-3, inputs, momentum))
    assert np.all(rec[:, 2] > p.r_i + 1e-3) and np.all(rec[:, 2] < p.r_e - 1e-3)
    p_ee = rec[:, 3].max()
    assert p_ee > 1.0                                  # the EE moved: momentum of order 1 kg m/s
    assert np.max(np.abs(rec[:, :2])) < 1e-9 * p_ee   # ... while the total stays zero


def test_1ms_and_10ms_communication_steps_agree():
    # smooth, zero-mean-velocity force profiles, sampled at mid-step; no stop is hit
    def inputs(q, t):
        q.F_E_cmd_x = 10.0 * math.cos(math.pi * t)
        q.F_E_cmd_y = -8.0 * math.cos(0.8 * math.pi * t)
        q.F_L_cmd_x = 60.0 * math.cos(0.6 * math.pi * t)
        q.F_L_cmd_y = -50.0 * math.cos(math.pi * t)
        q.F_U_x = 3.0 * math.cos(1.2 * math.pi * t)

    a, b = Lumped(force_noise_std=0.0), Lumped(force_noise_std=0.0)
    ra = run(a, 2.0, 1e-3, inputs, lambda q: (q.true_state(), true_r(q)))[9::10]
    rb = run(b, 2.0, 1e-2, inputs, lambda q: (q.true_state(), true_r(q)))
    assert len(ra) == len(rb) == 200
    assert all(a.r_i + 0.01 < x[1] < a.r_e - 0.01 for x in ra)
    for (sa, _), (sb, _) in zip(ra, rb):
        for key in ("x_L", "x_E"):
            assert np.allclose(sa[key], sb[key], rtol=0.0, atol=5e-5), key
        for key in ("v_L", "v_E"):
            assert np.allclose(sa[key], sb[key], rtol=0.0, atol=1e-4), key
    # the motion is not trivial
    assert max(math.dist(s["x_E"], ra[0][0]["x_E"]) for s, _ in ra) > 0.1
    assert max(math.dist(s["x_L"], ra[0][0]["x_L"]) for s, _ in ra) > 0.05
