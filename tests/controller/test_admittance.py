"""Tests of the admittance controller (Sec. III.A, eq. 1) against closed-form physics."""
import math

import numpy as np
import pytest

from controller.admittance import AdmittanceController, position_loop_spectral_radius, zoh_discretise
from controller.admittance_signals import SIGNALS
from interface import InputError, ParameterError

X0 = (1.195, 2.0)


def run_ideal(ctrl, force, T, dt):
    """Step the controller with an ideal plant (x_E follows x_E_ref exactly).

    force(t) -> (F_ref_x, F_ref_y, F_H_x, F_H_y) held over [t, t+dt].
    Returns times t_k+1 and the reference positions relative to the start.
    """
    n = int(round(T / dt))
    ts, xs, ys, vs = [], [], [], []
    for k in range(n):
        t = k * dt
        ctrl.F_ref_x, ctrl.F_ref_y, ctrl.F_H_x, ctrl.F_H_y = force(t)
        ctrl.x_E_x, ctrl.x_E_y = ctrl.x_E_ref_x, ctrl.x_E_ref_y
        ctrl.v_E_x, ctrl.v_E_y = ctrl.v_E_ref_x, ctrl.v_E_ref_y
        ctrl.do_step(t, dt)
        ts.append(t + dt)
        xs.append(ctrl.x_E_ref_x - X0[0])
        ys.append(ctrl.x_E_ref_y - X0[1])
        vs.append(math.hypot(ctrl.v_E_ref_x, ctrl.v_E_ref_y))
    return np.array(ts), np.array(xs), np.array(ys), np.array(vs)


def damped_step(t, F, M, D, K):
    """Closed-form step response of M x'' + D x' + K x = F (underdamped), x(0) = x'(0) = 0."""
    wn = math.sqrt(K / M)
    z = D / (2 * math.sqrt(K * M))
    wd = wn * math.sqrt(1 - z * z)
    return F / K * (1 - np.exp(-z * wn * t) * (np.cos(wd * t) + z / math.sqrt(1 - z * z) * np.sin(wd * t)))


def damped_ramp(t, c, M, D, K):
    """Closed-form response of M x'' + D x' + K x = c t (underdamped), x(0) = x'(0) = 0."""
    sig = D / (2 * M)
    wd = math.sqrt(K / M - sig * sig)
    A = c * D / K ** 2
    B = (sig * A - c / K) / wd
    return c / K * (t - D / K) + np.exp(-sig * t) * (A * np.cos(wd * t) + B * np.sin(wd * t))


@pytest.mark.parametrize("dt", [1e-3, 1e-2])
def test_step_response_mass_damper(dt):
    """Push F: x(t) = F/D (t - tau (1 - exp(-t/tau))), tau = M/D; exact for ZOH force."""
    M, D, F = 2.0, 10.0, 2.0
    c = AdmittanceController(M_m=M, D_m=D, K_m=0.0, dt_nominal=dt)
    # the user pushes +F along x: F_H (handle on hand) = -F; pull along y via F_ref
    t, x, y, _ = run_ideal(c, lambda t: (0.0, 0.5 * F, -F, 0.0), 1.5, dt)
    tau = M / D
    xa = F / D * (t - tau * (1 - np.exp(-t / tau)))
    assert np.max(np.abs(x - xa)) < 1e-9
    assert np.max(np.abs(y - 0.5 * xa)) < 1e-9
    assert c.v_E_ref_x == pytest.approx(F / D * (1 - math.exp(-1.5 / tau)), abs=1e-9)


@pytest.mark.parametrize("dt", [1e-3, 1e-2])
def test_step_response_damped_oscillator(dt):
    """K > 0: the classic underdamped step response, to 1e-9 at 1 ms and 10 ms."""
    M, D, K, F = 2.0, 4.0, 200.0, 10.0   # wn = 10 rad/s, zeta = 0.1
    c = AdmittanceController(M_m=M, D_m=D, K_m=K, dt_nominal=dt)
    t, x, y, _ = run_ideal(c, lambda t: (F, 0.0, 0.0, 0.0), 2.0, dt)
    assert np.max(np.abs(x - damped_step(t, F, M, D, K))) < 1e-9
    assert np.max(np.abs(y)) == 0.0
    # overshoot of a zeta = 0.1 oscillator: exp(-pi zeta / sqrt(1 - zeta^2))
    assert x.max() / (F / K) - 1 == pytest.approx(math.exp(-math.pi * 0.1 / math.sqrt(0.99)), rel=1e-3)


