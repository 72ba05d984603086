"""Progress of long work: lines on stderr, never stdout, silenced by ``--quiet``;
the library's records (a slow compilation, IPOPT's iterations) shown by the
studies only, IPOPT's at most one per interval, and leaving the solution as it
was, bit for bit."""

import logging
import time

import numpy as np
import pytest

from _study import load_study
from design.evaluate import jit
from design.optimize import nlp
from design.paper import RANDOM, TABLE5_BOUNDS, twin_problem
from design.study import cli


def test_progress_lines_go_to_stderr_and_quiet_silences_them(capsys):
    cli.progress(False)("working ...")
    assert capsys.readouterr() == ("", "working ...\n")
    cli.progress(True)("working ...")
    assert capsys.readouterr() == ("", "")


def test_library_records_show_on_stderr_only_while_a_study_runs(capsys):
    record = logging.getLogger("design.evaluate.jit")
    before = logging.getLogger("design").level, logging.getLogger("design").handlers[:]
    with cli.library_progress(False), cli.library_progress(False):  # a study in a study
        record.info("compiling the kernel with gcc ...")
        record.debug("not shown")
    record.info("after the study: not shown")
    with cli.library_progress(True):
        record.info("quiet: not shown")
    assert capsys.readouterr() == ("", "compiling the kernel with gcc ...\n")
    assert (logging.getLogger("design").level, logging.getLogger("design").handlers) == before


@pytest.mark.slow
def test_a_benchmark_names_each_case_on_stderr_and_quiet_silences_it(tmp_path, capsys):
    bench = load_study("benchmark_pareto")
    assert bench.main(["--quick", "--out", str(tmp_path)]) == 0
    out, err = capsys.readouterr()
    starts = err.splitlines()
    assert len(starts) >= 5 and all(s.startswith("benchmark_pareto.py: ") and
                                    s.endswith(" ...") for s in starts)
    assert "benchmark_pareto.py:" not in out and "wrote" in out
    assert "nan" not in out   # a row without a time or a value shows "-"
    assert bench.main(["--quick", "--quiet", "--out", str(tmp_path)]) == 0
    out_quiet, err_quiet = capsys.readouterr()
    assert err_quiet == "" and len(out_quiet.splitlines()) == len(out.splitlines())


def test_ipopt_progress_is_rate_limited(caplog):
    """A fake clock: 100 iterates 0.25 s apart, one record per 2 s, so 25 s give
    floor(25 / 2) = 12 records, each 2 s (8 iterates) after the one before."""
    now = [0.0]
    progress = nlp.IterationLog("test", 2, 0, every=2.0, clock=lambda: now[0])
    with caplog.at_level(logging.INFO, logger="design.optimize.nlp"):
        shown = []
        for _ in range(100):
            now[0] += 0.25
            shown.append(progress.tick(1.0))
    assert sum(shown) == len(caplog.records) == 12
    assert [r.args[3] for r in caplog.records] == [2.0 * k for k in range(1, 13)]
    assert [r.args[1] for r in caplog.records] == [8 * k - 1 for k in range(1, 13)]  # from 0


@pytest.mark.parametrize("stationary", [True, False])
def test_ipopt_progress_leaves_the_solution_bit_identical(caplog, monkeypatch, stationary):
    if stationary:  # a constrained stationary NLP
        problem = twin_problem(RANDOM, stationary=True, objective="acc_wk_rms",
                               bounds={**TABLE5_BOUNDS, "c1": (300.0, 5000.0)},
                               constraints=[("sws_rms", "<=", 0.02)])
    else:  # a small shooting NLP
        problem = twin_problem(RANDOM.replace(horizon=0.5), N=5)
    silent = nlp.solve(problem, hessian="limited-memory")
    monkeypatch.setattr(nlp, "PROGRESS_EVERY", 0.0)   # a record at every iterate
    with caplog.at_level(logging.INFO, logger="design.optimize.nlp"):
        logged = nlp.solve(problem, hessian="limited-memory")
    assert logged.x.tobytes() == silent.x.tobytes()
    assert (logged.fun, logged.nit, logged.message) == (silent.fun, silent.nit, silent.message)
    # IPOPT's own count: iterates 0 .. iter_count, each seen by the callback
    assert len(caplog.records) == silent.nit + 1


@pytest.mark.skipif(jit.compiler() is None, reason="no C compiler")
def test_a_slow_compilation_says_what_it_compiles(caplog, monkeypatch):
    monkeypatch.setattr(jit, "SLOW_BUILD", 0.0)   # every build counts as slow
    source = f"double progress_probe(void)\n{{ return {time.time_ns()}.0; }}\n"
    with caplog.at_level(logging.INFO, logger="design.evaluate.jit"):
        jit.compile_library(source, what="the probe")
    lines = [r.getMessage() for r in caplog.records]
    assert lines[0] == f"compiling the probe (2 lines of C) with {jit.compiler()} ..."
    assert lines[1].startswith("compiled the probe (2 lines of C) in ") and len(lines) == 2
