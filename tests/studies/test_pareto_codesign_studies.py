"""The Pareto and co-design studies end to end (quick modes), and the shared
--bounds / --objective / --constraint flags: one-line errors, exit code 2."""
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from design.evaluate.closed_form import passive_variances, road_intensity
from design.fronts.dominance import dominates
from models import passive
from models.road import RandomRoad

from _study import load_study

ROOT = Path(__file__).resolve().parents[2]
codesign = load_study("codesign")
pareto_study = load_study("pareto")


def test_pareto_quick_writes_a_non_dominated_feasible_front(tmp_path):
    assert pareto_study.main(["--quick", "--quiet", "--out", str(tmp_path),
                              "--constraint", "sws_rms<=0.03"]) == 0
    fr = pd.read_csv(tmp_path / "pareto_twin.csv")
    assert {"method", "c1", "k1", "c2", "k2", "cost", "feasible", "acc_wk_rms",
            "static_sag", "tire_load_margin"} <= set(fr.columns)
    assert fr["feasible"].all() and np.all(fr["sws_rms"] <= 0.03 * (1 + 1e-6))
    for _, f in fr.groupby("method"):
        F = f[["acc_wk_rms", "dtl_rms"]].to_numpy()
        assert not any(dominates(a, b) for a in F for b in F)
    d = pd.read_csv(tmp_path / "pareto_twin_designs.csv")
    assert list(d["design"]) == ["table3", "table6", "table7", "weighted_cost"]
    # the weighted-cost optimum under the same constraints costs no more than any front point
    assert d.set_index("design").loc["weighted_cost", "cost"] <= fr["cost"].min() * (1 + 1e-9)
    for name in ("pareto_twin.png", "pareto_twin_inputs.json", "pareto_twin_timing.json"):
        assert (tmp_path / name).stat().st_size > 0
    # a rerun reproduces the data files byte for byte
    again = tmp_path / "again"
    assert pareto_study.main(["--quick", "--quiet", "--out", str(again),
                              "--constraint", "sws_rms<=0.03"]) == 0
    for name in ("pareto_twin.csv", "pareto_twin_designs.csv", "pareto_twin_inputs.json"):
        a, b = (tmp_path / name).read_text(), (again / name).read_text()
        if name.endswith(".json"):
            a, b = a.replace(str(tmp_path), ""), b.replace(str(again), "")
        assert a == b, name


def test_pareto_quick_passive_three_objectives(tmp_path):
    assert pareto_study.main(["--model", "passive", "--objectives", "acc_rms", "dtl_rms",
                              "sws_rms", "--method", "ipopt", "--quick", "--quiet",
                              "--out", str(tmp_path)]) == 0
    fr = pd.read_csv(tmp_path / "pareto_passive.csv")
    # each point's criteria equal the closed-form variances of its design
    q = road_intensity(RandomRoad("D", 20.0))
    d = passive().defaults
    v = passive_variances(fr["c1"].to_numpy(), fr["k1"].to_numpy(), d.ms, d.mu, d.kt, q)
    np.testing.assert_allclose(fr["acc_rms"], np.sqrt(v["acc"]), rtol=1e-8)
    np.testing.assert_allclose(fr["sws_rms"], np.sqrt(v["sws"]), rtol=1e-8)


def test_codesign_quick_equal_constraints_and_no_loss(tmp_path):
    assert codesign.main(["--quick", "--quiet", "--out", str(tmp_path)]) == 0
    fr = pd.read_csv(tmp_path / "codesign.csv")
    assert list(fr["design"]) == ["sequential", "simultaneous"]
    # the travel limit is the Table 3 passive car's, from the closed form
    d = passive().defaults
    q = road_intensity(RandomRoad("D", 20.0))
    sws = math.sqrt(passive_variances(d.c1, d.k1, d.ms, d.mu, d.kt, q)["sws"])
    assert fr["sws_limit"].iloc[0] == pytest.approx(sws, rel=1e-9)
    assert np.all(fr["sws_rms"] <= fr["sws_limit"] * (1 + 1e-6))
    assert np.all(fr["fa_rms"] <= fr["fa_limit"] * (1 + 1e-6))
    seq, sim = fr["objective"]
    assert sim <= seq * (1 + 1e-9)            # solved from the sequential design too
    assert fr["gain"].iloc[0] == pytest.approx((seq - sim) / seq)
    assert "simultaneous" in (tmp_path / "codesign.md").read_text()


def run(script, *args):
    return subprocess.run([sys.executable, str(ROOT / "studies" / script), *args],
                          capture_output=True, text=True, cwd=ROOT, timeout=120)