@pytest.mark.parametrize("dt", [1e-3, 1e-2])
@pytest.mark.parametrize("K", [0.0, 200.0])
def test_ramp_response(dt, K):
    """Force ramp c t, sampled at mid-steps: error bounded by c dt^2 T / M (second order)."""
    M, D, cr, T = 2.0, 10.0 if K == 0 else 4.0, 2.0, 2.0
    c = AdmittanceController(M_m=M, D_m=D, K_m=K)
    t, x, _, _ = run_ideal(c, lambda t: (0.0, 0.0, -cr * (t + 0.5 * dt), 0.0), T, dt)
    if K == 0.0:
        tau = M / D
        xa = cr / D * (t ** 2 / 2 - tau * t + tau ** 2 * (1 - np.exp(-t / tau)))
    else:
        xa = damped_ramp(t, cr, M, D, K)
    assert np.max(np.abs(x - xa)) < cr * dt ** 2 * T / M
    assert np.max(np.abs(x)) > 50 * cr * dt ** 2 * T / M     # the test is not vacuous


def test_discretisation_matches_matrix_exponential_series():
    """Phi, Gamma from expm equal the Taylor series of the continuous model for small dt."""
    M, D, K, dt = 2.0, 10.0, 50.0, 1e-3
    p00, p01, p10, p11, g0, g1 = zoh_discretise(M, D, K, dt)
    A = np.array([[0, 1], [-K / M, -D / M]])
    Phi = np.eye(2) + A * dt + A @ A * dt ** 2 / 2 + A @ A @ A * dt ** 3 / 6
    assert np.allclose([[p00, p01], [p10, p11]], Phi, atol=1e-11)
    assert g0 == pytest.approx(dt ** 2 / (2 * M), rel=1e-2)
    assert g1 == pytest.approx(dt / M, rel=1e-2)


def simulate_point_mass(ctrl, push, T, dt, stop_x=None, m=12.0):
    """Jacobi co-simulation of the controller with a 12 kg double integrator.

    push(t) -> user's push F_U on the handle (the plant applies it; the sensor
    reports F_H = -F_U).  A stop at x <= stop_x blocks the mass if given.
    """
    p = np.array(X0, dtype=float)
    v = np.zeros(2)
    log = []
    n = int(round(T / dt))
    for k in range(n):
        t = k * dt
        Fu = np.array(push(t), dtype=float)
        F = np.array([ctrl.F_E_cmd_x, ctrl.F_E_cmd_y])
        # exchange at t: controller sees the plant at t
        ctrl.x_E_x, ctrl.x_E_y = p
        ctrl.v_E_x, ctrl.v_E_y = v
        ctrl.F_H_x, ctrl.F_H_y = -Fu
        ctrl.do_step(t, dt)
        a = (F + Fu) / m
        p = p + v * dt + 0.5 * a * dt * dt
        v = v + a * dt
        if stop_x is not None and p[0] > stop_x:
            p[0], v[0] = stop_x, 0.0
        log.append((t + dt, *p, *v, ctrl.x_E_ref_x, ctrl.x_E_ref_y, ctrl.v_E_ref_x, ctrl.v_E_ref_y,
                    float(ctrl.F_E_saturated), math.hypot(ctrl.F_E_cmd_x, ctrl.F_E_cmd_y)))
    return np.array(log)


@pytest.mark.parametrize("dt", [1e-3, 1e-2])
def test_tracking_point_mass(dt):
    """A 12 kg device follows the admittance, force within 150 N, the user feels M_m, D_m."""
    def push(t):
        if t < 1.0:
            return (6.0, 0.0)
        if t < 2.0:
            return (0.0, -4.0)
        return (0.0, 0.0)
    c = AdmittanceController()
    log = simulate_point_mass(c, push, 3.0, dt)
    t, px, py, vx, vy, rx, ry, rvx, rvy, sat, fn = log.T
    assert fn.max() <= 150.0 + 1e-9
    err = np.hypot(px - rx, py - ry)
    assert err.max() < 5e-3
    # tracking error converges below the encoder resolution (0.1 mm, Sec. IV.A) when the user lets go
    assert err[-1] < 1e-4 and err[-1] < 0.1 * err.max()
    # steady speed F/D_m under a constant push (what the user feels)
    i = np.searchsorted(t, 0.99)
    assert vx[i] == pytest.approx(6.0 / 10.0, rel=2e-2)
    i = np.searchsorted(t, 1.99)
    assert vy[i] == pytest.approx(-4.0 / 10.0, rel=2e-2)
    if dt == 1e-3:
        # early mean acceleration is that of M_m = 2 kg, not of the 12 kg device:
        # v(t)/t = F/D (1 - exp(-t/tau)) / t, tau = M_m/D_m = 0.2 s (6/12 = 0.5 m/s^2 without control)
        i = np.searchsorted(t, 0.05)
        a0 = vx[i] / t[i]
        assert a0 == pytest.approx(6.0 / 10.0 * (1 - math.exp(-0.05 / 0.2)) / 0.05, rel=0.05)
    # released at t = 2 s: D_m stops it exponentially with tau = M_m/D_m = 0.2 s
    assert math.hypot(vx[-1], vy[-1]) == pytest.approx(0.4 * math.exp(-1.0 / 0.2), rel=0.05)


