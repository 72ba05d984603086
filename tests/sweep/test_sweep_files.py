"""Sweep output files are never lost or corrupted silently: one sweep at a time
per file (a lock, tested with real processes), every resumed row checked
against the sweep, no temporary file left by a kill.

Oracles: the rows an uninterrupted sweep writes, the operating system's
process table and exit codes, and the edits made to the file by hand.
"""

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pandas as pd
import pytest

from design.paper import TABLE5_BOUNDS
from design.problem.scenario import Scenario
from design.sweep import SweepFileBusy, grid, sweep
from design.files import FileLock

ROOT = Path(__file__).resolve().parents[2]
BOUNDS = {k: TABLE5_BOUNDS[k] for k in ("c1", "k1")}
DESIGNS = grid(BOUNDS, 3)
SCENARIOS = [Scenario(speed=20.0), Scenario(speed=10.0)]
KW = dict(stationary=True, chunk_size=4)

# A sweep in its own process. HOLD: the first progress callback waits until
# the file named by argv[2] disappears (so the sweep holds its output file).
# BLOCK_WRITE: the first write of the CSV blocks inside fsync (a kill lands
# in the middle of a write); later writes (the pending rows written on SIGTERM)
# go through.
SCRIPT = textwrap.dedent("""
    import os, sys, time
    import design.sweep.run as sw
    from design.paper import TABLE5_BOUNDS
    from design.problem.scenario import Scenario
    from design.sweep import grid, sweep
    out, flag, mode, speed = sys.argv[1], sys.argv[2], sys.argv[3], float(sys.argv[4])
    designs = grid({k: TABLE5_BOUNDS[k] for k in ("c1", "k1")}, 3)
    first = [True]
    def progress(info):
        if mode == "HOLD" and first[0]:
            first[0] = False
            open(flag + ".ready", "w").close()
            while os.path.exists(flag):
                time.sleep(0.02)
    if mode == "BLOCK_WRITE":
        real, calls = sw.os.fsync, []
        def fsync(fd):
            if calls:  # a later write (the one on the way out): as usual
                return real(fd)
            calls.append(fd)
            open(flag + ".ready", "w").close()
            time.sleep(600)
        sw.os.fsync = fsync
    frame = sweep(designs, [Scenario(speed=speed), Scenario(speed=10.0)],
                  out=out, stationary=True, chunk_size=4, checkpoint=0, progress=progress)
    print("rows", len(frame))
""")


