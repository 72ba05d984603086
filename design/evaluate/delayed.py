r"""The stationary criteria and the stationary start of a car whose rear road is delayed.

A half car (:mod:`models.half_car`) is a linear system with two road inputs,
:math:`\dot x = A x + B_f q_f + B_r q_r`, :math:`y = C x + D_f q_f + D_r q_r`,
the rear road the front's delayed, :math:`q_r(t) = q(t - \tau)`,
:math:`q_f = q` (:mod:`models.wheelbase`), and :math:`q` the road of
:mod:`models.road`, :math:`\dot q = -a q + \sigma w` (white :math:`w` of
two-sided intensity :math:`W`). The delay is not rational, but the stationary
moments are exact in closed form.

**Two copies.** By superposition :math:`x = x^f + x^r`, the responses to each
wheel's road. The rear part is the response to the undelayed road, delayed:
:math:`x^r(t) = y^r(t - \tau)` with :math:`\dot y^r = A y^r + B_r q`. In the
relative coordinates of :mod:`design.evaluate.stationary`,
:math:`e^i = x^i - T_i q` with :math:`T_i = -A^{-1} B_i`, the joint state
:math:`\zeta = (e^f, e^r, q)` is a stationary Gauss-Markov process,

.. math::

    \dot\zeta = A_\zeta \zeta + G w, \quad
    A_\zeta = \begin{pmatrix} A & 0 & a T_f \\ 0 & A & a T_r \\ 0 & 0 & -a
              \end{pmatrix}, \quad
    G = \begin{pmatrix} -T_f\sigma \\ -T_r\sigma \\ \sigma \end{pmatrix},

with covariance :math:`\Pi` (:math:`A_\zeta \Pi + \Pi A_\zeta^T + W G G^T = 0`),
and every output is a sum of the process now and :math:`\tau` ago,
:math:`y(t) = L_0 \zeta(t) + L_\tau \zeta(t - \tau)`,
:math:`L_0 = (C, 0, K_f)`, :math:`L_\tau = (0, C, K_r)`,
:math:`K_i = C T_i + D_i`. A Markov process has
:math:`E[\zeta(t)\zeta(t-\tau)^T] = e^{A_\zeta\tau}\Pi`, so

.. math::

    \mathrm{var}\, y = L_0 \Pi L_0^T + L_\tau \Pi L_\tau^T
                      + 2\, L_0 e^{A_\zeta \tau} \Pi L_\tau^T .

For :math:`a = 0` (the random-walk road) :math:`q` is not stationary and leaves
the state, :math:`\zeta = (e^f, e^r)`; an output whose static response to a
uniform road height vanishes, :math:`K_f + K_r = 0` (accelerations, travels,
tyre loads, pitch), is :math:`y = C e^f(t) + C e^r(t - \tau) + K_f \Delta q`
with the road's rise over the wheelbase :math:`\Delta q = q(t) - q(t-\tau)`,
:math:`\mathrm{var}\,\Delta q = \sigma^2 W \tau`, uncorrelated with
:math:`e^r(t-\tau)` and with
:math:`\mathrm{cov}(e^f(t), \Delta q) = -\sigma^2 W \int_0^\tau e^{A u}\,du\, T_f`;
the others (heave, wheel positions) have no stationary RMS (``inf``).

**In the eigenbasis** :math:`A = V \Lambda V^{-1}` everything is explicit:
:math:`A_\zeta` has the eigenvalues of :math:`A` twice and :math:`-a`, with
eigenvectors :math:`(v, 0, 0)`, :math:`(0, v, 0)` and
:math:`(w_f, w_r, 1)`, :math:`w_i = -a (A + aI)^{-1} T_i`; the Lyapunov
solution is :math:`\tilde\Pi_{kl} = -W \tilde g_k \bar{\tilde g}_l / (\mu_k +
\bar\mu_l)` and :math:`e^{A_\zeta\tau}` is :math:`e^{\mu_k \tau}` on the
diagonal. One eigen-decomposition per design, batched over designs in numpy:
no quadrature, no truncation. Checked per design: stability, the residual of
the Lyapunov equation in the original coordinates, non-negative variances.
The reference this is tested against is the frequency-domain integral
:math:`\frac1\pi\int_0^\infty |H_f(j\omega) + H_r(j\omega)e^{-j\omega\tau}|^2
\frac{\sigma^2 W}{\omega^2 + a^2}\,d\omega` by adaptive quadrature, and the
Padé approximation of :func:`models.wheelbase.pade_delayed` converging to it.

**The stationary start** (:class:`DelayedStart`). A simulation from
:math:`t = 0` has the rear wheel run over the road behind the front wheel,
:math:`q(s)`, :math:`-\tau \le s \le 0`, which the car's state at
:math:`t = 0` has already felt at the front. With the road drawn
(:func:`models.wheelbase.road_behind`, :math:`D = \lceil\tau/\Delta t\rceil`
samples from :math:`s_0 = -D\Delta t`), the start is exact: :math:`\zeta(s_0)`
from its stationary distribution given :math:`q(s_0)`, then
:math:`x^f(0)` from :math:`x^f(s_0)` through the front road behind the wheel
(linear between samples, exactly integrated in the eigenbasis), and
:math:`x^r(0) = y^r(-\tau)` from :math:`y^r(s_0)` over :math:`s_0 \le s \le
-\tau`: :math:`x(0) = x^f(0) + y^r(-\tau)`. The normals: ``1 + 2 nx`` of
:func:`design.evaluate.start.start_normals` (the first for the road, as for a
quarter car).

**A semi-active strut** (:mod:`models.semi_active`) is not linear: its car is
started as the semi-active quarter car is
(:class:`design.evaluate.start.CompanionStart`). The half car's
:attr:`~models.model.Model.companion` has each semi-active strut replaced by
the passive strut at the law's reference coefficient
(:attr:`models.strut.Strut.companion`); its exact delayed start, from the
first ``1 + 2 n_c`` normals of the seed, is embedded into the car's states
(the valve at the reference coefficient, the velocity estimate at the body
point's velocity, the law's states at 0). A constant law is then started
exactly stationary (it is the passive car); another law from the linear car
at mid range, and a warm-up removes the rest of the transient
(:func:`design.optimize.semi_active.warmed`).
"""

