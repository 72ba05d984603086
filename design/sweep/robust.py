"""Robust design from a sweep: the mean and spread of the cost per design
(:func:`robust_cost`, :func:`grid_slice`), the mean problem over scenarios
(:func:`robust_problem`), and the optima of a sweep's problem, read back from a
study's CSV (:func:`read_optima`) or computed (:func:`sweep_optima`).
"""

from collections import OrderedDict

import numpy as np
import pandas as pd

from models import twin
from design.paper import DESIGN_VARIABLES, WEIGHTS
from design.problem.problem import MeanProblem
from design.sweep.designs import check_scenarios, scenario_problem
from design.sweep.store import read_csv_exact

__all__ = ["robust_cost", "grid_slice", "robust_problem", "read_optima", "sweep_optima", "OPTIMA_METHODS"]

# ================================================================ robust design

def _sweep_variables(frame):
    cols = list(frame.columns)
    if "scenario" in cols and "road" in cols:
        return cols[cols.index("scenario") + 1:cols.index("road")]
    raise ValueError("robust_cost: give variables=... (the frame does not have the "
                     "layout of a sweep frame)")


def robust_cost(frame, variables=None, ddof=0):
    """Mean and spread of the cost over the scenarios, per design.

    Parameters
    ----------
    frame : pandas.DataFrame
        A :func:`sweep` result (or any frame with ``cost`` and the design
        variable columns).
    variables : sequence of str, optional
        Design variable columns (read from the sweep layout by default).
        Rows are grouped by ``design`` when the column exists, else by the
        variables.
    ddof : int
        Delta degrees of freedom of the standard deviation (0: population
        spread over the given scenarios).

    Returns
    -------
    pandas.DataFrame
        One row per design, sorted: ``design`` (if present), the variables,
        ``cost_mean``, ``cost_std``, ``cost_min``, ``cost_max`` and
        ``n_scenarios``. A design with an infinite cost on some scenario has
        an infinite mean.
    """
    variables = list(variables) if variables is not None else _sweep_variables(frame)
    by = ["design"] if "design" in frame else variables
    rows = []
    cost = frame["cost"].to_numpy(float)
    with np.errstate(invalid="ignore"):
        for key, idx in frame.groupby(by, sort=True).indices.items():
            c = cost[idx]
            first = frame.iloc[idx[0]]
            row = {"design": int(first["design"])} if by == ["design"] else {}
            row.update({v: float(first[v]) for v in variables})
            row.update(cost_mean=float(np.mean(c)), cost_std=float(np.std(c, ddof=ddof)),
                       cost_min=float(np.min(c)), cost_max=float(np.max(c)),
                       n_scenarios=len(c))
            rows.append(row)
    return pd.DataFrame(rows)


def grid_slice(frame, x, y, at, value="cost_mean"):
    """A two-variable slice of a grid sweep: ``value`` over ``x`` and ``y``, the
    other variables held at one grid point.

    Parameters
    ----------
    frame : pandas.DataFrame
        One row per design of a full-factorial grid (:func:`grid`), e.g. the
        :func:`robust_cost` of a sweep; a column per variable and ``value``.
    x, y : str
        The variables of the slice's columns and rows.
    at : mapping
        ``{variable: value}`` of every other variable (a grid value, matched
        exactly), e.g. the best design's row.
    value : str
        The column shown.

    Returns
    -------
    pandas.DataFrame
        ``value`` with one row per ``y`` and one column per ``x``, both sorted.
    """
    rows = frame
    for v, v0 in at.items():
        rows = rows[rows[v] == v0]
    return rows.pivot_table(index=y, columns=x, values=value)


def robust_problem(scenarios, model=None, variables=DESIGN_VARIABLES, bounds=None,
                   params=None, weights=WEIGHTS, stationary=False, threads=2,
                   reference_params=None):
    """A :class:`MeanProblem` over road scenarios (seeds, speeds, classes ...).

    One problem per scenario, so ``evaluate`` reports the spread over all of
    them; the mean cost equals the mean of :func:`sweep`'s costs over the same
    scenarios. With ``stationary=True`` scenarios that differ only in
    ``seed``, ``horizon`` or ``dt`` are the same road and count once.

    Parameters
    ----------
    scenarios : Scenario or list of Scenario
        (one problem per seed)
    model, variables, bounds, params, weights
        As for :class:`~design.problem.problem.Problem` (twin model and Table 5
        bounds by default).
    stationary : bool
        Exact stationary problems instead of simulations.
    threads : int
        Threads of the batched time-domain evaluations.
    reference_params : PassiveParameters, optional
        The passive car that normalises the cost (default Table 3's).
    """
    scenarios = check_scenarios(scenarios, stationary)
    if stationary:
        unique = OrderedDict()
        for s in scenarios:
            unique.setdefault((s.road_class, s.speed, s.f0), s)
        scenarios = list(unique.values())
    model = twin() if model is None else model
    problems = [scenario_problem(s, model, variables, bounds, params, weights, stationary,
                                  threads, reference_params) for s in scenarios]
    names = [s.label if not stationary else f"{s.road_class} {s.speed:g} m/s f0 {s.f0:g} Hz"
             for s in scenarios]
    return MeanProblem(problems, names)


