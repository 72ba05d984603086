"""Tests of the LQ limit of active suspension against independent computations.

The Riccati and Lyapunov solutions against scipy.linalg; their sensitivities
to the weights against central differences of scipy's; the closed-loop RMS
against the project's stationary evaluator run on a CasADi model of the LQ
feedback written here in absolute coordinates (its own road handling and Wk
filter); optimality of the gain against perturbed gains; the limit itself
against an independent search (``tests/reference.lq_limit``: the car from its
free-body diagrams, scipy's Riccati and Lyapunov solvers, SLSQP) at three
travel limits, one well below the passive car's, both ACC measures, on Table 3
and realistic cars, and at the fixed regularisations (converged and
monotone); its certificate against the first-order conditions and a random
sample of LQ weights; and every passive, twin and PI design of a grid on
Table 3 and on a realistic car against it.
"""
from dataclasses import field, make_dataclass, replace
import math

import casadi as ca
import numpy as np
import pandas as pd
import pytest
import scipy.linalg

import reference as independent
from design.evaluate.closed_form import road_intensity
from design.evaluate.stationary import Stationary
from design.optimize import limits as limits_module
from design.optimize.limits import (GAP, _Family, active_quarter_car, care, limit,
                                    lq, lyapunov, passive_reference)
from design.optimize.riccati import Lyapunov
from design.paper import WEIGHTS
from design.problem.cost import weighted_cost
from models import Model, active_pi, passive, twin
from models.model import OUTPUTS, quarter_car_outputs
from models.parameters import POSITIVE, ParameterSet
from models.road import RandomRoad
from models.vehicles import Vehicle, vehicle
from models.weighting import wk_state_space

ROAD = RandomRoad()
Q_ROAD = road_intensity(ROAD)
UNWEIGHTED = replace(WEIGHTS, measure="acc")
W = (WEIGHTS.acc, WEIGHTS.dtl, WEIGHTS.sws)


@pytest.fixture(scope="module")
def refs():
    """The reference passive car of each vehicle used here (its stationary criteria)."""
    return {n: passive_reference(n, ROAD) for n in ("table3", "compact", "light_truck", "suv",
                                                    "smith_wang")}


def _weights(ref, wk, acc=1.0, dtl=1.0, sws=1.0):
    if wk:
        return {"acc_wk": acc / ref["acc_wk_rms"] ** 2, "acc": 1e-3 / ref["acc_wk_rms"] ** 2,
                "dtl": dtl / ref["dtl_rms"] ** 2, "sws": sws / ref["sws_rms"] ** 2}
    return {"acc": acc / ref["acc_rms"] ** 2, "dtl": dtl / ref["dtl_rms"] ** 2,
            "sws": sws / ref["sws_rms"] ** 2}


def _lq_matrices(sys, weights, n):
    Q, S, R = np.zeros((n, n)), np.zeros((n, 1)), np.zeros((1, 1))
    for name, w in weights.items():
        c, d = sys["outputs"][name]
        Q += w * np.outer(c[:n], c[:n])
        S[:, 0] += w * c[:n] * d
        R += w * d * d
    return Q, S, R


# ------------------------------------------------------------ Riccati, Lyapunov

CASES = [("table3", False, 1, 1, 1), ("table3", True, 1, 1, 1), ("compact", False, 1, 100, 1e-2),
         ("light_truck", True, 1, 1e-3, 10), ("smith_wang", False, 1e-3, 1, 1)]


