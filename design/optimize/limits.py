r"""The theoretical limit of active suspension: H2 / LQ optimal full-state feedback.

1. The fully active quarter car
-------------------------------
An ideal actuator force :math:`u` acts between body and wheel (+ up on the
body, - on the wheel); any passive strut in parallel is a state feedback and
is absorbed into the controller. On the random road with :math:`f_0 = 0` the
road velocity :math:`r = \dot x_o` is white with two-sided intensity
:math:`q = \sigma^2 W` (:func:`design.evaluate.closed_form.road_intensity`). In the
relative coordinates :math:`z = (x_u - x_s,\ \dot x_s,\ x_o - x_u,\ \dot x_u)`
(travel, body velocity, tyre deflection, wheel velocity), from Newton's law
with a tyre spring :math:`k_t` and damper :math:`c_t`,

.. math::

    \dot z_1 = z_4 - z_2, \quad
    m_s \dot z_2 = u, \quad
    \dot z_3 = r - z_4, \quad
    m_u \dot z_4 = k_t z_3 + c_t (r - z_4) - u,

i.e. :math:`\dot z = A z + B u + G r`. The criteria are the project's
outputs: body acceleration :math:`\ddot x_s = u / m_s`, dynamic tyre load
:math:`k_t z_3` (the spring part: with :math:`c_t > 0` the damper part is
white and has no finite RMS), working space :math:`z_1`, and the ISO 2631-1
:math:`W_k`-weighted acceleration, the output of the filter
:math:`\dot x_w = A_w x_w + B_w u / m_s`, :math:`a_w = C_w x_w`
(:func:`models.weighting.wk_state_space`) appended to the state.

2. The LQ problem and why it is the limit
-----------------------------------------
For weights :math:`\rho_i \ge 0` on the mean squares of outputs
:math:`y_i = c_i z + d_i u`, minimise
:math:`E[\sum_i \rho_i y_i^2] = E[z^T Q z + 2 z^T S u + u^T R u]`. With a white
disturbance and the full state measured, the optimal causal controller
(dynamic, nonlinear or time varying included) is the static gain
:math:`u = -K z`, :math:`K = R^{-1}(B^T X + S^T)`, where :math:`X` is the
stabilising solution of the Riccati equation
:math:`A^T X + X A - (X B + S) R^{-1} (B^T X + S^T) + Q = 0`, and the optimal
cost is :math:`q\, G^T X G`. Every suspension of the project (passive, twin
network, PI loop, co-design) is a causal linear system driven by the same
road without preview, so none can do better at any weights.

:math:`R > 0` is needed. Unweighted acceleration gives it:
:math:`\ddot x_s = u/m_s` weights the force. The :math:`W_k` filter is
strictly proper, so with only :math:`W_k`-weighted ACC the problem is
singular: force at frequencies where :math:`W_k` is small costs nothing in
:math:`a_w`. We regularise it with a weight :math:`\varepsilon\,\rho_{acc}` on
the unweighted acceleration (``regularisation``). This is not a detail: the
Wk-weighted cost keeps falling as :math:`\varepsilon \to 0` (on the compact car
of :mod:`models.vehicles`, at its passive car's travel, from 0.931 at
:math:`\varepsilon = 10^{-2}` to 0.9155 at :math:`10^{-7}`, while the RMS body
acceleration grows from 1.4 to 127 times the passive car's and the RMS strut
force from 1.1 to 97 kN), so the infimum is reached by no
bounded actuator. The physical limit is therefore stated with a bound on the
RMS unweighted body acceleration, which is the RMS total strut force over
:math:`m_s` (``acc_max``, e.g. the passive car's): :math:`\varepsilon` becomes
one more LQ weight of the search below, and the limit is the best that any
controller within that force level can do.

3. From variances to the project's cost
---------------------------------------
The project's cost :math:`J = \sum_i w_i\, \mathrm{RMS}_i / \mathrm{RMS}_{i,ref}`
(:mod:`design.problem.cost`) is a sum of RMS values, not of mean squares, so no one LQ
problem minimises it. But the set of mean-square vectors that causal
controllers reach is convex (with full information the closed-loop maps are
affine in the Youla parameter and every variance is a convex quadratic of it),
:math:`J` increases in each variance, so its minimum, also under a limit on
the working space, lies on the Pareto boundary of that set, and every point of
that boundary is an LQ optimum for some weights. Hence

.. math::

    J^* = \min_{\rho} J(\text{LQ}(\rho)),

a minimisation over the ratios of the LQ weights
:math:`\rho_{dtl}/\rho_{acc}`, :math:`\rho_{sws}/\rho_{acc}` (two numbers;
:func:`limit`: a log grid, then Nelder-Mead from the best grid points, with an
exact penalty for the working-space limit).

Everything is numpy: the Riccati equation is solved from the stable invariant
subspace of the Hamiltonian matrix and polished by Newton-Kleinman steps
(:func:`care`), the Lyapunov equations by vectorisation (:func:`lyapunov`).
"""

