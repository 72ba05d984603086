"""Tests of the quarter-car models against hand-written physics.

Every expectation is computed here from Newton's laws, the massless-node
force balance, energy balances or closed forms (numpy eigenvalues, linear
solves); never from the library's own numbers.
"""
import itertools
import math
import re

import casadi as ca
import numpy as np
import pytest

from design.paper import PI_GAINS, TABLE5_BOUNDS
from design.evaluate.shooting import MultipleShooting
from models import (ActiveParameters, Model, PassiveParameters, TwinParameters, active,
                    active_pi, passive, twin)
from models.road import RandomRoad

TABLE3 = dict(ms=300.0, mu=40.0, c1=1000.0, k1=15000.0, c2=1000.0, k2=15000.0,
              kt=20000.0)
C_BOX = TABLE5_BOUNDS["c1"]   # Table 5 bounds on every damping coefficient, N s/m
K_BOX = TABLE5_BOUNDS["k1"]   # Table 5 bounds on every stiffness, N/m

FACTORIES = {
    "passive": passive,
    "twin": twin,
    "active": active,
    "active_pi": active_pi,
    "skyhook": lambda: active_pi("skyhook"),
    "saturated": lambda: active_pi(saturated=True),
}


# ----------------------------------------------------------------- helpers

def evaluate(model, x, u, p):
    """xdot (array) and outputs (dict) of the model at one point."""
    xdot, y = model.f(np.asarray(x, float), np.asarray(u, float), np.asarray(p, float))
    return np.array(xdot).ravel(), dict(zip(model.outputs, np.array(y).ravel()))


def unpack(model, p):
    """Parameter vector as a dict by name."""
    return dict(zip(model.parameters, np.asarray(p, float)))


def state_matrices(model, p):
    """(A, B) of a model that is linear in (x, u), column by column from f.

    The models have their equilibrium at x = 0, u = 0, so f(e_j, 0) is the
    j-th column of A and f(0, e_j) the j-th column of B (linearity is checked
    in ``test_linear_models_are_linear``). This does not use Model.linearize.
    """
    A = np.column_stack([evaluate(model, e, np.zeros(model.nu), p)[0]
                         for e in np.eye(model.nx)])
    B = np.column_stack([evaluate(model, np.zeros(model.nx), e, p)[0]
                         for e in np.eye(model.nu)])
    return A, B


def random_states(rng, model, count=20):
    """Random states: displacements ~5 cm, velocities ~0.5 m/s, z ~0.5 m/s."""
    scale = {"xs": 0.05, "xu": 0.05, "x3": 0.05, "vs": 0.5, "vu": 0.5, "z": 0.5}
    s = np.array([scale[name] for name in model.states])
    return rng.standard_normal((count, model.nx)) * s


def random_params(rng, model, **fixed):
    """Parameters with masses/tire at Table 3, c's and k's uniform in the Table 5 box."""
    values = {}
    for name in ("c1", "c2"):
        values[name] = rng.uniform(*C_BOX)
    for name in ("k1", "k2"):
        values[name] = rng.uniform(*K_BOX)
    values.update(fixed)
    return model.p(**{k: v for k, v in values.items() if k in model.parameters})


def with_state_outputs(model):
    """The same model with every state appended to the outputs as 'x:<name>'."""
    x = ca.SX.sym("x", model.nx)
    u = ca.SX.sym("u", model.nu)
    p = ca.SX.sym("p", len(model.parameters))
    xdot, y = model.f(x, u, p)
    f = ca.Function(model.f.name() + "_states", [x, u, p], [xdot, ca.vertcat(y, x)],
                    ["x", "u", "p"], ["xdot", "y"])
    return Model(model.name + "_states", f, model.states, model.inputs,
                 model.outputs + tuple(f"x:{s}" for s in model.states),
                 model.parameters, model.defaults, model.load)


def re_repr(value):
    """repr(value) as a regular expression."""
    return re.escape(repr(value))


# ------------------------------------------------------------- parameters

