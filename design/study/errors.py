"""The exit codes of a study and the two errors a study raises on purpose.

* :data:`USAGE_ERROR` (2): bad input, a :class:`UsageError` (a combination of
  flags argparse cannot check) or a ``ValueError`` of the library;
* :data:`STUDY_FAILED` (1): the study ran but has no result worth writing, a
  :class:`StudyError`;

:func:`design.study.entry.run_main` turns each into one line on stderr and its
code; :func:`one_line` is how every message is made one line.
"""

__all__ = ["USAGE_ERROR", "STUDY_FAILED", "UsageError", "StudyError", "one_line"]


USAGE_ERROR = 2
"""Exit code of a bad command line (as argparse uses)."""


STUDY_FAILED = 1
"""Exit code of a study that ran but produced no finite result."""


class UsageError(ValueError):
    """A bad combination of arguments, found after parsing."""


class StudyError(RuntimeError):
    """The study ran, but its results are meaningless (no finite cost): exit 1."""


def one_line(text):
    """``text`` with every run of whitespace (newlines too) made one space."""
    return " ".join(str(text).split())
