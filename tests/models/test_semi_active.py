"""The semi-active car: its laws by hand, the passive limit, dissipation, the valve.

References, none of them the model's code: each law's formula written again
in numpy and applied to the recorded signals of a simulation; Newton's law by
hand; the passive car (``models.passive``) for a constant coefficient; the
closed-form step response of a first-order lag; the leaky integrator's exact
discretisation; CasADi's virtual machine for the compiled fast path.
"""

import math

import numpy as np
import pytest

from design.evaluate.shooting import MultipleShooting
from design.evaluate.start import CompanionStart, StationaryStart, start_normals
from design.evaluate.stationary import Stationary
from design.optimize.limits import lq
from models import passive
from models.laws import LAWS, Gain, Law, clip, clipped_optimal, safe_quotient
from models.road import RandomRoad
from models.semi_active import EXTRA_OUTPUTS, semi_active, semi_active_parameters

DT = 1e-3
ROAD = RandomRoad("D", 20.0)
REC = 300
"""Samples of the recorded trajectory the hand computations read (0.3 s)."""


@pytest.fixture(autouse=True)
def _virtual_machine(request, monkeypatch):
    """CasADi's VM runs these 20 s faster than a C compiler builds them (the
    compiled path has its own test, :func:`test_the_fast_path_agrees_with_the_virtual_machine`)."""
    if "fast_path" not in request.node.name:
        monkeypatch.setenv("SUSPENSION_JIT", "0")


@pytest.fixture(scope="module")
def road():
    """A full 20 s class-D road at 1 ms."""
    return ROAD.profile(DT, 20.0, np.random.default_rng(7))


def simulate(model, road, p, seed=7):
    """One run with history from the stationary start of ``seed``."""
    ev = MultipleShooting(model, road.size - 1, DT)
    x0 = StationaryStart(ev.model, ROAD).sample(p, start_normals(seed, 1 + ev.model.nx))
    return ev.run(road, p, x0=x0)


def hand_command(name, h, P, K=None):
    """The raw command of law ``name`` from the recorded signals ``h`` (numpy)."""
    v, acc = h["travel_rate"].to_numpy(), h["acc"].to_numpy()
    vs = h["vs_est"].to_numpy() if "vs_est" in h else None
    vu = vs + v if vs is not None else None
    cmin, cmax = P["c_min"], P["c_max"]
    q = lambda num: num / np.where(v == 0, 1.0, v)
    if name == "constant":
        return np.full(len(h), P["c"])
    if name == "skyhook":
        return q(-P["c_sky"] * vs)
    if name == "skyhook_onoff":
        return np.where(vs * (vs - vu) > 0, cmax, cmin)
    if name == "groundhook":
        return q(P["c_gnd"] * vu)
    if name == "hybrid":
        return q(-P["c_sky"] * vs + P["c_gnd"] * vu)
    if name == "add":
        return np.where(acc * (-v) > 0, cmax, cmin)
    if name == "sh_add":  # Savaresi & Spelta (2007), their eq. with xs' - xt' = -v
        sky = (acc ** 2 - P["alpha"] ** 2 * vs ** 2 <= 0) & (vs * (-v) > 0)
        add = (acc ** 2 - P["alpha"] ** 2 * vs ** 2 > 0) & (acc * (-v) > 0)
        return np.where(sky | add, cmax, cmin)
    if name == "clipped_optimal":
        z = np.column_stack([h["travel"], h["vs"], h["tire_deflection"], h["vu"]])
        return q(-z @ K[:4] - P["k1"] * h["travel"].to_numpy())
    raise KeyError(name)


def lq_gain():
    """An LQ gain on the 4 car states (unweighted ACC: no filter states)."""
    return lq("table3", ROAD, {"acc": 1.0, "dtl": 1e-5, "sws": 1e3}).K


LAW_NAMES = sorted(LAWS) + ["clipped_optimal"]