# ========================================================================= optima

OPTIMA_METHODS = {"ES": "es", "IPOPT": "ipopt"}
"""The optima of a sweep by name, and their ``method`` in a results CSV."""


def read_optima(path, variables, columns=(*DESIGN_VARIABLES, "cost"), methods=OPTIMA_METHODS):
    """The ES and IPOPT optima (or the rows of ``methods``) from the results CSV
    of an optimisation study.

    Parameters
    ----------
    path : str or path-like
        A CSV with a ``method`` column and one row each with method ``es`` and
        ``ipopt``, or those of ``methods`` (the first of each is taken), e.g. the ``optimize_random.csv``
        of ``studies/optimize_random.py``; the floats are read exactly.
    variables : sequence of str
        Design variables the file must have (with ``method``, and ``cost`` if
        it is one of ``columns``).
    columns : sequence of str
        The columns returned, those of the file in this order.
    methods : dict
        ``{name: method}``: the rows read (default :data:`OPTIMA_METHODS`,
        ``es`` and ``ipopt``), returned under ``name``.

    Returns
    -------
    dict
        ``{"ES": row, "IPOPT": row}`` (the names of ``methods``), each
        ``{column: float}``.

    Raises
    ------
    ValueError
        The file cannot be read as CSV, lacks a column or lacks a method's row;
        the message says which.
    """
    try:
        table = read_csv_exact(path)
    except (OSError, ValueError) as exc:  # pandas' parser errors are ValueErrors
        raise ValueError(f"not a readable CSV file ({exc})") from None
    needed = ("method", *(("cost",) if "cost" in columns else ()), *variables)
    missing = [c for c in needed if c not in table]
    present = set(table["method"]) if "method" in table else set()
    if missing:
        raise ValueError(f"no column(s) {', '.join(missing)}")
    if not set(methods.values()) <= present:
        raise ValueError(f"no rows method = {' and '.join(methods.values())}")
    first = {m: table[table["method"] == m].iloc[0] for m in methods.values()}
    return {name: {c: float(first[m][c]) for c in columns if c in table}
            for name, m in methods.items()}


def sweep_optima(scenarios, variables=DESIGN_VARIABLES, bounds=None, weights=WEIGHTS,
                 stationary=False, params=None, reference_params=None, **es):
    """The ES and IPOPT optima of the problem a sweep samples.

    The ES minimises the mean cost over the scenarios (:func:`robust_problem`);
    IPOPT the multi-seed shooting NLP of the twin-accumulator
    (:func:`design.paper.twin_problem` on the scenarios' seeds together) or,
    with ``stationary=True``, the stationary cost of the first road.

    Parameters
    ----------
    scenarios : list of Scenario
        One-seed scenarios of one road, as swept (a step: one).
    variables, bounds, weights
        Of the twin-accumulator problem (Table 5 bounds by default).
    stationary : bool
        Exact stationary criteria instead of simulations.
    params, reference_params : parameter dataclass, optional
        The twin's fixed values and the normalising passive car (default
        Table 3's).
    **es
        Settings of the ES (:func:`design.optimize.methods.minimize`).

    Returns
    -------
    optima : dict
        ``{"ES": row, "IPOPT": row}``, each the design ``{variable: value}``
        and its ``cost``.
    sources : dict
        ``{"ES": text, "IPOPT": text}``: how each optimum was computed.
    """
    from design.optimize.methods import minimize
    from design.paper import twin_problem
    mean = robust_problem(scenarios, variables=variables, bounds=bounds, weights=weights,
                          stationary=stationary, params=params,
                          reference_params=reference_params)
    if stationary:
        nlp = mean.problems[0]
    else:
        seeds = tuple(s.seeds[0] for s in scenarios)
        nlp = twin_problem(scenarios[0].replace(seeds=seeds), variables=variables,
                           bounds=bounds, weights=weights, params=params,
                           reference_params=reference_params)
    es_result, ipopt_result = minimize(mean, "es", **es), minimize(nlp, "ipopt")
    optima = {name: {**res.design, "cost": res.criteria["cost"]}
              for name, res in (("ES", es_result), ("IPOPT", ipopt_result))}
    sources = {
        "ES": (f"computed: design.optimize.methods.minimize(method='es', {es}) on the mean over "
               f"{len(mean.problems)} scenario(s)"),
        "IPOPT": (f"computed: design.optimize.methods.minimize(method='ipopt') "
                  f"({'ipopt_stationary' if stationary else 'ipopt'}, "
                  f"{ipopt_result.solver.message})")}
    return optima, sources
