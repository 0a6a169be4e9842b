"""Closed loop: user push -> admittance (eq. 1) -> 12 kg device -> Motion Compression -> wall.

Checks the sign chain of docs/design.md end to end: a user pushing a wall with F
settles at the penetration F / k_wall, on the arc that the straight target wall
maps to.
"""

import numpy as np
import pytest

from controller.admittance import AdmittanceController
from environment import TargetEnvironment


@pytest.mark.parametrize("direction", [1, -1])
def test_user_pushing_a_mapped_wall_settles_at_F_over_k(direction):
    dt, push, k_wall, d_w = 1e-3, 10.0, 2000.0, 0.3
    start = (2.0, 0.5)          # on the circle at phi0 = -pi/2
    ctrl = AdmittanceController(x_E0_x=start[0], x_E0_y=start[1])
    env = TargetEnvironment(mapping=1, direction=direction, walls=f"20,{d_w},-1,{d_w}",
                            k_wall=k_wall, x_E0_x=start[0], x_E0_y=start[1])
    p, v, centre = np.array(start), np.zeros(2), np.array([2.0, 2.0])
    rho_wall = 1.5 - direction * d_w
    for k in range(3000):
        r = p - centre
        # the user pushes toward the wall (inward for CCW, outward for CW)
        Fu = -direction * push * r / np.linalg.norm(r)
        F = np.array([ctrl.F_E_cmd_x, ctrl.F_E_cmd_y])
        ctrl.x_E_x, ctrl.x_E_y = p
        ctrl.v_E_x, ctrl.v_E_y = v
        ctrl.F_H_x, ctrl.F_H_y = -Fu                     # sensor: handle on hand
        ctrl.F_ref_x, ctrl.F_ref_y = env.F_ref_x, env.F_ref_y
        env.x_E_x, env.x_E_y = p
        env.v_E_x, env.v_E_y = v
        ctrl.do_step(k * dt, dt)
        env.do_step(k * dt, dt)
        a = (F + Fu) / 12.0
        p, v = p + v * dt + 0.5 * a * dt * dt, v + a * dt
    assert env.contact
    assert env.penetration == pytest.approx(push / k_wall, rel=1e-3)
    assert np.linalg.norm(p - centre) == pytest.approx(rho_wall - direction * push / k_wall, abs=1e-5)
