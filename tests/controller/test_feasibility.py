"""The speed-aware feasibility bound (controller.feasibility): it must be able to say both things.

Synthetic walks (arrays, no user model): a user spinning on the spot faster than the arm's joints can
follow is shown infeasible, and the verdict comes from the drives' speed limit (the same spin with
faster drives is not); a hand goal far outside what the PPU box reaches is infeasible; a slow straight
walk is feasible and the bound's own trajectory, replayed with the hand at its goal through the
plant's kinematics and clearance, meets the criteria it claims.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from controller.feasibility import Arm, Grid, bound, joint_coordinates
from interface import geometry as g
from interface.clearance import clearances, clearances_array
from plant.kinematics import elbows

R_I, R_E = g.L2 - g.L1, g.L1 + g.L2


def _spin(omega, T=6.0, dt=0.01, c=(2.0, 2.0), reach=0.45):
    """Head fixed at ``c``, hand goal ``reach`` ahead, body turning at ``omega``."""
    t = np.arange(0.0, T + 1e-9, dt)
    E = np.tile(c, (len(t), 1))
    a = omega * t
    G = np.column_stack([c[0] + reach * np.cos(a), c[1] + reach * np.sin(a)])
    d = np.full(len(t), 2.0 * reach * abs(math.sin(omega * dt / 4.0)))   # chord of half a sample
    return t, G, E, d, d


def _straight(v=0.3, T=3.0, dt=0.01, y=2.0, x0=1.0, reach=0.45):
    t = np.arange(0.0, T + 1e-9, dt)
    E = np.column_stack([x0 + v * t, np.full(len(t), y)])
    G = E + [reach, 0.0]
    d = np.full(len(t), v * dt / 2.0)
    return t, G, E, d, np.zeros(len(t))


def test_spinning_faster_than_the_joints_is_infeasible_and_the_drive_limit_is_why():
    # 6 s at 14 rad/s, 2.7 x the bound's joint rate 1.5 x 3.49 rad/s: the arm cannot turn with the body,
    # and the handle orbiting a fixed PPU leaves the annulus every turn
    fast = bound(*_spin(14.0))
    assert fast.infeasible, fast.summary()
    assert fast.bad_s > fast.allowance_s
    # the same spin with drives 4 x faster (joint bound 21 rad/s): the arm turns with the body
    quick_drives = bound(*_spin(14.0), arm=Arm(omega_max=4 * 3.49))
    assert not quick_drives.infeasible and quick_drives.bad_s < fast.bad_s
    # a spin the joints can follow (2 rad/s) is not infeasible
    assert not bound(*_spin(2.0)).infeasible


def test_a_hand_beyond_the_reach_of_the_box_is_infeasible():
    t, G, E, d, dE = _straight(v=0.0, T=1.0)
    G = np.tile([g.BOX_X_MAX + R_E + 0.3, 2.0], (len(t), 1))   # 0.3 m beyond r_e from the box's edge
    E = G - [0.45, 0.0]
    r = bound(t, G, E, d, dE)
    assert r.infeasible and r.bad_s >= 0.9 * r.duration_s


def test_a_hand_goal_at_the_body_centre_is_infeasible_by_the_clearance_alone():
    # even 0.15 m of handle lag leaves the handle inside the 5 cm clearance ring of the 0.25 m body
    t, G, E, d, dE = _straight(v=0.0, T=1.0, reach=0.0)
    r = bound(t, G, E, d, dE)
    assert r.infeasible and r.bad_s >= 0.9 * r.duration_s
    # the same goal 0.45 m from the body: nothing is bad
    t, G, E, d, dE = _straight(v=0.0, T=1.0)
    assert bound(t, G, E, d, dE).bad_s == 0.0


def test_slow_straight_walk_is_feasible_and_its_trajectory_meets_the_criteria_when_replayed():
    t, G, E, d, dE = _straight()
    start = ((G[0, 0] + 0.805, G[0, 1]), tuple(G[0]))
    res = bound(t, G, E, d, dE, start=start)
    assert not res.infeasible and res.bad_s == 0.0
    tr = res.trajectory
    arm = Arm()
    grid = Grid(arm)
    m_w = grid.steps(res.dt) * grid.w
    q1 = np.unwrap(tr["theta"] + tr["delta"])
    q2 = np.unwrap(tr["theta"] - tr["delta"])
    # (F1) on the lattice: no joint moves more than m cells a sample
    assert np.abs(np.diff(q1)).max() <= m_w + 1e-9 and np.abs(np.diff(q2)).max() <= m_w + 1e-9
    for k in range(len(t)):
        p, h = tr["p"][k], G[k]
        r = math.hypot(h[0] - p[0], h[1] - p[1])
        assert R_I + 0.02 <= r <= R_E - 0.02
        assert g.BOX_X_MIN <= p[0] <= g.BOX_X_MAX and g.BOX_Y_MIN <= p[1] <= g.BOX_Y_MAX
        e = elbows(p[0], p[1], h[0], h[1], g.L1, g.L2)
        c_ppu, c_links = clearances(E[k, 0], E[k, 1], 0.25, p[0], p[1], 0.15, *e, h[0], h[1], 0.02)
        assert min(c_ppu, c_links) >= 0.05
        th, de = joint_coordinates(arm, p, h)
        assert abs(math.remainder(th - tr["theta"][k], 2 * math.pi)) < 1e-9 and abs(de - tr["delta"][k]) < 1e-9


def test_the_bound_is_monotone_in_its_relaxations():
    """More handle lag allowed or slower drives can only lower / raise the minimum bad time."""
    walk = _spin(10.0, T=3.0)
    tight = bound(*walk, e_tol=0.0)
    loose = bound(*walk, e_tol=0.15)
    assert loose.bad_s <= tight.bad_s
    slow = bound(*walk, arm=Arm(omega_max=1.0))
    assert slow.bad_s >= loose.bad_s


@pytest.mark.parametrize("seed", [1, 2])
def test_clearances_array_is_the_scalar_clearances(seed):
    rng = np.random.default_rng(seed)
    n = 500
    P = rng.uniform(0.0, 4.0, (n, 12))
    P[::7, 8:10] = P[::7, 6:8]        # zero-length outer links too
    ca, la = clearances_array(P[:, 0], P[:, 1], 0.25, P[:, 2], P[:, 3], 0.15, P[:, 4], P[:, 5], P[:, 6], P[:, 7],
                              P[:, 8], P[:, 9], 0.02)
    for k in range(n):
        c, l_ = clearances(P[k, 0], P[k, 1], 0.25, P[k, 2], P[k, 3], 0.15, *P[k, 4:10], 0.02)
        assert abs(c - ca[k]) <= 1e-12 and abs(l_ - la[k]) <= 1e-12


def test_an_exact_path_is_good_at_every_sample_it_calls_good_and_never_beats_the_bound():
    """``exact`` (the witness's paths, F8) judges the cell centre alone: every sample its path calls good
    meets the criteria as it stands (plant kinematics, clearance >= 5 cm, annulus, box), and its least bad
    time is never below the dilated bound's (it only removes relaxations)."""
    # standing at the PPU box's corner with the hand beyond it, circling by 3 cm (the end of s2_inside):
    # the dilated cells lend the bound centimetres of clearance there
    dt = 0.043
    t = np.arange(0.0, 3.0, dt)
    G = np.column_stack([3.6 + 0.03 * np.cos(2 * np.pi * t), 0.15 + 0.03 * np.sin(2 * np.pi * t)])
    E = np.tile((3.2, 0.6), (len(t), 1))
    z = np.zeros(len(t))
    arm = Arm(omega_max=1.2, k_omega=1.0)
    dilated = bound(t, G, E, z, z, e_tol=0.0, time_relax=False, arm=arm)
    exact = bound(t, G, E, z, z, e_tol=0.0, exact=True, arm=arm)
    assert exact.bad_s >= dilated.bad_s
    tr = exact.trajectory
    good = 0
    for k in np.flatnonzero(~tr["bad"]):
        p, h = tr["p"][k], G[k]
        r = math.hypot(h[0] - p[0], h[1] - p[1])
        assert R_I + 0.02 - 1e-9 <= r <= R_E - 0.02 + 1e-9
        assert g.BOX_X_MIN <= p[0] <= g.BOX_X_MAX and g.BOX_Y_MIN <= p[1] <= g.BOX_Y_MAX
        e = elbows(p[0], p[1], h[0], h[1], g.L1, g.L2)
        c_ppu, c_links = clearances(E[k, 0], E[k, 1], 0.25, p[0], p[1], 0.15, *e, h[0], h[1], 0.02)
        assert min(c_ppu, c_links) >= 0.05 - 1e-9
        good += 1
    assert good > len(G) // 2
