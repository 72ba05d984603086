"""One way to write an output file: whole or not at all.

Every file a study (or a sweep) writes goes through :func:`atomic`: the
content is written to a temporary file ``.<name>.<pid>.<random>.tmp`` in the
same folder, flushed to disk, and renamed over ``<name>`` (``os.replace``,
atomic on one file system). A full disk, an exception or a signal during the
write leaves the earlier file (or none) and no temporary file; a reader never
sees half a file. The process id in the name lets a later writer tell a
stale temporary file (its writer gone, e.g. killed with SIGKILL) from one
being written (:func:`design.sweep.store._remove_stale_temps`).
"""

import contextlib
import os
import tempfile
from pathlib import Path

__all__ = ["atomic", "write_atomic", "write_csv", "temp_prefix"]


def temp_prefix(path):
    """The start of the temporary files' names of ``path``: ``.<name>.``."""
    return f".{Path(path).name}."


@contextlib.contextmanager
def atomic(path, mode="w", encoding="utf-8"):
    """A file object whose content replaces ``path`` when the block ends without error.

    Parameters
    ----------
    path : str or path-like
        The file; its folder must exist.
    mode : {"w", "wb"}
        Text (``newline=""``: the lines are written as given) or binary.
    encoding : str
        Of text mode.

    Yields
    ------
    file object
        Open on the temporary file; on an exception (or a signal that
        raises) it is removed and ``path`` is left as it was.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"mode {mode!r}: choose 'w' (text) or 'wb' (binary)")
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f"{temp_prefix(path)}{os.getpid()}.",
                               suffix=".tmp")
    try:
        with os.fdopen(fd, mode, **({} if "b" in mode else {"newline": "",
                                                               "encoding": encoding})) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)  # the permissions of a file created by open()
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_atomic(path, data, encoding="utf-8"):
    """Write ``data`` (str or bytes) to ``path`` through :func:`atomic`; return ``path``."""
    with atomic(path, "wb" if isinstance(data, (bytes, bytearray)) else "w",
                encoding) as fh:
        fh.write(data)
    return path


def write_csv(frame, path, **options):
    """``frame.to_csv(path, **options)`` through :func:`atomic`; return ``path``."""
    with atomic(path) as fh:
        frame.to_csv(fh, **options)
    return path
