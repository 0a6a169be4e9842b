"""Geometry of the virtual ropes (paper Sec. III.C-D, eqs. 5-9)."""
import math

import numpy as np
import pytest

from controller import rope


def _rot(x, y, a):
    c, s = math.cos(a), math.sin(a)
    return c * x - s * y, s * x + c * y


def _wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def _geometric_step(kappa0, dalpha, ds, L, d_hand=0.45):
    """Fig. 5 built from points: head E0 at the origin, hand ahead along +x, taut tail at
    head angle kappa0; the user walks ds along the new heading dalpha, the tail is pulled."""
    e0 = (0.0, 0.0)
    fx, fy = _rot(L, 0.0, -kappa0)                      # E->F = rot(E->D, -kappa)
    assert math.isclose(rope.head_angle(*e0, d_hand, 0.0, fx, fy), kappa0 % (2 * math.pi),
                        abs_tol=1e-12)
    hx, hy = ds * math.cos(dalpha), ds * math.sin(dalpha)
    dx, dy = hx + d_hand * math.cos(dalpha), hy + d_hand * math.sin(dalpha)
    fx, fy, _ = rope.pull(hx, hy, fx, fy, L)
    return rope.head_angle(hx, hy, dx, dy, fx, fy)


def test_one_rope_step_reproduces_eqs_5_to_7():
    rng = np.random.default_rng(0)
    for _ in range(2000):
        kappa0 = rng.uniform(2 * math.pi / 3, 4 * math.pi / 3)
        dalpha = rng.uniform(-0.4, 0.4)
        ds = rng.uniform(1e-3, 0.5)
        L = rng.uniform(0.3, 10.0)
        k_geo = _geometric_step(kappa0, dalpha, ds, L)
        k_eq = rope.kappa_next_eq5_7(kappa0, dalpha, ds, L)
        assert abs(_wrap(k_geo - k_eq)) < 1e-9


def test_chi_relaxes_kappa_towards_pi():
    # eq. 7 gives |chi|; geometrically it always pulls kappa back towards pi
    for kappa0 in (2.5, 3.0, 3.3, 3.9):
        k1 = rope.kappa_next_eq5_7(kappa0, 0.0, 0.1, 1.0)
        assert abs(k1 - math.pi) < abs(kappa0 - math.pi)


def test_limit_long_rope_eq8():
    for kappa0, dalpha in ((math.pi, 0.1), (2.5, -0.2), (3.8, 0.05)):
        k = _geometric_step(kappa0, dalpha, 0.2, 1e6)
        assert abs(_wrap(k - (kappa0 + dalpha))) < 1e-6
        assert abs(rope.kappa_next_eq5_7(kappa0, dalpha, 0.2, 1e6) - (kappa0 + dalpha)) < 1e-6


def test_limit_short_rope_eq9():
    for kappa0, dalpha in ((math.pi, 0.1), (2.5, -0.2), (3.8, 0.3)):
        assert abs(_geometric_step(kappa0, dalpha, 0.2, 1e-7) - math.pi) < 1e-5
        assert abs(rope.kappa_next_eq5_7(kappa0, dalpha, 0.2, 1e-7) - math.pi) < 1e-5


def test_kappa_sign_straight_left_right():
    # user walking +x: head at origin, hand ahead
    assert rope.head_angle(0, 0, 0.45, 0, -5, 0) == pytest.approx(math.pi)
    # left (CCW) curve: past positions, hence the tail, lie behind-left (+y)
    assert rope.head_angle(0, 0, 0.45, 0, -4, 1.5) > math.pi
    # right curve: tail behind-right
    assert rope.head_angle(0, 0, 0.45, 0, -4, -1.5) < math.pi


def test_ppu_direction_inside_the_curve():
    # hand at (0.45, 0), head at origin, walking +x; left normal is +y
    ux, uy = rope.ppu_direction(0.45, 0.0, 0.0, 0.0, math.pi)
    assert (ux, uy) == pytest.approx((1.0, 0.0))            # max distance: beyond the hand
    ux, uy = rope.ppu_direction(0.45, 0.0, 0.0, 0.0, math.pi + 0.4)
    assert ux > 0 and uy > 0 and math.hypot(ux, uy) == pytest.approx(1.0)   # ahead-left
    ux, uy = rope.ppu_direction(0.45, 0.0, 0.0, 0.0, math.pi - 0.4)
    assert ux > 0 and uy < 0                                 # ahead-right


def test_pull_is_follow_the_leader():
    fx, fy, taut = rope.pull(0, 0, 3, 4, 2.0)               # |F - E| = 5 > 2
    assert taut and math.hypot(fx, fy) == pytest.approx(2.0)
    assert fx / fy == pytest.approx(3 / 4)                    # along the line to the leader
    fx, fy, taut = rope.pull(0, 0, 0.3, 0.4, 2.0)           # slack rope: tail stays
    assert not taut and (fx, fy) == (0.3, 0.4)


def test_bound_tail_moves_the_state_and_keeps_length():
    e, d = (0.0, 0.0), (0.45, 0.0)
    f = (-1.0, 3.0)                                          # kappa well above 4 pi / 3
    assert rope.head_angle(*e, *d, *f) > 4 * math.pi / 3
    fx, fy, k, b = rope.bound_tail(*e, *d, *f, 2 * math.pi / 3, 4 * math.pi / 3)
    assert b and k == pytest.approx(4 * math.pi / 3)
    assert rope.head_angle(*e, *d, fx, fy) == pytest.approx(4 * math.pi / 3)
    assert math.hypot(fx, fy) == pytest.approx(math.hypot(*f))
    g = rope.bound_tail(*e, *d, -3.0, 0.5, 2 * math.pi / 3, 4 * math.pi / 3)
    assert not g[3] and (g[0], g[1]) == (-3.0, 0.5)


def test_virtual_head_follows_and_safety_region_pushes_back():
    # hand walks forward: the virtual head is dragged at L_head behind it
    hx, hy, d = -0.5, 0.0, (0.0, 0.0)
    for i in range(1, 200):
        nd = (0.01 * i, 0.0)
        hx, hy, sx, sy = rope.virtual_head_step(hx, hy, *d, *nd, 0.5, 0.3)
        d = nd
        assert (sx, sy) == (0.0, 0.0)
    assert math.hypot(hx - d[0], hy - d[1]) == pytest.approx(0.5)
    assert hx < d[0]
    # hand moves back towards the virtual head: first the rope slackens (head stays),
    # then the safety region moves head (and tail) parallel to the hand
    h0 = hx
    shift = 0.0
    for _ in range(60):
        nd = (d[0] - 0.01, d[1])
        hx, hy, sx, sy = rope.virtual_head_step(hx, hy, *d, *nd, 0.5, 0.3)
        d = nd
        shift += sx
        assert math.hypot(hx - d[0], hy - d[1]) >= 0.3 - 1e-9
    assert hx < h0 and shift < -0.25                          # pushed back, as rigidly connected


def test_startup_weight():
    assert rope.startup_weight(0.0, 1.0) == 0.0
    assert rope.startup_weight(1.0, 1.0) == 1.0
    assert rope.startup_weight(3.0, 0.0) == 1.0
    assert 0.0 < rope.startup_weight(0.5, 1.0) < 1.0
