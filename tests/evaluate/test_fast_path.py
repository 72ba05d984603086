"""The numeric fast path for linear models, the stability check and the chunked
symbolic path.

References: the symbolic CasADi path (a separate implementation: SX blocks,
mapaccum) for path equality to 1e-12; the RK4 / Euler one-sample map built by
hand with numpy from the hand-written state matrix (test_shooting's
free-body matrices and the scipy tf2ss Wk cascade) for the spectral radius;
the exact response (scipy.signal) for the chunked histories and the growing
response of an unstable design. Every comparison runs on the random road
(linear between its samples) and on the step (held), :mod:`models.road`.
"""
import math
from dataclasses import dataclass
import os
import tempfile

import numpy as np
import pytest

import design.evaluate.shooting as shooting
from design.evaluate.integrators import amplification, stable_steps
from design.evaluate.jit import compile_function, compile_library, compiler
from design.evaluate.shooting import MultipleShooting
from models import active, active_pi, passive, twin
from models.parameters import PassiveParameters, Rule
from models.road import RandomRoad, RoadProfile, StepRoad

from reference import foh_simulate, twin_abs, twin_with_wk, wk_scipy, zoh_simulate

needs_cc = pytest.mark.skipif(compiler() is None, reason="needs a C compiler")

DT, T = 1e-3, 3.0
N = round(T / DT)
RANDOM = RandomRoad("D", 20.0).profile(DT, T, 11)
ROUGH = RandomRoad("H", 30.0).profile(DT, T, 12)         # the wheel lifts off
STEP = StepRoad(0.05, 0.5).sample(DT, T)                 # held over each sample

MODELS = {
    "passive": passive,
    "twin": twin,
    "active": active,
    "active_pi": active_pi,
    "skyhook": lambda: active_pi("skyhook"),
}


def designs(m, k=5, seed=0):
    """``k`` parameter vectors around the defaults (k1, c1 and friends scaled)."""
    rng = np.random.default_rng(seed)
    P = np.tile(m.p(), (k, 1))
    for name in ("c1", "k1", "c2", "k2", "ki"):
        if name in m.parameters:
            P[1:, m.parameters.index(name)] *= rng.uniform(0.6, 1.6, k - 1)
    return P


def road_input(m, road):
    """Road profile, or (xo, fa = 0) for the open-loop active model (with the road's hold)."""
    if m.nu == 1:
        return road
    if isinstance(road, RoadProfile):
        return RoadProfile(np.vstack([road.values, np.zeros(N + 1)]), DT, road.hold)
    return np.vstack([road[:N], np.zeros(N)])


def assert_same_criteria(a, b, rel=1e-12):
    """Equal to ``rel``; a mean is compared on the scale of its output's RMS
    (a near-zero mean of a zero-mean signal has no relative accuracy)."""
    assert a.keys() == b.keys()
    for key, va in a.items():
        vb = b[key]
        if key.endswith("_mean"):
            scale = a[key[:-len("_mean")] + "_rms"]
            assert abs(va - vb) <= rel * scale + 1e-300, key
        else:
            assert va == pytest.approx(vb, rel=rel, abs=1e-300), key


# ============================================================ path equality

@needs_cc
@pytest.mark.parametrize("name", sorted(MODELS))
@pytest.mark.parametrize("road, window", [(RANDOM, None), (RANDOM, (0.5, 2.5)),
                                          (STEP, None), (ROUGH, (1.0, 3.0))])
def test_fast_path_equals_symbolic_batch(name, road, window):
    m = MODELS[name]()
    fast = MultipleShooting(m, N, DT)
    slow = MultipleShooting(m, N, DT, fast=False)
    assert fast.fast and not slow.fast
    P = designs(m, 11)
    u = road_input(m, road)
    for a, b in zip(fast.criteria(u, P, window), slow.criteria(u, P, window)):
        assert_same_criteria(a, b)


