"""Tests of design.problem.problem: bounds, unit box, fix, objective, constraints, failures.

References: the unit-box map against its closed form and its inverse; a fixed
problem against the full problem evaluated with the value set; the bounds check
against the parameter dataclass' own rules; constraint violations written out
from the criteria; a failing design against the same batch without it;
IPOPT on a declared objective against a dense grid of the same criterion.
"""

import math
import pickle

import numpy as np
import pytest

from design.optimize.methods import minimize
from design.paper import (DESIGN_VARIABLES, PI_BOUNDS, RANDOM, STEP, TABLE3, TABLE5_BOUNDS,
                          WEIGHTS, pi_problem, twin_problem)
from design.problem.problem import (Constraint, MeanProblem, Problem, StationaryProblem,
                            TimeDomainProblem, check_bounds)
from models import ActiveParameters, active_pi, twin

PAPER = dict(variables=DESIGN_VARIABLES, bounds=TABLE5_BOUNDS, weights=WEIGHTS)

H, DT = 1.0, 2e-3
SHORT = RANDOM.replace(horizon=H, dt=DT, seeds=(1, 2))


@pytest.fixture(scope="module")
def td():
    return twin_problem(SHORT)


@pytest.fixture(scope="module")
def st():
    return twin_problem(RANDOM, stationary=True)


def designs(problem, k, seed=0):
    lo, hi = problem.bounds.T
    return lo + np.random.default_rng(seed).random((k, len(lo))) * (hi - lo)


# ------------------------------------------------------------------ bounds

def test_bounds_follow_the_parameter_rules():
    params = ActiveParameters.from_twin(TABLE3["twin"])
    with pytest.raises(ValueError, match="bounds of ki .*lower bound"):
        check_bounds(["ki"], {"ki": (-5000.0, 5000.0)}, params)
    with pytest.raises(ValueError, match="bounds of ki"):
        pi_problem(SHORT, TABLE3["twin"], bounds={**PI_BOUNDS, "ki": (-5000.0, 5000.0)})
    with pytest.raises(ValueError, match="bounds of c1 .*lower bound"):
        twin_problem(SHORT, bounds={**TABLE5_BOUNDS, "c1": (0.0, TABLE5_BOUNDS["c1"][1])})
    # a zero gain is allowed by ActiveParameters, so a zero lower bound is too
    lo = PI_BOUNDS["kp"][0]
    assert params.replace(kp=lo).kp == lo
    assert check_bounds(["kp"], PI_BOUNDS, params)[0, 0] == lo
    for bad, msg in (({"c1": (2.0, 1.0)}, "lower must be < upper"),
                     ({"c1": (1.0, math.inf)}, "finite"), ({}, "no bounds for")):
        with pytest.raises(ValueError, match=msg):
            check_bounds(["c1"], bad, TABLE3["twin"])


def test_unit_box_round_trip_and_closed_form(td):
    X = designs(td, 7)
    np.testing.assert_allclose(td.from_unit(td.to_unit(X)), X, rtol=1e-15)
    lo, hi = td.bounds.T
    np.testing.assert_array_equal(td.to_unit(lo), 0.0)
    np.testing.assert_array_equal(td.to_unit(hi), 1.0)
    np.testing.assert_allclose(td.from_unit(np.full(4, 0.5)), (lo + hi) / 2, rtol=1e-15)


def test_start_check_names_the_variable(td):
    x = td.x0.copy()
    x[2] = td.bounds[2, 1] * 2
    with pytest.raises(ValueError, match=r"start c2 = .* outside its bounds"):
        td.check_start(x)
    for method in ("es", "ipopt"):
        with pytest.raises(ValueError, match="start c2"):
            minimize(td, method, x0=x)


# --------------------------------------------------------------------- fix