@pytest.mark.parametrize("name, wk, a, d, s", CASES)
def test_riccati_matches_scipy(refs, name, wk, a, d, s):
    w = _weights(refs[name], wk, a, d, s)
    res = lq(name, ROAD, w)
    sys = active_quarter_car(name, ROAD)
    n = res.X.shape[0]
    assert n == (12 if wk else 4)
    Q, S, R = _lq_matrices(sys, w, n)
    X = scipy.linalg.solve_continuous_are(sys["A"][:n, :n], sys["B"][:n], Q, R, s=S)
    np.testing.assert_allclose(res.X, X, rtol=0, atol=1e-8 * np.abs(X).max())
    # the optimal cost q G'XG equals the weighted sum of the closed-loop mean squares
    ms = sum(wt * res.rms[f"{o}_rms"] ** 2 for o, wt in w.items())
    assert res.lq_cost == pytest.approx(ms, rel=1e-8)
    P = scipy.linalg.solve_continuous_lyapunov(sys["A"] - sys["B"] @ res.K[None, :],
                                               -sys["q"] * sys["G"] @ sys["G"].T)
    np.testing.assert_allclose(res.P, P, rtol=0, atol=1e-8 * np.abs(P).max())


def test_riccati_with_cross_weight_and_tyre_damping():
    damped = Vehicle("damped", 250.0, 35.0, 150e3, "test", 14e3, 1.1e3, ct=300.0)
    sys = active_quarter_car(damped, ROAD)
    A, B = sys["A"][:4, :4], sys["B"][:4]
    rng = np.random.default_rng(3)
    M = rng.standard_normal((5, 5))
    Wj = M @ M.T + 1e-3 * np.eye(5)  # a joint weight on (z, u), positive definite
    Q, S, R = Wj[:4, :4], Wj[:4, 4:], Wj[4:, 4:]
    X = care(A, B, Q, R, S)
    np.testing.assert_allclose(X, scipy.linalg.solve_continuous_are(A, B, Q, R, s=S),
                               rtol=0, atol=1e-8 * np.abs(X).max())
    res = lq(damped, ROAD, {"acc": 1.0, "dtl": 1e-5, "sws": 1e3})
    assert np.isfinite(res.rms["dtl_rms"]) and res.rms["sws_rms"] > 0


def test_lyapunov_matches_scipy_also_for_a_defective_matrix():
    """Both equations, by diagonalisation and (a Jordan block, an ill-conditioned
    eigenbasis) by the matrix sign function."""
    rng = np.random.default_rng(0)
    J = -np.eye(4) + np.diag(np.ones(3), 1)  # a Jordan block: eigenvectors degenerate
    graded = np.diag([-1e-3, -1.0, -1e4, -1e6]) + 100 * np.triu(rng.standard_normal((4, 4)), 1)
    for A in (rng.standard_normal((6, 6)) - 4 * np.eye(6), J, graded):
        Q = rng.standard_normal(A.shape)
        Q = Q @ Q.T
        L = Lyapunov(A)
        for got, want in ((L.solve(Q), scipy.linalg.solve_continuous_lyapunov(A, -Q)),
                          (L.adjoint(Q), scipy.linalg.solve_continuous_lyapunov(A.T, -Q)),
                          (L._sign(Q), scipy.linalg.solve_continuous_lyapunov(A, -Q)),
                          (L._sign(Q, adjoint=True),
                           scipy.linalg.solve_continuous_lyapunov(A.T, -Q)),
                          (lyapunov(A, Q), scipy.linalg.solve_continuous_lyapunov(A, -Q))):
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * np.abs(want).max())
    assert not Lyapunov(J).diagonal  # the sign function's case


