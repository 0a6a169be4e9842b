"""Motion Compression of a straight target path onto a circular user path (Sec. I.A, ref. [2]).

Three frames are involved:

* the **target frame** (X, Y): the remote environment, where the walls are;
* the **path coordinates** (s, d) of one straight target path: s is the
  distance travelled along the path from its start point, d the lateral offset
  to the **left** of the walking direction;
* the **user frame** (x, y): the 4 x 4 m floor.

The user path is the circle of radius ``R`` about ``c``; a target point (s, d)
maps to the user point::

    u = c + (R - dir*d) * (cos(phi), sin(phi)),   phi = phi0 + dir*s/R

``dir = +1`` walks the circle counter-clockwise, ``-1`` clockwise.  Walking in
+s walks along the circle in direction ``dir``; the left side of the target path
maps to the left side of the walking direction on the circle (the inside for
CCW, the outside for CW).  The mapping keeps arc length on the path (d = 0) and
lateral distances exactly, which is what Motion Compression asks of the user
path (length and turning angles preserved, Sec. I.A).

Everything here works on plain floats (the hot path of the component).
"""
from __future__ import annotations

import math
from typing import Tuple

TWO_PI = 2.0 * math.pi


def wrap_angle(a: float) -> float:
    """Wrap an angle to [-pi, pi).

    Parameters
    ----------
    a : float
        Angle, rad.

    Returns
    -------
    float
        ``a`` shifted by a multiple of 2 pi into [-pi, pi).
    """
    return (a + math.pi) % TWO_PI - math.pi


class PathFrame:
    """Target frame <-> path coordinates of a straight target path.

    Parameters
    ----------
    x0, y0 : float
        Start point of the target path in the target frame, m.
    heading : float
        Direction of the target path in the target frame, rad (0 = +X).

    Notes
    -----
    ``s = (P - p0) . t``, ``d = (P - p0) . n`` with ``t = (cos, sin)(heading)``
    and ``n`` = ``t`` turned +90 deg (the left of the walking direction).
    """

    def __init__(self, x0: float = 0.0, y0: float = 0.0, heading: float = 0.0):
        self.x0, self.y0 = float(x0), float(y0)
        self.tx, self.ty = math.cos(heading), math.sin(heading)

    def to_path(self, X: float, Y: float) -> Tuple[float, float]:
        """Target-frame point -> (s, d), m."""
        dx, dy = X - self.x0, Y - self.y0
        return dx * self.tx + dy * self.ty, dy * self.tx - dx * self.ty

    def from_path(self, s: float, d: float) -> Tuple[float, float]:
        """(s, d) -> target-frame point (X, Y), m."""
        return self.x0 + s * self.tx - d * self.ty, self.y0 + s * self.ty + d * self.tx

    def vec_to_path(self, ax: float, ay: float) -> Tuple[float, float]:
        """Target-frame vector (force, velocity) -> its (along, left) components."""
        return ax * self.tx + ay * self.ty, ay * self.tx - ax * self.ty

    def vec_from_path(self, a_s: float, a_d: float) -> Tuple[float, float]:
        """(along, left) components -> target-frame vector."""
        return a_s * self.tx - a_d * self.ty, a_s * self.ty + a_d * self.tx


