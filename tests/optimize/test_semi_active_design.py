"""Semi-active design: an unbiased start, ES and IPOPT on the laws, held-out roads, the
clairvoyant bound.

References: the same road window after a long lead-in from rest (the start's
bias), the exact law for the smoothed one, unseen road seeds, the causal laws
on the bound's road (each one a feasible point of the bound's problem) and
the fast path for the bound's re-simulation.
"""

import numpy as np
import pytest

from design.optimize import minimize
from design.optimize.clairvoyant import law_start, clairvoyant_bound, clairvoyant_start
from design.optimize.semi_active import (held_out, semi_active_problem, sharpness_continuation,
                                         start_bias)
from design.paper import RANDOM


def test_the_start_is_unbiased_after_the_warm_up():
    """Compact car, skyhook, 12 seeds of 2 s: from rest the mean squares are several %
    low; from the stationary start of the mid-range car and a 2 s warm-up they match
    the long run within their standard error."""
    frame = start_bias("skyhook", "compact", RANDOM, seeds=range(1, 13), warmups=(0.0, 2.0),
                       lead_in=8.0)
    rest = frame.query("start == 'rest' and warmup == 0 and criterion == 'acc_wk_rms'")
    assert rest["bias"].iloc[0] < -0.03
    ok = frame.query("start == 'stationary' and warmup == 2")
    assert (ok["bias"].abs() <= 3 * ok["stderr"] + 0.005).all(), ok


@pytest.fixture(scope="module")
def skyhook():
    """Continuous skyhook on table3, three 4 s roads after a 1 s warm-up, and its ES optimum."""
    problem = semi_active_problem("skyhook", "table3", RANDOM.replace(horizon=4.0, seeds=(1, 2, 3)),
                                  warmup=1.0)
    es = minimize(problem, "es", max_generations=20, seed=1)
    return problem, es


def test_the_es_improves_on_the_passive_car_and_holds_on_unseen_roads(skyhook):
    problem, es = skyhook
    assert es.success or es.nit == 20
    assert es.fun < 0.9                                    # the passive reference is 1
    out = held_out(problem, es.x, seeds=range(11, 17))
    assert out["within"], out
    assert out["held_out_mean"] < 0.9


def test_ipopt_on_the_smoothed_law_approaches_the_es_optimum(skyhook):
    """One short road (the ES optimum on it first): IPOPT on the smoothed law, sharpness
    10 then 300, from the ES design; the exact law's cost at IPOPT's design comes
    within 1e-3 of the ES optimum, and the smoothing's own error shrinks."""
    problem = semi_active_problem("skyhook", "table3", RANDOM.replace(horizon=0.5, seeds=(1,)),
                                  warmup=0.25)
    es = minimize(problem, "es", max_generations=15, seed=1)
    frame = sharpness_continuation(problem, sharpness=(10.0, 300.0), x0=es.x, es=es,
                                   max_iter=20)
    gap = (frame["cost_smooth"] - frame["cost_exact"]).abs().to_numpy()
    assert gap[1] < gap[0]
    assert frame["dcost"].iloc[-1] <= 1e-3 * es.fun
    assert frame["dcost"].iloc[-1] >= -1e-3 * es.fun        # the ES found the optimum too


def test_the_clairvoyant_bound_lies_below_every_causal_law_and_resimulates():
    """On one 0.5 s road after 0.25 s of warm-up (single shooting, a few iterations from
    the best law's command): below the laws that start from its state; IPOPT's
    iteration 0 is its start, and it is no worse; its command run again gives its cost."""
    scenario = RANDOM.replace(horizon=0.5, seeds=(3,))
    laws = {name: semi_active_problem(name, "table3", scenario, warmup=0.25,
                                      variables=None if name != "add" else ("c_max",))
            for name in ("skyhook", "add", "constant")}
    costs, commands = {}, {}
    base = laws["skyhook"]
    x0 = clairvoyant_start(base)
    for name, problem in laws.items():
        p = problem.full(problem.x0[None])[0]
        run = problem.evaluator.run(problem.roads[0], p, window=problem.window,
                                    x0=law_start(problem.evaluator.model, x0, p))
        costs[name] = problem.cost_from(run.criteria, problem.reference[0])
        commands[name] = run.history["c_cmd"].to_numpy()
    best = min(costs, key=costs.get)
    bound = clairvoyant_bound(base, start_command=commands[best], max_iter=25)
    assert bound.info["first_iterate_cost"] == pytest.approx(bound.start_cost, rel=1e-12)
    assert bound.cost <= bound.start_cost
    assert all(c >= bound.cost for c in costs.values()), (costs, bound.cost)
    assert bound.criteria["cost"] == pytest.approx(bound.cost, rel=1e-10)
    lo, hi = base.params.c_min, base.params.c_max
    assert bound.command.min() >= lo and bound.command.max() <= hi


