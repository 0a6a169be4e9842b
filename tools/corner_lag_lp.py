"""Least worst handle lag through a corner of a walk: a linear programme (docs/prepositioner.md, C12).

    PYTHONPATH=src:fmus .venv/bin/python tools/corner_lag_lp.py [swing|corners|pair] [--walk rectangle_cw_fast]

The walk's hand goal ``g(t)`` (the user model run alone, the handle at the goal, as
:func:`controller.feasibility.walk_samples`) over a window; the PPU ``p`` with speed <= ``V`` and
acceleration <= ``A`` (norm) and per axis <= the gantry's force / mass (1000 N / 120 kg, 1000 N / 60 kg),
inside the PPU box; the handle ``h = g + e`` within ``r_e - 2 cm`` of the PPU, moving relative to it at
<= 0.98 m/s and accelerating at <= 12.5 m/s^2 (the arm's own limits, AD8).  Minimise ``max |e|``.
Every disc is replaced by the 16-gon that circumscribes it, the time is sampled at 10 ms, and the
body and ``r_i`` are left out: a relaxation, so the value is a lower bound of the worst handle lag
of any PPU and arm motion with those limits (a lag above the walk's 15 cm holds the user back).

* ``swing``: from the first corner's swing start (t = 4.00 s on the rectangle) with the PPU's
  position and velocity given there (the table of docs/prepositioner.md, C12);
* ``corners``: each corner from 1.2 s before it, the PPU's start free (clairvoyant);
* ``pair``: the walk and the same walk with its first corner ``--shift`` m later, one PPU motion until
  the goals split plus a reaction time of 0, 0.1, 0.2 s (causal, F6's idea applied to the lag).
"""
from __future__ import annotations

import argparse
import sys

import numpy as np
from scipy.optimize import linprog
from scipy.sparse import lil_matrix

from interface import geometry as geo

M = 16
_ANG = np.arange(M) * 2.0 * np.pi / M
_CS = np.c_[np.cos(_ANG), np.sin(_ANG)]        # unit normals: n.x <= R for all 16 is the 16-gon about the disc
GANTRY_A = (1000.0 / 120.0, 1000.0 / 60.0)       # m/s^2, the axes' force over their mass


def goal(walk: str = "rectangle_cw_fast", waypoints: str | None = None, stop: float = 9.0, dt: float = 0.01,
         fine: float = 1e-3) -> np.ndarray:
    """The walk's hand goal every ``dt`` (the user model alone, handle at the goal), optionally with other waypoints."""
    from cosim.model.scenarios import scenario_parameters
    from user_model.user import UserModel

    p = scenario_parameters(f"walk_{walk}")
    kw = {k.split(".", 1)[1]: v for k, v in p.items() if k.startswith("UserModel.")}
    if waypoints:
        kw["waypoints"] = waypoints
    m = UserModel(**kw)
    m.initialize()
    every, out = int(round(dt / fine)), []
    for k in range(int(round(stop / fine))):
        m.step_alone(k * fine, fine)
        if (k + 1) % every == 0:
            out.append((m.x_hand_goal_x, m.x_hand_goal_y))
    return np.array(out)


class _LP:
    def __init__(self):
        self.n, self.ub, self.b, self.eq, self.beq, self.bounds = 0, [], [], [], [], []

    def var(self, shape):
        k = int(np.prod(shape))
        i, self.n = self.n, self.n + k
        self.bounds += [(None, None)] * k
        return np.arange(i, i + k).reshape(shape)

    def norm_le(self, terms, R, t=None, const=(0.0, 0.0)):
        """``|sum s_i x_i + const| <= R (+ t)`` on the 16-gon; ``terms`` = ((index pair, scale), ...)."""
        for n in _CS:
            row = [(ij[a], s * n[a]) for ij, s in terms for a in (0, 1)]
            if t is not None:
                row.append((t, -1.0))
            self.ub.append(row)
            self.b.append(R - n @ np.asarray(const))

    def solve(self, t):
        def mat(rows):
            A = lil_matrix((len(rows), self.n))
            for i, r in enumerate(rows):
                for j, c in r:
                    A[i, j] += c
            return A.tocsr()
        c = np.zeros(self.n)
        c[t] = 1.0
        res = linprog(c, A_ub=mat(self.ub), b_ub=np.array(self.b), A_eq=mat(self.eq), b_eq=np.array(self.beq),
                      bounds=self.bounds, method="highs")
        return res.fun if res.status == 0 else None


