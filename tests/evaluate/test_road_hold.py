"""The road between its samples (its hold, :mod:`models.road`): time-domain mean squares
against the stationary ones on every vehicle.

References, none of them the package's: the exact one-sample maps of the input held
and linear between its samples (``scipy.linalg.expm`` of the augmented system,
:func:`reference.foh_maps`), their stationary grid covariances
(``scipy.linalg.solve_discrete_lyapunov``) against the continuous one
(``solve_continuous_lyapunov``), and the closed forms of the two biases derived in
:mod:`models.road`. The Monte Carlo test pairs every simulation with the exact sample,
on the same road samples, of the continuous car on the continuous road (the bridges
between the samples drawn from their exact conditional distribution, Van Loan's
``expm``): a control variate of known mean (the stationary value), so that 200 s per
vehicle resolve a 0.5 % bias where a plain average would need hours of road.
"""
import numpy as np
import pytest
from scipy import linalg, signal

from design.evaluate.delay import simulate_delayed
from design.evaluate.shooting import MultipleShooting
from design.evaluate.start import StationaryStart, road_offset, start_normals
from design.evaluate.stationary import Stationary
from models import ActiveParameters, passive, twin
from models.actuator import actuated_pi
from models.road import RandomRoad, RoadProfile, StepRoad
from models.vehicles import VEHICLES
from models.weighting import with_wk

from reference import foh_maps

ROAD = RandomRoad()                      # class D, 20 m/s, f0 = 0: the default road
DT = 1e-3                                # the default step
SEEDS, HORIZON = 20, 10.0                # 200 s of road per vehicle and model
RESOLVE = 0.005                          # the bias the Monte Carlo test must resolve
MODELS = {"passive": passive, "twin": twin}


def car(vehicle, kind, weighting=True):
    """``(base model, simulated model, p, A, B, C, D, rows)`` of a car on a vehicle: the
    model with the Wk filter (``weighting``), its matrices, and the rows of the outputs
    that are stationary for f0 = 0 (``C T + D = 0``)."""
    base = MODELS[kind]()
    m = with_wk(base) if weighting else base
    p = base.p(getattr(VEHICLES[vehicle], kind)())
    A, B, C, D = m.linearize(p)
    T = np.linalg.solve(A, -B)
    rows = [j for j in range(m.ny)
            if abs((C[j] @ T + D[j]).item()) < 1e-9 * max(1.0, abs(D[j]).max())]
    return base, m, p, A, B, C, D, rows


def continuous(A, B, road):
    """``(T, P)``: ``A T + B = 0`` and the stationary covariance of ``e = x - T q`` (f0 = 0)."""
    T = np.linalg.solve(A, -B)
    return T, linalg.solve_continuous_lyapunov(A, -road.sigma ** 2 * road.intensity * T @ T.T)


# ========================================================= the exact grid statistics

