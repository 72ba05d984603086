r"""Augmented-Lagrangian constraint handling for the evolution strategy.

Feasibility-first ranking (:mod:`design.optimize.es`) lets a comma ES's step size
collapse where the optimum lies on a constraint: near the boundary the
offspring with the smallest steps are the ones most often feasible, so
selection favours small steps and the ES stalls short of the optimum (cf.
Arnold 2011 for a linear constraint). An augmented Lagrangian instead turns the constrained
problem into a smooth unconstrained one whose minimiser is the constrained
optimum, and adapts its coefficients as the run goes (Atamna, Auger &
Hansen 2016; the multi-constraint form of Atamna, Auger & Hansen 2017).
For constraints :math:`g_j(x) \le 0`, multipliers :math:`\gamma_j \ge 0`
and penalty factors :math:`\omega_j > 0`, the offspring are ranked by

.. math::

    h(x) = f(x) + \sum_j \begin{cases}
        \gamma_j g_j + \tfrac{\omega_j}{2} g_j^2 & \gamma_j + \omega_j g_j \ge 0 \\
        -\gamma_j^2 / (2 \omega_j) & \text{otherwise}
    \end{cases}

(smooth in :math:`g_j`; a satisfied constraint far from its limit adds a
constant). After each generation the recombinant mean :math:`m` is evaluated
once more (one extra evaluation per generation) and, with :math:`m'` the
mean of the generation before,

.. math::

    \gamma_j &\leftarrow \max\big(0, \gamma_j + \omega_j g_j(m) / d_\gamma\big) \\
    \omega_j &\leftarrow \begin{cases}
        \omega_j \chi^{1/4} & \omega_j g_j(m)^2 < k_1 |h(m) - h(m')| / n
            \ \text{or}\ k_2 |g_j(m) - g_j(m')| < |g_j(m')| \\
        \omega_j \chi^{-1} & \text{otherwise}
    \end{cases}

with :math:`h` taken with the coefficients before the update and :math:`n`
the dimension. Settings: :math:`\chi = 2^{1/n}`, :math:`k_1 = 10`,
:math:`k_2 = 5`, :math:`d_\gamma = 1`, chosen by the measurements below
among the published variants: with :math:`k_1 = 3`, or with the damped
variant (:math:`d_\gamma = 5`, :math:`\chi = 2^{1/(5n)}`), the coefficients
adapt too slowly for a 50-generation run and the mean converges to the
infeasible side with every offspring infeasible. The penalty grows while it
is small against the change of :math:`h` or while the mean still approaches
the limit fast relative to its distance, and shrinks otherwise;
:math:`\gamma` converges to the KKT multiplier and the ES on :math:`h` keeps
its usual step-size adaptation.

The coefficients start from the first generation: :math:`\gamma` is the
least-squares multiplier of linear fits of :math:`f` and :math:`g` over the
offspring (:math:`\nabla f + \sum_j \gamma_j \nabla g_j \approx 0`,
clipped at 0), :math:`\omega_j = \mathrm{IQR}(f) / (n\,
\mathrm{IQR}(g_j)^2)`, a penalty of the order of the objective's spread (1
when a spread is zero or undefined).

The best point and the stopping criteria are not affected: the run returns
the best *feasible* candidate by objective (feasibility-first, as without
this treatment), or, if none was feasible, the one of smallest violation.

Measured on the twin-accumulator problem "min ACC (Wk) s.t. sws_rms <= 0.02 m,
dampers 100..5000 N s/m" (optimum where the constraint and three bounds meet),
default (4, 24)-ES, 50 generations: the gap to IPOPT's objective fell from
1.7e-3 .. 4.8e-3 (feasibility-first, seeds 1-3, stationary cost) to at most
2.3e-4 (seeds 1-6), and on the simulated cost of ``studies/optimize_random.py`` from
2.6e-3 to at most 2.2e-4 (seeds 1-3).

References
----------
A. Atamna, A. Auger, N. Hansen (2016). Augmented Lagrangian constraint
handling for CMA-ES -- case of a single linear constraint. PPSN XIV,
LNCS 9921: 181-191.

A. Atamna, A. Auger, N. Hansen (2017). Linearly convergent evolution
strategies via augmented Lagrangian constraint handling. FOGA '17: 149-161.

D. V. Arnold (2011). On the behaviour of the (1, lambda)-ES for a simple
constrained problem. FOGA '11: 15-24.
"""
from __future__ import annotations

