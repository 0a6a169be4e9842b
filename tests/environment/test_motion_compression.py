"""Motion Compression mapping (Sec. I.A): round trip, arc length, orientation, force/power."""
import math

import numpy as np
import pytest

from environment.motion_compression import CircleMap, MotionCompression, PathFrame, wrap_angle

R, C = 1.5, (2.0, 2.0)


def mc(direction=1, phi0=-math.pi / 2, heading=0.0, x0=0.0, y0=0.0, exact=True):
    path = PathFrame(x0, y0, heading)
    circle = CircleMap(R, C[0], C[1], direction, phi0)
    return MotionCompression(path, circle, phi0, exact_force=exact)


def walk(n=6000, length=25.0):
    """A target-frame walk along the path with lateral wiggle: s from -1 to length - 1."""
    s = np.linspace(-1.0, length - 1.0, n)
    d = 0.4 * np.sin(1.3 * s)
    return s, d


def test_wrap_angle():
    assert wrap_angle(3 * math.pi) == pytest.approx(-math.pi)
    assert wrap_angle(0.5) == 0.5
    assert wrap_angle(-7.0) == pytest.approx(-7.0 + 2 * math.pi)


@pytest.mark.parametrize("direction", [1, -1])
def test_round_trip_over_several_laps(direction):
    """Target -> user -> target to 1e-9 along 25 m (2.65 laps of a 1.5 m circle)."""
    m = mc(direction, phi0=0.3, heading=0.7, x0=1.0, y0=-2.0)
    s, d = walk()
    assert (s[-1] - s[0]) / (2 * math.pi * R) > 2.5
    m.phi = m.circle.phi0 + direction * s[0] / R
    for si, di in zip(s, d):
        X, Y = m.path.from_path(si, di)
        ux, uy = m.target_to_user(X, Y)
        X2, Y2 = m.user_to_target(ux, uy)
        assert abs(X2 - X) < 1e-9 and abs(Y2 - Y) < 1e-9
        assert abs(m.s - si) < 1e-9 and abs(m.d - di) < 1e-9


def test_inverse_then_forward_round_trip():
    """User -> target -> user for random points near the circle, walked around three laps."""
    m = mc(-1)
    rng = np.random.default_rng(1)
    for phi in np.linspace(0, -6 * math.pi, 3000):
        rho = R + rng.uniform(-0.6, 0.6)
        ux, uy = C[0] + rho * math.cos(phi), C[1] + rho * math.sin(phi)
        X, Y = m.user_to_target(ux, uy)
        u2 = m.target_to_user(X, Y)
        assert abs(u2[0] - ux) < 1e-9 and abs(u2[1] - uy) < 1e-9
    # three clockwise laps from phi = 0 to -6 pi: s = dir R (phi - phi0), phi0 = -pi/2, unwrapped
    assert m.phi == pytest.approx(-6 * math.pi, abs=1e-12)
    assert m.s == pytest.approx(R * (6 * math.pi - math.pi / 2), abs=1e-9)


@pytest.mark.parametrize("direction", [1, -1])
def test_distances_preserved(direction):
    """Arc length along the user path equals distance along the target path; lateral distance kept."""
    cm = CircleMap(R, *C, direction, 0.2)
    s = np.linspace(0.0, 20.0, 200001)
    pts = np.array([cm.forward(si, 0.0)[:2] for si in s[::100]])
    # polyline over 2001 points approximates the arc (chord error ~ L h^2 / (24 R^2))
    L = np.sum(np.hypot(*np.diff(pts, axis=0).T))
    assert L == pytest.approx(20.0, abs=20.0 * 0.01 ** 2 / (24 * R ** 2) * 1.01)
    # exact: every path point is on the circle, polar angle advances by s/R
    for si in (0.0, 3.3, 17.9):
        x, y, phi = cm.forward(si, 0.0)
        assert math.hypot(x - C[0], y - C[1]) == pytest.approx(R, abs=1e-12)
        x2, y2, _ = cm.forward(si, 0.37)
        assert math.hypot(x2 - x, y2 - y) == pytest.approx(0.37, abs=1e-12)


