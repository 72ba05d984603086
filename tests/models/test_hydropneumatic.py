"""Tests of the nonlinear hydro-pneumatic twin-accumulator strut.

References, none of them the model's own code: the linear twin of Table 3
(Jacobians, small-amplitude criteria), the polytropic gas law and Newton's
laws evaluated by hand, an energy balance whose stored energies are closed
forms (gas, gravity, kinetic) or fine-grid antiderivatives of the contact
laws written here in numpy, the observed order of RK4, and CVODES.
"""
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from _study import load_study
from reference import stationary_sample
from scipy.integrate import cumulative_trapezoid, trapezoid

from design.paper import TABLE3, WEIGHTS
from design.problem.problem import TimeDomainProblem
from design.evaluate.shooting import MultipleShooting
from models import MODELS, OUTPUTS, hydropneumatic, twin
from models.hydropneumatic import HydropneumaticParameters, require_finite
from models.hydropneumatic_numpy import CRITERIA, ramp, rhs, rk4_criteria, solve_ivp_criteria
from models.parameters import GRAVITY
from models.road import RoadProfile, StepRoad

G = GRAVITY


@pytest.fixture(scope="module")
def model():
    return hydropneumatic()


@pytest.fixture(autouse=True)
def _virtual_machine(monkeypatch):
    """Short runs: CasADi's VM evaluates them faster than a C compiler builds them."""
    monkeypatch.setenv("SUSPENSION_JIT", "0")


def _bump(dt, horizon, height, t0=0.5, length=0.25):
    """A half-cosine bump of ``height`` (m) and ``length`` (s), sampled on the grid."""
    t = np.arange(round(horizon / dt) + 1) * dt
    s = np.clip((t - t0) / length, 0, 1)
    return height * 0.5 * (1 - np.cos(2 * np.pi * s)) * ((t >= t0) & (t <= t0 + length))


KT_RADIAL = 2e5
"""A radial tire's stiffness, N/m: Table 3's 20 kN/m tire absorbs a 0.15 m bump
without lifting, so the lift-off and end-stop cases use a realistic one."""


def _big_bump(dt, horizon):
    """0.15 m over 0.1 s (2 m at 20 m/s) from t = 0.2 s."""
    return _bump(dt, horizon, 0.15, t0=0.2, length=0.1)


def _run(model, road, dt, p=None, **kw):
    ev = MultipleShooting(model, len(road) - 1, dt, weighting=False, **kw)
    return ev.run(road, model.p() if p is None else p)


# ---------------------------------------------------------------- equilibrium, linearisation

DESIGNS = [{}, {"c1": 2200.0, "k1": 31000.0, "c2": 950.0, "k2": 18000.0, "n": 1.0,
                "area1": 7e-4, "area2": 1.2e-3, "ms": 350.0, "mu": 45.0, "kt": 180000.0}]


@pytest.mark.parametrize("design", DESIGNS)
def test_linearisation_at_rest_is_the_linear_twin(model, design):
    lin = {k: v for k, v in design.items() if k in twin().parameters}
    A, B, C, D = model.linearize(model.p(**design))
    t = twin()
    At, Bt, Ct, Dt = t.linearize(t.p(**lin))
    np.testing.assert_allclose(A, At, rtol=1e-12, atol=1e-12 * np.abs(At).max())
    np.testing.assert_allclose(B, Bt, rtol=1e-12, atol=0)
    k = len(OUTPUTS)  # the common outputs have the twin's meaning
    np.testing.assert_allclose(C[:k], Ct, rtol=1e-12, atol=1e-12 * np.abs(Ct).max())
    np.testing.assert_allclose(D[:k], Dt, rtol=1e-12, atol=1e-12 * np.abs(Dt).max())
    assert not model.is_linear


