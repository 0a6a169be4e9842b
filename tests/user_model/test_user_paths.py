"""Geometry of the user paths (Sec. I.A Motion Compression, Sec. IV.B scenarios)."""
import math

import numpy as np
import pytest

from interface import ParameterError
from interface.geometry import FLOOR_X, FLOOR_Y
from user_model import UserModel, circle_path, parse_waypoints, waypoint_path


def sample(path, n=4001):
    s = np.linspace(0.0, path.length, n)
    pts = np.array([path.at(si) for si in s])
    return s, pts


def polyline_length(xy):
    return float(np.sum(np.hypot(np.diff(xy[:, 0]), np.diff(xy[:, 1]))))


@pytest.mark.parametrize("direction", [1, -1])
def test_s1_circle_has_length_radius_and_fits(direction):
    L, R, cx, cy = 20.0, 1.5, 2.0, 2.0
    p = circle_path(L, R, cx, cy, direction, -math.pi / 2)
    assert p.length == pytest.approx(L)
    s, pts = sample(p, 20001)
    # every point at distance R from the centre (a circle)
    assert np.allclose(np.hypot(pts[:, 0] - cx, pts[:, 1] - cy), R, atol=1e-12)
    # arc length of the sampled curve = path length (parametrisation by arc length)
    assert polyline_length(pts[:, :2]) == pytest.approx(L, rel=1e-6)
    # Motion Compression keeps the (zero) turning of a straight target path: constant curvature
    assert np.all(pts[:, 3] == direction / R)
    # total turning = L / R
    assert pts[-1, 2] - pts[0, 2] == pytest.approx(direction * L / R)
    # starts at the bottom of the circle walking +x (CCW) or -x (CW)
    assert pts[0, 0] == pytest.approx(2.0) and pts[0, 1] == pytest.approx(0.5)
    assert math.cos(pts[0, 2]) == pytest.approx(direction)
    # body disc stays on the floor
    r_body = 0.25
    assert pts[:, 0].min() - r_body >= 0 and pts[:, 0].max() + r_body <= FLOOR_X
    assert pts[:, 1].min() - r_body >= 0 and pts[:, 1].max() + r_body <= FLOOR_Y


def test_heading_is_tangent_of_position():
    p = circle_path(20.0, 1.5, 2.0, 2.0, 1, 0.3)
    s, pts = sample(p, 20001)
    d = np.gradient(pts[:, :2], s, axis=0)
    assert np.allclose(d[1:-1, 0], np.cos(pts[1:-1, 2]), atol=1e-5)
    assert np.allclose(d[1:-1, 1], np.sin(pts[1:-1, 2]), atol=1e-5)


def test_model_refuses_circle_off_the_floor():
    with pytest.raises(ParameterError) as e:
        UserModel(R=1.9)              # 2 + 1.9 + 0.25 > 4
    assert "R" in e.value.name and "floor" in e.value.reason
    with pytest.raises(ParameterError) as e:
        UserModel(c_x=1.6)
    assert "c_x" in e.value.name
    with pytest.raises(ParameterError) as e:
        UserModel(r_body=0.6)
    assert "r_body" in e.value.name
    UserModel(R=1.75)                 # 2 + 1.75 + 0.25 = 4 exactly fits


def test_short_arc_bbox_is_exact():
    # a quarter circle does not need the full circle's room
    p = circle_path(0.5 * math.pi * 1.0, 1.0, 1.0, 1.0, 1, -math.pi / 2)  # (1,0) -> (2,1)
    xmin, xmax, ymin, ymax = p.bbox()
    assert (xmin, xmax, ymin, ymax) == pytest.approx((1.0, 2.0, 0.0, 1.0))


@pytest.mark.parametrize("text,turn_sign", [("0.6,0.8;3.0,0.8;3.0,3.4", 1),
                                            ("0.6,3.2;3.2,3.2;3.2,0.6", -1)])
