r"""Pareto fronts: dominance, non-dominated sorting, crowding, hypervolume; no solver.

Every objective is minimised (give ``senses`` to maximise some). A point
:math:`a` dominates :math:`b` when :math:`a_i \le b_i` for every objective
and :math:`a_i < b_i` for at least one.

* :func:`nondominated` filters any DataFrame (a sweep, the points of a
  study) to its non-dominated rows; :func:`nondominated_mask` is the array
  version. Rows with a non-finite objective are dropped.
* :func:`nondominated_sort` ranks points into fronts (0 = non-dominated);
  :func:`constrained_sort` does the same under *constrained domination*
  (Deb 2000): a feasible point dominates every infeasible one, and of two
  infeasible points the one with the smaller total violation dominates.
  :func:`crowding_distance` is NSGA-II's diversity measure within one front.
* :func:`hypervolume`: the volume dominated by a set and bounded by a
  reference point, exact for 2 objectives (a sweep over the sorted front)
  and 3 objectives (slices along the third objective, each a 2-D sweep).
* :func:`front_gap`: how far a design lies above a sampled two-objective
  front, relative to the design (0 on the front).

The fronts themselves are traced by :mod:`design.fronts.epsilon` (IPOPT) and
:mod:`design.fronts.moes` (the evolution strategy).

References
----------
K. Deb, A. Pratap, S. Agarwal, T. Meyarivan (2002). A fast and elitist
multiobjective genetic algorithm: NSGA-II. IEEE Trans. Evol. Comput. 6(2).

K. Deb (2000). An efficient constraint handling method for genetic
algorithms. Comput. Methods Appl. Mech. Eng. 186: 311-338.
"""

import math

import numpy as np

__all__ = ["dominates", "nondominated_mask", "nondominated", "nondominated_sort",
           "constrained_sort", "crowding_distance", "hypervolume", "front_gap"]


def _objectives(F):
    F = np.asarray(F, dtype=float)
    if F.ndim != 2 or F.shape[1] < 1:
        raise ValueError(f"objective values must be a 2-D array (points, objectives), "
                         f"got shape {F.shape}")
    return F


def dominates(a, b):
    """True when point `a` dominates point `b` (minimisation).

    Parameters
    ----------
    a, b : array_like, shape (m,)
        Objective vectors.

    Returns
    -------
    bool
    """
    a, b = np.asarray(a, float), np.asarray(b, float)
    return bool(np.all(a <= b) and np.any(a < b))


def nondominated_mask(F):
    """Mask of the non-dominated rows of `F` (minimisation).

    Rows with a non-finite entry are dominated by definition (False).
    Duplicated rows do not dominate each other: all copies are kept.

    Parameters
    ----------
    F : array_like, shape (k, m)
        Objective values.

    Returns
    -------
    ndarray of bool, shape (k,)

    Notes
    -----
    After a lexicographic sort no point can be dominated by a later one, so
    one pass that tests each point against the non-dominated points kept so
    far suffices: O(k h m) for h non-dominated points, without a k x k
    matrix (sweeps of 10^5 designs are fine).
    """
    F = _objectives(F)
    finite = np.all(np.isfinite(F), axis=1)
    idx = np.flatnonzero(finite)
    order = idx[np.lexsort(F[idx].T[::-1])]
    kept = []
    Fk = np.empty((0, F.shape[1]))
    for i in order:
        f = F[i]
        if Fk.size and np.any(np.all(Fk <= f, axis=1) & np.any(Fk < f, axis=1)):
            continue
        kept.append(i)
        Fk = F[kept]
    mask = np.zeros(len(F), bool)
    mask[kept] = True
    return mask


