r"""The limit of active suspension with preview: LQ/H2 with the road known ahead.

:mod:`design.optimize.limits` gives the lowest cost any causal active
suspension reaches without preview. With preview the controller knows the
road before the wheel meets it: a camera looks :math:`t_p` ahead of the front
wheel (look-ahead preview), and on a half car the rear wheel meets the front
wheel's road :math:`\tau = L/v` later (wheelbase preview, free on every car:
any causal controller that remembers what the front wheel met has it).

1. Systems
----------
In relative coordinates driven by the road velocity :math:`r = \dot x_o`,
white with two-sided intensity :math:`q` (:mod:`design.optimize.limits`),
:math:`\dot z = A z + B u + \sum_j G_j r(t - \tau_j)`: the quarter car of
:func:`design.optimize.limits.active_quarter_car` (one input, :math:`G`), and
the fully active half car of :func:`active_half_car` (states travel, body
heave and pitch velocities, tyre deflections and wheel velocities of both
axles, then the :math:`W_k` filter of the seat's vertical acceleration and
the :math:`W_e` filter of the pitch acceleration; forces :math:`u_f, u_r`;
:math:`G_f` at :math:`\tau_f = 0`, :math:`G_r` at :math:`\tau_r = \tau`).

2. The optimal controller with preview
--------------------------------------
For LQ weights on the outputs the cost is
:math:`E[z^T Q z + 2 z^T S u + u^T R u]`, with the Riccati solution
:math:`X`, the gain :math:`K = R^{-1}(B^T X + S^T)` and :math:`A_c = A - BK`
(:func:`design.optimize.limits.care`). A white road is a train of independent
impulses; the impulse :math:`r(\sigma)\,d\sigma` kicks the state by
:math:`G_j` at :math:`\sigma + \tau_j` and becomes known at
:math:`\sigma - t_p` (look-ahead), or when it meets the front wheel
(:math:`t_p = 0`: wheelbase preview), or at each kick (no preview: the
controller keeps no record of the road). With full state information the
optimal control is certainty-equivalent (Bender 1968; Tomizuka 1976),

.. math::

    u = -K z - R^{-1} B^T \psi, \qquad
    \psi(t) = \sum_{j\ \mathrm{known},\ t_j > t} e^{A_c^T (t_j - t)} X G_j,

where :math:`t_j` are the known kicks' times: exact for the white-velocity
road, no discretisation of the preview. The kicks of different impulses are
independent, so every output's variance is :math:`q` times the energy
:math:`\int_0^\infty y^2\,dt` of the response to one impulse from the time it
becomes known: a sequence of segments between events (a kick known, a kick
felt) on which :math:`\psi(t) = e^{A_c^T(t_e - t)}\psi_e` and

.. math::

    z(t) = e^{A_c t}\,\alpha - Y e^{A_c^T(t_e - t)}\psi_e, \quad
    \alpha = z_s + Y e^{A_c^T \ell}\psi_e, \quad
    A_c Y + Y A_c^T + B R^{-1} B^T = 0

(only exponentials of :math:`A_c` with arguments :math:`\ge 0`: stable for any
preview), then :math:`\dot z = A_c z` after the last kick. In the eigenbasis of
:math:`A_c` (states :math:`\hat z = V^{-1} z`, covectors :math:`\hat\psi = V^T \psi`) both
exponentials are :math:`e^{\Lambda t}` and every energy is elementwise: a form
:math:`\hat Q_{kl}` times :math:`\int_0^\ell e^{(\lambda_k + \lambda_l) t} dt` (the
free and the anticipating parts), or times the divided difference
:math:`f[\lambda_k, \lambda_l]` of :math:`f(s) = e^{s\ell}` (their product). The
forms are built from the outputs' rows (an ill-conditioned basis spoils a
transformed form, not an outer product of transformed rows), and :math:`Y V^{-T}`
and the control's row of the anticipating part column by column from the open
loop, :math:`y_l = (s_l - A)^{-1} B\,(I + K (s_l - A)^{-1} B)^{-1} R^{-1} b_l`
at :math:`s_l = -\lambda_l` (:math:`b_l` the rows of :math:`V^{-1} B`): under a cheap
force :math:`K Y` and :math:`R^{-1} B^T` are large and cancel, the return
difference divides them out. At
:math:`t_p = 0` on the quarter car it is :math:`q\,G^T O G`, the
no-preview LQ result (:func:`design.optimize.limits.lq`), and the LQ cost is
:math:`q\,[G^T X G - G^T X (Y - e^{A_c t_p} Y e^{A_c^T t_p}) X G]`, non-increasing
in :math:`t_p` (both tested).

3. The limit
------------
:func:`preview_limit` minimises the passive-normalised cost over the LQ
weights exactly as :func:`design.optimize.limits.limit` does (it is that
search, with the preview LQ as its family, :class:`PreviewFamily`), under the
same travel and acceleration limits, and certifies it the same way: with a
fixed information pattern (the road known :math:`t_p` ahead) every closed loop
is still affine in a free stable parameter, the criteria convex, and the
optimum of the Lagrangian's LQ problem is the preview controller of section 2,
so a point meeting (KKT) is the lowest cost of any active suspension that
knows the road :math:`t_p` ahead. ``mode="none"`` is no such problem (a
memoryless gain is a non-convex restriction): its family says so
(``convex``), and the search minimises J over it directly from two starts,
the lower of the two local minima kept: a controller, not a limit. On a half car the cost's ACC is the ISO 2631-1 total
value ``av`` of the seat (vertical :math:`W_k`, pitch :math:`W_e` times
0.40 m/rad), DTL and SWS the RMS over both axles, normalised by the passive
half car; the acceleration limit is on the unweighted total value (the force
level), as the quarter car's is on the unweighted body acceleration.

4. Derivatives
--------------
The search needs :math:`\partial m_j / \partial \rho_i`, the Hessian of the LQ cost
(symmetric, but for ``mode="none"``; the tests check it and the values against central
differences). As for
no preview (:mod:`design.optimize.limits`, section 4) the Riccati solution moves by
the Gramian of the weight's form, :math:`A_c^T X_i + X_i A_c + \hat Q_i = 0`, so
:math:`K_i = R^{-1}(B^T X_i + S_i^T - R_i K)` and :math:`dA_c = -B K_i`, in the
eigenbasis :math:`\Delta = V^{-1} dA_c V` (on covectors :math:`\Delta^T`). In that
fixed basis every piece has an exact derivative: an exponential's is
:math:`\Delta \circ f[\lambda_k, \lambda_l]` (Daleckii and Krein 1965); a Gramian's
is the elementwise Lyapunov solve of :math:`\Delta^T \hat O + \hat O \Delta + d\hat Q`;
a finite segment's free and anticipating energies are differences of Gramians,
:math:`\hat O - e^{\Lambda\ell} \hat O e^{\Lambda\ell}`; their product's,
:math:`\int_0^\ell e^{A_c^T t} \hat C e^{A_c^T(\ell - t)} dt`, is itself a
Fréchet derivative of the exponential, so its derivative takes the second divided
differences :math:`f[\lambda_k, \lambda_m, \lambda_l]` (:func:`_dd2`); the columns of
:math:`(dY, d(KY - R^{-1}B^T))\,V^{-T}` come from the open loop as above. One
eigendecomposition serves the mean squares and all their derivatives.
"""

