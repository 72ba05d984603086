"""Tests of studies/optimize_random.py and studies/optimize_step.py.

Each script runs once with ``--quick`` into a temporary folder, in-process
(``main([...])``). The written rows are checked against computations made
here: the Table 3 cost from a problem built with design.paper, and every
reported criterion from a fresh simulation of the reported design
(design.evaluate.shooting.MultipleShooting histories, RMS values with numpy, the cost
normalised by a passive car simulated here). No expected optimum is written
down: only relations (not worse than the start, equal to a re-evaluation).
"""
import contextlib
import io
import json
from pathlib import Path

import casadi
import numpy as np
import pandas as pd
import pytest

from _study import load_study
from reference import stationary_sample

from design.paper import OPTIMA, TABLE5_BOUNDS, WEIGHTS, twin_problem
from design.problem.scenario import Scenario
from design.evaluate.shooting import MultipleShooting
from models import TwinParameters, passive, twin
from models.road import RandomRoad, StepRoad

ROOT = Path(__file__).resolve().parents[2]
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
REQUIRED_COLUMNS = ["method", "c1", "k1", "c2", "k2", "cost", "acc_rms", "acc_wk_rms",
                    "dtl_rms", "sws_rms", "nfev"]
VARIABLES = ["c1", "k1", "c2", "k2"]
REQUIRED_ROWS = {"random": {"initial", "paper", "es", "ipopt", "ipopt_from_es",
                            "ipopt_stationary"},
                 "step": {"initial", "paper", "es", "ipopt", "ipopt_from_es"}}
SCRIPTS = {"random": "optimize_random", "step": "optimize_step"}


def _load(name):
    return load_study(name)


MODULES = {kind: _load(name) for kind, name in SCRIPTS.items()}


def call(kind, argv):
    """``main(argv)`` in-process: (exit code, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = MODULES[kind].main([str(a) for a in argv])
    return code, out.getvalue(), err.getvalue()


class Run:
    """The outputs of one quick run."""

    def __init__(self, kind, folder, argv, code, stdout, stderr):
        self.kind, self.folder, self.argv = kind, folder, argv
        self.code, self.stdout, self.stderr = code, stdout, stderr
        self.prefix = SCRIPTS[kind]

    def path(self, suffix):
        return self.folder / f"{self.prefix}{suffix}"

    @property
    def rows(self):
        return pd.read_csv(self.path(".csv"))

    @property
    def inputs(self):
        return json.loads(self.path("_inputs.json").read_text())


@pytest.fixture(scope="module", params=["random", "step"])
def run(request, tmp_path_factory):
    kind = request.param
    folder = tmp_path_factory.mktemp(kind)
    argv = ["--quick", "--out", str(folder)]
    code, out, err = call(kind, argv)
    assert code == 0, err
    return Run(kind, folder, argv, code, out, err)


# ---------------------------------------------------------------- independent references

def road_profile(kind, inputs, seed=None):
    """The road as this test builds it from the recorded scenario."""
    sc = inputs["scenario"]
    if kind == "random":
        road = RandomRoad(road_class=sc["road_class"], speed=sc["speed"], f0=sc["f0"])
        return road.profile(sc["dt"], sc["horizon"], seed)
    return StepRoad(height=sc["height"], time=sc["step_time"]).sample(sc["dt"], sc["horizon"])


def numpy_criteria(model, profile, dt, p, road=None, seed=None):
    """RMS criteria with numpy from a fresh simulation's histories: at rest, or
    from the stationary sample of scipy's covariance on ``road`` (f0 = 0)."""
    ev = MultipleShooting(model, len(profile) - 1, dt)
    x0 = None
    if road is not None:
        assert road.f0 == 0
        A, B, _, _ = ev.model.linearize(p)
        x0 = stationary_sample(A, B, road.sigma ** 2 * road.intensity, seed)
    sim = ev.run(profile, p, x0=x0)
    h = sim.history
    rms = lambda c: float(np.sqrt(np.mean(h[c].to_numpy() ** 2)))
    return {"acc_rms": rms("acc"), "acc_wk_rms": rms("acc_wk"), "dtl_rms": rms("dtl"),
            "sws_rms": rms("travel")}


