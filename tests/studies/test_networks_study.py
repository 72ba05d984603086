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
    (["--bounds", "q=1:2", "--network", "k | c | b"], "no network of this run has a free element q"),
])
def test_bad_arguments(tmp_path, capsys, argv, message):
    study = load_study("networks")
    code = study.main(["--quick", "--quiet", "--vehicles", "table3", "--static-stiffness",
                       "20000", "--out", str(tmp_path)] + argv)
    assert code == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


@pytest.fixture(scope="module")
def search3(tmp_path_factory):
    """``--quick --search 3`` on smith_wang: ``(study, folder, networks_search.csv)``."""
    out = tmp_path_factory.mktemp("search3")
    study = load_study("networks")
    assert study.main(["--quick", "--quiet", "--search", "3", "--vehicles", "smith_wang",
                       "--out", str(out)]) == 0
    return study, out, pd.read_csv(out / "networks_search.csv")


def test_structure_search(search3):
    """--search 3: every valid structure ranked; the passive structure reproduces
    the reference (improvement ~ 0), feasible rows meet the travel limit, no structure
    is worse than one it contains."""
    study, out, frame = search3
    assert sorted(frame["structure"]) == sorted(["P(c,k)", "P(S(b,c),k)", "P(S(c,k),k)",
                                                 "P(b,c,k)", "S(P(c,k),k)"])
    assert list(frame["rank"]) == list(range(1, len(frame) + 1))
    ranked = frame.sort_values(["feasible", "objective", "n_elements"],
                               ascending=[False, True, True])
    assert list(ranked["rank"]) == list(frame["rank"])
    limit = float(frame["limit"].iloc[0].split("<=")[1])
    passive_row = frame[frame["structure"] == "P(c,k)"].iloc[0]
    assert passive_row["improvement"] == pytest.approx(0.0, abs=1e-6)
    assert passive_row["sws_rms"] == pytest.approx(limit, rel=1e-5)  # the label has 6 digits
    ok = frame[frame["feasible"]]
    assert (ok["sws_rms"] <= limit * (1 + 1e-5)).all()
    assert (frame["static_stiffness"] == 40000.0).all()
    with_case = frame.dropna(subset=["nested_bound"])
    assert len(with_case) == 4 and (with_case["objective"] <=
                                     with_case["nested_bound"] * (1 + 1e-6)).all()
    # a series spring is no help here: its optimum is the passive car's, as a limit
    # (the spring rigid), which its designs approach within the box
    limits = frame[frame["method"] == "limit"]
    assert set(limits["structure"]) <= {"P(S(c,k),k)", "S(P(c,k),k)"}
    assert (limits["limit_gap"] <= 1e-2).all()
    assert np.isinf(limits[["k1", "k2"]].to_numpy()).any(axis=1).all()
    inputs = json.loads((out / "networks_search_inputs.json").read_text())
    assert inputs["counts"] == {"2": {"structures": 6, "valid": 1},
                                "3": {"structures": 20, "valid": 4}}
    assert study.main(["--quiet", "--search", "3", "--network", "b1 - k1 | c1 | k2",
                       "--out", str(out / "x")]) == 2  # four elements: not in --search 3


@pytest.mark.slow
def test_structure_search_on_dask_equals_the_local_one(search3, tmp_path):
    """--workers 2: each structure of a size is one task on a local Dask cluster; the
    ranking, designs and criteria are the local run's to the CSV's ten digits, and the
    travel limit's violation (a rounding-level number) to 1e-12 of the limit. The effort
    (``nfev``, ``nit``) is not compared: a Dask worker runs BLAS on one thread, whose
    last bits steer IPOPT's path, and a structure whose optimum is a limit ties its
    starts to round-off."""
    study, _, local = search3
    argv = ["--quick", "--quiet", "--search", "3", "--vehicles", "smith_wang", "--out"]
    assert study.main(argv + [str(tmp_path / "dask"), "--workers", "2"]) == 0
    dask = pd.read_csv(tmp_path / "dask" / "networks_search.csv")
    effort = ["max_violation", "nfev", "nit"]
    pd.testing.assert_frame_equal(local.drop(columns=effort), dask.drop(columns=effort))
    limit = float(local["limit"].iloc[0].split("<=")[1])
    np.testing.assert_allclose(local["max_violation"], dask["max_violation"], rtol=0,
                               atol=1e-12 * limit)
    assert study.main(argv + [str(tmp_path / "x"), "--workers", "0"]) == 2


SUBSET = ["b1 - k1 | c1 | k2", "c1 - k1 | b1 | k2", "(b1 | k1) - c1 | k2",
          "b1 - c1 | b2 | k1", "(c1 | k1) - b1 | k2", "(b1 | c1) - k1 | k2"]
