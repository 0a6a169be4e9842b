"""Fused head (method 3): gated complementary filter, robustness to noise, outliers, dropouts."""
import math

import numpy as np

from controller.head_fusion import HeadFusion
from interface import geometry as g


def _load_walks():
    """The synthetic walks of test_prepositioner.py, loaded by path (works with or without
    an __init__.py in tests/controller)."""
    import importlib.util
    import pathlib
    path = pathlib.Path(__file__).with_name("test_prepositioner.py")
    spec = importlib.util.spec_from_file_location("_prepositioner_walks", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


_w = _load_walks()
DT, circle_walk, make, run = _w.DT, _w.circle_walk, _w.make, _w.run

R_I, R_E = g.L2 - g.L1, g.L1 + g.L2


def noisy_tracker(rows, sigma=0.02, p_out=0.05, size=1.0, seed=1, long_dropout=(10.0, 12.0)):
    """Gaussian noise, 1 m outliers in random directions, 0.3 s dropouts every 3 s and one
    long dropout."""
    rng = np.random.default_rng(seed)
    meas = []
    for (t, hx, hy, *_r) in rows:
        zx, zy = hx + rng.normal(0, sigma), hy + rng.normal(0, sigma)
        if rng.random() < p_out:
            a = rng.uniform(0, 2 * math.pi)
            zx, zy = zx + size * math.cos(a), zy + size * math.sin(a)
        valid = not ((t % 3.0) > 2.7 or long_dropout[0] < t < long_dropout[1])
        meas.append((zx, zy, valid))
    return meas


def test_fused_head_stays_close_to_true_head_with_outliers_and_dropouts():
    rows = circle_walk(R=1.5, phi0=math.pi, s_end=20.0)
    meas = noisy_tracker(rows)
    res = run(make(3, rows), rows, meas=meas)
    t = res[:, 0]
    err = np.hypot(res[:, 7] - res[:, 9], res[:, 8] - res[:, 10])
    in_long = (t > 10.0) & (t < 12.5)
    # documented bounds (docs/prepositioner.md): 3 cm while tracked, 10 cm over a 2 s dropout
    assert err[~in_long].max() < 0.03
    assert err.max() < 0.10
    assert math.sqrt(np.mean(err ** 2)) < 0.03
    r = res[res[:, 1] > 1.0][:, 2]
    assert R_I < r.min() and r.max() < R_E
    # the raw measured-head method is wrecked by the same tracker (Sec. III.D)
    res1 = run(make(1, rows), rows, meas=meas)
    err1 = np.hypot(res1[:, 7] - res1[:, 9], res1[:, 8] - res1[:, 10])
    assert err1.max() > 0.5


def test_single_outlier_is_gated_out():
    f = HeadFusion(0.0, 0.0, 0.45, 0.0, gate=0.3, tau=0.05, t_hold=0.5, t_reacq=0.3,
                   length=0.5, r_safety=0.3)
    for _ in range(100):
        f.update(0.45, 0.0, 0.0, 0.0, True, DT)
    f.update(0.45, 0.0, 1.0, 0.0, True, DT)            # 1 m outlier
    assert not f.accepted and f.error_to(0.0, 0.0) < 1e-12


def test_arm_motion_with_standing_user_tracks_measurement():
    f = HeadFusion(0.0, 0.0, 0.45, 0.0, gate=0.3, tau=0.05, t_hold=0.5, t_reacq=0.3,
                   length=0.5, r_safety=0.3)
    for i in range(1000):                                # hand swings around a fixed head
        a = 0.8 * math.sin(2 * math.pi * 0.5 * i * DT)
        f.update(0.45 * math.cos(a), 0.45 * math.sin(a), 0.0, 0.0, True, DT)
        assert f.error_to(0.0, 0.0) < 0.03


def test_reacquires_after_virtual_head_drifted():
    """A long dropout while the user walked backwards leaves the estimate > gate away; the
    consistent measurements are re-acquired after t_reacq despite 5 % outliers."""
    f = HeadFusion(0.0, 0.0, 0.45, 0.0, gate=0.3, tau=0.05, t_hold=0.5, t_reacq=0.3,
                   length=0.5, r_safety=0.3)
    rng = np.random.default_rng(2)
    true = (-0.6, 0.0)
    n_ok = None
    for i in range(1000):
        zx, zy = true[0] + rng.normal(0, 0.02), true[1] + rng.normal(0, 0.02)
        if rng.random() < 0.05:
            zx += 1.0
        f.update(0.45, 0.0, zx, zy, True, DT)
        if n_ok is None and f.error_to(*true) < 0.05:
            n_ok = i
    assert n_ok is not None and n_ok * DT < 0.3 + 0.2
    assert f.error_to(*true) < 0.02


def test_long_dropout_falls_back_to_virtual_head():
    f = HeadFusion(0.0, 0.0, 0.45, 0.0, gate=0.3, tau=0.05, t_hold=0.5, t_reacq=0.3,
                   length=0.5, r_safety=0.3)
    for i in range(2000):                                # hand walks +x, no measurement
        f.update(0.45 + 0.001 * i, 0.0, 0.0, 0.0, False, DT)
    assert f.virtual
    assert math.hypot(f.hx - f.dx, f.hy - f.dy) <= 0.5 + 1e-9
    assert f.hx < f.dx
