"""Where a study writes: its output folder and the files its flags name, checked before any work.

:func:`output_dir` (``--out DIR``, by default :func:`results_folder`: the
project's ``results/`` in a checkout, ``./results`` when installed),
:func:`output_file` and :func:`check_writable` (a file a flag names). Each
refuses a place it cannot write with a
:class:`~design.study.errors.UsageError`.
"""

from pathlib import Path

from design.study.errors import UsageError

__all__ = ["results_folder", "output_dir", "output_file", "check_writable"]


def results_folder(default):
    """The default output folder of a study: ``default`` (``results/`` of the
    project) in a source checkout, ``./results`` in the current folder for a
    ``results/`` outside one; any other folder as given.

    A study installed as a package (``pip install .``) lies in
    ``site-packages``, where ``<its parent>/results`` is no place to write; a
    checkout is recognised by the ``pyproject.toml`` beside ``default``.

    Parameters
    ----------
    default : str or path-like
        The study's ``results/``, ``<project>/results``.

    Returns
    -------
    pathlib.Path
    """
    default = Path(default)
    installed = default.name == "results" and not (default.parent / "pyproject.toml").is_file()
    return Path("results") if installed else default


def output_dir(path, default, flag="--out"):
    """The output folder ``path`` (or, when ``--out`` is not given,
    :func:`results_folder` of ``default``, the study's own ``results/``),
    created and checked writable now.

    A probe file is created and removed, so that an unwritable folder, a file
    in its place or a name the file system refuses is reported before any
    work, as a :class:`UsageError`.

    Parameters
    ----------
    path : str or path-like or None
        The value of ``--out``; None when the flag was not given.
    default : str or path-like
        The folder used when ``path`` is None.
    flag : str
        The flag named in the messages.

    Returns
    -------
    pathlib.Path
        The folder, existing and writable (with its parents created).
    """
    import tempfile
    if path is not None and not str(path).strip():
        raise UsageError(f"{flag} {str(path)!r}: an empty folder name (it would write into "
                         f"the current folder); name the folder, e.g. {flag} .")
    folder = Path(path) if path is not None else results_folder(default)
    shown = f"{flag} {path}" if path is not None else f"output folder {folder}"
    try:
        if folder.exists() and not folder.is_dir():
            raise UsageError(f"{shown}: exists and is not a folder")
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".probe"):
            pass
    except OSError as exc:
        raise UsageError(f"{shown}: cannot write there ({exc.strerror or exc}); choose a "
                         "writable folder") from None
    return folder


def output_file(text, flag, suffix, why=""):
    """The file ``text`` that ``flag`` names, checked now: its name ends in
    ``suffix`` (``why`` says why, after it), its folder exists and it can be
    written (:func:`check_writable`); UsageError otherwise.

    Parameters
    ----------
    text : str
        The flag's value, a file path.
    flag : str
        The flag, named in the messages (e.g. ``--plot``).
    suffix : str
        The required extension, lower case with its dot (e.g. ``.png``); the
        file name's extension is compared case-insensitively.
    why : str
        Appended to the message of a wrong extension (start it with a space).

    Returns
    -------
    pathlib.Path
        The file (not created: a probe of a new file is removed again).
    """
    path = Path(text)
    if path.suffix.lower() != suffix:
        raise UsageError(f"{flag} {text}: the file name must end in {suffix}{why}")
    if not path.parent.is_dir():
        raise UsageError(f"{flag} {text}: folder {str(path.parent)!r} does not exist")
    return check_writable(path, flag)


def check_writable(path, flag):
    """``path``, or UsageError unless it can be created (removed again if new)."""
    existed = path.exists()
    try:
        with open(path, "a"):
            pass
    except OSError as exc:
        raise UsageError(f"{flag} {path}: cannot write there ({exc.strerror or exc})") from None
    if not existed:
        path.unlink()
    return path
