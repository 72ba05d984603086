"""Interrupts end a run, whatever is running: SIGINT, SIGTERM and SIGHUP as exceptions.

A signal reaches Python code as its handler's exception (``KeyboardInterrupt``
for SIGINT, :class:`Terminated` where :func:`as_exceptions` is in force), but
C code that checks for signals may *swallow* it: CasADi's IPOPT interface
runs the handler, catches the exception and returns an early stop
(``return_status`` ``NonIpopt_Exception_Thrown``, "KeyboardInterruptException"
in its log), and a caller reading that status carries on. Three rules close
that gap, each in one place:

* :func:`interruptible` wraps a solver (a ``casadi.Function`` from
  ``nlpsol``): a signal that arrives during a call is raised again, as its
  handler's exception, when the call returns (or when it raises another
  error, e.g. CasADi's ``RuntimeError`` around an exception in a Python
  callback). Every solver the library builds goes through it, and
  :func:`reraising` marks the functions that run one or that would take the
  error of an interrupted one for a failure (an evaluation, whose CVODES
  integrator turns SIGINT into ``CV_RHSFUNC_FAIL``; the construction of an
  NLP, whose Python callbacks turn it into a ``RuntimeError``).
* :func:`deferred`: a block that must not be cut in two (replacing a set of
  output files, :mod:`design.files`) receives its signals when it ends.
* :func:`as_exceptions`: in the main thread, SIGTERM and SIGHUP (where they
  would kill the process) raise :class:`Terminated`, so ``finally`` blocks
  and the atomic writers clean up (the studies' top level, a sweep). The
  signal is also recorded: Python code that C code calls back may lose its
  exception for good (CasADi's argument conversion tries the next overload
  when one raises), and :func:`check` raises it again (a study's progress
  lines and its end, before its outputs replace the earlier ones).

Only the main thread receives Python signal handlers; elsewhere these are
no-ops, and a handler set to ``SIG_IGN`` (or by C code) is left alone.
"""

import contextlib
import functools
import signal
import threading

__all__ = ["Terminated", "as_exceptions", "check", "interruptible", "reraised", "reraising",
           "deferred", "SIGNALS"]

SIGNALS = tuple(getattr(signal, n) for n in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, n))
"""The signals that end a run."""


class Terminated(SystemExit):
    """SIGTERM or SIGHUP arrived: exit with ``128 + signal number``."""

    def __init__(self, signum):
        super().__init__(128 + signum)
        self.signum = signum


def _main_thread():
    return threading.current_thread() is threading.main_thread()


_PENDING = []
"""The signals that arrived under :func:`as_exceptions` (the first is acted on)."""


def _exception(signum):
    return KeyboardInterrupt() if signum == signal.SIGINT else Terminated(signum)


def _raise_recorded(signum, frame):
    """The handler of :func:`as_exceptions`: record the signal, raise its exception."""
    _PENDING.append(signum)
    raise _exception(signum)


@contextlib.contextmanager
def as_exceptions():
    """In the main thread, SIGTERM and SIGHUP (where they would kill the
    process) raise :class:`Terminated` while the block runs, SIGINT its
    ``KeyboardInterrupt`` as before; each is recorded for :func:`check`. The old
    handlers are restored and the record cleared on exit."""
    old = {}
    if _main_thread():
        for sig in SIGNALS:
            current = signal.getsignal(sig)
            if current == (signal.default_int_handler if sig == signal.SIGINT else
                           signal.SIG_DFL):
                old[sig] = signal.signal(sig, _raise_recorded)
    try:
        yield
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)
        if old:
            _PENDING.clear()


def check():
    """Raise the exception of the first signal that arrived under :func:`as_exceptions`
    (:class:`Terminated`, or ``KeyboardInterrupt`` for SIGINT), in case the code it
    arrived in lost it; nothing if none arrived. Called where a run may stop: a study's
    progress lines, each ES generation, and the end of a study."""
    if _PENDING and _main_thread():
        raise _exception(_PENDING[0])


def _deliver(signum, handler):
    """Act on ``signum`` as ``handler`` would have: call it, or (``SIG_DFL``) let
    the signal take its default action now."""
    if callable(handler):
        handler(signum, None)
    elif handler == signal.SIG_DFL:
        signal.signal(signum, signal.SIG_DFL)
        signal.raise_signal(signum)


class _Stop(KeyboardInterrupt):
    """What the code in a :func:`reraised` block sees when a signal arrives: a
    KeyboardInterrupt, on which CasADi stops a solver. (The handler's own
    exception may be a ``SystemExit``, :class:`Terminated`, which ends the whole
    process without a word, ``finally`` blocks skipped, when it is raised in a
    Python callback that C code runs.) The signal's own exception follows when
    the block ends."""


@contextlib.contextmanager
def _recording(stop):
    """Record the signals of :data:`SIGNALS` that arrive in the block; act on the
    first as its handler would when the block ends (``stop``: also raise
    :class:`_Stop` at once, so C code that checks for signals stops)."""
    if not _main_thread():
        yield
        return
    seen, old = [], {}

    def handler(signum, frame):
        if not stop:
            seen.append(signum)
            return
        try:
            _deliver(signum, old[signum])   # what its handler does: raise, or return
        except BaseException:  # noqa: B902 - whatever it raises, raised at the end
            seen.append(signum)
            raise _Stop(signum) from None

    for sig in SIGNALS:
        current = signal.getsignal(sig)
        if callable(current) or (not stop and current == signal.SIG_DFL):
            old[sig] = signal.signal(sig, handler)
    try:
        yield
    except BaseException as exc:
        _restore(old)
        # swallowed, wrapped, ours, or answered by C code with a KeyboardInterrupt of its own
        # (CasADi's IPOPT interface may, whichever signal it was): the first signal's own
        if seen and isinstance(exc, (Exception, KeyboardInterrupt)):
            _deliver(seen[0], old[seen[0]])
        raise
    _restore(old)
    if seen:
        _deliver(seen[0], old[seen[0]])


def _restore(old):
    for sig, handler in old.items():
        signal.signal(sig, handler)


def reraised():
    """A block whose signals are never swallowed: each is its handler's exception at
    once (C code that checks for signals stops), and again when the block ends
    if the code in it caught it.

    Use it around anything that runs a solver; :func:`interruptible` wraps one.
    """
    return _recording(stop=True)


def deferred():
    """A block that an interrupt cannot cut in two: a signal that arrives in it is
    acted on when it ends (its handler's exception, or the default action)."""
    return _recording(stop=False)


def reraising(function):
    """``function`` with every call under :func:`reraised` (a decorator)."""
    @functools.wraps(function)
    def call(*args, **kwargs):
        with reraised():
            return function(*args, **kwargs)
    return call


class interruptible:
    """A solver (any callable, e.g. the ``casadi.Function`` of ``casadi.nlpsol``)
    whose calls run under :func:`reraised`: SIGINT, SIGTERM or SIGHUP during a
    solve raise their exception when the solver returns, instead of the solve
    ending early as if it had stopped by itself.

    Every other attribute (``stats()``, ``name()``, ...) is the solver's.

    Parameters
    ----------
    solver : callable
    """

    def __init__(self, solver):
        self.solver = solver.solver if isinstance(solver, interruptible) else solver

    def __call__(self, *args, **kwargs):
        with reraised():
            return self.solver(*args, **kwargs)

    def __getattr__(self, name):
        return getattr(self.solver, name)
