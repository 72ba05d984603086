"""The limits study end to end (``--quick``: the realisable rows' ES on a small
budget) and its errors: unweighted ACC at the issue's travel limit (the 4-state LQ);
Wk ACC on Table 3 (rerun for byte-identical files) and on a realistic car; the
refusal of a table that contradicts its limit."""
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

UNWEIGHTED = ["--acc", "acc", "--sws-rms", "0.02", "--quick", "--quiet"]
"""The issue's case: a co-design once beat the limit there (ratio 0.9987)."""


@pytest.fixture(scope="module")
def unweighted(tmp_path_factory):
    """``UNWEIGHTED`` on Table 3: ``(folder, limits.csv)``."""
    out = tmp_path_factory.mktemp("unweighted")
    assert limits.main([*UNWEIGHTED, "--out", str(out)]) == 0
    return out, pd.read_csv(out / "limits.csv")


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """``--quick`` (ACC Wk, 20 Hz lag, 5 ms delay, 5 ms delay margin) on Table 3 and on
    a realistic car: ``{vehicle: limits.csv indexed by system}``."""
    out = {}
    for name in ("table3", "compact"):
        d = tmp_path_factory.mktemp(name)
        assert limits.main(["--vehicle", name, "--quick", "--quiet", "--out", str(d)]) == 0
        out[name] = pd.read_csv(d / "limits.csv").set_index("system")
        out[name].attrs["lq"] = pd.read_csv(d / "limits_lq.csv").set_index("item")["value"]
        out[name].attrs["folder"] = d
    return out


@pytest.mark.slow
def test_limits_table_every_system_at_or_above_the_limit(unweighted):
    out, fr = unweighted
    assert list(fr["system"]) == ["reference", "passive", "twin", "pi", "pi_realisable",
                                  "codesign", "codesign_realisable", "lq"]
    assert {"acc_rms", "dtl_rms", "sws_rms", "cost", "ratio_to_limit"} <= set(fr.columns)
    assert "acc_wk_rms" in fr.columns  # reported beside, not in the cost
    by = fr.set_index("system")
    assert by.loc["lq", "ratio_to_limit"] == pytest.approx(1.0, rel=1e-12)
    # no row below the limit, the co-design of the issue included
    assert (fr["ratio_to_limit"] >= 1 - 1e-8).all()
    assert by.loc["codesign", "ratio_to_limit"] >= 1 and by.loc["codesign_realisable",
                                                                 "ratio_to_limit"] >= 1
    designed = fr[fr["system"] != "reference"]  # the reference car keeps its own travel
    assert designed["feasible"].all()
    assert (designed["sws_rms"] <= 0.02 * (1 + 1e-6)).all()
    # the reference car and its travel from the closed form
    v = vehicle("table3")
    q = road_intensity(RandomRoad())
    var = passive_variances(v.c1, v.k1, v.ms, v.mu, v.kt, q)
    assert by.loc["reference", "sws_rms"] == pytest.approx(math.sqrt(var["sws"]), rel=1e-9)
    assert by.loc["reference", "cost"] == pytest.approx(1.0, rel=1e-9)
    # the optimised passive row's criteria are its design's closed-form values
    p = passive_variances(by.loc["passive", "c1"], by.loc["passive", "k1"], v.ms, v.mu, v.kt, q)
    assert by.loc["passive", "acc_rms"] == pytest.approx(math.sqrt(p["acc"]), rel=1e-8)
    assert by.loc["passive", "dtl_rms"] == pytest.approx(math.sqrt(p["dtl"]), rel=1e-8)
    # each system's cost from its criteria and the reference's
    ref = by.loc["reference"]
    J = (0.5 * fr["acc_rms"] / ref["acc_rms"] + 0.45 * fr["dtl_rms"] / ref["dtl_rms"]
         + 0.05 * fr["sws_rms"] / ref["sws_rms"])
    np.testing.assert_allclose(fr["cost"], J, rtol=1e-9)
    lq = pd.read_csv(out / "limits_lq.csv").set_index("item")["value"]
    assert lq.index.str.startswith("gain[").sum() == 12
    assert lq["kkt"] <= 1e-8 and lq["active[sws_max]"] == 1.0 and lq["sensitivity[sws_max]"] < 0
    for name in ("limits.png", "limits_bars.csv", "limits_inputs.json", "limits_timing.json"):
        assert (out / name).stat().st_size > 0


@pytest.mark.slow
def test_a_rerun_reproduces_the_data_files(quick, tmp_path):
    """Table 3 with Wk ACC (every row: the ES, IPOPT, the limit's Newton search) again."""
    out = quick["table3"].attrs["folder"]
    assert limits.main(["--vehicle", "table3", "--quick", "--quiet", "--out",
                        str(tmp_path)]) == 0
    for name in ("limits.csv", "limits_lq.csv", "limits_bars.csv"):
        assert (out / name).read_bytes() == (tmp_path / name).read_bytes(), name


