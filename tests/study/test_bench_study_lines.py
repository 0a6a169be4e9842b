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