import numpy as np

__all__ = ["AugmentedLagrangian", "HANDLINGS"]

HANDLINGS = ("augmented-lagrangian", "feasibility")
"""Constraint treatments of the ES: the augmented Lagrangian (this module), or
feasibility-first ranking alone (:mod:`design.optimize.es`)."""


def check_handling(handling, plus=False):
    """Refuse an unknown treatment, or the augmented Lagrangian with plus selection.

    Parameters
    ----------
    handling : str
        One of :data:`HANDLINGS`.
    plus : bool
        Plus selection.
    """
    if handling not in HANDLINGS:
        raise ValueError(f"constraint_handling={handling!r}: choose from {', '.join(HANDLINGS)}")
    if plus and handling == "augmented-lagrangian":
        raise ValueError("constraint_handling='augmented-lagrangian' needs comma selection (the "
                         "penalty changes every generation, so old parents' fitness would be "
                         "stale): use plus=False or constraint_handling='feasibility'")


def _iqr(v):
    v = v[np.isfinite(v)]
    if v.size < 2:
        return np.nan
    q1, q3 = np.percentile(v, [25, 75])
    return q3 - q1


class AugmentedLagrangian:
    r"""Multipliers and penalty factors of :math:`m` inequality constraints (module docstring).

    Parameters
    ----------
    n : int
        Dimension of the search space.
    m : int
        Number of constraints, ``m >= 1``.
    k1, k2, d_gamma : float
        Constants of the updates (module docstring).
    chi : float, optional
        Factor of the penalty change; default :math:`2^{1/n}`.

    Attributes
    ----------
    gamma, omega : ndarray, shape (m,) or None
        Multipliers and penalty factors (None before the first generation).
    """

    def __init__(self, n, m, k1=10.0, k2=5.0, d_gamma=1.0, chi=None):
        if not (isinstance(m, (int, np.integer)) and m >= 1):
            raise ValueError(f"m = {m!r}: give the number of constraints, an integer >= 1")
        if not (isinstance(n, (int, np.integer)) and n >= 1):
            raise ValueError(f"n = {n!r}: give the dimension, an integer >= 1")
        self.n, self.m = int(n), int(m)
        self.k1, self.k2, self.d_gamma = float(k1), float(k2), float(d_gamma)
        self.chi = 2.0 ** (1.0 / self.n) if chi is None else float(chi)
        self.gamma = self.omega = None
        self._previous = None  # (f, g) of the previous mean

    def _check(self, G, k):
        G = np.asarray(G, dtype=float)
        if G.ndim == 1 and self.m == 1:
            G = G[:, None]
        if G.shape != (k, self.m):
            raise ValueError(f"constraint values must have shape ({k}, {self.m}), got "
                             f"{np.shape(G)}")
        return G

    def penalty(self, G):
        """The penalty term of :math:`h` per row of constraint values ``G``, shape ``(k, m)``."""
        G = np.asarray(G, dtype=float)
        gam, om = self.gamma, self.omega
        with np.errstate(invalid="ignore", over="ignore"):
            active = gam + om * G >= 0
            P = np.where(active, gam * G + 0.5 * om * G ** 2, -gam ** 2 / (2 * om))
        return P.sum(axis=1)

    def fitness(self, f, G):
        """:math:`h` of candidates (``inf`` where a cost or a constraint value is not finite).

        Parameters
        ----------
        f : array_like, shape (k,)
            Costs.
        G : array_like, shape (k, m)
            Constraint values, ``<= 0`` feasible.
        """
        f = np.asarray(f, dtype=float)
        G = self._check(G, f.size)
        h = f + self.penalty(G)
        ok = np.isfinite(f) & np.all(np.isfinite(G), axis=1) & np.isfinite(h)
        return np.where(ok, h, np.inf)

    def start(self, f, G, U=None):
        """Initial coefficients from one generation (module docstring).

        Parameters
        ----------
        f : array_like, shape (k,)
            Costs.
        G : array_like, shape (k, m)
            Constraint values.
        U : array_like, shape (k, n), optional
            The points, for the least-squares multiplier (0 without them).
        """
        f = np.asarray(f, dtype=float)
        G = self._check(G, f.size)
        ok = np.isfinite(f) & np.all(np.isfinite(G), axis=1)
        df = _iqr(f[ok])
        om = np.array([df / (self.n * _iqr(G[ok, j]) ** 2) if ok.sum() > 1 else np.nan
                       for j in range(self.m)])
        self.gamma = np.zeros(self.m)
        if U is not None and ok.sum() > self.n + 1:
            A = np.column_stack([np.ones(ok.sum()), np.asarray(U, float)[ok]])
            coef = np.linalg.lstsq(A, np.column_stack([f[ok], G[ok]]), rcond=None)[0][1:]
            b, D = coef[:, 0], coef[:, 1:]          # grad f, grad g_j (columns)
            gam = np.linalg.lstsq(D, -b, rcond=None)[0]
            self.gamma = np.where(np.isfinite(gam), np.maximum(gam, 0.0), 0.0)
        self.omega = np.where(np.isfinite(om) & (om > 0), om, 1.0)

    def update(self, f_mean, g_mean):
        """Update the coefficients from the objective and constraint values at the new mean.

        A non-finite evaluation of the mean leaves them unchanged (and is not
        remembered as the previous mean).

        Parameters
        ----------
        f_mean : float
        g_mean : array_like, shape (m,)
        """
        g = np.asarray(g_mean, dtype=float).reshape(self.m)
        f = float(f_mean)
        if not (np.isfinite(f) and np.all(np.isfinite(g))):
            return
        gam, om = self.gamma, self.omega
        if self._previous is not None:
            f0, g0 = self._previous
            dh = abs(float(self.fitness([f], g[None])[0] - self.fitness([f0], g0[None])[0]))
            grow = (om * g ** 2 < self.k1 * dh / self.n) | (self.k2 * np.abs(g - g0) < np.abs(g0))
            om = np.where(grow, om * self.chi ** 0.25, om / self.chi)
        self.gamma = np.maximum(0.0, gam + self.omega * g / self.d_gamma)
        self.omega = np.clip(om, 1e-300, 1e300)
        self._previous = (f, g)

    def tell(self, es, U, f, G):
        """One generation of an ES on :math:`h`.

        Parameters
        ----------
        es : design.optimize.es.MuLambdaES
            With a pending ``ask`` that gave ``U``.
        U : ndarray, shape (lam, n)
            The offspring, unit box.
        f : ndarray, shape (lam + 1,)
            Their costs, then the cost of the recombinant mean they were
            sampled around (``es.mean`` before this tell).
        G : ndarray, shape (lam + 1, m)
            Their constraint values ``g`` (``<= 0`` feasible), likewise.
        """
        f = np.asarray(f, dtype=float)
        G = self._check(G, f.size)
        if self.gamma is None:
            self.start(f[:-1], G[:-1], U)
        self.update(f[-1], G[-1])
        if es.generation == 0:  # the first mean is the start: a candidate for the best
            es.tell_start(f[-1], G[-1])
        else:
            es.nfev += 1  # the mean
        es.tell(U, f[:-1], G[:-1], fitness=self.fitness(f[:-1], G[:-1]))
        return self
