"""Command line: every bad input is one line on stderr and exit code 2, never a traceback.

Each study is run in-process (``main(argv)``) with inputs a new user tries:
outputs that cannot be written (checked before any work), sizes that cannot
fit in memory (refused before allocating, with the size and the limit), a
Dask scheduler that does not answer or an impossible port.
"""

import os
import re
from pathlib import Path

import numpy as np
import pytest

from _study import load_study

ROOT = Path(__file__).resolve().parents[2]
STUDIES = ("simulate", "optimize_random", "optimize_step", "tune_pi", "compare_paper",
           "robust_design", "sweep")
UNWRITABLE = "/proc/no_such_folder" if os.path.isdir("/proc") else None
LONG_NAME = "x" * 300  # longer than any file system allows for one name (255)


def _load(name):
    return load_study(name)


@pytest.fixture(scope="module")
def studies():
    os.environ.setdefault("MPLBACKEND", "Agg")
    return {name: _load(name) for name in STUDIES}


def _one_line_error(studies, capsys, name, argv, code=2):
    got = studies[name].main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert got == code, err
    errors = [line for line in err if ": error: " in line]
    assert len(errors) == 1 and "Traceback" not in "\n".join(err), err
    assert errors[0].startswith(f"{name}.py: error: ")
    return errors[0]


# ---------------------------------------------------------------- outputs

OUT_STUDIES = [("optimize_random", ["--quick", "--no-ipopt"]),
               ("optimize_step", ["--quick", "--no-ipopt"]),
               ("tune_pi", ["--quick"]),
               ("compare_paper", ["--quick"]),
               ("robust_design", ["--quick"]),
               ("sweep", ["--quick", "--optima", "none", "--quiet"])]


@pytest.mark.skipif(UNWRITABLE is None, reason="needs a folder nobody can create (/proc)")
@pytest.mark.parametrize("name, argv", OUT_STUDIES)
def test_unwritable_output_folder_is_refused_before_work(studies, capsys, name, argv):
    line = _one_line_error(studies, capsys, name, argv + ["--out", UNWRITABLE])
    assert "--out" in line and "cannot write" in line


@pytest.mark.parametrize("name, argv", OUT_STUDIES)
def test_output_name_too_long_is_refused(studies, capsys, tmp_path, name, argv):
    line = _one_line_error(studies, capsys, name, argv + ["--out", str(tmp_path / LONG_NAME)])
    assert "too long" in line


@pytest.mark.parametrize("name, argv", OUT_STUDIES)
def test_output_that_is_a_file_is_refused(studies, capsys, tmp_path, name, argv):
    f = tmp_path / "a_file"
    f.write_text("")
    line = _one_line_error(studies, capsys, name, argv + ["--out", str(f)])
    assert "not a folder" in line


@pytest.mark.skipif(UNWRITABLE is None, reason="needs /proc")
@pytest.mark.parametrize("plot", ["/proc/x.png", f"/tmp/{LONG_NAME}.png"])
def test_simulate_plot_that_cannot_be_written(studies, capsys, plot):
    line = _one_line_error(studies, capsys, "simulate", ["--plot", plot, "--horizon", "1"])
    assert "--plot" in line or "cannot write" in line


# ---------------------------------------------------------------- sizes

@pytest.mark.parametrize("name, argv", [
    ("simulate", ["--horizon", "1e9"]),
    ("simulate", ["--dt", "1e-300"]),
    ("optimize_random", ["--quick", "--horizon", "1e9"]),
    ("optimize_step", ["--quick", "--dt", "1e-300"]),
    ("tune_pi", ["--quick", "--horizon-random", "1e9"]),
    ("robust_design", ["--quick", "--horizon", "1e9"]),
    ("sweep", ["--quick", "--dt", "1e-300"]),
    ("sweep", ["--quick", "--lhs", "1000000000000"]),
    ("sweep", ["--grid", "100000"]),
])
def test_sizes_beyond_memory_are_refused_with_size_and_limit(studies, capsys, tmp_path,
                                                             name, argv):
    out = [] if name == "simulate" else ["--out", str(tmp_path)]
    line = _one_line_error(studies, capsys, name, argv + out)
    assert "limit of" in line and "more than" in line
    assert "Maximum allowed size" not in line and "broadcast" not in line


# ---------------------------------------------------------------- Dask scheduler

@pytest.mark.parametrize("address, needle", [
    ("tcp://127.0.0.1:1", "no scheduler answers"),
    ("tcp://127.0.0.1:99999", "1..65535"),
    ("tcp://127.0.0.1:0", "1..65535"),
    ("http://127.0.0.1:8786", "tcp://HOST:PORT"),
    ("tcp://:8786", "tcp://HOST:PORT"),
])
def test_bad_scheduler_is_one_line(studies, capsys, tmp_path, address, needle):
    line = _one_line_error(studies, capsys, "sweep", ["--quick", "--optima", "none",
                                                      "--scheduler", address,
                                                      "--out", str(tmp_path)])
    assert needle in line


# ---------------------------------------------------------------- shared checks

