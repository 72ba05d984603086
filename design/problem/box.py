r"""The bound box of the design variables: its one check and its one unit-box map.

Every optimiser, front, sweep and study validates bounds with :func:`check_box`
and maps designs to and from the unit box :math:`z = (x - l)/(u - l)` with
:func:`to_unit` and :func:`from_unit` (or :class:`UnitBox`, which also holds
some variables fixed). A variable on a log scale (``log``: a mask, its bounds
> 0) maps as :math:`z = \ln(x/l)/\ln(u/l)`, so that its unit box spans its
decades evenly and an optimiser can take it towards either end of a wide range.

A range narrower than :data:`POINT_RTOL` of its magnitude is a point
(:func:`is_point`), refused by :func:`check_box`. Every optimiser's default
start is a design moved into the box by :func:`into_box` (an entry outside its
range :data:`START_MARGIN` of it inside the nearest bound, of its decades on a
log scale; an entry inside kept as it is).
"""

from collections.abc import Mapping
import math
import numbers

import numpy as np

from models.parameters import is_real

__all__ = ["check_box", "to_unit", "from_unit", "UnitBox", "is_integer", "POINT_RTOL",
           "is_point", "START_MARGIN", "into_box"]

POINT_RTOL = 1e-9
"""A range ``(lo, hi)`` with ``hi - lo <= POINT_RTOL max(|lo|, |hi|)`` is a point:
every design in it equals its ends to 9 significant digits (the results show 10), a
fixed variable, not a range an optimiser can search."""

START_MARGIN = 0.05
"""How far inside its range :func:`into_box` puts an entry that lies outside it:
this fraction of the range (of its decades on a log scale) from the nearest bound,
so that an optimiser does not start on a bound."""


def is_point(lo, hi):
    """True when the range ``(lo, hi)`` (``lo <= hi``) is a point (:data:`POINT_RTOL`)."""
    return hi - lo <= POINT_RTOL * max(abs(lo), abs(hi))


def is_integer(value):
    """True for an integer that is not a bool."""
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def check_box(bounds, names=None):
    """Validate a bound box; return it as an array ``(n, 2)`` of floats.

    Parameters
    ----------
    bounds : mapping or array_like
        ``{name: (lower, upper)}`` (in the order of ``names``, or of the
        mapping), or a sequence of ``(lower, upper)`` pairs.
    names : sequence of str, optional
        The variables, in order; a mapping must hold every one of them.

    Raises
    ------
    ValueError
        An empty box, a missing variable, a bound that is not two numbers,
        not finite, or ``lower >= upper``; the message names the variable
        (or its index).
    """
    if isinstance(bounds, Mapping):
        names = list(bounds) if names is None else list(names)
        missing = [v for v in names if v not in bounds]
        if missing:
            raise ValueError(f"no bounds for design variable {missing[0]!r}: give (lower, upper)")
        pairs, labels = [bounds[v] for v in names], [f"bounds of {v}" for v in names]
    else:
        try:
            pairs = list(bounds)
        except TypeError:
            raise ValueError(f"bounds = {bounds!r}: give (lower, upper) pairs") from None
        labels = ([f"bounds of {v}" for v in names] if names is not None
                  else [f"bounds[{i}]" for i in range(len(pairs))])
        if len(labels) != len(pairs):
            raise ValueError(f"{len(pairs)} bounds for {len(labels)} variables")
    if not pairs:
        raise ValueError("bounds: give at least one (lower, upper) pair")
    out = []
    for label, pair in zip(labels, pairs):
        try:
            if not all(is_real(b) for b in pair):
                raise TypeError
            lo, hi = (float(b) for b in pair)
        except (TypeError, ValueError):
            raise ValueError(f"{label} = {pair!r}: give two numbers (lower, upper)") from None
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise ValueError(f"{label} = ({lo}, {hi}) must be finite")
        if not lo < hi:
            raise ValueError(f"{label} = ({lo}, {hi}): lower must be < upper "
                             "(fix the variable instead of giving equal bounds)")
        if is_point(lo, hi):
            raise ValueError(f"{label} = ({lo}, {hi}) is a point (its ends agree to 9 "
                             "significant digits): fix the variable or widen the range")
        out.append((lo, hi))
    return np.array(out, dtype=float)


def _mask(log, n):
    """A bool mask of length ``n`` from None (none on a log scale) or a sequence."""
    return np.zeros(n, bool) if log is None else np.asarray(log, bool).reshape(n)


def to_unit(x, bounds, log=None):
    r"""Unit-box coordinates :math:`z = (x - l)/(u - l)` of designs ``x``
    (:math:`z = \ln(x/l)/\ln(u/l)` where ``log``).

    Parameters
    ----------
    x : array_like, shape (..., n)
    bounds : ndarray, shape (n, 2)
        A checked box (:func:`check_box`).
    log : array_like of bool, shape (n,), optional
        The variables on a log scale (their bounds > 0).
    """
    bounds = np.asarray(bounds, float)
    x = np.asarray(x, float)
    m = _mask(log, len(bounds))
    lo, hi = bounds[:, 0], bounds[:, 1]
    z = (x - lo) / (hi - lo)
    if m.any():
        with np.errstate(divide="ignore", invalid="ignore"):
            zl = np.log(x / np.where(m, lo, 1.0)) / np.log(np.where(m, hi / lo, 2.0))
        z = np.where(m, zl, z)
    return z


