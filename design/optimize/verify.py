r"""Results placed against a bound: the one check, and its refusal.

Where a study reports a result next to a bound it must respect (every
suspension against the LQ limit of active suspension,
:func:`design.optimize.limits.limit`; a design against the passive car's
closed-form front, :mod:`design.evaluate.closed_form`; a network against every
network it contains as a special case, :mod:`design.optimize.multistart`), a
value on the wrong side of the bound is no finding but an optimiser's (or the
bound's) failure. :func:`check_bound` finds every such value and
:class:`~design.problem.failures.BoundViolated` refuses them: the study says
so on stderr and exits 1 without writing the table (a ``RuntimeError``,
:func:`design.study.cli.run_main`).

The rule: a value :math:`v` placed against a lower bound :math:`b` (``sense
">="``, :math:`v \ge b`) violates it when :math:`v < b - \mathrm{tol}\,|b|`; against an
upper bound (``"<="``) when :math:`v > b + \mathrm{tol}\,|b|`. The tolerance is
relative and stated by the caller (:data:`TOLERANCE` by default): the
accuracy of the bound and of the values, not a margin for optimisers.
"""

import math

import numpy as np

from design.problem.failures import BoundViolated

__all__ = ["TOLERANCE", "bound_violations", "check_bound", "BoundViolated"]

TOLERANCE = 1e-8
"""Default relative tolerance of :func:`check_bound`: the LQ limit's accuracy
(certified to 1e-9 where (KKT) holds, within its regularisation gap of 1e-9
otherwise, :mod:`design.optimize.limits`) plus the rounding of the values."""


def bound_violations(values, bound, sense=">=", tol=TOLERANCE, labels=None):
    """The values on the wrong side of their bounds.

    Parameters
    ----------
    values : array_like
        The results (e.g. costs), one per item.
    bound : float or array_like
        The bound of each value (broadcast).
    sense : {">=", "<="}
        ``">="``: each value must be at least its bound (a limit no design
        beats); ``"<="``: at most (an optimum no worse than a special case
        of it).
    tol : float
        Relative tolerance (>= 0).
    labels : sequence, optional
        A name per value (default its index).

    Returns
    -------
    list of dict
        ``{"label", "value", "bound", "excess"}`` per violation, ``excess``
        the relative amount beyond the bound (> ``tol``); empty when none.
        A value that is not finite (a failed result) is no violation here:
        the caller reports failures.
    """
    if sense not in (">=", "<="):
        raise ValueError(f"sense {sense!r}: choose '>=' (a lower bound) or '<=' (an upper)")
    if not (isinstance(tol, (int, float)) and math.isfinite(tol) and tol >= 0):
        raise ValueError(f"tol = {tol!r} must be finite and >= 0")
    v = np.atleast_1d(np.asarray(values, float))
    b = np.broadcast_to(np.asarray(bound, float), v.shape)
    labels = list(range(len(v))) if labels is None else list(labels)
    if len(labels) != len(v):
        raise ValueError(f"{len(labels)} labels for {len(v)} values")
    out = []
    for name, x, y in zip(labels, v, b):
        if not (math.isfinite(x) and math.isfinite(y)):
            continue
        excess = (y - x if sense == ">=" else x - y) / max(abs(y), 1e-300)
        if excess > tol:
            out.append({"label": name, "value": float(x), "bound": float(y),
                        "excess": float(excess)})
    return out


def check_bound(values, bound, what, sense=">=", tol=TOLERANCE, labels=None):
    """Refuse values on the wrong side of their bounds (:func:`bound_violations`).

    Parameters
    ----------
    values, bound, sense, tol, labels
        As :func:`bound_violations`.
    what : str
        The bound, named in the message (e.g. ``"the LQ limit 0.6002"``).

    Returns
    -------
    int
        0 (the number of violations) when there are none.

    Raises
    ------
    BoundViolated
        One line naming every violation, its value, its bound and the
        relative excess, and the tolerance.
    """
    bad = bound_violations(values, bound, sense, tol, labels)
    if bad:
        side = "below" if sense == ">=" else "above"
        items = "; ".join(f"{b['label']} {b['value']:.10g} vs {b['bound']:.10g} "
                          f"({b['excess']:.2e})" for b in bad)
        raise BoundViolated(f"{len(bad)} result(s) {side} {what} by more than {tol:g} "
                            f"relative, an optimiser's or the bound's failure, not a "
                            f"result: {items}")
    return 0
