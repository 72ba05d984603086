"""Tests of the multiple-shooting evaluator against independent references:
closed-form random-road variances, the Lyapunov equation, exact
discretisation of the road linear between its samples and held
(scipy.linalg.expm / scipy.signal), Newton's laws at a step,
and numpy statistics of the returned histories.

The state-space matrices used as references are written out here by hand
from the free-body diagrams; the ISO 2631-1 Wk filter is rebuilt from its
four section transfer functions with scipy.signal.tf2ss.
"""
import math

import casadi as ca
import numpy as np
import pytest
from scipy import linalg, signal

from design.evaluate.integrators import fixed_step
from design.evaluate.jit import compiler
from design.evaluate.shooting import MultipleShooting
from models import active_pi, passive, twin
from models.road import RandomRoad, RoadProfile, StepRoad
from reference import (KT, MS, MU, closed_form_variances, foh_final_state, foh_simulate,
                       passive_relative, rms, series, twin_abs, twin_with_wk, wk_scipy,
                       zoh_simulate)

ROAD = RandomRoad("D", 20.0)
Q = ROAD.sigma**2 * ROAD.intensity          # two-sided intensity of xo', m^2/s


def test_road_velocity_intensity():
    assert Q == pytest.approx(2 * np.pi**2 * ROAD.gd0 * ROAD.n0**2 * ROAD.speed, rel=1e-14)


@pytest.mark.parametrize("c, k", [(1000.0, 15000.0), (900.0, 40000.0), (2500.0, 15000.0),
                                  (2500.0, 40000.0)])
def test_closed_forms_equal_lyapunov(c, k):
    """Two independent references: the closed forms and A P + P A' + q B B' = 0."""
    A, B, C = passive_relative(c=c, k=k)
    P = linalg.solve_continuous_lyapunov(A, -Q * B @ B.T)
    cf = closed_form_variances(Q, c=c, k=k)
    for name, Cj in C.items():
        assert (Cj @ P @ Cj.T).item() == pytest.approx(cf[name], rel=1e-10), name


def variance_standard_error(name, T):
    """Relative standard deviation of the time-average variance estimate over a
    record of total length T (s), for the stationary Gaussian output `name`.

    Derivation: for a zero-mean Gaussian process with autocovariance R(tau),
    Isserlis' theorem gives var[(1/T) int y^2 dt] ~ (2/T) int_-inf^inf R^2 dtau
    = (4/T) I, I = int_0^inf R(tau)^2 dtau (T >> correlation time). For
    y = C z, R(tau) = C e^{A tau} P C' and R^2 = (C x C) e^{(A (+) A) tau}
    (P C' x P C'), so I = -(C x C) (A (+) A)^-1 (P C' x P C') with the
    Kronecker sum A (+) A = A x 1 + 1 x A. (Rough check: R^2 <= sigma^4
    e^{-2 zeta omega |tau|} for the slowest mode, zeta omega = 0.51 1/s here,
    so I <= sigma^4 / (2 zeta omega) ~ sigma^4 s: about 5 % on the RMS of one
    200 s run, 1.8 % for eight.)
    """
    A, B, C = passive_relative()
    P = linalg.solve_continuous_lyapunov(A, -Q * B @ B.T)
    Cj = C[name]
    n = A.shape[0]
    Ksum = np.kron(A, np.eye(n)) + np.kron(np.eye(n), A)
    PC = P @ Cj.T
    I = -(np.kron(Cj, Cj) @ np.linalg.solve(Ksum, np.kron(PC, PC))).item()
    var = (Cj @ P @ Cj.T).item()
    return math.sqrt(4 * I / T) / var


MC_SEEDS, MC_T, MC_DT, MC_SKIP = 8, 200.0, 1e-3, 5.0


@pytest.fixture(scope="module")
def monte_carlo():
    """Windowed variances of eight independent 200 s random-road runs."""
    m = passive()
    n = round(MC_T / MC_DT)
    ev = MultipleShooting(m, n, MC_DT, weighting=False, jit=False)
    out = {name: [] for name in ("acc", "travel", "tire_deflection")}
    for seed in range(MC_SEEDS):
        r = ev.run(ROAD.profile(MC_DT, MC_T, 100 + seed), m.p(), window=(MC_SKIP, MC_T))
        for name in out:
            out[name].append(r.criteria[f"{name}_rms"] ** 2)
    return {k: np.array(v) for k, v in out.items()}


