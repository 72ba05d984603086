"""Tabulated struts (models.tabulated) and their elements in the network text form.

References: models.passive() and models.twin() (the linear cars) in the
time domain; the supplier's table itself (the polyline through its points);
finite differences of the curve (monotonicity); the stop law by hand;
Newton's third law on the element forces (strut force = sum of the
elements', = ms * acc).
"""

import numpy as np
import pytest

from design.evaluate.shooting import MultipleShooting
from models import passive, twin
from models.network import network_model
from models.road import RandomRoad
from models.tabulated import DamperCurve, SpringCurve, Stop, Stops, tabulate, tabulated_car

ROAD = RandomRoad("D", 20.0).sample(1e-3, 1.0, 3)
DIGRESSIVE = DamperCurve((0.1, 0.3), (1800, 900, 400), (0.1,), (4500, 1500))


def run(model, p=None):
    """The history on ROAD (the symbolic path in CasADi's virtual machine: nothing
    to compile; the fast paths agree with it to 1e-12, tests/evaluate)."""
    ev = MultipleShooting(model, ROAD.samples, ROAD.dt, jit=False, fast=False)
    return ev.run(ROAD, model.p() if p is None else p).history


def close(a, b, outputs, tol):
    for o in outputs:
        x, y = a[o].to_numpy(), b[o].to_numpy()
        assert np.abs(x - y).max() <= tol * np.abs(y).max(), o


def test_linear_symmetric_curves_without_stops_are_the_passive_car():
    car = tabulated_car(DamperCurve.linear(1000.0), SpringCurve.linear(15000.0))
    assert car.parameters == ("ms", "mu", "kt", "k1", "c1") and car.is_linear
    ref = run(passive())
    close(run(car), ref, ("acc", "travel", "dtl", "acc_wk", "wheel_acc"), 1e-13)
    # bump and rebound given separately but equal: the nonlinear path, same car
    asym = tabulated_car(DamperCurve((), (1000.0,), (), (1000.0,)),
                         SpringCurve((), (15000.0,), (), (15000.0,)))
    assert not asym.is_linear
    close(run(asym), ref, ("acc", "travel", "dtl", "acc_wk"), 1e-12)


def test_tabulated_main_valve_of_the_twin_is_the_twin():
    m = network_model(tabulate("c1 | k1 - (k2 | c2)", {"c1": DamperCurve.linear(1000.0)}))
    assert "c11" in m.parameters  # the law's slope of element c1
    close(run(m), run(twin()), ("acc", "travel", "dtl"), 1e-12)


def test_swapping_bump_and_rebound_mirrors_the_car():
    """Curve (b, r) on road q and curve (r, b) on road -q: every state negated, so on a
    road whose sign is a matter of chance (a Gaussian road) the two have the same J."""
    swapped = DamperCurve(DIGRESSIVE.rebound_knots, DIGRESSIVE.rebound_slopes,
                          DIGRESSIVE.bump_knots, DIGRESSIVE.bump_slopes)
    a, b = tabulated_car(DIGRESSIVE), tabulated_car(swapped)
    ev = MultipleShooting(a, ROAD.samples, ROAD.dt, jit=False, fast=False)
    ha = ev.run(ROAD, a.p()).history
    hb = MultipleShooting(b, ROAD.samples, ROAD.dt, jit=False, fast=False).run(
        -ROAD.values, b.p()).history
    for o in ("acc", "travel", "dtl", "acc_wk", "c_force"):
        np.testing.assert_allclose(hb[o], -ha[o], rtol=0, atol=1e-12 * np.abs(ha[o]).max())


def test_curve_through_the_suppliers_table():
    v = [-1.0, -0.3, -0.1, 0.1, 0.3, 1.0]
    f = [-2900.0, -1400.0, -600.0, 200.0, 450.0, 900.0]
    d = DamperCurve.from_table(v, f)
    assert d.bump_knots == (0.1, 0.3) and d.rebound_knots == (0.1, 0.3)
    z, F = d.polyline(extent=1.0)
    np.testing.assert_allclose(F[np.isin(z, v)], f, rtol=1e-12)
    # the smoothed curve: within 3 delta |ds| / 16 of each knot plus the shift at 0
    slopes = np.diff(np.r_[f[:3], 0.0, f[3:]]) / np.diff(np.r_[v[:3], 0.0, v[3:]])
    bound = 3 * d.width / 16 * (np.abs(np.diff(slopes)).sum())
    assert np.abs(d(np.array(v)) - np.array(f)).max() <= bound
    assert d(0.0) == 0.0


