"""The stationary start of random-road simulations (design.evaluate.start).

Oracles: scipy.linalg.solve_continuous_lyapunov for the stationary
covariance; the time-varying covariance from rest propagated exactly with
scipy.linalg.expm (Van Loan) for the bias of the start at rest; the mean of
the simulated mean squares over many seeds, within its standard error.
"""

import numpy as np
import pytest

scipy_linalg = pytest.importorskip("scipy.linalg")

from design.paper import RANDOM, STEP, WEIGHTS, twin_problem
from design.problem.problem import TimeDomainProblem
from design.evaluate.shooting import MultipleShooting
from design.evaluate.start import StationaryStart, road_offset, start_normals
from models import active_pi, passive, twin
from models.road import RandomRoad
from reference import stationary_sample

DT = 1e-3
SEEDS = range(300)
OUTPUTS = ("acc_wk", "dtl", "travel")


def _augmented(model):
    """A, B, C of the evaluator's model (with Wk) and the shift T (A T + B = 0)."""
    ev = MultipleShooting(model, 10, DT)
    A, B, C, _ = ev.model.linearize(model.p())
    T = -np.linalg.solve(A, B)
    rows = [ev.model.output_index(o) for o in OUTPUTS]
    return ev, A, T, C[rows]


def _variance_from_rest(A, T, C, road, n):
    """Mean over the samples k = 0..n-1 of the output variances from rest (e(0) = 0),
    the covariance propagated exactly: P_{k+1} = Phi P_k Phi' + Qd (Van Loan)."""
    nx = A.shape[0]
    Q = road.intensity * road.sigma ** 2 * T @ T.T
    F = scipy_linalg.expm(np.block([[-A, Q], [np.zeros((nx, nx)), A.T]]) * DT)
    Phi = F[nx:, nx:].T
    Qd = Phi @ F[:nx, nx:]
    P, total = np.zeros((nx, nx)), np.zeros(len(C))
    for _ in range(n):
        total += np.einsum("ij,jk,ik->i", C, P, C)
        P = Phi @ P @ Phi.T + Qd
    return total / n


@pytest.fixture(scope="module", params=["passive", "twin"])
def design(request):
    model = {"passive": passive, "twin": twin}[request.param]()
    ev, A, T, C = _augmented(model)
    road = RandomRoad()
    P = scipy_linalg.solve_continuous_lyapunov(A, -road.intensity * road.sigma ** 2 * T @ T.T)
    return model, A, T, C, np.einsum("ij,jk,ik->i", C, P, C)


@pytest.mark.parametrize("horizon", [5.0, 20.0])
def test_mean_square_is_stationary_from_a_stationary_start(design, horizon):
    model, A, T, C, stationary = design
    road, n = RandomRoad(), int(round(horizon / DT))
    ev = MultipleShooting(model, n, DT)
    start = StationaryStart(ev.model, road)
    p = model.p()
    ms = {"stationary": [], "rest": []}
    seeds = SEEDS if horizon < 10 else range(120)
    for s in seeds:
        profile = road.profile(DT, horizon, s)
        for kind, X0 in (("stationary", start.samples(p, start_normals(s, 1 + ev.model.nx))),
                         ("rest", None)):
            c = ev.criteria(profile, p[None, :], X0=X0)[0]
            ms[kind].append([c[f"{o if o != 'travel' else 'sws'}_rms"] ** 2 for o in OUTPUTS])
    from_rest = _variance_from_rest(A, T, C, road, n)
    for kind, expected in (("stationary", stationary), ("rest", from_rest)):
        x = np.array(ms[kind])
        mean, se = x.mean(axis=0), x.std(axis=0, ddof=1) / np.sqrt(len(x))
        assert np.all(np.abs(mean - expected) < 3.5 * se + 5e-3 * expected), (kind, mean / expected)
    # the start at rest is biased low by what the covariance from rest predicts
    assert np.all(from_rest < stationary)
    # seed by seed (same road): the difference of the two starts is the predicted bias
    d = np.array(ms["stationary"]) - np.array(ms["rest"])
    mean, se = d.mean(axis=0), d.std(axis=0, ddof=1) / np.sqrt(len(d))
    assert np.all(np.abs(mean - (stationary - from_rest)) < 3.5 * se + 5e-3 * stationary)
    if horizon == 5.0:
        assert np.all(mean > 3 * se)  # the test sees the bias