@needs_cc
@pytest.mark.parametrize("name", sorted(set(MODELS) - {"active"}))  # its input and an
def test_fast_history_equals_symbolic(name):                         # output are both "fa"
    m = MODELS[name]()
    fast, slow = MultipleShooting(m, N, DT), MultipleShooting(m, N, DT, fast=False)
    p = designs(m)[2]
    u = road_input(m, RANDOM)
    hf, hs = fast.run(u, p, window=(0.2, 2.0)), slow.run(u, p, window=(0.2, 2.0))
    assert list(hf.history.columns) == list(hs.history.columns)
    for col in hs.history.columns:
        ref = hs.history[col].to_numpy()
        scale = max(np.sqrt(np.mean(ref ** 2)), 1e-300)
        assert np.max(np.abs(hf.history[col].to_numpy() - ref)) <= 1e-12 * scale, col
    assert_same_criteria(hf.criteria, hs.criteria)


def test_lift_off_is_exercised():
    m = twin()
    crit = MultipleShooting(m, N, DT).criteria(ROUGH, m.p()[None, :], (1.0, 3.0))[0]
    assert 0 < crit["lift_off_fraction"] < 0.5


@needs_cc
def test_active_with_actuator_force_input():
    """A nonzero Fa exercises the second input column of Gamma."""
    m = active()
    u = np.vstack([RANDOM[:N], 200.0 * np.sin(np.arange(N) * DT * 2 * np.pi * 3)])
    P = designs(m, 3)
    fast = MultipleShooting(m, N, DT).criteria(u, P)
    slow = MultipleShooting(m, N, DT, fast=False).criteria(u, P)
    for a, b in zip(fast, slow):
        assert_same_criteria(a, b)


def test_saturated_loop_has_no_linear_map():
    """Nonlinear: no one-sample map (its fast path is design.nonlinear_kernel,
    tested in test_nonlinear_kernel.py)."""
    m = active_pi(saturated=True)
    ev = MultipleShooting(m, N, DT)
    assert not m.is_linear and ev.linear_map is None
    assert ev.fast == (compiler() is not None)
    assert np.isnan(ev.spectral_radius(m.p())).all()
    r = ev.criteria(RANDOM, m.p(fmax=300.0)[None, :])[0]
    assert r["fa_peak"] <= 300.0 * (1 + 1e-12)


def half_car_input():
    """The compact half car with twin struts (W_e and W_k filters on 10 body states,
    rows of many patterns) and its two-wheel input, the rear road the front's delayed."""
    from models.half_car import half_car
    from models.wheelbase import axle_inputs, lead_samples, rear_delay, road_behind
    car = half_car("twin", vehicle="compact")
    road = RandomRoad("D", 20.0)
    tau = rear_delay(car, road.speed)
    front = road.profile(DT, T, 11)
    return car, axle_inputs(front, road_behind(road, DT, lead_samples(tau, DT), 11, front[0]),
                            tau, DT)


@needs_cc
@pytest.mark.parametrize("car", ["twin", "half_car"])
def test_batch_lanes_threads_and_single_agree(car):
    """Groups of lanes, padding, two threads and the one-design kernel give
    the same floats; the one-design kernel computes the sums of one (leading)
    pattern side by side (:func:`design.evaluate.linear_kernel.side_by_side`),
    the lanes each sum alone; the criteria of many designs come from their
    accumulators at once, of one design alone."""
    m, road = (twin(), RANDOM) if car == "twin" else half_car_input()
    ev = MultipleShooting(m, N, DT)
    P = designs(m, 19, seed=3)
    two = ev.criteria(road, P, threads=2)
    one = ev.criteria(road, P, threads=1)
    assert two == one
    for i in (0, 7, 8, 18):
        assert ev.criteria(road, P[i:i + 1])[0] == two[i]


