"""A signal during a solver ends the run: IPOPT does not swallow it.

CasADi's IPOPT interface catches the exception of a SIGINT / SIGTERM handler
and returns an early stop (``NonIpopt_Exception_Thrown``); the library raises
the interrupt again when the solver returns (:mod:`design.interrupts`).
Oracles: real signals sent by the operating system to a real process, its exit
code, its output and the files it leaves; the source of every solver call.
"""

import ast
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from design.interrupts import Terminated, as_exceptions, deferred, interruptible, reraised

ROOT = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


def reset_sigint():
    signal.signal(signal.SIGINT, signal.SIG_DFL)   # a shell may start us with it ignored


def finish(proc, timeout=120):
    """``(stdout, stderr)`` to the end, the process ended (read through the same
    buffered streams the marker was read from, so no line is lost); killed if it
    has not ended within ``timeout`` s."""
    import threading
    watchdog = threading.Timer(timeout, proc.kill)
    watchdog.start()
    try:
        err, out = proc.stderr.read(), proc.stdout.read()
        proc.wait()
    finally:
        watchdog.cancel()
    return out, err


# An IPOPT solve that runs for minutes (the shooting NLP to an unreachable tolerance);
# the iteration log marks that IPOPT is iterating, so the signal lands in the solve.
SOLVE = textwrap.dedent("""
    import logging, signal, sys
    import design.optimize.nlp as nlp
    from design.optimize.nlp import solve
    from design.paper import RANDOM, twin_problem
    logging.basicConfig(level=logging.INFO, stream=sys.stdout, format="%(message)s")
    nlp.PROGRESS_EVERY = 0.0
    def stop(signum, frame):  # SIGTERM as a program (or a study) has it: SystemExit
        raise SystemExit(128 + signum)
    signal.signal(signal.SIGTERM, stop)
    problem = twin_problem(RANDOM.replace(seeds=(1,), horizon=2.0, dt=2e-3), N=10)
    try:
        result = solve(problem, hessian="limited-memory", max_iter=10**6, tol=1e-300)
        print("RETURNED", result.message, flush=True)
    finally:
        print("FINALLY", flush=True)   # the way out was clean
""")


@pytest.mark.parametrize("sig, codes", [(signal.SIGINT, (130, -signal.SIGINT)),
                                        (signal.SIGTERM, (143,))])
def test_a_signal_during_an_ipopt_solve_ends_the_process(sig, codes):
    proc = subprocess.Popen([sys.executable, "-c", SOLVE], cwd=ROOT, env=ENV, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            preexec_fn=reset_sigint)
    try:
        for line in proc.stdout:          # IPOPT is iterating
            if "IPOPT (shooting NLP): iteration" in line:
                break
        else:
            proc.kill()
            raise AssertionError("no IPOPT iteration")
        proc.send_signal(sig)
    finally:
        out, err = finish(proc)
    assert "RETURNED" not in out          # the solve did not end as if it had converged
    assert out.splitlines()[-1] == "FINALLY", out[-300:]
    assert proc.returncode in codes, err[-500:]


def test_a_signal_during_an_ipopt_run_of_a_study_is_143_and_writes_no_results(tmp_path):
    """optimize_random.py with IPOPT only, on a travel limit it cannot meet (so it
    iterates for minutes), SIGTERM while IPOPT iterates: exit 143, one line, no
    results table."""
    proc = subprocess.Popen([sys.executable, str(ROOT / "studies" / "optimize_random.py"),
                             "--methods", "ipopt", "--horizon", "4", "--constraint",
                             "sws_rms<=0.001", "--out", str(tmp_path)], cwd=ROOT, env=ENV,
                            text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            preexec_fn=reset_sigint)
    try:
        for line in proc.stderr:
            if "IPOPT (" in line and "iteration" in line:
                break
        else:
            proc.kill()
            raise AssertionError("no IPOPT iteration")
        proc.send_signal(signal.SIGTERM)
    finally:
        out, err = finish(proc)
    assert proc.returncode == 143, err[-500:]
    assert err.strip().splitlines()[-1].startswith("optimize_random.py: stopped by SIGTERM")
    written = sorted(p.name for p in tmp_path.iterdir())
    assert not [n for n in written if n.endswith((".csv", ".md", ".png"))], written


def test_every_solver_the_library_builds_is_interruptible():
    """Every ``casadi.nlpsol`` / ``qpsol`` call of the library is the argument of
    :func:`design.interrupts.interruptible`."""
    bad = []
    for path in sorted((ROOT / "design").rglob("*.py")) + sorted((ROOT / "models").rglob("*.py")):
        tree = ast.parse(path.read_text())
        wrapped = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "interruptible":
                wrapped.update(id(a) for a in node.args)
        for node in ast.walk(tree):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) \
                    and node.func.attr in ("nlpsol", "qpsol") and id(node) not in wrapped:
                bad.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert bad == []


# ------------------------------------------------------------- the mechanism

@pytest.fixture(autouse=True)
def sigint():
    """Ctrl-C as Python has it (a shell may start the tests with SIGINT ignored)."""
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, old)


class Swallowing:
    """A solver whose C code catches the handler's exception and returns (as
    CasADi's IPOPT interface does): the signal arrives during the call."""

    def __init__(self, signum):
        self.signum, self.returned = signum, False

    def __call__(self):
        try:
            os.kill(os.getpid(), self.signum)
            for _ in range(1000):      # the handler runs here
                time.sleep(0.001)
        except BaseException:          # noqa: B902 - swallowed, as C code does
            pass
        self.returned = True
        return "early stop"

    def stats(self):
        return {"return_status": "NonIpopt_Exception_Thrown"}


