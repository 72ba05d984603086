"""Several local runs of one problem, one result: the multi-start rule and the best run.

A local method (IPOPT) finds the optimum its start leads to. :func:`multistart`
runs it from each of a list of starts (each a labelled design, e.g. the optimum
of a special case of the problem embedded in it) and from ``random`` seeded
points of the problem's unit box (uniform in it, so in the decades of a variable
on a log scale), and keeps the best run: feasible first, then
the lowest objective, then the smallest violation
(:func:`~design.optimize.result.best_result`). Its result is the best run's
:class:`~design.optimize.result.OptimizeResult` with every run listed in
``runs``.
"""

import time

import numpy as np

from design.optimize.methods import minimize, optimize_result
from design.optimize.result import OptimizeResult, best_result

__all__ = ["multistart", "random_starts"]


def random_starts(problem, count, seed):
    """``count`` designs uniform in the problem's unit box (its log scale honoured),
    from ``numpy.random.default_rng(seed)``.

    Parameters
    ----------
    problem : design.problem.problem.Problem
    count : int
        >= 0.
    seed : int

    Returns
    -------
    ndarray, shape (count, n_var)
    """
    if not (isinstance(count, (int, np.integer)) and count >= 0):
        raise ValueError(f"random starts: count = {count!r} must be an integer >= 0")
    U = np.random.default_rng(seed).random((int(count), len(problem.variables)))
    return problem.from_unit(U)


def multistart(problem, starts=(), random=0, seed=1, method="ipopt", keep_starts=False,
               **options):
    """The best local optimum of ``problem`` from several starts (module docstring).

    Parameters
    ----------
    problem : design.problem.problem.Problem
    starts : sequence of array_like or (label, array_like)
        Designs (physical units, variable order), clipped into the bounds; a
        bare design is labelled ``"start <i>"``.
    random : int
        Seeded random starts added (:func:`random_starts`), labelled
        ``"random <i>"``.
    seed : int
        Their seed.
    method : str
        The local method of :func:`design.optimize.methods.minimize`.
    keep_starts : bool
        Also count every start itself as a run (``method`` ``"start"``): the result
        is then never worse than the best start, even where the local method ends
        at a design the evaluator refuses (the box's extreme corners).
    **options
        Passed to it.

    Returns
    -------
    OptimizeResult
        The best run (:func:`best`), with ``start`` (its label), ``runs`` (a
        list of ``{"start", "method", "fun", "feasible", "max_violation",
        "success", "nit"}``, one per run in order) and ``message`` prefixed
        with the count.

    Raises
    ------
    ValueError
        No start at all.
    """
    labelled = []
    for i, s in enumerate(starts):
        label, x = s if isinstance(s, tuple) and len(s) == 2 and isinstance(s[0], str) \
            else (f"start {i}", s)
        labelled.append((label, np.asarray(x, float)))
    labelled += [(f"random {i}", x) for i, x in enumerate(random_starts(problem, random, seed))]
    if not labelled:
        raise ValueError("multistart: give at least one start (or random > 0)")
    lo, hi = problem.bounds[:, 0], problem.bounds[:, 1]
    results = []
    t0 = time.perf_counter()
    for label, x in labelled:
        x = np.clip(x, lo, hi)
        r = minimize(problem, method, x0=x, **options)
        r["start"] = label
        results.append(r)
        if keep_starts:
            s = optimize_result(problem, "start", x, None, 1, 0, True, "the start", None, t0)
            s["start"] = label
            results.append(s)
    out = OptimizeResult(best_result(results))
    out["runs"] = [{"start": r.start, "method": r.method, "fun": float(r.fun),
                    "feasible": bool(r.feasible), "max_violation": float(r.max_violation),
                    "success": bool(r.success), "nit": int(r.nit)} for r in results]
    out["message"] = f"best of {len(results)} runs (from {out.start}): {out.message}"
    return out