def _signed(frame, objectives, senses):
    objectives = list(objectives)
    missing = [o for o in objectives if o not in frame.columns]
    if not objectives or missing:
        raise ValueError(f"objectives {missing or '()'} are not columns of the frame: "
                         f"choose from {', '.join(map(str, frame.columns))}")
    if senses is None:
        senses = ["min"] * len(objectives)
    elif isinstance(senses, dict):
        senses = [senses.get(o, "min") for o in objectives]
    senses = list(senses)
    if len(senses) != len(objectives) or any(s not in ("min", "max") for s in senses):
        raise ValueError(f"senses {senses} must be 'min' or 'max', one per objective "
                         f"{objectives}")
    sign = np.array([1.0 if s == "min" else -1.0 for s in senses])
    return frame[objectives].to_numpy(dtype=float) * sign


def nondominated(frame, objectives, senses=None):
    """The non-dominated rows of a DataFrame.

    Parameters
    ----------
    frame : pandas.DataFrame
        E.g. a sweep's result, one row per design.
    objectives : sequence of str
        Columns to compare.
    senses : sequence or dict of {"min", "max"}, optional
        Per objective; default all ``"min"``.

    Returns
    -------
    pandas.DataFrame
        The non-dominated rows, in their original order and with their index.
        Rows with a non-finite objective are dropped.
    """
    return frame[nondominated_mask(_signed(frame, objectives, senses))]


def nondominated_sort(F):
    """Front index of every point: 0 for the non-dominated, 1 for the next, ...

    Parameters
    ----------
    F : array_like, shape (k, m)
        Objective values (minimisation); non-finite entries rank as +inf.

    Returns
    -------
    ndarray of int, shape (k,)

    Notes
    -----
    Builds the k x k dominance matrix (Deb et al.'s fast sort, vectorised):
    meant for populations; for a large table use :func:`nondominated_mask`.
    """
    F = _objectives(F)
    F = np.where(np.isnan(F), np.inf, F)
    le = np.all(F[:, None, :] <= F[None, :, :], axis=2)
    lt = np.any(F[:, None, :] < F[None, :, :], axis=2)
    dom = le & lt                       # dom[i, j]: i dominates j
    count = dom.sum(axis=0)             # number of dominators of each point
    rank = np.full(len(F), -1)
    front, r = np.flatnonzero(count == 0), 0
    while front.size:
        rank[front] = r
        count = count - dom[front].sum(axis=0)
        count[rank >= 0] = -1
        front, r = np.flatnonzero(count == 0), r + 1
    rank[rank < 0] = r                  # only points with inf == inf ties remain
    return rank


def constrained_sort(F, violation=None):
    """Front index under constrained domination.

    Feasible points (total violation 0) are sorted into fronts by
    :func:`nondominated_sort`; every infeasible point ranks after them, by
    its total violation (equal violations share a front).

    Parameters
    ----------
    F : array_like, shape (k, m)
        Objective values.
    violation : array_like, shape (k,), optional
        Total constraint violation, ``>= 0`` (nan counts as +inf). None: all
        feasible.

    Returns
    -------
    ndarray of int, shape (k,)
    """
    F = _objectives(F)
    if violation is None:
        return nondominated_sort(F)
    v = np.asarray(violation, float).reshape(-1)
    if v.shape != (len(F),):
        raise ValueError(f"violation must have one entry per point ({len(F)}), got {v.shape}")
    v = np.where(np.isnan(v), np.inf, v)
    feasible = v <= 0
    rank = np.empty(len(F), int)
    top = 0
    if feasible.any():
        rank[feasible] = nondominated_sort(F[feasible])
        top = rank[feasible].max() + 1
    if (~feasible).any():
        levels, inv = np.unique(v[~feasible], return_inverse=True)
        rank[~feasible] = top + inv
    return rank


def crowding_distance(F):
    """NSGA-II crowding distance of the points of one front.

    For each objective the points are sorted; the two extremes get +inf and
    every other point the gap between its neighbours divided by the
    objective's range; the distances add over objectives. An objective whose
    values are all equal adds nothing.

    Parameters
    ----------
    F : array_like, shape (k, m)
        Objective values of the points of one front.

    Returns
    -------
    ndarray, shape (k,)
    """
    F = _objectives(F)
    k = len(F)
    d = np.zeros(k)
    if k <= 2:
        return np.full(k, np.inf)
    for j in range(F.shape[1]):
        order = np.argsort(F[:, j], kind="stable")
        f = F[order, j]
        span = f[-1] - f[0]
        d[order[[0, -1]]] = np.inf
        if span > 0 and np.isfinite(span):
            d[order[1:-1]] += (f[2:] - f[:-2]) / span
    return d