@pytest.mark.parametrize("design", DESIGNS)
def test_rest_is_static_equilibrium_under_gravity(model, design):
    """f(0, 0, p) = 0 to the bit, and the absolute forces balance by hand."""
    params = HydropneumaticParameters().replace(**design)
    p = model.p(params)
    xdot, y = model.f(np.zeros(5), 0.0, p)
    assert np.all(np.array(xdot).ravel() == 0.0)
    out = dict(zip(model.outputs, np.array(y).ravel()))
    # each series gas spring carries the body weight: (p0 - p_atm) A = ms g
    for i in (1, 2):
        area = getattr(params, f"area{i}")
        assert (out[f"p{i}"] - params.p_atm) * area == pytest.approx(params.ms * G, rel=1e-13)
        assert out[f"gas{i}"] == 1.0
    # the tire carries both weights; no stop force, no dissipation
    assert out["contact_force"] == pytest.approx((params.ms + params.mu) * G, rel=1e-14)
    assert out["dtl"] == 0.0 and out["f_stop"] == 0.0 and out["power_diss"] == 0.0
    assert out["lift_off"] == 0.0 and out["stop_contact"] == 0.0
    assert model.static_load(p) == pytest.approx((params.ms + params.mu) * G, rel=1e-15)


def test_gas_spring_is_polytropic_by_hand(model):
    """Gas pressure at a displaced node: p0 (V0 / (V0 - A d))^n with V0 from k = n p0 A^2 / V0."""
    P = HydropneumaticParameters()
    p0 = P.p_atm + P.ms * G / P.area1
    V0 = P.n * p0 * P.area1 ** 2 / P.k1
    for d in (-0.05, 0.02, 0.1):
        x = np.array([0.0, 0.0, 0.0, 0.0, d])  # node up by d: gas 1 compressed, gas 2 extended
        y = dict(zip(model.outputs, np.array(model.f(x, 0.0, model.p())[1]).ravel()))
        assert y["p1"] == pytest.approx(p0 * (V0 / (V0 - P.area1 * d)) ** P.n, rel=1e-13)
        assert y["p2"] == pytest.approx(p0 * (V0 / (V0 + P.area2 * d)) ** P.n, rel=1e-13)
        assert y["gas1"] == pytest.approx((V0 - P.area1 * d) / V0, rel=1e-13)
    # the stiffness rises in compression: secant over 5 cm above the tangent k1
    x = np.array([0.0, 0.0, 0.0, 0.0, 0.05])
    y = dict(zip(model.outputs, np.array(model.f(x, 0.0, model.p())[1]).ravel()))
    assert (y["p1"] - p0) * P.area1 / 0.05 > 1.1 * P.k1


# ---------------------------------------------------------------- parameters

@pytest.mark.parametrize("change, words", [
    ({"area1": -1e-3}, ["area1", "-0.001", "> 0"]),
    ({"n": 1.5}, ["n", "1.5", "[1, 1.4]"]),
    ({"n": 0.9}, ["n", "0.9", "[1, 1.4]"]),
    ({"precharge1": 4e6}, ["precharge1", "4000000", "static load"]),
    ({"precharge2": 5e4}, ["precharge2", "ambient"]),
    ({"travel_compression": 0.05}, ["travel_compression", "0.05", "negative"]),
    ({"travel_rebound": -0.05}, ["travel_rebound", "-0.05", "positive"]),
    ({"k1": True}, ["k1", "True", "bool"]),
    ({"cq1": -1.0}, ["cq1", ">= 0"]),
    ({"v_smooth": 0.0}, ["v_smooth", "> 0"]),
    ({"kt": math.nan}, ["kt", "finite"]),
])
def test_non_physical_parameters_are_refused(change, words):
    with pytest.raises(ValueError) as err:
        HydropneumaticParameters().replace(**change)
    for w in words:
        assert w in str(err.value)
    with pytest.raises(ValueError):  # also at construction
        HydropneumaticParameters(**change)


def test_defaults_are_sized_as_documented():
    """Table 3 values, 0.5 m/s turbulent transition, and the documented sizing."""
    P = HydropneumaticParameters()
    T = TABLE3["twin"]
    names = ("ms", "mu", "kt", "c1", "k1", "c2", "k2")
    assert [getattr(P, k) for k in names] == [getattr(T, k) for k in names]
    for c, cq in ((P.c1, P.cq1), (P.c2, P.cq2)):
        assert cq * 0.5 ** 2 == pytest.approx(c * 0.5)  # equal at 0.5 m/s
    assert P.static_pressure(1) / 1e5 == pytest.approx(31.6, abs=0.05)
    assert P.gas_volume(1) * 1e3 == pytest.approx(0.2535, abs=5e-4)
    # orifice: cq = rho A^3 / (2 Cd^2 Ao^2), Ao = pi d^2 / 4
    d = P.orifice_diameter(1)
    assert 860 * P.area1 ** 3 / (2 * 0.49 * (math.pi * d ** 2 / 4) ** 2) == pytest.approx(P.cq1)
    assert "hydropneumatic" in MODELS


