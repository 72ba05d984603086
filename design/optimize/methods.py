"""One optimiser entry point for every design problem, and the comparison of two optima.

:func:`minimize` is shaped like :func:`scipy.optimize.minimize`::

    result = minimize(problem, method="es", max_generations=50, seed=1)
    result.x, result.design, result.fun, result.criteria, result.history

``method="es"`` is :func:`design.optimize.es.minimize_es` on the problem (the
one ES generation loop): every generation's offspring are mapped from the unit
box to designs and evaluated in one batched call of the problem. ``method="ipopt"`` runs IPOPT on the problem's
symbolic criteria (:func:`design.optimize.nlp.solve`). Both minimise the problem's
declared objective and return one
:class:`~design.optimize.result.OptimizeResult`. They are the two
entries of the method registry :data:`METHODS`; :func:`register` adds a
method (a runner that returns :func:`optimize_result`), which ``minimize`` and
the fronts (:func:`design.fronts.pareto.front`) then take by name. One rule for
the start, for every method: ``x0`` outside the bounds is refused (ValueError naming the
variable, the value and the bounds).

:func:`agreement` says whether two optima agree (cost to ``rtol`` relative,
design to ``xtol`` of each bound range) and, if not, where; :func:`diagnose`
measures the cost between them (along the worst variable, on the straight
path, one variable at a time) and :func:`explain` says why in words.
"""

from dataclasses import replace
import inspect
import math
import time

import numpy as np

from design.optimize.augmented_lagrangian import AugmentedLagrangian, check_handling
from design.optimize.es import minimize_es, run_generator
from design.optimize.result import OptimizeResult, best_result, status
from design.optimize.nlp import HESSIANS, check_ipopt_options, solve
from design.problem.problem import StationaryProblem

__all__ = ["minimize", "register", "optimize_result", "OptimizeResult", "agreement", "diagnose",
           "explain", "METHODS", "ES_DEFAULTS", "constraint_scale", "feasibility_tol", "feasible"]

METHODS = {}
"""The methods of :func:`minimize`, ``{name: runner}``; :func:`register` adds one."""

ES_DEFAULTS = {"mu": 4, "lam": 24, "sigma0": 0.3, "max_generations": 50}
"""Default ES settings: (4, 24) selection (lambda/mu = 6), step 0.3 of the box."""

IPOPT_DEFAULTS = {"hessian": "limited-memory", "max_iter": 200}
"""Default IPOPT settings (``tol``: 1e-12 stationary, 1e-10 otherwise)."""


def constraint_scale(constraint):
    """The unit an evolution strategy measures a constraint's violation in.

    Parameters
    ----------
    constraint : design.problem.problem.Constraint

    Returns
    -------
    float
        ``|limit|`` (at least 1e-12), or 1 for a zero limit: the violation
        divided by it is relative to the limit.
    """
    return max(abs(constraint.limit), 1e-12) if constraint.limit != 0 else 1.0


def feasibility_tol(constraint):
    """The largest violation of a constraint that still counts as feasible.

    An interior point method (IPOPT) may meet a limit from outside by its
    tolerance, so a violation up to 1e-6 of the limit is feasible.

    Parameters
    ----------
    constraint : design.problem.problem.Constraint

    Returns
    -------
    float
        ``1e-6 max(|limit|, 1e-12)``, in the criterion's unit.
    """
    return 1e-6 * max(abs(constraint.limit), 1e-12)


def feasible(frame, constraints):
    """Which evaluated designs are feasible: every constraint met within
    :func:`feasibility_tol` and the evaluation not failed.

    Parameters
    ----------
    frame : pandas.DataFrame
        From :meth:`design.problem.problem.Problem.evaluate` (its ``violation[...]``
        and ``failure`` columns).
    constraints : sequence of design.problem.problem.Constraint

    Returns
    -------
    ndarray of bool, one per row
    """
    ok = np.array(frame["failure"] == "", dtype=bool)
    for c in constraints:
        ok &= frame[f"violation[{c.label}]"].to_numpy(float) <= feasibility_tol(c)
    return ok


def _criteria_at(problem, x):
    row = problem.evaluate(np.asarray(x, float)[None, :]).iloc[0]
    return {k: (v if isinstance(v, str) else float(v)) for k, v in row.items()
            if k not in problem.variables}


