"""Struts as series-parallel networks (models.network).

References: admittances derived by hand as rational functions of s; the
quarter car's frequency response from the two mass equations with the
hand-derived Y(s) (numpy solve, not the builder's states); models.passive()
and models.twin() for the networks they are; a hand-written state space of
the car with an inerter in series with a spring, and its stationary
covariance from scipy.linalg.solve_continuous_lyapunov; design.evaluate.quantities'
static stiffness from the linearisation for the DC limit.
"""

import numpy as np
import pytest
import scipy.linalg

from design.optimize.methods import minimize
from design.paper import WEIGHTS
from design.problem.problem import StationaryProblem
from design.evaluate.quantities import static_stiffness
from design.evaluate.shooting import MultipleShooting
from design.evaluate.stationary import Stationary
from models import passive, twin
from models.network import (Element, KINDS, damper, inerter, network_model,
                            network_parameters, parallel, parse, series, spring)
from models.structures import canonical, from_key, special_cases, structures
from models.road import RandomRoad
from models.vehicles import vehicle

V = {"k": 15000.0, "c": 1200.0, "b": 80.0, "k1": 22000.0, "c1": 900.0, "k2": 31000.0,
     "c2": 1500.0}
S = 1j * np.array([0.5, 2.0, 11.0, 60.0, 400.0])

# the layouts and their hand-derived admittances F/V (force on the body per
# relative velocity vu - vs)
LAYOUTS = {
    "k | c": lambda s, k, c, **_: k / s + c,
    "c1 | k1 - (k2 | c2)": lambda s, c1, k1, k2, c2, **_:
        c1 + k1 * (k2 + c2 * s) / (s * (k1 + k2 + c2 * s)),
    "k | c | b": lambda s, k, c, b, **_: k / s + c + b * s,
    "k | c - b": lambda s, k, c, b, **_: k / s + b * c * s / (b * s + c),
    "k | k2 - (b | c)": lambda s, k, k2, b, c, **_:
        k / s + k2 * (b * s + c) / (b * s**2 + c * s + k2),
    "k | c | k2 - b": lambda s, k, c, k2, b, **_: k / s + c + k2 * b * s / (k2 + b * s**2),
}


def car_response(Y, s, ms, mu, kt):
    """Body acceleration and travel per unit road height, from
    ms s^2 Xs = Y s (Xu - Xs), mu s^2 Xu = kt (Xo - Xu) - Y s (Xu - Xs)."""
    M = np.array([[ms * s**2 + Y * s, -Y * s], [-Y * s, mu * s**2 + Y * s + kt]])
    xs, xu = np.linalg.solve(M, [0.0, kt])
    return s**2 * xs, xu - xs


def model_response(m, p, s):
    A, B, C, D = m.linearize(p)
    H = C @ np.linalg.solve(s * np.eye(m.nx) - A, B) + D
    return H[m.output_index("acc"), 0], H[m.output_index("travel"), 0]


def values_of(m):
    return {n: V.get(n, 1000.0) for n in m.parameters[3:]}


@pytest.mark.parametrize("text", LAYOUTS)
def test_admittance_against_hand_derived(text):
    net = parse(text)
    got = net.admittance(S, V)
    want = LAYOUTS[text](S, **V)
    np.testing.assert_allclose(got, want, rtol=1e-13)


@pytest.mark.parametrize("text", list(LAYOUTS) + ["k | b - (k2 | c) - b2", "k | k2 - c - b",
                                                  "k | (k2 | k3 - c) - k4", "k | c1 - c2 - k2"])
def test_realisation_has_the_admittance(text):
    """The model's states reproduce the car driven through the hand-derived Y(s)."""
    m = network_model(text)
    vals = {n: V.get(n, 700.0 + 37 * i) for i, n in enumerate(m.parameters[3:])}
    p = m.p(**vals)
    car = dict(zip(m.parameters, p))
    Y = LAYOUTS[text](S, **vals) if text in LAYOUTS else parse(text).admittance(S, vals)
    for s, y in zip(S, Y):
        acc, travel = model_response(m, p, s)
        want = car_response(y, s, car["ms"], car["mu"], car["kt"])
        np.testing.assert_allclose([acc, travel], want, rtol=1e-10)
    lam = np.linalg.eigvals(m.linearize(p)[0])
    assert lam.real.max() < 0  # no spurious marginal mode