@pytest.mark.parametrize("kind", MODELS)
@pytest.mark.parametrize("vehicle", VEHICLES)
def test_grid_statistics_of_the_linear_and_the_held_road(vehicle, kind):
    """The stationary grid covariance of ``e = x - T q`` of each exact chain against the
    continuous one, and the closed forms of :mod:`models.road`:

    * held: ``e+ = Phi e - T dq``, bias ``(dt / 2) s2W D^2`` (``O(dt)``: +2.4-3.0 % in
      the DTL mean square on the realistic cars at 1 ms, 0.36 % on Table 3);
    * linear: ``e+ = Phi e + (G1 - T) dq``, covariance ``P - (dt^2 / 12) s2W Wc``
      (``O(dt^2)``, below 1e-3 for every output at 1 ms; 16 times less at 0.25 ms),
      so the start drawn from ``P`` is the chain's own distribution to that order.
    """
    _, m, p, A, B, C, D, rows = car(vehicle, kind)
    s2W = ROAD.sigma ** 2 * ROAD.intensity
    T, P = continuous(A, B, ROAD)
    Wc = linalg.solve_continuous_lyapunov(A, -B @ B.T)
    S = np.einsum("ij,jk,ik->i", C, P, C)[rows]
    bias = {}
    for dt in (1e-3, 2.5e-4):
        Phi, B0, B1 = foh_maps(A, B, dt)
        P_zero = linalg.solve_discrete_lyapunov(Phi, s2W * dt * T @ T.T)
        P_lin = linalg.solve_discrete_lyapunov(Phi, s2W * dt * (B1 - T) @ (B1 - T).T)
        zero = np.einsum("ij,jk,ik->i", C, P_zero, C)[rows] / S - 1
        lin = np.einsum("ij,jk,ik->i", C, P_lin, C)[rows] / S - 1
        np.testing.assert_allclose(zero, dt / 2 * s2W * D[rows, 0] ** 2 / S, rtol=0.03,
                                   atol=1e-6)
        closed = -dt ** 2 / 12 * s2W * np.einsum("ij,jk,ik->i", C, Wc, C)[rows] / S
        np.testing.assert_allclose(lin, closed, rtol=0.03)
        Pb = P - P_lin
        assert np.linalg.norm(Pb - dt ** 2 / 12 * s2W * Wc) < 0.03 * np.linalg.norm(Pb)
        bias[dt] = zero, lin
    assert np.abs(bias[1e-3][1]).max() < 1e-3                      # linear: unbiased to 0.1 %
    np.testing.assert_allclose(bias[1e-3][1] / bias[2.5e-4][1], 16, rtol=0.05)   # O(dt^2)
    dtl = m.outputs.index("dtl")
    assert bias[1e-3][0][rows.index(dtl)] > (0.003 if vehicle == "table3" else 0.02)  # held


@pytest.mark.parametrize("vehicle", ["table3", "compact"])
def test_the_evaluators_map_is_the_exact_first_order_hold(vehicle):
    """The rk4 one-sample map ``(Phi, Gamma, Gamma1)`` of the evaluator (of ``x``, of
    ``u_k`` and of its change over the sample) against ``expm`` of the augmented system:
    the difference is RK4's leading truncation term, ``(hA)^5 / 5!``, ``h^5 A^4 B / 5!``
    and ``h^4 A^3 B / 5!`` (the exact ramp response is ``sum h^(k+1) A^k B / (k+2)!``,
    RK4 keeps k <= 2), to 5 %; below 1e-5 of the map on a realistic tyre."""
    base, m, p, A, B, *_ = car(vehicle, "twin", weighting=False)
    Phi, B0, B1 = foh_maps(A, B, DT)
    ev = MultipleShooting(base, 1, DT, weighting=False)
    got = [np.array(v) for v in ev.one_sample_map(p)]
    hA = DT * A
    lead = [np.linalg.matrix_power(hA, 5) / 120,
            DT * np.linalg.matrix_power(hA, 4) @ B / 120,
            DT * np.linalg.matrix_power(hA, 3) @ B / 120]
    for g, ref, err in zip(got, (Phi, B0 + B1, B1), lead):
        assert np.linalg.norm(ref - g - err) < 0.05 * np.linalg.norm(err)
        assert np.linalg.norm(err) < 1e-5 * np.linalg.norm(ref)   # (h lambda)^3 / 60 at most


@pytest.mark.parametrize("road", [RandomRoad().sample(5e-4, 0.5, 2),
                                  StepRoad(0.01, 0.1).sample(5e-4, 0.5)],
                         ids=["random-linear", "step-held"])
def test_the_exact_delay_loop_takes_the_road_as_the_evaluators_do(road):
    """The PI loop with the exact 5 ms delay (its own RK4, ``simulate_delayed``) and the
    evaluator on its 8th-order Pade model agree to 1e-6 on a road taken with the same
    hold (measured 3e-8 and 2e-7), and differ by 1e-2 with the other one: the hold is the
    profile's in both."""
    dt, delay = road.dt, 0.005
    m = actuated_pi("integral", bandwidth=20.0, delay=delay, pade_order=8)
    p = m.p(ActiveParameters(kp=0.0, ki=1500.0))
    h = MultipleShooting(m, road.samples, dt, M=2, weighting=False).run(road, p).history
    other = RoadProfile(road.values, dt, "zero")
    for profile, agree in ((road, True),) + (((other, False),) if road.hold == "linear"
                                             else ()):
        d = simulate_delayed(p, profile, dt, delay, bandwidth=20.0)
        for out in ("acc", "fa"):
            err = np.abs(h[out].to_numpy() - d[out][:-1]).max() / np.abs(d[out]).max()
            assert (err < 1e-6) if agree else (err > 1e-3), (profile.hold, out, err)


