r"""The clairvoyant bound of semi-active damping: the best coefficient trajectory.

For one known road realisation and horizon, the best any semi-active damper
could do knowing the road in advance: the commanded coefficient as a free
control trajectory :math:`c_{cmd}(t) \in [c_{min}, c_{max}]`, through the
valve's lag, on the strut of :func:`models.semi_active.semi_active` with
``law=None`` (the command an input). The optimal-control problem

.. math::

    \min_{u, X}\; J\big(q(X, u)\big) \quad\text{s.t.}\quad
    X_{k+1} = F(X_k, U_k, u_k, p),\; X_0 = x_0,\;
    c_{min} \le u_j \le c_{max}

is transcribed by multiple shooting (:mod:`design.evaluate.shooting`): ``N``
intervals of the road grid, the node states :math:`X_k` free, the command
held over ``hold`` samples (``hold = 1``: a value per sample), the cost
:math:`J` the problem's normalised cost over the measured window (the reference
car's criteria on the same road). ``N = 1`` is single shooting: no node states,
the gradient of :math:`J` in every control from one reverse sweep; with
``N > 1`` each iteration needs the Jacobian of the gaps, :math:`n_x` + the
controls of an interval forward sweeps (the scaling is measured by
``studies/semi_active.py``, ``semi_active_clairvoyant.csv``). IPOPT
(limited-memory Hessian) solves it from a start trajectory (a causal law's
command); the bound is the feasible iterate of lowest cost IPOPT visited (it
is not monotone), no worse than the start, a local optimum at convergence: an
upper estimate of the true bound. Every causal law's cost on the road must lie
above it (the study checks it), up to the cost of holding a law's command over
each sample (the law's command varies within a sample, the bound's controls do
not: :attr:`ClairvoyantBound.start_cost` against the law's own cost measures it). Knowing the road, it may lie below the active
LQ limit, which knows only the present.

The start state is the stationary start of the semi-active car (the passive
car at mid range, :class:`design.evaluate.start.CompanionStart`) on the
road's seed; :func:`law_start` puts the same car state into a law's model, so
a law and the bound start alike. :meth:`ClairvoyantBound.resimulate` runs the
optimal command through the evaluator again (its compiled fast path).
"""

from dataclasses import dataclass, field
import time

import casadi as ca
import numpy as np

from design.evaluate.criteria import criteria_from_accumulators
from design.evaluate.shooting import MultipleShooting
from design.evaluate.start import StationaryStart, start_normals
from design.optimize.nlp import IterationLog, check_ipopt_options, ipopt_solver
from design.problem.cost import weighted_cost
from models.road import increments

__all__ = ["ClairvoyantBound", "clairvoyant_bound", "clairvoyant_model", "clairvoyant_start",
           "law_start", "resimulate"]


@dataclass
class ClairvoyantBound:
    """The clairvoyant bound on one road: its command, cost and the NLP's statistics.

    Attributes
    ----------
    cost : float
        The NLP's objective at its best feasible iterate (the normalised cost :math:`J`).
    command : numpy.ndarray, shape (n,)
        The optimal commanded coefficient per road sample, N s/m.
    criteria : dict
        The criteria of the re-simulated command (:meth:`resimulate`), ``cost``
        included.
    x0 : numpy.ndarray
        The start state of the clairvoyant model (with the Wk states).
    start_cost : float
        :math:`J` of the start trajectory.
    N, hold, iterations : int
    seconds, build_seconds : float
    status : str
        IPOPT's return status.
    success : bool
    info : dict
        Samples, ``dt``, controls, variables, gaps, and ``first_iterate_cost``
        (IPOPT's iteration 0: the start, ``start_cost``).
    """

    cost: float
    command: np.ndarray
    criteria: dict
    x0: np.ndarray
    start_cost: float
    N: int
    hold: int
    iterations: int
    seconds: float
    build_seconds: float
    status: str
    success: bool
    info: dict = field(default_factory=dict)


def law_start(law_model, x0, p_law):
    """A law model's state holding the clairvoyant model's car state ``x0``.

    The car (``xs, vs, xu, vu`` and a network strut's states, those before
    ``dc_kN``), the coefficient (``dc_kN`` relative to the law's own reference, the
    output ``c`` at ``dc_kN = 0``), ``vs_est = vs``, the law's states at 0 and the Wk
    states as they are.

    Parameters
    ----------
    law_model : models.Model
        The semi-active model of a law, with the Wk filter (the evaluator's).
    x0 : array_like
        The clairvoyant model's state (``xs, vs, xu, vu, dc_kN``, Wk), ``dc_kN``
        relative to the mid range.
    p_law : array_like
        The law's parameters.
    """
    x0 = np.asarray(x0, float)
    P = dict(zip(law_model.parameters, np.asarray(p_law, float)))
    n = law_model.states.index("dc_kN")
    c = 0.5 * (P["c_min"] + P["c_max"]) + 1e3 * x0[n]
    if "c1" in law_model.companion.model.parameters:  # the damper of the plain strut
        ref = np.array(law_model.companion.parameters(p_law).full()).ravel()[3]  # its c_ref
    else:
        y = law_model.f(np.zeros(law_model.nx), np.zeros(len(law_model.inputs)), p_law)[1]
        ref = float(y[law_model.outputs.index("c")])
    out = np.zeros(law_model.nx)
    out[:n] = x0[:n]
    out[n] = (c - ref) / 1e3
    if "vs_est" in law_model.states:
        out[law_model.states.index("vs_est")] = x0[1]
    nw = sum(s.startswith("wk") and s[2:].isdigit() for s in law_model.states)
    if nw:
        out[-nw:] = x0[-nw:]
    return out


