"""A sweep's result file: written whole (:mod:`design.files`), locked while a
sweep holds it (:class:`SweepFileBusy`), resumed only where every row matches the
sweep (see :mod:`design.sweep.run`, "Resume").
"""

import contextlib
import csv
import glob
import math
import os
import re
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd

from design.evaluate.jit import process_alive
from design.problem.scenario import Scenario
from design import files

__all__ = ["SweepFileBusy", "Recorder", "chunk_frame", "read_sweep_csv", "read_csv_exact", "SPEC_COLUMN"]


SPEC_COLUMN = "sweep_spec"
"""Column of the output CSV holding the hash of the sweep spec."""

# ======================================================================== output

class SweepFileBusy(ValueError):
    """The output CSV is held by another running sweep (its lock is taken)."""


_temp_prefix = files.temp_prefix


def _write_atomic(path, text):
    """Write ``text`` to ``path`` whole (:func:`design.files.write_atomic`).

    Its temporary file ``.<name>.<pid>.<random>.tmp`` carries the writer's
    process id, so a later sweep can tell a stale one (its writer gone) from
    one being written; it is removed on any exception (and, through
    :class:`Recorder`'s signal handler, on SIGTERM or SIGHUP).
    """
    files.write_atomic(path, text)


def _remove_stale_temps(path):
    """Remove the temporary files of ``path`` whose writer is gone (a killed sweep).

    Called with the file's lock held, so no other sweep is writing it. Only
    names of exactly the form :func:`_write_atomic` gives
    (``.<name>.<pid>.<8 characters>.tmp``, or ``.<name>.<8 characters>.tmp``
    from before the process id was recorded) are considered, so the
    temporary files of another CSV whose name starts the same are never
    touched; one whose process is alive (and not this process) is left alone.
    Returns the names removed.
    """
    form = re.compile(rf"\.{re.escape(path.name)}\.(?:(\d+)\.)?[A-Za-z0-9_]{{8}}\.tmp")
    removed = []
    for tmp in path.parent.glob(f".{glob.escape(path.name)}.*.tmp"):
        match = form.fullmatch(tmp.name)
        if match is None:
            continue
        pid = match.group(1)
        if pid is not None and int(pid) != os.getpid() and process_alive(int(pid)):
            continue
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
            removed.append(tmp.name)
    return removed


class _FileLock:
    """An exclusive ``fcntl.flock`` on ``.<name>.lock`` beside ``path``.

    Taken without waiting: a second sweep on the same file (in any process,
    or another thread of this one) gets :class:`SweepFileBusy` at once, naming
    the file and the holder's process id. The operating system releases the
    lock when its process dies; the lock file is removed on release. Where
    ``fcntl`` does not exist (Windows) there is no lock.
    """

    def __init__(self, path):
        self.path = Path(path).resolve()
        self.lock = self.path.parent / f".{self.path.name}.lock"
        self.fd = None
        try:
            import fcntl
        except ImportError:  # no advisory locks on this platform
            return
        while True:
            try:
                fd = os.open(self.lock, os.O_RDWR | os.O_CREAT, 0o666)
            except OSError as exc:
                raise ValueError(f"out = {str(self.path)!r}: cannot create its lock file "
                                 f"{str(self.lock)!r} ({exc.strerror}): choose a folder "
                                 "you can write") from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                holder = os.read(fd, 64).decode(errors="replace").strip()
                os.close(fd)
                who = f"process {holder}" if holder.isdigit() else "another process"
                raise SweepFileBusy(
                    f"out = {str(self.path)!r} is being written by another running sweep "
                    f"({who} holds {str(self.lock)!r}): wait for it to end, or choose "
                    "another output file") from None
            try:  # the file may have been removed by its last holder meanwhile
                same = os.stat(self.lock).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        try:
            os.ftruncate(fd, 0)
            os.write(fd, f"{os.getpid()}\n".encode())
        except OSError as exc:  # e.g. a full disk: leave no lock file behind
            with contextlib.suppress(OSError):
                os.unlink(self.lock)
            os.close(fd)
            raise ValueError(f"out = {str(self.path)!r}: cannot write its lock file "
                             f"{str(self.lock)!r} ({exc.strerror})") from None
        self.fd = fd

    def release(self):
        if self.fd is not None:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(self.lock)  # still holding it: nobody else has it open locked
            os.close(self.fd)
            self.fd = None


