"""design.problem.design_problem (the stationary or the time-domain problem) and
cli.random_scenario (the random road of the shared flags)."""

import argparse

import numpy as np

from design.paper import RANDOM, TABLE5_BOUNDS, WEIGHTS
from design.problem import StationaryProblem, TimeDomainProblem, design_problem
from design.evaluate import Stationary
from design.study import cli
from models import twin
from models.road import RandomRoad

KW = dict(variables=tuple(TABLE5_BOUNDS), bounds=TABLE5_BOUNDS, weights=WEIGHTS)


def test_the_stationary_problem_is_the_lyapunov_evaluator():
    problem = design_problem(twin(), RANDOM, True, {"N": 5}, **KW)  # N: time domain only
    assert isinstance(problem, StationaryProblem)
    x = np.array([1000.0, 15000.0, 1000.0, 15000.0])
    model = twin()
    # the independent path: the stationary evaluator on the road of the scenario
    ref = Stationary(model, RandomRoad("D", 20.0)).criteria(model.p())
    assert np.isclose(problem.evaluate(x[None, :]).iloc[0]["dtl_rms"], ref["dtl_rms"],
                      rtol=1e-12)


def test_the_time_domain_problem_takes_the_simulation_keywords():
    problem = design_problem(twin(), RANDOM.replace(horizon=0.2), False, {"N": 4, "M": 2}, **KW)
    assert isinstance(problem, TimeDomainProblem)
    assert (problem.evaluator.N, problem.evaluator.M) == (4, 2)


def test_random_scenario_reads_the_road_flags():
    p = argparse.ArgumentParser()
    cli.add_random_road(p)
    args = p.parse_args(["--class", "c", "--speed", "15", "--f0", "0.1", "--start", "rest"])
    s = cli.random_scenario(args, (1, 2), 2.0, 2e-3)
    assert (s.road, s.road_class, s.speed, s.f0, s.seeds, s.horizon, s.dt, s.start) == \
        ("random", "C", 15.0, 0.1, (1, 2), 2.0, 2e-3, "rest")
    bare = argparse.Namespace(road_class="D", speed=20.0)   # a study without --f0, --start
    s = cli.random_scenario(bare)
    assert (s.f0, s.start, s.seeds) == (0.0, "stationary", (1,))