def from_unit(z, bounds, log=None):
    """Designs :math:`x = l + z (u - l)` (:math:`x = l (u/l)^z` where ``log``) of
    unit-box points ``z``, the inverse of :func:`to_unit`.

    Parameters
    ----------
    z : array_like, shape (..., n)
    bounds : array_like, shape (n, 2)
    log : array_like of bool, shape (n,), optional
        The variables on a log scale (none when None).
    """
    bounds = np.asarray(bounds, float)
    z = np.asarray(z, float)
    m = _mask(log, len(bounds))
    lo, hi = bounds[:, 0], bounds[:, 1]
    x = lo + z * (hi - lo)
    if m.any():
        x = np.where(m, np.where(m, lo, 1.0) * np.where(m, hi / lo, 1.0) ** z, x)
    return x


def into_box(x, bounds, log=None, margin=START_MARGIN):
    """The design ``x`` moved into the box: each entry outside its range to
    ``margin`` of the range inside the nearest bound (of its decades where
    ``log``: geometrically); an entry within its range kept, bit for bit.

    Parameters
    ----------
    x : array_like, shape (n,)
        A design, e.g. a study's default start.
    bounds : ndarray, shape (n, 2)
        A checked box (:func:`check_box`).
    log : array_like of bool, shape (n,), optional
        The variables on a log scale (:func:`to_unit`).
    margin : float
        The fraction of the range, in ``[0, 0.5]``.

    Returns
    -------
    ndarray, shape (n,)
    """
    bounds = np.asarray(bounds, float)
    x = np.array(x, dtype=float).reshape(len(bounds))
    below, above = x < bounds[:, 0], x > bounds[:, 1]
    if below.any() or above.any():
        moved = from_unit(np.where(below, margin, 1 - margin), bounds, log)
        x = np.where(below | above, moved, x)
    return x


class UnitBox:
    """The free variables of a box, some held fixed, mapped to the unit box.

    ``x = low + u (high - low)`` for each free variable; a fixed one keeps its
    value.

    Parameters
    ----------
    bounds : ndarray, shape (n, 2)
        A checked box (:func:`check_box`).
    base : array_like, shape (n,)
        Physical point whose entries the free variables replace.
    fixed : mapping of int to float, optional
        ``{index: value}`` of variables held fixed, `value` within its
        bounds; it overrides ``base[index]``.
    log : array_like of bool, shape (n,), optional
        The variables on a log scale (:func:`to_unit`).

    Attributes
    ----------
    x : ndarray, shape (n,)
        `base` with the fixed values written in.
    free : ndarray of int
        Indices of the free variables.
    """

    def __init__(self, bounds, base, fixed=None, log=None):
        B, n = bounds, len(bounds)
        self.bounds, self.log = np.asarray(B, float), _mask(log, n)
        self.lo, self.width = B[:, 0], B[:, 1] - B[:, 0]
        self.x = np.array(base, dtype=float)
        fixed = dict(fixed or {})
        for i, v in fixed.items():
            if not is_integer(i) or not 0 <= i < n:
                raise ValueError(f"fixed index {i!r} must be an integer in [0, {n})")
            if not (is_real(v) and B[i, 0] <= v <= B[i, 1]):
                raise ValueError(f"fixed[{i}] = {v!r} is outside bounds[{i}] = "
                                 f"({B[i, 0]}, {B[i, 1]})")
            self.x[i] = v
        self.free = np.array([i for i in range(n) if i not in fixed], dtype=int)
        if self.free.size == 0:
            raise ValueError("all variables are fixed: nothing to optimise")

    def to_phys(self, U):
        """Unit-box points as physical points.

        Parameters
        ----------
        U : ndarray, shape (k, n_free)
        """
        f = self.free
        X = np.tile(self.x, (len(U), 1))
        X[:, f] = from_unit(U, self.bounds[f], self.log[f])
        return X

    def to_unit(self, X):
        """Physical points as unit-box points of the free variables.

        Parameters
        ----------
        X : ndarray, shape (k, n)
        """
        f = self.free
        return to_unit(X[:, f], self.bounds[f], self.log[f])

    def free_sigma(self, sigma0):
        """Step sizes of the free variables.

        Parameters
        ----------
        sigma0 : float or array_like, shape (n,)
            A scalar (returned as given) or one step per variable (its free
            entries are returned).
        """
        s0 = np.asarray(sigma0, dtype=float)
        n = len(self.x)
        if s0.ndim == 1 and s0.size == n:
            return s0[self.free]
        if s0.ndim != 0:
            raise ValueError(f"sigma0 must be a scalar or have length {n}, got shape {s0.shape}")
        return s0
