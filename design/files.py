"""How the project writes and reads its files: whole or not at all, one writer at a time.

* :func:`atomic` (and :func:`write_atomic`, :func:`write_csv`): one file. The
  content is written to a temporary file ``.<name>.<pid>.<random>.tmp`` in the
  same folder, flushed to disk, and renamed over ``<name>`` (``os.replace``,
  atomic on one file system). A full disk, an exception or a signal during
  the write leaves the earlier file (or none) and no temporary file; a reader
  never sees half a file. The process id in the name lets a later writer tell
  a stale temporary file (its writer gone, e.g. killed with SIGKILL) from one
  being written (:func:`design.sweep.store._remove_stale_temps`).
* :class:`OutputSet`: several files replaced as one, under a lock. Each is
  staged beside its target; nothing is replaced until the set is committed,
  after every check and all the work, and then all are replaced together (a
  signal meanwhile waits for the end, :func:`design.interrupts.deferred`;
  a process killed in the middle leaves a journal that the next holder of
  the lock completes). An exception or a signal before the commit leaves
  every earlier file as it was and removes what was staged.
* :class:`FileLock`: one writer at a time (:class:`FileBusy` for a second).
* :func:`read_text`: a text input, or a ValueError naming the file and the
  byte that is not UTF-8.
"""

import contextlib
import contextvars
import errno
import json
import os
import tempfile
from pathlib import Path

from design.interrupts import deferred

__all__ = ["atomic", "write_atomic", "write_csv", "temp_prefix", "FileBusy", "FileLock",
           "OutputSet", "read_text", "not_utf8"]


def temp_prefix(path):
    """The start of the temporary files' names of ``path``: ``.<name>.``."""
    return f".{Path(path).name}."


def _permissions(path):
    """Give ``path`` the permissions of a file created by ``open()``."""
    mask = os.umask(0)
    os.umask(mask)
    os.chmod(path, 0o666 & ~mask)


def _temp(path):
    """A new empty temporary file beside ``path`` (fd, name)."""
    return tempfile.mkstemp(dir=path.parent, prefix=f"{temp_prefix(path)}{os.getpid()}.",
                            suffix=".tmp")


def _open(fd, mode, encoding):
    return os.fdopen(fd, mode, **({} if "b" in mode else {"newline": "",
                                                         "encoding": encoding}))