def optimize_result(problem, method, x, solver, nfev, nit, success, message, history, t0,
                    n_failed=0):
    """The :class:`OptimizeResult` of a run that ended at ``x``: what a method's runner returns.

    The criteria, objective, feasibility (constraints met; IPOPT: to
    :func:`feasibility_tol`), active bounds and design at ``x`` are evaluated
    here, so every method reports them alike.

    Parameters
    ----------
    problem : design.problem.problem.Problem
    method : str
        The method's name in :data:`METHODS`.
    x : array_like
        The best design found (physical units, variable order).
    solver : object
        The optimiser's own result (kept as ``result.solver``).
    nfev, nit : int
        Evaluations and iterations (generations).
    success : bool
    message : str
    history : pandas.DataFrame or None
    t0 : float
        ``time.perf_counter()`` at the start (for ``seconds``).
    n_failed : int
        Evaluations that failed.

    Returns
    -------
    design.optimize.result.OptimizeResult
        ``x`` (the best design, variable order, physical units), ``design``
        (``{name: value}`` of `x`), ``fun`` (the objective at `x`; ``inf`` if
        no design could be evaluated, and for the ES when every candidate
        failed, the start too), ``criteria`` (every criterion at `x`,
        ``cost`` included), ``nfev`` (ES: candidates, the start included;
        IPOPT: objective calls), ``nit`` (generations / iterations),
        ``success``, ``status`` (0 on success, else 1), ``message``,
        ``active_bounds`` (``{name: "lower" | "upper"}``), ``history`` (ES:
        one row per generation; IPOPT: None), ``seconds``, ``method``,
        ``n_failed`` (designs whose evaluation failed or was not finite),
        ``solver`` (the optimiser's own result:
        :func:`design.optimize.es.minimize_es`,
        :func:`design.optimize.nlp.solve`), ``max_violation`` (largest
        violation of a declared constraint at `x`, in the criterion's unit;
        0 when feasible or unconstrained), ``feasible`` (``max_violation``
        is 0, to 1e-6 of each limit for IPOPT, whose interior point may
        touch a limit from outside by its tolerance) and ``sensitivities``
        (IPOPT: ``{label: value}``, the fall of the objective per unit
        relaxation of each constraint and active bound, in physical units,
        :mod:`design.optimize.nlp`; ES: empty).
    """
    crit = _criteria_at(problem, x)
    failure = crit.pop("failure", "")
    viol = float(crit.get("max_violation", 0.0))
    tol = max([feasibility_tol(c) for c in problem.constraints] + [0.0]) \
        if method == "ipopt" else 0.0
    feasible = bool(viol <= tol)
    if not feasible:
        success = False
        if "infeasible" not in message:
            message = (f"{message}; infeasible: the design breaks a constraint by "
                       f"{viol:.6g} (the smallest violation found)")
    return OptimizeResult(max_violation=viol, feasible=feasible,
                          sensitivities=dict(getattr(solver, "sensitivities", {}) or {}),
        x=np.asarray(x, float).copy(), design=problem.design(x), fun=crit["objective"],
        criteria=crit, nfev=int(nfev), nit=int(nit), success=bool(success),
        status=status(success),
        message=message if not failure else f"{message}; at x: {failure}",
        active_bounds=problem.active_bounds(x), history=history,
        seconds=time.perf_counter() - t0, method=method, n_failed=int(n_failed),
        solver=solver)


