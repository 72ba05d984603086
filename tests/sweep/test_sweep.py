"""Tests of design.sweep.run (design tables, batched / Dask / resumable sweeps) and
studies/sweep.py.

References are independent of the batched evaluator: every swept design is
re-simulated one by one with MultipleShooting.run (the trajectory Function,
not the batched kernel), the road regenerated from numpy normals, the
criteria recomputed with numpy from the time histories and the normalised cost
written out from the weights of Table 4. The Dask test runs a real
LocalCluster with two worker processes.

Horizons are short (2 s at 2 ms) and share one structure, so each process
compiles the kernels once.
"""
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from _study import load_study
from reference import stationary_sample

import design.sweep.run as sw
from design.paper import TABLE3, TABLE5_BOUNDS, WEIGHTS
from design.evaluate.shooting import MultipleShooting
from design.evaluate.stationary import Stationary
from design.problem.scenario import Scenario
from design.sweep import grid, latin_hypercube, read_sweep_csv, scenario_grid, sweep
from models import passive, twin
from models.road import RandomRoad, RoadProfile

ROOT = Path(__file__).resolve().parents[2]
H, DT = 2.0, 2e-3
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
W_ACC, W_DTL, W_SWS = WEIGHTS.acc, WEIGHTS.dtl, WEIGHTS.sws  # Table 4
VARS = ("c1", "k1", "c2", "k2")


def scen(seed=1, **kw):
    kw.setdefault("horizon", H)
    kw.setdefault("dt", DT)
    return Scenario(seeds=(seed,), **kw)


SCENARIOS = [scen(seed=1), scen(seed=2, road_class="E", speed=10.0),
             scen(road="step", step_time=0.5)]


@pytest.fixture(scope="module")
def designs():
    return latin_hypercube(TABLE5_BOUNDS, 11, rng=3)


@pytest.fixture(scope="module")
def local(designs):
    return sweep(designs, SCENARIOS, chunk_size=4)


# ----------------------------------------------------------------- design tables

def test_grid_is_full_factorial_with_exact_ends():
    b = {"c1": (800.0, 2400.0), "k2": (10000.0, 37000.0), "c2": (1.0, 2.0)}
    g = grid(b, {"c1": 3, "k2": 4, "c2": 1})
    assert list(g.columns) == ["c1", "k2", "c2"]
    assert len(g) == 12 and not g.duplicated().any()
    assert sorted(g.c1.unique()) == [800.0, 1600.0, 2400.0]
    assert g.k2.min() == 10000.0 and g.k2.max() == 37000.0
    assert np.allclose(np.diff(sorted(g.k2.unique())), 27000.0 / 3)
    assert (g.c2 == 1.5).all()                       # size 1: the midpoint
    assert (g.c1.iloc[:4] == 800.0).all()            # first variable slowest
    assert len(grid(b, 2)) == 8


@pytest.mark.parametrize("sizes", [0, {"c1": 2}, {"c1": 2, "k1": 2.5}])
def test_grid_rejects_bad_sizes(sizes):
    with pytest.raises(ValueError):
        grid({"c1": (1, 2), "k1": (1, 2)}, sizes)


@pytest.mark.parametrize("bounds", [{}, {"c1": (2, 1)}, {"c1": (0, math.inf)}, {"c1": "ab"}])
def test_bad_bounds(bounds):
    with pytest.raises(ValueError):
        latin_hypercube(bounds, 4, 1)


@pytest.mark.parametrize("n", [1, 7, 50])
def test_latin_hypercube_one_sample_per_stratum(n):
    lhs = latin_hypercube(TABLE5_BOUNDS, n, rng=np.random.default_rng(5))
    assert list(lhs.columns) == list(TABLE5_BOUNDS) and len(lhs) == n
    for v, (lo, hi) in TABLE5_BOUNDS.items():
        u = (lhs[v].to_numpy() - lo) / (hi - lo)
        assert ((u >= 0) & (u < 1)).all()
        assert sorted(np.floor(u * n).astype(int)) == list(range(n))