import functools
import math

import numpy as np

from models.parameters import is_real
from models.vehicles import HalfCar, half_car_vehicle
from models.weighting import PITCH_FACTOR, WE, wk_state_space

from design.evaluate.closed_form import road_intensity
from design.evaluate.delayed import cmul
from design.optimize import limits
from design.optimize.limits import LQResult
from design.optimize.riccati import care

__all__ = ["active_half_car", "preview_lq", "preview_limit", "kick_variances", "HALF_OUTPUTS",
           "half_car_reference", "MODES"]

HALF_OUTPUTS = ("acc_wk", "pitch_we", "acc", "pitch_acc", "heave_acc", "dtl_f", "dtl_r",
                "sws_f", "sws_r", "tire_deflection_f", "tire_deflection_r", "force_f",
                "force_r")
"""Outputs of :func:`active_half_car` (m/s^2, rad/s^2, m/s^2, rad/s^2, m/s^2, N, N, m,
m, m, m, N, N)."""

MODES = ("lookahead", "wheelbase", "none")
"""What the controller knows of the road: the road ``preview`` s ahead of the front
wheel (and so ``preview + tau`` ahead of the rear), the road the front wheel has
met (wheelbase preview), nothing but the state (each kick a surprise)."""


def active_half_car(vehicle, road):
    """The fully active half car in relative coordinates (module docstring, section 1).

    Parameters
    ----------
    vehicle : models.vehicles.HalfCar or str
    road : models.road.RandomRoad
        With ``f0 = 0`` (a white road velocity).

    Returns
    -------
    dict
        ``A (22, 22)``, ``B (22, 2)``, ``G`` (``[(G_f, 0), (G_r, tau)]``: each
        wheel's kick and its delay), ``q``, ``outputs`` ``{name: (c, d)}``
        with ``d`` of shape (2,), the rows of :data:`HALF_OUTPUTS`.
    """
    v = half_car_vehicle(vehicle)
    q = road_intensity(road)
    m, I, a, b = v.m, v.I, v.a, v.b
    Aw, Bw, Cw, _ = wk_state_space()
    Ae, Be, Ce, _ = wk_state_space(WE)
    nw, ne = Aw.shape[0], Ae.shape[0]
    n = 8 + nw + ne
    # 0 s_f, 1 s_r, 2 vz, 3 om, 4 td_f, 5 td_r, 6 vu_f, 7 vu_r (travel = xu - body point)
    A = np.zeros((n, n))
    A[0, 6], A[0, 2], A[0, 3] = 1.0, -1.0, a
    A[1, 7], A[1, 2], A[1, 3] = 1.0, -1.0, -b
    A[4, 6], A[5, 7] = -1.0, -1.0
    A[6, 4], A[7, 5] = v.kt_f / v.mu_f, v.kt_r / v.mu_r
    A[8:8 + nw, 8:8 + nw] = Aw
    A[8 + nw:, 8 + nw:] = Ae
    d_heave = np.array([1 / m, 1 / m])
    d_pitch = np.array([-a / I, b / I])
    d_seat = d_heave - v.seat * d_pitch
    B = np.zeros((n, 2))
    B[2], B[3] = d_heave, d_pitch
    B[6, 0], B[7, 1] = -1 / v.mu_f, -1 / v.mu_r
    B[8:8 + nw] = Bw @ d_seat[None, :]
    B[8 + nw:] = Be @ d_pitch[None, :]
    e = np.eye(n)
    zero, z2 = np.zeros(n), np.zeros(2)
    outputs = {"acc_wk": (np.r_[np.zeros(8), Cw[0], np.zeros(ne)], z2),
               "pitch_we": (np.r_[np.zeros(8 + nw), Ce[0]], z2),
               "acc": (zero, d_seat), "pitch_acc": (zero, d_pitch), "heave_acc": (zero, d_heave),
               "dtl_f": (v.kt_f * e[4], z2), "dtl_r": (v.kt_r * e[5], z2),
               "sws_f": (e[0], z2), "sws_r": (e[1], z2),
               "tire_deflection_f": (e[4], z2), "tire_deflection_r": (e[5], z2),
               "force_f": (zero, np.array([1.0, 0.0])), "force_r": (zero, np.array([0.0, 1.0]))}
    return {"A": A, "B": B, "G": [(e[4], 0.0), (e[5], v.wheelbase / road.speed)], "q": q,
            "outputs": outputs, "vehicle": v}