@pytest.mark.parametrize("name, argv", [
    ("simulate", ["--road", "step", "--stationary"]),
    ("sweep", ["--quick", "--road", "step", "--stationary"]),
])
def test_stationary_needs_the_random_road_in_one_wording(studies, capsys, tmp_path, name,
                                                          argv):
    out = ["--out", str(tmp_path)] if name == "sweep" else []
    line = _one_line_error(studies, capsys, name, argv + out)
    assert "--stationary needs the random road" in line
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("name, argv", [
    ("simulate", ["--road", "step", "--start", "stationary"]),
    ("sweep", ["--quick", "--vars", "c1", "k1", "--road", "step", "--start", "stationary"]),
])
def test_a_stationary_start_on_a_step_is_refused_in_one_wording(studies, capsys, tmp_path,
                                                                name, argv):
    """The sweep recorded it as ``rest`` and ran; both now refuse it in one check."""
    out = ["--out", str(tmp_path / "new")] if name == "sweep" else []
    line = _one_line_error(studies, capsys, name, argv + out)
    assert "--road step --start stationary: a step starts at rest" in line
    assert not (tmp_path / "new").exists()


def test_flags_of_the_structure_search_without_it_are_refused(capsys, tmp_path):
    """``networks.py --workers 2`` without ``--search`` ran without Dask, silently."""
    networks = load_study("networks")
    for flag in (["--workers", "2"], ["--es-starts", "1"]):
        argv = ["--network", "k | c", "--quick", "--quiet", "--out", str(tmp_path / "n"),
                *flag]
        assert networks.main(argv) == 2
        err = capsys.readouterr().err
        assert f"{flag[0]} is for --search N" in err and err.count("\n") == 1, err
    assert not (tmp_path / "n").exists()


def test_the_vehicle_flag_names_every_vehicle():
    from design.study.flags import FLAGS
    from models.vehicles import VEHICLES
    text = FLAGS["--vehicle"].meaning
    assert all(name in text for name in VEHICLES)


@pytest.mark.parametrize("name", ["optimize_random", "optimize_step", "tune_pi"])
def test_shooting_that_does_not_divide_the_samples_names_divisors(studies, capsys, tmp_path,
                                                                   name):
    line = _one_line_error(studies, capsys, name,
                           ["--quick", "--shooting", "7", "--out", str(tmp_path)])
    assert "--shooting 7 must divide the" in line and "e.g." in line
    assert not (tmp_path / f"{name}.csv").exists()


def test_flag_or_an_explicit_flag_wins_then_quick_then_the_default():
    from argparse import Namespace

    from design.study.cli import flag_or
    defaults, quick = {"a": 1, "b": 2, "c": 3}, {"a": 10, "b": 20}
    pick = flag_or(Namespace(quick=True, a=None, b=5, c=None), defaults, quick)
    assert (pick("a"), pick("b"), pick("c")) == (10, 5, 3)
    pick = flag_or(Namespace(quick=False, a=None, b=None, c=0), defaults, quick)
    assert (pick("a"), pick("b"), pick("c")) == (1, 2, 0)  # 0 is given, not missing


# ---------------------------------------------------------------- goals and steps

@pytest.mark.parametrize("name, argv", [
    ("optimize_random", ["--quick", "--constraint", "sws_rmss<=0.02"]),
    ("optimize_step", ["--quick", "--objective", "sws_rmss"]),
])
def test_an_unknown_criterion_is_refused_when_parsed(studies, capsys, tmp_path, name, argv):
    line = _one_line_error(studies, capsys, name, argv + ["--out", str(tmp_path / "out")])
    assert "unknown criterion 'sws_rmss'" in line and "did you mean sws_rms" in line
    assert "simulate.py --json" in line and len(line) < 400  # where the full list is
    assert not (tmp_path / "out").exists()  # before any work


def _rk4_stable(A, h):
    """|R(h lambda)| <= 1 for every eigenvalue of A, R the RK4 polynomial."""
    z = h * np.linalg.eigvals(A)
    return bool(np.all(np.abs(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24) <= 1 + 1e-9))


@pytest.mark.parametrize("name, argv", [("simulate", ["--horizon", "2"]),
                                        ("optimize_random", ["--quick", "--horizon", "2"])])
def test_an_unstable_step_names_the_substeps_that_fix_it(studies, capsys, tmp_path, name,
                                                         argv):
    """dt = 20 ms is unstable for the Table 3 twin (with its Wk filter, as simulated) with
    one RK4 step; the message names the smallest stable --substeps M, checked here on the
    RK4 stability polynomial."""
    from models import twin
    from models.weighting import with_wk
    out = [] if name == "simulate" else ["--out", str(tmp_path)]
    line = _one_line_error(studies, capsys, name, argv + ["--dt", "0.02"] + out)
    M = int(re.search(r"use --substeps (\d+)", line).group(1))
    assert "--dt 0.02" in line and "unstable" in line
    car = with_wk(twin())
    A = np.asarray(car.linearize(car.p())[0], float)
    assert _rk4_stable(A, 0.02 / M) and not _rk4_stable(A, 0.02 / (M - 1))


# ---------------------------------------------------------------- methods

@pytest.mark.parametrize("argv, words", [
    (["--methods", "nelder"], ["--methods", "invalid choice", "'es', 'ipopt'"]),
    (["--methods", "es", "es"], ["--methods es", "given twice"]),
    (["--methods", "ipopt", "--no-ipopt"], ["no method left", "es, ipopt"])])
def test_bad_methods_are_refused(studies, capsys, tmp_path, argv, words):
    line = _one_line_error(studies, capsys, "optimize_step",
                           ["--quick", "--out", str(tmp_path), *argv])
    assert all(w in line for w in words), line
