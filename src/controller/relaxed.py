"""The relaxed level of method 4 (C9): the reference with the largest true margin.

Where no direction keeps the full margins of (C2-C5, C8), for a user at the PPU box's edge or
corner with the hand beyond it, :meth:`RelaxedLevel._search` searches directions and radii, each
candidate judged where the planner's step really puts the reference (after the box's clip or
slide, C10), for the hand now and ``T_relax`` ahead:

    m(phi, r) = min(c - clear_body_min, r' - r_lo, r_hi - r')                              (C9)

(``r'`` the reference's real distance from the hand, ``c`` the arm's clearance to the body there,
:func:`controller.arm_body.arm_body_clearance`).  A mixin of
:class:`controller.constrained.ConstrainedPlanner`, whose state (box, anti-windup, travel, heading)
it reads.
"""
from __future__ import annotations

import math

from .arm_body import arm_body_clearance, wrap

_PI = math.pi
_TWO_PI = 2.0 * math.pi
_atan2, _cos, _sin, _sqrt, _hypot = math.atan2, math.cos, math.sin, math.sqrt, math.hypot


_OUT = object()                                      # a direction no candidate can reach (_search)

#: The whole grid (C9) follows a move of the hand or the head by more than this since the last one, m.
S_SEARCH = 0.05
#: ... and comes at least this often, s.
T_SEARCH_MAX = 0.5
#: Standing, the polish (C14) of the relaxed choice: first steps in direction (rad) and radius (m), halved
#: to the second level (the finest 5 mrad and 1.25 mm; the neighbourhood's steps, C9, are 0.04 rad and 1 cm).
POLISH_DA, POLISH_DR, POLISH_LEVELS = 0.01, 0.0025, 2
#: ... after a whole grid, and after a move of the hand or the head by more than this since the last polish, m
#: (its cost: about ten margins; in between the neighbourhood keeps the polished choice, C9; 2 cm: the
#: corner bench at 2.0x the rope method, the same turn passes).
S_POLISH = 0.03
#: Standing, the last choice's neighbourhood follows a move of the hand or the head by more than this
#: since its last search; in between the choice stands, m.
S_FOLLOW = 0.01


def _stayed(at, px, py, ex, ey, s) -> bool:
    """True where the hand ``(px, py)`` and the head ``(ex, ey)`` are both within ``s`` of ``at = (hand x, hand y,
    head x, head y)``, where they were (the relaxed level's three "has the user moved" tests, C9, C14)."""
    hx, hy, gx, gy = at
    s2 = s * s
    return ((px - hx) * (px - hx) + (py - hy) * (py - hy) <= s2
            and (ex - gx) * (ex - gx) + (ey - gy) * (ey - gy) <= s2)


