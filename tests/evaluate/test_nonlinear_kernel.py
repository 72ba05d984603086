"""The generated-C fast path of nonlinear models (design.evaluate.nonlinear_kernel).

References: CasADi's own evaluation of the symbolic shooting chain (its
virtual machine, no C compiler involved) on every nonlinear model, with and
without the Wk filter; the strut written again in numpy
(models.hydropneumatic_numpy, independent of the CasADi graph); and the
evaluator on a machine without a compiler (PATH without one).
"""

import casadi as ca
import numpy as np
import pytest

from _study import load_study

from design.evaluate import nonlinear_kernel
from design.evaluate.linear_kernel import NotSupported
from design.evaluate.shooting import MultipleShooting
from models import MODELS, active_pi, hydropneumatic
from models.hydropneumatic import HydropneumaticParameters
from models.hydropneumatic_numpy import CRITERIA, rk4_criteria
from models.road import RandomRoad

DT, N = 1e-3, 1000
TOL = 1e-12
NONLINEAR = {"hydropneumatic": hydropneumatic,
             "active_pi_saturated": lambda: active_pi(saturated=True)}
"""Every nonlinear model: the strut and the PI loop with a force limit."""


@pytest.fixture(scope="module")
def road():
    """1 s of a class-F road: the strut meets its end stops and the tire lifts off."""
    return RandomRoad("F", 20.0).profile(DT, N * DT, np.random.default_rng(3))


def base(model):
    """The default design; a force-limited loop limited to 300 N (it saturates)."""
    return model.p(fmax=300.0) if "fmax" in model.parameters else model.p()


def designs(model, k, seed=0):
    """``k`` designs around :func:`base` (valves and stiffnesses scaled)."""
    P = np.tile(base(model), (k, 1))
    idx = [model.parameters.index(v) for v in ("c1", "k1", "c2", "k2")]
    P[:, idx] *= np.random.default_rng(seed).uniform(0.6, 1.6, (k, 4))
    return P


def assert_close(fast, ref, tol=TOL):
    """Every criterion to ``tol`` relative; a mean (near zero for a centred output)
    relative to its output's RMS, as the benchmarks compare them."""
    assert fast.keys() == ref.keys()
    for k, v in ref.items():
        scale = abs(ref[k[:-5] + "_rms"]) if k.endswith("_mean") and k[:-5] + "_rms" in ref \
            else abs(v)
        assert fast[k] == v or abs(fast[k] - v) <= tol * scale, (k, fast[k], v)


@pytest.fixture(scope="module", params=[(name, wk) for name in NONLINEAR for wk in (False, True)],
                ids=lambda c: f"{c[0]}-{'wk' if c[1] else 'nowk'}")
def pair(request):
    """The fast evaluator and the symbolic one (CasADi's virtual machine)."""
    name, wk = request.param
    model = NONLINEAR[name]()
    fast = MultipleShooting(model, N, DT, weighting=wk)
    slow = MultipleShooting(model, N, DT, weighting=wk, fast=False, jit=False)
    assert fast.fast and not slow.fast
    return model, fast, slow


def test_every_nonlinear_model_is_covered():
    assert {name for name, make in MODELS.items() if not make().is_linear} <= set(NONLINEAR)
    assert not any(make().is_linear for make in NONLINEAR.values())


def test_single_design_agrees_with_the_symbolic_path(pair, road):
    model, fast, slow = pair
    p = base(model)
    ref = slow.criteria(road, p[None, :])[0]
    if "stop_contact" in model.outputs:     # the strut meets its stops, the tire lifts off
        assert ref["stop_contact_mean"] > 0.05 and ref["lift_off_fraction"] > 0.05
    if "fmax" in model.parameters:                            # the force at its limit
        assert ref["fa_peak"] == pytest.approx(p[model.parameters.index("fmax")], rel=1e-12)
    assert_close(fast.criteria(road, p[None, :])[0], ref)


def test_history_agrees_with_the_symbolic_path(pair, road):
    model, fast, slow = pair
    p = designs(model, 1, seed=4)[0]
    a, b = fast.run(road, p), slow.run(road, p)
    assert_close(a.criteria, b.criteria)
    assert list(a.history.columns) == list(b.history.columns)
    scale = b.history.abs().max()
    err = (a.history - b.history).abs().max()
    assert (err <= TOL * scale.where(scale > 0, 1.0)).all(), err[err > TOL * scale].to_dict()