def _quarter(vehicle, road):
    """:func:`design.optimize.limits.active_quarter_car` in the form of
    :func:`active_half_car` (one kick, ``d`` of shape (1,))."""
    sys = limits.active_quarter_car(vehicle, road)
    return {**sys, "G": [(sys["G"][:, 0], 0.0)],
            "outputs": {k: (c, np.atleast_1d(d)) for k, (c, d) in sys["outputs"].items()}}


def _phi(x):
    """:math:`(e^x - 1)/x`, elementwise, accurate near 0 (Re x <= 0 expected)."""
    small = np.abs(x) < 1e-4
    xs = np.where(small, 1.0, x)
    return np.where(small, 1 + x / 2 + x * x / 6, (np.exp(x) - 1) / xs)


def _dd(x, y, length):
    r""":math:`f[x, y] = \int_0^\ell e^{x t} e^{y(\ell - t)} dt` of :math:`f(s) = e^{s\ell}`,
    elementwise and stable (factored by the exponential of larger real part)."""
    big = np.where(x.real >= y.real, x, y)
    small = np.where(x.real >= y.real, y, x)
    return length * np.exp(big * length) * _phi((small - big) * length)


def _dd2(lam, d1, length):
    r""":math:`f[\lambda_k, \lambda_m, \lambda_l]` over all triples, the second divided
    difference of :math:`f(s) = e^{s\ell}`, i.e.
    :math:`\int_{t_1 + t_2 + t_3 = \ell} e^{\lambda_k t_1 + \lambda_m t_2 + \lambda_l t_3}`,
    from the first ``d1`` (:math:`f[\lambda_k, \lambda_l]`): the two farthest points'
    difference quotient where they lie more than :math:`1/\ell` apart, else the
    Taylor series about the three points' mean (20 terms: the scaled points within 1
    of it)."""
    n = len(lam)
    k, m, l = np.meshgrid(*(np.arange(n),) * 3, indexing="ij")
    dkm, dml, dkl = (abs(lam[a] - lam[b]) for a, b in ((k, m), (m, l), (k, l)))
    kl = (dkl >= dkm) & (dkl >= dml)
    km = ~kl & (dkm >= dml)
    p = np.where(kl | km, k, m)                     # (p, r) the farthest pair, q the third
    q = np.where(kl, m, np.where(km, l, k))
    r = np.where(kl, l, np.where(km, m, l))
    far = abs(lam[p] - lam[r]) * length > 1.0
    out = np.empty((n, n, n), complex)
    p, q, r = p[far], q[far], r[far]
    out[far] = (d1[p, q] - d1[q, r]) / (lam[p] - lam[r])
    near = ~far
    x, y, z = (lam[i[near]] * length for i in (k, m, l))
    mu = (x + y + z) / 3
    a, b, c = x - mu, y - mu, z - mu
    h1 = h2 = h3 = np.ones_like(mu)                 # complete homogeneous polynomials
    series, fact = 0.5 * h3, 2.0
    for j in range(1, 21):
        h1 = a * h1
        h2 = h1 + b * h2
        h3 = h2 + c * h3
        fact *= j + 2
        series = series + h3 / fact
    out[near] = length ** 2 * np.exp(mu) * series
    return out


class _Loop:
    r"""The closed loop :math:`A_c = V \Lambda V^{-1}` in its eigenbasis.

    Vectors (states) are taken to :math:`\hat z = V^{-1} z`, covectors (:math:`\psi`) to
    :math:`\hat\psi = V^T \psi`: then :math:`e^{A_c t}` and :math:`e^{A_c^T t}` are both
    :math:`e^{\Lambda t}`, every Lyapunov equation is elementwise, and a perturbation
    :math:`dA_c` is :math:`\Delta = V^{-1} dA_c V` (on covectors :math:`\Delta^T`)."""

    def __init__(self, Ac):
        lam, V = np.linalg.eig(Ac)
        cond = np.linalg.cond(V)
        if cond > 1e10:
            raise ValueError("preview: the closed loop's eigenvectors are ill-conditioned "
                             f"(cond {cond:.2g}); no accurate energies")
        self.lam, self.V, self.Vi = lam, V, np.linalg.inv(V)
        self.sum = lam[:, None] + lam[None, :]
        self._d1, self._d2 = {}, {}

    def form(self, F):
        """A quadratic form on states (stacks): :math:`V^T F V`."""
        return cmul(cmul(self.V.T, F), self.V)

    def coform(self, F):
        """A quadratic form on covectors: :math:`V^{-1} F V^{-T}`."""
        return cmul(cmul(self.Vi, F), self.Vi.T)

    def mixed(self, F):
        """A bilinear form, state by covector: :math:`V^T F V^{-T}`."""
        return cmul(cmul(self.V.T, F), self.Vi.T)

    def lyap(self, F):
        r""":math:`\Lambda P + P \Lambda + F = 0`, elementwise."""
        return -F / self.sum

    def d1(self, length):
        """:math:`f[\\lambda_k, \\lambda_l]` of :math:`e^{s\\,\\ell}` (cached by length)."""
        if length not in self._d1:
            self._d1[length] = _dd(self.lam[:, None], self.lam[None, :], length)
        return self._d1[length]

    def d2(self, length):
        """:math:`f[\\lambda_k, \\lambda_m, \\lambda_l]` (cached by length)."""
        if length not in self._d2:
            self._d2[length] = _dd2(self.lam, self.d1(length), length)
        return self._d2[length]