@pytest.mark.parametrize("seed", range(4))
def test_every_positive_slope_set_is_monotone_and_dissipative(seed):
    rng = np.random.default_rng(seed)
    knots = tuple(np.cumsum(rng.uniform(0.03, 0.3, 3)))
    d = DamperCurve(knots, tuple(rng.uniform(10, 8000, 4)), knots[:2],
                    tuple(rng.uniform(10, 8000, 3)))
    v = np.linspace(-1.5, 1.5, 30001)
    F = d(v)
    slope = np.diff(F) / np.diff(v)
    lo = min(d.bump_slopes + d.rebound_slopes)
    assert slope.min() >= lo * (1 - 1e-9)
    assert np.all(F * v >= 0)  # a damper only dissipates


def test_stops_by_hand_and_free_at_rest():
    s = Stops(Stop(0.05, 2e4, 5e6), Stop(0.07, 5e4, 1e6))
    z = np.array([-0.09, -0.06, 0.0, 0.04, 0.06, 0.08])
    want = np.where(z > 0.05, 2e4 * (z - 0.05) + 5e6 * (z - 0.05) ** 2, 0.0) \
        - np.where(z < -0.07, 5e4 * (-z - 0.07) + 1e6 * (-z - 0.07) ** 2, 0.0)
    np.testing.assert_allclose(s(z), want, rtol=1e-12, atol=1e-12)
    car = tabulated_car(DIGRESSIVE, stops=s)
    xdot, _ = car.f(np.zeros(car.nx), 0.0, car.p())
    assert np.all(np.array(xdot) == 0)  # the car rests at x = 0
    A = car.linearize(car.p())[0]
    A0 = tabulated_car(DamperCurve.linear(DIGRESSIVE.tangent())).linearize(
        tabulated_car(DamperCurve.linear(DIGRESSIVE.tangent())).p())[0]
    np.testing.assert_allclose(A, A0, rtol=1e-12)  # stops carry nothing at rest


def test_element_forces_add_up_to_the_strut_force():
    car = tabulated_car(DIGRESSIVE, SpringCurve((0.04,), (15000, 40000)), Stops())
    h = run(car, car.p(kstop_bump_gap=0.004))  # a stop that the road reaches
    total = h["k_force"] + h["c_force"] + h["kstop_force"]
    np.testing.assert_allclose(total, h["strut_force"], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(h["strut_force"], car.defaults.ms * h["acc"], rtol=1e-10)
    assert (h["kstop_force"] > 0).any()


@pytest.mark.parametrize("build, message", [
    (lambda: DamperCurve.from_table([-0.1, 0.1, 0.2], [-300, 200, 150]), "not monotone"),
    (lambda: DamperCurve.from_table([-0.1, 0.0, 0.1], [-300, 20, 200]), "through zero"),
    (lambda: DamperCurve.from_table([-0.1, 0.2, 0.1], [-300, 400, 200]), "increase strictly"),
    (lambda: DamperCurve.from_table([-0.1, 0.1, 0.1], [-300, 200, 200]), "increase strictly"),
    (lambda: DamperCurve((0.005,), (1000, 500)), "twice the smoothing width"),
    (lambda: DamperCurve((0.1,), (1000,)), "slope"),
    (lambda: DamperCurve((0.1,), (1000, -5)), "> 0"),
    (lambda: Stops(Stop(0.001, 1e4, 0.0)), "engage beyond"),
    (lambda: Stop(0.05, 0.0, 0.0), "no stop"),
    (lambda: tabulate("k | c", {"k": DIGRESSIVE}), "takes SpringCurve"),
    (lambda: network_model(tabulate("c1 | k1 - (k2 | c2)", {"c2": DIGRESSIVE})),
     "inverse of its curve"),
    (lambda: tabulated_car(DIGRESSIVE).check_p(tabulated_car(DIGRESSIVE).p(cb2=-1.0)),
     "keeps the curve monotone"),
])
def test_bad_input_one_line(build, message):
    with pytest.raises(ValueError, match=message) as err:
        build()
    assert "\n" not in str(err.value)
