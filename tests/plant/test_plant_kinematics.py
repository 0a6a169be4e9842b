"""Kinematics of the coaxial parallel SCARA (Sec. IV.A) and its manipulability (Sec. III.B)."""
import math

import numpy as np
import pytest

from interface import geometry as g
from plant import kinematics as kin

L1, L2 = g.L1, g.L2


def _random_workspace_points(n, seed=1):
    rng = np.random.default_rng(seed)
    r = rng.uniform(L2 - L1 + 1e-3, L1 + L2 - 1e-3, n)
    phi = rng.uniform(-math.pi, math.pi, n)
    return r * np.cos(phi), r * np.sin(phi)


def _fd_jacobian(t1, t2, eps=1e-6):
    J = np.empty((2, 2))
    for k, (a, b) in enumerate(((eps, 0.0), (0.0, eps))):
        xp = np.array(kin.forward(t1 + a, t2 + b, L1, L2))
        xm = np.array(kin.forward(t1 - a, t2 - b, L1, L2))
        J[:, k] = (xp - xm) / (2 * eps)
    return J


def test_workspace_radii_fix_the_papers_sign_slip():
    r_i, r_e = kin.workspace_radii(L1, L2)
    assert r_e == pytest.approx(0.993)
    assert r_i == pytest.approx(0.423)          # the paper's value, = l2 - l1 (not l1 - l2 < 0)
    assert r_i > 0
    with pytest.raises(ValueError):
        kin.workspace_radii(0.8, 0.7)


def test_forward_closes_both_link_loops():
    # independent check of FK: each elbow is l1 from the axis and l2 from the EE
    for t1, t2 in [(0.3, -0.4), (2.0, 1.0), (-1.0, -2.9), (math.pi, 0.1)]:
        x, y = kin.forward(t1, t2, L1, L2)
        for t in (t1, t2):
            ex, ey = L1 * math.cos(t), L1 * math.sin(t)
            assert math.hypot(x - ex, y - ey) == pytest.approx(L2, abs=1e-12)


def test_fk_ik_round_trip():
    xs, ys = _random_workspace_points(200)
    for x, y in zip(xs, ys):
        t1, t2 = kin.inverse(x, y, L1, L2)
        assert t1 >= t2
        xf, yf = kin.forward(t1, t2, L1, L2)
        assert xf == pytest.approx(x, abs=1e-12) and yf == pytest.approx(y, abs=1e-12)
        # and back again
        t1b, t2b = kin.inverse(xf, yf, L1, L2)
        assert t1b == pytest.approx(t1, abs=1e-9) and t2b == pytest.approx(t2, abs=1e-9)


def test_ik_refuses_points_outside_the_annulus():
    with pytest.raises(ValueError):
        kin.inverse(0.2, 0.0, L1, L2)
    with pytest.raises(ValueError):
        kin.inverse(0.0, 1.1, L1, L2)


def test_jacobian_matches_finite_differences():
    xs, ys = _random_workspace_points(50, seed=2)
    for x, y in zip(xs, ys):
        t1, t2 = kin.inverse(x, y, L1, L2)
        np.testing.assert_allclose(kin.jacobian(t1, t2, L1, L2), _fd_jacobian(t1, t2), atol=1e-7)


def test_manipulability_depends_on_r_only():
    # Sec. III.B: "constant on circles around the PPU"
    for r in (0.5, 0.7, 0.9):
        vals = [kin.manipulability_joint(*kin.inverse(r * math.cos(p), r * math.sin(p), L1, L2), L1, L2)
                for p in np.linspace(-3, 3, 7)]
        assert np.ptp(vals) < 1e-12
        assert vals[0] == pytest.approx(kin.manipulability(r, L1, L2), rel=1e-10)


def test_manipulability_is_yoshikawas_measure():
    t1, t2 = kin.inverse(0.3, 0.6, L1, L2)
    J = _fd_jacobian(t1, t2)
    assert kin.manipulability_joint(t1, t2, L1, L2) == pytest.approx(math.sqrt(np.linalg.det(J @ J.T)),
                                                                     rel=1e-6)


def test_manipulability_zero_at_workspace_limits_and_positive_inside():
    r_i, r_e = L2 - L1, L1 + L2
    assert kin.manipulability(r_i, L1, L2) == 0.0
    assert kin.manipulability(r_e, L1, L2) == 0.0
    # the Jacobian itself degenerates at the limits (delta = 0 and pi)
    assert kin.manipulability_joint(0.0, 0.0, L1, L2) == pytest.approx(0.0, abs=1e-12)
    assert kin.manipulability_joint(math.pi, -math.pi, L1, L2) == pytest.approx(0.0, abs=1e-12)
    for r in np.linspace(r_i + 1e-3, r_e - 1e-3, 50):
        assert kin.manipulability(r, L1, L2) > 0.0


def test_manipulability_peaks_at_the_computed_radius():
    # brute force on the finite-difference Jacobian: independent of the closed form
    rs = np.linspace(L2 - L1 + 1e-3, L1 + L2 - 1e-3, 2001)
    w = [abs(np.linalg.det(_fd_jacobian(*kin.inverse(r, 0.0, L1, L2)))) for r in rs]
    r_peak = rs[int(np.argmax(w))]
    r_opt = kin.r_opt_computed(L1, L2)
    assert r_opt == pytest.approx(r_peak, abs=(rs[1] - rs[0]))
    # the paper's r_opt = 0.805 m is close to, but not at, the peak (~0.82 m)
    assert 0.805 < r_opt < 0.83
    assert kin.manipulability(g.R_OPT_PAPER, L1, L2) / kin.manipulability(r_opt, L1, L2) > 0.99


def test_elbows_lie_on_both_links():
    for (lx, ly, ex, ey) in [(2.0, 2.0, 1.195, 2.0), (1.0, 3.0, 1.3, 3.5), (2.5, 1.0, 2.5, 1.0 + 0.99)]:
        e1x, e1y, e2x, e2y = kin.elbows(lx, ly, ex, ey, L1, L2)
        for px, py in ((e1x, e1y), (e2x, e2y)):
            assert math.hypot(px - lx, py - ly) == pytest.approx(L1, abs=1e-9)
            assert math.hypot(px - ex, py - ey) == pytest.approx(L2, abs=1e-6)
