"""The one generation loop, the one mutation and the best-evaluated rule of the evolution strategies.

References: hand computations of the documented rules (the log-normal
mutation and the mirror-then-clip repair of ``design.optimize.es``; the loop
order sample, evaluate, select, record, stop), and closed-form minima of
convex functions.
"""
import math

import numpy as np
import pytest

from design.fronts.moes import MOESParameters, MultiObjectiveES, minimize_moes
from design.optimize.es import ESParameters, MuLambdaES, minimize_es, run_generations


def reflect_by_hand(x):
    """Mirror at 0, then at 1, then clip (the documented repair), one number at a time."""
    out = []
    for v in np.ravel(x):
        v = -v if v < 0 else v
        v = 2 - v if v > 1 else v
        out.append(min(max(v, 0.0), 1.0))
    return np.reshape(out, np.shape(x))


def offspring_by_hand(rng, mean, sigma, lam, n):
    """sigma_k = clip(sigma exp(tau z0 + tau_i zs)), x_k = reflect(mean + sigma_k zx)."""
    tau, tau_i = 1 / math.sqrt(2 * n), 1 / math.sqrt(2 * math.sqrt(n))
    z0, zs, zx = rng.standard_normal((lam, 1)), rng.standard_normal((lam, n)), \
        rng.standard_normal((lam, n))
    S = np.clip(sigma * np.exp(tau * z0 + tau_i * zs), 1e-12, 0.5)
    return reflect_by_hand(mean + S * zx), S


def test_single_objective_offspring_follow_the_documented_mutation():
    es = MuLambdaES([0.05, 0.95], 0.4, ESParameters(2, mu=2, lam=6), rng=np.random.default_rng(5))
    X = es.ask()
    Xh, _ = offspring_by_hand(np.random.default_rng(5), np.array([0.05, 0.95]), 0.4, 6, 2)
    np.testing.assert_allclose(X, Xh, rtol=0, atol=1e-15)


def test_multi_objective_offspring_follow_the_same_mutation():
    """After the tournaments (two integer draws per offspring) the MOES draws its
    offspring around the winners by the same rule as the single-objective ES."""
    p = MOESParameters(2, mu=4, lam=6)
    X0 = np.array([[0.1, 0.9], [0.5, 0.5], [0.9, 0.1], [0.02, 0.98]])
    es = MultiObjectiveES(X0, 0.4, p, rng=np.random.default_rng(3))
    U = es.ask()
    es.tell(U, np.column_stack([U[:, 0], 1 - U[:, 0] + U[:, 1]]))
    state = es.rng.bit_generator.state
    X = es.ask()
    rng = np.random.default_rng()
    rng.bit_generator.state = state
    a, b = rng.integers(4, size=6), rng.integers(4, size=6)
    win = [i if (es.rank[i], -es.crowding[i]) <= (es.rank[j], -es.crowding[j]) else j
           for i, j in zip(a, b)]
    Xh, _ = offspring_by_hand(rng, es.parents[win], es.parent_sigma[win], 6, 2)
    np.testing.assert_allclose(X, Xh, rtol=0, atol=1e-15)


class Counter:
    """A strategy that stops after three generations and logs the calls."""

    def __init__(self):
        self.calls, self.told = [], 0

    def stop(self):
        self.calls.append("stop")
        return {"max_generations": 3} if self.told >= 3 else {}

    def ask(self):
        self.calls.append("ask")
        return np.zeros((1, 1))


def test_the_loop_asks_stop_before_each_generation_and_stops_on_the_callback():
    s = Counter()

    def generation(U):
        s.calls.append("generation")
        s.told += 1
        return {"generation": s.told}

    rows, by_callback = run_generations(s, generation)
    assert [r["generation"] for r in rows] == [1, 2, 3] and not by_callback
    assert s.calls == ["stop", "ask", "generation"] * 3 + ["stop"]
    s = Counter()
    rows, by_callback = run_generations(s, generation, callback=lambda row: row["generation"] == 2)
    assert len(rows) == 2 and by_callback


def test_both_drivers_stop_on_the_callback_after_the_same_generation():
    es = minimize_es(lambda X: np.sum((X - 0.3) ** 2, axis=1), [0.9, 0.9], [(0, 1)] * 2,
                     max_generations=10, callback=lambda row: row["generation"] == 2)
    mo = minimize_moes(lambda X: np.column_stack([X[:, 0], 1 - X[:, 0]]), [(0, 1)] * 2,
                       mu=8, max_generations=10, callback=lambda row: row["generation"] == 2)
    assert es.nit == mo.nit == 2 and "callback" in es.message and "callback" in mo.message
    assert es.history["generation"].tolist() == [1, 2]
    assert mo.history["generation"].tolist() == [0, 1, 2]   # 0: the initial population


def sphere(X):
    """Convex, minimum 0 at (0.25, 0.5) (exact in binary, and in the unit box of [0, 1]^2)."""
    return np.sum((np.asarray(X) - [0.25, 0.5]) ** 2, axis=1)


def test_a_run_from_the_optimum_returns_the_start():
    res = minimize_es(sphere, [0.25, 0.5], [(0.0, 1.0)] * 2, mu=2, lam=6, max_generations=1)
    np.testing.assert_array_equal(res.x, [0.25, 0.5])
    assert res.fun == 0.0 and res.nfev == 6 + 1 and res.nit == 1   # the start counts once
    assert res.history["best"].iloc[0] > 0 and res.history["best_so_far"].iloc[0] == 0.0


def test_the_augmented_lagrangian_counts_the_start_as_its_first_mean():
    """Constraint x0 <= 0.75 inactive at the optimum: the start is feasible and best;
    the first generation's mean is the start, so it is not evaluated twice."""
    seen = []

    def fun(X):
        seen.append(len(X))
        return sphere(X), X[:, 0] - 0.75

    res = minimize_es(fun, [0.25, 0.5], [(0.0, 1.0)] * 2, mu=2, lam=6, max_generations=1,
                      constraints="fun", constraint_handling="augmented-lagrangian")
    np.testing.assert_array_equal(res.x, [0.25, 0.5])
    assert res.fun == 0.0 and res.maxcv == 0.0 and seen == [6 + 1] and res.nfev == 7


def test_an_infeasible_start_loses_to_a_feasible_offspring():
    """Feasibility first, the start included: it is the cost minimum but breaks g <= 0."""
    res = minimize_es(sphere, [0.25, 0.5], [(0.0, 1.0)] * 2, mu=2, lam=6, max_generations=1,
                      sigma0=0.5, constraints=lambda X: 0.3 - X[:, 0])
    assert res.maxcv == 0.0 and res.x[0] >= 0.3 and res.fun > 0.0


@pytest.mark.parametrize("generations", [1, 3, 10])
def test_no_run_ends_worse_than_its_start(generations):
    res = minimize_es(sphere, [0.9, 0.1], [(0.0, 1.0)] * 2, max_generations=generations, seed=2)
    assert res.fun <= sphere([[0.9, 0.1]])[0]
    assert np.all(res.history["best_so_far"] <= sphere([[0.9, 0.1]])[0])