def test_defaults_are_table3():
    for cls in (PassiveParameters, TwinParameters, ActiveParameters):
        p = cls()
        for name, value in TABLE3.items():
            if name in cls.names():
                assert getattr(p, name) == value, (cls.__name__, name)
    a = ActiveParameters()
    assert (a.kp, a.ki, a.fmax) == (PI_GAINS["random"]["kp"], PI_GAINS["random"]["ki"], math.inf)
    assert PassiveParameters().static_tire_load == pytest.approx(340 * 9.81)


POSITIVE = [(cls, name) for cls, names in (
    (PassiveParameters, ("ms", "mu", "kt", "c1", "k1")),
    (TwinParameters, ("ms", "mu", "kt", "c1", "k1", "c2", "k2")),
    (ActiveParameters, ("ms", "mu", "kt", "c1", "k1", "c2", "k2"))) for name in names]


@pytest.mark.parametrize("cls, name", POSITIVE)
@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf"), float("-inf"), "1"])
def test_positive_fields_rejected(cls, name, bad):
    match = (rf"{cls.__name__}\.{name} = {re_repr(bad)} is not allowed: "
             r"it must be finite and > 0")
    with pytest.raises(ValueError, match=match):
        cls(**{name: bad})


@pytest.mark.parametrize("cls", [TwinParameters, ActiveParameters])
def test_c2_message_names_the_singular_node_equation(cls):
    with pytest.raises(ValueError, match=r"c2 = 0\.0 is not allowed.*massless node "
                       r"equation k1 \(x3 - xs\) = k2 \(xu - x3\) \+ c2 \(xu' - x3'\) "
                       r"singular"):
        cls(c2=0.0)
    # no hint for the other fields
    with pytest.raises(ValueError, match=r"k2 = -5\.0 .* > 0$"):
        cls(k2=-5.0)


@pytest.mark.parametrize("name", ["kp", "ki"])
@pytest.mark.parametrize("bad", [-1.0, -1e-12, float("nan"), float("inf")])
def test_gains_must_be_nonnegative(name, bad):
    with pytest.raises(ValueError, match=rf"ActiveParameters\.{name} = {re_repr(bad)} "
                       r"is not allowed: it must be finite and >= 0"):
        ActiveParameters(**{name: bad})


def test_zero_gains_allowed():
    p = ActiveParameters(kp=0.0, ki=0.0)
    assert (p.kp, p.ki) == (0.0, 0.0)


@pytest.mark.parametrize("bad", [0.0, -10.0, float("nan"), float("-inf")])
def test_fmax_must_be_positive(bad):
    with pytest.raises(ValueError, match=rf"ActiveParameters\.fmax = {re_repr(bad)} is "
                       r"not allowed: it must be > 0 \(use inf for an unlimited actuator\)"):
        ActiveParameters(fmax=bad)
    assert ActiveParameters(fmax=math.inf).fmax == math.inf
    assert ActiveParameters(fmax=5.0).fmax == 5.0


def test_replace_validates_and_rejects_unknown_names():
    p = TwinParameters().replace(c2=2000, k1=30000)
    assert (p.c2, p.k1, p.ms) == (2000.0, 30000.0, 300.0)
    with pytest.raises(ValueError, match=r"unknown parameter\(s\) bogus, c3 for "
                       r"TwinParameters: choose from ms, mu, kt, c1, k1, c2, k2"):
        TwinParameters().replace(c3=1.0, bogus=2.0)
    with pytest.raises(ValueError, match=r"unknown parameter\(s\) c2 for PassiveParameters"):
        PassiveParameters().replace(c2=1.0)
    with pytest.raises(ValueError, match=r"PassiveParameters\.ms = -1\.0 is not allowed"):
        PassiveParameters().replace(ms=-1)
    with pytest.raises(ValueError, match=r"ActiveParameters\.kp = -2\.0"):
        ActiveParameters().replace(kp=-2)
    with pytest.raises(ValueError, match=r"unknown parameter\(s\) foo"):
        passive().p(foo=1.0)


# ---------------------------------------------------- structure, equilibrium

