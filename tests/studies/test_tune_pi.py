"""Tests of studies/tune_pi.py, the PI tuning study (paper Table 8).

The script runs ``--quick`` headless in a temporary folder; every row of its
CSV is then re-simulated here from its reported gains and twin parameters
(MultipleShooting.run on a road regenerated from the recorded seed), the
criteria recomputed with numpy from the histories and the cost from a passive
reference simulated here. No optimum is hard-coded: the tests check that the
tuned gains are no worse than the paper's on the same cost.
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

from design.sweep import read_csv_exact

from design.paper import PI_BOUNDS, PI_GAINS, TABLE5_BOUNDS
from design.evaluate.shooting import MultipleShooting
from design.evaluate.start import StationaryStart, start_normals
from models import ActiveParameters, active_pi, passive
from models.road import RandomRoad, StepRoad

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "studies" / "tune_pi.py"
ROWS = ("paper_random", "paper_step", "es_random", "ipopt_random", "ipopt_stationary_random",
        "es_step", "ipopt_step")
LEADING = ("method", "kp", "ki", "cost", "acc_rms", "acc_wk_rms", "dtl_rms", "sws_rms",
           "fa_rms", "fa_peak")
EXTRAS = ("power_mean", "nfev", "c1", "k1", "c2", "k2")


def _load_script():
    return load_study("tune_pi")


tune_pi = _load_script()


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """``tune_pi.py --quick`` as a subprocess; (csv frame, inputs json, table text)."""
    out = tmp_path_factory.mktemp("tune_pi")
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, str(SCRIPT), "--quick", "--out", str(out)],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    frame = read_csv_exact(out / "tune_pi.csv")
    inputs = json.loads((out / "tune_pi_inputs.json").read_text())
    return frame, inputs, (out / "tune_pi_table.md").read_text()


def road_profile(inputs, kind):
    """The road of the run, regenerated from the recorded settings."""
    r, dt = inputs["roads"][kind], inputs["roads"]["dt"]
    if kind == "random":
        road = RandomRoad(road_class=r["road_class"], speed=r["speed"], f0=r["f0"])
        return road.profile(dt, r["horizon"], np.random.default_rng(r["seed"])), dt
    return StepRoad(height=r["height"], time=r["time"]).sample(dt, r["horizon"]), dt  # held


def numpy_criteria(h):
    rms = lambda c: float(np.sqrt(np.mean(h[c].to_numpy() ** 2)))
    return {"acc_rms": rms("acc"), "acc_wk_rms": rms("acc_wk"), "dtl_rms": rms("dtl"),
            "sws_rms": rms("travel"), "fa_rms": rms("fa"),
            "fa_peak": float(np.max(np.abs(h["fa"].to_numpy()))),
            "power_mean": float(np.mean(h["power"].to_numpy()))}


@pytest.fixture(scope="module")
def reevaluated(quick):
    """Each row re-simulated here: {method: (criteria, cost)}, and the references."""
    frame, inputs, _ = quick
    m, ref_model = active_pi(), passive()
    out, refs = {}, {}
    for kind in ("random", "step"):
        q, dt = road_profile(inputs, kind)
        n = len(q) - 1
        ev_ref, ev = MultipleShooting(ref_model, n, dt), MultipleShooting(m, n, dt)

        def x0(ev, p):  # random roads start stationary: the sample (tested against scipy
            if kind == "step":  # in tests/evaluate/test_stationary_start.py), the step at rest
                return None
            r = inputs["roads"]["random"]
            road = RandomRoad(road_class=r["road_class"], speed=r["speed"], f0=r["f0"])
            return StationaryStart(ev.model, road).sample(p, start_normals(r["seed"],
                                                                             1 + ev.model.nx))

        p_ref = ref_model.p()
        ref = numpy_criteria_passive(ev_ref.run(q, p_ref, x0=x0(ev_ref, p_ref)).history)
        refs[kind] = ref
        for _, row in frame[frame["road"] == kind].iterrows():
            params = ActiveParameters(c1=row.c1, k1=row.k1, c2=row.c2, k2=row.k2,
                                      kp=row.kp, ki=row.ki)
            p = m.p(params)
            crit = numpy_criteria(ev.run(q, p, x0=x0(ev, p)).history)
            cost = (0.5 * crit["acc_wk_rms"] / ref["acc_wk_rms"]
                    + 0.45 * crit["dtl_rms"] / ref["dtl_rms"]
                    + 0.05 * crit["sws_rms"] / ref["sws_rms"])
            out[row.method] = (crit, cost)
    return out, refs


def numpy_criteria_passive(h):
    rms = lambda c: float(np.sqrt(np.mean(h[c].to_numpy() ** 2)))
    return {"acc_rms": rms("acc"), "acc_wk_rms": rms("acc_wk"), "dtl_rms": rms("dtl"),
            "sws_rms": rms("travel")}


@pytest.mark.slow
def test_csv_rows_and_columns(quick):
    frame, inputs, table = quick
    assert tuple(frame["method"]) == ROWS
    assert tuple(frame.columns[:len(LEADING)]) == LEADING
    assert tuple(frame.columns[len(LEADING):len(LEADING) + len(EXTRAS)]) == EXTRAS
    assert np.isfinite(frame[list(LEADING[1:]) + ["power_mean"]].to_numpy(float)).all()
    for g, (lo, hi) in PI_BOUNDS.items():
        assert frame[g].between(lo, hi).all(), g
    for v, (lo, hi) in TABLE5_BOUNDS.items():
        assert frame[v].between(lo, hi).all(), v
    for kind in ("random", "step"):  # one twin per road, the one the json reports
        rows = frame[frame["road"] == kind]
        for v in TABLE5_BOUNDS:
            assert rows[v].nunique() == 1
            assert rows[v].iloc[0] == pytest.approx(inputs["twin"][kind][v], rel=1e-12)
    paper = frame.set_index("method")
    for kind in ("random", "step"):  # the paper's Table 8 gains, as design.paper holds them
        assert (paper.loc[f"paper_{kind}", "kp"], paper.loc[f"paper_{kind}", "ki"]) == (
            PI_GAINS[kind]["kp"], PI_GAINS[kind]["ki"])
    assert "paper initial" in table and "## Agreement" in table
    for kind in ("random", "step"):
        assert f"{kind}: es_{kind} vs ipopt_{kind}" in table


def test_rows_equal_independent_reevaluation(quick, reevaluated):
    frame, _, _ = quick
    again, _ = reevaluated
    for _, row in frame.iterrows():
        crit, cost = again[row.method]
        for k, v in crit.items():
            assert row[k] == pytest.approx(v, rel=1e-7, abs=1e-12), (row.method, k)
        assert row.cost == pytest.approx(cost, rel=1e-7), row.method


def test_cost_structure_and_passive_reference(quick, reevaluated):
    frame, inputs, _ = quick
    _, refs = reevaluated
    for kind, ref in refs.items():
        for k, v in ref.items():
            assert inputs["passive_reference"][kind][k] == pytest.approx(v, rel=1e-7)
        for _, row in frame[frame["road"] == kind].iterrows():
            j = (0.5 * row.acc_wk_rms / ref["acc_wk_rms"] + 0.45 * row.dtl_rms / ref["dtl_rms"]
                 + 0.05 * row.sws_rms / ref["sws_rms"])
            assert row.cost == pytest.approx(j, rel=1e-9), row.method


def test_tuned_gains_no_worse_than_paper(quick):
    frame, inputs, _ = quick
    cost = frame.set_index("method")["cost"]
    for kind in ("random", "step"):
        for m in (f"es_{kind}", f"ipopt_{kind}"):
            assert cost[m] <= cost[f"paper_{kind}"] + 1e-12, m
    # the stationary optimum carries its own (expected) cost as well
    st = frame.set_index("method").loc["ipopt_stationary_random", "stationary_cost"]
    assert math.isfinite(st) and st > 0
    assert {v["a"] for v in inputs["verdicts"]} >= {"es_random", "es_step"}


def test_saturated_run_es_only_on_twin_from_results(quick, tmp_path, capsys):
    """--fmax: ES rows only, |Fa| <= fmax; the twin read with --twin-from-results."""
    _, inputs, _ = quick
    twins = {}
    for kind in ("random", "step"):
        twins[kind] = {v: inputs["twin"][kind][v] * (1.01 if v == "k2" else 1.0)
                       for v in TABLE5_BOUNDS}
        pd.DataFrame([{"method": "paper", **{v: 1000.0 for v in TABLE5_BOUNDS}},
                      {"method": "es", **twins[kind]}]).to_csv(
            tmp_path / f"optimize_{kind}.csv", index=False)
    fmax = 120.0
    code = tune_pi.main(["--quick", "--fmax", str(fmax), "--max-generations", "2", "--mu", "1",
                         "--lam", "4", "--twin-from-results", "--out", str(tmp_path)])
    out, err = capsys.readouterr()
    assert code == 0, err
    frame = read_csv_exact(tmp_path / "tune_pi.csv")
    assert tuple(frame["method"]) == ("paper_random", "paper_step", "es_random", "es_step")
    assert (frame["fa_peak"] <= fmax * (1 + 1e-12)).all()
    assert (frame["fmax"] == fmax).all()
    for kind in ("random", "step"):
        rows = frame[frame["road"] == kind]
        for v in TABLE5_BOUNDS:
            assert (rows[v] == twins[kind][v]).all(), (kind, v)
    assert "IPOPT" in (tmp_path / "tune_pi_table.md").read_text()


@pytest.mark.parametrize("argv", [
    ["--fmax", "0"], ["--fmax", "-5"], ["--max-generations", "0"], ["--mu", "4", "--lam", "4"],
    ["--sigma0", "0.9"], ["--horizon-step", "1.5"], ["--horizon-random", "1.0005"],
    ["--shooting", "7"], ["--hessian", "newton"], ["--no-such-flag"], ["--twin-from-results"],
])
def test_bad_flags_exit_2(tmp_path, capsys, argv):
    code = tune_pi.main(["--quick", "--out", str(tmp_path)] + argv)
    _, err = capsys.readouterr()
    assert code == 2
    assert err.startswith("tune_pi.py: error:") and err.count("\n") == 1
    assert not (tmp_path / "tune_pi.csv").exists()