@pytest.mark.parametrize("name, measure", [("compact", "acc"), ("table3", "acc_wk")])
def test_sensitivities_match_central_differences_of_scipy(refs, name, measure):
    """dn/drho (module section 4) against central differences of the mean squares
    from scipy's Riccati and Lyapunov solvers on the car built by hand; the matrix is
    the Hessian of the concave LQ value: symmetric, negative semidefinite, rho in its
    null space (V is homogeneous of degree 1)."""
    ref, v = refs[name], vehicle(name)
    wk = measure == "acc_wk"
    names = [measure, "dtl", "sws"] + (["acc"] if wk else [])
    scales = [ref[f"{measure}_rms"], ref["dtl_rms"], ref["sws_rms"]] + (
        [ref["acc_wk_rms"]] if wk else [])
    fam = _Family(name, ROAD, names, scales)
    rho = np.array([1.0, 0.3, 2.0] + ([1e-3] if wk else []))
    pt = fam.point(rho)
    H = fam.hessian(pt)
    A, B, G, rows = independent.active_quarter_car(v.ms, v.mu, v.kt, wk)
    C = np.array([rows[o][0] / s for o, s in zip(names, scales)])
    d = np.array([rows[o][1] / s for o, s in zip(names, scales)])

    def n_of(r):
        Q, S = (C.T * r) @ C, C.T @ (r * d)
        R = np.array([[r @ d ** 2]])
        X = scipy.linalg.solve_continuous_are(A, B, Q, R, s=S[:, None])
        K = np.linalg.solve(R, B.T @ X + S[None, :])
        P = scipy.linalg.solve_continuous_lyapunov(A - B @ K, -Q_ROAD * G @ G.T)
        Ch = C - d[:, None] * K
        return np.einsum("in,nm,im->i", Ch, P, Ch)
    np.testing.assert_allclose(pt["n"], n_of(rho), rtol=1e-8)
    fd = np.empty_like(H)
    for j in range(len(rho)):
        h = 1e-3 * rho[j]  # truncation O(h^2) ~ 1e-7; scipy's rounding / h below it
        e = np.zeros(len(rho))
        e[j] = h
        fd[:, j] = (n_of(rho + e) - n_of(rho - e)) / (2 * h)
    np.testing.assert_allclose(H, fd, rtol=1e-5, atol=1e-5 * np.abs(fd).max())
    assert np.abs(fam.hessian(pt) - fam.hessian(pt).T).max() <= 1e-12 * np.abs(H).max()
    assert np.linalg.eigvalsh(H).max() <= 1e-9 * np.abs(H).max()
    assert np.abs(H @ rho).max() <= 1e-8 * np.abs(H).max() * np.abs(rho).max()


def _feedback_model():
    """The LQ loop as a project Model, absolute states (xs, vs, xu, vu, xw[8]), input
    xo, parameters ms, mu, kt and the gain K0..K11: one model for every gain and car."""
    Aw, Bw, Cw, _ = wk_state_space()
    names = ("ms", "mu", "kt") + tuple(f"K{i}" for i in range(12))
    x, u, p = ca.SX.sym("x", 12), ca.SX.sym("u", 1), ca.SX.sym("p", len(names))
    ms, mu, kt, K = p[0], p[1], p[2], p[3:]
    xs, vs, xu, vu, xw = x[0], x[1], x[2], x[3], x[4:]
    z = ca.vertcat(xu - xs, vs, u[0] - xu, vu, xw)
    fa = -ca.dot(K, z)
    acc, wheel_acc = fa / ms, (kt * (u[0] - xu) - fa) / mu
    xdot = ca.vertcat(vs, acc, vu, wheel_acc, ca.mtimes(ca.DM(Aw), xw) + ca.DM(Bw) * acc)
    y = ca.vertcat(*quarter_car_outputs(xs, xu, u[0], acc, wheel_acc, kt))
    f = ca.Function("lq_loop", [x, u, p], [xdot, y], ["x", "u", "p"], ["xdot", "y"])
    v = vehicle("table3")  # defaults: a stabilising gain (LQ with unit weights) on Table 3
    K0 = lq(v, ROAD, {"acc": 1.0, "dtl": 1e-6, "sws": 1e4}).K
    defaults = dict(zip(names, [v.ms, v.mu, v.kt, *K0]))
    cls = make_dataclass("LoopParameters",
                         [(n, float, field(default=float(defaults[n]))) for n in names],
                         bases=(ParameterSet,), frozen=True,
                         namespace={"_rules": {n: POSITIVE for n in names[:3]}})
    return Model("lq_loop", f, tuple(f"x{i}" for i in range(12)), ("xo",), OUTPUTS, names,
                 cls())