def test_latin_hypercube_is_repeatable():
    a = latin_hypercube(TABLE5_BOUNDS, 20, rng=7)
    pd.testing.assert_frame_equal(a, latin_hypercube(TABLE5_BOUNDS, 20, rng=7))
    pd.testing.assert_frame_equal(a, latin_hypercube(TABLE5_BOUNDS, 20,
                                                     rng=np.random.default_rng(7)))
    assert not np.allclose(a, latin_hypercube(TABLE5_BOUNDS, 20, rng=8))
    with pytest.raises(TypeError):
        latin_hypercube(TABLE5_BOUNDS, 3, rng="seed")


def test_scenarios_validate_and_combine():
    assert scen().horizon == H and Scenario().horizon == 20.0
    assert Scenario(road="step").horizon == 10.0
    assert Scenario(road_class="e").road_class == "E"
    for bad in ({"road": "bump"}, {"seeds": (-1,)}, {"speed": 0.0}, {"road_class": "Z"},
                {"horizon": 1.0005, "dt": 1e-3}, {"road": "step", "step_time": 30.0}):
        with pytest.raises(ValueError):
            Scenario(**bad)
    combos = scenario_grid(speed=(10, 20), seed=range(1, 4), horizon=H, dt=DT)
    assert len(combos) == 6 and [c.seed for c in combos[:3]] == [1, 2, 3]
    assert {c.speed for c in combos} == {10.0, 20.0}
    with pytest.raises(ValueError):
        scenario_grid(colour="red")


# ---------------------------------------------------------- results vs references

def _road(s):
    """The scenario's road from numpy normals (the eq. 10 random walk for f0 = 0, linear
    between its samples as a plain array is); the step held over each sample."""
    n = round(s.horizon / s.dt)
    if s.road == "step":
        q = np.zeros(n + 1)
        q[round(s.step_time / s.dt):] = s.height
        return RoadProfile(q, s.dt, "zero")
    assert s.f0 == 0
    e = math.sqrt(_intensity(s) * s.dt) * np.random.default_rng(s.seed).standard_normal(n)
    return np.concatenate([[0.0], np.cumsum(e)])


def _intensity(s):
    """sigma^2 W of the road velocity, from the ISO 8608 class (f0 = 0)."""
    gd = {"C": 256e-6, "D": 1024e-6, "E": 4096e-6}[s.road_class]
    return (2 * np.pi * 0.1) ** 2 * gd * s.speed * 0.5


def _rms(y):
    return float(np.sqrt(np.mean(np.asarray(y) ** 2)))


def _reference_cost(x, s):
    """Simulate one design and the passive car; the normalised cost by hand."""
    road = _road(s)
    n = len(road) - 1
    m, ref = twin(), passive()
    p = m.p(**dict(zip(VARS, x)))
    runs = []
    for model, q in ((m, p), (ref, ref.p())):
        ev = MultipleShooting(model, n, s.dt)
        x0 = None  # random roads start stationary (the sample from scipy), the step at rest
        if s.road == "random":
            A, B, _, _ = ev.model.linearize(q)
            x0 = stationary_sample(A, B, _intensity(s), s.seed)
        runs.append(ev.run(road, q, x0=x0).history)
    h, hr = runs
    crit = {"acc_wk_rms": _rms(h.acc_wk), "dtl_rms": _rms(h.dtl), "sws_rms": _rms(h.travel),
            "acc_rms": _rms(h.acc)}
    cost = (W_ACC * crit["acc_wk_rms"] / _rms(hr.acc_wk) + W_DTL * crit["dtl_rms"] / _rms(hr.dtl)
            + W_SWS * crit["sws_rms"] / _rms(hr.travel))
    return cost, crit


