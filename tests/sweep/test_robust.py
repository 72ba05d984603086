"""Tests of the robust-design helpers of design.sweep.run and of studies/robust_design.py.

The mean and spread of the cost are checked against numpy on the sweep frame,
MeanProblem against its member problems one by one and against a
TimeDomainProblem holding all the roads, and the study's CSV against
independent re-evaluations (held-out seeds, the stationary cost). Horizons are
short (2 s at 2 ms).
"""
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from _study import load_study

from design.optimize.methods import minimize
from design.paper import TABLE5_BOUNDS, twin_problem
from design.problem.scenario import Scenario
from design.sweep import latin_hypercube, robust_cost, robust_problem, sweep
from design.problem import MeanProblem

ROOT = Path(__file__).resolve().parents[2]
H, DT = 2.0, 2e-3
VARS = ["c1", "k1", "c2", "k2"]
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def scen(seed=1, **kw):
    kw.setdefault("horizon", H)
    kw.setdefault("dt", DT)
    return Scenario(seeds=(seed,), **kw)


SEEDS = [scen(seed=s) for s in (1, 2, 3)]


@pytest.fixture(scope="module")
def designs():
    return latin_hypercube(TABLE5_BOUNDS, 6, rng=11)


@pytest.fixture(scope="module")
def frame(designs):
    return sweep(designs, SEEDS + [scen(seed=4, speed=30.0)], chunk_size=4)


# ------------------------------------------------------------------ robust_cost

@pytest.mark.parametrize("ddof", [0, 1])
def test_robust_cost_equals_numpy(frame, designs, ddof):
    rc = robust_cost(frame, ddof=ddof)
    assert list(rc.design) == list(range(len(designs)))
    assert (rc.n_scenarios == 4).all()
    np.testing.assert_array_equal(rc[VARS].to_numpy(), designs[VARS].to_numpy())
    for d, row in rc.set_index("design").iterrows():
        c = frame.loc[frame.design == d, "cost"].to_numpy()
        assert row.cost_mean == np.mean(c)
        assert row.cost_std == np.std(c, ddof=ddof)
        assert row.cost_min == np.min(c) and row.cost_max == np.max(c)


def test_robust_cost_without_design_column_and_with_inf():
    f = pd.DataFrame({"c1": [1.0, 1.0, 2.0, 2.0], "cost": [0.5, 0.7, 0.9, math.inf]})
    rc = robust_cost(f, variables=["c1"])
    assert list(rc.c1) == [1.0, 2.0]
    assert rc.cost_mean.iloc[0] == pytest.approx(0.6) and rc.cost_std.iloc[0] == pytest.approx(0.1)
    assert rc.cost_mean.iloc[1] == math.inf and rc.cost_max.iloc[1] == math.inf
    with pytest.raises(ValueError, match="variables"):
        robust_cost(f)


# ------------------------------------------------------------------ MeanProblem

def test_mean_problem_is_the_mean_of_its_problems(designs):
    problems = [twin_problem(s) for s in SEEDS]
    mp = MeanProblem(problems, names=["a", "b", "c"])
    X = designs[VARS].to_numpy()
    got = mp.evaluate(X)
    each = [p.evaluate(X) for p in problems]
    costs = np.column_stack([e.cost.to_numpy() for e in each])
    for i in range(len(X)):
        c = costs[i]
        assert got.cost.iloc[i] == pytest.approx(sum(c) / 3, rel=1e-15)
        assert got.cost_std.iloc[i] == pytest.approx(np.std(c), rel=1e-12)
        assert got.cost_min.iloc[i] == c.min() and got.cost_max.iloc[i] == c.max()
        assert got["cost[b]"].iloc[i] == c[1]
        assert got.dtl_rms.iloc[i] == pytest.approx(np.mean([e.dtl_rms.iloc[i] for e in each]),
                                                    rel=1e-15)
    np.testing.assert_array_equal(mp(X), got.cost.to_numpy())
    np.testing.assert_array_equal(got[VARS].to_numpy(), X)
    assert mp.variables == tuple(VARS) and np.array_equal(mp.bounds, problems[0].bounds)
    np.testing.assert_array_equal(mp.x0, problems[0].x0)
    lo, hi = mp.bounds.T
    x = [lo[0], hi[1], (lo[2] + hi[2]) / 2, (lo[3] + hi[3]) / 2]
    assert mp.active_bounds(x) == {"c1": "lower", "k1": "upper"}

    # the same mean as one TimeDomainProblem holding the three roads
    multi = twin_problem(Scenario(seeds=(1, 2, 3), horizon=H, dt=DT))
    np.testing.assert_allclose(multi(X), got.cost.to_numpy(), rtol=1e-14)


