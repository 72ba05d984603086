"""Tests of design.optimize.es against closed-form optima and the algorithm's definition."""
import math

import numpy as np
import pandas as pd
import pytest

from design.optimize.es import ESParameters, MuLambdaES, minimize_es, reflect
from design.optimize.result import OptimizeResult
from design.problem.box import UnitBox
from design.paper import TABLE5_BOUNDS

C = np.array([0.3, -0.2, 0.7, 0.1])  # sphere centre, inside [-1, 1]^4
BOX = [(-1.0, 1.0)] * 4


def sphere(X):
    """Batch sphere, minimum 0 at C."""
    return np.sum((X - C) ** 2, axis=1)


def rosenbrock(X):
    """Batch Rosenbrock, minimum 0 at (1, ..., 1)."""
    return np.sum(100 * (X[:, 1:] - X[:, :-1] ** 2) ** 2 + (1 - X[:, :-1]) ** 2, axis=1)


# ---------------------------------------------------------------- parameters

def test_default_parameters_follow_beyer_schwefel():
    for n in (1, 4, 9):
        p = ESParameters(n)
        assert p.tau == pytest.approx(1 / math.sqrt(2 * n))
        assert p.tau_i == pytest.approx(1 / math.sqrt(2 * math.sqrt(n)))
        assert 1 <= p.mu < p.lam and p.lam == 7 * p.mu
    assert ESParameters(4, lam=35).mu == 5
    assert ESParameters(4, mu=3).lam == 21


def test_parameters_frozen():
    p = ESParameters(3)
    with pytest.raises(AttributeError):
        p.mu = 5


@pytest.mark.parametrize("kw, match", [
    (dict(n=0), r"ESParameters\.n=0 violates: n must be an integer >= 1"),
    (dict(n=2.5), r"ESParameters\.n=2\.5 violates"),
    (dict(n=True), r"ESParameters\.n=True violates"),
    (dict(n=3, mu=0, lam=5), r"ESParameters\.mu=0 violates: mu >= 1"),
    (dict(n=3, mu=2.0), r"ESParameters\.mu=2\.0 violates: mu must be an integer"),
    (dict(n=3, mu=5, lam=5), r"ESParameters\.lam=5 violates: lam > mu \(mu=5\)"),
    (dict(n=3, mu=6, lam=5), r"ESParameters\.lam=5 violates: lam > mu \(mu=6\)"),
    (dict(n=3, tau=0.0), r"ESParameters\.tau=0\.0 violates: tau must be finite and > 0"),
    (dict(n=3, tau=float("nan")), r"ESParameters\.tau=nan violates"),
    (dict(n=3, tau_i=-1.0), r"ESParameters\.tau_i=-1\.0 violates: tau_i must be finite and > 0"),
    (dict(n=3, tau_i=float("inf")), r"ESParameters\.tau_i=inf violates"),
    (dict(n=3, sigma_min=0.6), r"sigma_min=0\.6, sigma_max=0\.5 violate: 0 < sigma_min < sigma_max <= 1"),
    (dict(n=3, sigma_max=2.0), r"sigma_max=2\.0 violate"),
])
def test_parameters_validation(kw, match):
    with pytest.raises(ValueError, match=match):
        ESParameters(**kw)


# ---------------------------------------------------------------- operators

def test_reflect_rule():
    # mirror at 0, then at 1, then clip (values worked out by hand)
    got = reflect([-0.2, 1.3, 0.5, 0.0, 1.0, -1.5, 2.5, -3.0])
    np.testing.assert_allclose(got, [0.2, 0.7, 0.5, 0.0, 1.0, 0.5, 0.0, 0.0], atol=1e-15)


