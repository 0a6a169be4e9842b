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


def test_a_walk_that_needs_the_user_held_back_is_marked_in_cell_rows_and_summary_not_counted_infeasible():
    # F9: the carried good set empties (hold_needed_at_s); the criteria allow 1 % of holding back, so the walk
    # is not "shown infeasible", but its cell, its rows and a line of the summary say so, with the methods that
    # pass it all the same
    rows = [_row("s2_inside_reverse", "rope", False), _row("s2_inside_reverse", "constrained", True),
            _row("square_ccw", "constrained", True)]
    sound = dict(bad_s=0.0, allowance_s=0.3, infeasible=False)
    by_walk = {"s2_inside_reverse": {"sound": sound, "carry": dict(empty_at_s=11.38, e_lag_m=0.15)},
               "square_ccw": {"sound": sound, "carry": dict(empty_at_s=None, e_lag_m=0.15)}}
    attach(rows, by_walk)
    assert [r["bound_infeasible"] for r in rows] == [False, False, False]
    assert rows[0]["bound"] == "ok 0.00 hold 11.38" and rows[2]["bound"] == "ok 0.00"
    assert [r["hold_needed_at_s"] for r in rows] == [11.38, 11.38, ""]
    assert [r["hold_e_lag_m"] for r in rows] == [0.15] * 3
    summary = pass_summary(rows).splitlines()
    assert "shown infeasible for any prepositioner (controller.feasibility, controller.admittance_bound): none" \
        in summary[-3]
    assert summary[-2].startswith("no prepositioner passes these walks without holding the user back (F9")
    assert summary[-1] == ("  s2_inside_reverse: no state with the handle within 0.15 m of its goal lasts past "
                           "11.38 s; passed by constrained 10 ms")
    # no walk needing it: no line
    attach(rows[2:], {"square_ccw": by_walk["square_ccw"]})
    assert "holding the user back" not in pass_summary(rows[2:])