@needs_cc
def test_needed_criteria_only():
    m = twin()
    ev = MultipleShooting(m, N, DT)
    P = designs(m, 4)
    full = ev.criteria(RANDOM, P)
    needed = ("acc_wk_rms", "acc_rms", "dtl_rms", "sws_rms")
    part = ev.criteria(RANDOM, P, needed=needed)
    for a, b in zip(full, part):
        assert tuple(b) == needed
        for key in needed:
            assert b[key] == a[key]
    with pytest.raises(ValueError, match=r"unknown criteria acc_rmz: choose from"):
        ev.criteria(RANDOM, P, needed=["acc_rmz"])


def test_no_compiler_falls_back(monkeypatch):
    monkeypatch.setenv("SUSPENSION_JIT", "0")
    m = twin()
    ev = MultipleShooting(m, N, DT)
    assert not ev.fast
    crit = ev.run(RANDOM, m.p()).criteria
    assert math.isfinite(crit["acc_wk_rms"])


def test_environment_switch(monkeypatch):
    monkeypatch.setenv("SUSPENSION_FAST", "0")
    assert not MultipleShooting(twin(), N, DT).fast


# ================================================================ stability

def rk4_map(A, h, M=1):
    """One sample of M RK4 steps on x' = A x, by hand."""
    hA = A * h
    R = np.eye(len(A)) + hA + hA @ hA / 2 + hA @ hA @ hA / 6 + hA @ hA @ hA @ hA / 24
    return np.linalg.matrix_power(R, M)


def euler_map(A, h, M=1):
    return np.linalg.matrix_power(np.eye(len(A)) + h * A, M)


STIFF = dict(k1=1.3965e6, k2=1.3965e6)


def twin_wk_A(**kw):
    """Hand-built A of the twin car (test_shooting.twin_abs) with the scipy Wk
    cascade driven by its body acceleration, for parameters ``kw``."""
    base = dict(zip(("ms", "mu", "kt", "c1", "k1", "c2", "k2"), twin().p()))
    base.update(kw)
    A, _, C, _ = twin_abs(**base)
    Aw, Bw, _, _ = wk_scipy()
    return np.block([[A, np.zeros((5, Aw.shape[0]))], [Bw @ C[:1], Aw]])


@pytest.mark.parametrize("integrator, build, dt, M, kw", [
    ("rk4", rk4_map, 1e-3, 1, {}),
    ("rk4", rk4_map, 1e-3, 1, STIFF),
    ("rk4", rk4_map, 4.4e-3, 1, {}),
    ("rk4", rk4_map, 1e-3, 3, STIFF),
    ("euler", euler_map, 1e-3, 1, {}),
    ("euler", euler_map, 2e-4, 4, dict(c1=2500.0)),
])
def test_spectral_radius_equals_hand_built_map(integrator, build, dt, M, kw):
    m = twin()
    ev = MultipleShooting(m, 10, dt, M=M, integrator=integrator)
    ref = np.max(np.abs(np.linalg.eigvals(build(twin_wk_A(**kw), dt / M, M))))
    assert ev.spectral_radius(m.p(**kw))[0] == pytest.approx(ref, rel=1e-10)


@pytest.mark.parametrize("verb", ["run", "criteria"])
def test_stiff_design_is_caught_with_a_stable_remedy(verb):
    """k1 = k2 = 1.3965e6 N/m: unstable with one RK4 step per ms (the old
    path printed acc_rms ~ 28000 m/s^2); the suggested M is the smallest
    stable one for the hand-built map; the criteria of one design say so as
    its simulation does (a batch gives inf instead)."""
    m = twin()
    ev = MultipleShooting(m, 2000, 1e-3)
    with pytest.raises(ValueError, match=r"the rk4 step with dt = 0\.001 s \(M = 1\) is "
                       r"unstable for this design \(spectral radius 1\.0\d+\): use a smaller "
                       r"dt or more substeps M, e.g. M = (\d+)") as info:
        getattr(ev, verb)(np.zeros(2001), m.p(**STIFF))
    M = int(str(info.value).rsplit("M = ", 1)[1])
    A = twin_wk_A(**STIFF)
    rho = lambda k: np.max(np.abs(np.linalg.eigvals(rk4_map(A, 1e-3 / k, k))))
    assert rho(M) <= 1 + 1e-9 < rho(M - 1)


