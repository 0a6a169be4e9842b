"""Clearance between the user's body circle and the robot (plain geometry)."""
import math

import numpy as np
import pytest

from interface.clearance import clearances, point_segment_distance
from plant import kinematics as kin


def test_point_segment_distance_cases():
    assert point_segment_distance(0.5, 1.0, 0.0, 0.0, 1.0, 0.0) == pytest.approx(1.0)   # interior
    assert point_segment_distance(-3.0, 4.0, 0.0, 0.0, 1.0, 0.0) == pytest.approx(5.0)  # beyond a
    assert point_segment_distance(4.0, 4.0, 0.0, 0.0, 1.0, 0.0) == pytest.approx(5.0)   # beyond b
    assert point_segment_distance(1.0, 1.0, 2.0, 2.0, 2.0, 2.0) == pytest.approx(math.sqrt(2))


def test_clearance_matches_dense_sampling_of_the_links():
    rng = np.random.default_rng(5)
    L1, L2 = 0.285, 0.708
    lx, ly, ex, ey = 2.0, 2.0, 1.3, 2.4
    e1x, e1y, e2x, e2y = kin.elbows(lx, ly, ex, ey, L1, L2)
    s = np.linspace(0, 1, 20001)[:, None]
    pts = np.vstack([np.array([a]) + s * (np.array([b]) - np.array([a]))
                     for a, b in [((lx, ly), (e1x, e1y)), ((e1x, e1y), (ex, ey)),
                                  ((lx, ly), (e2x, e2y)), ((e2x, e2y), (ex, ey))]])
    for _ in range(20):
        hx, hy = rng.uniform(0.5, 3.5, 2)
        c_ppu, c_links = clearances(hx, hy, 0.25, lx, ly, 0.15, e1x, e1y, e2x, e2y, ex, ey, 0.02)
        d = np.min(np.hypot(pts[:, 0] - hx, pts[:, 1] - hy))
        assert c_links == pytest.approx(d - 0.25 - 0.02, abs=1e-4)
        assert c_ppu == pytest.approx(math.hypot(hx - lx, hy - ly) - 0.4, abs=1e-12)


def test_the_clearance_at_t0_sees_the_head_where_the_walk_starts():
    # x_head is an input: until the master first sets it, the plant held its start value (0.7, 2.0),
    # and the clearance outputs at t = 0 measured the links against a body there
    from plant import Plant

    head = (1.591, 2.46)
    p = Plant(x_L0_x=0.8486, x_L0_y=1.4482, x_E0_x=1.32, x_E0_y=2.09, x_head0_x=head[0], x_head0_y=head[1])
    e1x, e1y, e2x, e2y = kin.elbows(p.x_L_x, p.x_L_y, p.x_E_x, p.x_E_y, p.l1, p.l2)
    c_ppu, c_links = clearances(head[0], head[1], p.r_body, p.x_L_x, p.x_L_y, p.r_ppu_body,
                                e1x, e1y, e2x, e2y, p.x_E_x, p.x_E_y, p.r_link)
    assert (p.x_head_x, p.x_head_y) == head
    assert p.clearance_user == pytest.approx(min(c_ppu, c_links), abs=2e-3)
    assert p.clearance_user > 0.1 and not p.user_contact     # the body is 0.45 m behind the hand
