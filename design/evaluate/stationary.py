r"""Exact stationary criteria on the random road from a Lyapunov equation.

The road of eq. (10), :math:`\dot q = -a q + \sigma w` with
:math:`a = 2\pi f_0`, :math:`\sigma = 2\pi n_0 \sqrt{G_d(n_0) v}` and
white noise of two-sided intensity :math:`W` (:mod:`models.road`), drives the
linear model :math:`\dot x = A x + B q`, :math:`y = C x + D q`
(with the :math:`W_k` filter appended for the weighted acceleration).

With :math:`f_0 = 0` the road is a random walk and the absolute states are not
stationary. A constant road height :math:`q` displaces every position by
:math:`q` at rest: :math:`T = -A^{-1} B` (ones on the positions, zeros on the
velocities), and :math:`A T + B = 0`. In relative coordinates
:math:`e = x - T q`,

.. math::

    \dot e = A e + a T q - T \sigma w, \qquad \dot q = -a q + \sigma w,
    \qquad y = C e + (C T + D) q .

For :math:`a = 0` the road state drops out, :math:`\dot e = A e - T\sigma w`,
and every output with :math:`C T + D = 0` (accelerations, travel, tire
deflection and load) is stationary; absolute displacements get an infinite
RMS. The covariance :math:`P` solves
:math:`A_z P + P A_z^T + G W G^T = 0`, solved in CasADi as the linear system
:math:`(I \otimes A_z + A_z \otimes I)\,\mathrm{vec}\,P = -\mathrm{vec}(G W G^T)`,
so every criterion is a differentiable function of the design variables
:math:`p`. Output variances are :math:`\mathrm{diag}(C_z P C_z^T)`.

Numeric evaluations (:meth:`Stationary.criteria`) check every design: stable :math:`A_z`,
a well-conditioned Lyapunov operator, a small residual, non-negative
variances (:meth:`Stationary.stability`).
"""

import casadi as ca
import numpy as np

from models.model import pooled
from models.weighting import wk_state_space

from design.evaluate.linear_kernel import STABILITY_TOL

__all__ = ["Stationary", "NoStationarySolution", "RESIDUAL_TOL", "COND_MAX",
           "continuous_stability", "criteria_rows"]


def continuous_stability(lam, tol=STABILITY_TOL):
    r"""Stability of :math:`\dot x = A x` from the eigenvalues of :math:`A`.

    With :math:`r = \max \mathrm{Re}\,\lambda` and the scale
    :math:`s = \max(1, |\lambda|_{\max})`, a system is unstable when
    :math:`r > \mathrm{tol}\, s`, marginal (or singular to working precision)
    when :math:`-\mathrm{tol}\, s \le r \le \mathrm{tol}\, s`, else
    asymptotically stable.

    Parameters
    ----------
    lam : array_like, shape (..., n)
        Eigenvalues, one system per row.
    tol : float
        Relative tolerance of the real part.

    Returns
    -------
    max_real : ndarray, shape (...)
        :math:`r`, 1/s.
    scale : ndarray, shape (...)
        :math:`s`, 1/s.
    verdict : ndarray of int, shape (...)
        1 unstable, 0 marginal, -1 asymptotically stable.
    """
    lam = np.asarray(lam)
    max_real = lam.real.max(axis=-1)
    scale = np.maximum(1.0, np.abs(lam).max(axis=-1))
    verdict = np.where(max_real > tol * scale, 1, np.where(max_real >= -tol * scale, 0, -1))
    return max_real, scale, verdict


def _lyapunov(A, Q):
    """Solve ``A P + P A' + Q = 0`` (CasADi, differentiable) by vectorisation."""
    n = A.shape[0]
    I = ca.DM.eye(n)
    K = ca.kron(I, A) + ca.kron(A, I)
    return ca.reshape(ca.solve(K, -ca.vec(Q), "lapacklu"), n, n)


