"""The manipulator as a pymunk linkage (arm_model = 1): kinematics, stops, momentum, capability (Sec. IV.A).

Every expectation comes from the paper (150 N, 0.98 m/s, 12.5 m/s^2, r_i = l2 - l1,
r_e = l1 + l2) or from an independent analysis (closed-form kinematics of
plant.kinematics, a J^T force analysis, conservation laws), never from the model's
own output.
"""
import math
import random

import numpy as np
import pytest

from interface import geometry as g
from plant import Plant
from plant import capability as cap
from plant import kinematics as kin

from plant_common import smooth_inputs

L1, L2 = g.L1, g.L2
HEAVY_PPU = {"m_Lx": 1.0e5, "m_Ly": 5.0e4}          # a PPU that barely moves: the arm alone


def linkage(**kw):
    kw.setdefault("force_noise_std", 0.0)
    return Plant(arm_model=1, **kw)


def at_radius(r, angle=math.pi, **kw):
    """A linkage with the handle at radius ``r`` from the PPU at the floor centre."""
    return linkage(x_L0_x=2.0, x_L0_y=2.0, x_E0_x=2.0 + r * math.cos(angle),
                   x_E0_y=2.0 + r * math.sin(angle), **kw)


def true_r(p):
    s = p.true_state()
    return math.dist(s["x_E"], s["x_L"])


def unit_out(p):
    """Unit vector from the PPU to the handle (true state)."""
    s = p.true_state()
    dx, dy = s["x_E"][0] - s["x_L"][0], s["x_E"][1] - s["x_L"][1]
    r = math.hypot(dx, dy)
    return dx / r, dy / r


def steps(p, n, dt, inputs=None, t0=0.0):
    for k in range(n):
        if inputs is not None:
            inputs(p)
        p.do_step(t0 + k * dt, dt)


# ---------------------------------------------------------------- kinematics
@pytest.mark.parametrize("seed", [1, 2])
def test_joint_angles_and_handle_follow_the_closed_form_kinematics(seed):
    rng = np.random.default_rng(seed)
    for _ in range(6):
        r, ang = rng.uniform(0.45, 0.97), rng.uniform(-math.pi, math.pi)
        p = at_radius(r, ang)
        # initial pose: the inverse kinematics of the closed form
        t1, t2 = kin.inverse(r * math.cos(ang), r * math.sin(ang), L1, L2)
        assert (p.theta_1, p.theta_2) == pytest.approx((t1, t2), abs=1e-12)
        # moved by moderate forces, the handle stays where the joint angles put it
        f = rng.normal(0.0, 30.0, 2)

        def inputs(q, f=f):
            q.F_E_cmd_x, q.F_E_cmd_y = f
            q.F_U_x, q.F_U_y = -0.5 * f
        for _ in range(30):
            steps(p, 10, 1e-3, inputs)
            s = p.true_state()
            rr = true_r(p)
            if not (p.r_i + 0.01 < rr < p.r_e - 0.01):
                break
            x, y = kin.forward(p.theta_1, p.theta_2, L1, L2)
            assert math.dist((s["x_E"][0] - s["x_L"][0], s["x_E"][1] - s["x_L"][1]), (x, y)) < 1e-4
            i1, i2 = kin.inverse(s["x_E"][0] - s["x_L"][0], s["x_E"][1] - s["x_L"][1], L1, L2)
            assert (i1 - p.theta_1 + math.pi) % (2 * math.pi) - math.pi == pytest.approx(0.0, abs=2e-3)
            assert p.theta_1 > p.theta_2                    # the working mode is kept
            # the elbows the clearance sensor sees are the links' real elbows
            e1, e2 = p._mech.dist[0].position, p._mech.dist[1].position
            assert math.dist(e1, (s["x_L"][0] + L1 * math.cos(p.theta_1),
                                  s["x_L"][1] + L1 * math.sin(p.theta_1))) < 1e-4
            assert math.dist(e2, (s["x_L"][0] + L1 * math.cos(p.theta_2),
                                  s["x_L"][1] + L1 * math.sin(p.theta_2))) < 1e-4
        assert p.w == pytest.approx(kin.manipulability_joint(p.theta_1, p.theta_2, L1, L2), rel=1e-9)


def test_at_rest_without_commands():
    p = linkage()
    s0 = p.true_state()
    out0 = {k: v for k, v in p.values("output").items()
            if k.startswith(("x_", "v_", "r", "at_", "ppu", "clearance", "user"))}
    steps(p, 1000, 1e-3)
    s1 = p.true_state()
    for k in s0:
        assert s1[k] == pytest.approx(s0[k], abs=1e-12)
    out1 = {k: p.values("output")[k] for k in out0}
    assert out1 == out0                                 # the encoders see nothing move


