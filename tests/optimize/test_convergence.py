"""Tests of design.optimize.convergence: the budget table of an ES history against
runs actually stopped at each budget (brute force, not the history itself)."""
import numpy as np
import pandas as pd
import pytest

from design.optimize.convergence import best_within
from design.optimize.es import minimize_es

BOUNDS = [(-2.0, 3.0)] * 3


def sphere(X):
    """A batch objective with its minimum 0 at (0.5, 0.5, 0.5)."""
    return np.sum((np.asarray(X) - 0.5) ** 2, axis=1)


def run(generations):
    return minimize_es(sphere, [2.0, -1.0, 2.5], BOUNDS, mu=3, lam=12,
                       max_generations=generations, seed=7, tol_fun=0.0, tol_sigma=0.0)


def test_each_budget_is_a_run_stopped_there():
    history = run(30).history
    budgets = [1, 4, 10, 30]
    table = best_within(history, budgets)
    assert list(table.columns) == ["generations", "ran", "nfev", "best_cost"]
    for b, row in zip(budgets, table.itertuples()):
        short = run(b)
        assert row.generations == b and row.ran == short.nit == b
        assert row.nfev == short.nfev == 12 * b + 1   # the start, evaluated once
        assert row.best_cost == short.fun


def test_a_budget_beyond_the_run_reads_its_last_generation():
    history = pd.DataFrame({"generation": [1, 2, 3], "nfev": [10, 20, 30],
                            "best_so_far": [5.0, 4.0, 4.0]})
    table = best_within(history, [2, 50])
    assert table["ran"].tolist() == [2, 3] and table["nfev"].tolist() == [20, 30]
    assert table["best_cost"].tolist() == [4.0, 4.0]
    with pytest.raises(ValueError, match="below the first generation"):
        best_within(history, [0])
