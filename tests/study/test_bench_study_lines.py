"""The study benchmark's target line: the load it saw and the ratio the runs' CPU times allow."""
from cosim.bench.study import quiet, ratio_with_a_core_each, study_targets


def _row(**kw):
    r = {"executor": "local", "runs_per_min_1_worker": 100.0, "runs_per_min_2_workers": 150.0, "ratio_2_to_1": 1.5,
         "cpus": 2, "max_load_1min": 6.0, "run_s_1_worker": 0.5, "run_s_2_workers": 0.9, "busy_2_workers": 0.95,
         "on_cpu_1_worker": 0.8, "on_cpu_2_workers": 0.45}
    r.update(kw)
    return r


def test_ratio_with_a_core_each_follows_the_cpu_times():
    # the same CPU time a run with 1 and 2 workers, workers always busy: the cores double the rate
    assert ratio_with_a_core_each(_row(run_s_1_worker=1.0, run_s_2_workers=2.0, on_cpu_1_worker=1.0,
                                       on_cpu_2_workers=0.5, busy_2_workers=1.0)) == 2.0
    # a run that costs twice the CPU beside another (shared caches, memory): no gain
    assert ratio_with_a_core_each(_row(run_s_1_worker=1.0, run_s_2_workers=2.0, on_cpu_1_worker=1.0,
                                       on_cpu_2_workers=1.0, busy_2_workers=1.0)) == 1.0
    assert ratio_with_a_core_each(_row(on_cpu_2_workers=None)) is None


def test_the_line_says_whether_the_machine_was_quiet():
    busy, calm = study_targets([_row()]), study_targets([_row(max_load_1min=1.2, ratio_2_to_1=1.9)])
    assert "a shared machine" in busy and "MISSED" in busy
    assert "a quiet machine" in calm and "met" in calm
    assert quiet(2.4, 2) and not quiet(2.6, 2)


def test_the_line_says_what_the_coordinating_process_took():
    assert "used 1.5% of a core with 2 workers" in study_targets([_row(parent_cpu_2_workers=0.015)])
    assert "coordinating process" not in study_targets([_row()])


def test_the_other_processes_decide_whether_the_machine_was_quiet():
    # the bench's own workers raise the load average; what others took is the witness when known
    own_load = study_targets([_row(max_load_1min=2.9, max_others_cores=0.03, ratio_2_to_1=1.9)])
    assert "a quiet machine" in own_load and "up to 0.03 cores busy" in own_load
    assert "a shared machine" in study_targets([_row(max_load_1min=1.0, max_others_cores=0.6)])
    assert quiet(9.0, 2, 0.05) and not quiet(0.0, 2, 0.5)


def test_other_processes_cpu_is_measured_apart_from_our_own(tmp_path):
    import subprocess
    import sys
    import time

    from cosim.bench.cpu_share import OthersCPU

    burn = "import time\nt = time.process_time()\nwhile time.process_time() - t < 0.6: pass\n"
    with OthersCPU() as own:          # a child of ours (waited for): our own CPU
        subprocess.run([sys.executable, "-c", burn], check=True)
    if own.cores is None:
        return  # no /proc here
    assert own.own_s >= 0.55
    done = tmp_path / "done"
    # a grandchild left to init (its parent exits at once): another process, not of our tree
    orphan = ("import os, sys\nif os.fork():\n    os._exit(0)\n" + burn
              + f"open({str(done)!r}, 'w').close()\n")
    with OthersCPU() as other:
        subprocess.run([sys.executable, "-c", orphan], check=True)
        while not done.exists():
            time.sleep(0.02)
    assert other.machine_s - other.own_s >= 0.5 and other.own_s < 0.4