def _weighted_variance(A, P, c_acc):
    """Variance of the Wk-filtered body acceleration, from the unweighted ``P``.

    With the filter :math:`\\dot x_w = A_w x_w + B_w a`, :math:`a_w = C_w x_w`
    appended, the cross covariance solves
    :math:`A P_{12} + P_{12} A_w^T + P c^T B_w^T = 0` and
    :math:`\\mathrm{var}(a_w) = \\mathrm{tr}(X R) = 2\\, c P_{12} X B_w`,
    where :math:`R = B_w c P_{12} + (B_w c P_{12})^T` drives the filter block
    and :math:`X` is the filter's observability Gramian,
    :math:`A_w^T X + X A_w + C_w^T C_w = 0` (constant: computed once in numpy).
    The augmented Lyapunov equation is never formed.
    """
    Aw, Bw, Cw, _ = wk_state_space()
    nw, n = Aw.shape[0], A.shape[0]
    X = np.linalg.solve(np.kron(np.eye(nw), Aw.T) + np.kron(Aw.T, np.eye(nw)),
                        -(Cw.T @ Cw).reshape(-1, order="F")).reshape(nw, nw, order="F")
    K = ca.kron(ca.DM.eye(nw), A) + ca.kron(ca.DM(Aw), ca.DM.eye(n))
    S = ca.mtimes(ca.mtimes(P, c_acc.T), ca.DM(Bw).T)
    P12 = ca.reshape(ca.solve(K, -ca.vec(S), "lapacklu"), n, nw)
    return 2 * ca.mtimes(ca.mtimes(c_acc, P12), ca.DM(X @ Bw)), P12, S

class NoStationarySolution(ValueError, RuntimeError):
    """A design without a trustworthy stationary solution (unstable,
    marginal, ill-conditioned or singular).

    A ``ValueError`` (the design is bad input); also a ``RuntimeError``, which
    is what a failed CasADi evaluation raises, so callers that turn a failed
    evaluation into an infinite cost treat it the same way.
    """


RESIDUAL_TOL = 1e-9
"""Largest relative residual of a Lyapunov solution that is trusted."""

COND_MAX = 1e11
"""Largest condition number of the Lyapunov operator :math:`I \\otimes A + A \\otimes I`
that is trusted (its relative forward error bound is ``COND_MAX`` times the
machine epsilon, about 2e-5); designs a decade beyond the Table 5 bounds stay
below 1e8."""

_CACHE = {}
_WK_A = wk_state_space()[0]


def _kron_sum(A):
    """``I (x) A + A (x) I`` for a stack ``A (k, n, n)``: the matrix of
    ``X -> A X + X A'`` acting on ``vec X`` (column-major)."""
    k, n = A.shape[0], A.shape[1]
    K = np.zeros((k, n, n, n, n))
    for i in range(n):
        K[:, i, :, i, :] += A  # I (x) A: block (i, i) is A
        K[:, :, i, :, i] += A  # A (x) I: block (i, j) is a_ij I
    return K.reshape(k, n * n, n * n)


def _residual(A, X, XB, Q):
    """Relative residual ``|A X + XB + Q|_F / (|A|_F |X|_F + |XB|_F + |Q|_F)``, per row."""
    norm = lambda M: np.sqrt((M ** 2).sum(axis=(1, 2)))
    r = norm(A @ X + XB + Q)
    return r / (norm(A) * norm(X) + norm(XB) + norm(Q) + np.finfo(float).tiny)


def linear_outputs(model):
    """Mask of the outputs that are affine in ``(x, u)``."""
    x = ca.SX.sym("x", model.nx)
    u = ca.SX.sym("u", model.nu)
    p = ca.SX.sym("p", len(model.parameters))
    y = model.f(x, u, p)[1]
    xu = ca.vertcat(x, u)
    return np.array([not ca.depends_on(ca.jacobian(y[i], xu), xu) for i in range(model.ny)])