class RelaxedLevel:
    """The relaxed level's state and search (C9); mixed into the constrained planner."""

    #: Skip a candidate whose upper bound cannot win before its links' clearance is computed
    #: (:meth:`_margin`'s ``win``); the same choice either way (``tests/controller/test_relaxed.py``).
    PRUNE = True

    def _init_relaxed(self, p, r_i, r_e):
        """Grid and state of the relaxed level from the parameters ``p`` and the annulus ``[r_i, r_e]``."""
        self.r_lo, self.r_hi = r_i + p.margin_r_min, r_e - p.margin_r_min
        # a standing user (below v_hold): the margin to r_e counts from margin_r_stand (C9)
        self._r_hi_walk, self._r_hi_stand = self.r_hi, r_e - float(p.margin_r_stand)
        # radii up to half of margin_r_min beyond r_hi: the margin (C9) trades it against clearance
        self.r_top = self.r_hi + 0.5 * float(p.margin_r_min)
        n_r = int((self.r_top - self.r_lo) / 0.07) + 1
        self._dr2 = (self.r_top - self.r_lo) / max(n_r - 1, 1)
        self.radii2 = [self.r_top - i * self._dr2 for i in range(n_r)]
        self._dirs2 = [i * _TWO_PI / 24 for i in range(24)]
        self.clear_min = float(p.clear_body_min)
        self.dv_walk = float(p.dv_a_ref)             # the band from standing to walking (A-P12, C9, C14)
        self._last2 = None
        self._pol_at = None                          # standing: hand and head at the last polish (C14)
        self.T_relax = 0.3                           # s, look-ahead of the relaxed level
        self.T_search, self._t_search = 0.1, 0.0      # s, the relaxed level's whole grid at most this often
        self._full_at = None                         # hand and head at the last whole grid
        self._nb_at = None                           # standing: hand and head at the last search
        self._arm = (float(p.l1), float(p.l2), float(p.r_body), float(p.r_ppu_body), float(p.r_link))

    def _full_due(self, px, py, ex, ey):
        """True when the relaxed level searches its whole grid at this choice (C9).

        Every ``T_search`` while the hand ``(px, py)`` or the head ``(ex, ey)`` has moved more than
        ``S_SEARCH`` since the last whole grid, and every ``T_SEARCH_MAX`` regardless: walking at 0.5 m/s
        or faster that is every ``T_search``; standing (the end of an inside corner, a turn on the spot)
        the last choice's neighbourhood follows the hand's small motions in between.
        """
        if self._last2 is None or self._full_at is None:
            return True
        if self._t_search < self.T_search:
            return False
        if self._t_search >= T_SEARCH_MAX:
            return True
        return not _stayed(self._full_at, px, py, ex, ey, S_SEARCH)

    def _choice_stands(self, px, py, ex, ey):
        """True where the last relaxed choice stands at this choice (C9), between two whole grids (the
        caller asks :meth:`_full_due` first): standing (walking slower than ``v_hold``), the hand
        ``(px, py)`` and the head ``(ex, ey)`` within ``S_FOLLOW`` of where they were at the last search.
        Walking at 0.5 m/s or faster the hand moves ``S_FOLLOW`` within one ``T_plan``: the
        neighbourhood follows it every time.
        """
        if self._nb_at is None or self.v_walk >= self.v_hold:
            return False
        return _stayed(self._nb_at, px, py, ex, ey, S_FOLLOW)

    def _ahead(self, px, py):
        """The hand ``T_relax`` ahead, walking on along the heading: ``(qx, qy, walking)``."""
        sv = self.v_walk * self.T_relax
        return px + sv * _cos(self.psi), py + sv * _sin(self.psi), sv > 0.01

    def _margin(self, a, rr, px, py, qx, qy, d, body_c, walking, floor=-1e9, win=None):
        """Margin of the candidate ``(a, rr)`` now and ``T_relax`` ahead (C9), or None if unreachable.

        The reference the step would give (after :meth:`_bounded`), its real radius ``r'`` and the
        arm's clearance to the body there (:func:`arm_body_clearance`, the body at the distance ``d``
        from the hand in the direction ``body_c``): ``min(c - clear_body_min, r' - r_lo, r_hi - r')``;
        the smaller of that for the hand at ``(px, py)`` and at ``(qx, qy)`` (the body moved with it),
        the second only when ``walking`` and the first is above ``floor``.  None where the reference's
        real direction is more than ``wind_max`` from ``a``: the anti-windup (C11) would not let the
        direction state reach it.

        ``win = (bonus, travel, top, ex, ey)`` asks only for a margin that can win the search: None as
        well where even the bound ``min(c_ppu - clear_body_min, r' - r_lo, r_hi - r')`` (``c_ppu`` the
        PPU disc's clearance to the body disc at ``(ex, ey)``, never below the arm's ``c``) scores no more
        than ``top`` (the score ``m + bonus - travel`` of :meth:`_search`), before the links' clearance is
        computed.  The search then picks the same candidate as without ``win``.
        """
        x0, x1, y0, y1 = self.box_clip
        ca, sa = _cos(a), _sin(a)
        x, y = px + rr * ca, py + rr * sa
        if x < x0 or x > x1 or y < y0 or y > y1:
            x, y = self._bounded(px, py, x, y, rr)
        ddx, ddy = x - px, y - py
        r2 = _sqrt(ddx * ddx + ddy * ddy)
        r_lo = self.r_lo
        if r2 < r_lo or r2 > self.r_top:
            return None
        ao = _atan2(ddy, ddx)
        if abs((a - ao + _PI) % _TWO_PI - _PI) > self.wind_max:      # wrap(a - ao), written out
            return None
        l1, l2, rb, rp, rl = self._arm
        r_hi, cmin = self.r_hi, self.clear_min
        if win is not None:
            # an upper bound of m (1 nm above the PPU disc's clearance covers the rounding of the
            # arm model's own): a candidate whose bound cannot win is not judged further
            ub = _hypot(x - win[3], y - win[4]) - rb - rp + 1e-9 - cmin
            if r2 - r_lo < ub:
                ub = r2 - r_lo
            if r_hi - r2 < ub:
                ub = r_hi - r2
            if ub + win[0] - win[1] <= win[2]:
                return None
        c = arm_body_clearance(d, ao - body_c, r2, l1, l2, rb, rp, rl)
        m = min(c - cmin, r2 - r_lo, r_hi - r2)
        if m >= floor and walking:
            x, y = qx + rr * ca, qy + rr * sa
            if x < x0 or x > x1 or y < y0 or y > y1:
                x, y = self._bounded(qx, qy, x, y, rr)
            ddx, ddy = x - qx, y - qy
            r2 = _sqrt(ddx * ddx + ddy * ddy)
            c = arm_body_clearance(d, _atan2(ddy, ddx) - body_c, r2, l1, l2, rb, rp, rl)
            m = min(m, c - cmin, r2 - r_lo, r_hi - r2)
        return m

    def _box_view(self, px, py):
        """The directions from the hand ``(px, py)`` to the clip box: ``(c, lo, hi)``, or None from inside it.

        Every reference the step gives lies in the clip box (C10: clipped or slid into it), so its
        direction from a hand outside the box is ``c + e`` with ``lo <= e <= hi`` (``c`` the direction
        to the box's centre, ``lo, hi`` the extreme corners' angles from it, ``hi - lo < pi``).
        """
        x0, x1, y0, y1 = self.box_clip
        if x0 <= px <= x1 and y0 <= py <= y1:
            return None
        c = _atan2(0.5 * (y0 + y1) - py, 0.5 * (x0 + x1) - px)
        es = [wrap(_atan2(y - py, x - px) - c) for x in (x0, x1) for y in (y0, y1)]
        return c, min(es), max(es)

    def _out_of_view(self, a, view):
        """True where the direction ``a`` is more than ``wind_max`` (and 1e-9 rad for rounding) from every
        direction of ``view`` (:meth:`_box_view`): :meth:`_margin` would return None there."""
        c, lo, hi = view
        e = wrap(a - c)
        if lo <= e <= hi:
            return False
        gap = lo - e if e < lo else e - hi
        gap = min(gap, _TWO_PI - (hi - lo) - gap)        # the other way round
        return gap > self.wind_max + 1e-9

    def walk_fraction(self) -> float:
        """How far the user is from standing to walking: ``clip((v_walk - v_hold) / dv_a_ref, 0, 1)``.

        0 below ``v_hold`` (standing), 1 from ``v_hold + dv_a_ref`` on (``dv_a_ref`` 0: a step at ``v_hold``).
        The reference's acceleration limit (A-P12) and the relaxed level's ``r_hi`` (C9) move from their
        standing to their walking values with it.
        """
        dv = self.dv_walk
        f = (self.v_walk - self.v_hold) / dv if dv > 0.0 else (1.0 if self.v_walk >= self.v_hold else 0.0)
        return 0.0 if f <= 0.0 else (1.0 if f >= 1.0 else f)

    def _polish_due(self, px, py, ex, ey, full):
        """Standing: True where the polish (C14) runs at this search: after a whole grid, and once the hand
        ``(px, py)`` or the head ``(ex, ey)`` has moved ``S_POLISH`` since the last polish."""
        at = self._pol_at
        if not full and at is not None and _stayed(at, px, py, ex, ey, S_POLISH):
            return False
        self._pol_at = (px, py, ex, ey)
        return True

    def _polish(self, top, m, px, py, qx, qy, d, body_c, walking, head):
        """Standing, the relaxed choice moved uphill on its own margin (C14): ``((a, r), m)``.

        A pattern search from ``top = (a, r)`` (margin ``m``, :meth:`_margin`): a step of ``+-POLISH_DA``
        in direction or ``+-POLISH_DR`` in radius is taken while it raises the margin (by more than 1 um),
        then the same at half the steps (``POLISH_LEVELS`` step sizes in all); after a step the same one is
        tried first and its reverse (where the climb came from) not at all.  The grid (C9) is 0.26 rad and 7 cm coarse,
        refined to a quarter of that; standing at the box's edge with the hand beyond it the margin's
        ridge is narrower than that, and the polish climbs it.  It never lowers the margin and keeps the
        choice's side of the body (it moves by small steps only).  ``head`` (the head as the arm model has
        it): a step whose cheap upper bound cannot beat the margin is not judged further (``win`` of
        :meth:`_margin`, as the search's pruning; the same climb).
        """
        a0, r0 = top
        bx, by = head
        prune, margin = self.PRUNE, self._margin
        da, dr = POLISH_DA, POLISH_DR
        r_lo, r_top = self.r_lo, self.r_top
        order = (0, 1, 2, 3)                         # +a, -a, +r, -r; k ^ 1 is the reverse of k
        for _ in range(POLISH_LEVELS):
            steps = ((da, 0.0), (-da, 0.0), (0.0, dr), (0.0, -dr))
            back, moved = -1, True
            while moved:
                moved = False
                for k in order:
                    if k == back:
                        continue
                    sa, sr = steps[k]
                    rr = r0 + sr
                    if not r_lo <= rr <= r_top:
                        continue
                    mm = margin(a0 + sa, rr, px, py, qx, qy, d, body_c, walking, m,
                                (0.0, 0.0, m + 1e-6, bx, by) if prune else None)
                    if mm is not None and mm > m + 1e-6:
                        a0, r0, m, moved, back = a0 + sa, rr, mm, True, k ^ 1
                        order = (k,) + tuple(j for j in (0, 1, 2, 3) if j != k)
                        break
            da, dr = 0.5 * da, 0.5 * dr
        return (a0, r0), m

    def _search(self, px, py, ex, ey, body_c, d, full=None):
        """The relaxed level (C9): ``(target, r_t, level)``, the candidate of the largest margin.

        Where no direction keeps the full margins (C2-C5, C8), the arcs' geometry no longer says
        enough: the box clips or slides the reference (C10), and the margins to box, body and annulus
        trade against each other.  So every candidate ``(phi, r)`` of a grid (24 directions, radii
        about 7 cm apart from ``r_lo = r_i + margin_r_min`` to half of ``margin_r_min`` beyond ``r_hi =
        r_e - margin_r_min``), refined around its best by half and quarter steps, is judged where the
        step would really put the reference, now and ``T_relax`` ahead (:meth:`_margin`),

            m(phi, r) = min(c - clear_body_min, r' - r_lo, r_hi - r')                      (C9)

        with ``r'`` the reference's real distance from the hand and ``c`` the arm's clearance to the
        body there; the chosen one maximises ``m`` less 1 cm per radian the direction must travel
        (C6's way round), the last choice (and its four neighbours at +-0.04 rad or +-1 cm) counting 5 mm
        more.  The whole grid is searched every ``T_search`` = 0.1 s while the hand or the head moves
        (more than ``S_SEARCH`` = 5 cm since the last whole grid, :meth:`_full_due`; walking at 0.5 m/s
        or faster, every time) and at least every ``T_SEARCH_MAX`` = 0.5 s; in between only the last
        choice's neighbourhood, which follows the optimum as the hand moves (standing, only once the hand
        or the head has moved ``S_FOLLOW`` = 1 cm since the last search, the neighbourhood's radial step:
        until then the choice stands, :meth:`_choice_stands`); and in between the planner does not try
        the full levels (C2-C5, C8) again either (:meth:`ConstrainedPlanner._plan`).
        A candidate whose cheap upper bound (the PPU disc's clearance and the radius margins) cannot
        beat the best so far is not judged further (``win`` of :meth:`_margin`), nor is a direction more
        than ``wind_max`` from every direction of the clip box seen from a hand outside it
        (:meth:`_box_view`): the choice is the same.
        Level 2 if its margin is >= 0, else 3 (the best there is).  For a user standing (walking slower
        than ``v_hold``) ``r_hi`` is ``r_e - margin_r_stand`` instead: the hand then moves by its wander
        only, and the criteria's band is 2 cm from the stop, so the margin to ``r_e`` counts from 1 cm
        beyond that band, as the clearance's counts from 1 cm beyond its 5 cm (``clear_body_min``); from
        ``v_hold`` to ``v_hold + dv_a_ref`` it moves to the walking value (:meth:`walk_fraction`).  Standing,
        the choice is then polished on its margin (:meth:`_polish`, C14).
        """
        if full is None:
            full = self._full_due(px, py, ex, ey)
        standing = self.v_walk < self.v_hold
        self._nb_at = (px, py, ex, ey) if standing else None
        po = self.phi_out
        qx, qy, walking = self._ahead(px, py)
        # standing, the hand moves by its wander only: the margin to r_e may count from margin_r_stand
        # (from v_hold it moves to the walking value over dv_a_ref of walking speed, as the reference's
        # acceleration limit does: a step held the margin to r_e back while the user slowed to a stop, C14)
        self.r_hi = self._r_hi_stand + (self._r_hi_walk - self._r_hi_stand) * self.walk_fraction()
        bx, by = px + d * _cos(body_c), py + d * _sin(body_c)     # the head as the arm model has it
        prune = self.PRUNE
        # the last choice first, with its neighbours, and a bonus: a grid point must be better by
        # more than 5 mm to move the reference (the grid would otherwise make it hop)
        cands = []
        if self._last2 is not None:
            a0, r0 = self._last2
            for da, dr in ((0.0, 0.0), (-0.04, 0.0), (0.04, 0.0), (0.0, -0.01), (0.0, 0.01)):
                if self.r_lo <= r0 + dr <= self.r_top:
                    cands.append((a0 + da, r0 + dr, 0.005))
        # the whole grid every T_search (and when there is no last choice); in between only the
        # last choice's neighbourhood, which follows the optimum as the hand moves
        if full:
            self._t_search = 0.0
            self._full_at = (px, py, ex, ey)
            cands += [(a, rr, 0.0) for rr in self.radii2 for a in self._dirs2]
        top, top_m, top_raw = None, -1e9, -1e9
        # per direction (the grid's radii share it): the travel term, or _OUT where the box seen from
        # the hand lies more than wind_max from it (every candidate there is unreachable, C11)
        travel = {}
        view = self._box_view(px, py) if prune else None
        for stage in (0, 1) if full else (1,):
            for a, rr, bonus in cands:
                tr = travel.get(a)
                if tr is None:
                    tr = travel[a] = (_OUT if view is not None and self._out_of_view(a, view)
                                      else 0.01 * abs(self._travel(po, a, body_c)))
                if tr is _OUT:
                    continue
                m = self._margin(a, rr, px, py, qx, qy, d, body_c, walking, top_m - bonus - 0.01,
                                 (bonus, tr, top_m, bx, by) if prune else None)
                if m is None:
                    continue
                s = m + bonus - tr
                if s > top_m:
                    top, top_m, top_raw = (a, rr), s, m
            if top is None or stage >= 1:
                break
            # refine around the coarse grid's best: half and quarter steps in direction and radius
            a0, r0 = top
            da, dr = self._dirs2[1] * 0.5, self._dr2 * 0.5
            cands = [(a0 + i * da, r0 + j * dr, 0.0) for i in (-1, -0.5, 0.5, 1) for j in (-1, -0.5, 0, 0.5, 1)
                     if self.r_lo <= r0 + j * dr <= self.r_top]
            cands += [(a0, r0 + j * dr, 0.0) for j in (-1, -0.5, 0.5, 1) if self.r_lo <= r0 + j * dr <= self.r_top]
        if top is not None and standing and self._polish_due(px, py, ex, ey, full):
            top, top_raw = self._polish(top, top_raw, px, py, qx, qy, d, body_c, walking, (bx, by))   # (C14)
        self._last2 = top
        if top is None:
            return body_c + _PI, self.r_opt, 3
        return top[0], top[1], 2 if top_raw >= 0.0 else 3
