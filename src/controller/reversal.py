"""Method 4's reversal rule (C13): a heading that flips in one step is a reversal, not a curve.

The heading ``psi`` of method 4 is the direction of a short rope (``L_heading``) dragged by the head
(C4).  When the user reverses (turns on the spot, or walks a U-turn narrower than the rope) and walks
back, the head passes the rope's tail: the rope, slack while the head came back towards its tail, is
pulled taut from the other side and ``psi`` jumps by up to pi in a single step, over a walked distance
of a centimetre.  Fed to the walked curvature (eq. 6, ``k += w (dpsi / ds - k)``), that jump is read as
a curve of tens of 1/m, which the low-pass over ``l_curv`` carries for the next metre of walking: the
preference (C4) then puts the PPU ``theta_max`` inside a curve the user does not walk (measured on
``turn_on_spot_right`` at 1 ms: ``k`` = -5.5 /m when walking back, still -1.3 /m 1 m later; the
reference swung across the front of the hand to the other side and slid along the box edge faster than
the arm follows).  A walked curve turns the rope by ``ds / R`` a step, at most ``v dt / r_turn`` (the
battery's sharpest, 1.2 m/s on 0.2 m: 0.06 rad at 10 ms), so a step of more than ``dpsi_flip`` is a
reversal: the planner starts again as at the start-up, from the head's position there (the heading
set from the direction the head walks off in once it has moved ``s_start``, the rope re-seated behind
it, the curvature from zero).

A mixin of :class:`controller.constrained.ConstrainedPlanner` (as :mod:`controller.relaxed` and
:mod:`controller.edge_budget`); its step calls :meth:`Reversal._reversed` where the heading rope's step
exceeds ``dpsi_flip``.
"""
from __future__ import annotations


class Reversal:
    """The reversal rule's state (C13); mixed into the constrained planner."""

    def _init_reversal(self, p):
        """``dpsi_flip`` from the prepositioner's parameters ``p``."""
        self.dpsi_flip = float(p.dpsi_flip)
        self.reversals = 0                           # reversals seen (diagnostic)

    def _reversed(self, hx, hy):
        """The heading rope flipped with the head at ``(hx, hy)`` (a reversal, C13): a new start.

        As at the start-up, the heading is set to the direction the head walks off in once it has moved
        ``s_start`` from here, the rope re-seated straight behind it and the curvature restarted from
        zero; until then neither the rope nor the curvature moves (the rope, still realigning from its
        flip, would read as a curve of about 1 /m for its own length).
        """
        self.k = 0.0
        self.started = False
        self.hx0, self.hy0 = hx, hy
        self.reversals += 1