def _random_network(rng, n, count):
    if n == 1:
        kind = rng.choice(list(KINDS))
        count[kind] += 1
        return Element(KINDS[kind], f"{kind}{count[kind]}")
    m = int(rng.integers(1, n))
    join = series if rng.random() < 0.5 else parallel
    return join(_random_network(rng, m, count), _random_network(rng, n - m, count))


def test_random_networks_realise_their_admittance():
    """Seeded random series-parallel networks (up to 8 elements beside k0 | c0)."""
    rng = np.random.default_rng(7)
    for _ in range(25):
        count = {"k": 0, "c": 0, "b": 0}
        net = parallel(spring("k0"), damper("c0"),
                       _random_network(rng, int(rng.integers(1, 9)), count))
        # distinct values: equal resonators (b1 | k1) - c - (b2 | k2) share a mode
        # that no force at the ends shows, which is refused as undamped
        vals = {n: V.get(n[0], 1.0) * rng.uniform(0.5, 2.0) for n in net.names}
        m = network_model(net, **vals)
        p = m.p()
        car = dict(zip(m.parameters, p))
        for s in S:
            y = net.admittance(s, car)
            np.testing.assert_allclose(model_response(m, p, s),
                                       car_response(y, s, car["ms"], car["mu"], car["kt"]),
                                       rtol=1e-9)


@pytest.mark.parametrize("text, k", [("k | c", lambda k, **_: k),
                                     ("c1 | k1 - (k2 | c2)", lambda k1, k2, **_: k1 * k2 / (k1 + k2)),
                                     ("k | c - b", lambda k, **_: k),
                                     ("k | c | b", lambda k, **_: k),
                                     ("k | k2 - (b | c)", lambda k, **_: k),
                                     ("k | c | k2 - b", lambda k, **_: k),
                                     ("k | (k1 | k2 - c) - k2b", lambda k, k1, k2b, **_:
                                      k + k1 * k2b / (k1 + k2b))])
def test_static_stiffness(text, k):
    m = network_model(text)
    vals = {n: V.get(n, 27000.0) for n in m.parameters[3:]}
    want = k(**vals)
    assert parse(text).static_stiffness(vals) == pytest.approx(want, rel=1e-14)
    p = m.p(**vals)
    assert static_stiffness(m, p) == pytest.approx(want, rel=1e-12)
    # from the realisation: at low frequency the body follows the road and the
    # travel is the body's inertia force over the stiffness, T(s) -> ms s^2 / K
    s = 1e-3j
    travel = model_response(m, p, s)[1]
    assert (p[0] * s**2 / travel).real == pytest.approx(want, rel=1e-6)


def _same(a, b, rel=1e-12):
    for key in b:
        if np.isfinite(b[key]) and b[key] != 0:
            assert a[key] == pytest.approx(b[key], rel=rel), key
        else:
            assert a[key] == b[key] or (np.isnan(a[key]) and np.isnan(b[key])), key


@pytest.mark.parametrize("text, ref", [("k1 | c1", passive), ("c1 | k1 - (k2 | c2)", twin)])
@pytest.mark.parametrize("car", ["table3", "smith_wang"])
def test_passive_and_twin_are_networks(text, ref, car):
    veh = vehicle(car)
    r = ref(getattr(veh, ref.__name__)(c1=1300.0, k1=21000.0))
    m = network_model(text, car)
    vals = dict(zip(r.parameters, r.p()))
    pn = np.array([vals[n] for n in m.parameters])
    road = RandomRoad("D", 20.0)
    _same(Stationary(m, road).criteria(pn), Stationary(r, road).criteria(r.p()))
    profile = road.profile(1e-3, 2.0, 3)
    n = len(profile) - 1
    _same(MultipleShooting(m, n, 1e-3).run(profile, pn).criteria,
          MultipleShooting(r, n, 1e-3).run(profile, r.p()).criteria)


