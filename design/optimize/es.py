r"""Self-adaptive :math:`(\mu/\mu_I, \lambda)` evolution strategy, written to be read.

A hand-rolled evolution strategy (ES) with one step size per coordinate,
after Beyer & Schwefel (2002), in the spirit of pycma's ``purecma.py``: the
static strategy parameters live in :class:`ESParameters`, the dynamic state
in :class:`MuLambdaES` (``ask`` / ``tell`` / ``stop`` / ``result``), and
:func:`minimize_es` is the scipy-like driver. Its generation loop,
:func:`run_generations`, is the one loop of every evolution strategy here
(the multi-objective one of :mod:`design.fronts.moes` too), and its result
is the best design evaluated over the run, the start included.

One generation, all in the unit box :math:`[0, 1]^n`::

    for k = 1 .. lam:                        # each offspring, independently
        sigma_k = <sigma> * exp(tau N(0,1) + tau_i N(0,I))   # strategy first
        sigma_k = clip(sigma_k, sigma_min, sigma_max)
        x_k     = repair(<x> + sigma_k * N(0,I))             # then object
    rank f(x_1) .. f(x_lam)  (non-finite -> +inf)
    parents = best mu of the offspring            # comma: parents die
            | best mu of offspring + parents      # plus
    <x>     = arithmetic mean of the parents' x   # intermediate recombination
    <sigma> = geometric  mean of the parents' sigma

Choices
-------
* Recombination: global intermediate over the :math:`\mu` selected parents,
  the same recombinant :math:`\langle x\rangle, \langle\sigma\rangle` for all
  offspring. Step sizes are recombined **geometrically**,
  :math:`\langle\sigma_i\rangle = \exp(\frac1\mu\sum_m \ln\sigma_{m,i})`: the
  mutation is log-normal, i.e. unbiased in :math:`\ln\sigma`, and the
  geometric mean keeps it so (the arithmetic mean would add an upward bias).
* Bounds: a component below 0 is mirrored at 0, one above 1 at 1, in that
  order; what is still outside (an overshoot by more than the box width) is
  clipped onto the nearest bound. The repaired point is the one evaluated and
  inherited (Lamarckian repair).
* Step sizes are kept in :math:`[\sigma_{\min}, \sigma_{\max}]`, by default
  :math:`[10^{-12}, 0.5]`: above half the box width, reflection would turn the
  mutation into nearly uniform sampling and self-adaptation could drift up
  without penalty; the floor avoids underflow to 0, from which
  :math:`\sigma` could never recover.
* Ties in the ranking (e.g. several failed, :math:`+\infty`, candidates) are
  broken by position, with a stable sort: offspring in the order of ``ask``,
  and in plus mode offspring before old parents.

Constraints
-----------
Inequality constraints :math:`g_j(x) \le 0` are handled by
**feasibility-first ranking** (Deb 2000), with no penalty weight to tune.
Each candidate's violations are :math:`v_j = \max(0, g_j)`, its total
violation :math:`V = \sum_j v_j`; it is feasible when :math:`V = 0`. The
ranking that selects the parents (and the best point) is

1. feasible candidates before infeasible ones;
2. feasible candidates by cost;
3. infeasible candidates by total violation :math:`V` (their cost ignored).

A candidate whose cost or violation is not finite (a failed evaluation) ranks
last of all. Without constraints (``violation=None``) the ranking is the
plain cost ranking above, bit for bit. The result reports ``maxcv``, the
largest single violation :math:`\max_j v_j` of its best point: 0 for a
feasible result; a run that found no feasible point returns the point of
smallest total violation, with ``success = False``.

References
----------
H.-G. Beyer, H.-P. Schwefel (2002). Evolution strategies -- A comprehensive
introduction. Natural Computing 1: 3-52 (Sect. 4.1, self-adaptation of
:math:`n` individual step sizes).

H.-P. Schwefel (1995). Evolution and Optimum Seeking. Wiley.

K. Deb (2000). An efficient constraint handling method for genetic
algorithms. Comput. Methods Appl. Mech. Eng. 186: 311-338.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np
import pandas as pd

from design import interrupts
from design.evaluate.sizes import MAX_POPULATION, check_size
from models.parameters import is_real
from design.problem.box import UnitBox, check_box, is_integer
from design.optimize.result import OptimizeResult, status

__all__ = ["ESParameters", "MuLambdaES", "minimize_es", "mutate", "reflect",
           "run_generations", "violations"]

_SUCCESS = ("tol_sigma", "tol_fun", "f_target")  # criteria meaning convergence


@dataclass(frozen=True)
class ESParameters:
    r"""Static strategy parameters of a :math:`(\mu/\mu_I, \lambda)`-:math:`\sigma`SA-ES.

    Fields left ``None`` get the defaults below, computed once in
    ``__post_init__``.

    Parameters
    ----------
    n : int
        Dimension of the search space, ``n >= 1``.
    mu : int, optional
        Number of parents. Default ``max(2, n)``, or ``max(1, lam // 7)``
        when only `lam` is given.
    lam : int, optional
        Number of offspring, ``lam > mu`` (strict: comma selection must
        discard some offspring). Default ``7 * mu``. Schwefel recommends a
        selection ratio :math:`\lambda/\mu \approx 5 \dots 7` (e.g. the
        classic (15, 100)-ES); smaller ratios select too weakly for
        self-adaptation to work.
    tau : float, optional
        Global learning rate :math:`\tau'` (one draw per offspring, shared
        by all its coordinates). Default :math:`1/\sqrt{2n}`.
    tau_i : float, optional
        Coordinate-wise learning rate :math:`\tau` (one draw per
        coordinate). Default :math:`1/\sqrt{2\sqrt{n}}`.
    sigma_min, sigma_max : float
        Bounds on every step size, in the unit box;
        ``0 < sigma_min < sigma_max <= 1``. Defaults 1e-12 and 0.5.

    Notes
    -----
    Learning rates: Beyer & Schwefel (2002), Sect. 4.1, recommend
    :math:`\tau_0 \propto 1/\sqrt{2n}` and :math:`\tau \propto 1/\sqrt{2\sqrt n}`
    with proportionality constant 1 (Schwefel 1995).
    """

    n: int
    mu: int | None = None
    lam: int | None = None
    tau: float | None = None
    tau_i: float | None = None
    sigma_min: float = 1e-12
    sigma_max: float = 0.5

    def __post_init__(self):
        n, mu, lam = self.n, self.mu, self.lam
        if not is_integer(n) or n < 1:
            raise ValueError(f"ESParameters.n={n!r} violates: n must be an integer >= 1")
        for name, v in (("mu", mu), ("lam", lam)):
            if v is not None and not is_integer(v):
                raise ValueError(f"ESParameters.{name}={v!r} violates: {name} must be an integer")
        if mu is None:
            mu = max(2, n) if lam is None else max(1, lam // 7)
        if lam is None:
            lam = 7 * mu
        if mu < 1:
            raise ValueError(f"ESParameters.mu={mu!r} violates: mu >= 1")
        if not mu < lam:
            raise ValueError(f"ESParameters.lam={lam!r} violates: lam > mu (mu={mu}); "
                             "(mu, lambda) selection needs more offspring than parents")
        check_size(lam, MAX_POPULATION, f"ESParameters.lam: offspring per generation (each "
                   f"evaluated and held, {n} coordinates and step sizes)", "ask for fewer")
        tau = 1 / math.sqrt(2 * n) if self.tau is None else self.tau
        tau_i = 1 / math.sqrt(2 * math.sqrt(n)) if self.tau_i is None else self.tau_i
        for name, v in (("tau", tau), ("tau_i", tau_i)):
            if not (is_real(v) and math.isfinite(v) and v > 0):
                raise ValueError(f"ESParameters.{name}={v!r} violates: {name} must be finite and > 0")
        smin, smax = self.sigma_min, self.sigma_max
        if not (is_real(smin) and is_real(smax) and 0 < smin < smax <= 1):
            raise ValueError(f"ESParameters.sigma_min={smin!r}, sigma_max={smax!r} violate: "
                             "0 < sigma_min < sigma_max <= 1")
        for name, v in (("mu", int(mu)), ("lam", int(lam)),
                        ("tau", float(tau)), ("tau_i", float(tau_i))):
            object.__setattr__(self, name, v)


def violations(G, count):
    """Violations ``max(0, g)`` of constraint values, per candidate.

    Parameters
    ----------
    G : array_like, shape (count,) or (count, m)
        Constraint values, ``g <= 0`` feasible; nan counts as +inf.
    count : int
        Number of candidates.

    Returns
    -------
    total : ndarray, shape (count,)
        Sum of the violations (+inf when any is not finite).
    worst : ndarray, shape (count,)
        Largest single violation.
    """
    G = np.asarray(G, dtype=float)
    if G.ndim == 1:
        G = G[:, None]
    if G.ndim != 2 or G.shape[0] != count:
        raise ValueError(f"constraint values must have shape ({count},) or ({count}, m), "
                         f"got {np.shape(G)}")
    V = np.where(np.isnan(G), np.inf, np.maximum(G, 0.0))
    if V.shape[1] == 0:
        return np.zeros(count), np.zeros(count)
    return V.sum(axis=1), V.max(axis=1)


def _rank_key(f, total):
    """Sort keys of feasibility-first ranking: (class, value), class 0 feasible,
    1 infeasible, 2 failed."""
    failed = ~np.isfinite(f) | ~np.isfinite(total)
    cls = np.where(failed, 2, np.where(total > 0, 1, 0))
    val = np.where(cls == 0, f, np.where(cls == 1, total, 0.0))
    return cls, val


def reflect(X):
    """Repair points into the unit box: mirror at 0, then at 1, then clip.

    Parameters
    ----------
    X : array_like
        Points, any shape.

    Returns
    -------
    ndarray
        Same shape, every entry in [0, 1].
    """
    X = np.asarray(X, dtype=float)
    X = np.where(X < 0, -X, X)
    X = np.where(X > 1, 2 - X, X)
    return np.clip(X, 0.0, 1.0)  # overshoot by more than the box width


def mutate(rng, mean, sigma, params):
    r"""Sample `lam` offspring around ``mean``: log-normal self-adaptation, then reflection.

    ``sigma_k = clip(sigma exp(tau N(0,1) + tau_i N(0,I)), sigma_min, sigma_max)``, then
    ``x_k = reflect(mean + sigma_k N(0,I))`` (module docstring); the one
    mutation of every evolution strategy here.

    Parameters
    ----------
    rng : numpy.random.Generator
        Draws, in this order, the ``(lam, 1)`` global, the ``(lam, n)``
        coordinate-wise and the ``(lam, n)`` object normals.
    mean, sigma : ndarray, shape (n,) or (lam, n)
        The point(s) mutated and their step sizes (unit box).
    params : ESParameters or design.fronts.moes.MOESParameters
        ``lam``, ``n``, ``tau``, ``tau_i``, ``sigma_min``, ``sigma_max``.

    Returns
    -------
    X, S : ndarray, shape (lam, n)
        The offspring in the unit box and their step sizes.
    """
    p = params
    z0 = rng.standard_normal((p.lam, 1))
    zs = rng.standard_normal((p.lam, p.n))
    zx = rng.standard_normal((p.lam, p.n))
    S = np.clip(sigma * np.exp(p.tau * z0 + p.tau_i * zs), p.sigma_min, p.sigma_max)
    return reflect(mean + S * zx), S


def generation_row(es, f, fin):
    """The per-generation history entries every ES driver writes.

    Parameters
    ----------
    es : MuLambdaES
        After its ``tell``.
    f : ndarray
        The generation's costs; ``fin`` the finite (and feasible) ones.
    """
    return dict(generation=es.generation, nfev=es.nfev, failed=int(len(f) - fin.size),
                best=float(es.recent_best[-1]),
                mean=float(fin.mean()) if fin.size else np.nan,
                median=float(np.median(fin)) if fin.size else np.nan,
                best_so_far=es.fbest, parent_best=float(es.parent_f[0]),
                sigma_mean=float(es.sigma.mean()), sigma_max=float(es.sigma.max()))


def history_row(es, f, fin, x, names, sigma_names, extra=None, verbose=False):
    """A generation's history row.

    Parameters
    ----------
    es : MuLambdaES
        After its ``tell``.
    f, fin : ndarray
        The generation's costs and the finite (feasible) ones.
    x : ndarray
        The generation's best candidate, physical units, in ``names`` order.
    names, sigma_names : sequence of str
        Variable names of ``x`` and of the step sizes ``es.sigma``.
    extra : dict, optional
        More entries of the row.
    verbose : bool
        Print a line per generation.

    Returns
    -------
    dict
    """
    row = generation_row(es, f, fin)
    row.update(extra or {})
    row.update({f"sigma_{n}": float(s) for n, s in zip(sigma_names, es.sigma)})
    row.update(zip(names, np.asarray(x).tolist()))
    if verbose:
        print(f"gen {es.generation:4d}  nfev {es.nfev:6d}  best {row['best']:.6g}  "
              f"best_so_far {es.fbest:.6g}  sigma_max {row['sigma_max']:.3g}")
    return row


def run_generations(strategy, generation, callback=None):
    """The generation loop of every evolution strategy: sample, evaluate, select, adapt, record, stop.

    One loop serves the single-objective ES (:class:`MuLambdaES`, ranking
    or an augmented Lagrangian) and the multi-objective one
    (:class:`design.fronts.moes.MultiObjectiveES`, non-dominated sorting): the
    selection rule is the strategy's ``tell``, called by `generation`.

    Parameters
    ----------
    strategy : MuLambdaES or MultiObjectiveES
        Its ``ask()`` samples a batch in the unit box, its ``stop()`` (a dict,
        empty while the run goes on) is asked before every generation.
    generation : callable
        ``generation(U) -> row``: evaluate the batch ``U``, tell the
        strategy (selection, recombination, step-size adaptation) and return
        the generation's history row (a dict).
    callback : callable, optional
        ``callback(row)`` after each generation; returning True stops.

    Returns
    -------
    rows : list of dict
        The history, one row per generation.
    stopped_by_callback : bool
    """
    rows = []
    while not strategy.stop():
        rows.append(generation(strategy.ask()))
        interrupts.check()   # a signal whose exception the generation's C code lost
        if callback is not None and callback(rows[-1]) is True:
            return rows, True
    return rows, False


def outcome(es, stopped_by_callback=False):
    """The result of a run (:attr:`MuLambdaES.result`), with the callback's stop recorded."""
    res = es.result
    if stopped_by_callback:
        res.stop["callback"] = True
        res.success, res.message = _verdict(
            res.stop, res.fun, (es.cvbest, es.vbest) if es.constrained else None)
        res.status = status(res.success)
    return res


def run_generator(rng=None, seed=None):
    """The generator of a run: ``rng`` as given, or one seeded with ``seed``; with
    neither, seed 1 (the one seed policy of every optimiser: reproducible by default).

    Parameters
    ----------
    rng : numpy.random.Generator, optional
    seed : int, optional

    Returns
    -------
    (numpy.random.Generator, seed)
        ``seed`` is the seed used, or the given ``seed`` for a given ``rng``.
    """
    if rng is not None and seed is not None:
        raise ValueError("give rng or seed, not both")
    if rng is None and seed is None:
        seed = 1
    if rng is None:
        if not (is_integer(seed) and seed >= 0):
            raise ValueError(f"seed = {seed!r}: give an integer >= 0 (or a "
                             "numpy.random.Generator as rng)")
        ss = np.random.SeedSequence(seed)
        return np.random.default_rng(ss), ss.entropy
    if not isinstance(rng, np.random.Generator):
        raise TypeError("rng must be a numpy.random.Generator")
    return rng, seed


def check_run(sigma0, n, params, rng, max_generations, max_evaluations):
    """The checks an evolution strategy makes of its run settings.

    Returns
    -------
    sigma0 : ndarray
        Scalar or ``(n,)`` step sizes within ``[sigma_min, sigma_max]``.
    rng : numpy.random.Generator
        ``rng``, or a Generator seeded with it when it is an int.

    Raises
    ------
    ValueError, TypeError
        A step size out of range, a bad generator, a budget that is not an
        integer >= 1.
    """
    p = params
    sigma0 = np.array(sigma0, dtype=float)
    if sigma0.shape not in ((), (n,)) or not np.all(
            (sigma0 >= p.sigma_min) & (sigma0 <= p.sigma_max)):
        raise ValueError(f"sigma0 must be a scalar or length-{n} array in "
                         f"[sigma_min, sigma_max] = [{p.sigma_min}, {p.sigma_max}]")
    if is_integer(rng):
        rng = np.random.default_rng(rng)
    if not isinstance(rng, np.random.Generator):
        raise TypeError("rng must be a numpy.random.Generator or an int seed")
    for name, v in (("max_generations", max_generations),
                    ("max_evaluations", max_evaluations)):
        if v is not None and (not is_integer(v) or v < 1):
            raise ValueError(f"{name}={v!r} must be None or an integer >= 1")
    return sigma0, rng


class MuLambdaES:
    r"""Self-adaptive :math:`(\mu/\mu_I, \lambda)` or :math:`(\mu/\mu_I + \lambda)` ES in the unit box.

    Parameters
    ----------
    x0 : array_like, shape (n,)
        Initial point in :math:`[0, 1]^n`; all initial parents sit there.
    sigma0 : float or array_like, shape (n,)
        Initial step sizes, in the unit box, within
        ``[params.sigma_min, params.sigma_max]``.
    params : ESParameters, optional
        Static parameters; default ``ESParameters(n)``.
    rng : numpy.random.Generator or int
        Source of all randomness (an int seeds ``default_rng``); required,
        so that the same seed gives a bit-for-bit identical run.
    plus : bool
        Plus selection (parents compete with offspring) instead of comma.
    max_generations, max_evaluations : int, optional
        Budget. ``max_evaluations`` stops before a generation that would
        exceed it.
    tol_sigma : float
        Stop when every step size is below it.
    tol_fun : float
        Stop when the generation-best costs of the last `tol_fun_window`
        generations span less than it (all finite).
    tol_fun_window : int
        Window, in generations, of `tol_fun`.
    f_target : float, optional
        Stop when the best cost is ``<= f_target``.

    Attributes
    ----------
    mean, sigma : ndarray, shape (n,)
        Recombinant :math:`\langle x\rangle` and :math:`\langle\sigma\rangle`.
    parents, parent_sigma : ndarray, shape (mu, n)
        Selected parents and their own step sizes.
    parent_f : ndarray, shape (mu,)
        Their costs (``inf`` before the first ``tell``).
    generation, nfev, n_failed : int
        Counters.
    xbest : ndarray, shape (n,)
        Best point ever evaluated (`x0` before the first ``tell``).
    fbest : float
        Its cost.
    """

    def __init__(self, x0, sigma0, params=None, *, rng, plus=False,
                 max_generations=None, max_evaluations=None, tol_sigma=1e-8,
                 tol_fun=1e-12, tol_fun_window=10, f_target=None):
        x0 = np.array(x0, dtype=float)
        if x0.ndim != 1 or x0.size < 1:
            raise ValueError(f"x0 must be a non-empty 1-D array, got shape {x0.shape}")
        if not np.all((x0 >= 0) & (x0 <= 1)):
            raise ValueError(f"x0 must lie in the unit box [0, 1]^n, got {x0}")
        n = x0.size
        self.params = p = ESParameters(n) if params is None else params
        if not isinstance(p, ESParameters) or p.n != n:
            raise ValueError(f"params must be ESParameters with n={n} (len(x0))")
        sigma0, rng = check_run(sigma0, n, p, rng, max_generations, max_evaluations)
        if max_evaluations is not None and max_evaluations < p.lam:
            raise ValueError(f"max_evaluations={max_evaluations} must be >= lam={p.lam}")
        for name, v in (("tol_sigma", tol_sigma), ("tol_fun", tol_fun)):
            if not (is_real(v) and v >= 0):
                raise ValueError(f"{name}={v!r} must be a real number >= 0")
        if not is_integer(tol_fun_window) or tol_fun_window < 1:
            raise ValueError(f"tol_fun_window={tol_fun_window!r} must be an integer >= 1")
        if f_target is not None and not (is_real(f_target) and not math.isnan(f_target)):
            raise ValueError(f"f_target={f_target!r} must be None or a real number")
        self.rng, self.plus = rng, bool(plus)
        self.max_generations, self.max_evaluations = max_generations, max_evaluations
        self.tol_sigma, self.tol_fun, self.f_target = tol_sigma, tol_fun, f_target
        # dynamic state
        sigma0 = np.broadcast_to(sigma0, (n,)).copy()
        self.mean, self.sigma = x0, sigma0
        self.parents = np.tile(x0, (p.mu, 1))
        self.parent_sigma = np.tile(sigma0, (p.mu, 1))
        self.parent_f = np.full(p.mu, np.inf)
        self.generation = self.nfev = self.n_failed = 0
        self.xbest, self.fbest = x0.copy(), np.inf
        self.recent_best = deque(maxlen=tol_fun_window)  # generation bests
        # set by every tell (an unconstrained one ranks with zero violations);
        # constrained: True from the first tell with violations
        self.constrained = False
        self.parent_v = np.full(p.mu, np.inf)          # total violations of the parents
        self.vbest, self.cvbest = np.inf, np.inf       # total / max violation of xbest
        self.n_feasible = 0
        # of the last told generation: the index of its best point, its feasible points
        self.told_best, self.told_feasible = None, None
        self._S = None  # step sizes of the pending ask
        self._started = False  # the start's evaluation told (tell_start)

    def ask(self):
        """Sample `lam` offspring.

        Returns
        -------
        ndarray, shape (lam, n)
            Candidates in the unit box. Their step sizes are kept for
            :meth:`tell`; a second ``ask`` replaces the pending one.
        """
        X, self._S = mutate(self.rng, self.mean, self.sigma, self.params)
        return X.copy()

    def tell(self, X, f, violation=None, fitness=None):
        """Select the parents of the next generation and recombine them.

        Parameters
        ----------
        X : array_like, shape (lam, n)
            The candidates from :meth:`ask` (possibly repaired, in [0, 1]).
        f : array_like, shape (lam,)
            Their costs; nan and +-inf count as failed and rank as +inf.
        violation : array_like, shape (lam,) or (lam, m), optional
            Constraint values ``g <= 0`` feasible (positive entries are
            violations; give ``max(0, g)`` or ``g`` itself). Selection is then
            by feasibility-first ranking (module docstring). None: no
            constraints, plain cost ranking. A run is constrained or not from
            its first ``tell`` on.
        fitness : array_like, shape (lam,), optional
            The values that select the parents instead of the ranking above,
            e.g. an augmented Lagrangian of ``f`` and the constraints
            (:mod:`design.optimize.augmented_lagrangian`); non-finite values, and
            failed candidates, rank last. The best point and the stopping
            criteria still follow ``f`` and ``violation``. Comma selection
            only: the fitness of old parents would be stale.
        """
        if self._S is None:
            raise RuntimeError("tell() called without a pending ask()")
        p = self.params
        X = np.asarray(X, dtype=float)
        f = np.asarray(f, dtype=float)
        if X.shape != (p.lam, p.n):
            raise ValueError(f"X must have shape (lam, n) = {(p.lam, p.n)}, got {X.shape}")
        if not np.all((X >= 0) & (X <= 1)):
            raise ValueError("X must lie in the unit box [0, 1]^n")
        if f.shape != (p.lam,):
            raise ValueError(f"f must have shape (lam,) = ({p.lam},), got {f.shape}")
        if violation is not None or self.constrained:
            if self.generation and not self.constrained:
                raise ValueError("violation given after unconstrained generations: "
                                 "give it from the first tell on")
            if violation is None:
                raise ValueError("this run is constrained: give violation to every tell")
            total, worst = violations(violation, p.lam)
            self.constrained = True
        else:  # no constraints: every candidate feasible, the ranking is by cost alone
            total, worst = np.zeros(p.lam), np.zeros(p.lam)
        if fitness is not None:
            if self.plus:
                raise ValueError("fitness selects comma parents only: plus selection would "
                                 "rank old parents by a stale fitness")
            fitness = np.asarray(fitness, dtype=float)
            if fitness.shape != (p.lam,):
                raise ValueError(f"fitness must have shape (lam,) = ({p.lam},), "
                                 f"got {fitness.shape}")
        self._select(X, f, total, worst, fitness)

    def tell_start(self, f, violation=None):
        """Count the evaluation of the start (the initial mean `x0`), before the first :meth:`tell`.

        The start is then one more evaluation (``nfev``, and ``n_failed`` if
        it failed) and a candidate for the best point: a run whose offspring
        are all worse returns `x0`.

        Parameters
        ----------
        f : float
            Its cost; non-finite counts as failed.
        violation : float or array_like, shape (m,), optional
            Its constraint values (``g <= 0`` feasible), as for :meth:`tell`.
        """
        if self.generation or self._started:
            raise RuntimeError("tell_start() comes once, before the first tell()")
        self._started = True
        f = np.array([f], dtype=float).reshape(1)
        if violation is None:
            total, worst = np.zeros(1), np.zeros(1)
        else:
            total, worst = violations(np.reshape(np.asarray(violation, float), (1, -1)), 1)
            self.constrained = True
        self.n_failed += int(not (np.isfinite(f[0]) and np.isfinite(total[0])))
        self.nfev += 1
        f = np.where(np.isfinite(f), f, np.inf)
        cls, val = _rank_key(f, total)
        self._offer(self.mean, f[0], total[0], worst[0], cls[0], val[0])

    def _offer(self, x, f, total, worst, cls, val):
        """Make ``x`` the best point if it ranks strictly before it (feasibility first)."""
        bcls, bval = _rank_key(np.array([self.fbest]), np.array([self.vbest]))
        if (cls, val) < (int(bcls[0]), float(bval[0])):
            self.xbest, self.fbest = np.array(x, dtype=float), float(f)
            self.vbest, self.cvbest = float(total), float(worst)

    def _select(self, X, f, total, worst, fitness=None):
        """Feasibility-first selection (see the module docstring); with no
        violation (``total = 0``) it is the plain cost ranking."""
        p = self.params
        S, self._S = self._S, None
        failed = ~np.isfinite(f) | ~np.isfinite(total)
        f = np.where(np.isfinite(f), f, np.inf)
        self.n_failed += int(failed.sum())
        self.nfev += p.lam
        self.generation += 1
        cls, val = _rank_key(f, total)
        order = np.lexsort((val, cls))          # stable: ties keep ask order
        k = int(order[0])
        self.told_best, self.told_feasible = k, cls == 0
        self.n_feasible = int(np.sum(cls == 0))
        # generation best cost, for tol_fun: only a feasible one counts
        self.recent_best.append(f[k] if cls[k] == 0 else np.inf)
        self._offer(X[k], f[k], total[k], worst[k], cls[k], val[k])
        if self.plus:  # offspring first: ties go to the newer point
            X = np.vstack([X, self.parents])
            S = np.vstack([S, self.parent_sigma])
            f = np.concatenate([f, self.parent_f])
            total = np.concatenate([total, self.parent_v])
            cls, val = _rank_key(f, total)
            order = np.lexsort((val, cls))
        if fitness is not None:  # comma (checked by tell): select by the given fitness
            order = np.argsort(np.where(failed | ~np.isfinite(fitness), np.inf, fitness),
                               kind="stable")
        idx = order[:p.mu]
        self.parents, self.parent_sigma = X[idx], S[idx]
        self.parent_f, self.parent_v = f[idx], total[idx]
        self.mean = self.parents.mean(axis=0)
        self.sigma = np.exp(np.log(self.parent_sigma).mean(axis=0))

    @property
    def feasible(self):
        """True when the best point so far satisfies every constraint (always
        True for an unconstrained run)."""
        return not self.constrained or self.vbest == 0

    def stop(self):
        """Triggered termination criteria.

        Returns
        -------
        dict
            ``{criterion: threshold}`` for each criterion met, among
            ``max_generations``, ``max_evaluations``, ``tol_sigma``,
            ``tol_fun``, ``f_target``; empty while the run should go on.
        """
        res = {}
        if self.max_generations is not None and self.generation >= self.max_generations:
            res["max_generations"] = self.max_generations
        if (self.max_evaluations is not None
                and self.nfev + self.params.lam > self.max_evaluations):
            res["max_evaluations"] = self.max_evaluations
        if self.generation and self.sigma.max() < self.tol_sigma:
            res["tol_sigma"] = self.tol_sigma
        b = np.asarray(self.recent_best)
        if (len(b) == self.recent_best.maxlen and np.all(np.isfinite(b))
                and b.max() - b.min() < self.tol_fun):
            res["tol_fun"] = self.tol_fun
        if self.f_target is not None and self.fbest <= self.f_target and self.feasible:
            res["f_target"] = self.f_target
        return res

    @property
    def result(self):
        """The :class:`~design.optimize.result.OptimizeResult` of the run so far, in the unit box.

        ``x`` (= ``x_unit``) and ``fun``: the best point evaluated (the start
        too, once told by :meth:`tell_start`); ``nfev``, ``nit``,
        ``success``, ``status``, ``message``; ``n_failed``, ``stop`` (the
        triggered criteria), ``sigma`` (the recombined step sizes) and
        ``maxcv`` (largest single violation of `x`, 0 when feasible or
        unconstrained).
        """
        stop = self.stop()
        cv = (self.cvbest, self.vbest) if self.constrained else None
        success, message = _verdict(stop, self.fbest, cv)
        return OptimizeResult(x=self.xbest.copy(), fun=self.fbest, nfev=self.nfev,
                              nit=self.generation, success=success, status=status(success),
                              message=message, n_failed=self.n_failed,
                              x_unit=self.xbest.copy(), stop=stop, sigma=self.sigma.copy(),
                              maxcv=float(self.cvbest) if self.constrained else 0.0)


def _verdict(stop, fbest, cv=None):
    """(success, message) of a run stopped by the criteria in `stop`;
    `cv` = (max, total) violation of the best point of a constrained run."""
    success = bool(set(stop) & set(_SUCCESS)) and math.isfinite(fbest)
    message = ("stopped by " + ", ".join(stop)) if stop else "not stopped"
    if not math.isfinite(fbest):
        message += "; no candidate had a finite cost"
    if cv is not None and not cv[1] == 0:
        success = False
        if math.isfinite(cv[1]):
            message += (f"; infeasible: no candidate met every constraint, the best has "
                        f"total violation {cv[1]:.6g} (largest {cv[0]:.6g})")
    return success, message


_RESERVED = ("generation", "nfev", "failed", "best", "mean", "median",
             "best_so_far", "parent_best", "sigma_mean", "sigma_max", "feasible",
             "maxcv")


def variable_names(names, n, unique=False, prefix="x"):
    """Variable names: ``x0, x1, ...`` (`prefix`) by default, else `n` (unique) strings."""
    names = [f"{prefix}{i}" for i in range(n)] if names is None else [str(s) for s in names]
    if len(names) != n or (unique and len(set(names)) != n):
        raise ValueError(f"names must be {n} {'unique ' if unique else ''}strings, got {names}")
    return names


def check_constraints(constraints):
    """Refuse a ``constraints`` argument that is not None, a callable or ``"fun"``."""
    if not (constraints is None or callable(constraints) or constraints == "fun"):
        raise ValueError(f"constraints={constraints!r} must be None, a callable "
                         "constraints(X) -> G or 'fun' (fun returns (f, G))")


def evaluate(fun, constraints, X):
    """The costs and constraint values of a batch ``X``: ``(f, G)``.

    Parameters
    ----------
    fun : callable
        ``fun(X) -> f``, or ``-> (f, G)`` with ``constraints="fun"``.
    constraints : callable, "fun" or None
        See :func:`minimize_es`.
    X : ndarray
        Physical points.

    Returns
    -------
    f : array_like
        What `fun` returned (its costs).
    G : array_like or None
        The constraint values (None without constraints).
    """
    if constraints == "fun":
        out = fun(X)
        if not (isinstance(out, tuple) and len(out) == 2):
            raise ValueError("with constraints='fun', fun must return a pair (f, G)")
        return out
    return fun(X), None if constraints is None else constraints(X)


def minimize_es(fun, x0, bounds, *, sigma0=0.3, mu=None, lam=None, plus=False,
                max_generations=200, max_evaluations=None, tol_sigma=1e-8,
                tol_fun=1e-12, tol_fun_window=10, f_target=None, rng=None,
                seed=None, fixed=None, names=None, callback=None, verbose=False,
                constraints=None, constraint_handling="feasibility", constraint_names=None,
                log=None):
    r"""Minimise a batch objective over a box with a self-adaptive :math:`(\mu, \lambda)`-ES.

    Parameters
    ----------
    fun : callable
        ``fun(X) -> f``: `X` of shape ``(lam, n)`` in physical units (fixed
        variables included), `f` of ``lam`` costs. All offspring of a
        generation come in one call. Failed candidates should get nan or inf
        (they are counted and ranked last); an exception raised by `fun`
        propagates.
    x0 : array_like, shape (n,)
        Start, in physical units, within `bounds`.
    bounds : sequence of (low, high)
        Finite, ``low < high``, one pair per variable. The ES works in the
        unit box and maps ``x = low + u (high - low)``.
    sigma0 : float or array_like, shape (n,)
        Initial step sizes as fractions of ``high - low`` (entries of fixed
        variables are ignored).
    mu, lam : int, optional
        Parents and offspring; defaults of :class:`ESParameters`.
    plus : bool
        Plus instead of comma selection.
    max_generations, max_evaluations, tol_sigma, tol_fun, tol_fun_window, f_target
        Stopping criteria, see :class:`MuLambdaES` (`tol_sigma` is in the
        unit box).
    rng : numpy.random.Generator, optional
        Source of randomness. Give `rng` or `seed`, not both.
    seed : int, optional
        Seed of a fresh ``default_rng``; with neither, seed 1
        (:func:`run_generator`), reported as ``result.seed``.
    fixed : mapping of int to float, optional
        ``{index: value}`` of variables held fixed (not searched); `value`
        within its bounds, and it overrides ``x0[index]``.
    names : sequence of str, optional
        Variable names for the history columns; default ``x0, x1, ...``.
    callback : callable, optional
        ``callback(row)`` after each generation with the history row as a
        dict; returning True stops the run.
    verbose : bool
        Print one progress line per generation.
    constraints : callable or "fun", optional
        Inequality constraints ``g(x) <= 0``, handled by
        feasibility-first ranking (module docstring). A callable
        ``constraints(X) -> G`` gets the same physical batch as `fun` and
        returns ``(lam,)`` or ``(lam, m)`` values (positive = violated);
        ``"fun"`` means `fun` itself returns ``(f, G)`` (one evaluation for
        both, e.g. a simulation). None: unconstrained, bit for bit the run
        without this option.
    constraint_handling : {"feasibility", "augmented-lagrangian"}
        With constraints: select by feasibility-first ranking alone (the
        default here, which the front pipelines use), or on the augmented
        Lagrangian of :mod:`design.optimize.augmented_lagrangian` (what
        :func:`design.optimize.methods.minimize` uses; comma selection only; the
        mean is evaluated once more per generation, counted in ``nfev``);
        the best point is feasibility-first in both.
    constraint_names : sequence of str, optional
        Names of the constraints in the history columns; default ``g0, g1, ...``.
    log : array_like of bool, shape (n,), optional
        Variables on a log scale: the unit box maps ``x = low (high/low)^u``
        (:class:`design.problem.box.UnitBox`); None: none, bit for bit the run
        without this option.

    Returns
    -------
    OptimizeResult
        ``x``: the best design evaluated over the run, the start `x0`
        included (evaluated once before the first generation and counted in
        ``nfev``; with the augmented Lagrangian it is the first generation's
        mean), in physical units (full vector); ``fun`` its cost; ``nit``,
        ``nfev``, ``success``, ``status``, ``message``, ``n_failed``,
        ``x_unit`` (`x` of the free variables in the unit box), ``stop``,
        ``sigma``, ``maxcv`` (:attr:`MuLambdaES.result`), ``seed`` (the
        seed that reproduces the run; None when a Generator was passed in)
        and ``history``, a ``pandas.DataFrame`` with
        one row per generation: ``generation``, ``nfev`` (cumulative),
        ``failed`` (non-finite costs in the generation), ``best``, ``mean``,
        ``median`` (of the generation's finite costs; nan if none),
        ``best_so_far``, ``parent_best`` (best of the selected parents:
        non-increasing in plus mode only), ``sigma_mean``, ``sigma_max`` and
        ``sigma_<name>`` (recombined step sizes of the free variables, unit
        box), then the generation's best point in physical units, one column
        per variable. Constrained runs add ``feasible`` (feasible offspring
        in the generation) and ``maxcv`` (largest violation of the best point
        so far), the augmented Lagrangian ``multiplier[<constraint>]`` and
        ``penalty[<constraint>]`` (in the unit of the constraint values);
        ``best``, ``mean`` and ``median`` then cover the feasible
        offspring only, and the best point is the best-ranked offspring.
    """
    B = check_box(bounds)
    n = len(B)
    x0 = np.array(x0, dtype=float)
    if x0.shape != (n,):
        raise ValueError(f"x0 must have shape ({n},) like bounds, got {x0.shape}")
    for i in range(n):
        if not B[i, 0] <= x0[i] <= B[i, 1]:
            raise ValueError(f"x0[{i}] = {x0[i]} is outside bounds[{i}] = ({B[i, 0]}, {B[i, 1]})")
    box = UnitBox(B, x0, fixed, log)
    free = box.free
    names = variable_names(names, n, unique=True)
    clash = (set(names) | {f"sigma_{s}" for s in names}) & set(_RESERVED)
    if clash:
        raise ValueError(f"names clash with history columns: {sorted(clash)}")
    rng, seed = run_generator(rng, seed)
    s0 = box.free_sigma(sigma0)
    es = MuLambdaES(box.to_unit(box.x[None])[0], s0,
                    ESParameters(int(free.size), mu, lam), rng=rng, plus=plus,
                    max_generations=max_generations, max_evaluations=max_evaluations,
                    tol_sigma=tol_sigma, tol_fun=tol_fun,
                    tol_fun_window=tol_fun_window, f_target=f_target)
    check_constraints(constraints)
    al = None
    if constraints is not None:
        from design.optimize.augmented_lagrangian import AugmentedLagrangian, check_handling
        check_handling(constraint_handling, plus)
        al = constraint_handling == "augmented-lagrangian"
    sigma_names = [names[i] for i in free]

    def batch(Xe):
        f, G = evaluate(fun, constraints, Xe)
        f = np.asarray(f, dtype=float).reshape(-1)
        if f.shape != (len(Xe),):
            raise ValueError(f"fun must return {len(Xe)} costs (one per row), got shape {f.shape}")
        return f, G

    if not al:  # the start, evaluated once (the augmented Lagrangian evaluates it as the first mean)
        f0, G0 = batch(box.to_phys(es.mean[None]))
        es.tell_start(f0[0], None if G0 is None else np.asarray(G0, dtype=float))

    def generation(U):
        nonlocal al
        X = box.to_phys(U)
        Xe = np.vstack([X, box.to_phys(es.mean[None])]) if al else X
        f, G = batch(Xe)
        extra = None
        if al:
            G = np.asarray(G, dtype=float)
            G = G.reshape(len(Xe), -1) if G.ndim < 2 else G
            if al is True:
                al = AugmentedLagrangian(int(free.size), G.shape[1])
            al.tell(es, U, f, G)
            f = f[:-1]
        else:
            es.tell(U, f, G)  # G is None without constraints
        ok, k = es.told_feasible, es.told_best
        if constraints is not None:
            extra = dict(feasible=int(ok.sum()), maxcv=float(es.cvbest))
            if al:  # in the unit of G
                gnames = variable_names(constraint_names, len(al.gamma), prefix="g")
                for c, gam, om in zip(gnames, al.gamma, al.omega):
                    extra[f"multiplier[{c}]"], extra[f"penalty[{c}]"] = float(gam), float(om)
        return history_row(es, f, f[ok], X[k], names, sigma_names, extra, verbose)

    rows, stopped_by_callback = run_generations(es, generation, callback)
    res = outcome(es, stopped_by_callback)
    res.update(x=box.to_phys(res.x_unit[None])[0], seed=seed, history=pd.DataFrame(rows))
    return res