def _es(problem, x0, t0, max_generations=ES_DEFAULTS["max_generations"], mu=ES_DEFAULTS["mu"],
        lam=ES_DEFAULTS["lam"], sigma0=ES_DEFAULTS["sigma0"], seed=None, rng=None, plus=False,
        max_evaluations=None, tol_sigma=1e-8, tol_fun=1e-12, tol_fun_window=10,
        f_target=None, callback=None, restarts=0, constraint_handling="augmented-lagrangian"):
    import pandas as pd

    rng, seed = run_generator(rng, seed)  # seed 1 by default
    if not (isinstance(restarts, (int, np.integer)) and restarts >= 0):
        raise ValueError(f"restarts = {restarts!r} must be an integer >= 0")
    if restarts:
        kw = dict(max_generations=max_generations, mu=mu, lam=lam, sigma0=sigma0, plus=plus,
                  max_evaluations=max_evaluations, tol_sigma=tol_sigma, tol_fun=tol_fun,
                  tol_fun_window=tol_fun_window, f_target=f_target, callback=callback,
                  constraint_handling=constraint_handling)
        best, runs, x = None, [], x0
        for r in range(restarts + 1):
            out = _es(problem, x, time.perf_counter(), rng=rng, **kw)
            out.history.insert(0, "restart", r)
            runs.append(out)
            best = out if best is None else best_result([best, out])
            x = best.x
        best = OptimizeResult(best)
        best["history"] = pd.concat([o.history for o in runs], ignore_index=True)
        best["nfev"] = sum(o.nfev for o in runs)
        best["nit"] = sum(o.nit for o in runs)
        best["n_failed"] = sum(o.n_failed for o in runs)
        best["seconds"] = time.perf_counter() - t0
        best["message"] = f"best of {restarts + 1} runs (restarts from the best): {best.message}"
        best["solver"].seed = seed
        return best
    constrained = bool(problem.constraints)
    if constrained:  # each g relative to its limit
        fun, constraints = (lambda X: _objective_and_g(problem, X)), "fun"
    else:
        fun, constraints = problem, None
    res = minimize_es(fun, x0, problem.bounds, sigma0=sigma0, mu=mu, lam=lam, plus=plus,
                      max_generations=max_generations, max_evaluations=max_evaluations,
                      tol_sigma=tol_sigma, tol_fun=tol_fun, tol_fun_window=tol_fun_window,
                      f_target=f_target, rng=rng, names=problem.variables, callback=callback,
                      constraints=constraints, constraint_handling=constraint_handling,
                      constraint_names=[c.label for c in problem.constraints],
                      log=getattr(problem, "log", None))
    res.seed = seed
    history = res.history
    for c in problem.constraints:  # in the criterion's unit, as IPOPT's sensitivities
        if f"multiplier[{c.label}]" in history:
            sc = constraint_scale(c)
            history[f"multiplier[{c.label}]"] = history[f"multiplier[{c.label}]"] / sc
            history[f"penalty[{c.label}]"] = history[f"penalty[{c.label}]"] / sc ** 2
    x = res.x
    message = res.message
    # every offspring failed (the start may not have): the ES explored nothing
    explored = "best" not in history or bool(np.isfinite(history["best"]).any())
    if res.n_failed == res.nfev:
        message = f"every one of the {res.nfev} candidates failed; {message}"
    elif not explored:
        message = (f"every offspring failed ({res.n_failed} of {res.nfev} candidates): "
                   f"the result is the start; {message}")
    elif res.n_failed:
        message = f"{message}; {res.n_failed} of {res.nfev} candidates failed"
    out = optimize_result(problem, "es", x, res, res.nfev, res.nit,
                          res.success and explored and res.n_failed < res.nfev, message,
                          history, t0, res.n_failed)
    if res.n_failed == res.nfev:  # every design failed, the start too: no optimum
        out["fun"] = math.inf
    return out


def _objective_and_g(problem, X):
    """Objectives and constraint values ``g / scale`` (``<= 0`` feasible, relative to
    each limit; NaN where the criterion is missing) of designs ``X``."""
    frame = problem.evaluate(X, needed=problem.goal_criteria())
    f = frame["objective"].to_numpy(float)
    G = np.column_stack([c.g(frame[c.criterion].to_numpy(float)) / constraint_scale(c)
                         if c.criterion in frame else np.full(len(frame), np.nan)
                         for c in problem.constraints])
    G[~np.isfinite(f)] = np.nan  # a failed design meets no constraint
    return f, G


def _ipopt(problem, x0, t0, hessian=IPOPT_DEFAULTS["hessian"],
           max_iter=IPOPT_DEFAULTS["max_iter"], tol=None, verbose=False):
    if tol is None:
        tol = 1e-12 if isinstance(problem, StationaryProblem) else 1e-10
    failed0 = problem.n_failed
    res = solve(problem, x0, hessian=hessian, max_iter=max_iter, tol=tol, verbose=verbose)
    out = optimize_result(problem, "ipopt", res.x, res, res.nfev, res.nit, res.success, res.message,
                  None, t0, 0)
    out["max_gap"] = res.max_gap
    out["n_failed"] = problem.n_failed - failed0
    return out