def test_batch_agrees_with_the_symbolic_path(pair, road):
    """11 designs: one full group of lanes and a padded one, over two threads."""
    model, fast, slow = pair
    P = designs(model, 11)
    for a, b in zip(fast.criteria(road, P, threads=2), slow.criteria(road, P)):
        assert_close(a, b)


def test_requested_criteria_only(pair, road):
    model, fast, slow = pair
    P = designs(model, 9, seed=1)
    wk = "acc_wk_rms" if "acc_wk" in fast.model.outputs else "acc_rms"
    extra = "stop_contact_mean" if "stop_contact" in model.outputs else "fa_peak"
    need = (wk, "dtl_rms", "travel_peak", "lift_off_fraction", extra, "unstable")
    got = fast.criteria(road, P, needed=need)
    for a, b in zip(got, slow.criteria(road, P)):
        assert list(a) == list(need) and a["unstable"] == 0.0
        assert_close({k: a[k] for k in need[:-1]}, {k: b[k] for k in need[:-1]})


def test_a_design_alone_and_in_a_batch(road):
    model = hydropneumatic()
    ev = MultipleShooting(model, N, DT, weighting=False)
    P = designs(model, 17, seed=2)
    batch = ev.criteria(road, P, threads=2)
    for i in (0, 8, 16):
        assert_close(ev.criteria(road, P[i:i + 1])[0], batch[i])


def test_against_the_numpy_strut(road):
    """The strut written again in numpy (pow for the gas law, not the model's
    log/expm1): the same RK4, so the same criteria to rounding."""
    model = hydropneumatic()
    ev = MultipleShooting(model, N, DT, weighting=False)
    P = designs(model, 3, seed=5)
    got = ev.criteria(road, P)
    for p, crit in zip(P, got):
        ref, _ = rk4_criteria(HydropneumaticParameters(**dict(zip(model.parameters, p))),
                              road, DT)
        for k in CRITERIA:
            assert abs(crit[k] - ref[k]) <= 1e-10 * max(abs(ref[k]), 1e-300), (k, crit[k], ref[k])


def test_diverging_design_is_not_finite_in_both_paths(road):
    """A stiff gas spring (a small gas volume) on a road far too rough for it:
    the volume is used up, log of a negative ratio, NaN from then on, in both
    paths alike (the peaks keep what came before; as the volume nears zero the
    pressure grows without bound and amplifies rounding, hence 1e-6). Eight times the
    road uses the volume up at its first approach (ten times grazes it first and
    survives, the rounding amplified to 3e-3 there)."""
    model = hydropneumatic()
    fast = MultipleShooting(model, N, DT, weighting=False)
    slow = MultipleShooting(model, N, DT, weighting=False, fast=False, jit=False)
    P = np.vstack([model.p(), model.p()])
    P[0, model.parameters.index("k2")] = P[1, model.parameters.index("k1")] = 3e6
    for a, b in zip(fast.criteria(8 * road, P), slow.criteria(8 * road, P)):
        assert not np.isfinite(b["acc_rms"])
        assert [k for k in b if np.isnan(b[k])] == [k for k in a if np.isnan(a[k])]
        assert_close({k: v for k, v in a.items() if not np.isnan(v)},
                     {k: v for k, v in b.items() if not np.isnan(v)}, tol=1e-6)


def test_without_a_compiler_the_symbolic_path_gives_the_same_numbers(road, tmp_path,
                                                                      monkeypatch):
    model = hydropneumatic()
    P = designs(model, 3, seed=7)
    with_cc = MultipleShooting(model, N, DT).criteria(road, P)
    monkeypatch.setenv("PATH", str(tmp_path))      # no compiler on this machine
    ev = MultipleShooting(model, N, DT)
    assert not ev.fast
    for a, b in zip(with_cc, ev.criteria(road, P)):
        assert_close(a, b)


def test_fast_false_and_environment_switch(monkeypatch):
    model = hydropneumatic()
    assert not MultipleShooting(model, N, DT, fast=False).fast
    assert not MultipleShooting(model, N, DT, integrator="cvodes").fast
    monkeypatch.setenv("SUSPENSION_FAST", "0")
    assert not MultipleShooting(model, N, DT).fast


def test_an_operation_without_emitter_is_refused():
    x = ca.SX.sym("x")
    f = ca.Function("f", [x], [ca.erf(x)])
    with pytest.raises(NotSupported, match="no C emitter"):
        nonlinear_kernel._Program(f)


