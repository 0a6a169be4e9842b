"""Method 4's edge budget (C12): walking fast towards a box edge, the PPU reaches it with the hand."""
from __future__ import annotations

import math

import numpy as np

from controller.prepositioner import Prepositioner
from interface import geometry as g


def _walk_to_x_max(v, **kw):
    """Walk along y = 2.6 at ``v`` towards x_max, the PPU tracking its reference exactly.

    Returns the time the reference first comes within 5 cm of x_max, the time the hand reaches
    x_max, and the references (x_L_ref) of every step.
    """
    E0, D0 = (0.9, 2.6), (1.35, 2.6)
    p = Prepositioner(method=4, x_E0_x=D0[0], x_E0_y=D0[1], x_head0_x=E0[0], x_head0_y=E0[1],
                      x_L0_x=D0[0] + 0.805, x_L0_y=D0[1], **kw)
    p.initialize()
    dt = 1e-3
    t_edge, refs = None, []
    for k in range(int(2.6 / (v * dt))):
        s = v * dt * k
        p.x_E_x, p.x_E_y, p.v_E_x, p.v_E_y = D0[0] + s, D0[1], v, 0.0
        p.x_head_meas_x, p.x_head_meas_y = E0[0] + s, E0[1]
        p.x_L_x, p.x_L_y = p.x_L_ref_x, p.x_L_ref_y
        p.v_L_x, p.v_L_y = p.v_L_ref_x, p.v_L_ref_y
        p.step(k * dt, dt)
        refs.append((p.x_L_ref_x, p.x_L_ref_y))
        if t_edge is None and p.x_L_ref_x > g.BOX_X_MAX - 0.05:
            t_edge = k * dt
    return t_edge, (g.BOX_X_MAX - D0[0]) / v, np.array(refs)


def test_walking_fast_at_a_box_edge_the_ppu_gets_there_no_earlier_than_the_hand():
    # physics: the arm moves the handle relative to the PPU at 0.98 m/s at most; a PPU that stops at
    # the edge while the hand still walks towards it at 1.2 m/s holds the user back.  With the edge
    # budget (switched on: v_on 1.05 m/s) the reference reaches the edge when the hand does; without it
    # (the default, v_on = 100) it stops there about half a second earlier
    t_on, t_hand, _ = _walk_to_x_max(1.2, v_on=1.05)
    t_off, _, _ = _walk_to_x_max(1.2)
    assert t_on is not None and t_off is not None
    assert t_on >= t_hand - 0.05
    assert t_off < t_hand - 0.3


def test_the_edge_budget_leaves_a_walk_slower_than_the_arm_alone():
    # a walk at 0.7 m/s (below v_edge and v_on) gives the same references, bit for bit, as without
    _, _, a = _walk_to_x_max(0.7, v_on=1.05)
    _, _, b = _walk_to_x_max(0.7)
    assert np.array_equal(a, b)
    assert math.isfinite(a[-1, 0]) and a[:, 0].max() <= g.BOX_X_MAX