"""Four-element structures of the issue and their neighbours: with every structure
they contain, the search of :func:`test_independent_reoptimisation_finds_nothing_better`."""


@pytest.fixture(scope="module")
def search4(tmp_path_factory):
    """``--search 4`` on smith_wang restricted to :data:`SUBSET` and what it contains."""
    out = tmp_path_factory.mktemp("search4")
    study = load_study("networks")
    argv = ["--quiet", "--search", "4", "--vehicles", "smith_wang", "--random-starts", "2",
            "--out", str(out)]
    for t in SUBSET:
        argv += ["--network", t]
    assert study.main(argv) == 0
    return pd.read_csv(out / "networks_search.csv")


def _scipy_criteria(model, p, q):
    """acc_wk_rms and sws_rms of ``model`` at ``p`` on a white road velocity of
    intensity ``q``: the model's linearisation, the Wk cascade built with scipy.signal
    (tests/reference.wk_scipy) and scipy's Lyapunov solver, in coordinates relative to
    the road (T = -A^-1 B, the road's translation)."""
    import scipy.linalg
    from reference import wk_scipy
    A, B, C, _ = model.linearize(p)
    T = -np.linalg.solve(A, B)
    Aw, Bw, Cw, _ = wk_scipy()
    ca, ct = C[model.output_index("acc")], C[model.output_index("travel")]
    n, nw = A.shape[0], Aw.shape[0]
    Aa = np.block([[A, np.zeros((n, nw))], [Bw @ ca[None, :], Aw]])
    G = np.vstack([-T, np.zeros((nw, 1))])
    P = scipy.linalg.solve_continuous_lyapunov(Aa, -q * G @ G.T)
    wk = np.r_[np.zeros(n), Cw[0]]
    return math.sqrt(wk @ P @ wk), math.sqrt(ct @ P[:n, :n] @ ct)


def test_independent_reoptimisation_finds_nothing_better(search4):
    """For every structure of the restricted search (at least ten), SLSQP on the log10
    element values in the same box under the same travel limit, the criteria from
    scipy's Lyapunov solver (not the project's evaluator), from two points near the
    reported optimum and three seeded random points of the box, finds no feasible
    design better than the reported optimum beyond 1e-6."""
    from scipy.optimize import minimize as scipy_minimize
    from design.evaluate.closed_form import road_intensity
    from models.network import parse
    study = load_study("networks")
    frame = search4
    assert len(frame) >= 10 and (frame["nested_bound"].isna().sum() == 1)
    car, q = vehicle("smith_wang"), road_intensity(RandomRoad("D", 20.0))
    limit = float(frame["limit"].iloc[0].split("<=")[1])
    rng = np.random.default_rng(2)
    for _, r in frame.iterrows():
        net = parse(r["network"])
        static = study.static_spring(net)
        box = study.search_bounds(net, static, 40000.0, car)
        names = list(box)
        lo, hi = (np.log10([box[n][i] for n in names]) for i in (0, 1))
        m = network_model(net, car, static=static, kstatic=40000.0,
                          **study.search_start(net, box, 40000.0, car))

        cache = {}

        def crit(t):
            key = tuple(t)
            if key not in cache:
                p = m.p(m.defaults.replace(**dict(zip(names, 10.0 ** np.asarray(t)))))
                try:
                    cache[key] = _scipy_criteria(m, p, q)
                except (ValueError, np.linalg.LinAlgError):
                    cache[key] = (math.inf, math.inf)
            return cache[key]
        reported = np.log10(np.clip([r[n] for n in names], [box[n][0] for n in names],
                                    [box[n][1] for n in names]))
        starts = [np.clip(reported + rng.normal(0, 0.2, len(names)), lo, hi)
                  for _ in range(2)] + [rng.uniform(lo, hi) for _ in range(3)]
        best = math.inf
        for x0 in starts:
            res = scipy_minimize(lambda t: crit(t)[0], x0, method="SLSQP",
                                 bounds=list(zip(lo, hi)), options={"maxiter": 100},
                                 constraints=[{"type": "ineq",
                                               "fun": lambda t: 1 - crit(t)[1] / limit}])
            a, s = crit(res.x)
            if s <= limit * (1 + 1e-9) and np.isfinite(a):
                best = min(best, a)
        assert best >= r["objective"] * (1 - 1e-6), (r["network"], best, r["objective"])


