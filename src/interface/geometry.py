"""Geometry of the paper's set-up (Sec. IV.A-B), shared by every component's defaults.

Frames: the user environment is a 4 x 4 m floor, origin at one corner, x and y
along the walls.  The PPU (gantry carriage) is limited to a 2.5 x 3.5 m box
centred on the floor (assumption: the paper does not say where the box lies).
"""
FLOOR_X = 4.0           #: floor size along x, m (Sec. IV.B)
FLOOR_Y = 4.0           #: floor size along y, m (Sec. IV.B)
BOX_X_MIN = 0.75        #: PPU box, m: 2.5 m along x, centred
BOX_X_MAX = 3.25
BOX_Y_MIN = 0.25        #: PPU box, m: 3.5 m along y, centred
BOX_Y_MAX = 3.75
L1 = 0.285              #: inner link length, m (Sec. IV.A)
L2 = 0.708              #: outer link length, m (Sec. IV.A)
R_I = L2 - L1           #: inner workspace radius 0.423 m (the paper prints l1 - l2: sign slip)
R_E = L1 + L2           #: outer workspace radius 0.993 m
R_OPT_PAPER = 0.805     #: the paper's r_opt, m (Sec. IV.B)
F_E_MAX = 150.0         #: end-effector force limit, N
V_E_MAX = 0.98          #: end-effector speed limit, m/s
A_E_MAX = 12.5          #: end-effector acceleration limit, m/s^2
M_E = 12.0              #: moving mass of the manipulator, kg