def _segments(kicks):
    """The segments of one impulse between events (a kick known, a kick felt):
    ``(length, felt, ahead)``, the kicks felt at its start and ``[(kick, lead)]`` the
    known kicks still to come at its end, ``lead`` s after it (none on the last,
    infinite segment)."""
    events = sorted({t for _, th, tk in kicks for t in (th, tk)})
    out = []
    for t_s, t_e in zip(events, events[1:] + [math.inf]):
        felt = [i for i, (_, th, _) in enumerate(kicks) if th == t_s]
        ahead = [(i, th - t_e) for i, (_, th, tk) in enumerate(kicks)
                 if math.isfinite(t_e) and tk <= t_s and th >= t_e]
        out.append((t_e - t_s, felt, ahead))
    return out


def _quad(F, a, b=None):
    """:math:`a^T F b` over stacks (broadcast) of ``F`` (..., n, n) and vectors (..., n)."""
    b = a if b is None else b
    return (a * (F @ b[..., None])[..., 0]).sum(-1)


def _through(d2, P):
    """:math:`Z_{iml} = \\sum_k P_{ikm}\\, d2_{kml}` (a matrix product per ``m``)."""
    Z = cmul(P.transpose(2, 0, 1), d2.transpose(1, 0, 2))         # (m, i, l)
    return Z.transpose(1, 0, 2)


def _pair(Z, R):
    """:math:`\\sum_{ml} Z_{iml} R_{jml}`."""
    return cmul(Z.reshape(len(Z), -1), R.reshape(len(R), -1).T)


