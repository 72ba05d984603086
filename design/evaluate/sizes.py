"""The largest sizes the library accepts, each checked before anything is allocated.

Every size a user gives is refused above its limit with a ``ValueError`` that
names the size, the limit and the fix; the command line (``design.study.cli``)
reuses these checks, so a script and a study refuse the same inputs.

==================  ===========================  ======================================
size                limit                        why
==================  ===========================  ======================================
samples             :data:`MAX_SAMPLES`          ``horizon / dt`` of one simulation:
                                                 about 2 GB of histories
road samples        :data:`MAX_ROAD_SAMPLES`     samples times road seeds of one
                                                 scenario: the profiles, 800 MB
substeps ``M``      :data:`MAX_SUBSTEPS`         RK4 steps per sample, expanded
                                                 symbolically (a graph of ``M`` steps)
designs             :data:`MAX_DESIGNS`          of a sweep: its design table, 320 MB
front points        :data:`MAX_FRONT_POINTS`     one IPOPT solve (or MOES member) each:
                                                 every front (:mod:`design.fronts`)
population          :data:`MAX_POPULATION`       designs an evolution strategy
                                                 evaluates and holds per generation
hypervolume points  :data:`MAX_HYPERVOLUME_3D`   of three objectives: its time grows
                                                 as their square in the worst order
simulated samples   :data:`MAX_SWEEP_SAMPLES`    designs x road seeds x samples of a
                                                 sweep: its time (:func:`check_sweep`)
workers             :func:`max_workers`          local Dask processes: 4 per CPU
network elements    :data:`MAX_ELEMENTS`         of a strut (:mod:`models.network`)
network nesting     :data:`MAX_DEPTH`            series / parallel levels, parentheses
structures          :data:`MAX_STRUCTURES`       networks enumerated at once
==================  ===========================  ======================================

Each is checked where the size is used, so a script that calls the function
directly meets the same limit as a study.
"""

import os

from models.network import MAX_DEPTH, MAX_ELEMENTS
from models.structures import MAX_STRUCTURES
from models.road import MAX_SAMPLES, check_samples

__all__ = ["MAX_SAMPLES", "MAX_ROAD_SAMPLES", "MAX_SUBSTEPS", "MAX_DESIGNS",
           "MAX_FRONT_POINTS", "MAX_POPULATION", "MAX_HYPERVOLUME_3D", "MAX_SWEEP_SAMPLES",
           "MAX_ELEMENTS", "MAX_DEPTH", "MAX_STRUCTURES", "max_workers", "check_size",
           "check_samples", "check_sweep"]

MAX_ROAD_SAMPLES = 100_000_000
"""Largest number of road samples of one scenario, over all its seeds (the
profiles are held at once: 800 MB)."""
MAX_SUBSTEPS = 1000
"""Largest number ``M`` of integrator steps per sample: each is expanded
into the symbolic step, so the graph grows with ``M``."""
MAX_DESIGNS = 10_000_000
"""Largest number of designs of a sweep (its design table alone is 320 MB)."""
MAX_FRONT_POINTS = 10_000
"""Largest number of points of a Pareto front (one IPOPT solve each), and the largest
population of the multi-objective ES (sorted by dominance every generation)."""
MAX_POPULATION = 100_000
"""Largest number of designs an evolution strategy evaluates per generation (its
offspring ``lam``; they are held, with their step sizes, and evaluated in one batch)."""
MAX_HYPERVOLUME_3D = 50_000
"""Largest number of points of a three-objective hypervolume (20,000 take well
under a second, but points that each enter the staircase at its front make the
sweep quadratic: 100,000 such points take about 40 s)."""


MAX_SWEEP_SAMPLES = 10**11
"""Largest number of simulated samples of one sweep (designs x road seeds x
samples per road): about 3 hours at :data:`NS_PER_SAMPLE`; split a larger
sweep into runs (each resumes from its file) or shorten the horizon."""

NS_PER_SAMPLE = 110
"""Time of one simulated sample of one design in a sweep, ns: the basis of
the estimate in :func:`check_sweep`'s message (measured: ``sweep.py --lhs
200000 --horizon 20`` ran at 458 designs/s, 20 000 samples each, on the
2-core development machine shared with other jobs)."""


def check_sweep(n_designs, scenarios):
    """The simulated samples of a sweep of ``n_designs`` over ``scenarios``,
    or ValueError above :data:`MAX_SWEEP_SAMPLES` (with the time estimate).

    Parameters
    ----------
    n_designs : int
        Designs of the sweep.
    scenarios : sequence of design.problem.scenario.Scenario
        Each simulated for every one of its road seeds.

    Returns
    -------
    float
        Designs x seeds x samples, summed over the scenarios.
    """
    total = float(n_designs) * sum(len(s.seeds) * round(s.horizon / s.dt) for s in scenarios)
    minutes = total * NS_PER_SAMPLE * 1e-9 / 60
    check_size(total, MAX_SWEEP_SAMPLES, f"simulated samples of the sweep ({n_designs:,} "
               f"designs x road seeds x samples; about {minutes:,.0f} min at "
               f"{NS_PER_SAMPLE} ns each)", "sweep fewer designs, seeds or a shorter "
               "horizon per run (a run resumes from its file)")
    return total


def max_workers():
    """Largest number of local worker processes: 4 per CPU (at least 8)."""
    return max(8, 4 * (os.cpu_count() or 1))


def check_size(value, limit, what, fix):
    """``int(value)``, or ValueError if it is above ``limit``.

    Parameters
    ----------
    value : int or float
        The size asked for (a float for a product that may be huge).
    limit : int
        The largest allowed.
    what : str
        What the size counts, named in the message.
    fix : str
        How to ask for less.

    Raises
    ------
    ValueError
        ``value > limit``; the message gives both.
    """
    if not value <= limit:
        raise ValueError(f"{what}: {value:,.0f}, more than the limit of {limit:,}: {fix}")
    return int(value)