@pytest.mark.parametrize("name", ["acc", "travel", "tire_deflection"])
def test_monte_carlo_rms_matches_closed_form(monte_carlo, name):
    """The ZOH random walk has increments of variance q dt: its derivative is an
    impulse train of flat PSD q, so the closed forms apply (sampling at the
    grid points adds an O(dt) bias, allowed for with 0.5 %). The runs start at
    rest; the covariance deficit P - P(t) decays like e^{-2 zeta omega t} with
    zeta omega = 0.51 1/s for the body mode, so after the discarded 5 s it
    biases a 195 s average by ~ e^-5 / (2 zeta omega 195 s) < 1e-4.
    Tolerance: 4 standard errors (variance_standard_error) + the 0.5 %."""
    cf = closed_form_variances(Q)[name]
    T = MC_SEEDS * (MC_T - MC_SKIP)
    sd_rms = 0.5 * variance_standard_error(name, T)       # delta method
    ratio = math.sqrt(monte_carlo[name].mean() / cf)
    assert 0.01 < sd_rms < 0.03
    assert abs(ratio - 1) < 4 * sd_rms + 0.005, (ratio, sd_rms)
    # the spread between seeds is consistent with the same standard error
    single = np.sqrt(monte_carlo[name] / cf)
    assert np.std(single, ddof=1) < 3 * sd_rms * math.sqrt(MC_SEEDS)


# ====================================================== time histories vs scipy

N_TH, DT_TH = 20000, 1e-3


@pytest.fixture(scope="module")
def twin_eval():
    """Twin car with Wk on 20 s at 1 ms (the default, JIT-compiled evaluator)."""
    return MultipleShooting(twin(), N_TH, DT_TH)


@pytest.fixture(scope="module")
def twin_road():
    return ROAD.profile(DT_TH, N_TH * DT_TH, 7)


@pytest.fixture(scope="module", params=["linear", "zero"])
def twin_case(request):
    """The road as a profile with each hold, and its exact response (scipy): the
    random road's first-order hold (lsim, interp=True) and the held road's ZOH."""
    road = RoadProfile(ROAD.profile(DT_TH, N_TH * DT_TH, 7), DT_TH, request.param)
    simulate = foh_simulate if request.param == "linear" else zoh_simulate
    return road, simulate(*twin_with_wk(), road.values[:N_TH], DT_TH)[0]


def test_wk_reference_gain():
    """The hand-built Wk reproduces ISO 2631-1 Table 3 at 1 Hz (0.482) and 5 Hz (1.039)."""
    A, B, C, D = wk_scipy()
    for f, g in ((1.0, 0.482), (5.0, 1.039)):
        s = 2j * np.pi * f
        H = (C @ np.linalg.solve(s * np.eye(A.shape[0]) - A, B) + D).item()
        assert abs(H) == pytest.approx(g, rel=2e-3)


def test_rms_of_every_output_matches_the_exact_hold(twin_eval, twin_case):
    twin_road, twin_reference = twin_case
    m = twin_eval.model
    r = twin_eval.run(twin_road, m.p())
    assert m.outputs == ("acc", "xs", "xu", "travel", "tire_deflection", "dtl",
                         "wheel_acc", "acc_wk")
    for j, name in enumerate(m.outputs):
        ref = rms(twin_reference[:, j])
        assert ref > 0
        assert r.criteria[f"{name}_rms"] == pytest.approx(ref, rel=1e-6), name
    assert r.criteria["sws_rms"] == r.criteria["travel_rms"]