class Stationary:
    """Stationary RMS of every stationary output of a linear model.

    Parameters
    ----------
    model : models.Model
        Its state equation must be affine in ``(x, u)`` (``model.is_linear``);
        the road is input 0, other inputs are held at 0.
    road : models.road.RandomRoad
    weighting : bool
        Append the ISO 2631-1 Wk filter (output ``acc_wk``).

    Notes
    -----
    ``function`` is ``p -> rms`` (one entry per output: ``inf`` for outputs
    that are not stationary, ``nan`` for outputs that are not linear in the
    states, such as the actuator power); it accepts symbols, so IPOPT can use
    it.
    """

    def __init__(self, model, road, weighting=True):
        from models.semi_active import is_semi_active
        if is_semi_active(model):
            raise ValueError(f"model {model.name!r} is semi-active: its damper clips and "
                             "switches, so it has no stationary (Lyapunov) solution; evaluate "
                             "it in the time domain (TimeDomainProblem, MultipleShooting; "
                             "simulate.py --model semi_active --law NAME without --stationary)")
        if model.wheelbase is not None:
            raise ValueError(f"model {model.name!r} has a front and a rear road, the rear "
                             "delayed: use design.evaluate.delayed.DelayedStationary (exact) "
                             "or models.wheelbase.pade_delayed (rational) with this evaluator")
        if not model.is_linear:
            raise ValueError(f"model {model.name!r} is not linear: the stationary "
                             "evaluator needs an affine state equation (use the "
                             "time-domain evaluator, or the skyhook form of the PI loop)")
        self.base, self.road, self.weighting = model, road, weighting
        self.outputs = model.outputs + (("acc_wk",) if weighting else ())
        key = (model.f.serialize(), road.a, road.sigma, road.intensity, weighting)
        if key not in _CACHE:
            _CACHE[key] = self._build()
        (self.function, self.stationary_mask, self.diagnostics, self._state_matrix,
         self._keep, self._fill) = _CACHE[key]

    def _build(self):
        m = self.base
        p = ca.MX.sym("p", len(m.parameters))
        A, B, C, D = m.linearize(p)
        B, D = B[:, 0], D[:, 0]
        T = -ca.solve(A, B)
        a, sigma, W = self.road.a, self.road.sigma, self.road.intensity
        # which outputs are translation invariant, from the default parameters
        A0, B0, C0, D0 = m.linearize(m.p())
        if continuous_stability(np.linalg.eigvals(A0))[2] >= 0:
            raise ValueError(f"model {m.name!r} is not asymptotically stable at its default "
                             "parameters (an eigenvalue with real part >= 0; the PI loop's "
                             "integral form has one at 0): no stationary covariance exists. "
                             "For the PI loop use active_pi('skyhook'), the equivalent "
                             "realisation for zero initial body velocity")
        T0 = -np.linalg.solve(A0, B0[:, :1])
        drift = np.abs(C0 @ T0 + D0[:, :1]).ravel()
        mask = drift <= 1e-9 * (1 + np.abs(C0).sum(axis=1))
        if a == 0:
            Az, G, Cz = A, -T * sigma, C
        else:
            Az = ca.blockcat([[A, a * T], [ca.MX.zeros(1, m.nx), ca.MX(-a)]])
            G = ca.vertcat(-T * sigma, sigma)
            Cz = ca.horzcat(C, ca.mtimes(C, T) + D)
            mask = np.ones(len(mask), bool)
        Q = W * ca.mtimes(G, G.T)
        P = _lyapunov(Az, Q)
        var = ca.diag(ca.mtimes(ca.mtimes(Cz, P), Cz.T))
        checks = [Az, P, Q]
        if self.weighting:  # cross covariance: A P12 + P12 Aw' + S = 0
            var_w, P12, S = _weighted_variance(Az, P, Cz[m.output_index("acc"), :])
            var = ca.vertcat(var, var_w)
            mask = np.append(mask, mask[m.output_index("acc")])
            checks += [P12, S]
        # outputs that are not linear in (x, u) (actuator power) have no
        # Gaussian stationary RMS here: NaN, and kept out of every derivative
        linear = np.append(linear_outputs(m), [True] if self.weighting else [])
        keep = [i for i in range(var.shape[0]) if mask[i] and linear[i]]
        fill = ca.DM([np.inf if not mask[i] else np.nan for i in range(var.shape[0])])
        rms = ca.MX(fill)
        rms[keep] = ca.sqrt(var[keep])
        self._keep, self._fill = keep, np.array(fill.full()).ravel()
        f = ca.Function("stationary", [p], [rms], ["p"], ["rms"])
        # the matrices of the Lyapunov equations, for the per-design checks
        names = ["Az", "P", "Q", "P12", "S"][:len(checks)]
        diagnostics = ca.Function("stationary_checks", [p], checks + [var], ["p"],
                                  names + ["var"])
        state_matrix = ca.Function("stationary_state_matrix", [p], [Az], ["p"], ["Az"])
        return f, mask, diagnostics, state_matrix, self._keep, self._fill

    def stability(self, P):
        """Largest eigenvalue real part and failure reason of each design.

        See :meth:`_checked` for the rules.

        Parameters
        ----------
        P : array_like, shape (k, n_p) or (n_p,)
            Parameter vectors, one per row (a single vector is one design);
            used as given, not checked by the parameter dataclass's rules.

        Returns
        -------
        max_real : numpy.ndarray, shape (k,)
            Largest eigenvalue real part of :math:`A_z`, 1/s.
        failure : list of str
            ``""`` for a design that passes, else the reason with the remedy.
        """
        return self._checked(P)[1:]

    def _checked(self, P):
        """Per-design check of the stationary solution; one reason per row.

        A design is refused (its reason in ``failure``) when a linear solve
        fails (a singular matrix); when its state matrix :math:`A_z` has an
        eigenvalue with real part ``> 1e-9 max(1, |lambda|_max)`` (unstable:
        no stationary covariance exists), or within that tolerance of zero
        (marginal, or singular to working precision; both by
        :func:`continuous_stability`); when a Lyapunov
        operator :math:`I \\otimes A_z + A_z \\otimes I` has a condition number
        above :data:`COND_MAX`, or a Lyapunov solution a relative residual
        ``|A X + X B' + Q|_F / (|A|_F |X|_F + |X B'|_F + |Q|_F)`` above
        :data:`RESIDUAL_TOL` (ill-conditioned: the RMS cannot be trusted); or
        when a variance comes out negative or not finite.

        Parameters
        ----------
        P : array_like, shape (k, n_p)
            Parameter vectors (already validated by ``model.check_p``).

        Returns
        -------
        rms : numpy.ndarray, shape (k, n_out)
            As ``function`` (from the same variances).
        max_real, failure
            See :meth:`stability`.
        """
        P = np.atleast_2d(np.asarray(P, float))
        k = P.shape[0]
        solved = np.ones(k, bool)
        try:
            F = self.diagnostics if k == 1 else self.diagnostics.map(k)
            out = [np.array(v.full()) for v in F(P.T)]
        except RuntimeError:  # a singular solve in some row: find it, keep the others
            cols = []
            for i in range(k):
                try:
                    cols.append([np.array(v.full()) for v in self.diagnostics(P[i])])
                except RuntimeError:  # keep the state matrix, for the reason
                    solved[i] = False
                    cols.append([np.full(self.diagnostics.size_out(j), np.nan)
                                 for j in range(self.diagnostics.n_out())])
                    cols[-1][0] = np.array(self._state_matrix(P[i]).full())
            out = [np.hstack([c[j] for c in cols]) for j in range(len(cols[0]))]
        stack = lambda M: M.reshape(M.shape[0], k, -1).transpose(1, 0, 2)
        Az, Pc, Q = (stack(M) for M in out[:3])
        var = out[-1].reshape(-1, k).T
        with np.errstate(invalid="ignore", over="ignore"):
            max_real, scale, verdict = continuous_stability(np.linalg.eigvals(
                np.nan_to_num(Az, nan=0.0, posinf=0.0, neginf=0.0)))
            res = [_residual(Az, Pc, Pc @ Az.transpose(0, 2, 1), Q)]
            if len(out) == 6:  # the Wk cross covariance: A P12 + P12 Aw' + S = 0
                Aw = _WK_A
                P12, S = stack(out[3]), stack(out[4])
                res.append(_residual(Az, P12, P12 @ Aw.T, S))
            residual = np.fmax.reduce(res) if len(res) > 1 else res[0]
            finite = np.isfinite(Az).all(axis=(1, 2))
            cond = np.full(k, np.inf)
            if finite.any():
                # the Wk cross-covariance system adds the constant, well-damped
                # filter to A: its residual is checked, its condition follows A's
                cond[finite] = np.linalg.cond(_kron_sum(Az[finite]))
        failure = []
        for i in range(k):
            if not np.isfinite(Az[i]).all():
                failure.append("the state matrix is not finite at this design: "
                               "no stationary covariance")
            elif verdict[i] == 1:
                failure.append(
                    f"unstable design: the largest eigenvalue real part of the state matrix "
                    f"is {max_real[i]:+.3g} 1/s (> 0), so no stationary covariance exists; "
                    "choose a stable design (e.g. positive damping and gains), or simulate "
                    "it in the time domain")
            elif verdict[i] == 0:
                failure.append(
                    f"marginally stable or numerically singular design: the largest "
                    f"eigenvalue real part {max_real[i]:+.3g} 1/s is zero to working "
                    f"precision (largest |eigenvalue| {scale[i]:.3g} 1/s), so no stationary "
                    "covariance can be computed; bring the time constants of the design "
                    "closer together, or simulate it in the time domain")
            elif not solved[i]:
                failure.append("the linear solve of the stationary equations failed at "
                               "this design (a singular matrix): no stationary covariance")
            elif not cond[i] <= COND_MAX:
                failure.append(
                    f"ill-conditioned design: the Lyapunov equation has condition number "
                    f"{cond[i]:.2g} (> {COND_MAX:g}; eigenvalues from {-max_real[i]:.3g} to "
                    f"{scale[i]:.3g} 1/s), so its RMS cannot be trusted; bring the time "
                    "constants of the design closer together")
            elif not residual[i] <= RESIDUAL_TOL:
                failure.append(
                    f"ill-conditioned design: the Lyapunov equation is solved with a "
                    f"relative residual {residual[i]:.2g} (> {RESIDUAL_TOL:g}), so its RMS "
                    "cannot be trusted; bring the time constants of the design closer "
                    "together")
            elif not (np.isfinite(var[i]).all() and (var[i] >= -RESIDUAL_TOL * np.abs(
                    var[i]).max()).all()):
                failure.append("ill-conditioned design: a stationary variance is negative "
                               "or not finite, so its RMS cannot be trusted")
            else:
                failure.append("")
        rms = np.tile(self._fill, (k, 1))
        with np.errstate(invalid="ignore"):
            rms[:, self._keep] = np.sqrt(var[:, self._keep])
        return rms, max_real, failure

    def criteria(self, P):
        """Criteria of one design or of many, as :meth:`MultipleShooting.criteria
        <design.evaluate.shooting.MultipleShooting.criteria>`.

        Parameters
        ----------
        P : array_like, shape (n_p,) or (k, n_p)
            One parameter vector in the order of ``model.parameters``, or one
            per row (validated by ``model.check_p``).

        Returns
        -------
        dict or list of dict
            For one design ``{name: value}``: ``<output>_rms`` for every output
            of the evaluator, in the output's SI unit (``inf`` for an output
            that is not stationary, NaN for one not linear in the states, as
            ``function``), the model's pooled criteria, and ``sws_rms`` (=
            ``travel_rms``), m. For a batch
            one such dict per row, with ``max_real`` (largest eigenvalue real
            part of the state matrix, 1/s) and ``failure`` (``""``, or why the
            row is ``inf``: see :meth:`stability`).

        Raises
        ------
        ValueError
            A design (a row) refused by the parameter dataclass's rules.
        NoStationarySolution
            One design with no trustworthy stationary solution (unstable,
            ill-conditioned: the message names the largest eigenvalue real
            part or the condition number, and the remedy); a subclass of
            ValueError and RuntimeError. In a batch such a row is ``inf``
            with its reason instead.
        """
        return criteria_rows(self.base, self.outputs, P, self._checked)

