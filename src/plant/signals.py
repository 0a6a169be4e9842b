"""The plant's signal table: every parameter, input and output of :class:`plant.Plant`.

Frame: the user environment (4 x 4 m floor, origin at one corner), SI units.
Sign of the hand force (design.md, assumption A1): the input ``F_U`` is the force
the hand applies to the handle, the output ``F_H`` the force the handle exerts on
the hand, ``F_H = -F_U + noise``.
"""
from interface import geometry as g
from interface.signals import I, O, P, flatten, vec

_FX, _FY = g.FLOOR_X, g.FLOOR_Y
_R0 = g.R_OPT_PAPER                      # default start radius (paper's r_opt)
_XL0 = (2.0, 2.0)                        # PPU start: floor centre
_XE0 = (_XL0[0] - _R0, _XL0[1])          # EE start: r_opt towards -x
_HEAD0 = (0.7, 2.0)                      # head start: behind the EE start, facing +x

PARAMETERS = flatten(
    # -- manipulator (Sec. IV.A) -------------------------------------------
    P("l1", "Real", "m", g.L1,
      "Inner link length of the coaxial parallel SCARA (Sec. IV.A); must be shorter than l2.",
      0.01, 2.0),
    P("l2", "Real", "m", g.L2,
      "Outer link length of the coaxial parallel SCARA (Sec. IV.A); workspace r in [l2-l1, l1+l2].",
      0.01, 3.0),
    P("m_E", "Real", "kg", g.M_E,
      "Moving mass of the manipulator lumped at the end-effector (Sec. IV.A: about 12 kg).",
      0.0, 1000.0),
    P("c_E", "Real", "N.s/m", 0.0,
      "Viscous friction of the end-effector relative to the floor frame (0: ideal, friction "
      "compensated by the device controller).", 0.0, 1.0e4),
    P("F_E_max", "Real", "N", g.F_E_MAX,
      "Limit of the norm of the manipulator actuator force (Sec. IV.A: 150 N); F_E_cmd is clipped to it.",
      0.0, 1.0e5),
    # -- manipulator as a linkage (Sec. IV.A; docs/plant.md "Linkage") --------
    P("arm_model", "Integer", "", 1,
      "Manipulator model: 0 = lumped (m_E on a slide-joint annulus), 1 = linkage (the coaxial five-bar "
      "as five pymunk bodies, J^T torque mapping, per-motor limits).", 0, 1),
    P("m_link1", "Real", "kg", 1.5,
      "Linkage: mass of each proximal (inner) link, a uniform rod of length l1.", 0.0, 100.0),
    P("m_link2", "Real", "kg", 3.5,
      "Linkage: mass of each distal (outer) link, a uniform rod of length l2.", 0.0, 100.0),
    P("m_handle", "Real", "kg", 2.0,
      "Linkage: mass of the handle with the force sensor at the distal pivot (2 m_link1 + 2 m_link2 "
      "+ m_handle = the paper's 12 kg of moving parts).", 0.0, 100.0),
    P("J_motor", "Real", "kg.m2", 0.123,
      "Linkage: drive inertia reflected to each proximal joint (rotor through the circular guide); "
      "sized so that the Cartesian inertia at r_opt = 0.805 m is at most 150 N / 12.5 m/s^2 = 12 kg.",
      0.0, 100.0),
    P("tau_max", "Real", "N.m", 64.5,
      "Linkage: torque limit of each motor; 150 N in the weakest direction at r_opt = 0.805 m "
      "(tau = J^T F_E_cmd is clipped per motor).", 0.0, 1.0e4),
    P("omega_max", "Real", "rad/s", 3.49,
      "Linkage: speed limit of each motor (its torque range shrinks to 0 over the last 20 %, and it "
      "brakes above); 0.98 m/s in the weakest direction at r_opt = 0.805 m.", 0.0, 1.0e3),
    P("force_bandwidth", "Real", "Hz", 0.0,
      "Linkage: corner frequency of a first-order lag of each motor torque (Sec. IV.A: about 8 Hz); "
      "0 = no lag.", 0.0, 1.0e4),
    P("stop_margin", "Real", "m", 1.0e-3,
      "Linkage: the stretched and folded stops sit this far inside r_e and r_i (in radius), away from "
      "the singular configurations.", 1.0e-4, 0.05),
    P("linkage_iterations", "Integer", "", 20,
      "Linkage: pymunk solver iterations per sub-step (the closed chain needs more than the lumped model).",
      1, 500),
    P("chain_correction", "Real", "1", 0.02,
      "Linkage: fraction of a pivot error of the closed chain removed per sub-step (larger values "
      "inject energy near the stretched stop).", 0.0, 0.5),
    # -- PPU gantry (Secs. II, IV.A-B) ---------------------------------------
    P("m_Lx", "Real", "kg", 120.0,
      "Mass moved by the PPU x axis (bridge + carriage + manipulator base); must exceed m_Ly.",
      0.0, 1.0e5),
    P("m_Ly", "Real", "kg", 60.0,
      "Mass moved by the PPU y axis (carriage + manipulator base).", 0.0, 1.0e5),
    P("c_Lx", "Real", "N.s/m", 200.0,
      "Viscous friction of the PPU x axis.", 0.0, 1.0e6),
    P("c_Ly", "Real", "N.s/m", 100.0,
      "Viscous friction of the PPU y axis.", 0.0, 1.0e6),
    P("F_L_max_x", "Real", "N", 1000.0,
      "Actuator force limit of the PPU x axis; F_L_cmd_x is clipped to +-F_L_max_x.", 0.0, 1.0e6),
    P("F_L_max_y", "Real", "N", 1000.0,
      "Actuator force limit of the PPU y axis; F_L_cmd_y is clipped to +-F_L_max_y.", 0.0, 1.0e6),
    P("x_L_min", "Real", "m", g.BOX_X_MIN,
      "Lower x end stop of the PPU box in the floor frame (Sec. IV.B: 2.5 x 3.5 m box).", 0.0, _FX),
    P("x_L_max", "Real", "m", g.BOX_X_MAX,
      "Upper x end stop of the PPU box in the floor frame (Sec. IV.B).", 0.0, _FX),
    P("y_L_min", "Real", "m", g.BOX_Y_MIN,
      "Lower y end stop of the PPU box in the floor frame (Sec. IV.B).", 0.0, _FY),
    P("y_L_max", "Real", "m", g.BOX_Y_MAX,
      "Upper y end stop of the PPU box in the floor frame (Sec. IV.B).", 0.0, _FY),
    # -- initial state -------------------------------------------------------
    vec(P, "x_L0", "m", _XL0,
        "Initial PPU position in the floor frame; must lie inside the PPU box", 0.0, max(_FX, _FY)),
    vec(P, "x_E0", "m", _XE0,
        "Initial end-effector position in the floor frame; r = |x_E0 - x_L0| must lie in [l2-l1, l1+l2]",
        -3.0, max(_FX, _FY) + 3.0),
    # -- sensors (Sec. IV.A) -------------------------------------------------
    P("encoder_resolution", "Real", "m", 1.0e-4,
      "Quantum of the position encoders of PPU and end-effector (Sec. IV.A: 0.1 mm); 0 = ideal.",
      0.0, 0.01),
    P("velocity_resolution", "Real", "m/s", 1.0e-3,
      "Quantum of the velocity outputs (the true velocity is rounded to it); 0 = ideal.",
      0.0, 0.1),
    P("force_noise_std", "Real", "N", 0.1,
      "Standard deviation of the white Gaussian noise of each force-sensor axis.", 0.0, 100.0),
    P("seed", "Integer", "", 0,
      "Seed of numpy.random.default_rng for the force-sensor noise.", 0, 2**31 - 1),
    # -- user's body for the clearance sensor --------------------------------
    P("r_body", "Real", "m", 0.25,
      "Radius of the circle modelling the user's body (top view), centred at x_head.", 0.0, 1.0),
    P("r_ppu_body", "Real", "m", 0.15,
      "Radius of the circle modelling the PPU carriage and manipulator base (top view).", 0.0, 1.0),
    P("r_link", "Real", "m", 0.02,
      "Half width of the manipulator links (segments PPU-elbow-EE) for the clearance.", 0.0, 0.2),
    vec(P, "x_head0", "m", _HEAD0,
        "Head (body centre) position at the start, floor frame: the input x_head until the master first sets "
        "it, so that the clearance outputs at t = 0 see the user where the walk starts (derived from the walk, "
        "as x_E0 and x_L0 are).", -10.0, 14.0),
    # -- flags -----------------------------------------------------------------
    P("stop_tol", "Real", "m", 1.0e-3,
      "Distance of r from r_i or r_e below which at_inner_stop / at_outer_stop is set.", 0.0, 0.1),
    P("limit_tol", "Real", "m", 5.0e-4,
      "Distance of the PPU from a box end stop below which ppu_at_limit is set.", 0.0, 0.1),
    # -- solver ----------------------------------------------------------------
    P("dt_sub_max", "Real", "s", 1.0e-3,
      "Largest pymunk sub-step; each communication step is split into ceil(dt/dt_sub_max) equal sub-steps.",
      1.0e-5, 0.01),
    P("solver_iterations", "Integer", "", 10,
      "Iterations of the pymunk constraint solver per sub-step.", 1, 200),
    P("stop_correction", "Real", "1", 0.1,
      "Fraction of an end-stop penetration removed per sub-step by the pymunk constraint bias.",
      0.0, 0.9),
)