def test_force_limit_holds_for_hard_push():
    """A 300 N shove overpowers the 150 N device: the command stays within F_E_max, flagged."""
    c = AdmittanceController()

    def push(t):
        return (300.0, 100.0) if t < 0.3 else (0.0, 0.0)
    log = simulate_point_mass(c, push, 0.6, 1e-3)
    t, px, py, vx, vy, rx, ry, rvx, rvy, sat, fn = log.T
    assert fn.max() <= 150.0 + 1e-9
    assert sat.any()
    # the device brakes against the user: it ends up slower than it would without a limit
    # (316 N on 12 kg for 0.3 s would give 7.9 m/s)
    assert np.hypot(vx, vy).max() < 316.0 / 12.0 * 0.3


def test_speed_and_acceleration_limits():
    """A 50 N push would give 5 m/s: the reference saturates at 0.98 m/s and 12.5 m/s^2."""
    dt = 1e-3
    c = AdmittanceController()
    t, x, y, v = run_ideal(c, lambda t: (0.0, 0.0, -40.0, -30.0), 1.0, dt)
    assert v.max() <= 0.98 + 1e-12
    assert v[-1] == pytest.approx(0.98, abs=1e-9)
    acc = np.diff(np.concatenate([[0.0], v])) / dt
    assert acc.max() <= 12.5 + 1e-6
    # reaching 0.98 m/s at 12.5 m/s^2 takes 78 ms: the acceleration limit was active
    assert np.searchsorted(v, 0.98 - 1e-9) * dt == pytest.approx(0.98 / 12.5, abs=2e-3)
    # direction of the push is kept (50 N along (4, 3)/5)
    assert x[-1] / y[-1] == pytest.approx(4.0 / 3.0, rel=1e-9)
    assert c.ref_limited


def test_anti_windup_on_a_stop():
    """The device on a stop: x_E_ref stays within e_track_max and leaves at once on release."""
    dt = 1e-3
    c = AdmittanceController(e_track_max=0.05)
    stop = X0[0] + 0.1

    def push(t):
        return (10.0, 0.0) if t < 2.0 else (-10.0, 0.0)
    log = simulate_point_mass(c, push, 2.3, dt, stop_x=stop)
    t, px, py, vx, vy, rx, ry, rvx, rvy, sat, fn = log.T
    on = t < 2.0
    assert px.max() <= stop + 1e-12
    assert np.max(rx[on] - px[on]) <= 0.05 + 0.98 * dt + 1e-9
    assert fn.max() <= 150.0 + 1e-9
    # without anti-windup the reference would be ~1.8 m past the stop; here it follows the pull
    # back at once: 0.3 s of -10 N moves the device away from the stop by several cm
    assert px[-1] < stop - 0.02
    assert rvx[-1] < 0


def test_drift_feedforward_direction():
    """e_drift (proxy minus end-effector) pulls the reference and the command toward the proxy."""
    c = AdmittanceController(k_drift=2.0)
    c.e_drift_x, c.e_drift_y = 0.1, -0.05
    for k in range(100):
        c.x_E_x, c.x_E_y = X0
        c.do_step(k * 1e-3, 1e-3)
    dx, dy = c.x_E_ref_x - X0[0], c.x_E_ref_y - X0[1]
    assert dx > 0 and dy < 0
    assert dx / dy == pytest.approx(-2.0, rel=1e-9)
    # reference velocity is k_drift * e_drift (no forces, limits inactive)
    assert c.v_E_ref_x == pytest.approx(0.2, rel=1e-9)
    assert c.F_E_cmd_x * 0.1 + c.F_E_cmd_y * -0.05 > 0
    off = AdmittanceController()
    off.e_drift_x = 0.1
    off.do_step(0.0, 1e-3)
    assert off.x_E_ref_x == X0[0] and off.F_E_cmd_x == 0.0


