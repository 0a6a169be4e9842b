"""Encoder quantisation and the handle's force sensor (Sec. IV.A, design.md A1)."""
import math

import numpy as np
import pytest

from plant.sensors import ForceSensor, quantize


def test_quantize_rounds_to_the_nearest_count():
    q = 1e-4
    for x in np.random.default_rng(3).uniform(-5, 5, 1000):
        y = quantize(float(x), q)
        assert abs(y - x) <= q / 2 + 1e-15
        assert abs(y / q - round(y / q)) < 1e-6
    assert quantize(1.23456789, 0.0) == 1.23456789


def test_force_sensor_reports_minus_the_push_without_noise():
    s = ForceSensor(0.0, np.random.default_rng(0))
    assert s.read(3.0, -4.0) == (-3.0, 4.0)


def test_force_sensor_noise_statistics():
    std, n = 0.5, 20000
    s = ForceSensor(std, np.random.default_rng(7), block=1000)   # crosses block boundaries
    vals = np.array([s.read(2.0, 1.0) for _ in range(n)])
    mean = vals.mean(axis=0)
    assert abs(mean[0] + 2.0) < 3 * std / math.sqrt(n)
    assert abs(mean[1] + 1.0) < 3 * std / math.sqrt(n)
    assert vals.std(axis=0) == pytest.approx([std, std], rel=0.05)
    assert abs(np.corrcoef(vals[:, 0], vals[:, 1])[0, 1]) < 0.05