@contextlib.contextmanager
def atomic(path, mode="w", encoding="utf-8", now=False):
    """A file object whose content replaces ``path`` when the block ends without error.

    Inside the block of an :class:`OutputSet` (in this thread) the content is
    staged into the set instead, and replaces ``path`` with the set's other
    files when the set is committed.

    Parameters
    ----------
    path : str or path-like
        The file; its folder must exist.
    mode : {"w", "wb"}
        Text (``newline=""``: the lines are written as given) or binary.
    encoding : str
        Of text mode.
    now : bool
        Replace ``path`` when the block ends even inside an output set (a
        checkpoint that must be on disk at once, a sweep's CSV).

    Yields
    ------
    file object
        Open on the temporary file; on an exception (or a signal that
        raises) it is removed and ``path`` is left as it was.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"mode {mode!r}: choose 'w' (text) or 'wb' (binary)")
    path = Path(path)
    outputs = None if now else _ACTIVE.get()
    if outputs is not None:
        with _open(os.open(outputs.path(path), os.O_WRONLY | os.O_TRUNC), mode,
                   encoding) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        return
    with _replacing(path, mode, encoding) as fh:
        yield fh


@contextlib.contextmanager
def _replacing(path, mode, encoding):
    """:func:`atomic` outside an output set: a temporary file beside ``path`` that
    replaces it when the block ends without error (also the set's own journal)."""
    fd, tmp = _temp(path)
    try:
        with _open(fd, mode, encoding) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        _permissions(tmp)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_atomic(path, data, encoding="utf-8", now=False):
    """Write ``data`` (str or bytes) to ``path`` through :func:`atomic`; return ``path``."""
    with atomic(path, "wb" if isinstance(data, (bytes, bytearray)) else "w",
                encoding, now) as fh:
        fh.write(data)
    return path


def write_csv(frame, path, **options):
    """``frame.to_csv(path, **options)`` through :func:`atomic`; return ``path``."""
    with atomic(path) as fh:
        frame.to_csv(fh, **options)
    return path


# ===================================================================== the lock

class FileBusy(ValueError):
    """A file is held by another running writer (its lock is taken)."""


_SHARED = contextvars.ContextVar("design_files_shared_locks", default=frozenset())
"""Locks an :class:`OutputSet` holds and lets the writers inside its block share
(per thread: a new thread starts without any)."""
_ACTIVE = contextvars.ContextVar("design_files_output_set", default=None)
"""The :class:`OutputSet` whose block this thread is in: :func:`atomic` stages into it."""


class FileLock:
    """An exclusive ``fcntl.flock`` on ``.<name>.lock`` beside ``path``.

    Taken without waiting: a second writer of the same file (in any process,
    or another thread of this one) gets ``busy`` at once, naming the file and
    the holder's process id. The operating system releases the lock when its
    process dies; the lock file is removed on release. Taking it completes
    (or undoes) what an :class:`OutputSet` of the same file left when its
    process was killed. Inside the block of an :class:`OutputSet` whose lock
    this is, the lock is shared (the sweep that writes the set's CSV). Where
    ``fcntl`` does not exist (Windows) there is no lock.

    Parameters
    ----------
    path : str or path-like
        The file written.
    busy : type
        The exception of a lock that is taken (a :class:`FileBusy`).
    writer : str
        What writes it, in the message (``"sweep"``: "another running sweep").
    shown : str, optional
        What is written, in the messages (default ``out = '<path>'``; a
        study's output set: its folder).
    """

    def __init__(self, path, busy=FileBusy, writer="run", shown=None):
        self.path = Path(path).resolve()
        shown = shown or f"out = {str(self.path)!r}"
        self.lock = self.path.parent / f".{self.path.name}.lock"
        self.fd = None
        if self.lock in _SHARED.get():
            return
        try:
            import fcntl
        except ImportError:  # no advisory locks on this platform
            return
        while True:
            try:
                fd = os.open(self.lock, os.O_RDWR | os.O_CREAT, 0o666)
            except OSError as exc:
                raise ValueError(f"{shown}: cannot create its lock file "
                                 f"{str(self.lock)!r} ({exc.strerror}): choose a folder "
                                 "you can write") from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                holder = os.read(fd, 64).decode(errors="replace").strip()
                os.close(fd)
                who = f"process {holder}" if holder.isdigit() else "another process"
                raise busy(
                    f"{shown} is being written by another running {writer} "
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
            raise ValueError(f"{shown}: cannot write its lock file "
                             f"{str(self.lock)!r} ({exc.strerror})") from None
        self.fd = fd
        _recover(_journal(self.path))

    def release(self):
        """Release the lock and remove its file (a shared lock: nothing)."""
        if self.fd is not None:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(self.lock)  # still holding it: nobody else has it open locked
            os.close(self.fd)
            self.fd = None


# ================================================================ output sets

def _journal(path):
    """The journal of the output set locked by ``path``: ``.<name>.replace``."""
    return path.parent / f".{path.name}.replace"


def _recover(journal):
    """Finish the replacement a killed process left (``commit``: every staged file
    that is still there replaces its target) or undo it (``staged``: the staged
    files are removed); then remove the journal. Called with the lock held."""
    try:
        record = json.loads(journal.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return
    for staged, target in record.get("files", []):
        if record.get("state") == "commit":
            with contextlib.suppress(FileNotFoundError):
                os.replace(staged, target)
        else:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(staged)
    with contextlib.suppress(FileNotFoundError):
        journal.unlink()


class OutputSet:
    """Files written together and replaced as one, under the lock of the first.

    ::

        with OutputSet(folder / "sweep.csv") as out:   # locked: FileBusy if taken
            ...                                         # every check, all the work
            report.write_json(folder / "sweep.json", record)   # staged, not replaced
            figures.save(fig, folder / "sweep.png")            # staged too
        # here all of them replace the earlier files at once

    Inside the block every file written through :func:`atomic` (so every
    table, figure and JSON of the studies) is *staged*: written to
    ``.<name>.<pid>.<random>.tmp<suffix>`` beside it, nothing replaced. A
    file not written in the block is left as it is. When the block ends
    without error the set is committed: every staged file replaces its
    target (``os.replace``, in the order staged) with SIGINT, SIGTERM and
    SIGHUP held until the last (:func:`design.interrupts.deferred`). An
    exception or a signal in the block removes what was staged and replaces
    nothing. A journal ``.<name>.replace`` beside the first file records the
    staged files as they are made and the commit before it starts, so the
    next holder of the lock (:class:`FileLock`) finishes a commit that a
    killed process (or an error between two replacements) left half done, or
    removes the staged files of one that never committed. A set opened inside another's block joins it (its files
    are replaced with the outer set's).

    Parameters
    ----------
    path : str or path-like
        The set's first file, whose lock ``.<name>.lock`` is the set's.
    busy, writer, shown
        As for :class:`FileLock`.
    """

    def __init__(self, path, busy=FileBusy, writer="run", shown=None):
        self.first = Path(path)
        self.journal = _journal(Path(path).resolve())
        self.staged = {}
        self.lock = FileLock(path, busy, writer, shown)
        self._tokens = None
        self.after = []
        """Calls made once the set is committed, its lock still held (what reads the
        outputs back, e.g. a page of them); an inner set hands them to its outer one."""

    def path(self, target):
        """The staged file of ``target`` (made now, empty, the suffix of ``target``):
        give it to a writer that needs a file name; it replaces ``target`` at
        the commit.

        Parameters
        ----------
        target : str or path-like
            The file to replace; its folder must exist.

        Returns
        -------
        pathlib.Path
        """
        target = Path(target).resolve()
        if target not in self.staged:
            fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f"{temp_prefix(target)}"
                                       f"{os.getpid()}.", suffix=f".tmp{target.suffix}")
            os.close(fd)
            _permissions(tmp)
            self.staged[target] = Path(tmp)
            self._record("staged")
        return self.staged[target]

    def current(self, target):
        """What a reader of ``target`` should open in the block: its staged file
        if it has one, else ``target``.

        Parameters
        ----------
        target : str or path-like
        """
        return self.staged.get(Path(target).resolve(), Path(target))

    def _record(self, state):
        with _replacing(self.journal, "w", "utf-8") as fh:  # bookkeeping, not an output
            fh.write(json.dumps({"pid": os.getpid(), "state": state,
                                 "files": [[str(s), str(t)] for t, s in self.staged.items()]}))

    def commit(self):
        """Replace every staged file's target, as one (see the class docstring)."""
        if not self.staged:
            return
        for target in self.staged:  # what would stop os.replace half way: refuse it first
            if target.is_dir():
                raise IsADirectoryError(errno.EISDIR, "a folder is in the way of an output",
                                        str(target))
        for tmp in self.staged.values():  # on disk before any target is replaced
            fd = os.open(tmp, os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
        with deferred():
            self._record("commit")
            done = 0
            try:
                for target, tmp in self.staged.items():
                    os.replace(tmp, target)
                    done += 1
            except BaseException:
                if done:  # half replaced: the journal stays, the next holder completes it
                    self.staged = {}
                raise
            for folder in {t.parent for t in self.staged}:
                _fsync_folder(folder)
            self.staged = {}
            with contextlib.suppress(FileNotFoundError):
                self.journal.unlink()

    def abort(self):
        """Remove the staged files and the journal; replace nothing (after a commit
        that failed half way there is nothing staged: its journal stays)."""
        if not self.staged:
            return
        for tmp in self.staged.values():
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
        self.staged = {}
        with contextlib.suppress(FileNotFoundError):
            self.journal.unlink()

    def __enter__(self):
        self._outer = _ACTIVE.get()
        self._tokens = (_SHARED.set(_SHARED.get() | {self.lock.lock}), _ACTIVE.set(self))
        return self

    def __exit__(self, kind, value, tb):
        try:
            _ACTIVE.reset(self._tokens[1])
            _SHARED.reset(self._tokens[0])
            if kind is not None:
                self.abort()
            elif self._outer is not None:  # replaced with the outer set's files
                for target, tmp in self.staged.items():
                    earlier = self._outer.staged.pop(target, None)
                    if earlier is not None:  # the inner set's is the later content
                        with contextlib.suppress(FileNotFoundError):
                            os.unlink(earlier)
                    self._outer.staged[target] = tmp
                self._outer._record("staged")
                self._outer.after.extend(self.after)
                self.staged = {}
                with contextlib.suppress(FileNotFoundError):
                    self.journal.unlink()
            else:
                self.commit()
                for call in self.after:  # written at once (no set is active), still locked
                    call()
        except BaseException:
            self.abort()
            raise
        finally:
            self.lock.release()
        return False


def _fsync_folder(folder):
    """Make the renames in ``folder`` durable (where the system allows it)."""
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


# ==================================================================== reading

def not_utf8(path, exc):
    """The ValueError of a file that is not UTF-8 text: its name, the byte and where.

    Parameters
    ----------
    path : str or path-like
    exc : UnicodeDecodeError
    """
    byte = exc.object[exc.start:exc.start + 1].hex() if exc.object else "?"
    return ValueError(f"{path}: not UTF-8 text (byte 0x{byte} at position {exc.start}): "
                      "save it as UTF-8")


def read_text(path):
    """The text of a UTF-8 file, or a ValueError naming it and the byte that is not.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    str
    """
    try:
        return Path(path).read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise not_utf8(path, exc) from None
