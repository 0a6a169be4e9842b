"""The components' hot paths write out library functions; they must agree with them bit for bit.

Each test steps a
component (or calls a fast method) and compares with the reference function by ``==``,
so a change to one copy that is not made to the other fails here.
"""
import math

import numpy as np
import pytest

from controller import rope
from environment.motion_compression import CircleMap, MotionCompression, PathFrame
from plant import Plant
from plant import kinematics as kin
from interface.clearance import clearances, point_segment_distance
from plant.sensors import quantize
from user_model import UserModel, arm_force
from user_model.scenarios import S1, S2_OUTSIDE


def test_plant_outputs_equal_the_reference_functions():
    rng = np.random.default_rng(3)
    p = Plant(arm_model=0)
    for k in range(400):
        p.F_E_cmd_x, p.F_E_cmd_y = rng.normal(0, 80, 2)
        p.F_L_cmd_x, p.F_L_cmd_y = rng.normal(0, 300, 2)
        p.F_U_x, p.F_U_y = rng.normal(0, 20, 2)
        p.x_head_x, p.x_head_y = 2.0 + rng.normal(0, 0.4, 2)
        p.do_step(k * 1e-3, 1e-3)
        s = p.true_state()
        (xLx, xLy), (xEx, xEy) = s["x_L"], s["x_E"]
        q, qv = p.encoder_resolution, p.velocity_resolution
        assert (p.x_L_x, p.x_L_y, p.x_E_x, p.x_E_y) == tuple(quantize(v, q) for v in (xLx, xLy, xEx, xEy))
        assert (p.v_L_x, p.v_L_y, p.v_E_x, p.v_E_y) == tuple(quantize(v, qv) for v in s["v_L"] + s["v_E"])
        r_true = math.hypot(xEx - xLx, xEy - xLy)
        assert p.w_rel == min(1.0, kin.manipulability(r_true, p.l1, p.l2) / p._w_max)
        e = kin.elbows(xLx, xLy, xEx, xEy, p.l1, p.l2)
        c_ppu, c_links = clearances(p.x_head_x, p.x_head_y, p.r_body, xLx, xLy, p.r_ppu_body,
                                    *e, xEx, xEy, p.r_link)
        assert (p.clearance_ppu, p.clearance_links) == (c_ppu, c_links)


def test_clearances_equal_four_point_segment_distances():
    rng = np.random.default_rng(4)
    for _ in range(2000):
        h, L, e1, e2, E = rng.uniform(0, 4, (5, 2))
        if rng.random() < 0.1:
            e1 = L.copy()          # degenerate segment
        c_ppu, c_links = clearances(*h, 0.2, *L, 0.3, *e1, *e2, *E, 0.05)
        d = min(point_segment_distance(*h, *L, *e1), point_segment_distance(*h, *e1, *E),
                point_segment_distance(*h, *L, *e2), point_segment_distance(*h, *e2, *E))
        assert c_ppu == math.hypot(h[0] - L[0], h[1] - L[1]) - 0.2 - 0.3
        assert c_links == d - 0.2 - 0.05


@pytest.mark.parametrize("params", [S1, S2_OUTSIDE])
def test_user_force_equals_arm_force(params):
    rng = np.random.default_rng(5)
    u = UserModel(**params)
    for k in range(3000):
        u.x_E_x, u.x_E_y = u.x_hand_goal_x + rng.normal(0, 0.05), u.x_hand_goal_y + rng.normal(0, 0.05)
        u.v_E_x, u.v_E_y = rng.normal(0, 0.5, 2)
        ex, ey, evx, evy = u.x_E_x, u.x_E_y, u.v_E_x, u.v_E_y
        u.do_step(k * 1e-3, 1e-3)
        assert (u.F_U_x, u.F_U_y) == arm_force(u.x_hand_goal_x, u.x_hand_goal_y, u.v_hand_goal_x,
                                               u.v_hand_goal_y, ex, ey, evx, evy,
                                               u.K_arm, u.D_arm, u.F_U_max)
        assert u.e_hand == math.hypot(u.x_hand_goal_x - ex, u.x_hand_goal_y - ey)
        seg = u.path.segments[u.path._i]
        s = min(max(u.s_walked, 0.0), u.path.length)
        assert (u.x_head_x, u.x_head_y, u.psi) == seg.at(s - seg.s0)


@pytest.mark.parametrize("direction", [1, -1])
@pytest.mark.parametrize("exact", [True, False])
def test_motion_compression_equals_circle_and_path_maps(direction, exact):
    rng = np.random.default_rng(6)
    path, circle = PathFrame(0.5, -1.0, 0.3), CircleMap(1.5, 2.0, 2.0, direction, -0.4, 0.05)
    m = MotionCompression(path, circle, -0.4, exact_force=exact)
    phi = -0.4
    for _ in range(2000):
        x, y = 2.0 + rng.normal(0, 1.0, 2)
        X, Y = m.user_to_target(x, y)
        s, d, phi = circle.inverse(x, y, phi)
        assert (m.s, m.d, m.phi) == (s, d, phi)
        assert (X, Y) == path.from_path(s, d)
        vx, vy, FX, FY = rng.normal(0, 1.0, 4)
        assert m.velocity_to_target(vx, vy) == path.vec_from_path(*circle.velocity_to_path(vx, vy, phi, d))
        assert m.force_to_user(FX, FY) == circle.vec_to_user(*path.vec_to_path(FX, FY), phi, d, exact)
    m.phi, m.d = 0.7, 0.1            # assigned from outside: the maps follow
    assert m.force_to_user(1.0, 2.0) == circle.vec_to_user(*path.vec_to_path(1.0, 2.0), 0.7, 0.1, exact)


