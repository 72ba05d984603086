r"""Gradient cross-check: IPOPT on the multiple-shooting NLP and on the stationary cost.

Time domain (a :class:`~design.problem.problem.TimeDomainProblem`): for each road realisation :math:`r`
the node states :math:`X^r_k` of the :math:`N` shooting intervals are
decision variables next to the (bounded) design variables :math:`p`:

.. math::

    \min_{p, X} \; \frac{1}{R}\sum_r J\big(q^r(X^r, p)\big)
    \quad \text{s.t.} \quad X^r_{k+1} = F(X^r_k, U^r_k, p),\;
    X^r_0 = 0,\; p_{lo} \le p \le p_{hi}

with :math:`q^r` the quadratures accumulated over the intervals
(:mod:`design.evaluate.shooting`) and :math:`J` the normalised cost on the same road
realisations as the evolution strategy. The design variables are scaled to the
unit box; derivatives are exact (CasADi AD); IPOPT's Hessian is exact by
default or L-BFGS (``hessian="limited-memory"``).

Stationary (a :class:`~design.problem.problem.StationaryProblem`): IPOPT on :math:`J(p)` from the
Lyapunov evaluator, exact and differentiable, with the bounds and the
declared constraints.

Both are :func:`solve`: the cost is the problem's declared objective taken
from its symbolic criteria (:meth:`design.problem.problem.Problem.symbolic`), so a
problem that minimises another criterion needs no new code path here.

Constraints. Each declared constraint ``criterion <= limit`` (or ``>=``) is
one inequality of the NLP, written :math:`g_j = \pm(c_j - l_j)/s_j \le 0`
with :math:`s_j = |l_j|` (or the criterion's value at the start when the
limit is 0); the design quantities of :mod:`design.evaluate.design_criteria` that are
differentiable are criteria here too (the damped modes are refused: they
come from eigenvalues). An objective other than the weighted cost (which is
about 1 already) is divided by its value at the start. With a
limited-memory Hessian, a constrained shooting NLP gets its constraint
Jacobian in two parts (gaps forward, constraint rows reverse;
:mod:`design.optimize.split_jacobian`), several times cheaper than CasADi's one
colouring of the dense constraint rows.

Sensitivities. At the optimum IPOPT's multipliers are the derivatives of the
optimal objective with respect to the constraint limits and the bounds, so
the result's ``sensitivities`` reports, in physical units, how much the
objective falls per unit *relaxation* of each constraint and of each active
bound: :math:`\lambda_j f_s / s_j` (objective unit per criterion unit) for a
constraint and :math:`|\lambda_{x,i}| f_s / (u_i - l_i)` (objective unit per
unit of the variable) for a bound, where :math:`f_s` is the objective scale
and :math:`u_i - l_i` undoes the unit-box scaling of the design variables
(:math:`x_i \ln(u_i/l_i)` for a variable on a log scale, whose unit box maps
:math:`x = l (u/l)^s`, :attr:`design.problem.problem.Problem.log`).
All are :math:`\ge 0`; 0 for an inactive constraint.

Progress. While the module logger is enabled for INFO, a run longer than
:data:`PROGRESS_EVERY` seconds logs its iteration and objective that often
(:class:`IterationLog`, IPOPT's iteration callback; the result is bit for bit
that of a run without it). The library adds no handler: the studies show the
records on stderr (``design.study.entry.run_main``, silenced by ``--quiet``),
elsewhere ``logging.basicConfig(level=logging.INFO)`` does.
"""

from dataclasses import dataclass
import logging
import math
import time

import casadi as ca
import numpy as np

from design.optimize.result import OptimizeResult, status
from design.optimize.split_jacobian import split_jacobian_nlp

__all__ = ["solve", "positive_scale", "scaled_parameters", "symbolic_criteria", "nlp_parts",
           "NLPParts", "ipopt_options", "ipopt_solver", "IterationLog", "PROGRESS_EVERY"]

logger = logging.getLogger(__name__)

PROGRESS_EVERY = 2.0
"""Seconds between two progress records of one IPOPT run."""


