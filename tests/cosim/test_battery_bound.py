"""The battery table's feasibility column: rows get the walk's bound, the table and the summary show it."""
from __future__ import annotations

from cosim.battery.criteria import TABLE_METRICS
from cosim.battery.feasibility import attach, verdict
from cosim.battery.report import format_table, pass_summary


def _row(walk, method, passed):
    r = dict(walk=walk, method=method, step_ms=10.0, seeds=1, error="", duration_s=15.0, passed=passed, failed="")
    r.update({k: 0.1 for k in TABLE_METRICS})
    return r


def test_rows_table_and_summary_carry_the_bound():
    rows = [_row("s2_inside", "rope", False), _row("s2_inside", "constrained", False),
            _row("square_ccw", "constrained", True)]
    by_walk = {"s2_inside": {"sound": dict(bad_s=0.5, allowance_s=0.3, infeasible=True)},
               "square_ccw": {"sound": dict(bad_s=0.0, allowance_s=0.3, infeasible=False)}}
    attach(rows, by_walk)
    assert [r["bound_infeasible"] for r in rows] == [True, True, False]
    assert rows[0]["bound"] == verdict(by_walk["s2_inside"]) == "INFEAS 0.50"
    assert rows[2]["bound"] == "ok 0.00"
    text = format_table(rows)
    assert "bound (bad s)" in text.splitlines()[0]
    assert text.splitlines()[1].endswith("INFEAS 0.50") and text.splitlines()[3].endswith("ok 0.00")
    assert ("shown infeasible for any prepositioner (controller.feasibility, controller.admittance_bound): "
            "s2_inside of 2 walks") in pass_summary(rows)


def test_the_admittance_bound_alone_marks_a_walk_infeasible_and_shows_in_the_cell():
    rows = [_row("rectangle_cw_fast", "constrained", False), _row("square_ccw", "constrained", True),
            _row("zigzag", "constrained", True)]
    by_walk = {"rectangle_cw_fast": {"sound": dict(bad_s=0.0, allowance_s=0.24, infeasible=False),
                                     "admittance": dict(judged=True, held_back_s=0.62, allowance_s=0.12,
                                                        max_e_hand_m=0.2, infeasible=True)},
               "square_ccw": {"sound": dict(bad_s=0.0, allowance_s=0.3, infeasible=False),
                              "admittance": dict(judged=True, held_back_s=0.0, allowance_s=0.15,
                                                 max_e_hand_m=0.1, infeasible=False)},
               # a walk run without the geometric bound (a probe with --no-bound): the admittance bound only
               "zigzag": {"admittance": dict(judged=True, held_back_s=0.0, allowance_s=0.11, max_e_hand_m=0.1,
                                             infeasible=False)}}
    attach(rows, by_walk)
    assert [r["bound_infeasible"] for r in rows] == [True, False, False]
    assert rows[0]["bound"] == "ok 0.00 adm INFEAS 0.62"
    assert rows[1]["bound"] == "ok 0.00" and rows[2]["bound"] == "adm ok 0.00"
    assert rows[0]["bound_admittance_held_s"] == 0.62


def test_without_the_bound_the_table_has_no_bound_column():
    rows = [_row("square_ccw", "constrained", True)]
    assert "bound" not in format_table(rows) and "infeasible" not in pass_summary(rows)
