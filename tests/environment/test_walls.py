"""Virtual walls: parsing, one-sided spring-damper contact along the normal (Sec. IV.B, S2)."""

import pytest

from environment.walls import make_wall, parse_walls, wall_force
from interface import ParameterError

K, D, DEPTH = 2000.0, 20.0, 0.2


def test_parse():
    ws = parse_walls(" 0,0, 2,0 ; 1,1,1,3;")
    assert len(ws) == 2
    assert (ws[0].nx, ws[0].ny) == (-0.0, 1.0)        # left of +x is +y
    assert (ws[1].nx, ws[1].ny) == (-1.0, 0.0)        # left of +y is -x
    assert ws[1].length == 2.0
    assert parse_walls("") == ()


@pytest.mark.parametrize("text", ["1,2,3", "1,2,3,4,5", "a,b,c,d", "1,1,1,1", "0,0,nan,1", "0,0,1,1;2,2"])
def test_malformed_walls_refused(text):
    with pytest.raises(ParameterError) as e:
        parse_walls(text)
    assert e.value.name == "walls"
    assert "segment" in e.value.reason


def test_pushes_back_along_normal_when_penetrated():
    w = (make_wall(0.0, 0.0, 2.0, 0.0),)   # free side y > 0, solid below
    FX, FY, contact, pen = wall_force(1.0, -0.05, 0.0, 0.0, w, K, D, DEPTH)
    assert contact and pen == pytest.approx(0.05)
    assert FX == 0.0 and FY == pytest.approx(K * 0.05)
    # oblique wall: force along its unit normal, magnitude k * depth
    w2 = (make_wall(0.0, 0.0, 3.0, 4.0),)
    n = (-0.8, 0.6)
    P = (1.5 - 0.03 * n[0], 2.0 - 0.03 * n[1])
    FX, FY, contact, _ = wall_force(*P, 0.0, 0.0, w2, K, D, DEPTH)
    assert contact
    assert (FX, FY) == pytest.approx((K * 0.03 * n[0], K * 0.03 * n[1]), rel=1e-9)


@pytest.mark.parametrize("P", [(1.0, 0.05), (1.0, -0.25), (-0.1, -0.05), (2.1, -0.05), (1.0, 0.0)])
def test_nothing_when_free(P):
    """Free side, deeper than the wall, beyond the end points, on the surface: no force."""
    w = (make_wall(0.0, 0.0, 2.0, 0.0),)
    FX, FY, contact, pen = wall_force(*P, 0.3, -0.2, w, K, D, DEPTH)
    assert (FX, FY, contact, pen) == (0.0, 0.0, False, 0.0)


def test_damping_is_one_sided():
    w = (make_wall(0.0, 0.0, 2.0, 0.0),)
    # moving in: more force (k delta + d |v|)
    _, F_in, _, _ = wall_force(1.0, -0.01, 0.0, -0.5, w, K, D, DEPTH)
    assert F_in == pytest.approx(K * 0.01 + D * 0.5)
    # leaving fast: the damper would pull; the wall never pulls
    _, F_out, contact, _ = wall_force(1.0, -0.01, 0.0, 5.0, w, K, D, DEPTH)
    assert F_out == 0.0 and contact
    # leaving slowly: k delta - d v
    _, F_slow, _, _ = wall_force(1.0, -0.01, 0.0, 0.2, w, K, D, DEPTH)
    assert F_slow == pytest.approx(K * 0.01 - D * 0.2)


def test_room_corner_sums_both_walls():
    """Floor y = 0 (free above) and wall x = 0 (free to the right) overlap at a room corner."""
    ws = parse_walls("-0.5,0,2,0;0,2,0,-0.5")
    assert wall_force(0.01, 0.01, 0.0, 0.0, ws, K, D, DEPTH)[2] is False
    FX, FY, contact, pen = wall_force(-0.01, -0.02, 0.0, 0.0, ws, K, D, DEPTH)
    assert contact and (FX, FY) == pytest.approx((K * 0.01, K * 0.02))
    assert pen == pytest.approx(0.02)
