"""The battery's in-memory recorder through the master's C loop (``write_rows``) and the Python loop (``write``)."""
from __future__ import annotations

import numpy as np
import pytest

from cosim.battery import run as battery
from cosim.engine import master, metrics


def _run(ssp, monkeypatch, loop: str, stop: float, h: float, seed: int):
    monkeypatch.setenv("COSIM_MASTER", "python" if loop == "python" else "")
    recs = []

    def make(m):
        recs.append(battery.MemoryRecorder(m.columns))
        return recs[-1]

    res = master.simulate(ssp, None, backend="fmu", stop_time=stop, step_size=h, make_recorder=make,
                          overrides=["Prepositioner.method=1", f"UserModel.seed={seed}"])
    return res, recs[0].data()


@pytest.mark.parametrize("walk,h,seed", [("noisy_square", 1e-3, 1), ("turn_on_spot", 1e-2, 0)])
def test_both_loops_keep_the_same_battery_rows_and_metrics(ssp_dir, monkeypatch, walk, h, seed):
    ssp = ssp_dir / f"walk_{walk}.ssp"
    stop = 1.2  # more than one block of the C loop at 1 ms (cosim.engine.cloop.BLOCK steps)
    rc, c = _run(ssp, monkeypatch, "c", stop, h, seed)
    rp, p = _run(ssp, monkeypatch, "python", stop, h, seed)
    assert (rc.loop, rp.loop) == ("c", "python")
    n = int(round(stop / h)) + 1
    assert set(c) == set(p) and len(c["time"]) == n
    assert np.array_equal(c["time"], np.arange(n) * h)       # t_k = k h, the initial row first
    for name in p:
        assert np.array_equal(c[name], p[name]), name         # the same doubles, Booleans 0/1
    assert c["UserModel.s_walked"][-1] > 0.0                  # the user did walk: the rows are not all zero
    assert metrics.compute(c) == metrics.compute(p)


def test_write_rows_keeps_the_chosen_columns_in_order():
    rec = battery.MemoryRecorder(["A.x", "Plant.x_E_x", "B.y", "Plant.user_contact"],
                                 keep=["Plant.user_contact", "Plant.x_E_x"])
    rows = np.array([[0.0, 1.0, 2.0, 3.0, 1.0], [0.5, 5.0, 6.0, 7.0, 0.0]])
    rec.write_rows(rows[:1])
    rec.write(0.5, [5.0, 6.0, 7.0, False])
    d = rec.data()
    assert d["time"].tolist() == [0.0, 0.5]
    assert d["Plant.x_E_x"].tolist() == [2.0, 6.0] and d["Plant.user_contact"].tolist() == [1.0, 0.0]
