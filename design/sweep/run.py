r"""Sweeps: many designs on many road scenarios, batched, resumable, optionally on Dask.

A sweep evaluates a table of designs (one column per design variable, physical
units) on a list of road scenarios and returns one row per (design, scenario)
with the design, the scenario, the normalised cost and every criterion::

    from design.paper import RANDOM, TABLE5_BOUNDS
    from design.sweep import latin_hypercube, robust_cost, sweep

    designs = latin_hypercube(TABLE5_BOUNDS, 200, rng=1)
    scenarios = [RANDOM.replace(speed=v, seeds=(1, 2)) for v in (10, 20, 30)]
    frame = sweep(designs, scenarios, out="results/sweep.csv", progress=True)
    robust = robust_cost(frame)          # mean and spread of the cost per design

Design tables
-------------
:func:`grid` (full factorial, first variable slowest) and
:func:`latin_hypercube` (one sample per stratum and dimension, seeded).

Evaluation
----------
The designs are cut into chunks of ``chunk_size`` rows; a task is one
(scenario, chunk) pair. Each scenario's design problem
(:class:`~design.problem.problem.TimeDomainProblem`, or
:class:`~design.problem.problem.StationaryProblem` with ``stationary=True``) is built
once per process and kept in a module-level cache; a chunk is one batched call,
the compiled kernel mapped over the chunk's designs with threads
(:meth:`~design.evaluate.shooting.MultipleShooting.criteria`). Scenarios with the same
horizon and sample time share the compiled kernel (the JIT compile, ~1 s,
happens once per structure and process).

Dask
----
With ``client`` (a ``distributed.Client`` or a scheduler address) the tasks
run on the cluster. What travels is a small picklable spec (the scenario, the
parameters, the weights and the model's serialised CasADi Function), never a
CasADi object; every worker process rebuilds and caches the problem. The
results are assembled in task order, so a distributed sweep returns exactly the
floats of a local one: the same generated C code evaluates each design
independently, whichever process or thread runs it. The workers need this
package installed (``pip install ".[dask]"`` on every machine).

Resume
------
With ``out="file.csv"`` the finished chunks are written as they come (at most
every ``checkpoint`` seconds, and always when the sweep ends or stops on an
exception), each time to a temporary file in the same folder and then
``os.replace``: the CSV is never truncated. Every row carries the ``sweep_spec`` hash of the
sweep (designs, scenarios, model, parameters, weights, evaluator, chunk
size); calling :func:`sweep` again with the same arguments computes only the
missing chunks (and the file's first chunk again, as a check: a file written
by another version of the code, with other columns or other floats, is
refused rather than mixed with fresh rows), and a file of another spec is refused. Every resumed row is
checked against the sweep (its fields, design and scenario) and a bad one
refuses the file with its line number. A sweep holds a lock on its file
(:class:`SweepFileBusy` for a second sweep on it); SIGTERM and SIGHUP write
the finished chunks and leave no temporary file, and temporary files of
killed writers are removed by the next sweep of that file.

Robust design
-------------
:func:`robust_cost` gives the mean and spread of the cost over the scenarios of
each design (:func:`grid_slice` a two-variable slice of it on a grid); :class:`MeanProblem` averages several design problems into one
that :func:`design.optimize.methods.minimize` can minimise, and :func:`robust_problem`
builds it from scenarios (one problem per road realisation, so its
``evaluate`` also reports the spread over seeds and speeds).
"""

import asyncio
import contextlib
import hashlib
import json
import logging
import math
import os
import sys
import threading
import time
import uuid
from concurrent.futures import CancelledError
from collections import OrderedDict
from dataclasses import asdict, dataclass
from pathlib import Path

import casadi as ca
import numpy as np
import pandas as pd

from models import twin
from models.model import Model
from models.parameters import is_real
from design.problem.box import is_integer
from design.problem.cost import Weights
from design.paper import WEIGHTS
from design.problem.problem import is_status_column
from design.problem.scenario import Scenario
from design.evaluate.sizes import check_size, check_sweep, max_workers
from design.sweep.designs import check_scenarios, scenario_problem
from design.sweep.store import SPEC_COLUMN, Recorder, chunk_frame