def test_log_normal_mutation_statistics():
    """Flat cost: the stable ranking keeps the first mu offspring, an unbiased sample.

    Then ln(sigma_k / <sigma>) ~ N(0, tau^2 + tau_i^2), with covariance tau^2
    between coordinates (the shared global draw), and
    (x_k - <x>) / sigma_k ~ N(0, 1).
    """
    p = ESParameters(4, mu=10, lam=20)
    es = MuLambdaES(np.full(4, 0.5), 1e-3, p, rng=1)
    L, Z = [], []
    for _ in range(300):
        es.sigma = np.full(4, 1e-3)  # keep far from both sigma bounds
        m = es.mean.copy()
        X = es.ask()
        es.tell(X, np.zeros(p.lam))
        np.testing.assert_array_equal(es.parents, X[:p.mu])
        L.append(np.log(es.parent_sigma / 1e-3))
        Z.append((es.parents - m) / es.parent_sigma)
    L, Z = np.vstack(L), np.vstack(Z)
    cov = np.cov(L.T)
    assert np.allclose(np.diag(cov), p.tau ** 2 + p.tau_i ** 2, atol=0.04)
    assert np.allclose(cov[~np.eye(4, dtype=bool)], p.tau ** 2, atol=0.04)
    assert abs(Z.mean()) < 0.05 and abs(Z.std() - 1) < 0.05


def test_comma_parents_come_from_offspring_and_recombine():
    p = ESParameters(4, mu=3, lam=15)
    es = MuLambdaES(np.full(4, 0.5), 0.2, p, rng=7)
    for _ in range(20):
        X = es.ask()
        f = sphere(X)
        es.tell(X, f)
        best = np.sort(f)[:p.mu]
        np.testing.assert_array_equal(es.parent_f, best)
        for x in es.parents:  # every parent is a row of this generation
            assert np.any(np.all(X == x, axis=1))
        np.testing.assert_allclose(es.mean, es.parents.mean(axis=0))
        np.testing.assert_allclose(es.sigma, np.prod(es.parent_sigma, axis=0) ** (1 / p.mu))


def test_plus_parents_from_offspring_and_old_parents():
    p = ESParameters(4, mu=3, lam=15)
    es = MuLambdaES(np.full(4, 0.5), 0.2, p, rng=7, plus=True)
    for _ in range(20):
        old, old_f = es.parents.copy(), es.parent_f.copy()
        X = es.ask()
        f = sphere(X)
        es.tell(X, f)
        pool, pool_f = np.vstack([X, old]), np.concatenate([f, old_f])
        np.testing.assert_array_equal(es.parent_f, np.sort(pool_f)[:p.mu])
        for x in es.parents:
            assert np.any(np.all(pool == x, axis=1))


@pytest.mark.parametrize("seed", range(5))
def test_comma_accepts_worse_generation_plus_never(seed):
    kw = dict(seed=seed, max_generations=60, tol_fun=0.0)
    hc = minimize_es(sphere, np.full(4, 0.5), BOX, **kw).history
    hp = minimize_es(sphere, np.full(4, 0.5), BOX, plus=True, **kw).history
    # comma: parents die, so the parents' best sometimes gets worse
    assert np.any(np.diff(hc.parent_best) > 0)
    assert np.any(hc.parent_best.values[1:] > hc.best_so_far.values[:-1])
    np.testing.assert_array_equal(hc.parent_best, hc.best)
    # plus: elitist, the parents' best never gets worse and is the best so far
    assert np.all(np.diff(hp.parent_best) <= 0)
    np.testing.assert_array_equal(hp.parent_best, hp.best_so_far)


# ---------------------------------------------------------------- convergence

def test_sphere_4d_converges():
    res = minimize_es(sphere, np.zeros(4), BOX, seed=0)
    hist = res.history
    assert res.success and "tol_fun" in res.stop
    assert np.max(np.abs(res.x - C)) < 1e-5
    assert res.fun < 1e-10
    assert res.fun == pytest.approx(sphere(res.x[None])[0], abs=0)
    assert res.nit == len(hist) and res.nfev == hist.nfev.iloc[-1] == res.nit * 28 + 1  # + the start


def test_rosenbrock_4d_converges():
    # optimum (1, 1, 1, 1) inside [-2, 2]^4; axis-parallel step sizes creep
    # along the curved valley, hence the budget
    res = minimize_es(rosenbrock, np.zeros(4), [(-2.0, 2.0)] * 4,
                      mu=10, lam=70, max_generations=4000, seed=1)
    assert np.max(np.abs(res.x - 1)) < 0.05
    assert res.fun < 1e-3


