"""Pareto fronts through the problem interface (design.fronts.pareto) against the passive
car's closed-form front (design.evaluate.closed_form, Gobbi and Mastinu 2001): both
methods' points within 0.5 % of it, hypervolume against the exact one; and the
three-objective and time-domain fronts against their own definitions (a time-domain
constraint multiplier against a finite difference)."""
import numpy as np
import pytest
from scipy import integrate

from design.evaluate.closed_form import front_distance, front_dtl, front_end, pareto_set, road_intensity
from design.fronts.epsilon import ipopt_front, with_goal
from design.fronts.pareto import es_front, front
from design.fronts.dominance import dominates, hypervolume
from design.paper import WEIGHTS
from design.problem.problem import StationaryProblem
from models import passive
from models.road import RandomRoad

ROAD = RandomRoad("D", 20.0)
CAR = (passive().defaults.ms, passive().defaults.mu, passive().defaults.kt, road_intensity(ROAD))
END = front_end(*CAR)
DTL_MAX = 1.6 * END["dtl_rms"]
WIDE = {"c1": (50.0, 3000.0), "k1": (10.0, 40000.0)}
OBJ = ("acc_rms", "dtl_rms")
REF = (1.1 * END["acc_rms"], DTL_MAX)


def exact_hypervolume(reference):
    a_lo = float(pareto_set(*CAR, points=2, dtl_max=DTL_MAX)["acc_rms"].iloc[0])
    strip, _ = integrate.quad(lambda a: reference[1] - front_dtl(a, *CAR), a_lo,
                              END["acc_rms"], epsabs=1e-12, epsrel=1e-12)
    return strip + (reference[0] - END["acc_rms"]) * (reference[1] - END["dtl_rms"])


def problem():
    return StationaryProblem(passive(), ROAD, variables=("c1", "k1"), bounds=WIDE, weights=WEIGHTS,
                             objective="acc_rms", constraints=[("dtl_rms", "<=", DTL_MAX)])


@pytest.fixture(scope="module")
def both():
    return front(problem(), OBJ, method="both", points=30, mu=40, max_generations=100, seed=1)


def test_both_methods_lie_on_the_closed_form_front(both):
    hv_exact = exact_hypervolume(REF)
    for method, fr in both.groupby("method"):
        assert fr["feasible"].all() and len(fr) >= 25
        d = front_distance(fr[list(OBJ)].to_numpy(), *CAR)
        assert d.min() > -1e-9 and d.max() < 5e-3, (method, d.max())
        ratio = hypervolume(fr[list(OBJ)].to_numpy(), REF) / hv_exact
        assert 0.97 < ratio <= 1 + 1e-9, (method, ratio)


def test_front_rows_are_non_dominated_within_a_method(both):
    for _, fr in both.groupby("method"):
        F = fr[list(OBJ)].to_numpy()
        assert not any(dominates(a, b) for a in F for b in F)


def test_three_objective_front_is_non_dominated_and_respects_its_limits():
    p = problem()
    fr = ipopt_front(p, ("acc_rms", "dtl_rms", "sws_rms"), points=9)
    assert fr["success"].all() and fr["feasible"].all()
    assert np.all(fr["sws_rms"] <= fr["eps3"] * (1 + 1e-6))
    assert np.all(fr["dtl_rms"] <= fr["eps"] * (1 + 1e-6))
    # every point is on the two-objective closed-form surface or above it
    assert front_distance(fr[list(OBJ)].to_numpy(), *CAR, surface=True).min() > -1e-9


def test_time_domain_front_of_the_twin_on_a_short_road():
    """From the ACC (Wk) optimum to the DTL optimum of the simulated criteria."""
    from design.optimize.methods import minimize
    from design.paper import RANDOM, twin_problem
    p = twin_problem(RANDOM.replace(horizon=0.5, dt=2e-3), N=5, variables=("c1", "k1"),
                     objective="acc_wk_rms")
    fr = ipopt_front(p, ("acc_wk_rms", "dtl_rms"), points=3)
    assert fr["success"].all() and fr["feasible"].all()
    assert np.all(fr["dtl_rms"] <= fr["eps"] * (1 + 1e-6))
    assert np.all(np.diff(fr["acc_wk_rms"]) > 0) and np.all(np.diff(fr["dtl_rms"]) < 0)
    dtl_min = minimize(with_goal(p, "dtl_rms", []), "ipopt", x0=fr[["c1", "k1"]].iloc[-1]).fun
    assert fr["dtl_rms"].iloc[-1] == pytest.approx(dtl_min, rel=1e-5)
    es = es_front(p, ("acc_wk_rms", "dtl_rms"), mu=8, max_generations=3).frame
    assert len(es) >= 1 and es["feasible"].all()


def test_time_domain_constraint_multiplier_is_a_finite_difference():
    """A declared travel limit below the free ACC (Wk) optimum's is active along the
    front; its multiplier[<label>] is -d ACC* / d limit (central difference)."""
    from design.optimize.methods import minimize
    from design.paper import RANDOM, twin_problem
    from design.problem.problem import Constraint

    def short(constraints=()):
        return twin_problem(RANDOM.replace(horizon=0.5, dt=2e-3), N=5, variables=("c1", "k1"),
                            objective="acc_wk_rms", constraints=constraints)

    free = minimize(short(), "ipopt")
    L, eps = 0.9 * free.criteria["sws_rms"], [2 * free.criteria["dtl_rms"]]

    def solve(limit):
        c = Constraint("sws_rms", "<=", limit)
        fr = ipopt_front(short([c]), ("acc_wk_rms", "dtl_rms"), eps=eps, x0=free.x)
        return fr.iloc[0], fr[f"multiplier[{c.label}]"].iloc[0]

    r, lam = solve(L)
    assert r["success"] and r["sws_rms"] == pytest.approx(L, rel=1e-6)    # active
    h = 1e-3 * L
    fd = -(solve(L + h)[0]["acc_wk_rms"] - solve(L - h)[0]["acc_wk_rms"]) / (2 * h)
    assert fd > 0 and lam == pytest.approx(fd, rel=1e-4)


def test_three_objective_es_front_against_the_ipopt_grid():
    """MOES on (acc, dtl, sws) of the passive car: feasible, mutually non-dominated,
    on or above the closed-form (acc, dtl) surface, and no IPOPT grid point beats
    an ES point by more than 0.5 % in every objective."""
    p = problem()
    objs = ("acc_rms", "dtl_rms", "sws_rms")
    es = es_front(p, objs, mu=40, max_generations=60, seed=1).frame
    ip = ipopt_front(p, objs, points=25)
    assert es["feasible"].all() and ip["success"].all()
    F, G = es[list(objs)].to_numpy(), ip[list(objs)].to_numpy()
    assert not any(dominates(a, b) for a in F for b in F)
    assert front_distance(F[:, :2], *CAR, surface=True).min() > -1e-9
    assert not any(np.all(g * 1.005 < f) for g in G for f in F)