import casadi as ca
import numpy as np

from models.weighting import with_wk
from models.wheelbase import rear_delay

from design.evaluate.start import psd_sqrt, sample_callback
from design.evaluate.stationary import (RESIDUAL_TOL, continuous_stability, criteria_rows,
                                        linear_outputs)

__all__ = ["DelayedStationary", "DelayedStart"]


class _Linearised:
    """``p -> (A, B, C, D)`` of a two-input model at rest, batched over designs."""

    def __init__(self, model):
        from models.semi_active import is_semi_active
        if is_semi_active(model):
            raise ValueError(f"model {model.name!r} has a semi-active strut and no companion "
                             "(Model.companion): it has no stationary solution, and its start "
                             "needs the linear car at the damper's reference coefficient")
        if model.nu != 2:
            raise ValueError(f"model {model.name!r} has {model.nu} road inputs: a delayed "
                             "rear road needs two (front, rear)")
        x, u = ca.SX.sym("x", model.nx), ca.SX.sym("u", 2)
        p = ca.SX.sym("p", len(model.parameters))
        xdot, y = model.f(x, u, p)
        zero = ca.vertcat(x, u)
        jac = [ca.substitute(ca.jacobian(e, v), zero, ca.SX.zeros(model.nx + 2))
               for e in (xdot, y) for v in (x, u)]
        self.f = ca.Function("linearization", [p], jac)
        self.nx, self.ny = model.nx, model.ny

    def __call__(self, P):
        k, n, ny = P.shape[0], self.nx, self.ny
        out = [np.array(m.full()) for m in (self.f if k == 1 else self.f.map(k))(P.T)]
        A, B, C, D = ((M.reshape(M.shape[0], k, -1).transpose(1, 0, 2)) for M in out)
        return A, B, C, D


