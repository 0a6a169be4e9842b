"""Method 4's reversal rule (C13, controller.reversal): the planner driven with a scripted head and hand."""
import math
import random

import pytest

from controller.arm_body import wrap
from controller.prepositioner import Prepositioner


def _planner(head, facing, **kw):
    """Method 4's planner for a user standing at ``head`` facing ``facing``, hand 0.45 m ahead, PPU beside it."""
    dx, dy = head[0] + 0.45 * math.cos(facing), head[1] + 0.45 * math.sin(facing)
    p = Prepositioner(method=4, x_head0_x=head[0], x_head0_y=head[1], x_E0_x=dx, x_E0_y=dy,
                      x_L0_x=dx + 0.8 * math.cos(facing + 1.5), x_L0_y=dy + 0.8 * math.sin(facing + 1.5), **kw)
    p.initialize()
    return p._planner


def _walk(pl, points, dt, jitter=0.0, seed=1, tau=0.05):
    """Step the planner along head positions ``points`` ((x, y, facing) per step), hand 0.45 m ahead; the
    head seen with an error of standard deviation ``jitter`` per coordinate, correlated over ``tau`` (the
    fused head of method 3 corrects towards the tracker with a 0.05 s time constant)."""
    rng = random.Random(seed)
    a = math.exp(-dt / tau)
    b = jitter * math.sqrt(1.0 - a * a)
    nx = ny = 0.0
    for hx, hy, f in points:
        nx, ny = a * nx + b * rng.gauss(0.0, 1.0), a * ny + b * rng.gauss(0.0, 1.0)
        dx, dy = hx + 0.45 * math.cos(f), hy + 0.45 * math.sin(f)
        pl.step(dx, dy, 0.0, 0.0, hx + nx, hy + ny, dt)


def _out_turn_back(dt, v=0.8, rate=1.5):
    """Walk 2 m east from (1, 2), stand 0.5 s, turn 180 degrees left on the spot (the head moving 0.1 m
    to the left on a half circle, as the battery's turn_on_spot), stand 0.5 s, walk 1.5 m west."""
    pts = []
    n = int(round(2.0 / v / dt))
    pts += [(1.0 + v * dt * (k + 1), 2.0, 0.0) for k in range(n)]
    pts += [(3.0, 2.0, 0.0)] * int(round(0.5 / dt))
    n = int(round(math.pi / rate / dt))
    for k in range(n):
        a = math.pi * (k + 1) / n
        pts.append((3.0 + 0.05 * math.sin(a), 2.05 - 0.05 * math.cos(a), a))
    pts += [(3.0, 2.1, math.pi)] * int(round(0.5 / dt))
    n = int(round(1.5 / v / dt))
    pts += [(3.0 - v * dt * (k + 1), 2.1, math.pi) for k in range(n)]
    return pts


@pytest.mark.parametrize("dt", [1e-3, 1e-2])
def test_after_a_turn_on_the_spot_the_walk_back_is_straight(dt):
    # the path back is a straight line: its walked curvature is zero and its heading is west; the heading
    # rope flips when the head walks back past its tail, which the curvature must not read as a curve
    pl = _planner((1.0, 2.0), 0.0)
    _walk(pl, _out_turn_back(dt), dt)
    assert pl.reversals == 1
    assert abs(pl.k) < 0.1
    assert abs(wrap(pl.psi - math.pi)) < math.radians(5.0)
    assert abs(wrap(pl.phi_pref - math.pi)) < math.radians(10.0)     # the preference (C4): ahead, not inside a curve


def test_the_same_walk_without_the_rule_reads_the_flip_as_a_curve():
    # the scenario does exercise the flip: with the rule off (dpsi_flip above pi) the walk back carries a
    # curvature of the order of 1 /m that the walked path does not have
    pl = _planner((1.0, 2.0), 0.0, dpsi_flip=3.2)
    _walk(pl, _out_turn_back(1e-2), 1e-2)
    assert pl.reversals == 0 and abs(pl.k) > 0.5


@pytest.mark.parametrize("dt", [1e-3, 1e-2])
@pytest.mark.parametrize("R, v", [(0.5, 1.2), (1.5, 1.4)])
def test_a_walked_circle_is_no_reversal(dt, R, v):
    # a steady turn (2.4 rad/s on 0.5 m at 1.2 m/s: sharper than any battery walk's steady curve) turns the
    # rope smoothly: no reversal, and the curvature is the circle's
    pl = _planner((2.0, 2.0 - R), 0.0)
    pts = []
    for k in range(int(2.0 * 2.0 * math.pi * R / v / dt)):
        a = -math.pi / 2 + v * k * dt / R
        pts.append((2.0 + R * math.cos(a), 2.0 + R * math.sin(a), a + math.pi / 2))
    _walk(pl, pts, dt)
    assert pl.reversals == 0
    # the rope's tail walks the circle of radius sqrt(R^2 - L^2): 1/R <= k <= 1/sqrt(R^2 - L^2) (and a little)
    assert 0.95 / R < pl.k < 1.05 / math.sqrt(R * R - (pl.L_heading + 0.02) ** 2)


@pytest.mark.parametrize("dt", [1e-3, 1e-2])
@pytest.mark.parametrize("jitter, seed", [(0.01, 3), (0.02, 3), (0.02, 4)])
def test_a_head_estimate_error_on_a_straight_walk_is_no_reversal(dt, jitter, seed):
    # a straight walk with the head estimate off by 1-2 cm (the fused head's error with the battery's bad
    # tracker is about 1.4 cm RMS): the rope's direction moves by a few hundredths of a radian a pull, far
    # below dpsi_flip
    pl = _planner((0.9, 2.0), 0.0)
    v = 0.8
    _walk(pl, [(0.9 + v * dt * (k + 1), 2.0, 0.0) for k in range(int(2.2 / v / dt))], dt, jitter=jitter, seed=seed)
    assert pl.reversals == 0
