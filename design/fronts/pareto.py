r"""Pareto fronts of a design problem: epsilon-constraint with IPOPT, and the multi-objective ES.

Both take a :class:`~design.problem.problem.Problem` (any model, either evaluator,
its bounds and its declared constraints) and two or three of its criteria
as objectives, and return one DataFrame per front, one row per point:
``method``, the design variables, every criterion of
:meth:`~design.problem.problem.Problem.evaluate`, and ``feasible``.

* :func:`design.fronts.epsilon.ipopt_front` -- the epsilon-constraint front
  with IPOPT (:mod:`design.fronts.epsilon`: every IPOPT front, on the
  problem's NLP of :mod:`design.optimize.nlp`); ``multiplier`` is the slope
  :math:`-\mathrm d f_1^*/\mathrm d\varepsilon`;
* :func:`es_front` -- :func:`design.fronts.moes.minimize_moes` on the problem's
  batched :meth:`~design.problem.problem.Problem.evaluate`, the constraints as
  ``g <= 0`` relative to their limits (constrained domination).
* :func:`front` -- either or both, each filtered by
  :func:`design.fronts.dominance.nondominated`.
"""

import numpy as np
import pandas as pd

from design.evaluate.sizes import MAX_FRONT_POINTS, check_size
from design.fronts.dominance import nondominated
from design.fronts.epsilon import ipopt_front, minimize_front
from design.fronts.moes import minimize_moes
from design.fronts.points import check_objectives, front_rows
from design.optimize.methods import METHODS, constraint_scale

__all__ = ["es_front", "front", "check_front_size", "FRONT_METHODS"]

FRONT_METHODS = ("ipopt", "es", "both")
"""Methods of :func:`front`."""


def es_front(problem, objectives, mu=40, max_generations=100, seed=1, sigma0=0.1,
             front_size=None, reference=None):
    """Evolutionary front of ``problem`` with the multi-objective ES.

    Parameters
    ----------
    problem : design.problem.problem.Problem
    objectives : (str, str) or (str, str, str)
        Any criteria (the damped modes too).
    mu : int
        Population, >= 4.
    max_generations : int
    seed : int
    sigma0 : float
        Initial step size, fraction of each bound range.
    front_size : int, optional
        Points returned, thinned from the archive (default `mu`).
    reference : array_like, optional
        Hypervolume reference point, for the history.

    Returns
    -------
    design.optimize.result.FrontResult
        That of :func:`design.fronts.moes.minimize_moes` (``x``, ``fun``,
        ``history`` per generation, ...) with ``frame``, a
        ``pandas.DataFrame`` of one row per point of the front
        (``method = "es"``), the criteria, ``feasible``. With no feasible
        design: the least infeasible points, ``feasible = False``, and
        ``frame.attrs["message"]`` says so.
    """
    objectives = check_objectives(problem, objectives)
    scale = [constraint_scale(c) for c in problem.constraints]

    def fun(X):
        fr = problem.evaluate(X, needed=set(objectives))
        F = np.column_stack([fr[o].to_numpy(float) if o in fr else np.full(len(X), np.nan)
                             for o in objectives])
        F[(fr["failure"] != "").to_numpy()] = np.nan
        G = np.zeros((len(X), len(problem.constraints)))
        for j, (c, sc) in enumerate(zip(problem.constraints, scale)):
            v = fr[c.criterion].to_numpy(float)
            G[:, j] = (v - c.limit) / sc if c.sense == "<=" else (c.limit - v) / sc
        return F, G

    res = minimize_moes(fun, problem.bounds, mu=mu, max_generations=max_generations,
                                 seed=seed, sigma0=sigma0, constraints="fun",
                                 names=problem.variables, objectives=list(objectives),
                                 reference=reference, front_size=front_size)
    out = front_rows(problem, res.x, "es")
    out.attrs.update(objectives=objectives, message=res.message, nfev=res.nfev,
                     success=res.success)
    res.frame = out
    return res


def check_front_size(points=None, mu=None):
    """Refuse a front of more than :data:`design.evaluate.sizes.MAX_FRONT_POINTS`
    IPOPT points or ES population (ValueError naming the size and the limit).

    Parameters
    ----------
    points : int, optional
        IPOPT points (one solve each).
    mu : int, optional
        ES population (evaluated every generation).
    """
    for value, what in ((points, "points of the IPOPT front (one solve each)"),
                        (mu, "population of the evolutionary front")):
        if value is not None:
            check_size(value, MAX_FRONT_POINTS, what, "ask for fewer")


def front(problem, objectives, method="both", points=30, mu=40, max_generations=100, seed=1,
          x0=None):
    """The non-dominated points of the IPOPT and/or ES fronts of ``problem``.

    Parameters
    ----------
    problem : design.problem.problem.Problem
    objectives : (str, str) or (str, str, str)
    method : {"ipopt", "es", "both"} or str
        ``"ipopt"``: :func:`ipopt_front`; ``"es"``: :func:`es_front`; any
        other method of :func:`design.optimize.methods.minimize` (a
        registered optimiser): :func:`minimize_front` with it (two
        objectives).
    points : int
        IPOPT (or epsilon-constraint) points.
    mu, max_generations, seed : int
        ES population, generations and seed.
    x0 : array_like, optional
        IPOPT start.

    Returns
    -------
    pandas.DataFrame
        Each method's feasible points filtered by
        :func:`design.fronts.dominance.nondominated` on `objectives`, stacked (IPOPT
        first), sorted by the first objective within a method. If a method
        found no feasible point its least infeasible points are kept with
        ``feasible = False``.
    """
    objectives = check_objectives(problem, objectives)
    check_front_size(points if method != "es" else None, mu if method != "ipopt" else None)
    frames = []
    if method not in FRONT_METHODS:
        if method not in METHODS:
            raise ValueError(f"method {method!r}: choose from "
                             f"{', '.join(dict.fromkeys([*FRONT_METHODS, *METHODS]))}")
        if len(objectives) != 2:
            raise ValueError(f"method {method!r}: an epsilon-constraint front of two objectives")
        frames.append(minimize_front(problem, objectives, points, x0=x0, method=method))
    if method in ("ipopt", "both"):
        frames.append(ipopt_front(problem, objectives, points, x0=x0))
    if method in ("es", "both"):
        frames.append(es_front(problem, objectives, mu, max_generations, seed).frame)
    out = []
    for fr in frames:
        ok = fr[fr["feasible"]]
        if "success" in fr:
            ok = ok[ok["success"]]
        sel = nondominated(ok, objectives) if len(ok) else fr
        out.append(sel.sort_values(list(objectives)[0], kind="stable"))
    res = pd.concat(out, ignore_index=True)
    res.attrs["objectives"] = objectives
    return res
