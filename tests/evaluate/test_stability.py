"""Stationary criteria are computed only for designs that have a trustworthy
stationary solution: stable, and with a well-conditioned Lyapunov equation,
checked per design (not only at the model's defaults).

Oracles: the passive car's state matrix written out by hand, numpy's
eigenvalues, scipy's Lyapunov solver and numpy's condition number of the
Kronecker-sum operator.
"""

import math
import re
from dataclasses import dataclass

import numpy as np
import pandas as pd
import pytest
import scipy.linalg as sl

from design.evaluate.stationary import COND_MAX, NoStationarySolution, Stationary, continuous_stability
from models import passive, twin
from models.parameters import PassiveParameters, Rule
from models.road import RandomRoad


@dataclass(frozen=True)
class AnyDamping(PassiveParameters):
    """A passive car whose damping may be negative (an active element): its
    rules admit unstable designs, so the stability check is what refuses them."""

    _rules = {**PassiveParameters._rules, "c1": Rule(lower=-math.inf)}


def passive_matrices(ms, mu, kt, c1, k1):
    """State matrix of the passive car by hand, x = (xs, vs, xu, vu), and the
    body-acceleration row of C."""
    A = np.array([[0, 1, 0, 0],
                  [-k1 / ms, -c1 / ms, k1 / ms, c1 / ms],
                  [0, 0, 0, 1],
                  [k1 / mu, c1 / mu, -(k1 + kt) / mu, -c1 / mu]], float)
    return A, A[1]


def scipy_acc_rms(p, road):
    """Stationary RMS body acceleration on the f0 = 0 road (random walk), by scipy.

    In relative coordinates e = x - T q with T = (1, 0, 1, 0) (a constant road
    height lifts both masses), de/dt = A e - T sigma w.
    """
    A, c = passive_matrices(*p)
    G = -np.array([[1.0], [0.0], [1.0], [0.0]]) * road.sigma
    P = sl.solve_continuous_lyapunov(A, -road.intensity * G @ G.T)
    return math.sqrt(c @ P @ c)


@pytest.fixture(scope="module")
def evaluator():
    model = passive(defaults=AnyDamping())
    return model, Stationary(model, RandomRoad())


def design(model, **changes):
    p = model.p()
    for k, v in changes.items():
        p[model.parameters.index(k)] = v
    return p


def test_unstable_design_is_refused_with_its_largest_eigenvalue(evaluator):
    model, st = evaluator
    p = design(model, c1=-200.0)
    lam = np.linalg.eigvals(passive_matrices(*p)[0]).real.max()
    assert lam > 0.1  # the design really is unstable
    with pytest.raises(ValueError, match=rf"unstable design: the largest eigenvalue real "
                       rf"part of the state matrix is \+{lam:.3g} 1/s .*choose a stable "
                       r"design"):
        st.criteria(p)


def test_batch_gives_inf_and_the_reason_for_the_unstable_row_only(evaluator):
    model, st = evaluator
    P = np.array([design(model), design(model, c1=-200.0), design(model, c1=2500.0)])
    frame = pd.DataFrame(st.criteria(P))
    lam = [np.linalg.eigvals(passive_matrices(*p)[0]).real.max() for p in P]
    np.testing.assert_allclose(frame["max_real"], lam, rtol=1e-10)
    assert frame["failure"][0] == "" and frame["failure"][2] == ""
    assert frame["failure"][1].startswith("unstable design")
    assert np.isinf(frame.loc[1].drop(["max_real", "failure"]).to_numpy(float)).all()
    for i in (0, 2):  # the stable rows: scipy's Lyapunov solution, and criteria()
        assert frame["acc_rms"][i] == pytest.approx(scipy_acc_rms(P[i], st.road), rel=1e-9)
        assert frame["acc_rms"][i] == st.criteria(P[i])["acc_rms"]


def test_marginally_stable_design_is_refused(evaluator):
    model, st = evaluator
    with pytest.raises(ValueError, match=r"marginally stable or numerically singular"):
        st.criteria(design(model, c1=0.0))  # undamped: eigenvalues on the axis


def test_ill_conditioned_design_is_refused():
    """An admissible twin design with a (nearly) rigid tire: the condition
    number of I (x) A + A (x) I (numpy, from the linearisation) is far above
    the limit, and the design is refused instead of returning a number."""
    m = twin()
    st = Stationary(m, RandomRoad())
    p = m.p(kt=1e10)
    A = m.linearize(p)[0]
    n = A.shape[0]
    cond = np.linalg.cond(np.kron(np.eye(n), A) + np.kron(A, np.eye(n)))
    assert cond > COND_MAX
    with pytest.raises(NoStationarySolution, match=r"ill-conditioned design: the Lyapunov "
                       + re.escape(f"equation has condition number {cond:.2g}")):
        st.criteria(p)
    assert issubclass(NoStationarySolution, ValueError)
    assert issubclass(NoStationarySolution, RuntimeError)  # a failed evaluation, for callers
    frame = pd.DataFrame(st.criteria(np.vstack([m.p(), p])))
    assert frame["failure"][0] == "" and frame["failure"][1].startswith("ill-conditioned")
    assert np.isinf(frame["acc_rms"][1]) and np.isfinite(frame["acc_rms"][0])


def test_accepted_designs_agree_with_scipy_over_twenty_decades(evaluator):
    """Random admissible designs (every parameter log-uniform over 1e-8 .. 1e12):
    most are refused; every accepted one matches scipy's Lyapunov solution,
    and every refusal is one of the documented reasons."""
    model, st = evaluator
    rng = np.random.default_rng(11)
    P = 10 ** rng.uniform(-8, 12, (400, 5))
    P = np.vstack([P, 10 ** rng.uniform(1, 5, (100, 5))])  # and a plausible range
    frame = pd.DataFrame(st.criteria(P))
    reasons = ("unstable design", "marginally stable", "ill-conditioned", "the linear solve")
    ok = frame["failure"] == ""
    assert ok.sum() >= 50
    assert all(f.startswith(reasons) for f in frame["failure"][~ok])
    for i in np.flatnonzero(ok):
        assert frame["acc_rms"][i] == pytest.approx(scipy_acc_rms(P[i], st.road), rel=1e-5)
    assert np.isinf(frame.loc[~ok, "acc_rms"]).all()


def test_an_empty_batch_gives_no_rows(evaluator):
    model, st = evaluator
    assert st.criteria(np.zeros((0, 5))) == []


def test_continuous_stability_of_an_oscillator_in_closed_form():
    # x'' + 2 zeta w x' + w^2 x = 0: eigenvalues -zeta w +- i w sqrt(1 - zeta^2)
    w = 2 * math.pi * 10.0
    A = lambda zeta: np.array([[0.0, 1.0], [-w ** 2, -2 * zeta * w]])
    lam = np.array([np.linalg.eigvals(A(z)) for z in (0.3, 0.0, -0.3, 1e-12, 1e-8)])
    max_real, scale, verdict = continuous_stability(lam)
    np.testing.assert_allclose(max_real[[0, 2]], [-0.3 * w, 0.3 * w], rtol=1e-12)
    np.testing.assert_allclose(scale, w, rtol=1e-12)       # |lambda| = w for |zeta| < 1
    # damped, undamped, negatively damped; a real part of 1e-12 w is zero to
    # working precision (below 1e-9 |lambda|), one of 1e-8 w is not
    assert verdict.tolist() == [-1, 0, 1, 0, -1]
    assert continuous_stability(np.array([-1e-10, -2.0]))[2] == 0  # scale 2: -1e-10 > -2e-9
