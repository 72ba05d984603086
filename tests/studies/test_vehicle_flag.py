"""The shared ``--vehicle`` flag (design.study.cli.add_vehicle) on simulate.py,
pareto.py and optimize_random.py: the default is unchanged, a vehicle changes
the masses, the tyre and the cost's reference car, checked by closed forms."""
import contextlib
import io
import json
import math

import numpy as np
import pandas as pd
import pytest

from design.evaluate.closed_form import passive_variances, road_intensity
from design.evaluate.stationary import Stationary
from design.study import cli
from models import passive, twin
from models.road import RandomRoad
from models.vehicles import VEHICLES, vehicle

from _study import load_study

simulate = load_study("simulate")
pareto = load_study("pareto")
optimize_random = load_study("optimize_random")
Q = road_intensity(RandomRoad())


def call(module, argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = module.main([str(a) for a in argv])
    return code, out.getvalue(), err.getvalue()


def test_one_flag_declared_once():
    """Every study parses --vehicle with the same choices and help, and without the
    flag the namespace has no vehicle (so recorded flags are unchanged)."""
    helps = set()
    for module in (simulate, pareto, optimize_random):
        parser = module.build_parser()
        action = next(a for a in parser._actions if "--vehicle" in a.option_strings)
        assert tuple(action.choices) == tuple(VEHICLES)
        helps.add(action.help)
        assert not hasattr(parser.parse_args([]), "vehicle")
        assert cli.vehicle_of(parser.parse_args([])) is vehicle("table3")
    assert len(helps) == 1


def test_simulate_on_a_vehicle_matches_the_closed_form():
    code, out, _ = call(simulate, ["--model", "passive", "--stationary", "--json",
                                   "--vehicle", "compact"])
    assert code == 0
    crit = json.loads(out)["criteria"]
    v = vehicle("compact")
    var = passive_variances(v.c1, v.k1, v.ms, v.mu, v.kt, Q)
    assert crit["acc_rms"] == pytest.approx(math.sqrt(var["acc"]), rel=1e-9)
    assert crit["dtl_rms"] == pytest.approx(math.sqrt(var["dtl"]), rel=1e-9)
    assert crit["sws_rms"] == pytest.approx(math.sqrt(var["sws"]), rel=1e-9)
    # Table 3 named explicitly gives the default run's report
    plain, named = (call(simulate, ["--model", "twin", "--stationary", "--json", *extra])[1]
                    for extra in ([], ["--vehicle", "table3"]))
    assert json.loads(plain)["criteria"] == json.loads(named)["criteria"]


def test_simulate_refuses_an_unknown_vehicle():
    code, _, err = call(simulate, ["--vehicle", "tractor"])
    assert code == 2 and "invalid choice" in err and err.count("\n") == 1


PARETO = ["--model", "passive", "--objectives", "acc_rms", "dtl_rms", "--method", "ipopt",
          "--quick", "--quiet"]


def test_pareto_default_vehicle_is_byte_identical(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    assert call(pareto, [*PARETO, "--out", a])[0] == 0
    assert call(pareto, [*PARETO, "--vehicle", "table3", "--out", b])[0] == 0
    for name in ("pareto_passive.csv", "pareto_passive_designs.csv"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    assert "vehicle" not in json.loads((a / "pareto_passive_inputs.json").read_text())


def test_pareto_on_a_vehicle_uses_its_body_and_its_reference(tmp_path):
    assert call(pareto, [*PARETO, "--vehicle", "compact", "--out", tmp_path])[0] == 0
    fr = pd.read_csv(tmp_path / "pareto_passive.csv")
    v = vehicle("compact")
    var = passive_variances(fr["c1"].to_numpy(), fr["k1"].to_numpy(), v.ms, v.mu, v.kt, Q)
    np.testing.assert_allclose(fr["acc_rms"], np.sqrt(var["acc"]), rtol=1e-8)
    np.testing.assert_allclose(fr["dtl_rms"], np.sqrt(var["dtl"]), rtol=1e-8)
    # cost = 0.5 wk/wk_ref + 0.45 dtl/dtl_ref + 0.05 sws/sws_ref with the vehicle's own
    # reference car (closed form for dtl and sws); wk_ref from the first row fits all rows
    ref = passive_variances(v.c1, v.k1, v.ms, v.mu, v.kt, Q)
    rest = 0.45 * fr["dtl_rms"] / math.sqrt(ref["dtl"]) + 0.05 * fr["sws_rms"] / math.sqrt(
        ref["sws"])
    wk_ref = 0.5 * fr["acc_wk_rms"].iloc[0] / (fr["cost"].iloc[0] - rest.iloc[0])
    np.testing.assert_allclose(fr["cost"], 0.5 * fr["acc_wk_rms"] / wk_ref + rest, rtol=1e-8)
    inputs = json.loads((tmp_path / "pareto_passive_inputs.json").read_text())
    assert inputs["vehicle"]["name"] == "compact" and inputs["params"]["kt"] == v.kt


def test_optimize_random_on_the_stiff_tyre(tmp_path):
    """Table 3 with a 200 kN/m tyre: the stationary cost of the Table 3 twin, normalised
    by the passive car on the same tyre, from the stationary evaluator run here."""
    code, _, err = call(optimize_random, ["--quick", "--no-ipopt", "--quiet", "--max-generations",
                                          "2", "--vehicle", "table3_stiff_tyre", "--out",
                                          tmp_path])
    assert code == 0, err
    fr = pd.read_csv(tmp_path / "optimize_random.csv").set_index("method")
    v = vehicle("table3_stiff_tyre")
    crit = Stationary(twin(), RandomRoad()).criteria(twin().p(v.twin()))
    ref = passive_variances(v.c1, v.k1, v.ms, v.mu, v.kt, Q)
    ref_wk = Stationary(passive(), RandomRoad()).criteria(passive().p(v.passive()))["acc_wk_rms"]
    J = (0.5 * crit["acc_wk_rms"] / ref_wk + 0.45 * crit["dtl_rms"] / math.sqrt(ref["dtl"])
         + 0.05 * crit["sws_rms"] / math.sqrt(ref["sws"]))
    assert fr.loc["initial", "cost_stationary"] == pytest.approx(J, rel=1e-6)
    inputs = json.loads((tmp_path / "optimize_random_inputs.json").read_text())
    assert inputs["vehicle"]["kt"] == 200e3 and inputs["flags"]["vehicle"] == "table3_stiff_tyre"


# ---------------------------------------------------------------- every study that simulates a car

COMPACT = {"ms": 280.0, "mu": 35.0, "kt": 180e3}
"""The compact car of models/vehicles.py's table, typed here."""
STUDIES = ("simulate", "optimize_random", "optimize_step", "pareto", "limits", "codesign",
           "tune_pi", "sweep", "robust_design", "nonlinear")


@pytest.mark.parametrize("name", STUDIES)
def test_every_car_study_takes_the_vehicle(name):
    parser = load_study(name).build_parser()
    action = next(a for a in parser._actions if "--vehicle" in a.option_strings)
    assert tuple(action.choices) == tuple(VEHICLES)
    assert not hasattr(parser.parse_args([]), "vehicle")  # the default: Table 3, unrecorded


def test_compare_paper_refuses_a_vehicle_before_any_work(tmp_path):
    code, _, err = call(load_study("compare_paper"), ["--quick", "--vehicle", "compact",
                                                       "--out", tmp_path / "out"])
    assert code == 2 and "Table 3" in err and err.count("\n") == 1
    assert not (tmp_path / "out").exists()


def test_sweep_on_a_vehicle_uses_its_masses_and_reference(tmp_path):
    sweep = load_study("sweep")
    code, _, err = call(sweep, ["--quick", "--quiet", "--stationary", "--vars", "c1", "k2",
                                "--grid", "2", "--optima", "none", "--vehicle", "compact",
                                "--out", tmp_path])
    assert code == 0, err
    fr = pd.read_csv(tmp_path / "sweep.csv")
    g = 9.81
    # ms g / k_static (springs k1 = 15000 and k2 in series) and the 3-sigma tyre-load margin
    k = 1 / (1 / 15000 + 1 / fr["k2"])
    np.testing.assert_allclose(fr["static_sag"], COMPACT["ms"] * g / k, rtol=1e-4)
    np.testing.assert_allclose(fr["tire_load_margin"],
                               (COMPACT["ms"] + COMPACT["mu"]) * g / 3 - fr["dtl_rms"],
                               rtol=1e-4)
    # normalised by the compact car's own passive reference (closed form for dtl, sws)
    v = vehicle("compact")
    ref = passive_variances(v.c1, v.k1, v.ms, v.mu, v.kt, Q)
    ref_wk = Stationary(passive(), RandomRoad()).criteria(passive().p(v.passive()))["acc_wk_rms"]
    J = (0.5 * fr["acc_wk_rms"] / ref_wk + 0.45 * fr["dtl_rms"] / math.sqrt(ref["dtl"])
         + 0.05 * fr["sws_rms"] / math.sqrt(ref["sws"]))
    np.testing.assert_allclose(fr["cost"], J, rtol=1e-8)
    inputs = json.loads((tmp_path / "sweep.json").read_text())["inputs"]
    assert inputs["vehicle"]["name"] == "compact"
    assert {k: inputs["fixed"][k] for k in COMPACT} == COMPACT


def test_codesign_on_a_vehicle_takes_its_limits(tmp_path):
    code, _, err = call(load_study("codesign"), ["--quick", "--quiet", "--vehicle", "compact",
                                                 "--out", tmp_path])
    assert code == 0, err
    fr = pd.read_csv(tmp_path / "codesign.csv")
    v = vehicle("compact")
    ref = passive_variances(v.c1, v.k1, v.ms, v.mu, v.kt, Q)
    assert fr["sws_limit"].iloc[0] == pytest.approx(math.sqrt(ref["sws"]), rel=1e-9)
    sag = COMPACT["ms"] * 9.81 / (v.k1 / 2)  # its reference twin: k1 = k2 = the reference
    assert (fr["static_sag"] <= sag * (1 + 1e-6)).all()
    inputs = json.loads((tmp_path / "codesign_inputs.json").read_text())
    assert inputs["vehicle"]["name"] == "compact"


@pytest.mark.slow
@pytest.mark.parametrize("name, argv, record, params", [
    # the ES alone: what is checked is the vehicle in the record and the parameters
    # (IPOPT on the same NLP with other parameters: tests/studies/test_tune_pi.py)
    ("tune_pi", ["--max-generations", "2", "--methods", "es"], "tune_pi_inputs.json",
     lambda j: j["parameters"]["random"]),
    ("nonlinear", [], "nonlinear.json", lambda j: j["inputs"]["parameters"]),
    ("robust_design", ["--max-generations", "2"], "robust_design.json", None),
])
def test_the_slow_studies_run_on_the_vehicle(tmp_path, name, argv, record, params):
    code, _, err = call(load_study(name), ["--quick", "--quiet", *argv, "--vehicle", "compact",
                                           "--out", tmp_path])
    assert code == 0, err
    j = json.loads((tmp_path / record).read_text())
    inputs = j.get("inputs", j)
    assert inputs["vehicle"]["name"] == "compact"
    if params is not None:
        assert {k: params(j)[k] for k in COMPACT} == COMPACT
