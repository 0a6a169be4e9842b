"""Arc-length parametrised user paths: straight segments and circular arcs.

A path is a chain of segments of constant curvature ``k`` (0 for a straight
segment).  Position, heading and curvature are exact closed forms of the arc
length ``s``; there is no sampling.

Two builders cover the paper's scenarios (Sec. IV.B):

* :func:`circle_path` -- S1, a straight target path of a given length that
  Motion Compression maps onto a circular user path (Sec. I.A: the user path
  keeps the length and the turning angles of the target path; a straight
  line has none, so it becomes an arc of constant curvature).
* :func:`waypoint_path` -- S2 and user-scripted walks, a polyline whose
  corners are rounded by tangent circular arcs of radius ``r_turn``.
* :func:`figure_eight_path` -- two tangent circles walked one after the other,
  the curvature changing sign at the crossing point.
"""
from __future__ import annotations

import math
from typing import List, Sequence, Tuple

from interface.errors import ParameterError

_TWO_PI = 2.0 * math.pi


class Segment:
    """One piece of constant curvature.

    Parameters
    ----------
    s0 : float
        Arc length at the start of the segment, m.
    length : float
        Length of the segment, m (>= 0).
    x0, y0 : float
        Start point, m.
    h0 : float
        Heading at the start, rad (from +x, counter-clockwise).
    k : float
        Curvature, 1/m (> 0 turns left, < 0 turns right, 0 straight).
    """

    __slots__ = ("s0", "length", "x0", "y0", "h0", "k", "c0", "sn0")

    def __init__(self, s0, length, x0, y0, h0, k):
        self.s0, self.length = float(s0), float(length)
        self.x0, self.y0, self.h0, self.k = float(x0), float(y0), float(h0), float(k)
        self.c0, self.sn0 = math.cos(self.h0), math.sin(self.h0)

    def at(self, ds: float) -> Tuple[float, float, float]:
        """Position and heading ``ds`` metres after the segment start.

        Parameters
        ----------
        ds : float
            Arc length from the segment start, m.

        Returns
        -------
        x, y, h : float
            Position (m) and heading (rad).
        """
        k = self.k
        if k == 0.0:
            return self.x0 + ds * self.c0, self.y0 + ds * self.sn0, self.h0
        h = self.h0 + k * ds
        return (self.x0 + (math.sin(h) - self.sn0) / k,
                self.y0 - (math.cos(h) - self.c0) / k, h)

    def end(self) -> Tuple[float, float, float]:
        """Position and heading at the end of the segment."""
        return self.at(self.length)

    def bbox(self) -> Tuple[float, float, float, float]:
        """Exact axis-aligned bounding box ``(xmin, xmax, ymin, ymax)`` of the segment."""
        xa, ya, _ = self.at(0.0)
        xb, yb, _ = self.end()
        xs, ys = [xa, xb], [ya, yb]
        if self.k != 0.0 and self.length > 0.0:
            r = 1.0 / abs(self.k)
            # centre of the arc: to the left of the heading for k > 0
            cx = self.x0 - self.sn0 / self.k
            cy = self.y0 + self.c0 / self.k
            # polar angle of the point about the centre: heading -/+ pi/2
            sweep = self.k * self.length
            a0 = self.h0 - math.copysign(math.pi / 2, self.k)
            lo, hi = (a0, a0 + sweep) if sweep > 0 else (a0 + sweep, a0)
            if hi - lo >= _TWO_PI:
                return cx - r, cx + r, cy - r, cy + r
            n = math.ceil(lo / (math.pi / 2))
            while n * math.pi / 2 <= hi:
                a = n * math.pi / 2
                xs.append(cx + r * math.cos(a))
                ys.append(cy + r * math.sin(a))
                n += 1
        return min(xs), max(xs), min(ys), max(ys)