INPUTS = flatten(
    vec(I, "F_L_cmd", "N", (0.0, 0.0),
        "PPU actuator force command per axis in the floor frame, clipped to +-F_L_max", -1.0e5, 1.0e5),
    vec(I, "F_E_cmd", "N", (0.0, 0.0),
        "Manipulator actuator force command on the end-effector in the floor frame (eq. 1 controller), "
        "norm clipped to F_E_max, reaction applied to the PPU", -1.0e5, 1.0e5),
    vec(I, "F_U", "N", (0.0, 0.0),
        "Force the user's hand applies to the handle in the floor frame (F_H = -F_U, assumption A1)",
        -1.0e5, 1.0e5),
    vec(I, "x_head", "m", _HEAD0,
        "True position of the user's head (body centre) in the floor frame, for the clearance",
        -10.0, 14.0),
)

OUTPUTS = flatten(
    vec(O, "x_L", "m", _XL0, "PPU position as the encoders report it, floor frame", -1.0, 5.0),
    vec(O, "v_L", "m/s", (0.0, 0.0), "PPU velocity (quantised), floor frame", -100.0, 100.0),
    vec(O, "x_E", "m", _XE0,
        "End-effector position as the encoders report it, floor frame (eq. 2: x_E = x_L + x_S)",
        -5.0, 9.0),
    vec(O, "v_E", "m/s", (0.0, 0.0), "End-effector velocity (quantised), floor frame", -100.0, 100.0),
    vec(O, "F_H", "N", (0.0, 0.0),
        "Force the handle exerts on the hand as the force sensor reports it, -F_U + noise (eq. 1)",
        -1.0e5, 1.0e5),
    vec(O, "F_E_act", "N", (0.0, 0.0),
        "Manipulator actuator force actually applied to the end-effector after clipping, floor frame",
        -1.0e5, 1.0e5),
    vec(O, "F_L_act", "N", (0.0, 0.0),
        "PPU actuator force actually applied after clipping, floor frame", -1.0e6, 1.0e6),
    O("r", "Real", "m", _R0,
      "Radial distance |x_E - x_L| from the quantised positions (Sec. III.B; workspace [r_i, r_e]).",
      0.0, 10.0),
    O("w_rel", "Real", "1", 0.0,
      "Yoshikawa manipulability |det J| at the current r divided by its maximum at r_opt_computed "
      "(Sec. III.B, eq. 4); 1 at the optimum, 0 at r_i and r_e.", 0.0, 1.0),
    O("r_opt_computed", "Real", "m", 0.8193,
      "Radius maximising Yoshikawa's manipulability for l1, l2 (eq. 4; constant, set at initialisation).",
      0.0, 5.0),
    O("theta_1", "Real", "rad", 0.0,
      "Angle of proximal link 1 in the floor frame (joint encoder; theta_1 > theta_2; lumped model: "
      "inverse kinematics of the true x_E - x_L).", -1.0e4, 1.0e4),
    O("theta_2", "Real", "rad", 0.0,
      "Angle of proximal link 2 in the floor frame (see theta_1).", -1.0e4, 1.0e4),
    O("tau_1", "Real", "N.m", 0.0,
      "Torque of motor 1 applied during the last sub-step (lumped model: J^T F_E_act).", -1.0e5, 1.0e5),
    O("tau_2", "Real", "N.m", 0.0,
      "Torque of motor 2 applied during the last sub-step (lumped model: J^T F_E_act).", -1.0e5, 1.0e5),
    O("M_arm_xx", "Real", "kg", 12.0,
      "Cartesian inertia of the arm at the handle, J^-T M(q) J^-1, xx element, floor frame "
      "(lumped model: m_E).", 0.0, 1.0e9),
    O("M_arm_xy", "Real", "kg", 0.0,
      "Cartesian inertia of the arm at the handle, xy element (lumped model: 0).", -1.0e9, 1.0e9),
    O("M_arm_yy", "Real", "kg", 12.0,
      "Cartesian inertia of the arm at the handle, yy element (lumped model: m_E).", 0.0, 1.0e9),
    O("F_E_weak", "Real", "N", 150.0,
      "Largest handle force the motors can render in every direction at the current configuration, "
      "2 tau_max / sqrt(r^2 + r'^2) (lumped model: F_E_max).", 0.0, 1.0e9),
    O("w", "Real", "m2", 0.0,
      "Yoshikawa manipulability |det J| from the joint angles (eq. 4; lumped model: from the true r).",
      0.0, 10.0),
    O("at_inner_stop", "Boolean", "", False,
      "True when r is within stop_tol of the inner workspace radius r_i = l2 - l1."),
    O("at_outer_stop", "Boolean", "", False,
      "True when r is within stop_tol of the outer workspace radius r_e = l1 + l2."),
    O("ppu_at_limit", "Boolean", "", False,
      "True when the PPU is within limit_tol of one of its four box end stops (Sec. IV.B)."),
    O("clearance_ppu", "Real", "m", 1.0,
      "Distance between the user's body circle and the PPU carriage circle (negative: overlap).",
      -10.0, 20.0),
    O("clearance_links", "Real", "m", 1.0,
      "Distance between the user's body circle and the manipulator links (negative: overlap).",
      -10.0, 20.0),
    O("clearance_user", "Real", "m", 1.0,
      "Smallest distance between the user's body circle and the PPU or the manipulator links.",
      -10.0, 20.0),
    O("user_contact", "Boolean", "", False,
      "True when clearance_user <= 0, i.e. the user's body touches the PPU or a link."),
)

#: The plant's complete signal table.
SIGNALS = flatten(PARAMETERS, INPUTS, OUTPUTS)