def test_stationary_inerter_in_series_with_spring_against_lyapunov():
    """k | c | k2 - b: the state space written here (node x_n between k2 on the
    body side and b on the wheel side), scipy's Lyapunov solver."""
    ms, mu, kt, k, c, k2, b = 250.0, 35.0, 150e3, 18000.0, 1400.0, 9000.0, 60.0
    # accelerations (as, au, an):  M a + Cd v + K x = F xo
    M = np.array([[ms, 0, 0], [0, mu + b, -b], [0, -b, b]])
    Cd = np.array([[c, -c, 0], [-c, c, 0], [0, 0, 0]])
    K = np.array([[k + k2, -k, -k2], [-k, k + kt, 0], [-k2, 0, k2]])
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((3, 3)), np.eye(3)], [-Mi @ K, -Mi @ Cd]])
    # white road velocity: positions relative to the road height, e' = A e - T sigma w
    road = RandomRoad("D", 20.0)
    T = np.r_[np.ones(3), np.zeros(3)]
    Q = road.intensity * road.sigma**2 * np.outer(T, T)
    P = scipy.linalg.solve_continuous_lyapunov(A, -Q)
    c_acc = A[3]                                           # body acceleration row
    c_travel = np.array([-1, 1, 0, 0, 0, 0.0])
    c_dtl = -kt * np.array([0, 1, 0, 0, 0, 0.0])           # kt (xo - xu) = -kt e_u
    want = {name: float(np.sqrt(row @ P @ row)) for name, row in
            (("acc_rms", c_acc), ("travel_rms", c_travel), ("dtl_rms", c_dtl))}
    m = network_model("k | c | k2 - b", vehicle("smith_wang"))
    got = Stationary(m, road).criteria(m.p(k=k, c=c, k2=k2, b=b))
    for key, value in want.items():
        assert got[key] == pytest.approx(value, rel=1e-9), key


def test_problem_and_optimisers_on_a_network():
    """StationaryProblem, ES and IPOPT on k | c | b: IPOPT is no worse than the
    short ES run, and both results evaluate to what they report."""
    m = network_model("k | c | b", "smith_wang", k=20000.0)
    road = RandomRoad("D", 20.0)
    pb = StationaryProblem(m, road, variables=("c", "b"), weights=WEIGHTS,
                           bounds={"c": (200.0, 5000.0), "b": (1.0, 300.0)},
                           objective="acc_rms", constraints=[("travel_rms", "<=", 0.02)])
    es = minimize(pb, "es", max_generations=6, seed=1)
    ip = minimize(pb, "ipopt", x0=es.x)
    for r in (es, ip):
        row = pb.evaluate(r.x[None, :]).iloc[0]
        assert row["objective"] == pytest.approx(r.fun, rel=1e-9)
    assert ip.fun <= es.fun * (1 + 1e-6)
    assert ip.max_violation <= 1e-6


@pytest.mark.parametrize("text, match", [
    ("", "give a text"),
    ("k | c +", "unexpected '\\+'"),
    ("k | x1", "must start with k"),
    ("k | (c - b", "expected '\\)'"),
    ("k | c -", "expected an element name"),
    ("k c", "expected '\\|', '-' or the end"),
    ("k | c | k", "repeat"),
])
def test_parse_errors(text, match):
    with pytest.raises(ValueError, match=match):
        parse(text)


