"""TargetEnvironment component: walls through Motion Compression, proxy drift, errors."""
import math

import numpy as np
import pytest

from environment import TargetEnvironment
from environment.signals import SIGNALS
from environment.walls import parse_walls, wall_force
from interface import InputError, ParameterError

R, C = 1.5, (2.0, 2.0)
DT = 1e-3


def circle_point(rho, phi):
    return C[0] + rho * math.cos(phi), C[1] + rho * math.sin(phi)


def drive(env, x, y, vx=0.0, vy=0.0, t=0.0):
    env.x_E_x, env.x_E_y, env.v_E_x, env.v_E_y = x, y, vx, vy
    env.do_step(t, DT)


def test_identity_wall_in_user_frame():
    """mapping 0: the wall lives on the floor; pushes along its normal only when penetrated."""
    env = TargetEnvironment(mapping=0, walls="1,3,3,3", k_wall=2000.0, d_wall=20.0)
    # wall direction +x, normal (left) +y: free above y = 3, solid below
    drive(env, 2.0, 3.1)
    assert (env.F_ref_x, env.F_ref_y, env.contact) == (0.0, 0.0, False)
    drive(env, 2.0, 2.96, 0.0, -0.1)
    assert env.contact
    assert env.F_ref_x == 0.0
    assert env.F_ref_y == pytest.approx(2000.0 * 0.04 + 20.0 * 0.1)
    assert (env.x_proxy_x, env.x_proxy_y) == (2.0, 2.96)
    assert env.penetration == pytest.approx(0.04)


@pytest.mark.parametrize("direction", [1, -1])
def test_straight_target_wall_is_an_arc_in_user_frame(direction):
    """A wall along the target path at d = 0.3 (free side toward the path) is felt on the circle
    of radius R - dir*0.3 about the centre, pushing radially back toward the user path."""
    d_w = 0.3
    walls = f"20,{d_w},-1,{d_w}"          # direction -X: its left (the free side) is -Y, the path side
    env = TargetEnvironment(mapping=1, direction=direction, walls=walls, x_E0_x=2.0, x_E0_y=0.5)
    rho_wall = R - direction * d_w
    phi0 = env.phi0
    steps = 4000
    for k in range(steps):
        s = 19.0 * k / (steps - 1)           # 2 laps of the circle
        phi = phi0 + direction * s / R
        # 3 cm into the wall: toward the wall side means radius change of -dir*0.03
        x, y = circle_point(rho_wall - direction * 0.03, phi)
        drive(env, x, y, t=k * DT)
        assert env.contact
        assert env.s_proxy == pytest.approx(s, abs=1e-9)
        # force radial, magnitude k * 0.03, pointing back toward the path (rho -> R)
        rx, ry = math.cos(phi), math.sin(phi)
        Fr = env.F_ref_x * rx + env.F_ref_y * ry
        Ft = -env.F_ref_x * ry + env.F_ref_y * rx
        assert abs(Ft) < 1e-9
        assert Fr == pytest.approx(direction * 2000.0 * 0.03, rel=1e-9)
    # the wall surface is the circle rho_wall: 1 mm on the free side nothing is felt
    for phi in np.linspace(0, 4 * math.pi, 200):
        drive(env, *circle_point(rho_wall + direction * 0.001, phi0 + direction * phi))
        assert not env.contact and env.F_ref_x == 0.0 and env.F_ref_y == 0.0


def test_walking_20m_unwraps_and_tracks_distance():
    """S1: 20 m along the target path on a 1.5 m circle (2.1 laps) at 1.2 m/s and 1 kHz."""
    env = TargetEnvironment(mapping=1, x_E0_x=2.0, x_E0_y=0.5)
    v = 1.2
    n = int(20.0 / v / DT)
    for k in range(n):
        s = v * (k + 1) * DT
        phi = env.phi0 + s / R
        x, y = circle_point(R - 0.1 * math.sin(s), phi)
        drive(env, x, y, -v * math.sin(phi), v * math.cos(phi), t=k * DT)
    assert env.s_proxy == pytest.approx(v * n * DT, abs=1e-9)
    assert env.d_proxy == pytest.approx(0.1 * math.sin(v * n * DT), abs=1e-9)
    assert (env.x_proxy_x, env.x_proxy_y) == pytest.approx((env.s_proxy, env.d_proxy), abs=1e-12)