def test_a_narrow_valley_is_found(tmp_path):
    """The light truck's ``(b1 | k1) - c1 | k2`` (the inerter and the spring in parallel
    tuned near the wheel hop, a narrow valley that random starts of the log box miss):
    the search's optimum is at least as good as scipy's differential evolution (a
    global method of its own) on the log10 element values of the study's physical
    box, criteria from scipy's Lyapunov solver, the travel limit as a penalty, then
    SLSQP from its best; only designs within the limit count."""
    from scipy.optimize import differential_evolution, minimize as scipy_minimize
    from design.evaluate.closed_form import road_intensity
    from models.network import parse
    study = load_study("networks")
    text = "(b1 | k1) - c1 | k2"
    assert study.main(["--quiet", "--search", "4", "--network", text, "--vehicles",
                       "light_truck", "--rolloff", "0", "--out", str(tmp_path)]) == 0
    frame = pd.read_csv(tmp_path / "networks_search.csv")
    r = frame[frame["network"] == text].iloc[0]
    limit = float(r["limit"].split("<=")[1])
    car, q = vehicle("light_truck"), road_intensity(RandomRoad("D", 20.0))
    net = parse(text)
    static = study.static_spring(net)
    box = study.default_bounds(net, static, 40000.0)
    names = list(box)
    lo, hi = (np.log10([box[n][i] for n in names]) for i in (0, 1))
    m = network_model(net, car, static=static, kstatic=40000.0, **study.start(net, box))

    def crit(t):
        p = m.p(m.defaults.replace(**dict(zip(names, 10.0 ** np.asarray(t)))))
        try:
            return _scipy_criteria(m, p, q)
        except (ValueError, np.linalg.LinAlgError):
            return math.inf, math.inf

    def penalised(t):
        a, s = crit(t)
        return a + 100 * max(0.0, s / limit - 1) if np.isfinite(a) else 1e6
    de = differential_evolution(penalised, list(zip(lo, hi)), seed=1, maxiter=30,
                                popsize=10, tol=0, polish=False)
    sq = scipy_minimize(lambda t: crit(t)[0], de.x, method="SLSQP", bounds=list(zip(lo, hi)),
                        constraints=[{"type": "ineq", "fun": lambda t: 1 - crit(t)[1] / limit}])
    found = [a for a, s in (crit(de.x), crit(sq.x)) if s <= limit and np.isfinite(a)]
    assert found and r["objective"] <= min(found) * (1 + 1e-6), (r["objective"], found)


def test_a_network_worse_than_one_it_contains_is_refused(tmp_path, capsys, monkeypatch):
    """With the limit's confirmation disabled (the box must reach a contained optimum
    exactly, no pull-in, no trend), a series spring's best design in the box, a few
    1e-6 above the passive car it contains as the spring turns rigid, is a violation:
    the study names it on stderr, exits 1 and writes no table."""
    study = load_study("networks")
    monkeypatch.setattr(study, "LIMIT_GAP", 0.0)
    monkeypatch.setattr(study, "PULL", 0)
    code = study.main(["--quick", "--quiet", "--search", "3", "--vehicles", "smith_wang",
                       "--out", str(tmp_path)])
    assert code == 1
    err = capsys.readouterr().err
    assert "c1 - k1 | k2" in err and "worse than a structure they contain" in err
    assert err.count("\n") == 1
    assert not (tmp_path / "networks_search.csv").exists()


def test_a_limit_beyond_the_evaluators_edge_is_confirmed_at_the_edge(tmp_path):
    """On the light truck (no tyre damping) an inerter beside the solved spring, in
    series with a second spring, leaves an undamped internal mode as that spring turns
    rigid: the stationary evaluator refuses the car from about 4e6 N/m, a decade
    inside the box's end, where the objective is still falling towards ``b1 | c1 |
    k1``'s optimum. The pull locates that edge within its decade, so the box's closest
    approach comes within the limit gap and the limit is confirmed (a decade short,
    8 % off, it was a violation and the study exited 1)."""
    study = load_study("networks")
    assert study.main(["--quiet", "--search", "4", "--network", "(b1 | k1) - k2 | c1",
                       "--vehicles", "light_truck", "--out", str(tmp_path)]) == 0
    frame = pd.read_csv(tmp_path / "networks_search.csv").set_index("network")
    row, inner = frame.loc["(b1 | k1) - k2 | c1"], frame.loc["b1 | c1 | k1"]
    assert row["method"] == "limit" and np.isinf(row["k2"])
    assert row["objective"] == inner["objective"] == row["nested_bound"]
    assert row["limit_gap"] <= study.LIMIT_GAP
    gap = row["own_objective"] / inner["objective"] - 1
    assert 0 <= gap <= study.LIMIT_GAP
