"""The delayed rear road: the exact stationary criteria against a frequency-domain
quadrature, the Pade approximation converging to them, the time domain within its
Monte Carlo error, the road behind the wheel."""

import casadi as ca
import numpy as np
import pytest
from scipy import integrate

from models.half_car import half_car
from models.model import Model
from models.road import RandomRoad
from models.weighting import with_wk
from models.wheelbase import axle_inputs, pade_delayed, rear_delay, road_behind
from design.evaluate import Stationary
from design.evaluate.delayed import DelayedStationary
from design.problem import Scenario, StationaryProblem, TimeDomainProblem
from design.problem.cost import Weights

CAR = half_car("twin", "passive", vehicle="compact")
OUTPUTS = ("acc_wk", "pitch_we", "theta", "dtl_f", "travel_r", "acc_rear_seat")


def spectral_variances(model, road, tau, names):
    """(1/pi) int_0^inf |H_f + H_r e^{-j w tau}|^2 sigma^2 W / (w^2 + a^2) dw of each
    output by adaptive quadrature (scipy's quad_vec), from the linearised matrices."""
    m = with_wk(model)
    A, B, C, D = m.linearize(m.p())
    rows = [m.output_index(n) for n in names]
    C, D = C[rows], D[rows]
    q = road.sigma ** 2 * road.intensity
    lam, V = np.linalg.eig(A)          # the resolvent C (j w - A)^-1 B in modal form
    CV, ViB = C @ V, np.linalg.solve(V, B)

    def f(w):
        H = (CV / (1j * w - lam)) @ ViB + D
        g = H[:, 0] + H[:, 1] * np.exp(-1j * w * tau)
        return np.abs(g) ** 2 * q / (w ** 2 + road.a ** 2) / np.pi
    edges = [1e-9, 1, 3, 8, 20, 50, 120, 300, 800, 3000, 1e5, np.inf]

    def total(g, tol):
        return sum(integrate.quad_vec(g, lo, hi, epsabs=tol, epsrel=tol, limit=400)[0]
                   for lo, hi in zip(edges[:-1], edges[1:]))
    scale = total(f, 1e-3 * np.abs(f(10.0)).max())  # a rough pass: every output near 1
    return scale * total(lambda w: f(w) / scale, 1e-10)


@pytest.mark.parametrize("f0", [0.0, 0.3])
def test_exact_criteria_equal_the_frequency_domain_integral(f0):
    road = RandomRoad("D", 17.0, f0=f0)
    tau = rear_delay(CAR, road.speed)   # 0.1529 s: not a whole number of ms
    crit = DelayedStationary(CAR, road).criteria(CAR.p())
    ref = spectral_variances(CAR, road, tau, OUTPUTS)
    for name, var in zip(OUTPUTS, ref):
        assert crit[f"{name}_rms"] ** 2 == pytest.approx(var, rel=1e-8), name


def test_zero_delay_equals_the_lyapunov_evaluator_of_one_road():
    road = RandomRoad("D", 20.0)
    x, u = ca.SX.sym("x", CAR.nx), ca.SX.sym("u")
    p = ca.SX.sym("p", len(CAR.parameters))
    one = Model("one_road", ca.Function("f", [x, u, p], list(CAR.f(x, ca.vertcat(u, u), p))),
                CAR.states, ("xo",), CAR.outputs, CAR.parameters, CAR.defaults, pools=CAR.pools)
    ref = Stationary(one, road).criteria(CAR.p())
    crit = DelayedStationary(CAR, road, tau=0.0).criteria(CAR.p())
    for name in OUTPUTS + ("av", "dtl", "sws"):
        assert crit[f"{name}_rms"] == pytest.approx(ref[f"{name}_rms"], rel=1e-9), name


def test_pade_approximation_converges_in_its_order():
    road = RandomRoad("D", 20.0)
    exact = DelayedStationary(CAR, road, weighting=False).criteria(CAR.p())
    tau = rear_delay(CAR, road.speed)
    err = []
    for order in (4, 6, 8, 10):
        approx = Stationary(pade_delayed(CAR, tau, order), road, weighting=False).criteria(
            CAR.p())
        err.append(max(abs(approx[f"{o}_rms"] / exact[f"{o}_rms"] - 1) for o in OUTPUTS[1:]))
    assert err[1] > err[2] > err[3] and err[3] < 1e-5 and err[0] > 1e-3, err


def test_time_domain_agrees_within_its_monte_carlo_error():
    # 60 roads of 4 s from the delayed stationary start: the start must be right at a
    # horizon this short. DTL is left out: at dt = 1 ms the zero-order hold of the
    # road puts 3 % on its mean square (the quarter car's too), not the delay
    weights = Weights(0.5, 0.45, 0.05, measure="av")
    sc = Scenario(speed=20.0, seeds=tuple(range(1, 61)), horizon=4.0)
    kw = dict(variables=("c1_f",), bounds={"c1_f": (300.0, 5000.0)}, weights=weights,
              reference=CAR)
    td, st = TimeDomainProblem(CAR, sc, **kw), StationaryProblem(CAR, sc, **kw)
    names = [f"{o}_rms" for o in ("acc_wk", "pitch_we", "theta", "travel_f", "travel_r",
                                  "acc_rear_seat")]
    P = td.full(td.x0[None, :])
    per = td._per_road(P, set(names))
    ref = st.evaluate(td.x0[None, :])
    for name in names:
        ms = np.array([c[0][name] ** 2 for c in per])
        z = (ms.mean() - ref[name][0] ** 2) / (ms.std(ddof=1) / np.sqrt(ms.size))
        assert abs(z) < 3.5, (name, z)


def test_rear_road_is_the_front_road_delayed():
    road, dt = RandomRoad("D", 20.0), 1e-3
    front = road.profile(dt, 0.5, 4)
    behind = road_behind(road, dt, 131, 4, front[0])
    whole = axle_inputs(front, behind, 0.130, dt)          # 130 samples exactly
    np.testing.assert_array_equal(whole[1, 130:], front[:-130])
    np.testing.assert_array_equal(whole[1, :130], behind[1:131])
    half = axle_inputs(front, behind, 0.1305, dt)          # half a sample more
    np.testing.assert_allclose(half[1, 131:], 0.5 * (front[:-131] + front[1:-130]))
    inc = np.diff(road_behind(road, dt, 20000, 7))          # the same road law behind
    assert inc.var() == pytest.approx(road.sigma ** 2 * road.intensity * dt, rel=0.03)
    with pytest.raises(ValueError, match="needs 131 samples"):
        axle_inputs(front, behind[:100], 0.1305, dt)