# ---------------------------------------------------------------- against the linear model

CRIT = ("acc_rms", "travel_rms", "dtl_rms")


def test_small_amplitude_matches_linear_and_departs_with_amplitude(model):
    """1 mm step: within 1 % of the linear twin; the difference grows with the height."""
    dt, lin = 1e-3, twin()
    diffs = []
    for h in (0.001, 0.01, 0.05):
        road = StepRoad(h, 0.5).profile(dt, 3.0)
        a = _run(model, road, dt).criteria
        b = _run(lin, road, dt, lin.p()).criteria
        diffs.append(max(abs(a[k] / b[k] - 1) for k in CRIT))
    assert diffs[0] < 0.01
    assert diffs[0] < diffs[1] < diffs[2]
    assert diffs[2] > 0.05


# ---------------------------------------------------------------- energy

def _ramp(z, w):
    s = np.clip((z + w) / (2 * w), 0, 1)
    return np.where(z >= w, z, np.where(z <= -w, 0.0, 2 * w * (s ** 3 - s ** 4 / 2)))


def _antiderivative(fun, lo, hi, n=400001):
    """x -> int_0^x fun, tabulated on a fine grid (numpy)."""
    grid = np.linspace(lo, hi, n)
    table = cumulative_trapezoid(fun(grid), grid, initial=0.0)
    table -= np.interp(0.0, grid, table)
    return lambda x: np.interp(x, grid, table)


def test_energy_balance_closes(model):
    """Road work = dissipation + change of kinetic, potential, gas, tire and stop energy.

    The big bump on a radial tire: quadratic valves, gas nonlinearity, end stops and
    lift-off all take part. The bump is given held over each sample (a profile with
    ``hold="zero"``), so the road acts at the jumps only and its work is exact;
    the dissipation is a trapezoid of the valve powers, with the node velocity
    differentiated from its history.
    """
    P = HydropneumaticParameters(kt=KT_RADIAL)
    dt, horizon = 2e-4, 2.0
    bump = RoadProfile(_big_bump(dt, horizon), dt, "zero")
    h = _run(model, bump, dt, model.p(P)).history
    assert h["lift_off"].max() == 1 and h["stop_contact"].max() == 1  # all nonlinearity active
    xo, xs, xu, vs, vu, x3 = (h[c].to_numpy() for c in ("xo", "xs", "xu", "vs", "vu", "x3"))
    L = (P.ms + P.mu) * G
    # stored energy: kinetic, gravity, gas (closed form of the polytropic law), tire, stops
    def gas(i, d):
        area = getattr(P, f"area{i}")
        p0 = P.p_atm + P.ms * G / area
        V0 = P.n * p0 * area ** 2 / getattr(P, f"k{i}")
        V = V0 - area * d
        return p0 * V0 / (P.n - 1) * ((V0 / V) ** (P.n - 1) - 1) - P.p_atm * (V0 - V)
    tire = _antiderivative(lambda z: _ramp(z, P.f_smooth), -2 * L, 30 * L, 2000001)
    stop = _antiderivative(lambda q: P.k_stop * _ramp(q, P.s_smooth) ** 2, -0.01, 0.2)

    def tire_energy(xo_, xu_):  # int Ft d(xo - xu), z = kt (xo - xu) + L
        return (tire(P.kt * (xo_ - xu_) + L) - tire(L)) / P.kt

    e = xs - xu
    E = (0.5 * P.ms * vs ** 2 + 0.5 * P.mu * vu ** 2 + P.ms * G * xs + P.mu * G * xu
         + gas(1, x3 - xs) + gas(2, xu - x3) + tire_energy(xo, xu)
         + stop(P.travel_compression - e) + stop(e - P.travel_rebound))
    # the road moves at the jumps of its hold: xo_{k-1} -> xo_k with the wheel at xu_k
    prev = np.concatenate([[0.0], xo[:-1]])
    work = np.sum(tire_energy(xo, xu) - tire_energy(prev, xu))
    v = vu - vs
    eps = P.v_smooth
    Fc1 = P.c1 * v + P.cq1 * v * (np.sqrt(v ** 2 + eps ** 2) - eps)
    Fc2 = ((h["p1"] - P.p_atm) * P.area1 - (h["p2"] - P.p_atm) * P.area2).to_numpy()
    w = vu - np.gradient(x3, dt, edge_order=2)
    diss = trapezoid(Fc1 * v + Fc2 * w, dx=dt)
    # the final stored energy after the last sample's hold: E[-1] already at xo[-1]
    balance = work - diss - (E[-1] - E[0])
    assert work > 50.0 and diss > 0.9 * work
    assert h["contact_force"].max() < 30 * L and np.abs(e).max() < 0.2  # inside the tables
    assert abs(balance) < 1e-4 * work, (work, diss, E[-1] - E[0], balance)


