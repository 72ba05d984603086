"""Outputs are replaced as one set, after every check and under a lock; a user's
earlier files survive every refusal, error and interrupt.

Oracles: the bytes of the earlier files, the operating system's lock and
process table (a second process, a process killed with SIGKILL in the middle
of a commit), and the files a directory listing shows.
"""

import contextlib
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from design import files
from design.study import report
from design.sweep import SweepFileBusy

ROOT = Path(__file__).resolve().parents[2]


def listing(folder):
    return sorted(p.name for p in Path(folder).iterdir())


def earlier(folder):
    """Three files of an earlier run, and their bytes."""
    for name, text in (("a.csv", "x\n1\n"), ("a.json", "{}\n"), ("a.png", "png")):
        (folder / name).write_text(text)
    return {p.name: p.read_bytes() for p in folder.iterdir()}


def same(folder, before):
    return {p.name: p.read_bytes() for p in folder.iterdir()} == before


def test_a_set_replaces_its_files_only_at_the_end(tmp_path):
    before = earlier(tmp_path)
    with files.OutputSet(tmp_path / "a.csv") as out:
        files.write_atomic(tmp_path / "a.csv", "x\n2\n")
        report.write_json(tmp_path / "a.json", {"run": 2})
        files.write_atomic(tmp_path / "a.png", b"new png")
        files.write_atomic(tmp_path / "b.md", "new file\n")
        assert same_but_staged(tmp_path, before)   # nothing replaced yet
        assert out.current(tmp_path / "a.json").read_text() == '{\n  "run": 2\n}\n'
    assert (tmp_path / "a.csv").read_text() == "x\n2\n"
    assert (tmp_path / "a.png").read_bytes() == b"new png"
    assert (tmp_path / "b.md").read_text() == "new file\n"
    assert listing(tmp_path) == ["a.csv", "a.json", "a.png", "b.md"]   # no lock, no journal
    mask = os.umask(0)
    os.umask(mask)
    assert (tmp_path / "a.png").stat().st_mode & 0o777 == 0o666 & ~mask


def same_but_staged(folder, before):
    """The earlier files unchanged; besides them only staged files, the lock and
    the journal (hidden)."""
    now = {p.name: p.read_bytes() for p in folder.iterdir() if not p.name.startswith(".")}
    return now == before


@pytest.mark.parametrize("fault", [ValueError("a check after the work"),
                                   KeyboardInterrupt(), OSError(28, "No space left on device")])
def test_an_error_or_interrupt_in_the_block_replaces_nothing(tmp_path, fault):
    before = earlier(tmp_path)
    with pytest.raises(type(fault)):
        with files.OutputSet(tmp_path / "a.csv"):
            files.write_atomic(tmp_path / "a.csv", "x\n2\n")
            files.write_atomic(tmp_path / "a.png", b"new")
            raise fault
    assert same(tmp_path, before)   # and no staged file, lock or journal left


def test_a_signal_during_the_commit_waits_for_its_end(tmp_path, monkeypatch):
    """SIGTERM between two replacements: both are made, then the signal acts."""
    from design.interrupts import Terminated, as_exceptions
    earlier(tmp_path)
    real = os.replace

    def replace(src, dst):
        real(src, dst)
        if Path(dst).name == "a.csv":      # the first output replaced, the second not yet
            os.kill(os.getpid(), signal.SIGTERM)
    monkeypatch.setattr(os, "replace", replace)
    with as_exceptions(), pytest.raises(Terminated):
        with files.OutputSet(tmp_path / "a.csv"):
            files.write_atomic(tmp_path / "a.csv", "x\n2\n")
            files.write_atomic(tmp_path / "a.png", b"new")
    assert (tmp_path / "a.csv").read_text() == "x\n2\n"
    assert (tmp_path / "a.png").read_bytes() == b"new"
    assert listing(tmp_path) == ["a.csv", "a.json", "a.png"]