def test_the_network_k_c_with_the_valve_at_c_is_the_plain_strut():
    """``network="k | c", damper="c"`` at the vehicle's static stiffness (the network's
    own realisation, :func:`models.semi_active.semi_active_network`) against the plain
    semi-active car (:func:`models.semi_active.semi_active`): the same variables, box and
    criteria at two designs to round-off (seen: 6e-15 relative on the quarter car, 0 on
    the half car), and the clairvoyant bound's start (its command-input model) the same."""
    from models.vehicles import HALF_CARS
    sc = RANDOM.replace(horizon=0.5, seeds=(1,))
    for vehicle, warmup in (("table3", 0.25), (HALF_CARS["compact"], 0.1)):
        kw = dict(warmup=warmup, free=("bandwidth",))
        plain = semi_active_problem("skyhook", vehicle, sc, **kw)
        net = semi_active_problem("skyhook", vehicle, sc, network="k | c", damper="c", **kw)
        assert net.variables == plain.variables and net.network == "k | c"
        np.testing.assert_array_equal(net.bounds, plain.bounds)
        X = np.vstack([plain.x0, plain.from_unit(np.full(len(plain.variables), 0.7))])
        a, b = plain.evaluate(X), net.evaluate(X)
        cols = [c for c in a.columns if a[c].dtype.kind == "f"]
        assert cols and set(cols) <= set(b.columns)
        np.testing.assert_allclose(b[cols].to_numpy(), a[cols].to_numpy(), rtol=1e-12,
                                   atol=1e-12)
    starts = []
    for kw in ({}, {"network": "k | c", "damper": "c"}):
        pb = semi_active_problem("skyhook", "table3", sc, warmup=0.25, **kw)
        p = pb.full(pb.x0[None])[0]
        starts.append(law_start(pb.evaluator.model, clairvoyant_start(pb), p))
    np.testing.assert_allclose(starts[1], starts[0], rtol=1e-12, atol=1e-15)


def test_a_network_strut_frees_its_other_elements_and_refuses_bad_input():
    """``k | c | b`` with ``c`` the valve: ``b`` is designed in the networks study's box
    (:func:`design.problem.network_box.default_bounds`), ``k1`` is not a parameter; bad
    input is one line."""
    from design.problem.network_box import default_bounds
    from models.network import BOUNDS, parse
    sc = RANDOM.replace(horizon=0.25, seeds=(1,))
    pb = semi_active_problem("skyhook", "table3", sc, warmup=0.1, network="k | c | b",
                             damper="c", free=("b",))
    assert pb.variables == ("c_sky", "b")
    assert tuple(pb.bounds[1]) == BOUNDS["inerter"] == default_bounds(parse("k | c | b"), "k",
                                                                     15000.0)["b"]
    assert pb.params.kstatic == pb.vehicle.k1
    for kw, match in [({"network": "k | c", "damper": "k"}, "is not one of the dampers"),
                      ({"network": "k | c"}, "go together"), ({"damper": "c"}, "go together"),
                      ({"network": "k | c", "damper": "c", "free": ("k1",)},
                       "k1 cannot be freed")]:
        with pytest.raises(ValueError, match=rf"^[^\n]*{match}[^\n]*$"):
            semi_active_problem("skyhook", "table3", sc, warmup=0.1, **kw)


@pytest.mark.parametrize("vehicle, lo, hi", [("table3", "c_min", "c_max"),
                                             ("compact half car", "c_min_r", "c_max_r")])
def test_a_damper_range_that_can_turn_over_is_refused(vehicle, lo, hi):
    """Boxes of ``c_min`` and ``c_max`` that overlap would let a design have
    ``c_min > c_max``: refused when the problem is built, on a quarter car and at each
    axle of a half car."""
    from models.vehicles import HALF_CARS
    car = HALF_CARS["compact"] if vehicle.endswith("half car") else vehicle
    sc = RANDOM.replace(horizon=0.25, seeds=(1,))
    with pytest.raises(ValueError, match=rf"^bounds of {lo} .* and {hi} .* overlap"):
        semi_active_problem("skyhook", car, sc, warmup=0.1, free=("c_min", "c_max"),
                            bounds={lo: (100.0, 2000.0), hi: (1500.0, 6000.0)})