def reevaluate(run, design):
    """Criteria (mean over the roads) and normalised cost of a design, from scratch."""
    inputs = run.inputs
    w = inputs["weights"]
    seeds = inputs["scenario"].get("road_seeds", [None])
    dt = inputs["scenario"]["dt"]
    table3 = TwinParameters()
    p_twin = twin().p(table3.replace(**design))
    p_pass = passive().p(None)
    crits, costs = [], []
    for seed in seeds:
        prof = road_profile(run.kind, inputs, seed)
        start = {}
        if run.kind == "random" and inputs["scenario"].get("start", "stationary") == "stationary":
            sc = inputs["scenario"]
            start = {"road": RandomRoad(sc["road_class"], sc["speed"], f0=sc["f0"]), "seed": seed}
        c = numpy_criteria(twin(), prof, dt, p_twin, **start)
        ref = numpy_criteria(passive(), prof, dt, p_pass, **start)
        ka = f"{w['acc_measure']}_rms"
        costs.append(w["acc"] * c[ka] / ref[ka] + w["dtl"] * c["dtl_rms"] / ref["dtl_rms"]
                     + w["sws"] * c["sws_rms"] / ref["sws_rms"])
        crits.append(c)
    mean = {k: float(np.mean([c[k] for c in crits])) for k in crits[0]}
    return mean, float(np.mean(costs))


# ---------------------------------------------------------------- the results CSV

def test_rows_and_columns(run):
    rows = run.rows
    assert list(rows.columns[:len(REQUIRED_COLUMNS)]) == REQUIRED_COLUMNS
    assert REQUIRED_ROWS[run.kind] <= set(rows["method"])
    assert rows["method"].is_unique
    assert np.isfinite(rows[REQUIRED_COLUMNS[1:]].to_numpy(float)).all()
    for v in VARIABLES:  # every design within the Table 5 bounds
        lo, hi = TABLE5_BOUNDS[v]
        assert rows[v].between(lo * (1 - 1e-12), hi * (1 + 1e-12)).all()


def test_initial_is_the_table3_cost(run):
    sc = run.inputs["scenario"]
    initial = run.rows.set_index("method").loc["initial"]
    t3 = TwinParameters()
    assert [initial[v] for v in VARIABLES] == [t3.c1, t3.k1, t3.c2, t3.k2]
    kw = {"seeds": tuple(sc["road_seeds"])} if run.kind == "random" else {}
    problem = twin_problem(Scenario(run.kind, horizon=sc["horizon"], dt=sc["dt"], **kw),
                           weights=WEIGHTS)
    assert initial["cost"] == pytest.approx(float(problem(problem.x0[None, :])[0]), rel=1e-10)
    if run.kind == "random":  # the expected (stationary) cost of Table 3 too
        stat = twin_problem(Scenario("random"), stationary=True)
        assert initial["cost_stationary"] == pytest.approx(
            float(stat(stat.x0[None, :])[0]), rel=1e-10)


def test_optima_not_worse_than_the_start(run):
    rows = run.rows.set_index("method")
    j0 = rows.loc["initial", "cost"]
    for method in ("es", "ipopt", "ipopt_from_es"):
        assert rows.loc[method, "cost"] <= j0
    assert rows.loc["ipopt_from_es", "cost"] <= rows.loc["es", "cost"] * (1 + 1e-9)


def test_every_criterion_is_a_reevaluation(run):
    for _, row in run.rows.iterrows():
        design = {v: row[v] for v in VARIABLES}
        crit, cost = reevaluate(run, design)
        assert row["cost"] == pytest.approx(cost, rel=1e-8), row["method"]
        for k, value in crit.items():
            assert row[k] == pytest.approx(value, rel=1e-8), (row["method"], k)


# ---------------------------------------------------------------- ES history

def test_es_history(run):
    hist = pd.read_csv(run.path("_es_history.csv"))
    budgets = run.inputs["es"]["runs"]
    assert sorted(hist["run"].unique()) == budgets and len(budgets) == 3
    rows = run.rows.set_index("method")
    for g, h in hist.groupby("run"):
        assert list(h["generation"]) == list(range(1, g + 1))
        best = h["best_so_far"].to_numpy()
        assert np.all(np.diff(best) <= 0)
        assert np.all(best <= h["best"].to_numpy())
        method = "es" if g == max(budgets) else f"es_{g}"
        assert rows.loc[method, "cost"] == pytest.approx(best[-1], rel=1e-12)
        assert rows.loc[method, "nfev"] == h["nfev"].iloc[-1]
    # same seed: a shorter run repeats the start of the longest one
    longest = hist[hist["run"] == max(budgets)].reset_index(drop=True)
    short = hist[hist["run"] == min(budgets)].reset_index(drop=True)
    pd.testing.assert_frame_equal(short.drop(columns="run"),
                                  longest.iloc[:len(short)].drop(columns="run"))
    curves = pd.read_csv(run.path("_convergence.csv"))
    np.testing.assert_array_equal(curves["best_so_far"], hist["best_so_far"])