@pytest.mark.parametrize("method", [1, 2, 3])
def test_prepositioner_kappa_is_the_head_angle_of_its_own_rope(method):
    """The prepositioner calls the rope functions (written out they saved < 1 us a step): its kappa is
    the head angle of its head estimate, hand and tail, the tail stays on the rope, kappa in bounds."""
    from controller.prepositioner import Prepositioner

    rng = np.random.default_rng(method)
    q = Prepositioner(method=method, kappa_min=2.4, kappa_max=3.9)
    x, y, hd = q.x_E0_x, q.x_E0_y, 0.0
    bounded = 0
    for k in range(3000):
        hd += rng.normal(0, 0.05)
        x, y = x + 1e-3 * math.cos(hd), y + 1e-3 * math.sin(hd)
        q.x_E_x, q.x_E_y = x, y
        q.x_head_meas_x, q.x_head_meas_y = x - 0.45 * math.cos(hd), y - 0.45 * math.sin(hd)
        q.do_step(k * 1e-3, 1e-3)
        k_ref = rope.head_angle(q.x_head_est_x, q.x_head_est_y, q._dx, q._dy, q.x_tail_x, q.x_tail_y)
        assert 2.4 <= q.kappa <= 3.9
        if q.kappa_bounded:
            bounded += 1
            assert math.isclose(q.kappa, k_ref, abs_tol=1e-9)
        else:
            assert q.kappa == k_ref
        assert math.hypot(q.x_tail_x - q.x_head_est_x, q.x_tail_y - q.x_head_est_y) <= q.L_tail * (1 + 1e-12)
    assert bounded > 0      # the walk turns enough to hit the bound


@pytest.mark.parametrize("copier", ["deepcopy", "pickle"])
def test_components_copy_and_continue_identically(copier):
    """The cached fast-path handles (generated input check, raw Chipmunk pointers) survive copies."""
    import copy
    import pickle

    from controller.admittance import AdmittanceController
    from controller.prepositioner import Prepositioner
    from environment import TargetEnvironment

    f = copy.deepcopy if copier == "deepcopy" else (lambda o: pickle.loads(pickle.dumps(o)))
    for cls in (Plant, UserModel, Prepositioner, AdmittanceController, TargetEnvironment):
        a = cls()
        if cls is Plant:
            a.F_E_cmd_x = 10.0                             # something to move
        a.do_step(0.0, 1e-3)
        b, c = f(a), f(a)
        for k in range(1, 200):
            b.do_step(k * 1e-3, 1e-3)
            c.do_step(k * 1e-3, 1e-3)
        assert b.values("output") == c.values("output")
        if cls is Plant:
            assert a.true_state() != b.true_state()      # the copies moved, the original did not


def test_linkage_outputs_equal_the_reference_functions():
    """The linkage's written-out J^T mapping and outputs against plant.kinematics and plant.capability."""
    from plant.capability import arm_masses

    rng = np.random.default_rng(7)
    p = Plant(arm_model=1)
    for k in range(400):
        fE = rng.normal(0, 40, 2)
        p.F_E_cmd_x, p.F_E_cmd_y = fE
        p.F_L_cmd_x, p.F_L_cmd_y = rng.normal(0, 200, 2)
        p.F_U_x, p.F_U_y = rng.normal(0, 10, 2)
        J0 = kin.jacobian(p.theta_1, p.theta_2, p.l1, p.l2)     # the sub-step starts here
        p.do_step(k * 1e-3, 1e-3)
        tau = np.clip(J0.T @ fE, -p.tau_max, p.tau_max)
        if max(abs(b.angular_velocity) for b in p._mech.prox) < 0.5 * p.omega_max:
            assert (p.tau_1, p.tau_2) == pytest.approx(tuple(tau), rel=1e-12, abs=1e-12)
        t1, t2 = p.theta_1, p.theta_2
        assert p.w == pytest.approx(kin.manipulability_joint(t1, t2, p.l1, p.l2), rel=1e-12)
        r = kin.radius_of_delta(0.5 * (t1 - t2), p.l1, p.l2)
        m_r, m_t = arm_masses(r, p.l1, p.l2, p.m_link1, p.m_link2, p.m_handle, p.J_motor)
        c, s = math.cos(0.5 * (t1 + t2)), math.sin(0.5 * (t1 + t2))
        M = m_r * np.outer((c, s), (c, s)) + m_t * np.outer((-s, c), (-s, c))
        assert (p.M_arm_xx, p.M_arm_xy, p.M_arm_yy) == pytest.approx((M[0, 0], M[0, 1], M[1, 1]), rel=1e-9,
                                                                     abs=1e-12)
        # the force the motors exert at the handle is J^-T tau, at the configuration tau was computed for
        assert (p.F_E_act_x, p.F_E_act_y) == pytest.approx(tuple(np.linalg.solve(J0.T, (p.tau_1, p.tau_2))),
                                                           rel=1e-9, abs=1e-9)
        if np.all(np.abs(J0.T @ fE) < p.tau_max) and max(abs(b.angular_velocity) for b in p._mech.prox) < 0.5:
            assert (p.F_E_act_x, p.F_E_act_y) == tuple(fE)          # no limit acted: the command, exactly
        assert abs(p.tau_1) <= p.tau_max and abs(p.tau_2) <= p.tau_max
