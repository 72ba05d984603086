"""Tests of studies/compare_paper.py, the paper-reproduction study.

The study runs twice with ``--quick`` (headless, into two temporary
folders) and once more with ``--full-series``; the tests then check its files
(the time histories of the full run) against things that do not come
from its own code: closed-form transmissibilities of the passive quarter car,
the printed equations (3)-(5) written out by hand, ISO 8608 and ISO 2631-1
values, ``scipy.signal.welch``, numpy RMS values of the time-history CSVs,
and the paper's cost formula (Table 4) applied to the Fig. 14 numbers.
"""
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from _study import load_study

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "studies" / "compare_paper.py"
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
FIGURES = ("fig04a_road_profile", "fig04b_road_psd", "fig09_body_displacement",
           "fig10_random_response", "fig11_random_tire_deflection", "fig12_step_response",
           "fig13_step_tire_deflection", "fig14_rms", "freq_response", "cost_landscape",
           "es_convergence", "printed_eigenvalues", "printed_step")
TABLES = ("criteria", "table6_random", "table7_step", "table8_pi", "es_budget", "road_noise")
SECTIONS = ("## What was run", "## Results", "### Table 6", "### Table 7", "### Table 8",
            "## Figures", "## Where our results differ from the paper and why",
            "### (a)", "### (b)", "### (c)", "### (d)", "### (e)", "### (f)")
SYSTEMS = ("passive", "twin", "active")
# Table 3 and ISO 8608 class D at 20 m/s
MS, MU, KT, C1, K1, C2, K2 = 300.0, 40.0, 20000.0, 1000.0, 15000.0, 1000.0, 15000.0
GD_D, N0, V, DT = 1024e-6, 0.1, 20.0, 1e-3


def _load_script():
    return load_study("compare_paper")


