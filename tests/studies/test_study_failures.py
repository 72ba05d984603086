"""Studies that ran but have nothing meaningful to report exit non-zero with the reason.

A study in which no candidate (or no design) has a finite cost must not
report the start design as an "optimum" with exit code 0; a study in which
some fail says how many; one rule for the step road in every study; an
``--optima`` file that cannot give the optima is refused, not ignored.
"""

import json
import os
from pathlib import Path

import numpy as np
import pytest

from _study import load_study

ROOT = Path(__file__).resolve().parents[2]


def _load(name):
    return load_study(name)


@pytest.fixture(scope="module")
def studies():
    os.environ.setdefault("MPLBACKEND", "Agg")
    return {n: _load(n) for n in ("optimize_random", "optimize_step", "sweep")}


def _error(studies, capsys, name, argv):
    code = studies[name].main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    errors = [line for line in err if ": error: " in line]
    assert code != 0, err
    assert len(errors) == 1 and not any("Traceback" in line for line in err), err
    return errors[0]


def test_every_candidate_failing_is_an_error(studies, capsys, tmp_path):
    """A 1e300 m step: every simulation overflows; the start is no optimum."""
    line = _error(studies, capsys, "optimize_step",
                  ["--quick", "--no-ipopt", "--height", "1e300", "--max-generations", "2",
                   "--runs", "1", "--out", str(tmp_path), "--quiet"])
    assert "no finite cost" in line
    assert not (tmp_path / "optimize_step.csv").exists()


def test_unstable_time_step_is_an_error(studies, capsys, tmp_path):
    """dt = 10 ms is beyond the stability limit of RK4 for the Wk-filtered car: refused
    before any run, naming the --substeps that fix it."""
    line = _error(studies, capsys, "optimize_random",
                  ["--quick", "--no-ipopt", "--dt", "1e-2", "--out", str(tmp_path),
                   "--quiet"])
    assert "unstable" in line and "--dt 0.01" in line and "use --substeps" in line


@pytest.mark.parametrize("argv, needle", [
    (["--road", "step"], "must extend beyond the step"),   # quick horizon = step time
    (["--road", "step", "--horizon", "3", "--height", "0"], "--height 0"),
])
def test_sweep_step_road_follows_the_rule_of_optimize_step(studies, capsys, tmp_path, argv,
                                                           needle):
    line = _error(studies, capsys, "sweep", ["--quick", "--optima", "none", "--quiet",
                                             "--out", str(tmp_path)] + argv)
    assert needle in line
    # optimize_step gives the same verdict on the same step
    rule = _error(studies, capsys, "optimize_step",
                  ["--quick", "--no-ipopt", "--horizon", "2" if "--height" not in argv
                   else "3", "--out", str(tmp_path)] + (["--height", "0"] if "--height"
                                                        in argv else []))
    assert needle in rule


def test_sweep_with_no_finite_cost_is_an_error(studies, capsys, tmp_path):
    line = _error(studies, capsys, "sweep", ["--quick", "--optima", "none", "--quiet",
                                             "--dt", "1e-2", "--horizon", "2",
                                             "--out", str(tmp_path)])
    assert "none of the" in line and "finite cost" in line


def test_sweep_with_some_failures_says_how_many(studies, capsys, tmp_path, monkeypatch):
    """One evaluation made to fail: the run goes on and counts it."""
    real = studies["sweep"].sweep

    def one_fails(*args, **kw):
        frame = real(*args, **kw).copy()
        frame.loc[frame.index[0], "cost"] = np.inf
        return frame

    monkeypatch.setattr(studies["sweep"], "sweep", one_fails)
    code = studies["sweep"].main(["--quick", "--vars", "c1", "--optima", "none", "--quiet",
                                  "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert code == 0
    assert "1 of 3 evaluations failed" in out
    meta = json.loads((tmp_path / "sweep.json").read_text())
    assert meta["summary"]["failed"] == 1


@pytest.mark.parametrize("kind", ["folder", "binary", "no design columns", "missing"])
def test_optima_that_cannot_give_the_optima_is_refused(studies, capsys, tmp_path, kind):
    path = tmp_path / "optima.csv"
    if kind == "folder":
        path.mkdir()
    elif kind == "binary":
        path.write_bytes(bytes(range(256)) * 8)
    elif kind == "no design columns":
        path.write_text("method,cost\nes,0.7\nipopt,0.69\n")
    line = _error(studies, capsys, "sweep", ["--quick", "--quiet", "--optima", str(path),
                                             "--out", str(tmp_path / "out")])
    assert "--optima" in line
