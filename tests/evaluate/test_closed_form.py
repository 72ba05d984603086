"""The passive car's closed-form Pareto front (design.evaluate.closed_form) against the
Lyapunov equation (scipy), the stationary evaluator, brute force, and the
fronts found by IPOPT (epsilon-constraint) and the multi-objective ES."""
import math

import numpy as np
import pytest
from scipy import integrate, linalg, optimize

from design.evaluate.closed_form import (front_distance, front_dtl, front_end, front_slope,
                                passive_variances,
                                pareto_set, road_intensity)
from design.fronts.dominance import hypervolume
from design.fronts import es_front, ipopt_front
from design.evaluate.stationary import Stationary
from design.paper import WEIGHTS
from design.problem.problem import Constraint, StationaryProblem
from models import passive
from models.road import RandomRoad

MS, MU, KT = 300.0, 40.0, 20000.0
ROAD = RandomRoad("D", 20.0)
Q = road_intensity(ROAD)
CAR = (MS, MU, KT, Q)
WIDE = {"c1": (50.0, 3000.0), "k1": (10.0, 40000.0)}   # holds the arc up to DTL_MAX
END = front_end(*CAR)
DTL_MAX = 1.6 * END["dtl_rms"]


def lyapunov_variances(c, k):
    """scipy's Lyapunov solution for the passive car in relative coordinates."""
    M = MS + MU
    A = np.array([[0, 1, 0, 0], [-k / MS, -c / MS, k / MS, c / MS], [0, 0, 0, 1],
                  [k / MU, c / MU, -(k + KT) / MU, -c / MU]])
    B = np.array([[-1.0], [0.0], [-1.0], [0.0]])
    P = linalg.solve_continuous_lyapunov(A, -Q * B @ B.T)
    acc, dtl = A[1], np.array([0, 0, -KT, 0])
    assert M > 0
    return acc @ P @ acc, dtl @ P @ dtl


def test_road_must_be_white():
    with pytest.raises(ValueError, match="f0 = 0"):
        road_intensity(RandomRoad("D", 20.0, f0=0.1))


def test_variances_equal_lyapunov_and_stationary_evaluator():
    rng = np.random.default_rng(1)
    m = passive()
    ev = Stationary(m, ROAD, weighting=False)
    for c, k in zip(rng.uniform(50, 5000, 12), rng.uniform(10, 80000, 12)):
        v = passive_variances(c, k, *CAR)
        crit = ev.criteria(m.p(c1=c, k1=k))
        assert crit["acc_rms"] ** 2 == pytest.approx(v["acc"], rel=1e-10)
        assert crit["dtl_rms"] ** 2 == pytest.approx(v["dtl"], rel=1e-10)
        assert crit["sws_rms"] ** 2 == pytest.approx(v["sws"], rel=1e-10)
        la, ld = lyapunov_variances(c, k)
        assert la == pytest.approx(v["acc"], rel=1e-9) and ld == pytest.approx(v["dtl"], rel=1e-9)


def test_pareto_set_designs_produce_the_front():
    ps = pareto_set(*CAR, points=15, dtl_max=DTL_MAX)
    v = passive_variances(ps["c1"], ps["k1"], *CAR)
    np.testing.assert_allclose(np.sqrt(v["acc"]), ps["acc_rms"], rtol=1e-12)
    np.testing.assert_allclose(np.sqrt(v["dtl"]), ps["dtl_rms"], rtol=1e-12)
    np.testing.assert_allclose(front_dtl(ps["acc_rms"], *CAR), ps["dtl_rms"], rtol=1e-12)


def test_no_design_beats_the_front():
    """Brute force over 400 000 random designs: none lies below the front."""
    rng = np.random.default_rng(2)
    c, k = rng.uniform(1, 4000, 400_000), rng.uniform(0, 60000, 400_000)
    v = passive_variances(c, k, *CAR)
    a, d = np.sqrt(v["acc"]), np.sqrt(v["dtl"])
    bound = front_dtl(np.minimum(a, END["acc_rms"]), *CAR)
    assert np.min(d / bound) >= 1 - 1e-12
    # and the grid comes close to it: the derivation is not just a lower bound
    assert np.min(d / bound) < 1 + 1e-4


def test_front_end_is_the_minimum_tire_load():
    """scipy.optimize on the closed-form tire load, from several starts."""
    fun = lambda z: passive_variances(math.exp(z[0]), math.exp(z[1]), *CAR)["dtl"]
    best = min((optimize.minimize(fun, z0, method="Nelder-Mead",
                                  options=dict(xatol=1e-12, fatol=1e-12, maxiter=4000))
                for z0 in ([6.0, 7.0], [7.5, 9.0], [5.0, 5.0])), key=lambda r: r.fun)
    assert math.sqrt(best.fun) == pytest.approx(END["dtl_rms"], rel=1e-9)
    assert math.exp(best.x[0]) == pytest.approx(END["c1"], rel=1e-4)
    assert math.exp(best.x[1]) == pytest.approx(END["k1"], rel=1e-4)


def exact_hypervolume(reference):
    """Hypervolume of the continuous front with acc below the end, dtl <= DTL_MAX."""
    a_lo = float(pareto_set(*CAR, points=2, dtl_max=DTL_MAX)["acc_rms"].iloc[0])
    strip, _ = integrate.quad(lambda a: reference[1] - front_dtl(a, *CAR), a_lo,
                              END["acc_rms"], epsabs=1e-12, epsrel=1e-12)
    return strip + (reference[0] - END["acc_rms"]) * (reference[1] - END["dtl_rms"])


