"""The exceptions of an optimisation that ran but has no result to report.

A bad argument is a ``ValueError`` naming it; these say that the problem, as
posed, has no answer the optimiser could find, or that its answer contradicts
a bound it must respect. The command line turns them into exit code 1 (the
study failed), bad arguments into exit code 2.
"""

__all__ = ["Infeasible", "BoundViolated"]


class Infeasible(ValueError):
    """No design within the bounds meets every constraint (a ``ValueError``,
    as before: the constraints asked for the impossible)."""


class BoundViolated(RuntimeError):
    """A result lies on the wrong side of a bound it must respect (a design
    below the limit of every design, a network worse than one it contains):
    an optimiser's or the bound's failure, never a finding
    (:func:`design.optimize.verify.check_bound`)."""
