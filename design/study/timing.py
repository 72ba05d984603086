"""Wall times of calls and the machine they ran on (the benchmarks' measurements).

* :func:`timed`: one call, its result and wall time;
* :func:`median_time`: the median wall time of repeated calls after a warm-up;
* :func:`machine`: the software versions and the hardware of a benchmark
  run, for its inputs record (a speed means little without them);
* :func:`split_times`: a table's wall-time columns moved into the run's timing
  record, so that its data file is the same on every rerun.
"""

import os
import platform
import statistics
import time
from pathlib import Path

__all__ = ["timed", "median_time", "cpu_model", "machine", "software", "split_times"]


def timed(fn):
    """Call ``fn()`` once.

    Parameters
    ----------
    fn : callable
        Called without arguments.

    Returns
    -------
    result : object
        What ``fn()`` returned.
    seconds : float
        Its wall time (``time.perf_counter``).
    """
    t0 = time.perf_counter()
    result = fn()
    return result, time.perf_counter() - t0


def median_time(fn, repeat, fastest=False):
    """Median wall time of ``fn()`` over `repeat` calls, after one untimed warm-up call.

    Parameters
    ----------
    fn : callable
        Called without arguments, ``repeat + 1`` times.
    repeat : int
        Timed calls, >= 1.
    fastest : bool
        The fastest call instead: on a loaded machine a call longer than the
        scheduler's time slice is often preempted and waits whole slices, so the
        median of a longer call grows faster than its work.

    Returns
    -------
    float
        Seconds.
    """
    fn()
    times = [timed(fn)[1] for _ in range(repeat)]
    return min(times) if fastest else statistics.median(times)


def cpu_model():
    """The CPU model name from ``/proc/cpuinfo`` (else the platform's processor or machine)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def software():
    """The versions of the software every result depends on.

    Returns
    -------
    dict
        ``python``, ``casadi``, ``numpy``.
    """
    import casadi
    import numpy
    return {"python": platform.python_version(), "casadi": casadi.__version__,
            "numpy": numpy.__version__}


def machine():
    """The software and hardware of this run.

    Returns
    -------
    dict
        :func:`software`, then ``machine`` (the architecture), ``cpu``
        (:func:`cpu_model`) and ``cores``.
    """
    return {**software(), "machine": platform.machine(), "cpu": cpu_model(),
            "cores": os.cpu_count()}


def split_times(frame, timing, key):
    """The table `frame` without its wall-time columns (names ending in ``seconds`` or
    ``seconds_per_iteration``), which go to ``timing[key]`` as ``{column: [values]}``.

    A study writes the table as data and ``timing`` to its ``*_timing.json``: a rerun
    reproduces the data byte for byte, the wall times only in their own file.

    Parameters
    ----------
    frame : pandas.DataFrame
    timing : dict
        The run's timing record; receives ``key`` when `frame` has such columns.
    key : str

    Returns
    -------
    pandas.DataFrame
    """
    cols = [c for c in frame.columns if c.endswith(("seconds", "seconds_per_iteration"))]
    if cols:
        timing[key] = {c: [float(x) for x in frame[c]] for c in cols}
    return frame.drop(columns=cols)