def test_layout_and_order(local, designs):
    n = len(designs)
    assert len(local) == n * len(SCENARIOS)
    head = ["design", "scenario", *VARS, *Scenario.COLUMNS, "cost"]
    assert list(local.columns[:len(head)]) == head
    for c in ("acc_rms", "acc_wk_rms", "dtl_rms", "sws_rms", "travel_peak", "lift_off_fraction"):
        assert c in local
    assert (local.scenario.to_numpy() == np.repeat(np.arange(len(SCENARIOS)), n)).all()
    assert (local.design.to_numpy() == np.tile(np.arange(n), len(SCENARIOS))).all()
    np.testing.assert_array_equal(local[list(VARS)].to_numpy(),
                                  np.tile(designs.to_numpy(), (len(SCENARIOS), 1)))
    assert list(local[local.scenario == 1].road_class.unique()) == ["E"]
    assert np.isfinite(local.cost).all()


@pytest.mark.parametrize("row", [0, 5, 10, 13, 30])
def test_sweep_equals_independent_simulation(local, row):
    r = local.iloc[row]
    cost, crit = _reference_cost(r[list(VARS)].to_numpy(float), SCENARIOS[int(r.scenario)])
    assert r.cost == pytest.approx(cost, rel=1e-9)
    for k, v in crit.items():
        assert r[k] == pytest.approx(v, rel=1e-9)


def test_chunking_does_not_change_a_float(local, designs):
    again = sweep(designs, SCENARIOS, chunk_size=100, threads=1)
    pd.testing.assert_frame_equal(local, again, check_exact=True)


def test_stationary_sweep_equals_lyapunov(designs):
    scs = [scen(), scen(speed=30.0, road_class="C", f0=0.5)]
    f = sweep(designs.iloc[:3], scs, stationary=True, chunk_size=2)
    m, ref = twin(), passive()
    for _, r in f.iterrows():
        road = RandomRoad(r.road_class, r.speed, f0=r.f0)
        c = Stationary(m, road).criteria(m.p(**{v: r[v] for v in VARS}))
        cr = Stationary(ref, road).criteria(ref.p())
        cost = (W_ACC * c["acc_wk_rms"] / cr["acc_wk_rms"] + W_DTL * c["dtl_rms"] / cr["dtl_rms"]
                + W_SWS * c["sws_rms"] / cr["sws_rms"])
        assert r.cost == pytest.approx(cost, rel=1e-12)
        assert r.dtl_rms == pytest.approx(c["dtl_rms"], rel=1e-12)
    with pytest.raises(ValueError, match="random"):
        sweep(designs, [scen(road="step")], stationary=True)


def test_bad_sweep_arguments(designs):
    for kw in ({"chunk_size": 0}, {"threads": 0}):
        with pytest.raises(ValueError):
            sweep(designs, SCENARIOS, **kw)
    with pytest.raises(ValueError, match="not parameters"):
        sweep(designs.rename(columns={"c1": "c9"}), SCENARIOS)
    with pytest.raises(ValueError, match="finite"):
        sweep(designs.assign(c1=np.nan), SCENARIOS)
    with pytest.raises(ValueError):
        sweep(designs, [])
    with pytest.raises(ValueError, match="does not exist"):
        sweep(designs, SCENARIOS, out="no/such/folder/x.csv")


# -------------------------------------------------------------------------- Dask

@pytest.mark.slow
def test_dask_localcluster_equals_local_exactly(local, designs):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        got = sweep(designs, SCENARIOS, chunk_size=4, client=client)
        pd.testing.assert_frame_equal(got, local, check_exact=True)
        # a scheduler address works too (a client of its own, closed after)
        by_address = sweep(designs, SCENARIOS[:1], chunk_size=4,
                           client=cluster.scheduler_address)
        pd.testing.assert_frame_equal(by_address, local[local.scenario == 0],
                                      check_exact=True)
        # the work really ran on both worker processes
        keys = client.run(lambda: len(sw._PROBLEMS))
        assert len(keys) == 2 and all(v >= 1 for v in keys.values())
        with sw.dask_client(scheduler=cluster.scheduler_address) as other:
            got = sweep(designs, SCENARIOS[2:], chunk_size=4, client=other)
        pd.testing.assert_frame_equal(got, local[local.scenario == 2].reset_index(drop=True)
                                      .assign(scenario=0), check_exact=True)