def test_closed_loop_rms_matches_the_projects_stationary_evaluator(refs):
    """Unweighted and Wk LQ gains on Table 3 and a Wk gain on the SUV: one model
    with the gain and the car as parameters, one stationary evaluator."""
    m = _feedback_model()
    st = Stationary(m, ROAD)
    for name, wk in (("table3", False), ("table3", True), ("suv", True)):
        v = vehicle(name)
        res = lq(v, ROAD, _weights(refs[name], wk))
        crit = st.criteria(np.r_[v.ms, v.mu, v.kt, res.K])
        for key in ("acc_rms", "acc_wk_rms", "dtl_rms", "sws_rms", "tire_deflection_rms"):
            assert res.rms[key] == pytest.approx(crit[key], rel=1e-8), (name, wk, key)


def test_the_lq_gain_beats_every_perturbed_gain(refs):
    """The LQ cost of u = -K z, from scipy's Lyapunov solver, rises for any nearby K."""
    w = _weights(refs["compact"], False)
    res = lq("compact", ROAD, w)
    sys = active_quarter_car("compact", ROAD)
    A, B, G, q = sys["A"][:4, :4], sys["B"][:4], sys["G"][:4], sys["q"]
    Q, S, R = _lq_matrices(sys, w, 4)

    def cost(K):
        Acl = A - B @ K[None, :]
        if np.linalg.eigvals(Acl).real.max() >= 0:
            return math.inf
        P = scipy.linalg.solve_continuous_lyapunov(Acl, -q * G @ G.T)
        return float(np.trace((Q - S @ K[None] - K[:, None] @ S.T + K[:, None] @ R @ K[None])
                              @ P))

    K = res.K[:4]
    best = cost(K)
    assert best == pytest.approx(res.lq_cost, rel=1e-8)
    rng = np.random.default_rng(1)
    for _ in range(40):
        dK = rng.standard_normal(4) * np.abs(K) * 1e-2
        assert cost(K + dK) > best


# ------------------------------------------------------------------- the limit

LIMIT_CASES = [  # (vehicle, ACC measure, travel limit / the passive car's, acc_max / its)
    ("table3", "acc", 0.5, None), ("table3", "acc", 0.763, None), ("table3", "acc", 1.0, None),
    ("compact", "acc", 0.5, None), ("compact", "acc", 0.8, None), ("compact", "acc", 1.0, None),
    ("compact", "acc_wk", 0.6, 1.4), ("compact", "acc_wk", 0.8, 1.0),
    ("compact", "acc_wk", 1.0, 1.0), ("light_truck", "acc_wk", 1.0, 1.0)]


def _log_weights(lim, ref, measure):
    """log10 of the limit's weights on the normalised mean squares (DTL, SWS, force)."""
    keys = [("dtl", "dtl_rms"), ("sws", "sws_rms")] + (
        [("acc", "acc_wk_rms")] if measure == "acc_wk" else [])
    return np.array([math.log10(lim.rho[k] * ref[r] ** 2) for k, r in keys])


def _scipy_mean_squares(v, ref, measure, theta, eps=None):
    """Normalised mean squares of the LQ controller of log10 weights ``theta`` (and the
    force weight ``eps`` if given), by scipy on the car built by hand (ACC, DTL, SWS,
    and the unweighted ACC)."""
    wk = measure == "acc_wk"
    A, B, G, rows = independent.active_quarter_car(v.ms, v.mu, v.kt, wk)
    names = [measure, "dtl", "sws"] + (["acc"] if wk else [])
    scales = [ref[f"{measure}_rms"], ref["dtl_rms"], ref["sws_rms"]] + (
        [ref["acc_wk_rms"]] if wk else [])
    C = np.array([rows[o][0] / s for o, s in zip(names, scales)])
    d = np.array([rows[o][1] / s for o, s in zip(names, scales)])
    rho = np.r_[1.0, 10.0 ** np.asarray(theta)] if eps is None else np.r_[
        1.0, 10.0 ** np.asarray(theta)[:2], eps]
    Q, S, R = (C.T * rho) @ C, C.T @ (rho * d), np.array([[rho @ d ** 2]])
    X = scipy.linalg.solve_continuous_are(A, B, Q, R, s=S[:, None])
    K = np.linalg.solve(R, B.T @ X + S[None, :])
    P = scipy.linalg.solve_continuous_lyapunov(A - B @ K, -Q_ROAD * G @ G.T)
    Ch = C - d[:, None] * K
    return np.einsum("in,nm,im->i", Ch, P, Ch)