def test_waypoint_corner_passed_within_smoothing_radius(text, turn_sign):
    r = 0.3
    pts_in = parse_waypoints(text)
    p = waypoint_path(pts_in, r, text)
    s, pts = sample(p, 40001)
    corner = np.array(pts_in[1])
    theta = math.pi / 2     # heading change at the corner
    dmin = np.min(np.hypot(pts[:, 0] - corner[0], pts[:, 1] - corner[1]))
    assert dmin <= r * (1.0 / math.cos(theta / 2) - 1.0) + 1e-6
    assert dmin == pytest.approx(r * (1.0 / math.cos(theta / 2) - 1.0), abs=1e-4)
    # starts and ends at the end points
    assert pts[0, :2] == pytest.approx(pts_in[0]) and pts[-1, :2] == pytest.approx(pts_in[-1])
    # length: polyline minus 2 r tan(theta/2) plus r theta
    poly = sum(math.dist(pts_in[i], pts_in[i + 1]) for i in range(len(pts_in) - 1))
    expect = poly - 2 * r * math.tan(theta / 2) + r * theta
    assert p.length == pytest.approx(expect, rel=1e-12)
    assert polyline_length(pts[:, :2]) == pytest.approx(expect, rel=1e-6)
    # the turn is an arc of curvature 1/r with the right sense, heading continuous
    assert set(np.unique(pts[:, 3])) <= {0.0, turn_sign / r}
    assert np.max(np.abs(np.diff(pts[:, 2]))) < 1e-3
    assert pts[-1, 2] - pts[0, 2] == pytest.approx(turn_sign * theta)


def test_waypoint_many_corners_length_and_continuity():
    text = "0.5,0.5;3.5,0.5;3.5,3.5;0.5,3.5;0.5,1.5;2.0,2.0"
    r = 0.4
    pts_in = parse_waypoints(text)
    p = waypoint_path(pts_in, r, text)
    s, pts = sample(p, 60001)
    assert polyline_length(pts[:, :2]) == pytest.approx(p.length, rel=1e-6)
    steps = np.hypot(np.diff(pts[:, 0]), np.diff(pts[:, 1]))
    assert steps.max() < 2.0 * p.length / 60000       # position continuous
    for c in pts_in[1:-1]:
        assert np.min(np.hypot(pts[:, 0] - c[0], pts[:, 1] - c[1])) <= r


def test_sharp_corners_with_zero_radius_visit_the_corner():
    p = waypoint_path(parse_waypoints("1,1;3,1;3,3"), 0.0)
    assert p.length == pytest.approx(4.0)
    x, y, h, k = p.at(2.0)
    assert (x, y) == pytest.approx((3.0, 1.0))


@pytest.mark.parametrize("text,needle", [
    ("1,1", "at least 2"),
    ("", "at least 2"),
    ("1,1;a,2", "not two numbers"),
    ("1,1;2", "form"),
    ("1,1;2,2,2", "form"),
    ("1,1;1,1", "coincide"),
    ("1,1;nan,2", "finite"),
    ("1,1;3,1;1,1", "reverses"),
])
def test_malformed_waypoints_are_refused(text, needle):
    with pytest.raises(ParameterError) as e:
        UserModel(path_kind=1, waypoints=text)
    assert e.value.name == "waypoints" and needle in e.value.reason


def test_turn_radius_too_big_names_r_turn():
    with pytest.raises(ParameterError) as e:
        UserModel(path_kind=1, waypoints="1,1;1.5,1;1.5,3", r_turn=0.6)
    assert e.value.name == "r_turn" and "0.500" in e.value.reason   # largest radius that fits


def test_waypoints_off_the_floor_are_refused():
    with pytest.raises(ParameterError) as e:
        UserModel(path_kind=1, waypoints="0.1,1;3,1")
    assert "waypoints" in e.value.name and "floor" in e.value.reason
