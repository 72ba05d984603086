"""The top level of a study: its ``main``, exit codes and signals.

:func:`entry` makes a study's ``main(argv=None) -> exit code`` from its
parser and its body; :func:`run_main` runs it: library ``ValueError`` /
``TypeError`` and an ``OSError`` of the file system become a one-line error
with exit code 2, a :class:`~design.study.errors.StudyError` (no finite or
no feasible result), an infeasible problem or a failed solver
(``RuntimeError``) a one-line error with exit code 1, SIGINT / SIGTERM /
SIGHUP one line and 130 / 143 / 129 (:class:`Terminated`: every ``finally``
runs); never a traceback.
"""

import sys
import warnings

from design.interrupts import Terminated, as_exceptions as _signals_as_exceptions, check
from design.study.errors import STUDY_FAILED, USAGE_ERROR, StudyError, one_line
from design.study.folders import study_outputs
from design.study.progress import library_progress

__all__ = ["entry", "run_main", "Terminated"]


def entry(build_parser, run):
    """The ``main(argv=None) -> exit code`` of a study: ``run(args, argv)`` under :func:`run_main`."""
    def main(argv=None):
        """Run the command line ``argv`` (default ``sys.argv[1:]``); return the exit code."""
        argv = sys.argv[1:] if argv is None else list(argv)
        return run_main(build_parser(), lambda args: run(args, argv), argv)
    return main


def run_main(parser, body, argv=None):
    """Parse ``argv`` with ``parser`` and call ``body(args) -> int``.

    Returns the exit code instead of raising ``SystemExit``: 0 (or what
    ``body`` returns); 2 for a bad command line, a ``ValueError`` /
    ``TypeError`` raised by the library, an ``OSError`` (a file that cannot be
    written) or a ``MemoryError``; 1 for a :class:`StudyError`, a
    :class:`design.problem.failures.Infeasible` or a ``RuntimeError`` (a solver
    failed); 130 for Ctrl-C (SIGINT), 143 for SIGTERM and 129 for SIGHUP
    (turned into :class:`Terminated` while ``body`` runs); each printed as
    one line on stderr. ``--help`` returns 0. While ``body`` runs the
    library's progress records are shown on stderr unless ``args.quiet``
    (:func:`library_progress`).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        Usually a :class:`Parser` (one-line usage errors).
    body : callable
        ``body(args) -> int or None``, the study on the parsed arguments
        (None counts as 0).
    argv : list of str, optional
        The command line without the program name; None parses
        ``sys.argv[1:]``.

    Returns
    -------
    int
        The exit code.
    """
    with warnings.catch_warnings():  # a notice of casadi's numpy interop, not ours
        warnings.filterwarnings("ignore", message=r"\s*casadi: a numpy function was "
                                "called on a casadi value", category=FutureWarning)
        return _run_main(parser, body, argv)


def _interruption(exc):
    """The KeyboardInterrupt or :class:`Terminated` that ``exc`` is or wraps
    (CasADi's C code turns an exception raised in a Python callback into a
    SystemError whose cause it is), else None."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, (KeyboardInterrupt, Terminated)):
            return exc
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return None


def _stopped(prog, exc):
    """The one line and exit code of an interrupted run (130 SIGINT, 128 + N a signal)."""
    import signal
    if isinstance(exc, Terminated):
        name, code = signal.Signals(exc.signum).name, exc.code
    else:
        name, code = "SIGINT", 128 + signal.SIGINT
    print(f"{prog}: stopped by {name}: every file written so far is complete (outputs are "
          "replaced whole), the rest was not written", file=sys.stderr, flush=True)
    return code


def _run_main(parser, body, argv):
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: --help (0) or a usage error (2)
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    try:
        with _signals_as_exceptions(), library_progress(getattr(args, "quiet", False)), \
                study_outputs(parser.prog):  # outputs locked, replaced as one at the end
            code = int(body(args) or 0)
            check()   # a signal whose exception C code lost: no outputs replaced, its code
            return code
    except BaseException as exc:  # noqa: B902 - every way out is one line and a code
        stopped = _interruption(exc)
        if stopped is not None:
            return _stopped(parser.prog, stopped)
        if isinstance(exc, (SystemExit, GeneratorExit)) or not isinstance(exc, Exception):
            raise
        return _failed(parser.prog, exc)


def _failed(prog, exc):
    """The one line on stderr and the exit code of an exception out of a study."""
    from design.problem.failures import Infeasible
    try:
        raise exc
    except (StudyError, Infeasible) as exc:
        print(f"{prog}: error: {one_line(exc)}", file=sys.stderr)
        return STUDY_FAILED
    except (ValueError, TypeError) as exc:
        print(f"{prog}: error: {one_line(exc)}", file=sys.stderr)
        return USAGE_ERROR
    except OSError as exc:
        where = f" {exc.filename}" if exc.filename else ""
        print(f"{prog}: error: cannot write{where}: {exc.strerror or one_line(exc)}",
              file=sys.stderr)
        return USAGE_ERROR
    except MemoryError:
        print(f"{prog}: error: out of memory: reduce the problem size (horizon, "
              "designs)", file=sys.stderr)
        return USAGE_ERROR
    except RuntimeError as exc:  # a solver that failed (IPOPT, CasADi): the study failed
        print(f"{prog}: error: {one_line(exc)}", file=sys.stderr)
        return STUDY_FAILED