def test_spring_anchor():
    """K_m pulls x_E_ref toward the anchor; anchor_at_start = False uses x_anchor."""
    c = AdmittanceController(K_m=100.0, D_m=40.0, anchor_at_start=False, x_anchor_x=1.3, x_anchor_y=2.0)
    run_ideal(c, lambda t: (0.0, 0.0, 0.0, 0.0), 3.0, 1e-3)
    assert c.x_E_ref_x == pytest.approx(1.3, abs=1e-4)


def test_outputs_at_t0_from_parameters():
    c = AdmittanceController(x_E0_x=1.0, x_E0_y=3.0)
    c.F_H_x = -50.0
    assert (c.x_E_ref_x, c.x_E_ref_y) == (1.0, 3.0)
    assert (c.v_E_ref_x, c.F_E_cmd_x) == (0.0, 0.0)


@pytest.mark.parametrize("name", [s.name for s in SIGNALS if s.causality == "input"])
def test_nan_input_names_it(name):
    c = AdmittanceController()
    setattr(c, name, float("nan"))
    with pytest.raises(InputError) as e:
        c.do_step(0.0, 1e-3)
    assert e.value.name == name


@pytest.mark.parametrize("params, name", [
    ({"M_m": 0.0}, "M_m"), ({"M_m": -1.0}, "M_m"), ({"D_m": -1.0}, "D_m"), ({"K_m": -5.0}, "K_m"),
    ({"F_E_max": 0.0}, "F_E_max"), ({"v_E_max": -1.0}, "v_E_max"), ({"k_drift": -1.0}, "k_drift"),
    ({"e_track_max": 0.0}, "e_track_max"), ({"bogus": 1.0}, "bogus"),
])
def test_bad_parameters_refused(params, name):
    with pytest.raises(ParameterError) as e:
        AdmittanceController(**params)
    assert name in e.value.name


def test_unstable_gains_refused():
    """Gains that destabilise the sampled loop at dt_nominal are refused, naming the gains."""
    assert position_loop_spectral_radius(12.0, 10800.0, 720.0, 1e-2) < 1.0
    with pytest.raises(ParameterError) as e:
        AdmittanceController(Kp_E=1e6, Kd_E=2e4, dt_nominal=1e-2)
    assert "Kp_E" in e.value.name and "unstable" in e.value.reason


def test_every_parameter_and_real_has_a_range():
    for s in SIGNALS:
        assert s.description.strip()
        if s.type == "Real":
            assert s.min is not None and s.max is not None, s.name


def _push_with_ppu(v_L, limit_frame=1, T=1.5, dt=1e-3):
    """A 14 N push (1.4 m/s at D_m = 10) with the PPU (the arm's base) moving at v_L along x."""
    c = AdmittanceController(limit_frame=limit_frame)
    c.v_L_x, c.v_L_y = v_L, 0.0
    t, x, y, v = run_ideal(c, lambda t: (0.0, 0.0, -14.0, 0.0), T, dt)
    return c, v


@pytest.mark.parametrize("dt", [1e-3, 1e-2])
def test_limits_act_on_the_arm_not_on_the_handle_over_the_floor(dt):
    """Sec. IV.A: 0.98 m/s is the arm's speed relative to the PPU; on a PPU at 1 m/s the handle reaches 1.4 m/s."""
    c, v = _push_with_ppu(1.0, dt=dt)
    assert v[-1] == pytest.approx(1.4, rel=1e-3)              # the admittance's own steady state F/D
    assert not c.ref_limited
    # the same push on a PPU at rest: the arm alone can give only 0.98 m/s
    c0, v0 = _push_with_ppu(0.0, dt=dt)
    assert v0.max() <= 0.98 + 1e-12 and v0[-1] == pytest.approx(0.98, abs=1e-9) and c0.ref_limited
    # limits over the floor (limit_frame 0) ignore the PPU: 0.98 m/s whatever it does
    cf, vf = _push_with_ppu(1.0, limit_frame=0, dt=dt)
    assert vf.max() <= 0.98 + 1e-12


