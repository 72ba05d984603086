"""studies/networks.py: networks at equal static stiffness.

References: models.passive() on the vehicle (not the network builder) for the
passive rows; the static stiffness of each reported design from its model's
low-frequency travel response (not the DC formula); the improvement
recomputed from the CSV's objectives; a rerun for byte-identical data files.
"""

import json
import math

import numpy as np
import pandas as pd
import pytest

from design.evaluate.stationary import Stationary
from models import passive
from models.network import network_model
from models.road import RandomRoad
from models.vehicles import vehicle

from _study import load_study

ARGS = ["--quick", "--quiet", "--vehicles", "smith_wang", "--static-stiffness", "30000",
        "--network", "k | c | b", "--network", "c1 | k1 - (k2 | c2)", "--rolloff", "0", "20"]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("networks")
    study = load_study("networks")
    assert study.main(ARGS + ["--out", str(out)]) == 0
    return study, out, pd.read_csv(out / "networks.csv")


def test_rows_and_columns(run):
    _, out, frame = run
    assert set(frame["method"]) == {"es", "ipopt", "ipopt_from_es", "best"}
    assert set(frame["network"]) == {"k | c", "k | c | b", "c1 | k1 - (k2 | c2)"}
    assert len(frame) == 2 * 3 * 4          # roll-offs x networks x methods
    for col in ("static_stiffness", "objective", "improvement", "acc_wk_rms", "dtl_rms",
                "k", "c", "b", "c1", "k1", "k2", "c2", "es_rel_diff"):
        assert col in frame, col
    inputs = json.loads((out / "networks_inputs.json").read_text())
    assert inputs["static_spring"] == {"k | c": "k", "k | c | b": "k",
                                       "c1 | k1 - (k2 | c2)": "k1"}
    assert (out / "networks_improvement.png").stat().st_size > 0


def test_passive_rows_against_models_passive(run):
    _, _, frame = run
    car = vehicle("smith_wang")
    road = RandomRoad("D", 20.0)
    for _, r in frame[(frame["network"] == "k | c") & (frame["rolloff"] == 0)].iterrows():
        m = passive(car.passive(c1=r["c"], k1=r["k"]))
        got = Stationary(m, road).criteria(m.p())
        assert r["k"] == pytest.approx(30000.0, rel=1e-12)
        assert r["acc_wk_rms"] == pytest.approx(got["acc_wk_rms"], rel=1e-9)
        assert r["dtl_rms"] == pytest.approx(got["dtl_rms"], rel=1e-9)


def test_equal_static_stiffness_and_improvement(run):
    _, _, frame = run
    for _, r in frame.iterrows():
        names = [n for n in ("k", "c", "b", "c1", "k1", "k2", "c2")
                 if not math.isnan(r[n])]
        m = network_model(r["network"], "smith_wang", **{n: r[n] for n in names})
        # the realisation at low frequency: travel / road -> ms s^2 / K
        A, B, C, _ = m.linearize(m.p())
        k = []
        for s in (1e-2j, 2e-2j):  # low enough for O(w^2), high enough to be well conditioned
            travel = (C @ np.linalg.solve(s * np.eye(m.nx) - A, B))[m.output_index("travel"), 0]
            k.append((250.0 * s**2 / travel).real)
        assert (4 * k[0] - k[1]) / 3 == pytest.approx(30000.0, rel=1e-6)  # O(w^2) removed
        ref = frame[(frame["network"] == "k | c") & (frame["method"] == r["method"])
                    & (frame["rolloff"] == r["rolloff"])]["objective"].iloc[0]
        # the CSV holds 10 significant digits
        assert r["improvement"] == pytest.approx((ref - r["objective"]) / ref, rel=1e-6,
                                                 abs=1e-9)
    best = frame[frame["method"] == "best"]
    es_ip = frame[frame["method"] != "best"]
    for key, f in es_ip.groupby(["network", "rolloff"]):
        b = best[(best["network"] == key[0]) & (best["rolloff"] == key[1])]["objective"]
        assert float(b.iloc[0]) == f["objective"].min()