def _hv2(P, ref):
    """Exact 2-D hypervolume of points strictly better than `ref`."""
    P = P[np.all(P < ref, axis=1)]
    if not len(P):
        return 0.0
    P = P[np.lexsort((P[:, 1], P[:, 0]))]   # by f1, ties by f2
    stairs, y = [], ref[1]
    for x, f2 in P:                          # keep the staircase (non-dominated)
        if f2 < y:
            stairs.append((x, f2))
            y = f2
    hv = 0.0
    for i, (x, f2) in enumerate(stairs):     # strip from x to the next step
        x_right = stairs[i + 1][0] if i + 1 < len(stairs) else ref[0]
        hv += (x_right - x) * (ref[1] - f2)
    return hv


def hypervolume(points, reference):
    """Hypervolume dominated by `points` and bounded by `reference` (minimisation).

    Parameters
    ----------
    points : array_like, shape (k, m), m in {2, 3}
        Objective vectors; dominated points and points not strictly better
        than the reference in every objective add nothing.
    reference : array_like, shape (m,)
        Reference point (finite).

    Returns
    -------
    float
        Exact: a sweep along the sorted staircase in 2-D; in 3-D the sum over
        the slabs between consecutive distinct third objectives of the slab
        thickness times the 2-D hypervolume of the points below it.
    """
    P = _objectives(points) if np.size(points) else np.empty((0, np.size(reference)))
    ref = np.asarray(reference, float).reshape(-1)
    if ref.size not in (2, 3) or not np.all(np.isfinite(ref)):
        raise ValueError(f"reference must be a finite point with 2 or 3 objectives, got {ref}")
    if P.shape[1] != ref.size:
        raise ValueError(f"points have {P.shape[1]} objectives, the reference {ref.size}")
    P = P[np.all(np.isfinite(P), axis=1) & np.all(P < ref, axis=1)]
    if ref.size == 2:
        return _hv2(P, ref)
    hv = 0.0
    P = P[np.argsort(P[:, 2], kind="stable")]
    z = np.append(np.unique(P[:, 2]), ref[2])
    for lo, hi in zip(z[:-1], z[1:]):
        hv += (hi - lo) * _hv2(P[P[:, 2] <= lo, :2], ref[:2])
    return hv


def front_gap(front, point, objectives):
    """How much lower the first objective is on `front` at `point`'s second, relative.

    The front is interpolated linearly between its points along the second
    objective ``b``: with ``a, b = objectives`` the gap is
    ``(point[a] - front_a(point[b])) / point[a]``, 0 on the front and 0.05
    when the front is 5 % lower. A point beyond the front's end in ``b`` is
    compared with that end (it is dominated by it).

    Parameters
    ----------
    front : pandas.DataFrame
        The front's points, columns ``a`` and ``b`` (any order of rows).
    point : mapping
        The design's values of ``a`` and ``b`` (a dict, a row of a frame).
    objectives : (str, str)
        ``(a, b)``: the objective compared and the one it is read at; pass
        ``(b, a)`` for the gap in ``b`` at the point's ``a``.

    Returns
    -------
    float
        nan when the front is empty or `point` is better in ``b`` than the
        whole front (it lies beyond the front, where the gap is undefined).
    """
    a, b = objectives
    f = front.sort_values(b)
    x, y = f[b].to_numpy(float), f[a].to_numpy(float)
    v = float(point[b])
    if not len(x) or v < x.min() * (1 - 1e-9):
        return math.nan
    return (float(point[a]) - float(np.interp(v, x, y))) / float(point[a])