def test_arm_acceleration_is_relative_to_the_accelerating_ppu():
    """A PPU accelerating at 20 m/s^2 lets the reference follow it: |a_ref - a_L| stays within 12.5 m/s^2."""
    dt = 1e-3
    c = AdmittanceController(D_m=0.0, M_m=1.0)
    prev = 0.0
    for k in range(100):
        t = k * dt
        c.v_L_x = 20.0 * t                                     # PPU velocity ramps at 20 m/s^2
        c.F_H_x, c.F_H_y = -20.0, 0.0                          # 20 N on 1 kg: eq. (1) asks 20 m/s^2 too
        c.x_E_x, c.x_E_y = c.x_E_ref_x, c.x_E_ref_y
        c.v_E_x, c.v_E_y = c.v_E_ref_x, c.v_E_ref_y
        c.do_step(t, dt)
        a = (c.v_E_ref_x - prev) / dt
        prev = c.v_E_ref_x
        if k > 1:
            assert abs(a - 20.0) <= 12.5 + 1e-6                # relative to the PPU
    assert c.v_E_ref_x > 12.5 * 0.1                            # faster than the arm alone could accelerate


@pytest.mark.parametrize("dt", [1e-3, 1e-2])
@pytest.mark.parametrize("seed", [0, 1])
def test_a_ppu_faster_than_the_arm_does_not_wind_the_users_reference_down(dt, seed):
    """AD9: a base jerking sideways faster than the arm's 0.98 m/s cannot be undone by slowing the user.

    The user pushes 6 N along x (0.6 m/s at D_m = 10); every 20 ms the PPU's y velocity is drawn anew: half the
    time a jump of 1.0-1.8 m/s either way (bang-bang corrections on a noisy head: no slowed reference keeps
    the arm within 0.98 m/s of it), half the time a gentle 0.3 m/s, where the limit is satisfiable and must
    hold.  The reference keeps the admittance's own speed F/D along x.
    """
    rng = np.random.default_rng(seed)
    c = AdmittanceController()
    fast = rng.uniform(1.0, 1.8, size=200) * rng.choice([-1.0, 1.0], size=200)
    jumps = np.where(np.arange(200) % 2 == 0, fast, 0.3)
    n = int(round(2.0 / dt))
    vx = []
    for k in range(n):
        t = k * dt
        c.v_L_x, c.v_L_y = 0.0, float(jumps[int(t / 0.02 + 1e-9)])
        c.F_ref_x = c.F_ref_y = 0.0
        c.F_H_x, c.F_H_y = -6.0, 0.0
        c.x_E_x, c.x_E_y = c.x_E_ref_x, c.x_E_ref_y
        c.v_E_x, c.v_E_y = c.v_E_ref_x, c.v_E_ref_y
        c.do_step(t, dt)
        vx.append(c.v_E_ref_x)
        if abs(c.v_L_y) <= 0.98:          # feasible: the limit holds in the arm's frame
            assert math.hypot(c.v_E_ref_x - c.v_L_x, c.v_E_ref_y - c.v_L_y) <= 0.98 + 1e-9
    assert np.mean(vx[n // 2:]) == pytest.approx(0.6, rel=0.02)


def _hold_on_point_mass(m, M_arm, dt=1e-2, T=1.0):
    """Hold a 1 cm offset handle of mass m (Jacobi: the force of step k was computed from step k-1)."""
    c = AdmittanceController(M_m=1e3, D_m=1e4)       # a stiff admittance: the reference stays put
    c.M_arm_xx, c.M_arm_xy, c.M_arm_yy = M_arm, 0.0, M_arm
    x, v = c.x_E_ref_x + 0.01, 0.0
    errs = []
    for k in range(int(round(T / dt))):
        c.x_E_x, c.x_E_y, c.v_E_x, c.v_E_y = x, c.x_E_ref_y, v, 0.0
        f = c.F_E_cmd_x                               # computed last step
        c.do_step(k * dt, dt)
        a = f / m
        x, v = x + v * dt + 0.5 * a * dt * dt, v + a * dt
        errs.append(abs(x - c.x_E_ref_x))
    return np.array(errs)


def test_computed_torque_on_the_arms_inertia_is_stable_where_the_nominal_mass_is_not():
    """AD10: at 10 ms the m_E-tuned loop is unstable on the linkage's light direction (5.5 kg) unless it uses Lambda."""
    assert position_loop_spectral_radius(5.5, 10800.0, 720.0, 1e-2) > 1.0   # the premise
    good = _hold_on_point_mass(5.5, 5.5)
    bad = _hold_on_point_mass(5.5, 12.0)
    assert good[-10:].max() < 1e-4 and bad[-10:].max() > 1e-3   # decays vs a sustained oscillation
    heavy = _hold_on_point_mass(85.0, 85.0)           # near the inner stop the radial inertia is large
    assert heavy[-10:].max() < 1e-4