def test_optimum_on_bounds():
    # sphere centred at (1.5, -0.3, 0.5, 0.5): over [0, 1]^4 the minimiser
    # is the projection (1, 0, 0.5, 0.5), on two bounds
    c = np.array([1.5, -0.3, 0.5, 0.5])
    res = minimize_es(lambda X: np.sum((X - c) ** 2, axis=1),
                      np.full(4, 0.5), [(0.0, 1.0)] * 4, seed=2)
    hist = res.history
    np.testing.assert_allclose(res.x, [1.0, 0.0, 0.5, 0.5], atol=1e-3)
    assert res.fun == pytest.approx(0.25 + 0.09, abs=1e-3)
    xs = hist[["x0", "x1", "x2", "x3"]].values
    assert np.all((xs >= 0) & (xs <= 1))


def test_linear_cost_goes_to_corner_in_physical_units():
    bounds = [TABLE5_BOUNDS[v] for v in ("c1", "c2", "k1", "k2")]
    lo, hi = np.array(bounds).T
    w = np.array([1.0, -1.0, 1e-2, -1e-2])  # minimum at (lo, hi, lo, hi)
    seen = []

    def fun(X):
        seen.append(X.copy())
        return X @ w

    res = minimize_es(fun, (lo + hi) / 2, bounds, seed=3, names=["c1", "c2", "k1", "k2"])
    np.testing.assert_allclose(res.x, [lo[0], hi[1], lo[2], hi[3]], rtol=1e-4)
    X = np.vstack(seen)
    assert np.all((X >= lo) & (X <= hi))
    np.testing.assert_allclose(res.x, lo + res.x_unit * (hi - lo))


# ---------------------------------------------------------------- reproducibility

def test_same_seed_identical_different_seed_differs():
    kw = dict(max_generations=40)
    r1 = minimize_es(sphere, np.zeros(4), BOX, seed=11, **kw)
    h1 = r1.history
    r2 = minimize_es(sphere, np.zeros(4), BOX, seed=11, **kw)
    h2 = r2.history
    r3 = minimize_es(sphere, np.zeros(4), BOX, rng=np.random.default_rng(11), **kw)
    h3 = r3.history
    pd.testing.assert_frame_equal(h1, h2, check_exact=True)
    pd.testing.assert_frame_equal(h1, h3, check_exact=True)
    np.testing.assert_array_equal(r1.x, r2.x)
    assert r1.seed == 11 and r3.seed is None
    h4 = minimize_es(sphere, np.zeros(4), BOX, seed=12, **kw).history
    assert not h1.equals(h4)
    assert not np.array_equal(h1.x0.values, h4.x0.values)


def test_unseeded_run_is_the_seed_1_run():
    """One seed policy: minimize_es, minimize and the MOES all seed 1 by default."""
    r1 = minimize_es(sphere, np.zeros(4), BOX, max_generations=10)
    h1 = r1.history
    r2 = minimize_es(sphere, np.zeros(4), BOX, max_generations=10, seed=1)
    h2 = r2.history
    assert r1.seed == 1
    pd.testing.assert_frame_equal(h1, h2, check_exact=True)


# ---------------------------------------------------------------- failures

def test_failed_candidates_counted_and_run_continues():
    returned_bad = [0]

    def simulate(x):
        if x[0] > 0.8:
            raise RuntimeError("simulation diverged")
        if x[1] > 0.5:
            return float("nan")
        if x[2] < -0.5:
            return float("inf")
        return float(np.sum((x - C) ** 2))

    def fun(X):  # a batch wrapper that turns exceptions into inf
        out = []
        for x in X:
            try:
                out.append(simulate(x))
            except RuntimeError:
                out.append(float("inf"))
        returned_bad[0] += int(np.sum(~np.isfinite(out)))
        return out

    res = minimize_es(fun, np.array([0.9, 0.9, -0.9, 0.0]), BOX, sigma0=0.4, seed=5)
    hist = res.history
    assert returned_bad[0] > 0
    assert res.n_failed == returned_bad[0] == hist.failed.sum() + 1  # the start failed too
    assert np.max(np.abs(res.x - C)) < 1e-4  # optimum is in the feasible part