def minimize(problem, method="es", x0=None, **options):
    """Minimise the declared objective of a design problem.

    Parameters
    ----------
    problem : design.problem.problem.Problem
    method : {"es", "ipopt"}
    x0 : array_like, optional
        Start (physical units, variable order), within the bounds;
        ``problem.x0`` by default.
    **options
        ES: ``max_generations`` (50), ``mu`` (4), ``lam`` (24), ``sigma0``
        (0.3, fraction of each range), ``seed`` (1) or ``rng`` (a
        ``numpy.random.Generator``), ``plus``, ``max_evaluations``,
        ``tol_sigma``, ``tol_fun``, ``tol_fun_window``, ``f_target``,
        ``callback`` (``callback(row)`` per generation, True stops),
        ``restarts`` (0: after the run, restart this many times from the best
        design so far with the initial step size, the generator continuing,
        and keep the best: feasible before infeasible, then the lower
        objective; it helps an optimum where a constraint and a bound meet,
        which a self-adaptive ES approaches slowly).
        ``constraint_handling``: with constraints the ES selects its parents
        on an augmented Lagrangian (``"augmented-lagrangian"``, the default,
        :mod:`design.optimize.augmented_lagrangian`; comma selection only) or by
        feasibility-first ranking alone (``"feasibility"``,
        :class:`design.optimize.es.MuLambdaES`); either way each constraint is
        measured relative to its limit and the best design is the best
        feasible one (else the least violating; ``max_violation`` says how
        far). The history's ``best``, ``mean``, ``median`` and design
        columns are then over the feasible offspring of each generation,
        with ``feasible`` (their count) and ``maxcv`` (the largest violation
        of the best design so far, relative to its limit); the augmented
        Lagrangian adds ``multiplier[<label>]`` (the objective's fall per
        unit relaxation of the limit, like IPOPT's ``sensitivities``) and
        ``penalty[<label>]`` (its factor, objective per unit squared).
        IPOPT: ``hessian`` (``"limited-memory"`` or ``"exact"``),
        ``max_iter``, ``tol``, ``verbose``.

    Returns
    -------
    OptimizeResult

    Raises
    ------
    ValueError
        Unknown method or option, or ``x0`` outside the bounds.
    """
    if method not in METHODS:
        raise ValueError(f"method {method!r}: choose from {', '.join(METHODS)}")
    t0 = time.perf_counter()
    x0 = problem.check_start(problem.x0 if x0 is None else x0)
    run = METHODS[method]
    allowed = list(inspect.signature(run).parameters)[3:]
    unknown = sorted(set(options) - set(allowed))
    if unknown:
        raise ValueError(f"minimize(method={method!r}): unknown option(s) "
                         f"{', '.join(unknown)}; choose from {', '.join(allowed)}")
    return run(problem, x0, t0, **options)


def register(name, runner):
    """Make ``runner`` a method of :func:`minimize` (and of the fronts, see
    :func:`design.fronts.pareto.front`): adding an optimiser is one module and
    this one call.

    Parameters
    ----------
    name : str
        The method's name, ``minimize(problem, name)``; not one already taken.
    runner : callable
        ``runner(problem, x0, t0, **options) -> OptimizeResult``: minimise
        ``problem(X)`` (the objective of a batch of designs ``X``, shape
        ``(k, n_var)``, physical units; ``problem.evaluate(X)`` for every
        criterion and the ``violation[...]`` columns) from the checked start
        ``x0`` within ``problem.bounds``, and return
        :func:`optimize_result`. Its keyword parameters are the options
        :func:`minimize` accepts.

    Raises
    ------
    ValueError
        A name that is taken or not a string, or a runner that is not callable
        or does not take ``(problem, x0, t0)`` first.
    """
    if not isinstance(name, str) or not name:
        raise ValueError(f"method name {name!r}: give a non-empty string")
    if name in METHODS or name == "both":
        raise ValueError(f"method {name!r} is taken: choose another name")
    if not callable(runner):
        raise ValueError(f"method {name!r}: the runner {runner!r} is not callable")
    params = list(inspect.signature(runner).parameters.values())
    if len(params) < 3 or any(p.kind not in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)
                              for p in params[:3]):
        raise ValueError(f"method {name!r}: the runner must take (problem, x0, t0, **options)")
    METHODS[name] = runner
    return runner


