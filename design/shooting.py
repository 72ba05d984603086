r"""Integrator-based multiple-shooting evaluator.

The horizon holds :math:`n` road samples of :math:`\Delta t`; the input is
held constant over each sample. The samples are grouped into :math:`N`
shooting intervals of :math:`L = n/N` samples, each sample integrated with
:math:`M` steps of the chosen integrator (:mod:`design.integrators`). One
construction serves both uses:

* numeric evaluation (simulation, the evolution strategy): the intervals are
  chained, :math:`X_{k+1} = F(X_k, U_k, p)`;
* an NLP (the IPOPT cross-check): the node states :math:`X_k` are decision
  variables and :meth:`MultipleShooting.gaps` gives the continuity
  constraints :math:`X_{k+1} - F(X_k, U_k, p) = 0`.

Inside an interval, blocks of :math:`S` samples are unrolled into one SX
Function (for an affine state equation as
:math:`x^+ = \Phi(p) x + \Gamma(p) u`, with :math:`\Phi, \Gamma` computed
once per block from the fixed-step scheme) and chained with ``mapaccum``.
Alongside the states every block accumulates, for each output :math:`y_j`,
:math:`\sum w y_j^2`, :math:`\sum w y_j`, :math:`\max w |y_j|` and the
lift-off count (see :mod:`design.criteria`). The ISO 2631-1 :math:`W_k`
filter is appended to the model (output ``acc_wk``) unless
``weighting=False``.
"""

from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np
import pandas as pd

from models.weighting import with_wk

from .criteria import accumulator_layout, criteria_from_accumulators
from .integrators import ADAPTIVE, check_integrator, fixed_step
from .jit import compile_function

__all__ = ["MultipleShooting", "SimulationResult", "largest_divisor"]

_CACHE = {}


def _flat(v):
    """A numeric CasADi or numpy value as a flat float array."""
    return np.array(v.full() if isinstance(v, ca.DM) else v, dtype=float).ravel()


def largest_divisor(n, at_most):
    """Largest divisor of ``n`` that is ``<= at_most``."""
    return max(d for d in range(1, min(n, at_most) + 1) if n % d == 0)


@dataclass
class SimulationResult:
    """Time histories and criteria of one simulation.

    Attributes
    ----------
    history : pandas.DataFrame
        One row per sample ``t_k``, columns ``t`` (s), the inputs and every
        model output (SI units).
    criteria : dict
        See :mod:`design.criteria`.
    """

    history: pd.DataFrame
    criteria: dict


