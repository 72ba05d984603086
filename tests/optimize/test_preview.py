"""The preview LQ limit: zero preview is the no-preview limit, the closed form of the
cost, non-increasing in the preview, a discrete delay line converging to it, the
passive half car through the same machinery, bad input."""

import functools
import math

import numpy as np
import pytest
from scipy import linalg

from models.half_car import half_car
from models.road import RandomRoad
from models.vehicles import HALF_CARS
from design.evaluate.delayed import DelayedStationary
from design.optimize import limits
from design.optimize import preview as pv
from design.problem.cost import Weights

ROAD = RandomRoad("D", 20.0)
RHO = {"acc": 1.0, "dtl": 1e-7, "sws": 1e4}          # mean-square weights, SI units
HALF_RHO = {"acc": 1.0, "pitch_acc": 0.16, "dtl_f": 5e-8, "dtl_r": 5e-8, "sws_f": 5e3,
            "sws_r": 5e3}


def test_zero_preview_is_the_no_preview_lq():
    ref = limits.lq("compact", ROAD, {**RHO, "acc_wk": 2.0})
    var, K, X, cost = pv.preview_lq(pv._quarter("compact", ROAD), {**RHO, "acc_wk": 2.0}, 0.0)
    for name, v in var.items():
        assert math.sqrt(v) == pytest.approx(ref.rms[f"{name}_rms"], rel=1e-10), name
    assert cost == pytest.approx(ref.lq_cost, rel=1e-10)


@pytest.mark.parametrize("tp", [0.04, 0.3])
def test_lq_cost_is_the_closed_form(tp):
    # q [G'XG - G'X (Y - e^{Ac tp} Y e^{Ac' tp}) X G], Ac Y + Y Ac' + B R^-1 B' = 0 (scipy)
    sys = pv._quarter("compact", ROAD)
    var, K, X, cost = pv.preview_lq(sys, RHO, tp)
    A, B, G, q = sys["A"], sys["B"], sys["G"][0][0][:, None], sys["q"]
    R = np.array([[RHO["acc"] / 280.0 ** 2]])
    Ac = A - B @ K
    Y = linalg.solve_continuous_lyapunov(Ac, -B @ np.linalg.solve(R, B.T))
    E = linalg.expm(Ac * tp)
    ref = q * (G.T @ X @ G - G.T @ X @ (Y - E @ Y @ E.T) @ X @ G)[0, 0]
    assert cost == pytest.approx(ref, rel=1e-9)
    assert cost == pytest.approx(sum(w * var[k] for k, w in RHO.items()), rel=1e-12)


def test_preview_never_hurts():
    sys = pv._quarter("compact", ROAD)
    costs = [pv.preview_lq(sys, RHO, tp)[3] for tp in (0.0, 0.01, 0.05, 0.1, 0.2, 0.5, 1.5)]
    assert all(b <= a * (1 + 1e-12) for a, b in zip(costs, costs[1:])) and costs[-1] < \
        0.5 * costs[0], costs
    half = pv.active_half_car("compact", ROAD)
    none, wheelbase = (pv.preview_lq(half, HALF_RHO, 0.0, m)[3] for m in ("none", "wheelbase"))
    ahead = [pv.preview_lq(half, HALF_RHO, tp)[3] for tp in (0.0, 0.05, 0.2)]
    assert none > wheelbase == pytest.approx(ahead[0], rel=1e-12)
    assert ahead[0] > ahead[1] > ahead[2]


