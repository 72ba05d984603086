"""The one result family of every optimiser, shaped like :class:`scipy.optimize.OptimizeResult`.

A result is a dict with attribute access. Every optimiser fills the scipy
names

``x``
    the best design (a front: one row per point);
``fun``
    its objective (a front: one row of objectives per point);
``nit``, ``nfev``
    iterations (generations) and evaluations;
``success``, ``status``, ``message``
    whether it converged, ``0`` when it did and ``1`` otherwise, and why it
    stopped, in words;

and adds its own fields (``history``, a ``pandas.DataFrame`` with one row per
generation for an evolution strategy; ``sensitivities`` for IPOPT; ...), each
documented by the function that returns the result.
"""

import math

__all__ = ["OptimizeResult", "FrontResult", "status", "best_result"]


def status(success):
    """The scipy ``status`` of a run: 0 when it succeeded, 1 otherwise."""
    return 0 if success else 1


class OptimizeResult(dict):
    """The outcome of an optimiser, a dict with attribute access (like scipy's)."""

    def __getattr__(self, name):
        try:
            return self[name]
        except KeyError:
            raise AttributeError(name) from None

    __setattr__ = dict.__setitem__
    __delattr__ = dict.__delitem__

    _SHOWN = ("method", "success", "message", "fun", "design", "nfev", "nit", "n_failed")

    def __repr__(self):
        keys = [k for k in self._SHOWN if k in self]
        return f"{type(self).__name__}(" + ", ".join(f"{k}={self[k]!r}" for k in keys) + ")"

    def __dir__(self):
        return list(self.keys())


class FrontResult(OptimizeResult):
    """The outcome of a front search: ``x`` of shape ``(k, n)``, ``fun`` of shape ``(k, m)``."""


def best_result(results):
    """The best of several runs of one problem: feasible first, then the lowest objective.

    The one rule wherever runs compete (restarts, several starts, several
    methods): a feasible result (:attr:`feasible`: every constraint met within
    its tolerance) beats every infeasible one; of feasible results the lowest
    ``fun`` wins; of infeasible ones the smallest ``max_violation``, then the
    lowest ``fun``; a non-finite ``fun`` counts as +inf. Ties keep the earlier result.

    Parameters
    ----------
    results : iterable of OptimizeResult
        With ``fun``, ``feasible`` and ``max_violation`` (every optimiser's
        result has them).

    Returns
    -------
    OptimizeResult
        One of ``results``, unchanged.

    Raises
    ------
    ValueError
        No result given.
    """
    results = list(results)
    if not results:
        raise ValueError("best_result: give at least one result")
    def key(r):  # a non-finite objective (a failed run) counts as +inf
        fun = r.fun if math.isfinite(r.fun) else math.inf
        return (not r.feasible, 0.0 if r.feasible else r.max_violation, fun)
    return min(results, key=key)
