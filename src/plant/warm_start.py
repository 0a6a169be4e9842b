"""The solver state that pymunk's pickling leaves out, so that a pickled plant continues bit for bit.

Chipmunk warm-starts its constraint solver: every step begins by applying the impulse each
joint accumulated in the step before (``jAcc`` of a groove joint, ``jnAcc`` of a slide joint),
scaled by ``dt / prev_dt`` with ``prev_dt`` the space's last step.  pymunk 7 pickles bodies,
joints and the space's settings but neither the accumulated impulses nor the last step, so an
unpickled space starts cold and drifts from the original by an ulp within one step (hidden by
the encoder quantisation for a while, then visible).  :func:`capture` reads these values from
Chipmunk's structures and :func:`restore` writes them back, for every constraint of the space (groove, slide, pivot and
rotary-limit joints).

The structures are opaque to pymunk's cffi interface, so the values are read at their offsets
in Chipmunk 7's ``cpSpace``, ``cpGrooveJoint`` and ``cpSlideJoint`` (64-bit).  Every access first
checks the layout against fields pymunk does expose (the space's iterations, gravity, damping
and current step; the joints' anchors, groove ends and limits, and the length of the impulse
against pymunk's ``impulse``), and refuses with
:class:`LayoutError` rather than read the wrong memory.
"""
from __future__ import annotations

import ctypes
import math

import pymunk
from pymunk._chipmunk_cffi import ffi

# byte offsets in Chipmunk 7 (cpConstraint header: 13 pointer-sized fields = 104 bytes)
_SPACE_ITER, _SPACE_GRAVITY, _SPACE_DAMPING, _SPACE_CURR_DT = 0, 8, 24, 88
#: joint type -> (offset of the accumulated impulse, its number of doubles, fields checked: (offset, getter))
_LAYOUT = {
    pymunk.SlideJoint: (208, 1, ((104, lambda j: j.anchor_a[0]), (112, lambda j: j.anchor_a[1]),
                                 (120, lambda j: j.anchor_b[0]), (128, lambda j: j.anchor_b[1]),
                                 (136, lambda j: j.min), (144, lambda j: j.max))),
    pymunk.GrooveJoint: (256, 2, ((120, lambda j: j.groove_a[0]), (128, lambda j: j.groove_a[1]),
                                  (136, lambda j: j.groove_b[0]), (144, lambda j: j.groove_b[1]),
                                  (152, lambda j: j.anchor_b[0]), (160, lambda j: j.anchor_b[1]))),
    pymunk.PivotJoint: (200, 2, ((104, lambda j: j.anchor_a[0]), (112, lambda j: j.anchor_a[1]),
                                 (120, lambda j: j.anchor_b[0]), (128, lambda j: j.anchor_b[1]))),
    pymunk.RotaryLimitJoint: (136, 1, ((104, lambda j: j.min), (112, lambda j: j.max))),
}


class LayoutError(RuntimeError):
    """Chipmunk's structures are not laid out as this module expects (another pymunk build)."""


def _addr(cdata) -> int:
    return int(ffi.cast("uintptr_t", cdata))


def _d(addr: int, off: int) -> ctypes.c_double:
    return ctypes.c_double.from_address(addr + off)


def _same(a: float, b: float) -> bool:
    return a == b or (math.isnan(a) and math.isnan(b))


def _check(ok: bool, what: str) -> None:
    if not ok:
        raise LayoutError(f"pymunk {pymunk.version}: the {what} is not where Chipmunk 7's layout puts it; "
                          "the solver state cannot be saved exactly")


def _space(space: pymunk.Space) -> int:
    a = _addr(space._space)
    g = space.gravity
    _check(ctypes.c_int.from_address(a + _SPACE_ITER).value == space.iterations
           and _same(_d(a, _SPACE_GRAVITY).value, g[0]) and _same(_d(a, _SPACE_GRAVITY + 8).value, g[1])
           and _same(_d(a, _SPACE_DAMPING).value, space.damping)
           and _same(_d(a, _SPACE_CURR_DT).value, space.current_time_step), "space's step")
    return a