class Recorder:
    """Keeps the CSV text of every finished chunk and rewrites ``out`` atomically.

    A rewrite happens at most every ``checkpoint`` seconds, and never more
    often than 20 times its own duration (so rewriting a growing file costs at
    most ~5 % of the sweep); :meth:`flush` writes what is pending.

    With an output file it holds the file's lock (:class:`_FileLock`) from
    construction to :meth:`close`, removes the temporary files that killed
    writers left (:func:`_remove_stale_temps`) and, in the main thread, turns
    SIGTERM and SIGHUP (when they would kill the process) into ``SystemExit``
    so that the pending chunks are written and no temporary file is left.
    """

    def __init__(self, out, spec, checkpoint):
        self.out, self.spec, self.checkpoint = (Path(out) if out else None), spec, checkpoint
        self.texts, self.header, self.dirty = {}, None, False
        self.last, self.cost = -math.inf, 0.0
        self.lock, self.signals = None, {}
        if self.out is None:
            return
        self.lock = _FileLock(self.out)
        try:
            _remove_stale_temps(self.out)
            self._catch_signals()
        except BaseException:
            self.close()
            raise

    def _catch_signals(self):
        import signal
        if threading.current_thread() is not threading.main_thread():
            return
        def stop(signum, frame):
            raise SystemExit(128 + signum)
        for name in ("SIGTERM", "SIGHUP"):
            sig = getattr(signal, name, None)
            if sig is not None and signal.getsignal(sig) == signal.SIG_DFL:
                self.signals[sig] = signal.signal(sig, stop)

    def resume(self, variables, expected):
        """The chunks the file holds already (:func:`_read_partial`)."""
        if self.out is None:
            return {}
        done = _read_partial(self.out, self.spec, variables, expected)
        for key in sorted(done):
            self.add(key, done[key], write=False)  # the file holds them already
        return done

    def _csv(self, frame):
        """``(header, rows)``: the CSV text of a chunk, tagged with the spec."""
        tagged = frame.assign(**{SPEC_COLUMN: self.spec})
        return (tagged.iloc[:0].to_csv(index=False, lineterminator="\n"),
                tagged.to_csv(index=False, header=False, lineterminator="\n"))

    def check(self, key, frame):
        """Refuse the file unless ``frame``, the resumed chunk ``key`` computed
        again, has the file's text: rows of another version of the code (other
        columns, other floats) are never mixed with fresh ones.

        Parameters
        ----------
        key : tuple
            ``(scenario, first design)`` of the chunk.
        frame : pandas.DataFrame
            The chunk's rows (:func:`chunk_frame`).
        """
        if self.out is None:
            return
        header, text = self._csv(frame)
        if header != self.header or text != self.texts[key]:
            what = ("its columns differ from this version's" if header != self.header
                    else "its numbers differ from this version's")
            designs = frame["design"].to_numpy()
            raise ValueError(f"cannot resume from {self.out}: its first chunk (scenario "
                             f"{key[0]}, designs {designs[0]}..{designs[-1]}) computed again "
                             f"does not reproduce the file ({what}): it was written by "
                             "another version of the code; delete the file to start again")

    def add(self, key, frame, write=True):
        """Keep the rows of chunk ``key`` and write the file when it is due.

        Parameters
        ----------
        key : tuple
            ``(scenario, first design)`` of the chunk.
        frame : pandas.DataFrame
            The chunk's rows (:func:`chunk_frame`).
        write : bool
            Write now if the checkpoint interval has passed.
        """
        if self.out is None:
            return
        header, self.texts[key] = self._csv(frame)
        if self.header is None:
            self.header = header
        elif header != self.header:  # resumed rows of other columns: refuse, not mix
            raise ValueError(f"cannot resume from {self.out}: its columns "
                             f"{self.header.strip()} differ from this sweep's "
                             f"{header.strip()}; delete the file to start again")
        self.dirty = self.dirty or write
        if write and time.perf_counter() - self.last >= max(self.checkpoint, 20 * self.cost):
            self.flush()

    def flush(self):
        """Write every kept chunk, in order, if any changed (one atomic write)."""
        if self.out is None or self.header is None or not self.dirty:
            return
        t0 = time.perf_counter()
        _write_atomic(self.out, self.header + "".join(self.texts[k] for k in sorted(self.texts)))
        self.last = time.perf_counter()
        self.cost, self.dirty = self.last - t0, False

    def close(self):
        """Write what is pending, release the lock, restore the signal handlers."""
        try:
            self.flush()
        finally:
            if self.lock is not None:
                self.lock.release()
            if self.signals:
                import signal
                for sig, old in self.signals.items():
                    signal.signal(sig, old)
                self.signals = {}


