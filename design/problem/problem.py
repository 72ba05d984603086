"""Design problems: what is designed, within which bounds, judged by what.

A :class:`Problem` knows its model, its design variables and their bounds,
the values of every parameter that is not designed, its evaluator, and what it
minimises: an ``objective`` (the paper's normalised weighted cost ``"cost"``
by default, or any criterion name such as ``"acc_wk_rms"``) and a tuple of
:class:`Constraint` (criterion, ``"<="`` or ``">="``, limit). It owns

* :meth:`~Problem.fix` -- the same problem over fewer variables;
* :meth:`~Problem.to_unit` / :meth:`~Problem.from_unit` -- the unit-box map
  :math:`x = l + z (u - l)`;
* one bounds check (:func:`check_bounds`: finite, lower < upper, and both
  ends allowed by the parameter dataclass) and one start check
  (:meth:`~Problem.check_start`);
* :meth:`~Problem.evaluate` -- a DataFrame of criteria per design with
  ``cost``, ``objective``, one ``violation[...]`` column per constraint,
  ``max_violation`` and ``failure`` (the reason a design could not be
  evaluated; empty when fine); for a quarter car the criteria include the
  design quantities of :mod:`design.evaluate.design_criteria` (static stiffness and
  sag, modes, 3-sigma tire-load margin), so an objective or a constraint can
  name them too;
* ``__call__`` -- the objective per design (``inf`` for a failed design),
  what the evolution strategy minimises;
* :meth:`~Problem.symbolic` -- the criteria as CasADi expressions of the
  design, what IPOPT minimises.

Three evaluators share it by subclassing: :class:`TimeDomainProblem`
(simulations on fixed road realisations, common random numbers; with several
roads every criterion and the cost are the means over the roads, each road's
cost normalised by the passive car on that road), :class:`StationaryProblem`
(exact stationary criteria on a random road) and :class:`MeanProblem` (the
mean over several problems, e.g. over speeds and road classes).

A design whose evaluation raises (``ValueError`` or ``RuntimeError``, e.g. an
unstable design refused by the stationary evaluator) or is not finite costs
``inf``; its row says why, the other rows of the batch are unaffected, and
:attr:`Problem.n_failed` counts it.
"""

import copy
import difflib
import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import pandas as pd

from models import passive
from models.parameters import is_real
from design.interrupts import reraising
from models.road import RandomRoad, RoadProfile

from design.problem.box import check_box, from_unit, into_box, to_unit
from design.problem.cost import Weights, weighted_cost
from design.evaluate.criteria import accumulator_layout, criteria_from_accumulators
from design.evaluate.design_criteria import QUANTITIES, QuantityCriteria
from design.problem.scenario import Scenario
from design.evaluate.shooting import MultipleShooting
from design.evaluate.start import StationaryStart, check_start, road_offset, start_normals
from design.evaluate.stationary import Stationary
from design.evaluate.delayed import DelayedStart, DelayedStationary
from models.model import pooled
from models.wheelbase import (axle_inputs, lead_samples, pade_delayed, rear_delay,
                              road_behind)

__all__ = ["Problem", "TimeDomainProblem", "StationaryProblem", "MeanProblem", "design_problem",
           "Constraint", "Symbolic", "check_bounds", "STATUS_COLUMNS",
           "is_status_column"]

STATUS_COLUMNS = ("objective", "max_violation", "failure")
"""Columns :meth:`Problem.evaluate` adds after the criteria (with the
``violation[...]`` columns of the constraints before ``max_violation``)."""


def is_status_column(name):
    """True for a column :meth:`Problem.evaluate` adds after the criteria
    (:data:`STATUS_COLUMNS` and the ``violation[...]`` of each constraint).

    Parameters
    ----------
    name : str
        A column name of an evaluation frame.

    Returns
    -------
    bool
    """
    return name in STATUS_COLUMNS or name.startswith("violation[")

_FAILURES = (ValueError, RuntimeError, ArithmeticError)


def check_bounds(variables, bounds, params):
    """Validate the bounds of the design variables; return an array ``(n_var, 2)``.

    Parameters
    ----------
    variables : sequence of str
    bounds : mapping
        ``{name: (lower, upper)}``.
    params : parameter dataclass
        Both ends of every range must be values the dataclass accepts
        (``params.replace(name=lower)`` and ``upper``).

    Raises
    ------
    ValueError
        Missing variable, non-finite bound, lower >= upper, or an end the
        parameter rules refuse (e.g. a negative PI gain), naming the variable.
    """
    box = check_box(bounds, variables)
    for v, (lo, hi) in zip(variables, box):
        for end, value in (("lower", lo), ("upper", hi)):
            try:
                params.replace(**{v: value})
            except ValueError as err:
                raise ValueError(f"bounds of {v} = ({lo:g}, {hi:g}): the {end} bound is not "
                                 f"an allowed value ({err})") from None
    return box


@dataclass(frozen=True)
class Constraint:
    """A constraint on one criterion: ``criterion <= limit`` or ``>= limit``.

    Attributes
    ----------
    criterion : str
        A criterion name of the problem (a column of its :meth:`Problem.evaluate`).
    sense : {"<=", ">="}
    limit : float
        Finite.
    """

    criterion: str
    sense: str
    limit: float

    def __post_init__(self):
        if not isinstance(self.criterion, str):
            raise ValueError(f"Constraint.criterion = {self.criterion!r}: give a criterion name")
        if self.sense not in ("<=", ">="):
            raise ValueError(f"Constraint on {self.criterion}: sense {self.sense!r}, "
                             "choose '<=' or '>='")
        if not (is_real(self.limit) and math.isfinite(self.limit)):
            raise ValueError(f"Constraint on {self.criterion}: limit {self.limit!r} must be "
                             "a finite number")
        object.__setattr__(self, "limit", float(self.limit))

    @property
    def label(self):
        """``"<criterion> <sense> <limit>"``."""
        return f"{self.criterion} {self.sense} {self.limit:g}"

    def g(self, value):
        """The signed constraint function ``g <= 0`` (``value - limit`` for
        ``"<="``, ``limit - value`` for ``">="``); NaN stays NaN.

        Parameters
        ----------
        value : float, ndarray or casadi.MX
            Criterion value(s).
        """
        return value - self.limit if self.sense == "<=" else self.limit - value

    def violation(self, value):
        """Amount by which ``value`` (numbers or CasADi symbols) breaks the
        constraint: ``max(0, g(value))``.

        Parameters
        ----------
        value : float, ndarray or casadi.MX
            Criterion value(s); for numbers a NaN gives ``inf``.
        """
        g = self.g(value)
        if isinstance(g, (ca.MX, ca.SX)):
            return ca.fmax(g, 0)
        g = np.asarray(g, float)
        return np.where(np.isnan(g), np.inf, np.maximum(g, 0.0))