def test_a_table_below_its_limit_is_refused(tmp_path, capsys, monkeypatch):
    """A deliberately weakened limit (its cost raised 20 %, above the reference car's
    J = 1 on the light truck): the study names the row below it on stderr, exits 1 and
    writes no table. The one row is the reference car (the refusal does not depend on
    how the rows were designed)."""
    real = limits.limit

    def weakened(*a, **kw):
        lim = real(*a, **kw)
        return type(lim)(**{**lim.__dict__, "cost": lim.cost * 1.2})
    monkeypatch.setattr(limits, "limit", weakened)
    monkeypatch.setattr(limits, "design_all", lambda v, road, weights, sws_max, *rest: [
        limits._row("reference", p, [v.c1, v.k1], optimiser="") for p in [
            limits.StationaryProblem(limits.passive(), road, variables=("c1", "k1"),
                                     params=v.passive(), bounds=limits._bounds(v),
                                     reference=limits.passive(), reference_params=v.passive(),
                                     weights=weights)]])
    code = limits.main(["--acc", "acc", "--vehicle", "light_truck", "--quiet", "--out",
                        str(tmp_path)])
    assert code == 1
    err = capsys.readouterr().err
    assert "below the LQ limit" in err and "reference" in err and err.count("\n") == 1
    assert not (tmp_path / "limits.csv").exists()


@pytest.mark.slow
@pytest.mark.parametrize("name", ["table3", "compact"])
def test_no_realisable_row_beats_the_lq_limit(quick, name):
    by = quick[name]
    assert (by["ratio_to_limit"] >= 1 - 1e-8).all()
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
    # the regularised limits without --acc-max fall with the force weight
    lq = by.attrs["lq"]
    J = [lq[f"without_acc_max[regularisation={e:g}].cost"] for e in limits.REGULARISATIONS]
    assert J[0] > J[1] > J[2]


@pytest.mark.slow
def test_realisable_pi_is_stable_with_the_exact_delay(quick):
    """The exact-delay simulation (not the Pade model the row was designed on)."""
    r, v = quick["table3"].loc["pi_realisable"], vehicle("table3")
    p = np.array([v.ms, v.mu, v.kt, r["c1"], r["k1"], r["c2"], r["k2"], r["kp"], r["ki"]])
    dt = 1e-3
    t = dt * np.arange(4001)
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
    (["--actuator-delay", "10"], "--actuator-delay 10: its Pade approximant of order 6"),
    (["--mu", "6", "--lam", "6"], "must be > --mu"),
])
def test_bad_flags_one_line_exit_2(args, words, tmp_path, capsys):
    assert limits.main([*args, "--quiet", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert words in err and err.count("\n") == 1


@pytest.mark.parametrize("args, flag", [(["--sws-rms", "1e-6"], "--sws-rms 1e-06"),
                                        (["--acc-max", "1e-6"], "--acc-max 1e-06")])
def test_unattainable_limit_refused_before_any_design(args, flag, tmp_path, capsys,
                                                      monkeypatch):
    """A limit that not even the LQ limit meets (it bounds every row) is refused from
    the LQ search alone, naming the flag the user gave: no strut is designed (it took
    30-60 s before) and no output folder is made."""
    def no_design(*a, **k):
        raise AssertionError("a design ran before the limit was checked")
    monkeypatch.setattr(limits, "design_all", no_design)
    out = tmp_path / "new"
    assert limits.main([*args, "--quick", "--quiet", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and flag in err and "LQ limit" in err, err
    assert not out.exists()


def test_limit_unmet_names_the_limit():
    """The library's refusal says which limit to relax: the travel limit alone, or the
    acceleration limit when the travel limit alone is met."""
    from design.optimize.limits import LimitUnmet, limit, passive_reference
    from design.paper import WEIGHTS
    v, road = vehicle("table3"), RandomRoad("D", 20.0)
    ref = passive_reference(v, road)
    with pytest.raises(LimitUnmet, match="sws_max = 1e-06") as exc:
        limit(v, road, WEIGHTS, reference=ref, sws_max=1e-6, acc_max=ref["acc_rms"])
    assert exc.value.limits == ("sws_max",)
    with pytest.raises(LimitUnmet, match="acc_max = 1e-06") as exc:
        limit(v, road, WEIGHTS, reference=ref, sws_max=ref["sws_rms"], acc_max=1e-6)
    assert exc.value.limits == ("acc_max",)
