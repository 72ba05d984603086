"""A user's optimiser through the method registry: one function and one
``register`` call, then ``minimize`` and ``front`` take it by name.

The example optimiser is a compass search (Kolda, Lewis & Torczon, SIAM
Review 45, 2003) in the unit box, constraint-aware by ranking (violation
first); its optimum is checked against scipy's L-BFGS-B on the same
objective, and its epsilon-constraint front against the passive car's
closed-form Pareto front; through a study (``optimize_random.py --methods``)
its row and its agreement verdicts against the ES are those of the documented
rule (cost to 1e-3 relative, design to 1 % of each range) applied by hand.
"""

import contextlib
import io

import numpy as np
import pandas as pd
import pytest
from scipy.optimize import minimize as scipy_minimize

from design.evaluate.closed_form import front_dtl, road_intensity
from design.fronts import front
from design.optimize import METHODS, OptimizeResult, minimize, optimize_result, register
from design.paper import RANDOM, TABLE5_BOUNDS, WEIGHTS, twin_problem
from design.problem import StationaryProblem
from models import passive
from models.road import RandomRoad
from _study import load_study

ROAD = RandomRoad("D", 20.0)
WIDE = {"c1": (50.0, 3000.0), "k1": (10.0, 40000.0)}


def compass(problem, x0, t0, step=0.25, tol=1e-9, max_evaluations=20000):
    """Compass search in the unit box: try +-step along each axis, move to the
    best improvement, halve the step when none improves."""
    def rank(Z):
        fr = problem.evaluate(problem.from_unit(Z))
        return np.column_stack([fr["max_violation"], fr["objective"]])

    z = problem.to_unit(x0)
    best, nfev, it = rank(z[None])[0], 1, 0
    n = len(z)
    while step > tol and nfev < max_evaluations:
        Z = np.clip(z + step * np.vstack([np.eye(n), -np.eye(n)]), 0.0, 1.0)
        R = rank(Z)
        nfev += len(Z)
        it += 1
        k = min(range(len(Z)), key=lambda i: tuple(R[i]))
        if tuple(R[k]) < tuple(best):
            z, best = Z[k], R[k]
        else:
            step /= 2
    return optimize_result(problem, "compass", problem.from_unit(z), None, nfev, it,
                           step <= tol, f"step {step:.3g}", None, t0)


@pytest.fixture(scope="module", autouse=True)
def registered():
    register("compass", compass)
    yield
    METHODS.pop("compass")


def problem(**kw):
    return StationaryProblem(passive(), ROAD, variables=("c1", "k1"), bounds=WIDE,
                             weights=WEIGHTS, **kw)


def test_minimize_runs_a_registered_method_and_meets_scipy():
    pb = problem()
    r = minimize(pb, "compass", step=0.2)
    assert r.method == "compass" and r.success and r.feasible
    ref = scipy_minimize(lambda z: float(pb(pb.from_unit(z)[None])[0]), pb.to_unit(pb.x0),
                         method="L-BFGS-B", bounds=[(0, 1)] * 2, options={"ftol": 1e-15})
    assert r.fun == pytest.approx(ref.fun, rel=1e-7)
    np.testing.assert_allclose(pb.to_unit(r.x), ref.x, atol=1e-3)
    assert r.fun == pytest.approx(float(pb(r.x[None])[0]), rel=1e-15)
    with pytest.raises(ValueError, match="unknown option.*bogus"):
        minimize(pb, "compass", bogus=1)


def test_front_of_a_registered_method_lies_on_the_closed_form():
    pb = problem(objective="acc_rms")
    fr = front(pb, ("acc_rms", "dtl_rms"), method="compass", points=4)
    assert (fr["method"] == "compass").all() and len(fr) >= 3
    d = passive().defaults
    q = road_intensity(ROAD)
    exact = front_dtl(fr["acc_rms"].to_numpy(), d.ms, d.mu, d.kt, q)
    np.testing.assert_allclose(fr["dtl_rms"], exact, rtol=2e-3)


def test_register_refuses_bad_entries():
    with pytest.raises(ValueError, match="taken"):
        register("es", compass)
    with pytest.raises(ValueError, match="not callable"):
        register("x", 3)
    with pytest.raises(ValueError, match="problem, x0, t0"):
        register("y", lambda problem: None)
    with pytest.raises(ValueError, match="choose from es, ipopt, compass"):
        minimize(problem(), "nelder")