@pytest.mark.parametrize("name", list(FACTORIES))
def test_no_free_symbols_and_rest_is_equilibrium(name):
    m = FACTORIES[name]()
    assert not m.f.has_free()
    xdot, y = evaluate(m, np.zeros(m.nx), np.zeros(m.nu), m.p())
    assert np.all(xdot == 0)
    assert all(v == 0 for v in y.values())
    assert m.outputs[:7] == ("acc", "xs", "xu", "travel", "tire_deflection", "dtl",
                             "wheel_acc")
    assert m.states[:4] == ("xs", "vs", "xu", "vu")


@pytest.mark.parametrize("name", ["passive", "twin", "active", "active_pi", "skyhook"])
def test_linear_models_are_linear(name):
    """Superposition holds, so state_matrices() gives the exact (A, B)."""
    m = FACTORIES[name]()
    rng = np.random.default_rng(1)
    p = m.p(kp=50.0) if "kp" in m.parameters else m.p()
    x1, x2 = random_states(rng, m, 2)
    u1, u2 = rng.standard_normal((2, m.nu))
    a, b = 0.7, -1.3
    f12 = evaluate(m, a * x1 + b * x2, a * u1 + b * u2, p)[0]
    f1, f2 = evaluate(m, x1, u1, p)[0], evaluate(m, x2, u2, p)[0]
    np.testing.assert_allclose(f12, a * f1 + b * f2, rtol=1e-12, atol=1e-12)
    assert m.is_linear
    assert not active_pi(saturated=True).is_linear


# ------------------------------------------------------- Newton by hand