def test_invalid_networks_refused():
    with pytest.raises(ValueError, match="no damper"):
        network_model("k | k2 - b")
    with pytest.raises(ValueError, match="no spring path"):
        network_model("c | k - b")
    with pytest.raises(ValueError, match="kt"):
        network_model("kt | c")
    with pytest.raises(ValueError, match="b = -5.0 is not allowed"):
        network_parameters("k | c | b", b=-5.0)
    with pytest.raises(ValueError, match="no element"):
        network_parameters("k | c", b=5.0)
    with pytest.raises(ValueError, match="undamped part\\(s\\): k2 - b, k3 - b2"):
        network_model("k | c | k2 - b | k3 - b2")     # two equal resonators: one mode unseen
    with pytest.raises(ValueError, match="at least two parts"):
        series(spring("k"))
    with pytest.raises(ValueError, match="not a network"):
        parallel(spring("k"), 3.0)
    m = network_model("k | c | b")
    with pytest.raises(ValueError, match="b"):
        StationaryProblem(m, RandomRoad(), variables=("b",), bounds={"b": (-1.0, 10.0)},
                          weights=WEIGHTS)


def test_builder_and_text_agree():
    net = parallel(spring("k"), series(damper("c"), inerter("b")))
    assert net == parse("k | c - b") and net.text == "k | c - b"
    assert parse(net.text) == net
    assert parse("(k | (c - (b)))") == net
    assert parse("c1 | k1 - (k2 | c2)").text == "c1 | k1 - (k2 | c2)"
    two = parse("c1 | k1 - (k2 | c2)")   # the elements of a kind, in the text's order
    assert two.of_kind("damper") == ("c1", "c2") and two.of_kind("spring") == ("k1", "k2")
    assert two.of_kind("inerter") == () and two.count("damper") == 2


@pytest.mark.parametrize("text, static, values", [
    ("c1 | k1 - (k2 | c2)", "k1", {"k2": 40000.0}),
    ("k | c | k2 - b", "k", {}),
    ("k | (k1 | k2 - c) - k3", "k3", {"k": 4000.0}),
])
def test_spring_from_static_stiffness(text, static, values):
    """A model parametrised by kstatic has that static stiffness (from the
    linearisation) and the criteria of the network with the solved spring."""
    m = network_model(text, static=static, kstatic=12000.0, **values)
    assert static_stiffness(m, m.p()) == pytest.approx(12000.0, rel=1e-12)
    others = {n: v for n, v in zip(m.parameters[3:], m.p()[3:]) if n != "kstatic"}
    solved = parse(text).spring_for(static, 12000.0, others)
    plain = network_model(text, **others, **{static: solved})
    plain_p = plain.p()
    road = RandomRoad("D", 20.0)
    _same(Stationary(m, road).criteria(m.p()), Stationary(plain, road).criteria(plain_p),
          rel=1e-10)


def test_static_stiffness_errors():
    with pytest.raises(ValueError, match="no positive k1"):
        network_model("c1 | k1 - (k2 | c2)", static="k1", kstatic=20000.0, k2=15000.0)
    with pytest.raises(ValueError, match="in series with 'b'"):
        network_model("k | c | k2 - b", static="k2")
    with pytest.raises(ValueError, match="not one of its springs"):
        network_model("k | c | b", static="c")
    with pytest.raises(ValueError, match="reserved"):
        network_model("kstatic | c")


def test_rolloff_against_lyapunov():
    """k | c with the road low-pass x_c' = 2 pi f_r (xo - x_c): the state space
    written here, positions relative to the road height, scipy's Lyapunov."""
    ms, mu, kt, k, c, fr = 250.0, 35.0, 150e3, 18000.0, 1400.0, 8.0
    wr = 2 * np.pi * fr
    # states xs, vs, xu, vu, xc
    A = np.array([[0, 1, 0, 0, 0],
                  [-k / ms, -c / ms, k / ms, c / ms, 0],
                  [0, 0, 0, 1, 0],
                  [k / mu, c / mu, -(k + kt) / mu, -c / mu, kt / mu],
                  [0, 0, 0, 0, -wr]])
    road = RandomRoad("D", 20.0)
    T = np.array([1.0, 0, 1, 0, 1])
    P = scipy.linalg.solve_continuous_lyapunov(A, -road.intensity * road.sigma**2
                                               * np.outer(T, T))
    rows = {"acc_rms": A[1], "travel_rms": np.array([-1.0, 0, 1, 0, 0]),
            "dtl_rms": kt * np.array([0, 0, -1.0, 0, 1])}
    m = network_model("k | c", vehicle("smith_wang"), rolloff=fr)
    got = Stationary(m, road).criteria(m.p(k=k, c=c))
    for key, row in rows.items():
        assert got[key] == pytest.approx(np.sqrt(row @ P @ row), rel=1e-9), key
    plain = Stationary(network_model("k | c", "smith_wang"), road).criteria(m.p(k=k, c=c)[:5])
    assert got["acc_rms"] < plain["acc_rms"]       # the filter takes variance away
    with pytest.raises(ValueError, match="rolloff"):
        network_model("k | c", rolloff=0.0)


