"""The half-car study on --quick (once with the semi-active axles, their design flags
given: the stationary rows are the default run's, a semi-active axle's stationary strut is
its passive one; once with networks at the axles) and its one-line errors."""
import json


import numpy as np
import pandas as pd
import pytest

from _study import load_study

half = load_study("half_car")


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("half_car")
    assert half.main(["--quick", "--quiet", "--front", "semi_active", "--free", "bandwidth",
                      "--bounds", "c_sky_r=200:1500", "--x0", "c_sky_f=500",
                      "--out", str(out)]) == 0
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
    # its gains in their box (0 to 3 critical dampings of each corner; the rear's from
    # --bounds), the valve's bandwidth freed at each axle (2-100 Hz); the 3 generations of
    # --quick end just outside the travel limit with the bandwidths free (reported)
    assert semi["cost"] > limit and semi["ratio_to_limit"] > 1
    gains = {k: float(x) for k, x in (kv.split("=") for kv in semi["design"].split())}
    assert set(gains) == {"c_sky_f", "c_sky_r", "bandwidth_f", "bandwidth_r"}
    m = 470.0 * 1.55 / 2.6
    assert 0 <= gains["c_sky_f"] <= 3 * 2 * np.sqrt(15900.0 * m) * (1 + 1e-9)
    assert 200 <= gains["c_sky_r"] <= 1500
    assert all(2 <= gains[f"bandwidth_{t}"] <= 100 for t in "fr")
    given = json.loads((quick / "half_car_inputs.json").read_text())["semi_active"]
    assert (given["free"], given["x0"], given["bounds"]) == (
        ["bandwidth"], {"c_sky_f": 500.0}, {"c_sky_r": [200.0, 1500.0]})
    smooth = pd.read_csv(quick / "half_car_semi_active_smooth.csv")
    assert list(smooth["sharpness"]) == [30.0] and (smooth["law"] == "skyhook").all()
    assert 200 <= smooth["c_sky_r"].iloc[-1] <= 1500 and "bandwidth_f" in smooth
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
    (["--front", "semi_active", "--sharpness", "30", "3"], "increasing"),
    (["--front", "k | b"], "argument --front: 'k | b': not a strut name"),
    (["--rear", "k | c - (b | k2) - (c2 | b2)"], "--rear 'k | c - (b | k2) - (c2 | b2)': "
                                                 "model 'network"),
    (["--front", "k | c - b", "--rear", "passive", "--bounds", "c_r=1:2"],
     "c_r is not a design variable"),
    (["--free", "c_min"], "give --front or --rear semi_active"),
    (["--front", "semi_active", "--bounds", "c_sky=1:2"], "c_sky is not a design variable"),
    (["--front", "semi_active", "--x0", "c_sky_r=1e9"], "c_sky_r"),
    (["--front", "semi_active", "--free", "c_min", "--bounds", "c_min_f=2000:9000"],
     "bounds of c_min_f"),
    (["--semi-network", "k | c", "--semi-damper", "c"], "give --front or --rear semi_active"),
    (["--front", "semi_active", "--semi-network", "k | c"], "needs --semi-damper NAME"),
    (["--front", "semi_active", "--rear", "passive", "--semi-network",
      "k | c - (b | k2) - (c2 | b2)", "--semi-damper", "c"], "front axle: model"),
    (["--front", "semi_active", "--semi-network", "k | c | b", "--semi-damper", "c",
      "--bounds", "b_r=1:2"], "b_r is not a design variable")])
def test_bad_input_is_one_line_and_exit_2(argv, match, tmp_path, capsys):
    assert half.main([*argv, "--quiet", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert match in err and len(err.strip().splitlines()) == 1, err


@pytest.mark.slow
def test_networks_at_the_axles(tmp_path):
    """A network at each axle: its free elements designed at the corner's static stiffness
    (the spring on the spring path solved from it), ``k | c`` the passive strut there."""
    from design.evaluate.delayed import DelayedStationary
    from models import passive
    from models.half_car import half_car
    from models.network import network_model
    from models.road import RandomRoad
    from models.vehicles import HALF_CARS
    assert half.main(["--quick", "--quiet", "--front", "k | c - b", "--rear", "k|c",
                      "--out", str(tmp_path)]) == 0
    fr = pd.read_csv(tmp_path / "half_car.csv").set_index("system")
    limit = fr.loc["lq_wheelbase", "cost"]
    v = HALF_CARS["compact"]
    for row in ("quarter_optimal", "half_optimal_es", "half_optimal_ipopt"):
        x = {k: float(s) for k, s in (kv.split("=") for kv in fr.loc[row, "design"].split())}
        assert set(x) == {"c_f", "b_f", "c_r"} and fr.loc[row, "cost"] > limit
        # the rear 'k | c' at the corner's stiffness is the passive strut (k1, c1 = c_r)
        cf, cr = v.corner("front"), v.corner("rear")
        car = half_car(network_model("k | c - b", vehicle=cf, static="k", kstatic=cf.k1,
                                     c=x["c_f"], b=x["b_f"]),
                       passive(cr.passive(c1=x["c_r"])), vehicle=v)
        crit = DelayedStationary(car, RandomRoad("D", 20.0)).criteria(car.p())
        for k in ("av_rms", "dtl_rms", "sws_rms"):
            assert fr.loc[row, k] == pytest.approx(crit[k], rel=2e-5)  # the design's 6 digits
    inputs = json.loads((tmp_path / "half_car_inputs.json").read_text())
    assert (inputs["front"], inputs["rear"]) == ("k | c - b", "k | c")