def test_fewer_than_mu_finite_fill_ranks_deterministically():
    p = ESParameters(3, mu=4, lam=10)
    es = MuLambdaES(np.full(3, 0.5), 0.1, p, rng=0)
    X = es.ask()
    f = np.full(10, np.nan)
    f[6], f[3] = 2.0, 1.0
    f[8] = np.inf
    es.tell(X, f)
    np.testing.assert_array_equal(es.parents, X[[3, 6, 0, 1]])
    np.testing.assert_array_equal(es.parent_f, [1.0, 2.0, np.inf, np.inf])
    assert es.n_failed == 8 and es.fbest == 1.0
    np.testing.assert_array_equal(es.xbest, X[3])


def test_all_failed_run_ends_unsuccessful():
    res = minimize_es(lambda X: np.full(len(X), np.nan), np.zeros(4), BOX,
                      seed=0, max_generations=5)
    hist = res.history
    assert res.nit == 5 and res.n_failed == res.nfev == 5 * 28 + 1  # + the start
    assert res.fun == np.inf and not res.success
    assert "max_generations" in res.message and "finite" in res.message
    assert hist["mean"].isna().all() and (hist.failed == 28).all()


# ---------------------------------------------------------------- fixed, names, callback

def test_fixed_variables_stay_fixed():
    seen = []

    def fun(X):
        seen.append(X.copy())
        return sphere(X)

    res = minimize_es(fun, np.zeros(4), BOX, fixed={1: 0.25}, seed=4,
                      names=["c1", "c2", "k1", "k2"])
    hist = res.history
    X = np.vstack(seen)
    assert X.shape[1] == 4 and np.all(X[:, 1] == 0.25)
    assert res.x[1] == 0.25 and res.x_unit.shape == (3,)
    assert (hist.c2 == 0.25).all() and "sigma_c2" not in hist and "sigma_c1" in hist
    np.testing.assert_allclose(res.x[[0, 2, 3]], C[[0, 2, 3]], atol=1e-4)
    assert res.fun == pytest.approx((0.25 + 0.2) ** 2, abs=1e-8)


def test_history_columns_and_callback():
    rows = []
    res = minimize_es(sphere, np.zeros(4), BOX, seed=0, max_generations=8,
                      callback=rows.append)
    hist = res.history
    cols = ["generation", "nfev", "failed", "best", "mean", "median", "best_so_far",
            "parent_best", "sigma_mean", "sigma_max",
            "sigma_x0", "sigma_x1", "sigma_x2", "sigma_x3", "x0", "x1", "x2", "x3"]
    assert list(hist.columns) == cols
    assert pd.DataFrame(rows).equals(hist)
    assert list(hist.generation) == list(range(1, 9))
    np.testing.assert_array_equal(hist.best_so_far, np.minimum.accumulate(hist.best))
    np.testing.assert_allclose(hist.best, sphere(hist[["x0", "x1", "x2", "x3"]].values))
    assert (hist.best <= hist["median"]).all() and (hist.sigma_max <= 0.5).all()
    assert isinstance(res, OptimizeResult) and res.nit == 8 and not res.success


def test_callback_true_stops():
    res = minimize_es(sphere, np.zeros(4), BOX, seed=0,
                      callback=lambda row: row["generation"] == 3)
    hist = res.history
    assert res.nit == 3 == len(hist) and "callback" in res.message


def test_verbose_prints(capsys):
    minimize_es(sphere, np.zeros(4), BOX, seed=0, max_generations=2, verbose=True)
    assert capsys.readouterr().out.count("gen ") == 2


# ---------------------------------------------------------------- stopping

def test_stop_max_evaluations():
    res = minimize_es(sphere, np.zeros(4), BOX, seed=0, max_evaluations=100)
    hist = res.history
    assert res.nfev <= 100 < res.nfev + 28 and "max_evaluations" in res.stop


def test_stop_tol_sigma():
    res = minimize_es(sphere, np.zeros(4), BOX, seed=0, tol_sigma=1e-3,
                      tol_fun=0.0)
    hist = res.history
    assert "tol_sigma" in res.stop and res.success
    assert hist.sigma_max.iloc[-1] < 1e-3 <= hist.sigma_max.iloc[-2]
    assert res.sigma.max() < 1e-3