def _brute(n):
    """Canonical keys of every reduced network of n elements, from all binary
    combinations (an enumeration independent of models.structures.structures)."""
    def flat(op, parts):
        out = []
        for q in parts:
            out.extend(q[1] if isinstance(q, tuple) and q[0] == op else [q])
        return (op, tuple(sorted(out, key=repr)))

    def key(t):
        return t if isinstance(t, str) else f"{t[0]}(" + ",".join(sorted(key(q) for q in t[1])) + ")"

    def reduced(t):
        if isinstance(t, str):
            return True
        single = [q for q in t[1] if isinstance(q, str)]
        return len(single) == len(set(single)) and all(reduced(q) for q in t[1])

    trees = {1: ["k", "c", "b"]}
    for m in range(2, n + 1):
        trees[m] = [flat(op, (x, y)) for a in range(1, m) for x in trees[a]
                    for y in trees[m - a] for op in ("S", "P")]
    return {key(t) for t in trees[n] if reduced(t)}


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5])
def test_structures_against_brute_force(n):
    nets = structures(n)
    keys = [canonical(net) for net in nets]
    assert len(keys) == len(set(keys))                 # each structure once
    assert set(keys) == _brute(n)
    assert all(len(net.elements) == n for net in nets)
    assert canonical("k | c | k2 - b") == canonical("b - k9 | c3 | k") == "P(S(b,k),c,k)"


def test_time_domain_problem_and_front_on_a_network():
    """TimeDomainProblem (multiple shooting) with ES and IPOPT, and an IPOPT front,
    on k | c | b at equal static stiffness: the optima evaluate to what they
    report, IPOPT from the ES optimum is no worse, the front trades comfort for
    tyre load."""
    from design import fronts
    from design.problem.problem import TimeDomainProblem
    m = network_model("k | c | b", "smith_wang", static="k", kstatic=40000.0)
    road = RandomRoad("D", 20.0).profile(2e-3, 1.0, 5)
    bounds = {"c": (200.0, 5000.0), "b": (0.5, 300.0)}
    pb = TimeDomainProblem(m, [road], dt=2e-3, variables=("c", "b"), bounds=bounds, weights=WEIGHTS,
                           objective="acc_rms", N=5)
    es = minimize(pb, "es", max_generations=3, mu=2, lam=6, seed=2)
    ip = minimize(pb, "ipopt", x0=es.x, max_iter=40)
    for r in (es, ip):
        assert pb.evaluate(r.x[None, :]).iloc[0]["objective"] == pytest.approx(r.fun, rel=1e-8)
    assert ip.fun <= es.fun * (1 + 1e-9)
    st = StationaryProblem(m, RandomRoad("D", 20.0), variables=("c", "b"), bounds=bounds,
                           weights=WEIGHTS)
    front = fronts.front(st, ("acc_wk_rms", "dtl_rms"), "ipopt", points=4)
    f = front.sort_values("acc_wk_rms")
    assert len(f) >= 3 and np.all(np.diff(f["dtl_rms"].to_numpy()) < 0)