from dataclasses import dataclass, field
import math

import numpy as np

from models.weighting import wk_state_space

from design.evaluate.closed_form import road_intensity

__all__ = ["STATES", "OUTPUTS", "care", "lyapunov", "active_quarter_car", "LQResult", "lq",
           "Limit", "limit", "LADDER", "passive_reference"]

STATES = ("travel", "vs", "tire_deflection", "vu")
"""Relative states of the active quarter car (m, m/s, m, m/s), then the 8 Wk states."""

OUTPUTS = ("acc", "acc_wk", "dtl", "sws", "tire_deflection", "force")
"""Outputs whose RMS :class:`LQResult` reports (m/s^2, m/s^2, N, m, m, N)."""


def lyapunov(A, Q):
    r"""Solve ``A P + P A' + Q = 0`` (numpy; small ``n``).

    With :math:`A = V \Lambda V^{-1}`, :math:`\tilde P = V^{-1} P V^{-H}` solves
    :math:`\tilde P_{ij} = -\tilde Q_{ij} / (\lambda_i + \bar\lambda_j)`; when
    :math:`V` is ill-conditioned (cond > 1e6) the vectorised system
    :math:`(I \otimes A + A \otimes I)\,\mathrm{vec} P = -\mathrm{vec} Q` is solved
    instead.

    Parameters
    ----------
    A, Q : array_like, shape (n, n)

    Returns
    -------
    numpy.ndarray, shape (n, n)
        The solution (symmetrised for a symmetric ``Q``).
    """
    A, Q = np.asarray(A, float), np.asarray(Q, float)
    n = A.shape[0]
    lam, V = np.linalg.eig(A)
    if np.linalg.cond(V) < 1e6:
        Vi = np.linalg.inv(V)
        Qt = Vi @ Q @ Vi.conj().T
        P = np.real(V @ (-Qt / (lam[:, None] + lam.conj()[None, :])) @ V.conj().T)
    else:
        K = np.kron(np.eye(n), A) + np.kron(A, np.eye(n))
        P = np.linalg.solve(K, -Q.reshape(-1, order="F")).reshape(n, n, order="F")
    return (P + P.T) / 2 if np.allclose(Q, Q.T) else P


def care(A, B, Q, R, S=None, polish=3):
    r"""Stabilising solution of the continuous algebraic Riccati equation.

    :math:`A^T X + X A - (X B + S) R^{-1} (B^T X + S^T) + Q = 0`, from the
    eigenvectors of the Hamiltonian matrix of its stable eigenvalues, then
    ``polish`` Newton-Kleinman steps (each a Lyapunov solve).

    Parameters
    ----------
    A : array_like, shape (n, n)
    B : array_like, shape (n, m)
    Q : array_like, shape (n, n)
        Symmetric, positive semidefinite (with ``S``: the joint weight must be).
    R : array_like, shape (m, m)
        Symmetric positive definite.
    S : array_like, shape (n, m), optional
        Cross weight (zero when omitted).
    polish : int
        Newton-Kleinman steps after the eigenvector solution.

    Returns
    -------
    numpy.ndarray, shape (n, n)
        The symmetric stabilising solution ``X``.

    Raises
    ------
    ValueError
        ``R`` not positive definite, or no stabilising solution (the
        Hamiltonian has eigenvalues on the imaginary axis: an unstabilisable
        or undetectable mode, e.g. no weight on the working space).
    """
    A, B = np.asarray(A, float), np.atleast_2d(np.asarray(B, float))
    Q, R = np.asarray(Q, float), np.atleast_2d(np.asarray(R, float))
    n, m = B.shape
    S = np.zeros((n, m)) if S is None else np.asarray(S, float).reshape(n, m)
    if not (np.all(np.isfinite(R)) and np.all(np.linalg.eigvalsh((R + R.T) / 2) > 0)):
        raise ValueError(f"care: R = {R.tolist()} must be positive definite (a weight on the "
                         "force, or on the unweighted acceleration)")
    Ri = np.linalg.inv(R)
    Ab, Qb = A - B @ Ri @ S.T, Q - S @ Ri @ S.T
    H = np.block([[Ab, -B @ Ri @ B.T], [-Qb, -Ab.T]])
    lam, U = np.linalg.eig(H)
    scale = max(1.0, np.abs(lam).max())
    if np.abs(lam.real).min() <= 1e-10 * scale:
        raise ValueError("care: the Hamiltonian has an eigenvalue on the imaginary axis, so no "
                         "stabilising solution exists (an unstabilisable or undetectable "
                         "mode: give the working space a weight > 0)")
    stable = U[:, lam.real < 0]
    X = np.real(stable[n:] @ np.linalg.inv(stable[:n]))
    X = (X + X.T) / 2
    for _ in range(polish):  # Newton-Kleinman: quadratic convergence from a stabilising X
        K = Ri @ (B.T @ X + S.T)
        Acl = A - B @ K
        if np.linalg.eigvals(Acl).real.max() >= 0:
            break
        X = lyapunov(Acl.T, Q - S @ K - K.T @ S.T + K.T @ R @ K)
    return X