class _Impulse:
    r"""The mean squares of quadratic forms of :math:`(z, u)` under one linear feedback
    against a white road's kicks (module docstring, section 2), and, for the LQ optimum
    whose weights are those forms, their exact derivatives in the weights (section 4).

    Parameters
    ----------
    sys : dict
        :func:`active_half_car` or :func:`_quarter` (``A``, ``B``, ``q``).
    rows : numpy.ndarray, shape (k, n + m)
        Outputs :math:`y_o = r_o (z, u)`.
    weights : numpy.ndarray, shape (J, k)
        The forms :math:`\Pi_j = \sum_o W_{jo} r_o^T r_o`: the mean squares
        :math:`E[(z, u)^T \Pi_j (z, u)]` are reported.
    kicks : sequence of (g, t_hit, t_known)
        Each kick of one impulse (:func:`kick_variances`).
    K : numpy.ndarray, shape (m, n)
        The feedback ``u = -K z - R^{-1} B' psi``.
    lq : (X, R), optional
        The Riccati solution and the force weight of the LQ problem whose gain is
        ``K`` (needed by :meth:`jacobian`).
    anticipate : bool
        Whether the control anticipates the known kicks (``psi``, with ``lq``), or
        ``psi = 0``.
    """

    def __init__(self, sys, rows, weights, kicks, K, lq=None, anticipate=True):
        A, B = sys["A"], sys["B"]
        n, m = B.shape
        self.sys, self.kicks, self.K, self.lq = sys, kicks, K, lq
        self.rows, self.W = rows, weights = np.asarray(rows, float), np.asarray(weights, float)
        self.anticipate = anticipate and lq is not None
        self.loop = L = _Loop(A - B @ K)
        self.T = T = np.vstack([np.eye(n), -K])
        self.N = cmul(rows @ T, L.V)                # the outputs' rows on modal states
        self.Qt = self.outer(self.N)
        self.Oh = L.lyap(self.Qt)                   # the Gramians of the forms, modal
        self.g = [cmul(L.Vi, g[:, None])[:, 0] for g, _, _ in kicks]
        if self.anticipate:
            X, R = lq
            # (z, u) = -Xi psi: Xi V^-T column by column from the open loop's resolvent
            # at s = -lambda_l (no cancellation of the feedback's and the feed-forward's
            # large parts under a cheap force, unlike U - T Y)
            self.bh = cmul(L.Vi, B)                                # b_l: rows of V^-1 B
            self.M = -L.lam[:, None, None] * np.eye(n) - A         # s_l I - A, s_l = -lam_l
            self.Gs = np.linalg.solve(self.M, B.astype(complex))   # (s_l I - A)^-1 B
            self.Fs = np.linalg.inv(np.eye(m) + K @ self.Gs)       # (I + K (sI - A)^-1 B)^-1
            phi = (self.Fs @ np.linalg.solve(R, self.bh.T).T[:, :, None])[..., 0]
            self.y = (self.Gs @ phi[:, :, None])[..., 0].T         # Y V^-T, column l
            self.Yh = cmul(L.Vi, self.y)
            self.Y = cmul(self.y, L.V.T).real
            self.Lr = -cmul(rows, np.vstack([self.y, phi.T]))      # ... on modal covectors
            self.Ct, self.Lt = self.outer(self.N, self.Lr), self.outer(self.Lr)
            self.h = [cmul(L.V.T, (X @ g)[:, None])[:, 0] for g, _, _ in kicks]
        self.path = []                              # (length, alpha, beta) per segment
        E = np.zeros(len(weights))
        z = np.zeros(n, complex)
        for length, felt, ahead in _segments(kicks):
            z = z + sum(self.g[i] for i in felt)
            if not math.isfinite(length):
                E += _quad(self.Oh, z).real
                self.path.append((length, z, None))
                break
            beta = None
            if self.anticipate and ahead:
                beta = sum(np.exp(L.lam * lead) * self.h[i] for i, lead in ahead)
            e = np.exp(L.lam * length)
            if beta is None:
                alpha, z_end = z, e * z
            else:
                alpha = z + self.Yh @ (e * beta)
                z_end = e * alpha - self.Yh @ beta
            grow = length * _phi(L.sum * length)    # int_0^l e^{(lk + ll) t} dt
            E += _quad(self.Qt * grow, alpha).real
            if beta is not None:
                E += (2 * _quad(self.Ct * L.d1(length), alpha, beta)
                      + _quad(self.Lt * grow, beta)).real
            self.path.append((length, alpha, beta))
            z = z_end
        self.mean_squares = sys["q"] * E

    def outer(self, a, b=None, W=None):
        """The forms :math:`\\sum_o W_{jo} a_o b_o^T` (from the rows: accurate where
        the eigenbasis is ill-conditioned, unlike a transformed form)."""
        b = a if b is None else b
        W = self.W if W is None else W
        return (a.swapaxes(-1, -2)[..., None, :, :] * W[:, None, :]) @ b[..., None, :, :]

    def jacobian(self):
        r""":math:`\partial m_j / \partial \rho_i` of the LQ optimum whose weights
        :math:`\rho_i` are on the forms :math:`\Pi_i` (``K``, ``lq`` its gain and
        Riccati solution; module section 4): exact, in the one eigenbasis."""
        sys, L, T, K, W = self.sys, self.loop, self.T, self.K, self.W
        B = sys["B"]
        n, k = B.shape[0], len(W)
        X, R = self.lq
        P = np.einsum("io,ok,ol->ikl", W, self.rows, self.rows)      # Pi_i
        O = cmul(cmul(L.Vi.T, self.Oh), L.Vi).real  # dX/drho_i: the Gramians (section 4)
        dK = np.linalg.solve(R, B.T @ O + P[:, n:, :n] - P[:, n:, n:] @ K)
        D = -cmul(cmul(L.Vi, B), cmul(dK, L.V))     # Delta_i = V^-1 dAc V
        DT = D.transpose(0, 2, 1)
        dT = np.concatenate([np.zeros((k, n, n)), -dK], axis=1)
        dN = cmul(self.rows @ dT, L.V)
        dQt = self.outer(dN, self.N) + self.outer(self.N, dN)
        dOh = L.lyap(DT[:, None] @ self.Oh[None] + self.Oh[None] @ D[:, None] + dQt)
        if self.anticipate:
            # the columns of (dY, dGamma) V^-T (section 4): no large parts cancel
            dRb = -np.linalg.solve(R, P[:, n:, n:] @ np.linalg.solve(R, self.bh.T))
            c = cmul(self.Y @ dK.transpose(0, 2, 1), self.bh.T)    # Y dK' b_l
            w = np.linalg.solve(self.M, c.transpose(2, 1, 0)).transpose(2, 1, 0)
            dgam = np.einsum("lab,ibl->ial", self.Fs, cmul(dK, self.y) - dRb - cmul(K, w))
            dy = -np.einsum("lna,ial->inl", self.Gs, dgam) - w
            dYh = cmul(L.Vi, dy)
            dLr = cmul(self.rows, np.concatenate([-dy, dgam], axis=1))
            dCt = self.outer(dN, self.Lr) + self.outer(self.N, dLr)
            dLt = self.outer(dLr, self.Lr) + self.outer(self.Lr, dLr)
            Wh = L.lyap(self.Lt)
            dWh = L.lyap(D[:, None] @ Wh[None] + Wh[None] @ DT[:, None] + dLt)
            dh = [cmul(self.Oh, g[:, None])[..., 0] for g in self.g]  # V' dX g
        dE = np.zeros((k, k), complex)
        dz = np.zeros((k, n), complex)
        for (length, felt, ahead), (_, alpha, beta) in zip(_segments(self.kicks), self.path):
            if not math.isfinite(length):
                z = alpha
                dE += 2 * _quad(self.Oh, dz[:, None], z) + _quad(dOh, z)
                break
            e = np.exp(L.lam * length)
            d1 = L.d1(length)
            dbeta = None
            if beta is not None:
                dbeta = sum(np.exp(L.lam * lead) * dh[k] + (DT * L.d1(lead)) @ self.h[k]
                            for k, lead in ahead)
                dalpha = (dz + dYh @ (e * beta)
                          + (self.Yh @ ((DT * d1) @ beta + e * dbeta)[..., None])[..., 0])
                dz_end = ((D * d1) @ alpha + e * dalpha - dYh @ beta
                          - (self.Yh @ dbeta[..., None])[..., 0])
            else:
                dalpha, dz_end = dz, (D * d1) @ alpha + e * dz
            grow = length * _phi(L.sum * length)
            ae, da_e = e * alpha, (D * d1) @ alpha  # the free part at the end, its tangent
            # forward: alpha' Qt*grow alpha = alpha' Oh alpha - (e alpha)' Oh (e alpha)
            dE += (2 * _quad(self.Qt * grow, dalpha[:, None], alpha)
                   + _quad(dOh, alpha) - _quad(dOh, ae)
                   - 2 * _quad(self.Oh, da_e[:, None], ae))
            if beta is not None:
                be, db_e = e * beta, (DT * d1) @ beta
                G = self.Ct * d1
                d2 = L.d2(length)
                # the exponentials' own change: sum_kml d2_kml a_k b_l (D_mk C_ml + C_km D_lm)
                fa, fc = _through(d2, alpha[:, None] * DT), _through(d2, alpha[:, None] * self.Ct)
                cross = (_quad(G, dalpha[:, None], beta)
                         + _quad(G, alpha, dbeta[:, None])
                         + _quad(dCt * d1, alpha, beta)
                         + _pair(fa, self.Ct * beta) + _pair(DT * beta, fc))
                dE += (2 * cross
                       + 2 * _quad(self.Lt * grow, dbeta[:, None], beta)
                       + _quad(dWh, beta) - _quad(dWh, be)
                       - 2 * _quad(Wh, db_e[:, None], be))
            dz = dz_end
        return sys["q"] * dE.real.T


