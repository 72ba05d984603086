r"""Gradient cross-check: IPOPT on the multiple-shooting NLP and on the stationary cost.

Time domain (:func:`solve_shooting`): for each road realisation :math:`r`
the node states :math:`X^r_k` of the :math:`N` shooting intervals are
decision variables next to the (bounded) design variables :math:`p`:

.. math::

    \min_{p, X} \; \frac{1}{R}\sum_r J\big(q^r(X^r, p)\big)
    \quad \text{s.t.} \quad X^r_{k+1} = F(X^r_k, U^r_k, p),\;
    X^r_0 = 0,\; p_{lo} \le p \le p_{hi}

with :math:`q^r` the quadratures accumulated over the intervals
(:mod:`design.shooting`) and :math:`J` the normalised cost on the same road
realisations as the evolution strategy. The design variables are scaled to the
unit box; derivatives are exact (CasADi AD); IPOPT's Hessian is exact by
default or L-BFGS (``hessian="limited-memory"``).

Stationary (:func:`solve_stationary`): IPOPT on :math:`J(p)` from the
Lyapunov evaluator, no constraints but the bounds.

Both are :func:`solve`: the cost is the problem's declared objective taken
from its symbolic criteria (:meth:`design.problem.Problem.symbolic`), so a
problem that minimises another criterion needs no new code path here.
"""

from dataclasses import dataclass, field
import time

import casadi as ca
import numpy as np

__all__ = ["NLPResult", "solve", "solve_shooting", "solve_stationary", "scaled_parameters"]


@dataclass
class NLPResult:
    """IPOPT outcome, shaped like ``scipy.optimize.OptimizeResult``."""

    x: np.ndarray
    fun: float
    nit: int
    nfev: int
    success: bool
    message: str
    seconds: float
    active_bounds: dict = field(default_factory=dict)
    max_gap: float = 0.0


def scaled_parameters(problem):
    """Unit-box design symbols ``s`` and the full parameter vector ``p(s)``.

    ``problem.symbolic(p, x0).criteria`` are then the criteria as CasADi
    expressions of ``s`` (and of the extra variables ``w``), what an NLP with
    constraints on criteria is built from.

    Parameters
    ----------
    problem : design.problem.Problem

    Returns
    -------
    s : casadi.MX
        ``(n_var,)`` design variables in the unit box.
    p : casadi.MX
        Full parameter vector, ``lo + (hi - lo) s`` at the design entries.
    """
    lo, hi = problem.bounds[:, 0], problem.bounds[:, 1]
    s = ca.MX.sym("s", len(problem.variables))
    p = ca.MX(ca.DM(problem.p0))
    for j, i in enumerate(problem.index):
        p[i] = lo[j] + (hi[j] - lo[j]) * s[j]
    return s, p


def _ipopt_options(hessian, max_iter, tol, verbose):
    return {"ipopt.print_level": 5 if verbose else 0, "print_time": False,
            "ipopt.sb": "yes", "ipopt.max_iter": max_iter, "ipopt.tol": tol,
            "ipopt.hessian_approximation": hessian}


def _finish(problem, solver, sol, x_of, t0, max_gap=0.0):
    stats = solver.stats()
    # IPOPT relaxes bounds by ~1e-8: report the design on the box
    x = np.clip(np.asarray(x_of(sol["x"])).ravel(), problem.bounds[:, 0], problem.bounds[:, 1])
    return NLPResult(x=x, fun=float(sol["f"]), nit=int(stats.get("iter_count", -1)),
                     nfev=int(stats.get("n_call_nlp_f", -1)),
                     success=bool(stats.get("success", False)),
                     message=str(stats.get("return_status", "")),
                     seconds=time.perf_counter() - t0,
                     active_bounds=problem.active_bounds(x), max_gap=max_gap)


def solve(problem, x0=None, hessian="exact", max_iter=200, tol=1e-10, verbose=False):
    """IPOPT on the declared objective of ``problem``, design variables in the unit box.

    Parameters
    ----------
    problem : design.problem.Problem
        Any problem with :meth:`~design.problem.Problem.symbolic` criteria
        (time-domain: the shooting NLP with its evaluator's ``N`` intervals;
        stationary: the Lyapunov cost; mean: both stacked).
    x0 : array_like, optional
        Initial design (physical units), within the bounds (refused
        otherwise); ``problem.x0`` by default.
    hessian : {"exact", "limited-memory"}
    max_iter : int
    tol : float
        IPOPT's ``tol``.
    verbose : bool
        Print IPOPT's iterations.

    Returns
    -------
    NLPResult
    """
    t0 = time.perf_counter()
    x0 = problem.check_start(problem.x0 if x0 is None else x0)
    s, p = scaled_parameters(problem)
    sym = problem.symbolic(p, x0)
    J = sym.criteria[problem.objective]
    opts = _ipopt_options(hessian, max_iter, tol, verbose)
    lo, hi = problem.bounds[:, 0], problem.bounds[:, 1]
    ns = len(lo)
    if not sym.w:  # design variables only
        solver = ca.nlpsol("stationary", "ipopt", {"x": s, "f": J}, opts)
        sol = solver(x0=problem.to_unit(x0), lbx=0, ubx=1)
        x_of = lambda v: lo + (hi - lo) * np.asarray(v).ravel()
        return _finish(problem, solver, sol, x_of, t0)
    nlp = {"x": ca.vertcat(s, *sym.w), "f": J, "g": ca.vertcat(*sym.g)}
    solver = ca.nlpsol("shooting", "ipopt", nlp, opts)
    sol = solver(x0=np.concatenate([problem.to_unit(x0)] + sym.w0),
                 lbx=np.concatenate([np.zeros(ns)] + sym.lbw),
                 ubx=np.concatenate([np.ones(ns)] + sym.ubw), lbg=0, ubg=0)
    x_of = lambda v: lo + (hi - lo) * np.asarray(v[:ns]).ravel()
    max_gap = float(np.max(np.abs(np.asarray(sol["g"])))) if sol["g"].numel() else 0.0
    return _finish(problem, solver, sol, x_of, t0, max_gap)


def solve_shooting(problem, x0=None, hessian="exact", max_iter=200, tol=1e-10,
                   verbose=False):
    """IPOPT on the multiple-shooting NLP of a :class:`~design.problem.TimeDomainProblem`.

    Parameters
    ----------
    problem : TimeDomainProblem
        Its evaluator's ``N`` sets the shooting intervals.
    x0 : array_like, optional
        Initial design (physical units); ``problem.x0`` by default. The node
        states start from a simulation of ``x0``.
    hessian : {"exact", "limited-memory"}
    max_iter : int
    tol : float
    verbose : bool

    Returns
    -------
    NLPResult
    """
    return solve(problem, x0, hessian, max_iter, tol, verbose)


def solve_stationary(problem, x0=None, hessian="exact", max_iter=200, tol=1e-12,
                     verbose=False):
    """IPOPT on the stationary cost of a :class:`~design.problem.StationaryProblem`.

    Parameters
    ----------
    problem : StationaryProblem
    x0 : array_like, optional
        Initial design (physical units); ``problem.x0`` by default.
    hessian : {"exact", "limited-memory"}
    max_iter : int
    tol : float
    verbose : bool
    """
    return solve(problem, x0, hessian, max_iter, tol, verbose)