KILLED = textwrap.dedent("""
    import os, signal, sys
    from pathlib import Path
    from design import files
    folder, when = Path(sys.argv[1]), sys.argv[2]
    real, n = os.replace, [0]
    def replace(src, dst):
        if when == "commit" and Path(dst).name == "a.png":  # after a.csv, before a.png
            os.kill(os.getpid(), signal.SIGKILL)
        real(src, dst)
    os.replace = replace
    with files.OutputSet(folder / "a.csv"):
        files.write_atomic(folder / "a.csv", "x\\n2\\n")
        files.write_atomic(folder / "a.png", b"new")
        if when == "work":
            os.kill(os.getpid(), signal.SIGKILL)
""")


@pytest.mark.parametrize("when", ["work", "commit"])
def test_a_process_killed_mid_set_is_completed_or_undone_by_the_next(tmp_path, when):
    """SIGKILL while working: the next holder of the lock removes the staged files;
    SIGKILL in the middle of the commit: it finishes the commit (the journal)."""
    before = earlier(tmp_path)
    proc = subprocess.run([sys.executable, "-c", KILLED, str(tmp_path), when], cwd=ROOT,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == -signal.SIGKILL
    assert any(p.name.startswith(".a.") for p in tmp_path.iterdir())   # left behind
    files.FileLock(tmp_path / "a.csv").release()                      # the next writer
    assert listing(tmp_path) == ["a.csv", "a.json", "a.png"]
    if when == "work":
        assert same(tmp_path, before)
    else:
        assert (tmp_path / "a.csv").read_text() == "x\n2\n"
        assert (tmp_path / "a.png").read_bytes() == b"new"


@contextlib.contextmanager
def held(path):
    """Another process holding the lock of ``path`` while the block runs."""
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys, time\nfrom design import files\n"
         "lock = files.FileLock(sys.argv[1])\nprint('held', flush=True)\ntime.sleep(60)",
         str(path)], cwd=ROOT, stdout=subprocess.PIPE, text=True,
        env={**os.environ, "PYTHONPATH": str(ROOT)})
    try:
        assert holder.stdout.readline().strip() == "held"
        yield holder
    finally:
        holder.kill()
        holder.wait()


def test_a_set_is_refused_while_another_process_holds_it(tmp_path):
    before = earlier(tmp_path)
    with held(tmp_path / "a.csv") as holder:
        with pytest.raises(files.FileBusy, match=rf"process {holder.pid} holds"):
            files.OutputSet(tmp_path / "a.csv")
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()
            if not p.name.startswith(".")} == before


def test_a_set_inside_another_joins_it(tmp_path):
    before = earlier(tmp_path)
    with pytest.raises(ValueError):
        with files.OutputSet(tmp_path / "a.csv"):
            with files.OutputSet(tmp_path / "b.csv"):
                files.write_atomic(tmp_path / "b.csv", "inner\n")
            files.write_atomic(tmp_path / "a.csv", "outer\n")
            raise ValueError("the outer run fails")
    assert same(tmp_path, before)   # the inner set's file went with the outer set


def test_a_checkpoint_is_written_now_inside_a_set(tmp_path):
    earlier(tmp_path)
    with pytest.raises(KeyboardInterrupt):
        with files.OutputSet(tmp_path / "a.json"):
            files.write_atomic(tmp_path / "a.csv", "x\n2\n", now=True)
            raise KeyboardInterrupt
    assert (tmp_path / "a.csv").read_text() == "x\n2\n"


def test_the_lock_is_shared_only_inside_the_block_and_thread(tmp_path):
    import threading
    with files.OutputSet(tmp_path / "a.csv"):
        files.FileLock(tmp_path / "a.csv").release()        # the set's own writer
        errors = []

        def other():
            try:
                files.FileLock(tmp_path / "a.csv")
            except files.FileBusy as exc:
                errors.append(exc)
        t = threading.Thread(target=other)
        t.start()
        t.join()
        assert len(errors) == 1
    files.FileLock(tmp_path / "a.csv").release()


def test_a_text_input_that_is_not_utf8_names_the_file_and_byte(tmp_path):
    path = tmp_path / "notes.md"
    path.write_bytes("caf\xe9 au lait".encode("latin-1"))
    with pytest.raises(ValueError, match=r"notes\.md: not UTF-8 text \(byte 0xe9 at "
                                         r"position 3\)"):
        files.read_text(path)


# ------------------------------------------------------------------ the sweep study

