"""Hardening: a failed run fails loudly, never a traceback, outputs whole, sizes bounded.

Each test is a case a new user runs into; the oracle is the rule the README
states for it (exit code 1 for a study that ran but has no optimum, 2 for a
bad input, 130 / 143 for SIGINT / SIGTERM, one line on stderr), and for the
numbers what the optimiser itself evaluated (a run in which every candidate
failed evaluated no design, so it has no finite objective).
"""

import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from _study import load_study

from design.optimize.methods import minimize
from design.paper import RANDOM, twin_problem
from design.problem.problem import Constraint
from design.study import cli
from studies import _crosscheck as crosscheck

ROOT = Path(__file__).resolve().parents[2]
SHORT = RANDOM.replace(horizon=1.0)


@pytest.fixture(scope="module")
def studies():
    os.environ.setdefault("MPLBACKEND", "Agg")
    return {n: load_study(n) for n in ("optimize_random", "optimize_step", "codesign",
                                       "pareto")}


def _fails(studies, capsys, name, argv, code=1):
    """Run ``name`` in-process; the exit code and its one ``error`` line."""
    got = studies[name].main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    errors = [line for line in err if ": error: " in line]
    assert got == code, err
    assert len(errors) == 1 and not any("Traceback" in line for line in err), err
    return errors[0]


# ---------------------------------------------------------------- class 1: failed runs

def test_an_es_whose_every_offspring_failed_returns_its_start():
    """Bounds of 1e-300..1e300: every offspring overflows; the start (Table 3) is the
    one design evaluated with a finite cost, so it is the result (the best design
    evaluated, the start included), not a success."""
    from design.paper import TABLE5_BOUNDS
    problem = twin_problem(SHORT, bounds={**TABLE5_BOUNDS, "c1": (1e-300, 1e300)})
    res = minimize(problem, "es", max_generations=2, seed=1)
    assert res.n_failed == res.nfev - 1 > 0 and not res.success
    np.testing.assert_allclose(res.x, problem.x0, rtol=1e-12)
    assert res.fun == problem(res.x[None])[0]
    assert "every offspring failed" in res.message


@pytest.mark.parametrize("name", ["optimize_random", "optimize_step"])
def test_every_offspring_failing_exits_1_without_results(studies, capsys, tmp_path, name):
    """The ES's result is then its start, which it did not improve on: no optimum."""
    line = _fails(studies, capsys, name, ["--quick", "--no-ipopt", "--quiet", "--bounds",
                                          "c1=1e-300:1e300", "--out", str(tmp_path)])
    assert "has a finite cost" in line and "--bounds" in line
    assert not (tmp_path / f"{name}.csv").exists()


@pytest.mark.parametrize("limits", [["sws_rms<=1e-9"], ["sws_rms<=-0.02"],
                                    ["sws_rms<=0.02", "sws_rms>=0.03"]])
def test_an_infeasible_es_optimum_exits_1_without_results(studies, capsys, tmp_path, limits):
    argv = ["--quick", "--no-ipopt", "--quiet", "--out", str(tmp_path)]
    for c in limits:
        argv += ["--constraint", c]
    line = _fails(studies, capsys, "optimize_random", argv)
    assert line.startswith("optimize_random.py: error: infeasible:") and "--constraint" in line
    assert not (tmp_path / "optimize_random.csv").exists()


@pytest.mark.parametrize("flag", [["--sws-rms", "1e-9"], ["--sag", "1e-6"]])
def test_codesign_never_compares_infeasible_designs(studies, capsys, tmp_path, flag):
    line = _fails(studies, capsys, "codesign", ["--quick", "--quiet", "--out", str(tmp_path),
                                                *flag])
    assert "infeasible" in line and flag[0] in line
    assert not (tmp_path / "codesign.csv").exists() and not (tmp_path / "codesign.md").exists()


