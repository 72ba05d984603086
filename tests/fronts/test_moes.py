"""Tests of design.fronts.moes on problems with known Pareto sets (Schaffer, ZDT1,
ZDT2), constrained domination, determinism and input checks."""
import numpy as np
import pytest
from scipy import integrate

from design.fronts.moes import MOESParameters, MultiObjectiveES, minimize_moes
from design.fronts.dominance import hypervolume, nondominated_mask, nondominated_sort


def schaffer(X):
    """f = (x^2, (x - 2)^2): Pareto set x in [0, 2], front f2 = (sqrt(f1) - 2)^2."""
    x = X[:, 0]
    return np.c_[x**2, (x - 2) ** 2]


def zdt(X, shape):
    """ZDT1 (shape 0.5) / ZDT2 (shape 2): Pareto set x_2..n = 0, f2 = 1 - f1^shape."""
    f1 = X[:, 0]
    g = 1 + 9 * X[:, 1:].sum(axis=1) / (X.shape[1] - 1)
    return np.c_[f1, g * (1 - (f1 / g) ** shape)]


def exact_hv(front, lo, hi, ref):
    """Hypervolume of a continuous front f2 = front(f1), f1 in [lo, hi]."""
    strip, _ = integrate.quad(lambda a: ref[1] - front(a), lo, hi)
    return strip + (ref[0] - hi) * (ref[1] - front(hi))


def test_schaffer_front():
    res = minimize_moes(schaffer, [(-5.0, 5.0)], seed=1, mu=40, max_generations=60)
    hist = res.history
    x = res.x[:, 0]
    assert np.all((x > -1e-3) & (x < 2 + 1e-3))            # on the Pareto set
    gap = res.fun[:, 1] - (np.sqrt(res.fun[:, 0]) - 2) ** 2
    assert np.abs(gap).max() < 1e-2
    assert x.min() < 0.02 and x.max() > 1.98                # spread end to end
    ref = (4.4, 4.4)
    hv = hypervolume(res.fun, ref)
    exact = exact_hv(lambda a: (np.sqrt(a) - 2) ** 2, 0.0, 4.0, ref)
    assert 0.97 < hv / exact <= 1
    assert len(hist) == 61 and list(hist["generation"]) == list(range(61))


@pytest.mark.parametrize("shape", [0.5, 2.0])
def test_zdt_front(shape):
    """5 variables, 300 generations: distance of the front (g - 1 >= 0 is the
    distance in f2 at given f1 up to the factor of the shape term)."""
    res = minimize_moes(lambda X: zdt(X, shape), [(0.0, 1.0)] * 5, seed=2, mu=40,
                        max_generations=300, reference=(1.1, 1.1))
    hist = res.history
    gap = res.fun[:, 1] - (1 - res.fun[:, 0] ** shape)
    assert gap.min() > -1e-12 and np.median(gap) < 5e-3 and gap.max() < 5e-2
    hv = hypervolume(res.fun, (1.1, 1.1))
    assert 0.96 < hv / exact_hv(lambda a: 1 - a**shape, 0.0, 1.0, (1.1, 1.1)) <= 1
    assert hist["hypervolume"].iloc[-1] >= hv            # the archive before thinning
    assert hist["hypervolume"].iloc[-1] > hist["hypervolume"].iloc[0]


def test_constrained_domination():
    """Schaffer with x >= 1 (g = 1 - x <= 0): the front is x in [1, 2]."""
    res = minimize_moes(schaffer, [(-5.0, 5.0)], seed=3, mu=20, max_generations=60,
                        constraints=lambda X: 1.0 - X[:, 0])
    hist = res.history
    assert res.success and np.all(res.maxcv == 0)
    assert res.x[:, 0].min() >= 1.0 and res.x[:, 0].min() < 1.01 and res.x[:, 0].max() > 1.98
    assert hist["feasible"].iloc[-1] == 20