def _output_rows(sys):
    """The names of ``sys["outputs"]`` and their rows :math:`(c, d)` on (z, u)."""
    return list(sys["outputs"]), np.array([np.r_[c, d] for c, d in sys["outputs"].values()])


def kick_variances(sys, K, kicks, feedforward=None):
    """Output variances of a linear feedback against a white road's kicks.

    Parameters
    ----------
    sys : dict
        :func:`active_half_car` or the quarter car (``A``, ``B``, ``q``, ``outputs``).
    K : numpy.ndarray, shape (m, n)
        The feedback ``u = -K z - R^{-1} B' psi``.
    kicks : sequence of (g, t_hit, t_known)
        Each kick of one impulse: the state jump, when it is felt and when it
        becomes known (s, from the first time any is known, 0).
    feedforward : (X, R), optional
        The Riccati solution and the force weight of the preview feed-forward
        (None: the kicks are not anticipated, ``psi = 0``).

    Returns
    -------
    dict
        ``{output: variance}`` (SI units squared).
    """
    names, rows = _output_rows(sys)
    impulse = _Impulse(sys, rows, np.eye(len(rows)), kicks, K, feedforward)
    return dict(zip(names, impulse.mean_squares))


def _kicks(sys, preview, mode):
    """The kicks of one impulse and when each is known (section 2)."""
    G = sys["G"]
    if mode == "lookahead":
        return [(g, preview + tau, 0.0) for g, tau in G]
    if mode == "wheelbase":
        return [(g, tau, 0.0) for g, tau in G]
    return [(g, tau, tau) for g, tau in G]


def _lq(sys, form):
    """The LQ gain of the total weight ``form`` on (z, u): ``(X, K, R)``."""
    A, B = sys["A"], sys["B"]
    n = B.shape[0]
    Q, S, R = form[:n, :n], form[:n, n:], form[n:, n:]
    eig = np.linalg.eigvalsh(R)
    if not eig.min() > 1e-12 * max(eig.max(), 0.0):
        raise ValueError("preview_lq: every force must be weighted (an output with d != 0 "
                         "for each input: a half car needs the seat and the pitch "
                         "acceleration, or both forces), else the LQ problem is singular")
    X = care(A, B, Q, R, S)
    K = np.linalg.solve(R, B.T @ X + S.T)
    if np.linalg.eigvals(A - B @ K).real.max() >= 0:
        raise ValueError("preview_lq: the Riccati gain does not stabilise the car")
    return X, K, R


def preview_lq(sys, weights, preview=0.0, mode="lookahead"):
    """The LQ-optimal active suspension with preview and its output variances.

    Parameters
    ----------
    sys : dict
        :func:`active_half_car` or :func:`_quarter`.
    weights : mapping
        ``{output: weight}`` on the mean squares of ``sys["outputs"]``; the
        force must be weighted (an output with ``d != 0``), the working space
        too.
    preview : float
        Look-ahead :math:`t_p`, s (>= 0; ``mode="lookahead"``).
    mode : {"lookahead", "wheelbase", "none"}
        :data:`MODES`.

    Returns
    -------
    (dict, numpy.ndarray, numpy.ndarray, float)
        The variances, ``K``, ``X`` and the LQ cost (the weighted sum of the
        variances).
    """
    if mode not in MODES:
        raise ValueError(f"mode = {mode!r}: choose from {', '.join(MODES)}")
    if not (is_real(preview) and math.isfinite(preview) and preview >= 0):
        raise ValueError(f"preview = {preview!r} s must be a finite number >= 0")
    names, rows = _output_rows(sys)
    w = np.array([weights.get(k, 0.0) for k in names])
    X, K, R = _lq(sys, (rows.T * w) @ rows)
    impulse = _Impulse(sys, rows, np.eye(len(rows)), _kicks(sys, preview, mode), K, (X, R),
                       mode != "none")
    var = dict(zip(names, impulse.mean_squares))
    cost = sum(w * var[k] for k, w in weights.items())
    return var, K, X, float(cost)


