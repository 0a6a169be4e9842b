"""Parameter sets of the paper's scenarios (Sec. IV.B) for the user model.

These are suggestions for the system's SSV files; every value can be
overridden.  ``NOISY_TRACKING`` is meant to be merged into a scenario for the
"measured + virtual head under noisy tracking" variants.
"""
from __future__ import annotations

import math

from .signals import PathKind

#: S1: 20 m straight target path on the R = 1.5 m circle (Motion Compression),
#: hand ahead of the body; start at (2.0, 0.5) walking +x, counter-clockwise.
S1 = dict(path_kind=int(PathKind.CIRCLE), path_length=20.0, R=1.5, c_x=2.0, c_y=2.0, direction=1,
          phi0=-math.pi / 2, hand_lateral=0.0)

#: S2, outside corner: walk +x along y = 0.8, turn left, walk +y along x = 3.0,
#: hand held 0.4 m to the LEFT (the walls are on the left: the block's convex
#: corner is at about (3.0 - w, 0.8 + w) for a wall offset w < 0.4 m).
S2_OUTSIDE = dict(path_kind=int(PathKind.POLYLINE), waypoints="0.6,0.8;3.0,0.8;3.0,3.4", r_turn=0.6,
                  hand_lateral=0.4, v_walk=0.5)

#: S2, inside corner: walk +x along y = 3.2, turn right, walk -y along x = 3.2,
#: hand 0.4 m to the LEFT (walls y = 3.2 + w and x = 3.2 + w meet in a room
#: corner in front of the hand).
S2_INSIDE = dict(path_kind=int(PathKind.POLYLINE), waypoints="0.6,3.2;3.2,3.2;3.2,0.6", r_turn=0.6,
                 hand_lateral=0.4, v_walk=0.5)

# Why v_walk 0.5 m/s and r_turn 0.6 m in S2: on an arc of curvature k the hand
# goal (reach a ahead, b left) moves at v sqrt((1 - k b)^2 + (k a)^2); with
# a = 0.45, b = 0.4, r = 0.6 that is 0.82 v (outside corner) and 1.83 v
# (inside corner), so 0.5 m/s keeps the hand goal below the end-effector's
# 0.98 m/s limit (Sec. IV.A).  Feeling along a wall is slower than free walking.

#: Tracker impairments for the "noisy tracking" variants: 2 cm noise, 1 % of
#: the samples 1 m outliers, an occlusion every 10 s on average lasting 0.5 s
#: (about 4.8 % of the time), tracker at 100 Hz.
NOISY_TRACKING = dict(sigma_meas=0.02, p_outlier=0.01, outlier_size=1.0,
                      dropout_rate=0.1, dropout_duration=0.5, tracker_rate=100.0)

SCENARIOS = {"S1": S1, "S2_outside": S2_OUTSIDE, "S2_inside": S2_INSIDE}