def test_missing_dask_names_the_extra(monkeypatch, designs):
    import sys
    monkeypatch.setitem(sys.modules, "distributed", None)  # import fails
    with pytest.raises(ImportError, match=r'pip install "\.\[dask\]"'):
        sweep(designs, SCENARIOS[:1], client="tcp://127.0.0.1:1")


# ------------------------------------------------------------------------ resume

class Stop(Exception):
    pass


def _counting(monkeypatch):
    """Wrap the chunk evaluator; return the list of (scenario label, first design) it ran."""
    calls = []
    real = sw._evaluate_chunk

    def wrapped(spec, X, threads):
        calls.append((spec.scenario.label, tuple(np.asarray(X)[0]), len(X)))
        return real(spec, X, threads)

    monkeypatch.setattr(sw, "_evaluate_chunk", wrapped)
    return calls


def _leftovers(folder):
    return [p.name for p in Path(folder).iterdir() if p.name.endswith(".tmp")]


def test_resume_computes_only_missing_chunks(tmp_path, monkeypatch, designs, local):
    calls = _counting(monkeypatch)
    out, clean = tmp_path / "part.csv", tmp_path / "clean.csv"
    k = 4

    def stop_after_k(info):
        if info.chunks_done == k:
            raise Stop

    with pytest.raises(Stop):
        sweep(designs, SCENARIOS, chunk_size=4, out=out, progress=stop_after_k)
    assert len(calls) == k and not _leftovers(tmp_path)
    partial = pd.read_csv(out)
    assert len(partial) == sum(c[2] for c in calls)          # k whole chunks, nothing more
    first = list(calls)

    seen = []
    resumed = sweep(designs, SCENARIOS, chunk_size=4, out=out, progress=seen.append)
    total_chunks = len(SCENARIOS) * 3
    assert len(calls) == total_chunks + 1          # k + the check of the first + the missing
    assert calls[k] == first[0]                    # the file's first chunk, computed again
    assert not set(calls[k + 1:]) & set(first)     # no other chunk computed twice
    assert seen[0].resumed == len(partial) and seen[-1].done == seen[-1].total == len(local)
    assert seen[-1].chunks_done == total_chunks and math.isfinite(seen[-1].eta)
    pd.testing.assert_frame_equal(resumed, local, check_exact=True)

    whole = sweep(designs, SCENARIOS, chunk_size=4, out=clean)
    assert out.read_bytes() == clean.read_bytes()
    pd.testing.assert_frame_equal(whole, local, check_exact=True)
    n = len(calls)
    again = sweep(designs, SCENARIOS, chunk_size=4, out=clean)  # complete: only the check
    assert len(calls) == n + 1
    pd.testing.assert_frame_equal(again, local, check_exact=True)
    assert not _leftovers(tmp_path)
    assert pd.read_csv(clean)[sw.SPEC_COLUMN].nunique() == 1


def test_resume_refuses_a_file_of_another_code_version(tmp_path, designs, monkeypatch):
    """Rows that this version does not reproduce (a criterion computed differently,
    or a column more) are refused, not mixed with fresh ones; the file is kept."""
    out = tmp_path / "v.csv"
    kw = dict(designs=designs.iloc[:4], scenarios=SCENARIOS[:1], chunk_size=2, out=out)
    sweep(**kw)
    before = out.read_bytes()
    real = sw._evaluate_chunk

    def changed(spec, X, threads):
        frame = real(spec, X, threads)
        return frame.assign(acc_rms=frame["acc_rms"] * (1 + 1e-15) + 1e-300)

    monkeypatch.setattr(sw, "_evaluate_chunk", changed)
    with pytest.raises(ValueError, match=r"numbers differ .* another version of the code"):
        sweep(**kw)
    monkeypatch.setattr(sw, "_evaluate_chunk",
                        lambda spec, X, threads: real(spec, X, threads).assign(extra=1.0))
    with pytest.raises(ValueError, match=r"columns differ .* delete the file"):
        sweep(**kw)
    assert out.read_bytes() == before and not _leftovers(tmp_path)


