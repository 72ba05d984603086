"""The benchmarks run headless (benchmark.py and the Pareto benchmark) (--quick) and its accuracy rows agree
with the closed form; bad arguments give a one-line error and exit code 2."""
import pytest
import os
import subprocess
import sys
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "studies" / "benchmark_pareto.py"


def test_quick_run_writes_the_table(tmp_path):
    res = subprocess.run([sys.executable, str(SCRIPT), "--quick", "--out", str(tmp_path)],
                         cwd=ROOT, capture_output=True, text=True, timeout=300,
                         env=dict(os.environ, MPLBACKEND="Agg"))
    assert res.returncode == 0, res.stderr[-800:]
    frame = pd.read_csv(tmp_path / "benchmark_pareto.csv")
    assert list(frame.columns) == ["section", "case", "seconds", "speedup_vs_peer", "value",
                                   "note"]
    worst = frame.loc[frame["case"] == "IPOPT 5-point front, worst distance", "value"].item()
    assert worst < 1e-6
    assert (tmp_path / "benchmark_pareto_inputs.json").is_file()


def test_bad_argument_is_one_line():
    res = subprocess.run([sys.executable, str(SCRIPT), "--points", "0"], cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 2
    assert len(res.stderr.strip().splitlines()) == 1 and "error" in res.stderr


@pytest.mark.slow
def test_benchmark_quick_runs_every_part(tmp_path):
    """studies/benchmark.py --quick writes its own table and runs the nonlinear,
    Pareto and damper benchmarks after it (their CSVs beside it)."""
    proc = subprocess.run([sys.executable, str(ROOT / "studies" / "benchmark.py"), "--quick",
                           "--designs", "50", "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    for name in ("benchmark.csv", "benchmark_nonlinear.csv", "benchmark_pareto.csv",
                 "benchmark_dampers.csv"):
        frame = pd.read_csv(tmp_path / name)
        assert len(frame) > 3, name
    # the linear tabulated strut is the passive car (its criteria), every case against it
    dampers = pd.read_csv(tmp_path / "benchmark_dampers.csv").set_index("case")
    assert dampers.loc["largest criteria difference, linear tabulated vs plain car",
                       "ratio"] < 1e-9
    timed = dampers[dampers["seconds"].notna()]
    assert len(timed) == 12 and (timed[["seconds", "ratio"]] > 0).all().all()
    core = pd.read_csv(tmp_path / "benchmark.csv")
    # the timed evaluator agrees with scipy.signal.lsim of the exact ZOH system
    note = core.loc[core["case"] == "ours, fast path, all criteria", "note"].iloc[0]
    assert float(note.split("max rel diff")[1]) < 1e-6, note
    # the compile cache's cold and warm first problem(x), the warm one against its cold peer
    cache = core[core["section"] == "cache"].set_index("case")
    assert len(cache) == 2 and cache["speedup_vs_peer"].notna().sum() == 1
    warm = cache.loc["first problem(x) of a new process, warm"]
    assert warm["seconds"] * warm["speedup_vs_peer"] == pytest.approx(
        cache.loc["first problem(x) of a new process, cold (peer)", "seconds"], rel=1e-9)
