"""Lift-off from the tire's own contact force, one rule for every model (each
wheel of a half car against its own static load).

Oracle: a direct count from the simulated tire deflection, the unsmoothed
contact force ``kt (xo - xu) + (ms + mu) g <= 0`` computed here with numpy.
The class-F, 8 s hydro-pneumatic case is the one where comparing
``dtl <= -load`` (two loads computed in different floating-point orders,
equal by construction at lift-off) reported 0.0095, and 0.0 with mu = 35 kg.
"""

import casadi as ca
import numpy as np
import pytest

from design.evaluate.criteria import criteria_from_history
from design.evaluate.shooting import MultipleShooting
from models import hydropneumatic, passive, twin
from models.half_car import half_car
from models.model import Model
from models.parameters import GRAVITY
from models.road import RandomRoad
from models.vehicles import HALF_CARS
from models.weighting import with_wk
from models.wheelbase import axle_inputs, lead_samples, rear_delay, road_behind

DT, HORIZON = 1e-3, 8.0


def _direct(model, p, history):
    """Fraction of samples with kt (xo - xu) + (ms + mu) g <= 0, from the history."""
    kt, ms, mu = (p[model.parameters.index(n)] for n in ("kt", "ms", "mu"))
    z = kt * history["tire_deflection"].to_numpy() + (ms + mu) * GRAVITY
    return float(np.mean(z <= 0))


@pytest.fixture(scope="module")
def class_f():
    return RandomRoad("F").profile(DT, HORIZON, 1)


@pytest.mark.parametrize("mu", [40.0, 35.0])
def test_hydropneumatic_lift_off_is_the_direct_count(class_f, mu):
    m = hydropneumatic()
    p = m.p(mu=mu)
    res = MultipleShooting(m, len(class_f) - 1, DT).run(class_f, p)
    direct = _direct(m, p, res.history)
    assert 0.005 < direct < 0.02  # off the ground about 1 % of the time
    assert res.criteria["lift_off_fraction"] == direct
    assert res.criteria["lift_off_mean"] == direct  # the model's own indicator agrees
    outputs = MultipleShooting(m, 1, DT).model.outputs
    y = res.history[list(outputs)].to_numpy()
    kt, ms = p[m.parameters.index("kt")], p[m.parameters.index("ms")]
    z = kt * res.history["tire_deflection"].to_numpy() + (ms + mu) * GRAVITY
    assert criteria_from_history(y, outputs, m.static_load(p), contact=z)[
        "lift_off_fraction"] == direct


@pytest.mark.parametrize("factory", [passive, twin])
def test_linear_tire_same_rule(class_f, factory):
    m = factory()
    p = m.p()
    for fast in (None, False):  # the compiled fast path and the symbolic path
        res = MultipleShooting(m, len(class_f) - 1, DT, fast=fast).run(class_f, p)
        direct = _direct(m, p, res.history)
        assert direct > 0.001  # the linear tire pulls the wheel down: it would lift off
        assert res.criteria["lift_off_fraction"] == direct


def test_contact_travels_with_the_model():
    m = hydropneumatic()
    w = with_wk(m)
    assert w.contact is not None and w.contact.size1_in(0) == w.nx
    from design.sweep.run import _model_from_spec, _model_spec
    back = _model_from_spec(_model_spec(m))
    x, u = np.full(5, 0.01), np.array([0.02])
    assert float(back.contact(x, u, m.p())) == float(m.contact(x, u, m.p()))
    assert _model_from_spec(_model_spec(twin())).contact is None


def test_tyres_and_their_loads_travel_with_a_half_car():
    from design.sweep.run import _model_from_spec, _model_spec
    car = half_car("twin", vehicle="compact")
    back = _model_from_spec(_model_spec(car))
    assert back.tyres == car.tyres == ("dtl_f", "dtl_r") and back.wheelbase == car.wheelbase
    assert np.array_equal(back.static_load(car.p()), car.static_load(car.p()))
    assert _model_spec(twin())[8:] == ()  # a quarter car's spec as before