@pytest.mark.parametrize("which", ["td", "st"])
def test_fix_equals_the_full_problem_with_the_value_set(which, request):
    full = request.getfixturevalue(which)
    X = designs(full, 5, seed=1)
    value = 1234.5
    small = full.fix(c2=value)
    assert small.variables == ("c1", "k1", "k2")
    np.testing.assert_array_equal(small.bounds, full.bounds[[0, 1, 3]])
    Xf = X.copy()
    Xf[:, 2] = value
    a = small.evaluate(X[:, [0, 1, 3]])
    b = full.evaluate(Xf)
    np.testing.assert_array_equal(a["cost"], b["cost"])
    np.testing.assert_array_equal(a["dtl_rms"], b["dtl_rms"])
    assert small.params.c2 == value and full.params.c2 == TABLE3["twin"].c2
    assert small.fixed["c2"] == value and "c2" not in full.fixed
    with pytest.raises(ValueError, match="not among the design variables"):
        small.fix(c2=1.0)
    with pytest.raises(ValueError, match="every design variable"):
        full.fix(**{v: 1000.0 for v in DESIGN_VARIABLES})


def test_mean_problem_fix_and_mean(td):
    members = [twin_problem(s) for s in SHORT.per_seed()]
    mp = MeanProblem(members, names=["a", "b"])
    X = designs(td, 3, seed=2)
    frame = mp.evaluate(X)
    np.testing.assert_allclose(frame["cost"], np.mean([m(X) for m in members], axis=0),
                               rtol=1e-15)
    fixed = mp.fix(k1=20000.0)
    Xf = X.copy()
    Xf[:, 1] = 20000.0
    np.testing.assert_array_equal(fixed(X[:, [0, 2, 3]]), mp(Xf))


# -------------------------------------------------------- objective, constraints

def test_objective_and_constraints_columns(st):
    X = designs(st, 6, seed=3)
    limit = 300.0
    pb = StationaryProblem(twin(), RANDOM, **PAPER, objective="acc_wk_rms",
                           constraints=[("dtl_rms", "<=", limit),
                                        Constraint("sws_rms", ">=", 0.01)])
    f = pb.evaluate(X)
    np.testing.assert_array_equal(pb(X), f["acc_wk_rms"])
    np.testing.assert_array_equal(f["cost"], st.evaluate(X)["cost"])
    v1 = np.maximum(f["dtl_rms"] - limit, 0)
    v2 = np.maximum(0.01 - f["sws_rms"], 0)
    np.testing.assert_allclose(f[f"violation[dtl_rms <= {limit:g}]"], v1, rtol=0, atol=0)
    np.testing.assert_allclose(f["violation[sws_rms >= 0.01]"], v2, rtol=0, atol=0)
    np.testing.assert_allclose(f["max_violation"], np.maximum(v1, v2))
    assert (f["failure"] == "").all()


def test_unknown_criterion_and_bad_limit_are_refused():
    with pytest.raises(ValueError, match="'acc_wk_rsm' is not a criterion"):
        StationaryProblem(twin(), RANDOM, **PAPER, objective="acc_wk_rsm")
    with pytest.raises(ValueError, match="'dtl_peak' is not a criterion"):
        StationaryProblem(twin(), RANDOM, **PAPER, constraints=[("dtl_peak", "<=", 1.0)])
    with pytest.raises(ValueError, match="dtl_rms: limit nan"):
        Constraint("dtl_rms", "<=", float("nan"))
    with pytest.raises(ValueError, match="sense '<'"):
        Constraint("dtl_rms", "<", 1.0)


def test_ipopt_minimises_the_declared_objective():
    # one variable: a dense grid of the same criterion is the reference
    pb = StationaryProblem(twin(), RANDOM, **PAPER, objective="acc_wk_rms").fix(
        k1=TABLE3["twin"].k1, c2=TABLE3["twin"].c2, k2=TABLE3["twin"].k2)
    grid = np.linspace(*pb.bounds[0], 4001)[:, None]
    values = pb(grid)
    r = minimize(pb, "ipopt", hessian="exact")
    assert r.success
    assert r.fun <= values.min() * (1 + 1e-9)
    assert abs(r.x[0] - grid[np.argmin(values), 0]) <= 2 * (grid[1, 0] - grid[0, 0])
    assert r.criteria["acc_wk_rms"] == r.fun


# ------------------------------------------------------------------ failures

