"""The realisable PI loop: actuator lag and delay, closed-loop margins.

Oracles: python-control's ``pade`` and ``feedback`` (the closed loop built
by block algebra, independently of :func:`models.actuator.actuated_pi`), the
closed-form high-frequency root ``s = (ln(kp/ms) + i pi)/T`` of
``ms + kp e^{-sT} = 0``, the exact characteristic equation
``1 + K(s) e^{-sT} P(s) = 0`` solved by Newton's method with the plant of
python-control, and the time domain with the exact delay.
"""

import numpy as np
import pytest

control = pytest.importorskip("control")

from design.evaluate.margins import LoopMargins, loop_margins
from design.optimize.methods import minimize
from design.paper import RANDOM, pi_problem
from models import ActiveParameters, TwinParameters, active, active_pi
from design.evaluate.delay import simulate_delayed
from models.actuator import actuated_pi, pade

MS = ActiveParameters().ms


def _plant(p):
    """acc / fa of the open-loop active car, as a python-control system."""
    A, B, C, D = active().linearize(np.asarray(p)[:7])
    return control.ss(A, B[:, [1]], C[[0], :], D[[0], [1]])


def _exact_root(p, delay, s0, bandwidth=None):
    """A root of 1 + (kp + ki/s) G_a(s) P(s) = 0 near s0 (Newton, exact delay)."""
    G = _plant(p)
    kp, ki = p[7], p[8]

    def f(s):
        act = np.exp(-s * delay) / (1 + s / (2 * np.pi * bandwidth) if bandwidth else 1)
        return 1 + (kp + ki / s) * act * complex(G(s))

    s = complex(s0)
    for _ in range(50):
        h = 1e-6 * abs(s)
        step = f(s) / ((f(s + h) - f(s - h)) / (2 * h))
        s -= step
        if abs(step) < 1e-12 * abs(s):
            break
    assert abs(f(s)) < 1e-9
    return s


@pytest.fixture(scope="module")
def tuned():
    """The gains today's stationary tuning calls optimal (IPOPT, Table 3 twin)."""
    problem = pi_problem(RANDOM, TwinParameters(), stationary=True)
    res = minimize(problem, "ipopt", x0=[0.0, 1904.0])
    assert res.success
    return problem.full(res.x[None, :])[0]