def test_strut_force_and_node_outputs_obey_the_free_body_diagram():
    """The strut's force on the body is ms xs'' (Newton), and for the twin network
    it is c1 (vu - vs) + k1 (x3 - xs), with x3 - xs the node's reported travel."""
    m = network_model("c1 | k1 - (k2 | c2)", "smith_wang", c1=900.0, k1=20000.0, c2=1500.0,
                      k2=30000.0)
    assert m.outputs[-2:] == ("strut_force", "x_n1_travel")
    road = RandomRoad("D", 20.0).sample(dt=1e-3, horizon=2.0, rng=3)
    h = MultipleShooting(m, n=road.samples, dt=road.dt).run(road.values, m.p()).history
    d = m.defaults
    np.testing.assert_allclose(h["strut_force"], d.ms * h["acc"], rtol=1e-12, atol=1e-9)
    vs = np.gradient(h["xs"], road.dt)  # the velocities from the positions, by hand
    vu = np.gradient(h["xu"], road.dt)
    force = d.c1 * (vu - vs) + d.k1 * h["x_n1_travel"]
    scale = np.abs(h["strut_force"]).max()
    assert np.abs(force - h["strut_force"])[5:-5].max() < 2e-2 * scale
    crit = Stationary(m, RandomRoad("D", 20.0)).criteria(m.p())
    assert crit["strut_force_rms"] == pytest.approx(d.ms * crit["acc_rms"], rel=1e-10)


# ------------------------------------------------------- the library's checks

@pytest.mark.parametrize("call, words", [
    (lambda n: n.spring_for("k", float("nan")), "static stiffness .* nan is not allowed"),
    (lambda n: n.spring_for("k", -1000.0), "static stiffness .* -1000.0 is not allowed"),
    (lambda n: n.spring_for("k", 0.0), "static stiffness .* 0.0 is not allowed"),
    (lambda n: n.spring_for("k", float("inf")), "static stiffness .* inf is not allowed"),
    (lambda n: n.spring_for("k", True), "got a bool"),
    (lambda n: n.spring_for("k", "40000"), "got a str"),
    (lambda n: n.spring_for("k", 1000.0, {"k2": 0.0}), "k2 = 0.0 is not allowed"),
    (lambda n: n.spring_for("k", 1000.0, {"k2": -5.0}), "k2 = -5.0 is not allowed"),
    (lambda n: n.admittance(0.0), "s = 0.0: give complex frequencies .*finite and not 0"),
    (lambda n: n.admittance([1j, complex("nan")]), "finite and not 0"),
    (lambda n: n.admittance("x"), "s = 'x': give complex frequencies"),
    (lambda n: n.admittance(1j, {"k": -1.0}), "k = -1.0 is not allowed"),
    (lambda n: n.admittance(1j, {"k2": 0.0}), "k2 = 0.0 is not allowed"),
    (lambda n: n.static_stiffness({"c": float("inf")}), "c = inf is not allowed"),
])
def test_bad_arguments_are_refused_instead_of_nan_or_inf(call, words):
    """Today's code returned NaN / inf (or a ZeroDivisionError) for each."""
    with pytest.raises(ValueError, match=words):
        call(parse("k - k2 | c"))


def test_a_series_spring_equal_to_the_target_leaves_the_solved_one_rigid():
    """k in series with k2 = K: 1/k = 1/K - 1/k2 = 0, the spring would be rigid
    (inf, the limit of the closed form 1 / (1/K - 1/k2) as k2 -> K from above);
    today a ZeroDivisionError. The networks study probes springs at 1 and 2 kN/m."""
    net = parse("k - k2 | c")
    K = 1000.0
    assert net.spring_for("k", K, {"k2": K}) == np.inf
    for k2 in (1001.0, 2000.0, 1e15):  # the closed form, from above
        assert net.spring_for("k", K, {"k2": k2}) == pytest.approx(1 / (1 / K - 1 / k2))
    assert net.spring_for("k", K, {"k2": 500.0}) < 0   # unreachable: a negative spring
    with pytest.raises(ValueError, match="k = inf: it would have to be rigid"):
        network_model("k - k2 | c", static="k", kstatic=K, k2=K)