class Path:
    """A chain of :class:`Segment` evaluated by arc length.

    Parameters
    ----------
    segments : sequence of Segment
        Consecutive segments; ``segments[i+1].s0 == segments[i].s0 + length``.

    Notes
    -----
    :meth:`at` keeps a cursor on the last segment used, so evaluating at a
    non-decreasing arc length (the walk) costs O(1) per call.
    """

    def __init__(self, segments: Sequence[Segment]):
        if not segments:
            raise ValueError("a path needs at least one segment")
        self.segments: List[Segment] = list(segments)
        last = self.segments[-1]
        self.length = last.s0 + last.length
        self._i = 0

    def at(self, s: float) -> Tuple[float, float, float, float]:
        """Position, heading and curvature at arc length ``s`` (clipped to [0, length]).

        Parameters
        ----------
        s : float
            Arc length from the start of the path, m.

        Returns
        -------
        x, y : float
            Position, m.
        h : float
            Heading, rad, continuous along the path (not wrapped).
        k : float
            Curvature, 1/m (eq. 6: ``1/rho = d alpha / d s``).
        """
        if s < 0.0:
            s = 0.0
        elif s > self.length:
            s = self.length
        segs = self.segments
        i = self._i
        seg = segs[i]
        if s < seg.s0:
            while i > 0 and s < segs[i].s0:
                i -= 1
        else:
            n = len(segs) - 1
            while i < n and s > segs[i].s0 + segs[i].length:
                i += 1
        self._i = i
        seg = segs[i]
        x, y, h = seg.at(s - seg.s0)       # written out it saved about 0.2 us a step: not worth a copy
        return x, y, h, seg.k

    def bbox(self) -> Tuple[float, float, float, float]:
        """Exact bounding box ``(xmin, xmax, ymin, ymax)`` of the whole path."""
        boxes = [seg.bbox() for seg in self.segments]
        return (min(b[0] for b in boxes), max(b[1] for b in boxes),
                min(b[2] for b in boxes), max(b[3] for b in boxes))

    def check_fits(self, margin: float, floor_x: float, floor_y: float, names: str, values):
        """Raise :class:`ParameterError` unless the path, widened by ``margin``, fits the floor.

        Parameters
        ----------
        margin : float
            Body radius around the path, m.
        floor_x, floor_y : float
            Floor size, m (origin at a corner).
        names : str
            Parameter names to blame in the error.
        values : object
            Their values, for the error message.
        """
        xmin, xmax, ymin, ymax = self.bbox()
        tol = 1e-9
        if (xmin - margin < -tol or ymin - margin < -tol
                or xmax + margin > floor_x + tol or ymax + margin > floor_y + tol):
            raise ParameterError(
                names, values,
                f"the user path with the body radius {margin:g} m spans "
                f"x [{xmin - margin:.3f}, {xmax + margin:.3f}] m, "
                f"y [{ymin - margin:.3f}, {ymax + margin:.3f}] m and leaves the "
                f"{floor_x:g} x {floor_y:g} m floor [0, {floor_x:g}] x [0, {floor_y:g}]")


def circle_path(length: float, R: float, cx: float, cy: float, direction: int,
                phi0: float) -> Path:
    """S1: a straight target path of ``length`` mapped onto a circle of radius ``R``.

    Parameters
    ----------
    length : float
        Target-path length = user-path length, m (Motion Compression keeps it).
    R : float
        Radius of the circular user path, m.
    cx, cy : float
        Centre of the circle, m.
    direction : {+1, -1}
        +1 counter-clockwise, -1 clockwise.
    phi0 : float
        Polar angle of the start point about the centre, rad.

    Returns
    -------
    Path
        One arc of curvature ``direction / R``; it may wind round the circle
        more than once (20 m on R = 1.5 m is 2.1 turns).

    Notes
    -----
    Sec. I.A: the user path conserves the length and the turning angles of the
    target path with a minimal curvature difference; for a straight target
    path that fits nowhere straight, the constant-curvature circle is that
    path (assumption U1 in docs/user_model.md).
    """
    x0 = cx + R * math.cos(phi0)
    y0 = cy + R * math.sin(phi0)
    h0 = phi0 + direction * math.pi / 2
    return Path([Segment(0.0, length, x0, y0, h0, direction / R)])


def figure_eight_path(length: float, R: float, cx: float, cy: float, direction: int,
                      heading0: float) -> Path:
    """A figure-eight: full circles of radius ``R`` alternately to the left and to the right.

    Parameters
    ----------
    length : float
        Path length, m (a whole eight is ``4 pi R``).
    R : float
        Radius of each lobe, m.
    cx, cy : float
        The crossing point, where the walk starts and the curvature changes sign, m.
    direction : {+1, -1}
        +1: the first lobe turns left (counter-clockwise), -1: right.
    heading0 : float
        Heading at the crossing point, rad.

    Returns
    -------
    Path
        Arcs of curvature ``+-direction / R`` and length ``2 pi R`` each (the last one cut to
        ``length``); the heading is continuous, the curvature jumps at the crossing.

    Notes
    -----
    The lobe centres are ``(cx, cy) +- R (-sin heading0, cos heading0)``; the eight spans
    ``4 R`` across the crossing heading and ``2 R`` along it.
    """
    segs: List[Segment] = []
    s, h, sign = 0.0, heading0, float(direction)
    lobe = _TWO_PI * R
    while s < length - 1e-12:
        ell = min(lobe, length - s)
        segs.append(Segment(s, ell, cx, cy, h, sign / R))
        s += ell
        h += sign * _TWO_PI
        sign = -sign
    return Path(segs)