# ---------------------------------------------------------------- lift-off, stops

def test_large_bump_lifts_the_tire_and_engages_the_stop(model):
    P = HydropneumaticParameters(kt=KT_RADIAL)
    dt = 1e-3
    res = _run(model, _big_bump(dt, 2.0), dt, model.p(P))
    h = res.history
    ft = h["contact_force"].to_numpy()
    assert ft.min() >= 0.0  # never negative
    # the evaluator counts the samples of zero contact force (dtl <= -static load)
    assert res.criteria["lift_off_fraction"] == np.mean(ft == 0.0) > 0
    off = h["lift_off"].to_numpy() == 1
    assert off.sum() >= 20  # the wheel is off the ground for some tens of ms
    assert np.all(ft[off] <= 0.2 * P.f_smooth)  # within the smoothing width when off
    assert np.sum(ft == 0.0) >= 10  # exactly zero beyond it
    np.testing.assert_allclose(h["dtl"].to_numpy(), ft - (P.ms + P.mu) * G, atol=1e-9)
    # compression stop engaged: strut extension beyond -0.08 m, stop pushes the body up
    on = h["stop_contact"].to_numpy() == 1
    assert on.any() and h["f_stop"].max() > 1000.0
    assert (-h["travel"]).min() < P.travel_compression
    # the linear twin would pull the road: its tire force goes negative on the same bump
    lin = twin()
    hl = _run(lin, _big_bump(dt, 2.0), dt, lin.p(kt=KT_RADIAL)).history
    assert (hl["dtl"] + (P.ms + P.mu) * G).min() < -500.0


# ---------------------------------------------------------------- integration

@pytest.mark.slow
def test_rk4_observed_order_on_the_smooth_case(model):
    """A 3 cm step (gas and valve nonlinear, no stop, no lift-off): order ~4 in M.

    Steps of 1.25 ms and below: at 5 ms the 0.01 m/s valve smoothing (large
    high derivatives where a flow reverses) lowers the observed order to ~3.
    """
    dt = 0.01
    road = StepRoad(0.03, 0.2).profile(dt, 1.5)
    def final(M):
        ev = MultipleShooting(model, len(road) - 1, dt, M=M, weighting=False, jit=False)
        return ev.run(road, model.p()).history[["xs", "xu", "x3", "vs", "vu"]].to_numpy()
    ref = final(512)
    e = [np.abs(final(M) - ref).max() for M in (8, 16, 32, 64)]
    orders = np.log2(np.array(e[:-1]) / np.array(e[1:]))
    assert np.all((orders > 3.5) & (orders < 4.6)), orders
    h = _run(model, road, dt).history
    assert h["stop_contact"].max() == 0 and h["lift_off"].max() == 0


def test_cvodes_agrees_with_rk4_on_the_stops(model):
    """Stiff end-stop contact and lift-off: RK4 at 1 ms against CVODES (tolerance 1e-8)."""
    dt = 1e-3
    road, p = _big_bump(dt, 1.0), model.p(kt=KT_RADIAL)
    a = _run(model, road, dt, p).criteria
    b = _run(model, road, dt, p, integrator="cvodes").criteria
    assert a["stop_contact_mean"] > 0 and a["lift_off_mean"] > 0
    for k in ("acc_rms", "travel_rms", "dtl_rms", "f_stop_peak", "acc_peak"):
        assert a[k] == pytest.approx(b[k], rel=2e-3), k


# ---------------------------------------------------------------- failure