def active_quarter_car(vehicle, road):
    r"""The fully active quarter car of section 1, with the :math:`W_k` filter.

    Parameters
    ----------
    vehicle : models.vehicles.Vehicle or str
        The masses and tyre (``ct`` included).
    road : models.road.RandomRoad
        With ``f0 = 0`` (a white road velocity).

    Returns
    -------
    dict
        ``A (12, 12)``, ``B (12, 1)``, ``G (12, 1)``, ``q`` (road-velocity
        intensity, m^2/s) and ``outputs``: ``{name: (c (12,), d)}``, the rows of
        :data:`OUTPUTS`, ``y = c z + d u``. States: :data:`STATES`, then the
        Wk filter's 8.
    """
    from models.vehicles import vehicle as named
    v = named(vehicle)
    q = road_intensity(road)
    ms, mu, kt, ct = v.ms, v.mu, v.kt, v.ct
    Aw, Bw, Cw, _ = wk_state_space()
    A = np.zeros((12, 12))
    A[0, 1], A[0, 3] = -1.0, 1.0
    A[2, 3] = -1.0
    A[3, 2], A[3, 3] = kt / mu, -ct / mu
    A[4:, 4:] = Aw
    B = np.zeros((12, 1))
    B[1, 0], B[3, 0] = 1 / ms, -1 / mu
    B[4:, :] = Bw / ms  # the filter sees the body acceleration u / ms
    G = np.zeros((12, 1))
    G[2, 0], G[3, 0] = 1.0, ct / mu
    e = np.eye(12)
    outputs = {"acc": (np.zeros(12), 1 / ms), "acc_wk": (np.r_[np.zeros(4), Cw[0]], 0.0),
               "dtl": (kt * e[2], 0.0), "sws": (e[0], 0.0), "tire_deflection": (e[2], 0.0),
               "force": (np.zeros(12), 1.0)}
    return {"A": A, "B": B, "G": G, "q": q, "outputs": outputs, "vehicle": v}


@dataclass(frozen=True)
class LQResult:
    """An LQ-optimal active suspension and its stationary criteria.

    Attributes
    ----------
    K : numpy.ndarray, shape (12,)
        The gain, ``u = -K z`` (N per state unit; zero on the Wk states
        unless ``acc_wk`` is weighted).
    X : numpy.ndarray
        The Riccati solution (4 x 4, or 12 x 12 with ``acc_wk`` weighted).
    P : numpy.ndarray, shape (12, 12)
        Stationary closed-loop covariance of the state.
    rms : dict
        ``<output>_rms`` for :data:`OUTPUTS` (and ``sws_rms``), SI units.
    lq_cost : float
        The optimal LQ cost :math:`q G^T X G`.
    weights : dict
        The mean-square weights used.
    """

    K: np.ndarray
    X: np.ndarray
    P: np.ndarray
    rms: dict
    lq_cost: float
    weights: dict = field(default_factory=dict)


