"""Which twin-accumulator design is optimal on the class-D random road, and do the ES and IPOPT agree?

The paper (Table 6) optimises the twin-accumulator quarter car on an ISO 8608
class-D random road at 20 m/s with an evolution strategy, for
``J = 0.5 ACC + 0.45 DTL + 0.05 SWS`` (each criterion an RMS value
normalised by the passive car of Table 3 on the same road; ACC the ISO 2631-1
Wk-weighted body acceleration) within the Table 5 bounds, and reports
``c1 = 900, k1 = 15000, c2 = 900, k2 = 18801``. This study repeats that
optimisation and cross-checks it:

* the road: ``--road-seeds K`` realisations (seeds 1..K, the profiles of
  ``simulate.py --road-seed``), 20 s at 1 ms, simulated from a sample of the
  stationary distribution (``--start rest``: from rest); with several the
  cost is the mean of the per-road costs (common random numbers: every
  design sees the same roads);
* the ES: separate runs of 5, 10 and ``--max-generations`` (50) generations, a
  (4, 24)-ES with self-adapted step sizes started from Table 3, all with the
  same ``--seed``, so ``--max-generations 5`` reproduces the 5-generation run (the
  report checks that each shorter run repeats the first generations of the
  longest one);
* IPOPT on the multiple-shooting NLP of the same simulated cost
  (``--shooting`` intervals), once from Table 3 and once from the ES
  optimum, and IPOPT on the exact stationary cost (Lyapunov equation: the
  expectation over all road realisations), whose optimum is evaluated on the
  simulated cost too;
* the paper's reported optimum evaluated on our cost (row ``paper``).

ES and IPOPT must agree (design.optimize.methods.agreement: cost to 1e-3 relative,
design to 1 % of each bound range); where they do not, the report gives the
cost along the worst variable between the two optima.

Outputs in ``--out`` (default ``results/``): ``optimize_random.csv`` (one
row per method: ``initial``, ``paper``, ``es_5``, ``es_10``, ``es``,
``ipopt``, ``ipopt_from_es``, ``ipopt_stationary``; the design, ``cost``,
criteria in SI units, ``nfev``, ... and ``cost_stationary``,
the expected cost of that design), ``optimize_random_es_history.csv`` (every
generation of every ES run, ``run`` = its generation budget),
``optimize_random_table.md`` (Table 6 with our columns, the criteria, the
cost, the verdicts), ``optimize_random_agreement.csv``,
``optimize_random_convergence.png`` with its data
``optimize_random_convergence.csv`` (the horizontal lines of the plot are the
``cost`` of rows ``initial``, ``paper`` and ``ipopt`` of the results CSV),
``optimize_random_inputs.json`` (every input: flags, seeds, weights,
bounds, software versions) and ``optimize_random_timing.json`` (the wall
times, the only file a rerun does not reproduce byte for byte).

Examples, from the project root::

    python studies/optimize_random.py
    python studies/optimize_random.py --max-generations 5 --no-ipopt
    python studies/optimize_random.py --road-seeds 3 --fix k1=15000
    python studies/optimize_random.py --quick --out quick_results

Bad arguments give a one-line error on stderr and exit code 2.
"""

import sys
from pathlib import Path

from design.study import cli
from studies import _crosscheck as crosscheck


START = {"stationary": "a stationary sample (--start)", "rest": "rest (--start rest)"}
"""How the report names the start."""

RESULTS = Path(__file__).resolve().parents[1] / "results"
"""The default output folder, ``results/`` of the project."""


def add_road(group):
    """The road's flags: the ISO 8608 road and its realisations."""
    cli.add_random_road(group)
    cli.flag(group, "--road-seeds", default=1)


def setup(args, settings):
    """The road: ``(scenario, scenario_text, info, title)`` (:func:`crosscheck.run`)."""
    # The road realisations: the simulated cost is their mean (common random numbers).
    seeds = tuple(range(1, args.road_seeds + 1))
    scenario = cli.random_scenario(args, seeds, settings["horizon"], settings["dt"])
    road = scenario.road_model()
    scenario_text = (f"ISO 8608 class {road.road_class} random road at {road.speed:g} m/s, "
                     f"f0 = {road.f0:g} Hz, {len(seeds)} realisation(s) (seeds "
                     f"{', '.join(map(str, seeds))}), {settings['horizon']:g} s at "
                     f"dt = {settings['dt']:g} s from {START[scenario.start]}, RK4.")
    info = {"kind": "random", "road_class": road.road_class, "speed": road.speed,
            "f0": road.f0, "n0": road.n0, "road_seeds": list(seeds),
            "road_generator": "numpy.random.default_rng(seed), models.road.RandomRoad.profile",
            "horizon": settings["horizon"], "dt": settings["dt"], "integrator": "rk4",
            "start": scenario.start}
    title = (f"Twin-accumulator optimum on the class-{road.road_class} random road "
             f"({road.speed:g} m/s), cf. paper Table 6")
    return scenario, scenario_text, info, title


main, build_parser = crosscheck.entry(
    "random", "Optimise the twin-accumulator suspension on an ISO 8608 random road (paper "
    "Table 6) with the evolution strategy, cross-checked by IPOPT.",
    "random road (ISO 8608, paper eq. 10)", add_road, setup, RESULTS)
"""``main(argv=None)``: run the command line ``argv``; return the exit code."""

if __name__ == "__main__":
    sys.exit(main())