register("es", _es)
register("ipopt", _ipopt)


# ================================================================== comparison

def _cost_and_design(problem, r):
    if isinstance(r, OptimizeResult):
        return r.fun, r.design, r.method
    return (r["objective"] if "objective" in r else r["cost"],
            {v: r[v] for v in problem.variables}, r["method"])


def agreement(problem, a, b, rtol=1e-3, xtol=0.01):
    """Compare two optima: objectives to ``rtol``, designs to ``xtol`` of each range.

    The objective is what the problem minimises (the weighted cost by
    default); two optima of a constrained problem are compared on it.

    Parameters
    ----------
    problem : design.problem.problem.Problem
        Gives the variables and their bound ranges.
    a, b : OptimizeResult or mapping
        Results of :func:`minimize`, or rows with ``method``, ``cost`` and
        the variables.
    rtol : float
        Relative cost tolerance.
    xtol : float
        Design tolerance, a fraction of each bound range.

    Returns
    -------
    dict
        ``agree`` (bool), ``cost_rel_diff``, ``max_design_diff`` (fraction of
        the bound range), ``worst_variable`` and a one-line ``verdict``
        (the diagnosis: agreement, a flat cost along a variable, or which
        method found the lower cost).
    """
    ca_, xa, ma = _cost_and_design(problem, a)
    cb, xb, mb = _cost_and_design(problem, b)
    rel = abs(ca_ - cb) / max(abs(ca_), abs(cb), 1e-300)
    span = np.ptp(problem.bounds, axis=1)
    d = np.array([abs(xa[v] - xb[v]) for v in problem.variables]) / span
    worst = problem.variables[int(np.argmax(d))]
    ok_cost, ok_x = rel <= rtol, float(d.max()) <= xtol
    if ok_cost and ok_x:
        verdict = (f"{ma} and {mb} agree: cost differs by {rel:.2e} "
                   f"relative, design by at most {d.max():.2%} of a bound range")
    elif ok_cost:
        verdict = (f"same cost to {rel:.2e} relative but the designs differ by "
                   f"{d.max():.1%} of the {worst} range: the cost is flat along {worst}")
    else:
        better = ma if ca_ < cb else mb
        verdict = (f"{ma} and {mb} disagree: cost differs by {rel:.2e} "
                   f"relative ({better} is lower), design by {d.max():.1%} of the "
                   f"{worst} range")
    return {"agree": bool(ok_cost and ok_x), "cost_rel_diff": float(rel),
            "max_design_diff": float(d.max()), "worst_variable": worst, "verdict": verdict}


def diagnose(problem, a, b, variable=None, points=11, variables=None):
    """Where two optima differ, measured on the cost of ``problem``.

    From the lower-cost optimum ("from") toward the other one ("to"):

    * ``line``: the cost along ``variable`` (default: the one that differs
      most, as a fraction of its range), the other variables held at the
      lower-cost optimum, ``points`` values;
    * ``path``: the cost on the straight segment between the two designs;
    * ``alone``: per variable, the relative cost change of moving that
      variable alone to its value in the other optimum.

    Parameters
    ----------
    problem : design.problem.problem.Problem
        The cost (its ``__call__``) and the variables.
    a, b : OptimizeResult or mapping
        As for :func:`agreement`.
    variable : str, optional
    points : int
    variables : sequence of str, optional
        The variables reported in ``alone`` (all by default).

    Returns
    -------
    dict
        ``variable``, ``from``, ``to`` (methods), ``values``, ``costs`` (the
        line), ``spread`` (``(max - min) / min`` on the line), ``argmin``,
        ``path_costs``, ``bump`` (how far the segment's interior rises above
        its higher end, relative; > 0 means two separate valleys), ``alone``
        (``{variable: relative change}``).
    """
    names = problem.variables
    ca_, xa, ma = _cost_and_design(problem, a)
    cb, xb, mb = _cost_and_design(problem, b)
    (xl, ml), (xh, mh) = ((xa, ma), (xb, mb)) if ca_ <= cb else ((xb, mb), (xa, ma))
    xl = np.array([xl[v] for v in names], float)
    xh = np.array([xh[v] for v in names], float)
    if variable is None:
        variable = names[int(np.argmax(np.abs(xh - xl) / np.ptp(problem.bounds, axis=1)))]
    j = names.index(variable)
    line = np.tile(xl, (points, 1))
    line[:, j] = np.linspace(xl[j], xh[j], points)
    t = np.linspace(0.0, 1.0, points)[:, None]
    path = xl + t * (xh - xl)
    alone = np.tile(xl, (len(names), 1))
    alone[np.arange(len(names)), np.arange(len(names))] = xh
    costs = problem(np.vstack([line, path, alone]))
    c_line, c_path = costs[:points], costs[points:2 * points]
    c_alone = costs[2 * points:]
    base = float(c_path[0])
    keep = names if variables is None else tuple(variables)
    return {"variable": variable, "from": ml, "to": mh,
            "values": line[:, j].tolist(), "costs": c_line.tolist(),
            "spread": float((c_line.max() - c_line.min()) / c_line.min()),
            "argmin": int(np.argmin(c_line)), "path_costs": c_path.tolist(),
            "bump": float((c_path[1:-1].max() - max(c_path[0], c_path[-1])) / base),
            "alone": {v: float((c - base) / base) for v, c in zip(names, c_alone)
                      if v in keep}}


