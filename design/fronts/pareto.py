r"""Pareto fronts of a design problem: epsilon-constraint with IPOPT, and the multi-objective ES.

Both take a :class:`~design.problem.problem.Problem` (any model, either evaluator,
its bounds and its declared constraints) and two or three of its criteria
as objectives, and return one DataFrame per front, one row per point:
``method``, the design variables, every criterion of
:meth:`~design.problem.problem.Problem.evaluate`, and ``feasible``.

* :func:`ipopt_front` -- :func:`design.fronts.dominance.epsilon_front` on the
  problem's symbolic criteria (:func:`design.optimize.nlp.symbolic_criteria`, the
  multiple-shooting node states and gaps included for the time domain):
  :math:`\min f_1` s.t. :math:`f_2 \le \varepsilon` along the front, each
  solve warm-started from the previous one. With a third objective the
  front is traced for a sequence of limits :math:`f_3 \le \varepsilon_3`
  (from the :math:`f_3` of the :math:`f_1`-optimum down to the minimum of
  :math:`f_3`), and the union filtered to its non-dominated points.
  ``multiplier`` is the slope :math:`-\mathrm d f_1^*/\mathrm d\varepsilon`.
  For the time domain each point is one :func:`design.optimize.methods.minimize`
  with the limit as one more constraint (L-BFGS), started from the previous
  point: an exact-Hessian shooting NLP per limit costs minutes.
* :func:`es_front` -- :func:`design.fronts.moes.minimize_moes` on the problem's
  batched :meth:`~design.problem.problem.Problem.evaluate`, the constraints as
  ``g <= 0`` relative to their limits (constrained domination).
* :func:`front` -- either or both, each filtered by
  :func:`design.fronts.dominance.nondominated`.
"""

import copy
import math

import casadi as ca
import numpy as np
import pandas as pd

from design.fronts.moes import minimize_moes
from design.interrupts import interruptible, reraising
from design.optimize.nlp import nlp_parts, positive_scale
from design.optimize.methods import check_method, constraint_scale, feasible, minimize
from design.fronts.dominance import epsilon_front, nondominated
from design.problem.box import is_integer
from design.problem.problem import as_constraints
from design.evaluate.sizes import MAX_FRONT_POINTS, check_size
from design.problem.failures import Infeasible

__all__ = ["ipopt_front", "es_front", "minimize_front", "front", "check_objectives", "with_goal",
           "FRONT_METHODS"]

FRONT_METHODS = ("ipopt", "es", "both")
"""Methods of :func:`front`."""


def check_objectives(problem, objectives):
    """Validate two or three distinct criteria of ``problem``; return them as a tuple.

    Parameters
    ----------
    problem : design.problem.problem.Problem
    objectives : sequence of str
    """
    objectives = tuple(objectives)
    if len(objectives) not in (2, 3) or len(set(objectives)) != len(objectives):
        raise ValueError(f"objectives {objectives}: give two or three different criteria")
    names = problem.criteria_names
    for o in objectives:
        if o not in names:
            raise ValueError(f"objective {o!r} is not a criterion of this problem: choose "
                             f"from {', '.join(names)}")
    return objectives


def _rows(problem, X, method, objectives, extra=None):
    frame = problem.evaluate(X)
    frame["feasible"] = feasible(frame, problem.constraints)
    frame.insert(0, "method", method)
    if extra is not None:
        for k, v in extra.items():
            frame[k] = v
    return frame