def _joint(j) -> tuple:
    """(address, offset of the accumulated impulse, number of doubles), the layout checked.

    Besides the joint's own fields, the impulse itself is checked against pymunk's
    ``impulse`` (Chipmunk returns the length of the accumulated impulse).
    """
    layout = _LAYOUT.get(type(j))
    if layout is None:
        raise LayoutError(f"no warm-start state known for a {type(j).__name__}")
    off, n, fields = layout
    a = _addr(j._constraint)
    _check(all(_same(_d(a, o).value, get(j)) for o, get in fields), f"{type(j).__name__}'s fields")
    v = [_d(a, off + 8 * i).value for i in range(n)]
    length = abs(v[0]) if n == 1 else math.sqrt(v[0] * v[0] + v[1] * v[1])
    _check(_same(length, j.impulse), f"{type(j).__name__}'s impulse")
    return a, off, n


# cpBody: m 16, i 32, cog 48, p 64, v 80, a 112, w 120, transform (a, b, c, d, tx, ty) 136..176
_BODY_P, _BODY_TRANSFORM = 64, 136


def _body(b) -> int:
    """Address of a body's cpBody, the layout checked against pymunk's getters."""
    a = _addr(b._body)
    cog, v, pos, rot = b.center_of_gravity, b.velocity, b.position, b.rotation_vector
    _check(_same(_d(a, 16).value, b.mass) and _same(_d(a, 32).value, b.moment)
           and (_d(a, 48).value, _d(a, 56).value) == (cog[0], cog[1])
           and (_d(a, 80).value, _d(a, 88).value) == (v[0], v[1])
           and _d(a, 112).value == b.angle and _d(a, 120).value == b.angular_velocity
           and (_d(a, 136).value, _d(a, 144).value) == (rot[0], rot[1])
           and (_d(a, 168).value, _d(a, 176).value) == (pos[0], pos[1]), "body's centre of gravity")
    return a


def _body_raw(a: int) -> tuple:
    return tuple(_d(a, off).value for off in (_BODY_P, _BODY_P + 8)) + \
        tuple(_d(a, _BODY_TRANSFORM + 8 * i).value for i in range(6))


def capture(space: pymunk.Space) -> dict:
    """The space's last step, each constraint's accumulated impulse and each body's exact centre.

    A body's centre of gravity ``p`` and its transform are what Chipmunk integrates; pymunk
    pickles the position (the transform's origin) and sets it back through ``p = T cog + position``,
    which rounds differently for a body whose centre of gravity is off its origin (the links).
    """
    out = {"curr_dt": _d(_space(space), _SPACE_CURR_DT).value, "joints": [], "bodies": []}
    for j in space.constraints:
        a, off, n = _joint(j)
        out["joints"].append(tuple(_d(a, off + 8 * i).value for i in range(n)))
    for b in space.bodies:
        out["bodies"].append(_body_raw(_body(b)))
    return out


def restore(space: pymunk.Space, state: dict) -> None:
    """Write :func:`capture`'s values into an unpickled copy of the same space."""
    joints = list(space.constraints)
    if len(joints) != len(state["joints"]):
        raise LayoutError("the saved solver state has another number of joints")
    a = _space(space)
    for j, values in zip(joints, state["joints"]):
        off, n, fields = _LAYOUT.get(type(j), (None, None, None))
        if n != len(values):
            raise LayoutError(f"the saved solver state of a {type(j).__name__} has {len(values)} values")
        ja = _addr(j._constraint)
        _check(all(_same(_d(ja, o).value, get(j)) for o, get in fields), f"{type(j).__name__}'s fields")
        for i, v in enumerate(values):
            _d(ja, off + 8 * i).value = v
    bodies = list(space.bodies)
    if len(bodies) != len(state["bodies"]):
        raise LayoutError("the saved solver state has another number of bodies")
    for b, values in zip(bodies, state["bodies"]):
        ba = _body(b)
        for off, v in zip((_BODY_P, _BODY_P + 8) + tuple(_BODY_TRANSFORM + 8 * i for i in range(6)), values):
            _d(ba, off).value = v
    _d(a, _SPACE_CURR_DT).value = state["curr_dt"]