@pytest.mark.parametrize("name", LAW_NAMES)
def test_each_law_by_hand_and_dissipative_over_a_full_road(name, road):
    """The command, the force and Newton's law by hand on 0.3 s of the run; over the
    whole 20 s the damper only absorbs and its coefficient stays in range."""
    K = lq_gain() if name == "clipped_optimal" else None
    model = semi_active(clipped_optimal(K) if K is not None else name)
    P = dict(zip(model.parameters, model.p()))
    h = simulate(model, road, model.p()).history
    rec = h.iloc[:REC]
    want = np.clip(hand_command(name, rec, P, K), P["c_min"], P["c_max"])
    np.testing.assert_allclose(rec["c_cmd"], want, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(rec["damper_force"], rec["c"] * rec["travel_rate"], rtol=1e-13)
    newton = P["k1"] * rec["travel"] + rec["damper_force"]          # m_s a_s = F
    np.testing.assert_allclose(P["ms"] * rec["acc"], newton, rtol=1e-11, atol=1e-9)
    wheel = P["kt"] * rec["tire_deflection"] - newton                # m_u a_u = kt (xo - xu) - F
    np.testing.assert_allclose(P["mu"] * rec["wheel_acc"], wheel, rtol=1e-11, atol=1e-8)
    # the whole road: force times relative velocity (vs - vu) never positive
    assert (h["damper_force"] * -h["travel_rate"] <= 0).all()
    assert (h["power_diss"] >= 0).all()
    span = P["c_max"] - P["c_min"]
    assert h["c"].min() >= P["c_min"] - 1e-6 * span and h["c"].max() <= P["c_max"] + 1e-6 * span
    if name not in ("constant",):  # the law does move the valve
        assert h["c"].std() > 0.05 * span


def test_the_estimator_is_a_leaky_integral_of_the_body_accelerometer(road):
    """vs_est against the exact discretisation of v' = a - w v with a held over each
    sample (the recorded a at the sample; RK4 sees it vary: 1e-3 of the signal)."""
    model = semi_active("skyhook")
    h = simulate(model, road, model.p()).history.iloc[:2000]
    w = 2 * math.pi * model.p(f_est=0.2)[model.parameters.index("f_est")]
    a, v = h["acc"].to_numpy(), h["vs_est"].to_numpy()
    e = math.exp(-w * DT)
    pred = v[:-1] * e + 0.5 * (a[:-1] + a[1:]) * (1 - e) / w      # trapezoid of the input
    assert np.abs(pred - v[1:]).max() <= 1e-5 * np.abs(v).max()
    # the estimate follows the body velocity above the corner
    assert np.corrcoef(h["vs_est"], h["vs"])[0, 1] > 0.95


def test_the_valve_is_a_first_order_lag_of_its_bandwidth():
    """A command step from c_min to c_max at rest: c(t) = c_max - (c_max - c_min) e^{-w t},
    and exactly (RK4 on a linear lag) the scheme's amplification R(-w dt)^k."""
    model = semi_active(None)
    p = model.p(bandwidth=15.0)
    P = dict(zip(model.parameters, p))
    n = 200
    ev = MultipleShooting(model, n, DT, weighting=False)
    x0 = np.zeros(model.nx)
    x0[4] = (P["c_min"] - 0.5 * (P["c_min"] + P["c_max"])) / 1e3   # the valve at c_min
    u = np.vstack([np.zeros(n), np.full(n, P["c_max"])])
    h = ev.run(u, p, x0=x0).history
    t = h["t"].to_numpy()
    z = -2 * math.pi * 15.0 * DT
    R = 1 + z + z ** 2 / 2 + z ** 3 / 6 + z ** 4 / 24
    gap = P["c_max"] - P["c_min"]
    np.testing.assert_allclose(h["c"], P["c_max"] - gap * R ** np.arange(n), rtol=1e-12)
    exact = P["c_max"] - gap * np.exp(-2 * math.pi * 15.0 * t)
    np.testing.assert_allclose(h["c"], exact, rtol=1e-6)                 # w dt = 0.09
    # the car is at rest: no velocity, no damper force
    assert np.abs(h["damper_force"]).max() == 0


def test_a_constant_law_is_the_passive_car_to_round_off(road):
    """Time domain, stationary start: the constant law at c, and skyhook with c_min = c_max = c."""
    ref_model = passive()
    ev = MultipleShooting(ref_model, road.size - 1, DT)
    ref = simulate(ref_model, road, ref_model.p(c1=1500.0)).criteria
    for model, p in ((m := semi_active("constant"), m.p(c=1500.0)),
                     (s := semi_active("skyhook"), s.p(c_min=1500.0, c_max=1500.0))):
        got = simulate(model, road, p).criteria
        for k in ("acc_wk_rms", "acc_rms", "dtl_rms", "sws_rms", "dtl_peak", "xs_rms"):
            assert got[k] == pytest.approx(ref[k], rel=1e-12), (model.name, k)
        assert got["power_diss_mean"] == pytest.approx(
            1500.0 * got["travel_rate_rms"] ** 2, rel=1e-12)


def test_the_start_is_the_companion_passive_sample_embedded():
    """The sample of the passive car at c_ref, same normals (a prefix of the longer
    draw), with c = c_ref and vs_est = vs; its Jacobian against differences."""
    assert np.array_equal(start_normals(3, 20)[:7], start_normals(3, 7))
    model = semi_active("skyhook")
    ev = MultipleShooting(model, 10, DT)
    start = StationaryStart(ev.model, ROAD)
    assert isinstance(start, CompanionStart)
    p = model.p(c_min=600.0, c_max=2400.0)
    xi = start_normals(5, 1 + ev.model.nx)
    x0 = start.sample(p, xi)
    pm = passive()
    pev = MultipleShooting(pm, 10, DT)
    xp = StationaryStart(pev.model, ROAD).sample(pm.p(c1=1500.0, k1=p[3]), xi[:1 + pev.model.nx])
    np.testing.assert_allclose(x0[:4], xp[:4], rtol=1e-13)
    np.testing.assert_allclose(x0[-8:], xp[-8:], rtol=1e-13)         # the Wk states
    assert x0[4] == 0 and x0[5] == x0[1]                              # c = c_ref, vs_est = vs
    J = start.sample_jacobian(p, xi)
    j = model.parameters.index("c_max")
    h = 1.0
    fd = (start.sample(p + h * np.eye(len(p))[j], xi) - start.sample(p - h * np.eye(len(p))[j],
                                                                      xi)) / (2 * h)
    np.testing.assert_allclose(J[:, j], fd, rtol=1e-5, atol=1e-12)


def test_the_fast_path_agrees_with_the_virtual_machine():
    """A law with a quotient and a switch, smoothed, 0.25 s, a batch of designs."""
    u = RandomRoad("E", 20.0).profile(DT, 0.25, np.random.default_rng(2))
    mixed = Law("mixed", lambda m, g: safe_quotient(-g["c_sky"] * m.vs, m.travel_rate)
                + m.switch(-m.acc * m.travel_rate, 0.1), {"c_sky": Gain(3000.0)})
    for model in (semi_active(mixed, smooth=True),):
        fast = MultipleShooting(model, 250, DT)
        slow = MultipleShooting(model, 250, DT, fast=False, jit=False)
        assert fast.fast and not slow.fast
        P = np.tile(model.p(), (3, 1))
        P[:, model.parameters.index("c_max")] *= np.linspace(0.8, 1.3, 3)
        for a, b in zip(fast.criteria(u, P), slow.criteria(u, P)):
            for k in ("acc_wk_rms", "dtl_rms", "c_mean", "at_c_max_mean", "power_diss_mean"):
                assert a[k] == pytest.approx(b[k], rel=1e-11, abs=1e-14), (model.name, k)


def test_the_smooth_clip_tends_to_the_clip():
    import casadi as ca
    x = ca.SX.sym("x")
    xs = np.linspace(-1000.0, 4000.0, 501)
    exact = np.clip(xs, 400.0, 3000.0)
    for beta in (10.0, 100.0, 1000.0):
        f = ca.Function("f", [x], [clip(x, 400.0, 3000.0, beta)])
        got = np.array(f(xs)).ravel()
        assert np.all((got >= 400.0 - 1e-9) & (got <= 3000.0 + 1e-9))
        assert np.abs(got - exact).max() <= math.log(2) / beta * 2600.0 * (1 + 1e-9)


def test_a_user_law_in_a_few_lines():
    """A law of the relative velocity and travel only (what a ride-height sensor gives)."""
    soft = Law("soft", lambda m, g: g["c0"] + g["g_v"] * m.travel_rate ** 2,
               gains={"c0": Gain(800.0, (100.0, 5000.0)), "g_v": Gain(1e4, (0.0, 1e5),
                                                                        "N s^3/m^3")})
    model = semi_active(soft, "compact")
    assert model.parameters[-2:] == ("c0", "g_v") and "vs_est" not in model.states
    u = ROAD.profile(DT, 1.0, np.random.default_rng(1))
    h = simulate(model, u, model.p()).history
    P = dict(zip(model.parameters, model.p()))
    want = np.clip(P["c0"] + P["g_v"] * h["travel_rate"] ** 2, P["c_min"], P["c_max"])
    np.testing.assert_allclose(h["c_cmd"], want, rtol=1e-12)


def test_bad_input_is_refused_in_one_line():
    import casadi as ca
    stray = ca.SX.sym("stray")
    cases = [
        (lambda: semi_active("sky_hook"), "unknown law 'sky_hook'"),
        (lambda: semi_active_parameters("skyhook", c_min=3000.0, c_max=1000.0),
         "c_min = 3000.0 > c_max = 1000.0"),
        (lambda: semi_active_parameters("skyhook", bandwidth=-5.0), "bandwidth = -5.0"),
        (lambda: semi_active(Law("bad", lambda m, g: m.acc * stray)),
         "not a function of the measurements: it depends on stray"),
        (lambda: semi_active(Law("text", lambda m, g: "c_max")), "gave str"),
        (lambda: Law("nolaw", 1200.0), "command must be a function"),
        (lambda: semi_active("clipped_optimal"), "needs the LQ gain"),
        (lambda: Stationary(semi_active("add"), ROAD), "time domain"),
    ]
    for make, text in cases:
        with pytest.raises(ValueError, match=None) as err:
            make()
        message = str(err.value)
        assert text in message and "\n" not in message, message


def test_outputs_and_parameters():
    model = semi_active("sh_add", "light_truck", smooth=True)
    assert model.outputs[-len(EXTRA_OUTPUTS) - 1:] == EXTRA_OUTPUTS + ("vs_est",)
    P = dict(zip(model.parameters, model.p()))
    crit = 2 * math.sqrt(62200.0 * 700.0)
    assert P["c_min"] == round(0.1 * crit, -1) and P["c_max"] == round(0.8 * crit, -1)
    assert P["bandwidth"] == 20.0 and P["sharpness"] == 30.0
    assert not model.is_linear


def test_a_semi_active_damper_inside_a_network():
    """``k1 | c1`` with c1 semi-active is the semi-active car (1e-11); the twin with its
    second valve semi-active and c_min = c_max = c is the twin network with c2 = c (1e-12)."""
    from models.network import network_model
    from models.semi_active import semi_active_network
    u = ROAD.profile(DT, 2.0, np.random.default_rng(4))
    net = semi_active_network("k1 | c1", "c1", "hybrid", k1=15000.0)
    car = semi_active("hybrid")
    a, b = simulate(net, u, net.p(), seed=4).criteria, simulate(car, u, car.p(), seed=4).criteria
    for k in ("acc_wk_rms", "dtl_rms", "sws_rms", "c_mean", "power_diss_mean"):
        assert a[k] == pytest.approx(b[k], rel=1e-11), k
    twin = semi_active_network("c1 | k1 - (k2 | c2)", "c2", "add", c_min=1500.0, c_max=1500.0)
    assert "power_diss" not in twin.outputs          # an internal damper: not the strut's rate
    ref = network_model("c1 | k1 - (k2 | c2)", c2=1500.0)
    a = simulate(twin, u, twin.p(), seed=4).criteria
    b = simulate(ref, u, ref.p(), seed=4).criteria
    for k in ("acc_wk_rms", "dtl_rms", "sws_rms", "x_n1_travel_rms"):
        assert a[k] == pytest.approx(b[k], rel=1e-12), k
    with pytest.raises(ValueError, match="not one of its dampers"):
        semi_active_network("k1 | c1", "k1")