def discrete_delay_line(sys, rho, dt, ahead=0, behind=0):
    """The same LQ problem sampled at dt (exact discretisation by scipy's expm), the
    road velocity held over each sample with variance q / dt, the look-ahead as a
    shift register of ``ahead`` future samples and the rear's road as one of
    ``behind`` past ones; scipy's discrete Riccati solver. Cost per second."""
    A, B, q = sys["A"], sys["B"], sys["q"]
    (Gf, _), *rear = sys["G"]
    n, m = B.shape
    names = list(rho)
    C = np.array([sys["outputs"][k][0] for k in names])
    D = np.array([sys["outputs"][k][1] for k in names])
    W = np.diag([rho[k] for k in names])
    M = np.zeros((n + m + 2, n + m + 2))
    M[:n, :n], M[:n, n:n + m], M[:n, n + m] = A, B, Gf
    if rear:
        M[:n, n + m + 1] = rear[0][0]
    F = linalg.expm(M * dt)
    Phi, Gam, gf, gr = F[:n, :n], F[:n, n:n + m], F[:n, n + m], F[:n, n + m + 1]
    k = n + ahead + behind
    Ax, Bx = np.zeros((k, k)), np.zeros((k, m))
    Ax[:n, :n], Bx[:n] = Phi, Gam
    noise = np.zeros(k)
    if ahead:  # z+ = Phi z + Gam u + gf r_0, the buffer r_0 .. r_{ahead-1} shifts
        Ax[:n, n] = gf
        Ax[n:n + ahead - 1, n + 1:n + ahead] = np.eye(ahead - 1)
        noise[n + ahead - 1] = 1.0
    else:
        noise[:n] = gf
    if behind:  # the road behind: r_{-1} .. r_{-behind}; the rear kick reads the oldest
        j = n + ahead
        Ax[:n, j + behind - 1] += gr
        Ax[j + 1:j + behind, j:j + behind - 1] = np.eye(behind - 1)
        if ahead:
            Ax[j, n] = 1.0
        else:
            Ax[j] = noise
            Ax[j, :n] = 0.0
            noise[j] = 1.0
    Q = np.zeros((k, k))
    Q[:n, :n] = C.T @ W @ C
    S = np.zeros((k, m))
    S[:n] = C.T @ W @ D
    X = linalg.solve_discrete_are(Ax, Bx, Q * dt, D.T @ W @ D * dt, s=S * dt)
    return q / dt * noise @ X @ noise / dt


def test_a_discrete_delay_line_converges_to_the_exact_preview():
    sys = pv._quarter("compact", ROAD)
    exact = pv.preview_lq(sys, RHO, 0.1)[3]
    err = [abs(discrete_delay_line(sys, RHO, dt, ahead=round(0.1 / dt)) / exact - 1)
           for dt in (0.01, 0.005)]
    assert err[1] < err[0] and err[1] < 0.03, err
    half = pv.active_half_car("compact", ROAD)       # tau = 0.13 s
    exact = pv.preview_lq(half, HALF_RHO, 0.0, "wheelbase")[3]
    err = [abs(discrete_delay_line(half, HALF_RHO, dt, behind=round(0.13 / dt)) / exact - 1)
           for dt in (0.01, 0.005)]
    assert err[1] < err[0] and err[1] < 0.03, err


def test_the_passive_half_car_through_the_same_machinery():
    # a strut k s + c s' is a state feedback of the active half car; the road unknown
    v = HALF_CARS["compact"]
    sys = pv.active_half_car(v, ROAD)
    n = sys["A"].shape[0]
    K = np.array([-(k * np.eye(n)[i] + c * sys["A"][i])
                  for i, (k, c) in enumerate(((v.k_f, v.c_f), (v.k_r, v.c_r)))])
    var = pv.kick_variances(sys, K, pv._kicks(sys, 0.0, "none"))
    car = half_car("passive", vehicle=v)
    crit = DelayedStationary(car, ROAD).criteria(car.p())
    for ours, theirs in (("acc_wk", "acc_wk"), ("pitch_we", "pitch_we"), ("dtl_r", "dtl_r"),
                         ("sws_f", "travel_f"), ("pitch_acc", "pitch_acc")):
        assert math.sqrt(var[ours]) == pytest.approx(crit[f"{theirs}_rms"], rel=1e-10)


