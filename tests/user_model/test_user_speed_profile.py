"""Speed profile: from standstill to v_walk and back to standstill at the path end."""
import numpy as np
import pytest

from user_model import SpeedProfile, UserModel


@pytest.mark.parametrize("L,v,ta,t0", [(20.0, 0.8, 2.0, 1.0), (5.0, 1.2, 0.5, 0.0),
                                       (1.0, 0.8, 2.0, 0.5), (3.0, 0.8, 0.0, 0.0)])
def test_profile_starts_and_ends_at_rest_and_walks_the_length(L, v, ta, t0):
    p = SpeedProfile(L, v, ta, t0)
    t = np.linspace(0.0, p.t_end + 2.0, 200001)
    sv = np.array([p.at(ti) for ti in t])
    s, vel = sv[:, 0], sv[:, 1]
    assert vel[0] == 0.0 and s[0] == 0.0
    assert vel[-1] == 0.0 and s[-1] == pytest.approx(L, abs=1e-12)
    assert np.all(vel[t <= t0] == 0.0)                       # standing at the start
    assert np.all(np.diff(s) >= -1e-12)                      # never walks backwards
    # s is the integral of v (trapezoid)
    assert np.trapezoid(vel, t) == pytest.approx(L, rel=1e-6 if ta > 0 else 1e-4)  # steps at ta = 0
    if v * ta <= L:
        assert vel.max() == pytest.approx(v, rel=1e-9)       # reaches v_walk
    else:
        assert vel.max() <= v                                # too short to cruise: lower peak
    assert vel.max() <= v + 1e-12
    assert p.done(p.t_end) and not p.done(p.t_end - 1e-6)


def test_ramp_is_smooth():
    p = SpeedProfile(20.0, 0.8, 2.0, 1.0)
    t = np.linspace(0.0, p.t_end, 100001)
    v = np.array([p.at(ti)[1] for ti in t])
    a = np.diff(v) / np.diff(t)
    # raised cosine: peak acceleration pi v / (2 t_acc), no jumps in acceleration
    assert np.abs(a).max() == pytest.approx(np.pi * 0.8 / 4.0, rel=1e-3)
    assert np.abs(np.diff(a)).max() < 1e-3


def test_zero_speed_means_standing():
    p = SpeedProfile(20.0, 0.0, 2.0, 1.0)
    assert p.at(100.0) == (0.0, 0.0) and not p.done(1e9)


def test_model_walk_outputs_follow_profile():
    m = UserModel(wander_lat_amp=0.0, wander_fa_amp=0.0)
    dt = 0.01
    t = 0.0
    vmax = 0.0
    while not m.walking_done:
        m.do_step(t, dt)
        t += dt
        vmax = max(vmax, m.v_walk_now)
        assert t < 40.0
    assert vmax == pytest.approx(m.v_walk, rel=1e-3)
    assert m.s_walked == pytest.approx(m.path_length)
    assert m.v_walk_now == 0.0
    # S1 on R = 1.5: heading turned by L / R
    assert m.psi == pytest.approx(m.path_length / m.R)
    assert t == pytest.approx(m.profile.t_end, abs=dt)