def test_stop_tol_fun():
    res = minimize_es(sphere, np.zeros(4), BOX, seed=0, tol_fun=1e-6,
                      tol_fun_window=5)
    hist = res.history
    last = hist.best.values[-5:]
    assert "tol_fun" in res.stop and last.max() - last.min() < 1e-6
    prev = hist.best.values[-6:-1]
    assert prev.max() - prev.min() >= 1e-6


def test_stop_f_target():
    res = minimize_es(sphere, np.zeros(4), BOX, seed=0, f_target=1e-4)
    hist = res.history
    assert "f_target" in res.stop and res.success and res.fun <= 1e-4
    assert hist.best_so_far.iloc[-2] > 1e-4


def test_ask_tell_stop_directly():
    es = MuLambdaES(np.full(2, 0.5), 0.3, rng=np.random.default_rng(0), max_generations=3)
    assert es.stop() == {}
    while not es.stop():
        X = es.ask()
        assert X.shape == (es.params.lam, 2) and np.all((X >= 0) & (X <= 1))
        es.tell(X, np.sum((X - 0.2) ** 2, axis=1))
    assert es.stop() == {"max_generations": 3}
    r = es.result
    assert r.nit == 3 and r.nfev == 3 * es.params.lam and r.message == "stopped by max_generations"


# ---------------------------------------------------------------- validation

@pytest.mark.parametrize("kw, match", [
    (dict(bounds=[(0, 1), (1, 1)]), r"bounds\[1\] = \(1\.0, 1\.0\): lower must be < upper"),
    (dict(bounds=[(2, 1), (0, 1)]), r"bounds\[0\] = \(2\.0, 1\.0\): lower must be < upper"),
    (dict(bounds=[(0, 1), (0, np.inf)]), r"bounds\[1\] = \(0\.0, inf\) must be finite"),
    (dict(bounds=[(0, 1), (np.nan, 1)]), r"bounds\[1\] = \(nan, 1\.0\) must be finite"),
    (dict(bounds=[(0, 1, 2), (0, 1, 2)]), r"bounds\[0\] = \(0, 1, 2\): give two numbers \(lower, upper\)"),
    (dict(bounds=[(0, 1), "ab"]), r"bounds\[1\] = .ab.: give two numbers \(lower, upper\)"),
    (dict(x0=[0.5, 1.5]), r"x0\[1\] = 1\.5 is outside bounds\[1\] = \(0\.0, 1\.0\)"),
    (dict(x0=[0.5]), r"x0 must have shape \(2,\) like bounds"),
    (dict(fixed={2: 0.5}), r"fixed index 2 must be an integer in \[0, 2\)"),
    (dict(fixed={0: 1.5}), r"fixed\[0\] = 1\.5 is outside bounds\[0\]"),
    (dict(fixed={0: 0.1, 1: 0.2}), r"all variables are fixed"),
    (dict(names=["a"]), r"names must be 2 unique strings"),
    (dict(names=["a", "a"]), r"names must be 2 unique strings"),
    (dict(names=["best", "a"]), r"names clash with history columns: \['best'\]"),
    (dict(seed=1, rng=np.random.default_rng(1)), r"give rng or seed, not both"),
    (dict(sigma0=[0.1, 0.2, 0.3]), r"sigma0 must be a scalar or have length 2"),
    (dict(sigma0=0.0), r"sigma0 must be a scalar or length-2 array in \[sigma_min, sigma_max\]"),
    (dict(sigma0=0.9), r"sigma0 must be a scalar or length-2 array"),
    (dict(mu=3, lam=3), r"ESParameters\.lam=3 violates: lam > mu"),
    (dict(max_evaluations=10), r"max_evaluations=10 must be >= lam=14"),
    (dict(max_generations=0), r"max_generations=0 must be None or an integer >= 1"),
    (dict(tol_fun=-1.0), r"tol_fun=-1\.0 must be a real number >= 0"),
    (dict(tol_sigma=float("nan")), r"tol_sigma=nan must be a real number >= 0"),
    (dict(tol_fun_window=0), r"tol_fun_window=0 must be an integer >= 1"),
    (dict(f_target=float("nan")), r"f_target=nan must be None or a real number"),
])
def test_minimize_es_validation(kw, match):
    args = dict(fun=lambda X: np.sum(X ** 2, axis=1), x0=[0.5, 0.5], bounds=[(0, 1), (0, 1)])
    args.update(kw)
    with pytest.raises(ValueError, match=match):
        minimize_es(args.pop("fun"), args.pop("x0"), args.pop("bounds"), **args)


