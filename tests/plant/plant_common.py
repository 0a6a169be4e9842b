"""Input profiles shared by the plant tests."""
from __future__ import annotations

import math


def smooth_inputs(q, t: float) -> None:
    """Smooth, zero-mean-velocity force profiles at time ``t`` (no stop is hit), set on plant ``q``."""
    q.F_E_cmd_x = 10.0 * math.cos(math.pi * t)
    q.F_E_cmd_y = -8.0 * math.cos(0.8 * math.pi * t)
    q.F_L_cmd_x = 60.0 * math.cos(0.6 * math.pi * t)
    q.F_L_cmd_y = -50.0 * math.cos(math.pi * t)
    q.F_U_x = 3.0 * math.cos(1.2 * math.pi * t)