__all__ = ["sweep", "SweepProgress", "ProgressPrinter", "dask_client", "check_scheduler",
           "DASK_HINT"]

DASK_HINT = ("Dask sweeps need the optional 'dask' extra: "
             'pip install ".[dask]" '  # quoted: zsh expands the brackets otherwise
             "(i.e. 'dask[distributed]')")
"""The message of the ImportError raised when ``distributed`` is missing."""

_FORMAT = 1  # bump when the meaning of a spec or of the CSV layout changes


# ============================================================ specs and workers

def _digest(obj, length=16):
    """Hex digest of a JSON-able object (floats written exactly, by repr)."""
    text = json.dumps(obj, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()[:length]


def _model_spec(model):
    """A picklable description of a model (its Function serialised to a string)."""
    load = None if model.load is None else model.load.serialize()
    extra = {k: getattr(model, k).serialize() for k in ("stiffness", "contact")
             if getattr(model, k) is not None}
    extra.update((k, getattr(model, k)) for k in _PLAIN if getattr(model, k))
    return (model.name, model.f.serialize(), tuple(model.states), tuple(model.inputs),
            tuple(model.outputs), tuple(model.parameters), model.defaults, load,
            *sorted(extra.items()))


_PLAIN = ("pools", "wheelbase")
"""Model fields a spec carries as they are (a half car's pools name its tyres)."""


def _model_from_spec(spec):
    name, f, states, inputs, outputs, parameters, defaults, load, *extra = spec
    return Model(name, ca.Function.deserialize(f), states, inputs, outputs, parameters,
                 defaults, None if load is None else ca.Function.deserialize(load),
                 **{k: v if k in _PLAIN else ca.Function.deserialize(v) for k, v in extra})


@dataclass(frozen=True)
class _ProblemSpec:
    """Everything needed to rebuild one scenario's problem in any process."""

    model: tuple
    variables: tuple
    bounds: tuple
    params: object
    weights: Weights
    scenario: Scenario
    stationary: bool
    key: str
    reference_params: object = None

    def build(self):
        model = _model_from_spec(self.model)
        return scenario_problem(self.scenario, model, self.variables,
                                 dict(zip(self.variables, self.bounds)), self.params,
                                 self.weights, self.stationary,
                                 reference_params=self.reference_params)


_PROBLEMS = OrderedDict()
"""Per-process cache ``spec.key -> problem`` (what a Dask worker keeps)."""
_PROBLEMS_MAX = 256
_LOCK = threading.Lock()


def _problem(spec):
    """The problem of ``spec``, built once per process (LRU cache)."""
    with _LOCK:
        pb = _PROBLEMS.get(spec.key)
        if pb is None:
            pb = spec.build()
            if not spec.stationary and not pb.evaluator.fast:
                pb.evaluator.kernel  # compile now, under the lock (once per structure)
            _PROBLEMS[spec.key] = pb
            while len(_PROBLEMS) > _PROBLEMS_MAX:
                _PROBLEMS.popitem(last=False)
        else:
            _PROBLEMS.move_to_end(spec.key)
    return pb


def _evaluate_chunk(spec, X, threads):
    """Cost and criteria of the designs ``X`` on ``spec``'s scenario (a task)."""
    pb = _problem(spec)
    if not spec.stationary:
        pb.threads = threads
    frame = pb.evaluate(np.asarray(X, float))
    status = [c for c in frame.columns if is_status_column(c)]
    return frame.drop(columns=list(spec.variables) + status).astype(float)


# ====================================================================== progress

@dataclass(frozen=True)
class SweepProgress:
    """State of a running sweep, passed to the ``progress`` callback after each chunk.

    Counts are design evaluations (one design on one scenario).

    Attributes
    ----------
    done, total : int
        Evaluations finished (including those resumed from the output file)
        and in all.
    resumed : int
        Evaluations read back from the output file instead of computed.
    chunks_done, chunks_total : int
        Tasks (scenario, chunk) finished and in all.
    elapsed : float
        Seconds since the sweep started.
    rate : float
        Evaluations computed per second in this call.
    eta : float
        Estimated seconds left (``inf`` before the first chunk).
    chunk : tuple
        ``(scenario, chunk)`` of the task just finished.
    """

    done: int
    total: int
    resumed: int
    chunks_done: int
    chunks_total: int
    elapsed: float
    rate: float
    eta: float
    chunk: tuple

    def __str__(self):
        eta = "?" if not math.isfinite(self.eta) else _clock(self.eta)
        return (f"sweep: {self.done}/{self.total} designs ({100 * self.done / self.total:.0f}%), "
                f"{self.rate:.1f} designs/s, elapsed {_clock(self.elapsed)}, ETA {eta}"
                + (f" ({self.resumed} resumed)" if self.resumed else ""))


def _clock(seconds):
    s = int(round(seconds))
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}"