def test_fun_returning_wrong_shape_raises():
    with pytest.raises(ValueError, match=r"fun must return 14 costs \(one per row\), got shape \(1,\)"):
        minimize_es(lambda X: [0.0], [0.5, 0.5], [(0, 1), (0, 1)], seed=0)


def test_rng_type_errors():
    with pytest.raises(TypeError, match="rng must be a numpy.random.Generator"):
        minimize_es(sphere, np.zeros(4), BOX, rng=3)
    with pytest.raises(TypeError, match="rng must be a numpy.random.Generator or an int seed"):
        MuLambdaES([0.5], 0.1, rng=None)


def test_optimizer_validation():
    with pytest.raises(ValueError, match=r"x0 must lie in the unit box"):
        MuLambdaES([0.5, 1.2], 0.1, rng=0)
    with pytest.raises(ValueError, match=r"x0 must be a non-empty 1-D array"):
        MuLambdaES([[0.5]], 0.1, rng=0)
    with pytest.raises(ValueError, match=r"params must be ESParameters with n=2"):
        MuLambdaES([0.5, 0.5], 0.1, ESParameters(3), rng=0)
    es = MuLambdaES([0.5, 0.5], 0.1, ESParameters(2, mu=2, lam=6), rng=0)
    with pytest.raises(RuntimeError, match=r"tell\(\) called without a pending ask\(\)"):
        es.tell(np.zeros((6, 2)), np.zeros(6))
    X = es.ask()
    with pytest.raises(ValueError, match=r"X must have shape \(lam, n\) = \(6, 2\), got \(5, 2\)"):
        es.tell(X[:5], np.zeros(5))
    with pytest.raises(ValueError, match=r"f must have shape \(lam,\) = \(6,\), got \(5,\)"):
        es.tell(X, np.zeros(5))
    with pytest.raises(ValueError, match=r"X must lie in the unit box"):
        es.tell(X + 2, np.zeros(6))


# ---------------------------------------------------------------- constraints

A_LIN, B_LIN = np.ones(4), 1.5      # a . x >= b cuts off the sphere centre (a . C = 0.9)
X_LIN = C + (B_LIN - A_LIN @ C) * A_LIN / (A_LIN @ A_LIN)   # projection of C: the optimum


def linear_constraint(X):
    """g(x) = b - a . x <= 0."""
    return B_LIN - X @ A_LIN


def test_feasibility_first_ranking_by_hand():
    """Parents: feasible by cost, then infeasible by total violation, failed last."""
    p = ESParameters(2, mu=4, lam=6)
    es = MuLambdaES([0.5, 0.5], 0.1, p, rng=0)
    X = es.ask()
    f = np.array([5.0, 1.0, 0.5, 3.0, np.nan, 2.0])
    G = np.array([[0.0, -1.0],      # feasible, f 5
                  [0.2, 0.0],       # infeasible, V 0.2
                  [0.1, 0.3],       # infeasible, V 0.4
                  [-2.0, 0.0],      # feasible, f 3
                  [0.0, 0.0],       # failed (cost nan)
                  [0.05, 0.0]])     # infeasible, V 0.05
    es.tell(X, f, G)
    # by hand: feasible 3 (row 3), 5 (row 0); infeasible 0.05 (row 5), 0.2 (row 1)
    np.testing.assert_array_equal(es.parents, X[[3, 0, 5, 1]])
    np.testing.assert_array_equal(es.parent_f, f[[3, 0, 5, 1]])
    assert es.fbest == 3.0 and es.feasible and es.result.maxcv == 0.0


def test_zero_violations_reproduce_the_unconstrained_run():
    """All feasible: the ranking is the cost ranking, so the run is the same bit for bit."""
    kw = dict(x0=np.zeros(4), bounds=BOX, seed=5, max_generations=40)
    r0 = minimize_es(sphere, **kw)
    h0 = r0.history
    r1 = minimize_es(sphere, constraints=lambda X: np.zeros((len(X), 2)), **kw)
    h1 = r1.history
    np.testing.assert_array_equal(r0.x, r1.x)
    assert r0.fun == r1.fun and r1.maxcv == 0.0
    pd.testing.assert_frame_equal(h0, h1.drop(columns=["feasible", "maxcv"]))


