r"""Epsilon-constraint fronts: :math:`\min f_1` subject to :math:`f_2 \le \varepsilon`, limit by limit.

Every IPOPT front of the project is traced here, on the one formulation of a
problem that :mod:`design.optimize.nlp` builds (its variables, scaled
constraints and solver options):

* :func:`epsilon_front` -- the method on a CasADi formulation: the two ends
  first (:func:`ends`: each objective's minimum), then the limits
  :func:`limits` between them, each solve warm-started from the previous
  solution and multipliers. The multiplier :math:`\lambda` of the
  epsilon constraint is the slope of the front,
  :math:`\mathrm d f_1^* / \mathrm d\varepsilon = -\lambda`.
* :func:`ipopt_front` -- a :class:`~design.problem.problem.Problem`'s front:
  :func:`epsilon_front` on its symbolic criteria
  (:func:`design.optimize.nlp.nlp_parts`, the multiple-shooting node states
  and gaps included). With a third objective the front is traced for a
  sequence of limits :math:`f_3 \le \varepsilon_3` (from the :math:`f_3` of
  the :math:`f_1`-optimum down to the minimum of :math:`f_3`), and the union
  filtered to its non-dominated points.
* :func:`minimize_front` -- the same bookkeeping with any method of
  :func:`design.optimize.methods.minimize` per point (the limit one more
  constraint of the problem, :func:`with_goal`): the time-domain IPOPT
  front (L-BFGS; an exact-Hessian shooting NLP per limit costs minutes) and
  the front of a registered optimiser.

References
----------
Y. Y. Haimes, L. S. Lasdon, D. A. Wismer (1971). On a bicriterion
formulation of the problems of integrated system identification and system
optimization. IEEE Trans. Syst. Man Cybern. 1: 296-297.
"""

import copy
import math
import time

import casadi as ca
import numpy as np
import pandas as pd

from design.fronts.points import check_objectives, front_rows
from design.optimize.methods import minimize
from design.optimize.nlp import ipopt_solver, nlp_parts
from design.problem.failures import Infeasible
from design.problem.problem import as_constraints

__all__ = ["epsilon_front", "ends", "limits", "ipopt_front", "minimize_front", "with_goal"]


def limits(hi, lo, points):
    """``points`` limits from ``hi`` down to ``lo``, the last lifted by 1e-6 of the
    range (at the minimum itself the feasible set is a single point).

    Parameters
    ----------
    hi, lo : float
        The limited objective at the other objective's minimum, and its own minimum.
    points : int

    Returns
    -------
    ndarray
    """
    eps = np.linspace(hi, lo, points)
    eps[-1] = lo + 1e-6 * (hi - lo)
    return eps


def _formulation(s, g, lbg, ubg, s0, lbs, ubs):
    """The constraints, start and bounds of :func:`epsilon_front` with their defaults."""
    n = s.numel()
    if g is None:
        g = type(s)(0, 1)                    # no extra constraints, same symbol type
    ng = g.numel()
    lbg = np.full(ng, -np.inf) if lbg is None else np.broadcast_to(np.asarray(lbg, float), (ng,))
    ubg = np.full(ng, np.inf) if ubg is None else np.broadcast_to(np.asarray(ubg, float), (ng,))
    lbs = np.broadcast_to(np.asarray(lbs, float), (n,)).copy()
    ubs = np.broadcast_to(np.asarray(ubs, float), (n,)).copy()
    s0 = 0.5 * (lbs + ubs) if s0 is None else np.asarray(s0, float).reshape(n)
    return g, lbg, ubg, s0, lbs, ubs


def _scales(f1, f2, s, s0):
    """``(values, (sc1, sc2))``: both objectives as one Function and their
    magnitudes at ``s0`` (1 where 0), which IPOPT divides them by."""
    values = ca.Function("objectives", [s], [f1, f2])
    v1, v2 = (float(v) for v in values(s0))
    if not (math.isfinite(v1) and math.isfinite(v2)):
        raise ValueError(f"the objectives are not finite at the start s0 = {s0}: "
                         "give a start inside the domain")
    return values, (abs(v1) if v1 != 0 else 1.0, abs(v2) if v2 != 0 else 1.0)