@pytest.mark.parametrize("order", [1, 4, 7])
def test_pade_matches_python_control(order):
    num, den = control.pade(0.02, order)
    A, B, C, D = pade(0.02, order)
    w = np.logspace(-1, 3, 50)
    ours = control.ss(A, B, C, D)(1j * w).ravel()
    np.testing.assert_allclose(ours, control.tf(num, den)(1j * w).ravel(), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(np.abs(ours), 1.0, rtol=1e-12)  # all-pass


@pytest.mark.parametrize("bandwidth,delay,order", [(8.0, None, 4), (None, 0.01, 4),
                                                   (15.0, 0.005, 3), (None, 0.01, 5)])
def test_closed_loop_eigenvalues_match_feedback(bandwidth, delay, order):
    p = active_pi().p(ActiveParameters(kp=120.0, ki=1500.0))
    model = actuated_pi("skyhook", bandwidth, delay, order)
    ours = np.linalg.eigvals(model.linearize(p)[0])
    act = control.tf([1], [1])
    if bandwidth:
        act = act * control.tf([1], [1 / (2 * np.pi * bandwidth), 1])
    if delay:
        act = act * control.tf(*control.pade(delay, order))
    loop = control.tf([p[7], p[8]], [1, 0]) * act * _plant(p)
    ref = control.feedback(control.ss(loop), 1).poles()
    ref = ref[np.abs(ref) > 1e-6]  # the integrator's pole cancelled by the plant's zero
    assert len(ours) == len(ref)
    for lam in ours:
        assert np.min(np.abs(ref - lam)) < 1e-6 * max(1.0, abs(lam))


def test_ideal_loop_is_the_limit_of_a_fast_actuator():
    p = active_pi().p(ActiveParameters(kp=200.0, ki=1800.0))
    ideal = np.sort_complex(np.linalg.eigvals(active_pi("skyhook").linearize(p)[0]))
    fast = np.linalg.eigvals(actuated_pi("skyhook", bandwidth=1e5).linearize(p)[0])
    slow = fast[np.abs(fast) < 1e4]  # drop the actuator's own pole near -2 pi 1e5 (1 + kp/ms)
    np.testing.assert_allclose(np.sort_complex(slow), ideal, rtol=1e-3, atol=1e-3)


def test_defaults_keep_the_ideal_loop():
    assert active_pi().states == ("xs", "vs", "xu", "vu", "x3", "z")
    assert active_pi(delay=0).f.name() == "active_pi"
    m = active_pi(bandwidth=10.0, delay=0.01, pade_order=2)
    assert m.states[-3:] == ("d1_kN", "d2_kN", "fa_kN") and m.is_linear


def test_tuned_design_is_unstable_with_a_small_delay(tuned):
    p, T = tuned, 1e-3
    kp = p[7]
    assert kp > MS  # what the algebraic loop calls optimal: more than the body mass
    closed_form = (np.log(kp / MS) + 1j * np.pi) / T
    exact = _exact_root(p, T, closed_form)
    assert exact.real > 0
    assert abs(exact - closed_form) < 0.02 * abs(closed_form)  # the plant matters little there
    lam = np.linalg.eigvals(actuated_pi("skyhook", delay=T, pade_order=8).linearize(p)[0])
    assert np.min(np.abs(lam - exact)) < 1e-4 * abs(exact)  # Pade 8 finds the exact root
    m = loop_margins(p, delay=T, pade_order=8)
    assert m["max_real"] > 0 and m["delay_margin"] == 0
    for n in (4, 6, 8):  # the reported root is the exact one, not a Pade artefact
        assert loop_margins(p, delay=T, pade_order=n)["max_real"] == pytest.approx(
            exact.real, rel=0.01)
    assert loop_margins(p)["delay_margin"] == 0  # no delay tolerated, |L(i inf)| = kp/ms > 1
    # time domain, exact delay (10 steps of 0.1 ms): a 5 mm bump, then the growth rate
    dt = T / 10
    t = dt * np.arange(1201)
    road = np.where(t > 0.002, 0.005, 0.0)
    acc = simulate_delayed(p, road, dt, T)["acc"]
    peaks = [np.abs(acc[(t >= a) & (t < a + 2 * T)]).max() for a in (0.06, 0.10)]
    rate = np.log(peaks[1] / peaks[0]) / 0.04
    assert rate == pytest.approx(exact.real, rel=0.05)


@pytest.mark.slow
def test_delay_margin_agrees_with_time_domain_and_shifts_by_the_delay():
    p = active_pi().p(ActiveParameters(kp=0.0, ki=1904.0))
    dm = loop_margins(p)["delay_margin"]
    assert 0.05 < dm < 1
    assert loop_margins(p, delay=0.01)["delay_margin"] == pytest.approx(dm - 0.01, abs=1e-9)
    dt = 1e-3
    t = dt * np.arange(8001)
    road = np.where(t > 0.01, 0.01, 0.0)

    def late_over_early(delay):
        vs = simulate_delayed(p, road, dt, delay)["x"][:, 1]
        return np.abs(vs[t > 6]).max() / np.abs(vs[(t > 0.5) & (t < 2.5)]).max()

    below, above = (round(f * dm / dt) * dt for f in (0.8, 1.2))
    assert late_over_early(below) < 0.5
    assert late_over_early(above) > 2
    # the exact root with the delay at the margin sits on the imaginary axis
    w = loop_margins(p)["crossover"]
    assert abs(_exact_root(p, dm, 1j * w).real) < 1e-6 * w


@pytest.mark.slow
def test_margin_constraint_gives_a_tuning_that_survives_the_delay(tuned):
    T = 0.01
    problem = pi_problem(RANDOM, TwinParameters(), stationary=True, margins=LoopMargins(),
                         constraints=[("delay_margin", ">=", 2 * T)])
    res = minimize(problem, "es", x0=[0.0, 1904.0], max_generations=8, mu=2, lam=10, seed=3)
    p = problem.full(res.x[None, :])[0]
    assert res.max_violation == 0
    assert p[7] < MS
    lam = np.linalg.eigvals(actuated_pi("skyhook", delay=T, pade_order=8).linearize(p)[0])
    assert lam.real.max() < 0
    lam_tuned = np.linalg.eigvals(
        actuated_pi("skyhook", delay=T, pade_order=8).linearize(tuned)[0])
    assert lam_tuned.real.max() > 0
    dt = 1e-3
    t = dt * np.arange(4001)
    road = np.where(t > 0.01, 0.01, 0.0)
    vs = simulate_delayed(p, road, dt, T)["x"][:, 1]
    assert np.abs(vs[t > 3]).max() < 0.2 * np.abs(vs).max()  # decays with the exact delay


def test_margins_in_a_problem_frame():
    problem = pi_problem(RANDOM, TwinParameters(), stationary=True,
                         margins=LoopMargins(bandwidth=20.0))
    frame = problem.evaluate([[0.0, 1904.0], [500.0, 2500.0]])
    for name in LoopMargins.names:
        assert name in frame and name in problem.criteria_names
    assert (frame["max_real"] < 0).all()
    assert "max_real" not in pi_problem(RANDOM, TwinParameters(), stationary=True).evaluate(
        [[0.0, 1904.0]])


@pytest.mark.parametrize("kw,match", [({"bandwidth": 0.0}, "bandwidth"),
                                      ({"delay": -1e-3}, "delay"),
                                      ({"delay": 0.01, "pade_order": 0}, "pade_order"),
                                      ({"delay": 0.01, "saturated": True}, "lag"),
                                      ({}, "bandwidth or a delay")])
def test_bad_actuator_options(kw, match):
    with pytest.raises(ValueError, match=match):
        actuated_pi(**kw)


def test_bad_delay_for_the_time_domain():
    p = active_pi().p()
    with pytest.raises(ValueError, match="multiple of dt"):
        simulate_delayed(p, np.zeros(11), 1e-3, 1.5e-3)


# ---------------------------------------------------------------- the studies

def _run_study(name, out, *flags):
    """``studies/<name>.py --quick`` in this process (``main(argv)``, as a test of the
    study itself runs it), writing into ``out``."""
    from _study import load_study
    assert load_study(name).main(["--quick", "--quiet", "--out", str(out), *flags]) == 0


@pytest.mark.slow
def test_tune_pi_reports_margins_and_tunes_under_a_delay_margin(tmp_path):
    import pandas as pd
    _run_study("tune_pi", tmp_path, "--min-delay-margin", "0.02")
    rows = pd.read_csv(tmp_path / "tune_pi.csv")
    m = pd.read_csv(tmp_path / "tune_pi_margins.csv")
    assert len(m) == 2 * (len(rows) + 2)  # every row and the two uncontrolled twins, twice
    real = m[m["actuator"] == "realisable"].set_index("method")
    assert (real["delay"] == 0.005).all()
    over = real[real["kp"] > MS]
    assert len(over) and (over["max_real"] > 0).all() and (over["delay_margin"] == 0).all()
    for road in ("random", "step"):
        row = rows.set_index("method").loc[f"es_margin_{road}"]
        assert row["max_violation"] == 0 and row["kp"] < MS
        assert real.loc[f"es_margin_{road}", "delay_margin"] >= 0.02
        assert real.loc[f"es_margin_{road}", "max_real"] < 0
    # the exact 5 ms delay in the time domain: the margin-tuned gains settle, the
    # unconstrained ES gains (kp > ms) diverge
    r = rows.set_index("method").loc[["es_margin_random", "es_random"]]
    dt, T = 5e-4, 0.005
    t = dt * np.arange(4001)
    road = np.where(t > 0.01, 0.01, 0.0)
    late = []
    for method, row in r.iterrows():
        p = active_pi().p(ActiveParameters(**{k: row[k] for k in ("c1", "k1", "c2", "k2",
                                                                  "kp", "ki")}))
        vs = simulate_delayed(p, road, dt, T)["x"][:, 1]
        late.append(np.abs(vs[t > 1.5]).max() / np.abs(vs[t < 0.5]).max())
    assert late[0] < 0.5 and not late[1] < 1e3


def test_codesign_reports_margins(tmp_path):
    import pandas as pd
    _run_study("codesign", tmp_path)
    rows = pd.read_csv(tmp_path / "codesign.csv")
    m = pd.read_csv(tmp_path / "codesign_margins.csv")
    ideal, real = (m[m["actuator"] == a].reset_index(drop=True) for a in ("ideal", "realisable"))
    assert len(ideal) == len(real) == len(rows)
    np.testing.assert_allclose(ideal["kp"], rows["kp"])
    # a pure delay T in the loop spends T of the ideal loop's delay margin
    ok = ideal["delay_margin"] > 0.005
    np.testing.assert_allclose(real["delay_margin"][ok], ideal["delay_margin"][ok] - 0.005,
                               rtol=1e-9)


def test_stationary_cost_of_a_fast_actuator_is_the_ideal_loops():
    x = [[150.0, 1904.0], [0.0, 2500.0]]
    ideal = pi_problem(RANDOM, TwinParameters(), stationary=True).evaluate(x)["cost"]
    for act in ({"bandwidth": 2000.0}, {"delay": 2e-5, "pade_order": 6},
                {"bandwidth": 2000.0, "delay": 2e-5, "pade_order": 3}):
        fast = pi_problem(RANDOM, TwinParameters(), stationary=True, actuator=act).evaluate(x)
        assert (fast["failure"] == "").all()
        np.testing.assert_allclose(fast["cost"], ideal, rtol=2e-3)


def test_pade_phase_error_against_scipy_pade():
    """The approximant's phase error, from its roots, against scipy's Padé
    approximant of the Taylor series of exp(-x) evaluated on the imaginary axis;
    max_pade_delay meets the tolerance at its delay."""
    from math import factorial
    from scipy.interpolate import pade as scipy_pade
    from models.actuator import PADE_PHASE_TOLERANCE, max_pade_delay, pade_phase_error
    f = 4.0
    for n in (1, 3, 6, 10):
        p, q = scipy_pade([(-1.0) ** k / factorial(k) for k in range(2 * n + 1)], n)
        for T in (0.005, 0.05, 0.2):
            x = 2 * np.pi * f * T
            w = np.linspace(0, x, 2001)  # unwrap the phase along the axis
            phase = np.unwrap(np.angle(p(1j * w) / q(1j * w)))[-1]
            assert pade_phase_error(T, n, f) == pytest.approx(np.degrees(abs(phase + x)),
                                                              abs=1e-6)
        T = max_pade_delay(n, f)
        assert pade_phase_error(T, n, f) == pytest.approx(PADE_PHASE_TOLERANCE, rel=1e-6)