@pytest.mark.parametrize("direction", [1, -1])
def test_local_isometry_on_path_and_orientation(direction):
    """On the path the Jacobian is a rotation (det +1: turning and handedness kept)."""
    cm = CircleMap(R, *C, direction, 1.0)
    h = 1e-6
    for s in (0.0, 5.0, 13.0):
        x0, y0, phi = cm.forward(s, 0.0)
        xs, ys, _ = cm.forward(s + h, 0.0)
        xd, yd, _ = cm.forward(s, h)
        J = np.array([[xs - x0, xd - x0], [ys - y0, yd - y0]]) / h
        assert np.allclose(J.T @ J, np.eye(2), atol=1e-6)
        assert np.linalg.det(J) == pytest.approx(1.0, abs=1e-6)   # left stays left
        # walking +s goes around the centre counter-clockwise for +1, clockwise for -1
        cross = (x0 - C[0]) * J[1, 0] - (y0 - C[1]) * J[0, 0]
        assert np.sign(cross) == direction
        # analytic frame equals the numerical Jacobian columns
        tx, ty, nx, ny = cm.frame(phi)
        assert np.allclose(J[:, 0], [tx, ty], atol=1e-6) and np.allclose(J[:, 1], [nx, ny], atol=1e-6)


@pytest.mark.parametrize("exact", [True, False])
def test_virtual_work_along_the_path(exact):
    """F_user . v_user == F_target . v_target for motion along the path (d = 0), both force maps."""
    m = mc(1, heading=0.4, exact=exact)
    rng = np.random.default_rng(2)
    h = 1e-7
    for s in np.linspace(0.0, 20.0, 41):
        X, Y = m.path.from_path(s, 0.0)
        ux, uy = m.target_to_user(X, Y)
        m.user_to_target(ux, uy)
        FX, FY = rng.normal(size=2) * 50
        Fux, Fuy = m.force_to_user(FX, FY)
        # user velocity: walk along the circle at 1.1 m/s plus a lateral component
        tx, ty, nx, ny = m.circle.frame(m.phi)
        vux, vuy = 1.1 * tx + 0.3 * nx, 1.1 * ty + 0.3 * ny
        # target velocity by finite differences of the inverse mapping (independent of J)
        m2 = mc(1, heading=0.4)
        m2.phi = m.phi
        Xa, Ya = m2.user_to_target(ux - vux * h, uy - vuy * h)
        Xb, Yb = m2.user_to_target(ux + vux * h, uy + vuy * h)
        vX, vY = (Xb - Xa) / (2 * h), (Yb - Ya) / (2 * h)
        assert Fux * vux + Fuy * vuy == pytest.approx(FX * vX + FY * vY, abs=1e-5)
        # the force magnitude is kept on the path
        assert math.hypot(Fux, Fuy) == pytest.approx(math.hypot(FX, FY), rel=1e-12)


def test_virtual_work_off_the_path_exact_map_only():
    """Off the path (d = 0.4) the exact map J^-T keeps power, the pure rotation does not."""
    h = 1e-7
    res = {}
    for exact in (True, False):
        m = mc(1, exact=exact)
        X, Y = m.path.from_path(3.0, 0.4)
        ux, uy = m.target_to_user(X, Y)
        m.user_to_target(ux, uy)
        FX, FY = 40.0, -10.0
        Fux, Fuy = m.force_to_user(FX, FY)
        tx, ty, _, _ = m.circle.frame(m.phi)
        vux, vuy = 1.0 * tx, 1.0 * ty
        Xb, Yb = m.user_to_target(ux + vux * h, uy + vuy * h)
        Xa, Ya = m.user_to_target(ux - vux * h, uy - vuy * h)
        vX, vY = (Xb - Xa) / (2 * h), (Yb - Ya) / (2 * h)
        res[exact] = (Fux * vux + Fuy * vuy, FX * vX + FY * vY)
        # the velocity map agrees with the finite differences
        m.user_to_target(ux, uy)
        assert np.allclose(m.velocity_to_target(vux, vuy), (vX, vY), atol=1e-6)
    assert res[True][0] == pytest.approx(res[True][1], abs=1e-5)
    # rotation: user power = target power * rho/R with rho = R - 0.4
    assert res[False][0] == pytest.approx(res[False][1] * (R - 0.4) / R, abs=1e-5)


def test_centre_keeps_previous_angle():
    cm = CircleMap(R, *C, 1, 0.0)
    s, d, phi = cm.inverse(C[0], C[1], 7.0)
    assert phi == 7.0 and d == pytest.approx(R)


def test_bad_circle_refused():
    with pytest.raises(ValueError):
        CircleMap(0.0, 0, 0, 1, 0)
    with pytest.raises(ValueError):
        CircleMap(1.0, 0, 0, 0, 0)
