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
"""
from __future__ import annotations

import math

import pymunk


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

    def _set_substep(self, h: float) -> None:
        """Make every constraint remove ``stop_correction`` of its error per sub-step ``h``."""
        bias = math.pow(1.0 - self.stop_correction, 1.0 / h)
        for j in (self.rail_x, self.rail_y, self.annulus):
            j.error_bias = bias
        self._h = h

    def advance(self, n: int, h: float, fLx: float, fLy: float, fEx: float, fEy: float,
                fUx: float, fUy: float) -> None:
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
        """
        if h != self._h:
            self._set_substep(h)
        br, ca, ee, step = self.bridge, self.carriage, self.ee, self.space.step
        cLx, cLy, cE = self.c_Lx, self.c_Ly, self.c_E
        eEx, eEy = fEx + fUx, fEy + fUy
        for _ in range(n):
            vL = ca.velocity
            vE = ee.velocity
            br.force = (fLx - cLx * vL.x, 0.0)
            ca.force = (-fEx, fLy - cLy * vL.y - fEy)
            ee.force = (eEx - cE * vE.x, eEy - cE * vE.y)
            step(h)
