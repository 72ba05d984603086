"""Which twin-accumulator design is optimal for the 0.02 m road step, and do the ES and IPOPT agree?

The paper (Table 7) optimises the twin-accumulator quarter car for a step of
0.02 m at t = 2 s with an evolution strategy, for
``J = 0.5 ACC + 0.45 DTL + 0.05 SWS`` (each criterion an RMS value over the
simulated horizon, normalised by the passive car of Table 3 on the same
step; ACC the ISO 2631-1 Wk-weighted body acceleration) within the Table 5
bounds, and reports ``c1 = 900, k1 = 15000, c2 = 2196, k2 = 40000``. This
study repeats that optimisation and cross-checks it:

* the road: the step of ``--height`` at ``--step-time``, 10 s at 1 ms,
  simulated from rest (the RMS values are over the whole 10 s, so they
  depend on the horizon);
* the ES runs, IPOPT from Table 3 and from the ES optimum, the paper's
  optimum and the agreement verdicts exactly as in ``optimize_random.py``
  (a step has no stationary state: no stationary cost here).

Outputs in ``--out`` (default ``results/``), named as those of
``optimize_random.py`` with the prefix ``optimize_step`` (the table is
Table 7); the wall times in ``optimize_step_timing.json``.

Examples, from the project root::

    python studies/optimize_step.py
    python studies/optimize_step.py --max-generations 10 --no-ipopt
    python studies/optimize_step.py --height 0.05 --fix c1=900
    python studies/optimize_step.py --quick --out quick_results

Bad arguments give a one-line error on stderr and exit code 2.
"""

import sys
from pathlib import Path

from design.study import cli
from studies import _crosscheck as crosscheck

from design.problem.scenario import Scenario
from models.road import StepRoad

RESULTS = Path(__file__).resolve().parents[1] / "results"
"""The default output folder, ``results/`` of the project."""


def setup(args, settings):
    """The road: ``(scenario, scenario_text, info, title)`` (:func:`crosscheck.run`)."""
    road = StepRoad(height=args.height, time=args.step_time)
    scenario = Scenario("step", horizon=settings["horizon"], dt=settings["dt"],
                        height=road.height, step_time=road.time)
    scenario.profiles()  # the step time must lie on the dt grid: checked here
    scenario_text = (f"Step of {road.height:g} m at t = {road.time:g} s, "
                     f"{settings['horizon']:g} s at dt = {settings['dt']:g} s from rest, RK4; "
                     "RMS over the whole horizon.")
    info = {"kind": "step", "height": road.height, "step_time": road.time,
            "horizon": settings["horizon"], "dt": settings["dt"], "integrator": "rk4"}
    title = (f"Twin-accumulator optimum for a {road.height:g} m step at {road.time:g} s, "
             "cf. paper Table 7")
    return scenario, scenario_text, info, title


main, build_parser = crosscheck.entry(
    "step", "Optimise the twin-accumulator suspension for a road step (paper Table 7) with "
    "the evolution strategy, cross-checked by IPOPT.", "step road (paper Fig. 5)",
    cli.add_step_road, setup, RESULTS)
"""``main(argv=None)``: run the command line ``argv``; return the exit code."""

if __name__ == "__main__":
    sys.exit(main())