def scaled_parameters(problem):
    """Unit-box design symbols ``s`` and the full parameter vector ``p(s)``.

    ``problem.symbolic(p, x0).criteria`` are then the criteria as CasADi
    expressions of ``s`` (and of the extra variables ``w``), what an NLP with
    constraints on criteria is built from.

    Parameters
    ----------
    problem : design.problem.problem.Problem

    Returns
    -------
    s : casadi.MX
        ``(n_var,)`` design variables in the unit box.
    p : casadi.MX
        Full parameter vector, ``lo + (hi - lo) s`` at the design entries
        (``lo (hi/lo)^s`` for a variable on a log scale, :attr:`Problem.log`).
    """
    lo, hi = problem.bounds[:, 0], problem.bounds[:, 1]
    log = getattr(problem, "log", np.zeros(len(lo), bool))
    s = ca.MX.sym("s", len(problem.variables))
    p = ca.MX(ca.DM(problem.p0))
    for j, i in enumerate(problem.index):
        p[i] = (lo[j] * ca.exp(math.log(hi[j] / lo[j]) * s[j]) if log[j]
                else lo[j] + (hi[j] - lo[j]) * s[j])
    return s, p


HESSIANS = ("limited-memory", "exact")
"""IPOPT Hessians of :func:`minimize`: quasi-Newton (L-BFGS) or exact."""

def check_ipopt_options(hessian, max_iter, tol):
    """Refuse IPOPT options IPOPT itself would only reject once built.

    Parameters
    ----------
    hessian : str
        ``"limited-memory"`` or ``"exact"``.
    max_iter : int
        Iterations, an integer >= 0.
    tol : float
        Convergence tolerance, finite and > 0.

    Raises
    ------
    ValueError
        Naming the option, the value and what is allowed.
    """
    if hessian not in HESSIANS:
        raise ValueError(f"hessian = {hessian!r}: choose from {', '.join(HESSIANS)}")
    if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) \
            or max_iter < 0:
        raise ValueError(f"max_iter = {max_iter!r} must be an integer >= 0")
    if isinstance(tol, bool) or not isinstance(tol, (int, float, np.integer, np.floating)) \
            or not (math.isfinite(tol) and tol > 0):
        raise ValueError(f"tol = {tol!r} must be a finite number > 0")


def ipopt_options(max_iter=200, tol=1e-10, verbose=False, hessian=None, warm_start=False):
    """The IPOPT options of every solve of the project.

    Parameters
    ----------
    max_iter : int
    tol : float
        IPOPT's ``tol``.
    verbose : bool
        IPOPT's own output (print level 5), else none.
    hessian : {"exact", "limited-memory"}, optional
        IPOPT's ``hessian_approximation`` (None: IPOPT's default, exact).
    warm_start : bool
        Start from the given primal and dual point (``warm_start_init_point``,
        small bound pushes and initial barrier parameter): a sequence of
        neighbouring solves, such as an epsilon-constraint front.

    Returns
    -------
    dict
        Options of ``casadi.nlpsol(..., "ipopt", ...)``.
    """
    # a NaN at a trial point (a design without a stationary covariance) is IPOPT's to
    # handle (it shortens the step): no CasADi warning per evaluation unless verbose
    opts = {"ipopt.print_level": 5 if verbose else 0, "print_time": False,
            "ipopt.sb": "yes", "ipopt.max_iter": max_iter, "ipopt.tol": tol,
            "show_eval_warnings": bool(verbose)}
    if hessian is not None:
        opts["ipopt.hessian_approximation"] = hessian
    if warm_start:
        opts.update({"ipopt.warm_start_init_point": "yes",
                     "ipopt.warm_start_bound_push": 1e-9,
                     "ipopt.warm_start_mult_bound_push": 1e-9,
                     "ipopt.mu_init": 1e-5})
    return opts


def ipopt_solver(name, nlp, callback=None, **options):
    """The IPOPT solver of the CasADi problem ``nlp``: the one place the project builds one.

    Parameters
    ----------
    name : str
    nlp : dict
        ``{"x": ..., "f": ..., "g": ..., "p": ...}`` of ``casadi.nlpsol``, or
        the oracle of :func:`design.optimize.split_jacobian.split_jacobian_nlp`.
    callback : casadi.Callback, optional
        IPOPT's iteration callback (:class:`IterationLog`).
    **options
        Of :func:`ipopt_options`.

    Returns
    -------
    casadi.Function
    """
    opts = ipopt_options(**options)
    if callback is not None:
        opts["iteration_callback"] = callback
    return ca.nlpsol(name, "ipopt", nlp, opts)


