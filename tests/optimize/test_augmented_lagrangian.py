"""The augmented-Lagrangian constraint treatment of the evolution strategy.

References: the closed-form KKT point and multiplier of a constrained
quadratic, and IPOPT (its optimum and its multiplier) on the constrained
twin-accumulator problem whose optimum lies where the constraint and three
bounds meet."""
import numpy as np
import pytest

from design.optimize.augmented_lagrangian import AugmentedLagrangian
from design.optimize.es import ESParameters, MuLambdaES, minimize_es
from design.optimize.methods import agreement, minimize
from design.paper import RANDOM, TABLE5_BOUNDS, twin_problem

# min |x - C|^2  s.t.  g(x) = b - a.x <= 0, in [-1, 1]^4: the constraint cuts off C
A, B = np.ones(4), 1.5
C = np.array([0.1, 0.2, 0.3, 0.3])                      # a.C = 0.9 < b
X_STAR = C + (B - A @ C) * A / (A @ A)                  # KKT point: the projection of C
GAMMA_STAR = 2 * (B - A @ C) / (A @ A)                  # 2 (x* - C) = gamma* a
F_STAR = float(np.sum((X_STAR - C) ** 2))
BOX = [(-1.0, 1.0)] * 4


def quadratic(X):
    return np.sum((np.asarray(X) - C) ** 2, axis=1)


def g_lin(X):
    return B - np.asarray(X) @ A


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_es_reaches_the_kkt_point_of_a_constrained_quadratic(seed):
    r = minimize_es(quadratic, np.zeros(4), BOX, seed=seed, mu=4, lam=24,
                    max_generations=150, constraints=g_lin,
                    constraint_handling="augmented-lagrangian")
    h = r.history
    assert r.maxcv == 0.0 and g_lin(r.x[None])[0] <= 0
    assert (r.fun - F_STAR) / F_STAR < 1e-4
    np.testing.assert_allclose(r.x, X_STAR, atol=1e-3)
    assert h["nfev"].iloc[-1] == r.nfev == 25 * r.nit      # 24 offspring and the mean


def test_multiplier_converges_to_the_kkt_multiplier():
    """gamma -> gamma* = 2 (b - a.C) / |a|^2 (unit box: x = 2u - 1, g unchanged)."""
    es = MuLambdaES(np.full(4, 0.5), 0.3, ESParameters(4, mu=4, lam=24), rng=7)
    al = AugmentedLagrangian(4, 1)
    for _ in range(150):
        U = es.ask()
        Ue = np.vstack([U, es.mean])
        X = 2 * Ue - 1
        al.tell(es, U, quadratic(X), g_lin(X)[:, None])
    assert al.gamma[0] == pytest.approx(GAMMA_STAR, rel=1e-3)
    np.testing.assert_allclose(2 * es.mean - 1, X_STAR, atol=1e-4)


def test_penalty_is_the_augmented_lagrangian_by_hand():
    al = AugmentedLagrangian(2, 2)
    al.gamma, al.omega = np.array([1.0, 0.5]), np.array([2.0, 4.0])
    G = np.array([[0.5, -0.5],       # active: 1*.5 + 2/2*.25; inactive (0.5 - 2 < 0): -0.25/8
                  [-1.0, 0.1]])      # inactive (1 - 2 < 0): -1/4; active: .05 + 4/2*.01
    np.testing.assert_allclose(al.penalty(G), [0.75 - 1 / 32, -0.25 + 0.07])
    np.testing.assert_array_equal(al.fitness([1.0, np.nan], G)[1:], [np.inf])


def test_inactive_constraint_leaves_the_unconstrained_optimum():
    """b = -1: the constraint a.x >= -1 holds at C; the multiplier falls to 0."""
    r = minimize_es(quadratic, np.zeros(4), BOX, seed=1, max_generations=120,
                    constraints=lambda X: -1.0 - np.asarray(X) @ A,
                    constraint_handling="augmented-lagrangian")
    np.testing.assert_allclose(r.x, C, atol=1e-3)