def test_infeasible_run_reports_violation():
    res = minimize_moes(schaffer, [(-5.0, 5.0)], seed=3, mu=8, max_generations=20,
                        constraints=lambda X: 6.0 - X[:, 0])   # x >= 6: impossible
    assert not res.success and "infeasible" in res.message
    assert res.maxcv.min() == pytest.approx(1.0, abs=1e-2)   # x -> 5, the bound


def test_front_is_nondominated_and_deterministic():
    kw = dict(bounds=[(0.0, 1.0)] * 3, seed=4, mu=12, max_generations=15)
    r1 = minimize_moes(lambda X: zdt(X, 0.5), **kw)
    h1 = r1.history
    r2 = minimize_moes(lambda X: zdt(X, 0.5), **kw)
    h2 = r2.history
    np.testing.assert_array_equal(r1.x, r2.x)
    assert h1.equals(h2)
    assert nondominated_mask(r1.fun).all()
    assert np.all(np.diff(r1.fun[:, 0]) >= 0)            # sorted by the first objective


def test_ask_tell_shapes_and_survivors():
    p = MOESParameters(2, mu=6, lam=10)
    es = MultiObjectiveES(np.full(2, 0.5), 0.1, p, rng=0)
    X0 = es.ask()
    assert X0.shape == (6, 2)
    es.tell(X0, schaffer(X0 * 4 - 2))
    X = es.ask()
    assert X.shape == (10, 2) and np.all((X >= 0) & (X <= 1))
    es.tell(X, schaffer(X * 4 - 2))
    assert es.parents.shape == (6, 2) and es.generation == 1
    # elitist survival: every point of a better front than the last one
    # admitted survives (fronts recomputed here with the brute-force sort)
    pool = np.vstack([X0, X])
    rank = nondominated_sort(schaffer(pool * 4 - 2))
    kept = [int(np.flatnonzero(np.all(pool == x, axis=1))[0]) for x in es.parents]
    last = rank[kept].max()
    assert set(np.flatnonzero(rank < last)) <= set(kept)


@pytest.mark.parametrize("kw, match", [
    (dict(n=0), r"n=0 violates"), (dict(n=2, mu=3), r"mu=3 violates"),
    (dict(n=2, lam=0), r"lam=0 violates"), (dict(n=2, recombination="sbx"), "recombination"),
    (dict(n=2, sigma_min=0.6), "sigma_min"),
])
def test_parameter_validation(kw, match):
    with pytest.raises(ValueError, match=match):
        MOESParameters(**kw)


def test_driver_errors():
    with pytest.raises(ValueError, match="rng or seed"):
        minimize_moes(schaffer, [(0.0, 1.0)], seed=1, rng=np.random.default_rng(1))
    with pytest.raises(ValueError, match=r"array \(40, m\)"):
        minimize_moes(lambda X: X[:, 0], [(0.0, 1.0)], seed=1)
    with pytest.raises(ValueError, match="pair"):
        minimize_moes(schaffer, [(0.0, 1.0)], seed=1, constraints="fun")


def test_archive_is_the_nondominated_set_of_every_feasible_evaluation():
    """Brute force over everything the run evaluated (constraint x >= 0.5)."""
    seen = []

    def fun(X):
        seen.append(X.copy())
        return schaffer(X)

    res = minimize_moes(fun, [(-5.0, 5.0)], seed=6, mu=10, max_generations=30,
                        constraints=lambda X: 0.5 - X[:, 0], front_size=10_000)
    hist = res.history
    X = np.unique(np.vstack(seen), axis=0)
    X = X[X[:, 0] >= 0.5]
    F = schaffer(X)
    want = X[nondominated_mask(F)]
    np.testing.assert_allclose(np.sort(res.x[:, 0]), np.sort(want[:, 0]), rtol=0, atol=1e-12)
    assert hist["archive"].iloc[-1] == len(want)
