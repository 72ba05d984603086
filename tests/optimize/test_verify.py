"""The one check of results placed against a bound (design.optimize.verify), on
numbers and on the passive car's closed-form front (design.evaluate.closed_form,
itself tested against the Lyapunov equation)."""
import math

import numpy as np
import pytest

from design.evaluate.closed_form import front_distance, pareto_set, road_intensity
from design.optimize.verify import BoundViolated, TOLERANCE, bound_violations, check_bound
from models.road import RandomRoad


def test_lower_and_upper_bounds_with_a_relative_tolerance():
    values = [1.0, 0.999999999, 0.99, math.inf, math.nan]
    bad = bound_violations(values, 1.0, ">=", tol=1e-8, labels="abcde")
    assert [b["label"] for b in bad] == ["c"]  # within tolerance, failed or missing: none
    assert bad[0]["excess"] == pytest.approx(0.01)
    assert bound_violations([2.0, 1.1], [2.0, 1.0], "<=", tol=0.05) == [
        {"label": 1, "value": 1.1, "bound": 1.0, "excess": pytest.approx(0.1)}]
    assert check_bound([1.0, 1.5], 1.0, "the limit") == 0
    with pytest.raises(BoundViolated, match=r"1 result\(s\) below the limit by more "
                                            r"than 1e-08 relative.*c 0\.99 vs 1 "):
        check_bound(values, 1.0, "the limit", labels="abcde")
    assert isinstance(BoundViolated("x"), RuntimeError)  # a study's exit 1
    assert TOLERANCE == 1e-8


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="sense"):
        bound_violations([1.0], 1.0, "<")
    with pytest.raises(ValueError, match="tol"):
        bound_violations([1.0], 1.0, tol=-1.0)
    with pytest.raises(ValueError, match="labels"):
        bound_violations([1.0, 2.0], 1.0, labels=["a"])


def test_no_design_beats_the_passive_front():
    """Points on the exact front pass; one pulled 1e-4 below it (less tire load at the
    same acceleration) is refused, as the passive front benchmark does."""
    car = (300.0, 40.0, 20000.0, road_intensity(RandomRoad()))
    front = pareto_set(*car, points=21)[["acc_rms", "dtl_rms"]].to_numpy()
    assert check_bound(1 + front_distance(front, *car), 1.0, "the front", tol=1e-6) == 0
    below = front[10] * np.array([1.0, 1 - 1e-4])
    with pytest.raises(BoundViolated, match="below the front"):
        check_bound(1 + front_distance(below[None], *car), 1.0, "the front", tol=1e-6)
