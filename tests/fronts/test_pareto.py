"""Tests of design.fronts.dominance against brute force, hand-computed boxes,
inclusion-exclusion, Monte Carlo and a closed-form epsilon-constraint front."""
import itertools
import math

import casadi as ca
import numpy as np
import pandas as pd
import pytest

from design.fronts.dominance import (constrained_sort, crowding_distance, dominates, hypervolume,
                                     nondominated, nondominated_mask, nondominated_sort)
from design.fronts.epsilon import epsilon_front


def brute_nondominated(F):
    """O(k^2) double loop straight from the definition."""
    k = len(F)
    return np.array([not any(np.all(F[j] <= F[i]) and np.any(F[j] < F[i])
                             for j in range(k) if j != i) for i in range(k)])


def brute_ranks(F):
    """Peel fronts by the definition."""
    rank = np.full(len(F), -1)
    left, r = list(range(len(F))), 0
    while left:
        front = [i for i in left if not any(dominates(F[j], F[i]) for j in left if j != i)]
        rank[front] = r
        left = [i for i in left if i not in front]
        r += 1
    return rank


@pytest.mark.parametrize("m", [2, 3])
def test_nondominated_mask_and_sort_match_brute_force(m):
    rng = np.random.default_rng(m)
    F = np.round(rng.random((150, m)), 1)     # rounding makes ties and duplicates
    np.testing.assert_array_equal(nondominated_mask(F), brute_nondominated(F))
    np.testing.assert_array_equal(nondominated_sort(F), brute_ranks(F))


def test_nondominated_frame_senses_and_nan():
    frame = pd.DataFrame({"acc": [1.0, 2.0, 3.0, 1.5, np.nan],
                          "margin": [1.0, 3.0, 2.0, 0.5, 9.0]}, index=list("abcde"))
    # minimise acc, maximise margin: a (1, 1) and b (2, 3) survive; c is
    # dominated by b; d by a; e has no acc
    got = nondominated(frame, ["acc", "margin"], senses={"margin": "max"})
    assert list(got.index) == ["a", "b"]
    with pytest.raises(ValueError, match="are not columns"):
        nondominated(frame, ["cost"])
    with pytest.raises(ValueError, match="senses"):
        nondominated(frame, ["acc"], senses=["up"])


def test_constrained_sort_by_hand():
    F = np.array([[1.0, 1.0], [0.0, 0.0], [2.0, 2.0], [0.5, 3.0], [0.0, 5.0]])
    v = np.array([0.0, 0.3, 0.0, 0.0, 0.1])
    # feasible: 0 and 3 non-dominated (rank 0), 2 dominated by 0 (rank 1);
    # infeasible after them by violation: 4 (0.1) rank 2, 1 (0.3) rank 3
    np.testing.assert_array_equal(constrained_sort(F, v), [0, 3, 1, 0, 2])


def test_crowding_distance_by_hand():
    F = np.array([[0.0, 4.0], [1.0, 2.0], [3.0, 1.0], [4.0, 0.0]])
    d = crowding_distance(F)
    assert np.isinf(d[0]) and np.isinf(d[3])
    # point 1: (3 - 0)/4 + (4 - 1)/4; point 2: (4 - 1)/4 + (2 - 0)/4
    assert d[1] == pytest.approx(1.5) and d[2] == pytest.approx(1.25)


def test_hypervolume_hand_boxes():
    ref = [4.0, 4.0]
    assert hypervolume([[1.0, 2.0]], ref) == pytest.approx(3 * 2)
    # two boxes 3x2 and 1x3 overlapping in 1x2: 6 + 3 - 2 = 7
    assert hypervolume([[1.0, 2.0], [3.0, 1.0]], ref) == pytest.approx(7.0)
    # a dominated point and a point outside the reference add nothing
    assert hypervolume([[1.0, 2.0], [3.0, 1.0], [3.0, 3.0], [5.0, 0.0]], ref) == pytest.approx(7.0)
    assert hypervolume([[1.0, 1.0, 1.0]], [2.0, 3.0, 4.0]) == pytest.approx(1 * 2 * 3)
    assert hypervolume(np.empty((0, 2)), ref) == 0.0


def inclusion_exclusion(P, ref):
    """Exact hypervolume: sum over subsets of (-1)^(|S|+1) vol(intersection)."""
    total = 0.0
    for r in range(1, len(P) + 1):
        for S in itertools.combinations(range(len(P)), r):
            lower = P[list(S)].max(axis=0)
            total += (-1) ** (r + 1) * np.prod(np.maximum(ref - lower, 0))
    return total


@pytest.mark.parametrize("m", [2, 3])
def test_hypervolume_equals_inclusion_exclusion(m):
    rng = np.random.default_rng(10 + m)
    for _ in range(5):
        P = rng.random((8, m))
        ref = np.full(m, 1.0)
        assert hypervolume(P, ref) == pytest.approx(inclusion_exclusion(P, ref), rel=1e-12)


def test_hypervolume_3d_monte_carlo():
    """Fraction of uniform samples of the reference box dominated by the set;
    tolerance 5 binomial standard errors."""
    rng = np.random.default_rng(7)
    P = rng.random((60, 3))
    P = P[P.sum(axis=1) > 1.2]       # a spread of non-trivially placed points
    Z = rng.random((400_000, 3))
    dominated = np.zeros(len(Z), bool)
    for p in P:
        dominated |= np.all(Z >= p, axis=1)
    frac = dominated.mean()
    se = math.sqrt(frac * (1 - frac) / len(Z))
    assert abs(hypervolume(P, [1.0, 1.0, 1.0]) - frac) < 5 * se


# ---------------------------------------------------------------- epsilon front

def circle_problem():
    """min x^2 + y^2 s.t. (x - 1)^2 + (y - 1)^2 <= eps over [0, 1]^2.

    Closed form: the optimum lies on the diagonal at distance sqrt(eps) from
    (1, 1): f1* = (sqrt(2) - sqrt(eps))^2 and df1*/deps = 1 - sqrt(2 / eps).
    """
    s = ca.MX.sym("s", 2)
    return s, ca.sumsqr(s), ca.sumsqr(s - 1)


def test_epsilon_front_closed_form_and_multiplier():
    s, f1, f2 = circle_problem()
    eps = np.linspace(1.8, 0.05, 25)
    front = epsilon_front(f1, f2, s, eps=eps, s0=[0.9, 0.9])
    assert front["success"].all()
    np.testing.assert_allclose(front["f1"], (math.sqrt(2) - np.sqrt(eps)) ** 2, rtol=1e-8)
    np.testing.assert_allclose(front["multiplier"], np.sqrt(2 / eps) - 1, rtol=1e-6)
    np.testing.assert_allclose(front["f2"], eps, rtol=1e-8)   # the limit is active
    assert front["iterations"].iloc[1:].max() < front["iterations"].iloc[0] + 5


def test_epsilon_front_anchors_and_extra_constraint():
    s, f1, f2 = circle_problem()
    # extra constraint x <= 0.5: the front bends onto it
    front = epsilon_front(f1, f2, s, points=6, g=s[0], ubg=0.5, s0=[0.2, 0.2])
    a = front.attrs["anchors"]
    assert a["min_f1"]["f1"] == pytest.approx(0, abs=1e-8)     # at the origin
    assert a["min_f1"]["f2"] == pytest.approx(2, rel=1e-5)      # IPOPT stays ~1e-6 inside the bounds
    assert a["min_f2"]["f2"] == pytest.approx(0.25, rel=1e-6)   # (0.5, 1)
    assert front["success"].all()
    assert (front["s0"] <= 0.5 + 1e-8).all()
