r"""A multi-objective self-adaptive evolution strategy (NSGA-II survival).

The mutation and the box handling are those of :class:`design.optimize.es.MuLambdaES`
(:func:`design.optimize.es.mutate`: log-normal self-adaptation of one step size
per coordinate, Beyer & Schwefel 2002, and reflection into the unit box), and
so is the generation loop of :func:`minimize_moes`
(:func:`design.optimize.es.run_generations`); the selection is that of NSGA-II (Deb et al. 2002): elitist
:math:`(\mu + \lambda)` survival by non-dominated sorting, the last front
that fits truncated by crowding distance. One generation::

    for k = 1 .. lam:
        a, b    = two binary tournaments among the parents     # mating
                  (lower front wins; same front: larger crowding distance)
        <x>     = (x_a + x_b) / 2,  <sigma> = sqrt(sigma_a sigma_b)
        sigma_k = clip(<sigma> exp(tau N(0,1) + tau_i N(0,I)), sigma_min, sigma_max)
        x_k     = reflect(<x> + sigma_k N(0,I))
    pool    = parents + offspring (mu + lam)
    fronts  = constrained non-dominated sort of the pool
    parents = whole fronts while they fit, then the most crowded-apart of the next

Constraints (:math:`g(x) \le 0`) use *constrained domination*
(:func:`design.fronts.dominance.constrained_sort`): a feasible point dominates every
infeasible one; of two infeasible points the smaller total violation
:math:`\sum_j \max(0, g_j)` dominates. A failed evaluation (a non-finite
objective or violation) ranks last.

Archive. Every feasible evaluated point that no other evaluated point
dominates is kept in an archive (:meth:`MultiObjectiveES.archive`). The
population alone is a poor answer: once it is all non-dominated, a point a
little behind the front survives by its crowding distance as long as no
offspring happens to dominate it. The archive collects every offspring, so it
is dominated away; the reported front is the archive thinned to a given size
by removing, one at a time, the point of smallest crowding distance
(recomputed after each removal). On the passive car this brings the worst
point of a 100-generation front from about 0.7-0.9 % to below 0.25 % of the
exact front (``tests/evaluate/test_closed_form.py``).

With ``recombination="none"`` each offspring mutates one tournament winner
(:math:`x_a`, :math:`\sigma_a`). Intermediate recombination of two parents
helps along a front whose Pareto set is connected (the midpoint of two
neighbours is close to the set), and is the default.

References
----------
K. Deb, A. Pratap, S. Agarwal, T. Meyarivan (2002). A fast and elitist
multiobjective genetic algorithm: NSGA-II. IEEE Trans. Evol. Comput. 6(2).

H.-G. Beyer, H.-P. Schwefel (2002). Evolution strategies -- A comprehensive
introduction. Natural Computing 1: 3-52.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from design.evaluate.sizes import MAX_FRONT_POINTS, MAX_POPULATION, check_size
from models.parameters import is_real
from design.problem.box import UnitBox, check_box, is_integer
from design.optimize.es import (check_constraints, check_run, variable_names,
                                evaluate, mutate, run_generations, run_generator, violations)
from design.optimize.result import FrontResult, status
from design.fronts.dominance import constrained_sort, crowding_distance, hypervolume, nondominated_mask

__all__ = ["MOESParameters", "MultiObjectiveES", "minimize_moes"]


@dataclass(frozen=True)
class MOESParameters:
    r"""Static parameters of the multi-objective ES.

    Parameters
    ----------
    n : int
        Dimension, ``>= 1``.
    mu : int
        Population (parents), ``>= 4``. Default 40.
    lam : int, optional
        Offspring per generation, ``>= 1``; default `mu`.
    tau, tau_i : float, optional
        Learning rates; defaults :math:`1/\sqrt{2n}` and
        :math:`1/\sqrt{2\sqrt n}` as in :class:`design.optimize.es.ESParameters`.
    sigma_min, sigma_max : float
        Step-size bounds in the unit box, ``0 < sigma_min < sigma_max <= 1``.
    recombination : {"intermediate", "none"}
        Of two tournament winners, or none (mutation of one winner).
    """

    n: int
    mu: int = 40
    lam: int | None = None
    tau: float | None = None
    tau_i: float | None = None
    sigma_min: float = 1e-12
    sigma_max: float = 0.5
    recombination: str = "none"

    def __post_init__(self):
        n, mu = self.n, self.mu
        if not is_integer(n) or n < 1:
            raise ValueError(f"MOESParameters.n={n!r} violates: n must be an integer >= 1")
        if not is_integer(mu) or mu < 4:
            raise ValueError(f"MOESParameters.mu={mu!r} violates: mu must be an integer >= 4")
        lam = mu if self.lam is None else self.lam
        if not is_integer(lam) or lam < 1:
            raise ValueError(f"MOESParameters.lam={lam!r} violates: lam must be an integer >= 1")
        check_size(mu, MAX_FRONT_POINTS, "MOESParameters.mu: population of the evolutionary "
                   "front (sorted by dominance every generation)", "ask for fewer")
        check_size(lam, MAX_POPULATION, "MOESParameters.lam: offspring per generation (each "
                   "evaluated and held)", "ask for fewer")
        tau = 1 / math.sqrt(2 * n) if self.tau is None else self.tau
        tau_i = 1 / math.sqrt(2 * math.sqrt(n)) if self.tau_i is None else self.tau_i
        for name, v in (("tau", tau), ("tau_i", tau_i)):
            if not (is_real(v) and math.isfinite(v) and v > 0):
                raise ValueError(f"MOESParameters.{name}={v!r} violates: {name} must be "
                                 "finite and > 0")
        smin, smax = self.sigma_min, self.sigma_max
        if not (is_real(smin) and is_real(smax) and 0 < smin < smax <= 1):
            raise ValueError(f"MOESParameters.sigma_min={smin!r}, sigma_max={smax!r} "
                             "violate: 0 < sigma_min < sigma_max <= 1")
        if self.recombination not in ("intermediate", "none"):
            raise ValueError(f"MOESParameters.recombination={self.recombination!r}: "
                             "choose 'intermediate' or 'none'")
        for name, v in (("lam", int(lam)), ("tau", float(tau)), ("tau_i", float(tau_i))):
            object.__setattr__(self, name, v)


class MultiObjectiveES:
    """Self-adaptive multi-objective ES in the unit box, ask / tell.

    Parameters
    ----------
    X0 : array_like, shape (mu, n) or (n,)
        Initial population in :math:`[0, 1]^n` (one point: every parent there).
    sigma0 : float or array_like, shape (n,)
        Initial step sizes (unit box) in ``[sigma_min, sigma_max]``.
    params : MOESParameters
    rng : numpy.random.Generator or int
        All randomness (an int seeds ``default_rng``).
    max_generations, max_evaluations : int, optional
        Budget.

    Attributes
    ----------
    parents, parent_sigma : ndarray, shape (mu, n)
    parent_f : ndarray, shape (mu, m)
        Objectives (``inf`` before the first tell).
    parent_v, parent_cv : ndarray, shape (mu,)
        Total and largest violations.
    rank, crowding : ndarray, shape (mu,)
        Front index and crowding distance of the parents.
    generation, nfev, n_failed : int
    """

    def __init__(self, X0, sigma0, params, *, rng, max_generations=None,
                 max_evaluations=None):
        if not isinstance(params, MOESParameters):
            raise TypeError("params must be MOESParameters")
        p = self.params = params
        X0 = np.array(X0, dtype=float)
        if X0.ndim == 1:
            X0 = np.tile(X0, (p.mu, 1))
        if X0.shape != (p.mu, p.n) or not np.all((X0 >= 0) & (X0 <= 1)):
            raise ValueError(f"X0 must be {p.n} coordinates or a ({p.mu}, {p.n}) population "
                             "in the unit box [0, 1]^n")
        sigma0, rng = check_run(sigma0, p.n, p, rng, max_generations, max_evaluations)
        self.rng = rng
        self.max_generations, self.max_evaluations = max_generations, max_evaluations
        self.parents = X0
        self.parent_sigma = np.tile(np.broadcast_to(sigma0, (p.n,)), (p.mu, 1))
        self.parent_f = None
        self.parent_v = np.zeros(p.mu)
        self.parent_cv = np.zeros(p.mu)
        self.rank = np.zeros(p.mu, int)
        self.crowding = np.full(p.mu, np.inf)
        self.generation = self.nfev = self.n_failed = 0
        self._S = None
        self._initial = True   # the first tell evaluates the initial population
        self.archive_x = np.empty((0, p.n))    # feasible non-dominated, all evaluations
        self.archive_f = None

    def _tournament(self, size):
        """Winners of `size` binary tournaments (crowded comparison)."""
        mu = self.params.mu
        a = self.rng.integers(mu, size=size)
        b = self.rng.integers(mu, size=size)
        a_wins = (self.rank[a] < self.rank[b]) | (
            (self.rank[a] == self.rank[b]) & (self.crowding[a] >= self.crowding[b]))
        return np.where(a_wins, a, b)

    def ask(self):
        """Candidates to evaluate next.

        Returns
        -------
        ndarray
            The initial population ``(mu, n)`` on the first call (it has no
            objectives yet), then ``(lam, n)`` offspring.
        """
        p, rng = self.params, self.rng
        if self._initial:
            self._S = self.parent_sigma.copy()
            return self.parents.copy()
        i = self._tournament(p.lam)
        if p.recombination == "intermediate":
            j = self._tournament(p.lam)
            mean = 0.5 * (self.parents[i] + self.parents[j])
            sigma = np.sqrt(self.parent_sigma[i] * self.parent_sigma[j])
        else:
            mean, sigma = self.parents[i], self.parent_sigma[i]
        X, self._S = mutate(rng, mean, sigma, p)
        return X

    def tell(self, X, F, violation=None):
        """Survival of the best `mu` of parents and offspring.

        Parameters
        ----------
        X : array_like, shape (k, n)
            The candidates of the last :meth:`ask`.
        F : array_like, shape (k, m)
            Their objectives (minimised); non-finite entries mark failures.
        violation : array_like, shape (k,) or (k, m_g), optional
            Constraint values, ``g <= 0`` feasible.
        """
        if self._S is None:
            raise RuntimeError("tell() called without a pending ask()")
        X = np.asarray(X, dtype=float)
        F = np.asarray(F, dtype=float)
        k = len(self._S)
        if X.shape != (k, self.params.n) or not np.all((X >= 0) & (X <= 1)):
            raise ValueError(f"X must have shape {(k, self.params.n)} in the unit box")
        if F.ndim != 2 or F.shape[0] != k or F.shape[1] < 2:
            raise ValueError(f"F must have shape ({k}, m) with m >= 2 objectives, got {F.shape}")
        if self.parent_f is not None and F.shape[1] != self.parent_f.shape[1]:
            raise ValueError(f"F has {F.shape[1]} objectives, earlier generations "
                             f"{self.parent_f.shape[1]}")
        total, worst = (np.zeros(k), np.zeros(k)) if violation is None else violations(violation, k)
        failed = ~np.all(np.isfinite(F), axis=1) | ~np.isfinite(total)
        F = np.where(failed[:, None], np.inf, F)
        total = np.where(failed, np.inf, total)
        self.n_failed += int(failed.sum())
        self.nfev += k
        S, self._S = self._S, None
        self._update_archive(X, F, total)
        if self._initial:
            self._initial = False
            pool = (X, S, F, total, worst)
        else:
            self.generation += 1
            pool = (np.vstack([self.parents, X]), np.vstack([self.parent_sigma, S]),
                    np.vstack([self.parent_f, F]), np.concatenate([self.parent_v, total]),
                    np.concatenate([self.parent_cv, worst]))
        self._survive(*pool)

    def _update_archive(self, X, F, total):
        ok = np.isfinite(total) & (total == 0) & np.all(np.isfinite(F), axis=1)
        if not ok.any():
            return
        NX, NF = X[ok], F[ok]
        keep = nondominated_mask(NF)                       # among the new points
        _, first = np.unique(NX, axis=0, return_index=True)
        keep &= np.isin(np.arange(len(NX)), first)         # one copy of each design
        NX, NF = NX[keep], NF[keep]
        if self.archive_f is None:
            self.archive_x, self.archive_f = NX, NF
            return
        AX, AF = self.archive_x, self.archive_f
        # dom[i, j]: archive point i dominates new point j
        le = np.all(AF[:, None, :] <= NF[None, :, :], axis=2)
        lt = np.any(AF[:, None, :] < NF[None, :, :], axis=2)
        same = np.all(AX[:, None, :] == NX[None, :, :], axis=2)
        new = ~np.any((le & lt) | same, axis=0)
        NX, NF = NX[new], NF[new]
        # archive points that a surviving new point dominates leave
        le = np.all(NF[:, None, :] <= AF[None, :, :], axis=2)
        lt = np.any(NF[:, None, :] < AF[None, :, :], axis=2)
        stay = ~np.any(le & lt, axis=0)
        self.archive_x = np.vstack([AX[stay], NX])
        self.archive_f = np.vstack([AF[stay], NF])

    def archive(self, size=None):
        """The archive of feasible non-dominated points, optionally thinned.

        Parameters
        ----------
        size : int, optional
            Keep at most this many: remove the point of smallest crowding
            distance (the extremes have infinite distance and stay), recompute,
            repeat.

        Returns
        -------
        X, F : ndarray
            Designs (unit box) and objectives, sorted by the first objective;
            empty (``F`` None) before any feasible evaluation.
        """
        if self.archive_f is None:
            return self.archive_x.copy(), None
        X, F = self.archive_x, self.archive_f
        if size is not None:
            if not is_integer(size) or size < 2:
                raise ValueError(f"size={size!r} must be an integer >= 2")
            keep = np.arange(len(F))
            while keep.size > size:
                cd = crowding_distance(F[keep])
                keep = np.delete(keep, int(np.argmin(cd)))
            X, F = X[keep], F[keep]
        order = np.argsort(F[:, 0], kind="stable")
        return X[order].copy(), F[order].copy()

    def _survive(self, X, S, F, V, CV):
        mu = self.params.mu
        rank = constrained_sort(np.where(np.isfinite(F), F, np.inf), V)
        # failed points after everything else
        rank = np.where(np.isfinite(V) & np.all(np.isfinite(F), axis=1), rank, rank.max() + 1)
        crowd = np.zeros(len(F))
        for r in np.unique(rank):
            m = rank == r
            crowd[m] = crowding_distance(np.where(np.isfinite(F[m]), F[m], 0.0))
        order = np.lexsort((-crowd, rank))[:mu]   # whole fronts, then most isolated
        self.parents, self.parent_sigma = X[order], S[order]
        self.parent_f, self.parent_v, self.parent_cv = F[order], V[order], CV[order]
        self.rank = rank[order]
        # the crowding distance of the survivors within their own fronts
        self.crowding = np.zeros(mu)
        for r in np.unique(self.rank):
            m = self.rank == r
            self.crowding[m] = crowding_distance(
                np.where(np.isfinite(self.parent_f[m]), self.parent_f[m], 0.0))

    def stop(self):
        """Triggered budget criteria (``max_generations``, ``max_evaluations``) as a dict;
        empty until the initial population is told (it is always evaluated)."""
        res = {}
        if self._initial:
            return res
        if self.max_generations is not None and self.generation >= self.max_generations:
            res["max_generations"] = self.max_generations
        if self.max_evaluations is not None and \
                self.nfev + self.params.lam > self.max_evaluations:
            res["max_evaluations"] = self.max_evaluations
        return res

    def front(self):
        """Indices of the parents on the first front, sorted by the first objective.

        Returns
        -------
        ndarray of int
            Feasible non-dominated parents; when none is feasible, the parents
            of smallest total violation.
        """
        if self.parent_f is None:
            return np.arange(0)
        idx = np.flatnonzero(self.rank == self.rank.min())
        # the first front may hold duplicates: keep one of each design
        _, first = np.unique(self.parents[idx], axis=0, return_index=True)
        idx = idx[np.sort(first)]
        return idx[np.argsort(self.parent_f[idx, 0], kind="stable")]


def minimize_moes(fun, bounds, *, mu=40, lam=None, max_generations=100,
                  max_evaluations=None, sigma0=0.1, x0=None, rng=None, seed=None,
                  constraints=None, fixed=None, names=None, objectives=None,
                  reference=None, recombination="none", front_size=None, callback=None):
    r"""Approximate the Pareto front of a batch objective over a box.

    Parameters
    ----------
    fun : callable
        ``fun(X) -> F``: `X` ``(k, n)`` in physical units (fixed variables
        included), `F` ``(k, m)`` objectives to minimise, ``m >= 2``. With
        ``constraints="fun"`` it returns ``(F, G)``.
    bounds : sequence of (low, high)
        Finite, ``low < high``.
    mu, lam : int
        Population and offspring per generation (default ``lam = mu``).
    max_generations, max_evaluations : int, optional
        Budget (the initial population counts as evaluations, not as a
        generation).
    sigma0 : float or array_like
        Initial step sizes as fractions of each bound range.
    x0 : array_like, optional
        Initial population ``(mu, n)`` in physical units; default uniform in
        the box, drawn from the run's generator.
    rng, seed : numpy.random.Generator or int, optional
        Give one or neither (then seed 1, :func:`design.optimize.es.run_generator`).
    constraints : callable or "fun", optional
        ``constraints(X) -> G`` (``(k,)`` or ``(k, m_g)``, ``g <= 0`` feasible),
        or ``"fun"`` when `fun` returns ``(F, G)``.
    fixed : mapping of int to float, optional
        Variables held at a value.
    names, objectives : sequence of str, optional
        Column names of the variables and objectives in the outputs.
    reference : array_like, optional
        Reference point: the history then has the hypervolume of each
        generation's front.
    recombination : {"intermediate", "none"}
        See :class:`MOESParameters`.
    front_size : int, optional
        Points of the returned front, thinned from the archive (default `mu`).
    callback : callable, optional
        ``callback(row)`` after each generation; returning True stops.

    Returns
    -------
    FrontResult
        ``x`` ``(k, n)``: the non-dominated feasible designs of the archive,
        thinned to the front size, sorted by the first objective (if no
        feasible design was found: the parents of smallest violation),
        physical units; ``fun`` ``(k, m)`` their objectives; ``maxcv``
        ``(k,)`` the largest single violation of each (0 when feasible);
        ``nfev``, ``nit`` (generations), ``success`` (the front is feasible
        and finite), ``status``, ``message``, ``n_failed`` (evaluations with a
        non-finite objective or violation), ``x_unit`` (`x` in the unit box,
        free variables), ``seed`` (the entropy that reproduces the run; None
        when a Generator was given) and ``history``, a ``pandas.DataFrame``
        with one row per generation (0 = the initial population): ``generation``,
        ``nfev``, ``failed``, ``feasible`` (feasible parents), ``front``
        (size of the parents' first front), ``archive`` (size of the
        archive), ``<objective>_min`` and ``_max`` over the archive (over the
        parents' front while nothing is feasible), ``sigma_mean`` (geometric
        mean of the parents' step sizes), ``hypervolume`` of the whole
        archive (with `reference`; never decreases).
    """
    if front_size is not None:
        if not (is_integer(front_size) and front_size >= 1):
            raise ValueError(f"front_size = {front_size!r} must be an integer >= 1")
        check_size(front_size, MAX_FRONT_POINTS, "front_size: points of the front returned",
                   "ask for fewer")
    B = check_box(bounds)
    n = len(B)
    box = UnitBox(B, B[:, 0], fixed)
    names = variable_names(names, n)
    check_constraints(constraints)
    rng, seed = run_generator(rng, seed)
    params = MOESParameters(int(box.free.size), mu, lam, recombination=recombination)
    if x0 is None:
        U0 = rng.random((mu, box.free.size))
    else:
        X0 = np.asarray(x0, float)
        if X0.shape != (mu, n) or np.any(X0 < B[:, 0]) or np.any(X0 > B[:, 1]):
            raise ValueError(f"x0 must be a ({mu}, {n}) population within bounds")
        U0 = box.to_unit(X0)
    s0 = box.free_sigma(sigma0)
    es = MultiObjectiveES(U0, s0, params, rng=rng, max_generations=max_generations,
                          max_evaluations=max_evaluations)
    objectives = None if objectives is None else list(objectives)

    def generation(U):
        nonlocal objectives
        X = box.to_phys(U)
        F, G = evaluate(fun, constraints, X)
        F = np.asarray(F, float)
        if F.ndim != 2 or F.shape[0] != len(U):
            raise ValueError(f"fun must return an array ({len(U)}, m) of objectives, "
                             f"got shape {F.shape}")
        es.tell(U, F, G)
        if objectives is None:
            objectives = [f"f{j}" for j in range(F.shape[1])]
        idx = es.front()
        Ff = es.parent_f[idx] if es.archive_f is None else es.archive_f
        row = dict(generation=es.generation, nfev=es.nfev, failed=es.n_failed,
                   feasible=int(np.sum(es.parent_v == 0)), front=int(idx.size),
                   archive=len(es.archive_x))
        for j, o in enumerate(objectives):
            row[f"{o}_min"], row[f"{o}_max"] = float(Ff[:, j].min()), float(Ff[:, j].max())
        row["sigma_mean"] = float(np.exp(np.log(es.parent_sigma).mean()))
        if reference is not None:
            row["hypervolume"] = (0.0 if es.archive_f is None
                                  else hypervolume(es.archive_f, reference))
        return row

    rows, _ = run_generations(es, generation, callback)
    stop = es.stop()
    message = ("stopped by " + ", ".join(stop)) if stop else "stopped by callback"
    U, F = es.archive(mu if front_size is None else front_size)  # checked at the start
    if F is not None:
        cv, feasible = np.zeros(len(F)), True
    else:   # nothing feasible: the parents of smallest violation
        idx = es.front()
        U, F, cv, feasible = es.parents[idx], es.parent_f[idx].copy(), es.parent_cv[idx].copy(), False
        message += (f"; infeasible: no feasible design found, smallest total violation "
                    f"{es.parent_v[idx].min():.6g}")
    success = feasible and bool(np.all(np.isfinite(F)))
    return FrontResult(x=box.to_phys(U), fun=F, maxcv=cv, nfev=es.nfev, nit=es.generation,
                       success=success, status=status(success), message=message,
                       n_failed=es.n_failed, x_unit=U.copy(), seed=seed,
                       history=pd.DataFrame(rows))
