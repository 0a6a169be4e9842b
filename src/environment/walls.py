"""Virtual walls of the target environment: straight segments with a spring-damper contact.

A wall is the segment p1 -> p2 in the target frame.  Its normal ``n`` is the
**left** of the direction p1 -> p2 (turned +90 deg): the free side.  The solid
lies on the right; a point on the right of the segment, within ``depth`` of the
line and between the end points (projection on [0, L]), penetrates by
``delta = -(P - p1) . n`` and is pushed along +n with::

    F = max(0, k*delta - d_wall*(v . n)) * n

(one-sided: the wall never pulls).  Deeper than ``depth`` the wall is not felt,
so a thin wall can be passed from behind and the other side of the segment is
free.  To bound a corridor, list its walls so that the corridor lies on each
wall's left.
"""
from __future__ import annotations

import math
from typing import NamedTuple, Tuple

from interface import ParameterError


class Wall(NamedTuple):
    """One wall segment with its precomputed unit direction and normal."""

    x1: float
    y1: float
    ex: float   #: unit direction p1 -> p2
    ey: float
    nx: float   #: unit normal = left of the direction (the free side)
    ny: float
    length: float


def make_wall(x1: float, y1: float, x2: float, y2: float) -> Wall:
    """Build a :class:`Wall` from its end points (target frame, m).

    Raises
    ------
    ValueError
        If the segment has (almost) zero length.
    """
    L = math.hypot(x2 - x1, y2 - y1)
    if not L > 1e-9:
        raise ValueError("the segment has zero length")
    ex, ey = (x2 - x1) / L, (y2 - y1) / L
    return Wall(x1, y1, ex, ey, -ey, ex, L)


def parse_walls(text: str, name: str = "walls") -> Tuple[Wall, ...]:
    """Parse ``"x1,y1,x2,y2;x1,y1,x2,y2;..."`` into walls.

    Parameters
    ----------
    text : str
        Segments separated by ``;``, four comma-separated numbers each (m,
        target frame).  Blanks and an empty trailing segment are ignored; the
        empty string means no walls.
    name : str
        Parameter name used in the error.

    Returns
    -------
    tuple of Wall

    Raises
    ------
    ParameterError
        Naming ``name``, the segment's index and what is wrong.
    """
    walls = []
    for i, part in enumerate(str(text).split(";")):
        part = part.strip()
        if not part:
            continue
        fields = [f.strip() for f in part.split(",")]
        if len(fields) != 4:
            raise ParameterError(name, text, f"segment {i} ({part!r}) needs 4 numbers x1,y1,x2,y2, "
                                             f"got {len(fields)}")
        try:
            vals = [float(f) for f in fields]
        except ValueError:
            raise ParameterError(name, text, f"segment {i} ({part!r}) has a non-numeric field") from None
        if not all(math.isfinite(v) for v in vals):
            raise ParameterError(name, text, f"segment {i} ({part!r}) has a non-finite coordinate")
        try:
            walls.append(make_wall(*vals))
        except ValueError as e:
            raise ParameterError(name, text, f"segment {i} ({part!r}): {e}") from None
    return tuple(walls)


def wall_force(X: float, Y: float, vX: float, vY: float, walls: Tuple[Wall, ...],
               k: float, d: float, depth: float) -> Tuple[float, float, bool, float]:
    """Contact force of all walls on a point (target frame).

    Parameters
    ----------
    X, Y : float
        Point (the proxy), m.
    vX, vY : float
        Its velocity, m/s.
    walls : tuple of Wall
    k : float
        Wall stiffness, N/m.
    d : float
        Wall damping, N s/m (acts only while in contact, never pulls).
    depth : float
        Penetration beyond which a wall is not felt, m.

    Returns
    -------
    FX, FY : float
        Sum of the contact forces, N.
    contact : bool
        True when at least one wall is penetrated.
    penetration : float
        Largest penetration, m (0 when free).
    """
    FX = FY = 0.0
    contact = False
    pen = 0.0
    for w in walls:
        rx, ry = X - w.x1, Y - w.y1
        delta = -(rx * w.nx + ry * w.ny)
        if delta <= 0.0 or delta > depth:
            continue
        a = rx * w.ex + ry * w.ey
        if a < 0.0 or a > w.length:
            continue
        contact = True
        if delta > pen:
            pen = delta
        fn = k * delta - d * (vX * w.nx + vY * w.ny)
        if fn > 0.0:
            FX += fn * w.nx
            FY += fn * w.ny
    return FX, FY, contact, pen