def _independent(v, ref, measure, sws_max, acc_max, eps, theta):
    """``tests/reference.lq_limit`` from a generic start, and where that does not reach
    1e-6 of the limit's cost also from half a decade off the limit's weights."""
    generic = (0.0, 0.0, -4.0)
    J, _ = independent.lq_limit(v.ms, v.mu, v.kt, Q_ROAD, ref, W, measure, sws_max, acc_max,
                                eps, starts=[generic])
    ours = float(W @ np.sqrt(_scipy_mean_squares(v, ref, measure, theta, eps)[:3]))
    if abs(J / ours - 1) > 1e-6:
        near = theta + np.array([0.5, -0.5, 0.5])[:len(theta)]
        J = min(J, independent.lq_limit(v.ms, v.mu, v.kt, Q_ROAD, ref, W, measure, sws_max,
                                        acc_max, eps, starts=[near])[0])
    return J


@pytest.mark.parametrize("name, measure, travel, acc", LIMIT_CASES)
def test_limit_matches_an_independent_search(refs, name, measure, travel, acc):
    """limit() against SLSQP on scipy's Riccati and Lyapunov solutions of the car built
    by hand (``tests/reference.lq_limit``), from a generic start and from one half a
    decade off in every weight: the same J to 1e-6 and nothing lower beyond 1e-9; and its
    certificate: (KKT) to 1e-8 also in scipy's mean squares at its weights, the
    multipliers of the active limits >= 0 (sensitivities <= 0), the limits met."""
    ref, v = refs[name], vehicle(name)
    weights = replace(WEIGHTS, measure=measure)
    sws_max = travel * ref["sws_rms"]
    acc_max = None if acc is None else acc * ref["acc_rms"]
    lim = limit(name, ROAD, weights, reference=ref, sws_max=sws_max, acc_max=acc_max)
    theta = _log_weights(lim, ref, measure)
    J = _independent(v, ref, measure, sws_max, acc_max, None, theta)
    assert lim.cost == pytest.approx(J, rel=1e-6)
    assert lim.cost <= J * (1 + 1e-9)
    assert lim.kkt <= 1e-8 and lim.convergence["decrement"] <= 1e-12
    n = _scipy_mean_squares(v, ref, measure, theta)
    grad = np.array(W) / np.sqrt(n[:3])  # dJ/dn up to a common factor 1/2
    assert 10 ** theta[0] / 1.0 == pytest.approx(grad[1] / grad[0], rel=1e-6)  # (KKT), DTL
    if "sws_max" not in lim.active:
        assert 10 ** theta[1] == pytest.approx(grad[2] / grad[0], rel=1e-6)
    else:  # the travel limit's multiplier rho_sws / c - dJ/dn_sws >= 0
        assert 10 ** theta[1] >= grad[2] / grad[0] * (1 - 1e-6)
    assert all(s <= 1e-9 for s in lim.sensitivity.values())
    assert lim.best.rms["sws_rms"] <= sws_max * (1 + 1e-9)
    if acc_max is not None:
        assert lim.best.rms["acc_rms"] <= acc_max * (1 + 1e-9)
    for k in lim.active:  # met with equality
        got, top = (lim.best.rms["sws_rms"], sws_max) if k == "sws_max" else (
            lim.best.rms["acc_rms"], acc_max)
        assert got == pytest.approx(top, rel=1e-8)
    assert lim.cost == pytest.approx(weighted_cost(lim.best.rms, ref, weights), rel=1e-12)