def test_collapsing_gas_volume_is_reported_not_returned(model):
    """Gas springs of 10 MN/m hold 0.38 mm of stroke: RK4 at 1 ms diverges on a 0.1 m step."""
    dt = 1e-3
    road = StepRoad(0.1, 0.2).profile(dt, 1.0)
    p = model.p(k1=1e7, k2=1e7)
    crit = _run(model, road, dt, p).criteria
    with pytest.raises(ValueError, match="smaller dt, more substeps M, or integrator='cvodes'"):
        require_finite(crit, "hydropneumatic step")
    # the batch path of the design problem gives inf, and the run goes on
    prob = TimeDomainProblem(model, [road], dt, variables=("k1", "k2"),
                             bounds={"k1": (1.5e4, 2e7), "k2": (1.5e4, 2e7)}, weights=WEIGHTS)
    cost = prob(np.array([[1e7, 1e7], [15000.0, 15000.0]]))
    assert cost[0] == math.inf and math.isfinite(cost[1])


# ---------------------------------------------------------------- the numpy peer, the CLIs

ROOT = Path(__file__).resolve().parents[2]


def _load(name):
    return load_study(name)


def test_numpy_peer_equations_agree_with_the_model(model):
    """The plain-numpy equations (written from the docstring) give the same xdot."""
    rng = np.random.default_rng(3)
    P = HydropneumaticParameters(kt=KT_RADIAL)
    f = rhs(P)
    scale = np.array([0.04, 1.0, 0.04, 2.0, 0.03])  # gas volumes stay > 0
    for _ in range(50):
        x, xo = rng.normal(size=5) * scale, rng.normal() * 0.05
        ours = np.array(model.f(x, xo, model.p(P))[0]).ravel()
        np.testing.assert_allclose(ours, f(x, xo)[0], rtol=1e-9, atol=1e-9)


def test_numpy_ramp_is_max_outside_its_band_and_smooth_at_its_edges():
    """max(z, 0) beyond +-width; value and slope continuous at the edges (finite differences)."""
    w, h = 0.5, 1e-7
    for z in (-3.0, -0.51, 0.51, 2.0):
        assert ramp(z, w) == max(z, 0.0)
    for edge, slope in ((-w, 0.0), (w, 1.0)):  # one-sided slopes: band side, outer side
        assert ramp(edge, w) == pytest.approx(max(edge, 0.0), abs=1e-15)
        assert (ramp(edge, w) - ramp(edge - h, w)) / h == pytest.approx(slope, abs=1e-5)
        assert (ramp(edge + h, w) - ramp(edge, w)) / h == pytest.approx(slope, abs=1e-5)


def test_numpy_rk4_and_solve_ivp_agree_with_the_evaluator(model):
    """The numpy RK4 loop repeats the evaluator's RK4 (M = 1) to rounding; solve_ivp
    (RK45, tight tolerances) agrees with both to the error of RK4 at 2 ms."""
    from models.road import RandomRoad
    dt = 2e-3
    road = RandomRoad("E", 20.0).profile(dt, 1.0, np.random.default_rng(2))
    ours = _run(model, road, dt).criteria
    rk4, nrk = rk4_criteria(HydropneumaticParameters(), road, dt)
    ivp, nfev = solve_ivp_criteria(HydropneumaticParameters(), road, dt)
    assert nrk == 4 * (len(road) - 1) and nfev > nrk / 4
    assert tuple(rk4) == tuple(ivp) == CRITERIA and set(CRITERIA) <= set(ours)
    for k in ("acc_rms", "acc_peak", "travel_rms", "travel_peak", "dtl_rms", "dtl_peak"):
        assert rk4[k] == pytest.approx(ours[k], rel=1e-9), k
        assert ivp[k] == pytest.approx(ours[k], rel=1e-4), k


