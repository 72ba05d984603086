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

3. Why the LQ family holds the limit, and a certificate
--------------------------------------------------------
The project's cost :math:`J = \sum_i w_i\, \mathrm{RMS}_i / \mathrm{RMS}_{i,ref}`
(:mod:`design.problem.cost`) is a sum of RMS values, not of mean squares, so no one LQ
problem minimises it. With full information every causal closed loop is
affine in a stable Youla parameter :math:`\mathcal Q`, so every RMS value is
the :math:`H_2` norm of an affine map of :math:`\mathcal Q`, a convex
function; so are :math:`J` and the limits :math:`\mathrm{RMS}_{sws} \le s_{max}`,
:math:`\mathrm{RMS}_{acc} \le a_{max}`. The problem is convex: a point that
meets its first-order (KKT) conditions is its global minimum. In the mean
squares :math:`m_i`, :math:`\partial J / \partial m_i = w_i / (2 r_i \sqrt{m_i})`
(:math:`r_i` the reference RMS), and stationarity of the Lagrangian
:math:`J + \sum_c \mu_c (m_c - b_c)` in :math:`\mathcal Q` is the stationarity
of :math:`\sum_i \lambda_i m_i` with :math:`\lambda_i = \partial J/\partial m_i + \mu_i`:
of an LQ problem, convex in :math:`\mathcal Q`, whose optimum is the static gain of
section 2. Hence the optimum is the LQ controller whose weights satisfy

.. math::

    \rho_i \propto \frac{w_i}{2 r_i\, \mathrm{RMS}_i} + \mu_i, \qquad
    \mu_c \ge 0, \quad \mu_c\,(m_c - b_c) = 0,
    \tag{KKT}

and conversely an LQ controller whose weights meet (KKT) is the global
minimum: no causal controller does better,
:math:`J^* = \min_\rho J(\text{LQ}(\rho))` under the limits. (KKT) is the
certificate :func:`limit` reports (``kkt``: the largest relative departure of
a weight ratio from it; the multipliers :math:`\mu_c` from the
sensitivities below, which must be :math:`\le 0`).

4. Derivatives: two Lyapunov equations per weight
-------------------------------------------------
With :math:`\hat c_i = c_i - d_i K` the closed-loop output rows and
:math:`A_{cl} = A - B K`, the Riccati equation is the Lyapunov equation
:math:`A_{cl}^T X + X A_{cl} + \sum_i \rho_i \hat c_i^T \hat c_i = 0`.
Differentiating it in :math:`\rho_j`, the terms in :math:`\partial K` carry the
factor :math:`B^T X + S^T - R K = 0`, so

.. math::

    A_{cl}^T X_j + X_j A_{cl} + \hat c_j^T \hat c_j = 0, \qquad
    K_j = R^{-1}(B^T X_j + d_j \hat c_j),

and the covariance :math:`A_{cl} P + P A_{cl}^T + q G G^T = 0` moves by
:math:`A_{cl} P_j + P_j A_{cl}^T = B K_j P + P K_j^T B^T`; then
:math:`\partial m_i / \partial \rho_j = -2 d_i K_j P \hat c_i^T + \hat c_i P_j \hat c_i^T`.
This matrix is the Hessian of the optimal LQ cost
:math:`V(\rho) = \sum_i \rho_i m_i` (by the envelope theorem
:math:`\partial V/\partial\rho_i = m_i`), so it is symmetric and negative
semidefinite (:math:`V` is a minimum of linear functions of :math:`\rho`);
the tests check both and the values against central differences. One
eigendecomposition of :math:`A_{cl}` serves every Lyapunov solve.

5. The algorithm
----------------
In normalised mean squares :math:`n_i = m_i / r_i^2` (the unweighted
acceleration of the Wk case normalised by the Wk reference) the weights are
scale free: :math:`\rho_{acc} = 1`. The free weights are those of DTL and SWS
and, in the Wk case with ``acc_max``, the unweighted acceleration's
(:math:`\rho_e`); without ``acc_max`` it is held at :math:`\varepsilon`.

* **Limits active exactly.** For the limits assumed active (the set
  :math:`C`) and the other weights held, the weights :math:`\rho_C` that meet
  them, :math:`n_C(\rho) = b_C`, maximise the concave dual
  :math:`\Phi(\rho_C) = V(\rho) - \rho_C \cdot b_C` (gradient
  :math:`n_C - b_C`, Hessian :math:`\partial n_C / \partial \rho_C`): Newton's
  method with an Armijo line search on :math:`\Phi`, ascending for any start,
  to :math:`|n_C / b_C - 1| \le 10^{-13}`.
* **Minimised over what remains, with derivatives.** On that manifold
  :math:`F(\varphi) = J(n)` with :math:`\varphi = \ln \rho_O` (one or two
  numbers) has the exact gradient
  :math:`\nabla J \cdot (H_{:O} - H_{:C} H_{CC}^{-1} H_{CO})\,\mathrm{diag}\,\rho_O`
  (:math:`H = \partial n / \partial \rho`; the limits stay met). A scan of
  :math:`\log_{10}\rho_O` over ``span`` decades gives the start, Newton's method
  (Hessian: central differences of the exact gradient; Armijo line search)
  the minimum, stopped when the Newton decrement :math:`g^T H^{-1} g / 2`, the
  predicted remaining fall of :math:`F`, is below :math:`10^{-13} F` (and the
  step below :math:`10^{-8}`): :math:`J^*` converged to far better than
  :math:`10^{-9}` relative (reported: ``convergence``).