def test_limit_on_the_soft_tyre_with_tiny_force_weights(refs):
    """Table 3, Wk ACC at 0.02 m (the issue's case; the soft tyre makes the cost
    nearly flat in the force weight, where SLSQP stalls short of the minimum): the
    certificate holds in scipy's mean squares at the limit's weights, and SLSQP from
    0.3 decades off them finds nothing lower beyond 1e-9."""
    ref, v = refs["table3"], vehicle("table3")
    lim = limit("table3", ROAD, WEIGHTS, reference=ref, sws_max=0.02, acc_max=ref["acc_rms"])
    assert lim.active == ("sws_max", "acc_max") and lim.kkt <= 1e-8
    theta = _log_weights(lim, ref, "acc_wk")
    J, _ = independent.lq_limit(v.ms, v.mu, v.kt, Q_ROAD, ref, W, "acc_wk", 0.02,
                                ref["acc_rms"], starts=[theta + 0.3])
    assert lim.cost <= J * (1 + 1e-9)
    n = _scipy_mean_squares(v, ref, "acc_wk", theta)
    grad = np.array(W) / np.sqrt(n[:3])
    assert 10 ** theta[0] == pytest.approx(grad[1] / grad[0], rel=1e-6)
    assert n[2] == pytest.approx((0.02 / ref["sws_rms"]) ** 2, rel=1e-7)
    assert n[3] == pytest.approx((ref["acc_rms"] / ref["acc_wk_rms"]) ** 2, rel=1e-6)


def test_no_lq_weighting_in_a_random_sample_does_better(refs):
    """At the limit (unweighted ACC, no travel limit) the weight ratios meet (KKT); no
    LQ weighting of a random sample costs less."""
    ref = refs["table3"]
    lim = limit("table3", ROAD, UNWEIGHTED, reference=ref)
    ratio = {o: lim.best.rms[f"{o}_rms"] / ref[f"{o}_rms"] for o in ("acc", "dtl", "sws")}
    grad = {o: getattr(UNWEIGHTED, o) / ratio[o] for o in ratio}
    rho = {o: lim.rho[o] * ref[f"{o}_rms"] ** 2 for o in ratio}
    for o in ("dtl", "sws"):
        assert rho[o] / rho["acc"] == pytest.approx(grad[o] / grad["acc"], rel=1e-8), o
    rng = np.random.default_rng(7)
    for t in rng.uniform(-4, 4, size=(60, 2)):
        res = lq("table3", ROAD, {"acc": 1 / ref["acc_rms"] ** 2, "dtl": 10 ** t[0] /
                                  ref["dtl_rms"] ** 2, "sws": 10 ** t[1] / ref["sws_rms"] ** 2})
        assert weighted_cost(res.rms, ref, UNWEIGHTED) >= lim.cost - 1e-12


def test_fixed_regularisations_are_converged_and_monotone(refs):
    """The Wk limits without an acceleration limit at the study's regularisations
    (Table 3 at 0.02 m, the issue's case): each equals scipy's search at that force
    weight to 1e-6, and a smaller weight costs less (module section 6)."""
    ref, v = refs["table3"], vehicle("table3")
    costs = []
    for eps in (1e-2, 1e-4, 1e-6):
        lim = limit("table3", ROAD, WEIGHTS, reference=ref, sws_max=0.02, regularisation=eps)
        theta = _log_weights(lim, ref, "acc")  # DTL, SWS
        J = _independent(v, ref, "acc_wk", 0.02, None, eps, theta)
        assert lim.cost == pytest.approx(J, rel=1e-6) and lim.cost <= J * (1 + 1e-8)
        assert lim.regularisation == eps and lim.convergence["decrement"] <= 1e-12
        costs.append(lim.cost)
    assert costs[0] > costs[1] > costs[2]