def test_the_limit_at_zero_preview_is_the_no_preview_limit():
    w = Weights(0.5, 0.45, 0.05, measure="acc")
    ref = limits.passive_reference("compact", ROAD)
    base = limits.limit("compact", ROAD, w, sws_max=ref["sws_rms"])
    zero = pv.preview_limit("compact", ROAD, w, 0.0, sws_max=ref["sws_rms"])
    ahead = pv.preview_limit("compact", ROAD, w, 0.1, sws_max=ref["sws_rms"])
    # both searches certified by (KKT); the preview family's Hessian is a difference
    # quotient, the no-preview one's exact: the same optimum to the searches' tolerance
    assert base.kkt <= 1e-8 and zero.kkt <= 1e-8 and ahead.kkt <= 1e-8
    assert zero.cost == pytest.approx(base.cost, rel=1e-9)
    assert zero.best.rms["sws_rms"] == pytest.approx(base.best.rms["sws_rms"], rel=1e-6)
    assert ahead.cost < zero.cost and ahead.best.rms["sws_rms"] <= ref["sws_rms"] * (1 + 1e-9)


@pytest.mark.parametrize("kw, match", [
    (dict(preview=-0.1), "must be a finite number >= 0"), (dict(preview=float("nan")), "finite"),
    (dict(preview=True), "must be a finite number"),
    (dict(mode="wheelbase"), "a half car's"), (dict(mode="sideways", vehicle="half:compact"),
                                               "choose from")])
def test_bad_preview_input(kw, match):
    args = {"vehicle": "compact", "preview": 0.0, **kw}
    with pytest.raises(ValueError, match=match):
        pv.preview_limit(args.pop("vehicle"), ROAD, Weights(0.5, 0.45, 0.05), **args)
    with pytest.raises(ValueError, match="f0 = 0.5"):
        pv.preview_limit("compact", RandomRoad("D", 20.0, f0=0.5), Weights(0.5, 0.45, 0.05))


def test_the_preview_family_at_zero_preview_is_the_exact_family():
    # the search's derivatives: difference quotients of the preview LQ against the
    # exact sensitivities (two Lyapunov equations per weight) of the no-preview family
    names, scales = ["acc_wk", "dtl", "sws", "acc"], [0.9, 700.0, 0.012, 1.4]
    rho = np.array([1.0, 0.3, 0.05, 2e-3])
    exact = limits._Family("compact", ROAD, names, scales)
    ours = pv.PreviewFamily("compact", ROAD, names, scales, preview=0.0)
    pe, po = exact.point(rho), ours.point(rho)
    np.testing.assert_allclose(po["n"], pe["n"], rtol=1e-10)
    He = exact.hessian(pe)
    np.testing.assert_allclose(ours.hessian(po), He, rtol=1e-6, atol=1e-7 * np.abs(He).max())
    res = ours.result(dict(zip(names, rho / np.array(scales) ** 2)))
    assert res.rms["acc_wk_rms"] ** 2 == pytest.approx(pe["n"][0] * scales[0] ** 2, rel=1e-10)


def test_second_divided_differences_against_expm():
    # f[x, y, z] of e^{s l} is entry (0, 2) of expm(l [[x, 1, 0], [0, y, 1], [0, 0, z]])
    lam = np.array([-3.0 + 40j, -3.0 - 40j, -0.5, -0.5 + 1e-7, -80.0, -2.0 + 1j])
    for length in (0.02, 0.3):
        d1 = pv._dd(lam[:, None], lam[None, :], length)
        ours = pv._dd2(lam, d1, length)
        for k, m, l in [(0, 1, 2), (2, 2, 2), (2, 3, 2), (0, 0, 1), (4, 5, 0), (3, 4, 4)]:
            T = length * np.array([[lam[k], 1, 0], [0, lam[m], 1], [0, 0, lam[l]]])
            ref = linalg.expm(T)[0, 2]
            assert ours[k, m, l] == pytest.approx(ref, rel=1e-11, abs=1e-16), (k, m, l)