# ---------------------------------------------------------------- stops
@pytest.mark.parametrize("dt", [1e-3, 1e-2])
@pytest.mark.parametrize("stop", ["outer", "inner"])
@pytest.mark.parametrize("F", [150.0, 1.0e4])           # the paper's force; far beyond the motors' peak
def test_workspace_radii_emerge_at_the_stops(dt, stop, F):
    sign = 1.0 if stop == "outer" else -1.0
    p = linkage()

    def push(q):                                        # radially, as the arm points now
        ux, uy = unit_out(q)
        q.F_E_cmd_x, q.F_E_cmd_y = sign * F * ux, sign * F * uy
    rs, opening = [], []
    for _ in range(int(round(2.0 / dt))):
        push(p)
        p.do_step(0.0, dt)
        rs.append(true_r(p))
        opening.append(p.theta_1 - p.theta_2)
    rs = np.array(rs)
    # the paper's workspace radii, to within the stop margin + 1 mm, never passed by more than 1 mm
    assert rs.max() <= g.R_E + 1e-3 and rs.min() >= g.R_I - 1e-3
    if stop == "outer":
        assert abs(rs[-1] - g.R_E) <= p.stop_margin + 1e-3
        assert p.at_outer_stop
    else:
        assert abs(rs[-1] - g.R_I) <= p.stop_margin + 1e-3
        assert p.at_inner_stop
    # never through a singular configuration: the opening stays strictly inside (0, 2 pi)
    assert 0.05 < min(opening) and max(opening) < 2 * math.pi - 0.05


@pytest.mark.parametrize("dt", [1e-3, 1e-2])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_no_pass_through_under_hostile_commands(dt, seed):
    """Peak motor torques, a hard-pushing user and the PPU at its force limit, switching every 0.2 s."""
    rng = random.Random(seed)
    p = linkage()
    lo = hi = p.theta_1 - p.theta_2
    n = int(round(0.2 / dt))
    for _ in range(20):
        a, s = rng.uniform(0, 2 * math.pi), rng.choice([150.0, 300.0, 1.0e4])
        p.F_E_cmd_x, p.F_E_cmd_y = s * math.cos(a), s * math.sin(a)
        p.F_U_x, p.F_U_y = rng.uniform(-100, 100), rng.uniform(-100, 100)
        p.F_L_cmd_x, p.F_L_cmd_y = rng.uniform(-1e3, 1e3), rng.uniform(-1e3, 1e3)
        for _ in range(n):
            p.do_step(0.0, dt)
            o = p.theta_1 - p.theta_2
            lo, hi = min(lo, o), max(hi, o)
            s_ = p.true_state()
            assert p.x_L_min - 1e-3 <= s_["x_L"][0] <= p.x_L_max + 1e-3
            assert p.y_L_min - 1e-3 <= s_["x_L"][1] <= p.y_L_max + 1e-3
    assert 0.05 < lo and hi < 2 * math.pi - 0.05
    assert abs(p.tau_1) <= p.tau_max and abs(p.tau_2) <= p.tau_max


# ---------------------------------------------------------------- conservation
def test_linear_momentum_is_conserved_without_friction():
    p = linkage(c_Lx=0.0, c_Ly=0.0, c_E=0.0)
    k = [0]

    def inputs(q):
        t = k[0] * 1e-3
        k[0] += 1
        q.F_E_cmd_x = 25.0 * math.cos(2 * math.pi * 0.8 * t)
        q.F_E_cmd_y = 20.0 * math.cos(2 * math.pi * 1.1 * t)
    peak, worst = 0.0, 0.0
    for _ in range(200):
        steps(p, 10, 1e-3, inputs)
        assert p.r_i + 0.01 < true_r(p) < p.r_e - 0.01
        px, py = p._mech.momentum()
        worst = max(worst, abs(px), abs(py))
        v = p.true_state()["v_E"]
        peak = max(peak, math.hypot(*v))
    assert peak > 0.1                                    # the handle moved
    assert worst < 1e-9 * peak                           # the arm's motor torques and pivots are internal


# ---------------------------------------------------------------- capability
def holds(F, angle, r=g.R_OPT_PAPER):
    """Does the arm render ``F`` along ``angle`` (from e_r) against a user pushing back equally?"""
    p = at_radius(r, math.pi, **HEAVY_PPU)
    er = (-1.0, 0.0)                                       # handle towards -x
    et = (0.0, -1.0)                                       # e_t = e_z x e_r
    ux = math.cos(angle) * er[0] + math.sin(angle) * et[0]
    uy = math.cos(angle) * er[1] + math.sin(angle) * et[1]
    p.F_E_cmd_x, p.F_E_cmd_y = F * ux, F * uy
    p.F_U_x, p.F_U_y = -F * ux, -F * uy
    steps(p, 50, 1e-3)
    return math.hypot(*p.true_state()["v_E"]) < 1e-3