def test_a_failed_ipopt_solve_reports_no_multipliers(capsys):
    """One IPOPT iteration cannot converge: its row says so, has no
    multiplier (nan) and the study records the failure (its exit code 1)."""
    c = Constraint("sws_rms", "<=", 0.02)
    problem = twin_problem(SHORT, constraints=(c,))
    study = crosscheck.Study(problem, {"hessian": "limited-memory", "shooting": 1},
                             log=lambda text: None)
    row = study.ipopt(problem.x0, "ipopt", max_iter=1)
    assert not row["success"] and "Maximum_Iterations_Exceeded" in row["message"]
    assert np.isnan(row[f"multiplier[{c.label}]"])
    assert len(study.failed) == 1 and "ipopt" in study.failed[0]
    assert "warning: IPOPT (ipopt) did not solve" in capsys.readouterr().err
    assert crosscheck.failed_runs("x.py", study.failed) == cli.STUDY_FAILED
    assert crosscheck.solved([row, {"method": "es", "success": False}]) == [
        {"method": "es", "success": False}]   # an ES run is compared, a failed IPOPT is not


def test_check_optimum_refuses_an_unconverged_ipopt_result():
    problem = twin_problem(SHORT)
    res = minimize(problem, "ipopt", max_iter=1)
    with pytest.raises(cli.StudyError, match="did not converge"):
        cli.check_optimum(res, "IPOPT")


def test_pareto_infeasible_is_exit_1_like_the_other_studies(studies, capsys, tmp_path):
    line = _fails(studies, capsys, "pareto", ["--quick", "--quiet", "--out", str(tmp_path),
                                              "--method", "ipopt", "--constraint",
                                              "sws_rms<=1e-5"])
    assert "infeasible" in line and "smallest violation" in line


# ---------------------------------------------------------------- class 2: tracebacks

def test_an_ipopt_runtime_error_in_pareto_is_one_line_exit_1(studies, capsys, tmp_path):
    line = _fails(studies, capsys, "pareto", ["--quick", "--quiet", "--out", str(tmp_path),
                                              "--method", "ipopt", "--bounds", "c1=1e-6:1e9",
                                              "--bounds", "k1=1e-6:1e12"])
    assert "IPOPT could not minimise" in line


@pytest.mark.parametrize("options, words", [
    ({"hessian": "bogus"}, "hessian = 'bogus'"),
    ({"tol": -1}, "tol = -1"),
    ({"tol": float("nan")}, "tol = nan"),
    ({"tol": float("inf")}, "tol = inf"),
    ({"tol": True}, "tol = True"),
    ({"max_iter": -1}, "max_iter = -1"),
    ({"max_iter": 2.5}, "max_iter = 2.5"),
])
def test_bad_ipopt_options_are_refused_before_ipopt_is_built(options, words, monkeypatch):
    import design.optimize.nlp
    problem = twin_problem(SHORT)

    def never(*args, **kw):
        raise AssertionError("the NLP was built before the options were checked")
    monkeypatch.setattr(design.optimize.nlp, "nlp_parts", never)
    with pytest.raises(ValueError, match=words.replace("(", r"\(")):
        minimize(problem, "ipopt", **options)


def _main(body):
    parser = cli.Parser(prog="probe.py")
    return cli.run_main(parser, lambda args: body(), [])


@pytest.mark.parametrize("raised, code", [
    (lambda: KeyboardInterrupt(), 130), (lambda: cli.Terminated(signal.SIGTERM), 143),
    (lambda: cli.Terminated(signal.SIGHUP), 129), (lambda: RuntimeError("IPOPT failed"), 1)])
def test_interruptions_and_solver_failures_are_one_line(capsys, raised, code):
    def body():
        raise raised()
    assert _main(body) == code
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("probe.py: "), err


def test_an_interrupt_wrapped_by_casadi_is_still_an_interrupt(capsys):
    """CasADi turns an exception raised in a Python callback into a
    SystemError whose cause it is: still exit 130, one line."""
    def body():
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as exc:
            raise SystemError("<function DM.__array__> returned a result with an exception "
                              "set") from exc
    assert _main(body) == 130
    assert "stopped by SIGINT" in capsys.readouterr().err