def test_power_consistency_of_rendered_force():
    """Wall across the target path: F_ref . v_E equals F_target . v_target (virtual work)."""
    walls = "5,-1,5,1"                  # direction +Y, free side -X (before the wall), solid X > 5
    env = TargetEnvironment(mapping=1, walls=walls, x_E0_x=2.0, x_E0_y=0.5)
    ws = parse_walls(walls)
    h = 1e-7
    for k in range(100):                # walk up to the wall (the inverse map is continuous)
        drive(env, *circle_point(R, env.phi0 + 0.05 * k / R))
    for d in (0.0, 0.25, -0.3):
        for s in (5.01, 5.05, 5.15):
            phi = env.phi0 + s / R
            rho = R - d
            x, y = circle_point(rho, phi)
            tx, ty = -math.sin(phi), math.cos(phi)
            vx, vy = 0.8 * tx + 0.2 * math.cos(phi), 0.8 * ty + 0.2 * math.sin(phi)
            drive(env, x, y, vx, vy)
            assert env.contact
            # target velocity by finite differences of the mapping (s, d) of the user point
            def sd(px, py):
                ph = env.phi0 + ((math.atan2(py - C[1], px - C[0]) - env.phi0 - s / R + math.pi)
                                 % (2 * math.pi) - math.pi) + s / R
                return R * (ph - env.phi0), R - math.hypot(px - C[0], py - C[1])
            sa, da = sd(x - vx * h, y - vy * h)
            sb, db = sd(x + vx * h, y + vy * h)
            vs, vd = (sb - sa) / (2 * h), (db - da) / (2 * h)
            FX, FY, _, _ = wall_force(s, d, vs, vd, ws, 2000.0, 20.0, 0.2)
            assert FX < 0                                  # pushes back toward the start of the path
            assert env.F_ref_x * vx + env.F_ref_y * vy == pytest.approx(FX * vs + FY * vd, rel=1e-6)


def test_proxy_lag_gives_drift_behind_the_motion():
    """tau_proxy > 0: the proxy lags by v*tau; e_drift points back; zero at rest (Sec. III.A)."""
    tau, v = 0.1, 0.5
    env = TargetEnvironment(mapping=0, tau_proxy=tau, x_E0_x=1.0, x_E0_y=2.0)
    assert (env.e_drift_x, env.e_drift_y) == (0.0, 0.0)
    n = 2000
    for k in range(n):
        drive(env, 1.0 + v * k * DT, 2.0, v, 0.0, t=k * DT)
    # steady-state lag of the sampled first-order proxy on a ramp: v (tau - dt/2 + O(dt^2/tau))
    assert env.e_drift_x == pytest.approx(-v * tau, rel=0.02)
    assert env.e_drift_y == 0.0
    for k in range(3000):
        drive(env, 1.0 + v * n * DT, 2.0, t=(n + k) * DT)
    assert abs(env.e_drift_x) < 1e-6
    # mapping 0 without lag: no drift at all
    env0 = TargetEnvironment(mapping=0)
    drive(env0, 1.0, 1.0, 1.0, 0.0)
    assert (env0.e_drift_x, env0.e_drift_y) == (0.0, 0.0)


def test_outputs_at_t0_from_parameters():
    env = TargetEnvironment(mapping=0, walls="0,1,4,1", x_E0_x=2.0, x_E0_y=0.95)
    assert env.contact and env.F_ref_y == pytest.approx(2000.0 * 0.05)
    env.x_E_y = 3.0                     # inputs do not feed through before a step
    assert env.F_ref_y == pytest.approx(100.0)


@pytest.mark.parametrize("params, name", [
    ({"walls": "1,2,3"}, "walls"), ({"walls": "0,0,0,0"}, "walls"), ({"walls": "x,0,1,1"}, "walls"),
    ({"R": 0.0}, "R"), ({"R": -1.0}, "R"), ({"direction": 0}, "direction"), ({"direction": 2}, "direction"),
    ({"mapping": 2}, "mapping"), ({"mapping": -1}, "mapping"), ({"k_wall": -1.0}, "k_wall"),
    ({"mapping": 1, "R": 0.01, "rho_min": 0.05}, "rho_min"),
])
def test_bad_parameters_refused(params, name):
    with pytest.raises(ParameterError) as e:
        TargetEnvironment(**params)
    assert name in e.value.name


@pytest.mark.parametrize("name", [s.name for s in SIGNALS if s.causality == "input"])
def test_nan_input_names_it(name):
    env = TargetEnvironment(mapping=1)
    setattr(env, name, float("nan"))
    with pytest.raises(InputError) as e:
        env.do_step(0.0, DT)
    assert e.value.name == name


def test_every_parameter_and_real_has_a_range():
    for s in SIGNALS:
        assert s.description.strip()
        if s.type == "Real":
            assert s.min is not None and s.max is not None, s.name