def _half_weights(rho):
    """The half car's LQ weights for the search's ``rho`` on the quarter-car names:
    ``acc_wk`` the total value (seat Wk and 0.16 pitch We), ``acc`` the same
    unweighted, ``dtl`` and ``sws`` the mean over the two axles."""
    k2 = PITCH_FACTOR ** 2
    w = {}
    for key, value in rho.items():
        parts = {"acc_wk": (("acc_wk", 1.0), ("pitch_we", k2)), "acc": (("acc", 1.0),
                 ("pitch_acc", k2)), "dtl": (("dtl_f", 0.5), ("dtl_r", 0.5)),
                 "sws": (("sws_f", 0.5), ("sws_r", 0.5))}[key]
        for name, share in parts:
            w[name] = w.get(name, 0.0) + value * share
    return w


def _half_view(var):
    """Half-car variances as RMS values under the quarter-car names the search reads
    (``acc_wk_rms`` = ``av_rms``, ``acc_rms`` = ``av_unweighted_rms``, ``dtl_rms`` and
    ``sws_rms`` over both axles) and the half car's own."""
    k2 = PITCH_FACTOR ** 2
    rms = {f"{k}_rms": math.sqrt(max(v, 0.0)) for k, v in var.items()}
    rms["av_rms"] = math.sqrt(max(var["acc_wk"] + k2 * var["pitch_we"], 0.0))
    rms["av_unweighted_rms"] = math.sqrt(max(var["acc"] + k2 * var["pitch_acc"], 0.0))
    rms["seat_acc_wk_rms"], rms["seat_acc_rms"] = rms["acc_wk_rms"], rms["acc_rms"]
    rms["acc_wk_rms"], rms["acc_rms"] = rms["av_rms"], rms["av_unweighted_rms"]
    for name in ("dtl", "sws", "tire_deflection"):
        rms[f"{name}_rms"] = math.sqrt(max((var[f"{name}_f"] + var[f"{name}_r"]) / 2, 0.0))
    rms["travel_rms"] = rms["sws_rms"]
    return rms


class PreviewFamily:
    r"""The preview LQ optima of one car, as the search of
    :func:`design.optimize.limits.limit` takes them (its ``family``).

    Weights ``rho`` on the normalised mean squares :math:`(y_i / r_i)^2` of
    ``names`` (the quarter-car names; on a half car ``acc_wk`` is the total
    value, ``acc`` its unweighted form, ``dtl`` and ``sws`` the means over the
    axles: :func:`_half_weights`). :meth:`hessian`,
    :math:`\partial n / \partial \rho`, is exact (module section 4). ``convex``
    (False for ``mode="none"``) and ``resolution`` (the relative rounding of the
    mean squares with anticipation, 1e-13) tell the search how to treat it.

    Parameters
    ----------
    vehicle : models.vehicles.Vehicle or models.vehicles.HalfCar
    road : models.road.RandomRoad
    names, scales : sequence
        As :func:`~design.optimize.limits.limit` passes them.
    preview : float
        Look-ahead, s.
    mode : str
        :data:`MODES`.
    """

    def __init__(self, vehicle, road, names, scales, preview=0.0, mode="lookahead"):
        self.half = isinstance(vehicle, HalfCar)
        self.sys = active_half_car(vehicle, road) if self.half else _quarter(vehicle, road)
        self.names, self.scales = list(names), np.asarray(scales, float)
        self.preview, self.mode = preview, mode
        self.kicks = _kicks(self.sys, preview, mode)
        self.convex = mode != "none"      # a memoryless gain: a non-convex family
        self.resolution = 1e-13 if preview > 0 or self.half else 0.0
        outputs, rows = _output_rows(self.sys)
        share = [(_half_weights if self.half else dict)({name: 1 / r ** 2})
                 for name, r in zip(self.names, self.scales)]
        used = [i for i, o in enumerate(outputs) if any(o in s for s in share)]
        self.rows = rows[used]                        # the outputs the names weigh
        self.W = np.array([[s.get(outputs[i], 0.0) for i in used] for s in share])
        self.count = 0

    def _solve(self, rho):
        """``(rms, K, X, cost)`` at mean-square weights ``rho`` (SI, by name)."""
        weights = _half_weights(rho) if self.half else rho
        var, K, X, cost = preview_lq(self.sys, weights, self.preview, self.mode)
        if self.half:
            return _half_view(var), K, X, cost
        rms = {f"{k}_rms": math.sqrt(max(v, 0.0)) for k, v in var.items()}
        rms["travel_rms"] = rms["sws_rms"]
        return rms, K[0], X, cost

    def point(self, rho):
        """``{"rho", "n", "impulse"}``: the normalised mean squares at weights ``rho``."""
        rho = np.asarray(rho, float)
        self.count += 1
        X, K, R = _lq(self.sys, (self.rows.T * (rho @ self.W)) @ self.rows)
        impulse = _Impulse(self.sys, self.rows, self.W, self.kicks, K, (X, R),
                           self.mode != "none")
        return {"rho": rho, "n": impulse.mean_squares, "impulse": impulse}

    def hessian(self, pt):
        r""":math:`H_{ij} = \partial n_i / \partial \rho_j` at ``pt``: exact; symmetric
        (the Hessian of the LQ cost) but for ``mode="none"``, whose gain is optimal
        for no problem with these kicks."""
        return pt["impulse"].jacobian()

    def result(self, rho):
        """The design at mean-square weights ``rho`` (SI, by name), an
        :class:`~design.optimize.limits.LQResult` (its ``P`` None)."""
        rms, K, X, cost = self._solve(rho)
        return LQResult(K, X, None, rms, cost, dict(rho))