def lq(vehicle, road, weights):
    """H2 / LQ optimal full-state feedback for mean-square weights on the outputs.

    Parameters
    ----------
    vehicle : models.vehicles.Vehicle or str
    road : models.road.RandomRoad
        With ``f0 = 0``.
    weights : mapping
        ``{output: weight}`` on the mean squares (SI units) of outputs of
        :data:`OUTPUTS`, each finite and >= 0; ``sws`` must be > 0 and the
        force must be weighted (``acc`` or ``force`` > 0).

    Returns
    -------
    LQResult

    Raises
    ------
    ValueError
        An unknown output, a negative or non-finite weight, or a singular
        problem (no force weight, no working-space weight).
    """
    sys = active_quarter_car(vehicle, road)
    unknown = sorted(set(weights) - set(OUTPUTS))
    if unknown:
        raise ValueError(f"lq: unknown output(s) {', '.join(unknown)}: weight some of "
                         f"{', '.join(OUTPUTS)}")
    for name, w in weights.items():
        if not (isinstance(w, (int, float)) and math.isfinite(w) and w >= 0):
            raise ValueError(f"lq: weight of {name} = {w!r} must be finite and >= 0")
    if not weights.get("sws", 0) > 0:
        raise ValueError("lq: the working space needs a weight > 0 (without it the body's "
                         "drift relative to the wheel is undetectable and costs nothing)")
    if not (weights.get("acc", 0) > 0 or weights.get("force", 0) > 0):
        raise ValueError("lq: the force must be weighted (acc or force > 0): the Wk filter "
                         "is strictly proper and alone leaves the problem singular")
    n = 12 if weights.get("acc_wk", 0) > 0 else 4
    A, B, G, q = sys["A"][:n, :n], sys["B"][:n], sys["G"][:n], sys["q"]
    Q, S, R = np.zeros((n, n)), np.zeros((n, 1)), np.zeros((1, 1))
    for name, w in weights.items():
        c, d = sys["outputs"][name]
        c = c[:n]
        Q += w * np.outer(c, c)
        S[:, 0] += w * c * d
        R[0, 0] += w * d * d
    X = care(A, B, Q, R, S)
    K = np.zeros(12)
    K[:n] = np.linalg.solve(R, B.T @ X + S.T)[0]
    Acl = sys["A"] - sys["B"] @ K[None, :]
    if np.linalg.eigvals(Acl).real.max() >= 0:
        raise ValueError("lq: the Riccati gain does not stabilise the car (ill-posed weights)")
    P = lyapunov(Acl, q * sys["G"] @ sys["G"].T)
    rms = {}
    for name, (c, d) in sys["outputs"].items():
        row = c - d * K
        rms[f"{name}_rms"] = float(math.sqrt(max(row @ P @ row, 0.0)))
    rms["travel_rms"] = rms["sws_rms"]
    return LQResult(K, X, P, rms, float(q * (G.T @ X @ G)[0, 0]), dict(weights))


def passive_reference(vehicle, road):
    """Stationary criteria of the vehicle's reference passive car (the cost's ``reference``).

    Parameters
    ----------
    vehicle : models.vehicles.Vehicle or str
    road : models.road.RandomRoad

    Returns
    -------
    dict
        :meth:`design.evaluate.stationary.Stationary.criteria` of
        ``models.passive()`` at ``vehicle.passive()``.
    """
    from models import passive
    from models.vehicles import vehicle as named
    from design.evaluate.stationary import Stationary
    m = passive()
    return Stationary(m, road).criteria(m.p(named(vehicle).passive()))


@dataclass(frozen=True)
class Limit:
    """The lowest passive-normalised cost any active suspension without preview reaches.

    Attributes
    ----------
    cost : float
        :math:`J^*`, the cost of :attr:`best` (:func:`design.problem.cost.weighted_cost`).
    best : LQResult
        The LQ design that attains it.
    rho : dict
        Its weights on the normalised mean squares ``(y / y_ref)^2``
        (``acc`` or ``acc_wk``, ``dtl``, ``sws``; in the Wk case ``acc`` is the
        regularisation).
    sws_max, acc_max : float or None
        The limits on the RMS travel (m) and on the RMS unweighted body
        acceleration (m/s^2); None: none.
    regularisation : float
        :math:`\\varepsilon` of the Wk case, the weight of the unweighted
        acceleration relative to the Wk one (0 for unweighted ACC; with
        ``acc_max`` the value found by the search).
    evaluations : int
        LQ problems solved.
    """

    cost: float
    best: LQResult
    rho: dict
    sws_max: float
    acc_max: float
    regularisation: float
    evaluations: int