def test_coarse_step_is_caught():
    m = twin()
    road = RandomRoad().profile(0.0044, 2.2, 1)
    with pytest.raises(ValueError, match=r"rk4 step with dt = 0\.0044 s .* unstable"):
        MultipleShooting(m, len(road) - 1, 0.0044).run(road, m.p())


@pytest.mark.parametrize("fast", [None, False])
def test_unstable_designs_in_a_batch_are_inf_and_flagged(fast):
    m = twin()
    ev = MultipleShooting(m, N, DT, fast=fast)
    P = np.array([m.p(), m.p(**STIFF), m.p(c1=2500.0)])
    out = ev.criteria(RANDOM, P)
    assert all(math.isinf(v) for v in out[1].values())
    assert all(math.isfinite(out[i]["acc_rms"]) for i in (0, 2))
    flags = ev.criteria(RANDOM, P, needed=["acc_rms", "unstable"])
    assert [f["unstable"] for f in flags] == [0.0, 1.0, 0.0]
    assert flags[0]["acc_rms"] == out[0]["acc_rms"]
    assert ev.criteria(RANDOM, P[0]) == out[0]  # one design: a dict, its row of the batch


@dataclass(frozen=True)
class AnyDamping(PassiveParameters):
    """A passive car whose damping may be negative (an active element)."""

    _rules = {**PassiveParameters._rules, "c1": Rule(lower=-math.inf)}