def largest_held(angle):
    lo, hi = 10.0, 2000.0
    while hi - lo > 0.5:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if holds(mid, angle) else (lo, mid)
    return lo


def test_force_capability_matches_a_jacobian_transpose_analysis_and_the_paper():
    angles = np.linspace(0.0, math.pi, 9)          # the capability is symmetric under u -> -u
    measured = np.array([largest_held(a) for a in angles])
    # J^T analysis: F(u) = tau_max / max_i |c_i . u|, c_i the Jacobian's columns
    p = linkage()
    t1, t2 = kin.inverse(-g.R_OPT_PAPER, 0.0, L1, L2)
    J = kin.jacobian(t1, t2, L1, L2)
    er, et = np.array([-1.0, 0.0]), np.array([0.0, -1.0])
    expected = np.array([p.tau_max / np.max(np.abs(J.T @ (math.cos(a) * er + math.sin(a) * et)))
                         for a in angles])
    assert measured == pytest.approx(expected, rel=0.01, abs=1.0)
    # Sec. IV.A: 150 N in every direction at r_opt
    assert measured.min() >= 150.0 - 1.0
    # ... and the weakest direction is as the output reports
    p = at_radius(g.R_OPT_PAPER)
    assert p.F_E_weak == pytest.approx(expected.min(), rel=0.01)


def test_acceleration_at_r_opt_is_the_papers_in_every_direction():
    """12.5 m/s^2 under the paper's 150 N (Sec. IV.A), from rest, in every direction; and the
    Cartesian inertia output is the one the motion shows."""
    acc = []
    for a in np.linspace(0.0, 2 * math.pi, 16, endpoint=False):
        p = at_radius(g.R_OPT_PAPER, **HEAVY_PPU)
        fx, fy = 150.0 * math.cos(a), 150.0 * math.sin(a)
        p.F_E_cmd_x, p.F_E_cmd_y = fx, fy
        M = np.array([[p.M_arm_xx, p.M_arm_xy], [p.M_arm_xy, p.M_arm_yy]])
        steps(p, 2, 1e-3)
        v = np.array(p.true_state()["v_E"])
        acc_vec = v / 2e-3
        acc.append(np.linalg.norm(acc_vec))
        assert acc_vec == pytest.approx(np.linalg.solve(M, [fx, fy]), rel=0.02, abs=0.05)
    assert min(acc) >= g.A_E_MAX * 0.99


def test_speed_limit_and_the_papers_speed_at_r_opt():
    # each motor is held at omega_max when driven hard
    p = at_radius(g.R_OPT_PAPER, **HEAVY_PPU)
    wmax = 0.0

    def tangential(q):
        ux, uy = unit_out(q)
        q.F_E_cmd_x, q.F_E_cmd_y = -1e4 * uy, 1e4 * ux
    for _ in range(500):
        tangential(p)
        p.do_step(0.0, 1e-3)
        wmax = max(wmax, *(abs(b.angular_velocity) for b in p._mech.prox))
    w = [abs(b.angular_velocity) for b in p._mech.prox]
    assert wmax <= p.omega_max * 1.05          # a voltage-limited drive: back-driven a little by the arm
    assert min(w) >= 0.9 * p.omega_max
    # the joint-speed box maps, through the Jacobian measured from the motion, onto handle speeds that
    # contain 0.98 m/s in every direction at r_opt (Sec. IV.A)
    J = measured_jacobian(g.R_OPT_PAPER)
    Jinv = np.linalg.inv(J)
    v_weak = p.omega_max / max(np.linalg.norm(Jinv[0]), np.linalg.norm(Jinv[1]))
    assert v_weak >= g.V_E_MAX * 0.995


def measured_jacobian(r):
    """d x_E / d theta from two short motions of the arm at radius ``r`` (PPU pinned by its mass)."""
    cols_x, cols_q = [], []
    for f in ((3.0, 0.0), (0.0, 3.0)):
        p = at_radius(r, math.pi, **HEAVY_PPU)
        x0, q0 = np.array(p.true_state()["x_E"]), np.array([p.theta_1, p.theta_2])
        p.F_E_cmd_x, p.F_E_cmd_y = f
        steps(p, 20, 1e-3)
        cols_x.append(np.array(p.true_state()["x_E"]) - x0 - (np.array(p.true_state()["x_L"]) - (2.0, 2.0)))
        cols_q.append(np.array([p.theta_1, p.theta_2]) - q0)
    X, Q = np.array(cols_x).T, np.array(cols_q).T
    return X @ np.linalg.inv(Q)