def criteria_rows(model, outputs, P, checked):
    """The criteria of :meth:`Stationary.criteria` from a per-design check.

    Parameters
    ----------
    model : models.Model
        Its rules check ``P``; its pools are added.
    outputs : sequence of str
        The evaluator's outputs, in the order of the RMS columns.
    P : array_like, shape (n_p,) or (k, n_p)
    checked : callable
        ``checked(P) -> (rms (k, n_out), max_real (k,), failure (list of str))``.

    Returns
    -------
    dict or list of dict
    """
    P = model.check_p(P)
    one = P.ndim == 1
    P = np.atleast_2d(P)
    if P.shape[0] == 0:
        return []
    rms, max_real, failure = checked(P)
    if one and failure[0]:
        raise NoStationarySolution(f"stationary criteria of model {model.name!r}: {failure[0]}")
    names = [f"{o}_rms" for o in outputs]
    rows = []
    for r, lam, why in zip(rms, max_real, failure):
        crit = dict(zip(names, (np.inf,) * len(names) if why else map(float, r)))
        crit.update(pooled(crit, model.pools))
        if "travel_rms" in crit:
            crit["sws_rms"] = crit["travel_rms"]
        rows.append(crit if one else {**crit, "max_real": float(lam), "failure": why})
    return rows[0] if one else rows
