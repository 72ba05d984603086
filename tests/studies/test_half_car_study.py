"""The half-car study on --quick (once, with the semi-active axles: the stationary rows are
the default run's, a semi-active axle's stationary strut is its passive one) and its
one-line errors."""

import numpy as np
import pandas as pd
import pytest

from _study import load_study

half = load_study("half_car")


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("half_car")
    assert half.main(["--quick", "--quiet", "--front", "semi_active", "--out", str(out)]) == 0
    return out


@pytest.mark.slow
def test_quick_run_places_every_row_against_the_limit(quick):
    fr = pd.read_csv(quick / "half_car.csv").set_index("system")
    assert list(fr.index[:8]) == ["reference", "quarter_optimal", "half_optimal_es",
                                  "half_optimal_ipopt", "pi_half", "semi_active_es",
                                  "lq_no_memory", "lq_wheelbase"]
    ref = fr.loc["reference"]
    assert ref["cost"] == pytest.approx(1.0, rel=1e-12)
    semi = fr.loc["semi_active_es"]  # simulated: its cost the mean over its own roads
    stationary = fr.drop("semi_active_es")
    J = 0.5 * stationary["av_rms"] / ref["av_rms"] \
        + 0.45 * stationary["dtl_rms"] / ref["dtl_rms"] \
        + 0.05 * stationary["sws_rms"] / ref["sws_rms"]
    np.testing.assert_allclose(stationary["cost"], J, rtol=1e-9)
    limit = fr.loc["lq_wheelbase", "cost"]
    designed = ["reference", "quarter_optimal", "half_optimal_es", "half_optimal_ipopt",
                "pi_half"]
    assert (fr.loc[designed, "cost"] >= limit).all()
    assert fr.loc["lq_no_memory", "cost"] > limit > fr.loc["lq_lookahead", "cost"]
    # each row over the limit with the preview it uses: no row of the table below its own
    causal = fr.drop("lq_lookahead")
    np.testing.assert_allclose(causal["ratio_to_limit"], causal["cost"] / limit, rtol=1e-9)  # CSV digits
    assert (causal["limit"] == 0).all() and (fr["ratio_to_limit"] >= 1 - 1e-9).all()
    assert fr.loc["lq_lookahead", "ratio_to_limit"] == 1.0
    assert fr.loc["lq_lookahead", "limit"] == fr.loc["lq_lookahead", "preview"] == 0.1
    # designed on the half car at the reference's travel (the quarter cars had their own)
    assert (stationary.drop("quarter_optimal")["sws_rms"] <= ref["sws_rms"] * (1 + 1e-6)).all()
    # the semi-active row: causal, above the limit (checked within its roads' error),
    # its gains in their box (0 to 3 critical dampings of each corner)
    assert semi["cost"] > limit and semi["ratio_to_limit"] > 1 and semi["max_violation"] == 0
    gains = {k: float(x) for k, x in (kv.split("=") for kv in semi["design"].split())}
    assert set(gains) == {"c_sky_f", "c_sky_r"}
    for t, m in (("f", 470.0 * 1.55 / 2.6), ("r", 470.0 * 1.05 / 2.6)):
        k = {"f": 15900.0, "r": 10800.0}[t]
        assert 0 <= gains[f"c_sky_{t}"] <= 3 * 2 * np.sqrt(k * m) * (1 + 1e-9)
    smooth = pd.read_csv(quick / "half_car_semi_active_smooth.csv")
    assert list(smooth["sharpness"]) == [30.0] and (smooth["law"] == "skyhook").all()
    # IPOPT started at the ES optimum of that road: the exact law's cost there is the ES's,
    # to the few iterations of --quick
    assert abs(smooth["dcost"].iloc[-1]) < 0.02 * smooth["es_cost"].iloc[-1]
    curve = pd.read_csv(quick / "half_car_preview.csv")
    assert list(curve["preview"]) == [0.0, 0.1]
    assert (np.diff(curve["half_car_limit"]) <= 0).all()
    assert (np.diff(curve["quarter_car_limit"]) <= 0).all()
    olley = pd.read_csv(quick / "half_car_olley.csv")
    design = dict(kv.split("=") for kv in fr.loc["half_optimal_ipopt", "design"].split())
    m = 470.0 * 1.55 / 2.6  # the compact car's front corner
    front = np.sqrt(float(design["k1_f"]) / m) / (2 * np.pi)
    got = olley.set_index("design").loc["half_optimal", "front_hz"]
    assert got == pytest.approx(front, rel=1e-5)  # the design as written, 6 digits
    page = (quick / "half_car.html").read_text()
    assert "half_car_preview.png" in page and "half_car.csv" in page


@pytest.mark.parametrize("argv, match", [
    (["--vehicle", "smith_wang"], "no half car"), (["--front", "hydropneumatic"], "nonlinear"),
    (["--f0", "0.5"], "white road velocity"), (["--preview", "-1"], "preview"),
    (["--constraint", "nonsense<=1"], "unknown criterion"),
    (["--front", "semi_active", "--rear", "twin"], "keeps the corner's passive strut"),
    (["--law", "hybrid"], "give --front or --rear semi_active"),
    (["--front", "semi_active", "--law", "add"], "invalid choice"),
    (["--front", "semi_active", "--sharpness", "30", "3"], "increasing")])
def test_bad_input_is_one_line_and_exit_2(argv, match, tmp_path, capsys):
    assert half.main([*argv, "--quiet", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert match in err and len(err.strip().splitlines()) == 1, err
