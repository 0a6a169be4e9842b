"""The pymunk world of the plant: PPU gantry with hard end stops and the manipulator annulus.

Top view, no gravity.  Three dynamic bodies, all with locked rotation:

* ``bridge`` (mass ``m_Lx - m_Ly``) slides along x on a groove of the static
  body spanning ``[x_L_min, x_L_max]``;
* ``carriage`` (mass ``m_Ly``, the PPU axis ``x_L``) slides along y on a groove
  of the bridge spanning ``[y_L_min, y_L_max]``; the groove ends are the box's
  end stops, so the carriage cannot leave the box;
* ``ee`` (mass ``m_E``) is tied to the carriage by a SlideJoint with
  ``min = r_i`` and ``max = r_e``: the workspace annulus is a real one-sided
  constraint (the folded / stretched five-bar), not a clip.

The manipulator actuator force acts on ``ee`` and its reaction on ``carriage``
(eq. 2: the manipulator pushes against its base); the user's force acts on
``ee`` only; the PPU motors drive the bridge (x) and the carriage (y).
Viscous friction is applied explicitly per sub-step.

The per-step hot path (:meth:`GantryScara.advance`, :meth:`GantryScara.state`)
calls the Chipmunk functions that pymunk's ``Body`` properties and
``Space.step`` wrap (``cpBodyGetVelocity``, ``cpBodySetForce``,
``cpSpaceStep``, ...) directly through pymunk's cffi library: the same C calls
with the same arguments, without pymunk's Python-side ``Vec2d`` objects and
bookkeeping (nothing is added to or removed from the space after construction,
and there are no callbacks).
"""
from __future__ import annotations

import math

import pymunk
from pymunk._chipmunk_cffi import lib as _cp

from . import warm_start

_get_pos = _cp.cpBodyGetPosition
_get_vel = _cp.cpBodyGetVelocity
_set_force = _cp.cpBodySetForce
_space_step = _cp.cpSpaceStep
_ceil = math.ceil

#: Impact refinement: a sub-step that would carry a body past a stop is split so that
#: each piece travels at most this far (pymunk's stops act only once penetrated, so a
#: stop is passed by at most one piece of travel), m.
IMPACT_TRAVEL = 2.5e-4
#: Largest number of pieces of one sub-step.
IMPACT_MAX_PIECES = 256


def impact_pieces(x: float, v: float, h: float, lo: float, hi: float, travel: float) -> float:
    """Pieces needed so that a coordinate at ``x`` moving at ``v`` enters a stop by at most ``travel``.

    Parameters
    ----------
    x, v : float
        Coordinate and its rate.
    h : float
        Sub-step, s.
    lo, hi : float
        Stops of the coordinate.
    travel : float
        Largest travel per piece.

    Returns
    -------
    float
        ``|v| h / travel`` if ``x + v h`` lies outside ``[lo, hi]``, else 0 (the
        caller takes the ceiling of the largest value over all stops).
    """
    xn = x + v * h
    if lo < xn < hi:
        return 0.0
    return abs(v) * h / travel


def new_space(iterations: int) -> pymunk.Space:
    """An empty top-view pymunk space: no gravity, no global damping, ``iterations`` solver passes."""
    space = pymunk.Space()
    space.iterations = int(iterations)
    space.gravity = (0.0, 0.0)
    space.damping = 1.0
    return space


def gantry(space, m_Lx: float, m_Ly: float, box, x_L0):
    """The PPU: bridge on an x groove of the static body, carriage on a y groove of the bridge.

    Parameters
    ----------
    space : pymunk.Space
        Where the rails are anchored (its static body); the bodies are *not* added.
    m_Lx, m_Ly : float
        Mass moved by the x axis and by the y axis, kg (bridge mass ``m_Lx - m_Ly``).
    box : tuple of float
        ``(x_min, x_max, y_min, y_max)``: the groove ends are the PPU's end stops, m.
    x_L0 : tuple of float
        Initial carriage position, m.

    Returns
    -------
    bridge, carriage : pymunk.Body
        Rotation locked (infinite moment).
    rail_x, rail_y : pymunk.GrooveJoint
    """
    x_min, x_max, y_min, y_max = box
    inf = float("inf")
    y_mid = 0.5 * (y_min + y_max)
    bridge = pymunk.Body(m_Lx - m_Ly, inf)
    bridge.position = (x_L0[0], y_mid)
    carriage = pymunk.Body(m_Ly, inf)
    carriage.position = (x_L0[0], x_L0[1])
    rail_x = pymunk.GrooveJoint(space.static_body, bridge, (x_min, y_mid), (x_max, y_mid), (0.0, 0.0))
    rail_y = pymunk.GrooveJoint(bridge, carriage, (0.0, y_min - y_mid), (0.0, y_max - y_mid), (0.0, 0.0))
    return bridge, carriage, rail_x, rail_y