def _difference_quotients(family, rho, h=1e-4):
    H = np.empty((len(rho), len(rho)))
    for j in range(len(rho)):
        up, down = rho.copy(), rho.copy()
        up[j], down[j] = rho[j] * math.exp(h), rho[j] * math.exp(-h)
        H[:, j] = (family.point(up)["n"] - family.point(down)["n"]) / (2 * h * rho[j])
    return H


@pytest.mark.parametrize("car, preview, mode", [
    ("compact", 0.05, "lookahead"), ("compact", 0.3, "lookahead"),
    ("half", 0.0, "wheelbase"), ("half", 0.1, "lookahead"), ("half", 0.0, "none")])
def test_the_preview_familys_derivatives_are_exact(car, preview, mode):
    # the exact dn/drho (one eigenbasis, Gramians, divided differences) against central
    # differences of the mean squares, at ordinary and extreme (cheap force) weights;
    # the Hessian of the LQ cost is symmetric, but for the memoryless gain ("none")
    names, scales = ["acc_wk", "dtl", "sws", "acc"], [0.9, 700.0, 0.012, 1.4]
    vehicle = HALF_CARS["compact"] if car == "half" else car
    family = pv.PreviewFamily(vehicle, ROAD, names, scales, preview, mode)
    for rho in (np.array([1.0, 0.3, 0.05, 2e-3]), np.array([1.0, 3.0, 0.5, 1e-6])):
        H = family.hessian(family.point(rho))
        ref = _difference_quotients(family, rho)
        np.testing.assert_allclose(H, ref, rtol=0, atol=1e-6 * np.abs(ref).max())
        if mode != "none":
            np.testing.assert_allclose(H, H.T, rtol=0, atol=1e-12 * np.abs(H).max())
    assert mode != "none" or not np.allclose(H, H.T, rtol=1e-3)


class _CentralDifferences(pv.PreviewFamily):
    """The search's derivatives as main had them: central differences in ln rho."""

    def hessian(self, pt):
        return (lambda H: (H + H.T) / 2)(_difference_quotients(self, pt["rho"]))


def test_the_limit_is_the_one_central_differences_steer_to():
    # the same search steered by difference quotients (the earlier family) ends at the
    # same certified limit; more preview, a limit no higher
    w = Weights(0.5, 0.45, 0.05, measure="acc")
    ref = limits.passive_reference("compact", ROAD)
    costs = []
    for tp in (0.1, 0.3):
        exact = pv.preview_limit("compact", ROAD, w, tp, sws_max=ref["sws_rms"])
        steered = limits.limit("compact", ROAD, w, sws_max=ref["sws_rms"], family=functools.partial(
            _CentralDifferences, preview=tp))
        assert exact.kkt <= 1e-8 and steered.kkt <= 1e-8
        assert exact.cost == pytest.approx(steered.cost, rel=1e-10)
        costs.append(exact.cost)
    assert costs[1] < costs[0]


def test_the_memoryless_half_car_is_minimised_directly():
    # a non-convex family: no KKT certificate, J minimised from two starts, the lower
    # kept; a causal controller, so at or above the wheelbase-preview limit
    v = HALF_CARS["compact"]
    w = Weights(0.5, 0.45, 0.05, measure="av")
    ref = pv.half_car_reference(v, ROAD)
    none = pv.preview_limit(v, ROAD, w, 0.0, mode="none", sws_max=ref["sws_rms"])
    base = pv.preview_limit(v, ROAD, w, 0.0, mode="wheelbase", sws_max=ref["sws_rms"])
    assert math.isnan(none.kkt) and none.convergence["decrement"] <= 1e-12
    assert none.cost == pytest.approx(min(none.convergence["local_minima"]), rel=1e-12)
    assert none.cost > base.cost