def ends(f1, f2, s, g=None, lbg=None, ubg=None, s0=None, lbs=0.0, ubs=1.0, max_iter=300,
         tol=1e-10, verbose=False):
    """The two ends of a front: the minimum of each objective alone, under ``g``.

    Parameters
    ----------
    f1, f2, s, g, lbg, ubg, s0, lbs, ubs, max_iter, tol, verbose
        As for :func:`epsilon_front`.

    Returns
    -------
    dict
        ``{"min_f1": {"s", "f1", "f2"}, "min_f2": {...}}``: each minimiser and
        both objectives there.

    Raises
    ------
    RuntimeError
        IPOPT could not minimise one of them (the front has no end there).
    """
    g, lbg, ubg, s0, lbs, ubs = _formulation(s, g, lbg, ubg, s0, lbs, ubs)
    values, (sc1, sc2) = _scales(f1, f2, s, s0)
    base = {"x": s, "p": type(s).sym("eps")}
    out = {}
    for name, f in (("f1", f1 / sc1), ("f2", f2 / sc2)):
        solver = ipopt_solver(f"min_{name}", dict(base, f=f, g=g), max_iter=max_iter, tol=tol,
                              verbose=verbose)
        sol = solver(x0=s0, p=0, lbx=lbs, ubx=ubs, lbg=lbg, ubg=ubg)
        if not solver.stats()["success"]:
            raise RuntimeError(f"IPOPT could not minimise {name} alone "
                               f"({solver.stats()['return_status']}): the front "
                               "has no end there; give eps explicitly")
        x = np.asarray(sol["x"]).ravel()
        a, b = (float(v) for v in values(x))
        out[f"min_{name}"] = {"s": x, "f1": a, "f2": b}
    return out