def set_error_bias(constraints, correction: float, h: float) -> None:
    """Make every constraint remove the fraction ``correction`` of its error per sub-step ``h``.

    pymunk's ``error_bias`` is the fraction of the error *left* after one second:
    ``(1 - correction)^(1/h)``.
    """
    bias = math.pow(1.0 - correction, 1.0 / h)
    for j in constraints:
        j.error_bias = bias


class RawHandles:
    """Base of the pymunk worlds: raw Chipmunk handles (``_RAW``, set by ``_bind_raw``) survive copies.

    pymunk pickles the space and the bodies; the raw handles are dropped and rebound to the copies.
    The solver's warm-start state, which pymunk leaves out, is carried beside them
    (:mod:`plant.warm_start`), so that a copy continues bit for bit.
    """

    _RAW: tuple = ()

    def _bind_raw(self) -> None:
        raise NotImplementedError

    def __getstate__(self):
        state = self.__dict__.copy()
        for k in self._RAW:
            state.pop(k, None)
        state["_warm_start"] = warm_start.capture(self.space)
        return state

    def __setstate__(self, state):
        warm = state.pop("_warm_start", None)
        self.__dict__.update(state)
        self._bind_raw()
        if warm is not None:
            warm_start.restore(self.space, warm)


class GantryScara(RawHandles):
    """Rigid-body model of the PPU and the manipulator's end-effector.

    Parameters
    ----------
    m_Lx, m_Ly, m_E : float
        Mass moved by the x axis, by the y axis, and the end-effector mass, kg
        (``m_Lx > m_Ly``).
    c_Lx, c_Ly, c_E : float
        Viscous friction coefficients, N s/m.
    box : tuple of float
        ``(x_min, x_max, y_min, y_max)`` of the PPU end stops, m.
    r_i, r_e : float
        Workspace radii, m.
    x_L0, x_E0 : tuple of float
        Initial PPU and end-effector positions, m.
    iterations : int
        pymunk solver iterations.
    stop_correction : float
        Fraction of a constraint error removed per sub-step.
    """

    def __init__(self, m_Lx, m_Ly, m_E, c_Lx, c_Ly, c_E, box, r_i, r_e, x_L0, x_E0,
                 iterations=10, stop_correction=0.1):
        self.c_Lx, self.c_Ly, self.c_E = float(c_Lx), float(c_Ly), float(c_E)
        self.stop_correction = float(stop_correction)
        self.box = tuple(float(b) for b in box)
        self.r_i, self.r_e = float(r_i), float(r_e)
        space = new_space(iterations)
        inf = float("inf")
        self.bridge, self.carriage, self.rail_x, self.rail_y = gantry(space, m_Lx, m_Ly, box, x_L0)
        self.ee = pymunk.Body(m_E, inf)
        self.ee.position = (x_E0[0], x_E0[1])
        self.annulus = pymunk.SlideJoint(self.carriage, self.ee, (0.0, 0.0), (0.0, 0.0), r_i, r_e)
        for j in (self.rail_x, self.rail_y, self.annulus):
            j.collide_bodies = False
        space.add(self.bridge, self.carriage, self.ee, self.rail_x, self.rail_y, self.annulus)
        self.space = space
        self._h = None
        self._settle = 0          # pieces of the next sub-step after an impact (0: none)
        self._bind_raw()

    _RAW = ("_cp_space", "_cp_bridge", "_cp_carriage", "_cp_ee")

    def _bind_raw(self) -> None:
        """Raw Chipmunk handles of the space and the bodies for the hot path (see the module notes)."""
        self._cp_space = self.space._space
        self._cp_bridge, self._cp_carriage, self._cp_ee = \
            self.bridge._body, self.carriage._body, self.ee._body

    def _set_substep(self, h: float) -> None:
        """Make every constraint remove ``stop_correction`` of its error per sub-step ``h``."""
        set_error_bias((self.rail_x, self.rail_y, self.annulus), self.stop_correction, h)
        self._h = h

    def advance(self, n: int, h: float, fLx: float, fLy: float, fEx: float, fEy: float,
                fUx: float, fUy: float):
        """Integrate ``n`` sub-steps of length ``h`` with constant applied forces.

        Parameters
        ----------
        n : int
            Number of sub-steps.
        h : float
            Sub-step, s.
        fLx, fLy : float
            PPU actuator forces (already clipped), N.
        fEx, fEy : float
            Manipulator actuator force on the end-effector (already clipped), N;
            its reaction acts on the carriage.
        fUx, fUy : float
            User's hand force on the end-effector, N.

        Returns
        -------
        tuple of float
            The new :meth:`state`.
        """
        if h != self._h:
            self._set_substep(h)
        sp, br, ca, ee = self._cp_space, self._cp_bridge, self._cp_carriage, self._cp_ee
        get_vel, set_force, step = _get_vel, _set_force, _space_step
        cLx, cLy, cE = self.c_Lx, self.c_Ly, self.c_E
        eEx, eEy = fEx + fUx, fEy + fUy
        nfEx = -fEx
        get_pos = _get_pos
        x_min, x_max, y_min, y_max = self.box
        r_i, r_e = self.r_i, self.r_e
        for _ in range(n):
            vL = get_vel(ca)
            vE = get_vel(ee)
            pL = get_pos(ca)
            pE = get_pos(ee)
            # impact refinement (fast test: every coordinate stays inside its stops)
            xn, yn = pL.x + vL.x * h, pL.y + vL.y * h
            dxn, dyn = pE.x + vE.x * h - xn, pE.y + vE.y * h - yn
            rn2 = dxn * dxn + dyn * dyn
            if self._settle or not (x_min < xn < x_max and y_min < yn < y_max and r_i * r_i < rn2 < r_e * r_e):
                ki = self._pieces(pL, vL, pE, vE, h)
                k = max(self._settle, ki)
                self._settle = k if ki > 1 else 0
                if k > 1:
                    self._split(k, h, fLx, fLy, fEx, fEy, fUx, fUy)
                    continue
            set_force(br, (fLx - cLx * vL.x, 0.0))
            set_force(ca, (nfEx, fLy - cLy * vL.y - fEy))
            set_force(ee, (eEx - cE * vE.x, eEy - cE * vE.y))
            step(sp, h)
        pL, vL, pE, vE = _get_pos(ca), get_vel(ca), _get_pos(ee), get_vel(ee)
        return pL.x, pL.y, vL.x, vL.y, pE.x, pE.y, vE.x, vE.y

    def _pieces(self, pL, vL, pE, vE, h) -> int:
        """Pieces of the sub-step ``h`` so that no stop is entered by more than :data:`IMPACT_TRAVEL`."""
        x_min, x_max, y_min, y_max = self.box
        tr = IMPACT_TRAVEL
        dx, dy = pE.x - pL.x, pE.y - pL.y
        r = math.hypot(dx, dy)
        rd = ((vE.x - vL.x) * dx + (vE.y - vL.y) * dy) / r if r > 0.0 else 0.0
        k = max(impact_pieces(pL.x, vL.x, h, x_min, x_max, tr), impact_pieces(pL.y, vL.y, h, y_min, y_max, tr),
                impact_pieces(r, rd, h, self.r_i, self.r_e, tr))
        return min(IMPACT_MAX_PIECES, max(1, int(_ceil(k))))

    def _split(self, k, h, fLx, fLy, fEx, fEy, fUx, fUy) -> None:
        """One sub-step ``h`` as ``k`` pieces (the constraints' bias set for the piece).

        pymunk warm-starts each step with the constraint impulses of the last one
        scaled by ``h / h_last``; scaled by ``k``, an impact impulse would push the
        body off the stop.  So the sub-step after a split is split too
        (``_settle``): its cached impulses are those of the body resting on the stop.
        """
        self._set_substep(h / k)
        sp, br, ca, ee = self._cp_space, self._cp_bridge, self._cp_carriage, self._cp_ee
        for _ in range(k):
            vL = _get_vel(ca)
            vE = _get_vel(ee)
            _set_force(br, (fLx - self.c_Lx * vL.x, 0.0))
            _set_force(ca, (-fEx, fLy - self.c_Ly * vL.y - fEy))
            _set_force(ee, (fEx + fUx - self.c_E * vE.x, fEy + fUy - self.c_E * vE.y))
            _space_step(sp, h / k)
        self._set_substep(h)

    def state(self):
        """Positions and velocities of the carriage (PPU axis) and the end-effector.

        Returns
        -------
        tuple of float
            ``(x_L_x, x_L_y, v_L_x, v_L_y, x_E_x, x_E_y, v_E_x, v_E_y)``, m and m/s.
        """
        ca, ee = self._cp_carriage, self._cp_ee
        pL, vL, pE, vE = _get_pos(ca), _get_vel(ca), _get_pos(ee), _get_vel(ee)
        return pL.x, pL.y, vL.x, vL.y, pE.x, pE.y, vE.x, vE.y
