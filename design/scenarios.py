"""The old scenario type and problem builders, kept for the studies.

Compatibility module: the scenario is :class:`design.scenario.Scenario`, the
paper's data and problems are in :mod:`design.paper`. Every name here is a
compatibility alias, removed once ``studies/`` use the new API.
"""

from dataclasses import dataclass, field

import numpy as np

from models.road import RandomRoad, StepRoad

from . import paper
from .paper import DESIGN_VARIABLES, PAPER_TABLES, PI_BOUNDS, TABLE5_BOUNDS, WEIGHTS
from .problem import StationaryProblem, TimeDomainProblem
from .scenario import Scenario as _Scenario

__all__ = ["Scenario", "twin_problem", "pi_problem", "PI_BOUNDS", "PAPER_TABLES"]

# compatibility alias: removed once studies/ use the new API (PI_BOUNDS and
# PAPER_TABLES live in design.paper)
PI_BOUNDS, PAPER_TABLES = PI_BOUNDS, PAPER_TABLES


# compatibility alias: removed once studies/ use the new API
@dataclass(frozen=True)
class Scenario:
    """The old road scenario ``(kind, horizon, dt, seeds, road)``.

    Compatibility alias: removed once studies/ use the new API; convert with
    :meth:`to_scenario`.

    Attributes
    ----------
    kind : {"random", "step"}
    horizon, dt : float
        Simulated time and sample time, s.
    seeds : tuple of int
        Road realisations (random road only; the cost is their mean).
    road : RandomRoad or StepRoad
    """

    kind: str = "random"
    horizon: float = None
    dt: float = 1e-3
    seeds: tuple = (1,)
    road: object = field(default=None)

    def __post_init__(self):
        if self.kind not in ("random", "step"):
            raise ValueError(f"scenario kind {self.kind!r}: choose 'random' or 'step'")
        if self.horizon is None:
            object.__setattr__(self, "horizon", 20.0 if self.kind == "random" else 10.0)
        if self.road is None:
            object.__setattr__(self, "road", RandomRoad() if self.kind == "random"
                               else StepRoad())
        if self.kind == "random" and not self.seeds:
            raise ValueError("a random-road scenario needs at least one seed")

    def to_scenario(self):
        """The equivalent :class:`design.scenario.Scenario`."""
        if self.kind == "step":
            return _Scenario("step", horizon=self.horizon, dt=self.dt,
                             height=self.road.height, step_time=self.road.time)
        if self.road.n0 != RandomRoad().n0:
            raise ValueError("design.scenario.Scenario keeps ISO's n0 = 0.1 cycles/m")
        return _Scenario("random", self.road.road_class, self.road.speed, self.road.f0,
                         tuple(self.seeds), self.horizon, self.dt)

    def profiles(self):
        """Road profiles as arrays (one per seed for the random road)."""
        if self.kind == "step":
            return [self.road.profile(self.dt, self.horizon)]
        return [self.road.profile(self.dt, self.horizon, np.random.default_rng(s))
                for s in self.seeds]

    def problem(self, model, variables, bounds, params=None, weights=WEIGHTS, N=1, **kw):
        """The time-domain design problem of ``model`` on this scenario.

        Parameters
        ----------
        model : models.Model
        variables : sequence of str
        bounds : mapping
        params : parameter dataclass, optional
        weights : Weights
        N : int
        **kw
            Passed to :class:`~design.problem.TimeDomainProblem`.
        """
        return TimeDomainProblem(model, self.profiles(), self.dt, variables=variables,
                                 bounds=bounds, params=params, weights=weights, N=N, **kw)

    def stationary(self, model, variables, bounds, params=None, weights=WEIGHTS):
        """The stationary problem (random road only).

        Parameters
        ----------
        model : models.Model
        variables : sequence of str
        bounds : mapping
        params : parameter dataclass, optional
        weights : Weights
        """
        if self.kind != "random":
            raise ValueError("the stationary cost exists for the random road only")
        return StationaryProblem(model, self.road, variables=variables, bounds=bounds,
                                 params=params, weights=weights)


def _new(scenario):
    return scenario.to_scenario() if isinstance(scenario, Scenario) else scenario


# compatibility alias: removed once studies/ use the new API
def twin_problem(scenario, stationary=False, weights=WEIGHTS, variables=DESIGN_VARIABLES,
                 bounds=None, N=1):
    """Twin-accumulator design over ``variables`` (compatibility alias of
    :func:`design.paper.twin_problem`).

    Parameters
    ----------
    scenario : Scenario (old or new)
    stationary : bool
    weights : Weights
    variables : sequence of str
    bounds : mapping, optional
    N : int
    """
    kw = dict(weights=weights, variables=variables, bounds=bounds or TABLE5_BOUNDS)
    if not stationary:
        kw["N"] = N
    return paper.twin_problem(_new(scenario), stationary, **kw)


# compatibility alias: removed once studies/ use the new API
def pi_problem(scenario, twin_params, stationary=False, weights=WEIGHTS, bounds=None, N=1):
    """PI gains (kp, ki) on the active twin-accumulator (compatibility alias of
    :func:`design.paper.pi_problem`).

    Parameters
    ----------
    scenario : Scenario (old or new)
    twin_params : TwinParameters or mapping
    stationary : bool
    weights : Weights
    bounds : mapping, optional
    N : int
    """
    kw = dict(weights=weights, bounds=bounds or PI_BOUNDS)
    if not stationary:
        kw["N"] = N
    return paper.pi_problem(_new(scenario), twin_params, stationary, **kw)