def least_lag(goals, k_share=0, dt=0.01, V=1.5, A=4.0, v_arm=geo.V_E_MAX, a_arm=12.5, p0=None, v0=None):
    """Least worst handle lag (m) for the goal paths ``goals`` (one PPU motion shared for ``k_share`` steps), or None."""
    box = (geo.BOX_X_MIN, geo.BOX_X_MAX, geo.BOX_Y_MIN, geo.BOX_Y_MAX)
    r_out = geo.L1 + geo.L2 - 0.02
    lp = _LP()
    t = lp.var(1)[0]
    ppus = []
    for g in goals:
        N = len(g) - 1
        gd = np.diff(g, axis=0) / dt
        v, u, e, p = lp.var((N, 2)), lp.var((N, 2)), lp.var((N + 1, 2)), lp.var((N + 1, 2))
        ppus.append((v, p))
        for a in (0, 1):
            lp.eq.append([(e[0, a], 1.0)]); lp.beq.append(0.0)
            if p0 is not None:
                lp.eq.append([(p[0, a], 1.0)]); lp.beq.append(float(p0[a]))
            if v0 is not None:
                lp.eq.append([(v[0, a], 1.0)]); lp.beq.append(float(v0[a]))
        for k in range(N + 1):
            lp.bounds[p[k, 0]], lp.bounds[p[k, 1]] = (box[0], box[1]), (box[2], box[3])
            lp.norm_le([(e[k], 1.0)], 0.0, t)
            lp.norm_le([(e[k], 1.0), (p[k], -1.0)], r_out, const=g[k])
        for k in range(N):
            lp.norm_le([(v[k], 1.0)], V)
            lp.norm_le([(u[k], 1.0)], v_arm)
            for a in (0, 1):
                lp.eq.append([(e[k + 1, a], 1.0), (e[k, a], -1.0), (v[k, a], -dt), (u[k, a], -dt)])
                lp.beq.append(-dt * gd[k, a])
                lp.eq.append([(p[k + 1, a], 1.0), (p[k, a], -1.0), (v[k, a], -dt)])
                lp.beq.append(0.0)
            if k > 0:
                lp.norm_le([(v[k], 1.0), (v[k - 1], -1.0)], A * dt)
                lp.norm_le([(u[k], 1.0), (u[k - 1], -1.0)], a_arm * dt)
                for a in (0, 1):
                    for s in (1.0, -1.0):
                        lp.ub.append([(v[k, a], s), (v[k - 1, a], -s)])
                        lp.b.append(GANTRY_A[a] * dt)
    v_a, p_a = ppus[0]
    for v_b, p_b in ppus[1:]:
        for a in (0, 1):
            lp.eq.append([(p_a[0, a], 1.0), (p_b[0, a], -1.0)]); lp.beq.append(0.0)
            for k in range(min(k_share, len(v_a))):
                lp.eq.append([(v_a[k, a], 1.0), (v_b[k, a], -1.0)]); lp.beq.append(0.0)
    return lp.solve(t)


LIMITS = (("reference 1.5 m/s, 4 m/s^2", dict(V=1.5, A=4.0)), ("3 m/s, 12 m/s^2", dict(V=3.0, A=12.0)),
          ("gantry only (5 m/s)", dict(V=5.0, A=100.0)))
RECT = "0.7,2.8;{x},2.8;{x},1.2;0.7,1.2;0.7,2.4"


def _fmt(f):
    return "infeasible" if f is None else f"{f:.3f} m"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=("swing", "corners", "pair"))
    ap.add_argument("--walk", default="rectangle_cw_fast")
    ap.add_argument("--shift", type=float, default=0.15, help="pair: the first corner this much later, m")
    a = ap.parse_args(argv)
    dt = 0.01
    g = goal(a.walk, dt=dt)
    if a.what == "swing":
        i0, i1 = 400, 480
        cases = (("method 4 with C12: (3.22, 1.92) m, moving (0.3, 0) m/s", (3.22, 1.92), (0.3, 0.0)),
                 ("at rest there", (3.22, 1.92), (0.0, 0.0)), ("at rest beside the next lane", (2.95, 2.15), (0.0, 0.0)),
                 ("moving along the next leg at 0.6 m/s", (3.22, 1.92), (0.0, -0.6)),
                 ("moving along the next leg at 1.2 m/s", (3.22, 1.92), (0.0, -1.2)))
        for name, p0, v0 in cases:
            print(f"{name}: " + "; ".join(f"{ln} {_fmt(least_lag([g[i0:i1]], 0, dt, p0=p0, v0=v0, **kw))}"
                                          for ln, kw in LIMITS[::2]))
    elif a.what == "corners":
        speed = np.hypot(*(np.diff(g, axis=0) / dt).T)
        for tc in (4.1, 5.4, 7.3):
            i0, i1 = int((tc - 1.2) / dt), int((tc + 0.8) / dt)
            print(f"corner near t = {tc} s (goal speed up to {speed[i0:i1].max():.2f} m/s): "
                  + "; ".join(f"{ln} {_fmt(least_lag([g[i0:i1]], 0, dt, **kw))}" for ln, kw in LIMITS))
    else:
        gb = goal(a.walk, RECT.format(x=f"{3.3 + a.shift:.3f}"), dt=dt)
        ks = int(np.argmax(np.hypot(*(g - gb).T) > 1e-3))
        i0, i1 = 260, 490
        print(f"first corner {a.shift} m later: the goals split at t = {ks * dt:.2f} s")
        for ln, kw in LIMITS:
            out = [f"alone {_fmt(least_lag([g[i0:i1]], 0, dt, **kw))}"]
            for d in (0.0, 0.1, 0.2):
                out.append(f"reaction {d} s: {_fmt(least_lag([g[i0:i1], gb[i0:i1]], ks - i0 + int(round(d / dt)), dt, **kw))}")
            print(f"  {ln}: " + ", ".join(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