def test_an_acceleration_limit_that_binds_at_no_weight_is_within_the_gap(refs):
    """Table 3, Wk ACC, the reference car's travel and acceleration: the acceleration
    limit binds at no force weight above the floor (the soft tyre: J falls and the
    force grows slowly as the weight falls), so the limit is the floor's controller;
    its gap, estimated from the weights 100 and 10^4 times the floor, is below GAP, and
    the floor's controller meets acc_max and equals scipy's search at that weight."""
    ref, v = refs["table3"], vehicle("table3")
    lim = limit("table3", ROAD, WEIGHTS, reference=ref, sws_max=ref["sws_rms"],
                acc_max=ref["acc_rms"])
    assert lim.active == ("sws_max",) and lim.regularisation == 1e-9
    assert 0 < lim.convergence["gap"] <= GAP
    assert lim.best.rms["acc_rms"] < ref["acc_rms"]
    theta = _log_weights(lim, ref, "acc")  # DTL, SWS
    J, _ = independent.lq_limit(v.ms, v.mu, v.kt, Q_ROAD, ref, W, "acc_wk", ref["sws_rms"],
                                eps=1e-9, starts=[theta + [0.3, -0.3]])
    assert lim.cost <= J * (1 + 1e-8)  # scipy's search finds nothing lower
    # the same limit with a tighter acc_max that binds costs at least as much
    tight = limit("table3", ROAD, WEIGHTS, reference=ref, sws_max=ref["sws_rms"],
                  acc_max=0.6 * ref["acc_rms"])
    assert tight.active == ("sws_max", "acc_max") and tight.kkt <= 1e-8
    assert tight.cost >= lim.cost * (1 - GAP)


def _project_designs(v):
    """(model, parameter rows) of a grid of passive, twin and PI designs on ``v``."""
    c = np.geomspace(0.3, 4, 6) * v.c1
    k = np.geomspace(0.3, 4, 6) * v.k1
    passive_rows = [passive().p(v.passive(c1=a, k1=b)) for a in c for b in k]
    twin_rows = [twin().p(v.twin(c1=a, k1=b, c2=a2, k2=b2)) for a in c[::2] for b in k[::2]
                 for a2 in c[::2] for b2 in k[::2]]
    pi = active_pi("skyhook")
    pi_rows = [pi.p(v.active(c1=a, k1=b, kp=kp, ki=ki)) for a in c[::2] for b in k[::2]
               for kp in (0.0, 200.0, 505.0) for ki in (500.0, 1904.0, 6000.0)]
    return [(passive(), passive_rows), (twin(), twin_rows), (pi, pi_rows)]


def test_no_project_design_beats_the_limit(refs):
    """Every design of a grid on Table 3 and the compact car, on the stationary
    evaluator, costs at least the limit (Wk ACC, regularisation 1e-4); those within the
    reference car's travel and RMS body acceleration at least the limit under those
    two bounds."""
    w = WEIGHTS
    evaluators = {m.name: Stationary(m, ROAD) for m in (passive(), twin(),
                                                         active_pi("skyhook"))}
    for name in ("table3", "compact"):
        v, ref = vehicle(name), refs[name]
        free = limit(v, ROAD, w, reference=ref)
        tight = limit(v, ROAD, w, reference=ref, sws_max=ref["sws_rms"],
                      acc_max=ref["acc_rms"])
        assert tight.best.rms["sws_rms"] <= ref["sws_rms"] * (1 + 1e-9)
        assert tight.best.rms["acc_rms"] <= ref["acc_rms"] * (1 + 1e-9)
        assert tight.cost < 1.0  # the passive reference itself is such a design
        seen = 0
        for model, rows in _project_designs(v):
            crit = pd.DataFrame(evaluators[model.name].criteria(np.array(rows)))
            crit = crit[crit["failure"] == ""]
            J = w.acc * crit["acc_wk_rms"] / ref["acc_wk_rms"] + w.dtl * crit["dtl_rms"] / \
                ref["dtl_rms"] + w.sws * crit["sws_rms"] / ref["sws_rms"]
            assert (J >= free.cost).all(), (name, model.name)
            within = (crit["sws_rms"] <= ref["sws_rms"]) & (crit["acc_rms"] <= ref["acc_rms"])
            assert (J[within] >= tight.cost).all(), (name, model.name)
            seen += len(crit)
        assert seen > 150