def as_constraints(constraints):
    """A tuple of :class:`Constraint` from Constraints or ``(criterion, sense, limit)`` tuples."""
    out = []
    for c in constraints or ():
        if isinstance(c, Constraint):
            out.append(c)
        else:
            try:
                out.append(Constraint(*c))
            except TypeError:
                raise ValueError(f"constraint {c!r}: give Constraint(criterion, sense, "
                                 "limit) or a (criterion, sense, limit) tuple") from None
    return tuple(out)


@dataclass
class Symbolic:
    """The criteria of a problem as CasADi expressions of the design.

    Attributes
    ----------
    criteria : dict
        ``{name: MX}``, ``"cost"`` included, in terms of the full parameter
        vector given to :meth:`Problem.symbolic` and of `w`.
    w : list of casadi.MX
        Extra decision variables (shooting node states), empty if none.
    w0, lbw, ubw : list of ndarray
        Their initial values and bounds.
    g : list of casadi.MX
        Equality constraints ``g = 0`` (continuity gaps), empty if none.
    """

    criteria: dict
    w: list = field(default_factory=list)
    w0: list = field(default_factory=list)
    lbw: list = field(default_factory=list)
    ubw: list = field(default_factory=list)
    g: list = field(default_factory=list)


class Problem:
    """A design problem: variables, bounds, fixed values, evaluator, objective.

    Parameters
    ----------
    model : models.Model
    variables : sequence of str
        Design variables (parameters of ``model``), in the order of every
        design vector.
    bounds : mapping
        ``{name: (lower, upper)}`` for every design variable (the paper's
        are :data:`design.paper.TABLE5_BOUNDS` and :data:`design.paper.PI_BOUNDS`).
    params : parameter dataclass, optional
        Values of everything not designed (``model.defaults`` by default).
    weights : Weights
        Weights of the normalised cost (the paper's: :data:`design.paper.WEIGHTS`).
    objective : str
        What is minimised: ``"cost"`` (the weighted cost) or a criterion name.
    constraints : sequence of Constraint or (criterion, sense, limit)
        Declared constraints (reported by :meth:`evaluate`).
    margins : design.evaluate.margins.LoopMargins, optional
        For a PI-controlled active model: report the loop's stability
        margins (:data:`design.evaluate.margins.MARGINS`) as criteria, so an
        objective or a constraint can name them (ES only: they are not
        differentiable).
    log : sequence of str
        Design variables on a log scale (bounds > 0): the unit box
        (:meth:`to_unit`), in which the ES samples and IPOPT moves, spans their
        decades evenly (:mod:`design.problem.box`), so that an element can
        approach either end of a range of many decades.
    x0 : mapping, optional
        ``{name: value}``: the start of the optimisers (:attr:`x0`) for some
        design variables, each within its bounds; it replaces their values in
        ``params``.

    Attributes
    ----------
    bounds : ndarray, shape (n_var, 2)
    log : ndarray of bool, shape (n_var,)
        Which variables are on a log scale.
    p0 : ndarray
        The full parameter vector of ``params``.
    n_failed : int
        Designs evaluated so far whose evaluation failed or was not finite.
    """

    def __init__(self, model, *, variables, bounds, weights, params=None,
                 objective="cost", constraints=(), margins=None, log=(), x0=None):
        if not isinstance(weights, Weights):
            raise ValueError(f"weights = {weights!r}: give a design.problem.cost.Weights "
                             "(the paper's Table 4 is design.paper.WEIGHTS)")
        self.model, self.weights = model, weights
        self.margins = margins
        if isinstance(log, str) or any(v not in tuple(variables) for v in log):
            raise ValueError(f"log = {log!r}: give design variables of {tuple(variables)}")
        self.log_names = tuple(log)
        params = params if params is not None else model.defaults
        self._set_design(variables, bounds, params)
        if x0 is not None:  # the user's start: the design values of params
            bad = sorted(set(x0) - set(self.variables)) or [v for v in x0 if not is_real(x0[v])]
            if bad:
                raise ValueError(f"x0: {bad[0]!r} is not a design variable of "
                                 f"{self.variables} or its value not a number")
            x = self.check_start([x0.get(v, xi) for v, xi in zip(self.variables, self.x0)], "x0")
            self._set_design(variables, bounds, params.replace(**self.design(x)))
        self.objective = objective
        self.constraints = as_constraints(constraints)
        self.n_failed = 0
        self.quantities = QuantityCriteria(model) if QuantityCriteria.applies(model) else None

    def _quantity_names(self):
        """The design quantities (:mod:`design.evaluate.design_criteria`) this problem reports."""
        return ((QUANTITIES if self.quantities is not None else ())
                + (tuple(self.margins.names) if self.margins is not None else ()))

    # ------------------------------------------------------------ declaration

    def _set_design(self, variables, bounds, params):
        model = self.model
        variables = tuple(variables)
        unknown = [v for v in variables if v not in model.parameters]
        if not variables or unknown:
            raise ValueError(f"design variables {unknown or '()'} are not parameters of "
                             f"model {model.name!r}: choose from {', '.join(model.parameters)}")
        if len(set(variables)) != len(variables):
            raise ValueError(f"design variables {variables} repeat a name")
        self.variables, self.params = variables, params
        self.bounds = check_bounds(variables, bounds, params)
        self.log = np.array([v in getattr(self, "log_names", ()) for v in variables], bool)
        bad = [v for v, m, (lo, _) in zip(variables, self.log, self.bounds) if m and lo <= 0]
        if bad:
            raise ValueError(f"design variable {bad[0]} on a log scale needs bounds > 0 "
                             f"(lower {self.bounds[variables.index(bad[0]), 0]:g})")
        self.p0 = model.p(params)
        self.index = [model.parameters.index(v) for v in variables]

    def _check_goal(self):
        """Validate the objective and the constraints against :attr:`criteria_names`."""
        names = self.criteria_names

        def choose(name):  # the closest names, not all of them (there are dozens)
            close = difflib.get_close_matches(name, names, n=3, cutoff=0.5)
            return (f"{'the closest: ' + ', '.join(close) + '; ' if close else ''}the "
                    f"{len(names)} criteria of the {self.model.name} model are in "
                    "Problem.criteria_names")
        if self.objective not in names:
            raise ValueError(f"objective {self.objective!r} is not a criterion of this "
                             f"problem: {choose(self.objective)}")
        for c in self.constraints:
            if c.criterion not in names:
                raise ValueError(f"constraint {c.label!r}: {c.criterion!r} is not a criterion "
                                 f"of this problem: {choose(c.criterion)}")

    @property
    def criteria_names(self):
        """Names :meth:`evaluate` reports (``"cost"`` first)."""
        raise NotImplementedError

    def fix(self, **values):
        """The same problem with some design variables held at ``values``.

        Parameters
        ----------
        **values
            ``name=value`` for design variables; each value must be allowed by
            the parameter dataclass and lie within the variable's bounds (as
            ``--fix`` requires: a design outside the box is not one of the
            problem's designs).

        Returns
        -------
        Problem
            Over the remaining variables (same order, same bounds); evaluating
            it at ``x`` equals evaluating this problem with the values set.
        """
        unknown = sorted(set(values) - set(self.variables))
        if unknown:
            raise ValueError(f"fix: {', '.join(unknown)} not among the design variables "
                             f"{', '.join(self.variables)}")
        keep = [v for v in self.variables if v not in values]
        if not keep:
            raise ValueError("fix: every design variable would be fixed; leave at least one")
        for name, value in values.items():
            lo, hi = self.bounds[self.variables.index(name)]
            if not (is_real(value) and lo <= value <= hi):
                raise ValueError(f"fix: {name} = {value!r} is outside the bounds "
                                 f"[{lo:g}, {hi:g}] of {name}; fix it within them or widen "
                                 "the bounds")
        new = copy.copy(self)
        new._set_design(keep, {v: tuple(b) for v, b in zip(self.variables, self.bounds)},
                        self.params.replace(**values))
        new.n_failed = 0
        return new

    # ------------------------------------------------------------- design space

    @property
    def fixed(self):
        """``{name: value}`` of the model parameters that are not designed."""
        return {k: float(v) for i, (k, v) in enumerate(zip(self.model.parameters, self.p0))
                if i not in self.index}

    @property
    def x0(self):
        """The start of every optimiser: the design variables of ``params``, each
        outside its bounds moved into them (:func:`~design.problem.box.into_box`)."""
        return into_box(self.p0[self.index], self.bounds, self.log)

    def design(self, x):
        """``{name: value}`` of a design vector ``x``.

        Parameters
        ----------
        x : array_like, shape (n_var,)
        """
        return {v: float(xi) for v, xi in zip(self.variables, np.asarray(x, float))}

    def to_unit(self, X):
        r"""Unit-box coordinates :math:`z = (x - l)/(u - l)` of designs ``X``
        (:math:`\ln(x/l)/\ln(u/l)` for a variable of :attr:`log`).

        Parameters
        ----------
        X : array_like, shape (..., n_var)
        """
        return to_unit(X, self.bounds, self.log)

    def from_unit(self, Z):
        """Designs :math:`x = l + z (u - l)` (:math:`l (u/l)^z` for a variable of
        :attr:`log`) of unit-box points ``Z``.

        Parameters
        ----------
        Z : array_like, shape (..., n_var)
        """
        return from_unit(Z, self.bounds, self.log)

    def check_start(self, x, what="start", slack=0.0):
        """``x`` as an array, refused if outside the bounds (one rule for every optimiser).

        Parameters
        ----------
        x : array_like, shape (n_var,)
        what : str
            What ``x`` is, in the messages (``start``, or the design a method
            returned).
        slack : float
            A fraction of each range by which ``x`` may pass a bound (a
            unit-box point mapped back may pass one by an ulp).

        Raises
        ------
        ValueError
            Not numbers, wrong length, non-finite entry, or an entry outside its
            bounds (naming the variable, the value and the bounds).
        """
        try:
            x = np.asarray(x, float).reshape(-1)
        except (TypeError, ValueError):
            raise ValueError(f"{what} {x!r}: give {len(self.variables)} numbers, one per "
                             f"variable of {self.variables}") from None
        if x.shape != (len(self.variables),):
            raise ValueError(f"{what} has {x.size} entries; expected {len(self.variables)} "
                             f"for {self.variables}")
        for v, xi, (lo, hi) in zip(self.variables, x, self.bounds):
            if not (lo - slack * (hi - lo) <= xi <= hi + slack * (hi - lo)):
                rule = "is outside its bounds" if np.isfinite(xi) else "is not finite, bounds"
                fix = ": give a start within the bounds" if what == "start" else ""
                raise ValueError(f"{what} {v} = {xi:g} {rule} ({lo:g}, {hi:g}){fix}")
        return x

    def active_bounds(self, x, tol=1e-3):
        """``{name: "lower" | "upper"}`` for variables within ``tol`` of a bound.

        Parameters
        ----------
        x : array_like, shape (n_var,)
        tol : float
            A fraction of each bound range (of the unit box: of its decades for a
            variable on a log scale).
        """
        s = self.to_unit(np.asarray(x, float))
        return {v: ("lower" if si <= tol else "upper")
                for v, si in zip(self.variables, s) if si <= tol or si >= 1 - tol}

    def full(self, X):
        """Parameter vectors ``(k, n_p)`` for designs ``X`` ``(k, n_var)``.

        Parameters
        ----------
        X : array_like, shape (k, n_var)
        """
        X = np.atleast_2d(np.asarray(X, float))
        if X.ndim != 2 or X.shape[1] != len(self.variables):
            raise ValueError(f"designs have {X.shape[-1]} columns; expected "
                             f"{len(self.variables)} for {self.variables}")
        P = np.tile(self.p0, (X.shape[0], 1))
        P[:, self.index] = X
        return P

    def cost_from(self, criteria, reference):
        """Cost of one criteria dict (inf when not finite).

        Parameters
        ----------
        criteria, reference : mapping
            The design's criteria and the normalising car's.
        """
        try:
            j = float(weighted_cost(criteria, reference, self.weights))
        except (KeyError, ZeroDivisionError):
            return math.inf
        return j if math.isfinite(j) else math.inf

    # --------------------------------------------------------------- evaluation

    def _criteria(self, X, P, needed=None):
        """Subclass hook: (DataFrame of ``cost`` and criteria, list of failure
        reasons); ``needed`` (a set of criteria names, or None for all) lets
        an evaluator compute less."""
        raise NotImplementedError

    def goal_criteria(self):
        """The criteria the objective and the constraints read (a set)."""
        names = set(self.weights.keys) if self.objective == "cost" else {self.objective}
        return names | {c.criterion for c in self.constraints}

    @reraising  # an interrupted solver (CVODES) is an interrupt, not a failed design
    def evaluate(self, X, needed=None):
        """Criteria of designs ``X`` (physical units), one row per design.

        Parameters
        ----------
        X : array_like, shape (k, n_var)
        needed : set of str, optional
            Criteria the caller needs (None: all). The objective, the
            constraints and ``cost`` are always there; other columns may be
            left out (``__call__`` asks for :meth:`goal_criteria` only).

        Returns
        -------
        pandas.DataFrame
            The variables, ``cost``, the criteria, then ``objective``, one
            ``violation[<label>]`` per constraint, ``max_violation`` (0 when
            there are none) and ``failure`` (why a design has no finite
            objective; empty when fine).
        """
        X = np.atleast_2d(np.asarray(X, float))
        P = self.full(X)
        if needed is not None:
            needed = set(needed) | self.goal_criteria()
        crit, failure = self._criteria(X, P, needed)
        out = pd.DataFrame({v: X[:, j] for j, v in enumerate(self.variables)})
        out = pd.concat([out, crit.reset_index(drop=True)], axis=1)
        if self.quantities is not None and not set(QUANTITIES) <= set(out.columns) and (
                needed is None or needed & set(QUANTITIES)):
            dtl = out["dtl_rms"].to_numpy(float) if "dtl_rms" in out else None
            q = self.quantities.evaluate(P, dtl)
            out = pd.concat([out, q[[c for c in q.columns if c not in out]]], axis=1)
        if self.margins is not None and (needed is None or needed & set(self.margins.names)):
            out = pd.concat([out, self.margins.evaluate(P, self.model.parameters)], axis=1)
        obj = (out[self.objective].to_numpy(float) if self.objective in out
               else np.full(len(out), np.nan))
        bad = ~np.isfinite(obj)
        failure = [f or ("objective is not finite" if b else "")
                   for f, b in zip(failure, bad)]
        out["objective"] = np.where(bad, np.inf, obj)
        viol = np.zeros(len(out))
        for c in self.constraints:
            v = c.violation(out[c.criterion].to_numpy(float) if c.criterion in out
                            else np.full(len(out), np.nan))
            out[f"violation[{c.label}]"] = v
            viol = np.maximum(viol, v)
        out["max_violation"] = viol
        out["failure"] = failure
        self.n_failed += int(sum(bool(f) for f in failure))
        return out

    @reraising
    def __call__(self, X):
        """The objective of designs ``X`` ``(k, n_var)`` (``inf`` where it failed).

        Parameters
        ----------
        X : array_like, shape (k, n_var)

        Notes
        -----
        The same values as ``evaluate(X)["objective"]`` (and the same count
        of failures in :attr:`n_failed`); an evaluator that can give the
        objective without building the criteria table does so
        (:meth:`_objective_values`).
        """
        fast = self._objective_values(X)
        if fast is not None:
            return fast
        return self.evaluate(X, needed=self.goal_criteria())["objective"].to_numpy()

    def _objective_values(self, X):
        """Subclass hook: the objective of designs ``X`` as :meth:`__call__` returns it,
        without the criteria table, or None where the evaluator has no such path."""
        return None

    def symbolic(self, p, x0):
        """The criteria as CasADi expressions of the full parameter vector ``p``.

        Parameters
        ----------
        p : casadi.MX
            Full parameter vector (the design variables inside it symbolic).
        x0 : ndarray
            Start design (physical units), for the initial values of any
            extra decision variables.

        Returns
        -------
        Symbolic
        """
        raise NotImplementedError(f"{type(self).__name__} has no symbolic criteria")


