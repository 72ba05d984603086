"""Every study's outputs, in the one entry point (design.study.entry.run_main):
locked against a second run of the same study into the same folder, replaced
as one set only when the run ends without error, and an infeasible or
non-finite result is exit 1 with nothing replaced.

References: the files of an earlier run, byte for byte; the exit codes of the
documented rule (docs/bad-input.md); the signal numbers of the os module.
"""

import os
import signal
import threading
import time

import pytest

from design.study import cli, report

from _study import load_study


def earlier(folder):
    """An earlier run's outputs in ``folder``: ``{name: bytes}``."""
    old = {"s_inputs.json": b'{"run": "earlier"}\n', "s.csv": b"a\n1\n"}
    for name, data in old.items():
        (folder / name).write_bytes(data)
    return old


def contents(folder):
    return {p.name: p.read_bytes() for p in folder.iterdir()}


def study(body, folder, argv=()):
    """Run ``body(out)`` as the study ``s.py`` writing into ``folder``; its exit code."""
    parser = cli.Parser(prog="s.py")
    parser.add_argument("--quiet", action="store_true")

    def run(args):
        out = cli.output_dir(str(folder), folder)
        return body(out)
    return cli.run_main(parser, run, ["--quiet", *argv])


def test_a_failed_run_replaces_nothing(tmp_path, capsys):
    old = earlier(tmp_path)

    def body(out):
        report.write_json(out / "s_inputs.json", {"run": "new"})
        (out / "half").mkdir()
        raise cli.StudyError("no feasible design")
    assert study(body, tmp_path) == 1
    assert "s.py: error: no feasible design" in capsys.readouterr().err
    (tmp_path / "half").rmdir()
    assert contents(tmp_path) == old            # the inputs file of the failed run too


def test_a_refused_run_leaves_no_folder_of_its_own(tmp_path, capsys):
    """A new --out (and the parents it needs) is gone again after a refusal; a folder
    that existed before stays, and a finished run keeps the folder it made."""
    def refused(out):
        report.write_json(out / "s_inputs.json", {"run": "new"})
        raise cli.UsageError("--sws-rms 1e-06: not met")
    assert study(refused, tmp_path / "new" / "deeper") == 2
    assert "--sws-rms" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []
    assert study(refused, tmp_path) == 2 and tmp_path.is_dir()
    assert study(lambda out: report.write_json(out / "s.json", {}) and 0, tmp_path / "kept") == 0
    assert sorted(p.name for p in (tmp_path / "kept").iterdir()) == ["s.json"]


def test_a_signal_replaces_nothing_and_exits_143(tmp_path, capsys):
    old = earlier(tmp_path)

    def body(out):
        report.write_json(out / "s_inputs.json", {"run": "new"})
        os.kill(os.getpid(), signal.SIGTERM)
        for _ in range(100):                     # the handler raises within a bytecode or two
            time.sleep(0.01)
        raise AssertionError("SIGTERM did not stop the run")
    assert study(body, tmp_path) == 128 + signal.SIGTERM
    assert "stopped by SIGTERM" in capsys.readouterr().err
    assert contents(tmp_path) == old            # nothing staged left, nothing replaced


@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_whose_exception_c_code_lost_still_stops_the_run(tmp_path, capsys, sig, code):
    """A handler's exception raised in Python code that C code calls back can be lost
    (CasADi's argument conversion, trying its next overload, clears it: a SIGTERM then
    let semi_active.py run on to exit 0 and replace its outputs). The run stops at its
    next progress line, or at its end, with the signal's code, and replaces nothing."""
    old, lines, before = earlier(tmp_path), [], signal.getsignal(sig)

    def body(out):
        report.write_json(out / "s_inputs.json", {"run": "new"})
        try:
            os.kill(os.getpid(), sig)
            for _ in range(100):                 # the handler raises within a bytecode or two
                time.sleep(0.01)
        except BaseException:  # noqa: B902 - what the C code does with it
            pass
        lines.append("ran on")
        return 0
    assert study(body, tmp_path) == code
    assert contents(tmp_path) == old and lines == ["ran on"]  # stopped at the end
    assert f"stopped by {signal.Signals(sig).name}" in capsys.readouterr().err

    def logging(out):   # a progress line after the lost signal stops the run there
        log = cli.progress(True)
        try:
            os.kill(os.getpid(), sig)
            time.sleep(0.5)
        except BaseException:  # noqa: B902
            pass
        log("the next step")
        lines.append("logged on")
        return 0
    assert study(logging, tmp_path) == code and lines == ["ran on"]
    assert contents(tmp_path) == old
    assert signal.getsignal(sig) == before           # restored, the record cleared
    assert study(lambda out: report.write_json(out / "s.csv", {}) and 0, tmp_path) == 0


