"""A speed-aware feasibility bound for any prepositioner: a necessary condition, not a tuning result.

A walk fixes, for every time ``t``, the user's hand goal ``g(t)`` and head (body centre) ``E(t)``
(the battery's users walk on, ``yield_mode`` 0, so neither depends on the device).  Whatever the
prepositioner does, the arm is a coaxial five-bar on the PPU: in the arm's joint coordinates

    theta = (q1 + q2) / 2   (direction from the PPU axis to the handle),
    delta = (q1 - q2) / 2   (half opening, ``r(delta) = l1 cos delta + sqrt(l2^2 - l1^2 sin^2 delta)``),

the handle is ``h = p + r(delta) u(theta)`` and the elbows are ``p + l1 u(theta +- delta)``
(:func:`plant.kinematics.elbows`).  The drives limit each joint rate, ``|q_i'| <= omega_b``, i.e.

    |theta'| + |delta'| <= omega_b                                                    (F1)

(``max(|q1'|, |q2'|) = |theta'| + |delta'|``); ``omega_b = k_omega omega_max`` with a margin
``k_omega`` (default 1.5) over the drives' speed limit, since a force can back-drive a drive past
``omega_max`` (the drive only brakes there).  Nothing else limits the PPU here: the gantry's own
limits (terminal speed ``F_L_max / c_L`` = 5-10 m/s, ``F_L_max / m_L`` = 8-17 m/s^2) are far above
what a walk asks for and are left out (a relaxation).

**What a passing run must satisfy.**  At every time where the user is not held back, the handle
is within ``e_tol`` of the goal, ``h = g + e``, ``|e| <= e_tol``: ``held_back_dist`` (0.15 m) plus the
goal's largest motion in one 10 ms step (the held-back flag of a step compares the goal with the
handle of the step before, so the flag of the next record vouches for this one); then the
arm state ``(theta, delta)`` is *good* at ``t`` if, for some such ``e``,

    r_i + band <= r(delta) <= r_e - band,                                               (F2)
    p = g + e - r(delta) u(theta) in the PPU box,                                        (F3)
    clearance(body at E, PPU at p, links to h) >= c_min                                  (F4)

(``interface.clearance.clearances``: body disc, PPU disc, four capsules).  A time that is not good
is one with the handle within ``band`` of a stop, or the user held back (or a broken hard
criterion: 0 s on a stop, clearance >= 5 cm): the criteria allow at most ``1 % + 1 %`` of the run
for those two, so a passing run has

    T_bad = |{t : (theta(t), delta(t)) not good at t}| <= (0.01 + 0.01) T_run.             (F5)

The box-limit allowance is not needed: (F3) admits the closed box.  Everything dropped
(the hard criteria inside bad time, the gantry limits, the admittance) only enlarges the set of
admissible motions, so the minimum of ``T_bad`` over all joint trajectories obeying (F1) is a lower
bound of every prepositioner's bad time: **if it exceeds the allowance, the walk is infeasible.**

**Discretisation (kept sound).**  The joint angles ``(q1, q2)`` live on a lattice of ``n`` cells
per turn each (``w = 2 pi / n``, default 3 degrees); the walk is sampled every ``dt`` (10 ms).
(F1) is a box in ``(q1, q2)``: a sample may change each index by at most ``m = ceil(omega_b dt / w)``.
A lattice path can follow any admissible joint trajectory within half a cell per joint at every
sample (per joint: the nearest cell if within ``m``, else ``m`` cells towards it), so the
relaxation does not accumulate along the walk.  A cell is counted good at sample ``k`` if any
state within half a cell of its centre, dilated by the joint motion ``omega_b dt / 2`` of half a
sample interval, can be good at any time of ``[t_k - dt/2, t_k + dt/2]``:

* (F2) on the dilated ``delta`` range (``r`` is monotone in ``delta``);
* (F3) and (F4) at the cell centre with the hand at ``g(t_k)``, each relaxed by
  ``e_tol`` + the walk's motion in the interval (``max |g - g_k|``, ``max |(E - g) - (E - g)_k|``)
  + how far the PPU (``m_p = max(r_hi - r_c, r_c - r_lo) + r_hi h``) and the elbows
  (``m_e = m_p + 2 l1 h``) can move relative to the hand within the dilated cell (``h`` its half
  width in ``theta`` and ``delta``): a clearance is 1-Lipschitz in the body's position and in each
  segment's end points.

A trajectory whose lattice shadow is in a bad cell at ``t_k`` is then bad over the whole interval,
so ``dt`` times the number of bad samples on the shadow, less the first and the last (whose
intervals reach outside the run), never exceeds its true bad time.
Dynamic programming over the cells (min-plus over the ``(2 m + 1)^2`` moves, with tie-breaks
towards the largest true margin and the least PPU and joint motion, together below one sample)
gives the minimum number ``N`` of bad samples and a path that attains it; the verdict is
``N dt > allowance`` (infeasible).  The path is the *clairvoyant* trajectory: what a
prepositioner that knew the walk could do.  Start: the cell of the scenario's start
configuration and its neighbours.  With ``time_relax = False`` the samples are judged at their
instants only (an idealised variant for runs recorded at those instants).

The static bound of :mod:`controller.reachability` is the special case ``e_tol = 0`` with no
joint-rate limit and no discretisation slack.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Dict, Optional, Sequence, Tuple

import numpy as np

from interface import geometry as geo
from interface.clearance import clearances_array
from interface.criteria import CLEARANCE_MIN, HELD_BACK_FRACTION, NEAR_BAND, NEAR_FRACTION

#: Allowance (F5): the fractions of the run the criteria allow within 2 cm of a stop and held back.
ALLOWANCE = NEAR_FRACTION + HELD_BACK_FRACTION


@dataclass
class Arm:
    """The device's geometry and drive limits the bound uses (defaults: the plant's)."""

    l1: float = geo.L1
    l2: float = geo.L2
    omega_max: float = 3.49
    k_omega: float = 1.5
    r_body: float = 0.25
    r_ppu: float = 0.15
    r_link: float = 0.02
    box: Tuple[float, float, float, float] = (geo.BOX_X_MIN, geo.BOX_X_MAX, geo.BOX_Y_MIN, geo.BOX_Y_MAX)

    @property
    def omega_b(self) -> float:
        """Joint-rate bound of (F1), rad/s."""
        return self.k_omega * self.omega_max

    def radius(self, delta):
        """``r(delta) = l1 cos delta + sqrt(l2^2 - l1^2 sin^2 delta)``, m (the law of cosines)."""
        s = np.sin(delta)
        return self.l1 * np.cos(delta) + np.sqrt(self.l2 ** 2 - (self.l1 * s) ** 2)


@dataclass
class Result:
    """What :func:`bound` finds for one walk."""

    bad_s: float                     #: minimum over admissible trajectories of the bad time, s (F5)
    allowance_s: float               #: what the criteria allow, s
    duration_s: float
    dt: float
    trajectory: Dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def infeasible(self) -> bool:
        """True: no prepositioner can meet the criteria on this walk (F5 broken)."""
        return self.bad_s > self.allowance_s + 1e-12

    @property
    def fraction(self) -> float:
        """``bad_s`` as a fraction of the run."""
        return self.bad_s / self.duration_s if self.duration_s > 0 else 0.0

    def summary(self) -> dict:
        """The numbers of the battery table and of the clairvoyant trajectory (plain floats)."""
        tr = self.trajectory
        out = dict(bad_s=self.bad_s, allowance_s=self.allowance_s, fraction=self.fraction,
                   infeasible=self.infeasible, duration_s=self.duration_s)
        if tr:
            th = np.unwrap(tr["theta"])
            p = tr["p"]
            k = max(1, int(round(0.2 / self.dt)))        # over 0.2 s: the lattice's cell jumps smoothed
            v = np.hypot(*(p[k:] - p[:-k]).T) / (k * self.dt) if len(p) > k else np.zeros(1)
            rate = np.abs(th[k:] - th[:-k]) / (k * self.dt) if len(th) > k else np.zeros(1)
            fu = np.unwrap(tr["facing"])
            beta = th - fu
            out.update(user_turn_rad=float(fu[-1] - fu[0]),
                       arm_vs_user_min_rad=float(beta.min() - beta[0]), arm_vs_user_max_rad=float(beta.max() - beta[0]),
                       arm_turn_rad=float(th[-1] - th[0]), arm_turn_total_rad=float(np.abs(np.diff(th)).sum()),
                       max_arm_rate_rad_s=float(rate.max()), max_ppu_speed_m_s=float(v.max()),
                       r_min_m=float(tr["r"].min()), r_max_m=float(tr["r"].max()),
                       first_bad_s=float(tr["t"][tr["bad"]][0]) if tr["bad"].any() else float("nan"))
        return out


class Grid:
    """Cells of the two joint angles ``(q1, q2)``, ``n`` per turn each (a torus).

    The per-joint rate bound (F1) is a box in ``(q1, q2)``: a step may change each index by at
    most ``m = ceil(omega_b dt / w)`` (``w = 2 pi / n``).  Since ``m w >= omega_b dt``, a lattice
    path that follows any continuous joint trajectory greedily (per joint: the nearest cell if
    within ``m`` cells, else ``m`` cells towards it) stays within half a cell of it at every
    sample, so the cell test of :func:`cell_costs` (dilated by half a cell) stays sound and the
    relaxation does not accumulate: the lattice's rate bound is ``m w / dt``, not more.

    ``exact``: no dilation at all; the cell centre alone is judged (for a path to follow, not a bound).
    """

    def __init__(self, arm: Arm, n: int = 120, band: float = NEAR_BAND, exact: bool = False):
        self.arm = arm
        self.n = n
        self.band = band
        self.exact = bool(exact)
        self._static: Dict[tuple, dict] = {}
        self.w = 2.0 * math.pi / n
        q = (np.arange(n) + 0.5) * self.w
        q1, q2 = q[:, None], q[None, :]
        self.delta = 0.5 * np.mod(q1 - q2, 2.0 * math.pi)        # in [0, pi)
        self.theta = np.mod(q2 + self.delta, 2.0 * math.pi)
        self.r = arm.radius(self.delta)

    @property
    def shape(self):
        return self.n, self.n

    def steps(self, dt: float) -> int:
        """``m``: cells a joint may move in one sample."""
        return max(1, int(math.ceil(self.arm.omega_b * dt / self.w - 1e-12)))

    def footprint(self, dt: float):
        """Cell offsets ``(a, b)`` of ``(q1, q2)`` reachable in one sample: ``|a|, |b| <= m``."""
        m = self.steps(dt)
        return [(a, b) for a in range(-m, m + 1) for b in range(-m, m + 1)]

    def static(self, dt: float, time_relax: bool) -> dict:
        """What :func:`cell_costs` needs that does not depend on the walk (cached per ``dt``).

        Over the cell dilated by half a cell (``+ omega_b dt / 2`` with ``time_relax``) in each
        joint, ``|dtheta|, |ddelta| <= h`` (``(|dq1| + |dq2|) / 2``); then ``r`` lies in
        ``[r_lo, r_hi]`` (monotone in ``delta``), the hand moves relative to the PPU by at most
        ``m_p = max(r_hi - r_c, r_c - r_lo) + r_hi h`` and the elbows by ``m_e = m_p + 2 l1 h``.
        Only the cells whose ``r`` range meets ``[r_i + band, r_e - band]`` (``ok_r``, F2) are kept.
        """
        key = (round(dt, 12), bool(time_relax), self.band)
        if key in self._static:
            return self._static[key]
        arm = self.arm
        r_i, r_e = arm.l2 - arm.l1, arm.l1 + arm.l2
        # exact (the witness's paths, F8): the cell centre alone, judged at the sample's instant
        h = 0.0 if self.exact else 0.5 * self.w + (0.5 * arm.omega_b * dt if time_relax else 0.0)
        rc = self.r
        r_hi = arm.radius(np.clip(self.delta - h, 0.0, math.pi))
        r_lo = arm.radius(np.clip(self.delta + h, 0.0, math.pi))
        ok = (r_hi >= r_i + self.band) & (r_lo <= r_e - self.band)
        m_p = np.maximum(r_hi - rc, rc - r_lo) + r_hi * h
        th, de = self.theta[ok], self.delta[ok]
        r = rc[ok]
        st = dict(ok_r=ok, m_p=m_p[ok], m_e=m_p[ok] + 2.0 * arm.l1 * h,
                  zx=r * np.cos(th), zy=r * np.sin(th),
                  e1x=arm.l1 * np.cos(th + de), e1y=arm.l1 * np.sin(th + de),
                  e2x=arm.l1 * np.cos(th - de), e2y=arm.l1 * np.sin(th - de),
                  m_r=np.minimum(r - r_i - self.band, r_e - self.band - r))
        self._static[key] = st
        return st

    def cell_of(self, theta: float, delta: float) -> Tuple[int, int]:
        q1, q2 = (theta + delta) % (2.0 * math.pi), (theta - delta) % (2.0 * math.pi)
        return int(q1 / self.w) % self.n, int(q2 / self.w) % self.n


def joint_coordinates(arm: Arm, p, h) -> Tuple[float, float]:
    """``(theta, delta)`` of the arm with the PPU at ``p`` and the handle at ``h`` (r clamped to the annulus)."""
    dx, dy = h[0] - p[0], h[1] - p[1]
    r = min(max(math.hypot(dx, dy), arm.l2 - arm.l1), arm.l1 + arm.l2)
    c = (arm.l1 ** 2 + r * r - arm.l2 ** 2) / (2.0 * arm.l1 * r)
    return math.atan2(dy, dx) % (2.0 * math.pi), math.acos(min(1.0, max(-1.0, c)))


def cell_costs(grid: Grid, g, E, dg: float, dEg: float, dt: float, e_tol: float,
               c_min: float = CLEARANCE_MIN, time_relax: bool = True):
    """Which cells are bad at one sample (the relaxed F2-F4), and each cell's true margin.

    Parameters
    ----------
    grid : Grid
    g, E : (float, float)
        Hand goal and head at the sample, m.
    dg, dEg : float
        Largest motion of ``g`` and of ``E - g`` within half a sample of it, m.
    dt : float
        Sample interval, s.
    time_relax : bool
        Dilate the cell by the joint motion of half a sample (``omega_b dt / 2``) and the walk's
        motion within it (``dg``, ``dEg``): sound for a run recorded at any step.  Without, the
        sample is judged at its instant only: sound for runs recorded at these instants.
    e_tol : float
        Distance the handle may keep from the goal without the user being held back, m.
    band, c_min : float
        Distance to keep from the stops, clearance to keep, m.

    Returns
    -------
    bad : ndarray of bool, shape ``grid.shape``
    margin : ndarray
        ``min(r - r_i - band, r_e - band - r, clearance - c_min, inside distance to the box)`` at the
        cell centre with the hand at the goal (no relaxation), m: the tie-break of the path.
    """
    arm = grid.arm
    st = grid.static(dt, time_relax)
    if not time_relax:
        dg = dEg = 0.0
    ok = st["ok_r"]
    px, py = g[0] - st["zx"], g[1] - st["zy"]                                  # PPU, hand at the goal
    x0, x1, y0, y1 = arm.box
    ox = np.maximum(np.maximum(x0 - px, px - x1), 0.0)
    oy = np.maximum(np.maximum(y0 - py, py - y1), 0.0)
    inside = np.minimum(np.minimum(px - x0, x1 - px), np.minimum(py - y0, y1 - py))
    ok_box = np.hypot(ox, oy) <= e_tol + dg + st["m_p"]                        # (F3)
    c_ppu, c_links = clearances_array(E[0], E[1], arm.r_body, px, py, arm.r_ppu,
                                      px + st["e1x"], py + st["e1y"], px + st["e2x"], py + st["e2y"],
                                      g[0], g[1], arm.r_link)
    c = np.minimum(c_ppu, c_links)
    ok_c = c + e_tol + dEg + st["m_e"] >= c_min                               # (F4)
    bad = np.ones(grid.shape, dtype=bool)
    bad[ok] = ~(ok_box & ok_c)
    margin = np.full(grid.shape, -1.0)
    margin[ok] = np.minimum(st["m_r"], np.minimum(c - c_min, inside))
    return bad, margin


def _start_cells(grid: Grid, start) -> np.ndarray:
    """The cell of the start configuration ``(PPU, handle)`` and its eight neighbours (a mask)."""
    i0, j0 = grid.cell_of(*joint_coordinates(grid.arm, start[0], start[1]))
    nt, nd = grid.shape
    mask = np.zeros(grid.shape, dtype=bool)
    for a in (-1, 0, 1):
        for b in (-1, 0, 1):
            mask[(i0 + a) % nt, (j0 + b) % nd] = True
    return mask


def _relax(C, foot, extra=None):
    """One step of the dynamic programme: ``best[i, j] = min_o C[(i, j) - foot[o]] (+ extra(o))``.

    Returns ``(best, which)``, ``which`` the index of the move that attains the minimum.
    """
    best = np.full(C.shape, np.inf)
    which = np.zeros(C.shape, dtype=np.uint8 if len(foot) <= 256 else np.uint16)
    for o, (a, b) in enumerate(foot):
        cand = np.roll(C, (a, b), axis=(0, 1))        # cand[i, j] = C[i - a, j - b]
        if extra is not None:
            cand = cand + extra(o)
        m = cand < best
        best[m] = cand[m]
        which[m] = o
    return best, which


def bad_counts(grid: Grid, hand, head, dg, dEg, dt: float, e_tol: float, c_min: float = CLEARANCE_MIN,
               time_relax: bool = True, C0=None):
    """Per end cell, the least number of bad samples over the lattice paths through the samples.

    The same programme as :func:`bound` without its tie-breaks (exact integers): ``C0`` the counts
    before the first sample (default 0 everywhere: any start), the first sample's own cost added.
    The moves are symmetric, so the samples given in reverse order yield, per cell, the least count
    from that cell at the last sample to the end of the walk.
    """
    foot = grid.footprint(dt)
    C = np.zeros(grid.shape) if C0 is None else np.array(C0, float)
    for k in range(len(hand)):
        bad, _ = cell_costs(grid, hand[k], head[k], float(dg[k]), float(dEg[k]), dt, e_tol, c_min, time_relax)
        if k:
            C, _ = _relax(C, foot)
        C = C + bad
    return C


def bound(t, hand, head, dg, dEg, start: Optional[Tuple[Sequence[float], Sequence[float]]] = None,
          arm: Optional[Arm] = None, e_tol: float = 0.15, duration: Optional[float] = None,
          allowance: float = ALLOWANCE, band: float = NEAR_BAND, c_min: float = CLEARANCE_MIN,
          n: int = 120, time_relax: bool = True, exact: bool = False) -> Result:
    """The minimum bad time (F5) over every joint trajectory obeying (F1), and the path that attains it.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times, s, equally spaced.
    hand, head : ndarray, shape (n, 2)
        Hand goal and head at the samples, m.
    dg, dEg : ndarray, shape (n,)
        Largest motion of the goal and of ``head - goal`` within half a sample of each, m
        (:func:`cosim.battery.samples.walk_samples`).
    start : ((float, float), (float, float)), optional
        PPU and handle at the start; default: any cell may start.
    arm : Arm, optional
    e_tol : float
        Handle-to-goal distance allowed while not held back (``UserModel.held_back_dist``), m.
    duration : float, optional
        Run time the allowance refers to, s (default ``n dt``).
    allowance : float
        Fraction of the run allowed bad (F5).
    band, c_min : float
        Criteria: distance to the stops, clearance, m.
    n : int
        Cells per joint turn (:class:`Grid`).
    time_relax : bool
        As :func:`cell_costs`.
    exact : bool
        Judge each cell at its centre only, at the sample's instant (:class:`Grid`'s ``exact``): no
        longer a bound (a motion between the cells may be good where no centre is), but every sample of
        the path it returns is good as it stands (the witness's paths, F8, :mod:`cosim.battery.witness`).

    Returns
    -------
    Result
        ``bad_s = N dt`` (``N`` the minimum number of bad samples), the allowance, and the
        trajectory (``t``, ``theta``, ``delta``, ``r``, ``p`` = the PPU with the hand at its goal,
        ``bad``).
    """
    arm = arm or Arm()
    grid = Grid(arm, n, band, exact)
    if exact:
        time_relax = False
    t = np.asarray(t, float)
    n = len(t)
    dt = float(t[1] - t[0]) if n > 1 else 0.01
    T = float(duration) + dt if duration is not None else n * dt     # + dt: the record's last sample
    eps = 0.2 / max(n, 1)         # tie-breaks: their sum over the walk stays below one bad sample
    foot = grid.footprint(dt)
    reach = max(abs(a) + abs(b) for a, b in foot) or 1
    move = [0.2 * eps * (abs(a) + abs(b)) / reach for a, b in foot]
    nt, nd = grid.shape
    # PPU step per offset: p = g - z, z = r u(theta) (hand from PPU); dz[o] = z - z[i - a, j - b]
    zx, zy = grid.r * np.cos(grid.theta), grid.r * np.sin(grid.theta)
    dz = [(zx - np.roll(zx, o, axis=(0, 1)), zy - np.roll(zy, o, axis=(0, 1))) for o in foot]
    v_ref = 2.0          # m/s: the PPU step that costs the full tie-break weight

    def step_cost(k):
        bad, margin = cell_costs(grid, hand[k], head[k], float(dg[k]), float(dEg[k]), dt, e_tol, c_min,
                                 time_relax)
        return bad.astype(float) + eps * (1.0 - np.clip(margin / 0.2, 0.0, 1.0)), bad

    cost, bad0 = step_cost(0)
    bads = np.zeros((n, nt, nd), dtype=bool)
    bads[0] = bad0
    C = cost.copy() if start is None else np.where(_start_cells(grid, start), cost, np.inf)
    arg = np.zeros((n, nt, nd), dtype=np.uint8 if len(foot) <= 256 else np.uint16)
    for k in range(1, n):
        dgx, dgy = hand[k, 0] - hand[k - 1, 0], hand[k, 1] - hand[k - 1, 1]
        best, which = _relax(C, foot, lambda o: move[o] + (0.3 * eps) * np.minimum(
            np.hypot(dgx - dz[o][0], dgy - dz[o][1]) / (v_ref * dt), 1.0))
        cost, bads[k] = step_cost(k)
        C = best + cost
        arg[k] = which
    # the path: back from the cheapest end cell
    i, j = np.unravel_index(int(np.argmin(C)), C.shape)
    total = float(C[i, j])
    path = np.zeros((n, 2), dtype=int)
    for k in range(n - 1, -1, -1):
        path[k] = i, j
        if k:
            a, b = foot[arg[k, i, j]]
            i, j = (i - a) % nt, (j - b) % nd
    theta, delta = grid.theta[path[:, 0], path[:, 1]], grid.delta[path[:, 0], path[:, 1]]
    r = grid.r[path[:, 0], path[:, 1]]
    p = np.column_stack([hand[:, 0] - r * np.cos(theta), hand[:, 1] - r * np.sin(theta)])
    bad = bads[np.arange(n), path[:, 0], path[:, 1]]
    n_bad = int(math.floor(total + 1e-9)) if math.isfinite(total) else n
    # the first and the last sample's intervals reach outside the run: they prove nothing
    n_bad = max(n_bad - 2, 0)
    facing = np.arctan2(hand[:, 1] - head[:, 1], hand[:, 0] - head[:, 0])     # body -> hand
    traj = dict(t=t, theta=theta, delta=delta, r=r, p=p, bad=bad, cells=path, facing=facing)
    return Result(bad_s=n_bad * dt, allowance_s=allowance * T, duration_s=T, dt=dt, trajectory=traj)


def split_sample(wa: dict, wb: dict, tol: float = 1e-9) -> int:
    """The first sample at which two walks' hand goal or head differ (by more than ``tol``, 1 nm): ``k_s`` of
    (F6, F7).

    0 when they differ from the start or never (over the shorter walk); a causal prepositioner is in one
    state on both walks up to sample ``k_s - 1``.  A larger ``tol`` (1 um) lets two walks whose waypoints
    agree only to their written digits part where their paths do, not where rounding parts their speed
    profiles by nanometres.
    """
    m = min(len(wa["t"]), len(wb["t"]))
    diff = ((np.hypot(*(np.asarray(wa["hand"][:m]) - np.asarray(wb["hand"][:m])).T) > tol)
            | (np.hypot(*(np.asarray(wa["head"][:m]) - np.asarray(wb["head"][:m])).T) > tol))
    return int(np.argmax(diff)) if diff.any() else 0


def pair_bound(wa: dict, wb: dict, dt: float = 0.01, e_tol: Optional[float] = None,
               arm: Optional[Arm] = None, n: int = 120, band: float = NEAR_BAND, c_min: float = CLEARANCE_MIN,
               allowance: float = ALLOWANCE, names: Tuple[str, str] = ("a", "b"), time_relax: bool = True,
               split_tol: float = 1e-9) -> dict:
    """Whether one causal prepositioner can pass both of two walks that agree up to a time (F6).

    A prepositioner that sees only the walk so far (every method of this project) is in the same
    state on both walks until their user models first differ, at sample ``k_s``: the arm's state at
    ``t_(k_s - 1)`` is one state for both.  With ``N_pre`` the least bad samples (F5) of the common
    prefix ending in a cell and ``N_a``, ``N_b`` the least of each walk's rest starting from it
    (:func:`bad_counts`, forwards and backwards; the cell's own sample counted once), one causal
    prepositioner can meet both walks' criteria only if some cell has

        max(N_pre + N_a - 2, 0) dt <= allowance_a   and   max(N_pre + N_b - 2, 0) dt <= allowance_b     (F6)

    (less the first and last samples, as in :func:`bound`).  No such cell: **no causal prepositioner
    passes both walks**, though each alone may be feasible (the clairvoyant bound knows which it is).
    The relaxations of :func:`bound` (handle within ``e_tol``, the gantry free, joints at
    ``k_omega omega_max``) keep it a necessary condition.

    Parameters
    ----------
    wa, wb : dict
        The two walks' samples (``t, hand, head, dg, dEg, start, duration, r_body, e_tol``, every ``dt``;
        :func:`cosim.battery.samples.walk_samples` makes them for the battery's walks).
    names : (str, str)
        The walks' names, for the result's keys.
    time_relax : bool
        As :func:`bound`'s: a cell judged over its sample's interval (True, sound) or at the sample's
        instant only (False: the AD8 variant's "judged at the instants", no bound).
    split_tol : float
        :func:`split_sample`'s ``tol``, m.

    Returns
    -------
    dict
        ``walks``, ``t_split_s`` (the time of the last common sample), ``infeasible`` (no cell meets
        F6), ``best_bad_s`` (over the cells, the smaller of the two walks' larger bad time),
        ``allowance_s`` (per walk) and ``alone_bad_s`` (each walk's least bad time on its own, with the
        common start); where the shared states are, at the last common sample with the hand at its goal:
        ``shared_cells`` (how many cells meet F6), ``shared_directions_rad`` and ``shared_r_m`` (per such
        cell, the direction hand -> PPU in the floor frame and the radius) and ``best_cell`` (``r_m``,
        ``direction_rad`` of the least bad cell).
    """
    walk_a, walk_b = names
    ks = split_sample(wa, wb, split_tol)
    if ks < 2:
        raise ValueError(f"walks {walk_a} and {walk_b} must start alike and differ later")
    arm = arm or wa.get("arm") or Arm(r_body=max(wa["r_body"], wb["r_body"]))
    grid = Grid(arm, n, band)
    et = max(wa["e_tol"], wb["e_tol"]) if e_tol is None else e_tol
    C0 = np.where(_start_cells(grid, wa["start"]), 0.0, np.inf)
    sl = slice(0, ks)
    pre = bad_counts(grid, wa["hand"][sl], wa["head"][sl], wa["dg"][sl], wa["dEg"][sl], dt, et, c_min, time_relax, C0)
    shared, _ = cell_costs(grid, wa["hand"][ks - 1], wa["head"][ks - 1], float(wa["dg"][ks - 1]),
                           float(wa["dEg"][ks - 1]), dt, et, c_min, time_relax)     # the last common sample
    out = dict(walks=(walk_a, walk_b), t_split_s=float(wa["t"][ks - 1]), allowance_s={}, alone_bad_s={})
    ok = np.ones(grid.shape, dtype=bool)
    worst = np.zeros(grid.shape)
    for name, w in ((walk_a, wa), (walk_b, wb)):
        r = slice(len(w["t"]) - 1, ks - 2, -1)      # the rest, backwards, down to k_s - 1 (k_s >= 2)
        rest = bad_counts(grid, w["hand"][r], w["head"][r], w["dg"][r], w["dEg"][r], dt, et, c_min, time_relax)
        total = pre + rest - shared
        b = np.maximum(total - 2.0, 0.0) * dt
        allow = allowance * (float(w["duration"]) + dt)
        ok &= b <= allow + 1e-12
        worst = np.maximum(worst, b)
        out["allowance_s"][name] = allow
        out["alone_bad_s"][name] = float(b.min()) if np.isfinite(b.min()) else float("inf")
    out["infeasible"] = not bool(ok.any())
    out["best_bad_s"] = float(worst.min()) if np.isfinite(worst.min()) else float("inf")
    # where the shared states are: the cells meeting F6 for both walks, and the least bad of all cells, as the
    # direction hand -> PPU (floor frame) and the radius with the hand at its goal at the last common sample
    out["shared_cells"] = int(ok.sum())
    j = np.unravel_index(int(np.argmin(worst)), grid.shape)
    out["best_cell"] = dict(r_m=float(grid.r[j]), direction_rad=float((grid.theta[j] + math.pi) % (2.0 * math.pi)))
    out["shared_directions_rad"] = np.mod(grid.theta[ok] + math.pi, 2.0 * math.pi)
    out["shared_r_m"] = grid.r[ok]
    return out
