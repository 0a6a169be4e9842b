"""Interrupted studies resume without repeating or losing a run."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections import Counter

import pytest

from cosim.errors import CosimError
from cosim.study.journal import read_journal
from cosim.study.run import run_study

from study_common import strip_wall


def _journal_ids(path):
    return Counter(r["run_id"] for r in read_journal(path))


def test_killed_study_resumes_and_loses_no_run(small_study, small_reference, tmp_path):
    out = tmp_path / "out"
    journal = out / "journal.jsonl"
    proc = subprocess.Popen([sys.executable, "-m", "cosim.study", "run", str(small_study), "--out", str(out),
                             "--workers", "1", "--no-progress"], start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 120
        while len(read_journal(journal)) < 3:
            assert proc.poll() is None, proc.stderr.read().decode()
            assert time.monotonic() < deadline, "the study never recorded a run"
            time.sleep(0.02)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)   # the study and its worker process, mid-study
        proc.wait()
    before = _journal_ids(journal)
    assert 3 <= sum(before.values()) < 12 and max(before.values()) == 1
    with open(journal, "a") as f:                # a record torn by the kill
        f.write('{"run_id": "0123456789abcdef", "status": "o')
    res = run_study(small_study, out, workers=2, progress=False, plots=False)
    after = _journal_ids(journal)
    assert res.skipped == sum(before.values()) and res.executed == 12 - res.skipped
    assert set(after) == {r["run_id"] for r in small_reference.rows}    # none lost
    assert max(after.values()) == 1                                     # none repeated
    assert strip_wall(res.rows) == strip_wall(small_reference.rows)
    again = run_study(small_study, out, workers=2, progress=False, plots=False)
    assert again.executed == 0 and again.skipped == 12


def test_a_study_run_in_parts_equals_the_whole(small_study, small_reference, tmp_path):
    first = run_study(small_study, tmp_path, workers=0, limit=5, progress=False, plots=False)
    assert first.executed == 5 and len(first.rows) == 5
    rest = run_study(small_study, tmp_path, workers=2, progress=False, plots=False)
    assert rest.skipped == 5 and rest.executed == 7
    assert max(_journal_ids(tmp_path / "journal.jsonl").values()) == 1
    assert strip_wall(rest.rows) == strip_wall(small_reference.rows)


def test_a_journal_of_another_configuration_is_not_mixed_in(small_study, tmp_path):
    run_study(small_study, tmp_path, workers=0, limit=1, progress=False, plots=False)
    changed = tmp_path / "changed.toml"
    changed.write_text(small_study.read_text().replace("stop_time = 1.0", "stop_time = 0.5"))
    with pytest.raises(CosimError, match="different study configuration"):
        run_study(changed, tmp_path, workers=0, limit=1, progress=False)
    res = run_study(changed, tmp_path, workers=0, limit=1, restart=True, progress=False, plots=False)
    assert res.executed == 1 and (tmp_path / "journal.jsonl.1").is_file()