class IterationLog(ca.Callback):
    """IPOPT's iteration callback: an INFO record of the module logger at most
    once per ``every`` seconds, never stopping the run.

    Parameters
    ----------
    what : str
        The NLP, named in the records (``shooting``, ``stationary``).
    nx, ng : int
        Decision variables and constraint rows of the NLP.
    fscale : float
        Scale of the NLP's objective: the records show ``f * fscale``.
    every : float, optional
        Seconds between two records (default :data:`PROGRESS_EVERY`).
    clock : callable
        Seconds, monotonic (injected by the tests).
    """

    def __init__(self, what, nx, ng, fscale=1.0, every=None, clock=time.perf_counter):
        ca.Callback.__init__(self)
        self.what, self.nx, self.ng, self.fscale = what, nx, ng, fscale
        self.every = PROGRESS_EVERY if every is None else every
        self.clock, self.iteration = clock, -1
        self.t0 = self.last = clock()
        self.construct(f"{what}_progress", {})

    def get_n_in(self):
        """Inputs: the outputs of ``casadi.nlpsol`` (``x, f, g, lam_x, lam_g, lam_p``)."""
        return ca.nlpsol_n_out()

    def get_n_out(self):
        """One output: 0 to go on."""
        return 1

    def get_name_in(self, i):
        """The name of input ``i``, as ``casadi.nlpsol`` names its output ``i``."""
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        """The name of the one output."""
        return "ret"

    def get_sparsity_in(self, i):
        """The shape of input ``i``: the iterate, its objective, constraints and multipliers."""
        name = ca.nlpsol_out(i)
        if name == "f":
            return ca.Sparsity.scalar()
        if name in ("x", "lam_x"):
            return ca.Sparsity.dense(self.nx)
        if name in ("g", "lam_g"):
            return ca.Sparsity.dense(self.ng)
        return ca.Sparsity(0, 0)

    def eval(self, arg):
        """Called by IPOPT at each iterate: :meth:`tick`, then 0 (go on)."""
        self.tick(float(arg[1]))
        return [0]   # 0: go on

    def tick(self, f):
        """Count one iterate of objective ``f``; log it if ``every`` seconds passed
        since the last record (or the start).

        Parameters
        ----------
        f : float
            The NLP's (scaled) objective at the iterate.

        Returns
        -------
        bool
            Whether a record was logged.
        """
        self.iteration += 1
        now = self.clock()
        if now - self.last < self.every:
            return False
        self.last = now
        logger.info("  IPOPT (%s NLP): iteration %d, objective %.6g, %.1f s", self.what,
                    self.iteration, f * self.fscale, now - self.t0)
        return True


def _finish(problem, solver, sol, x_of, t0, max_gap=0.0, fscale=1.0, cscale=(), ng0=0,
            build_seconds=0.0):
    stats = solver.stats()
    # IPOPT relaxes bounds by ~1e-8: report the design on the box
    x = np.clip(np.asarray(x_of(sol["x"])).ravel(), problem.bounds[:, 0], problem.bounds[:, 1])
    ns = len(problem.variables)
    lam_g = np.asarray(sol["lam_g"]).ravel()[ng0:ng0 + len(cscale)]
    lam_x = np.asarray(sol["lam_x"]).ravel()[:ns]
    # d x / d s at x: the unit box's scale (x ln(hi/lo) on a log scale)
    log = getattr(problem, "log", np.zeros(len(x), bool))
    span = np.ptp(problem.bounds, axis=1)
    span[log] = x[log] * np.log(problem.bounds[log, 1] / problem.bounds[log, 0])
    mult, sens = {}, {}
    for c, lg, sc in zip(problem.constraints, lam_g, cscale):
        mult[c.label] = float(lg) * fscale / sc
        sens[c.label] = max(float(lg), 0.0) * fscale / sc
    active = problem.active_bounds(x)
    for v, side in active.items():
        j = problem.variables.index(v)
        lo, hi = problem.bounds[j]
        label = f"{v} >= {lo:g}" if side == "lower" else f"{v} <= {hi:g}"
        mult[label] = float(lam_x[j]) * fscale / span[j]
        sens[label] = abs(float(lam_x[j])) * fscale / span[j]
    success = bool(stats.get("success", False))
    return OptimizeResult(x=x, fun=float(sol["f"]) * fscale, nit=int(stats.get("iter_count", -1)),
                          nfev=int(stats.get("n_call_nlp_f", -1)), success=success,
                          status=status(success), message=str(stats.get("return_status", "")),
                          seconds=time.perf_counter() - t0,
                          active_bounds=active, max_gap=max_gap,
                          sensitivities=sens, multipliers=mult, stats=dict(stats),
                          build_seconds=build_seconds)