* **Which limits are active.** By the envelope theorem
  :math:`\partial J^* / \partial b_C = \nabla J \cdot H_{:C} H_{CC}^{-1}`; at a
  convex problem's optimum this is :math:`-\mu_C / c \le 0`. The travel limit
  is first taken active; if relaxing it would raise :math:`J^*` (a positive
  sensitivity) the minimum lies inside it and :math:`\rho_{sws}` joins the
  free weights. The acceleration limit of the Wk case is always active: the
  Wk cost falls as the force weight falls (section 2).

6. The regularised Wk problem without an acceleration limit
-----------------------------------------------------------
At a fixed :math:`\varepsilon = \rho_e / \rho_{acc}` (``regularisation``) the
minimum :math:`J_\varepsilon` over :math:`\rho_{dtl}, \rho_{sws}` is no
convex problem's: it is the best LQ controller of that force weight, a limit
only for controllers of that weight. It is monotone in :math:`\varepsilon`:
by the envelope theorem :math:`dJ_\varepsilon/d\varepsilon` is
:math:`\partial F / \partial \ln\varepsilon` at the slice's minimum, and a zero of it
would be a stationary point of :math:`F` in every weight, :math:`\varepsilon`
included, hence (section 3, the variations of the weights spanning the
Pareto boundary) a (KKT) point of the problem without an acceleration
limit, whose :math:`\rho_e` would be :math:`\partial J / \partial m_e = 0`,
not :math:`\varepsilon > 0`. So :math:`J_\varepsilon` has no stationary point:
it rises with :math:`\varepsilon` (a costlier force), and it does in every
table (:func:`check_bound` holds the order in ``studies/limits.py``).

Everything is numpy: the Riccati equation is solved from the stable invariant
subspace of the Hamiltonian matrix and polished by Newton-Kleinman steps, the
Lyapunov equations by diagonalisation or the matrix sign function
(:mod:`design.optimize.riccati`: :func:`care`, :func:`lyapunov`).
"""

from dataclasses import dataclass, field
import math

import numpy as np

from models.weighting import wk_state_space

from design.evaluate.closed_form import road_intensity
from design.problem.failures import Infeasible
from design.optimize.riccati import Lyapunov, care, lyapunov

__all__ = ["STATES", "OUTPUTS", "care", "lyapunov", "active_quarter_car", "LQResult", "lq",
           "Limit", "LimitUnmet", "limit", "passive_reference"]

STATES = ("travel", "vs", "tire_deflection", "vu")
"""Relative states of the active quarter car (m, m/s, m, m/s), then the 8 Wk states."""

OUTPUTS = ("acc", "acc_wk", "dtl", "sws", "tire_deflection", "force")
"""Outputs whose RMS :class:`LQResult` reports (m/s^2, m/s^2, N, m, m, N)."""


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
        Its weights on the mean squares (SI units, as :func:`lq` takes them):
        ``acc`` or ``acc_wk`` is ``1 / r^2`` (``r`` its reference RMS), then
        ``dtl``, ``sws`` and, in the Wk case, ``acc`` (the force weight).
    sws_max, acc_max : float or None
        The limits on the RMS travel (m) and on the RMS unweighted body
        acceleration (m/s^2); None: none.
    regularisation : float
        :math:`\\varepsilon` of the Wk case, the weight of the unweighted
        acceleration relative to the Wk one (0 for unweighted ACC; with
        ``acc_max`` the value found by the search).
    evaluations : int
        LQ problems solved.
    active : tuple of str
        The limits met with equality (``"sws_max"``, ``"acc_max"``).
    sensitivity : dict
        ``{limit: dJ*/dlimit}`` per unit of each given limit (1/m, s^2/m):
        <= 0, the cost's fall per unit relaxation is its negative (0 for an
        inactive limit).
    kkt : float
        The certificate (module section 3): the largest relative departure of
        a free weight ratio from (KKT) (NaN at a fixed regularisation, which
        is no convex problem's optimum).
    convergence : dict
        ``iterations`` (Newton's, outer), ``decrement`` (the predicted
        remaining fall of J, relative), ``gradient`` (of J in the log
        weights), ``step`` (the last Newton step, natural log of the
        weights), ``residual`` (largest relative miss of an active limit).
    """

    cost: float
    best: LQResult
    rho: dict
    sws_max: float
    acc_max: float
    regularisation: float
    evaluations: int
    active: tuple = ()
    sensitivity: dict = field(default_factory=dict)
    kkt: float = math.nan
    convergence: dict = field(default_factory=dict)


class LimitUnmet(Infeasible):
    """No LQ design meets a limit given to :func:`limit` (with weights within its
    ``span``), so no design of the car without preview does: the limit asks for
    the impossible.

    Attributes
    ----------
    limits : tuple of str
        The limit to relax, ``("sws_max",)`` or ``("acc_max",)`` (the travel
        limit alone is met), by the names of :func:`limit`'s arguments.
    """

    def __init__(self, message, limits):
        super().__init__(message)
        self.limits = tuple(limits)