def test_rerun_is_byte_identical(run, tmp_path):
    study, out, _ = run
    assert study.main(ARGS + ["--out", str(tmp_path)]) == 0
    for name in ("networks.csv", "networks_improvement.csv"):
        assert (tmp_path / name).read_bytes() == (out / name).read_bytes(), name


@pytest.mark.parametrize("argv, message", [
    (["--network", "k | c +"], "unexpected"),
    (["--network", "k | k2 - b"], "no damper"),
    (["--static-stiffness", "-5"], "static-stiffness"),
    (["--vehicles", "bus"], "invalid choice"),
    (["--objective", "nothing"], "unknown criterion"),
    (["--bounds", "q=1:2", "--network", "k | c | b"], "not a design variable"),
])
def test_bad_arguments(tmp_path, capsys, argv, message):
    study = load_study("networks")
    code = study.main(["--quick", "--quiet", "--vehicles", "table3", "--static-stiffness",
                       "20000", "--out", str(tmp_path)] + argv)
    assert code == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_structure_search(tmp_path):
    """--search 3: every valid structure ranked; the passive structure reproduces
    the reference (improvement ~ 0), feasible rows meet the travel limit."""
    study = load_study("networks")
    assert study.main(["--quick", "--quiet", "--search", "3", "--vehicles", "smith_wang",
                       "--out", str(tmp_path)]) == 0
    frame = pd.read_csv(tmp_path / "networks_search.csv")
    assert sorted(frame["structure"]) == sorted(["P(c,k)", "P(S(b,c),k)", "P(S(c,k),k)",
                                                 "P(b,c,k)", "S(P(c,k),k)"])
    assert list(frame["rank"]) == list(range(1, len(frame) + 1))
    ranked = frame.sort_values(["feasible", "objective"], ascending=[False, True])
    assert list(ranked["rank"]) == list(frame["rank"])
    limit = float(frame["limit"].iloc[0].split("<=")[1])
    passive_row = frame[frame["structure"] == "P(c,k)"].iloc[0]
    assert passive_row["improvement"] == pytest.approx(0.0, abs=1e-6)
    assert passive_row["sws_rms"] == pytest.approx(limit, rel=1e-5)  # the label has 6 digits
    ok = frame[frame["feasible"]]
    assert (ok["sws_rms"] <= limit * (1 + 1e-5)).all()
    assert (frame["static_stiffness"] == 40000.0).all()
    inputs = json.loads((tmp_path / "networks_search_inputs.json").read_text())
    assert inputs["counts"] == {"2": {"structures": 6, "valid": 1},
                                "3": {"structures": 20, "valid": 4}}
    assert study.main(["--quiet", "--search", "3", "--network", "k | c",
                       "--out", str(tmp_path)]) == 2


@pytest.mark.slow
def test_structure_search_on_dask_equals_the_local_one(tmp_path):
    """--workers 2: each structure is one task on a local Dask cluster; the ranking,
    designs and criteria are the local run's to the CSV's ten digits, and the travel
    limit's violation (a rounding-level number) to 1e-12 of the limit."""
    study = load_study("networks")
    argv = ["--quick", "--quiet", "--search", "3", "--vehicles", "smith_wang", "--out"]
    assert study.main(argv + [str(tmp_path / "local")]) == 0
    assert study.main(argv + [str(tmp_path / "dask"), "--workers", "2"]) == 0
    local, dask = (pd.read_csv(tmp_path / d / "networks_search.csv") for d in ("local", "dask"))
    pd.testing.assert_frame_equal(local.drop(columns="max_violation"),
                                  dask.drop(columns="max_violation"))
    limit = float(local["limit"].iloc[0].split("<=")[1])
    np.testing.assert_allclose(local["max_violation"], dask["max_violation"], rtol=0,
                               atol=1e-12 * limit)
    assert study.main(argv + [str(tmp_path / "x"), "--workers", "0"]) == 2