def explain(verdict, rows, diagnosis, rtol=1e-3, xtol=0.01, different_costs=False,
            units=None, more_generations="more generations"):
    """Why two optima differ, in words with the numbers of :func:`diagnose`.

    Parameters
    ----------
    verdict : dict
        From :func:`agreement`.
    rows : mapping
        ``{method: row}`` of the two optima (rows with ``message`` and, for
        the ES, ``sigma_final``; IPOPT ``nit``).
    diagnosis : dict
        From :func:`diagnose`.
    rtol, xtol : float
        The tolerances of the verdict.
    different_costs : bool
        The two optimise different costs (e.g. the stationary expectation vs
        simulated realisations), so they need not coincide.
    units : mapping, optional
        ``{variable: unit}`` written after the values.
    more_generations : str
        How to say "a longer ES run" (e.g. naming a command-line flag).
    """
    d = diagnosis
    v, values, costs = d["variable"], d["values"], np.array(d["costs"])
    lo, hi = rows[d["from"]], rows[d["to"]]
    unit = f" {units[v]}" if units and v in units else ""
    parts = [f"along {v} from {values[0]:.6g} ({d['from']}) to {values[-1]:.6g} ({d['to']})"
             f"{unit}, the other variables at the {d['from']} optimum, the cost spans "
             f"{costs.min():.6g} .. {costs.max():.6g} (spread {d['spread']:.2e} relative)"]
    if different_costs:
        parts.append("the two optimise different costs (the exact stationary expectation vs "
                     "the simulated road realisations), so they need not coincide")
        return "; ".join(parts)
    if verdict["max_design_diff"] > xtol and d["spread"] <= rtol:
        parts.append(f"the cost is flat along {v} (its change stays below the {rtol:g} "
                     f"tolerance), so this cost does not fix {v} to {xtol:.0%} of its range")
    if verdict["cost_rel_diff"] > rtol:
        alone = sorted(d["alone"].items(), key=lambda kv: -abs(kv[1]))
        parts.append(f"{d['to']} costs {verdict['cost_rel_diff']:.2e} (relative) more; "
                     "moving one variable alone from the "
                     f"{d['from']} to the {d['to']} value changes the cost by "
                     + ", ".join(f"{name} {dj:+.2e}" for name, dj in alone))
        if d["bump"] > 1e-6:
            parts.append(f"the straight path between them rises {d['bump']:.2e} above its "
                         "higher end: two separate valleys (local minima)")
        else:
            top = alone[0][0]
            parts.append(f"the cost falls monotonically toward {d['from']} (no barrier "
                         f"between them): {d['to']} stopped short of the optimum, mostly "
                         f"in {top} ({top} = {hi[top]:.6g} vs {lo[top]:.6g})")
        if d["to"].startswith("es"):
            parts.append(f"the ES {hi.get('message', '')} with a mean step size of "
                         f"{hi.get('sigma_final', float('nan')):.3g} of the bound ranges: "
                         f"{more_generations} would close the gap")
        elif d["to"].startswith("ipopt"):
            parts.append(f"IPOPT ended with {hi.get('message', '')} after "
                         f"{hi.get('nit', '?')} iterations")
    return "; ".join(parts)
