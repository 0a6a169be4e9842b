"""plant.pymunk_state: the part of a pymunk space's state that pymunk's pickling leaves out."""
from __future__ import annotations

import math
import pickle

import pymunk
import pytest

from plant import pymunk_state


def dumps(space) -> bytes:
    """The space pickled with the numbers pymunk leaves out (as the plant's pickling does)."""
    return pickle.dumps((space, pymunk_state.capture(space)))


def loads(blob: bytes):
    space, state = pickle.loads(blob)
    pymunk_state.restore(space, state)
    return space


def test_pymunk_state_refuses_what_it_cannot_save_exactly():
    """A constraint kind the probe does not cover, or a space with shapes: an error, not a silent approximation."""
    for extra in (lambda a, b: pymunk.DampedSpring(a, b, (0, 0), (0, 0), 1.0, 10.0, 1.0),
                  lambda a, b: pymunk.Circle(a, 0.1)):
        s = pymunk.Space()
        a, b = pymunk.Body(1.0, 1.0), pymunk.Body(1.0, 1.0)
        s.add(a, b, extra(a, b))
        with pytest.raises(pickle.PicklingError):
            dumps(s)


def test_pymunk_state_restores_a_chain_bit_for_bit():
    """Pivot chain under load: plain pickle loses the warm-start impulses, pymunk_state keeps them."""

    def world():
        s = pymunk.Space()
        bodies = [pymunk.Body(1.0 + k, 0.5 + k) for k in range(4)]
        for k, b in enumerate(bodies):
            b.position = (0.3 * k, 0.1 * k * k)
        joints = [pymunk.PivotJoint(x, y, (0.15 * (k + 1), 0.05)) for k, (x, y) in enumerate(zip(bodies, bodies[1:]))]
        s.add(*bodies, *joints)
        return s

    def run(s, n):
        out = []
        bodies = sorted(s.bodies, key=lambda b: b.mass)
        for k in range(n):
            bodies[0].force = (3.0 * math.sin(k), 2.0)
            bodies[-1].torque = math.cos(0.3 * k)
            s.step(1e-3)
            out.append([tuple(b.position) + tuple(b.velocity) for b in bodies])
        return out

    s = world()
    run(s, 50)
    exact, plain = dumps(s), pickle.dumps(s)
    ref = run(s, 200)
    assert run(loads(exact), 200) == ref
    assert run(pickle.loads(plain), 200) != ref  # what pymunk's own pickling gives: the test can fail