# ============================================================ Monte Carlo, every vehicle

def exact_chain(A, B, C, D, road, dt):
    """The continuous car on the continuous road, sampled exactly on the grid, given the
    road samples: ``simulate(x0, q, rng) -> y (n, outputs)``.

    The state ``z = (e, q)``, ``z' = Az z + G w``; one sample ``z+ = Phi z + nu`` with
    ``nu ~ N(0, Q)`` (Van Loan). The road's part of ``nu`` is the road's own increment
    ``q_{k+1} - phi q_k``; the car's part is drawn from its conditional distribution given
    it (the response to the Brownian bridge between the samples, independent normals).
    The recursion runs mode by mode (``scipy.signal.lfilter``)."""
    n = A.shape[0]
    T = np.linalg.solve(A, -B)
    a, sigma, W = road.a, road.sigma, road.intensity
    Az = np.block([[A, a * T], [np.zeros((1, n)), -a * np.ones((1, 1))]])
    G = np.vstack([-T * sigma, [[sigma]]])
    N = n + 1
    V = linalg.expm(np.block([[-Az, W * G @ G.T], [np.zeros((N, N)), Az.T]]) * dt)
    Phi = V[N:, N:].T
    Q = Phi @ V[:N, N:]
    Q = 0.5 * (Q + Q.T)
    g = Q[:n, n] / Q[n, n]                                   # E[nu_e | nu_q] = g nu_q
    lam, U = np.linalg.eigh(Q[:n, :n] - np.outer(Q[:n, n], Q[:n, n]) / Q[n, n])
    R = U * np.sqrt(np.clip(lam, 0, None))                    # its square root
    mu, Vm = np.linalg.eig(Phi[:n, :n])                     # the modes: e = Re(Vm z)
    Vi = np.linalg.inv(Vm)
    a_q, a_nu, Rm = Vi @ Phi[:n, n], Vi @ g, Vi @ R
    Ce, Cq = C @ Vm, (C @ T + D)[:, 0]                        # y = C e + (C T + D) q

    def simulate(x0, q, rng, rows):
        """``y[:, rows]`` at the samples ``0 .. n - 1`` of the road ``q`` (n + 1), from
        ``x0``; the bridges' normals from ``rng``."""
        steps = q.size - 1
        xi = rng.standard_normal((steps, n))
        # the drive of each mode, z_{k+1} = mu z_k + c_k (einsum: no threaded BLAS for
        # these thin products, which a loaded machine makes slow)
        c = (np.outer(q[:-1], a_q) + np.outer(q[1:] - Phi[n, n] * q[:-1], a_nu)
             + np.einsum("kj,ij->ki", xi, Rm))
        z, z0 = np.empty((steps, n), complex), Vi @ (x0 - T[:, 0] * q[0])
        z[0] = z0
        for i in range(n):        # lfilter: out[k] = z_{k+1}, from z_0 (zi = mu z_0)
            z[1:, i] = signal.lfilter([1], [1, -mu[i]], c[:-1, i], zi=[mu[i] * z0[i]])[0]
        return (np.einsum("ki,ji->kj", z, Ce[rows]).real
                + np.outer(q[:steps], Cq[rows]))
    return simulate


