"""Sensor models of the plant: encoder quantisation and the handle's force sensor (Sec. IV.A)."""
from __future__ import annotations

import math
from typing import Tuple

import numpy as np


def quantize(value: float, quantum: float) -> float:
    """Round a reading to the nearest multiple of the sensor quantum.

    Parameters
    ----------
    value : float
        True value (position in m, velocity in m/s).
    quantum : float
        Sensor resolution (Sec. IV.A: 0.1 mm for PPU and end-effector); 0 or
        less returns ``value`` unchanged (ideal sensor).

    Returns
    -------
    float
        ``quantum * floor(value / quantum + 1/2)``.
    """
    if quantum <= 0.0:
        return value
    return quantum * math.floor(value / quantum + 0.5)


class ForceSensor:
    """Six-axis-style force sensor of the handle, reduced to the plane.

    It reports the force the handle exerts on the hand, ``F_H = -F_U + n`` with
    ``n`` white Gaussian noise of standard deviation ``std`` per axis
    (design.md assumption A1: eq. (1) reads ``F_ref - F_H``).

    Parameters
    ----------
    std : float
        Noise standard deviation per axis, N.
    rng : numpy.random.Generator
        Source of the noise (created from the plant's ``seed``).
    block : int
        Number of samples per axis drawn at a time (keeps the step cheap).
    """

    def __init__(self, std: float, rng: np.random.Generator, block: int = 4096):
        self.std = float(std)
        self._rng = rng
        self._block = int(block)
        self._buf: list = []
        self._i = 0

    def read(self, F_U_x: float, F_U_y: float) -> Tuple[float, float]:
        """One reading of the sensor.

        Parameters
        ----------
        F_U_x, F_U_y : float
            Force the hand applies to the handle, N, floor frame.

        Returns
        -------
        (F_H_x, F_H_y) : tuple of float
            ``-F_U + noise``, N (eq. 1's ``F_H``).
        """
        if self.std == 0.0:
            return 0.0 - F_U_x, 0.0 - F_U_y
        i = self._i
        if i >= len(self._buf):
            self._buf = (self.std * self._rng.standard_normal(2 * self._block)).tolist()
            i = 0
        self._i = i + 2
        buf = self._buf
        return buf[i] - F_U_x, buf[i + 1] - F_U_y
