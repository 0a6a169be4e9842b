"""Signals of the admittance controller of the haptic manipulator (Sec. III.A, eq. 1)."""
from __future__ import annotations

from interface.geometry import A_E_MAX, F_E_MAX, FLOOR_X, M_E, V_E_MAX
from interface.signals import I, O, P, flatten, vec

X_E0 = (1.195, 2.0)      # default start of the end-effector, user frame, m
X_LO, X_HI = -FLOOR_X, 2 * FLOOR_X   # generous bounds of user-frame positions, m
F_IN = 1.0e5             # bound of input forces, N

SIGNALS = flatten(
    # -- admittance model, eq. (1) ---------------------------------------------
    P("M_m", "Real", "kg", 2.0,
      "Virtual mass M_m of the admittance model eq. (1), isotropic (the mass the user feels).",
      1e-2, 1e3),
    P("D_m", "Real", "N.s/m", 10.0,
      "Virtual viscous damping D_m of eq. (1), isotropic (10 N push -> 1 m/s with the defaults).",
      0.0, 1e4),
    P("K_m", "Real", "N/m", 0.0,
      "Virtual stiffness K_m of eq. (1) about the anchor x_anchor, isotropic (0 = free space).",
      0.0, 1e5),
    P("anchor_at_start", "Boolean", "", True,
      "True: the spring K_m of eq. (1) is anchored at the start position x_E0; false: at x_anchor."),
    vec(P, "x_anchor", "m", X_E0,
        "Anchor of the admittance spring K_m when anchor_at_start is false, user frame", X_LO, X_HI),
    vec(P, "x_E0", "m", X_E0,
        "Initial end-effector reference x_E_ref(0) = start position of the end-effector, user frame",
        X_LO, X_HI),
    P("dt_nominal", "Real", "s", 1e-3,
      "Nominal step size: the exact discretisation of eq. (1) is precomputed for it and the position "
      "loop's discrete stability is checked at it (other step sizes are discretised on first use).",
      1e-5, 0.1),
    # -- limits ---------------------------------------------------------------
    P("v_E_max", "Real", "m/s", V_E_MAX,
      "Speed limit of the end-effector reference relative to the frame of limit_frame (Sec. IV.A: 0.98 m/s, "
      "the arm's); saturates the admittance state.",
      1e-3, 10.0),
    P("a_E_max", "Real", "m/s2", A_E_MAX,
      "Acceleration limit of the end-effector reference relative to the frame of limit_frame (Sec. IV.A: "
      "12.5 m/s^2, the arm's); saturates the admittance state.", 1e-2, 1e3),
    P("limit_frame", "Integer", "", 1,
      "Frame of the speed and acceleration limits: 1 = the arm's own motion relative to its base, "
      "x_S = x_E - x_L and its derivatives (Sec. IV.A lists them as the manipulator's capabilities; the "
      "PPU velocity v_L is an input); 0 = the handle's motion over the floor (assumption AD8).", 0, 1),
    P("tau_a_L", "Real", "s", 0.05,
      "Time constant of the first-order low-pass that estimates the PPU's acceleration from the change of "
      "the measured (quantised) v_L, for the acceleration limit in the arm's frame.", 1e-4, 10.0),
    P("e_track_max", "Real", "m", 0.05,
      "Anti-windup: largest distance kept between x_E_ref and the (predicted) end-effector position.",
      1e-4, 1.0),
    # -- position controller ------------------------------------------------------
    P("m_E", "Real", "kg", M_E,
      "Moving mass of the manipulator used by the computed-torque position controller (Sec. IV.A).",
      0.1, 1e3),
    P("Kp_E", "Real", "N/m", 10800.0,
      "Stiffness gain of the end-effector position controller (= m_E * omega^2, omega = 30 rad/s).",
      0.0, 1e7),
    P("Kd_E", "Real", "N.s/m", 720.0,
      "Damping gain of the end-effector position controller (= m_E * 2 zeta omega, zeta = 1).",
      0.0, 1e5),
    P("F_E_max", "Real", "N", F_E_MAX,
      "Limit of the magnitude of the end-effector force command (Sec. IV.A: 150 N).", 1e-2, 1e4),
    P("compensate_F_H", "Boolean", "", True,
      "True: the command adds F_H, cancelling the user's push -F_H that the plant applies to the "
      "end-effector, so the user feels the admittance, not the 12 kg device (Sec. III.A)."),
    P("k_drift", "Real", "1/s", 0.0,
      "Gain of the position-drift feedforward (Sec. III.A): the reference moves toward the proxy "
      "with velocity k_drift * e_drift (0 = off).", 0.0, 1e3),
    # -- inputs ---------------------------------------------------------------
    vec(I, "F_H", "N", (0.0, 0.0),
        "Measured hand force = force of the handle on the hand = minus the user's push, user frame "
        "(F_H of eq. 1, assumption A1)", -F_IN, F_IN),
    vec(I, "F_ref", "N", (0.0, 0.0),
        "Target-environment force mapped to the user frame (F_ref of eq. 1)", -F_IN, F_IN),
    vec(I, "x_E", "m", X_E0, "Measured end-effector position, user frame", X_LO, X_HI),
    vec(I, "v_E", "m/s", (0.0, 0.0), "Measured end-effector velocity, user frame", -10.0, 10.0),
    vec(I, "v_L", "m/s", (0.0, 0.0),
        "Measured PPU velocity (the arm's base), user frame: the limits act on v_E_ref - v_L (limit_frame 1)",
        -10.0, 10.0),
    I("M_arm_xx", "Real", "kg", M_E,
      "Cartesian inertia Lambda(q) of the arm at the handle, xx (the plant's, from the measured joint angles); "
      "the computed-torque loop scales its m_E-tuned force by Lambda / m_E (assumption AD10); 0 (not yet "
      "measured: a master's first step without an exchange) leaves only the F_H compensation", 0.0, 1e9),
    I("M_arm_xy", "Real", "kg", 0.0, "Cartesian inertia Lambda(q) of the arm at the handle, xy", -1e9, 1e9),
    I("M_arm_yy", "Real", "kg", M_E, "Cartesian inertia Lambda(q) of the arm at the handle, yy", 0.0, 1e9),
    vec(I, "e_drift", "m", (0.0, 0.0),
        "Position drift proxy minus end-effector, mapped to the user frame (Sec. III.A feedforward)",
        -1e4, 1e4),
    # -- outputs --------------------------------------------------------------
    vec(O, "x_E_ref", "m", X_E0, "End-effector reference position from the admittance eq. (1), user frame",
        X_LO, X_HI),
    vec(O, "v_E_ref", "m/s", (0.0, 0.0),
        "End-effector reference velocity (admittance plus drift feedforward), user frame", -10.0, 10.0),
    vec(O, "a_E_ref", "m/s2", (0.0, 0.0),
        "End-effector reference acceleration used as feedforward, user frame", -1e3, 1e3),
    vec(O, "F_E_cmd", "N", (0.0, 0.0),
        "End-effector force command of the computed-torque position controller, user frame, "
        "|F_E_cmd| <= F_E_max", -1e4, 1e4),
    O("ref_limited", "Boolean", "", False,
      "True when the speed, acceleration or tracking-error limit shaped x_E_ref in the last step."),
    O("F_E_saturated", "Boolean", "", False, "True when F_E_cmd was clipped to F_E_max in the last step."),
)