def test_gas_force_is_the_polytropic_law():
    """m_s g at rest, slope k_i there (central difference), p V^n constant, the CasADi
    model's pressures, and NaN once the gas volume is used up."""
    P = HydropneumaticParameters(n=1.0, k2=25000.0)
    model = hydropneumatic(P)
    h = 1e-7
    for i in (1, 2):
        area, k = getattr(P, f"area{i}"), getattr(P, f"k{i}")
        p0 = P.p_atm + P.ms * G / area
        V0 = P.n * p0 * area ** 2 / k
        assert P.gas_force(i, 0.0) == pytest.approx(P.ms * G, rel=1e-13)
        slope = (P.gas_force(i, h) - P.gas_force(i, -h)) / (2 * h)
        assert slope == pytest.approx(k, rel=1e-6)
        d = np.array([-0.05, 0.02, 0.1])
        p = P.gas_force(i, d) / area + P.p_atm
        np.testing.assert_allclose(p * (V0 - area * d), p0 * V0, rtol=1e-12)  # isothermal
        assert np.isnan(P.gas_force(i, np.array([V0 / area, 2 * V0 / area]))).all()
    for d in (-0.05, 0.02):  # node up by d: gas 1 compressed by d, gas 2 by -d
        y = dict(zip(model.outputs, np.array(model.f([0, 0, 0, 0, d], 0.0, model.p())[1]).ravel()))
        assert P.gas_force(1, d) == pytest.approx((y["p1"] - P.p_atm) * P.area1, rel=1e-12)
        assert P.gas_force(2, -d) == pytest.approx((y["p2"] - P.p_atm) * P.area2, rel=1e-12)