def _quick_run(tmp_path_factory, name, *flags):
    """A --quick run into its own folder, from a working directory outside the project."""
    # compiled: the first run fills the session's compile cache, the next two load it
    # (on a loaded 2-core machine 79 s cold, 56 s warm; 76-81 s in the virtual machine)
    env = dict(os.environ, MPLBACKEND="Agg")
    out = tmp_path_factory.mktemp(name)
    proc = subprocess.run([sys.executable, str(SCRIPT), "--quick", "--out", str(out), *flags],
                          env=env, cwd=out, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return out


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Two --quick runs into two folders."""
    return [_quick_run(tmp_path_factory, name) for name in ("first", "second")]


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    """A --quick --full-series run: every sample in the time-history CSVs."""
    return _quick_run(tmp_path_factory, "full", "--full-series")


@pytest.fixture(scope="module")
def fig14(out):
    return pd.read_csv(out / "fig14_rms.csv").set_index(["road", "criterion"])


def assert_valid_png(path):
    data = Path(path).read_bytes()
    assert data[:8] == PNG_SIGNATURE, path
    assert data[12:16] == b"IHDR"
    width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    assert width >= 400 and height >= 300, (path, width, height)


def rms(x):
    return float(np.sqrt(np.mean(np.asarray(x, float) ** 2)))


# ---------------------------------------------------------------- files

@pytest.mark.slow
def test_every_figure_has_a_png_and_a_csv(out):
    for name in FIGURES:
        assert_valid_png(out / f"{name}.png")
        frame = pd.read_csv(out / f"{name}.csv")
        assert len(frame) > 1 and frame.select_dtypes("number").notna().all().all(), name
    for name in TABLES:
        assert len(pd.read_csv(out / f"{name}.csv")) >= 2, name
    for name in ("table6_random", "table7_step", "table8_pi"):  # Markdown, as in the report
        text = (out / f"{name}.md").read_text()
        assert text.startswith("| ") and text in (out / "REPORT.md").read_text()
    assert (out / "REPORT.md").is_file()
    timing = json.loads((out / "compare_paper_timing.json").read_text())
    assert timing["seconds"] >= sum(timing["sections"].values()) - 1e-2


def test_report_is_reproducible_bit_for_bit_and_complete(runs):
    first, second = ((d / "REPORT.md").read_bytes() for d in runs)
    assert first == second
    text = first.decode("utf-8")
    for heading in SECTIONS:
        assert heading in text, heading
    for name in FIGURES:  # embedded with relative links that resolve
        assert f"]({name}.png)" in text
    for d in runs:
        assert str(d) not in text
    assert "seconds" not in text.split("## Files")[0]  # no wall times in the report


HISTORIES = ("fig04a_road_profile", "fig09_body_displacement", "fig10_random_response",
             "fig11_random_tire_deflection", "fig12_step_response", "fig13_step_tire_deflection")


@pytest.mark.slow
def test_time_histories_are_written_at_the_figures_resolution(runs, out):
    """Without --full-series each pair of rows holds every column's min and max
    over the samples of the full run between its two times (numpy), the pairs
    cut the horizon into consecutive pieces, and the PNGs are the same bytes."""
    for name in HISTORIES:
        full, env = (pd.read_csv(d / f"{name}.csv") for d in (out, runs[0]))
        assert (out / f"{name}.png").read_bytes() == (runs[0] / f"{name}.png").read_bytes()
        for road in (full["road"].unique() if "road" in full else [None]):
            f = full if road is None else full[full.road == road].drop(columns="road")
            e = env if road is None else env[env.road == road].drop(columns="road")
            t = f["t"].to_numpy()
            assert len(e) <= 2000 < len(f), name
            first, last = e["t"].to_numpy()[0::2], e["t"].to_numpy()[1::2]
            i0, i1 = np.searchsorted(t, first), np.searchsorted(t, last)
            assert i0[0] == 0 and i1[-1] == len(t) - 1 and (i0[1:] == i1[:-1] + 1).all()
            for c in f.columns.drop("t"):
                v, pair = f[c].to_numpy(), e[c].to_numpy().reshape(-1, 2)
                lo = np.array([v[a:b + 1].min() for a, b in zip(i0, i1)])
                hi = np.array([v[a:b + 1].max() for a, b in zip(i0, i1)])
                np.testing.assert_allclose(pair.min(axis=1), lo, rtol=1e-6, atol=1e-12)
                np.testing.assert_allclose(pair.max(axis=1), hi, rtol=1e-6, atol=1e-12)


# ---------------------------------------------------------------- physics in the CSVs

def test_pi_reduces_body_acceleration_of_the_optimised_twin(out, fig14):
    for road in ("random", "step"):
        for crit in ("acc_wk_rms", "acc_rms"):
            row = fig14.loc[(road, crit)]
            assert row["active"] < row["twin"], (road, crit)
    # and from the time histories themselves
    for name in ("fig10_random_response", "fig12_step_response"):
        h = pd.read_csv(out / f"{name}.csv")
        assert rms(h["acc_active"]) < rms(h["acc_twin"]) < rms(h["acc_passive"]) * 1.05


def test_cost_recomputed_from_the_fig14_numbers(fig14):
    for road in ("random", "step"):
        ref = {c: fig14.loc[(road, c)]["passive"] for c in ("acc_wk_rms", "dtl_rms", "sws_rms")}
        for s in SYSTEMS:
            j = (0.5 * fig14.loc[(road, "acc_wk_rms")][s] / ref["acc_wk_rms"]
                 + 0.45 * fig14.loc[(road, "dtl_rms")][s] / ref["dtl_rms"]
                 + 0.05 * fig14.loc[(road, "sws_rms")][s] / ref["sws_rms"])
            assert j == pytest.approx(fig14.loc[(road, "J")][s], rel=1e-5), (road, s)
        assert fig14.loc[(road, "J")]["passive"] == pytest.approx(1.0, abs=1e-9)
        assert fig14.loc[(road, "J")]["twin"] < 1.0


def test_time_history_rms_match_the_fig14_bars(out, fig14):
    for road, name, wheel in (("random", "fig10_random_response", "fig11_random_tire_deflection"),
                              ("step", "fig12_step_response", "fig13_step_tire_deflection")):
        h = pd.read_csv(out / f"{name}.csv")
        hw = pd.read_csv(out / f"{wheel}.csv")
        for s in SYSTEMS:
            for col, crit in (("acc", "acc_rms"), ("acc_wk", "acc_wk_rms"), ("dtl", "dtl_rms"),
                              ("travel", "sws_rms")):
                assert rms(h[f"{col}_{s}"]) == pytest.approx(fig14.loc[(road, crit)][s],
                                                             rel=2e-5), (road, s, col)
            # DTL = kt (xo - xu): the tire-deflection figure carries the same RMS
            assert KT * rms(hw[f"tire_deflection_{s}"]) == pytest.approx(
                fig14.loc[(road, "dtl_rms")][s], rel=2e-5)
    step = pd.read_csv(out / "fig12_step_response.csv")
    assert step["xo"].iloc[0] == 0.0 and step["xo"].iloc[-1] == pytest.approx(0.02)
    assert step.loc[step["xo"] > 0, "t"].iloc[0] == pytest.approx(2.0, abs=DT)


def test_road_psd_follows_iso_8608_class_d(out):
    psd = pd.read_csv(out / "fig04b_road_psd.csv")
    n = psd["n"].to_numpy()
    gd = GD_D * (n / N0) ** -2
    np.testing.assert_allclose(psd["Gd"], gd, rtol=1e-5)
    np.testing.assert_allclose(psd["class_lower"] * (n / N0) ** 2, 512e-6, rtol=1e-5)
    np.testing.assert_allclose(psd["class_upper"] * (n / N0) ** 2, 2048e-6, rtol=1e-5)
    band = (n >= 0.1) & (n <= 2.0)
    ratio = psd["G_welch"][band] / gd[band]
    assert ratio.between(1 / 1.5, 1.5).all(), (ratio.min(), ratio.max())
    assert ratio.mean() == pytest.approx(1.0, abs=0.1)
    unit = psd["G_welch_unit_intensity"][band] / gd[band]
    assert unit.mean() == pytest.approx(2.0, abs=0.2)  # randn / sqrt(dt): twice ISO


def test_road_increments_have_the_iso_intensity(out):
    """The road velocity is white with two-sided intensity 2 pi^2 Gd(n0) n0^2 v."""
    road = pd.read_csv(out / "fig04a_road_profile.csv")
    assert road["t"].diff().iloc[1:].to_numpy() == pytest.approx(DT)
    var = np.var(np.diff(road["xo"].to_numpy()))
    expected = 2 * math.pi ** 2 * GD_D * N0 ** 2 * V * DT
    assert var == pytest.approx(expected, rel=0.1)


def test_frequency_response_passive_closed_form_and_skyhook_equivalence(out):
    fr = pd.read_csv(out / "freq_response.csv")
    f = fr["f"].to_numpy()
    assert f[0] == pytest.approx(0.1) and f[-1] == pytest.approx(50.0)
    # passive quarter car, per unit road height: a 2x2 complex solve
    s = 2j * np.pi * f
    z = C1 * s + K1
    det = (MS * s ** 2 + z) * (MU * s ** 2 + z + KT) - z ** 2
    xs = z * KT / det
    xu = (MS * s ** 2 + z) * KT / det
    np.testing.assert_allclose(fr["acc_passive"], np.abs(s ** 2 * xs), rtol=1e-5)
    np.testing.assert_allclose(fr["travel_passive"], np.abs(xu - xs), rtol=1e-5)
    np.testing.assert_allclose(fr["dtl_passive"], np.abs(KT * (1 - xu)), rtol=1e-5)
    # PI on body acceleration from rest = skyhook c_sky = ki plus mass kp
    for o in ("acc", "travel", "dtl"):
        np.testing.assert_allclose(fr[f"{o}_active"], fr[f"{o}_skyhook"], rtol=1e-5)
    # ISO 2631-1 Table 3: |Wk| = 0.482 at 1 Hz, 1.054 at 6.3 Hz
    logf = np.log(f)
    assert np.interp(np.log(1.0), logf, fr["wk_gain"]) == pytest.approx(0.482, rel=0.01)
    assert np.interp(np.log(6.3), logf, fr["wk_gain"]) == pytest.approx(1.054, rel=0.01)


def test_printed_equations_are_unstable_and_ours_are_not(out):
    eig = pd.read_csv(out / "printed_eigenvalues.csv")
    # eq. (3)-(5) as printed, Table 3, written out: x = (xs, vs, xu, vu, x3)
    a = -(K1 - K2) / C2  # coefficient of x3 in x3' = vu - (k1 (x3 - xs) + k2 (xu - x3)) / c2
    x3dot = np.array([K1 / C2, 0.0, -K2 / C2, 1.0, a])
    body = np.array([0.0, -C1, K1, C1, -K1]) / MS
    wheel = (np.array([0.0, C1, -KT - K2, -C1 - C2, K2]) + C2 * x3dot) / MU
    A = np.array([[0, 1, 0, 0, 0], body, [0, 0, 0, 1, 0], wheel, x3dot], float)
    lam = np.sort_complex(np.linalg.eigvals(A))
    got = eig[(eig.design == "Table 3") & (eig.model == "printed eq. (3)-(5)")]
    got = np.sort_complex(got["re"].to_numpy() + 1j * got["im"].to_numpy())
    np.testing.assert_allclose(got, lam, rtol=1e-4, atol=1e-6)
    assert lam.real.max() > 1.0
    for model, group in eig.groupby("model"):
        if model.startswith("printed"):
            assert group.groupby("design")["re"].max().min() > 0, model
        else:
            assert group["re"].max() < 0, model
    step = pd.read_csv(out / "printed_step.csv")
    assert np.abs(step["xs_printed_3_5"]).max() > 5 * np.abs(step["xs_network"]).max()


def test_tables_quote_the_paper(out):
    from design.paper import TABLE6, TABLE7, TABLE8
    t6 = pd.read_csv(out / "table6_random.csv").set_index("parameter")
    t7 = pd.read_csv(out / "table7_step.csv").set_index("parameter")
    for frame, paper in ((t6, TABLE6), (t7, TABLE7)):
        for v, (initial, optimal) in paper.items():
            assert (frame.loc[v, "initial"], frame.loc[v, "paper_optimal"]) == (initial, optimal)
    t8 = pd.read_csv(out / "table8_pi.csv").set_index("gain")
    for gain, (initial, random, step) in TABLE8.items():
        assert tuple(t8.loc[gain, ["initial", "paper_random", "paper_step"]]) == (initial, random, step)
    for table in (t6, t7):  # our optimum inside the Table 5 box
        for v in ("c1", "k1", "c2", "k2"):
            assert table.loc[v, "lower"] <= table.loc[v, "our_optimal"] <= table.loc[v, "upper"]
    crit = pd.read_csv(out / "criteria.csv")
    assert set(crit["system"]) == {"passive", "twin", "active", "active_paper_gains"}


# ---------------------------------------------------------------- command line

@pytest.mark.parametrize("argv", [["--max-generations", "0"], ["--seed", "-1"], ["--bogus"],
                                  ["--road-seed", "x"], ["--noise-seeds", "0"]])
def test_bad_flags_exit_2_with_one_line(capsys, argv):
    code = _load_script().main(argv)
    err = capsys.readouterr().err
    assert code == 2
    assert err.strip().count("\n") == 0 and "error" in err


def test_out_that_is_a_file_exits_2(tmp_path, capsys):
    f = tmp_path / "a_file"
    f.write_text("x")
    assert _load_script().main(["--quick", "--out", str(f)]) == 2
    assert "not a folder" in capsys.readouterr().err


def test_report_template_fill():
    """The report template: ``{x:5}`` is 5 significant figures, other specs are
    ``str.format``'s, and a line that is a field alone and comes out empty is
    left out (blank lines of the template stay)."""
    from design.study.report import fill
    template = "# T\n\n{note}\nJ = {j:5} ({w:g}, {n}){tail}\n\n{table}\n"
    values = {"note": "", "j": 0.703542119, "w": 0.5, "n": 3, "tail": "", "table": "| a |\n|---|"}
    assert fill(template, values) == "# T\n\nJ = 0.70354 (0.5, 3)\n\n| a |\n|---|\n"
    values |= {"note": "**Quick run**\n", "tail": "."}
    expected = "# T\n\n**Quick run**\n\nJ = 0.70354 (0.5, 3).\n\n| a |\n|---|\n"
    assert fill(template, values) == expected


def test_frame_table_cells_by_column_name_or_function():
    from design.study.report import frame_table
    frame = pd.DataFrame({"name": ["a", "b"], "x": [1.5, float("nan")]})
    columns = (("name", "name"), ("x (m)", lambda row: "" if math.isnan(row["x"]) else f"{row['x']:g}"))
    assert frame_table(frame, columns) == "| name | x (m) |\n|---|---|\n| a | 1.5 |\n| b |  |"
