"""The part of a pymunk space's state that pymunk's pickling leaves out, saved and restored exactly.

pymunk pickles bodies (position, velocity, forces, ...) and constraints (anchors, limits, bias
settings) but not two numbers Chipmunk carries from one ``cpSpaceStep`` to the next:

* every constraint's accumulated impulse ``jAcc`` (warm starting: the next step starts its solver
  from it, scaled by ``dt / prev_dt``);
* the space's previous step size ``curr_dt`` (the ``prev_dt`` of that scaling; 0 after unpickling,
  which switches warm starting off for one step);

and pymunk's setters recompute some body numbers on unpickling (the position is set after the
angle, about the centre of gravity), so the bodies' raw numbers (centre of gravity, position,
velocity, force, angle, rates, torque, transform) are carried as Chipmunk holds them.

Without them a restored space continues *differently* in the last bits (the linkage's chain of
pivot joints shows it after one step).  :func:`dumps` / :func:`loads` pickle an object graph and
carry these numbers for every :class:`pymunk.Space` in it.  The raw offsets are not guessed: they
are found once per process by stepping a probe space and locating, in each constraint's memory,
the impulse that ``constraint.impulse`` (``cpConstraintGetImpulse``) reports, and in the space's
memory the step size that ``space.current_time_step`` reports.  A constraint kind the probe does
not cover makes :func:`dumps` raise, so a state is never saved inexactly without saying so.
Spaces with shapes are refused too (contact arbiters are not carried).
"""
from __future__ import annotations

import copyreg
import io
import math
import pickle
import struct

import pymunk
from pymunk._chipmunk import ffi

_SCAN = 512          # bytes of a Chipmunk struct searched for the probed fields
_DT = 0.012345678901  # the probe's step size: a value no other field holds


def _raw(cdata, offset: int, size: int) -> bytes:
    return bytes(ffi.buffer(ffi.cast("char *", cdata) + offset, size))


def _write(cdata, offset: int, data: bytes) -> None:
    ffi.memmove(ffi.cast("char *", cdata) + offset, data, len(data))


def _probe_space():
    s = pymunk.Space()
    s.gravity = (0.0, 0.0)
    a = pymunk.Body(1.0, 1.0)
    b = pymunk.Body(2.0, 3.0)
    a.position, b.position = (0.0, 0.0), (1.0, 0.5)
    return s, a, b


def _find_vector(cdata, magnitude: float) -> int:
    for off in range(0, _SCAN - 16 + 1, 8):
        x, y = struct.unpack("dd", _raw(cdata, off, 16))
        if x == x and y == y and abs(x) < 1e300 and abs(y) < 1e300 and math.sqrt(x * x + y * y) == magnitude:
            return off
    raise LookupError


def _find_scalar(cdata, magnitude: float) -> int:
    for off in range(0, _SCAN - 8 + 1, 8):
        (x,) = struct.unpack("d", _raw(cdata, off, 8))
        if x == x and abs(x) == magnitude:
            return off
    raise LookupError


def _find_exact_vector(cdata, x: float, y: float) -> int:
    want = struct.pack("dd", x, y)
    for off in range(0, _SCAN - 16 + 1, 8):
        if _raw(cdata, off, 16) == want:
            return off
    raise LookupError


def _probe_body():
    """``(offset, size)`` of a body's numeric state: centre of gravity .. transform (cog, p, v, f, a, w,
    t, transform), found as the span from the centre of gravity to the transform's translation."""
    b = pymunk.Body(1.5, 2.5)
    b.center_of_gravity = (0.123456789, -0.987654321)
    b.angle = 0.3141592653
    b.position = (1.2345678901, 2.3456789012)
    b.velocity = (3.456789, -4.56789)
    start = _find_exact_vector(b._body, *b.center_of_gravity)
    end = _find_exact_vector(b._body, *b.position) + 16
    v = _find_exact_vector(b._body, *b.velocity)
    if not start < v < end or end - start > 256:
        raise LookupError("pymunk body layout not recognised")
    return start, end - start