def test_bad_contact_function():
    m = twin()
    x = ca.SX.sym("x", 2)
    bad = ca.Function("contact", [x, ca.SX.sym("u", 1), ca.SX.sym("p", 7)], [x[0]])
    with pytest.raises(ValueError, match="contact must be a Function"):
        Model(m.name, m.f, m.states, m.inputs, m.outputs, m.parameters, m.defaults, m.load, contact=bad)


def test_half_car_lift_off_per_wheel_is_an_independent_count():
    """Each wheel of a half car against its own static load, (m b/L + mu_f) g and
    (m a/L + mu_r) g, on the delayed rear road. Oracle: the exact discretisation
    of the same piecewise-linear road (scipy ``cont2discrete`` "foh", matrix
    exponential) and ``dlsim``, the count of samples with kt (xo - xu) <= -load
    made here; the evaluators step RK4, so a sample within round-off of the
    threshold could differ (none does)."""
    from scipy.signal import cont2discrete, dlsim
    car, v = half_car("twin", vehicle="compact"), HALF_CARS["compact"]
    p = car.p()
    road, n = RandomRoad("D"), 2000
    tau = rear_delay(car, road.speed)
    front = road.profile(DT, n * DT, 3)
    U = axle_inputs(front, road_behind(road, DT, lead_samples(tau, DT), 3, front[0]), tau, DT)
    A, B, C, D = car.linearize(p)
    Ad, Bd, Cd, Dd, _ = cont2discrete((A, B, C, D), DT, method="foh")
    y = dlsim((Ad, Bd, Cd, Dd, DT), U.T)[1][:n]
    P, L = dict(zip(car.parameters, p)), v.a + v.b
    loads = {"f": (P["m"] * v.b / L + P["mu_f"]) * GRAVITY,
             "r": (P["m"] * v.a / L + P["mu_r"]) * GRAVITY}
    direct = {t: float(np.mean(y[:, car.output_index(f"dtl_{t}")] <= -loads[t])) for t in "fr"}
    assert 0.002 < direct["f"] < 0.2 and 0.002 < direct["r"] < 0.2 and direct["f"] != direct["r"]
    for fast in (None, False):  # the compiled fast path and the symbolic path (its VM)
        ev = MultipleShooting(car, n, DT, fast=fast, jit=None if fast is None else False)
        crit = ev.criteria(U, p)
        for t in "fr":
            assert crit[f"lift_off_fraction_{t}"] == direct[t], (fast, t)
        assert crit["lift_off_fraction"] == (direct["f"] + direct["r"]) / 2
        one = ev.criteria(U, p, needed=["lift_off_fraction_r"])  # one wheel alone
        assert one == {"lift_off_fraction_r": direct["r"]}


def test_half_car_hydropneumatic_lift_off_per_wheel_is_the_direct_count():
    """The nonlinear kernel (hydro-pneumatic struts, linear tyres): each wheel's
    count is the direct count of its simulated dynamic tyre load, made here."""
    car, v = half_car("hydropneumatic", vehicle="compact"), HALF_CARS["compact"]
    p, road, n = car.p(), RandomRoad("D"), 2000
    tau = rear_delay(car, road.speed)
    front = road.profile(DT, n * DT, 3)
    U = axle_inputs(front, road_behind(road, DT, lead_samples(tau, DT), 3, front[0]), tau, DT)
    res = MultipleShooting(car, n, DT).run(U, p)
    P, L = dict(zip(car.parameters, p)), v.a + v.b
    loads = {"f": (P["m"] * v.b / L + P["mu_f"]) * GRAVITY,
             "r": (P["m"] * v.a / L + P["mu_r"]) * GRAVITY}
    for t in "fr":
        direct = float(np.mean(res.history[f"dtl_{t}"].to_numpy() <= -loads[t]))
        assert res.criteria[f"lift_off_fraction_{t}"] == direct
    assert res.criteria["lift_off_fraction_r"] > 0