def test_mean_problem_rejects_mismatches():
    a = twin_problem(SEEDS[0])
    with pytest.raises(ValueError, match="variables"):
        MeanProblem([a, twin_problem(SEEDS[1], variables=("c1", "k1"))])
    with pytest.raises(ValueError, match="bounds"):
        wider = {**TABLE5_BOUNDS, "c1": (0.8 * TABLE5_BOUNDS["c1"][0], TABLE5_BOUNDS["c1"][1])}
        MeanProblem([a, twin_problem(SEEDS[1], bounds=wider)])
    with pytest.raises(ValueError):
        MeanProblem([])
    with pytest.raises(ValueError, match="name"):
        MeanProblem([a], names=["x", "y"])


def test_robust_problem_matches_the_sweep(frame, designs):
    scs = SEEDS + [scen(seed=4, speed=30.0)]
    rp = robust_problem(scs)
    assert len(rp.problems) == 4 and rp.names[3] == scs[3].label
    np.testing.assert_allclose(rp(designs[VARS].to_numpy()),
                               robust_cost(frame).cost_mean.to_numpy(), rtol=1e-14)
    # stationary: the seeds are the same road, counted once
    st = robust_problem(scs, stationary=True)
    assert len(st.problems) == 2
    sub = robust_problem(SEEDS, variables=("c2", "k2"), bounds=TABLE5_BOUNDS)
    assert sub.variables == ("c2", "k2") and sub(sub.bounds[:, 0][None, :]).shape == (1,)


def test_es_minimises_a_mean_problem():
    mp = robust_problem(SEEDS[:2], variables=("c2", "k2"))
    res = minimize(mp, "es", max_generations=3, mu=2, lam=8)
    x = res.x
    assert np.all(x >= mp.bounds[:, 0]) and np.all(x <= mp.bounds[:, 1])
    assert res.criteria["cost"] == mp(x[None, :])[0] and math.isfinite(res.criteria["cost"])
    assert "dtl_rms" in res.criteria and res.nfev >= 8


def test_normalised_cost_ignores_class_and_speed_but_not_f0(designs):
    """A linear car normalised by the passive car on the same road: scaling the
    road amplitude (class, speed at fixed f0) cannot change the cost. This is
    why the study's speed and class series do not move the optimum."""
    X = designs[VARS].to_numpy()
    base = twin_problem(scen())(X)
    for kw in ({"road_class": "C"}, {"road_class": "E"}, {"speed": 10.0}, {"speed": 30.0}):
        # the stationary start's eigen-decompositions round off at about 1e-11
        np.testing.assert_allclose(twin_problem(scen(**kw))(X), base, rtol=1e-10)
        np.testing.assert_allclose(twin_problem(scen(**kw), stationary=True)(X),
                                   twin_problem(scen(), stationary=True)(X), rtol=1e-12)
    assert not np.allclose(twin_problem(scen(f0=0.5))(X), base, rtol=1e-6)


# ------------------------------------------------------- studies/robust_design.py

def _load_script(name):
    return load_study(name)


study = _load_script("robust_design")