def test_history_matches_the_exact_hold(twin_eval, twin_case):
    twin_road, twin_reference = twin_case
    h = twin_eval.run(twin_road, twin_eval.model.p()).history
    assert list(h.columns) == ["t", "xo"] + list(twin_eval.model.outputs)
    assert len(h) == N_TH
    np.testing.assert_allclose(h["t"], np.arange(N_TH) * DT_TH, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(h["xo"], twin_road.values[:N_TH])
    for j, name in enumerate(twin_eval.model.outputs):
        ref = twin_reference[:, j]
        err = np.max(np.abs(h[name].to_numpy() - ref)) / rms(ref)
        assert err < 1e-4, (name, err)


# ================================================================ observed order

N_ORD, DT_ORD = 250, 0.02


@pytest.fixture(scope="module")
def order_case():
    A, B, _, _ = twin_abs()
    road = ROAD.profile(DT_ORD, N_ORD * DT_ORD, 3)
    return road, foh_final_state(A, B, road, DT_ORD)


def final_state(road, integrator, M=1, **kw):
    m = twin()
    ev = MultipleShooting(m, N_ORD, DT_ORD, M=M, integrator=integrator, weighting=False,
                          jit=False, **kw)
    xf = ev.trajectory(np.zeros(m.nx), ev.inputs(road), ev.window(), m.p())[0]
    return np.array(xf).ravel()


@pytest.mark.parametrize("integrator, order, band, Ms", [
    ("rk4", 4, (3.5, 4.5), (1, 2, 4, 8)),
    ("euler", 1, (0.8, 1.2), (2, 4, 8, 16))])  # Euler's h lambda = 0.5 at M = 1: not yet
def test_observed_order(order_case, integrator, order, band, Ms):
    """Final-state error against expm at dt = 0.02 s, M and 2M steps per sample (the road
    linear between its samples): log2(err(M) / err(2M)) is the order of the scheme."""
    road, exact = order_case
    err = np.array([np.linalg.norm(final_state(road, integrator, M) - exact)
                    for M in Ms]) / np.linalg.norm(exact)
    observed = np.log2(err[:-1] / err[1:])
    assert np.all((band[0] < observed) & (observed < band[1])), observed


@pytest.mark.parametrize("integrator", ["cvodes", "idas"])
def test_adaptive_integrators_match_expm(order_case, integrator):
    """One casadi.integrator call per sample (block=1): agrees with expm (to the
    integrator's reltol of 1e-8 per sample over 250 samples: 1.1e-7 for CVODES, 4e-8 for
    IDAS; RK4 with 64 steps per sample agrees to 5e-11)."""
    road, exact = order_case
    xf = final_state(road, integrator, block=1)
    assert np.linalg.norm(xf - exact) < 3e-7 * np.linalg.norm(exact)


@pytest.mark.parametrize("integrator", ["cvodes", "idas"])
def test_adaptive_integrators_default_block_on_random_road(order_case, integrator):
    road, exact = order_case
    xf = final_state(road, integrator)
    assert np.linalg.norm(xf - exact) < 3e-7 * np.linalg.norm(exact)


# ============================================================= multiple shooting

N_MS, DT_MS, N_INT = 1000, 1e-3, 10


@pytest.fixture(scope="module")
def shooting_case():
    m = twin()
    ev = MultipleShooting(m, N_MS, DT_MS, N=N_INT, weighting=False, jit=False)
    road = ROAD.profile(DT_MS, N_MS * DT_MS, 5)
    U, W, p = ev.inputs(road), ev.window(), m.p()
    X = ca.MX.sym("X", m.nx, N_INT + 1)
    P = ca.MX.sym("p", len(m.parameters))
    G = ca.Function("G", [X, P], list(ev.gaps(X, U, W, P)))
    L = ev.L
    nodes = [np.zeros(m.nx)]
    for k in range(N_INT):               # chain the intervals (simulate)
        sl = slice(k * L, (k + 1) * L)
        nodes.append(np.array(ev.interval(nodes[-1], U[:, sl], W[:, sl], p)[0]).ravel())
    return ev, U, W, p, G, np.array(nodes).T, road


def test_chained_nodes_close_the_gaps(shooting_case):
    ev, U, W, p, G, nodes, road = shooting_case
    gaps, q, qmax = (np.array(v) for v in G(nodes, p))
    assert gaps.shape == (ev.model.nx, N_INT)
    # zero but for the rounding of the superposition Phi^L X_k + F(0, U_k)
    assert np.max(np.abs(gaps), axis=1) == pytest.approx(0, abs=1e-13 * np.abs(nodes).max())
    # the nodes are the exact trajectory, the road linear between its samples (to RK4
    # accuracy)
    A, B, _, _ = twin_abs()
    for k in (1, 5, N_INT):
        exact = foh_final_state(A, B, road[:k * ev.L + 1], DT_MS)
        assert np.linalg.norm(nodes[:, k] - exact) < 1e-7 * np.linalg.norm(exact)
    # accumulators equal the single trajectory's
    xf, q1, qmax1, _ = ev.trajectory(np.zeros(ev.model.nx), U, W, p)
    np.testing.assert_allclose(nodes[:, -1], np.array(xf).ravel(), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(q.ravel(), np.array(q1).ravel(), rtol=1e-12)
    np.testing.assert_array_equal(qmax.ravel(), np.array(qmax1).ravel())
    c_gaps, c_run = ev.from_accumulators(q, qmax), ev.run(road, p).criteria
    for key, value in c_run.items():
        assert c_gaps[key] == pytest.approx(value, rel=1e-12), key


@pytest.mark.parametrize("j", [0, 4, N_INT])
def test_perturbed_node_opens_only_adjacent_gaps(shooting_case, j):
    ev, U, W, p, G, nodes, road = shooting_case
    X = nodes.copy()
    X[:, j] += 1e-3 * (1 + np.arange(ev.model.nx))
    gaps = np.array(G(X, p)[0])
    open_ = np.where(np.any(np.abs(gaps) > 1e-12 * np.abs(nodes).max(), axis=0))[0]
    expected = [k for k in (j - 1, j) if 0 <= k < N_INT]
    assert list(open_) == expected
    if j >= 1:                      # X_j - F(X_{j-1}) = the perturbation itself
        np.testing.assert_allclose(gaps[:, j - 1], 1e-3 * (1 + np.arange(ev.model.nx)),
                                   rtol=1e-9)


def test_transition_is_the_rk4_matrix_to_the_interval_length(shooting_case):
    """Phi^L against the closed form of classical RK4 on x' = A x + B u:
    Phi = I + hA + (hA)^2/2 + (hA)^3/6 + (hA)^4/24, raised to L by numpy."""
    ev, U, W, p, G, nodes, road = shooting_case
    A = twin_abs()[0]
    hA = DT_MS * A
    Phi = np.eye(len(A)) + hA + hA @ hA / 2 + hA @ hA @ hA / 6 + hA @ hA @ hA @ hA / 24
    np.testing.assert_allclose(np.array(ev.one_sample_map(p)[0]), Phi, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(np.array(ev.transition(p)), np.linalg.matrix_power(Phi, ev.L),
                               rtol=1e-9, atol=1e-12)


def test_gaps_are_the_chained_intervals_at_any_node(shooting_case):
    """Superposition in :meth:`gaps` against chaining each interval from its node."""
    ev, U, W, p, G, nodes, road = shooting_case
    rng = np.random.default_rng(3)
    X = nodes + 1e-3 * rng.standard_normal(nodes.shape)
    gaps = np.array(G(X, p)[0])
    for k in range(N_INT):
        sl = slice(k * ev.L, (k + 1) * ev.L)
        xf = np.array(ev.interval(X[:, k], U[:, sl], W[:, sl], p)[0]).ravel()
        np.testing.assert_allclose(gaps[:, k], X[:, k + 1] - xf, rtol=0,
                                   atol=1e-12 * np.abs(X).max())


def test_transition_refuses_a_nonlinear_model():
    from models import hydropneumatic
    ev = MultipleShooting(hydropneumatic(), 100, DT_MS, N=2, weighting=False, jit=False)
    with pytest.raises(ValueError, match="linear model"):
        ev.transition(ev.model.p())


def test_gaps_accept_numeric_inputs(shooting_case):
    ev, U, W, p, G, nodes, road = shooting_case
    gaps, q, qmax = ev.gaps(ca.DM(nodes), U, W, ca.DM(p))
    np.testing.assert_array_equal(np.array(gaps), np.array(G(nodes, p)[0]))


def test_gaps_qmax_with_single_interval():
    m = twin()
    ev = MultipleShooting(m, 200, DT_MS, N=1, weighting=False, jit=False)
    road = ROAD.profile(DT_MS, 0.2, 5)
    U, W, p = ev.inputs(road), ev.window(), m.p()
    xf, _, qmax1, _ = ev.trajectory(np.zeros(m.nx), U, W, p)
    nodes = np.column_stack([np.zeros(m.nx), np.array(xf).ravel()])
    gaps, _, qmax = ev.gaps(ca.DM(nodes), U, W, ca.DM(p))
    assert np.max(np.abs(np.array(gaps))) == 0.0
    assert np.array(qmax).shape == (len(qmax1), 1)
    np.testing.assert_array_equal(np.array(qmax).ravel(), qmax1)


# ===================================================================== step road

N_STEP, DT_STEP = 10000, 1e-3
STEP = StepRoad(0.02, 2.0)


@pytest.mark.parametrize("name, model, design", [
    ("passive", passive, dict(c1=2500.0)),
    ("twin", twin, {}),
    ("skyhook", lambda: active_pi("skyhook"), {}),
])
def test_step_settles_and_wheel_acceleration_jumps(name, model, design):
    """Passive at Table 3 is not used: its body mode (-0.507 +- 5.34j, from
    passive_relative) decays by only e^-3.5 in the 7 s after the step, leaving
    ~3e-4 m of travel; with c1 = 2500 (Table 5 bound) it decays at 1.25 1/s."""
    if name == "passive":
        lam = np.linalg.eigvals(passive_relative(c=2500.0)[0])
        assert -lam.real.max() > 1.0
    m = model()
    ev = MultipleShooting(m, N_STEP, DT_STEP, jit=False)
    h = ev.run(STEP.sample(DT_STEP, N_STEP * DT_STEP), m.p(**design)).history  # held
    k = round(STEP.time / DT_STEP)
    assert h["xo"].iloc[k] == STEP.height and h["xo"].iloc[k - 1] == 0.0
    # at rest before the step
    assert np.all(h.iloc[:k][["acc", "travel", "dtl", "wheel_acc", "acc_wk"]].to_numpy() == 0)
    # Newton at the step: only the tire force kt (xo - xu) changes instantly
    assert h["wheel_acc"].iloc[k] - h["wheel_acc"].iloc[k - 1] == pytest.approx(
        KT * STEP.height / MU, rel=1e-12)
    assert h["acc"].iloc[k] == 0.0           # the body feels the road only through the strut
    assert h["dtl"].iloc[k] == pytest.approx(KT * STEP.height, rel=1e-12)
    last = h[h["t"] >= N_STEP * DT_STEP - 1.0]
    assert len(last) == 1000
    assert np.max(np.abs(last["travel"])) < 1e-4
    assert np.max(np.abs(last["dtl"])) < 1.0
    assert np.max(np.abs(last["xs"] - STEP.height)) < 1e-4   # the body follows the road


# ======================================================================== window

N_W, DT_W = 3000, 1e-3


@pytest.fixture(scope="module")
def window_eval():
    return MultipleShooting(passive(), N_W, DT_W, jit=False)


@pytest.mark.parametrize("window, first, stop", [
    ((1.0, 2.0), 1000, 2000),
    ((0.0105, 0.5), 11, 500),          # start between samples: first t_k >= 0.0105
    ((2.5, 3.0), 2500, 3000),          # up to the end of the horizon
    ((0.0, 0.0015), 0, 2),
])
def test_window_rms_equals_numpy(window_eval, window, first, stop):
    m = window_eval.model
    road = ROAD.profile(DT_W, N_W * DT_W, 9)
    full = window_eval.run(road, m.p())
    win = window_eval.run(road, m.p(), window=window)
    seg = full.history.iloc[first:stop]
    np.testing.assert_array_equal(win.history.to_numpy(), full.history.to_numpy())
    for name in m.outputs:
        y = seg[name].to_numpy()
        assert win.criteria[f"{name}_rms"] == pytest.approx(rms(y), rel=1e-12), name
        assert win.criteria[f"{name}_mean"] == pytest.approx(np.mean(y), rel=1e-9,
                                                             abs=1e-15), name
        assert win.criteria[f"{name}_peak"] == np.max(np.abs(y)), name
    for name in m.outputs:   # whole horizon
        y = full.history[name].to_numpy()
        assert full.criteria[f"{name}_rms"] == pytest.approx(rms(y), rel=1e-12)


@pytest.mark.parametrize("window", [(-0.1, 1.0), (2.0, 1.0), (1.0, 1.0), (0.0, 3.5),
                                    (3.0, 3.1)])
def test_bad_window(window_eval, window):
    with pytest.raises(ValueError, match=r"RMS window .* s must satisfy 0 <= start < "
                       r"end <= horizon = 3 s"):
        window_eval.run(np.zeros(N_W), window_eval.model.p(), window=window)


def test_window_without_samples_is_rejected(window_eval):
    with pytest.raises(ValueError):
        window_eval.run(np.zeros(N_W), window_eval.model.p(), window=(0.0102, 0.0108))


@pytest.mark.parametrize("road, match", [
    (np.zeros(N_W - 1), r"road has 2999 samples; this evaluator needs 3000 \(or 3001\): "
                        r"horizon 3 s at dt = 0\.001 s"),
    (np.zeros(N_W + 2), r"road has 3002 samples"),
    (np.zeros((2, N_W)), r"input matrix has shape \(2, 3000\); expected \(1, 3000\) "
                         r"for inputs \('xo',\)"),
    (np.zeros((1, N_W - 5)), r"input matrix has shape \(1, 2995\)"),
])
def test_wrong_road_length(window_eval, road, match):
    with pytest.raises(ValueError, match=match):
        window_eval.run(road, window_eval.model.p())


@pytest.mark.parametrize("kw, match", [
    (dict(n=0), r"n = 0 samples: it must be an integer >= 1"),
    (dict(n=100.0), r"n = 100\.0 samples: it must be an integer >= 1"),
    (dict(n=-5), r"n = -5 samples"),
    (dict(dt=0.0), r"dt = 0\.0 s: it must be finite and > 0"),
    (dict(dt=-1e-3), r"dt = -0\.001 s: it must be finite and > 0"),
    (dict(dt=float("nan")), r"dt = nan s"),
    (dict(dt=float("inf")), r"dt = inf s"),
    (dict(N=3), r"N = 3 shooting intervals must be an integer >= 1 that divides the 100 "
                r"samples"),
    (dict(N=0), r"N = 0 shooting intervals"),
    (dict(N=2.0), r"N = 2\.0 shooting intervals"),
    (dict(M=0), r"M = 0 steps per sample: it must be an integer >= 1"),
    (dict(M=2.0), r"M = 2\.0 steps per sample"),
    (dict(integrator="rk5"), r"integrator 'rk5' is not known: choose from euler, rk4, "
                             r"cvodes, idas"),
    (dict(integrator="RK4"), r"integrator 'RK4' is not known"),
])
def test_constructor_validation(kw, match):
    args = dict(n=100, dt=1e-3)
    args.update(kw)
    with pytest.raises(ValueError, match=match):
        MultipleShooting(passive(), **args)


def test_fixed_step_rejects_adaptive_names():
    with pytest.raises(ValueError, match=r"'cvodes' is not a fixed-step scheme: choose "
                       r"from euler, rk4"):
        fixed_step(passive(), 1e-3, "cvodes")


# ========================================================================= batch

def test_batch_equals_separate_runs(twin_eval, twin_road):
    m = twin_eval.model
    P = np.array([m.p(), m.p(c1=900.0, k1=40000.0, c2=2500.0, k2=15000.0),
                  m.p(c1=2500.0, k1=15000.0, c2=900.0, k2=40000.0)])
    batch = twin_eval.criteria(twin_road, P, window=(2.0, 20.0))
    assert len(batch) == 3
    for row, crit in zip(P, batch):
        single = twin_eval.run(twin_road, row, window=(2.0, 20.0)).criteria
        assert crit.keys() == single.keys()
        for key, value in single.items():
            assert crit[key] == pytest.approx(value, rel=1e-12, abs=1e-300), key
    assert batch[0]["acc_rms"] != batch[1]["acc_rms"]


@pytest.mark.skipif(compiler() is None, reason="needs a C compiler")
def test_jit_flag_is_respected():
    m = passive()
    plain = MultipleShooting(m, 7, 1e-3, weighting=False, jit=False).kernel
    f = MultipleShooting(m, 7, 1e-3, weighting=False, jit=True).kernel
    assert not plain.name().endswith("_jit") and f.name().endswith("_jit")
