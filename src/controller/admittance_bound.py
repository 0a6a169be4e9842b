"""The user held back by the admittance alone: a walk no prepositioner can pass (an ideal arm, any PPU).

The handle follows the admittance's reference (eq. 1, ``M_m x'' + D_m x' = F_ref - F_H``) and the user's hand
pushes it through the arm impedance of the user model, ``F_U = K_arm (g - x_E) + D_arm (g' - x_E')`` at most
``F_U_max`` (``F_H = -F_U``, the plant's force sensor without noise).  Whatever the prepositioner does,
the best the device can do for the user is a handle exactly at that reference: the arm's limits (AD8,
AD9: 0.98 m/s, 12.5 m/s^2 relative to the PPU), its position loop and its drives only slow the
reference down or let the handle lag it.  So with

    x_E = x_E_ref,  v_E = v_E_ref   (an ideal arm; the admittance's limits lifted)             (AB1)

the time the user model counts as held back (``|g - x_E| > held_back_dist``) is, under that assumption,
a lower bound of every prepositioner's held-back time on the walk: if it exceeds the criterion's
1 % of the run, **the walk is infeasible for any prepositioner** with this admittance and this user's
arm, and the failure is not the prepositioner's.  The arm's limits are lifted by the parameters of
the admittance itself (``v_E_max`` 10 m/s, ``a_E_max`` 1000 m/s^2, ``F_E_max`` 10 kN), and the handle
then is the admittance's reference.  A walk's virtual walls (``F_ref`` of the target environment) can be
put in the loop (``target``), but there the assumption fails (the real arm renders a wall softer and lets
the hand nearer its goal beyond it; docs/assumptions.md, AB1), so the battery judges no walk with walls.

This is not a geometric bound like :mod:`controller.feasibility` (which leaves the admittance out and
finds every battery walk feasible); it is the dynamic part that bound relaxes away.  Assumption AB1 in
docs/assumptions.md.
"""
from __future__ import annotations

from typing import Dict, Optional

from interface.criteria import HELD_BACK_FRACTION


def ideal_arm_run(user: Dict[str, object], stop_time: float, dt: float = 1e-3,
                  admittance: Optional[Dict[str, object]] = None, target: Optional[Dict[str, object]] = None,
                  record: bool = False) -> Dict[str, object]:
    """The user model and the admittance in a loop with the handle at the admittance's reference (AB1).

    Parameters
    ----------
    user : dict
        UserModel parameters (over their defaults), e.g. a battery walk's ``user``.
    stop_time, dt : float
        Length of the run and step, s.
    admittance : dict, optional
        Admittance parameters (over their defaults; the limits are lifted on top of them).
    target : dict, optional
        Target-environment parameters (walls, mapping): its force ``F_ref`` and drift ``e_drift`` enter
        eq. (1) as in the system (:class:`environment.environment.TargetEnvironment`, stepped between the
        user and the admittance); None: free space, ``F_ref`` = 0.
    record : bool
        Also return ``t`` and ``e_hand`` (lists, every step).

    Returns
    -------
    dict
        ``held_back_s`` (time with ``|g - x_E| > held_back_dist``), ``max_e_hand_m``, ``duration_s``,
        ``allowance_s`` (1 % of the run), ``infeasible`` (held back longer than the allowance); with
        ``record``, ``t`` and ``e_hand``.

    Notes
    -----
    Walking straight at the speed ``v`` the handle settles where the user's force balances the
    admittance's damping, ``K_arm e = D_m v`` (``K_m`` = 0, the goal's and the handle's velocities equal):
    ``e = D_m v / K_arm``, 6 cm at 1.2 m/s with the defaults (2 kg, 10 N s/m, 200 N/m).  In a corner the
    hand goal sweeps round the head faster (2.8-2.9 m/s for 0.27 s on ``rectangle_cw_fast``), where that
    alone is 14 cm and the mass adds to it.
    """
    from user_model.user import UserModel

    from .admittance import AdmittanceController

    u = UserModel(**user)
    u.initialize()
    kw = dict(admittance or {})
    kw.update(v_E_max=10.0, a_E_max=1000.0, F_E_max=1.0e4, e_track_max=1.0)
    kw.setdefault("x_E0_x", u.x_hand_goal_x)                   # the handle starts at the hand goal
    kw.setdefault("x_E0_y", u.x_hand_goal_y)
    a = AdmittanceController(**kw)
    a.initialize()
    env = None
    if target is not None:
        from environment.environment import TargetEnvironment

        env = TargetEnvironment(**target)
        env.initialize()
    x, y, vx, vy = a.x_E_ref_x, a.x_E_ref_y, 0.0, 0.0
    held, e_max = 0.0, 0.0
    ts, es = [], []
    n = int(round(stop_time / dt))
    for k in range(n):
        t = k * dt
        u.x_E_x, u.x_E_y, u.v_E_x, u.v_E_y = x, y, vx, vy
        u.step(t, dt)
        if env is not None:
            env.x_E_x, env.x_E_y, env.v_E_x, env.v_E_y = x, y, vx, vy
            env.step(t, dt)
            a.F_ref_x, a.F_ref_y = env.F_ref_x, env.F_ref_y
            a.e_drift_x, a.e_drift_y = env.e_drift_x, env.e_drift_y
        a.F_H_x, a.F_H_y = -u.F_U_x, -u.F_U_y
        a.x_E_x, a.x_E_y, a.v_E_x, a.v_E_y = x, y, vx, vy
        a.v_L_x = a.v_L_y = 0.0
        a.step(t, dt)
        x, y, vx, vy = a.x_E_ref_x, a.x_E_ref_y, a.v_E_ref_x, a.v_E_ref_y
        if u.held_back:
            held += dt
        if u.e_hand > e_max:
            e_max = u.e_hand
        if record:
            ts.append(t + dt)
            es.append(u.e_hand)
    dur = n * dt
    allow = HELD_BACK_FRACTION * dur
    out = dict(held_back_s=held, max_e_hand_m=e_max, duration_s=dur, allowance_s=allow,
               infeasible=held > allow + 1e-12)
    if record:
        out.update(t=ts, e_hand=es)
    return out
