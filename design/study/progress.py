"""Progress lines of a study on stderr, silenced by ``--quiet``.

:func:`progress` (the study's own lines), :func:`es_progress` (one line per
ES generation) and :func:`library_progress` (the library's INFO records, a
slow compilation or IPOPT's iterations, shown while a study runs).
"""

import contextlib
import logging
import sys
import time

from design.interrupts import check

__all__ = ["progress", "es_progress", "library_progress"]


def progress(quiet):
    """A ``log(text)`` printing progress lines on stderr, or nothing if ``quiet``; first
    it raises a signal that arrived and was lost (:func:`design.interrupts.check`).

    The library's own progress (:func:`library_progress`) goes the same way
    while a study runs (:func:`run_main`).

    Parameters
    ----------
    quiet : bool
        ``--quiet``: print nothing.
    """
    def log(text):
        check()   # a signal that arrived since, its exception lost in C code: stop here
        if not quiet:
            print(text, file=sys.stderr, flush=True)
    return log


def es_progress(log, label, generations):
    """An ES ``callback`` logging one line per generation, prefixed by ``label``."""
    t0 = time.perf_counter()

    def progress(h):
        log(f"  {label} gen {h['generation']:3d}/{generations}  nfev {h['nfev']:5d}  "
            f"best {h['best']:.6f}  best so far {h['best_so_far']:.6f}  "
            f"mean {h['mean']:.6f}  step {h['sigma_mean']:.3g}  "
            f"{time.perf_counter() - t0:6.1f} s")
    return progress


class _ProgressHandler(logging.StreamHandler):
    """The handler of :func:`library_progress` (recognised, so never attached twice)."""


@contextlib.contextmanager
def library_progress(quiet, name="design"):
    """While in the block, unless ``quiet``, the INFO records of the library's
    loggers (``name`` and below) are lines on stderr, and only there.

    The library logs without a handler of its own (a slow compilation in
    :mod:`design.evaluate.jit`, IPOPT's iterations in
    :mod:`design.optimize.nlp`, each at most every few seconds), so a notebook
    or a program decides where they go; a study shows them as its own
    progress lines. Level, handlers and propagation are restored on exit; in
    a block that shows them already (a study run by another) nothing changes.

    Parameters
    ----------
    quiet : bool
        ``--quiet``: leave the loggers as they are.
    name : str
        The logger to show.
    """
    logger = logging.getLogger(name)
    if quiet or any(isinstance(h, _ProgressHandler) for h in logger.handlers):
        yield
        return
    handler = _ProgressHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(message)s"))
    old = logger.level, logger.propagate
    logger.addHandler(handler)
    logger.setLevel(logging.INFO)
    logger.propagate = False   # not twice where the program has a root handler
    try:
        yield
    finally:
        logger.removeHandler(handler)
        logger.setLevel(old[0])
        logger.propagate = old[1]