def sweep_study():
    import importlib.util
    spec = importlib.util.spec_from_file_location("sweep_study", ROOT / "studies" / "sweep.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


ARGS = ["--stationary", "--vars", "c1", "k1", "--grid", "3", "--quiet"]


@pytest.fixture()
def finished(tmp_path, capsys):
    """A finished sweep in tmp_path/D: the study and the bytes of its outputs."""
    study = sweep_study()
    folder = tmp_path / "D"
    assert study.main([*ARGS, "--out", str(folder)]) == 0
    capsys.readouterr()
    return study, folder, {p.name: p.read_bytes() for p in folder.iterdir()}


@pytest.mark.parametrize("extra, words", [
    (["--lhs", "10000000"], "simulated samples of the sweep"),   # issue 28's case
    (["--heat", "c1", "c1"], "--heat"),
    (["--seeds", "1", "1"], "given twice"),
])
def test_a_refused_overwrite_keeps_every_earlier_output(finished, capsys, extra, words):
    study, folder, before = finished
    argv = ["--vars", "c1", "k1", "--quiet"] if "--lhs" in extra else ARGS  # simulated
    assert study.main([*argv, *extra, "--out", str(folder), "--overwrite"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0]
    assert {p.name: p.read_bytes() for p in folder.iterdir()} == before


def test_overwrite_while_another_sweep_holds_the_file_keeps_it(finished, capsys):
    study, folder, before = finished
    with held(folder / "sweep.csv"):
        assert study.main([*ARGS, "--out", str(folder), "--overwrite"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "another running sweep" in err[0]
    assert {p.name: p.read_bytes() for p in folder.iterdir()
            if not p.name.startswith(".")} == before


def test_overwrite_failing_after_the_sweep_keeps_every_earlier_output(finished, capsys,
                                                                      monkeypatch):
    """The new sweep finished, its plot fails: the earlier CSV, JSON and PNG stay
    together (the new CSV is not left beside the old JSON)."""
    study, folder, before = finished

    def broken(*args, **kw):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(study, "_plot", broken)
    assert study.main([*ARGS, "--grid", "4", "--out", str(folder), "--overwrite"]) == 2
    capsys.readouterr()
    assert {p.name: p.read_bytes() for p in folder.iterdir()} == before


def test_overwrite_replaces_the_set_when_it_has_finished(finished, capsys):
    import json
    import pandas as pd
    study, folder, before = finished
    assert study.main([*ARGS[:-2], "4", "--quiet", "--out", str(folder), "--overwrite"]) == 0
    capsys.readouterr()
    assert len(pd.read_csv(folder / "sweep.csv")) == 16
    meta = json.loads((folder / "sweep.json").read_text())
    assert meta["inputs"]["plan"] == {"kind": "grid", "size": 4}
    spec = pd.read_csv(folder / "sweep.csv")["sweep_spec"].astype(str).iloc[0]
    assert meta["inputs"]["spec"] == spec          # the JSON of the CSV beside it
    assert (folder / "sweep.png").read_bytes() != before["sweep.png"]
    assert listing(folder) == ["sweep.csv", "sweep.json", "sweep.png", "sweep_timing.json"]


def test_a_commit_that_fails_half_way_is_completed_by_the_next_holder(tmp_path, monkeypatch):
    """An error between two replacements (not a folder in the way, which is refused
    before the first): the journal stays, and the next holder of the lock finishes."""
    earlier(tmp_path)
    real = os.replace

    def replace(src, dst):
        if Path(dst).name == "a.png":
            raise OSError(5, "Input/output error", str(dst))
        real(src, dst)
    monkeypatch.setattr(os, "replace", replace)
    with pytest.raises(OSError, match="Input/output error"):
        with files.OutputSet(tmp_path / "a.csv"):
            files.write_atomic(tmp_path / "a.csv", "x\n2\n")
            files.write_atomic(tmp_path / "a.png", b"new")
    monkeypatch.setattr(os, "replace", real)
    assert (tmp_path / "a.csv").read_text() == "x\n2\n" and (tmp_path / ".a.csv.replace").exists()
    files.FileLock(tmp_path / "a.csv").release()
    assert (tmp_path / "a.png").read_bytes() == b"new"
    assert listing(tmp_path) == ["a.csv", "a.json", "a.png"]