@pytest.mark.parametrize("seed", [1, 2])
def test_constrained_sphere_reaches_the_projection(seed):
    """min |x - C|^2 s.t. a . x >= b: the optimum is the projection of C on the plane.

    Plus selection keeps the best feasible parents and walks along the
    boundary; comma selection with feasibility-first ranking suffers the
    known premature step-size reduction at an active constraint (offspring
    with small steps are more often feasible), so it is only checked loosely.
    """
    f_star = float(sphere(X_LIN[None])[0])
    r = minimize_es(sphere, np.zeros(4), BOX, seed=seed, plus=True, mu=4, lam=24,
                    max_generations=400, constraints=linear_constraint)
    h = r.history
    assert r.maxcv == 0.0 and linear_constraint(r.x[None])[0] <= 0
    assert (r.fun - f_star) / f_star < 1e-3
    np.testing.assert_allclose(r.x, X_LIN, atol=0.02)
    assert h["maxcv"].iloc[-1] == 0.0 and h["feasible"].max() > 0
    rc = minimize_es(sphere, np.zeros(4), BOX, seed=seed, mu=10, lam=70,
                     max_generations=400, constraints=linear_constraint)
    assert rc.maxcv == 0.0 and (rc.fun - f_star) / f_star < 0.05


def test_constraints_returned_by_fun():
    r1 = minimize_es(sphere, np.zeros(4), BOX, seed=3, max_generations=30,
                     constraints=linear_constraint)
    r2 = minimize_es(lambda X: (sphere(X), linear_constraint(X)), np.zeros(4), BOX,
                     seed=3, max_generations=30, constraints="fun")
    np.testing.assert_array_equal(r1.x, r2.x)


def test_infeasible_problem_reports_the_smallest_violation():
    """a . x >= 5 is impossible in [-1, 1]^4 (max a . x = 4): the smallest
    total violation is 1, at the corner (1, 1, 1, 1)."""
    r = minimize_es(sphere, np.zeros(4), BOX, seed=1, max_generations=150,
                    constraints=lambda X: 5.0 - X @ A_LIN)
    assert not r.success and "infeasible" in r.message
    assert r.maxcv == pytest.approx(1.0, abs=1e-3)
    np.testing.assert_allclose(r.x, np.ones(4), atol=1e-3)


def test_constraint_input_errors():
    es = MuLambdaES([0.5, 0.5], 0.1, ESParameters(2, mu=2, lam=6), rng=0)
    X = es.ask()
    with pytest.raises(ValueError, match=r"constraint values must have shape \(6,\)"):
        es.tell(X, np.zeros(6), np.zeros(5))
    es.tell(X, np.zeros(6), np.zeros(6))
    with pytest.raises(ValueError, match="this run is constrained"):
        es.tell(es.ask(), np.zeros(6))
    with pytest.raises(ValueError, match="constraints='oops' must be None"):
        minimize_es(sphere, np.zeros(4), BOX, seed=1, constraints="oops")


def test_unit_box_maps_the_free_variables_and_keeps_the_fixed():
    B = np.array([[0.0, 10.0], [-1.0, 1.0], [100.0, 300.0]])
    box = UnitBox(B, [5.0, 0.0, 200.0], fixed={1: 0.25})
    assert box.free.tolist() == [0, 2] and box.x.tolist() == [5.0, 0.25, 200.0]
    X = box.to_phys(np.array([[0.0, 1.0], [0.5, 0.25]]))
    # x = low + u (high - low) by hand; the fixed variable at its value
    np.testing.assert_array_equal(X, [[0.0, 0.25, 300.0], [5.0, 0.25, 150.0]])
    np.testing.assert_array_equal(box.to_unit(X), [[0.0, 1.0], [0.5, 0.25]])
    np.testing.assert_array_equal(box.free_sigma([0.1, 0.2, 0.3]), [0.1, 0.3])
