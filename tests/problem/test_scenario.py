"""Tests of design.problem.scenario.Scenario and design.paper's scenarios.

References: the profiles against the road generator driven by
numpy.random.default_rng(seed) directly; the sweep columns against the field
values; validation messages naming the field.
"""

import pickle

import numpy as np
import pytest

from design.paper import (DESIGN_VARIABLES, PAPER_TABLES, PI_BOUNDS, RANDOM, STEP,
                          TABLE5_BOUNDS, TABLE6, TABLE7, TABLE8, WEIGHTS)
from design.problem.scenario import Scenario
from models.road import RandomRoad, RoadProfile, StepRoad


def test_profiles_are_the_seeded_roads():
    sc = RANDOM.replace(horizon=2.0, seeds=(3, 4), road_class="e", speed=10.0)
    assert sc.road_class == "E"
    prof = sc.profiles()
    assert all(isinstance(p, RoadProfile) for p in prof)
    for p, s in zip(prof, (3, 4)):
        ref = RandomRoad("E", 10.0).profile(sc.dt, 2.0, np.random.default_rng(s))
        np.testing.assert_array_equal(p.values, ref)
        assert p.samples == 2000 and len(p) == 2001 and p.dt == sc.dt
        np.testing.assert_allclose(p.time, np.arange(2001) * sc.dt, rtol=1e-15)
    step = STEP.profiles()[0]
    np.testing.assert_array_equal(step.values, StepRoad(STEP.height, STEP.step_time)
                                  .profile(STEP.dt, STEP.horizon))
    # between the samples: the random road linear, the step held (models.road)
    assert [p.hold for p in prof] == ["linear", "linear"] and step.hold == "zero"


def test_per_seed_columns_and_label():
    sc = RANDOM.replace(seeds=(1, 2, 5))
    parts = sc.per_seed()
    assert [p.seed for p in parts] == [1, 2, 5]
    assert all(p.replace(seeds=sc.seeds) == sc for p in parts)
    cols = parts[2].columns()
    assert tuple(cols) == Scenario.COLUMNS
    assert cols["seed"] == 5 and cols["speed"] == RANDOM.speed and cols["road"] == "random"
    assert parts[0].label == f"random D {RANDOM.speed:g} m/s seed 1"
    with pytest.raises(ValueError, match="per_seed"):
        sc.seed
    assert STEP.per_seed() == [STEP]
    assert pickle.loads(pickle.dumps(sc)) == sc


@pytest.mark.parametrize("bad, match", [
    (dict(road="bumpy"), "Scenario.road"),
    (dict(seeds=()), "at least one seed"),
    (dict(seeds=(1, -2)), "integer >= 0"),
    (dict(horizon=1.0005), "integer multiple of dt"),
    (dict(road_class="Z"), "road_class"),
    (dict(speed=-1.0), "speed"),
    (dict(window=(2.0, 1.0)), "window"),
    (dict(road="step", step_time=30.0), "beyond"),
    (dict(colour="red"), "unknown field"),
])
def test_validation_names_the_field(bad, match):
    with pytest.raises(ValueError, match=match):
        RANDOM.replace(**bad)


def test_default_horizon_by_road_and_int_seed():
    assert Scenario().horizon > Scenario("step").horizon
    assert Scenario(seeds=3).seeds == (3,)
    assert Scenario(window=(1, 2)).window == (1.0, 2.0)


def test_paper_tables_are_consistent():
    # the paper's optima lie within its bounds, the weights are convex
    for table in (TABLE6, TABLE7):
        assert tuple(table) == DESIGN_VARIABLES
        for v, (initial, optimum) in table.items():
            lo, hi = TABLE5_BOUNDS[v]
            assert lo <= optimum <= hi
    for gain, values in TABLE8.items():
        assert all(PI_BOUNDS[gain][0] <= x <= PI_BOUNDS[gain][1] for x in values)
    assert PAPER_TABLES["table6_random"] is TABLE6
    assert WEIGHTS.acc + WEIGHTS.dtl + WEIGHTS.sws == pytest.approx(1.0, rel=1e-15)