def test_a_failing_design_costs_inf_for_its_row_only(st, monkeypatch):
    X = designs(st, 4, seed=4)
    good = st.evaluate(X)
    pb = twin_problem(RANDOM, stationary=True)
    bad_c1 = X[2, 0]
    original = pb.evaluator.criteria

    def criteria(P):  # the evaluator refuses the row of bad_c1, as it does an unstable one
        rows = original(P)
        for row, c1 in zip(rows, P[:, pb.model.parameters.index("c1")]):
            if c1 == bad_c1:
                row.update({c: np.inf for c in row if c.endswith("_rms")},
                           failure="unstable design")
        return rows

    monkeypatch.setattr(pb.evaluator, "criteria", criteria)
    f = pb.evaluate(X)
    assert math.isinf(f["cost"][2]) and math.isinf(f["objective"][2])
    assert "unstable design" in f["failure"][2]
    keep = [0, 1, 3]
    np.testing.assert_array_equal(f["cost"][keep], good["cost"][keep])
    assert (f["failure"][keep] == "").all()
    assert pb.n_failed == 1


def test_time_domain_failure_is_isolated(td, monkeypatch):
    X = designs(td, 3, seed=5)
    good = td.evaluate(X)
    pb = twin_problem(SHORT)
    original = pb.evaluator.criteria
    bad = X[1, 3]

    def criteria(road, P, window=None, threads=2, needed=None, X0=None):
        if np.any(P[:, pb.model.parameters.index("k2")] == bad):
            raise ValueError("refused")
        return original(road, P, window, threads, needed=needed, X0=X0)

    monkeypatch.setattr(pb.evaluator, "criteria", criteria)
    f = pb.evaluate(X)
    assert math.isinf(f["cost"][1]) and "refused" in f["failure"][1]
    np.testing.assert_allclose(f["cost"][[0, 2]], good["cost"][[0, 2]], rtol=1e-15)
    # every candidate failing: the ES says so
    monkeypatch.setattr(pb.evaluator, "criteria",
                        lambda *a, **k: (_ for _ in ()).throw(RuntimeError("no")))
    r = minimize(pb, "es", max_generations=2, mu=2, lam=4)
    assert not r.success and "every one of the 9 candidates failed" in r.message
    assert r.n_failed == 2 * 4 + 1   # + the start


def test_an_unstable_step_is_a_counted_failure_with_its_reason():
    """k1 = k2 = 1.3965e6 N/m makes one RK4 step of 1 ms unstable (spectral
    radius of the hand-built map above 1): the design costs inf, says why and
    is counted, in the full frame and in the cost-only call; a stable design
    in the same batch is untouched."""
    wide = {"c1": (900.0, 2500.0), "k1": (15000.0, 2e6), "c2": (900.0, 2500.0),
            "k2": (15000.0, 2e6)}
    pb = TimeDomainProblem(twin(), SHORT, **{**PAPER, "bounds": wide})
    X = np.array([[1000.0, 1.3965e6, 1000.0, 1.3965e6], [1000.0, 15000.0, 1000.0, 15000.0]])
    # independent check: the RK4 map of the linearisation, by hand
    A = twin().linearize(pb.full(X[:1])[0])[0]
    Phi = sum(np.linalg.matrix_power(SHORT.dt * A, j) / math.factorial(j) for j in range(5))
    assert np.abs(np.linalg.eigvals(Phi)).max() > 1
    f = pb.evaluate(X)
    assert math.isinf(f["cost"][0]) and "unstable" in f["failure"][0]
    assert math.isfinite(f["cost"][1]) and f["failure"][1] == ""
    assert pb.n_failed == 1
    costs = pb(X)
    assert math.isinf(costs[0]) and costs[1] == pytest.approx(f["cost"][1], rel=1e-14)
    assert pb.n_failed == 2


# --------------------------------------------------------------- construction