def _frame(rows):
    """DataFrame of criteria dicts, columns in first-seen order (``cost`` first)."""
    return pd.DataFrame(rows, columns=list(dict.fromkeys(
        ["cost"] + [k for r in rows for k in r])))


def _shared(members):
    """The names (keys or columns) every member has, in the first one's order."""
    return [k for k in members[0] if all(k in m for m in members[1:])]


def _reason(err):
    return f"{type(err).__name__}: {err}".replace("\n", " ")


def _criterion_names(outputs, pools=()):
    ny = len(outputs)
    return tuple(criteria_from_accumulators(np.ones(len(accumulator_layout(outputs, pools)[0])),
                                            np.ones(ny), outputs,
                                            pools=pools))


class TimeDomainProblem(Problem):
    """The criteria from simulations on fixed road realisations.

    Parameters
    ----------
    model : models.Model
    scenario : Scenario or sequence of array_like
        The scenario (its profiles, ``dt`` and window), or road profiles
        (:class:`~models.road.RoadProfile`, with its hold, or arrays of
        ``n + 1`` samples, linear between them: :mod:`models.road`; same
        length).
    dt : float, optional
        Sample time, s (needed with plain arrays).
    window : (float, float), optional
        RMS window, s (default: the scenario's, else the whole horizon).
    integrator, M, N : see :class:`design.evaluate.shooting.MultipleShooting`.
    reference : models.Model, optional
        The normalising car (passive, Table 3, by default), on each road.
    reference_params : parameter dataclass, optional
        Its parameters (its defaults by default).
    threads : int
        Threads of the batched evaluation.
    single : bool
        For IPOPT (:meth:`symbolic`): single shooting, the criteria of one
        simulation over the horizon differentiated through it, no node
        states (needs ``N = 1``). For a nonlinear model with few design
        variables it is several times cheaper per iteration than the
        multiple-shooting Jacobian (one reverse sweep instead of ``nx + 1``
        forward ones).
    start : {"stationary", "rest"}, optional
        Where every simulation starts: from a sample of the stationary
        distribution of the car-plus-road-filter state, drawn from each
        road's seed (:class:`design.evaluate.start.StationaryStart`; the
        reference car too), so the expected mean square is the stationary
        one at any horizon; or at rest. Default: stationary on a random-road
        :class:`Scenario`, at rest otherwise (a step, plain profiles): the
        scenario's ``start``.
    **kw
        Passed to :class:`Problem`.
    """

    def __init__(self, model, scenario, dt=None, window=None, integrator="rk4", M=1, N=1,
                 reference=None, reference_params=None, threads=2, start=None, single=False,
                 **kw):
        super().__init__(model, **kw)
        if single and N != 1:
            raise ValueError(f"single shooting has one interval: give N = 1, not {N}")
        self.single = bool(single)
        self.scenario = scenario if isinstance(scenario, Scenario) else None
        if start is None:  # the scenario's (stationary on a random road), else at rest
            start = "rest" if self.scenario is None else self.scenario.start
        self.start = check_start(start)
        if self.scenario is not None:
            roads = scenario.profiles()
            window = scenario.window if window is None else window
        else:
            roads = list(scenario)
        if dt is None and not all(isinstance(r, RoadProfile) for r in roads):
            raise ValueError("give dt (s) with road profiles that do not carry their own")
        profiles = [r if isinstance(r, RoadProfile) else RoadProfile(r, dt) for r in roads]
        if not profiles or len({(r.samples, r.dt) for r in profiles}) != 1:
            raise ValueError("give at least one road profile, all of the same length and dt")
        if start == "stationary":
            if self.scenario is None or self.scenario.road != "random":
                raise ValueError("start = 'stationary' needs a random-road Scenario (its "
                                 "road model and seeds); a step or plain profiles start at rest")
            road_model = self.scenario.road_model()
            profiles = [r.replace(r.values + road_offset(road_model, start_normals(s, 1)[0],
                                                         r.time))
                        for r, s in zip(profiles, self.scenario.seeds)]
        if dt is not None and profiles[0].dt != float(dt):
            raise ValueError(f"dt = {dt!r} s differs from the profiles' own dt = "
                             f"{profiles[0].dt!r} s")
        #: the road profiles (RoadProfile: what the evaluators are given, with their
        #: hold) and their values (arrays of n + 1 samples)
        self.profiles = profiles
        self.dt, self.window, self.threads = profiles[0].dt, window, threads
        n, dt = profiles[0].samples, self.dt
        ref = reference or passive()
        self._behind = self._wheelbase(model, ref, profiles)
        #: what each road puts under the wheels: the profile, or (front, rear) of a half car
        self._wheels = (profiles if self._behind is None else
                        [r.replace(axle_inputs(r.values, b, self.tau, dt))
                         for r, b in zip(profiles, self._behind)])  # with their hold
        self.roads = [r.values for r in self._wheels]
        self.evaluator = MultipleShooting(model, n, dt, N=N, M=M, integrator=integrator)
        ref_ev = MultipleShooting(ref, n, dt, M=M, integrator=integrator)
        p_ref = ref.p(reference_params)
        self._starts = None
        if start == "stationary":
            self._starts = self._start(self.evaluator.model, road_model)
            ref_start = self._start(ref_ev.model, road_model)
            self.reference = [
                ref_ev.criteria(r, p_ref[None, :], window, X0=x0)[0]
                for r, x0 in zip(self._wheels, self._initial(ref_start, p_ref[None, :]))]
        else:
            self.reference = [ref_ev.criteria(r, p_ref[None, :], window)[0]
                              for r in self._wheels]
        self._check_goal()

    def _wheelbase(self, model, ref, profiles):
        """For a half car (two road inputs): the delay ``tau`` and the road behind the
        front wheel of each profile (:mod:`models.wheelbase`); else None."""
        self.tau = None
        if model.wheelbase is None and ref.wheelbase is None:
            return None
        if model.wheelbase != ref.wheelbase:
            raise ValueError(f"the reference car {ref.name!r} must have the wheelbase of "
                             f"{model.name!r} ({model.wheelbase} m; it has {ref.wheelbase}): "
                             "a half car is normalised by a half car on the same roads, e.g. "
                             "models.half_car.half_car('passive', vehicle=...)")
        if self.scenario is None:
            raise ValueError(f"model {model.name!r} has a front and a rear road: give a "
                             "Scenario (its speed sets the delay, its seeds the road behind "
                             "the front wheel), not plain profiles")
        self.tau = rear_delay(model, self.scenario.speed)
        horizon = profiles[0].samples * self.dt
        if not self.tau < horizon:
            raise ValueError(f"the rear wheel meets the front wheel's road {self.tau:g} s later "
                             f"(wheelbase {model.wheelbase:g} m at {self.scenario.speed:g} m/s), "
                             f"not within the horizon of {horizon:g} s: lengthen the horizon")
        D = lead_samples(self.tau, self.dt)
        if self.scenario.road == "step":  # flat before the step
            return [np.zeros(D + 1) for _ in profiles]
        road = self.scenario.road_model()
        return [road_behind(road, self.dt, D, s, r.values[0])
                for r, s in zip(profiles, self.scenario.seeds)]

    def _start(self, model, road):
        """The stationary start of ``model`` (as the evaluator simulates it)."""
        if self._behind is None:
            return StationaryStart(model, road)
        return DelayedStart(model, road, self.tau, self.dt)

    def _initial(self, start, P):
        """The initial states of designs ``P`` from ``start`` on each road."""
        nx = start.model.nx
        if self._behind is None:
            return [start.samples(P, start_normals(s, 1 + nx)) for s in self.scenario.seeds]
        return [start.samples(P, start_normals(s, 1 + 2 * nx), b)
                for s, b in zip(self.scenario.seeds, self._behind)]

    def initial_states(self, P):
        """The initial states ``(k, nx)`` of designs ``P`` on each road (a list),
        or None at rest.

        Parameters
        ----------
        P : array_like, shape (k, n_p)
            Full parameter vectors.
        """
        if self._starts is None:
            return [None] * len(self.roads)
        return self._initial(self._starts, P)

    @property
    def criteria_names(self):
        """``cost``, then ``<output>_rms/_mean/_peak``, ``sws_rms``, ``lift_off_fraction``."""
        m = self.evaluator.model
        return ("cost",) + _criterion_names(m.outputs, m.pools) + self._quantity_names()

    def _per_road(self, P, needed=None):
        """The evaluator's criteria of designs ``P`` on each road (``unstable`` included)."""
        names = _criterion_names(self.evaluator.model.outputs, self.evaluator.model.pools)
        ask = list(names) if needed is None else \
            [c for c in names if c in needed or c in self.weights.keys]
        return [self.evaluator.criteria(r, P, self.window, self.threads,
                                         needed=ask + ["unstable"],
                                         **({} if x0 is None else {"X0": x0}))
                for r, x0 in zip(self._wheels, self.initial_states(P))]

    def _rows(self, P, needed=None):
        """Criteria rows (mean over the roads) and the unstable flags."""
        per_road = self._per_road(P, needed)
        rows, unstable = [], []
        for i in range(P.shape[0]):
            crits = [dict(c[i]) for c in per_road]
            unstable.append(any(c.pop("unstable") for c in crits))
            row = {"cost": float(np.mean([self.cost_from(c, ref) for c, ref
                                          in zip(crits, self.reference)]))}
            for key in crits[0]:
                row[key] = float(np.mean([c[key] for c in crits]))
            rows.append(row)
        return rows, unstable

    def costs_per_road(self, X):
        """The cost of designs ``X`` on each road: ``(k, roads)`` (``inf`` where unstable).

        Parameters
        ----------
        X : array_like, shape (k, n_var)
        """
        P = self.full(X)
        per_road = self._per_road(P, set(self.weights.keys))
        return np.array([[np.inf if c[i]["unstable"] else self.cost_from(c[i], ref)
                          for c, ref in zip(per_road, self.reference)]
                         for i in range(P.shape[0])])

    def _objective_values(self, X):
        """The objective straight from :meth:`_rows` (no DataFrame): the cost or a
        simulated criterion; None for another objective (a design quantity) or a
        batch that raised (:meth:`evaluate` then names the failing designs)."""
        if self.objective in QUANTITIES:  # else the cost or a simulated criterion (_check_goal)
            return None
        P = self.full(X)
        try:
            per_road = self._per_road(P, self.goal_criteria())
        except _FAILURES:
            return None
        key, obj = self.objective, np.empty(P.shape[0])
        failed = 0
        for i in range(P.shape[0]):  # as _rows: the mean over the roads, the cost per road
            crits = [c[i] for c in per_road]
            obj[i] = float(np.mean([self.cost_from(c, ref) for c, ref in
                                    zip(crits, self.reference)] if key == "cost"
                                   else [c[key] for c in crits]))
            failed += any(c["unstable"] for c in crits) or not math.isfinite(obj[i])
        self.n_failed += int(failed)
        return np.where(np.isfinite(obj), obj, np.inf)

    def _unstable(self):
        ev = self.evaluator
        return (f"the {ev.integrator} step with dt = {ev.dt:g} s (M = {ev.M}) is unstable "
                "for this design (or the design itself is): use a smaller dt or more "
                "substeps M")

    def _criteria(self, X, P, needed=None):
        try:
            rows, unstable = self._rows(P, needed)
            failure = [self._unstable() if u else "" for u in unstable]
        except _FAILURES:  # find the design(s) responsible, one by one
            rows, failure = [], []
            for p in P:
                try:
                    r, u = self._rows(p[None, :], needed)
                    rows.extend(r)
                    failure.append(self._unstable() if u[0] else "")
                except _FAILURES as err:
                    rows.append({"cost": math.inf})
                    failure.append(_reason(err))
        return _frame(rows), failure

    def symbolic(self, p, x0):
        """The mean criteria over the roads, from the multiple-shooting quadratures.

        The node states of every road are extra decision variables (``w``),
        started from a simulation of ``x0``, and their continuity gaps are the
        constraints ``g``. At rest ``X_0 = 0`` is fixed by the bounds; from the
        stationary start the first gap is ``X_0 - x_0(p)``, the sample as a
        function of the design (:meth:`design.evaluate.start.StationaryStart.function`:
        first derivatives only, so IPOPT's limited-memory Hessian). With
        ``single`` there are no node states and no gaps: the criteria are those
        of one simulation from the start, as expressions of ``p``.

        Parameters
        ----------
        p : casadi.MX
            Full parameter vector.
        x0 : ndarray
            Start design (physical units).
        """
        ev, m = self.evaluator, self.evaluator.model
        win = ev.window(self.window)
        P0 = self.full(np.asarray(x0, float)[None, :])[0]
        R = len(self.roads)
        sym = Symbolic({})
        J, mean = 0, {}
        starts = self.initial_states(P0[None, :])
        for r, (road, ref) in enumerate(zip(self._wheels, self.reference)):
            U = ev.inputs(road)
            x_start = np.zeros(m.nx) if starts[r] is None else starts[r][0]
            x0_of = None
            if starts[r] is not None:  # the stationary sample, a function of p
                seed = self.scenario.seeds[r]
                x0_of = (self._starts.function(start_normals(seed, 1 + m.nx))
                         if self._behind is None else self._starts.function(
                             start_normals(seed, 1 + 2 * m.nx), self._behind[r]))
            if self.single:  # one simulation, differentiated through: no node states
                _, q, qmax, _ = ev.interval(ca.DM.zeros(m.nx) if x0_of is None else x0_of(p),
                                            ca.DM(U), ca.DM(win), p)
                crit = criteria_from_accumulators(q, qmax, m.outputs, sqrt=ca.sqrt,
                                                  pools=m.pools)
                J += weighted_cost(crit, ref, self.weights) / R
                for k, v in crit.items():
                    mean[k] = mean.get(k, 0) + v / R
                continue
            X = ca.MX.sym("X", m.nx, ev.N + 1)
            gaps, q, qmax = ev.gaps(X, U, win, p)
            if x0_of is not None:  # X_0 = x0(p), the stationary sample
                gaps = ca.horzcat(X[:, 0] - x0_of(p), gaps)
            crit = criteria_from_accumulators(q, qmax, m.outputs, sqrt=ca.sqrt, pools=m.pools)
            J += weighted_cost(crit, ref, self.weights) / R
            for k, v in crit.items():
                mean[k] = mean.get(k, 0) + v / R
            sym.g.append(ca.vec(gaps))
            sym.w.append(ca.vec(X))
            # initial nodes from a simulation of x0; X_0 = 0 fixed by bounds at rest
            Xs = np.zeros((m.nx, ev.N + 1))
            Xs[:, 0] = x_start
            for k in range(ev.N):
                sl = slice(k * ev.L, (k + 1) * ev.L)
                Xs[:, k + 1] = np.asarray(ev.interval(Xs[:, k], U[:, sl], win[:, sl],
                                                      P0)[0]).ravel()
            sym.w0.append(Xs.reshape(-1, order="F"))
            lb = np.full((m.nx, ev.N + 1), -np.inf)
            ub = np.full((m.nx, ev.N + 1), np.inf)
            if starts[r] is None:
                lb[:, 0] = ub[:, 0] = 0
            sym.lbw.append(lb.reshape(-1, order="F"))
            sym.ubw.append(ub.reshape(-1, order="F"))
        sym.criteria = {"cost": J, **mean}
        return sym