def start(tmp_path, out, mode, speed=20.0, name="flag"):
    flag = tmp_path / name
    if mode == "HOLD":
        flag.touch()
    proc = subprocess.Popen([sys.executable, "-c", SCRIPT, str(out), str(flag), mode,
                             str(speed)], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    return proc, flag


def wait_ready(proc, flag, timeout=120):
    t0 = time.monotonic()
    while not Path(str(flag) + ".ready").exists():
        if proc.poll() is not None:
            raise AssertionError(f"the sweep process ended early: {proc.communicate()}")
        if time.monotonic() - t0 > timeout:
            proc.kill()
            raise AssertionError("the sweep process did not get ready")
        time.sleep(0.05)


def temps(folder, name="s.csv"):
    return sorted(p.name for p in folder.glob(f".{name}.*.tmp"))


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The rows and the file of an uninterrupted sweep."""
    out = tmp_path_factory.mktemp("ref") / "s.csv"
    frame = sweep(DESIGNS, SCENARIOS, out=out, **KW)
    return frame, out.read_text()


# ------------------------------------------------------------------ the lock

def test_a_second_sweep_on_the_same_file_is_refused_while_the_first_runs(tmp_path, reference):
    out = tmp_path / "s.csv"
    first, flag = start(tmp_path, out, "HOLD")
    try:
        wait_ready(first, flag)
        second, _ = start(tmp_path, out, "RUN", speed=30.0, name="other")  # another sweep
        _, err = second.communicate(timeout=120)
        assert second.returncode != 0
        assert "SweepFileBusy" in err and str(out) in err
        assert f"process {first.pid} holds" in err
    finally:
        flag.unlink()
    stdout, err = first.communicate(timeout=120)
    assert first.returncode == 0, err
    assert out.read_text() == reference[1]  # the first sweep's rows, all of them
    assert not list(tmp_path.glob(".s.csv.lock")) and not temps(tmp_path)
    # the lock is released: the same sweep now resumes the complete file
    pd.testing.assert_frame_equal(sweep(DESIGNS, SCENARIOS, out=out, **KW), reference[0])


def test_the_lock_also_refuses_a_second_sweep_of_the_same_process(tmp_path):
    out = tmp_path / "s.csv"
    lock = FileLock(out)
    try:
        with pytest.raises(SweepFileBusy, match=rf"process {os.getpid()} holds"):
            sweep(DESIGNS, SCENARIOS, out=out, **KW)
        with pytest.raises(SweepFileBusy):  # the same file by another name
            sweep(DESIGNS, SCENARIOS, out=tmp_path / "." / "s.csv", **KW)
    finally:
        lock.release()
    assert not out.exists()
    sweep(DESIGNS, SCENARIOS, out=out, **KW)
    assert out.exists()


# ------------------------------------------------------------ resumed rows

def edit(text, line, old, new):
    lines = text.splitlines()
    assert old in lines[line - 1]
    lines[line - 1] = lines[line - 1].replace(old, new, 1)
    return "\n".join(lines) + "\n"


EDITS = {
    "truncated line": (lambda t: t[:t.rstrip().rfind("\n") + 41] + "\n",
                       r"line 19 has 10 fields where the header has \d+ "),
    "truncated spec": (lambda t: t.rstrip()[:-3] + "\n", r"line 19: sweep_spec = '\w+' is not"),
    "road class Q": (lambda t: edit(t, 4, ",D,", ",Q,"),
                     r"line 4: road_class = 'Q', but scenario 0 of this sweep has "
                     r"road_class = 'D'"),
    "dt zero": (lambda t: edit(t, 4, ",0.001,", ",0.0,"),
                r"line 4: dt = 0\.0, but scenario 0 of this sweep has dt = 0\.001"),
    "speed changed": (lambda t: edit(t, 12, ",10.0,", ",11.0,"),
                      r"line 12: speed = 11\.0, but scenario 1 of this sweep has speed = 10\.0"),
    "design moved": (lambda t: edit(t, 3, ",900.0,", ",901.0,"),
                     r"line 3: c1 = 901\.0, but design 1 of this sweep has c1 = 900\.0"),
    "text in a number": (lambda t: edit(t, 6, ",20.0,", ",abc,"),
                         r"line 6: speed = 'abc' is not a number"),
    "design index": (lambda t: edit(t, 6, "4,0,", "99,0,"),
                     r"line 6: design = 99\.0 is not one of this sweep's 9 designs"),
    "scenario index": (lambda t: edit(t, 6, "4,0,", "4,7,"),
                       r"line 6: scenario = 7\.0 is not one of this sweep's 2 scenarios"),
    "duplicated row": (lambda t: "\n".join(t.splitlines()[:5] + [t.splitlines()[4]]
                                            + t.splitlines()[6:]) + "\n",
                       r"line 6: design 3 on scenario 0 appears twice"),
}


@pytest.mark.parametrize("case", list(EDITS))
def test_a_resumed_row_that_is_not_this_sweeps_is_refused_with_its_line(tmp_path, reference,
                                                                        case):
    change, message = EDITS[case]
    out = tmp_path / "s.csv"
    out.write_text(change(reference[1]))
    before = out.read_text()
    with pytest.raises(ValueError, match=rf"cannot resume from {out}: {message}"):
        sweep(DESIGNS, SCENARIOS, out=out, **KW)
    assert out.read_text() == before  # refused, not rewritten
    assert not list(tmp_path.glob(".s.csv.lock"))  # and the lock released


# ------------------------------------------------------------ temp files

@pytest.mark.slow
def test_sigterm_during_a_write_leaves_no_temporary_file(tmp_path, reference):
    out = tmp_path / "s.csv"
    proc, flag = start(tmp_path, out, "BLOCK_WRITE")
    wait_ready(proc, flag)
    assert len(temps(tmp_path)) == 1  # the write is under way
    proc.send_signal(signal.SIGTERM)
    proc.communicate(timeout=120)
    assert proc.returncode == 128 + signal.SIGTERM
    assert temps(tmp_path) == [] and not list(tmp_path.glob(".s.csv.lock"))
    pd.testing.assert_frame_equal(sweep(DESIGNS, SCENARIOS, out=out, **KW), reference[0])
    assert out.read_text() == reference[1]


def test_a_temporary_file_orphaned_by_sigkill_is_removed_by_the_next_sweep(tmp_path,
                                                                           reference):
    out = tmp_path / "s.csv"
    proc, flag = start(tmp_path, out, "BLOCK_WRITE")
    wait_ready(proc, flag)
    proc.kill()  # SIGKILL: no handler runs
    proc.communicate(timeout=120)
    orphan = temps(tmp_path)
    assert len(orphan) == 1 and f".{proc.pid}." in orphan[0]
    live = tmp_path / f".s.csv.{os.getppid()}.abcdefgh.tmp"  # a live writer's: kept
    live.write_text("x")
    other = tmp_path / f".s.csv.bak.{proc.pid}.abcdefgh.tmp"  # another CSV's: kept
    other.write_text("x")
    pd.testing.assert_frame_equal(sweep(DESIGNS, SCENARIOS, out=out, **KW), reference[0])
    assert sorted(p.name for p in tmp_path.glob(".*.tmp")) == sorted([live.name, other.name])
    assert out.read_text() == reference[1]


def test_a_folder_as_output_file_is_refused(tmp_path):
    with pytest.raises(ValueError, match=r"is a folder: give a CSV file name"):
        sweep(DESIGNS, SCENARIOS, out=tmp_path, **KW)


def test_resumed_rows_with_other_result_columns_are_not_mixed_in(tmp_path, reference):
    """A file of this sweep's first scenario with one result column removed by
    hand: the fresh rows would have more fields than its header."""
    out = tmp_path / "s.csv"
    lines = reference[1].splitlines()
    drop = lines[0].split(",").index("xs_rms")
    kept = [",".join(v for j, v in enumerate(line.split(",")) if j != drop)
            for line in lines[:10]]  # header and scenario 0
    out.write_text("\n".join(kept) + "\n")
    with pytest.raises(ValueError, match=r"its columns differ from this version's"):
        sweep(DESIGNS, SCENARIOS, out=out, **KW)
    assert out.read_text() == "\n".join(kept) + "\n"


def test_a_lock_file_that_cannot_be_written_is_not_left_behind(tmp_path, monkeypatch):
    """A full disk while the lock file gets its process id: the sweep is refused with
    the reason, and no lock file is left to block the next sweep."""
    import errno
    import os as os_module
    from design.files import FileLock
    real = os_module.write

    def full(fd, data):
        raise OSError(errno.ENOSPC, os_module.strerror(errno.ENOSPC))

    monkeypatch.setattr(os_module, "write", full)
    with pytest.raises(ValueError, match="No space left on device"):
        FileLock(tmp_path / "sweep.csv")
    monkeypatch.setattr(os_module, "write", real)
    assert not (tmp_path / ".sweep.csv.lock").exists()
    FileLock(tmp_path / "sweep.csv").release()   # the next sweep takes it


def test_a_resumed_file_that_is_not_utf8_is_named(tmp_path):
    out = tmp_path / "s.csv"
    out.write_bytes("design,scenario,c1\n0,0,caf\xe9\n".encode("latin-1"))
    with pytest.raises(ValueError, match=r"s\.csv: not UTF-8 text \(byte 0xe9 at position"):
        sweep(DESIGNS, SCENARIOS, out=out, **KW)
    from design.sweep import read_optima, read_sweep_csv
    for read in (read_sweep_csv, lambda p: read_optima(p, ["c1"])):
        with pytest.raises(ValueError, match=r"s\.csv: not UTF-8 text"):
            read(out)


# ------------------------------------------------------------------ Dask

def _free_port():
    import socket
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_a_local_dask_cluster_leaves_nothing_in_the_temporary_folder(tmp_path, monkeypatch,
                                                                     reference):
    """Dask puts its scratch space (dask-scratch-space, its lock files) in the system's
    temporary folder and leaves it there; the sweep's cluster keeps it in a folder of
    its own, removed with the cluster."""
    pytest.importorskip("distributed")
    import tempfile
    from design.sweep import dask_client
    temp = tmp_path / "temp"
    temp.mkdir()
    monkeypatch.setenv("TMPDIR", str(temp))          # this process and the workers
    monkeypatch.setattr(tempfile, "tempdir", None)
    with dask_client(workers=1) as client:
        got = sweep(DESIGNS, SCENARIOS, client=client, **KW)
    pd.testing.assert_frame_equal(got, reference[0], check_exact=True)
    assert sorted(p.name for p in temp.iterdir()) == []


@pytest.mark.slow
def test_the_clients_notices_of_a_lost_scheduler_are_dropped():
    """The client's "Failed to reconnect" notice (it gives up after 30 s, which a sweep
    under load may wait for) is not a second line beside the sweep's own error; its
    other records pass."""
    pytest.importorskip("distributed")
    import logging
    from design.sweep import dask_client
    seen = []

    class Seen(logging.Handler):
        def emit(self, record):
            seen.append(record.getMessage())
    log, handler = logging.getLogger("distributed.client"), Seen(logging.ERROR)
    log.addHandler(handler)
    try:
        with dask_client(workers=1):
            log.error("Failed to reconnect to scheduler after 30.00 seconds, closing client")
            log.error("another error")
    finally:
        log.removeHandler(handler)
    assert seen == ["another error"]


def test_a_lost_dask_scheduler_is_one_line_and_the_file_resumes(tmp_path, reference, capfd):
    """The scheduler killed after the first chunk: a one-line RuntimeError (today a
    70-line FutureCancelledError) and the finished chunks on disk; the same sweep
    run again, locally, resumes them to the uninterrupted file."""
    pytest.importorskip("distributed")
    port = _free_port()
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    scheduler = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler",
                                  "--host", "127.0.0.1", "--port", str(port),
                                  "--no-dashboard"], env=env, stdout=subprocess.DEVNULL,
                                 stderr=subprocess.DEVNULL)
    worker = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker",
                               f"tcp://127.0.0.1:{port}", "--nworkers", "1", "--nthreads",
                               "1", "--no-dashboard", "--local-directory",
                               str(tmp_path / "worker")], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    out = tmp_path / "s.csv"
    try:
        from design.sweep import check_scheduler
        t0 = time.monotonic()
        while True:
            try:
                check_scheduler(f"tcp://127.0.0.1:{port}")
                break
            except (ConnectionError, ValueError):
                assert time.monotonic() - t0 < 120, "the scheduler did not start"
                time.sleep(0.5)

        def kill_scheduler(info):
            if scheduler.poll() is None:
                scheduler.kill()
                scheduler.wait()
        with pytest.raises(RuntimeError, match=r"^the Dask scheduler was lost after \d+ of "
                                               r"\d+ chunks .*running the same sweep again "
                                               r"resumes"):
            sweep(DESIGNS, SCENARIOS, out=out, client=f"tcp://127.0.0.1:{port}",
                  progress=kill_scheduler, **KW)
    finally:
        for proc in (scheduler, worker):
            if proc.poll() is None:
                proc.kill()
            proc.wait()
    err = capfd.readouterr().err
    assert "Traceback" not in err and "Failed to reconnect" not in err  # the client's log
    # of the loss, dropped
    assert len(pd.read_csv(out)) >= 4                  # the first chunk, at least
    pd.testing.assert_frame_equal(sweep(DESIGNS, SCENARIOS, out=out, **KW), reference[0])
    assert out.read_text() == reference[1]