def test_problems_from_scenarios_and_profiles():
    profiles = SHORT.profiles()
    a = TimeDomainProblem(twin(), SHORT, start="rest", **PAPER)        # profiles start at rest
    b = TimeDomainProblem(twin(), profiles, **PAPER)                   # dt from the profiles
    c = TimeDomainProblem(twin(), [p.values for p in profiles], DT, **PAPER)
    X = designs(a, 2, seed=6)
    np.testing.assert_array_equal(a(X), b(X))
    np.testing.assert_array_equal(a(X), c(X))
    with pytest.raises(ValueError, match="give dt"):
        TimeDomainProblem(twin(), [p.values for p in profiles], **PAPER)
    with pytest.raises(ValueError, match="random road only"):
        StationaryProblem(twin(), STEP, **PAPER)
    assert isinstance(a, Problem) and isinstance(MeanProblem([a]), Problem)
    pickle.dumps(SHORT)
    # the generic problem takes no paper numbers: variables, bounds, weights are given
    with pytest.raises(TypeError, match="weights"):
        TimeDomainProblem(twin(), SHORT, variables=DESIGN_VARIABLES, bounds=TABLE5_BOUNDS)
    assert twin_problem(SHORT).weights == WEIGHTS
    # PI problem over the gains of Table 8, on the given network
    pi = pi_problem(SHORT, TABLE3["twin"], stationary=True)
    assert pi.variables == ("kp", "ki") and pi.model.name == active_pi("skyhook").name


def test_mean_over_seeds_is_the_problem_of_both_seeds(td):
    # two paths to the same cost: the mean of one-seed problems, and one
    # problem averaging its two roads; IPOPT sees the same NLP through both
    mp = MeanProblem([twin_problem(s) for s in SHORT.per_seed()])
    X = designs(td, 4, seed=7)
    np.testing.assert_allclose(mp(X), td(X), rtol=1e-14)
    a, b = minimize(mp, "ipopt"), minimize(td, "ipopt")
    assert a.success and b.success
    np.testing.assert_allclose(a.x, b.x, rtol=1e-9)
    assert a.fun == pytest.approx(b.fun, rel=1e-12)


def test_log_scaled_variables():
    """A variable on a log scale: its unit box spans its decades (x = l (u/l)^z), IPOPT
    and the ES find the optimum of the linear box, and IPOPT's bound sensitivity is in
    physical units either way."""
    from design.optimize import minimize
    from design.problem.box import UnitBox, from_unit, to_unit
    from models import passive
    from models.road import RandomRoad
    B = np.array([[1.0, 1e4], [-1.0, 1.0]])
    x = np.array([[10.0, 0.5], [1e4, -1.0]])
    z = to_unit(x, B, [True, False])
    np.testing.assert_allclose(z, [[0.25, 0.75], [1.0, 0.0]])
    np.testing.assert_allclose(from_unit(z, B, [True, False]), x)
    box = UnitBox(B, x[0], log=[True, False])
    np.testing.assert_allclose(box.to_phys(box.to_unit(x)), x)
    bounds = {"c1": (100.0, 10000.0), "k1": (1000.0, 1e6)}
    kw = dict(variables=("c1", "k1"), weights=WEIGHTS, bounds=bounds,
              constraints=[("sws_rms", "<=", 0.02)])
    lin = StationaryProblem(passive(), RandomRoad(), **kw)
    log = StationaryProblem(passive(), RandomRoad(), **kw, log=("c1", "k1"))
    assert log.log.tolist() == [True, True] and lin.log.tolist() == [False, False]
    np.testing.assert_allclose(log.from_unit([0.5, 0.5]), [1000.0, np.sqrt(1e9)])
    a, b = minimize(lin, "ipopt"), minimize(log, "ipopt")
    assert b.fun == pytest.approx(a.fun, rel=1e-8) and b.feasible
    np.testing.assert_allclose(b.x, a.x, rtol=1e-5)
    assert b.sensitivities["sws_rms <= 0.02"] == pytest.approx(
        a.sensitivities["sws_rms <= 0.02"], rel=1e-5)
    e = minimize(log, "es", max_generations=30, seed=1)
    assert e.fun == pytest.approx(a.fun, rel=1e-3) and e.feasible
    assert log.fix(c1=1000.0).log.tolist() == [True]
    with pytest.raises(ValueError, match="log = "):
        StationaryProblem(passive(), RandomRoad(), **kw, log=("kt",))
    with pytest.raises(ValueError, match="log scale needs bounds > 0"):  # kp = 0 allowed
        StationaryProblem(active_pi("skyhook"), RandomRoad(), variables=("kp",),
                          bounds={"kp": (0.0, 500.0)}, weights=WEIGHTS, log=("kp",))