@reraising
def ipopt_front(problem, objectives, points=30, x0=None, warm_start=True, verbose=False,
                eps=None):
    r"""Epsilon-constraint front of ``problem`` traced with IPOPT.

    Parameters
    ----------
    problem : design.problem.problem.Problem
        Its bounds and declared constraints hold at every point.
    objectives : (str, str) or (str, str, str)
        Differentiable criteria: the first is minimised, the second limited
        (and the third, if any, limited on a grid).
    points : int
        Points of the front (2 objectives), or about ``points`` in all on a
        ``ceil(sqrt(points))`` grid (3 objectives), >= 2.
    x0 : array_like, optional
        Start (physical units; ``problem.x0`` by default).
    warm_start : bool
        Warm-start each solve from the previous one (:func:`design.fronts.dominance.epsilon_front`).
    verbose : bool
    eps : array_like, optional
        Two objectives: the limits on the second, in this order (default:
        `points` limits between the ends of the front, found first).

    Returns
    -------
    pandas.DataFrame
        One row per solved point (``method = "ipopt"``), the criteria,
        ``feasible``, ``eps``, ``multiplier`` (the slope
        :math:`-\mathrm d f_1^*/\mathrm d\varepsilon`, units of the first
        objective per unit of the second), ``success``, ``iterations``, and
        ``multiplier[<label>]`` for each declared constraint: the fall of the
        first objective per unit relaxation of its limit (objective units per
        criterion unit, IPOPT's sign: > 0 when active, 0 when inactive).
        Unsuccessful solves are kept with ``success = False``.
    """
    objectives = check_objectives(problem, objectives)
    if not (is_integer(points) and points >= 2):
        raise ValueError(f"points = {points!r} must be an integer >= 2")
    check_front_size(points if eps is None else np.size(eps))
    if getattr(problem, "evaluator", None) is not None and hasattr(problem, "roads"):
        if len(objectives) == 3:
            raise ValueError("a three-objective IPOPT front is traced for the stationary "
                             "evaluator only: use method='es' in the time domain")
        return minimize_front(problem, objectives, points, x0, eps)
    nlp = nlp_parts(problem, x0, objectives)
    f, z, lbz, ubz, z0, cscale = nlp.f, nlp.z, nlp.lbz, nlp.ubz, nlp.z0, nlp.cscale
    gaps = [ca.vertcat(*nlp.sym.g)] if nlp.sym.g else []
    ng = int(sum(e.numel() for e in gaps))
    lbg, ubg = [0.0] * ng + [-np.inf] * len(nlp.G), [0.0] * (ng + len(nlp.G))
    g = ca.vertcat(*gaps, *nlp.G) if gaps or nlp.G else None
    ns = len(problem.variables)

    def trace(n, g_, lbg_, ubg_, start, eps_=None):
        try:
            fr = epsilon_front(f[0], f[1], z, eps=eps_, points=n, g=g_, lbg=lbg_ or None,
                               ubg=ubg_ or None, s0=start, lbs=lbz, ubs=ubz,
                               warm_start=warm_start, verbose=verbose)
        except RuntimeError as err:
            _infeasible(problem, x0, err)
        Z = fr[[f"s{i}" for i in range(ns)]].to_numpy()
        return fr, Z

    if len(objectives) == 2:
        fr, Z = trace(points, g, lbg, ubg, z0, eps)
        parts = [(fr, Z, math.nan)]
    else:
        n = int(math.ceil(math.sqrt(points)))
        f13 = ca.Function("f13", [z], [f[0], f[2]])
        ipopt = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                 "ipopt.tol": 1e-10, "ipopt.max_iter": 300}
        ends = []
        for k in (0, 2):
            sc = positive_scale(float(f13(z0)[0 if k == 0 else 1]))
            nlp = {"x": z, "f": f[k] / sc}
            if g is not None:
                nlp["g"] = g
            solver = interruptible(ca.nlpsol(f"min_f{k}", "ipopt", nlp, ipopt))
            sol = solver(x0=z0, lbx=lbz, ubx=ubz, **({"lbg": lbg, "ubg": ubg} if g is not None
                                                      else {}))
            ends.append(float(f13(sol["x"])[1]))
        hi3, lo3 = ends
        e3 = np.linspace(hi3, lo3, n)
        e3[-1] = lo3 + 1e-6 * (hi3 - lo3)
        parts = []
        for e in e3:
            g3 = ca.vertcat(*(([g] if g is not None else []) + [f[2]]))
            fr, Z = trace(n, g3, list(lbg) + [-np.inf], list(ubg) + [float(e)], z0)
            parts.append((fr, Z, float(e)))
    frames = []
    for fr, Z, e3 in parts:
        X = np.clip(problem.from_unit(Z), problem.bounds[:, 0], problem.bounds[:, 1])
        extra = {"eps": fr["eps"].to_numpy(), "multiplier": fr["multiplier"].to_numpy(),
                 "success": fr["success"].to_numpy(bool),
                 "iterations": fr["iterations"].to_numpy()}
        # epsilon_front's multiplier_g<i> is per unit of the scaled row g_i = (c - l) / s
        for j, (c, sc) in enumerate(zip(problem.constraints, cscale)):
            extra[f"multiplier[{c.label}]"] = fr[f"multiplier_g{ng + j}"].to_numpy() / sc
        if len(objectives) == 3:
            extra["eps3"] = e3
        frames.append(_rows(problem, X, "ipopt", objectives, extra))
    out = pd.concat(frames, ignore_index=True)
    out.attrs["objectives"] = objectives
    return out


