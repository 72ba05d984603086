"""The half car: Newton-Euler by hand, decoupling at dynamic index 1, any strut, bad input."""

import numpy as np
import pytest

from models import active_pi, hydropneumatic, passive, twin
from models.half_car import half_car
from models.network import network_model
from models.semi_active import semi_active_network
from models.road import RandomRoad
from models.vehicles import HALF_CARS
from models.wheelbase import axle_inputs
from design.evaluate import MultipleShooting, Stationary
from design.evaluate.delayed import DelayedStationary

ROAD = RandomRoad("D", 20.0)


def decoupled(name="compact"):
    """The half car with dynamic index 1 and its seats over the axles."""
    v = HALF_CARS[name]
    return v.replace(I=v.m * v.a * v.b, seat=v.a, rear_seat=-v.b)


def hand_matrices(v, p):
    """The passive half car from its energies: q = (z, theta, xu_f, xu_r), the strut
    extensions e_f = xu_f - (z - a theta), e_r = xu_r - (z + b theta)."""
    Jf, Jr = np.array([-1.0, v.a, 1.0, 0.0]), np.array([-1.0, -v.b, 0.0, 1.0])
    K = p["k1_f"] * np.outer(Jf, Jf) + p["k1_r"] * np.outer(Jr, Jr) + np.diag(
        [0, 0, p["kt_f"], p["kt_r"]])
    Cm = p["c1_f"] * np.outer(Jf, Jf) + p["c1_r"] * np.outer(Jr, Jr)
    Mi = np.diag(1 / np.array([p["m"], p["I"], p["mu_f"], p["mu_r"]]))
    return np.block([[np.zeros((4, 4)), np.eye(4)], [-Mi @ K, -Mi @ Cm]])


def test_eigenvalues_equal_the_energy_method():
    # an asymmetric car with dynamic index 1.1: pitch and heave coupled
    m = half_car("passive", vehicle="compact", pitch_weighting=False)
    p = dict(zip(m.parameters, m.p()))
    ours = np.linalg.eigvals(m.linearize(m.p())[0])
    ref = np.linalg.eigvals(hand_matrices(HALF_CARS["compact"], p))
    np.testing.assert_allclose(np.sort_complex(ours), np.sort_complex(ref), rtol=1e-12)


@pytest.mark.parametrize("front, rear", [("twin", "active"), ("network", "passive"),
                                         ("passive", "node_network")])
def test_dynamic_index_one_decouples_the_axles_stationary(front, rear):
    v = decoupled()
    corners = {ax: v.corner(ax) for ax in ("front", "rear")}
    quarter = {"twin": lambda c: twin(c.twin()), "passive": lambda c: passive(c.passive()),
               "active": lambda c: active_pi("skyhook", defaults=c.active(kp=120.0)),
               "network": lambda c: network_model("k | c | b", vehicle=c, static="k"),
               # internal states (a node and an inerter's velocity), the static spring
               # solved from the corner's stiffness
               "node_network": lambda c: network_model("k | k2 - (b | c)", vehicle=c,
                                                       static="k", kstatic=c.k1)}
    q = {ax: quarter[kind](corners[ax]) for ax, kind in (("front", front), ("rear", rear))}
    car = half_car(q["front"], q["rear"], vehicle=v)
    half = DelayedStationary(car, ROAD).criteria(car.p())
    for ax, tag in (("front", "f"), ("rear", "r")):
        crit = Stationary(q[ax], ROAD).criteria(q[ax].p())
        for name in ("travel", "dtl", "tire_deflection", "wheel_acc"):
            assert half[f"{name}_{tag}_rms"] == pytest.approx(crit[f"{name}_rms"], rel=1e-10)
    acc = {"front": "acc", "rear": "acc_rear_seat"}  # the seats sit over the axles
    for ax in ("front", "rear"):
        crit = Stationary(q[ax], ROAD).criteria(q[ax].p())
        assert half[f"{acc[ax]}_rms"] == pytest.approx(crit["acc_rms"], rel=1e-10)
    assert half["acc_wk_rms"] == pytest.approx(
        Stationary(q["front"], ROAD).criteria(q["front"].p())["acc_wk_rms"], rel=1e-10)