def test_design_unstable_itself_is_simulated_but_costs_inf():
    """Negative damping (an eigenvalue of A in the right half plane): no time
    step helps; run shows the growing response (it follows the exact ZOH
    solution of the hand-built passive car), criteria gives inf criteria."""
    m = passive(defaults=AnyDamping())  # rules that admit negative damping
    n = 2000
    ev = MultipleShooting(m, n, 1e-3, weighting=False)
    p = m.p(c1=-300.0)
    lam = np.linalg.eigvals(m.linearize(p)[0])
    assert lam.real.max() > 0
    assert ev.spectral_radius(p)[0] > 1
    road = np.full(n + 1, 0.01)
    h = ev.run(road, p).history
    ms, mu, kt, _, k1 = p
    A = np.array([[0, 1, 0, 0], [-k1 / ms, 300 / ms, k1 / ms, -300 / ms],
                  [0, 0, 0, 1], [k1 / mu, -300 / mu, -(k1 + kt) / mu, 300 / mu]])
    B = np.array([[0], [0], [0], [kt / mu]])
    C = np.array([[-1.0, 0, 1, 0]])                      # travel
    y, _ = zoh_simulate(A, B, C, np.zeros((1, 1)), road[:n], 1e-3)
    travel = h["travel"].to_numpy()
    assert abs(travel[-1]) > 10 * np.max(np.abs(travel[:n // 4]))    # it grows
    assert np.max(np.abs(travel - y[:, 0])) < 1e-6 * np.max(np.abs(y))
    out = ev.criteria(road, np.array([p, m.p()]), needed=["travel_rms", "unstable"])
    assert out[0] == {"travel_rms": math.inf, "unstable": 1.0}
    assert out[1]["unstable"] == 0.0 and math.isfinite(out[1]["travel_rms"])


@pytest.mark.parametrize("method, z, expected", [
    ("euler", -0.5, 0.5),
    ("rk4", -1.0, 1 - 1 + 1 / 2 - 1 / 6 + 1 / 24),
    ("rk4", 2j, 1 + 2j - 2 - 8j / 6 + 16 / 24),
])
def test_amplification_polynomials(method, z, expected):
    assert complex(amplification(method, z)) == pytest.approx(complex(expected), rel=1e-15)


def test_stable_steps_on_an_oscillator():
    """x'' = -w^2 x: RK4 is stable on the imaginary axis up to |z| = 2 sqrt 2."""
    w, dt = 1000.0, 0.01                       # |z| = 10 with M = 1
    M = stable_steps("rk4", [1j * w, -1j * w], dt)
    assert w * dt / M <= 2 * math.sqrt(2) < w * dt / (M - 1)
    # Euler only within the tolerance 1e-9: |1 + i w h| <= 1 + 1e-9
    M = stable_steps("euler", [1j * w], dt)
    assert abs(1 + 1j * w * dt / M) <= 1 + 1e-9 < abs(1 + 1j * w * dt / (M - 1))


# ============================================================ chunked symbolic

def test_chunked_symbolic_run_matches_the_exact_response_and_one_chain(monkeypatch):
    """Chunks of 100 samples (with a remainder) carry states and accumulators:
    the criteria equal one chain over the whole horizon and the history the
    exact response to the road linear between its samples (lsim, interp=True)."""
    m = twin()
    n = 2260                                   # 113 blocks of 20 samples: a prime
    road = RANDOM[:n + 1]
    whole = MultipleShooting(m, n, DT, fast=False, jit=False)
    nx, nq = whole.model.nx, len(whole.q_names)
    zs, _ = whole._accumulate(n // whole.S).call(  # one mapaccum, no chunks
        [np.zeros(nx + nq + len(whole.qmax_names)), whole.inputs(road), whole.window(), m.p()])
    z = np.array(zs[:, -1]).ravel()
    one = whole.from_accumulators(z[nx:nx + nq], z[nx + nq:])
    monkeypatch.setattr(shooting, "CHUNK", 140)
    ev = MultipleShooting(m, n, DT, fast=False, jit=False)
    assert ev._pieces(n // ev.S) == [7] * 16 + [1]
    r = ev.run(road, m.p())
    for key, value in one.items():
        assert r.criteria[key] == value, key
    y, _ = foh_simulate(*twin_with_wk(), road[:n], DT)
    for j, name in enumerate(ev.model.outputs):
        ref = y[:, j]
        err = np.max(np.abs(r.history[name].to_numpy() - ref)) / np.sqrt(np.mean(ref ** 2))
        assert err < 1e-4, name
    traj = ev.trajectory(np.zeros(ev.model.nx), ev.inputs(road), ev.window(), m.p())
    np.testing.assert_array_equal(np.array(traj[3]).T, r.history[list(ev.model.outputs)])


# ==================================================================== builds

@needs_cc
def test_builds_leave_no_folders(tmp_path, monkeypatch):
    """A build's temporary folder is removed (in a temporary folder of its own, so that
    other processes compiling at the same time do not count)."""
    import casadi as ca
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    tmp = tempfile.gettempdir()
    before = {d for d in os.listdir(tmp) if d.startswith(("casadi_jit_", "suspension_kernel_"))}
    x = ca.MX.sym("x")
    f = compile_function(ca.Function("f_fold", [x], [2 * x + 1]), True)
    lib = compile_library("double twice_plus(double a) { return 2 * a + 3.5; }\n")
    after = {d for d in os.listdir(tmp) if d.startswith(("casadi_jit_", "suspension_kernel_"))}
    assert after == before
    assert float(f(3.0)) == 7.0
    import ctypes
    lib.twice_plus.restype, lib.twice_plus.argtypes = ctypes.c_double, [ctypes.c_double]
    assert lib.twice_plus(1.0) == 5.5


@needs_cc
def test_generated_kernel_exploits_the_structure():
    """The Wk block of Phi is the same for every design: its entries are
    constants in the C source, not per-design coefficients."""
    ev = MultipleShooting(twin(), N, DT)
    lm = ev.linear_map
    nm = twin().nx
    kinds = np.array([[kind for kind, _ in row] for row in lm.phi])
    assert (kinds[nm:, nm:] != "var").all()       # Wk block: constants and zeros
    assert (kinds[:nm, nm:] == "zero").all()      # no feedback from the filter
    assert (kinds[:nm, :nm] == "var").any()