def bias_estimates(vehicle, kind, hold, road=ROAD, seeds=SEEDS, horizon=HORIZON):
    """Per stationary output: the relative bias of the evaluator's time-domain mean
    square (fast path, the stationary start) against the stationary one, estimated with
    the exact chain as control variate, and its standard error: ``(names, b, se)``."""
    base, m, p, A, B, C, D, rows = car(vehicle, kind)
    if road.a > 0:
        rows = list(range(m.ny))                              # every output is stationary
    n = round(horizon / DT)
    ev = MultipleShooting(base, n, DT)
    assert ev.fast
    start = StationaryStart(ev.model, road)
    chain = exact_chain(A, B, C, D, road, DT)
    st = Stationary(ev.base, road).criteria(p[None, :])[0]
    S = np.array([st[f"{m.outputs[j]}_rms"] ** 2 for j in rows])
    d = []
    for seed in range(seeds):
        xi = start_normals(seed, 1 + ev.model.nx)
        x0 = start.sample(p, xi)
        sample = road.sample(DT, horizon, seed)
        q = sample.values + road_offset(road, xi[0], sample.time)
        crit = ev.criteria(RoadProfile(q, DT, hold), p[None, :], X0=x0[None, :])[0]
        y = chain(x0, q, np.random.default_rng([seed, 8608]), rows)
        ms_ev = np.array([crit[f"{m.outputs[j]}_rms"] ** 2 for j in rows])
        ms_exact = np.mean(y ** 2, axis=0)
        d.append((ms_ev - ms_exact) / S)
    d = np.array(d)
    return [m.outputs[j] for j in rows], d.mean(axis=0), d.std(axis=0, ddof=1) / np.sqrt(seeds)


@pytest.mark.parametrize("vehicle, kind", [(v, "passive") for v in VEHICLES]
                         + [("table3", "twin"), ("compact", "twin")])
def test_time_domain_mean_squares_are_the_stationary_ones(vehicle, kind):
    """At the default 1 ms, from the stationary start, on the random road (linear between
    its samples): the mean square of every stationary output (acc, travel, tire
    deflection, dtl, wheel acc, acc_wk) within 4 standard errors of the stationary
    value, the standard errors small enough to resolve a 0.5 % bias at 4 sigma (their
    O(dt^2) bias, at most 0.06 %, is below one standard error)."""
    names, b, se = bias_estimates(vehicle, kind, "linear")
    assert set(names) >= {"acc", "acc_wk", "travel", "tire_deflection", "dtl", "wheel_acc"}
    assert np.all(se < RESOLVE / 4), dict(zip(names, se))
    assert np.all(np.abs(b) < 4 * se), dict(zip(names, zip(b, se)))


@pytest.mark.parametrize("vehicle", ["table3", "compact"])
def test_the_held_road_is_biased_and_detected(vehicle):
    """The same test on the random road held over each sample (the zero-order hold the
    evaluators used before) fails: the outputs with a direct road term read high by
    ``(dt / 2) s2W D^2`` (+3.0 % DTL on the compact car, +0.36 % on Table 3), detected
    at more than 4 standard errors and matching the closed form; the others stay
    unbiased."""
    names, b, se = bias_estimates(vehicle, "passive", "zero")
    _, m, p, A, B, C, D, rows = car(vehicle, "passive")
    s2W = ROAD.sigma ** 2 * ROAD.intensity
    T, P = continuous(A, B, ROAD)
    S = np.einsum("ij,jk,ik->i", C, P, C)[rows]
    closed = DT / 2 * s2W * D[rows, 0] ** 2 / S
    for name, bj, sj, cj in zip(names, b, se, closed):
        if name in ("tire_deflection", "dtl", "wheel_acc"):
            assert bj > 4 * sj and abs(bj - cj) < 4 * sj + 0.05 * cj, (name, bj, sj, cj)
        else:
            assert cj == 0 and abs(bj) < 4 * sj, (name, bj, sj)


def test_a_road_with_a_corner_frequency():
    """f0 = 0.5 Hz (every output stationary, the absolute displacements too; the road
    starts stationary): within 4 standard errors as well."""
    road = RandomRoad(f0=0.5)
    names, b, se = bias_estimates("compact", "twin", "linear", road=road)
    assert {"xs", "xu"} <= set(names)
    assert np.all(se < RESOLVE / 4) and np.all(np.abs(b) < 4 * se), dict(zip(names, zip(b, se)))