def test_the_benchmark_c_loop_is_the_numpy_strut(road):
    """The benchmark's plain C peer (studies/limit_nonlinear.c), one design and
    40 in lockstep, computes the numpy strut's criteria (so its speed is that
    of the same work)."""
    bench = load_study("benchmark_nonlinear")
    model = hydropneumatic()
    limit = bench.Limit()
    P = designs(model, limit.D, seed=8)
    for rows, check in ((P[:1], [0]), (P, [0, 13, 26, 39])):
        run, criteria = limit.call(model, road, DT, rows)
        got = criteria(run())
        for p, crit in ((rows[i], got[i]) for i in check):
            ref, _ = rk4_criteria(HydropneumaticParameters(**dict(zip(model.parameters, p))),
                                  road, DT)
            for k in bench.LIMIT_CRITERIA:
                assert abs(crit[k] - ref[k]) <= 1e-10 * max(abs(ref[k]), 1e-300), (k, crit[k])


@pytest.mark.parametrize("integrator,M", [("euler", 4), ("rk4", 3)])
def test_other_schemes_and_substeps(integrator, M, road):
    """The kernel's sample is the symbolic path's: the same scheme, the same substeps."""
    model = hydropneumatic()
    p = designs(model, 1, seed=9)
    fast = MultipleShooting(model, N, DT, M=M, integrator=integrator, weighting=False)
    slow = MultipleShooting(model, N, DT, M=M, integrator=integrator, weighting=False,
                            fast=False, jit=False)
    assert fast.fast
    assert_close(fast.criteria(road, p)[0], slow.criteria(road, p)[0])


def test_negative_constants_and_every_emitted_operation():
    """A small graph with negative constants, fmin/fmax, comparisons, if_else and
    the math functions: the kernel's one-design loop against CasADi's virtual
    machine, sample by sample (Euler, one step: x+ = x + dt f)."""
    from design.evaluate.nonlinear_kernel import NonlinearKernel
    from models.model import Model

    x, u, p = ca.SX.sym("x", 2), ca.SX.sym("u", 1), ca.SX.sym("p", 1)
    a = -0.5 * x[0] - (-2.0) * ca.fmax(x[1], -0.25) + ca.fmin(u[0], -0.125)
    b = ca.if_else(x[0] <= -0.1, ca.sin(x[0]) * ca.exp(-x[1]), ca.log1p(x[1] ** 2)) \
        + ca.sqrt(1 + x[0] ** 2) * ca.atan(x[1]) - ca.tanh(p[0] * x[0]) - ca.expm1(-u[0] ** 2)
    y = ca.vertcat(a * b, ca.fabs(x[1]) - ca.log(2 + x[0] ** 2) + ca.cosh(x[1] / 3))
    f = ca.Function("toy", [x, u, p], [ca.vertcat(a, b), y], ["x", "u", "p"], ["xdot", "y"])
    toy = Model("toy", f, ("x0", "x1"), ("xo",), ("y0", "y1"), ("gain",), None, None)
    kern = NonlinearKernel(toy, 0.01, "euler", 1, 5, [(0, "sq"), (1, "sum"), (1, "max")],
                           history=True)
    n = 50
    us = np.ascontiguousarray(np.sin(np.arange(n) / 3.0)[:, None])
    w = np.ones(n)
    ud = np.ascontiguousarray(np.vstack([us.T, np.diff(us.T, axis=1, append=us[-1:].T)]))  # u, du
    _, acc, Y = kern.run1(ud, w, np.array([1.5]), history=True)
    xs, rows = np.zeros(2), []
    for k in range(n):
        xdot, yk = (np.array(v).ravel() for v in f(xs, us[k], 1.5))
        rows.append(yk)
        xs = xs + 0.01 * xdot
    rows = np.array(rows)
    np.testing.assert_allclose(Y, rows, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(acc, [np.sum(rows[:, 0] ** 2), rows[:, 1].sum(),
                                     np.abs(rows[:, 1]).max()], rtol=1e-13)


def test_without_the_vector_library_a_batch_gives_one_designs_bits(road, monkeypatch):
    """Without libmvec the batch calls the scalar log/expm1 of the one-design
    loop: the same operations, so the same floats, alone and in a batch."""
    monkeypatch.setattr(nonlinear_kernel, "_vector_math", lambda: False)
    model = hydropneumatic()
    ev = MultipleShooting(model, N, DT, weighting=False)
    need = ("acc_rms", "travel_peak", "dtl_mean", "f_stop_rms")   # a request of its own
    P = designs(model, 11, seed=10)
    batch = ev.criteria(road, P, threads=2, needed=need)
    assert [ev.criteria(road, P[i:i + 1], needed=need)[0] for i in range(11)] == batch