class _BestIterate(IterationLog):
    """IPOPT's iteration callback (the progress records of :class:`IterationLog`) that
    also keeps the feasible iterate of lowest objective (gaps within ``tol``; single
    shooting: every iterate, a feasible control)."""

    def __init__(self, nx, ng, tol=1e-9):
        IterationLog.__init__(self, "clairvoyant", nx, ng)
        self.tol, self.f, self.x, self.first = tol, np.inf, None, None

    def eval(self, arg):
        """Keep the iterate if it is feasible and the best so far; then log (:class:`IterationLog`)."""
        f = float(arg[1])
        g = np.asarray(arg[2]).ravel()
        if self.first is None:
            self.first = f
        if f < self.f and (g.size == 0 or np.abs(g).max() <= self.tol):
            self.f, self.x = f, np.asarray(arg[0]).ravel().copy()
        return IterationLog.eval(self, arg)


def clairvoyant_model(problem):
    """The strut of ``problem``'s car with the command as an input (``law=None``).

    Parameters
    ----------
    problem : design.problem.problem.TimeDomainProblem
        A semi-active problem: its car and damper at the problem's values (a network
        strut's too, :func:`models.semi_active.semi_active_network`).
    """
    from models.semi_active import semi_active, semi_active_network
    P = dict(zip(problem.model.parameters, problem.p0))
    if getattr(problem, "network", None) is None:
        return semi_active(None, ms=P["ms"], mu=P["mu"], kt=P["kt"], k1=P["k1"],
                           c_min=P["c_min"], c_max=P["c_max"], bandwidth=P["bandwidth"])
    from design.problem.network_box import static_spring
    from models.network import parse
    net = parse(problem.network)
    make = lambda **values: semi_active_network(net, problem.damper, None, problem.vehicle,
                                                static=static_spring(net), **values)
    return make(**{n: P[n] for n in make().parameters})


def clairvoyant_start(problem):
    """The clairvoyant model's start state on ``problem``'s road (with the Wk states).

    Parameters
    ----------
    problem : design.problem.problem.TimeDomainProblem
        A one-seed semi-active problem.
    """
    model = clairvoyant_model(problem)
    ev = MultipleShooting(model, 1, problem.evaluator.dt)
    return StationaryStart(ev.model, problem.scenario.road_model()).sample(
        model.p(), start_normals(problem.scenario.seeds[0], 1 + ev.model.nx))


