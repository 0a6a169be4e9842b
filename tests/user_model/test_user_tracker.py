"""Head tracker statistics: noise, outliers, dropouts, sampling, determinism."""
import math

import numpy as np
import pytest

from user_model import HeadTracker, UserModel


def run_tracker(n, dt, **kw):
    tr = HeadTracker(**dict(dict(seed=1, sigma=0.0, p_outlier=0.0, outlier_size=1.0,
                                 dropout_rate=0.0, dropout_duration=0.5, rate=0.0), **kw))
    tr.start(0.0, 0.0)
    out = np.empty((n, 3))
    raw = np.empty((n, 2))
    for i in range(n):
        t = (i + 1) * dt
        x, y = math.cos(t), math.sin(t)           # a moving head
        tr.update(t, x, y)
        out[i] = tr.x - x, tr.y - y, tr.valid
        raw[i] = tr.x, tr.y
    tr.raw = raw
    return out, tr


def test_noise_mean_std_and_outlier_rate():
    sigma, p, size, n = 0.05, 0.02, 1.0, 100000
    out, tr = run_tracker(n, 0.01, sigma=sigma, p_outlier=p, outlier_size=size)
    assert np.all(out[:, 2] == 1.0)
    err = np.hypot(out[:, 0], out[:, 1])
    is_out = err > 0.5 * size
    # outlier rate: binomial, 5 standard errors
    assert abs(is_out.mean() - p) < 5 * math.sqrt(p * (1 - p) / n)
    assert is_out.sum() == tr.n_outliers
    # outliers lie outlier_size away (plus noise), in no preferred direction
    assert np.mean(err[is_out]) == pytest.approx(size, abs=4 * sigma / math.sqrt(is_out.sum()) + 0.01)
    ux, uy = out[is_out, 0] / err[is_out], out[is_out, 1] / err[is_out]
    assert abs(ux.mean()) < 5 / math.sqrt(2 * is_out.sum()) and abs(uy.mean()) < 5 / math.sqrt(2 * is_out.sum())
    good = out[~is_out, :2]
    m = len(good)
    assert np.all(np.abs(good.mean(axis=0)) < 5 * sigma / math.sqrt(m))
    # sample std within 5 standard errors (sigma / sqrt(2 m))
    assert np.all(np.abs(good.std(axis=0, ddof=1) - sigma) < 5 * sigma / math.sqrt(2 * m))
    # coordinates uncorrelated
    assert abs(np.corrcoef(good[:, 0], good[:, 1])[0, 1]) < 5 / math.sqrt(m)


def test_dropout_fraction_matches_renewal_theory():
    rate, dur = 0.5, 0.4
    out, _ = run_tracker(200000, 0.01, dropout_rate=rate, dropout_duration=dur, sigma=0.01)
    frac = 1.0 - out[:, 2].mean()
    expect = rate * dur / (1.0 + rate * dur)            # 0.1667
    # ~830 renewal cycles: standard error ~0.007
    assert frac == pytest.approx(expect, abs=0.03)
    # during a dropout the measurement is held: it lags the moving head
    invalid = out[:, 2] == 0.0
    assert np.mean(np.hypot(out[invalid, 0], out[invalid, 1])) > 0.05
    # mean dropout duration (run lengths of invalid samples)
    edges = np.diff(np.r_[0, invalid.astype(int), 0])
    lengths = (np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1)) * 0.01
    assert lengths.mean() == pytest.approx(dur, rel=0.2)


def test_no_dropouts_or_outliers_by_default():
    out, _ = run_tracker(5000, 0.01, sigma=0.0)
    assert np.all(out[:, 2] == 1.0) and np.all(out[:, :2] == 0.0)


def test_tracker_rate_holds_between_samples():
    out, tr = run_tracker(1000, 0.001, sigma=0.01, rate=50.0)   # 1 s at 1 kHz, 50 Hz tracker
    assert tr.k == 51                                            # samples at 0, 0.02, ..., 1.0
    # the held value changes only at the 50 samples at 0.02, 0.04, ..., 1.0 s
    changes = np.flatnonzero(np.any(np.diff(tr.raw, axis=0) != 0.0, axis=1)) + 1
    assert len(changes) == 50
    assert np.allclose((changes + 1) * 0.001, np.arange(1, 51) * 0.02)


def user_trace(dt, T, **kw):
    m = UserModel(**kw)
    rows = {}
    n = int(round(T / dt))
    for i in range(n):
        m.x_E_x, m.x_E_y = m.x_hand_goal_x, m.x_hand_goal_y
        m.do_step(i * dt, dt)
        rows[round((i + 1) * dt, 9)] = (m.x_head_meas_x, m.x_head_meas_y, m.head_valid,
                                        m.x_head_x, m.F_U_x)
    return rows


NOISY = dict(sigma_meas=0.02, p_outlier=0.05, dropout_rate=0.5, dropout_duration=0.3,
             tracker_rate=100.0)


def test_same_seed_same_outputs_different_seed_different():
    a = user_trace(0.002, 6.0, seed=7, **NOISY)
    b = user_trace(0.002, 6.0, seed=7, **NOISY)
    c = user_trace(0.002, 6.0, seed=8, **NOISY)
    assert a == b
    assert [r[:2] for r in a.values()] != [r[:2] for r in c.values()]
    assert [r[3] for r in a.values()] == [r[3] for r in c.values()]   # the walk itself is not random


def test_tracker_draws_do_not_depend_on_step_size():
    fine = user_trace(0.001, 6.0, seed=3, **NOISY)
    coarse = user_trace(0.005, 6.0, seed=3, **NOISY)
    common = [t for t in coarse if abs(t * 100 - round(t * 100)) < 1e-6]
    assert len(common) > 500
    for t in common:
        f, c = fine[t], coarse[t]
        assert f[2] == c[2]
        assert f[:2] == pytest.approx(c[:2], abs=1e-12)
