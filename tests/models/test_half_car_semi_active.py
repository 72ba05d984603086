"""The semi-active damper at either axle of the half car: its strut written once
(models.semi_active.SemiActiveStrut.piece), a constant law is the passive half car, the
decoupled front axle is the semi-active quarter car, it only dissipates, its stationary
start (the companion's exact delayed start, embedded) and its warm-up, bad input."""

import numpy as np
import pytest

from models.half_car import half_car
from models.road import RandomRoad
from models.network import network_model
from models.semi_active import semi_active, semi_active_network
from models.vehicles import HALF_CARS
from models.wheelbase import axle_inputs
from design.evaluate import MultipleShooting
from design.evaluate.delayed import DelayedStart, DelayedStationary
from design.evaluate.start import start_normals
from design.optimize.semi_active import semi_active_problem
from design.paper import RANDOM
from design.problem.scenario import Scenario
from models.weighting import with_wk
from models.wheelbase import lead_samples, rear_delay, road_behind

DT, N = 1e-3, 600


def run(model, u, p, n=N):
    """The symbolic path, uncompiled, from rest (the compiled paths equal it: tests/evaluate)."""
    return MultipleShooting(model, n, DT, jit=False, fast=False).run(u, p)


def roads(seed=3, speed=20.0, wheelbase=2.6):
    """Front and rear road of one seed (the rear delayed by L/V, interpolated)."""
    front = RandomRoad("D", speed).profile(DT, N * DT, seed)
    tau = wheelbase / speed
    behind = np.zeros(int(np.ceil(tau / DT)) + 1) + front[0]
    return axle_inputs(front, behind, tau, DT)


def test_constant_law_is_the_passive_half_car():
    # a constant command c at x = 0 (c = c_ref) keeps the valve at c: the strut is k1 | c
    v = HALF_CARS["compact"]
    corners = [v.corner(ax) for ax in ("front", "rear")]
    semi = [semi_active("constant", vehicle=c, c=c.c1 * (1.0 + 0.3 * i))
            for i, c in enumerate(corners)]
    car = half_car(*semi, vehicle=v)
    ref = half_car("passive", vehicle=v)
    p_ref = ref.p(**{f"c1_{t}": s.defaults.c for s, t in zip(semi, "fr")},
                  **{f"k1_{t}": s.defaults.k1 for s, t in zip(semi, "fr")})
    U = roads(wheelbase=v.wheelbase)
    a, b = run(car, U, car.p()).history, run(ref, U, p_ref).history
    for name in ("acc", "pitch_acc", "travel_f", "travel_r", "dtl_f", "dtl_r",
                 "strut_force_f", "strut_force_r"):
        scale = np.abs(b[name]).max()
        np.testing.assert_allclose(a[name], b[name], rtol=0, atol=1e-11 * scale)
    assert np.abs(a["c_f"] - semi[0].defaults.c).max() == 0.0


# a law with a state-dependent switch; in a network with internal states (the quarter
# car's realisation, models.semi_active.semi_active_network, against its strut's)
QUARTERS = {"damper": lambda c: semi_active("hybrid", vehicle=c),
            "network": lambda c: semi_active_network("k | c | k2 - b", "c", "hybrid",
                                                     vehicle=c, static="k")}


@pytest.mark.parametrize("strut", QUARTERS)
def test_dynamic_index_one_front_axle_is_the_quarter_car(strut):
    v = HALF_CARS["compact"]
    v = v.replace(I=v.m * v.a * v.b, seat=v.a, rear_seat=-v.b)
    q = QUARTERS[strut](v.corner("front"))
    assert q.defaults.ms == pytest.approx(v.m * v.b / v.wheelbase, rel=1e-15)
    car = half_car(q, "semi_active", vehicle=v)
    U = roads(5, wheelbase=v.wheelbase)
    half, quarter = run(car, U, car.p()), run(q, U[0], q.p())
    for name in ("travel", "dtl", "wheel_acc", "c", "c_cmd", "power_diss", *(
            ("x_n1_travel",) if strut == "network" else ())):
        h, s = half.history[f"{name}_f"], quarter.history[name]
        np.testing.assert_allclose(h, s, rtol=0, atol=1e-10 * np.abs(s).max())
    np.testing.assert_allclose(half.history["acc"], quarter.history["acc"], rtol=0,
                               atol=1e-10 * np.abs(quarter.history["acc"]).max())
    assert half.criteria["dtl_f_rms"] == pytest.approx(quarter.criteria["dtl_rms"], rel=1e-10)
    assert 0 < half.history["at_c_max_f"].mean() < 1  # the law switched on this road


