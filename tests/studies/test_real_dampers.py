"""studies/real_dampers.py, and the optimal curve from the ES and from IPOPT.

References: the events rebuilt here from their shapes and simulated again
(models.events, MultipleShooting's symbolic path) for the equal-travel
limits and the shock measures (numpy on the histories); the written curves
against the laws' rules (through zero, monotone); the stops' gaps; the ES
against IPOPT from another start on the same problem.
"""

import json

import numpy as np
import pandas as pd
import pytest

from _study import load_study
from design.evaluate.criteria import shock_measures
from design.optimize import agreement, minimize
from design.paper import WEIGHTS
from design.problem.problem import TimeDomainProblem
from models.events import Kerb, Pothole, event_profile
from models.tabulated import STOP_DEFAULTS, DamperCurve
from models.vehicles import vehicle

ARGS = ["--quick", "--quiet"]


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("real_dampers")
    mod = load_study("real_dampers")
    assert mod.main(ARGS + ["--out", str(out)]) == 0
    return mod, out, pd.read_csv(out / "real_dampers.csv")


def test_nested_spaces_at_equal_travel(study):
    mod, _, frame = study
    es = frame[frame.method == "es"]
    assert len(es) == 2 * 2 * 3  # road sets x stops x spaces
    for _, f in es.groupby(["road", "stops"]):
        f = f.set_index("space")
        assert f.loc["digressive", "cost"] <= f.loc["asymmetric", "cost"] <= \
            f.loc["linear", "cost"] * (1 + 1e-12)
        travel = mod.TRAVEL[f.road.iloc[0]]
        for sp in ("asymmetric", "digressive"):
            assert f.loc[sp, travel] <= f.loc["linear", travel] * (1 + 2e-9)
    assert set(frame[frame.method == "ipopt"].space) == {"digressive"}


def test_event_rows_simulated_again(study):
    """The written optimum, rebuilt from the CSV, on the events rebuilt from their shapes."""
    mod, out, frame = study
    events = pd.read_csv(out / "real_dampers_runs.csv")
    inputs = json.loads((out / "real_dampers_inputs.json").read_text())
    car = vehicle("compact")
    r = frame[(frame.method == "es") & (frame.road == "events") & frame.stops
              & (frame.space == "digressive")].iloc[0]
    model = mod._car("digressive", car, inputs["knee"], True)
    p = model.p(cb1=r.cb1, cb2=r.cb2, cr1=r.cr1, cr2=r.cr2)
    from design.evaluate.shooting import MultipleShooting
    peaks = []
    for name, ev in (("pothole", Pothole(0.04, 0.6)), ("kerb", Kerb(-0.08))):
        speed = inputs["events"][name][3]
        road = event_profile(ev, speed, 2e-3, 3.0, 0.5, 0.3)
        h = MultipleShooting(model, road.samples, road.dt, jit=False, fast=False).run(
            road, p).history
        row = events[(events.space == "digressive") & events.stops
                     & (events.profile == name)].iloc[0]
        shock = shock_measures(h["acc_wk"].to_numpy(), 2e-3)
        for k in ("vdv", "mtvv", "crest_factor"):
            assert row[k] == pytest.approx(shock[k], rel=1e-9), k
        peaks.append(np.abs(h["travel"]).max())
        gap = STOP_DEFAULTS["bump"].gap
        quiet = (h["travel"] < gap - 2e-3) & (h["travel"] > -STOP_DEFAULTS["rebound"].gap + 2e-3)
        assert np.all(h["kstop_force"][quiet] == 0)
    assert np.mean(peaks) == pytest.approx(r.travel_peak, rel=1e-9)
    assert row["additional_methods"] in (0.0, 1.0)


def test_curves_pass_through_zero_and_rise(study):
    _, out, _ = study
    curves = pd.read_csv(out / "real_dampers_curves.csv")
    for _, c in curves.groupby(["road", "stops", "space"]):
        F, v = c.force.to_numpy(), c.velocity.to_numpy()
        assert np.all(np.diff(F) > 0)
        assert F[np.argmin(np.abs(v))] == pytest.approx(0.0, abs=1e-9)
    page = (out / "real_dampers.html").read_text()
    assert "gain over" in page or "better at equal travel" in page


@pytest.mark.parametrize("rows, message", [
    ("distance,elevation\n" + "".join(f"{0.1 * i:.1f},0\n" for i in list(range(10)) +
                                      list(range(12, 40))), "a gap"),
    ("distance,elevation\n" + "".join(f"{0.1 * i:.1f},{'nan' if i == 5 else 0}\n"
                                      for i in range(40)), "not finite"),
    ("distance,elevation\n" + "".join(f"{0.1 * i:.1f},0\n" for i in [0, 1, 2, 2] +
                                      list(range(3, 40))), "repeated"),
    ("distance,elevation\n" + "".join(f"{0.1 * i:.1f},0\n" for i in [0, 2, 1] +
                                      list(range(3, 40))), "unsorted"),
    ("distance,elevation\n" + "".join(f"{0.25 * i},{15 * np.sin(i)}\n" for i in range(400)),
     "metres"),
])
def test_bad_profile_exit_2_nothing_written(rows, message, tmp_path, capsys):
    path = tmp_path / "road.csv"
    path.write_text(rows)
    out = tmp_path / "out"
    assert load_study("real_dampers").main(ARGS + ["--profile", str(path), "--out",
                                                   str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
    assert not out.exists()


@pytest.mark.parametrize("event, message", [("kerb:0.35:0:3", "cannot follow"),
                                            ("hump:0.5:3.66:8", "cannot follow"),
                                            ("wall:0.1:1:5", "NAME:HEIGHT"),
                                            ("pothole:0.05:0.6:-3", "speed")])
def test_bad_event_exit_2_nothing_written(event, message, tmp_path, capsys):
    out = tmp_path / "out"
    assert load_study("real_dampers").main(ARGS + ["--event", event, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
    assert not out.exists()


def test_es_and_ipopt_find_the_same_curve():
    """A digressive, asymmetric curve on a pothole: the ES and IPOPT (from the linear
    reference, not from the ES) agree on the optimum."""
    car = vehicle("compact")
    d = DamperCurve((0.1,), (car.c1,) * 2, (0.1,), (car.c1,) * 2)
    from models.tabulated import tabulated_car
    model = tabulated_car(d, vehicle=car)
    road = event_profile(Pothole(0.04, 0.6), 40 / 3.6, 2e-3, 1.2, 0.3)
    V = ("cb1", "cb2", "cr1", "cr2")
    prob = TimeDomainProblem(model, [road], dt=2e-3, variables=V, weights=WEIGHTS,
                             bounds={v: (0.2 * car.c1, 4 * car.c1) for v in V},
                             params=model.defaults, reference_params=car.passive(), N=2)
    es = minimize(prob, "es", max_generations=50, seed=1)
    ip = minimize(prob, "ipopt", max_iter=40)
    verdict = agreement(prob, es, ip)
    assert verdict["agree"], verdict["verdict"]