class ProgressPrinter:
    """A ``progress`` callback printing one line at most every ``interval`` s.

    Parameters
    ----------
    stream : file, optional
        Where to print (``sys.stderr`` by default, looked up at each call).
    interval : float
        Minimum seconds between lines; the last chunk is always printed.
    """

    def __init__(self, stream=None, interval=2.0):
        self.stream, self.interval, self._last = stream, float(interval), -math.inf

    def __call__(self, info):
        now = time.perf_counter()
        if info.chunks_done == info.chunks_total or now - self._last >= self.interval:
            self._last = now
            print(info, file=self.stream or sys.stderr, flush=True)


class _Tracker:
    def __init__(self, total, chunks_total, resumed, resumed_chunks, callback):
        self.total, self.chunks_total = total, chunks_total
        self.resumed, self.done, self.chunks_done = resumed, resumed, resumed_chunks
        self.callback, self.t0, self.computed = callback, time.perf_counter(), 0

    def update(self, key, count):
        self.done += count
        self.computed += count
        self.chunks_done += 1
        if self.callback is None:
            return
        elapsed = time.perf_counter() - self.t0
        rate = self.computed / elapsed if elapsed > 0 else math.inf
        left = self.total - self.done
        eta = left / rate if rate > 0 else math.inf
        self.callback(SweepProgress(self.done, self.total, self.resumed, self.chunks_done,
                                    self.chunks_total, elapsed, rate, eta, key))


# ========================================================================= sweep