class _Family:
    """The LQ optima of one car for weights on normalised outputs, and their derivatives.

    ``names`` are outputs of :data:`OUTPUTS`, ``scales`` their reference RMS;
    :meth:`point` solves the LQ problem for weights ``rho`` on
    :math:`(y_i / r_i)^2` and :meth:`hessian` gives
    :math:`\\partial n / \\partial \\rho` (module section 4).
    """

    def __init__(self, vehicle, road, names, scales):
        self.vehicle, self.road = vehicle, road
        sys = active_quarter_car(vehicle, road)
        n = 12 if "acc_wk" in names else 4
        self.A, self.B, self.G, self.q = sys["A"][:n, :n], sys["B"][:n], sys["G"][:n], sys["q"]
        self.C = np.array([sys["outputs"][o][0][:n] / r for o, r in zip(names, scales)])
        self.d = np.array([sys["outputs"][o][1] / r for o, r in zip(names, scales)])
        self.count = 0

    def point(self, rho):
        """``dict``: the LQ solution at weights ``rho`` (``n``: normalised mean squares)."""
        rho = np.asarray(rho, float)
        self.count += 1
        Q = (self.C.T * rho) @ self.C
        S = self.C.T @ (rho * self.d)
        R = float(rho @ self.d ** 2)
        X = care(self.A, self.B, Q, np.array([[R]]), S[:, None])
        K = (self.B.T @ X + S[None, :]) / R
        L = Lyapunov(self.A - self.B @ K)
        if L.lam.real.max() >= 0:
            raise ValueError("the Riccati gain does not stabilise the car")
        P = L.solve(self.q * self.G @ self.G.T)
        P = (P + P.T) / 2
        Ch = self.C - self.d[:, None] * K
        n = np.einsum("in,nm,im->i", Ch, P, Ch)
        return {"rho": rho, "n": n, "V": float(rho @ n), "K": K, "R": R, "P": P, "Ch": Ch,
                "L": L}

    def hessian(self, pt):
        """:math:`H_{ij} = \\partial n_i / \\partial \\rho_j` at ``pt`` (symmetrised)."""
        P, Ch, L, R = pt["P"], pt["Ch"], pt["L"], pt["R"]
        k = len(self.d)
        H = np.empty((k, k))
        for j in range(k):
            Xj = L.adjoint(np.outer(Ch[j], Ch[j]))
            Kj = (self.B.T @ Xj + self.d[j] * Ch[j][None, :]) / R
            M = self.B @ Kj @ P
            Pj = L.solve(-(M + M.T))
            H[:, j] = -2 * self.d * (Ch @ P @ Kj.T)[:, 0] + np.einsum("in,nm,im->i", Ch, Pj, Ch)
        return (H + H.T) / 2

    def result(self, rho):
        """:func:`lq` at mean-square weights ``rho`` (SI units, by output name)."""
        return lq(self.vehicle, self.road, rho)


def _root(g, x, lo, hi, tol=1e-10):
    """The root in ``[lo, hi]`` of a strictly decreasing ``g`` (``(value, slope,
    payload) = g(x)``), by Newton steps of at most 3 decades kept inside the bracket
    of evaluated signs (else bisection, and the range's end itself when a step
    would leave it); the payload at the root, or, once the bracket is down to
    1e-11 (the rounding of the Riccati solution at extreme weights), at the
    smallest ``|g|`` seen if that is below 1e-6. ValueError when the root is not
    inside ``[lo, hi]``."""
    a, b = lo, hi
    seen = set()  # the range's ends evaluated
    best = (math.inf, None)
    cap = 3 * math.log(10)
    for _ in range(200):
        try:
            v, dv, payload = g(x)
        except (ValueError, np.linalg.LinAlgError):
            v = None  # no stabilising solution at this weight: shrink towards the rest
        if v is not None:
            if abs(v) <= tol:
                return payload
            if abs(v) < best[0]:
                best = (abs(v), payload)
        if x in (lo, hi):
            seen.add(x)
            if v is not None and (v < 0) == (x == lo):  # the root lies beyond the end
                raise ValueError("no weight within the range meets the limit")
        if v is None:
            b = x if x > (a + b) / 2 else b
            a = x if x <= (a + b) / 2 else a
            new = (a + b) / 2
        else:
            if v > 0:
                a = x
            else:
                b = x
            d = -v / dv if dv < 0 else math.copysign(cap, v)
            new = x + max(-cap, min(cap, d))
            if not a < new < b:
                end = b if new >= b else a
                # the range's end (is the root inside?), else halfway to the bracket's side
                new = end if end in (lo, hi) and end not in seen else (x + end) / 2
        if b - a <= 1e-11:
            if best[0] <= 1e-6:
                return best[1]
            raise ValueError("no weight within the range meets the limit")
        x = new
    raise ValueError("the limit's weight did not converge")