def cmul(a, b):
    """``a @ b`` for stacks of complex (or real) matrices, by real products (the
    complex BLAS product is slow on small stacked matrices)."""
    if not np.iscomplexobj(a):
        return a @ b.real + 1j * (a @ b.imag)
    if not np.iscomplexobj(b):
        return a.real @ b + 1j * (a.imag @ b)
    ar, ai, br, bi = a.real, a.imag, b.real, b.imag
    return (ar @ br - ai @ bi) + 1j * (ar @ bi + ai @ br)


def _basis(A, B, a):
    """The eigenbasis of :math:`A_\\zeta` per design: ``(lam, V, Vi, T, mu, Vz, Viz)``."""
    k, n = A.shape[0], A.shape[1]
    lam, V = np.linalg.eig(A)
    Vi = np.linalg.inv(V)
    T = -np.linalg.solve(A, B)                      # (k, n, 2): T_f, T_r
    m = 2 * n + (a > 0)
    Vz = np.zeros((k, m, m), complex)
    Viz = np.zeros((k, m, m), complex)
    Vz[:, :n, :n] = Vz[:, n:2 * n, n:2 * n] = V
    Viz[:, :n, :n] = Viz[:, n:2 * n, n:2 * n] = Vi
    mu = np.concatenate([lam, lam] + ([np.full((k, 1), -a)] if a > 0 else []), axis=1)
    if a > 0:  # the road's eigenvector (w_f, w_r, 1), w_i = -a (A + a I)^-1 T_i
        w = -a * np.linalg.solve(A + a * np.eye(n), T)
        Vz[:, :n, -1], Vz[:, n:2 * n, -1], Vz[:, -1, -1] = w[..., 0], w[..., 1], 1.0
        Viz[:, :n, -1] = -cmul(Vi, w[..., :1])[..., 0]
        Viz[:, n:2 * n, -1] = -cmul(Vi, w[..., 1:])[..., 0]
        Viz[:, -1, -1] = 1.0
    return lam, V, Vi, T, mu, Vz, Viz


def _road_terms(road, T):
    """``(G, Az-road part)``: the noise input of :math:`\\zeta` per design."""
    sigma = road.sigma
    G = np.concatenate([-T[..., 0] * sigma, -T[..., 1] * sigma]
                       + ([np.full((T.shape[0], 1), sigma)] if road.a > 0 else []), axis=1)
    return G


def _state_matrix(A, T, a):
    """:math:`A_\\zeta` per design (for the residual check)."""
    k, n = A.shape[0], A.shape[1]
    m = 2 * n + (a > 0)
    Az = np.zeros((k, m, m))
    Az[:, :n, :n] = Az[:, n:2 * n, n:2 * n] = A
    if a > 0:
        Az[:, :n, -1], Az[:, n:2 * n, -1], Az[:, -1, -1] = a * T[..., 0], a * T[..., 1], -a
    return Az


def _covariance(mu, Viz, G, W):
    """:math:`\\tilde\\Pi` in the eigenbasis, ``(k, m, m)``."""
    g = cmul(Viz, G[..., None])[..., 0]
    return -W * g[:, :, None] * g.conj()[:, None, :] / (mu[:, :, None] + mu.conj()[:, None, :])