def clairvoyant_bound(problem, N=1, hold=1, start_command=None, max_iter=300, tol=1e-8,
                      verbose=False):
    """The clairvoyant bound on the road of a one-seed semi-active problem.

    Parameters
    ----------
    problem : design.problem.problem.TimeDomainProblem
        A semi-active problem (:func:`design.optimize.semi_active.semi_active_problem`)
        on one road: its vehicle, damper (``c_min``, ``c_max``, ``bandwidth``,
        ``k1`` at the problem's values), scenario, window, reference and weights.
    N : int
        Shooting intervals (1: single shooting); divides the samples.
    hold : int
        Samples per control value; divides the samples of an interval.
    start_command : array_like, shape (n,), optional
        The start trajectory, N s/m (a law's ``c_cmd`` history); default the
        mid range.
    max_iter : int
    tol : float
        IPOPT's tolerance.
    verbose : bool
        Print IPOPT's iterations.

    Returns
    -------
    ClairvoyantBound
    """
    check_ipopt_options("limited-memory", max_iter, tol)
    if len(problem.roads) != 1:
        raise ValueError(f"clairvoyant_bound: the problem has {len(problem.roads)} roads; the bound "
                         "is for one known road (give one seed)")
    law_ev = problem.evaluator
    n, dt = law_ev.n, law_ev.dt
    if not (isinstance(N, int) and N >= 1 and n % N == 0):
        raise ValueError(f"clairvoyant_bound: N = {N!r} must be an integer >= 1 dividing the {n} "
                         "samples")
    if not (isinstance(hold, int) and hold >= 1 and (n // N) % hold == 0):
        raise ValueError(f"clairvoyant_bound: hold = {hold!r} must be an integer >= 1 dividing the "
                         f"{n // N} samples of an interval")
    P = dict(zip(problem.model.parameters, problem.p0))
    model = clairvoyant_model(problem)
    p = model.p()
    ev = MultipleShooting(model, n, dt, N=N, M=law_ev.M, integrator=law_ev.integrator)
    x0 = clairvoyant_start(problem)
    window = ev.window(problem.window)
    lo, hi = P["c_min"], P["c_max"]
    nc = n // hold
    command0 = np.full(n, 0.5 * (lo + hi)) if start_command is None else \
        np.asarray(start_command, float).ravel()
    if command0.shape != (n,):
        raise ValueError(f"clairvoyant_bound: start_command has {command0.size} samples; give {n}")
    s0 = np.clip((command0.reshape(nc, hold).mean(axis=1) - lo) / max(hi - lo, 1e-12), 0, 1)
    t0 = time.perf_counter()
    # ---- the NLP ----
    s = ca.MX.sym("s", nc)
    command = ca.reshape(ca.repmat((lo + (hi - lo) * s).T, hold, 1), 1, n)
    # the inputs and their changes over each sample (linear between samples, as the
    # evaluators take an input matrix: MultipleShooting.inputs)
    road = np.asarray(problem.roads[0], float)
    droad = increments(road, n)
    dcommand = ca.horzcat(command[:, 1:] - command[:, :-1], ca.DM.zeros(1, 1))
    U = ca.vertcat(ca.DM(road[:n]).T, command, ca.DM(droad).T, dcommand)
    X = ca.MX.sym("X", ev.model.nx, N - 1)
    nodes = ca.horzcat(ca.DM(x0), X)
    xf, q, qmax, _ = ev.interval.map(N, "thread", 2)(nodes, U, ca.DM(window), ca.DM(p))
    q = ca.sum2(q)
    qmax = ca.vertcat(*[ca.mmax(qmax[j, :]) for j in range(qmax.shape[0])])
    crit = criteria_from_accumulators(q, qmax, ev.model.outputs, sqrt=ca.sqrt)
    J = weighted_cost(crit, problem.reference[0], problem.weights)
    gaps = ca.vec(X - xf[:, :-1]) if N > 1 else ca.MX(0, 1)
    z = ca.vertcat(s, ca.vec(X))
    # warm start: IPOPT starts where the start trajectory is (a bang-bang law sits
    # on the bounds; a default push into the interior and a large barrier raise the
    # cost first); _BestIterate.first records iteration 0 to show it
    best = _BestIterate(z.numel(), gaps.numel())
    solver = ipopt_solver("clairvoyant", {"x": z, "f": J, "g": gaps}, best, max_iter=max_iter,
                          tol=tol, verbose=verbose, hessian="limited-memory", warm_start=True)
    build = time.perf_counter() - t0
    # ---- the start: the start command simulated, its node states ----
    c0 = np.repeat(lo + (hi - lo) * s0, hold)
    U0 = np.vstack([road[:n], c0, droad, increments(c0, n)])
    L = n // N
    Xs, xk = np.zeros((ev.model.nx, max(N - 1, 0))), x0
    for k in range(N - 1):
        sl = slice(k * L, (k + 1) * L)
        xk = np.asarray(ev.interval(xk, U0[:, sl], window[:, sl], p)[0]).ravel()
        Xs[:, k] = xk
    z0 = np.concatenate([s0, Xs.ravel(order="F")])
    f0 = float(ca.Function("J", [z], [J])(z0))
    bound = np.r_[np.ones(nc), np.full(Xs.size, np.inf)]
    sol = solver(x0=z0, lbx=np.r_[np.zeros(nc), -np.inf * np.ones(Xs.size)], ubx=bound,
                 lbg=0, ubg=0)
    stats = solver.stats()
    zbest, fbest = np.asarray(sol["x"]).ravel(), float(sol["f"])
    gap = np.abs(np.asarray(sol["g"]).ravel()).max() if gaps.numel() else 0.0
    if best.x is not None and (best.f < fbest or gap > best.tol):  # IPOPT is not monotone
        zbest, fbest = best.x, best.f
    u = lo + (hi - lo) * np.clip(zbest[:nc], 0, 1)
    out = ClairvoyantBound(cost=fbest, command=np.repeat(u, hold), criteria={},
                           x0=x0, start_cost=f0, N=N, hold=hold,
                           iterations=int(stats.get("iter_count", -1)),
                           seconds=time.perf_counter() - t0, build_seconds=build,
                           status=str(stats.get("return_status", "")),
                           success=bool(stats.get("success", False)),
                           info={"samples": n, "dt": dt, "controls": nc,
                                 "variables": int(z.numel()), "gaps": int(gaps.numel()),
                                 "first_iterate_cost": best.first})
    out.criteria = resimulate(problem, out)
    return out


def resimulate(problem, bound):
    """The criteria (and ``cost``) of the bound's command run through the evaluator again.

    Parameters
    ----------
    problem : design.problem.problem.TimeDomainProblem
        The problem the bound was computed on.
    bound : ClairvoyantBound
    """
    model = clairvoyant_model(problem)
    ev = MultipleShooting(model, problem.evaluator.n, problem.evaluator.dt,
                          M=problem.evaluator.M, integrator=problem.evaluator.integrator)
    U = np.vstack([problem.roads[0][:ev.n], bound.command])
    crit = ev.run(U, model.p(), window=problem.window, x0=bound.x0).criteria
    return {"cost": problem.cost_from(crit, problem.reference[0]), **crit}