class _Search:
    """:math:`\\min J(n(\\rho))` with the limits in ``active`` met exactly (module section 5).

    Index 0 of the weights is the ACC measure's, held at 1; ``fixed`` holds
    other weights (``{index: value}``); ``active`` maps limited indices to
    their bounds on ``n``; the remaining free indices are ``outer``.
    """

    def __init__(self, family, w, free, fixed, active, span, low=None):
        self.low = {i: math.log(v) for i, v in (low or {}).items()}
        self.f, self.w = family, np.asarray(w, float)
        self.k = len(self.w)
        self.fixed, self.active = dict(fixed), dict(active)
        self.C = [i for i in free if i in self.active]
        self.O = [i for i in free if i not in self.active]
        self.b = np.array([self.active[i] for i in self.C])
        self.lo, self.hi = -span * math.log(10), span * math.log(10)
        self.rc = np.ones(len(self.C))  # warm start of the active weights

    def _rho(self, phi, rc):
        rho = np.ones(self.k)
        for i, v in self.fixed.items():
            rho[i] = v
        rho[self.O] = np.exp(phi)
        rho[self.C] = rc
        return rho

    def _inner(self, phi, tol=1e-10):
        """The active weights that meet their limits at outer weights ``exp(phi)``
        (to ``tol`` in the log): ``(point, H)``; ValueError when none within the range
        does. Newton's method on all of them from the last solution, else
        :meth:`_meet`."""
        phi = np.asarray(phi, float)
        if len(self.C) > 1:
            found = self._joint(phi, self.rc.copy(), tol)
            if found is not None:
                return found
        rc = self.rc.copy()
        pt, H = self._meet(phi, rc, len(self.C), tol)
        self.rc = rc
        return pt, H

    def _joint(self, phi, rc, tol):
        r"""Newton's method on :math:`\ln(n_C / b_C)` in :math:`\ln \rho_C` from ``rc``,
        steps of at most a factor e; None unless each step shrinks the miss."""
        try:
            pt = self.f.point(self._rho(phi, rc))
            H = self.f.hessian(pt)
            for _ in range(12):
                r = np.log(pt["n"][self.C] / self.b)
                if np.abs(r).max() <= tol:
                    if (np.log(rc) < [self.low.get(i, self.lo) for i in self.C]).any() or \
                            (np.log(rc) > self.hi).any():
                        return None
                    self.rc = rc
                    return pt, H
                Jr = H[np.ix_(self.C, self.C)] * rc[None, :] / pt["n"][self.C][:, None]
                step = -np.linalg.solve(Jr, r)
                step *= min(1.0, 1.0 / np.abs(step).max())
                new = rc * np.exp(step)
                trial = self.f.point(self._rho(phi, new))
                if np.abs(np.log(trial["n"][self.C] / self.b)).max() >= np.abs(r).max():
                    return None
                rc, pt = new, trial
                H = self.f.hessian(pt)
        except (ValueError, np.linalg.LinAlgError):
            return None
        return None

    def _meet(self, phi, rc, m, tol=1e-10):
        r"""Meet the limits ``C[:m]`` by moving ``rc[:m]`` (in place), ``rc[m:]`` held.

        Nested one-dimensional roots: with the limits ``C[:m-1]`` met,
        :math:`\ln n_{C_m}` falls strictly with :math:`\ln \rho_{C_m}` (its
        derivative is the Schur complement of the negative definite
        :math:`H_{CC}`), so each root is bracketed and found by safeguarded Newton.
        """
        if m == 0:
            pt = self.f.point(self._rho(phi, rc))
            return pt, self.f.hessian(pt)
        j, i, idx = m - 1, self.C[m - 1], self.C[:m]

        def g(psi):
            rc[j] = math.exp(psi)
            pt, H = self._meet(phi, rc, j, tol)
            Hm = H[np.ix_(idx, idx)]
            s = Hm[j, j] - (Hm[j, :j] @ np.linalg.solve(Hm[:j, :j], Hm[:j, j]) if j else 0.0)
            n = pt["n"][i]
            return math.log(n / self.b[j]), s * rc[j] / n, (pt, H)
        return _root(g, min(max(math.log(rc[j]), self.low.get(i, self.lo)), self.hi),
                     self.low.get(i, self.lo), self.hi, tol)

    def _reduced(self, H):
        """:math:`dn/d\\rho_O` with the limits held, and :math:`dn/db_C`."""
        C, O = self.C, self.O
        if not C:
            return H[:, O], np.zeros((self.k, 0))
        Hcc = H[np.ix_(C, C)]
        dO = H[:, O] - H[:, C] @ np.linalg.solve(Hcc, H[np.ix_(C, O)])
        return dO, H[:, C] @ np.linalg.inv(Hcc)

    def value(self, phi, grad=True, tol=1e-10):
        """``(F, dF/dphi, point, H)`` at outer log weights ``phi`` (inf where the limits
        cannot be met to ``tol``)."""
        try:
            pt, H = self._inner(np.asarray(phi, float), tol)
        except (ValueError, np.linalg.LinAlgError):
            return math.inf, None, None, None
        n = pt["n"]
        F = float(self.w @ np.sqrt(np.maximum(n, 0.0)))
        if not grad:
            return F, None, pt, H
        gJ = np.where(self.w > 0, self.w / (2 * np.sqrt(np.maximum(n, 1e-300))), 0.0)
        dO, _ = self._reduced(H)
        return F, (gJ @ dO) * pt["rho"][self.O], pt, H

    def guess(self):
        r"""A start from three fixed-point steps of (KKT) from unit weights:
        :math:`\rho_i \leftarrow (\partial J/\partial n_i)/(\partial J/\partial
        n_{acc})` at the last point's mean squares; None where the limits cannot be
        met on the way."""
        phi = np.zeros(len(self.O))
        w = self.w[self.O]
        for _ in range(3):
            pt = self.value(phi, grad=False, tol=1e-6)[2]
            if pt is None:
                return None
            n = pt["n"]
            new = np.log(np.where(w > 0, w, 1.0) / self.w[0]) - 0.5 * np.log(n[self.O]) \
                + 0.5 * math.log(n[0])
            phi = np.clip(np.where(w > 0, new, phi), self.lo, self.hi)
        return phi

    def scan(self):
        """The best point of a grid of two decades over the range, in a serpentine
        order (each point warm-starts the next): ``(phi, step)``."""
        if not self.O:
            return np.zeros(0), 0.0
        step = 2 * math.log(10)
        axis = np.arange(self.lo, self.hi + 1e-9, step)
        if len(self.O) == 1:
            grid = axis[:, None]
        else:
            grid = np.array([(a, b) for i, a in enumerate(axis)
                             for b in (axis if i % 2 == 0 else axis[::-1])])
        best, fbest = None, math.inf
        for phi in grid:
            F = self.value(phi, grad=False, tol=1e-6)[0]  # a start: the limits to 1e-6
            if F < fbest:
                best, fbest, rc = phi.copy(), F, self.rc.copy()
        if best is None:
            raise ValueError("no weights on the grid meet the limits")
        self.rc = rc
        return best, step

    def _line(self, x, step):
        """One outer weight: the zero of dF/dphi in ``[x - step, x + step]`` (the grid
        neighbours of the best grid point) by secant steps kept inside the bracket of
        evaluated signs (else bisection)."""
        a, b = max(x - step, self.lo), min(x + step, self.hi)
        F, g, pt, H = self.value(np.array([x]))
        h = 1e-4
        rc = self.rc.copy()
        gp, gm = (self.value(np.array([x + e]))[1] for e in (h, -h))
        self.rc = rc
        slope = ((gp[0] - gm[0]) / (2 * h) if gp is not None and gm is not None
                 else math.nan)  # nan: bisection until a secant slope is known
        g = g[0]
        info = {}
        for it in range(1, 101):
            dec = g * g / (2 * slope) if slope > 0 else math.inf
            info = {"iterations": it, "decrement": dec / F, "gradient": abs(g),
                    "step": abs(g / slope) if slope > 0 else math.inf}
            if dec <= 1e-20 * F:
                break
            if g > 0:
                b = x
            else:
                a = x
            new = x - g / slope if slope > 0 else math.nan  # (nan > 0 is False)
            if not a < new < b:
                new = (a + b) / 2
            if b - a <= 1e-12:
                break
            Fn, gn, ptn, Hn = self.value(np.array([new]))
            if gn is None:  # the limits cannot be met there: shrink towards x
                (a, b) = (a, new) if new > x else (new, b)
                continue
            gn = gn[0]
            if abs(gn - g) > 0:
                secant = (gn - g) / (new - x)
                slope = secant if secant > 0 else slope
            x, F, g, pt, H = new, Fn, gn, ptn, Hn
        return np.array([x]), F, pt, H, info

    def _kkt_newton(self, phi):
        r"""Newton's method on (KKT) for the free weights (module section 3): the
        residual :math:`r_i = \ln\rho_i - \ln(\partial J/\partial n_i \,/\,
        \partial J/\partial n_{acc})`, its Jacobian
        :math:`I + (D_{iO} - D_{acc,O})/2` from the exact
        :math:`D = \partial \ln n / \partial \varphi_O` (limits held); steps of at
        most a factor :math:`e^3`, halved until the residual shrinks. ``(phi, F,
        point, H, convergence)``, or None if it does not converge."""
        O, w = self.O, self.w
        if not (w[O] > 0).all():
            return None
        target = np.log(w[O] / w[0])

        def residual(pt, phi):
            n = pt["n"]
            return phi - (target - 0.5 * np.log(n[O]) + 0.5 * math.log(n[0]))
        F, g, pt, H = self.value(phi)
        if g is None:
            return None
        r = residual(pt, phi)
        for it in range(1, 41):
            n, rho = pt["n"], pt["rho"]
            D = self._reduced(H)[0] * rho[O][None, :] / n[:, None]
            Jr = np.eye(len(O)) + 0.5 * (D[O] - D[0][None, :])
            step = -np.linalg.solve(Jr, r)
            info = {"iterations": it, "decrement": abs(float(g @ step)) / 2 / F,
                    "gradient": float(np.abs(g).max()), "step": float(np.abs(step).max())}
            if np.abs(r).max() <= 1e-11 or info["step"] <= 1e-11:
                return phi, F, pt, H, info
            step *= min(1.0, 3.0 / np.abs(step).max())
            t, rc = 1.0, self.rc.copy()
            while t > 1e-6:
                trial = phi + t * step
                if (trial >= self.lo).all() and (trial <= self.hi).all():
                    Ft, gt, ptt, Ht = self.value(trial)
                    if gt is not None:
                        rt = residual(ptt, trial)
                        if np.abs(rt).max() < (1 - 1e-4 * t) * np.abs(r).max():
                            break
                self.rc = rc
                t /= 2
            else:  # no smaller residual: converged to the rounding, or failed
                return (phi, F, pt, H, info) if np.abs(r).max() <= 1e-8 else None
            phi, F, g, pt, H, r = trial, Ft, gt, ptt, Ht, rt
        return None

    def minimise(self, phi, step):
        """The minimum from the grid point ``phi``: ``(phi, F, point, H, convergence)``;
        without a fixed force weight by Newton's method on (KKT)
        (:meth:`_kkt_newton`), else (or if that fails) one weight by :meth:`_line`,
        two by Newton's method on ``F`` (Hessian by central differences of the exact
        gradient, Armijo line search)."""
        phi = np.asarray(phi, float)
        found = (self._kkt_newton(phi) if not self.fixed and self.O
                 and getattr(self.f, "convex", True) else None)
        if found is not None:
            return found
        if len(self.O) == 1:
            x0 = float(phi[0])
            phi, F, pt, H, info = self._line(x0, step)
            if abs(abs(phi[0] - x0) - step) < 1e-6 and self.lo < phi[0] < self.hi:
                raise ValueError("the minimum lies beyond the bracket")
            if min(phi[0] - self.lo, self.hi - phi[0]) < 1e-6:
                raise ValueError("the minimum lies at the edge of the weights' range")
            return phi, F, pt, H, info
        F, g, pt, H = self.value(phi)
        if not math.isfinite(F):
            raise ValueError("the start meets no limit")
        info = {"iterations": 0, "decrement": 0.0, "gradient": 0.0, "step": 0.0}
        if not self.O:
            return phi, F, pt, H, info
        h = 1e-4
        res = getattr(self.f, "resolution", 0.0)  # no descent below the values' rounding
        for it in range(1, 101):
            rc = self.rc.copy()
            Hf = np.empty((len(phi), len(phi)))
            for j in range(len(phi)):
                e = np.zeros(len(phi))
                e[j] = h
                gp, gm = self.value(phi + e)[1], self.value(phi - e)[1]
                self.rc = rc
                if gp is None or gm is None:
                    Hf[:, j] = np.nan
                else:
                    Hf[:, j] = (gp - gm) / (2 * h)
            Hf = (Hf + Hf.T) / 2
            newton = np.all(np.isfinite(Hf)) and np.linalg.eigvalsh(Hf).min() > 0
            p = -np.linalg.solve(Hf, g) if newton else -g / max(np.abs(g).max(), 1e-300)
            dec = float(-g @ p) / 2 if newton else math.inf
            info = {"iterations": it, "decrement": dec / F if newton else math.inf,
                    "gradient": float(np.abs(g).max()), "step": float(np.abs(p).max())}
            if newton and dec <= 1e-18 * F:
                break
            t = 1.0
            while t > 1e-10:
                trial = phi + t * p
                if (trial < self.lo).any() or (trial > self.hi).any():
                    t /= 2
                    continue
                Ft, gt, ptt, Ht = self.value(trial)
                if Ft <= F + 1e-4 * t * float(g @ p) and not (res and Ft >= F * (1 - res)):
                    break
                self.rc = rc
                t /= 2
            else:
                break  # no descent: at the minimum to rounding
            phi, F, g, pt, H = trial, Ft, gt, ptt, Ht
            info["step"] = float(np.abs(t * p).max())
        if (np.abs(phi - self.lo) < 1e-6).any() or (np.abs(phi - self.hi) < 1e-6).any():
            raise ValueError("the minimum lies at the edge of the weights' range")
        return phi, F, pt, H, info

    def sensitivity(self, pt, H):
        """:math:`\\partial F^* / \\partial b_C` (normalised mean squares)."""
        n = pt["n"]
        gJ = np.where(self.w > 0, self.w / (2 * np.sqrt(np.maximum(n, 1e-300))), 0.0)
        return gJ @ self._reduced(H)[1]


