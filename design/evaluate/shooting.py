r"""Integrator-based multiple-shooting evaluator.

The horizon holds :math:`n` road samples of :math:`\Delta t`; over sample
:math:`k` the input is :math:`u_k + s\,\Delta u_k`, :math:`s = (t - t_k)/\Delta t`,
with :math:`\Delta u_k` from the profile's hold (:mod:`models.road`: the
random road linear between its samples, the step held;
:meth:`MultipleShooting.inputs`). The samples are grouped into :math:`N`
shooting intervals of :math:`L = n/N` samples, each sample integrated with
:math:`M` steps of the chosen integrator (:mod:`design.evaluate.integrators`). One
construction serves both uses:

* numeric evaluation (simulation, the evolution strategy): the intervals are
  chained, :math:`X_{k+1} = F(X_k, U_k, p)`;
* an NLP (the IPOPT cross-check): the node states :math:`X_k` are decision
  variables and :meth:`MultipleShooting.gaps` gives the continuity
  constraints :math:`X_{k+1} - F(X_k, U_k, p) = 0` (for a linear model by
  superposition, :math:`F(X_k, U_k, p) = \Phi(p)^L X_k + F(0, U_k, p)`).

Inside an interval, blocks of :math:`S` samples are unrolled into one SX
Function (for an affine state equation as
:math:`x^+ = \Phi(p) x + \Gamma(p) u + \Gamma_1(p)\,\Delta u`, with
:math:`\Phi, \Gamma, \Gamma_1` computed once per block from the fixed-step
scheme) and chained with ``mapaccum``.
Alongside the states every block accumulates, for each output :math:`y_j`,
:math:`\sum w y_j^2`, :math:`\sum w y_j`, :math:`\max w |y_j|` and the
lift-off count (see :mod:`design.evaluate.criteria`). The ISO 2631-1 :math:`W_k`
filter is appended to the model (output ``acc_wk``) unless
``weighting=False``. Long horizons are cut into chunks of at most
:data:`CHUNK` samples, one Function called in turn with the states and the
accumulators carried over, so memory grows linearly with the horizon.

Fast path: for a linear model and a fixed-step scheme, :meth:`~MultipleShooting.run`
and :meth:`~MultipleShooting.criteria` use a compiled numeric recursion
(:mod:`design.evaluate.linear_kernel`): the same one-sample map (for an
input linear between its samples in a shifted state, with the operations of
a held one), many designs in lockstep, only the accumulators a request
needs. For a nonlinear model and a fixed-step scheme they use the
same scheme written as generated C (:mod:`design.evaluate.nonlinear_kernel`): the
scalar graph of one sample, designs in lockstep, vector math. The criteria
agree with the symbolic path to rounding (1e-12 relative). The symbolic path
serves derivatives (IPOPT, :meth:`gaps`), adaptive integrators, and runs
without a C compiler.

Stability: for a linear model the spectral radius of :math:`\Phi` is checked
per design (:meth:`~MultipleShooting.spectral_radius`); an unstable
discretisation of stable dynamics gives a ``ValueError`` naming a stable
``M`` in :meth:`~MultipleShooting.run` (a design unstable itself is simulated,
its response grows), and ``inf`` criteria of a batch in
:meth:`~MultipleShooting.criteria`.
"""

import functools
import os
from dataclasses import dataclass

import casadi as ca
import numpy as np
import pandas as pd

from models.weighting import with_wk

from design.evaluate.criteria import (accumulator_layout, criteria_from_accumulators,
                                      lift_off_names)
from design.evaluate.integrators import (ADAPTIVE, check_integrator, fixed_step, one_sample_map,
                                        stable_steps)
from design.evaluate.jit import compile_function, compiler
from design.evaluate.linear_kernel import STABILITY_TOL, Kernel, LinearMap
from design.evaluate.nonlinear_kernel import NonlinearKernel
from design.evaluate.nonlinear_kernel import supported as nonlinear_supported
from design.evaluate.stationary import continuous_stability
from design.interrupts import reraising
from models.road import hold_of, increments

__all__ = ["MultipleShooting", "SimulationResult", "UnstableStep", "largest_divisor", "CHUNK"]

_CACHE = {}

CHUNK = 10000
"""Samples per chunk of the symbolic trajectory (memory linear in the horizon)."""


def _flat(v):
    """A numeric CasADi or numpy value as a flat float array."""
    return np.array(v.full() if isinstance(v, ca.DM) else v, dtype=float).ravel()


def largest_divisor(n, at_most):
    """Largest divisor of ``n`` that is ``<= at_most``."""
    return max(d for d in range(1, min(n, at_most) + 1) if n % d == 0)