def _typed(frame, variables):
    """Fixed dtypes for a sweep frame (the same for fresh and resumed rows)."""
    frame = frame.copy()
    for c in frame.columns:
        if c in ("design", "scenario", "seed"):
            frame[c] = frame[c].astype("int64")
        elif c in ("road", "road_class", "start"):
            frame[c] = [str(v) for v in frame[c]]
        else:
            frame[c] = frame[c].astype("float64")
    return frame


def chunk_frame(s, scenario, start, X, variables, result):
    """The rows of one evaluated chunk: design and scenario indices, the design,
    the scenario's fields, the criteria.

    Parameters
    ----------
    s : int
        Scenario index.
    scenario : design.problem.Scenario
    start : int
        Index of the chunk's first design.
    X : numpy.ndarray, shape (k, n_var)
    variables : sequence of str
    result : pandas.DataFrame
        The problem's ``evaluate`` of ``X``.
    """
    k = len(X)
    head = {"design": np.arange(start, start + k, dtype=np.int64),
            "scenario": np.full(k, s, dtype=np.int64)}
    for j, v in enumerate(variables):
        head[v] = X[:, j]
    for name, value in scenario.columns().items():
        head[name] = [value] * k
    out = pd.concat([pd.DataFrame(head), result.reset_index(drop=True)], axis=1)
    return _typed(out, variables)


def read_sweep_csv(path):
    """Read a sweep CSV back with every float exactly as computed.

    (pandas before 3.0 needs ``float_precision="round_trip"`` for that; 3.0
    parses exactly by default and deprecates the option.)

    Parameters
    ----------
    path : str or os.PathLike
        A CSV file written by :func:`sweep` (its ``out``).

    Returns
    -------
    pandas.DataFrame
        One row per record; the ``road``, ``road_class`` and ``sweep_spec``
        columns are read as strings.
    """
    return read_csv_exact(path, dtype={"road": str, "road_class": str, SPEC_COLUMN: str})


def read_csv_exact(path, **kw):
    """Read a CSV, every float exactly as written.

    pandas before 3.0 parses floats to within an ulp unless asked for
    ``float_precision="round_trip"`` (3.0 parses exactly and deprecates the
    option), so a design read back from a results file would differ from the
    one that was written.

    Parameters
    ----------
    path : str or path-like
    **kw
        Passed to :func:`pandas.read_csv`.
    """
    if int(pd.__version__.split(".")[0]) < 3:
        kw.setdefault("float_precision", "round_trip")
    return pd.read_csv(path, **kw)


def _py(value):
    """A numpy scalar as the Python number it holds (for messages)."""
    return value.item() if isinstance(value, np.generic) else value


def _csv_records(path):
    """Header, line numbers and field counts of the records of a CSV file.

    Blank lines are skipped (as pandas does), so record ``i`` of the result is
    row ``i`` of :func:`read_sweep_csv`.
    """
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.reader(fh)
        header = next(reader, [])
        lines, counts = [], []
        for rec in reader:
            if rec:
                lines.append(reader.line_num)
                counts.append(len(rec))
    return header, np.array(lines, int), np.array(counts, int)


