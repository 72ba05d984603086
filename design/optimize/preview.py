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
:math:`A_c` every energy is a sum of divided differences of exponentials. At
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
memoryless gain is a non-convex restriction): its search ends at a (KKT)
point of that family, a controller, not a limit. On a half car the cost's ACC is the ISO 2631-1 total
value ``av`` of the seat (vertical :math:`W_k`, pitch :math:`W_e` times
0.40 m/rad), DTL and SWS the RMS over both axles, normalised by the passive
half car; the acceleration limit is on the unweighted total value (the force
level), as the quarter car's is on the unweighted body acceleration.
"""

import functools
import math

import numpy as np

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
    r""":math:`\int_0^\ell e^{x t} e^{y(\ell - t)} dt = (e^{x\ell} - e^{y\ell})/(x - y)`,
    elementwise and stable (factored by the exponential of larger real part)."""
    big = np.where(x.real >= y.real, x, y)
    small = np.where(x.real >= y.real, y, x)
    return length * np.exp(big * length) * _phi((small - big) * length)


class _Modal:
    """The closed loop :math:`A_c` in its eigenbasis and the energies of its outputs."""

    def __init__(self, Ac, N, P, M2):
        lam, V = np.linalg.eig(Ac)
        if np.linalg.cond(V) > 1e10:
            raise ValueError("preview: the closed loop's eigenvectors are ill-conditioned "
                             f"(cond {np.linalg.cond(V):.2g}); no accurate energies")
        self.lam, self.V, self.Vi = lam, V, np.linalg.inv(V)
        self.VT, self.ViT = V.T, self.Vi.T
        # A_c Y + Y A_c' + M2 = 0, A_c' = V^-T lam V^T
        Mh = cmul(cmul(self.Vi, M2), self.ViT)
        self.Yh = -Mh / (lam[:, None] + lam[None, :])           # Y = V Yh V^T
        self.Y = cmul(cmul(V, self.Yh), self.VT).real
        self.n_ = cmul(N, V)                                     # N e^{A_c t} = n e^{lam t} Vi
        self.l_ = cmul(P - N @ self.Y, self.ViT)                 # L e^{A_c'(l-t)} = l e V^T

    def propagate(self, x, t):
        """:math:`e^{A_c t} x`."""
        return cmul(self.V, (np.exp(self.lam * t) * cmul(self.Vi, x[:, None])[:, 0])[:, None]
                     )[:, 0].real

    def propagate_t(self, x, t):
        """:math:`e^{A_c^T t} x`."""
        return cmul(self.ViT, (np.exp(self.lam * t) * cmul(self.VT, x[:, None])[:, 0])[
            :, None])[:, 0].real

    def segment(self, z0, psi_e, length):
        """Energies of every output over one segment of ``length`` s, and the end state.

        On it :math:`\\psi(t) = e^{A_c^T(\\ell - t)}\\psi_e`; ``length`` inf: the
        last segment (``psi_e`` must be 0)."""
        lam = self.lam
        if not np.isfinite(length):
            a = cmul(self.Vi, z0[:, None])[:, 0]
            c = self.n_ * a[None, :]                              # (ny, n)
            E = (c[:, :, None] * c.conj()[:, None, :] / -(lam[:, None] + lam.conj()[None, :])
                 ).sum(axis=(1, 2)).real
            return E, None
        alpha = z0 + self.Y @ self.propagate_t(psi_e, length)
        a = cmul(self.Vi, alpha[:, None])[:, 0]
        bt = cmul(self.VT, psi_e[:, None])[:, 0]
        ca = self.n_ * a[None, :]                                 # terms e^{lam t}
        cb = self.l_ * bt[None, :]                                # terms e^{lam (l - t)}
        lk, lm = lam[:, None], lam.conj()[None, :]
        I_aa = length * _phi((lk + lm) * length)                  # int e^{(lk + lm) t}
        I_bb = I_aa                                               # int e^{(lk + lm)(l - t)}
        I_ab = _dd(lk, lm, length)                                # int e^{lk t} e^{lm (l - t)}
        quad = lambda u, w, Im: (u[:, :, None] * w.conj()[:, None, :] * Im[None]).sum(
            axis=(1, 2)).real
        E = quad(ca, ca, I_aa) + quad(cb, cb, I_bb) + 2 * quad(ca, cb, I_ab)
        z_end = self.propagate(alpha, length) - self.Y @ psi_e
        return E, z_end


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
    A, B, q = sys["A"], sys["B"], sys["q"]
    names = list(sys["outputs"])
    C = np.array([sys["outputs"][k][0] for k in names])
    D = np.array([sys["outputs"][k][1] for k in names])
    Ac = A - B @ K
    N = C - D @ K
    if feedforward is None:
        P, M2, X = np.zeros((len(names), A.shape[0])), np.zeros_like(A), None
    else:
        X, R = feedforward
        Ri_Bt = np.linalg.solve(R, B.T)
        P, M2 = -D @ Ri_Bt, B @ Ri_Bt
    modal = _Modal(Ac, N, P, M2)
    events = sorted({t for _, th, tk in kicks for t in (th, tk)})
    z = np.zeros(A.shape[0])
    E = np.zeros(len(names))
    for t_s, t_e in zip(events, events[1:] + [math.inf]):
        for g, th, _ in kicks:
            if th == t_s:
                z = z + g
        psi = np.zeros(A.shape[0])
        if X is not None and np.isfinite(t_e):  # the known kicks still to come
            for g, th, tk in kicks:
                if tk <= t_s and th >= t_e:
                    psi = psi + modal.propagate_t(X @ g, th - t_e)
        e, z = modal.segment(z, psi, t_e - t_s)
        E += e
    return dict(zip(names, q * E))


def _kicks(sys, preview, mode):
    """The kicks of one impulse and when each is known (section 2)."""
    G = sys["G"]
    if mode == "lookahead":
        return [(g, preview + tau, 0.0) for g, tau in G]
    if mode == "wheelbase":
        return [(g, tau, 0.0) for g, tau in G]
    return [(g, tau, tau) for g, tau in G]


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
    if not (isinstance(preview, (int, float)) and math.isfinite(preview) and preview >= 0):
        raise ValueError(f"preview = {preview!r} s must be finite and >= 0")
    A, B = sys["A"], sys["B"]
    n, mu = B.shape
    Q, S, R = np.zeros((n, n)), np.zeros((n, mu)), np.zeros((mu, mu))
    for name, w in weights.items():
        c, d = sys["outputs"][name]
        Q += w * np.outer(c, c)
        S += w * np.outer(c, d)
        R += w * np.outer(d, d)
    eig = np.linalg.eigvalsh(R)
    if not eig.min() > 1e-12 * max(eig.max(), 0.0):
        raise ValueError("preview_lq: every force must be weighted (an output with d != 0 "
                         "for each input: a half car needs the seat and the pitch "
                         "acceleration, or both forces), else the LQ problem is singular")
    X = care(A, B, Q, R, S)
    K = np.linalg.solve(R, B.T @ X + S.T)
    if np.linalg.eigvals(A - B @ K).real.max() >= 0:
        raise ValueError("preview_lq: the Riccati gain does not stabilise the car")
    var = kick_variances(sys, K, _kicks(sys, preview, mode), None if mode == "none" else (X, R))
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
    :math:`\partial n / \partial \rho`, by central differences of
    :meth:`point` in :math:`\ln \rho` (step ``1e-4``): it steers the search's
    Newton steps; its certificate (KKT) reads the mean squares alone.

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

    STEP = 1e-4

    def __init__(self, vehicle, road, names, scales, preview=0.0, mode="lookahead"):
        self.half = isinstance(vehicle, HalfCar)
        self.sys = active_half_car(vehicle, road) if self.half else _quarter(vehicle, road)
        self.names, self.scales = list(names), np.asarray(scales, float)
        self.preview, self.mode = preview, mode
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
        """``{"rho", "n"}``: the normalised mean squares at weights ``rho``."""
        rho = np.asarray(rho, float)
        self.count += 1
        rms = self._solve(dict(zip(self.names, rho / self.scales ** 2)))[0]
        n = np.array([rms[f"{k}_rms"] ** 2 for k in self.names]) / self.scales ** 2
        return {"rho": rho, "n": n}

    def hessian(self, pt):
        r""":math:`H_{ij} = \partial n_i / \partial \rho_j` at ``pt`` (symmetrised)."""
        rho, h = pt["rho"], self.STEP
        H = np.empty((len(rho), len(rho)))
        for j in range(len(rho)):
            up, down = rho.copy(), rho.copy()
            up[j], down[j] = rho[j] * math.exp(h), rho[j] * math.exp(-h)
            H[:, j] = (self.point(up)["n"] - self.point(down)["n"]) / (2 * h * rho[j])
        return (H + H.T) / 2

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
    if not (isinstance(preview, (int, float)) and math.isfinite(preview) and preview >= 0):
        raise ValueError(f"preview = {preview!r} s must be finite and >= 0")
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