class MultipleShooting:
    """Evaluate a model on ``n`` samples of ``dt`` over ``N`` shooting intervals.

    Parameters
    ----------
    model : models.Model
    n : int
        Number of road samples (the horizon is ``n dt``).
    dt : float
        Road sample time, s.
    N : int
        Shooting intervals; must divide ``n``.
    M : int
        Integration steps per sample.
    integrator : str
        ``"rk4"`` (default), ``"euler"``, ``"cvodes"`` or ``"idas"``.
    weighting : bool
        Append the ISO 2631-1 Wk filter (output ``acc_wk``).
    block : int
        Samples unrolled per SX block (the largest divisor of ``n/N`` not
        above this).
    jit : bool or None
        Compile the trajectory Function (None: when a C compiler exists).
    """

    def __init__(self, model, n, dt, N=1, M=1, integrator="rk4", weighting=True,
                 block=20, jit=None):
        check_integrator(integrator, M)
        if not (isinstance(n, (int, np.integer)) and n >= 1):
            raise ValueError(f"n = {n!r} samples: it must be an integer >= 1")
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt = {dt!r} s: it must be finite and > 0")
        if not (isinstance(N, (int, np.integer)) and 1 <= N and n % N == 0):
            raise ValueError(f"N = {N!r} shooting intervals must be an integer "
                             f">= 1 that divides the {n} samples")
        self.base = model
        self.model = with_wk(model) if weighting else model
        self.n, self.dt, self.N, self.M = int(n), float(dt), int(N), M
        self.integrator = integrator
        self.L = self.n // self.N
        self.S = largest_divisor(self.L, block)
        self.jit = False if integrator in ADAPTIVE else jit  # no codegen for CVODES/IDAS
        self.q_names, self.qmax_names = accumulator_layout(self.model.outputs)
        self._key = (self.model.f.serialize(), self.n, self.dt, self.N, self.M,
                     self.integrator, self.S, self.jit)

    # ---- construction ----
    @property
    def key(self):
        """Structural identity: equal keys share compiled Functions."""
        return self._key

    def _cached(self, name, build):
        k = (name,) + self.key
        if k not in _CACHE:
            _CACHE[k] = build()
        return _CACHE[k]

    @property
    def block(self):
        """SX block ``(x0, u[nu x S], w[1 x S], p) -> (xf, q, qmax, y[ny x S])``."""
        return self._cached("block", self._build_block)

    def _build_block(self):
        m, S = self.model, self.S
        np_ = len(m.parameters)
        sym = ca.MX if self.integrator in ADAPTIVE else ca.SX
        x0 = sym.sym("x0", m.nx)
        U = sym.sym("u", m.nu, S)
        W = sym.sym("w", 1, S)
        p = sym.sym("p", np_)
        if self.integrator in ADAPTIVE:
            dae = {"x": ca.MX.sym("x", m.nx), "u": ca.MX.sym("u", m.nu),
                   "p": ca.MX.sym("p", np_)}
            dae["ode"] = m.f(dae["x"], dae["u"], dae["p"])[0]
            # one call per sample: a multi-point call with a piecewise-constant
            # input makes CVODES fail its error test on rough roads
            I = ca.integrator("I", self.integrator, dae, 0, self.dt,
                              {"abstol": 1e-10, "reltol": 1e-8})
            cols, x = [], x0
            for k in range(S):
                cols.append(x)
                x = I(x0=x, u=U[:, k], p=p)["xf"]
            X, xf = ca.horzcat(*cols), x
        else:
            F = fixed_step(m, self.dt, self.integrator, self.M)
            cols, x = [], x0
            if m.is_linear:  # affine map: Phi, Gamma once per block
                xs, us = ca.SX.sym("x", m.nx), ca.SX.sym("u", m.nu)
                xf_sym = F(xs, us, p)
                Phi = ca.substitute(ca.jacobian(xf_sym, xs), ca.vertcat(xs, us),
                                    ca.DM.zeros(m.nx + m.nu))
                Gam = ca.substitute(ca.jacobian(xf_sym, us), ca.vertcat(xs, us),
                                    ca.DM.zeros(m.nx + m.nu))
                step = lambda xk, uk: ca.mtimes(Phi, xk) + ca.mtimes(Gam, uk)
            else:
                step = lambda xk, uk: F(xk, uk, p)
            for k in range(S):
                cols.append(x)
                x = step(x, U[:, k])
            X, xf = ca.horzcat(*cols), x
        Y = m.f.map(S)(X, U, p)[1]
        Wy = ca.repmat(W, m.ny, 1)
        if m.load is None:  # no static load declared: lift-off is not defined
            lift = ca.sum2(W) * np.nan
        else:
            lift = ca.sum2(W * (Y[m.output_index("dtl"), :] < -m.static_load(p)))
        q = ca.vertcat(ca.sum2(Wy * Y ** 2), ca.sum2(Wy * Y), lift, ca.sum2(W))
        qmax = ca.vertcat(*[ca.mmax(ca.fabs(Y[j, :]) * W) for j in range(m.ny)])
        return ca.Function("block", [x0, U, W, p], [xf, q, qmax, Y],
                           ["x0", "u", "w", "p"], ["xf", "q", "qmax", "y"])

    def _chain(self, count, name, history=True):
        """``count`` blocks chained: ``(x0, u, w, p) -> (xf, q, qmax[, y])``."""
        m, B = self.model, self.block
        nq, nqm = len(self.q_names), len(self.qmax_names)
        z = ca.MX.sym("z", m.nx + nq + nqm)
        U = ca.MX.sym("u", m.nu, self.S)
        W = ca.MX.sym("w", 1, self.S)
        p = ca.MX.sym("p", len(m.parameters))
        xf, q, qmax, Y = B(z[:m.nx], U, W, p)
        znext = ca.vertcat(xf, z[m.nx:m.nx + nq] + q, ca.fmax(z[m.nx + nq:], qmax))
        step = ca.Function("chain_step", [z, U, W, p], [znext] + ([Y] if history else []))
        acc = step.mapaccum("chain", count)
        x0 = ca.MX.sym("x0", m.nx)
        Ua = ca.MX.sym("u", m.nu, self.S * count)
        Wa = ca.MX.sym("w", 1, self.S * count)
        out = acc.call([ca.vertcat(x0, ca.DM.zeros(nq + nqm)), Ua, Wa, p])
        zf = out[0][:, -1]
        return ca.Function(name, [x0, Ua, Wa, p],
                           [zf[:m.nx], zf[m.nx:m.nx + nq], zf[m.nx + nq:]] + out[1:],
                           ["x0", "u", "w", "p"], ["xf", "q", "qmax", "y"][:3 + history])

    @property
    def interval(self):
        """One shooting interval ``F: (x0, u[nu x L], w[1 x L], p) -> (xf, q, qmax, y)``."""
        return self._cached("interval", lambda: self._chain(self.L // self.S, "interval"))

    @property
    def trajectory(self):
        """The whole horizon, compiled: ``(x0, u[nu x n], w[1 x n], p) -> (xf, q, qmax, y)``."""
        return self._cached(
            "trajectory",
            lambda: compile_function(self._chain(self.n // self.S, "trajectory"), self.jit))

    @property
    def kernel(self):
        """Criteria only, compiled: ``(x0, u[nu x n], w[1 x n], p) -> (xf, q, qmax)``."""
        return self._cached(
            "kernel",
            lambda: compile_function(self._chain(self.n // self.S, "kernel", False), self.jit))

    def batch(self, size, threads=2):
        """``kernel`` mapped over ``size`` parameter columns (threads)."""
        return self._cached(("batch", size, threads),
                            lambda: self.kernel.map(size, "thread", threads))

    # ---- multiple shooting ----
    def gaps(self, X, u, w, p, threads=2):
        """Continuity constraints and accumulators over the N intervals.

        Parameters
        ----------
        X : casadi.MX, shape (nx, N + 1)
            Node states.
        u, w : array_like, shapes (nu, n), (1, n)
        p : casadi.MX

        Returns
        -------
        gaps : casadi.MX, shape (nx, N)
            ``X[:, k+1] - F(X[:, k], U_k, p)``.
        q, qmax : casadi.MX
            Accumulators summed (maxed) over the intervals.
        """
        Fm = self.interval.map(self.N, "thread", threads)
        u = ca.DM(np.asarray(u, float).reshape(self.model.nu, self.n))
        w = ca.DM(np.asarray(w, float).reshape(1, self.n))
        xf, q, qmax, _ = Fm(X[:, :-1], u, w, p)
        qmax = ca.vertcat(*[ca.mmax(qmax[j, :]) for j in range(qmax.shape[0])])
        return X[:, 1:] - xf, ca.sum2(q), qmax

    # ---- numeric use ----
    def criteria(self, q, qmax):
        """Criteria dict from numeric accumulators (:mod:`design.criteria`)."""
        return {k: float(v) for k, v in criteria_from_accumulators(
            _flat(q), _flat(qmax), self.model.outputs).items()}

    def inputs(self, road):
        """Input matrix ``(nu, n)`` from a road profile.

        ``road`` is a profile of ``n`` or ``n + 1`` samples (the last one is
        not used: the input is held over each sample), or a full ``(nu, n)``
        input matrix for models with more inputs than the road. A NaN or
        infinite entry is refused (ValueError naming the first such sample).
        """
        kind = np.asarray(road).dtype.kind
        if kind not in "iuf":
            raise ValueError(f"road must hold real numbers (elevations, m; got "
                             f"{np.asarray(road).dtype} values)")
        r = np.asarray(road, float)
        m = self.model
        bad = np.argwhere(~np.isfinite(r))
        if bad.size:  # NaN or inf: every criterion would be NaN without an error
            at = (f"sample {bad[0][0]}" if r.ndim == 1 else
                  f"input {bad[0][0]} ({m.inputs[bad[0][0]] if bad[0][0] < m.nu else '?'}), "
                  f"sample {bad[0][1]}")
            raise ValueError(f"road has a non-finite value {float(r[tuple(bad[0])])!r} at {at} "
                             f"(t = {bad[0][-1] * self.dt:g} s; {len(bad)} non-finite in all): "
                             "give a finite profile")
        if r.ndim == 1:
            if r.size not in (self.n, self.n + 1):
                raise ValueError(f"road has {r.size} samples; this evaluator needs "
                                 f"{self.n} (or {self.n + 1}): horizon {self.n * self.dt:g} s "
                                 f"at dt = {self.dt:g} s")
            U = np.zeros((m.nu, self.n))
            U[0] = r[:self.n]
            return U
        if r.shape[0] != m.nu or r.shape[1] not in (self.n, self.n + 1):
            raise ValueError(f"input matrix has shape {r.shape}; expected "
                             f"({m.nu}, {self.n}) for inputs {m.inputs}")
        return r[:, :self.n]

    def window(self, window=None):
        """Window weights ``(1, n)``: 1 inside ``[t_start, t_end)``, 0 outside.

        Parameters
        ----------
        window : (float, float) or None
            Start and end time, s (None: the whole horizon).
        """
        t = np.arange(self.n) * self.dt
        if window is None:
            return np.ones((1, self.n))
        t0, t1 = window
        if not (0 <= t0 < t1 <= self.n * self.dt + 1e-12):
            raise ValueError(f"RMS window ({t0}, {t1}) s must satisfy 0 <= start < "
                             f"end <= horizon = {self.n * self.dt:g} s")
        w = ((t >= t0 - 1e-9 * self.dt) & (t < t1 - 1e-9 * self.dt)).astype(float)
        if not w.any():
            raise ValueError(f"RMS window ({t0}, {t1}) s holds no sample of the "
                             f"{self.dt:g} s grid: widen it")
        return w.reshape(1, -1)

    def run(self, road, p, window=None):
        """Simulate one design from rest at static equilibrium.

        Parameters
        ----------
        road : array_like
            See :meth:`inputs`.
        p : array_like
            Parameter vector in the order of ``model.parameters``.
        window : (float, float), optional
            RMS window, s.

        Returns
        -------
        SimulationResult

        Raises
        ------
        ValueError
            ``p`` refused by the parameter dataclass's rules, or a non-finite
            road sample.
        """
        p = self.base.check_p(p)  # the parameter dataclass's rules
        U = self.inputs(road)
        _, q, qmax, Y = self.trajectory(np.zeros(self.model.nx), U, self.window(window),
                                        np.asarray(p, float))
        hist = pd.DataFrame(np.array(Y.full()).T, columns=list(self.model.outputs))
        for i, name in reversed(list(enumerate(self.model.inputs))):
            hist.insert(0, name, U[i])
        hist.insert(0, "t", np.arange(self.n) * self.dt)
        return SimulationResult(hist, self.criteria(q, qmax))

    def run_batch(self, road, P, window=None, threads=2):
        """Criteria of many designs on the same road (common random numbers).

        Parameters
        ----------
        P : array_like, shape (k, n_p)
            One design per row.

        Returns
        -------
        list of dict
            Criteria per design; a design whose simulation is not finite gives
            NaN criteria.

        Raises
        ------
        ValueError
            A row that the parameter dataclass's rules refuse (named with its
            row): raw vectors are the caller's input, so they are refused,
            never turned into ``inf``; design problems keep their candidates
            inside bounds that satisfy the rules.
        """
        self.base.check_p(P)  # every row, by the parameter dataclass's rules
        P = np.atleast_2d(np.asarray(P, float))
        F = self.batch(P.shape[0], threads)
        _, q, qmax = F(np.zeros(self.model.nx), self.inputs(road), self.window(window), P.T)
        q, qmax = np.array(q.full()), np.array(qmax.full())
        return [self.criteria(q[:, i], qmax[:, i]) for i in range(P.shape[0])]