def test_a_finished_run_replaces_its_outputs_together(tmp_path):
    earlier(tmp_path)
    seen = {}

    def body(out):
        report.write_json(out / "s_inputs.json", {"run": "new"})
        seen["during"] = contents(tmp_path)       # nothing replaced before the end
        (out / "s.csv").write_bytes(b"a\n2\n")    # not through the writer: at once
        return 0
    assert study(body, tmp_path) == 0
    assert seen["during"]["s_inputs.json"] == b'{"run": "earlier"}\n'
    after = contents(tmp_path)
    assert after["s_inputs.json"] != b'{"run": "earlier"}\n'
    assert sorted(after) == ["s.csv", "s_inputs.json"]   # no lock, journal or staged file


def test_a_second_run_of_the_same_study_into_the_same_folder_is_refused(tmp_path, capsys):
    started, release, second = threading.Event(), threading.Event(), {}

    def first(out):
        report.write_json(out / "s_inputs.json", {"run": "first"})
        started.set()
        assert release.wait(60)
        report.write_json(out / "s_timing.json", {"run": "first"})
        return 0

    def other(out):
        report.write_json(out / "s_inputs.json", {"run": "second"})
        return 0

    def run_second():
        assert started.wait(60)
        second["code"] = study(other, tmp_path)
        release.set()
    t = threading.Thread(target=run_second)
    t.start()
    try:
        assert study(first, tmp_path) == 0
    finally:
        release.set()
        t.join(60)
    assert second["code"] == 2
    assert "is being written by another running s.py" in capsys.readouterr().err
    assert (tmp_path / "s_inputs.json").read_text().count("first") == 1
    assert (tmp_path / "s_timing.json").exists()
    # another study into the same folder is not this one's: it runs
    parser = cli.Parser(prog="t.py")
    assert cli.run_main(parser, lambda a: cli.output_dir(str(tmp_path), tmp_path) and 0, []) == 0


@pytest.mark.parametrize("flags, words", [
    (["--method", "ipopt", "--constraint", "sws_rms<=1e-9"],
     "infeasible: 1 of 1 networks break a limit (smith_wang, 0 Hz, k | c"),
    (["--method", "es", "--evaluator", "time", "--dt", "0.05"],   # an unstable time step
     "1 of 1 networks have no finite objective (smith_wang, 0 Hz, k | c"),
])
def test_networks_without_an_optimum_exits_1_and_writes_nothing(tmp_path, capsys, flags, words):
    (tmp_path / "networks.csv").write_bytes(b"earlier\n")
    networks = load_study("networks")
    code = networks.main(["--quick", "--quiet", "--vehicles", "smith_wang", "--static-stiffness",
                          "30000", "--network", "k | c", "--rolloff", "0", *flags,
                          "--out", str(tmp_path)])
    assert code == 1
    err = capsys.readouterr().err
    assert err.startswith(f"networks.py: error: {words}") and err.count("\n") == 1  # no warning
    assert contents(tmp_path) == {"networks.csv": b"earlier\n"}   # no inputs, no table


def test_networks_of_the_passive_car_alone(tmp_path):
    """`--network "k | c"` alone: nothing to compare, but a table (improvement 0) and a
    plot without lines (an IndexError in the plot before, after the files were written)."""
    networks = load_study("networks")
    assert networks.main(["--quick", "--quiet", "--vehicles", "smith_wang", "--static-stiffness",
                          "30000", "--network", "k | c", "--rolloff", "0", "--method", "es",
                          "--out", str(tmp_path)]) == 0
    import pandas as pd
    frame = pd.read_csv(tmp_path / "networks.csv")
    assert list(frame["network"]) == ["k | c"] and list(frame["improvement"]) == [0.0]


