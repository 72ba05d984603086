"""design.optimize.best_result: the one rule for the best of several runs
(feasible first, then the lowest objective; of infeasible runs the least
violation), checked on hand-made results whose order the rule fixes."""

import math

import pytest

from design.optimize import OptimizeResult, best_result


def run(name, fun, feasible, violation=0.0):
    return OptimizeResult(method=name, fun=fun, feasible=feasible, max_violation=violation)


def test_a_feasible_run_beats_any_infeasible_one():
    runs = [run("low but infeasible", 0.1, False, 1e-3), run("feasible", 0.9, True)]
    assert best_result(runs)["method"] == "feasible"


def test_of_feasible_runs_the_lowest_objective_wins_whatever_its_tolerated_violation():
    # both meet the constraints within the tolerance; the lower objective wins
    runs = [run("exact", 0.51, True, 0.0), run("on the limit", 0.50, True, 5e-9)]
    assert best_result(runs)["method"] == "on the limit"


def test_of_infeasible_runs_the_least_violation_then_the_objective():
    runs = [run("far", 0.1, False, 0.3), run("near", 0.7, False, 0.01),
            run("near, lower", 0.6, False, 0.01)]
    assert best_result(runs)["method"] == "near, lower"


def test_ties_keep_the_first_and_a_failed_run_loses():
    runs = [run("first", 0.5, True), run("second", 0.5, True), run("failed", math.inf, True)]
    assert best_result(iter(runs))["method"] == "first"


def test_no_run_is_refused():
    with pytest.raises(ValueError, match="at least one"):
        best_result([])
