"""The bench's per-component rows: every component of S1 and S2, its step and its hottest functions
(no timing is asserted)."""
from __future__ import annotations

from cosim.bench.components import component_rows
from cosim.model.catalog import INSTANCES


def test_every_component_is_timed_and_profiled(ssp_dir):
    rows = component_rows(ssp_dir, 0.1, 1)
    for scenario in ("s1_rope", "s2_virtual"):
        got = {r["component"]: r for r in rows if r["scenario"] == scenario}
        assert set(got) == set(INSTANCES)
        for r in got.values():
            assert r["step_us"] > 0
            assert r["hottest (cProfile self us a step)"]   # at least one function of its own
    # the functions are charged to the component whose package they are in
    pymunk = ("body.", "space.", "vec2d.", "constraints.", "shapes.", "arbiter.", "bb.", "_")
    own = {"Plant": ("plant.", "linkage.", "mechanics.", "sensors.", "kinematics.", "capability.",
                     "pymunk_state.", *pymunk),
           "Admittance": ("admittance.",), "Target": ("environment.", "motion_compression.", "walls."),
           "UserModel": ("user.", "hand.", "tracker.", "speed_profile.", "paths.", "scenarios.", "replay.")}
    for r in rows:
        for entry in r["hottest (cProfile self us a step)"].split("; "):
            if r["component"] in own:
                assert entry.startswith(own[r["component"]]), (r["component"], entry)


def test_the_replays_are_the_loops_steps(ssp_dir):
    # the interleaving rows compare like with like only if replaying the recorded inputs into fresh
    # components reproduces the closed loop's outputs exactly (no hidden input, no state outside)
    from cosim.bench.interleave import interleave_rows

    rows = interleave_rows(ssp_dir, 0.2, 1)
    assert {r["component"] for r in rows} == set(INSTANCES) | {"(the five)"}
    assert all(r["same_outputs"] is True for r in rows)
    assert all(r["alone_us"] > 0 and r["interleaved_us"] > 0 and r["in_loop_us"] > 0 for r in rows)