PADE_ORDER = 10
"""Order of the Padé approximant of the rear road's delay in the symbolic
(IPOPT) criteria of a half car (:func:`models.wheelbase.pade_delayed`; within
about 1e-6 of the exact criteria at 20 m/s on the ``compact`` half car)."""


def _stationary(model, road):
    """The stationary evaluator of ``model``: exact for a delayed rear road."""
    return DelayedStationary(model, road) if model.wheelbase is not None else \
        Stationary(model, road)


class StationaryProblem(Problem):
    """The exact stationary criteria on a random road.

    Parameters
    ----------
    model : models.Model
        Linear (for the PI loop use ``active_pi('skyhook')``).
    road : Scenario or models.road.RandomRoad
        A random-road scenario (its seeds, horizon and dt do not matter), or
        the road itself.
    reference : models.Model, optional
        Normalising car (passive, Table 3, by default).
    reference_params : parameter dataclass, optional
        Its parameters (its defaults by default).
    **kw
        Passed to :class:`Problem`.
    """

    def __init__(self, model, road, reference=None, reference_params=None, **kw):
        if isinstance(road, Scenario):
            if road.road != "random":
                raise ValueError("the stationary criteria exist for the random road only "
                                 "(a step response has no stationary state)")
            road = road.road_model()
        if not isinstance(road, RandomRoad):
            raise ValueError(f"StationaryProblem needs a random road, got {road!r}")
        super().__init__(model, **kw)
        self.road = road
        ref = reference or passive()
        if (model.wheelbase is None) != (ref.wheelbase is None) or (
                model.wheelbase != ref.wheelbase):
            raise ValueError(f"the reference car {ref.name!r} must have the wheelbase of "
                             f"{model.name!r} ({model.wheelbase} m; it has {ref.wheelbase}): "
                             "a half car is normalised by a half car, e.g. "
                             "models.half_car.half_car('passive', vehicle=...)")
        self.evaluator = _stationary(model, road)
        self.reference = _stationary(ref, road).criteria(ref.p(reference_params))
        self._check_goal()

    @property
    def criteria_names(self):
        """``cost``, then ``<output>_rms``, the pooled criteria and ``sws_rms``."""
        names = tuple(f"{o}_rms" for o in self.evaluator.outputs)
        ones = dict.fromkeys(names, 1.0)
        pooled_names = tuple(pooled(ones, self.model.pools))
        sws = ("sws_rms",) if "travel_rms" in names + pooled_names else ()
        return ("cost",) + names + pooled_names + sws + self._quantity_names()

    def _criteria(self, X, P, needed=None):
        rows = self.evaluator.criteria(P)  # inf and the reason for a refused row
        failure = [crit.pop("failure") for crit in rows]
        for crit in rows:
            del crit["max_real"]
        rows = [{"cost": self.cost_from(crit, self.reference), **crit} for crit in rows]
        return _frame(rows), failure

    def symbolic(self, p, x0):
        """The stationary criteria from :attr:`Stationary.function`.

        Parameters
        ----------
        p : casadi.MX
            Full parameter vector.
        x0 : ndarray
            Unused (no extra decision variables).
        """
        ev = self.evaluator
        if isinstance(ev, DelayedStationary):  # the rational approximation of the delay
            ev = Stationary(pade_delayed(self.model, ev.tau, PADE_ORDER), self.road)
        rms = ev.function(p)
        crit = {f"{o}_rms": rms[i] for i, o in enumerate(ev.outputs)}
        crit.update(pooled(crit, self.model.pools, ca.sqrt))
        if "travel_rms" in crit:
            crit["sws_rms"] = crit["travel_rms"]
        J = weighted_cost(crit, self.reference, self.weights)
        return Symbolic({"cost": J, **crit})


