"""Method 4's edge budget (C12): towards a box edge the PPU keeps the arm within its speed (opt-in).

The arm moves the handle relative to the PPU at most at 0.98 m/s in its own frame (AD8).  A PPU that
stops at a box edge while the hand still walks towards that edge at ``v_n`` leaves the arm a relative
speed of at least ``v_n``; above 0.98 m/s the handle lags and the user is held back (the fast
rectangle, 1.2 m/s towards ``x_max``: the PPU reached the edge 0.6 s before the hand and the user was
held back from then on).  So, for a straight walk (``|k|`` below ``K_STRAIGHT``) faster than ``v_on``
towards an edge, that edge is moved inwards by what the PPU still has to travel outwards if the hand
walks on at ``v_n`` to ``e_edge`` beyond it and the arm takes ``v_edge`` of the approach:

    m = min((v_n - v_edge) * (x_max + e_edge - D_x)+ / v_n, M_EDGE_MAX)                    (C12)

for the edge ``x = x_max`` (``v_n`` the walking speed along the edge's outward normal; the other
edges alike).  The moved box replaces the box of the arcs (C2, C5, C8) and of the clip (C10) for
the next choice: the PPU creeps towards the edge at about ``v_n - v_edge`` and gets there when the
hand does.  While an edge is moved the reference slides along it (C10) wherever the clip would leave
it less than ``SLIDE_FRAC`` of its radius, and the direction state jumps to the reference's real
direction where the box has carried that ahead of it on the way to the target (the opposite case of
the anti-windup, C11).  From the time an edge is moved, or the hand is beyond the box on a straight
walk faster than the arm alone can follow (0.98 m/s), until ``T_FAST`` after, the reference's rate
and acceleration limits are ``v_L_ref_edge`` and ``a_L_ref_edge`` (in a 0.2 m corner at 1.2 m/s the
hand swings round the head at up to 2.9 m/s; the gantry's 1000 N give 8.3 m/s^2 on x, 16.7 on y).

Off by default (``v_on`` = 100): it takes the fast rectangle's stops away but does not pass it, and on
the probe walks it costs the 1 m/s square (docs/prepositioner.md, C12).  A mixin of
:class:`controller.constrained.ConstrainedPlanner`: every choice it sets the planner's ``box`` and
``box_clip`` from their static values.
"""
from __future__ import annotations

import math

from interface.geometry import V_E_MAX

_cos, _sin = math.cos, math.sin

#: ``v_on`` at (or above) this turns the edge budget off, m/s (the parameter's maximum).
V_ON_OFF = 100.0
#: Largest inward shift of an edge (C12), m.
M_EDGE_MAX = 0.5
#: While an edge is moved, the reference slides along it where the clip would leave less than this
#: fraction of its radius (C10's slide otherwise starts at ``r_opt - dr_slide``).
SLIDE_FRAC = 0.97
#: Only on a walk this straight (walked curvature ``|k|`` below it, 1/m): on a curve the walk turns away
#: from the edge, and the steady-turn constraint (C8) keeps the PPU's circle in the box.
K_STRAIGHT = 0.5
#: The raised reference limits hold this long after the last choice that asked for them, s.
T_FAST = 0.5


class EdgeBudget:
    """The edge budget's state and update (C12); mixed into the constrained planner."""

    def _init_edge(self, p):
        """Static boxes and the parameters of (C12) from the prepositioner's parameters ``p``."""
        self.v_edge, self.e_edge, self.v_on = float(p.v_edge), float(p.e_edge), float(p.v_on)
        self.v_L_ref_edge, self.a_L_ref_edge = float(p.v_L_ref_edge), float(p.a_L_ref_edge)
        self._box0, self._clip0 = self.box, self.box_clip
        self._edge_on = False                        # an edge is moved (C12)
        self._slide2 = SLIDE_FRAC * SLIDE_FRAC
        self._fast_t = 0.0
        self.edge_fast = False                       # the raised reference limits apply
        self._k2 = K_STRAIGHT * K_STRAIGHT
        self._v_quiet = min(max(self.v_on, self.v_edge), V_E_MAX)

    def _edge_update(self, px, py):
        """Move the box edges the hand walks towards fast inwards (C12), for the hand at ``(px, py)``."""
        if self.v_on >= V_ON_OFF:
            return
        v = self.v_walk
        if v <= self._v_quiet or self.k * self.k >= self._k2:
            # too slow for any edge to move or for the raised limits to start, or on a curve (which turns
            # the walk away from the edge; C8 looks after the box there): the static boxes
            if self._edge_on or self._fast_t > 0.0:
                self.box, self.box_clip, self._edge_on = self._box0, self._clip0, False
                self._fast_t -= self.T_plan
                self.edge_fast = self._fast_t > 0.0
            return
        ux, uy = v * _cos(self.psi), v * _sin(self.psi)
        x0, x1, y0, y1 = self._clip0
        ve, e, von = self.v_edge, self.e_edge, self.v_on
        m = [0.0, 0.0, 0.0, 0.0]
        on = False
        for i, (vn, gap) in enumerate(((-ux, px - x0), (ux, x1 - px), (-uy, py - y0), (uy, y1 - py))):
            if vn > von and vn > ve:
                g = gap + e
                if g > 0.0:
                    mi = (vn - ve) * g / vn
                    m[i] = mi if mi < M_EDGE_MAX else M_EDGE_MAX
                    on = True
        b = self._box0
        self.box = (b[0] + m[0], b[1] - m[1], b[2] + m[2], b[3] - m[3])
        self.box_clip = (x0 + m[0], x1 - m[1], y0 + m[2], y1 - m[3])
        self._edge_on = on
        out = px > x1 or px < x0 or py > y1 or py < y0
        if on or (out and v > V_E_MAX):
            self._fast_t = T_FAST
        else:
            self._fast_t -= self.T_plan
        self.edge_fast = self._fast_t > 0.0

    def _edge_slides(self, q, r):
        """True where, an edge being moved, the clip would leave the reference (squared distance ``q``
        from the hand) within ``SLIDE_FRAC`` of its radius ``r``: it slides instead (C10, C12)."""
        return self._edge_on and q < self._slide2 * r * r

    def _edge_sync(self, err, lead):
        """An edge being moved: where the box has carried the reference's real direction ahead of the
        state on its way to the target (``err`` the state's travel to the target, ``lead`` = state -
        real direction), the state jumps to the real direction (C12)."""
        if self._edge_on and err * lead < 0.0 and abs(lead) < abs(err):
            self.phi -= lead
