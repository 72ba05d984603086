"""Several local runs, one result (design.optimize.multistart): the rule for the best
run, seeded random starts, and the result never worse than its starts."""
import math

import numpy as np
import pytest

from design.optimize.multistart import multistart, random_starts
from design.optimize.result import OptimizeResult
from design.paper import WEIGHTS
from design.problem.problem import StationaryProblem
from models import passive
from models.road import RandomRoad


def _r(fun, feasible, viol=0.0):
    return OptimizeResult(fun=fun, feasible=feasible, max_violation=viol)


@pytest.fixture(scope="module")
def problem():
    """The passive car over c1 and k1 (k1 on a log scale) under a travel limit."""
    return StationaryProblem(passive(), RandomRoad(), variables=("c1", "k1"), weights=WEIGHTS,
                             bounds={"c1": (100.0, 10000.0), "k1": (1000.0, 1e6)},
                             constraints=[("sws_rms", "<=", 0.02)], log=("k1",))


def test_random_starts_are_seeded_and_uniform_in_the_unit_box(problem):
    a, b = random_starts(problem, 200, 3), random_starts(problem, 200, 3)
    np.testing.assert_array_equal(a, b)
    U = problem.to_unit(a)
    assert ((U >= 0) & (U <= 1)).all() and abs(np.median(U[:, 1]) - 0.5) < 0.1
    assert np.median(a[:, 1]) < 1e5  # log scale: the median is the decades' middle, not 5e5
    with pytest.raises(ValueError, match="count"):
        random_starts(problem, -1, 3)


def test_multistart_is_never_worse_than_a_start_and_lists_its_runs(problem):
    starts = [("corner", [100.0, 1e6]), [3000.0, 20000.0]]
    r = multistart(problem, starts, random=2, seed=5, keep_starts=True)
    assert [x["start"] for x in r.runs][::2] == ["corner", "start 1", "random 0", "random 1"]
    assert len(r.runs) == 8 and {x["method"] for x in r.runs} == {"ipopt", "start"}
    feasible = [x["fun"] for x in r.runs if x["feasible"]]
    assert r.feasible and r.fun == min(feasible)
    assert r.message.startswith("best of 8 runs")
    again = multistart(problem, starts, random=2, seed=5, keep_starts=True)
    assert again.fun == r.fun and (again.x == r.x).all()
    with pytest.raises(ValueError, match="at least one start"):
        multistart(problem, [], random=0)
