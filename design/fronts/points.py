"""What a front is: two or three criteria of a problem, and a table of its points.

:func:`check_objectives` validates the objectives; :func:`front_rows` is the
table every front method returns (:mod:`design.fronts.epsilon`,
:func:`design.fronts.pareto.es_front`).
"""

from design.optimize.methods import feasible

__all__ = ["check_objectives", "front_rows"]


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


def front_rows(problem, X, method, extra=None):
    """The table of a front's points: ``method``, the criteria of ``problem`` at
    the designs ``X`` (physical units, one row each), ``feasible`` and ``extra``.

    Parameters
    ----------
    problem : design.problem.problem.Problem
    X : array_like, shape (k, n)
    method : str
    extra : mapping, optional
        ``{column: values}`` added last.

    Returns
    -------
    pandas.DataFrame
    """
    frame = problem.evaluate(X)
    frame["feasible"] = feasible(frame, problem.constraints)
    frame.insert(0, "method", method)
    if extra is not None:
        for k, v in extra.items():
            frame[k] = v
    return frame