def _kkt(search, pt, w):
    """The certificate (module section 3): the largest relative departure of a free
    weight ratio from (KKT), and infinity for a limit whose multiplier is negative."""
    n, rho = pt["n"], pt["rho"]
    gJ = np.asarray(w, float) / (2 * np.sqrt(n))
    c = rho[0] / gJ[0]
    out = max([abs(rho[i] / (c * gJ[i]) - 1) for i in search.O] + [0.0])
    # mu_i = rho_i / c - dJ/dn_i >= 0 for the limits met with equality
    if any(rho[i] / c - gJ[i] < -1e-9 * rho[i] / c for i in search.C):
        return math.inf
    return float(out)


GAP = 1e-9
"""Largest estimated regularisation gap (relative) :func:`limit` accepts where the
acceleration limit binds at no force weight of its range (module section 6)."""


def _positive(name, value, unit):
    if value is not None and not (isinstance(value, (int, float)) and math.isfinite(value)
                                  and value > 0):
        raise ValueError(f"limit: {name} = {value!r} must be finite and > 0{unit}")


def limit(vehicle, road, weights, reference=None, sws_max=None, acc_max=None,
          regularisation=1e-4, span=8.0, floor=1e-9, family=None):
    r"""The minimum of the passive-normalised cost over every causal active suspension.

    Minimises :math:`J(\text{LQ}(\rho))` over the LQ weights with the limits
    met exactly and Newton's method on what remains (module section 5), and
    certifies the result by (KKT) (section 3).

    With Wk-weighted ACC and ``acc_max`` the weight of the unweighted
    acceleration is one more weight, set by that limit (always active): the
    minimum over the controllers whose RMS unweighted body acceleration
    (= RMS total strut force / ms) is at most ``acc_max``. Without
    ``acc_max`` it is fixed at ``regularisation``; the Wk cost then keeps
    falling as :math:`\varepsilon \to 0` (section 6), with ever larger forces
    above the Wk band (the infimum is not attained by any bounded actuator),
    so the value is a limit only for that force weight.

    Parameters
    ----------
    vehicle : models.vehicles.Vehicle or str
    road : models.road.RandomRoad
        With ``f0 = 0``.
    weights : design.problem.cost.Weights
        The cost's weights and ACC measure (the paper's: :data:`design.paper.WEIGHTS`);
        the ACC weight must be > 0.
    reference : mapping, optional
        The reference criteria (``acc_rms``, ``acc_wk_rms``, ``dtl_rms``,
        ``sws_rms``); default :func:`passive_reference`.
    sws_max : float, optional
        Largest RMS working space, m.
    acc_max : float, optional
        Largest RMS unweighted body acceleration, m/s^2 (Wk case).
    regularisation : float
        :math:`\varepsilon > 0` of the Wk case without ``acc_max``.
    span : float
        Every weight ratio lies within ``span`` decades of 1 (> 0); the start
        is the best of a two-decade grid over them.
    floor : float
        The smallest force weight :math:`\varepsilon` of the Wk case with
        ``acc_max`` (> 0; below about 1e-9 the Riccati solution loses the
        accuracy the search needs).
    family : callable, optional
        ``family(vehicle, road, names, scales)``: the LQ problems the search
        solves, an object with ``point``, ``hessian``, ``result`` and
        ``count`` as the default, the no-preview LQ of this module (the
        preview LQ: :class:`design.optimize.preview.PreviewFamily`). Optional
        attributes: ``convex`` (default True; False: a restricted family whose
        optimum need not meet (KKT), so J is minimised directly from the guess
        and from the grid's best point, the lower kept, both in
        ``convergence["local_minima"]``, ``kkt`` NaN) and ``resolution`` (the
        relative rounding of its mean squares, default 0: Newton's method on J
        accepts no descent below it).

    Returns
    -------
    Limit

    Raises
    ------
    LimitUnmet
        No LQ design within the weights' range meets a limit (it names which).
    ValueError
        A bad argument, or the minimum lies at the range's edge.
    """
    from design.problem.cost import Weights, weighted_cost
    w = weights
    if not isinstance(w, Weights):
        raise ValueError(f"limit: weights = {w!r} must be a design.problem.cost.Weights")
    if not w.acc > 0:
        raise ValueError(f"limit: the ACC weight = {w.acc!r} must be > 0 (the weights are "
                         "scaled to it)")
    _positive("sws_max", sws_max, " (an RMS travel, m)")
    _positive("acc_max", acc_max, " (an RMS acceleration, m/s^2)")
    _positive("regularisation", regularisation, "")
    if regularisation is None:
        raise ValueError("limit: regularisation = None must be finite and > 0")
    if not (isinstance(span, (int, float)) and math.isfinite(span) and span > 0):
        raise ValueError(f"limit: span = {span!r} must be finite and > 0, decades")
    _positive("floor", floor, "")
    ref = passive_reference(vehicle, road) if reference is None else reference
    ka, kd, ks = w.keys
    acc = ka[:-4]  # "acc" or "acc_wk"
    wk = acc == "acc_wk"
    names = [acc, "dtl", "sws"] + (["acc"] if wk else [])
    scales = [ref[ka], ref[kd], ref[ks]] + ([ref[ka]] if wk else [])
    family = (family or _Family)(vehicle, road, names, scales)
    convex = getattr(family, "convex", True)
    cost_w = [w.acc, w.dtl, w.sws] + ([0.0] if wk else [])
    bounds = {}
    if sws_max is not None:
        bounds[2] = (sws_max / ref[ks]) ** 2
    if wk and acc_max is not None:
        bounds[3] = (acc_max / ref[ka]) ** 2

    def unmet(active):
        """The LimitUnmet of the limits ``active``: the travel limit alone, or the
        acceleration limit (the travel limit alone is met, :func:`solve` takes it first)."""
        name = "acc_max" if 3 in active else "sws_max"
        what = (f"acc_max = {acc_max:g} m/s^2 together with sws_max = {sws_max:g} m"
                if 3 in active and 2 in active else f"acc_max = {acc_max:g} m/s^2"
                if 3 in active else f"sws_max = {sws_max:g} m")
        return LimitUnmet(f"limit: no LQ design meets {what} with weights within "
                          f"1e+-{span:g} of each other: raise {name}", (name,))

    def run(active, eps, start=None):
        """The minimum with the limits ``active`` met, the force weight ``eps`` held
        (None: free, set by acc_max): ``(search, phi, F, point, H, info)``. From
        ``start`` (log weights of the outer ones) or :meth:`_Search.guess`; where that
        does not end certified (KKT to 1e-8; at a fixed force weight a Newton
        decrement below 1e-12), from the best point of :meth:`_Search.scan`."""
        free = [1, 2] + ([3] if eps is None and wk else [])
        fixed = {3: float(eps)} if eps is not None else {}
        s = _Search(family, cost_w, free, fixed, {i: bounds[i] for i in active}, span,
                    low={3: floor})
        phi = s.guess() if start is None else np.asarray(start, float)
        first = None
        if phi is not None:
            try:
                found = s.minimise(phi, 2 * math.log(10))
                ok = (found[4]["decrement"] <= 1e-12 if fixed or not convex
                      else _kkt(s, found[2], cost_w) <= 1e-8)
                if ok and convex:
                    return (s, *found)
                first = found if ok else None
            except ValueError:
                pass
        try:
            phi, step = s.scan()
        except ValueError:  # no weights meet the limits
            if first is None:
                raise unmet(active) from None
            found = first
        else:
            try:
                found = s.minimise(phi, step)
            except ValueError:  # e.g. at the weights' edge: said as it is, or the guess's
                if first is None:
                    raise
                found = first
        if not convex:  # a non-convex family: the lower of the two local minima
            minima = sorted({f[1] for f in (first, found) if f is not None})
            found = min((f for f in (first, found) if f is not None), key=lambda f: f[1])
            found[4]["local_minima"] = minima
        return (s, *found)

    def solve(active, eps):
        """:func:`run`, the travel limit first taken active, freed if relaxing it would
        raise J (module section 5): ``(search, F, point, H, info, active, sens)``."""
        s, phi, F, pt, H, info = run(active, eps)
        sens = dict(zip(s.C, s.sensitivity(pt, H)))
        if 2 in active and sens[2] > 1e-9 * F / bounds[2]:
            active = [i for i in active if i != 2]
            s, phi, F, pt, H, info = run(active, eps, np.log(pt["rho"][[1, 2]]))
            if pt["n"][2] > bounds[2] * (1 + 1e-9):
                raise ValueError("limit: the travel limit is neither active nor met "
                                 "(report this case)")
            sens = dict(zip(s.C, s.sensitivity(pt, H)))
        return s, F, pt, H, info, active, sens

    gap = 0.0
    if not wk:
        s, F, pt, H, info, active, sens = solve([i for i in (2,) if i in bounds], None)
    elif acc_max is None:
        s, F, pt, H, info, active, sens = solve([i for i in (2,) if i in bounds],
                                                regularisation)
    else:
        # the smallest force weight first: if its controller meets acc_max, the
        # acceleration limit binds at no weight of the range and J* lies within the
        # regularisation gap below it (module section 6); else the limit is active
        s, F, pt, H, info, active, sens = solve([i for i in (2,) if i in bounds], floor)
        if not pt["n"][3] <= bounds[3] * (1 + 1e-12):
            s, F, pt, H, info, active, sens = solve(sorted(bounds), None)
        else:
            tail = [solve(active, floor * 10 ** k)[1] for k in (2, 4)]
            d1, d0 = tail[0] - F, tail[1] - tail[0]
            r = d1 / d0 if d0 > 0 else math.inf
            gap = d1 * r / (1 - r) / F if 0 <= r < 1 else math.inf
            if not gap <= GAP:
                raise ValueError(f"limit: acc_max = {acc_max:g} m/s^2 binds at no force "
                                 f"weight above {floor:g} and the cost still falls below "
                                 f"it (estimated {gap:.2g} relative > {GAP:g}): lower "
                                 "acc_max")
            sens[3] = 0.0
    n, rho_n = pt["n"], pt["rho"]
    info["residual"] = float(max([abs(n[i] / bounds[i] - 1) for i in active] + [0.0]))
    kkt = _kkt(s, pt, cost_w) if not s.fixed and convex else math.nan
    rho = {nm: float(r / sc ** 2) for nm, r, sc in zip(names, rho_n, scales)}
    if wk:
        rho = {"acc_wk": rho["acc_wk"], "dtl": rho["dtl"], "sws": rho["sws"],
               "acc": float(rho_n[3] / scales[3] ** 2)}
    res = family.result(rho)
    cost = float(weighted_cost(res.rms, ref, w))
    if abs(cost - F) > 1e-9 * F:
        raise ValueError(f"limit: the LQ solution's cost {cost:.12g} differs from the "
                         f"search's {F:.12g} (report this case)")
    # dJ*/dlimit per physical unit: b = (limit / r)^2
    phys = {}
    for i, name, top, r in ((2, "sws_max", sws_max, ref[ks]), (3, "acc_max", acc_max, ref[ka])):
        if top is not None:
            phys[name] = float(sens.get(i, 0.0) * 2 * top / r ** 2)
    info["gap"] = gap
    eps = float(rho_n[3]) if wk else 0.0
    return Limit(cost, res, rho, sws_max, acc_max, eps, family.count + 1,
                 tuple("sws_max" if i == 2 else "acc_max" for i in active), phys, kkt, info)