def test_what_reads_the_outputs_back_runs_after_they_are_in_place(tmp_path):
    """cli.after_outputs: the HTML page reads the committed files (the staged ones are
    not in the folder yet), and a failed run never calls it."""
    earlier(tmp_path)
    seen = []

    def body(out, fail=False):
        before = len(seen)
        report.write_json(out / "s_inputs.json", {"run": "new"})
        cli.after_outputs(lambda: seen.append((out / "s_inputs.json").read_text()))
        assert len(seen) == before              # not yet: the set is not committed
        if fail:
            raise cli.StudyError("no feasible design")
        return 0
    assert study(body, tmp_path) == 0
    assert len(seen) == 1 and '"new"' in seen[0]
    assert study(lambda out: body(out, fail=True), tmp_path) == 1
    assert len(seen) == 1


def test_the_html_page_of_a_run_shows_its_own_outputs(tmp_path):
    """html.write within a run builds the page once the run's files are in place (before,
    the folder holds the earlier run's), so the page shows the new inputs."""
    from design.study import html
    earlier(tmp_path)

    def body(out):
        report.write_json(out / "s_inputs.json", {"run": "new"})
        html.write(out, "s")
        assert not (out / "s.html").exists()    # built after the commit
        return 0
    assert study(body, tmp_path) == 0
    page = (tmp_path / "s.html").read_text()
    assert "new" in page and "earlier" not in page


def test_a_file_a_flag_names_and_the_html_page_are_locked_for_the_run(tmp_path, capsys):
    """``simulate.py --plot FILE`` and ``html_report.py`` take the run's lock on the file
    they write: while another writer holds it, the run is refused and the earlier
    file is left as it was (they wrote through it before)."""
    from design import files
    png = tmp_path / "step.png"
    png.write_bytes(b"earlier")
    lock = files.FileLock(png)
    try:
        code = load_study("simulate").main(["--model", "passive", "--road", "step",
                                            "--horizon", "3", "--plot", str(png)])
    finally:
        lock.release()
    assert code == 2 and "is being written by another running" in capsys.readouterr().err
    assert png.read_bytes() == b"earlier" and not png.with_suffix(".csv").exists()
    report.write_json(tmp_path / "s_inputs.json", {"run": "earlier"})
    page = tmp_path / "s.html"
    lock = files.FileLock(page)
    try:
        code = load_study("html_report").main(["--study", "s", "--out", str(tmp_path),
                                               "--quiet"])
    finally:
        lock.release()
    assert code == 2 and "is being written by another running" in capsys.readouterr().err
    assert not page.exists()
    assert load_study("html_report").main(["--study", "s", "--out", str(tmp_path),
                                           "--quiet"]) == 0 and page.exists()


def test_the_page_is_built_under_the_runs_lock_and_its_own(tmp_path, capsys):
    """A study's HTML page is built once its outputs are in place while the run still
    holds their lock (it was released first: a second run could replace them under
    the page), and under the page's own lock, the one ``html_report.py`` takes: a page
    another writer is writing is left to it, the run's outputs are in place."""
    import json
    from design import files
    from design.study import html
    seen = {}

    def check():
        try:
            files.FileLock(tmp_path / "s.py").release()
        except files.FileBusy:
            seen["locked"] = True

    def body(out, run="new"):
        report.write_json(out / "s_inputs.json", {"run": run})
        cli.after_outputs(check)
        html.write(out, "s")
        return 0
    assert study(body, tmp_path) == 0
    assert seen == {"locked": True} and "s_inputs.json" in (tmp_path / "s.html").read_text()
    page = tmp_path / "s.html"
    page.write_text("earlier")
    lock = files.FileLock(page)
    try:
        code = study(lambda out: body(out, "third"), tmp_path)
    finally:
        lock.release()
    assert code == 2 and "is being written by another running" in capsys.readouterr().err
    assert page.read_text() == "earlier"
    assert json.loads((tmp_path / "s_inputs.json").read_text()) == {"run": "third"}
