"""Tests of the LQ limit of active suspension against independent computations.

The Riccati and Lyapunov solutions against scipy.linalg; the closed-loop RMS
against the project's stationary evaluator run on a CasADi model of the LQ
feedback written here in absolute coordinates (its own road handling and Wk
filter); optimality of the gain against perturbed gains; the minimum of the
normalised cost against its first-order (KKT) conditions, a random sample of
LQ weights, and every passive, twin and PI design of a grid on Table 3 and on
a realistic car.
"""
from dataclasses import replace
import math

import casadi as ca
import numpy as np
import pandas as pd
import pytest
import scipy.linalg

from design.paper import WEIGHTS
from design.problem.cost import Weights, weighted_cost
from design.optimize.limits import (active_quarter_car, care, limit, lq, lyapunov,
                           passive_reference)
from design.evaluate.stationary import Stationary
from models import Model, PassiveParameters, active_pi, passive, twin
from models.model import OUTPUTS, quarter_car_outputs
from models.road import RandomRoad
from models.vehicles import Vehicle, vehicle
from models.weighting import wk_state_space

ROAD = RandomRoad()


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


CASES = [("table3", False, 1, 1, 1), ("table3", True, 1, 1, 1), ("compact", False, 1, 100, 1e-2),
         ("light_truck", True, 1, 1e-3, 10), ("smith_wang", False, 1e-3, 1, 1)]


@pytest.mark.parametrize("name, wk, a, d, s", CASES)
def test_riccati_matches_scipy(name, wk, a, d, s):
    ref = passive_reference(name, ROAD)
    w = _weights(ref, wk, a, d, s)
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
    W = M @ M.T + 1e-3 * np.eye(5)  # a joint weight on (z, u), positive definite
    Q, S, R = W[:4, :4], W[:4, 4:], W[4:, 4:]
    X = care(A, B, Q, R, S)
    np.testing.assert_allclose(X, scipy.linalg.solve_continuous_are(A, B, Q, R, s=S),
                               rtol=0, atol=1e-8 * np.abs(X).max())
    res = lq(damped, ROAD, {"acc": 1.0, "dtl": 1e-5, "sws": 1e3})
    assert np.isfinite(res.rms["dtl_rms"]) and res.rms["sws_rms"] > 0


def test_lyapunov_matches_scipy_also_for_a_defective_matrix():
    rng = np.random.default_rng(0)
    A = rng.standard_normal((6, 6)) - 4 * np.eye(6)
    Q = rng.standard_normal((6, 6))
    Q = Q @ Q.T
    np.testing.assert_allclose(lyapunov(A, Q), scipy.linalg.solve_continuous_lyapunov(A, -Q),
                               rtol=1e-10, atol=1e-12)
    J = -np.eye(4) + np.diag(np.ones(3), 1)  # a Jordan block: eigenvectors degenerate
    Q = np.eye(4)
    np.testing.assert_allclose(lyapunov(J, Q), scipy.linalg.solve_continuous_lyapunov(J, -Q),
                               rtol=1e-10, atol=1e-12)


def _feedback_model(v, K):
    """The LQ loop as a project Model, absolute states (xs, vs, xu, vu, xw[8]), input xo."""
    Aw, Bw, Cw, _ = wk_state_space()
    x = ca.SX.sym("x", 12)
    u = ca.SX.sym("u", 1)
    p = ca.SX.sym("p", 5)
    xs, vs, xu, vu = x[0], x[1], x[2], x[3]
    xw = x[4:]
    z = ca.vertcat(xu - xs, vs, u[0] - xu, vu, xw)
    fa = -ca.mtimes(ca.DM(K[None, :]), z)
    acc = fa / v.ms
    wheel_acc = (v.kt * (u[0] - xu) - fa) / v.mu
    xdot = ca.vertcat(vs, acc, vu, wheel_acc, ca.mtimes(ca.DM(Aw), xw) + ca.DM(Bw) * acc)
    y = ca.vertcat(*quarter_car_outputs(xs, xu, u[0], acc, wheel_acc, v.kt))
    f = ca.Function("lq_loop", [x, u, p], [xdot, y], ["x", "u", "p"], ["xdot", "y"])
    return Model("lq_loop", f, tuple(f"x{i}" for i in range(12)), ("xo",), OUTPUTS,
                 PassiveParameters.names(), v.passive())


@pytest.mark.parametrize("name, wk", [("table3", False), ("table3", True), ("suv", True)])
def test_closed_loop_rms_matches_the_projects_stationary_evaluator(name, wk):
    v = vehicle(name)
    ref = passive_reference(v, ROAD)
    res = lq(v, ROAD, _weights(ref, wk))
    m = _feedback_model(v, res.K)
    crit = Stationary(m, ROAD).criteria(m.p())
    for key in ("acc_rms", "acc_wk_rms", "dtl_rms", "sws_rms", "tire_deflection_rms"):
        assert res.rms[key] == pytest.approx(crit[key], rel=1e-8), key