def _read_partial(path, spec, variables, expected):
    """Finished chunks ``{(s, c): frame}`` of ``path`` (a sweep CSV of ``spec``).

    Every row is checked against the sweep before it is kept: the number of
    fields (a truncated line), the spec hash, the layout of the columns, that
    every number parses, that ``design`` and ``scenario`` index this sweep's
    designs and scenarios (once each), that the scenario fields are those of
    its scenario and the design variables those of its design (exactly). A
    row that fails refuses the file with its line number.
    """
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"out = {str(path)!r} is a folder: give a CSV file name")
    if not path.exists() or path.stat().st_size == 0:
        return {}
    refuse = lambda what: ValueError(
        f"cannot resume from {path}: {what}; delete the file (or fix that line) to "
        "start again, or choose another output file")
    try:
        header, lines, counts = _csv_records(path)
        frame = read_sweep_csv(path)
    except OSError as exc:
        raise ValueError(f"cannot resume from {path}: {exc.strerror or exc}; choose "
                         "another output file") from None
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError,
            ValueError, csv.Error) as exc:
        raise ValueError(f"cannot resume from {path}: it is not a sweep CSV "
                         f"({' '.join(str(exc).split())}); delete it or choose another "
                         "output file") from None
    if SPEC_COLUMN not in header or not {"design", "scenario"} <= set(header):
        raise ValueError(f"cannot resume from {path}: it has no {SPEC_COLUMN!r} column, "
                         "so it is not the output of a sweep; delete it or choose "
                         "another output file")
    short = np.flatnonzero(counts != len(header))
    if short.size:
        i = short[0]
        raise refuse(f"line {lines[i]} has {counts[i]} fields where the header has "
                     f"{len(header)} (a truncated or edited line; {short.size} in all)")
    if len(frame) != len(lines):
        raise refuse(f"it holds {len(frame)} rows where the file has {len(lines)} records")
    specs = frame[SPEC_COLUMN].astype(str).to_numpy()
    mine = specs == spec
    if not mine.any():
        found = sorted(set(specs))
        raise ValueError(f"cannot resume from {path}: it holds a sweep of a different "
                         f"spec ({', '.join(found) or 'none'}; this sweep is {spec}: other "
                         "designs, scenarios, model, parameters, weights, evaluator or "
                         "chunk size); delete it or choose another output file")
    if not mine.all():
        i = int(np.argmin(mine))
        raise refuse(f"line {lines[i]}: {SPEC_COLUMN} = {specs[i]!r} is not this sweep's "
                     f"({spec})")
    scenarios, X = expected["scenarios"], expected["designs"]
    names = Scenario.COLUMNS
    head = ["design", "scenario", *variables, *names]
    if header[:len(head)] != head or header[-1] != SPEC_COLUMN:
        raise refuse(f"line 1: the columns {header} are not those of this sweep (it "
                     f"starts with {', '.join(head)} and ends with {SPEC_COLUMN})")
    for c in header[:-1]:  # every column but road, road_class, start is a number
        if c in ("road", "road_class", "start"):
            continue
        raw = frame[c]
        num = pd.to_numeric(raw, errors="coerce")
        bad = np.flatnonzero(num.isna().to_numpy() & raw.notna().to_numpy())
        if bad.size:
            raise refuse(f"line {lines[bad[0]]}: {c} = {raw.iloc[bad[0]]!r} is not a number")
        frame[c] = num.astype(float)
    for c, size, what in (("design", len(X), "designs"),
                          ("scenario", len(scenarios), "scenarios")):
        v = frame[c].to_numpy(float)
        with np.errstate(invalid="ignore"):
            bad = np.flatnonzero(~((v == np.round(v)) & (v >= 0) & (v < size)))
        if bad.size:
            raise refuse(f"line {lines[bad[0]]}: {c} = {_py(frame[c].iloc[bad[0]])!r} is not "
                         f"one of this sweep's {size} {what} (0 to {size - 1})")
    d, sc = frame["design"].to_numpy(int), frame["scenario"].to_numpy(int)
    dup = np.flatnonzero(pd.Series(list(zip(sc, d))).duplicated().to_numpy())
    if dup.size:
        raise refuse(f"line {lines[dup[0]]}: design {d[dup[0]]} on scenario {sc[dup[0]]} "
                     "appears twice")
    table = [s.columns() for s in scenarios]
    for f in names:
        want = np.array([t[f] for t in table], dtype=object)[sc]
        got = frame[f].to_numpy()
        if f in ("road", "road_class", "start"):
            bad = np.flatnonzero([str(g) != w for g, w in zip(got, want)])
        else:
            bad = np.flatnonzero(got.astype(float) != want.astype(float))
        if bad.size:
            i = bad[0]
            raise refuse(f"line {lines[i]}: {f} = {_py(got[i])!r}, but scenario {sc[i]} of this "
                         f"sweep has {f} = {want[i]!r}")
    for j, v in enumerate(variables):
        got = frame[v].to_numpy(float)
        bad = np.flatnonzero(got != X[d, j])
        if bad.size:
            i = bad[0]
            raise refuse(f"line {lines[i]}: {v} = {_py(got[i])!r}, but design {d[i]} of this "
                         f"sweep has {v} = {float(X[d[i], j])!r}")
    frame = _typed(frame.drop(columns=SPEC_COLUMN), variables)
    size = expected["chunk_size"]
    keys = pd.DataFrame({"s": frame["scenario"].to_numpy(),
                         "c": frame["design"].to_numpy() // size})
    done = {}
    for key, idx in keys.groupby(["s", "c"], sort=True).indices.items():
        key = (int(key[0]), int(key[1]))
        idx = np.sort(idx)
        rows = frame.iloc[idx].reset_index(drop=True)
        want = expected["rows"].get(key)
        if want is None or not np.array_equal(rows["design"].to_numpy(),
                                              np.arange(key[1] * size, key[1] * size + want)):
            raise refuse(f"chunk {key} (lines {lines[idx[0]]}-{lines[idx[-1]]}) is "
                         "incomplete or not part of this sweep")
        done[key] = rows
    return done