def symbolic_criteria(problem, p, x0):
    """The problem's symbolic criteria with its differentiable design quantities.

    Parameters
    ----------
    problem : design.problem.problem.Problem
    p : casadi.MX
        Full parameter vector.
    x0 : ndarray
        Start design (physical units).

    Returns
    -------
    design.problem.problem.Symbolic
        ``criteria`` extended by :meth:`design.evaluate.design_criteria.QuantityCriteria.symbolic`.
    """
    sym = problem.symbolic(p, x0)
    if getattr(problem, "quantities", None) is not None:
        extra = problem.quantities.symbolic(p, sym.criteria.get("dtl_rms"))
        sym.criteria.update({k: v for k, v in extra.items() if k not in sym.criteria})
    return sym


def _pick(problem, sym, name, role):
    from design.evaluate.design_criteria import NOT_DIFFERENTIABLE
    if name in sym.criteria:
        return sym.criteria[name]
    if name in NOT_DIFFERENTIABLE:
        raise ValueError(f"the {role} {name!r} comes from the eigenvalues of the linearisation "
                         "and is not differentiable for IPOPT: use method='es', or the smooth "
                         f"{name.split('_')[0]}_frequency_undamped")
    raise ValueError(f"the {role} {name!r} has no symbolic form for IPOPT in "
                     f"{type(problem).__name__} (symbolic criteria: "
                     f"{', '.join(sym.criteria)}): use method='es'")


def positive_scale(value):
    """``|value|``, or 1 where it is 0 or not finite: a scale to divide by."""
    value = abs(float(value))
    return value if np.isfinite(value) and value > 0 else 1.0


@dataclass
class NLPParts:
    """What every IPOPT NLP of a problem is built from (:func:`nlp_parts`).

    Attributes
    ----------
    sym : design.problem.problem.Symbolic
        The symbolic criteria (:func:`symbolic_criteria`): extra variables
        ``w``, their bounds and start, shooting gaps ``g``.
    f : list of casadi.MX
        The requested objectives, unscaled.
    G : list of casadi.MX
        The declared constraints as rows ``g_j <= 0``, scaled (module docstring).
    cscale : list of float
        Their scales :math:`s_j`.
    start : pandas.Series or None
        The criteria at the start (evaluated when a scale needs them).
    z : casadi.MX
        Decision variables: the unit-box design ``s``, then ``w``.
    lbz, ubz, z0 : ndarray
        Their bounds and start.
    """

    sym: object
    f: list
    G: list
    cscale: list
    start: object
    z: object
    lbz: np.ndarray
    ubz: np.ndarray
    z0: np.ndarray

    @property
    def gaps(self):
        """The shooting gaps as one column (0 x 1 without)."""
        return ca.vertcat(*self.sym.g) if self.sym.g else ca.MX(0, 1)

    @property
    def constraints(self):
        """``(g, lbg, ubg)``: the gaps (``= 0``), then the rows of :attr:`G` (``<= 0``)."""
        gaps = self.gaps
        ng0 = gaps.numel()
        return (ca.vertcat(gaps, *self.G),
                np.concatenate([np.zeros(ng0), np.full(len(self.G), -np.inf)]),
                np.zeros(ng0 + len(self.G)))