def test_manipulability_measured_from_the_motion_peaks_at_r_opt_computed():
    radii = np.linspace(0.70, 0.94, 13)
    w = np.array([abs(np.linalg.det(measured_jacobian(r))) for r in radii])
    # against the closed form of Sec. III.B
    expected = np.array([kin.manipulability(r, L1, L2) for r in radii])
    assert w == pytest.approx(expected, rel=0.02)
    # the peak, by a parabola through the three best samples
    i = int(np.argmax(w))
    assert 0 < i < len(radii) - 1
    a, b, _ = np.polyfit(radii[i - 1:i + 2], w[i - 1:i + 2], 2)
    r_peak = -b / (2 * a)
    assert r_peak == pytest.approx(kin.r_opt_computed(L1, L2), abs=5e-3)


def test_capability_closed_forms_against_the_jacobian():
    for r in (0.5, 0.7, 0.805, 0.9, 0.97):
        t1, t2 = kin.inverse(r, 0.0, L1, L2)
        J = kin.jacobian(t1, t2, L1, L2)
        assert cap.weakest_force(r, L1, L2, 1.0) == pytest.approx(1.0 / np.linalg.norm(J, axis=0).max())
        Jinv = np.linalg.inv(J)
        assert cap.weakest_speed(r, L1, L2, 1.0) == pytest.approx(1.0 / np.linalg.norm(Jinv, axis=1).max())


def test_first_order_force_lag_has_the_bandwidth():
    """force_bandwidth = 8 Hz (Sec. IV.A): a step of the command reaches 1 - 1/e after 1 / (2 pi 8 Hz)."""
    p = at_radius(g.R_OPT_PAPER, force_bandwidth=8.0, **HEAVY_PPU)
    p.F_E_cmd_x, p.F_E_cmd_y = 0.0, 50.0                  # tangential: tau_1 = tau_2
    p.F_U_x, p.F_U_y = 0.0, -50.0
    target = 0.5 * g.R_OPT_PAPER * 50.0
    tau = []
    for _ in range(100):
        p.do_step(0.0, 1e-3)
        tau.append(p.tau_1)
    tc = 1.0 / (2 * math.pi * 8.0)
    k = int(round(tc / 1e-3)) - 1
    assert abs(tau[k]) == pytest.approx(abs(target) * (1 - math.exp(-1.0)), rel=0.05)
    # then J(q)^T F_E_cmd at the configuration reached (the unbalanced user force moved the arm a little)
    J = kin.jacobian(p.theta_1, p.theta_2, L1, L2)
    assert (p.tau_1, p.tau_2) == pytest.approx(tuple(J.T @ (0.0, 50.0)), rel=0.01)


def test_1ms_and_10ms_communication_steps_agree():
    """The driver maps J^T F every sub-step, so 10 ms communication steps give the 1 ms trajectory."""
    out = {}
    for dt in (1e-3, 1e-2):
        p = linkage()
        rec = []
        for k in range(int(round(2.0 / dt))):
            smooth_inputs(p, (k // int(round(1e-2 / dt))) * 1e-2 + 5e-3)   # the same held inputs per 10 ms
            p.do_step(k * dt, dt)
            rec.append(p.true_state())
        out[dt] = rec[int(round(1e-2 / dt)) - 1::int(round(1e-2 / dt))]
    moved = 0.0
    for a, b in zip(out[1e-3], out[1e-2]):
        for key in ("x_L", "x_E"):
            assert a[key] == pytest.approx(b[key], abs=1e-12), key
        moved = max(moved, math.dist(a["x_E"], out[1e-3][0]["x_E"]))
    assert moved > 0.05


def test_drive_limit_is_a_voltage_limited_drive():
    """Full torque up to the knee, none forward at the speed limit, braking above it, symmetric in sign."""
    from plant.linkage import SPEED_KNEE, drive_limit

    tm, wm = 64.5, 3.49
    tk = tm / (SPEED_KNEE * wm)
    assert drive_limit(100.0, 0.0, tk, wm, tm) == tm and drive_limit(-100.0, 0.0, tk, wm, tm) == -tm
    assert drive_limit(100.0, (1.0 - SPEED_KNEE) * wm, tk, wm, tm) == pytest.approx(tm)
    assert drive_limit(100.0, wm, tk, wm, tm) == pytest.approx(0.0, abs=1e-12)
    assert drive_limit(100.0, 1.1 * wm, tk, wm, tm) < 0.0            # above the speed limit it only brakes
    assert drive_limit(-100.0, 1.1 * wm, tk, wm, tm) == -tm
    for w in (-4.0, -1.0, 0.5, 3.0, 3.6):
        for u in (-80.0, -10.0, 0.0, 10.0, 80.0):
            assert drive_limit(u, w, tk, wm, tm) == -drive_limit(-u, -w, tk, wm, tm)
