"""Signals of the target environment (Motion Compression mapping, virtual walls; Secs. I.A, III.A, IV.B)."""
from __future__ import annotations

import math

from interface.codes import Code
from interface.geometry import FLOOR_X, FLOOR_Y
from interface.signals import I, O, P, flatten, vec


class Mapping(Code):
    """``Target.mapping``: how the user's floor maps onto the target world."""

    IDENTITY = 0, "identity (walls on the floor, scenario S2)"
    MOTION_COMPRESSION = 1, "Motion Compression of a straight target path onto a circle of radius R (Sec. I.A, S1)"


class ForceMap(Code):
    """``Target.force_map``: the force back-transformation of Motion Compression."""

    VIRTUAL_WORK = 0, "virtual-work preserving F_u = J^-T F_t"
    ROTATION = 1, "rotation into the local tangent frame only (length scale rho/R ignored)"

X_E0 = (1.195, 2.0)          # default start of the end-effector, user frame, m
BIG = 1.0e4                  # bound of target-frame coordinates, m (the target world is unbounded)
F_BIG = 1.0e5                # bound of wall forces, N

SIGNALS = flatten(
    # -- mapping --------------------------------------------------------------
    P("mapping", "Integer", "", int(Mapping.IDENTITY), f"User-to-target mapping: {Mapping.describe()}.",
      *Mapping.bounds()),
    P("R", "Real", "m", 1.5,
      "Radius of the circular user path of Motion Compression (mapping 1), user frame; must be > 0.",
      0.0, 100.0),
    P("c_x", "Real", "m", 2.0, "Centre of the circular user path, x, user frame (mapping 1).",
      -FLOOR_X, 2 * FLOOR_X),
    P("c_y", "Real", "m", 2.0, "Centre of the circular user path, y, user frame (mapping 1).",
      -FLOOR_Y, 2 * FLOOR_Y),
    P("direction", "Integer", "", 1,
      "Walking direction on the circle for +s along the target path: +1 counter-clockwise, "
      "-1 clockwise (mapping 1).", -1, 1),
    P("phi0", "Real", "rad", -math.pi / 2,
      "Polar angle about the centre where the target path's start (s = 0) lies on the circle "
      "(mapping 1); the default puts it at the bottom, walking +x for direction +1.",
      -2 * math.pi, 2 * math.pi),
    P("target_x0", "Real", "m", 0.0, "Start point of the straight target path, X, target frame.",
      -BIG, BIG),
    P("target_y0", "Real", "m", 0.0, "Start point of the straight target path, Y, target frame.",
      -BIG, BIG),
    P("target_heading", "Real", "rad", 0.0,
      "Direction of the straight target path in the target frame (0 = +X).",
      -2 * math.pi, 2 * math.pi),
    P("force_map", "Integer", "", int(ForceMap.VIRTUAL_WORK),
      f"Force back-transformation (mapping 1): {ForceMap.describe()}.", *ForceMap.bounds()),
    P("rho_min", "Real", "m", 0.05,
      "Smallest distance from the circle centre used in the mapping's length scale rho/R "
      "(bounds the force map near the centre; mapping 1).", 1e-3, 10.0),
    # -- walls ----------------------------------------------------------------
    P("walls", "String", "", "",
      "Virtual walls as target-frame segments 'x1,y1,x2,y2;...' in m; each pushes toward the left "
      "of its direction x1->x2 (empty = no walls)."),
    P("k_wall", "Real", "N/m", 2000.0, "Stiffness of the virtual walls' spring-damper contact.",
      0.0, 1e6),
    P("d_wall", "Real", "N.s/m", 20.0, "Damping of the virtual walls' contact (one-sided, never pulls).",
      0.0, 1e4),
    P("wall_depth", "Real", "m", 0.2,
      "Thickness of a wall: deeper penetration is not felt (a wall can be passed from behind).",
      1e-4, 10.0),
    P("tau_proxy", "Real", "s", 0.0,
      "Time constant of the first-order proxy lag in the target frame (0 = the proxy is the "
      "mapped end-effector and e_drift = 0; Sec. III.A drift).", 0.0, 10.0),
    vec(P, "x_E0", "m", X_E0,
        "End-effector position at t = 0 in the user frame, used for the outputs at t = 0 and the "
        "initial branch of the inverse mapping", -FLOOR_X, 2 * FLOOR_X),
    # -- inputs ---------------------------------------------------------------
    vec(I, "x_E", "m", X_E0, "Measured end-effector position, user frame (from the plant)",
        -FLOOR_X, 2 * FLOOR_X),
    vec(I, "v_E", "m/s", (0.0, 0.0), "Measured end-effector velocity, user frame (from the plant)",
        -10.0, 10.0),
    # -- outputs --------------------------------------------------------------
    vec(O, "F_ref", "N", (0.0, 0.0),
        "Target-environment contact force on the proxy mapped back to the user frame, F_ref of eq. (1)",
        -F_BIG, F_BIG),
    vec(O, "x_proxy", "m", X_E0, "Proxy (mapped end-effector) position in the target frame",
        -BIG, BIG),
    O("contact", "Boolean", "", False, "True while the proxy penetrates at least one virtual wall."),
    vec(O, "e_drift", "m", (0.0, 0.0),
        "Position drift, proxy mapped back to the user frame minus the end-effector, user frame "
        "(feedforward of Sec. III.A; 0 when tau_proxy = 0)", -BIG, BIG),
    O("s_proxy", "Real", "m", 0.0,
      "Proxy's distance along the straight target path from its start (target frame).", -BIG, BIG),
    O("d_proxy", "Real", "m", 0.0,
      "Proxy's lateral offset to the left of the straight target path (target frame).", -BIG, BIG),
    O("penetration", "Real", "m", 0.0, "Largest wall penetration of the proxy (0 when free).",
      0.0, 10.0),
)