def test_the_damper_only_dissipates_at_both_axles():
    v = HALF_CARS["compact"]
    car = half_car("semi_active", vehicle=v)
    p = car.p()
    h = run(car, roads(7, wheelbase=v.wheelbase), p).history
    for t in "fr":
        lo, hi = getattr(car.defaults, f"c_min_{t}"), getattr(car.defaults, f"c_max_{t}")
        c, vrel = h[f"c_{t}"].to_numpy(), h[f"travel_rate_{t}"].to_numpy()
        assert c.min() >= lo * (1 - 1e-9) and c.max() <= hi * (1 + 1e-9)
        # the damper's force on the body opposes the body's motion relative to the wheel
        power = h[f"damper_force_{t}"].to_numpy() * vrel
        assert power.min() >= 0 and power.max() > 0
        np.testing.assert_allclose(h[f"power_diss_{t}"], power, rtol=1e-12, atol=0)
        # the damper force is the strut force less the spring's
        spring = getattr(car.defaults, f"k1_{t}") * h[f"travel_{t}"].to_numpy()
        np.testing.assert_allclose(h[f"strut_force_{t}"] - spring, c * vrel, rtol=1e-9,
                                   atol=1e-9 * np.abs(c * vrel).max())
        assert h[f"c_cmd_{t}"].min() < hi and h[f"c_cmd_{t}"].max() > lo


def test_bad_input_one_line():
    from models.laws import clipped_optimal
    with pytest.raises(ValueError, match=r"^unknown law 'magic': choose from [^\n]*$"):
        half_car(semi_active("magic"))
    with pytest.raises(ValueError, match="declares no strut"):  # reads the tyre deflection
        half_car(semi_active(clipped_optimal(np.ones(4))))
    car = half_car("semi_active", vehicle="compact")
    with pytest.raises(ValueError, match=r"^rear strut: .*c_min = 5000.0 > c_max"):
        car.check_p(car.p(c_min_r=5000.0, c_max_r=100.0))
    road = RandomRoad("D", 20.0)
    with pytest.raises(ValueError, match=r"^[^\n]*is not linear[^\n]*$"):
        DelayedStationary(car, road)
    # the half-car semi-active problem
    v, sc = HALF_CARS["compact"], Scenario(horizon=0.5, seeds=(1,))
    for kw, match in [({"law": "clipped_optimal"}, "reads the tyre deflection"),
                      ({"axles": ("middle",)}, "give 'front', 'rear' or both"),
                      ({"variables": ("c_sky",)}, "not a gain or freed parameter"),
                      ({"free": ("kt",)}, "cannot be freed"),
                      ({"network": "k | c", "damper": "k"}, "is not one of the dampers"),
                      ({"network": "k | c - (b | k2) - (c2 | b2)", "damper": "c"},
                       "front axle: .*declares no strut")]:
        with pytest.raises(ValueError, match=rf"^[^\n]*{match}[^\n]*$"):
            semi_active_problem(**{"law": "skyhook", **kw}, vehicle=v, scenario=sc,
                                warmup=0.1)


def test_the_strut_rule_is_on_the_force_only():
    from models.strut import strut
    ok = strut("rate_reads_acc", lambda b, w, z, P, m: (P["k"] * (w[0] - b[0]), [b[2] ** 2], []),
               states=("s",), parameters=("k",), defaults={"k": 1.0})
    assert ok.nz == 1
    from models.passive import passive_strut
    from models.strut import StrutCompanion
    import casadi as ca
    k = ca.SX.sym("k")
    wrong = StrutCompanion(passive_strut(), ca.Function("pc", [k], [ca.vertcat(k, k)]),
                           np.zeros((1, 3)))  # 4 + 0 columns needed
    with pytest.raises(ValueError, match=r"^strut 'c': its companion must map[^\n]*$"):
        strut("c", lambda b, w, z, P, m: (P["k"] * (w[0] - b[0]), [z[0]], []), states=("s",),
              parameters=("k",), defaults={"k": 1.0}, companion=wrong)
    with pytest.raises(ValueError, match=r"^strut 'bad': its force is not affine[^\n]*$"):
        strut("bad", lambda b, w, z, P, m: (P["k"] * b[2] * w[2], [], []), parameters=("k",),
              defaults={"k": 1.0})