def test_dynamic_index_one_decouples_the_axles_time_domain():
    v = decoupled("table3")
    qf, qr = twin(v.corner("front").twin()), active_pi(defaults=v.corner("rear").active(
        kp=80.0))
    car = half_car(qf, qr, vehicle=v)
    dt, n = 1e-3, 1000
    front = RandomRoad("D", 20.0).profile(dt, n * dt, 3)
    U = axle_inputs(front, np.zeros(131) + front[0], 0.13, dt)
    # the symbolic path, uncompiled (the compiled paths equal it: tests/evaluate)
    run = lambda model, u: MultipleShooting(model, n, dt, jit=False, fast=False).run(
        u, model.p()).criteria
    half = run(car, U)
    for model, row, tag, acc in ((qf, 0, "f", "acc"), (qr, 1, "r", "acc_rear_seat")):
        crit = run(model, U[row])
        for name in ("travel", "dtl", "wheel_acc"):
            assert half[f"{name}_{tag}_rms"] == pytest.approx(crit[f"{name}_rms"], rel=1e-10)
        assert half[f"{acc}_rms"] == pytest.approx(crit["acc_rms"], rel=1e-10)
        assert half[f"fa_r_rms" if tag == "r" else "strut_force_f_rms"] > 0


def test_hydropneumatic_half_car_linearises_to_the_twin_one():
    a, b = half_car("hydropneumatic", vehicle="compact"), half_car("twin", vehicle="compact")
    La, Lb = a.linearize(a.p()), b.linearize(b.p())
    keep = [a.outputs.index(o) for o in b.outputs]
    np.testing.assert_allclose(La[0], Lb[0], rtol=1e-9, atol=1e-9 * np.abs(Lb[0]).max())
    np.testing.assert_allclose(La[2][keep], Lb[2], rtol=1e-9, atol=1e-9 * np.abs(Lb[2]).max())


def test_pools_and_outputs():
    car = half_car("passive", vehicle="compact")
    crit = DelayedStationary(car, ROAD).criteria(car.p())
    assert crit["dtl_rms"] == pytest.approx(np.sqrt((crit["dtl_f_rms"] ** 2
                                                     + crit["dtl_r_rms"] ** 2) / 2))
    assert crit["sws_rms"] == crit["travel_rms"]
    assert crit["av_rms"] == pytest.approx(np.hypot(crit["acc_wk_rms"],
                                                    0.4 * crit["pitch_we_rms"]))
    assert crit["z_rms"] == np.inf and np.isfinite(crit["theta_rms"])


@pytest.mark.parametrize("change, match", [
    (dict(a=0.0), "a = 0.0 must be > 0"), (dict(b=-1.0), "b = -1.0 must be > 0"),
    (dict(I=0.0), "positive pitch inertia"), (dict(I=float("nan")), "finite")])
def test_bad_geometry_is_refused(change, match):
    with pytest.raises(ValueError, match=match):
        HALF_CARS["compact"].replace(**change)


def test_struts_the_half_car_cannot_take():
    with pytest.raises(ValueError, match="declares no strut"):
        half_car(active_pi(saturated=True))
    with pytest.raises(ValueError, match="^front axle: .*declares no strut"):
        half_car(network_model("k | c", rolloff=20.0))
    with pytest.raises(ValueError, match="^rear axle: .*floating chain"):
        half_car("passive", network_model("k | c - (b | k2) - (c2 | b2)"))
    with pytest.raises(ValueError, match="^front axle: .*declares no strut"):  # floating
        half_car(semi_active_network("k | c - (b | k2) - (c2 | b2)", "c"), "passive")
    with pytest.raises(ValueError, match="is not known"):
        half_car("magic")
    car = half_car("hydropneumatic", vehicle="compact")
    with pytest.raises(ValueError, match="front strut: .*polytropic"):
        car.check_p(car.p(n_f=2.0))
    car = half_car("twin", vehicle="compact")
    with pytest.raises(ValueError, match="c2_r"):
        car.check_p(car.p(c2_r=-1.0))
    with pytest.raises(ValueError, match="front and a rear road"):
        Stationary(car, ROAD)
    with pytest.raises(ValueError, match="front and a rear road"):
        MultipleShooting(car, 10, 1e-3).run(np.zeros(11), car.p())
    assert hydropneumatic().strut.parameters[0] == "c1"


def test_the_nonlinear_strut_decouples_too():
    # the hydro-pneumatic strut, preloaded by its corner's static load m b / L
    v = decoupled()
    car = half_car("hydropneumatic", vehicle=v)
    q = hydropneumatic(v.corner("rear").hydropneumatic())
    dt, n = 1e-3, 500
    road = RandomRoad("C", 20.0).profile(dt, n * dt, 5)
    run = lambda model, u: MultipleShooting(model, n, dt, jit=False, fast=False).run(
        u, model.p()).criteria
    half, quarter = run(car, np.vstack([road, road])), run(q, road)
    for name in ("travel", "wheel_acc"):
        assert half[f"{name}_r_rms"] == pytest.approx(quarter[f"{name}_rms"], rel=1e-10)
    assert half["acc_rear_seat_rms"] == pytest.approx(quarter["acc_rms"], rel=1e-10)
    assert half["p1_r_rms"] == pytest.approx(quarter["p1_rms"], rel=1e-12)
