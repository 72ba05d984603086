"""The limits study end to end (unweighted ACC: the fast 4-state LQ; the realisable
rows on ``--quick``) and its errors."""
import math

import numpy as np
import pandas as pd
import pytest

from design.evaluate.closed_form import passive_variances, road_intensity
from design.evaluate.delay import simulate_delayed
from models.road import RandomRoad
from models.vehicles import vehicle

from _study import load_study

limits = load_study("limits")


@pytest.mark.slow
def test_limits_table_every_system_at_or_above_the_limit(tmp_path):
    assert limits.main(["--acc", "acc", "--quiet", "--out", str(tmp_path)]) == 0
    fr = pd.read_csv(tmp_path / "limits.csv")
    assert list(fr["system"]) == ["reference", "passive", "twin", "pi", "pi_realisable",
                                  "codesign", "codesign_realisable", "lq"]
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


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """``--quick`` (ACC Wk, 20 Hz lag, 5 ms delay, 5 ms delay margin) on Table 3 and on
    a realistic car: ``{vehicle: limits.csv indexed by system}``."""
    out = {}
    for name in ("table3", "compact"):
        d = tmp_path_factory.mktemp(name)
        assert limits.main(["--vehicle", name, "--quick", "--quiet", "--out", str(d)]) == 0
        out[name] = pd.read_csv(d / "limits.csv").set_index("system")
    return out


@pytest.mark.slow
@pytest.mark.parametrize("name", ["table3", "compact"])
def test_no_realisable_row_beats_the_lq_limit(quick, name):
    by = quick[name]
    for row in ("pi_realisable", "codesign_realisable"):
        r = by.loc[row]
        assert r["feasible"] and r["cost"] >= by.loc["lq", "cost"] and r["ratio_to_limit"] >= 1
        assert r["max_real"] < 0 and r["delay_margin"] >= 0.005 * (1 - 1e-9)
    # the ideal loop's gain at high frequency is kp/ms (|L(i inf)|): no delay tolerated
    # once it reaches 1
    ms = vehicle(name).ms
    for row in ("pi", "codesign"):
        if by.loc[row, "kp"] >= ms:
            assert by.loc[row, "delay_margin"] == 0


@pytest.mark.slow
def test_realisable_pi_is_stable_with_the_exact_delay(quick):
    """The exact-delay simulation (not the Pade model the row was designed on)."""
    r, v = quick["table3"].loc["pi_realisable"], vehicle("table3")
    p = np.array([v.ms, v.mu, v.kt, r["c1"], r["k1"], r["c2"], r["k2"], r["kp"], r["ki"]])
    dt = 5e-4
    t = dt * np.arange(8001)
    road = np.where(t > 0.01, 0.01, 0.0)

    def late_over_early(delay):
        vs = simulate_delayed(p, road, dt, delay, bandwidth=20.0)["x"][:, 1]
        return np.abs(vs[t > 3]).max() / np.abs(vs[(t > 0.02) & (t < 1)]).max()

    assert late_over_early(0.005) < 0.05
    # half a margin beyond it the same loop grows: the margin is the exact loop's
    assert late_over_early(round((0.005 + 1.5 * r["delay_margin"]) / dt) * dt) > 2


@pytest.mark.parametrize("args, words", [
    (["--vehicle", "tractor"], "invalid choice"),
    (["--acc", "acc", "--acc-max", "2"], "--acc-max is for --acc acc_wk"),
    (["--f0", "0.5"], "white road velocity"),
    (["--sag", "0.2", "--no-sag"], "contradict"),
    (["--sws-rms", "-1"], "must be > 0"),
    (["--actuator-bandwidth", "0"], "must be > 0"),
    (["--min-delay-margin", "-0.01"], "must be > 0"),
    (["--pade-order", "11"], "1 to 10"),
    (["--mu", "6", "--lam", "6"], "must be > --mu"),
])
def test_bad_flags_one_line_exit_2(args, words, tmp_path, capsys):
    assert limits.main([*args, "--quiet", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert words in err and err.count("\n") == 1
