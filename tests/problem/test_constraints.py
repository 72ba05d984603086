"""Constraints on any criterion, design quantities as criteria, and multipliers as
sensitivities, through Problem and minimize (both evaluators, both methods).

References: closed forms (the static stiffness of springs in series, the sag,
the static tire load), finite differences of the optimum in the limit and in a
bound, and the other optimiser."""
import math

import numpy as np
import pytest

from design.evaluate.design_criteria import NOT_DIFFERENTIABLE, QUANTITIES
from design.optimize.nlp import scaled_parameters, symbolic_criteria
from design.optimize.methods import agreement, minimize
from design.paper import RANDOM, TABLE5_BOUNDS, twin_problem
from models.parameters import GRAVITY

WIDE = dict(TABLE5_BOUNDS, c1=(300.0, 5000.0), c2=(300.0, 5000.0))
SWS = 0.02


def constrained(limit=SWS, bounds=WIDE):
    return twin_problem(RANDOM, stationary=True, bounds=bounds, objective="acc_wk_rms",
                        constraints=[("sws_rms", "<=", limit)])


@pytest.fixture(scope="module")
def ipopt():
    return minimize(constrained(), "ipopt")


def test_design_quantities_are_criteria_with_closed_forms():
    p = twin_problem(RANDOM, stationary=True)
    X = np.array([[1000.0, 20000.0, 1500.0, 30000.0], [900.0, 15000.0, 900.0, 40000.0]])
    fr = p.evaluate(X)
    assert set(QUANTITIES) <= set(fr.columns) and set(QUANTITIES) <= set(p.criteria_names)
    k1, k2 = X[:, 1], X[:, 3]
    ks = k1 * k2 / (k1 + k2)                                  # springs in series
    np.testing.assert_allclose(fr["static_stiffness"], ks, rtol=1e-12)
    ms, mu = p.params.ms, p.params.mu
    np.testing.assert_allclose(fr["static_sag"], ms * GRAVITY / ks, rtol=1e-12)
    np.testing.assert_allclose(fr["tire_load_margin"],
                               (ms + mu) * GRAVITY / 3 - fr["dtl_rms"], rtol=1e-12)
    # the batched modes against the per-design eigen-analysis of design.evaluate.quantities
    from design.evaluate.quantities import modes
    for i, P in enumerate(p.full(X)):
        m = modes(p.model, P)
        for k in ("body_frequency", "body_damping", "wheel_frequency", "wheel_damping"):
            assert fr[k].iloc[i] == pytest.approx(m[k], rel=1e-10)


def test_an_overdamped_mode_has_no_frequency():
    """A strong skyhook (ki = 5000 N s/m) overdamps the body: no complex pair, nan."""
    from design.paper import TABLE6, pi_problem
    from design.evaluate.quantities import modes
    p = pi_problem(RANDOM, {k: v[1] for k, v in TABLE6.items()}, stationary=True)
    X = np.array([[0.0, 5000.0], [0.0, 50.0]])
    fr = p.evaluate(X)
    for i, P in enumerate(p.full(X)):
        m = modes(p.model, P)
        for k in ("body_frequency", "body_damping", "wheel_frequency", "wheel_damping"):
            assert fr[k].iloc[i] == pytest.approx(m[k], rel=1e-10, nan_ok=True)
    assert math.isnan(fr["body_frequency"].iloc[0]) and fr["body_frequency"].iloc[1] > 0


def test_symbolic_quantities_match_numeric_and_finite_differences():
    import casadi as ca
    p = twin_problem(RANDOM, stationary=True)
    s, full = scaled_parameters(p)
    sym = symbolic_criteria(p, full, p.x0)
    names = [n for n in QUANTITIES if n not in NOT_DIFFERENTIABLE]
    assert not set(NOT_DIFFERENTIABLE) & set(sym.criteria)
    F = ca.Function("q", [s], [ca.vertcat(*[sym.criteria[n] for n in names])])
    J = ca.Function("j", [s], [ca.jacobian(F(s), s)])
    z = np.array([0.3, 0.4, 0.6, 0.2])
    num = p.evaluate(p.from_unit(z)[None, :]).iloc[0]
    np.testing.assert_allclose(np.asarray(F(z)).ravel(), [num[n] for n in names], rtol=1e-9)
    h = 1e-6
    fd = np.column_stack([(np.asarray(F(z + h * e)) - np.asarray(F(z - h * e))).ravel() / (2 * h)
                          for e in np.eye(4)])
    np.testing.assert_allclose(np.asarray(J(z)), fd, rtol=1e-5, atol=1e-6 * np.abs(fd).max())


def test_ipopt_refuses_a_damped_mode_and_the_es_takes_it():
    p = twin_problem(RANDOM, stationary=True, objective="acc_wk_rms",
                     constraints=[("body_damping", ">=", 0.3)])
    with pytest.raises(ValueError, match="not differentiable.*method='es'"):
        minimize(p, "ipopt")
    r = minimize(p, "es", max_generations=15)
    assert r.criteria["body_damping"] >= 0.3 and r.feasible