def parse_waypoints(text: str) -> List[Tuple[float, float]]:
    """Parse ``"x1,y1;x2,y2;..."`` into a list of points.

    Parameters
    ----------
    text : str
        Points separated by ``;``, coordinates by ``,`` (m). Blank entries
        (e.g. a trailing ``;``) are ignored.

    Returns
    -------
    list of (float, float)

    Raises
    ------
    ParameterError
        Naming ``waypoints`` when an entry is not two finite numbers, fewer
        than two points are given, or two consecutive points coincide.
    """
    pts = []
    entries = [e.strip() for e in str(text).split(";")]
    entries = [e for e in entries if e]
    for i, e in enumerate(entries, start=1):
        parts = [p.strip() for p in e.split(",")]
        if len(parts) != 2:
            raise ParameterError("waypoints", text,
                                 f"point {i} '{e}' is not of the form 'x,y'")
        try:
            x, y = float(parts[0]), float(parts[1])
        except ValueError:
            raise ParameterError("waypoints", text,
                                 f"point {i} '{e}' is not two numbers") from None
        if not (math.isfinite(x) and math.isfinite(y)):
            raise ParameterError("waypoints", text, f"point {i} '{e}' is not finite")
        pts.append((x, y))
    if len(pts) < 2:
        raise ParameterError("waypoints", text,
                             f"needs at least 2 points 'x1,y1;x2,y2', got {len(pts)}")
    for i in range(len(pts) - 1):
        (xa, ya), (xb, yb) = pts[i], pts[i + 1]
        if math.hypot(xb - xa, yb - ya) < 1e-6:
            raise ParameterError("waypoints", text,
                                 f"points {i + 1} and {i + 2} coincide at ({xa:g}, {ya:g})")
    return pts


def waypoint_path(points: Sequence[Tuple[float, float]], r_turn: float,
                  text: str = "") -> Path:
    """A polyline with every corner rounded by a tangent arc of radius ``r_turn``.

    Parameters
    ----------
    points : sequence of (float, float)
        At least two points, consecutive ones distinct (see :func:`parse_waypoints`).
    r_turn : float
        Radius of the corner arcs, m; 0 keeps sharp corners (heading jumps).
    text : str, optional
        The original ``waypoints`` string, for error messages.

    Returns
    -------
    Path

    Raises
    ------
    ParameterError
        ``waypoints`` for a 180 deg reversal; ``r_turn`` when the arcs at the
        two ends of a segment need more than its length.

    Notes
    -----
    A corner that turns the heading by ``theta`` is replaced by an arc of
    angle ``theta`` that starts and ends ``r_turn tan(theta/2)`` from the
    corner; the arc's midpoint lies ``r_turn (1/cos(theta/2) - 1)`` from the
    corner.  The path is shorter than the polyline by
    ``sum(2 r tan(theta/2) - r theta)``.
    """
    n = len(points)
    heads, lens = [], []
    for i in range(n - 1):
        dx = points[i + 1][0] - points[i][0]
        dy = points[i + 1][1] - points[i][1]
        heads.append(math.atan2(dy, dx))
        lens.append(math.hypot(dx, dy))
    turns = []  # signed turning angle at interior point i (1..n-2)
    for i in range(1, n - 1):
        d = heads[i] - heads[i - 1]
        d = (d + math.pi) % _TWO_PI - math.pi
        if abs(abs(d) - math.pi) < 1e-9:
            raise ParameterError("waypoints", text or points,
                                 f"the path reverses by 180 deg at point {i + 1}; a walking "
                                 f"user turns on an arc, add an intermediate point")
        turns.append(d)
    tang = [0.0] + [r_turn * math.tan(abs(d) / 2) for d in turns] + [0.0]
    for i in range(n - 1):
        need = tang[i] + tang[i + 1]
        if need > lens[i] + 1e-12:
            # largest radius that fits this segment
            t_unit = ((math.tan(abs(turns[i - 1]) / 2) if i > 0 else 0.0)
                      + (math.tan(abs(turns[i]) / 2) if i < n - 2 else 0.0))
            r_max = lens[i] / t_unit
            raise ParameterError("r_turn", r_turn,
                                 f"too big for segment {i + 1} (points {i + 1}-{i + 2}, length "
                                 f"{lens[i]:.3f} m): its corner arcs need {need:.3f} m; "
                                 f"r_turn <= {r_max:.3f} m fits")
    segs: List[Segment] = []
    s = 0.0
    h_cont = heads[0]  # continuous heading
    x, y = points[0]
    for i in range(n - 1):
        if i > 0:
            h_cont += turns[i - 1]
        # straight part of segment i
        L = lens[i] - tang[i] - tang[i + 1]
        if i == 0 or tang[i] == 0.0:
            x = points[i][0] + tang[i] * math.cos(heads[i])
            y = points[i][1] + tang[i] * math.sin(heads[i])
        segs.append(Segment(s, L, x, y, h_cont, 0.0))
        s += L
        x, y, _ = segs[-1].end()
        if i < n - 2 and r_turn > 0.0 and turns[i] != 0.0:
            d = turns[i]
            arc = Segment(s, r_turn * abs(d), x, y, h_cont, math.copysign(1.0 / r_turn, d))
            segs.append(arc)
            s += arc.length
            x, y, _ = arc.end()
    return Path(segs)