def test_simulate_cli_accepts_the_model(capsys):
    simulate = _load("simulate")
    code = simulate.main(["--model", "hydropneumatic", "--horizon", "1", "--dt", "0.002",
                          "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    crit = json.loads(out)["criteria"]
    assert all(math.isfinite(v) for v in crit.values()) and crit["dtl_rms"] > 0
    code = simulate.main(["--model", "hydropneumatic", "--stationary"])
    out, err = capsys.readouterr()
    assert code == 2 and "time-domain" in err and len(err.strip().splitlines()) == 1


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    study = _load("nonlinear")
    out = tmp_path_factory.mktemp("nonlinear")
    assert study.main(["--quick", "--out", str(out), "--quiet"]) == 0
    return study, out


@pytest.mark.slow
def test_study_quick_writes_its_files(quick):
    _, out = quick
    for stem in ("criteria", "force_travel", "history", "optimum"):
        png = out / f"nonlinear_{stem}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10000
        assert len(pd.read_csv(png.with_suffix(".csv"))) > 1
    meta = json.loads((out / "nonlinear.json").read_text())
    assert meta["inputs"]["quick"] is True and meta["findings"]["summary"]
    timing = json.loads((out / "nonlinear_timing.json").read_text())
    assert timing["total"] > 0


@pytest.mark.slow
def test_study_rows_match_independent_simulations(quick):
    """Linear rows against the exact response to the road linear between its samples
    (scipy.linalg.expm, :func:`reference.foh_maps`); nonlinear rows against solve_ivp."""
    from models.road import RandomRoad
    from reference import foh_maps
    study, out = quick
    q = study.QUICK
    classes = pd.read_csv(out / "nonlinear_classes.csv")
    lin = twin()
    A, B, C, D = lin.linearize(lin.p())
    dt = q["dt"]
    Phi, B0, B1 = foh_maps(A, B, dt)
    for c in q["classes"]:
        road = RandomRoad(c, 20.0).profile(dt, q["horizon"], np.random.default_rng(1))
        n = len(road) - 1
        x, dtl = np.zeros(5), []
        for k in range(n):
            dtl.append(float((C @ x + D[:, 0] * road[k])[OUTPUTS.index("dtl")]))
            x = Phi @ x + B0[:, 0] * road[k] + B1[:, 0] * road[k + 1]
        row = classes[(classes.road_class == c) & (classes.model == "linear")].iloc[0]
        assert row.dtl_rms == pytest.approx(np.sqrt(np.mean(np.square(dtl))), rel=1e-4)
        crit, _ = solve_ivp_criteria(HydropneumaticParameters(), road, dt)
        row = classes[(classes.road_class == c) & (classes.model == "nonlinear")].iloc[0]
        for k in ("dtl_rms", "acc_rms", "travel_peak"):
            assert row[k] == pytest.approx(crit[k], rel=2e-3), (c, k)


def test_study_linear_optimum_is_class_invariant(quick):
    """Linear model, cost normalised on the same road: the class only scales the road."""
    _, out = quick
    opt = pd.read_csv(out / "nonlinear_optima.csv")
    lc = opt["linear_cost_of_linear_optimum"].to_numpy()
    assert np.ptp(lc) <= 1e-9 * lc.max()
    assert (opt.method == "ipopt").any()


@pytest.mark.parametrize("argv, words", [
    (["--classes", "Z"], "invalid choice"),
    (["--ipopt-classes", "E"], "not among the classes"),
    (["--out", "FILE"], "exists and is not a folder"),
    (["--horizon", "0.0035"], "multiple"),
    (["--mu", "6", "--lam", "6"], "must be > --mu 6"),
    (["--horizon-step", "0.5"], "the horizon must be longer"),
    (["--shooting", "7"], "must divide the 500 samples of --opt-horizon"),
])
def test_study_bad_arguments_are_one_line_errors(capsys, argv, words, tmp_path):
    study = _load("nonlinear")
    (tmp_path / "file").write_text("")
    argv = [str(tmp_path / "file") if a == "FILE" else a for a in argv]
    code = study.main(["--quick", "--quiet", *argv])
    err = capsys.readouterr().err
    assert code == 2 and words in err and len(err.strip().splitlines()) == 1
    assert err.startswith("nonlinear.py: error:")


@pytest.mark.slow
def test_study_rerun_reproduces_every_data_file(quick, tmp_path):
    """Same seeds, same bytes: every file but the timings."""
    study, out = quick
    assert study.main(["--quick", "--out", str(tmp_path), "--quiet"]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted(p.name for p in tmp_path.iterdir())
    for name in names:
        if not name.endswith("_timing.json"):
            assert (out / name).read_bytes() == (tmp_path / name).read_bytes(), name


def test_sweep_and_shooting_nlp_accept_the_model(model):
    """The batch sweep equals one-by-one simulations; the shooting gaps vanish on a simulation."""
    import casadi as ca
    from design.problem.scenario import Scenario
    from design.sweep import latin_hypercube, sweep
    from models.hydropneumatic import HYDROPNEUMATIC_BOUNDS
    designs = latin_hypercube(HYDROPNEUMATIC_BOUNDS, 3, rng=5)
    sc = Scenario(road_class="E", horizon=1.0, dt=2e-3, seeds=(3,))
    frame = sweep(designs, [sc], model=model, chunk_size=3)
    road = sc.profiles()[0]
    ev = MultipleShooting(model, len(road) - 1, 2e-3)
    rm = sc.road_model()
    for i, row in designs.iterrows():  # from the linearisation's stationary sample (scipy)
        p = model.p(**row.to_dict())
        A, B, _, _ = ev.model.linearize(p)
        x0 = stationary_sample(A, B, rm.sigma ** 2 * rm.intensity, 3)
        crit = ev.run(road, p, x0=x0).criteria
        assert frame.loc[i, "dtl_rms"] == pytest.approx(crit["dtl_rms"], rel=1e-10)
    # multiple shooting, N = 5: nodes from a simulation close the gaps to rounding
    ev5 = MultipleShooting(model, len(road) - 1, 2e-3, N=5)
    p = model.p()
    X = np.zeros((ev5.model.nx, 6))  # the evaluator appends the Wk filter states
    for k in range(5):
        sl = slice(k * ev5.L, (k + 1) * ev5.L)
        X[:, k + 1] = np.array(ev5.interval(X[:, k], ev5.inputs(road)[:, sl],
                                            ev5.window()[:, sl], p)[0]).ravel()
    gaps, q, _ = ev5.gaps(ca.DM(X), ev5.inputs(road), ev5.window(), ca.DM(p))
    assert np.abs(np.array(ca.evalf(gaps))).max() < 1e-12


@pytest.mark.slow
def test_study_wide_box_writes_only_what_depends_on_the_box(tmp_path):
    """(a) is at Table 3 whatever the box: --box wide writes (b) alone, its
    optima within the documented wide box (c >= 300 N s/m, k >= 7500 N/m)."""
    study = _load("nonlinear")
    assert study.main(["--quick", "--box", "wide", "--out", str(tmp_path), "--quiet"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["nonlinear_wide.json", "nonlinear_wide_timing.json", "nonlinear_wide_optima.csv",
         "nonlinear_wide_force_travel.png", "nonlinear_wide_force_travel.csv",
         "nonlinear_wide_optimum.png", "nonlinear_wide_optimum.csv"])
    opt = pd.read_csv(tmp_path / "nonlinear_wide_optima.csv")
    assert (opt[["c1", "c2"]] >= 300.0).all().all() and (opt[["k1", "k2"]] >= 7500.0).all().all()
    meta = json.loads((tmp_path / "nonlinear_wide.json").read_text())
    assert "class_ratio_nonlinear_to_linear" not in meta["findings"] and meta["findings"]["optimum"]