def test_passive_equations_by_hand():
    m = passive()
    rng = np.random.default_rng(2)
    for x in random_states(rng, m):
        p = random_params(rng, m)
        P = unpack(m, p)
        xo = 0.03 * rng.standard_normal()
        xs, vs, xu, vu = x
        F = P["k1"] * (xu - xs) + P["c1"] * (vu - vs)
        ref = [vs, F / P["ms"], vu, (P["kt"] * (xo - xu) - F) / P["mu"]]
        xdot, y = evaluate(m, x, [xo], p)
        np.testing.assert_allclose(xdot, ref, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("name", ["twin", "active"])
def test_twin_network_by_hand(name):
    """Massless node: k1 (x3 - xs) = k2 (xu - x3) + c2 (xu' - x3'), solved for x3';
    body force c1 (vu - vs) + k1 (x3 - xs) (+ Fa for the active strut)."""
    m = FACTORIES[name]()
    rng = np.random.default_rng(3)
    for x in random_states(rng, m):
        p = random_params(rng, m)
        P = unpack(m, p)
        xo = 0.03 * rng.standard_normal()
        fa = 500.0 * rng.standard_normal() if name == "active" else 0.0
        u = [xo, fa] if name == "active" else [xo]
        xs, vs, xu, vu, x3 = x
        x3dot = vu - (P["k1"] * (x3 - xs) - P["k2"] * (xu - x3)) / P["c2"]
        F = P["c1"] * (vu - vs) + P["k1"] * (x3 - xs)
        ref = [vs, (F + fa) / P["ms"], vu, (P["kt"] * (xo - xu) - F - fa) / P["mu"], x3dot]
        xdot, y = evaluate(m, x, u, p)
        np.testing.assert_allclose(xdot, ref, rtol=1e-12, atol=1e-12)
        # the node force balance itself, with the model's x3'
        lhs = P["k1"] * (x3 - xs)
        rhs = P["k2"] * (xu - x3) + P["c2"] * (vu - xdot[4])
        assert lhs == pytest.approx(rhs, rel=1e-10, abs=1e-8)
        if name == "active":
            assert y["fa"] == fa
            assert y["power"] == pytest.approx(fa * vs - fa * vu, rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("name", list(FACTORIES))
def test_momentum_and_output_definitions(name):
    """Sum of the two Newton equations: internal strut and actuator forces cancel,
    ms xs'' + mu xu'' = kt (xo - xu); outputs are what their names say."""
    m = FACTORIES[name]()
    rng = np.random.default_rng(4)
    extra = {"kp": 50.0} if "kp" in m.parameters else {}
    if "fmax" in m.parameters:
        extra["fmax"] = 150.0
    for x in random_states(rng, m):
        p = random_params(rng, m, **extra)
        P = unpack(m, p)
        u = np.r_[0.03 * rng.standard_normal(), 500.0 * rng.standard_normal(m.nu - 1)]
        xdot, y = evaluate(m, x, u, p)
        xs, vs, xu, vu = x[:4]
        xo = u[0]
        tire = P["kt"] * (xo - xu)
        assert P["ms"] * y["acc"] + P["mu"] * y["wheel_acc"] == pytest.approx(
            tire, rel=1e-10, abs=1e-8)
        np.testing.assert_allclose(xdot[[0, 1, 2, 3]], [vs, y["acc"], vu, y["wheel_acc"]],
                                   rtol=1e-14, atol=0)
        assert y["xs"] == xs and y["xu"] == xu
        assert y["travel"] == pytest.approx(xu - xs, rel=1e-14, abs=1e-16)
        assert y["tire_deflection"] == pytest.approx(xo - xu, rel=1e-14, abs=1e-16)
        assert y["dtl"] == pytest.approx(P["kt"] * y["tire_deflection"], rel=1e-14)


# ----------------------------------------------------------------- limits

def test_twin_stiff_c2_limit_is_passive_with_k1():
    """c2 -> inf locks the node to the wheel: the four body/wheel eigenvalues
    become the passive car's with k = k1, c = c1. The fifth (node) mode is slow:
    the masses are then quasi-static, the free body carries no strut force, so
    k1 (x3 - xs) = 0, xu = 0 and c2 x3' = -k2 x3: eigenvalue -k2/c2 -> 0."""
    mt, mp = twin(), passive()
    for c1, k1, k2 in [(1000.0, 15000.0, 15000.0), (2500.0, 40000.0, 15000.0),
                       (900.0, 15000.0, 40000.0)]:
        c2 = 1e9
        At, _ = state_matrices(mt, mt.p(c1=c1, k1=k1, k2=k2, c2=c2))
        Ap, _ = state_matrices(mp, mp.p(c1=c1, k1=k1))
        lt = np.linalg.eigvals(At)
        node = np.argmin(np.abs(lt))
        assert lt[node].real == pytest.approx(-k2 / c2, rel=1e-3)
        assert lt[node].imag == 0
        lt = np.sort_complex(np.delete(lt, node))
        lp = np.sort_complex(np.linalg.eigvals(Ap))
        np.testing.assert_allclose(lt, lp, rtol=1e-5)


@pytest.mark.parametrize("fa", [100.0, -2500.0])
@pytest.mark.parametrize("k1, k2", [(15000.0, 15000.0), (15000.0, 40000.0),
                                    (40000.0, 20000.0)])
def test_static_stiffness_is_series_springs(fa, k1, k2):
    """Constant actuator force on the body, xo = 0: the static travel is
    -fa / (k1 k2 / (k1 + k2)); the wheel stays put (the pair of forces Fa is
    internal, the tire carries no extra load)."""
    m = active()
    p = m.p(k1=k1, k2=k2)
    A, B = state_matrices(m, p)
    x = np.linalg.solve(A, -B @ np.array([0.0, fa]))
    xs, vs, xu, vu, x3 = x
    k_static = k1 * k2 / (k1 + k2)
    assert xu - xs == pytest.approx(-fa / k_static, rel=1e-10)
    assert abs(xu) < 1e-12 and abs(vs) < 1e-12 and abs(vu) < 1e-12
    assert x3 - xs == pytest.approx(-fa / k1, rel=1e-10)


# -------------------------------------------------------------- stability

CORNERS = list(itertools.product(C_BOX, K_BOX, C_BOX, K_BOX))  # (c1, k1, c2, k2)


@pytest.mark.parametrize("name", ["passive", "twin", "skyhook"])
def test_hurwitz_at_table3_and_box_corners(name):
    m = FACTORIES[name]()
    designs = [{}] + [dict(c1=c1, k1=k1, c2=c2, k2=k2) for c1, k1, c2, k2 in CORNERS]
    assert len(designs) == 17
    for d in designs:
        A, _ = state_matrices(m, m.p(**{k: v for k, v in d.items() if k in m.parameters}))
        lam = np.linalg.eigvals(A)
        assert lam.real.max() < 0, (d, lam)


def test_integral_pi_has_one_conserved_mode():
    """d/dt (z + vs) = -acc + acc = 0: exactly one zero eigenvalue with left
    eigenvector e_vs + e_z; the other five are stable."""
    m = active_pi()
    for kp in (0.0, 50.0):
        for d in [{}] + [dict(c1=c1, k1=k1, c2=c2, k2=k2) for c1, k1, c2, k2 in CORNERS]:
            A, _ = state_matrices(m, m.p(kp=kp, **d))
            w = np.zeros(m.nx)
            w[m.states.index("vs")] = w[m.states.index("z")] = 1.0
            np.testing.assert_allclose(w @ A, 0.0, atol=1e-12 * np.abs(A).max())
            lam = np.linalg.eigvals(A)
            scale = np.abs(lam).max()
            zero = np.abs(lam) < 1e-9 * scale
            assert zero.sum() == 1, lam
            assert lam[~zero].real.max() < -1e-6 * scale, lam


# ------------------------------------------------------------------ energy

def test_passive_energy_dissipation():
    """xo = 0: E = ms vs^2/2 + mu vu^2/2 + k1 (xu - xs)^2/2 + kt xu^2/2 and
    dE/dt = grad E . xdot = -c1 (vu - vs)^2."""
    m = passive()
    rng = np.random.default_rng(5)
    for x in random_states(rng, m, 50):
        p = random_params(rng, m)
        P = unpack(m, p)
        xs, vs, xu, vu = x
        grad = np.array([-P["k1"] * (xu - xs),
                         P["ms"] * vs,
                         P["k1"] * (xu - xs) + P["kt"] * xu,
                         P["mu"] * vu])
        xdot, _ = evaluate(m, x, [0.0], p)
        dE = grad @ xdot
        assert dE == pytest.approx(-P["c1"] * (vu - vs) ** 2, rel=1e-9, abs=1e-9)


# ------------------------------------------------------------ PI closed loop

@pytest.mark.parametrize("kp", [0.0, 50.0, 400.0])
def test_pi_algebraic_loop_is_solved_exactly(kp):
    """acc = (strut + fa)/ms and fa = kp (-acc) + ki z hold together (no delay);
    kp acts as added mass: acc = (strut + ki z)/(ms + kp)."""
    m = active_pi()
    rng = np.random.default_rng(6)
    for x in random_states(rng, m):
        p = random_params(rng, m, kp=kp, ki=rng.uniform(500, 4000))
        P = unpack(m, p)
        xs, vs, xu, vu, x3, z = x
        strut = P["c1"] * (vu - vs) + P["k1"] * (x3 - xs)
        xdot, y = evaluate(m, x, [0.01], p)
        acc, fa = y["acc"], y["fa"]
        assert acc == pytest.approx((strut + fa) / P["ms"], rel=1e-12, abs=1e-12)
        assert fa == pytest.approx(P["kp"] * (-acc) + P["ki"] * z, rel=1e-12, abs=1e-9)
        assert acc == pytest.approx((strut + P["ki"] * z) / (P["ms"] + P["kp"]), rel=1e-12,
                                    abs=1e-12)
        assert xdot[5] == pytest.approx(-acc, rel=1e-14)     # z' = e = -acc
        assert y["power"] == pytest.approx(fa * (vs - vu), rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("kp", [0.0, 50.0])
def test_skyhook_realisation_by_hand(kp):
    """Skyhook form: fa = -ki vs - kp acc with acc = (strut + fa)/ms."""
    m = active_pi("skyhook")
    rng = np.random.default_rng(7)
    for x in random_states(rng, m):
        p = random_params(rng, m, kp=kp)
        P = unpack(m, p)
        xs, vs, xu, vu, x3 = x
        strut = P["c1"] * (vu - vs) + P["k1"] * (x3 - xs)
        _, y = evaluate(m, x, [0.0], p)
        assert y["fa"] == pytest.approx(-P["ki"] * vs - P["kp"] * y["acc"], rel=1e-12,
                                        abs=1e-9)
        assert y["acc"] == pytest.approx((strut + y["fa"]) / P["ms"], rel=1e-12, abs=1e-12)


def test_saturated_loop_fixed_point_by_hand():
    """|fa| <= fmax and fa = clip(kp (-acc) + ki z, -fmax, fmax) at the same
    acc = (strut + fa)/ms: the clipped loop is still solved exactly."""
    m = active_pi(saturated=True)
    rng = np.random.default_rng(8)
    saturated = 0
    for x in random_states(rng, m, 60):
        fmax = rng.uniform(50.0, 600.0)
        p = random_params(rng, m, kp=50.0, fmax=fmax)
        P = unpack(m, p)
        xs, vs, xu, vu, x3, z = x
        strut = P["c1"] * (vu - vs) + P["k1"] * (x3 - xs)
        _, y = evaluate(m, x, [0.0], p)
        acc, fa = y["acc"], y["fa"]
        assert abs(fa) <= fmax * (1 + 1e-15)
        assert acc == pytest.approx((strut + fa) / P["ms"], rel=1e-12, abs=1e-12)
        loop = np.clip(P["kp"] * (-acc) + P["ki"] * z, -fmax, fmax)
        assert fa == pytest.approx(loop, rel=1e-12, abs=1e-9)
        saturated += abs(fa) == fmax
    assert 10 <= saturated <= 55   # both branches exercised


# --------------------------------------------- simulations with the evaluator

N_SIM, DT_SIM = 5000, 1e-3


@pytest.fixture(scope="module")
def sim_road():
    return RandomRoad("D", 20.0).profile(DT_SIM, N_SIM * DT_SIM, 11)


def simulate(model, road, p):
    ev = MultipleShooting(model, N_SIM, DT_SIM, jit=False)
    return ev.run(road, p).history


@pytest.fixture(scope="module")
def pi_runs(sim_road):
    """Histories of the integral PI (with states), skyhook and saturated forms."""
    kp = 50.0
    m_int = with_state_outputs(active_pi())
    m_sky = active_pi("skyhook")
    m_sat = with_state_outputs(active_pi(saturated=True))
    return {
        "kp": kp,
        "integral": simulate(m_int, sim_road, m_int.p(kp=kp)),
        "skyhook": simulate(m_sky, sim_road, m_sky.p(kp=kp)),
        "sat_large": simulate(m_sat, sim_road, m_sat.p(kp=kp, fmax=1e9)),
        "sat_small": simulate(m_sat, sim_road, m_sat.p(kp=kp, fmax=100.0)),
        "ki": ActiveParameters().ki,
    }


def rel_max(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return np.max(np.abs(a - b)) / np.sqrt(np.mean(b ** 2))


def test_skyhook_equivalence_in_simulation(pi_runs):
    h_int, h_sky = pi_runs["integral"], pi_runs["skyhook"]
    assert np.sqrt(np.mean(h_sky["acc"] ** 2)) > 0.1   # a real excitation
    for col in ("acc", "acc_wk", "fa", "travel", "dtl", "wheel_acc", "power"):
        assert rel_max(h_int[col], h_sky[col]) < 1e-9, col
    vs, z = h_int["x:vs"].to_numpy(), h_int["x:z"].to_numpy()
    assert np.max(np.abs(z + vs)) < 1e-9 * np.max(np.abs(vs))
    # the same from the outputs alone: z = (fa + kp acc) / ki
    z_out = (h_int["fa"] + pi_runs["kp"] * h_int["acc"]) / pi_runs["ki"]
    assert np.max(np.abs(z_out + vs)) < 1e-8 * np.max(np.abs(vs))
    # vs is the integral of acc (trapezoid rule, O(dt^2) error)
    acc = h_int["acc"].to_numpy()
    vs_int = np.r_[0.0, np.cumsum((acc[1:] + acc[:-1]) / 2) * DT_SIM]
    assert np.max(np.abs(vs_int - vs)) < 1e-3 * np.max(np.abs(vs))


def test_saturation_with_large_limit_is_the_unsaturated_loop(pi_runs):
    h, h_sat = pi_runs["integral"], pi_runs["sat_large"]
    assert np.max(np.abs(h_sat["fa"])) < 1e9
    for col in ("acc", "acc_wk", "fa", "travel", "dtl", "x:z"):
        assert rel_max(h_sat[col], h[col]) < 1e-9, col


def test_small_limit_clips_and_keeps_the_loop_fixed_point(pi_runs):
    h, kp, ki, fmax = pi_runs["sat_small"], pi_runs["kp"], pi_runs["ki"], 100.0
    fa, acc, z = h["fa"].to_numpy(), h["acc"].to_numpy(), h["x:z"].to_numpy()
    assert np.all(np.abs(fa) <= fmax * (1 + 1e-15))
    at_limit = np.mean(np.abs(fa) >= fmax * (1 - 1e-12))
    assert 0.1 < at_limit < 0.9, at_limit                 # the limit is active
    np.testing.assert_allclose(fa, np.clip(kp * (-acc) + ki * z, -fmax, fmax),
                               rtol=1e-10, atol=1e-9)
    # unsaturated run differs: the limit matters
    assert np.max(np.abs(pi_runs["integral"]["fa"])) > 2 * fmax


def test_static_load_is_declared_by_every_quarter_car():
    """The lift-off threshold comes from the model: (ms + mu) g, by hand."""
    from models.weighting import with_wk
    for model in (passive(), twin(), active(), active_pi(), active_pi("skyhook")):
        p = model.p(ms=250.0, mu=35.0)
        assert model.static_load(p) == pytest.approx(285.0 * 9.81, rel=1e-15)
        assert with_wk(model).static_load(p) == pytest.approx(285.0 * 9.81, rel=1e-15)


def _number_boundaries():
    """``{boundary: call(value)}``: where the library takes a number from its user."""
    from design.fronts.dominance import hypervolume
    from design.optimize.es import ESParameters
    from design.problem.box import check_box
    from design.problem.cost import Weights
    from design.problem.scenario import Scenario
    from models.actuator import check_actuator
    from models.network import network_model, parse
    return {"weight": lambda v: Weights(v, 0.45, 0.05),
            "bound": lambda v: check_box([(v, 5.0)]),
            "roll-off": lambda v: network_model("k | c", rolloff=v),
            "static stiffness": lambda v: parse("k | c").spring_for("k", v),
            "ES learning rate": lambda v: ESParameters(2, tau=v),
            "reference point": lambda v: hypervolume([[0.5, 0.5]], (v, v)),
            "horizon": lambda v: Scenario(horizon=v),
            "actuator bandwidth": lambda v: check_actuator(bandwidth=v)}


def test_a_lag_faster_than_any_car_is_refused():
    """A 1e9 Hz lag made the stationary evaluator call the loop unstable (its pole
    swamps the car's eigenvalues): refused with the largest bandwidth taken."""
    from models.actuator import MAX_BANDWIDTH, check_actuator
    assert check_actuator(bandwidth=MAX_BANDWIDTH)[0] == MAX_BANDWIDTH
    with pytest.raises(ValueError, match="above 1e\\+06 Hz.*ideal actuator"):
        check_actuator(bandwidth=1e9)


@pytest.mark.parametrize("where", sorted(_number_boundaries()))
@pytest.mark.parametrize("value", [True, np.True_])
def test_a_bool_is_no_number_anywhere(where, value):
    """One number check (models.parameters.is_real) at every boundary: today a
    weight, a bound, a roll-off ("True Hz"), a static stiffness, an ES rate and a
    reference point of True were taken as 1."""
    with pytest.raises(ValueError):
        _number_boundaries()[where](value)