def test_infeasible_problem_returns_the_smallest_violation():
    """a.x >= 5 is impossible in [-1, 1]^4: the least violation is at (1, 1, 1, 1)."""
    r = minimize_es(quadratic, np.zeros(4), BOX, seed=1, max_generations=150,
                    constraints=lambda X: 5.0 - np.asarray(X) @ A,
                    constraint_handling="augmented-lagrangian")
    assert not r.success and "infeasible" in r.message
    assert r.maxcv == pytest.approx(1.0, abs=1e-3)


WIDE = dict(TABLE5_BOUNDS, c1=(100.0, 5000.0), c2=(100.0, 5000.0))


@pytest.fixture(scope="module")
def twin():
    p = twin_problem(RANDOM, stationary=True, bounds=WIDE, objective="acc_wk_rms",
                     constraints=[("sws_rms", "<=", 0.02)])
    return p, minimize(p, "ipopt")


def test_default_es_meets_ipopt_where_constraint_and_bounds_meet(twin):
    """The optimum: sws_rms = 0.02 active, c2, k1, k2 at their lower bounds."""
    p, ipopt = twin
    assert ipopt.success and set(ipopt.active_bounds) == {"k1", "c2", "k2"}
    for seed in (1, 2):
        es = minimize(p, "es", seed=seed)                 # default settings
        a = agreement(p, ipopt, es)
        assert es.feasible and a["agree"], a["verdict"]


def test_es_multiplier_is_ipopts_sensitivity(twin):
    """The ES's multiplier is IPOPT's fall of the objective per metre of relaxation."""
    p, ipopt = twin
    label = "sws_rms <= 0.02"
    lam = minimize(p, "es", seed=1).history[f"multiplier[{label}]"].iloc[-1]
    assert lam == pytest.approx(ipopt.sensitivities[label], rel=1e-2)


def test_constrained_history_is_over_feasible_candidates(twin):
    """best is the objective of the row's design, which is feasible; mean and
    median are nan exactly where no offspring was feasible."""
    p, _ = twin
    h = minimize(p, "es", seed=1, max_generations=20).history
    frame = p.evaluate(h[list(p.variables)].to_numpy())
    some = h["feasible"].to_numpy() > 0
    assert some.any()
    np.testing.assert_allclose(frame["objective"][some], h["best"][some], rtol=1e-12)
    assert (frame["max_violation"][some] == 0).all()
    assert h["mean"][~some].isna().all() and h["mean"][some].notna().all()
    assert (h["mean"][some] >= h["best"][some]).all()


def test_feasibility_first_remains_selectable_and_bad_choices_are_refused(twin):
    p, _ = twin
    r = minimize(p, "es", max_generations=3, constraint_handling="feasibility")
    assert r.nfev == 72 + 1 and "multiplier[sws_rms <= 0.02]" not in r.history
    with pytest.raises(ValueError, match="constraint_handling='oops'"):
        minimize(p, "es", max_generations=3, constraint_handling="oops")
    with pytest.raises(ValueError, match="needs comma selection"):
        minimize(p, "es", max_generations=3, plus=True)
    with pytest.raises(ValueError, match="needs comma selection"):
        minimize_es(quadratic, np.zeros(4), BOX, seed=1, plus=True, constraints=g_lin,
                    constraint_handling="augmented-lagrangian")
    es = MuLambdaES([0.5, 0.5], 0.1, ESParameters(2, mu=2, lam=6), rng=0, plus=True)
    with pytest.raises(ValueError, match="fitness selects comma parents only"):
        es.tell(es.ask(), np.zeros(6), fitness=np.zeros(6))
    es = MuLambdaES([0.5, 0.5], 0.1, ESParameters(2, mu=2, lam=6), rng=0)
    with pytest.raises(ValueError, match=r"fitness must have shape \(lam,\) = \(6,\)"):
        es.tell(es.ask(), np.zeros(6), fitness=np.zeros(5))
    with pytest.raises(ValueError, match="m = 0"):
        AugmentedLagrangian(2, 0)