def epsilon_front(f1, f2, s, eps=None, points=30, g=None, lbg=None, ubg=None, s0=None,
                  lbs=0.0, ubs=1.0, max_iter=300, tol=1e-10, warm_start=True,
                  verbose=False):
    r"""Trace the front :math:`\min f_1(s)` s.t. :math:`f_2(s) \le \varepsilon` with IPOPT.

    Parameters
    ----------
    f1, f2 : casadi.MX or casadi.SX
        Scalar objectives, functions of the symbols `s` only.
    s : casadi.MX or casadi.SX
        Design symbols (column), bounded by ``lbs <= s <= ubs`` (the unit box
        by default).
    eps : array_like, optional
        Limits on `f2`, solved in the given order (each solve starts from the
        previous one). Default: `points` limits evenly spaced from the value
        of `f2` at the minimiser of `f1` down to the minimum of `f2` (both
        found first; the last limit is lifted by 1e-6 of the range, since at
        the minimum itself the feasible set is a single point).
    points : int
        Number of limits when `eps` is not given (>= 2).
    g, lbg, ubg : casadi expression and array_like, optional
        Extra constraints ``lbg <= g(s) <= ubg``.
    s0 : array_like, optional
        Start; the centre of the box by default.
    lbs, ubs : float or array_like
        Bounds on `s`.
    max_iter, tol : int, float
        IPOPT options.
    warm_start : bool
        Start each solve from the previous solution and multipliers (False:
        every solve from `s0`, cold; for comparison).
    verbose : bool
        IPOPT's own output.

    Returns
    -------
    pandas.DataFrame
        One row per limit: ``eps``, ``f1``, ``f2``, ``multiplier``
        (:math:`\lambda = -\mathrm d f_1^*/\mathrm d\varepsilon \ge 0`, in
        units of f1 per unit of f2; 0 where the limit is inactive),
        ``multiplier_g<i>`` for the extra constraints (IPOPT's sign: > 0 at
        an active upper limit), ``success``, ``status`` (IPOPT's return
        status), ``iterations``, ``seconds``, and the solution ``s<i>``.
        ``frame.attrs["anchors"]`` holds the two single-objective optima when
        `eps` was not given.

    Notes
    -----
    Both objectives are divided by their values at `s0` (or by 1 where that
    is 0) for IPOPT; results and multipliers are reported unscaled. Warm
    start: IPOPT's ``warm_start_init_point`` with the previous primal and
    dual solution and a small initial barrier parameter.
    """
    if not (f1.numel() == 1 and f2.numel() == 1):
        raise ValueError("f1 and f2 must be scalar expressions")
    g, lbg, ubg, s0, lbs, ubs = _formulation(s, g, lbg, ubg, s0, lbs, ubs)
    ng = g.numel()
    values, (sc1, sc2) = _scales(f1, f2, s, s0)
    e = type(s).sym("eps")
    base = {"x": s, "p": e}
    anchors = None
    if eps is None:
        if not (isinstance(points, int) and points >= 2):
            raise ValueError(f"points = {points!r} must be an integer >= 2")
        anchors = ends(f1, f2, s, g, lbg, ubg, s0, lbs, ubs, max_iter, tol, verbose)
        hi, lo = anchors["min_f1"]["f2"], anchors["min_f2"]["f2"]
        eps = limits(hi, lo, points)
        s0 = anchors["min_f1"]["s"]
    eps = np.asarray(eps, float).reshape(-1)
    if not eps.size or not np.all(np.isfinite(eps)):
        raise ValueError(f"eps must be a non-empty sequence of finite limits, got {eps}")
    G = ca.vertcat((f2 - e) / sc2, g)
    nlp = dict(base, f=f1 / sc1, g=G)
    options = dict(max_iter=max_iter, tol=tol, verbose=verbose)
    cold = ipopt_solver("epsilon", nlp, **options)
    warm = ipopt_solver("epsilon_warm", nlp, warm_start=True, **options)
    lo_g, hi_g = np.concatenate([[-np.inf], lbg]), np.concatenate([[0.0], ubg])
    rows, x, lam_x, lam_g = [], s0, None, None
    for k, ek in enumerate(eps):
        t0 = time.perf_counter()
        solver = cold if lam_g is None or not warm_start else warm
        args = dict(x0=x if warm_start else s0, p=ek, lbx=lbs, ubx=ubs, lbg=lo_g, ubg=hi_g)
        if solver is warm:
            args.update(lam_x0=lam_x, lam_g0=lam_g)
        sol = solver(**args)
        st = solver.stats()
        if not st["success"] and solver is warm:  # retry cold from the last point
            solver = cold
            sol = solver(x0=x, p=ek, lbx=lbs, ubx=ubs, lbg=lo_g, ubg=hi_g)
            st = solver.stats()
        xk = np.asarray(sol["x"]).ravel()
        lg = np.asarray(sol["lam_g"]).ravel()
        a, b = (float(v) for v in values(xk))
        row = {"eps": float(ek), "f1": a, "f2": b,
               "multiplier": float(lg[0]) * sc1 / sc2}
        row.update({f"multiplier_g{i}": float(lg[1 + i]) * sc1 for i in range(ng)})
        row.update(success=bool(st["success"]), status=str(st["return_status"]),
                   iterations=int(st.get("iter_count", -1)),
                   seconds=time.perf_counter() - t0)
        row.update({f"s{i}": float(v) for i, v in enumerate(xk)})
        rows.append(row)
        if st["success"]:
            x, lam_x, lam_g = xk, np.asarray(sol["lam_x"]).ravel(), lg
    frame = pd.DataFrame(rows)
    frame.attrs["anchors"] = anchors
    return frame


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
        Warm-start each solve from the previous one (:func:`epsilon_front`).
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
    if not (isinstance(points, (int, np.integer)) and points >= 2):
        raise ValueError(f"points = {points!r} must be an integer >= 2")
    if getattr(problem, "evaluator", None) is not None and hasattr(problem, "roads"):
        if len(objectives) == 3:
            raise ValueError("a three-objective IPOPT front is traced for the stationary "
                             "evaluator only: use method='es' in the time domain")
        return minimize_front(problem, objectives, points, x0, eps)
    nlp = nlp_parts(problem, x0, objectives)
    f, z, lbz, ubz, z0, cscale = nlp.f, nlp.z, nlp.lbz, nlp.ubz, nlp.z0, nlp.cscale
    ng = nlp.gaps.numel()
    g, lbg, ubg = nlp.constraints
    g, lbg, ubg = (g, list(lbg), list(ubg)) if g.numel() else (None, [], [])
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
        try:  # the third objective from its value at the first's minimum down to its own
            a = ends(f[0], f[2], z, g, lbg or None, ubg or None, z0, lbz, ubz)
        except RuntimeError as err:
            _infeasible(problem, x0, err)
        e3 = limits(a["min_f1"]["f2"], a["min_f2"]["f2"], n)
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
        frames.append(front_rows(problem, X, "ipopt", extra))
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
    base = list(problem.constraints)
    x = problem.check_start(problem.x0 if x0 is None else x0)
    if eps is None:
        a = minimize(with_goal(problem, f1, base), method, x0=x, **options)
        b = minimize(with_goal(problem, f2, base), method, x0=x, **options)
        eps = limits(a.criteria[f2], b.criteria[f2], points)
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
    out = front_rows(problem, np.array(X), method, extra)
    out.attrs["objectives"] = objectives
    return out
