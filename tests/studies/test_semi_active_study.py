"""studies/semi_active.py: a --quick run (every output, the bound below every law on its
road, re-simulated; the HTML page) with the plain strut and with a network with an inerter
(``--semi-network "k | c | b" --semi-damper c --free b``), and bad input as one line with
exit code 2."""

import json

import numpy as np
import pandas as pd
import pytest

from _study import load_study


@pytest.fixture(scope="module")
def study():
    return load_study("semi_active")


NETWORK = ["--semi-network", "k|c|b", "--semi-damper", "c", "--free", "b"]


@pytest.mark.parametrize("strut", [[], NETWORK], ids=["plain", "network"])
def test_quick_run(study, tmp_path, capsys, strut):
    code = study.main(["--quick", "--quiet", "--laws", "skyhook", "add", "--continuation",
                       *strut, "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 0, err
    frame = pd.read_csv(tmp_path / "semi_active.csv")
    systems = list(frame["system"])
    assert systems[:3] == ["passive", "skyhook", "add"]
    assert {"lq_limit", "pi_realisable", "clairvoyant_bound"} <= set(systems)
    for col in ("cost", "cost_train", "acc_wk_rms", "acc_rms", "dtl_rms", "sws_rms",
                "power_diss_mean", "at_c_min_mean", "at_c_max_mean", "improvement_pct",
                "gap_share_pct", "cost_clairvoyant_road"):
        assert col in frame, col
    row = frame.set_index("system")
    assert row.loc["passive", "improvement_pct"] == 0 and row.loc["lq_limit", "gap_share_pct"] \
        == pytest.approx(100)
    # the bound: at or below every law on its road, up to the cost of holding a command
    clairvoyant = pd.read_csv(tmp_path / "semi_active_clairvoyant.csv").iloc[0]
    bound = row.loc["clairvoyant_bound", "cost_clairvoyant_road"]
    assert bound == clairvoyant["cost_bound"] <= clairvoyant["cost_start"]
    laws = row.loc[["passive", "skyhook", "add"], "cost_clairvoyant_road"]
    assert (laws >= bound - clairvoyant["hold_cost"]).all()
    # the dissipated power and the time at the ends are those of a damper
    semi = row.loc[["passive", "skyhook", "add"]]
    assert (semi["power_diss_mean"] > 0).all()
    assert np.allclose(row.loc["add", ["at_c_min_mean", "at_c_max_mean"]].sum(), 1.0)
    assert not (tmp_path / "semi_active_smooth.csv").exists()   # no --continuation laws
    # wall times only in the timing record: the data files are the same on every rerun
    for path in tmp_path.glob("*.csv"):
        assert not [c for c in pd.read_csv(path).columns if "seconds" in c], path.name
    times = json.loads((tmp_path / "semi_active_timing.json").read_text())["clairvoyant"]
    assert len(times["seconds"]) == len(pd.read_csv(tmp_path / "semi_active_clairvoyant.csv"))
    start = pd.read_csv(tmp_path / "semi_active_start.csv")
    assert set(start["start"]) == {"stationary", "rest"}
    inputs = json.loads((tmp_path / "semi_active_inputs.json").read_text())
    assert inputs["laws"] == ["skyhook", "add"] and inputs["held_out_seeds"] == [101, 102]
    if not strut:   # the plain strut: the flags of a network are not recorded
        assert "semi_network" not in inputs and "semi_damper" not in inputs
        assert set(inputs["damper"]) == {"k1", "c_min", "c_max", "bandwidth"}
    else:
        assert (inputs["semi_network"], inputs["semi_damper"], inputs["free"]) == (
            "k | c | b", "c", ["b"])
        assert set(inputs["damper"]) == {"kstatic", "c_min", "c_max", "bandwidth"}
        # the inerter is designed in its box with every law (the networks study's, 0.1..2000 kg)
        for system in ("passive", "skyhook", "add"):
            b = float(row.loc[system, "design"].split("b=")[1].split()[0])
            assert 0.1 <= b <= 2000.0, (system, b)
    page = (tmp_path / "semi_active.html").read_text()
    for name in ("semi_active_costs.png", "semi_active_trace.png", "semi_active_clairvoyant.csv"):
        assert name in page
    trace = pd.read_csv(tmp_path / "semi_active_trace.csv")
    assert {"t", "c_bound"} <= set(trace.columns)


@pytest.mark.parametrize("argv,text", [
    (["--laws", "sky_hook"], "invalid choice: 'sky_hook'"),
    (["--c-min", "3000", "--c-max", "1000"], "c_min = 3000.0 > c_max = 1000.0"),
    (["--valve-bandwidth", "-5"], "must be > 0"),
    (["--sharpness", "30", "10"], "increasing"),
    (["--free", "c_min", "c_max", "--bounds", "c_min=100:3000"], "overlap"),
    (["--semi-network", "k | c"], "--semi-network needs --semi-damper NAME"),
    (["--semi-damper", "c"], "--semi-damper needs --semi-network TEXT"),
    (["--semi-network", "k | c", "--semi-damper", "k"], "not a damper of --semi-network"),
    (["--semi-network", "k | b", "--semi-damper", "c"], "not a network"),
    (["--semi-network", "k | c", "--semi-damper", "c", "--free", "k1"], "k1 cannot be freed"),
])
def test_bad_input_is_one_line_exit_2(study, tmp_path, capsys, argv, text):
    code = study.main(argv + ["--quick", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 2 and text in err and len(err.strip().splitlines()) == 1, err


def test_a_start_outside_a_later_laws_box_is_refused_before_any_design(study, tmp_path,
                                                                       capsys, monkeypatch):
    """``--x0`` of the second law's gain: checked against its box before the first law
    is designed (it was refused when that law's problem was built, after the first)."""
    def no_design(*a, **k):
        raise AssertionError("a law was designed before --x0 was checked")
    monkeypatch.setattr(study, "minimize", no_design)
    code = study.main(["--quick", "--laws", "skyhook", "groundhook", "--x0", "c_gnd=1e9",
                       "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 2 and "c_gnd" in err and len(err.strip().splitlines()) == 1, err


def test_held_out_roads_too_many_are_refused_before_any_work(study, tmp_path, capsys,
                                                             monkeypatch):
    """``--held-out 10**7``: the roads' size is refused from the flags alone (it was
    checked when the held-out problem was built, after every design)."""
    def no_work(*a, **k):
        raise AssertionError("a problem was built before the sizes were checked")
    monkeypatch.setattr(study, "semi_active_problem", no_work)
    code = study.main(["--quick", "--quiet", "--held-out", "10000000",
                       "--out", str(tmp_path / "new")])
    err = capsys.readouterr().err
    assert code == 2 and "road samples of 10000000 seed(s)" in err, err
    assert not (tmp_path / "new").exists()
