"""Builds and signals: an interrupt during a compilation stops it at once and kills
the compiler's whole process group (the driver and ``cc1``, which outlives a
driver that is only terminated), also an interrupt that arrives just before or
while the compiler starts; the build folder of a process killed outright is
removed by the next build.

Each interrupt is sent at a moment the test synchronises on (the compiler's
process group seen running, or a signal raised inside the start itself), never
after a sleep; the only time limit is a guard against a hang, far shorter than
the compilation of the slow source."""

import os
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import pytest

from design.evaluate import jit

ROOT = Path(__file__).resolve().parents[2]
needs_cc = pytest.mark.skipif(jit.compiler() is None, reason="no C compiler")
needs_proc = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="no /proc")
HANG = 120.0
"""Seconds after which a child still running counts as hung (the slow source
takes the compiler minutes)."""


def dead_pid():
    """The process id of a process that has ended."""
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def group(pgid):
    """The process ids of process group ``pgid`` (from ``/proc``)."""
    pids = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            fields = stat.rsplit(")", 1)[1].split()  # after "pid (comm)": state ppid pgrp
            if fields[0] != "Z" and int(fields[2]) == pgid:
                pids.append(int(entry.name))
    return pids


@needs_cc
def test_a_dead_process_build_folder_is_removed_by_the_next_build(tmp_path, monkeypatch):
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    stale = tmp_path / f"casadi_jit_{dead_pid()}_abc"
    stale.mkdir()
    (stale / "f.c").write_text("int x;\n")
    mine = tmp_path / f"suspension_kernel_{os.getpid()}_keep"
    mine.mkdir()
    other = tmp_path / "unrelated_folder"
    other.mkdir()
    jit.compile_library(f"double stale_probe(void) {{ return {time.time_ns()}.0; }}\n")
    assert not stale.exists() and mine.exists() and other.exists()
    assert jit.process_alive(os.getpid()) and not jit.process_alive(dead_pid())


# The child: a slow compilation; it prints the compiler's process id as it starts it.
# WHEN: "running" (the test interrupts it once the compiler runs), "before" / "after"
# (the child interrupts itself just before / after starting the compiler, inside the
# start: the moment an interrupt used to be lost at).
SLOW = textwrap.dedent("""
    import os, signal, sys
    # Ctrl-C as in a terminal, also where the suite runs with SIGINT ignored (a
    # background job of a non-interactive shell, which Python then leaves ignored)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    from design.evaluate import jit
    when = sys.argv[1]
    body = "\\n".join(f"  x = x * 1.0000001 + {i}.5 / (x + {i % 7 + 1});" for i in range(60000))
    src = "double slow(double x) {\\n" + body + "\\n  return x;\\n}\\n"
    spawn = jit._spawn
    def spawning(*args):
        if when == "before":
            os.kill(os.getpid(), signal.SIGINT)
        pid = spawn(*args)
        print("compiler", pid, flush=True)
        if when == "after":
            os.kill(os.getpid(), signal.SIGINT)
        return pid
    jit._spawn = spawning
    print("start", flush=True)
    jit.compile_library(src)
    print("finished", flush=True)
""")


@needs_cc
@needs_proc
@pytest.mark.parametrize("when", ["running", "before", "after"])
def test_an_interrupt_stops_a_compilation_at_once(tmp_path, when):
    env = {**os.environ, "PYTHONPATH": str(ROOT), "TMPDIR": str(tmp_path),
           "SUSPENSION_JIT_CACHE": "0"}
    proc = subprocess.Popen([sys.executable, "-c", SLOW, when], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)
    try:
        assert proc.stdout.readline().strip() == "start"
        word, pid = proc.stdout.readline().split()
        assert word == "compiler"
        pgid = int(pid)
        if when == "running":  # the driver and the compiler proper, both running
            deadline = time.monotonic() + HANG
            while len(group(pgid)) < 2 and time.monotonic() < deadline:
                time.sleep(0.01)
            assert len(group(pgid)) >= 2, "the compiler did not start"
            proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=HANG)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert "finished" not in out and "KeyboardInterrupt" in err, err
    deadline = time.monotonic() + 30.0  # SIGKILL sent: the group goes within moments
    while group(pgid) and time.monotonic() < deadline:
        time.sleep(0.01)
    assert group(pgid) == [], "the compiler runs on after the interrupt"
    assert not any(tmp_path.iterdir())    # the folder went with the interrupt
