"""The half-car study on --quick (once) and its one-line errors."""

import numpy as np
import pandas as pd
import pytest

from _study import load_study

half = load_study("half_car")


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("half_car")
    assert half.main(["--quick", "--quiet", "--out", str(out)]) == 0
    return out


@pytest.mark.slow
def test_quick_run_places_every_row_against_the_limit(quick):
    fr = pd.read_csv(quick / "half_car.csv").set_index("system")
    assert list(fr.index[:7]) == ["reference", "quarter_optimal", "half_optimal_es",
                                  "half_optimal_ipopt", "pi_half", "lq_no_memory",
                                  "lq_wheelbase"]
    ref = fr.loc["reference"]
    assert ref["cost"] == pytest.approx(1.0, rel=1e-12)
    J = 0.5 * fr["av_rms"] / ref["av_rms"] + 0.45 * fr["dtl_rms"] / ref["dtl_rms"] \
        + 0.05 * fr["sws_rms"] / ref["sws_rms"]
    np.testing.assert_allclose(fr["cost"], J, rtol=1e-9)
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
    assert (fr.drop("quarter_optimal")["sws_rms"] <= ref["sws_rms"] * (1 + 1e-6)).all()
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
    (["--constraint", "nonsense<=1"], "unknown criterion")])
def test_bad_input_is_one_line_and_exit_2(argv, match, tmp_path, capsys):
    assert half.main([*argv, "--quiet", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert match in err and len(err.strip().splitlines()) == 1, err
