"""Tests of design.optimize.methods: one minimize, one result type, one start rule, agreement.

References: the ES branch against design.optimize.es.minimize_es on the same problem
and seed (a regression check: the same numbers as the driver the studies used);
the result's criteria against a fresh evaluation; IPOPT against the ES optimum
of a stationary problem; the compatibility rows against the result.
"""

import numpy as np
import pytest

from design.optimize.es import minimize_es
from design.optimize.methods import OptimizeResult, agreement, diagnose, explain, minimize
from design.paper import RANDOM, twin_problem

SHORT = RANDOM.replace(horizon=1.0, dt=2e-3)


@pytest.fixture(scope="module")
def td():
    return twin_problem(SHORT)


@pytest.fixture(scope="module")
def st():
    return twin_problem(RANDOM, stationary=True)


def test_es_is_the_es_driver_for_the_same_seed(td):
    r = minimize(td, "es", max_generations=4, mu=2, lam=8, sigma0=0.2, seed=7)
    ref = minimize_es(td, td.x0, [tuple(b) for b in td.bounds], sigma0=0.2, mu=2, lam=8,
                      max_generations=4, seed=7, names=list(td.variables))
    hist = ref.history
    np.testing.assert_array_equal(r.x, ref.x)
    assert r.fun == ref.fun and r.nfev == ref.nfev == 4 * 8 + 1 and r.nit == ref.nit == 4
    assert r.success == ref.success and r.message == ref.message
    assert r.history.equals(hist)


def test_result_shape(td):
    r = minimize(td, "es", max_generations=2, mu=2, lam=6)
    assert isinstance(r, OptimizeResult) and r.method == "es"
    for key in ("x", "design", "fun", "criteria", "nfev", "nit", "success", "message",
                "active_bounds", "history", "seconds", "n_failed"):
        assert key in r
    assert r.design == dict(zip(td.variables, r.x))
    fresh = td.evaluate(r.x[None, :]).iloc[0]
    assert r.criteria["cost"] == fresh["cost"] and r.fun == fresh["objective"]
    assert r.criteria["dtl_rms"] == fresh["dtl_rms"]
    assert len(r.history) == 2 and r.n_failed == 0
    with pytest.raises(ValueError, match="unknown option"):
        minimize(td, "es", generation=2)
    with pytest.raises(ValueError, match="method 'nelder'"):
        minimize(td, "nelder")
    with pytest.raises(ValueError, match="rng or seed"):
        minimize(td, "es", seed=1, rng=np.random.default_rng(1))


def test_ipopt_and_es_agree_on_the_stationary_problem(st):
    es = minimize(st, "es", max_generations=60, seed=1)
    ip = minimize(st, "ipopt", x0=es.x)
    assert ip.success and ip.history is None
    assert ip.fun <= es.fun * (1 + 1e-9)          # a local refinement of the ES optimum
    verdict = agreement(st, es, ip, rtol=1e-2, xtol=0.2)
    assert verdict["cost_rel_diff"] == pytest.approx(abs(es.fun - ip.fun) / es.fun, rel=1e-12)
    assert verdict["agree"], verdict["verdict"]


def test_diagnose_measures_the_cost_between_two_optima(st):
    lo, hi = st.bounds.T
    xa, xb = lo + 0.2 * (hi - lo), lo + 0.7 * (hi - lo)
    ca_, cb = st(np.vstack([xa, xb]))
    a = {"method": "a", "cost": ca_, **dict(zip(st.variables, xa))}
    b = {"method": "b", "cost": cb, **dict(zip(st.variables, xb))}
    d = diagnose(st, a, b, points=5)
    low, high = (xa, xb) if ca_ <= cb else (xb, xa)
    # the ends of the path are the two designs' own costs
    assert d["path_costs"][0] == min(ca_, cb) and d["path_costs"][-1] == max(ca_, cb)
    j = st.variables.index(d["variable"])
    np.testing.assert_allclose(d["values"], np.linspace(low[j], high[j], 5), rtol=1e-15)
    # moving one variable alone: a fresh evaluation of that design
    for i, v in enumerate(st.variables):
        x = low.copy()
        x[i] = high[i]
        ref = (st(x[None, :])[0] - min(ca_, cb)) / min(ca_, cb)
        assert d["alone"][v] == pytest.approx(ref, rel=1e-12, abs=1e-15)
    text = explain(agreement(st, a, b), {"a": a, "b": b}, d)
    assert text.startswith(f"along {d['variable']} from ")


def test_ipopt_result_keeps_the_solver_statistics(st):
    """IPOPT's own statistics travel with the result: its iteration and
    objective-call counts are the result's, its evaluation times and the
    solver build lie within the run's wall time."""
    ip = minimize(st, "ipopt").solver
    assert ip.stats["iter_count"] == ip.nit and ip.stats["n_call_nlp_f"] == ip.nfev
    assert ip.stats["return_status"] == ip.message
    assert 0 < ip.build_seconds < ip.seconds
    assert 0 < ip.stats["t_wall_nlp_f"] + ip.stats["t_wall_nlp_grad_f"] < ip.seconds