def _nelder_mead(f, x0, step=1.0, iterations=400, tol=1e-10):
    """Minimise ``f`` on R^n from ``x0`` (Nelder-Mead, standard coefficients)."""
    n = len(x0)
    simplex = np.vstack([x0] + [x0 + step * np.eye(n)[i] for i in range(n)])
    values = np.array([f(x) for x in simplex])
    for _ in range(iterations):
        order = np.argsort(values)
        simplex, values = simplex[order], values[order]
        if abs(values[-1] - values[0]) <= tol * (1 + abs(values[0])) and \
                np.abs(simplex[1:] - simplex[0]).max() < 1e-6:
            break
        centre = simplex[:-1].mean(axis=0)
        xr = centre + (centre - simplex[-1])
        fr = f(xr)
        if fr < values[0]:
            xe = centre + 2 * (centre - simplex[-1])
            fe = f(xe)
            simplex[-1], values[-1] = (xe, fe) if fe < fr else (xr, fr)
        elif fr < values[-2]:
            simplex[-1], values[-1] = xr, fr
        else:
            xc = centre + 0.5 * (simplex[-1] - centre)
            fc = f(xc)
            if fc < values[-1]:
                simplex[-1], values[-1] = xc, fc
            else:  # shrink towards the best
                simplex[1:] = simplex[0] + 0.5 * (simplex[1:] - simplex[0])
                values[1:] = [f(x) for x in simplex[1:]]
    best = int(np.argmin(values))
    return simplex[best], values[best]


LADDER = (1.0, 1e-1, 1e-2, 1e-3, 1e-4, 1e-5)
"""Regularisations tried by :func:`limit` in the Wk case with ``acc_max``."""


def _positive(name, value, unit):
    if value is not None and not (isinstance(value, (int, float)) and math.isfinite(value)
                                  and value > 0):
        raise ValueError(f"limit: {name} = {value!r} must be finite and > 0{unit}")