def test_covariance_against_scipy_with_a_road_filter():
    road = RandomRoad(f0=0.5)
    ev = MultipleShooting(twin(), 10, DT)
    A, B, _, _ = ev.model.linearize(twin().p())
    T = -np.linalg.solve(A, B)
    n = A.shape[0]
    a, s = road.a, road.sigma
    Az = np.block([[A, a * T], [np.zeros((1, n)), np.full((1, 1), -a)]])
    G = np.vstack([-T * s, [[s]]])
    ref = scipy_linalg.solve_continuous_lyapunov(Az, -road.intensity * G @ G.T)
    T_, P = StationaryStart(ev.model, road).covariance(twin().p())
    np.testing.assert_allclose(T_, T, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(P, ref, rtol=1e-7, atol=1e-12 * np.abs(ref).max())
    assert P[-1, -1] == pytest.approx(s ** 2 * road.intensity / (2 * a), rel=1e-9)


def test_integral_pi_start_is_the_skyhook_distribution():
    """z + vs is conserved (0 from rest): the start lies on that set and its other
    states are distributed as the skyhook realisation's (Lyapunov, scipy)."""
    road = RandomRoad()
    integral = MultipleShooting(active_pi(), 10, DT, weighting=False).model
    skyhook = active_pi("skyhook")
    p = skyhook.p()
    _, P = StationaryStart(integral, road).covariance(p)
    A, B, _, _ = skyhook.linearize(p)
    T = -np.linalg.solve(A, B)
    ref = scipy_linalg.solve_continuous_lyapunov(A, -road.intensity * road.sigma ** 2 * T @ T.T)
    np.testing.assert_allclose(P[:5, :5], ref, rtol=1e-7, atol=1e-12 * np.abs(ref).max())
    ell = np.zeros(6)
    ell[[1, 5]] = 1  # vs + z
    assert abs(ell @ P @ ell) < 1e-12 * np.abs(P).max()


def test_same_seed_same_sample_and_road_shift():
    ev = MultipleShooting(twin(), 10, DT)
    st = StationaryStart(ev.model, RandomRoad())
    a = st.sample(twin().p(), start_normals(7, 1 + ev.model.nx))
    b = st.sample(twin().p(), start_normals(7, 1 + ev.model.nx))
    c = st.sample(twin().p(), start_normals(8, 1 + ev.model.nx))
    assert np.array_equal(a, b) and not np.allclose(a, c)
    assert not road_offset(RandomRoad(), 1.3, [0.0, 1.0]).any()  # f0 = 0: the road starts at 0
    off = road_offset(RandomRoad(f0=1.0), 1.0, [0.0, 1.0])
    assert off[1] == pytest.approx(off[0] * np.exp(-2 * np.pi), rel=1e-12)


def test_time_domain_problem_start_option():
    sc = RANDOM.replace(horizon=2.0, seeds=(1, 2))
    default = twin_problem(sc)
    rest = twin_problem(sc, start="rest")
    stat = twin_problem(sc, start="stationary")
    assert default.start == "stationary" and twin_problem(STEP).start == "rest"
    x = rest.x0[None, :]
    assert default.evaluate(x)["cost"].iloc[0] == stat.evaluate(x)["cost"].iloc[0]
    assert stat.evaluate(x)["cost"].iloc[0] != rest.evaluate(x)["cost"].iloc[0]
    # the reference also starts stationary: J of the passive car on its own reference is 1
    ref = TimeDomainProblem(passive(), sc, variables=("c1",), bounds={"c1": (500.0, 3000.0)},
                            weights=WEIGHTS, start="stationary")
    assert ref.evaluate(ref.x0[None, :])["cost"].iloc[0] == pytest.approx(1.0, rel=1e-12)
    with pytest.raises(ValueError, match="rest.*stationary"):
        twin_problem(sc, start="warm")
    with pytest.raises(ValueError, match="random-road Scenario"):
        twin_problem(STEP, start="stationary")


def test_start_function_and_its_jacobian_for_the_shooting_nlp():
    import casadi as ca
    pb = twin_problem(RANDOM.replace(horizon=1.0))
    m, road = pb.evaluator.model, RANDOM.road_model()
    xi = start_normals(1, 1 + m.nx)
    p = pb.full(pb.x0[None, :])[0]
    f = StationaryStart(m, road).function(xi)

    def scipy_sample(p):  # the documented sample of seed 1, from scipy alone
        A, B, _, _ = m.linearize(p)
        return stationary_sample(A, B, road.sigma ** 2 * road.intensity, 1)

    ps = ca.MX.sym("p", len(p))
    J = np.array(ca.Function("J", [ps], [ca.jacobian(f(ps), ps)])(p))
    np.testing.assert_allclose(np.array(f(p)).ravel(), scipy_sample(p),
                               rtol=1e-6, atol=1e-9 * np.abs(J).max())
    for j in range(len(p)):  # scipy's sample, central differences with a large step
        h = 1e-4 * abs(p[j])
        dp = np.eye(len(p))[j] * h
        ref = (scipy_sample(p + dp) - scipy_sample(p - dp)) / (2 * h)
        np.testing.assert_allclose(J[:, j], ref, rtol=1e-5, atol=1e-6 * np.abs(J[:, j]).max())


def test_shooting_nlp_starts_at_the_sample():
    """The symbolic criteria at the simulated nodes equal the evaluator's, from the
    stationary sample: X_0 = x0(p) closes the first gap."""
    import casadi as ca
    pb = twin_problem(RANDOM.replace(horizon=1.0), N=4)
    x = pb.x0
    p = ca.MX.sym("p", len(pb.full(x[None, :])[0]))
    sym = pb.symbolic(p, x)
    w = ca.vertcat(*sym.w)
    F = ca.Function("F", [p, w], [sym.criteria["cost"], ca.vertcat(*sym.g)])
    cost, gaps = F(pb.full(x[None, :])[0], np.concatenate(sym.w0))
    assert float(np.abs(np.array(gaps)).max()) < 1e-9
    assert float(cost) == pytest.approx(pb.evaluate(x[None, :])["cost"].iloc[0], rel=1e-9)


def test_simulate_start_flag(capsys):
    import json
    from _study import load_study
    simulate = load_study("simulate")

    def run(*argv):
        code = simulate.main([*argv, "--horizon", "2", "--json"])
        out, err = capsys.readouterr()
        return code, (json.loads(out) if code == 0 else err)

    code, rest = run("--start", "rest")
    assert code == 0 and rest["start"] == "rest"
    code, stat = run()   # the default on a random road
    assert code == 0 and stat["start"] == "stationary"
    assert stat["criteria"] != rest["criteria"]
    assert run("--start", "stationary")[1] == stat  # same seed, same sample
    # the reported criteria are those of a run from the documented sample
    ev = MultipleShooting(twin(), 2000, DT)
    road = RandomRoad()
    x0 = StationaryStart(ev.model, road).sample(twin().p(), start_normals(1, 1 + ev.model.nx))
    direct = ev.run(road.profile(DT, 2.0, 1), twin().p(), x0=x0).criteria
    assert stat["criteria"]["dtl_rms"] == pytest.approx(direct["dtl_rms"], rel=1e-12)
    code, err = run("--road", "step", "--start", "stationary")
    assert code == 2 and "random road" in err


def test_nonlinear_model_gets_the_linearised_start():
    """The hydro-pneumatic strut linearises to the twin at equilibrium (its
    docstring), so its start is the twin's stationary sample (to rounding)."""
    from models import hydropneumatic
    road, xi = RandomRoad(), start_normals(5, 1 + 5 + 8)
    hp, tw = hydropneumatic(), twin()
    a = StationaryStart(MultipleShooting(hp, 10, DT).model, road).sample(hp.p(), xi)
    b = StationaryStart(MultipleShooting(tw, 10, DT).model, road).sample(tw.p(), xi)
    np.testing.assert_allclose(a, b, rtol=1e-6, atol=1e-9 * np.abs(b).max())


def test_the_scenario_carries_the_start():
    assert RANDOM.start == "stationary" and STEP.start == "rest"
    assert RANDOM.replace(road="step", horizon=3.0).start == "rest"
    assert twin_problem(RANDOM.replace(start="rest", horizon=1.0)).start == "rest"
    assert twin_problem(RANDOM.replace(horizon=1.0), start="rest").start == "rest"
    with pytest.raises(ValueError, match="choose 'stationary' or 'rest'"):
        RANDOM.replace(start="warm")
    with pytest.raises(ValueError, match="needs a random road"):
        STEP.replace(start="stationary")


@pytest.mark.slow
def test_time_domain_front_designs_unbiased_from_the_stationary_start():
    """Designs near the passive car's exact front on 100 roads of 5 s: the RMS
    criteria against the stationary evaluator's. From rest they are low by a
    design-dependent amount (5-15 %, a front of the wrong shape); from the stationary
    start within 1.0 % for every design (measured: the sampling error of 100 roads and
    the Jensen gap of a 5 s RMS; the road held over each sample added up to 0.4 % to
    the DTL)."""
    from design.problem import StationaryProblem
    bounds = {"c1": (300.0, 3000.0), "k1": (5000.0, 40000.0)}
    kw = dict(variables=("c1", "k1"), weights=WEIGHTS, bounds=bounds)
    X = np.array([[400.0, 6000.0], [700.0, 9000.0], [1000.0, 12000.0], [1200.0, 15000.0]])
    exact = StationaryProblem(passive(), RANDOM, **kw).evaluate(X)
    sc = RANDOM.replace(horizon=5.0, seeds=tuple(range(1, 101)))
    ratio = {start: TimeDomainProblem(passive(), sc, start=start, **kw).evaluate(X)
             for start in ("rest", "stationary")}
    for c in ("acc_wk_rms", "dtl_rms", "sws_rms"):
        rest = (ratio["rest"][c] / exact[c]).to_numpy()
        stat = (ratio["stationary"][c] / exact[c]).to_numpy()
        assert np.ptp(stat) < 0.02 and np.all(np.abs(stat - 1) < 0.015), (c, stat)
        assert np.all(rest < stat - 0.01), (c, rest, stat)
    sws_rest = (ratio["rest"]["sws_rms"] / exact["sws_rms"]).to_numpy()
    assert np.ptp(sws_rest) > 0.02   # from rest the bias depends on the design


@pytest.mark.slow
def test_the_start_bias_on_a_realistic_car():
    """The compact car (stiff tyre): from rest the 5 s travel RMS is still 4-5 % low
    (the body mode settles slowly), ACC about 1 %; from the stationary start every
    criterion is within 1.6 % for four designs around its reference strut (sampling
    error and the Jensen gap of a 5 s RMS: travel -1.5 %, DTL -0.4 %; with the road
    held over each sample the DTL read +0.5 to +1.3 %)."""
    from design.problem import StationaryProblem
    from models.vehicles import VEHICLES
    ref = VEHICLES["compact"].passive()
    kw = dict(variables=("c1", "k1"), weights=WEIGHTS, params=ref, reference_params=ref,
              bounds={"c1": (300.0, 5000.0), "k1": (5000.0, 60000.0)})
    X = np.array([[ref.c1 * f, ref.k1 * g] for f, g in ((0.5, 0.5), (0.8, 0.8), (1, 1), (1.5, 1.2))])
    exact = StationaryProblem(passive(), RANDOM, **kw).evaluate(X)
    sc = RANDOM.replace(horizon=5.0, seeds=tuple(range(1, 101)))
    rest, stat = (TimeDomainProblem(passive(), sc, start=s, **kw).evaluate(X)
                  for s in ("rest", "stationary"))
    for c in ("acc_wk_rms", "dtl_rms", "sws_rms"):
        assert np.all(np.abs(stat[c] / exact[c] - 1) < 0.02), c
    assert np.all(rest["sws_rms"] / exact["sws_rms"] < 0.97)
    assert np.all(rest["sws_rms"] < stat["sws_rms"] - 0.02 * exact["sws_rms"])
