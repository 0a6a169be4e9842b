"""A writer process started before its arguments are known writes the same bytes as one started with them."""
from __future__ import annotations

import numpy as np
import pytest

from cosim.engine import parquet_record, record, writer_process
from cosim.engine.master import simulate


def _rows(n=1200, cols=4):
    k = np.arange(n)
    return np.column_stack([k * 1e-3] + [np.sin(k * (j + 1) * 1e-2) / 3.0 for j in range(cols - 1)]
                           + [(k % 3 == 0).astype(float)])


def _write(cls, path, early: bool):
    ctx = writer_process.started_early(cls.__module__) if early else writer_process.started_early(None)
    with ctx:
        spare = getattr(writer_process._early, "spare", None)
        rec = cls(path, ["a", "b", "c", "flag"], ["m", "", "rad", ""], boolean_columns=[3])
        assert rec._proc is not None and (spare is not None) == early
        if early:
            assert rec._proc.proc is spare[1]   # it took the writer started early
    rec.write_rows(_rows())
    rec.close()
    return path.read_bytes()


@pytest.mark.parametrize("cls", [parquet_record.ParquetRecorder, record.CSVRecorder])
def test_an_early_writer_writes_the_same_bytes(tmp_path, cls):
    late = _write(cls, tmp_path / "late.out", early=False)
    early = _write(cls, tmp_path / "early.out", early=True)
    assert len(late) > 1000 and early == late


def test_an_early_writer_not_taken_is_ended_and_writes_nothing(tmp_path):
    with writer_process.started_early(parquet_record.__name__):
        proc = writer_process._early.spare[1]
    assert proc.returncode is not None and writer_process._early.spare is None
    assert list(tmp_path.iterdir()) == []


def test_a_run_refused_before_recording_leaves_no_writer(ssp_dir, tmp_path):
    from cosim.errors import CosimError

    with pytest.raises(CosimError, match="no component"):
        simulate(ssp_dir / "s1_rope.ssp", tmp_path / "r.parquet", fmt="parquet", stop_time=0.01,
                 overrides=["Nobody.x=1"], workdir=tmp_path)
    assert getattr(writer_process._early, "spare", None) is None
    assert not (tmp_path / "r.parquet").exists()


def test_arguments_pass_through_unless_asked_to_read_stdin():
    assert writer_process.arguments(["a", "1"]) == ["a", "1"]