class DelayedStationary:
    """Exact stationary RMS of a linear car whose rear road is the front's delayed.

    Parameters
    ----------
    model : models.Model
        Linear, inputs ``(front, rear)`` road (a half car).
    road : models.road.RandomRoad
    weighting : bool
        Append the ISO 2631-1 :math:`W_k` filter (output ``acc_wk``).
    tau : float, optional
        The delay, s (default ``model.wheelbase / road.speed``).

    Notes
    -----
    :meth:`criteria` is numeric (numpy, batched); for derivatives (IPOPT) use
    the rational approximation :func:`models.wheelbase.pade_delayed` with
    :class:`~design.evaluate.stationary.Stationary`.
    """

    def __init__(self, model, road, weighting=True, tau=None):
        if not model.is_linear:
            raise ValueError(f"model {model.name!r} is not linear: the stationary evaluator "
                             "needs an affine state equation (use the time-domain evaluator)")
        self.base, self.road = model, road
        self.model = with_wk(model) if weighting else model
        self.outputs = self.model.outputs
        self.tau = rear_delay(model, road.speed) if tau is None else float(tau)
        if not (np.isfinite(self.tau) and self.tau >= 0):
            raise ValueError(f"tau = {tau!r} s must be finite and >= 0")
        self._lin = _Linearised(self.model)
        self._linear = linear_outputs(self.model)

    def variances(self, P):
        """Output variances of designs ``P`` and the checks.

        Parameters
        ----------
        P : array_like, shape (k, n_p)
            Parameter vectors (used as given, not checked by the rules).

        Returns
        -------
        var : numpy.ndarray, shape (k, ny)
            NaN where an output is not linear, inf where it has no stationary
            variance (for ``f0 = 0``: a static response to a uniform road).
        max_real : numpy.ndarray, shape (k,)
        failure : list of str
        """
        P = np.atleast_2d(np.asarray(P, float))
        k = P.shape[0]
        A, B, C, D = self._lin(P)
        a, sigma, W, tau = self.road.a, self.road.sigma, self.road.intensity, self.tau
        n = A.shape[1]
        failure = [""] * k
        with np.errstate(all="ignore"):
            finite = np.isfinite(A).all(axis=(1, 2))
            A = np.where(finite[:, None, None], A, -np.eye(n))
            max_real, scale, verdict = continuous_stability(np.linalg.eigvals(A))
            bad = verdict >= 0
            A = np.where(bad[:, None, None], -np.eye(n), A)  # keep the batch solvable
            lam, V, Vi, T, mu, Vz, Viz = _basis(A, B, a)
            G = _road_terms(self.road, T)
            X = _covariance(mu, Viz, G, W)
            K = C @ T + D[..., :2]                          # (k, ny, 2)
            zero = np.zeros_like(C)
            L0 = np.concatenate([C, zero] + ([K[..., :1]] if a > 0 else []), axis=2)
            Lt = np.concatenate([zero, C] + ([K[..., 1:]] if a > 0 else []), axis=2)
            U0, Ut = cmul(L0, Vz), cmul(Lt, Vz)
            quad = lambda L, M, R: (cmul(L, M) * R.conj()).sum(axis=2).real
            var = (quad(U0, X, U0) + quad(Ut, X, Ut)
                   + 2 * quad(U0, np.exp(mu * tau)[:, :, None] * X, Ut))
            if a == 0:  # the road's rise over the wheelbase
                Kf = K[..., 0]
                ramp = (np.exp(lam * tau) - 1) / lam      # int_0^tau e^{lam u} du, lam != 0
                cov = -(sigma ** 2) * W * (cmul(C, V) * (ramp * cmul(Vi, T[..., :1])[..., 0])[
                    :, None, :]).sum(axis=2).real
                var = var + Kf ** 2 * sigma ** 2 * W * tau + 2 * Kf * cov
                drift = np.abs(K[..., 0] + K[..., 1])
                stationary = drift <= 1e-9 * (1 + np.abs(C).sum(axis=2))
                var = np.where(stationary, var, np.inf)
            # the residual of the Lyapunov equation of zeta, in the original coordinates
            Pz = cmul(cmul(Vz, X), Vz.conj().transpose(0, 2, 1)).real
            Az = _state_matrix(A, T, a)
            Q = W * G[:, :, None] * G[:, None, :]
            norm = lambda M: np.sqrt((M ** 2).sum(axis=(1, 2)))
            res = norm(Az @ Pz + Pz @ Az.transpose(0, 2, 1) + Q) / (
                2 * norm(Az) * norm(Pz) + norm(Q) + np.finfo(float).tiny)
        var = np.where(self._linear[None, :], var, np.nan)
        for i in range(k):
            if not finite[i]:
                failure[i] = "the state matrix is not finite at this design"
            elif bad[i]:
                failure[i] = (f"unstable or marginal design: the largest eigenvalue real part is "
                              f"{max_real[i]:+.3g} 1/s, so no stationary covariance exists; "
                              "choose a stable design")
            elif not res[i] <= RESIDUAL_TOL:
                failure[i] = (f"ill-conditioned design: the covariance is solved with a relative "
                              f"residual {res[i]:.2g} (> {RESIDUAL_TOL:g}); bring the time "
                              "constants of the design closer together")
            else:
                v = var[i][np.isfinite(var[i])]
                if (v < -RESIDUAL_TOL * max(np.abs(v).max(initial=0.0), 1e-300)).any():
                    failure[i] = "ill-conditioned design: a stationary variance is negative"
        return var, max_real, failure

    def criteria(self, P):
        """Criteria of one design or of many, as :meth:`Stationary.criteria
        <design.evaluate.stationary.Stationary.criteria>` (with the model's
        pooled criteria).

        Parameters
        ----------
        P : array_like, shape (n_p,) or (k, n_p)

        Returns
        -------
        dict or list of dict

        Raises
        ------
        ValueError
            A design refused by the parameter dataclass's rules.
        NoStationarySolution
            One design without a trustworthy stationary solution.
        """
        return criteria_rows(self.base, self.outputs, P, self._checked)

    def _checked(self, P):
        """``(rms, max_real, failure)`` of designs ``P`` (:meth:`variances`)."""
        var, max_real, failure = self.variances(P)
        with np.errstate(invalid="ignore"):
            rms = np.where(np.isnan(var), np.nan, np.sqrt(np.maximum(var, 0.0)))
        return rms, max_real, failure