def _probe():
    """``({constraint class: (offset, size)}, space curr_dt offset, body block)`` for this pymunk build."""
    layouts = {}
    makers = {
        pymunk.PivotJoint: (lambda a, b: pymunk.PivotJoint(a, b, (0.5, 0.25)), 16),
        pymunk.GrooveJoint: (lambda a, b: pymunk.GrooveJoint(a, b, (-1.0, 0.0), (2.0, 0.0), (0.0, 0.0)), 16),
        pymunk.SlideJoint: (lambda a, b: pymunk.SlideJoint(a, b, (0.0, 0.0), (0.0, 0.0), 0.1, 0.5), 8),
        pymunk.RotaryLimitJoint: (lambda a, b: pymunk.RotaryLimitJoint(a, b, -0.1, 0.1), 8),
        pymunk.PinJoint: (lambda a, b: pymunk.PinJoint(a, b), 8),
    }
    dt_offset = None
    for cls, (make, size) in makers.items():
        s, a, b = _probe_space()
        j = make(a, b)
        s.add(a, b, j)
        a.angular_velocity, b.angular_velocity = 3.0, -2.0
        a.velocity, b.velocity = (0.0, 1.0), (2.0, -1.0)
        for _ in range(3):
            # loads that drive every kind into its limit, so that its impulse is not zero
            a.torque, b.torque = 20.0, -20.0
            a.force, b.force = (-30.0, 5.0), (40.0, 25.0)
            s.step(_DT)
        imp = j.impulse
        if not imp > 0.0:
            continue
        try:
            off = (_find_vector if size == 16 else _find_scalar)(j._constraint, imp)
        except LookupError:
            continue
        saved = _raw(j._constraint, off, size)
        _write(j._constraint, off, bytes(size))
        zeroed = j.impulse
        _write(j._constraint, off, saved)
        if zeroed == 0.0 and j.impulse == imp:  # it is the field the impulse is read from
            layouts[cls] = (off, size)
        if dt_offset is None:
            dt_offset = _find_scalar(s._space, s.current_time_step)
    return layouts, dt_offset, _probe_body()


_LAYOUTS = None


def _layouts():
    global _LAYOUTS
    if _LAYOUTS is None:
        _LAYOUTS = _probe()
    return _LAYOUTS


def _capture(space: pymunk.Space):
    layouts, dt_off, body = _layouts()
    if space.shapes:
        raise pickle.PicklingError("a pymunk space with shapes: its contact arbiters cannot be saved exactly")
    raws = []
    for c in space.constraints:
        lay = layouts.get(type(c))
        if lay is None:
            raise pickle.PicklingError(f"pymunk {type(c).__name__}: its accumulated impulse cannot be saved exactly")
        raws.append(_raw(c._constraint, *lay))
    # the bodies' numbers as Chipmunk holds them: pymunk's setters (position after angle about the
    # centre of gravity) would recompute some of them, a last-bit difference
    bodies = [_raw(b._body, *body) for b in space.bodies]
    return raws, _raw(space._space, dt_off, 8), bodies


def _restore(space: pymunk.Space, state) -> None:
    pymunk_state, (raws, dt, bodies) = state
    space.__setstate__(pymunk_state)
    layouts, dt_off, body = _layouts()
    constraints = space.constraints
    if len(constraints) != len(raws):
        raise pickle.UnpicklingError("pymunk space: constraint count differs from the saved one")
    for c, raw in zip(constraints, raws):
        _write(c._constraint, layouts[type(c)][0], raw)
    _write(space._space, dt_off, dt)
    if len(space.bodies) != len(bodies):
        raise pickle.UnpicklingError("pymunk space: body count differs from the saved one")
    for b, raw in zip(space.bodies, bodies):
        _write(b._body, body[0], raw)


class _Pickler(pickle.Pickler):
    def reducer_override(self, obj):
        if type(obj) is pymunk.Space:
            return copyreg.__newobj__, (pymunk.Space,), (obj.__getstate__(), _capture(obj)), None, None, _restore
        return NotImplemented


def dumps(obj) -> bytes:
    """``pickle.dumps(obj)`` that also carries every pymunk space's warm-start state."""
    f = io.BytesIO()
    _Pickler(f, protocol=pickle.HIGHEST_PROTOCOL).dump(obj)
    return f.getvalue()


def loads(blob: bytes):
    """The inverse of :func:`dumps` (``pickle.loads``)."""
    return pickle.loads(blob)
