"""Tests of the PI closed loop of the active twin-accumulator car (models.active_pi).

The closed loop is rebuilt here by hand from the linearisation of the
OPEN-LOOP model ``models.active()`` (inputs road ``xo`` and actuator force
``Fa``) and the controller of the paper's section 8,

    z' = e = -a_s,    Fa = Kp e + Ki z,    a_s = C_a x + D_ao xo + D_af Fa,

with the algebraic loop solved by hand,
``Fa = (-Kp C_a x - Kp D_ao xo + Ki z) / (1 + Kp D_af)``. That state space is
simulated with ``scipy.signal.lsim`` (exact solution, the road linear between
its samples as the library takes the random road: ``interp=True``) and
compared with the library's
``MultipleShooting(active_pi(), ...)`` (RK4 at 1 ms: agreement to about 1e-8
relative). Also: the skyhook equivalence ``Ki z = -Ki vs`` (numerical
integral of the simulated acceleration), equal transfer functions of the PI
loop and of a skyhook realisation built by hand, what "Kp acts as added mass"
does and does not mean, the PI benefit on the paper's optimised twins,
saturation, and the actuator power.
"""

import math

import numpy as np
import pytest
import scipy.signal as signal
from scipy.integrate import cumulative_trapezoid

from design.paper import TABLE6, TABLE7, TABLE8
from design.evaluate.shooting import MultipleShooting
from models import ActiveParameters, TwinParameters, active, active_pi, twin
from models.road import RandomRoad, StepRoad

DT = 1e-3
HORIZON = 3.0
N = round(HORIZON / DT)
PAPER_TWIN = {"random": {k: float(v[1]) for k, v in TABLE6.items()},
              "step": {k: float(v[1]) for k, v in TABLE7.items()}}
TWIN = PAPER_TWIN["random"]  # paper Table 6 optimum
PAPER_KI = {"random": float(TABLE8["ki"][1]), "step": float(TABLE8["ki"][2])}  # kp = 0


@pytest.fixture(scope="module")
def road():
    """A class-D random road, 3 s at 1 ms (seed 3)."""
    return RandomRoad().profile(DT, HORIZON, np.random.default_rng(3))


@pytest.fixture(scope="module")
def pi_sim():
    """The library's integral-form PI loop on the 3 s grid."""
    return MultipleShooting(active_pi(), N, DT)


def open_loop(params):
    """Linearisation of the open-loop active model: A, B (xo, fa), and the acc row."""
    m = active()
    A, B, C, D = m.linearize(m.p(params))
    i = m.output_index("acc")
    return A, B, C[i], D[i, 0], D[i, 1]


def closed_loop(params, form="pi"):
    """The PI loop (``form="pi"``, states x and z) or a skyhook realisation
    (``form="skyhook"``, Fa = -Ki vs - Kp a_s, states x) built by hand.

    Returns
    -------
    (A, B, C, D)
        Input the road; outputs (acc, fa).
    """
    A, B, ca_, dao, daf = open_loop(params)
    kp, ki, nx = params.kp, params.ki, A.shape[0]
    den = 1.0 + kp * daf
    if form == "pi":
        # Fa = Kx x + Kz z + Ko xo
        Kx, Kz, Ko = -kp * ca_ / den, ki / den, -kp * dao / den
        Ac = np.zeros((nx + 1, nx + 1))
        Bc = np.zeros((nx + 1, 1))
        Ac[:nx, :nx] = A + np.outer(B[:, 1], Kx)
        Ac[:nx, nx] = B[:, 1] * Kz
        Bc[:nx, 0] = B[:, 0] + B[:, 1] * Ko
        c_acc, d_acc = np.r_[ca_ + daf * Kx, daf * Kz], dao + daf * Ko
        Ac[nx] = -c_acc  # z' = -a_s
        Bc[nx, 0] = -d_acc
        c_fa, d_fa = np.r_[Kx, Kz], Ko
    else:
        # Fa (1 + Kp D_af) = -Ki vs - Kp (C_a x + D_ao xo), vs = x[1]
        Kx = (-ki * np.eye(nx)[1] - kp * ca_) / den
        Ko = -kp * dao / den
        Ac = A + np.outer(B[:, 1], Kx)
        Bc = (B[:, 0] + B[:, 1] * Ko)[:, None]
        c_acc, d_acc = ca_ + daf * Kx, dao + daf * Ko
        c_fa, d_fa = Kx, Ko
    return Ac, Bc, np.vstack([c_acc, c_fa]), np.array([[d_acc], [d_fa]])