def half_car_reference(vehicle, road):
    """The passive half car's stationary criteria under the names of the search.

    Parameters
    ----------
    vehicle : models.vehicles.HalfCar or str
    road : models.road.RandomRoad

    Returns
    -------
    dict
        ``acc_wk_rms`` (= the ISO total value ``av_rms``), ``acc_rms`` (=
        ``av_unweighted_rms``), ``dtl_rms``, ``sws_rms`` (RMS over both axles)
        of :class:`design.evaluate.delayed.DelayedStationary` at the
        vehicle's reference struts.
    """
    from models.half_car import half_car
    from design.evaluate.delayed import DelayedStationary
    car = half_car("passive", vehicle=half_car_vehicle(vehicle))
    crit = DelayedStationary(car, road).criteria(car.p())
    return {"acc_wk_rms": crit["av_rms"], "acc_rms": crit["av_unweighted_rms"],
            "dtl_rms": crit["dtl_rms"], "sws_rms": crit["sws_rms"], "av_rms": crit["av_rms"]}


def preview_limit(vehicle, road, weights, preview=0.0, mode="lookahead", reference=None,
                  sws_max=None, acc_max=None, **kw):
    """The lowest passive-normalised cost of any active suspension with preview.

    :func:`design.optimize.limits.limit` with the preview LQ as its solver
    (the same search, the same limits): ``preview = 0`` on a quarter car is
    the no-preview limit; on a half car ``mode="wheelbase"`` (or a look-ahead
    of 0) is the limit of any causal half car.

    Parameters
    ----------
    vehicle : models.vehicles.Vehicle, models.vehicles.HalfCar or str
        A quarter car (a name of :data:`models.vehicles.VEHICLES`) or a half car
        (a :class:`~models.vehicles.HalfCar`, or ``"half:<name>"`` of
        :data:`models.vehicles.HALF_CARS`).
    road : models.road.RandomRoad
        With ``f0 = 0``.
    weights : design.problem.cost.Weights
        Quarter car: as for :func:`~design.optimize.limits.limit`; half car: ACC
        is the total value (``measure="av"``; ``"acc_wk"`` is taken as it).
    preview : float
        Look-ahead :math:`t_p`, s (>= 0).
    mode : {"lookahead", "wheelbase", "none"}
        Half car only (:data:`MODES`); a quarter car has one wheel.
    reference : mapping, optional
        The reference criteria (default: the vehicle's passive car,
        :func:`design.optimize.limits.passive_reference` or
        :func:`half_car_reference`).
    sws_max, acc_max : float, optional
        Limits on the RMS working space (m; a half car's over both axles) and
        on the RMS unweighted acceleration (m/s^2; a half car's total value).
    **kw
        ``regularisation``, ``span``, ``floor`` of the search.

    Returns
    -------
    design.optimize.limits.Limit
        ``best.rms`` holds the half car's own criteria too (``av_rms``,
        ``dtl_f_rms``, ...).

    Raises
    ------
    ValueError
        A preview that is negative or not finite, an unknown mode, a road with
        ``f0 > 0``, or what :func:`~design.optimize.limits.limit` refuses.
    """
    from design.problem.cost import Weights
    if road.a != 0:
        raise ValueError(f"preview_limit: the road has f0 = {road.f0:g} Hz; the limit is exact "
                         "for a white road velocity (f0 = 0)")
    half = isinstance(vehicle, HalfCar) or (isinstance(vehicle, str)
                                            and vehicle.startswith("half:"))
    if not half and mode != "lookahead":
        raise ValueError(f"mode = {mode!r} is a half car's: a quarter car has one wheel")
    if not (is_real(preview) and math.isfinite(preview) and preview >= 0):
        raise ValueError(f"preview = {preview!r} s must be a finite number >= 0")
    if mode not in MODES:
        raise ValueError(f"mode = {mode!r}: choose from {', '.join(MODES)}")
    if not half:
        return limits.limit(vehicle, road, weights, reference=reference, sws_max=sws_max,
                            acc_max=acc_max, family=functools.partial(
                                PreviewFamily, preview=preview, mode=mode), **kw)
    car = half_car_vehicle(vehicle[5:] if isinstance(vehicle, str) else vehicle)
    w = Weights(weights.acc, weights.dtl, weights.sws,
                measure="acc_wk" if weights.measure in ("av", "acc_wk") else weights.measure)
    ref = half_car_reference(car, road) if reference is None else {
        **reference, "acc_wk_rms": reference.get("av_rms", reference.get("acc_wk_rms")),
        "acc_rms": reference.get("av_unweighted_rms", reference.get("acc_rms"))}
    return limits.limit(car, road, w, reference=ref, sws_max=sws_max, acc_max=acc_max,
                        family=functools.partial(PreviewFamily, preview=preview, mode=mode),
                        **kw)