@pytest.mark.parametrize("args, words", [
    (["--constraint", "sws<="], "limit of sws is missing"),
    (["--constraint", "sws_rms<=abc"], "not a number"),
    (["--constraint", "sws_rms<=inf"], "must be finite"),
    (["--constraint", "sws_rms=0.1"], "NAME<=VALUE"),
    (["--constraint", "travel<=0.1"], "unknown criterion"),
    (["--objectives", "acc_wk_rms", "bogus"], "unknown criterion"),
    (["--bounds", "c1=5000:300"], "LO must be < HI for c1"),
    (["--bounds", "c1=nan:300"], "must be finite"),
    (["--bounds", "c1=-100:300"], "c1"),
    (["--bounds", "kp=0:1"], "kp is not a design variable"),
    (["--vars", "c9"], "c9"),
    (["--points", "1"], "must be an integer >= 2"),
    (["--objectives", "acc_wk_rms"], "give two or three"),
    (["--objective", "dtl_rms"], "unrecognized arguments: --objective"),  # once silently ignored
    (["--objectives", "acc_wk_rms", "body_damping", "--method", "ipopt"], "not differentiable"),
])
def test_bad_flags_one_line_exit_2(args, words, tmp_path, capsys):
    # in-process (main(argv), as tests/studies/test_cli_errors.py): the same stderr and
    # exit code as the command line, without an interpreter start per case
    code = pareto_study.main(["--quick", "--quiet", "--out", str(tmp_path), *args])
    err = capsys.readouterr().err
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("pareto.py: error:") and words in lines[0]


def test_infeasible_front_is_an_error_with_the_smallest_violation(tmp_path):
    r = run("pareto.py", "--quick", "--quiet", "--out", str(tmp_path), "--constraint",
            "sws_rms<=1e-5")
    # no design meets the limit: the study failed (1, as optimize_* and codesign), not bad syntax
    assert r.returncode == 1 and "infeasible" in r.stderr and "smallest violation" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_codesign_bad_road_and_constraint(tmp_path, capsys):
    assert codesign.main(["--quick", "--out", str(tmp_path), "--random-road", "Z:20"]) == 2
    assert "CLASS:SPEED" in capsys.readouterr().err
    assert codesign.main(["--quick", "--out", str(tmp_path), "--constraint", "fa_rms<="]) == 2
    assert "limit of fa_rms is missing" in capsys.readouterr().err


def test_optimize_random_under_an_objective_and_a_constraint(tmp_path):
    """Every row solved and reported under the same objective and constraint."""
    optimize_random = load_study("optimize_random")
    limit = 0.02
    assert optimize_random.main(["--quick", "--quiet", "--out", str(tmp_path),
                                 "--objective", "acc_wk_rms", "--constraint",
                                 f"sws_rms<={limit}", "--bounds", "c1=300:5000",
                                 "--bounds", "c2=300:5000"]) == 0
    fr = pd.read_csv(tmp_path / "optimize_random.csv").set_index("method")
    np.testing.assert_allclose(fr["objective"], fr["acc_wk_rms"], rtol=1e-12)
    np.testing.assert_allclose(fr["max_violation"], np.maximum(fr["sws_rms"] - limit, 0),
                               atol=1e-12)
    label = f"multiplier[sws_rms <= {limit:g}]"
    for m in ("ipopt", "ipopt_from_es"):              # the travel limit binds: lam > 0
        assert fr.loc[m, "sws_rms"] == pytest.approx(limit, rel=1e-6)
        assert fr.loc[m, label] > 0
    assert fr.loc["es", "max_violation"] == 0 and np.isnan(fr.loc["es", label])
    assert np.all(fr.loc[["es", "ipopt"], "c1"] < 900)   # the wider box is used
    assert fr.loc["ipopt", "objective"] <= fr.loc["es", "objective"] * (1 + 1e-9)


@pytest.mark.parametrize("script", ["optimize_random.py", "optimize_step.py"])
@pytest.mark.parametrize("args, words", [
    (["--constraint", "sws<="], "limit of sws is missing"),
    (["--constraint", "sws_rms<=nan"], "must be finite"),
    (["--bounds", "k1=-1:100"], "k1"),
    (["--objective", "bogus"], "unknown criterion"),
])
def test_optimisation_studies_refuse_bad_goal_flags(script, args, words, tmp_path):
    r = run(script, "--quick", "--quiet", "--no-ipopt", "--out", str(tmp_path), *args)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and words in lines[0]