def _foh(lam, h):
    """One interval of a linear input in the eigenbasis: ``(E, phi0, phi1)`` with
    :math:`\\xi^+ = E \\xi + \\phi_0 \\beta u_0 + \\phi_1 \\beta u_1` for an input
    linear from :math:`u_0` to :math:`u_1` over ``h`` (exact)."""
    z = lam * h
    E = np.exp(z)
    small = np.abs(z) < 1e-3
    zs = np.where(small, 1.0, z)
    e1 = np.where(small, h * (1 + z / 2 + z * z / 6 + z ** 3 / 24), (E - 1) / np.where(
        small, 1.0, lam))
    phi1 = np.where(small, h * (0.5 + z / 6 + z * z / 24 + z ** 3 / 120),
                    h * (E - 1 - zs) / zs ** 2)
    return E, e1 - phi1, phi1


class DelayedStart:
    """Stationary initial states of a car whose rear road is delayed (module docstring).

    Parameters
    ----------
    model : models.Model
        As the evaluator simulates it (with its weighting filters), inputs
        ``(front, rear)``; a nonlinear model is started from its linearisation,
        a model with a :attr:`~models.model.Model.companion` (a semi-active
        strut) from the companion's start, embedded (module docstring).
    road : models.road.RandomRoad
    tau : float
        The delay, s.
    dt : float
        Sample time of the road behind the wheel, s.
    """

    def __init__(self, model, road, tau, dt):
        self.model, self.road, self.tau, self.dt = model, road, float(tau), float(dt)
        comp = model.companion
        self._companion = None
        if comp is not None:  # the companion's start, embedded (as CompanionStart)
            self._companion = DelayedStart(comp.model, road, tau, dt)
            return
        self._lin = _Linearised(model)

    def samples(self, P, xi, behind):
        """The initial states ``(k, nx)`` of designs ``P``.

        Parameters
        ----------
        P : array_like, shape (k, n_p)
        xi : array_like, shape (1 + 2 nx,)
            From :func:`design.evaluate.start.start_normals`.
        behind : array_like, shape (D + 1,)
            :func:`models.wheelbase.road_behind`, the road from :math:`s_0 = -D
            \\Delta t` to 0.

        Raises
        ------
        ValueError
            Wrong sizes, or a design without a stationary distribution.
        """
        P = np.atleast_2d(np.asarray(P, float))
        xi, behind = np.asarray(xi, float), np.asarray(behind, float)
        n, k, a = self.model.nx, P.shape[0], self.road.a
        if xi.shape != (1 + 2 * n,):
            raise ValueError(f"xi has shape {xi.shape}; give {1 + 2 * n} normals")
        D = behind.size - 1
        if D * self.dt < self.tau * (1 - 1e-9):
            raise ValueError(f"the road behind the wheel covers {D * self.dt:g} s, less than "
                             f"the delay {self.tau:g} s")
        if self._companion is not None:
            inner, comp = self._companion, self.model.companion
            Pc = np.array(comp.parameters.map(k)(P.T).full()).T
            return inner.samples(Pc, xi[:1 + 2 * inner.model.nx], behind) @ comp.embedding.T
        A, B, _, _ = self._lin(P)
        lam = np.linalg.eigvals(A)
        if (continuous_stability(lam)[2] >= 0).any():
            raise ValueError(f"model {self.model.name!r}: a design is not asymptotically "
                             "stable: no stationary start exists")
        lam, V, Vi, T, mu, Vz, Viz = _basis(A, B, a)
        G = _road_terms(self.road, T)
        Pz = cmul(cmul(Vz, _covariance(mu, Viz, G, self.road.intensity)),
                   Vz.conj().transpose(0, 2, 1)).real
        qs = behind[0]
        if a > 0:  # given the road at s0: the conditional mean and covariance
            Peq, Pqq = Pz[:, :2 * n, -1], Pz[:, -1, -1][:, None]
            S = Pz[:, :2 * n, :2 * n] - Peq[:, :, None] * Peq[:, None, :] / Pqq[:, :, None]
            e = Peq / Pqq * qs + psd_sqrt(S) @ xi[1:]
        else:
            e = psd_sqrt(Pz) @ xi[1:]
        xf = e[:, :n] + T[..., 0] * qs
        yr = e[:, n:] + T[..., 1] * qs
        bf = cmul(Vi, B[..., :1])[..., 0]
        br = cmul(Vi, B[..., 1:])[..., 0]
        E, p0, p1 = _foh(lam, self.dt)
        cf = cmul(Vi, xf[..., None])[..., 0]
        for j in range(D):  # the front wheel over the road behind it
            cf = E * cf + bf * (p0 * behind[j] + p1 * behind[j + 1])
        delta = D * self.dt - self.tau
        cr = cmul(Vi, yr[..., None])[..., 0]
        if delta > 1e-12 * self.dt and D:  # the rear copy from s0 to -tau
            Ed, d0, d1 = _foh(lam, delta)
            q_end = behind[0] + delta / self.dt * (behind[1] - behind[0])
            cr = Ed * cr + br * (d0 * behind[0] + d1 * q_end)
        return cmul(V, (cf + cr)[..., None])[..., 0].real

    def sample(self, p, xi, behind):
        """:meth:`samples` of one design, ``(nx,)``."""
        return self.samples(np.asarray(p, float)[None, :], xi, behind)[0]

    def function(self, xi, behind):
        r"""``x0(p)`` as a CasADi Function for a shooting NLP (its Jacobian by
        five-point central differences of :meth:`sample`, step :math:`10^{-3}
        \max(|p_j|, 1)`; first derivatives only).

        Parameters
        ----------
        xi, behind
            As for :meth:`samples`.
        """
        return sample_callback(_Bound(self, np.asarray(behind, float)), xi)


class _Bound:
    """A :class:`DelayedStart` with its road behind the wheel bound, as the sample
    callback of :mod:`design.evaluate.start` calls it."""

    def __init__(self, start, behind):
        self.start, self.behind, self.model = start, behind, start.model

    def sample(self, p, xi):
        return self.start.sample(p, xi, self.behind)

    def sample_jacobian(self, p, xi):
        p = np.asarray(p, float)
        J = np.empty((self.model.nx, p.size))
        for j in range(p.size):
            h = 1e-3 * max(abs(p[j]), 1.0)
            f = [self.sample(p + k * h * np.eye(p.size)[j], xi) for k in (-2, -1, 1, 2)]
            J[:, j] = (f[0] - 8 * f[1] + 8 * f[2] - f[3]) / (12 * h)
        return J