class CircleMap:
    """Path coordinates (s, d) <-> user-frame point on and around the circle.

    Parameters
    ----------
    R : float
        Radius of the user path, m (> 0).
    c_x, c_y : float
        Centre of the user path in the user frame, m.
    direction : int
        +1: walking +s goes counter-clockwise; -1: clockwise.
    phi0 : float
        Polar angle of the start of the target path (s = 0) on the circle, rad.
    rho_min : float
        Smallest distance from the centre used in the Jacobian's length scale
        ``R / rho`` (keeps the force map bounded at the centre), m.

    Notes
    -----
    Jacobian of ``u(s, d)``: ``du/ds = (rho/R) t_u``, ``du/dd = n_u`` with
    ``rho = R - dir*d``, the unit tangent ``t_u = dir*(-sin phi, cos phi)`` (the
    walking direction) and ``n_u = dir*(-cos phi, -sin phi)`` (its left).  So
    the mapping is a local isometry on the path (rho = R) and stretches the
    along-path direction by ``rho/R`` off the path.
    """

    def __init__(self, R: float, c_x: float, c_y: float, direction: int, phi0: float,
                 rho_min: float = 0.05):
        if not R > 0.0:
            raise ValueError("R must be positive")
        if direction not in (1, -1):
            raise ValueError("direction must be +1 or -1")
        self.R, self.cx, self.cy = float(R), float(c_x), float(c_y)
        self.dir = int(direction)
        self.phi0 = float(phi0)
        self.rho_min = float(rho_min)

    # -- points -----------------------------------------------------------
    def forward(self, s: float, d: float) -> Tuple[float, float, float]:
        """Path coordinates -> user point.

        Parameters
        ----------
        s, d : float
            Distance along the target path and lateral offset to its left, m.

        Returns
        -------
        x, y : float
            User-frame point, m.
        phi : float
            Its (unwrapped) polar angle about the centre, rad.
        """
        phi = self.phi0 + self.dir * s / self.R
        rho = self.R - self.dir * d
        return self.cx + rho * math.cos(phi), self.cy + rho * math.sin(phi), phi

    def inverse(self, x: float, y: float, phi_prev: float) -> Tuple[float, float, float]:
        """User point -> path coordinates, on the branch nearest ``phi_prev``.

        Parameters
        ----------
        x, y : float
            User-frame point, m.
        phi_prev : float
            Unwrapped polar angle of the previous point, rad; the new angle is
            taken within pi of it, so the mapping unwraps continuously over any
            number of laps as long as a step moves less than half a lap.

        Returns
        -------
        s, d : float
            Path coordinates, m.
        phi : float
            Unwrapped polar angle, rad (keep it for the next call).

        Notes
        -----
        At the centre itself the angle is undefined; ``phi_prev`` is kept.
        Points with ``rho > R`` on the inside (CCW) side get negative d and
        vice versa: ``d = dir*(R - rho)``.
        """
        dx, dy = x - self.cx, y - self.cy
        rho = math.hypot(dx, dy)
        if rho > 1e-12:
            phi = phi_prev + wrap_angle(math.atan2(dy, dx) - phi_prev)
        else:
            phi = phi_prev
        s = self.dir * self.R * (phi - self.phi0)
        d = self.dir * (self.R - rho)
        return s, d, phi

    # -- vectors ----------------------------------------------------------
    def frame(self, phi: float) -> Tuple[float, float, float, float]:
        """Unit tangent (walking direction) and its left normal at angle ``phi``.

        Returns
        -------
        tx, ty, nx, ny : float
            ``t_u = dir*(-sin, cos)``, ``n_u = dir*(-cos, -sin)``.
        """
        c, s = math.cos(phi), math.sin(phi)
        k = self.dir
        return -k * s, k * c, -k * c, -k * s

    def scale(self, d: float) -> float:
        """Length scale ``rho/R`` of the along-path direction at offset ``d``."""
        return max(self.R - self.dir * d, self.rho_min) / self.R

    def vec_to_user(self, a_s: float, a_d: float, phi: float, d: float,
                    exact: bool = True) -> Tuple[float, float]:
        """Map a force from path components to the user frame.

        Parameters
        ----------
        a_s, a_d : float
            Force along the target path and to its left, N.
        phi, d : float
            Polar angle and lateral offset where the force acts.
        exact : bool
            True: ``F_u = J^{-T} F_t`` (virtual work preserved everywhere:
            ``F_u . v_u == F_t . v_t``); False: pure rotation into the local
            tangent frame (the length scale ``rho/R`` is ignored; exact on the
            path, d = 0).

        Returns
        -------
        Fx, Fy : float
            User-frame force, N.
        """
        tx, ty, nx, ny = self.frame(phi)
        k = a_s / self.scale(d) if exact else a_s
        return k * tx + a_d * nx, k * ty + a_d * ny

    def velocity_to_path(self, vx: float, vy: float, phi: float, d: float) -> Tuple[float, float]:
        """User-frame velocity -> (ds/dt, dd/dt) via ``J^{-1}``."""
        tx, ty, nx, ny = self.frame(phi)
        return (vx * tx + vy * ty) / self.scale(d), vx * nx + vy * ny

    def velocity_to_user(self, vs: float, vd: float, phi: float, d: float) -> Tuple[float, float]:
        """(ds/dt, dd/dt) -> user-frame velocity via ``J``."""
        tx, ty, nx, ny = self.frame(phi)
        k = vs * self.scale(d)
        return k * tx + vd * nx, k * ty + vd * ny


