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


class GantryScara:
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
        x_min, x_max, y_min, y_max = box
        self.c_Lx, self.c_Ly, self.c_E = float(c_Lx), float(c_Ly), float(c_E)
        self.stop_correction = float(stop_correction)
        space = pymunk.Space()
        space.iterations = int(iterations)
        space.gravity = (0.0, 0.0)
        space.damping = 1.0
        inf = float("inf")
        y_mid = 0.5 * (y_min + y_max)
        self.bridge = pymunk.Body(m_Lx - m_Ly, inf)
        self.bridge.position = (x_L0[0], y_mid)
        self.carriage = pymunk.Body(m_Ly, inf)
        self.carriage.position = (x_L0[0], x_L0[1])
        self.ee = pymunk.Body(m_E, inf)
        self.ee.position = (x_E0[0], x_E0[1])
        self.rail_x = pymunk.GrooveJoint(space.static_body, self.bridge,
                                         (x_min, y_mid), (x_max, y_mid), (0.0, 0.0))
        self.rail_y = pymunk.GrooveJoint(self.bridge, self.carriage,
                                         (0.0, y_min - y_mid), (0.0, y_max - y_mid), (0.0, 0.0))
        self.annulus = pymunk.SlideJoint(self.carriage, self.ee, (0.0, 0.0), (0.0, 0.0), r_i, r_e)
        for j in (self.rail_x, self.rail_y, self.annulus):
            j.collide_bodies = False
        space.add(self.bridge, self.carriage, self.ee, self.rail_x, self.rail_y, self.annulus)
        self.space = space
        self._h = None
        self._bind_raw()

    _RAW = ("_cp_space", "_cp_bridge", "_cp_carriage", "_cp_ee")

    def _bind_raw(self) -> None:
        """Raw Chipmunk handles of the space and the bodies for the hot path (see the module notes)."""
        self._cp_space = self.space._space
        self._cp_bridge, self._cp_carriage, self._cp_ee = \
            self.bridge._body, self.carriage._body, self.ee._body

    def __getstate__(self):
        # pymunk pickles the space and the bodies; the raw handles are rebound to the copies,
        # and the solver's warm-start state, which pymunk leaves out, is carried beside them
        state = self.__dict__.copy()
        for k in self._RAW:
            state.pop(k, None)
        state["_warm_start"] = warm_start.capture(self.space, (self.rail_x, self.rail_y, self.annulus))
        return state

    def __setstate__(self, state):
        warm = state.pop("_warm_start", None)
        self.__dict__.update(state)
        self._bind_raw()
        if warm is not None:
            warm_start.restore(self.space, (self.rail_x, self.rail_y, self.annulus), warm)

    def _set_substep(self, h: float) -> None:
        """Make every constraint remove ``stop_correction`` of its error per sub-step ``h``."""
        bias = math.pow(1.0 - self.stop_correction, 1.0 / h)
        for j in (self.rail_x, self.rail_y, self.annulus):
            j.error_bias = bias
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
        for _ in range(n):
            vL = get_vel(ca)
            vE = get_vel(ee)
            set_force(br, (fLx - cLx * vL.x, 0.0))
            set_force(ca, (nfEx, fLy - cLy * vL.y - fEy))
            set_force(ee, (eEx - cE * vE.x, eEy - cE * vE.y))
            step(sp, h)
        pL, vL, pE, vE = _get_pos(ca), get_vel(ca), _get_pos(ee), get_vel(ee)
        return pL.x, pL.y, vL.x, vL.y, pE.x, pE.y, vE.x, vE.y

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
