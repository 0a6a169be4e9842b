"""The solver state that pymunk's pickling leaves out, so that a pickled plant continues bit for bit.

Chipmunk warm-starts its constraint solver: every step begins by applying the impulse each
joint accumulated in the step before (``jAcc`` of a groove joint, ``jnAcc`` of a slide joint),
scaled by ``dt / prev_dt`` with ``prev_dt`` the space's last step.  pymunk 7 pickles bodies,
joints and the space's settings but neither the accumulated impulses nor the last step, so an
unpickled space starts cold and drifts from the original by an ulp within one step (hidden by
the encoder quantisation for a while, then visible).  :func:`capture` reads these values from
Chipmunk's structures and :func:`restore` writes them back.

The structures are opaque to pymunk's cffi interface, so the values are read at their offsets
in Chipmunk 7's ``cpSpace``, ``cpGrooveJoint`` and ``cpSlideJoint`` (64-bit).  Every access first
checks the layout against fields pymunk does expose (the space's iterations, gravity, damping
and current step; the joints' anchors, groove ends and limits), and refuses with
:class:`LayoutError` rather than read the wrong memory.
"""
from __future__ import annotations

import ctypes
import math

import pymunk
from pymunk._chipmunk_cffi import ffi

# byte offsets in Chipmunk 7 (cpConstraint header: 13 pointer-sized fields = 104 bytes)
_SPACE_ITER, _SPACE_GRAVITY, _SPACE_DAMPING, _SPACE_CURR_DT = 0, 8, 24, 88
_SLIDE_ANCHOR_A, _SLIDE_ANCHOR_B, _SLIDE_MIN, _SLIDE_MAX, _SLIDE_JNACC = 104, 120, 136, 144, 208
_GROOVE_A, _GROOVE_B, _GROOVE_ANCHOR_B, _GROOVE_JACC = 120, 136, 152, 256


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
    """(address, offset of the accumulated impulse, number of doubles)."""
    a = _addr(j._constraint)
    if isinstance(j, pymunk.SlideJoint):
        _check(tuple(j.anchor_a) == (_d(a, _SLIDE_ANCHOR_A).value, _d(a, _SLIDE_ANCHOR_A + 8).value)
               and tuple(j.anchor_b) == (_d(a, _SLIDE_ANCHOR_B).value, _d(a, _SLIDE_ANCHOR_B + 8).value)
               and _same(j.min, _d(a, _SLIDE_MIN).value) and _same(j.max, _d(a, _SLIDE_MAX).value),
               "slide joint's impulse")
        return a, _SLIDE_JNACC, 1
    if isinstance(j, pymunk.GrooveJoint):
        _check(tuple(j.groove_a) == (_d(a, _GROOVE_A).value, _d(a, _GROOVE_A + 8).value)
               and tuple(j.groove_b) == (_d(a, _GROOVE_B).value, _d(a, _GROOVE_B + 8).value)
               and tuple(j.anchor_b) == (_d(a, _GROOVE_ANCHOR_B).value, _d(a, _GROOVE_ANCHOR_B + 8).value),
               "groove joint's impulse")
        return a, _GROOVE_JACC, 2
    raise LayoutError(f"no warm-start state known for a {type(j).__name__}")


def capture(space: pymunk.Space, joints) -> dict:
    """The space's last step and each joint's accumulated impulse."""
    out = {"curr_dt": _d(_space(space), _SPACE_CURR_DT).value, "joints": []}
    for j in joints:
        a, off, n = _joint(j)
        out["joints"].append(tuple(_d(a, off + 8 * i).value for i in range(n)))
    return out


def restore(space: pymunk.Space, joints, state: dict) -> None:
    """Write :func:`capture`'s values into an unpickled copy of the same space and joints."""
    joints = list(joints)
    if len(joints) != len(state["joints"]):
        raise LayoutError("the saved solver state has another number of joints")
    a = _space(space)
    for j, values in zip(joints, state["joints"]):
        ja, off, n = _joint(j)
        if n != len(values):
            raise LayoutError(f"the saved solver state of a {type(j).__name__} has {len(values)} values")
        for i, v in enumerate(values):
            _d(ja, off + 8 * i).value = v
    _d(a, _SPACE_CURR_DT).value = state["curr_dt"]