@contextlib.contextmanager
def dask_client(workers=None, scheduler=None, threads_per_worker=1):
    """A ``distributed.Client``: on ``scheduler`` (address) or a new LocalCluster.

    Parameters
    ----------
    workers : int, optional
        Worker processes of a new ``LocalCluster`` (when no scheduler is given),
        1 to :func:`design.evaluate.sizes.max_workers`.
    scheduler : str, optional
        Address of a running scheduler, e.g. ``tcp://host:8786``.
    threads_per_worker : int
        Threads per worker process of the LocalCluster.
    """
    if workers is not None:
        if not (is_integer(workers) and workers >= 1):
            raise ValueError(f"workers = {workers!r}: it must be an integer >= 1")
        check_size(workers, max_workers(), f"worker processes (this machine has "
                   f"{os.cpu_count()} CPUs)", "use fewer workers, or a scheduler of a "
                   "cluster for more")
    distributed = _import_distributed()
    if scheduler is not None:
        with _quiet_lost_scheduler(), distributed.Client(scheduler) as client:
            yield client
        return
    import dask
    import tempfile
    # the cluster's scratch space in a folder of its own, removed with it (Dask would
    # leave dask-scratch-space in the system's temporary folder)
    with tempfile.TemporaryDirectory(prefix="sweep-dask-", ignore_cleanup_errors=True) as tmp, \
            dask.config.set({"temporary-directory": tmp}), _quiet_lost_scheduler(), \
            distributed.LocalCluster(n_workers=workers, threads_per_worker=threads_per_worker,
                                     processes=True, dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        yield client


def check_scheduler(address, timeout=3.0):
    """Check that a Dask scheduler answers at ``address`` before a sweep is set up.

    Parameters
    ----------
    address : str
        ``tcp://HOST:PORT`` or ``tls://HOST:PORT`` (``HOST:PORT`` is taken as tcp).
    timeout : float
        Seconds to wait for the TCP connection.

    Raises
    ------
    ValueError
        A malformed address (another scheme, no host, a port outside 1..65535);
        the message starts with the address.
    ConnectionError
        Nothing accepts a connection there; the message starts with the address
        and gives the reason.
    """
    import socket
    from urllib.parse import urlsplit
    parts = urlsplit(address if "://" in address else f"tcp://{address}")
    try:
        port = parts.port
    except ValueError:
        port = -1
    if parts.scheme not in ("tcp", "tls") or not parts.hostname or port is None \
            or not 1 <= port <= 65535:
        raise ValueError(f"{address}: expected tcp://HOST:PORT with a port in 1..65535")
    try:
        socket.create_connection((parts.hostname, port), timeout=timeout).close()
    except OSError as exc:
        raise ConnectionError(f"{address}: no scheduler answers there "
                              f"({exc.strerror or exc})") from None
    _check_dask_answer(f"{parts.scheme}://{parts.hostname}:{port}", timeout)


def _check_dask_answer(address, timeout):
    """ConnectionError unless a Dask scheduler, not just any server, answers at
    ``address`` within ``timeout`` s: the comm handshake and an ``identity`` call.

    A listener that never answers would make ``distributed.Client`` wait for
    minutes, an HTTP server's reply read as a message length asks for
    gigabytes; both are refused here, within about ``timeout`` seconds.
    """
    import asyncio
    distributed = _import_distributed()

    async def identity():
        comm = await distributed.comm.connect(address, timeout=timeout)
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()

    async def bounded():
        return await asyncio.wait_for(identity(), timeout)
    try:
        reply = asyncio.run(bounded())
    except (Exception, MemoryError) as exc:  # noqa: B902 - whatever it is, no scheduler
        raise ConnectionError(f"{address}: something answers there but not a Dask "
                              f"scheduler within {timeout:g} s ({type(exc).__name__}"
                              f"{': ' + _one_line(exc) if str(exc) else ''})") from None
    if not (isinstance(reply, dict) and reply.get("type") == "Scheduler"):
        raise ConnectionError(f"{address}: the server there is not a Dask scheduler "
                              f"(its identity: {str(reply)[:80]!r})")


def _one_line(exc):
    """The text of ``exc`` on one line."""
    return " ".join(str(exc).split())


def _import_distributed():
    try:
        import distributed
    except ImportError as exc:
        raise ImportError(f"{DASK_HINT} ({exc})") from None
    return distributed


def _check_designs(designs, model):
    if isinstance(designs, dict):
        designs = pd.DataFrame(designs)
    if not isinstance(designs, pd.DataFrame):
        raise TypeError(f"designs must be a pandas DataFrame (one column per design "
                        f"variable), got {type(designs).__name__}")
    variables = tuple(str(c) for c in designs.columns)
    if not variables or len(designs) == 0:
        raise ValueError("designs: give at least one design and one variable column")
    unknown = [v for v in variables if v not in model.parameters]
    if unknown:
        raise ValueError(f"designs: column(s) {', '.join(unknown)} are not parameters of "
                         f"model {model.name!r}: choose from {', '.join(model.parameters)}")
    if len(set(variables)) != len(variables):
        raise ValueError(f"designs: repeated column names {variables}")
    try:
        X = designs.to_numpy(dtype=float)
    except (TypeError, ValueError):
        raise ValueError("designs: every value must be a number") from None
    if not np.isfinite(X).all():
        raise ValueError("designs: every value must be finite")
    return variables, np.ascontiguousarray(X)


def _extent(X, variables):
    """Bounds around the designs (the problem needs some; they do not matter here)."""
    out = []
    for j, v in enumerate(variables):
        lo, hi = float(X[:, j].min()), float(X[:, j].max())
        if not lo < hi:
            hi = lo + max(abs(lo), 1.0)
        out.append((lo, hi))
    return tuple(out)


def sweep(designs, scenarios, model=None, params=None, weights=WEIGHTS, *, chunk_size=50,
          client=None, progress=None, out=None, stationary=False, threads=None,
          checkpoint=10.0, reference_params=None):
    """Evaluate every design on every scenario.

    Parameters
    ----------
    designs : pandas.DataFrame
        One row per design, one column per design variable (parameters of
        ``model``, physical units); e.g. from :func:`grid` or
        :func:`latin_hypercube`.
    scenarios : Scenario or list of Scenario
        A scenario with several seeds counts as one scenario per seed
        (:meth:`~design.problem.scenario.Scenario.per_seed`).
    model : models.Model
        ``models.twin()`` by default.
    params : parameter dataclass, optional
        Values of the parameters that are not swept (``model.defaults``).
    weights : Weights
        Cost weights.
    reference_params : PassiveParameters, optional
        The passive car that normalises the cost (default Table 3's), e.g.
        a vehicle's (:meth:`models.vehicles.Vehicle.passive`).
    chunk_size : int
        Designs per batched call (and per Dask task).
    client : distributed.Client or str, optional
        Run the tasks on Dask (a client, or a scheduler address). Needs the
        ``dask`` extra.
    progress : callable or True, optional
        ``progress(SweepProgress)`` after each chunk; ``True`` prints with
        :class:`ProgressPrinter`.
    out : str or Path, optional
        CSV recording finished chunks; an existing file of the same sweep is
        resumed (only missing chunks are computed), one of another sweep is
        refused (ValueError).
    checkpoint : float
        Minimum seconds between two rewrites of ``out`` (0: after every
        chunk). Pending chunks are always written when the sweep ends or
        stops on an exception; only a hard kill loses up to ``checkpoint``
        seconds of work.
    stationary : bool
        Exact stationary criteria (random roads only; seed, horizon and dt
        are then irrelevant) instead of simulations.
    threads : int, optional
        Threads of each batched call (default 2 locally, 1 per Dask task).
        They do not change any result.

    Returns
    -------
    pandas.DataFrame
        One row per (scenario, design), scenario-major: ``design`` (row of
        ``designs``), ``scenario`` (position in ``scenarios``), the design
        variables, the scenario fields (:meth:`Scenario.columns`),
        ``cost`` and every criterion. The CSV holds the same rows and a
        ``sweep_spec`` column.
    """
    model = twin() if model is None else model
    params = model.defaults if params is None else params
    variables, X = _check_designs(designs, model)
    scenarios = check_scenarios(scenarios, stationary)
    if not stationary:
        check_sweep(len(X), scenarios)  # the time it would take, before any work
    if not (is_integer(chunk_size) and chunk_size >= 1):
        raise ValueError(f"chunk_size = {chunk_size!r}: it must be an integer >= 1")
    if threads is not None and not (is_integer(threads) and threads >= 1):
        raise ValueError(f"threads = {threads!r}: it must be an integer >= 1")
    if not (is_real(checkpoint) and checkpoint >= 0):
        raise ValueError(f"checkpoint = {checkpoint!r} s: it must be a number >= 0")
    if progress is True:
        progress = ProgressPrinter()
    if out is not None and not Path(out).parent.is_dir():
        raise ValueError(f"out = {str(out)!r}: folder {str(Path(out).parent)!r} does not exist")

    # ---- the spec: what the results depend on, hashed ----
    mspec = _model_spec(model)
    model_hash = hashlib.sha256(mspec[1].encode()).hexdigest()
    p0 = [float(v) for v in model.p(params)]
    bounds = _extent(X, variables)
    common = {"format": _FORMAT, "model": [model.name, model_hash],
              "parameters": dict(zip(model.parameters, p0)), "weights": asdict(weights),
              "stationary": bool(stationary), "variables": list(variables)}
    if reference_params is not None:  # (absent: Table 3, the hash of before)
        common["reference_parameters"] = reference_params.as_dict()
    specs = [_ProblemSpec(mspec, variables, bounds, params, weights, sc, bool(stationary),
                          _digest({**common, "bounds": bounds, "scenario": sc.columns()}, 32),
                          reference_params)
             for sc in scenarios]
    spec = _digest({**common, "scenarios": [s.columns() for s in scenarios],
                    "chunk_size": int(chunk_size), "designs": {
                        "shape": list(X.shape),
                        "sha256": hashlib.sha256(X.tobytes()).hexdigest()}})

    # ---- tasks, and what the output file already holds ----
    n = len(X)
    starts = list(range(0, n, chunk_size))
    tasks = [(s, c) for s in range(len(scenarios)) for c in range(len(starts))]
    rows = {(s, c): min(chunk_size, n - starts[c]) for s, c in tasks}
    recorder = Recorder(out, spec, checkpoint)  # holds the file's lock until close()

    def chunk(key, result):
        s, c = key
        a = starts[c]
        return chunk_frame(s, scenarios[s], a, X[a:a + rows[key]], variables, result)

    def evaluate(key):  # in this process
        s, c = key
        return _evaluate_chunk(specs[s], X[starts[c]:starts[c] + rows[key]], threads or 2)

    def record(key, result):
        frame = chunk(key, result)
        done[key] = frame
        recorder.add(key, frame)
        tracker.update(key, len(frame))

    # ---- what the output file holds, then evaluate: locally, or one Dask task
    # per (scenario, chunk). Whatever stops the work (a refused file, an error,
    # an interrupt, a progress callback that raises), the finished chunks are
    # written and the file's lock released before it propagates.
    try:
        done = recorder.resume(variables, {"chunk_size": chunk_size, "rows": rows,
                                           "scenarios": scenarios, "designs": X})
        if done:  # the file's first chunk computed again: the same text, or refused
            first = min(done)
            recorder.check(first, chunk(first, evaluate(first)))
        todo = [t for t in tasks if t not in done]
        tracker = _Tracker(n * len(scenarios), len(tasks), sum(len(f) for f in done.values()),
                           len(done), progress)
        if client is None:
            for key in todo:
                record(key, evaluate(key))
        elif todo:
            _run_dask(client, todo, specs, X, starts, rows, threads or 1, spec, record)
    finally:
        recorder.close()  # pending chunks written, lock released
    return pd.concat([done[t] for t in tasks], ignore_index=True)


def _run_dask(client, todo, specs, X, starts, rows, threads, spec, record):
    """Submit one task per (scenario, chunk); record them as they complete."""
    distributed = _import_distributed()
    owned = isinstance(client, str)
    cl = distributed.Client(client) if owned else client
    token = uuid.uuid4().hex[:8]
    futures, recorded = {}, 0
    # the Dask client logs a lost scheduler with tracebacks: said below, in one line
    with _quiet_lost_scheduler():
        try:
            for s, c in todo:
                a = starts[c]
                fut = cl.submit(_evaluate_chunk, specs[s], X[a:a + rows[(s, c)]], threads,
                                key=f"sweep-{spec}-{token}-s{s}-c{c}", pure=False)
                futures[fut] = (s, c)
            for fut in distributed.as_completed(list(futures)):
                record(futures[fut], fut.result())
                recorded += 1
        except (CancelledError, distributed.comm.CommClosedError, TimeoutError) as exc:
            # the scheduler (or the connection to it) is gone: the chunks recorded are
            # written by the caller; say so in one line instead of Dask's traceback
            why = f"{type(exc).__name__}: {_one_line(exc) or 'cancelled'}"
            raise RuntimeError(f"the Dask scheduler was lost after {recorded} of "
                               f"{len(todo)} chunks ({why}): the finished chunks are kept "
                               "in the output file, and running the same sweep again "
                               "resumes from them") from None
        finally:
            with contextlib.suppress(Exception):  # a lost scheduler cannot cancel anything
                pending = [f for f in futures if not f.done()]
                if pending:
                    cl.cancel(pending)
            if owned:
                with contextlib.suppress(Exception):
                    cl.close()


class _LostScheduler(logging.Filter):
    """Drops the Dask client's records of a lost connection to its scheduler (a
    traceback of the reconnection on stderr, and its "Failed to reconnect" notice when
    it gives up): :func:`_run_dask` reports the loss."""

    def filter(self, record):
        exc = record.exc_info[1] if record.exc_info else None
        return not (isinstance(exc, (OSError, TimeoutError, CancelledError,
                                     asyncio.CancelledError))
                    or record.getMessage().startswith("Failed to reconnect to scheduler"))


@contextlib.contextmanager
def _quiet_lost_scheduler():
    """While in the block, :class:`_LostScheduler` filters the Dask client's log."""
    log, quiet = logging.getLogger("distributed.client"), _LostScheduler()
    log.addFilter(quiet)
    try:
        yield
    finally:
        log.removeFilter(quiet)


