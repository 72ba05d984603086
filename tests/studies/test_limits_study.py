"""The limits study end to end (unweighted ACC: the fast 4-state LQ) and its errors."""
import math

import numpy as np
import pandas as pd
import pytest

from design.evaluate.closed_form import passive_variances, road_intensity
from models.road import RandomRoad
from models.vehicles import vehicle

from _study import load_study

limits = load_study("limits")


@pytest.mark.slow
def test_limits_table_every_system_at_or_above_the_limit(tmp_path):
    assert limits.main(["--acc", "acc", "--quiet", "--out", str(tmp_path)]) == 0
    fr = pd.read_csv(tmp_path / "limits.csv")
    assert list(fr["system"]) == ["reference", "passive", "twin", "pi", "codesign", "lq"]
    assert {"acc_rms", "dtl_rms", "sws_rms", "cost", "ratio_to_limit"} <= set(fr.columns)
    assert "acc_wk_rms" in fr.columns  # reported beside, not in the cost
    by = fr.set_index("system")
    assert by.loc["lq", "ratio_to_limit"] == pytest.approx(1.0, rel=1e-12)
    assert (fr["ratio_to_limit"] >= 1 - 1e-9).all() and fr["feasible"].all()
    # the travel limit is the reference passive car's, from the closed form
    v = vehicle("table3")
    q = road_intensity(RandomRoad())
    var = passive_variances(v.c1, v.k1, v.ms, v.mu, v.kt, q)
    assert by.loc["reference", "sws_rms"] == pytest.approx(math.sqrt(var["sws"]), rel=1e-9)
    assert by.loc["reference", "cost"] == pytest.approx(1.0, rel=1e-9)
    assert (fr["sws_rms"] <= math.sqrt(var["sws"]) * (1 + 1e-6)).all()
    # the optimised passive row's criteria are its design's closed-form values
    p = passive_variances(by.loc["passive", "c1"], by.loc["passive", "k1"], v.ms, v.mu, v.kt, q)
    assert by.loc["passive", "acc_rms"] == pytest.approx(math.sqrt(p["acc"]), rel=1e-8)
    assert by.loc["passive", "dtl_rms"] == pytest.approx(math.sqrt(p["dtl"]), rel=1e-8)
    # each system's cost from its criteria and the reference's
    ref = by.loc["reference"]
    J = (0.5 * fr["acc_rms"] / ref["acc_rms"] + 0.45 * fr["dtl_rms"] / ref["dtl_rms"]
         + 0.05 * fr["sws_rms"] / ref["sws_rms"])
    np.testing.assert_allclose(fr["cost"], J, rtol=1e-9)
    lq = pd.read_csv(tmp_path / "limits_lq.csv")
    assert lq["item"].str.startswith("gain[").sum() == 12
    for name in ("limits.png", "limits_bars.csv", "limits_inputs.json", "limits_timing.json"):
        assert (tmp_path / name).stat().st_size > 0
    # a rerun reproduces the data files byte for byte
    again = tmp_path / "again"
    assert limits.main(["--acc", "acc", "--quiet", "--out", str(again)]) == 0
    for name in ("limits.csv", "limits_lq.csv", "limits_bars.csv"):
        assert (tmp_path / name).read_bytes() == (again / name).read_bytes(), name


@pytest.mark.parametrize("args, words", [
    (["--vehicle", "tractor"], "invalid choice"),
    (["--acc", "acc", "--acc-max", "2"], "--acc-max is for --acc acc_wk"),
    (["--f0", "0.5"], "white road velocity"),
    (["--sag", "0.2", "--no-sag"], "contradict"),
    (["--sws-rms", "-1"], "must be > 0"),
])
def test_bad_flags_one_line_exit_2(args, words, tmp_path, capsys):
    assert limits.main([*args, "--quiet", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert words in err and err.count("\n") == 1