def test_the_constant_law_starts_as_the_passive_half_car():
    # the companion's delayed start, embedded: the passive half car's own start, c = c_ref
    v = HALF_CARS["compact"]
    semi = [semi_active("constant", vehicle=v.corner(ax), c=v.corner(ax).c1 * (1.0 + 0.3 * i))
            for i, ax in enumerate(("front", "rear"))]
    car, ref = with_wk(half_car(*semi, vehicle=v)), with_wk(half_car("passive", vehicle=v))
    p_ref = ref.p(**{f"c1_{t}": s.defaults.c for s, t in zip(semi, "fr")},
                  **{f"k1_{t}": s.defaults.k1 for s, t in zip(semi, "fr")})
    road = RandomRoad("D", 20.0)
    tau = rear_delay(car, road.speed)
    behind = road_behind(road, DT, lead_samples(tau, DT), 4, 0.0)
    x = DelayedStart(car, road, tau, DT).sample(car.p(), start_normals(4, 1 + 2 * car.nx),
                                                 behind)
    x_ref = DelayedStart(ref, road, tau, DT).sample(p_ref, start_normals(4, 1 + 2 * ref.nx),
                                                    behind)
    mine = [car.states.index(n) for n in ref.states]
    np.testing.assert_allclose(x[mine], x_ref, rtol=1e-12, atol=1e-15)
    assert x[car.states.index("dc_kN_f")] == x[car.states.index("dc_kN_r")] == 0.0
    # and the skyhook damper's velocity estimate starts at its body point's velocity
    sky = with_wk(half_car("semi_active", vehicle=v))
    xs = DelayedStart(sky, road, tau, DT).sample(sky.p(), start_normals(4, 1 + 2 * sky.nx),
                                                 behind)
    at = dict(zip(sky.states, xs))
    assert at["vs_est_f"] == pytest.approx(at["vz"] - v.a * at["omega"], rel=1e-12)
    assert at["vs_est_r"] == pytest.approx(at["vz"] + v.b * at["omega"], rel=1e-12)
    # a semi-active network's: the passive network's start, c = c_ref (constant law: c)
    text, cf = "k | c | k2 - b", v.corner("front")
    net = semi_active_network(text, "c", "constant", vehicle=cf, static="k", c=1500.0)
    car = with_wk(half_car(net, "passive", vehicle=v))
    ref = with_wk(half_car(network_model(text, vehicle=cf, static="k", c=1500.0,
                                         kstatic=net.defaults.kstatic), "passive", vehicle=v))
    x = DelayedStart(car, road, tau, DT).sample(car.p(), start_normals(4, 1 + 2 * car.nx),
                                                 behind)
    x_ref = DelayedStart(ref, road, tau, DT).sample(ref.p(), start_normals(4, 1 + 2 * ref.nx),
                                                    behind)
    mine = [car.states.index(n) for n in ref.states]
    np.testing.assert_allclose(x[mine], x_ref, rtol=1e-12, atol=1e-15)
    assert x[car.states.index("dc_kN_f")] == 0.0


def test_the_start_has_no_transient_after_its_warm_up():
    # early and late windows of the same roads agree within Monte Carlo error: for the
    # constant law from t = 0 (an exactly stationary start), for skyhook (started from
    # the linear car at mid range) after a 1 s warm-up (in its first second pitch is
    # 23 % high, 3.2 standard errors, on these 150 roads)
    K, crit = 150, ("acc_wk_rms", "pitch_we_rms", "dtl_rms", "sws_rms")
    for law, early in (("constant", (0.0, 1.0)), ("skyhook", (1.0, 2.0))):
        pb = semi_active_problem(law, HALF_CARS["compact"],
                                 RANDOM.replace(horizon=3.0, seeds=tuple(range(1, K + 1))),
                                 warmup=0.0)
        assert pb.start == "stationary"
        p = pb.full(pb.x0[None])
        ms = {w: [] for w in (early, (2.0, 3.0))}
        for road, x0 in zip(pb.roads, pb.initial_states(p)):
            for w in ms:
                c = pb.evaluator.criteria(road, p, w, X0=x0)[0]
                ms[w].append([c[k] ** 2 for k in crit])
        d = np.array(ms[early]) - np.array(ms[(2.0, 3.0)])
        z = d.mean(axis=0) / (d.std(axis=0, ddof=1) / np.sqrt(K))
        assert (np.abs(z) < 3.5).all(), (law, dict(zip(crit, z)))