@pytest.mark.slow
def test_constrained_twin_es_and_ipopt_agree_constraint_active(ipopt):
    """min ACC (Wk) s.t. sws_rms <= 0.02 m, dampers 300..5000 N s/m."""
    r = ipopt
    assert r.success and r.feasible
    assert r.criteria["sws_rms"] == pytest.approx(SWS, rel=1e-6)     # active
    free = minimize(twin_problem(RANDOM, stationary=True, bounds=WIDE,
                                 objective="acc_wk_rms"), "ipopt")
    assert free.criteria["sws_rms"] > SWS * 1.05 and free.fun < r.fun  # it binds
    es = minimize(constrained(), "es", seed=1, restarts=4, max_generations=150)
    assert es.feasible and es.max_violation == 0
    a = agreement(constrained(), r, es, rtol=1e-3, xtol=1.0)
    assert a["cost_rel_diff"] < 1e-3, a["verdict"]


def test_multiplier_is_the_derivative_of_the_optimum_in_the_limit(ipopt):
    lam = ipopt.sensitivities[f"sws_rms <= {SWS:g}"]
    h = 2e-5
    up, down = (minimize(constrained(SWS + d), "ipopt").fun for d in (h, -h))
    fd = -(up - down) / (2 * h)                       # fall per metre of relaxation
    assert lam > 0 and lam == pytest.approx(fd, rel=1e-3)


def test_bound_multiplier_in_physical_units_against_a_finite_difference(ipopt):
    """k1 sits at its lower bound: relaxing it by dk (N/m) lowers ACC by lam dk."""
    assert ipopt.active_bounds.get("k1") == "lower"
    lo = WIDE["k1"][0]
    lam = ipopt.sensitivities[f"k1 >= {lo:g}"]
    dk = 100.0
    wider = minimize(constrained(bounds=dict(WIDE, k1=(lo - dk, WIDE["k1"][1]))), "ipopt",
                     x0=ipopt.x)
    fd = (ipopt.fun - wider.fun) / dk
    assert lam > 0 and lam == pytest.approx(fd, rel=2e-2)   # one-sided: O(dk) curvature


def test_infeasible_problem_says_so_with_the_smallest_violation():
    p = constrained(limit=1e-4)
    for method, kw in (("ipopt", {}), ("es", {"max_generations": 10})):
        r = minimize(p, method, **kw)
        assert not r.success and not r.feasible and "infeasible" in r.message
        assert r.max_violation == pytest.approx(r.criteria["sws_rms"] - 1e-4)


def test_infeasible_run_stopped_by_its_callback_is_not_a_success():
    """A callback's stop does not hide the infeasibility (both ES drivers share it)."""
    r = minimize(constrained(limit=1e-4), "es", max_generations=10, callback=lambda row: True)
    assert r.nit == 1 and not r.success and "callback" in r.message
    assert "infeasible" in r.message


def test_time_domain_constrained_nlp_from_the_quadratures():
    sc = RANDOM.replace(horizon=1.0, dt=2e-3)
    free = minimize(twin_problem(sc, N=5, objective="acc_wk_rms"), "ipopt")
    lim = 0.97 * free.criteria["sws_rms"]
    p = twin_problem(sc, N=5, objective="acc_wk_rms", constraints=[("sws_rms", "<=", lim)])
    r = minimize(p, "ipopt")
    assert r.success and r.feasible and r.max_gap < 1e-8
    assert r.criteria["sws_rms"] == pytest.approx(lim, rel=1e-6)   # simulated, active
    assert r.fun > free.fun
    h = 1e-3 * lim
    up, down = (minimize(twin_problem(sc, N=5, objective="acc_wk_rms",
                                      constraints=[("sws_rms", "<=", lim + d)]), "ipopt",
                         x0=r.x).fun for d in (h, -h))
    assert r.sensitivities[f"sws_rms <= {lim:g}"] == pytest.approx(-(up - down) / (2 * h),
                                                                  rel=1e-4)


def test_tire_load_margin_constraint_is_the_three_sigma_rule():
    ms_mu_g = (RANDOM and twin_problem(RANDOM, stationary=True).model.static_load(
        twin_problem(RANDOM, stationary=True).p0))
    p = twin_problem(RANDOM.replace(road_class="E"), stationary=True, bounds=WIDE,
                     objective="acc_wk_rms", constraints=[("tire_load_margin", ">=", 0.0)])
    r = minimize(p, "ipopt")
    assert r.feasible
    assert 3 * r.criteria["dtl_rms"] <= float(ms_mu_g) * (1 + 1e-6)
    assert math.isfinite(r.sensitivities["tire_load_margin >= 0"])


def test_feasible_allows_the_interior_point_tolerance_and_refuses_failures():
    """A violation up to 1e-6 of the limit (IPOPT meets a limit from outside by
    its tolerance) is feasible, more is not; a failed evaluation never is."""
    import pandas as pd
    from design.optimize.methods import feasible
    from design.problem.problem import Constraint
    travel, load = Constraint("sws_rms", "<=", 0.02), Constraint("dtl_rms", "<=", 500.0)
    frame = pd.DataFrame({f"violation[{travel.label}]": [0.0, 1.9e-8, 2.1e-8, 0.0],
                          f"violation[{load.label}]": [0.0, 4.9e-4, 0.0, 0.0],
                          "failure": ["", "", "", "unstable"]})
    assert feasible(frame, [travel, load]).tolist() == [True, True, False, False]
    assert feasible(frame, []).tolist() == [True, True, True, False]