def test_the_structure_count_is_that_of_the_enumeration_and_of_brute_force():
    from models.structures import count_structures
    for n in range(1, 6):
        assert count_structures(n) == len(_brute(n)) == len(structures(n))
    assert count_structures(8) == 64_242     # the count quoted in issue 28
    assert count_structures(12) == 71_464_274
    with pytest.raises(ValueError, match=r"structures\(9\): 9 elements give 361,556 networks, "
                                         r"more than the limit of 100,000"):
        structures(9)
    for n in (12, 10**6):                    # at once, instead of hours
        with pytest.raises(ValueError, match=rf"structures\({n}\): 9 elements alone give "
                                             r"361,556 networks"):
            structures(n)
    for bad in (True, 0, 2.0, "3"):
        with pytest.raises(ValueError, match="must be an integer >= 1"):
            structures(bad)


def test_network_size_and_nesting_are_limited_where_they_are_used():
    from models.network import MAX_DEPTH, MAX_ELEMENTS
    big = "k | c | " + " | ".join(f"(k{i} - c{i})" for i in range(60)) + " | b"
    for call in (lambda: parse(big), lambda: network_model(big)):
        with pytest.raises(ValueError, match=rf"123 elements, more than the limit of "
                                             rf"{MAX_ELEMENTS}"):
            call()
    with pytest.raises(ValueError, match=rf"parentheses nested 400 deep, more than the "
                                         rf"limit of {MAX_DEPTH}"):
        parse("(" * 400 + "k | c" + ")" * 400)   # today: RecursionError
    net = damper("c0")
    with pytest.raises(ValueError, match=rf"nested {MAX_DEPTH + 1} deep"):
        for i in range(3000):
            net = (series if i % 2 else parallel)(spring(f"k{i}"), net)
    assert parse("(" * MAX_DEPTH + "k | c" + ")" * MAX_DEPTH).text == "k | c"


def test_a_rolloff_must_be_a_number_not_a_bool():
    for bad in (True, np.True_, "20", float("nan"), 0.0):
        with pytest.raises(ValueError, match="rolloff = .* Hz: give a finite corner frequency"):
            network_model("k | c", rolloff=bad)


@pytest.mark.parametrize("n", [3, 4])
def test_special_cases_are_the_limits_of_the_admittance(n):
    """Every special case of every structure of n elements: the network with the
    dropped elements at 1e-12 (zero) or 1e12 (infinity) times a value, the kept ones at
    random values, has the admittance (hand-free: the parts' sums and reciprocals) of
    the structure of the case's key built with those values, to 1e-6 at five
    frequencies; and each key is a structure of fewer elements."""
    rng = np.random.default_rng(4)
    scale = {"spring": 3e4, "damper": 2e3, "inerter": 100.0}
    seen = 0
    for net in structures(n):
        kinds = {e.name: e.kind for e in net.elements}
        for case in special_cases(net):
            smaller = from_key(case.key)
            assert len(smaller.elements) < n
            values = {name: scale[kind] * rng.uniform(0.5, 2.0) for name, kind in kinds.items()}
            for name, lim in case.limits.items():
                values[name] = scale[kinds[name]] * (1e-12 if lim == "zero" else 1e12)
            mapped = {t: values[s] for t, s in case.names.items()}
            np.testing.assert_allclose(net.admittance(S, values), smaller.admittance(S, mapped),
                                       rtol=1e-6)
            seen += 1
    assert seen > (20 if n == 3 else 150)


def test_special_cases_of_the_twin_include_the_passive_car():
    """c2 -> infinity locks the accumulator's damper: the twin is the passive car
    c1 | k1 (the paper's passive car at the twin's values of c1 and k1)."""
    cases = {(c.key, tuple(sorted(c.limits.items()))): c
             for c in special_cases("c1 | k1 - (k2 | c2)")}
    locked = cases[("P(c,k)", (("c2", "infinity"),))]
    assert locked.names == {"c1": "c1", "k1": "k1"}
    assert locked.network.text == "c1 | k1"