@pytest.mark.slow
def test_study_quick(tmp_path, capsys):
    code = study.main(["--quick", "--quiet", "--out", str(tmp_path)])
    out, err = capsys.readouterr()
    assert code == 0, err
    png = (tmp_path / "robust_design.png").read_bytes()
    assert png[:8] == PNG_SIGNATURE and png[12:16] == b"IHDR"
    table = pd.read_csv(tmp_path / "robust_design.csv")
    meta = json.loads((tmp_path / "robust_design.json").read_text())
    es = table[table.method == "es"].reset_index(drop=True)
    # the quick series: seeds 1, 2; two speeds twice (f0 = 0, f0 = cutoff v); two classes
    assert list(es.series) == ["seeds"] * 2 + ["speed"] * 2 + ["speed_cutoff"] * 2 + ["class"] * 2
    assert list(es[es.series == "seeds"].n_seeds) == [1, 2]
    cut = es[es.series == "speed_cutoff"]
    np.testing.assert_allclose(cut.f0, 0.011 * cut.speed)
    for v in VARS:
        lo, hi = TABLE5_BOUNDS[v]
        assert ((es[v] >= lo) & (es[v] <= hi)).all()
        np.testing.assert_allclose(es[f"s_{v}"], (es[v] - lo) / (hi - lo), rtol=1e-12)
    # every ES row: its training cost, held-out cost and stationary cost re-evaluated
    r = es.iloc[1]                                   # 2 seeds, class D, 20 m/s
    x = r[VARS].to_numpy(float)[None, :]
    train = robust_problem([scen(road_class=r.road_class, speed=r.speed, f0=r.f0, seed=s)
                            for s in (1, 2)]).evaluate(x).iloc[0]
    assert r.cost == pytest.approx(train.cost, rel=1e-12)
    assert r.cost_std == pytest.approx(train.cost_std, rel=1e-9)
    held = Scenario("random", r.road_class, r.speed, r.f0, (1001, 1002), H, DT)
    assert r.cost_valid == pytest.approx(twin_problem(held)(x)[0], rel=1e-12)
    stat = twin_problem(scen(road_class=r.road_class, speed=r.speed), stationary=True)
    assert r.cost_stationary == pytest.approx(stat(x)[0], rel=1e-12)
    # the stationary optimum of the base road and the distance to it
    ip = table[(table.method == "ipopt_stationary") & (table.road_class == "D")
               & (table.speed == 20.0)].iloc[0]
    assert ip.cost == pytest.approx(stat(ip[VARS].to_numpy(float)[None, :])[0], rel=1e-9)
    span = np.array([TABLE5_BOUNDS[v][1] - TABLE5_BOUNDS[v][0] for v in VARS])
    d = np.max(np.abs(r[VARS].to_numpy(float) - ip[VARS].to_numpy(float)) / span)
    assert r.distance_to_stationary == pytest.approx(d, rel=1e-9)
    assert ip.cost <= stat(x)[0] + 1e-9          # IPOPT's optimum is no worse than the ES one
    # class invariance of a linear car: the class series optima coincide
    cls = es[es.series == "class"][VARS].to_numpy(float)
    np.testing.assert_allclose(cls[0], cls[1], rtol=1e-9)
    # findings
    f = meta["findings"]
    assert set(f["series"]) == {"seeds", "speed", "speed_cutoff", "class"}
    assert f["seeds"]["counts"] == [1, 2] and len(f["seeds"]["movement"]) == 1
    assert meta["inputs"]["validation_seeds"] == [1001, 1002] and meta["inputs"]["quick"]
    assert "wrote" in out


@pytest.mark.parametrize("argv, needle", [
    (["--mu", "24", "--lam", "24"], "must be > --mu"),
    (["--horizon", "1.0005"], "multiple"),
    (["--out", "/proc/no/such/dir"], "cannot write"),
    (["--classes", "Z"], "invalid choice"),
])
def test_study_usage_errors(capsys, argv, needle):
    assert study.main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and needle in err