class UnstableStep(ValueError):
    """The fixed-step recursion is unstable for a design whose dynamics are stable.

    Attributes
    ----------
    integrator : str
    dt : float
        Sample time, s.
    M : int
        Steps per sample used.
    stable_M : int or None
        The smallest stable ``M`` (None: none up to a million).
    rho : float
        Spectral radius of the one-sample recursion.
    """

    def __init__(self, integrator, dt, M, stable_M, rho):
        hint = f", e.g. M = {stable_M}" if stable_M else ""
        super().__init__(f"the {integrator} step with dt = {dt:g} s (M = {M}) is unstable for "
                         f"this design (spectral radius {rho:.6g}): use a smaller dt or more "
                         f"substeps M{hint}")
        self.integrator, self.dt, self.M, self.stable_M, self.rho = (integrator, dt, M,
                                                                     stable_M, rho)


@dataclass
class SimulationResult:
    """Time histories and criteria of one simulation.

    Attributes
    ----------
    history : pandas.DataFrame
        One row per sample ``t_k``, columns ``t`` (s), the inputs and every
        model output (SI units).
    criteria : dict
        See :mod:`design.evaluate.criteria`.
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
        Compile the simulation Functions (None: when a C compiler exists).
    fast : bool or None
        Use the numeric fast path (None: when the scheme is fixed-step and a
        C compiler exists, :mod:`design.evaluate.linear_kernel` for a linear model,
        :mod:`design.evaluate.nonlinear_kernel` otherwise; False: never;
        ``SUSPENSION_FAST=0`` also switches it off).
    """

    def __init__(self, model, n, dt, N=1, M=1, integrator="rk4", weighting=True,
                 block=20, jit=None, fast=None):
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
        self.q_names, self.qmax_names = accumulator_layout(self.model.outputs,
                                                           self.model.pools)
        self._key = (self.model.f.serialize(), self.n, self.dt, self.N, self.M,
                     self.integrator, self.S, self.jit)
        self.linear = integrator not in ADAPTIVE and self.model.is_linear
        self._fast = fast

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
        """SX block ``(x0, u[2 nu x S], w[1 x S], p) -> (xf, q, qmax, y[ny x S])``
        (the rows of ``u``: each input at the start of the sample, then its change
        over it, :meth:`inputs`)."""
        return self._cached("block", self._build_block)

    def _build_block(self):
        m, S = self.model, self.S
        np_ = len(m.parameters)
        sym = ca.MX if self.integrator in ADAPTIVE else ca.SX
        x0 = sym.sym("x0", m.nx)
        UD = sym.sym("u", 2 * m.nu, S)
        U, dU = UD[:m.nu, :], UD[m.nu:, :]
        W = sym.sym("w", 1, S)
        p = sym.sym("p", np_)
        if self.integrator in ADAPTIVE:
            t = ca.MX.sym("t")
            dae = {"x": ca.MX.sym("x", m.nx), "u": ca.MX.sym("u", 2 * m.nu),
                   "p": ca.MX.sym("p", np_), "t": t}
            ua, dua = dae["u"][:m.nu], dae["u"][m.nu:]
            dae["ode"] = m.f(dae["x"], ua + t / self.dt * dua, dae["p"])[0]
            # one call per sample: a multi-point call over the kinks (or jumps) of
            # the input makes CVODES fail its error test on rough roads
            I = ca.integrator("I", self.integrator, dae, 0, self.dt,
                              {"abstol": 1e-10, "reltol": 1e-8})
            cols, x = [], x0
            for k in range(S):
                cols.append(x)
                x = I(x0=x, u=UD[:, k], p=p)["xf"]
            X, xf = ca.horzcat(*cols), x
        else:
            cols, x = [], x0
            if m.is_linear:  # affine map: Phi, Gamma, Gamma1 once per block
                Phi, Gam, Gam1 = self.one_sample_map(p)
                step = lambda xk, uk, duk: (ca.mtimes(Phi, xk) + ca.mtimes(Gam, uk)
                                            + ca.mtimes(Gam1, duk))
            else:
                F = fixed_step(m, self.dt, self.integrator, self.M)
                step = lambda xk, uk, duk: F(xk, uk, duk, p)
            for k in range(S):
                cols.append(x)
                x = step(x, U[:, k], dU[:, k])
            X, xf = ca.horzcat(*cols), x
        Y = m.f.map(S)(X, U, p)[1]
        Wy = ca.repmat(W, m.ny, 1)
        if m.contact is not None:  # the model's own (unsmoothed) contact force <= 0
            lift = ca.sum2(W * (m.contact.map(S)(X, U, p) <= 0))
        elif m.load is None or not m.tyres:  # no static load: lift-off is not defined
            lift = ca.repmat(ca.sum2(W) * np.nan, max(1, len(m.tyres)), 1)
        else:  # the linear tire: contact force load + dtl <= 0, per tyre
            load = m.static_load(p)
            lift = ca.vertcat(*[ca.sum2(W * (Y[m.output_index(t), :] <= -load[i]))
                                for i, t in enumerate(m.tyres)])
        q = ca.vertcat(ca.sum2(Wy * Y ** 2), ca.sum2(Wy * Y), lift, ca.sum2(W))
        qmax = ca.vertcat(*[ca.mmax(ca.fabs(Y[j, :]) * W) for j in range(m.ny)])
        return ca.Function("block", [x0, UD, W, p], [xf, q, qmax, Y],
                           ["x0", "u", "w", "p"], ["xf", "q", "qmax", "y"])

    def _accumulate(self, count, history=True):
        """``count`` blocks chained, accumulators carried:
        ``(z0, u, w, p) -> (zf[, y])`` with ``z = (x, q, qmax)``."""
        def build():
            m, B = self.model, self.block
            nq = len(self.q_names)
            z = ca.MX.sym("z", m.nx + nq + len(self.qmax_names))
            U = ca.MX.sym("u", 2 * m.nu, self.S)
            W = ca.MX.sym("w", 1, self.S)
            p = ca.MX.sym("p", len(m.parameters))
            xf, q, qmax, Y = B(z[:m.nx], U, W, p)
            znext = ca.vertcat(xf, z[m.nx:m.nx + nq] + q, ca.fmax(z[m.nx + nq:], qmax))
            step = ca.Function("chain_step", [z, U, W, p], [znext] + ([Y] if history else []))
            return step.mapaccum("chain", count)
        return self._cached(("accumulate", count, history), build)

    def _pieces(self, count):
        """Blocks per chunk: ``count`` blocks in chunks of at most :data:`CHUNK`
        samples (equal chunks when a divisor is close, else one remainder)."""
        most = max(1, CHUNK // self.S)
        per = largest_divisor(count, most)
        if 4 * per < min(count, most):
            per = most
        return [per] * (count // per) + ([count % per] if count % per else [])

    def _chunks(self, count):
        """Each chunk of ``count`` blocks in turn (:meth:`_pieces`): ``(c, cols)``,
        its number of blocks and the slice of its samples."""
        start = 0
        for c in self._pieces(count):
            yield c, slice(start * self.S, (start + c) * self.S)
            start += c

    def _chain(self, count, name, history=True):
        """``count`` blocks chained: ``(x0, u, w, p) -> (xf, q, qmax[, y])``.

        The blocks run in chunks of at most :data:`CHUNK` samples (one
        Function, called in turn, plus one for the remainder), so the graph and
        its memory grow linearly with ``count``; the accumulation order is the
        same as one chain over the whole horizon.
        """
        m = self.model
        nq, nqm = len(self.q_names), len(self.qmax_names)
        x0 = ca.MX.sym("x0", m.nx)
        Ua = ca.MX.sym("u", 2 * m.nu, self.S * count)
        Wa = ca.MX.sym("w", 1, self.S * count)
        p = ca.MX.sym("p", len(m.parameters))
        z, Ys = ca.vertcat(x0, ca.DM.zeros(nq + nqm)), []
        for c, cols in self._chunks(count):
            out = self._accumulate(c, history).call([z, Ua[:, cols], Wa[:, cols], p])
            z = out[0][:, -1]
            Ys += out[1:]
        return ca.Function(name, [x0, Ua, Wa, p],
                           [z[:m.nx], z[m.nx:m.nx + nq], z[m.nx + nq:]]
                           + ([ca.horzcat(*Ys)] if history else []),
                           ["x0", "u", "w", "p"], ["xf", "q", "qmax", "y"][:3 + history])

    @property
    def interval(self):
        """One shooting interval ``F: (x0, u[2 nu x L], w[1 x L], p) -> (xf, q, qmax, y)``."""
        return self._cached("interval", lambda: self._chain(self.L // self.S, "interval"))

    def trajectory(self, x0, u, w, p):
        """The whole horizon by the symbolic path: compiled chunks called in turn.

        The chunks are those of :meth:`_chain` (at most :data:`CHUNK` samples,
        each compiled once), their accumulators carried from one to the next;
        the history is written into one array.

        Parameters
        ----------
        x0 : array_like, shape (nx,)
            Initial state.
        u, w : ndarray, shapes (2 nu, n), (1, n)
            Inputs and their changes, and the RMS window (:meth:`inputs`,
            :meth:`window`).
        p : array_like, shape (n_p,)
            Parameter vector.

        Returns
        -------
        xf : ndarray, shape (nx,)
            Final state.
        q, qmax : ndarray
            Accumulators (:func:`design.evaluate.criteria.accumulator_layout`).
        y : ndarray, shape (ny, n)
            Outputs at every sample.
        """
        m = self.model
        nq = len(self.q_names)
        Y = np.empty((self.n, m.ny))
        z = np.concatenate([np.asarray(x0, float).ravel(), np.zeros(nq + len(self.qmax_names))])
        for c, cols in self._chunks(self.n // self.S):
            f = self._cached(("chunk", c), lambda: compile_function(self._accumulate(c), self.jit))
            zs, Yc = f(z, u[:, cols], w[:, cols], p)
            z = np.array(zs[:, -1].full()).ravel()
            Y[cols] = np.array(Yc.full()).T
        return z[:m.nx], z[m.nx:m.nx + nq], z[m.nx + nq:], Y.T

    @property
    def kernel(self):
        """Criteria only, compiled: ``(x0, u[2 nu x n], w[1 x n], p) -> (xf, q, qmax)``."""
        return self._cached(
            "kernel",
            lambda: compile_function(self._chain(self.n // self.S, "kernel", False), self.jit))

    def batch(self, size, threads=2):
        """``kernel`` mapped over ``size`` parameter columns (threads)."""
        return self._cached(("batch", size, threads),
                            lambda: self.kernel.map(size, "thread", threads))

    # ---- multiple shooting ----
    def gaps(self, X, u, w, p, threads=2):
        r"""Continuity constraints and accumulators over the N intervals.

        For a linear model the end states are written by superposition,
        :math:`F(X_k, U_k, p) = \Phi(p)^L X_k + F(0, U_k, p)`
        (:meth:`transition`): the constraint Jacobian then needs derivatives of
        the chained samples in the design parameters only, not in the
        :math:`n_x` node states (4-5x cheaper to form for the twin car).

        Parameters
        ----------
        X : casadi.MX, shape (nx, N + 1)
            Node states.
        u, w : array_like, shapes (2 nu, n), (1, n)
            :meth:`inputs` and :meth:`window`.
        p : casadi.MX

        Returns
        -------
        gaps : casadi.MX, shape (nx, N)
            ``X[:, k+1] - F(X[:, k], U_k, p)``.
        q, qmax : casadi.MX
            Accumulators summed (maxed) over the intervals.
        """
        Fm = self.interval.map(self.N, "thread", threads)
        u = ca.DM(np.asarray(u, float).reshape(2 * self.model.nu, self.n))
        w = ca.DM(np.asarray(w, float).reshape(1, self.n))
        xf, q, qmax, _ = Fm(X[:, :-1], u, w, p)
        if self.linear:  # superposition: derivatives in p only through the chain
            forced = Fm(ca.DM.zeros(self.model.nx, self.N), u, w, p)[0]
            xf = ca.mtimes(self.transition(p), X[:, :-1]) + forced
        qmax = ca.vertcat(*[ca.mmax(qmax[j, :]) for j in range(qmax.shape[0])])
        return X[:, 1:] - xf, ca.sum2(q), qmax

    def one_sample_map(self, p):
        r"""The one-sample map of a linear model,
        :math:`x^+ = \Phi(p) x + \Gamma(p) u + \Gamma_1(p)\,\Delta u`.

        From the fixed-step scheme (``M`` steps of ``integrator`` over ``dt``,
        the input ``u + s du`` over the sample;
        :func:`design.evaluate.integrators.one_sample_map`), as a CasADi
        expression of ``p``.

        Parameters
        ----------
        p : casadi.SX, casadi.MX or array_like
            Full parameter vector.

        Returns
        -------
        Phi, Gamma, Gamma1 : shapes (nx, nx), (nx, nu), (nx, nu)
        """
        if not self.linear:
            raise ValueError("the one-sample map is defined for a linear model "
                             "with a fixed-step scheme only")

        return self._cached("one_sample_map", lambda: one_sample_map(
            self.model, self.dt, self.integrator, self.M))(p)

    def transition(self, p):
        r"""The state transition over one shooting interval, :math:`\Phi(p)^L`.

        :math:`\Phi` is the one-sample map of the fixed-step scheme (as in
        :attr:`block`), raised to the power :math:`L` by repeated squaring.

        Parameters
        ----------
        p : casadi.MX or array_like
            Full parameter vector.

        Returns
        -------
        casadi.MX or casadi.DM, shape (nx, nx)
        """
        if not self.linear:
            raise ValueError("the transition matrix is defined for a linear model "
                             "with a fixed-step scheme only")

        def build():
            ps = ca.SX.sym("p", len(self.model.parameters))
            out, base, k = None, self.one_sample_map(ps)[0], self.L
            while k:
                if k & 1:
                    out = base if out is None else ca.mtimes(out, base)
                k >>= 1
                if k:
                    base = ca.mtimes(base, base)
            return ca.Function("transition", [ps], [out])
        return self._cached("transition", build)(p)

    # ---- numeric use ----
    def from_accumulators(self, q, qmax):
        """Criteria dict from numeric accumulators (:mod:`design.evaluate.criteria`)."""
        return {k: float(v) for k, v in criteria_from_accumulators(
            _flat(q), _flat(qmax), self.model.outputs, pools=self.model.pools).items()}

    def _columns(self, q, qmax):
        """One criteria dict per column of the accumulators ``q`` ``(nq, k)`` and ``qmax``
        ``(ny, k)``: :meth:`from_accumulators` of each, every column at once when ``k > 1``
        (the same operations, on rows)."""
        if q.shape[1] == 1:
            return [self.from_accumulators(q[:, 0], qmax[:, 0])]
        crit = criteria_from_accumulators(q, qmax, self.model.outputs, pools=self.model.pools)
        values = np.array(list(crit.values()), float)   # (criteria, k)
        return [dict(zip(crit, column)) for column in values.T.tolist()]

    def inputs(self, road):
        """Input matrix ``(2 nu, n)`` from a road profile: each input at the start of
        each sample (rows ``0 .. nu - 1``), then its change over the sample.

        Over sample ``k`` the input is ``u_k + s du_k``, ``s = (t - t_k) / dt``
        in ``[0, 1)``, ``du_k`` by the road's hold (:mod:`models.road`): a
        :class:`~models.road.RoadProfile`'s own (the random road's
        ``"linear"``, ``du_k = u_{k+1} - u_k``; the step's ``"zero"``,
        ``du_k = 0``), ``"linear"`` for a plain array or input matrix.
        ``road`` is a profile of ``n + 1`` samples (or ``n``: the last
        interval then held, which moves only the final state), or a full
        input matrix for models with more inputs than the road. A NaN or
        infinite entry is refused (ValueError naming the first such sample).

        Parameters
        ----------
        road : RoadProfile or array_like, shape (n,), (n + 1,), (nu, n) or (nu, n + 1)
            Road elevation profile, m, on the evaluator's grid (sample ``k`` at
            ``t = k dt``), or the full input matrix in the order of
            ``model.inputs`` (the road first); real numbers only.

        Returns
        -------
        numpy.ndarray, shape (2 nu, n)
            For a profile, the road in row 0, its change in row ``nu``, and
            the other inputs at 0.

        Raises
        ------
        ValueError
            Values that are not real numbers, a non-finite entry, a wrong
            number of samples or inputs, or a profile on another grid.
        """
        return self._inputs(road)[0]

    def _inputs(self, road):
        """:meth:`inputs` and, per input, whether it is linear between its samples."""
        if getattr(road, "dt", self.dt) != self.dt and \
                abs(road.dt / self.dt - 1) > 1e-9:
            raise ValueError(f"the road profile is sampled at dt = {road.dt:g} s; this "
                             f"evaluator steps dt = {self.dt:g} s: resample the road")
        hold = hold_of(road)
        kind = np.asarray(road).dtype.kind
        if kind not in "iuf":
            raise ValueError(f"road must hold real numbers (elevations, m; got "
                             f"{np.asarray(road).dtype} values)")
        r = np.asarray(road, float)
        m = self.model
        bad = () if np.isfinite(r).all() else np.argwhere(~np.isfinite(r))
        if len(bad):  # NaN or inf: every criterion would be NaN without an error
            at = (f"sample {bad[0][0]}" if r.ndim == 1 else
                  f"input {bad[0][0]} ({m.inputs[bad[0][0]] if bad[0][0] < m.nu else '?'}), "
                  f"sample {bad[0][1]}")
            raise ValueError(f"road has a non-finite value {float(r[tuple(bad[0])])!r} at {at} "
                             f"(t = {bad[0][-1] * self.dt:g} s; {len(bad)} non-finite in all): "
                             "give a finite profile")
        U = np.empty((2 * m.nu, self.n))  # C-contiguous: what the kernels read
        if r.ndim == 1:
            if m.wheelbase is not None:
                raise ValueError(f"model {m.name!r} has a front and a rear road: give the (2, "
                                 f"{self.n + 1}) input matrix of models.wheelbase.axle_inputs "
                                 "(the rear road is the front's delayed), not one profile")
            if r.size not in (self.n, self.n + 1):
                raise ValueError(f"road has {r.size} samples; this evaluator needs "
                                 f"{self.n} (or {self.n + 1}): horizon {self.n * self.dt:g} s "
                                 f"at dt = {self.dt:g} s")
            U[0] = r[:self.n]
            increments(r, self.n, hold, out=U[m.nu])
            U[1:m.nu] = U[m.nu + 1:] = 0.0
            return U, (hold == "linear",) + (False,) * (m.nu - 1)
        if r.ndim != 2 or r.shape[0] != m.nu or r.shape[1] not in (self.n, self.n + 1):
            raise ValueError(f"input matrix has shape {r.shape}; expected "
                             f"({m.nu}, {self.n}) for inputs {m.inputs} (or n + 1 = "
                             f"{self.n + 1} columns)")
        U[:m.nu] = r[:, :self.n]
        increments(r, self.n, hold, out=U[m.nu:])
        return U, (hold == "linear",) * m.nu

    def window(self, window=None):
        """Window weights ``(1, n)``: 1 inside ``[t_start, t_end)``, 0 outside
        (read-only; each window computed once per evaluator).

        Parameters
        ----------
        window : (float, float) or None
            Start and end time, s (None: the whole horizon).
        """
        key = None if window is None else tuple(window)
        cache = self.__dict__.setdefault("_windows", {})
        if key not in cache:
            if len(cache) > 16:
                cache.clear()
            w = self._window(key)
            w.setflags(write=False)
            cache[key] = w
        return cache[key]

    def _window(self, window):
        """:meth:`window`, computed."""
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

    # ---- fast path and stability (linear models, fixed-step schemes) ----
    @property
    def linear_map(self):
        """The one-sample map split by kind (:class:`design.evaluate.linear_kernel.LinearMap`)
        of a random road (the road linear between its samples, any other input held),
        or None for a nonlinear model or an adaptive integrator."""
        if not self.linear:
            return None
        return self._linear_map((True,) + (False,) * (self.model.nu - 1))

    def _linear_map(self, linear):
        """The :class:`~design.evaluate.linear_kernel.LinearMap` for the inputs
        ``linear`` between their samples (a tuple of bool, :meth:`_inputs`)."""
        key = ("linear_map", self._key[0], self.dt, self.integrator, self.M, tuple(linear))
        if key not in _CACHE:
            _CACHE[key] = LinearMap(self.model, self.dt, self.integrator, self.M, linear)
        return _CACHE[key]

    @property
    def fast(self):
        """True when :meth:`run` and :meth:`criteria` take the numeric fast path."""
        if self._fast is False or os.environ.get("SUSPENSION_FAST", "1") == "0":
            return False
        if self.integrator in ADAPTIVE or compiler() is None:
            return False
        if not self.linear:
            key = ("nonlinear_supported", self._key[0])
            if key not in _CACHE:
                _CACHE[key] = nonlinear_supported(self.model)
            return _CACHE[key]
        return self.linear_map.outputs_supported

    def spectral_radius(self, P):
        """Spectral radius of the one-sample map per design.

        Parameters
        ----------
        P : array_like, shape (k, n_p) or (n_p,)

        Returns
        -------
        ndarray, shape (k,)
            NaN for a nonlinear model or an adaptive integrator. Above
            ``1 + 1e-9`` the fixed-step recursion is unstable.
        """
        P = np.atleast_2d(np.asarray(P, float))
        if not self.linear:
            return np.full(P.shape[0], np.nan)
        lm = self.linear_map
        return lm.spectral_radius(lm.coefficients(P))

    def _check_stable(self, p, rho):
        """ValueError naming the remedy when the fixed-step recursion is unstable
        for a design whose dynamics are stable (a design unstable itself is
        simulated: its response grows, as the physics does)."""
        if not rho > 1 + STABILITY_TOL:
            return
        lam = np.linalg.eigvals(self.model.linearize(np.asarray(p, float))[0])
        if continuous_stability(lam)[2] == 1:
            return
        raise UnstableStep(self.integrator, self.dt, self.M,
                           stable_steps(self.integrator, lam, self.dt, STABILITY_TOL), rho)

    def check_stable(self, p):
        """:class:`UnstableStep` if the fixed-step recursion of a linear model
        is unstable for design ``p`` although its dynamics are stable (what
        :meth:`run` refuses); nothing for a nonlinear model.

        Parameters
        ----------
        p : array_like
            Parameter vector in the order of ``model.parameters``.
        """
        if self.linear:
            p = self.base.check_p(p)
            lm = self.linear_map
            self._check_stable(p, lm.spectral_radius(lm.coefficients(p[None, :]))[0])

    def _request(self, needed):
        """Accumulators for the criteria ``needed`` (None: all):
        ``(stats, lift, names)`` (each request worked out once per evaluator)."""
        key = None if needed is None else tuple(needed)
        cache = self.__dict__.setdefault("_requests", {})
        if key not in cache:
            if len(cache) > 64:
                cache.clear()
            cache[key] = self._work_out(needed)
        return cache[key]

    def _work_out(self, needed):
        """:meth:`_request`, worked out."""
        m = self.model
        table = {}
        for j, o in enumerate(m.outputs):
            table[f"{o}_rms"], table[f"{o}_mean"], table[f"{o}_peak"] = \
                [(j, "sq")], [(j, "sum")], [(j, "max")]
        for name, parts in m.pools:
            if all(o in m.outputs for o, _ in parts):
                table[f"{name}_rms"] = [(m.output_index(o), "sq") for o, _ in parts]
        if "travel_rms" in table:
            table["sws_rms"] = table["travel_rms"]
        # lift-off reads each tyre's load (a quarter car's "dtl", a half car's two)
        lifts = [(m.output_index(t), "lift") for t in m.tyres]
        if len(lifts) > 1:
            table.update((name, [w]) for name, w in zip(lift_off_names(m.tyres), lifts))
        table["lift_off_fraction"] = lifts
        names = list(table) if needed is None else list(needed)
        unknown = sorted(set(names) - set(table) - {"unstable"})
        if unknown:
            raise ValueError(f"unknown criteria {', '.join(unknown)}: choose from "
                             f"{', '.join(sorted(table))} or 'unstable'")
        want = sorted({w for name in names if name != "unstable" for w in table[name]})
        stats = tuple(w for w in want if w[1] != "lift")
        lift = tuple(j for j, kind in want if kind == "lift")
        if self.model.load is None or (self.linear_map is not None
                                       and self.linear_map.load is None):
            lift = ()
        return stats, lift, tuple(names)

    def _kernel(self, stats, lift, history=False, linear=None):
        """The compiled kernel of a request; ``linear``: the inputs linear between
        their samples (the linear kernel's map depends on it)."""
        key = ("kernel_c", self._key[0], self.dt, self.integrator, self.M, stats, lift, history)
        key += (tuple(linear),) if self.linear else (self.S,)
        if key not in _CACHE:
            _CACHE[key] = (Kernel(self._linear_map(linear), stats, lift, history)
                           if self.linear else
                           NonlinearKernel(self.model, self.dt, self.integrator, self.M, self.S,
                                           stats, lift, history))
        return _CACHE[key]

    def _accumulators(self, stats, lift, a, count):
        """Full ``(q, qmax)`` from a kernel's accumulators ``a`` ``(na,)`` or ``(na, k)``,
        one column per design (NaN where not kept)."""
        m = self.model
        ny = m.ny
        q = np.full((len(self.q_names),) + a.shape[1:], np.nan)
        qmax = np.full((ny,) + a.shape[1:], np.nan)
        for v, (j, kind) in zip(a, stats):
            if kind == "max":
                qmax[j] = v
            else:
                q[j + (ny if kind == "sum" else 0)] = v
        tyre = [m.output_index(t) for t in m.tyres]
        for i, j in enumerate(lift):  # each tyre's count in its place
            q[2 * ny + tyre.index(j)] = a[len(stats) + i]
        q[-1] = count
        return q, qmax

    @reraising  # CVODES turns SIGINT into CV_RHSFUNC_FAIL: an interrupt, not a failure
    def run(self, road, p, window=None, x0=None):
        """Simulate one design from rest at static equilibrium (or from ``x0``).

        Parameters
        ----------
        road : array_like
            See :meth:`inputs`.
        p : array_like
            Parameter vector in the order of ``model.parameters``.
        window : (float, float), optional
            RMS window, s.
        x0 : array_like, shape (nx,), optional
            Initial state of :attr:`model` (the W_k states included), e.g. a
            stationary sample (:mod:`design.evaluate.start`); default 0, at rest.

        Returns
        -------
        SimulationResult

        Raises
        ------
        ValueError
            ``p`` refused by the parameter dataclass's rules, a non-finite
            road sample, or a fixed-step recursion that is unstable for this
            design although its dynamics are stable (the message names a
            stable ``M``).
        """
        p = self.base.check_p(p)  # the parameter dataclass's rules
        U, linear = self._inputs(road)
        W = self.window(window)
        if self.linear:
            lm = self._linear_map(linear)
            C = lm.coefficients(p[None, :])
            self._check_stable(p, lm.spectral_radius(C)[0])
        if self.fast:
            stats, lift, _ = self._request(None)
            kern = self._kernel(stats, lift, history=True, linear=linear)
            _, a, Y = kern.run1(U, np.ascontiguousarray(W.ravel()),
                                C[:, 0] if self.linear else p, history=True, x0=x0)
            q, qmax = self._accumulators(stats, lift, a, W.sum())
        else:
            _, q, qmax, Y = self.trajectory(np.zeros(self.model.nx) if x0 is None else x0,
                                            U, W, p)
            Y = Y.T
        hist = pd.DataFrame(Y, columns=list(self.model.outputs), copy=False)
        for i, name in reversed(list(enumerate(self.model.inputs))):  # at the samples
            hist.insert(0, name, U[i])
        hist.insert(0, "t", np.arange(self.n) * self.dt)
        return SimulationResult(hist, self.from_accumulators(q, qmax))

    @reraising
    def criteria(self, road, P, window=None, threads=2, needed=None, X0=None):
        """Criteria of one design or of many on the same road (common random
        numbers), without the time series (:meth:`run`).

        Parameters
        ----------
        road : array_like
            See :meth:`inputs`.
        P : array_like, shape (n_p,) or (k, n_p)
            One design, or one per row.
        window : (float, float), optional
            RMS window, s.
        threads : int
            Threads sharing the designs.
        needed : iterable of str, optional
            The criteria wanted (names of :mod:`design.evaluate.criteria`, plus
            ``"unstable"``: 1.0 for a design whose fixed-step recursion is
            unstable, else 0.0); None: every criterion. The fast path then
            keeps only the accumulators these need.
        X0 : array_like, shape (k, nx), optional
            Initial state of each design (of :attr:`model`); default 0, at rest.

        Returns
        -------
        dict or list of dict
            The criteria of the design, or one dict per row (only the
            ``needed`` ones when given); a design whose fixed-step recursion
            is unstable (spectral radius above ``1 + 1e-9``, whether from the
            step or from the design's own dynamics) gives ``inf`` criteria;
            one whose simulation is not finite gives NaN criteria.

        Raises
        ------
        ValueError
            A design (a row, named) that the parameter dataclass's rules
            refuse: raw vectors are the caller's input, so they are refused,
            never turned into ``inf``; design problems keep their candidates
            inside bounds that satisfy the rules. One design whose stable
            dynamics the fixed-step recursion makes unstable, as :meth:`run`.
        """
        P = self.base.check_p(P)  # every row, by the dataclass's rules
        one = P.ndim == 1
        P = np.atleast_2d(P)
        k = P.shape[0]
        stats, lift, names = self._request(needed)
        (U, linear), W = self._inputs(road), self.window(window)
        stable = np.ones(k, bool)
        if self.linear:
            lm = self._linear_map(linear)
            C = lm.coefficients(P)
            rho = lm.spectral_radius(C)
            if one:
                self._check_stable(P[0], rho[0])
            stable = ~(rho > 1 + STABILITY_TOL)
        idx = np.flatnonzero(stable)
        if X0 is not None:
            X0 = np.asarray(X0, float)
            if X0.shape != (k, self.model.nx):
                raise ValueError(f"X0 has shape {X0.shape}; give ({k}, {self.model.nx}): one "
                                 f"initial state of {', '.join(self.model.states)} per design")
        out = [None] * k
        if idx.size and self.fast:
            kern = self._kernel(stats, lift, linear=linear)
            u, w = U, np.ascontiguousarray(W.ravel())
            # per design: its coefficients (linear) or its parameters (nonlinear)
            x0s = None if X0 is None else X0[idx]
            if idx.size == 1:
                A = kern.run1(u, w, C[:, idx[0]] if self.linear else P[idx[0]],
                              x0=None if x0s is None else x0s[0])[1][:, None]
            else:
                A = kern.run_many(u, w, np.ascontiguousarray(C[:, idx] if self.linear
                                                             else P[idx]), threads,
                                  X0=None if x0s is None else x0s.T)
            for i, crit in zip(idx, self._columns(*self._accumulators(stats, lift, A,
                                                                        W.sum()))):
                out[i] = crit
        elif idx.size:
            F = self.batch(idx.size, threads)
            _, q, qmax = F(np.zeros(self.model.nx) if X0 is None else X0[idx].T, U, W, P[idx].T)
            for i, crit in zip(idx, self._columns(np.array(q.full()), np.array(qmax.full()))):
                out[i] = crit
        keys = names if needed is not None else None
        result = []
        for i in range(k):
            crit = out[i] if stable[i] else dict.fromkeys(self._all_names, np.inf)
            if keys is not None:
                crit = {name: (0.0 if stable[i] else 1.0) if name == "unstable" else crit[name]
                        for name in keys}
            result.append(crit)
        return result[0] if one else result

    @functools.cached_property
    def _all_names(self):
        """Every criterion name, in the order of :mod:`design.evaluate.criteria` (once)."""
        return tuple(criteria_from_accumulators(np.ones(len(self.q_names)),
                                                np.ones(len(self.qmax_names)),
                                                self.model.outputs, pools=self.model.pools))