def test_resume_refuses_another_spec(tmp_path, designs):
    out = tmp_path / "a.csv"
    sweep(designs.iloc[:4], SCENARIOS[:1], chunk_size=2, out=out)
    before = out.read_bytes()
    others = [dict(designs=designs.iloc[:5]), dict(scenarios=SCENARIOS[1:2]),
              dict(chunk_size=3), dict(stationary=True),
              dict(weights=sw.Weights(acc=0.6, dtl=0.35, sws=0.05))]
    for change in others:
        kw = dict(designs=designs.iloc[:4], scenarios=SCENARIOS[:1], chunk_size=2, out=out)
        kw.update(change)
        with pytest.raises(ValueError, match="different spec|another output file"):
            sweep(**kw)
    assert out.read_bytes() == before
    foreign = tmp_path / "foreign.csv"
    foreign.write_text("a,b\n1,2\n")
    with pytest.raises(ValueError, match="not the output of a sweep"):
        sweep(designs.iloc[:4], SCENARIOS[:1], out=foreign)


def test_failed_write_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch, designs):
    out = tmp_path / "w.csv"
    sweep(designs.iloc[:4], SCENARIOS[:1], chunk_size=2, out=out)
    before = out.read_bytes()

    def broken(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(sw.os, "replace", broken)
    out.unlink()
    out.write_bytes(before[:40])  # a file that is not ours must not be touched...
    with pytest.raises(ValueError):
        sweep(designs.iloc[:4], SCENARIOS[:1], chunk_size=2, out=out)
    assert out.read_bytes() == before[:40]
    out.unlink()
    with pytest.raises(OSError, match="disk full"):
        sweep(designs.iloc[:4], SCENARIOS[:1], chunk_size=2, out=out)
    assert not out.exists() and not _leftovers(tmp_path)


def test_progress_printer(capsys, designs):
    sweep(designs.iloc[:4], SCENARIOS[:1], chunk_size=2, progress=True)
    err = capsys.readouterr().err.strip().splitlines()
    assert err and err[-1].startswith("sweep: 4/4 designs (100%)")
    assert "designs/s" in err[-1] and "ETA" in err[-1]


# ----------------------------------------------------------------- studies/sweep.py

def _load_script(name):
    return load_study(name)


study = _load_script("sweep")


def _assert_png(path):
    data = Path(path).read_bytes()
    assert data[:8] == PNG_SIGNATURE and data[12:16] == b"IHDR"
    assert int.from_bytes(data[16:20], "big") >= 400 and int.from_bytes(data[20:24], "big") >= 400


@pytest.mark.slow
def test_study_quick_files_and_values(tmp_path, capsys):
    folder = tmp_path / "s"
    out = folder / "sweep.csv"
    code = study.main(["--quick", "--vars", "c1", "k2", "c2", "--heat", "k2", "c1",
                       "--road-seeds", "2", "--optima", "none", "--out", str(folder),
                       "--quiet"])
    stdout, err = capsys.readouterr()
    assert code == 0, err
    _assert_png(out.with_suffix(".png"))
    meta = json.loads(out.with_suffix(".json").read_text())
    assert meta["inputs"]["variables"] == ["c1", "k2", "c2"]
    assert meta["inputs"]["plan"] == {"kind": "grid", "size": 3}
    assert set(meta["summary"]["optima"]) == {"ES", "IPOPT"}
    assert all(s.startswith("computed") for s in meta["summary"]["optima_source"].values())
    frame = read_sweep_csv(out)
    assert len(frame) == 27 * 2 and set(frame.seed) == {1, 2}
    assert "k1" not in frame and meta["inputs"]["fixed"]["k1"] == TABLE3["twin"].k1
    # the best design reported is the minimum of the seed-mean cost
    mean = frame.groupby("design").cost.mean()
    assert meta["summary"]["best"]["cost_mean"] == pytest.approx(mean.min(), rel=1e-12)
    # one cell re-evaluated independently
    r = frame.iloc[40]
    cost, crit = _reference_cost([r.c1, TABLE3["twin"].k1, r.c2, r.k2],
                                 scen(seed=int(r.seed)))
    assert r.cost == pytest.approx(cost, rel=1e-9)
    assert r.dtl_rms == pytest.approx(crit["dtl_rms"], rel=1e-9)
    # the optima are inside the bounds
    for opt in meta["summary"]["optima"].values():
        for v in ("c1", "k2", "c2"):
            lo, hi = TABLE5_BOUNDS[v]
            assert lo - 1e-6 * (hi - lo) <= opt[v] <= hi + 1e-6 * (hi - lo)
    # a rerun resumes (nothing computed) and gives the same CSV
    before = {p.name: p.read_bytes() for p in folder.iterdir() if p.suffix in (".csv", ".json")}
    assert study.main(["--quick", "--vars", "c1", "k2", "c2", "--heat", "k2", "c1",
                       "--road-seeds", "2", "--optima", "none", "--out", str(folder),
                       "--quiet"]) == 0
    after = {p.name: p.read_bytes() for p in folder.iterdir() if p.suffix in (".csv", ".json")}
    timing = [before.pop("sweep_timing.json"), after.pop("sweep_timing.json")]
    assert after == before  # every data file byte for byte; the timings apart
    assert [json.loads(t)["computed"] for t in timing] == [54, 0]


def test_study_reads_optima_file_and_lhs(tmp_path, capsys):
    opt = tmp_path / "opt.csv"
    pd.DataFrame([{"method": "es", "c1": 1000.0, "k1": 16000.0, "c2": 950.0, "k2": 17000.0,
                   "cost": 0.7},
                  {"method": "ipopt", "c1": 901.0, "k1": 15001.0, "c2": 902.0, "k2": 18000.0,
                   "cost": 0.69}]).to_csv(opt, index=False)
    out = tmp_path / "l" / "sweep.csv"
    code = study.main(["--quick", "--lhs", "9", "--vars", "c2", "k2", "--optima", str(opt),
                       "--out", str(out.parent), "--quiet"])
    assert code == 0, capsys.readouterr().err
    meta = json.loads(out.with_suffix(".json").read_text())
    assert meta["summary"]["optima"]["IPOPT"]["k2"] == 18000.0
    assert all(s.startswith("read from") for s in meta["summary"]["optima_source"].values())
    _assert_png(out.with_suffix(".png"))
    assert len(pd.read_csv(out)) == 9


@pytest.mark.parametrize("argv, needle", [
    (["--heat", "c1", "c1"], "--heat"),
    (["--vars", "c1", "k1", "--heat", "c1", "k2"], "--heat"),
    (["--road", "step", "--stationary"], "--stationary"),
    (["--grid", "3", "--lhs", "4"], "not allowed with"),
    (["--out", "/proc/x"], "cannot write"),
    (["--vars", "ms"], "invalid choice"),
])
def test_study_usage_errors(capsys, argv, needle):
    assert study.main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and needle in err


def test_study_spec_mismatch_is_one_line_error(tmp_path, capsys):
    args = ["--quick", "--vars", "c1", "--grid", "2", "--optima", "none", "--quiet",
            "--out", str(tmp_path)]
    assert study.main(args) == 0
    assert study.main(args[:4] + ["3"] + args[5:]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "different spec" in err[0]
    assert study.main(args[:4] + ["3"] + args[5:] + ["--overwrite"]) == 0


def test_study_explicit_generations_win_over_quick(tmp_path):
    """--quick sets 4 ES generations for the computed optima; an explicit
    --max-generations overrides it, as in every study (it was ignored)."""
    import json
    args = ["--quick", "--vars", "c1", "--grid", "2", "--optima", "none", "--quiet",
            "--out", str(tmp_path)]
    assert study.main(args + ["--max-generations", "2"]) == 0
    source = json.loads((tmp_path / "sweep.json").read_text())["summary"]["optima_source"]
    assert "'max_generations': 2," in source["ES"]
    assert study.main(args + ["--overwrite"]) == 0
    source = json.loads((tmp_path / "sweep.json").read_text())["summary"]["optima_source"]
    assert "'max_generations': 4," in source["ES"]