def test_the_lq_gain_beats_every_perturbed_gain():
    """The LQ cost of u = -K z, from scipy's Lyapunov solver, rises for any nearby K."""
    ref = passive_reference("compact", ROAD)
    w = _weights(ref, False)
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


@pytest.mark.parametrize("name, measure", [("table3", "acc"), ("compact", "acc")])
def test_limit_satisfies_the_first_order_conditions(name, measure):
    """At the minimum of J = sum w_i y_i / r_i over the convex set of mean squares, the
    LQ weights on (y_i / r_i)^2 are proportional to w_i / (y_i / r_i) (dJ/d(y_i^2))."""
    ref = passive_reference(name, ROAD)
    lim = limit(name, ROAD, replace(WEIGHTS, measure=measure), reference=ref, grid=7)
    w = replace(WEIGHTS, measure=measure)
    ratio = {o: lim.best.rms[f"{o}_rms"] / ref[f"{o}_rms"] for o in ("acc", "dtl", "sws")}
    grad = {o: getattr(w, o) / ratio[o] for o in ratio}
    rho = {o: lim.rho[o] * ref[f"{o}_rms"] ** 2 for o in ratio}
    for o in ("dtl", "sws"):
        assert rho[o] / rho["acc"] == pytest.approx(grad[o] / grad["acc"], rel=2e-3), o
    # and no LQ weighting in a random sample does better
    rng = np.random.default_rng(7)
    for t in rng.uniform(-4, 4, size=(60, 2)):
        res = lq(name, ROAD, {"acc": 1 / ref["acc_rms"] ** 2, "dtl": 10 ** t[0] / ref["dtl_rms"]
                              ** 2, "sws": 10 ** t[1] / ref["sws_rms"] ** 2})
        assert weighted_cost(res.rms, ref, w) >= lim.cost - 1e-9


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


@pytest.mark.parametrize("name", ["table3", "compact"])
@pytest.mark.slow
def test_no_project_design_beats_the_limit(name):
    """Every design of the grid, on the stationary evaluator, costs at least the limit
    (Wk ACC, regularisation 1e-4); those within the reference car's travel and RMS
    body acceleration at least the limit under those two bounds."""
    v = vehicle(name)
    ref = passive_reference(v, ROAD)
    w = WEIGHTS
    free = limit(v, ROAD, w, reference=ref, grid=7)
    tight = limit(v, ROAD, w, reference=ref, sws_max=ref["sws_rms"], acc_max=ref["acc_rms"],
                  grid=5)
    assert tight.best.rms["sws_rms"] <= ref["sws_rms"] * (1 + 1e-6)
    assert tight.best.rms["acc_rms"] <= ref["acc_rms"] * (1 + 1e-6)
    assert tight.cost < 1.0  # the passive reference itself is such a design
    seen = 0
    for model, rows in _project_designs(v):
        crit = pd.DataFrame(Stationary(model, ROAD).criteria(np.array(rows)))
        crit = crit[crit["failure"] == ""]
        J = w.acc * crit["acc_wk_rms"] / ref["acc_wk_rms"] + w.dtl * crit["dtl_rms"] / \
            ref["dtl_rms"] + w.sws * crit["sws_rms"] / ref["sws_rms"]
        assert (J >= free.cost).all(), model.name
        within = (crit["sws_rms"] <= ref["sws_rms"]) & (crit["acc_rms"] <= ref["acc_rms"])
        assert (J[within] >= tight.cost).all(), model.name
        seen += len(crit)
    assert seen > 150


def test_the_wk_problem_is_singular_without_an_acceleration_bound():
    """With Wk-weighted ACC alone a smaller force weight always buys a lower cost with a
    larger force: the reason the limit is stated with acc_max."""
    ref = passive_reference("compact", ROAD)
    a, b = (limit("compact", ROAD, WEIGHTS, reference=ref, sws_max=ref["sws_rms"], regularisation=e,
                  grid=5) for e in (1e-2, 1e-4))
    assert b.cost < a.cost
    assert b.best.rms["force_rms"] > 2 * a.best.rms["force_rms"]
    assert b.best.rms["acc_rms"] > ref["acc_rms"]


def test_bad_input_is_refused():
    ref = passive_reference("table3", ROAD)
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
        limit("table3", ROAD, replace(WEIGHTS, measure="acc"), reference=ref, sws_max=1e-6, grid=3,
              span=1.0)
    with pytest.raises(ValueError, match="acc_max"):
        limit("table3", ROAD, WEIGHTS, reference=ref, acc_max=math.nan)
    with pytest.raises(ValueError, match="regularisation"):
        limit("table3", ROAD, WEIGHTS, reference=ref, regularisation=0.0)
    with pytest.raises(ValueError, match="Weights"):
        limit("table3", ROAD, weights={"acc": 1.0}, reference=ref)
    with pytest.raises(ValueError, match="not known"):
        lq("tractor", ROAD, {"acc": 1.0, "sws": 1.0})