def lsim(params, road, form="pi"):
    """Exact simulation of the hand-built loop, the road linear between its samples
    (first-order hold): (outputs, states)."""
    n = len(road) - 1
    t = np.arange(n) * DT
    _, y, x = signal.lsim(closed_loop(params, form), road[:n], t, interp=True)
    return y, x


def rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


# ---------------------------------------------------------------- skyhook equivalence

@pytest.mark.parametrize("kp", [0.0, 250.0])
def test_pi_loop_matches_hand_built_closed_loop(road, pi_sim, kp):
    params = ActiveParameters(**TWIN, kp=kp, ki=PAPER_KI["random"])
    y, x = lsim(params, road)
    h = pi_sim.run(road, active_pi().p(params)).history
    assert rel(h["acc"], y[:, 0]) < 1e-6
    assert rel(h["fa"], y[:, 1]) < 1e-6
    # the hand-built integrator state is -vs at every sample (z(0) = vs(0) = 0)
    assert np.max(np.abs(x[:, -1] + x[:, 1])) < 1e-9 * np.max(np.abs(x[:, 1]))


def test_integral_of_error_is_minus_body_velocity(road, pi_sim):
    """Ki * integral(-a_s) dt (trapezoid of the simulated acc) equals -Ki vs."""
    params = ActiveParameters(**TWIN, kp=0.0, ki=PAPER_KI["random"])
    h = pi_sim.run(road, active_pi().p(params)).history
    t = h["t"].to_numpy()
    integral = -params.ki * cumulative_trapezoid(h["acc"].to_numpy(), t, initial=0.0)
    _, x = lsim(params, road)  # vs from the independent simulation
    assert rel(integral, -params.ki * x[:, 1]) < 1e-3
    # and with kp = 0 the force is that integral term: Fa = Ki z = -Ki vs
    assert rel(h["fa"], integral) < 1e-3


@pytest.mark.filterwarnings("ignore::scipy.signal.BadCoefficients")
@pytest.mark.parametrize("kp", [0.0, 400.0])
def test_transfer_function_of_pi_equals_skyhook(kp):
    import control

    params = ActiveParameters(**TWIN, kp=kp, ki=PAPER_KI["random"])
    w = 2 * np.pi * np.array([0.2, 0.7, 1.5, 4.0, 10.0, 30.0])
    pi = closed_loop(params, "pi")
    sky = closed_loop(params, "skyhook")
    A, B, C, D = pi
    _, h_pi = signal.freqresp((A, B, C[:1], D[:1]), w)
    sys_sky = control.ss(sky[0], sky[1], sky[2][:1], sky[3][:1])
    h_sky = np.array([complex(np.squeeze(control.evalfr(sys_sky, 1j * wi))) for wi in w])
    assert np.allclose(h_pi, h_sky, rtol=1e-9, atol=0)
    # the library's skyhook form has the same response
    m = active_pi("skyhook")
    As, Bs, Cs, Ds = m.linearize(m.p(params))
    i = m.output_index("acc")
    _, h_lib = signal.freqresp((As, Bs, Cs[i:i + 1], Ds[i:i + 1]), w)
    assert np.allclose(h_lib, h_sky, rtol=1e-9, atol=0)
    # the PI realisation's extra pole at 0 is uncontrollable from the road
    # (z + vs is constant): its road-to-acc response has no integrator
    num, den = signal.ss2tf(A, B, C[:1], D[:1])
    assert abs(np.polyval(num[0], 0.0)) < 1e-9 * np.max(np.abs(num))


# ---------------------------------------------------------------- Kp as added mass