def test_a_study_runs_a_registered_method(tmp_path):
    """``--methods es compass``: the compass row is the optimum of the study's
    problem (scipy's L-BFGS-B on it, 2 s road, Table 5 box), and the verdict
    es vs compass follows the rule computed here from the two rows."""
    with contextlib.redirect_stdout(io.StringIO()):
        code = load_study("optimize_random").main(
            ["--quick", "--quiet", "--methods", "es", "compass", "--out", str(tmp_path)])
    assert code == 0
    rows = pd.read_csv(tmp_path / "optimize_random.csv").set_index("method")
    agree = pd.read_csv(tmp_path / "optimize_random_agreement.csv")
    assert "ipopt" not in rows.index and list(rows.index[-2:]) == ["es", "compass"]
    pb = twin_problem(RANDOM.replace(horizon=2.0), N=4)
    ref = scipy_minimize(lambda z: float(pb(pb.from_unit(z)[None])[0]), pb.to_unit(pb.x0),
                         method="L-BFGS-B", bounds=[(0, 1)] * 4, options={"ftol": 1e-15})
    x = rows.loc["compass", list(pb.variables)].to_numpy(float)
    assert rows.loc["compass", "cost"] == pytest.approx(ref.fun, rel=1e-7)
    np.testing.assert_allclose(pb.to_unit(x), ref.x, atol=1e-3)
    (v,) = agree.to_dict("records")
    assert (v["a"], v["b"], v["kind"]) == ("es", "compass", "check")
    a, b = rows.loc["es"], rows.loc["compass"]
    rel = abs(a["cost"] - b["cost"]) / max(a["cost"], b["cost"])
    dx = max(abs(a[k] - b[k]) / (hi - lo) for k, (lo, hi) in TABLE5_BOUNDS.items())
    assert v["cost_rel_diff"] == pytest.approx(rel, rel=1e-9)
    assert v["max_design_diff"] == pytest.approx(dx, rel=1e-9)
    assert bool(v["agree"]) == (rel <= 1e-3 and dx <= 0.01)


# ------------------------------------------------------- what a runner returns

def _stationary():
    return twin_problem(RANDOM, stationary=True)


def _changed(p, x0, t0, name, **changes):
    """A proper result at the start, with some fields changed."""
    return OptimizeResult({**optimize_result(p, name, x0, None, 1, 1, True, "done", None, t0),
                           **changes})


@pytest.mark.parametrize("name, runner, kind, words", [
    ("gives_dict", lambda p, x0, t0: {"x": x0, "fun": 1.0}, TypeError, "a dict .*not an OptimizeResult"),
    ("gives_none", lambda p, x0, t0: None, TypeError, "None, not an OptimizeResult"),
    ("gives_number", lambda p, x0, t0: 0.5, TypeError, "a float 0.5, not an OptimizeResult"),
    ("gives_outside", lambda p, x0, t0: optimize_result(
        p, "gives_outside", 3 * p.bounds[:, 1], None, 1, 1, True, "done", None, t0),
     ValueError, "outside its bounds"),
    ("gives_short_x", lambda p, x0, t0: _changed(p, x0, t0, "gives_short_x", x=x0[:2]),
     ValueError, "x: has 2 entries"),
    ("gives_nan_fun", lambda p, x0, t0: _changed(p, x0, t0, "gives_nan_fun", fun=float("nan")),
     ValueError, "fun = nan"),
    ("gives_text_success", lambda p, x0, t0: _changed(p, x0, t0, "gives_text_success",
                                                     success="yes"),
     TypeError, "success = 'yes'"),
    ("gives_partial", lambda p, x0, t0: OptimizeResult(x=x0, fun=1.0, success=True),
     TypeError, "without message"),
])
def test_a_runner_that_returns_no_result_is_refused_naming_what(name, runner, kind, words):
    """Today's code passed every one of these on with success=True (or, through
    front(), raised an AttributeError)."""
    register(name, runner)
    try:
        with pytest.raises(kind, match=rf"method '{name}' returned.*{words}"):
            minimize(_stationary(), name)
        with pytest.raises(kind, match=rf"method '{name}' returned"):
            front(_stationary(), ("acc_wk_rms", "dtl_rms"), method=name, points=3)
    finally:
        METHODS.pop(name)


@pytest.mark.parametrize("method", [["es"], {"es": 1}, None, 3, "es "])
def test_a_method_that_is_not_a_name_is_refused_with_the_names(method):
    for call in (lambda: minimize(_stationary(), method),
                 lambda: front(_stationary(), ("acc_wk_rms", "dtl_rms"), method=method)):
        with pytest.raises(ValueError, match=r"method .*: (give a name; )?choose from .*ipopt"):
            call()