def test_the_wk_problem_is_singular_without_an_acceleration_bound(refs):
    """With Wk-weighted ACC alone a smaller force weight always buys a lower cost with a
    larger force: the reason the limit is stated with acc_max."""
    ref = refs["compact"]
    a, b = (limit("compact", ROAD, WEIGHTS, reference=ref, sws_max=ref["sws_rms"],
                  regularisation=e) for e in (1e-2, 1e-4))
    assert b.cost < a.cost
    assert b.best.rms["force_rms"] > 2 * a.best.rms["force_rms"]
    assert b.best.rms["acc_rms"] > ref["acc_rms"]


def test_bad_input_is_refused(refs, monkeypatch):
    ref = refs["table3"]
    with pytest.raises(ValueError, match="unknown output"):
        lq("table3", ROAD, {"acc": 1.0, "sws": 1.0, "heave": 1.0})
    with pytest.raises(ValueError, match="weight of dtl"):
        lq("table3", ROAD, {"acc": 1.0, "sws": 1.0, "dtl": -1.0})
    with pytest.raises(ValueError, match="working space"):
        lq("table3", ROAD, {"acc": 1.0, "dtl": 1.0})
    with pytest.raises(ValueError, match="force must be weighted"):
        lq("table3", ROAD, {"acc_wk": 1.0, "sws": 1.0})
    with pytest.raises(ValueError, match="positive definite"):
        care(np.eye(2), np.ones((2, 1)), np.eye(2), np.zeros((1, 1)))
    with pytest.raises(ValueError, match="imaginary axis"):
        care(np.zeros((2, 2)), np.array([[0.0], [1.0]]), np.zeros((2, 2)), np.eye(1))
    with pytest.raises(ValueError, match="f0"):
        lq("table3", RandomRoad(f0=0.1), {"acc": 1.0, "sws": 1.0})
    with pytest.raises(ValueError, match="sws_max"):
        limit("table3", ROAD, WEIGHTS, reference=ref, sws_max=-1.0)
    with pytest.raises(ValueError, match="meets sws_max"):
        limit("table3", ROAD, UNWEIGHTED, reference=ref, sws_max=1e-6, span=1.0)
    with pytest.raises(ValueError, match="meets acc_max .* together with sws_max"):  # force
        limit("compact", ROAD, WEIGHTS, reference=refs["compact"],
              sws_max=0.5 * refs["compact"]["sws_rms"], acc_max=refs["compact"]["acc_rms"])
    with pytest.raises(ValueError, match="acc_max"):
        limit("table3", ROAD, WEIGHTS, reference=ref, acc_max=math.nan)
    with pytest.raises(ValueError, match="regularisation"):
        limit("table3", ROAD, WEIGHTS, reference=ref, regularisation=0.0)
    with pytest.raises(ValueError, match="floor"):
        limit("table3", ROAD, WEIGHTS, reference=ref, floor=-1.0)
    with pytest.raises(ValueError, match="ACC weight"):
        limit("table3", ROAD, replace(WEIGHTS, acc=0.0), reference=ref)
    with pytest.raises(ValueError, match="Weights"):
        limit("table3", ROAD, weights={"acc": 1.0}, reference=ref)
    with pytest.raises(ValueError, match="not known"):
        lq("tractor", ROAD, {"acc": 1.0, "sws": 1.0})
    monkeypatch.setattr(limits_module, "GAP", 1e-15)  # a gap it cannot certify: refused
    with pytest.raises(ValueError, match="binds at no force weight"):
        limit("table3", ROAD, WEIGHTS, reference=ref, sws_max=ref["sws_rms"],
              acc_max=ref["acc_rms"])