def _infeasible(problem, x0, err):
    """Raise the reason a front has no end: infeasible constraints, or the solver's own."""
    if not problem.constraints:
        raise err
    r = minimize(problem, "ipopt", x0=x0)
    if r.feasible:
        raise err
    raise Infeasible(f"infeasible: no design within the bounds meets "
                     f"{', '.join(c.label for c in problem.constraints)}; the smallest "
                     f"violation found is {r.max_violation:.6g}") from None


def with_goal(problem, objective, constraints):
    """A shallow copy of ``problem`` minimising `objective` under `constraints`.

    Parameters
    ----------
    problem : design.problem.problem.Problem
    objective : str
    constraints : sequence of Constraint or (criterion, sense, limit)
    """
    new = copy.copy(problem)
    new.objective, new.constraints = objective, as_constraints(constraints)
    new._check_goal()
    return new


def minimize_front(problem, objectives, points=30, x0=None, eps=None, method="ipopt",
                   **options):
    """The epsilon-constraint front of ``problem`` by any method of :func:`minimize`.

    Each point is ``minimize(method=method)`` of the first objective with the
    limit on the second as one more constraint, started from the previous
    point's design; the ends (without ``eps``) are the two objectives'
    minima. A time-domain problem's IPOPT front is traced this way (the
    multiple-shooting NLP with an exact Hessian is costly to build once per
    limit), and so is the front of a method a user registers
    (:func:`design.optimize.methods.register`).

    Parameters
    ----------
    problem : design.problem.problem.Problem
    objectives : (str, str)
    points : int
        Limits between the ends, when ``eps`` is not given.
    x0 : array_like, optional
    eps : array_like, optional
        The limits on the second objective, in order.
    method : str
        A method of :func:`minimize`.
    **options
        Passed to :func:`minimize`.

    Returns
    -------
    pandas.DataFrame
        As :func:`ipopt_front` (``method`` column: the method's name).
    """
    f1, f2 = objectives
    check_method(method)
    if eps is None and not (is_integer(points) and points >= 2):
        raise ValueError(f"points = {points!r} must be an integer >= 2")
    check_front_size(points if eps is None else np.size(eps))
    base = list(problem.constraints)
    x = problem.check_start(problem.x0 if x0 is None else x0)
    if eps is None:
        a = minimize(with_goal(problem, f1, base), method, x0=x, **options)
        b = minimize(with_goal(problem, f2, base), method, x0=x, **options)
        hi, lo = a.criteria[f2], b.criteria[f2]
        eps = np.linspace(hi, lo, points)
        eps[-1] = lo + 1e-6 * (hi - lo)
        x = a.x
    rows, X = [], []
    for e in np.asarray(eps, float).reshape(-1):
        c = (f2, "<=", float(e))
        sub = with_goal(problem, f1, base + [c])
        r = minimize(sub, method, x0=x, **options)
        X.append(r.x)
        rows.append({"eps": float(e), "multiplier": r.sensitivities.get(sub.constraints[-1].label,
                                                                        math.nan),
                     "success": bool(r.success), "iterations": r.nit,
                     **{f"multiplier[{c.label}]": r.sensitivities.get(c.label, math.nan)
                        for c in base}})
        if r.success:
            x = r.x
    extra = {k: np.array([r[k] for r in rows]) for k in rows[0]}
    out = _rows(problem, np.array(X), method, objectives, extra)
    out.attrs["objectives"] = objectives
    return out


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
    out = _rows(problem, res.x, "es", objectives)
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
    check_method(method, FRONT_METHODS)
    check_front_size(points if method != "es" else None, mu if method != "ipopt" else None)
    frames = []
    if method not in FRONT_METHODS:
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