REF = (1.1 * END["acc_rms"], DTL_MAX)
OBJ = ("acc_rms", "dtl_rms")


def problem(constraints=()):
    """The passive car over c1, k1 in WIDE, stationary."""
    return StationaryProblem(passive(), ROAD, variables=("c1", "k1"), bounds=WIDE,
                             weights=WEIGHTS, constraints=constraints)


def traced(eps, constraints=()):
    """The IPOPT front at the limits `eps`, started from the centre of the box."""
    pb = problem(constraints)
    return ipopt_front(pb, OBJ, eps=eps, x0=pb.bounds.mean(axis=1))


@pytest.fixture(scope="module")
def front():
    return traced(np.linspace(DTL_MAX, END["dtl_rms"] * (1 + 1e-6), 30))


def test_ipopt_front_lies_on_the_closed_form(front):
    fr = front
    assert fr["success"].all()
    d = front_distance(fr[["acc_rms", "dtl_rms"]].to_numpy(), *CAR)
    assert np.abs(d).max() < 1e-6          # the brief: 0.5 %; IPOPT solves to 1e-10
    ps = pareto_set(*CAR, points=30, dtl_max=DTL_MAX)   # the same tire loads
    np.testing.assert_allclose(fr["k1"].iloc[1:-1], ps["k1"].iloc[1:-1], rtol=1e-4)
    np.testing.assert_allclose(fr["c1"].iloc[1:-1], ps["c1"].iloc[1:-1], rtol=1e-4)
    hv = hypervolume(fr[["acc_rms", "dtl_rms"]].to_numpy(), REF)
    assert 0.97 < hv / exact_hypervolume(REF) <= 1 + 1e-9


def test_multiplier_is_the_slope_of_the_front(front):
    """-d acc*/d eps from the closed form, and from a central difference of two solves."""
    fr = front.iloc[2:-2]
    # closed form: D^2 = M ms A^2 + mu kt^3 q^2 / (4 ms^2 A^2), dA/dD = 1 / (dD/dA)
    np.testing.assert_allclose(fr["multiplier"], -front_slope(fr["acc_rms"], *CAR), rtol=1e-5)
    # front_slope itself against a central difference of the closed-form front
    A = fr["acc_rms"].to_numpy()
    dA = 1e-6 * A
    fd = 2 * dA / (front_dtl(A + dA, *CAR) - front_dtl(A - dA, *CAR))
    np.testing.assert_allclose(front_slope(A, *CAR), fd, rtol=1e-6)
    e, h = float(fr["eps"].iloc[5]), 1e-3
    pm = traced([e + h, e - h])
    fd = -(pm["acc_rms"].iloc[0] - pm["acc_rms"].iloc[1]) / (2 * h)
    assert fr["multiplier"].iloc[5] == pytest.approx(fd, rel=1e-5)


@pytest.mark.parametrize("seed", [1, 2])
def test_evolutionary_front_lies_on_the_closed_form(seed):
    """Population 40, 100 generations, feasible region dtl_rms <= DTL_MAX.

    Relative distance in objective space to the exact front curve: every
    point within the 0.5 % target, the median within 0.05 %.
    """
    res = es_front(problem([("dtl_rms", "<=", DTL_MAX)]), OBJ, mu=40, max_generations=100,
                   seed=seed, reference=REF)
    fr, hist = res.frame, res.history
    F = fr[list(OBJ)].to_numpy()
    assert fr.attrs["success"] and len(fr) >= 30 and np.all(fr["max_violation"] == 0)
    d = front_distance(F, *CAR)
    assert d.min() > -1e-12                     # nothing below the exact front
    assert d.max() < 5e-3 and np.median(d) < 5e-4
    ratio = hypervolume(F, REF) / exact_hypervolume(REF)
    assert 0.97 < ratio < 1
    assert hist["hypervolume"].iloc[-1] >= hypervolume(F, REF)   # the whole archive
    assert np.all(np.diff(hist["hypervolume"]) >= 0)


def test_extra_constraint_multiplier_is_a_finite_difference():
    """Passive car, min ACC s.t. DTL <= eps and SWS <= L: sws^2 = q M / (2 c)
    turns the travel limit into c >= q M / (2 L^2), active on the soft end of
    the front; its multiplier is -d ACC* / d L (central difference)."""
    eps = [1.5 * END["dtl_rms"]]
    c_arc = float(pareto_set(*CAR, points=2, dtl_max=eps[0])["c1"].iloc[0])
    L = math.sqrt(Q * (MS + MU) / (2 * 1.2 * c_arc))      # forces c >= 1.2 c_arc

    def solve(limit):
        c = Constraint("sws_rms", "<=", limit)
        fr = traced(eps, constraints=[c])
        return fr.iloc[0], fr[f"multiplier[{c.label}]"].iloc[0]

    r, lam = solve(L)
    assert r["success"] and r["sws_rms"] == pytest.approx(L, rel=1e-7)    # active
    assert r["c1"] == pytest.approx(1.2 * c_arc, rel=1e-6)
    h = 1e-4 * L
    fd = -(solve(L + h)[0]["acc_rms"] - solve(L - h)[0]["acc_rms"]) / (2 * h)
    assert fd > 0 and lam == pytest.approx(fd, rel=1e-4)