def test_kp_is_added_body_mass_with_reaction_on_the_wheel(road, pi_sim):
    """Ki = 0: a_s = strut / (ms + Kp) exactly, Fa = -Kp a_s; but the car is NOT
    the twin with a heavier body, because -Fa = Kp a_s acts on the wheel."""
    kp = 300.0
    params = ActiveParameters(**TWIN, kp=kp, ki=0.0)
    h = pi_sim.run(road, active_pi().p(params)).history
    _, x = lsim(params, road)
    xs, vs, xu, vu, x3 = (x[:, i] for i in range(5))
    strut = TWIN["c1"] * (vu - vs) + TWIN["k1"] * (x3 - xs)  # from independent states
    ms, mu = params.ms, params.mu
    assert rel(h["acc"], strut / (ms + kp)) < 1e-6
    assert np.max(np.abs(h["fa"] + kp * h["acc"])) < 1e-9 * np.max(np.abs(h["fa"]))
    # wheel: mu a_u = dtl - strut - Fa = dtl - strut ms / (ms + Kp)
    assert rel(mu * h["wheel_acc"], h["dtl"] - strut * ms / (ms + kp)) < 1e-6
    # the twin with body mass ms + Kp has no reaction force on the wheel
    tw = twin()
    heavy = MultipleShooting(tw, N, DT).run(road, tw.p(TwinParameters(**TWIN, ms=ms + kp)))
    assert rel(heavy.history["acc"], h["acc"]) > 0.05


# ---------------------------------------------------------------- PI benefit

@pytest.mark.parametrize("kind", ["random", "step"])
def test_pi_reduces_body_acceleration_of_optimised_twin(kind):
    horizon = 5.0
    n = round(horizon / DT)
    q = (RandomRoad().profile(DT, horizon, np.random.default_rng(1)) if kind == "random"
         else StepRoad().profile(DT, horizon))
    m = active_pi()
    ev = MultipleShooting(m, n, DT)
    off = ev.run(q, m.p(ActiveParameters(**PAPER_TWIN[kind], kp=0.0, ki=0.0)))
    on = ev.run(q, m.p(ActiveParameters(**PAPER_TWIN[kind], kp=0.0, ki=PAPER_KI[kind])))
    # ki = 0 is the passive twin network (an independent model)
    tw = twin()
    passive_twin = MultipleShooting(tw, n, DT).run(q, tw.p(TwinParameters(**PAPER_TWIN[kind])))
    assert rel(off.history["acc"], passive_twin.history["acc"]) < 1e-12
    for c in ("acc_rms", "acc_wk_rms"):
        assert on.criteria[c] < 0.9 * off.criteria[c], c


# ---------------------------------------------------------------- saturation

def test_saturation_limits_force_and_keeps_controller_law(road):
    fmax = 100.0
    m = active_pi(saturated=True)
    ev = MultipleShooting(m, N, DT)
    params = ActiveParameters(**TWIN, kp=200.0, ki=PAPER_KI["random"], fmax=fmax)
    res = ev.run(road, m.p(params))
    fa, acc = res.history["fa"].to_numpy(), res.history["acc"].to_numpy()
    assert np.max(np.abs(fa)) <= fmax * (1 + 1e-12)
    assert np.mean(np.abs(fa) >= fmax * (1 - 1e-9)) > 0.05  # the limit is active
    assert res.criteria["fa_peak"] <= fmax * (1 + 1e-12)
    # at every sample Fa = clip(Kp (-a_s) + Ki z, +-fmax), z = integral(-a_s) dt,
    # with a_s the (saturated) acceleration: the fixed point of the loop
    z = -cumulative_trapezoid(acc, res.history["t"].to_numpy(), initial=0.0)
    law = np.clip(-params.kp * acc + params.ki * z, -fmax, fmax)
    assert np.max(np.abs(fa - law)) < 1e-2 * fmax