def test_sigterm_during_a_study_is_143_and_restores_the_handler(capsys):
    before = signal.getsignal(signal.SIGTERM)

    def body():
        os.kill(os.getpid(), signal.SIGTERM)
        for _ in range(10**7):  # the handler runs between bytecodes
            pass
        raise AssertionError("SIGTERM did not stop the study")
    assert _main(body) == 143
    assert "stopped by SIGTERM" in capsys.readouterr().err
    assert signal.getsignal(signal.SIGTERM) == before


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_to_a_running_sweep_is_one_line(tmp_path, sig, code):
    """A real process: SIGINT (Ctrl-C) or SIGTERM in the middle of a sweep."""
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    proc = subprocess.Popen(
        [sys.executable, str(ROOT / "studies" / "sweep.py"), "--optima", "none", "--lhs",
         "200000", "--horizon", "20", "--out", str(tmp_path)], env=env,
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    for line in proc.stderr:   # wait until the sweep runs
        if "designs/s" in line or "%" in line:
            break
    proc.send_signal(sig)
    rest = proc.stderr.read()
    assert proc.wait(timeout=60) == code, rest
    lines = [line for line in rest.strip().splitlines() if "stopped by" in line]
    assert len(lines) == 1 and "Traceback" not in rest, rest
    assert not [p.name for p in tmp_path.iterdir() if p.name.startswith(".")]


# ---------------------------------------------------------------- class 3: outputs

def test_atomic_write_replaces_whole_or_leaves_the_old_file(tmp_path):
    from design import files
    path = tmp_path / "a.csv"
    path.write_text("old\n")
    with pytest.raises(OSError):
        with files.atomic(path) as fh:
            fh.write("new, half")
            raise OSError(28, "No space left on device")
    assert path.read_text() == "old\n" and sorted(p.name for p in tmp_path.iterdir()) == ["a.csv"]
    files.write_atomic(path, "new\n")
    files.write_atomic(tmp_path / "b.png", b"\x89PNG")
    assert path.read_text() == "new\n" and (tmp_path / "b.png").read_bytes() == b"\x89PNG"
    mask = os.umask(0)
    os.umask(mask)
    assert (path.stat().st_mode & 0o777) == 0o666 & ~mask   # as open() would create it
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.csv", "b.png"]


def test_every_file_of_a_study_is_written_atomically(studies, capsys, tmp_path, monkeypatch):
    from design import files
    written, real = [], files.atomic

    def spy(path, *args, **kw):
        written.append(Path(path).name)
        return real(path, *args, **kw)
    monkeypatch.setattr(files, "atomic", spy)
    assert studies["optimize_random"].main(["--quick", "--no-ipopt", "--quiet", "--out",
                                            str(tmp_path)]) == 0
    capsys.readouterr()
    assert sorted(written) == sorted(p.name for p in tmp_path.iterdir())
    assert len(written) == 8


def test_a_full_disk_leaves_the_earlier_outputs_whole(studies, capsys, tmp_path, monkeypatch):
    """The ES history cut at 4096 bytes by a full disk: the earlier run's file
    stays as it was, no temporary file is left, one line, exit 2."""
    import pandas as pd
    argv = ["--quick", "--no-ipopt", "--quiet", "--out", str(tmp_path)]
    assert studies["optimize_random"].main(argv) == 0
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir() if "timing" not in p.name}
    real = pd.DataFrame.to_csv

    def full_disk(self, target=None, *args, **kw):
        text = real(self, None, *args, **kw)
        if len(text) <= 4096:
            return real(self, target, *args, **kw)
        if hasattr(target, "write"):
            target.write(text[:4096])
        else:
            Path(target).write_text(text[:4096])
        raise OSError(28, "No space left on device", str(target))
    monkeypatch.setattr(pd.DataFrame, "to_csv", full_disk)
    line = _fails(studies, capsys, "optimize_random", argv, code=2)
    assert "No space left on device" in line
    after = {p.name: p.read_bytes() for p in tmp_path.iterdir() if "timing" not in p.name}
    assert after == before