class MeanProblem(Problem):
    """The mean of several design problems (same variables and bounds).

    Every criterion and the cost are the means over the problems, so the ES
    can minimise a cost averaged over road realisations, speeds or classes
    that differ in more than the profile (a :class:`TimeDomainProblem` with
    several roads averages profiles of one road already).

    Parameters
    ----------
    problems : sequence of Problem
    names : sequence of str, optional
        One label per problem (default ``"0"``, ``"1"``, ...).
    objective, constraints
        As for :class:`Problem`, on the mean criteria.
    """

    def __init__(self, problems, names=None, objective="cost", constraints=()):
        problems = list(problems)
        if not problems:
            raise ValueError("MeanProblem: give at least one problem")
        first = problems[0]
        for p in problems[1:]:
            if tuple(p.variables) != tuple(first.variables):
                raise ValueError(f"MeanProblem: the problems have different design "
                                 f"variables ({first.variables} and {p.variables})")
            if not np.array_equal(p.bounds, first.bounds):
                raise ValueError("MeanProblem: the problems have different bounds")
        self.problems = problems
        self.names = [str(n) for n in names] if names is not None else \
            [str(i) for i in range(len(problems))]
        if len(self.names) != len(problems):
            raise ValueError("MeanProblem: give one name per problem")
        super().__init__(first.model, variables=first.variables,
                         bounds=dict(zip(first.variables, map(tuple, first.bounds))),
                         params=first.params, weights=first.weights, objective=objective,
                         constraints=constraints, log=first.log_names)
        self._check_goal()

    @property
    def criteria_names(self):
        """``cost``, ``cost_std/_min/_max``, the criteria every problem has."""
        shared = [c for c in self.problems[0].criteria_names
                  if c != "cost" and all(c in p.criteria_names for p in self.problems[1:])]
        return ("cost", "cost_std", "cost_min", "cost_max", *shared)

    def fix(self, **values):
        """The mean of the member problems with ``values`` fixed (see :meth:`Problem.fix`).

        Parameters
        ----------
        **values
            ``name=value`` for design variables.
        """
        return MeanProblem([p.fix(**values) for p in self.problems], self.names,
                           self.objective, self.constraints)

    def _criteria(self, X, P, needed=None):
        frames = [p.evaluate(X, needed) for p in self.problems]
        costs = np.column_stack([f["cost"].to_numpy(float) for f in frames])
        out = pd.DataFrame(index=range(len(X)))
        with np.errstate(invalid="ignore"):
            out["cost"] = costs.mean(axis=1)
            out["cost_std"] = costs.std(axis=1)
        out["cost_min"] = costs.min(axis=1)
        out["cost_max"] = costs.max(axis=1)
        skip = set(self.variables) | {"cost"}
        shared = [c for c in _shared(frames) if c not in skip and not is_status_column(c)]
        crit = {c: np.column_stack([f[c].to_numpy(float) for f in frames]).mean(axis=1)
                for c in shared}
        per = {f"cost[{name}]": costs[:, i] for i, name in enumerate(self.names)}
        failure = ["; ".join(f"[{n}] {f['failure'].iloc[i]}" for n, f in zip(self.names, frames)
                             if f["failure"].iloc[i]) for i in range(len(X))]
        return pd.concat([out, pd.DataFrame(crit), pd.DataFrame(per)], axis=1), failure

    def symbolic(self, p, x0):
        """The mean of the members' symbolic criteria (their extra variables stacked).

        Parameters
        ----------
        p : casadi.MX
            Full parameter vector.
        x0 : ndarray
            Start design (physical units).
        """
        parts = [pb.symbolic(p, x0) for pb in self.problems]
        n = len(parts)
        sym = Symbolic({k: sum(s.criteria[k] for s in parts) / n
                        for k in _shared([s.criteria for s in parts])})
        for s in parts:
            sym.w += s.w
            sym.w0 += s.w0
            sym.lbw += s.lbw
            sym.ubw += s.ubw
            sym.g += s.g
        return sym


def design_problem(model, scenario, stationary=False, simulation=None, **kw):
    """The stationary or the time-domain problem of ``model`` on ``scenario``.

    Parameters
    ----------
    model : models.Model
    scenario : design.problem.scenario.Scenario
        A random road for ``stationary`` (its road; seeds and horizon unused).
    stationary : bool
        :class:`StationaryProblem` (the exact stationary criteria) instead of
        :class:`TimeDomainProblem` (simulations).
    simulation : mapping, optional
        Keywords of the time-domain problem alone (``N``, ``M``, ``threads``,
        ...), left out of a stationary one.
    **kw
        Keywords of both (``variables``, ``bounds``, ``weights``, ``params``,
        ``objective``, ``constraints``, ``reference_params``, ...).

    Returns
    -------
    StationaryProblem or TimeDomainProblem
    """
    if stationary:
        return StationaryProblem(model, scenario, **kw)
    return TimeDomainProblem(model, scenario, **dict(simulation or {}), **kw)