def test_saturated_kp0_matches_independent_rk4(road):
    """kp = 0 (no algebraic loop): Fa = clip(Ki z); numpy RK4 of the hand-built loop."""
    fmax = 80.0
    params = ActiveParameters(**TWIN, kp=0.0, ki=PAPER_KI["random"], fmax=fmax)
    A, B, ca_, dao, daf = open_loop(params)

    def f(s, xo):
        x, z = s[:-1], s[-1]
        fa = min(fmax, max(-fmax, params.ki * z))
        a_s = ca_ @ x + dao * xo + daf * fa
        return np.r_[A @ x + B[:, 0] * xo + B[:, 1] * fa, -a_s], fa, a_s

    s = np.zeros(A.shape[0] + 1)
    fa_h, acc_h = np.empty(N), np.empty(N)
    for k in range(N):  # the road linear between its samples: read at t, t + h/2, t + h
        xo, xm, x1 = road[k], road[k] + 0.5 * (road[k + 1] - road[k]), road[k + 1]
        k1, fa_h[k], acc_h[k] = f(s, xo)
        k2 = f(s + 0.5 * DT * k1, xm)[0]
        k3 = f(s + 0.5 * DT * k2, xm)[0]
        k4 = f(s + DT * k3, x1)[0]
        s = s + DT / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    m = active_pi(saturated=True)
    h = MultipleShooting(m, N, DT).run(road, m.p(params)).history
    assert rel(h["fa"], fa_h) < 1e-9
    assert rel(h["acc"], acc_h) < 1e-9


def test_saturation_with_infinite_limit_is_unsaturated(road, pi_sim):
    params = ActiveParameters(**TWIN, kp=150.0, ki=PAPER_KI["random"], fmax=math.inf)
    m = active_pi(saturated=True)
    sat = MultipleShooting(m, N, DT).run(road, m.p(params))
    free = pi_sim.run(road, active_pi().p(params))
    # (same RK4 scheme; the affine unsaturated loop is stepped by its matrices,
    # so the two differ by rounding only)
    for c in ("acc", "fa", "dtl", "travel", "power"):
        assert rel(sat.history[c], free.history[c]) < 1e-9, c
    assert sat.criteria["acc_wk_rms"] == pytest.approx(free.criteria["acc_wk_rms"], rel=1e-9)


# ---------------------------------------------------------------- actuator power

def test_power_mean_from_independent_states(road, pi_sim):
    params = ActiveParameters(**TWIN, kp=250.0, ki=PAPER_KI["random"])
    res = pi_sim.run(road, active_pi().p(params))
    y, x = lsim(params, road)
    power = y[:, 1] * (x[:, 1] - x[:, 3])  # Fa (vs - vu)
    assert res.criteria["power_mean"] == pytest.approx(float(np.mean(power)), rel=1e-5)
    assert res.criteria["fa_rms"] == pytest.approx(float(np.sqrt(np.mean(y[:, 1] ** 2))),
                                                   rel=1e-6)
    assert res.criteria["fa_peak"] == pytest.approx(float(np.max(np.abs(y[:, 1]))), rel=1e-6)
    assert np.allclose(res.history["power"], power, rtol=0,
                       atol=1e-5 * np.max(np.abs(power)))


def test_pi_problem_with_a_force_limit_is_the_saturated_loop():
    """pi_problem(fmax=F): the force of every evaluated design stays within F
    (the unsaturated loop on the same design exceeds it); no stationary cost."""
    from design.paper import PI_GAINS, STEP, pi_problem
    scenario = STEP.replace(horizon=3.0, dt=2e-3)
    twin_params = {k: float(v[1]) for k, v in TABLE7.items()}
    x = [[PI_GAINS["step"]["kp"], PI_GAINS["step"]["ki"]]]
    free = pi_problem(scenario, twin_params, N=5).evaluate(x)["fa_peak"].iloc[0]
    limit = 0.5 * free
    capped = pi_problem(scenario, twin_params, fmax=limit, N=5)
    assert capped.params.fmax == limit
    assert capped.evaluate(x)["fa_peak"].iloc[0] <= limit * (1 + 1e-12)
    with pytest.raises(ValueError, match="no stationary"):
        pi_problem(scenario, twin_params, stationary=True, fmax=limit)