@pytest.mark.parametrize("name, argv", [
    ("optimize_random", ["--quick", "--no-ipopt", "--objective", "bogus"]),
    ("optimize_random", ["--quick", "--no-ipopt", "--constraint", "bogus<=1"]),
    ("codesign", ["--quick", "--objective", "bogus"]),
    ("codesign", ["--quick", "--constraint", "kp<=1"]),
])
def test_bad_goal_flags_leave_an_earlier_inputs_json_alone(studies, capsys, tmp_path, name,
                                                           argv):
    earlier = tmp_path / f"{name}_inputs.json"
    earlier.write_text('{"earlier": "run"}\n')
    _fails(studies, capsys, name, [*argv, "--quiet", "--out", str(tmp_path)], code=2)
    assert earlier.read_text() == '{"earlier": "run"}\n'
    assert sorted(p.name for p in tmp_path.iterdir()) == [earlier.name]


@pytest.mark.parametrize("name", ["optimize_random", "codesign", "pareto"])
@pytest.mark.parametrize("empty", ["", " "])
def test_an_empty_out_is_refused(studies, capsys, name, empty, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    line = _fails(studies, capsys, name, ["--quick", "--quiet", "--out", empty], code=2)
    assert "--out" in line and "empty folder name" in line
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------- class 4: sizes

def test_the_library_refuses_a_road_grid_beyond_the_sample_limit():
    """1e7 s at 1 ms is 1e10 samples (80 GB): refused before numpy allocates."""
    from design.evaluate.sizes import MAX_SAMPLES
    with pytest.raises(ValueError, match=r"1e\+10 samples, more than the limit of "
                       f"{MAX_SAMPLES:,}"):
        RANDOM.replace(horizon=1e7)
    assert RANDOM.replace(horizon=MAX_SAMPLES * RANDOM.dt).horizon == 10_000.0  # the limit


@pytest.mark.parametrize("build, words", [
    (lambda: twin_problem(SHORT, M=10**9), "M, steps per sample"),
    (lambda: RANDOM.replace(seeds=tuple(range(1, 10_001))), "road samples of 10000 seed"),
    (lambda: RANDOM.replace(seeds=(1, 2, 1)), "repeated"),
])
def test_the_library_refuses_sizes_before_building(build, words):
    with pytest.raises(ValueError, match=words):
        build()


def test_sweep_sizes_are_refused_in_the_library():
    from design.evaluate import sizes
    from design.sweep import dask_client, grid, latin_hypercube, sweep
    from design.paper import TABLE5_BOUNDS
    with pytest.raises(ValueError, match="designs of the Latin hypercube"):
        latin_hypercube(TABLE5_BOUNDS, sizes.MAX_DESIGNS + 1, 1)
    with pytest.raises(ValueError, match="designs of the grid"):
        grid(TABLE5_BOUNDS, 57)        # 57**4 = 10.6 million
    with pytest.raises(ValueError, match="worker processes"):
        with dask_client(workers=sizes.max_workers() + 1):
            pass
    import pandas as pd
    designs = pd.DataFrame({"c1": np.full(10, 1000.0)})
    long = RANDOM.replace(horizon=10_000.0, seeds=(1,))   # 1e7 samples per design
    assert sizes.check_sweep(10, [long] * 1) == 10 * 10_000_000
    with pytest.raises(ValueError, match="simulated samples of the sweep"):
        sweep(pd.concat([designs] * 1001, ignore_index=True), [long])


@pytest.mark.parametrize("name, argv, words", [
    ("simulate", ["--substeps", "100000000"], "limit of 1,000"),
    ("pareto", ["--quick", "--evaluator", "time", "--horizon", "1e7"], "samples, more than"),
    ("pareto", ["--quick", "--points", "100000000"], "points of the IPOPT front"),
    ("pareto", ["--quick", "--population", "100000000"], "population"),
    ("sweep", ["--quick", "--workers", "100000"], "--workers"),
    ("sweep", ["--lhs", "2000000", "--horizon", "100"], "simulated samples of the sweep"),
    ("sweep", ["--quick", "--vars", "c1", "c1"], "c1 given twice"),
    ("sweep", ["--quick", "--seeds", "1", "1"], "given twice"),
    ("optimize_random", ["--quick", "--road-seeds", "100000"], "road samples of 100000"),
])
def test_the_command_line_refuses_the_same_sizes(name, argv, words, capsys, tmp_path):
    module = load_study(name)
    out = [] if name == "simulate" else ["--out", str(tmp_path), "--quiet"]
    assert module.main([*argv, *out]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0], err
    assert not list(tmp_path.iterdir())


def test_quick_does_not_override_an_explicit_horizon_or_shooting(capsys, tmp_path,
                                                                 monkeypatch):
    pareto = load_study("pareto")
    seen = {}

    def stop(args):
        seen.update(horizon=args.horizon, shooting=args.shooting)
        raise cli.UsageError("stop here")
    monkeypatch.setattr(pareto, "setup", stop)
    pareto.main(["--quick", "--evaluator", "time", "--horizon", "0.7", "--shooting", "7",
                 "--out", str(tmp_path)])
    assert seen == {"horizon": 0.7, "shooting": 7}
    pareto.main(["--quick", "--evaluator", "time", "--out", str(tmp_path)])
    assert seen == {"horizon": 0.5, "shooting": 5}   # the --quick values, as before
    capsys.readouterr()


# ---------------------------------------------------------------- also found

def test_fix_outside_the_bounds_is_refused_as_the_command_line_refuses_it():
    with pytest.raises(ValueError, match=r"c1 = 5000 is outside the bounds \[900, 2500\]"):
        twin_problem(SHORT).fix(c1=5000)
    with pytest.raises(ValueError, match="outside the bounds"):
        twin_problem(SHORT).fix(c1=True)
    assert twin_problem(SHORT).fix(c1=1000.0).params.c1 == 1000.0


@pytest.mark.parametrize("limit", [True, False, np.True_])
def test_a_bool_constraint_limit_is_refused(limit):
    with pytest.raises(ValueError, match="limit"):
        Constraint("sws_rms", "<=", limit)


@pytest.mark.parametrize("argv, words", [
    (["--bounds", "c1=300:5000", "--bounds", "c1=400:6000"], "--bounds c1: given twice"),
    (["--fix", "c1=1000", "--fix", "c1=1100"], "--fix c1: given twice"),
])
def test_a_repeated_flag_on_one_name_is_refused(studies, capsys, tmp_path, argv, words):
    line = _fails(studies, capsys, "optimize_random",
                  ["--quick", "--no-ipopt", "--quiet", "--out", str(tmp_path), *argv], code=2)
    assert words in line


# ---------------------------------------------------------------- class 5: schedulers

def _listener(reply):
    """A local server that accepts and then stays silent (``reply`` None) or
    answers every connection with ``reply`` (e.g. an HTTP response)."""
    import socket
    import threading
    server = socket.create_server(("127.0.0.1", 0))

    def serve():
        while True:
            try:
                conn, _ = server.accept()
            except OSError:
                return
            if reply is not None:
                conn.sendall(reply)
            threading.Timer(10, conn.close).start()
    threading.Thread(target=serve, daemon=True).start()
    return server


@pytest.mark.parametrize("reply", [None, b"HTTP/1.1 200 OK\r\nContent-Length: 2\r\n\r\nok"])
def test_a_server_that_is_no_dask_scheduler_is_refused(reply):
    pytest.importorskip("distributed")
    from design.sweep import check_scheduler
    server = _listener(reply)
    try:
        with pytest.raises(ConnectionError, match="not a Dask scheduler"):
            check_scheduler(f"tcp://127.0.0.1:{server.getsockname()[1]}", timeout=0.5)
    finally:
        server.close()