class MotionCompression:
    """Stateful user <-> target mapping: a straight target path on a circle.

    Parameters
    ----------
    path : PathFrame
        The straight target path in the target frame.
    circle : CircleMap
        The circular user path.
    phi_start : float
        Polar angle near which the first user point lies (branch selection), rad.
    exact_force : bool
        See :meth:`CircleMap.vec_to_user`.

    Notes
    -----
    :meth:`user_to_target` keeps the unwrapped angle of the last point; the
    vector maps act at that last point (Sec. III.A: forces from the target
    environment are transformed back with the inverse transformation).
    """

    def __init__(self, path: PathFrame, circle: CircleMap, phi_start: float,
                 exact_force: bool = True):
        self.path, self.circle = path, circle
        self.phi = float(phi_start)
        self.s = self.d = 0.0
        self.exact = bool(exact_force)
        self._frame_at(self.phi, self.d)

    # The per-step methods below compose the CircleMap and PathFrame methods
    # written out, with the same floating-point operations; the circle's frame
    # and length scale at the last point (needed by both vector maps) are
    # computed once per point, in :meth:`user_to_target` (and again if ``phi``
    # or ``d`` were assigned from outside).
    def _frame_at(self, phi: float, d: float) -> None:
        self._fphi, self._fd = phi, d
        c = self.circle
        cs, sn = math.cos(phi), math.sin(phi)
        k = c.dir
        self._tx, self._ty, self._nx, self._ny = -k * sn, k * cs, -k * cs, -k * sn
        rho = c.R - k * d
        self._scale = (c.rho_min if c.rho_min > rho else rho) / c.R      # CircleMap.scale(d)

    def user_to_target(self, x: float, y: float) -> Tuple[float, float]:
        """User point -> target point; updates the branch state."""
        c = self.circle
        # CircleMap.inverse(x, y, self.phi)
        dx, dy = x - c.cx, y - c.cy
        rho = math.hypot(dx, dy)
        phi = self.phi
        if rho > 1e-12:
            phi = phi + ((math.atan2(dy, dx) - phi + math.pi) % TWO_PI - math.pi)
        k, R = c.dir, c.R
        s = k * R * (phi - c.phi0)
        d = k * (R - rho)
        self.s, self.d, self.phi = s, d, phi
        # self._frame_at(phi, d), written out
        self._fphi, self._fd = phi, d
        cs, sn = math.cos(phi), math.sin(phi)
        self._tx, self._ty, self._nx, self._ny = -k * sn, k * cs, -k * cs, -k * sn
        rho = R - k * d
        rho_min = c.rho_min
        self._scale = (rho_min if rho_min > rho else rho) / R
        # PathFrame.from_path(s, d)
        p = self.path
        return p.x0 + s * p.tx - d * p.ty, p.y0 + s * p.ty + d * p.tx

    def target_to_user(self, X: float, Y: float) -> Tuple[float, float]:
        """Target point -> user point (unique; no state)."""
        s, d = self.path.to_path(X, Y)
        x, y, _ = self.circle.forward(s, d)
        return x, y

    def force_to_user(self, FX: float, FY: float) -> Tuple[float, float]:
        """Target-frame force at the last point -> user-frame force."""
        if self.phi is not self._fphi or self.d is not self._fd:
            self._frame_at(self.phi, self.d)
        p = self.path
        a_s, a_d = FX * p.tx + FY * p.ty, FY * p.tx - FX * p.ty        # PathFrame.vec_to_path
        k = a_s / self._scale if self.exact else a_s                    # CircleMap.vec_to_user
        return k * self._tx + a_d * self._nx, k * self._ty + a_d * self._ny

    def velocity_to_target(self, vx: float, vy: float) -> Tuple[float, float]:
        """User-frame velocity at the last point -> target-frame velocity."""
        if self.phi is not self._fphi or self.d is not self._fd:
            self._frame_at(self.phi, self.d)
        tx, ty = self._tx, self._ty
        vs = (vx * tx + vy * ty) / self._scale                         # CircleMap.velocity_to_path
        vd = vx * self._nx + vy * self._ny
        p = self.path
        return vs * p.tx - vd * p.ty, vs * p.ty + vd * p.tx              # PathFrame.vec_from_path


class IdentityMapping:
    """The target frame is the user frame (scenario S2: walls on the floor).

    Same interface as :class:`MotionCompression`; ``path`` only serves to
    report path coordinates.
    """

    def __init__(self, path: PathFrame):
        self.path = path
        self.s = self.d = 0.0

    def user_to_target(self, x: float, y: float) -> Tuple[float, float]:
        """Identity; records the path coordinates of the point."""
        self.s, self.d = self.path.to_path(x, y)
        return x, y

    def target_to_user(self, X: float, Y: float) -> Tuple[float, float]:
        """Identity."""
        return X, Y

    def force_to_user(self, FX: float, FY: float) -> Tuple[float, float]:
        """Identity."""
        return FX, FY

    def velocity_to_target(self, vx: float, vy: float) -> Tuple[float, float]:
        """Identity."""
        return vx, vy