def test_interruptible_raises_what_the_solver_swallowed():
    solver = interruptible(Swallowing(signal.SIGINT))
    with pytest.raises(KeyboardInterrupt):
        solver()
    assert solver.solver.returned and solver.stats()["return_status"]   # attributes pass


def test_interruptible_raises_the_studies_termination():
    before = signal.getsignal(signal.SIGTERM)
    with as_exceptions(), pytest.raises(Terminated) as info:
        interruptible(Swallowing(signal.SIGTERM))()
    assert info.value.code == 143
    assert signal.getsignal(signal.SIGTERM) == before


def test_an_interrupt_wrapped_into_another_error_is_the_interrupt():
    """CasADi turns an exception raised in a Python callback into a RuntimeError."""
    def solver():
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(1)
        except KeyboardInterrupt as exc:
            raise RuntimeError("Error in Function::operator()") from exc
    with pytest.raises(KeyboardInterrupt):
        with reraised():
            solver()


def test_a_termination_turned_into_a_keyboard_interrupt_is_the_termination():
    """CasADi's IPOPT interface may answer the handler's exception with a KeyboardInterrupt
    of its own (the signal polled inside the solve): a SIGTERM must still end the run as
    a SIGTERM (143), not as a SIGINT (130)."""
    def solver():
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(1)
        except KeyboardInterrupt:
            raise KeyboardInterrupt("KeyboardInterruptException") from None
    before, raised = signal.getsignal(signal.SIGTERM), None
    with as_exceptions():
        try:
            with reraised():
                solver()
        except BaseException as exc:  # noqa: B902 - a KeyboardInterrupt would stop pytest
            raised = exc
    assert isinstance(raised, Terminated) and raised.code == 143, repr(raised)
    assert signal.getsignal(signal.SIGTERM) == before


def test_deferred_holds_a_signal_to_the_end_of_the_block():
    done = []
    with pytest.raises(KeyboardInterrupt):
        with deferred():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)
            done.append("the block ran to its end")
    assert done


def test_no_signal_no_change():
    assert interruptible(lambda x: 2 * x)(21) == 42
    with as_exceptions():
        assert interruptible(lambda: "solved")() == "solved"
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


CVODES = textwrap.dedent("""
    from design.evaluate import MultipleShooting
    from models import twin
    from models.road import RandomRoad
    model = twin()
    road = RandomRoad("D", 20.0).sample(dt=1e-3, horizon=120.0, rng=1)
    ev = MultipleShooting(model, n=road.samples, dt=road.dt, integrator="cvodes")
    ev.block                   # built: what follows is CVODES integrating
    print("READY", flush=True)
    ev.run(road.values, model.p())
    print("RETURNED", flush=True)
""")


def test_a_signal_during_an_adaptive_integration_is_an_interrupt_not_a_failure():
    """CVODES turns SIGINT into CV_RHSFUNC_FAIL, a RuntimeError that a problem
    would count as a failed design (and a study as exit 1)."""
    proc = subprocess.Popen([sys.executable, "-c", CVODES], cwd=ROOT, env=ENV, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            preexec_fn=reset_sigint)
    try:
        if proc.stdout.readline().strip() != "READY":
            proc.kill()
            raise AssertionError("the evaluation did not start")
        time.sleep(1.0)
        proc.send_signal(signal.SIGINT)
    finally:
        out, err = finish(proc)
    assert "RETURNED" not in out
    assert proc.returncode in (130, -signal.SIGINT), err[-500:]
    assert err.strip().splitlines()[-1] == "KeyboardInterrupt"


CALLBACK = textwrap.dedent("""
    import os, signal, time
    import casadi as ca
    from design.interrupts import as_exceptions, interruptible

    class Log(ca.Callback):           # an iteration callback, as IterationLog is
        def __init__(self, nx):
            ca.Callback.__init__(self)
            self.nx = nx
            self.construct("log", {})
        def get_n_in(self): return ca.nlpsol_n_out()
        def get_n_out(self): return 1
        def get_name_in(self, i): return ca.nlpsol_out(i)
        def get_name_out(self, i): return "ret"
        def get_sparsity_in(self, i):
            n = ca.nlpsol_out(i)
            return (ca.Sparsity.dense(self.nx) if n in ("x", "lam_x") else
                    ca.Sparsity.scalar() if n == "f" else ca.Sparsity(0, 0))
        def eval(self, arg):
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(0.2)           # its handler runs here, in the callback
            return [0]

    x = ca.MX.sym("x", 2)
    f = (1 - x[0]) ** 2 + 100 * (x[1] - x[0] ** 2) ** 2
    log = Log(2)
    solver = interruptible(ca.nlpsol("s", "ipopt", {"x": x, "f": f},
        {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
         "iteration_callback": log}))
    try:
        with as_exceptions():
            solver(x0=[-1.2, 1.0])
        print("RETURNED", flush=True)
    finally:
        print("FINALLY", flush=True)
""")


def test_a_termination_in_a_python_callback_of_the_solver_is_clean():
    """SIGTERM whose handler runs inside a CasADi Python callback: the studies'
    SystemExit raised there ended the process at once (exit 143, no message,
    every finally block skipped); now the solver stops and the exit is clean."""
    proc = subprocess.run([sys.executable, "-c", CALLBACK], cwd=ROOT, env=ENV, text=True,
                          capture_output=True, timeout=120)
    assert proc.returncode == 143, proc.stderr[-500:]
    assert proc.stdout.split() == ["FINALLY"], proc.stdout