def limit(vehicle, road, weights, reference=None, sws_max=None, acc_max=None,
          regularisation=1e-4, grid=13, span=6.0, solver=None):
    r"""The minimum of the passive-normalised cost over every causal active suspension.

    Minimises :math:`J(\text{LQ}(\rho))` over the LQ weight ratios (section 3):
    a grid of :math:`\log_{10}(\rho_{dtl}/\rho_{acc})` and
    :math:`\log_{10}(\rho_{sws}/\rho_{acc})` in ``[-span, span]`` (``grid``
    points each), then Nelder-Mead from the three best grid points, within two
    decades beyond the grid. Limits
    enter as exact penalties :math:`100 \sum w \max(0, y/y_{max} - 1)`.

    With Wk-weighted ACC and ``acc_max`` the search is repeated for every
    regularisation of :data:`LADDER` (on a grid of at most 7 x 7), and the best
    point is polished with :math:`\log_{10}\varepsilon` as a third variable: the minimum over the
    controllers whose RMS unweighted body acceleration (= RMS total strut
    force / ms) is at most ``acc_max`` (to the resolution of the ladder: the
    result is an attained controller, so the true limit is at most
    this). Without ``acc_max`` it is fixed at
    ``regularisation``; the Wk cost then keeps falling as
    :math:`\varepsilon \to 0`, with ever larger forces above the Wk band (the
    infimum is not attained by any bounded actuator), so the value is a
    limit only for that force weight.

    Parameters
    ----------
    vehicle : models.vehicles.Vehicle or str
    road : models.road.RandomRoad
        With ``f0 = 0``.
    weights : design.problem.cost.Weights
        The cost's weights and ACC measure (the paper's: :data:`design.paper.WEIGHTS`).
    reference : mapping, optional
        The reference criteria (``acc_rms``, ``acc_wk_rms``, ``dtl_rms``,
        ``sws_rms``); default :func:`passive_reference`.
    sws_max : float, optional
        Largest RMS working space, m.
    acc_max : float, optional
        Largest RMS unweighted body acceleration, m/s^2.
    regularisation : float
        :math:`\varepsilon > 0` of the Wk case without ``acc_max``.
    grid : int
        Points per axis of the start grid (>= 3).
    span : float
        Half-width of the grid, decades (> 0).
    solver : callable, optional
        ``solver(vehicle, road, rho) -> LQResult``, the LQ problem the search
        solves (default :func:`lq`; the preview LQ of :mod:`design.optimize.preview`).

    Returns
    -------
    Limit

    Raises
    ------
    ValueError
        A bad argument, or no LQ design meets the limits.
    """
    from design.problem.cost import Weights, weighted_cost
    w = weights
    if not isinstance(w, Weights):
        raise ValueError(f"limit: weights = {w!r} must be a design.problem.cost.Weights")
    _positive("sws_max", sws_max, " (an RMS travel, m)")
    _positive("acc_max", acc_max, " (an RMS acceleration, m/s^2)")
    _positive("regularisation", regularisation, "")
    if regularisation is None:
        raise ValueError("limit: regularisation = None must be finite and > 0")
    if not (isinstance(grid, int) and grid >= 3):
        raise ValueError(f"limit: grid = {grid!r} must be an integer >= 3")
    if not (math.isfinite(span) and span > 0):
        raise ValueError(f"limit: span = {span!r} must be finite and > 0, decades")
    ref = passive_reference(vehicle, road) if reference is None else reference
    ka, kd, ks = w.keys
    acc = ka[:-4]  # "acc" or "acc_wk"
    wk = acc == "acc_wk"
    free_eps = wk and acc_max is not None
    total = w.acc + w.dtl + w.sws
    count = [0]

    def design(theta, eps):
        rho = {acc: 1.0 / ref[ka] ** 2, "dtl": 10 ** theta[0] / ref[kd] ** 2,
               "sws": 10 ** theta[1] / ref[ks] ** 2}
        if wk:
            rho["acc"] = eps / ref[ka] ** 2
        count[0] += 1
        return (solver or lq)(vehicle, road, rho), rho

    def penalised(theta, eps):
        if np.abs(theta).max() > span + 2 or not 1e-9 <= eps <= 1e2:
            return math.inf  # the weights stay within the grid's decades (plus two)
        try:
            res, _ = design(theta, eps)
        except (ValueError, np.linalg.LinAlgError):
            return math.inf
        j = float(weighted_cost(res.rms, ref, w))
        for key, top in (("sws_rms", sws_max), ("acc_rms", acc_max)):
            if top is not None:
                j += 100 * total * max(0.0, res.rms[key] / top - 1)
        return j

    best_x, best_f, best_eps = None, math.inf, None
    n = min(grid, 7) if free_eps else grid  # the ladder repeats the search: a coarser grid
    axis = np.linspace(-span, span, n)
    starts = [np.array([a, b]) for a in axis for b in axis]
    for e in (LADDER if free_eps else (regularisation,)):
        f = lambda t: penalised(t, e)
        values = np.array([f(t) for t in starts])
        if not np.isfinite(values).any():
            continue
        for i in np.argsort(values)[:2 if free_eps else 3]:
            x, fx = _nelder_mead(f, starts[i], step=(axis[1] - axis[0]) / 2)
            if fx < best_f:
                best_x, best_f, best_eps = x, fx, e
    if best_x is None:
        raise ValueError("limit: no LQ design could be computed on the grid")
    if free_eps:  # polish the best ladder point with log10(eps) as a third variable
        f3 = lambda t: penalised(t[:2], 10 ** t[2])
        x, fx = _nelder_mead(f3, np.r_[best_x, math.log10(best_eps)], step=0.5)
        if fx < best_f:
            best_x, best_f, best_eps = x[:2], fx, 10 ** x[2]
    res, rho = design(best_x, best_eps)
    for key, top, name, unit in (("sws_rms", sws_max, "sws_max", "m"),
                                 ("acc_rms", acc_max, "acc_max", "m/s^2")):
        if top is not None and res.rms[key] > top * (1 + 1e-6):
            raise ValueError(f"limit: no LQ design meets {name} = {top:g} {unit} (best "
                             f"{res.rms[key]:.4g} {unit}): raise the limit")
    cost = float(weighted_cost(res.rms, ref, w))
    eps = rho["acc"] * ref[ka] ** 2 if wk else 0.0
    return Limit(cost, res, rho, sws_max, acc_max, float(eps), count[0])