# ---------------------------------------------------------------- other outputs

def test_inputs_json_round_trips_the_flags(run):
    inputs = run.inputs
    assert inputs["argv"] == run.argv
    parser = MODULES[run.kind].build_parser()
    again = json.loads(json.dumps(vars(parser.parse_args(inputs["argv"]))))
    assert inputs["flags"] == again
    assert inputs["flags"]["quick"] is True and inputs["flags"]["out"] == str(run.folder)
    assert inputs["versions"]["casadi"] == casadi.__version__
    assert inputs["versions"]["numpy"] == np.__version__
    assert inputs["bounds"] == {k: list(v) for k, v in TABLE5_BOUNDS.items()}
    assert inputs["weights"] == {"acc": 0.5, "dtl": 0.45, "sws": 0.05, "acc_measure": "acc_wk"}
    assert inputs["es"]["seed"] == 1


def test_convergence_png_is_valid(run):
    path = run.path("_convergence.png")
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE and data[12:16] == b"IHDR"
    width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    assert width >= 400 and height >= 300
    import matplotlib.image as mpimg
    pixels = mpimg.imread(path)
    assert pixels.shape[:2] == (height, width) and pixels.std() > 0.01


def test_table_and_verdicts(run):
    md = run.path("_table.md").read_text()
    rows = run.rows.set_index("method")
    for v in VARIABLES:
        assert f"| {v} |" in md
    assert "| **J (cost)** |" in md and "paper optimum" in md
    agree = pd.read_csv(run.path("_agreement.csv"))
    pair = agree[(agree["a"] == "es") & (agree["b"] == "ipopt")].iloc[0]
    rel = abs(rows.loc["es", "cost"] - rows.loc["ipopt", "cost"]) / max(
        rows.loc["es", "cost"], rows.loc["ipopt", "cost"])
    assert pair["cost_rel_diff"] == pytest.approx(rel, rel=1e-9)
    assert bool(pair["agree"]) == (rel <= 1e-3 and pair["max_design_diff"] <= 0.01)
    if not pair["agree"]:  # a disagreement is explained with numbers
        assert isinstance(pair["explanation"], str) and "along" in pair["explanation"]
    assert "es vs ipopt:" in run.stdout and "es vs ipopt" in md
    assert "gen   1/" in run.stderr and "gen   1/" not in run.stdout  # progress on stderr


# ---------------------------------------------------------------- flags

def test_fix_holds_a_variable(tmp_path):
    code, out, err = call("random", ["--quick", "--no-ipopt", "--max-generations", "2",
                                     "--runs", "1", "--fix", "k1=20000", "--out", tmp_path])
    assert code == 0, err
    rows = pd.read_csv(tmp_path / "optimize_random.csv").set_index("method")
    assert set(rows.index) == {"initial", "paper", "es_1", "es"}
    assert rows.loc["initial", "k1"] == 20000 and rows.loc["es", "k1"] == 20000
    # the paper's design is shown as evaluated, not with the fixed value, and its
    # objective (the cost) is of that same design
    assert rows.loc["paper", "k1"] == OPTIMA["random"]["k1"] != 20000
    assert rows.loc["paper", "objective"] == rows.loc["paper", "cost"]
    hist = pd.read_csv(tmp_path / "optimize_random_es_history.csv")
    assert "k1" not in hist and "c1" in hist
    assert "not checked" in (tmp_path / "optimize_random_table.md").read_text()


@pytest.mark.parametrize("kind, argv", [
    ("random", ["--max-generations", "0"]),
    ("random", ["--mu", "30"]),
    ("random", ["--fix", "c1=100"]),
    ("random", ["--fix", "z1=1000"]),
    ("random", ["--fix", "c1=1000", "--fix", "k1=20000", "--fix", "c2=1000",
                "--fix", "k2=20000"]),
    ("random", ["--shooting", "7"]),
    ("random", ["--class", "Z"]),
    ("random", ["--weights", "0", "0", "0"]),
    ("random", ["--hessian", "newton"]),
    ("step", ["--step-time", "50"]),
    ("step", ["--height", "0"]),
    ("step", ["--horizon", "3.0001"]),
    ("step", ["--bogus"]),
])
def test_bad_flags_exit_2_with_one_line(kind, argv, tmp_path):
    code, out, err = call(kind, ["--quick", "--out", tmp_path, *argv])
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"{SCRIPTS[kind]}.py: error:")
    assert not (tmp_path / f"{SCRIPTS[kind]}.csv").exists()
