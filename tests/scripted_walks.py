"""Scripted walks for tests that need a user's hand and head without the user model."""
import math

import numpy as np


def turns(head, hand_dist=0.45, rate=1.5, dt=0.01, stand=0.2):
    """Two scripted walks: the user stands facing +x (hand ``hand_dist`` ahead), then turns 180 degrees
    on the spot at ``rate`` to the left or to the right; alike until the turn starts.

    Returns
    -------
    dict
        ``"left"``, ``"right"`` -> ``dict(t, hand, head, r_body)`` (as
        :func:`cosim.battery.samples.walk_samples` gives them).
    """
    n0, n1 = int(round(stand / dt)), int(round(math.pi / rate / dt))
    out = {}
    for name, s in (("left", 1.0), ("right", -1.0)):
        ang = np.concatenate([np.zeros(n0), s * rate * dt * np.arange(1, n1 + 1), np.full(n0, s * math.pi)])
        hand = np.stack([head[0] + hand_dist * np.cos(ang), head[1] + hand_dist * np.sin(ang)], axis=1)
        out[name] = dict(t=dt * np.arange(len(ang)), hand=hand, head=np.tile(head, (len(ang), 1)), r_body=0.25)
    return out