def nlp_parts(problem, x0, objectives, evaluate_start=False):
    """The variables, objectives and scaled constraints of an NLP on ``problem``.

    Parameters
    ----------
    problem : design.problem.problem.Problem
    x0 : array_like or None
        Start (physical units), within the bounds; ``problem.x0`` by default.
    objectives : sequence of str
        Criteria wanted as objectives (refused without a symbolic form).
    evaluate_start : bool
        Evaluate the criteria at the start even without constraints (for an
        objective scale).

    Returns
    -------
    NLPParts
    """
    x0 = problem.check_start(problem.x0 if x0 is None else x0)
    s, p = scaled_parameters(problem)
    sym = symbolic_criteria(problem, p, x0)
    f = [_pick(problem, sym, o, "objective") for o in objectives]
    C = [_pick(problem, sym, c.criterion, "constraint criterion") for c in problem.constraints]
    start = None
    if evaluate_start or problem.constraints:
        start = problem.evaluate(np.asarray(x0, float)[None, :]).iloc[0]
    cscale, G = [], []
    for c, e in zip(problem.constraints, C):
        sc = positive_scale(c.limit if c.limit != 0 else start[c.criterion])
        cscale.append(sc)
        G.append((e - c.limit) / sc if c.sense == "<=" else (c.limit - e) / sc)
    ns = len(problem.variables)
    return NLPParts(sym=sym, f=f, G=G, cscale=cscale, start=start, z=ca.vertcat(s, *sym.w),
                    lbz=np.concatenate([np.zeros(ns)] + sym.lbw),
                    ubz=np.concatenate([np.ones(ns)] + sym.ubw),
                    z0=np.concatenate([problem.to_unit(x0)] + sym.w0))


def solve(problem, x0=None, hessian="exact", max_iter=200, tol=1e-10, verbose=False):
    """IPOPT on the declared objective of ``problem``, design variables in the unit box.

    Parameters
    ----------
    problem : design.problem.problem.Problem
        Any problem with :meth:`~design.problem.problem.Problem.symbolic` criteria
        (time-domain: the shooting NLP with its evaluator's ``N`` intervals;
        stationary: the Lyapunov cost; mean: both stacked).
    x0 : array_like, optional
        Initial design (physical units), within the bounds (refused
        otherwise); ``problem.x0`` by default.
    hessian : {"exact", "limited-memory"}
    max_iter : int
    tol : float
        IPOPT's ``tol``.
    verbose : bool
        Print IPOPT's iterations.

    Returns
    -------
    design.optimize.result.OptimizeResult
        ``x``, ``fun``, ``nit``, ``nfev``, ``success``, ``status``,
        ``message`` (IPOPT's return status), ``seconds``, ``active_bounds``,
        ``max_gap`` (largest shooting gap), ``sensitivities`` (each
        constraint label, ``"sws_rms <= 0.02"``, and each active bound,
        ``"c1 >= 900"``, to the fall of the objective per unit relaxation,
        in physical units, module docstring), ``multipliers`` (the same with
        IPOPT's sign), ``stats`` (IPOPT's statistics, ``solver.stats()``)
        and ``build_seconds`` (the time of building the solver, part of
        ``seconds``).
    """
    check_ipopt_options(hessian, max_iter, tol)  # before anything is built
    t0 = time.perf_counter()
    nlp = nlp_parts(problem, x0, [problem.objective], problem.objective != "cost")
    sym, G = nlp.sym, nlp.G
    fscale = 1.0 if problem.objective == "cost" else positive_scale(nlp.start["objective"])
    ns = len(problem.variables)
    gaps = nlp.gaps
    ng0 = gaps.numel()
    g, lbg, ubg = nlp.constraints
    t_build = time.perf_counter()
    if G and ng0 and hessian == "limited-memory":  # constrained shooting: split Jacobian
        oracle = split_jacobian_nlp(nlp.z, nlp.f[0] / fscale, gaps, ca.vertcat(*G))
    else:
        oracle = {"x": nlp.z, "f": nlp.f[0] / fscale, "g": g}
    what = "shooting" if sym.w else "stationary"
    log = (IterationLog(what, nlp.z.numel(), g.numel(), fscale)  # someone listens
           if logger.isEnabledFor(logging.INFO) else None)
    solver = ipopt_solver(what, oracle, log, max_iter=max_iter, tol=tol, verbose=verbose,
                          hessian=hessian)
    t_build = time.perf_counter() - t_build
    sol = solver(x0=nlp.z0, lbx=nlp.lbz, ubx=nlp.ubz, lbg=lbg, ubg=ubg)
    x_of = lambda v: problem.from_unit(np.asarray(v[:ns]).ravel())
    max_gap = float(np.max(np.abs(np.asarray(sol["g"])[:ng0]))) if ng0 else 0.0
    return _finish(problem, solver, sol, x_of, t0, max_gap, fscale, nlp.cscale, ng0, t_build)
