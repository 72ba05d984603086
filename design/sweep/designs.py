"""Design tables and scenario lists of a sweep: :func:`grid` (full factorial, first
variable slowest), :func:`latin_hypercube` (one sample per stratum and dimension,
seeded), :func:`scenario_grid`; and the design problem of one scenario.
"""

import itertools
import math

import numpy as np
import pandas as pd

from design.problem.box import check_box, is_integer
from design.paper import TABLE5_BOUNDS
from design.problem.problem import design_problem
from design.problem.scenario import Scenario
from design.evaluate.sizes import MAX_DESIGNS, check_size

__all__ = ["grid", "latin_hypercube", "scenario_grid", "check_scenarios", "scenario_problem"]


# ======================================================================= designs

def _box(bounds):
    """``{name: (lo, hi)}`` as floats, validated (:func:`design.problem.box.check_box`)."""
    if not isinstance(bounds, dict) or not bounds:
        raise ValueError("bounds: give a non-empty mapping {name: (lower, upper)}")
    return {str(name): tuple(map(float, b)) for name, b in zip(bounds, check_box(bounds))}


def grid(bounds, sizes):
    """Full-factorial grid over ``bounds``.

    Parameters
    ----------
    bounds : dict
        ``{name: (lower, upper)}``; the column order of the result.
    sizes : int or dict
        Points per variable (the same for all, or ``{name: size}`` for every
        name of ``bounds``). ``size >= 2`` spans ``[lower, upper]`` evenly,
        both ends included; ``size = 1`` is the midpoint.

    Returns
    -------
    pandas.DataFrame
        ``prod(sizes)`` rows, the first variable varying slowest.
    """
    box = _box(bounds)
    if is_integer(sizes):
        sizes = dict.fromkeys(box, sizes)
    if not isinstance(sizes, dict) or set(sizes) != set(box):
        raise ValueError(f"sizes: give one int or {{name: int}} for every variable "
                         f"of the bounds ({', '.join(box)})")
    axes = []
    for name, (lo, hi) in box.items():
        n = sizes[name]
        if not (is_integer(n) and n >= 1):
            raise ValueError(f"grid size of {name} = {n!r}: it must be an integer >= 1")
        axes.append(np.linspace(lo, hi, n) if n > 1 else np.array([0.5 * (lo + hi)]))
    check_size(math.prod(float(len(a)) for a in axes), MAX_DESIGNS, "designs of the grid",
               "fewer points per variable or fewer variables")
    mesh = np.meshgrid(*axes, indexing="ij")
    return pd.DataFrame({name: m.ravel() for name, m in zip(box, mesh)})


def latin_hypercube(bounds, n, rng):
    """Latin hypercube sample: ``n`` designs, one per stratum in every dimension.

    Each variable's range is cut into ``n`` equal strata; every stratum holds
    exactly one design, at a uniform position inside it, and the strata are
    paired across variables by independent random permutations.

    Parameters
    ----------
    bounds : dict
        ``{name: (lower, upper)}``.
    n : int
        Number of designs, ``>= 1``.
    rng : numpy.random.Generator or int
        Source of randomness (an int seeds ``numpy.random.default_rng``); the
        same seed gives the same sample.

    Returns
    -------
    pandas.DataFrame
        ``n`` rows, one column per variable.
    """
    box = _box(bounds)
    if not (is_integer(n) and n >= 1):
        raise ValueError(f"latin_hypercube: n = {n!r} designs must be an integer >= 1")
    check_size(n, MAX_DESIGNS, "designs of the Latin hypercube", "ask for fewer designs")
    if is_integer(rng):
        rng = np.random.default_rng(int(rng))
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy.random.Generator or an int seed, got {rng!r}")
    cols = {}
    for name, (lo, hi) in box.items():
        u = (rng.permutation(n) + rng.random(n)) / n
        cols[name] = lo + (hi - lo) * u
    return pd.DataFrame(cols)


# ===================================================================== scenarios

def scenario_grid(**fields_):
    """Every combination of the given one-seed :class:`~design.problem.scenario.Scenario` fields.

    A field given as a list, tuple, range or array is varied; anything else
    (a string, a number) is fixed; ``seed`` gives the seed of each scenario.
    The first field varies slowest::

        scenario_grid(speed=(10, 20, 30), seed=range(1, 5), horizon=10.0)

    Parameters
    ----------
    **fields_
        Scenario fields (:attr:`Scenario.COLUMNS` and ``window``).
    """
    allowed = Scenario.COLUMNS + ("window",)
    unknown = sorted(set(fields_) - set(allowed))
    if unknown:
        raise ValueError(f"scenario_grid: unknown field(s) {', '.join(unknown)}; "
                         f"choose from {', '.join(allowed)}")
    names = list(fields_)
    values = [list(v) if isinstance(v, (list, tuple, range, np.ndarray)) and k != "window"
              else [v] for k, v in fields_.items()]
    out = []
    for combo in itertools.product(*values):
        kw = dict(zip(names, combo))
        kw["seeds"] = (kw.pop("seed", 1),)
        out.append(Scenario(**kw))
    return out


def check_scenarios(scenarios, stationary):
    """One-seed scenarios: a scenario with several seeds counts as one per seed."""
    if isinstance(scenarios, Scenario):
        scenarios = [scenarios]
    scenarios = list(scenarios)
    if not scenarios:
        raise ValueError("give at least one Scenario")
    out = []
    for s in scenarios:
        if not isinstance(s, Scenario):
            raise TypeError(f"scenarios must be design.problem.scenario.Scenario instances, got {s!r}")
        if stationary and s.road != "random":
            raise ValueError("stationary=True needs random-road scenarios (the step "
                             "response has no stationary state)")
        out.extend(s.per_seed())
    return out


def scenario_problem(scenario, model, variables, bounds, params, weights, stationary,
                      threads=2, reference_params=None):
    """The design problem of ``model`` on one scenario (stationary: its random road).

    Parameters
    ----------
    scenario : design.problem.scenario.Scenario
    model : models.Model
    variables, bounds, params, weights
        As for :class:`~design.problem.problem.Problem` (``bounds`` None: Table 5).
    stationary : bool
        The exact stationary problem instead of simulations.
    threads : int
        Threads of the batched time-domain evaluations.
    reference_params : PassiveParameters, optional
        The passive car that normalises the cost (None: Table 3's).
    """
    kw = dict(variables=variables, bounds=bounds or TABLE5_BOUNDS, params=params,
              weights=weights, reference_params=reference_params)
    return design_problem(model, scenario, stationary, {"threads": threads}, **kw)


