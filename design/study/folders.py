"""Where a study writes: its output folder and the files its flags name, checked before any
work and, within a run (:func:`study_outputs`), locked for it.

:func:`output_dir` (``--out DIR``, by default :func:`results_folder`: the
project's ``results/`` in a checkout, ``./results`` when installed),
:func:`output_file` and :func:`check_writable` (a file a flag names). Each
refuses a place it cannot write with a
:class:`~design.study.errors.UsageError`.
"""

import contextlib
import contextvars
from pathlib import Path

from design import files

from design.study.errors import UsageError

__all__ = ["results_folder", "output_dir", "output_file", "check_writable", "study_outputs",
           "held", "after_outputs"]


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
    made = [d for d in (folder, *folder.parents) if not d.exists()]  # deepest first
    try:
        if folder.exists() and not folder.is_dir():
            raise UsageError(f"{shown}: exists and is not a folder")
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".probe"):
            pass
    except OSError as exc:
        raise UsageError(f"{shown}: cannot write there ({exc.strerror or exc}); choose a "
                         "writable folder") from None
    _take(folder, folder.resolve(), shown, made, in_folder=True)
    return folder


def _take(path, key, shown, made=(), in_folder=False):
    """Within :func:`study_outputs`: the run's :class:`design.files.OutputSet` on
    ``path`` (``in_folder``: on ``path/<study>``, the study's set in a folder), once
    per ``key``; the folders ``made`` are the run's, removed if it does not finish."""
    run = _RUN.get()
    if run is not None:  # the study's files here: locked, replaced as one
        study, stack, held, after, created = run
        created.extend(made)
        if key not in held:
            path = path / study if in_folder else path
            first = not held
            outputs = stack.enter_context(files.OutputSet(path, writer=study, shown=shown))
            if first:  # the run's outermost set: what reads its outputs back, under its lock
                outputs.after = after
            held.add(key)


_RUN = contextvars.ContextVar("design_study_run", default=None)


@contextlib.contextmanager
def study_outputs(study):
    """The run of the study ``study``: its outputs locked and replaced as one.

    Every folder the run asks for with :func:`output_dir` is taken for the
    study: a :class:`design.files.OutputSet` on ``<folder>/<study>`` (lock
    ``.<study>.lock``), so a second run of the same study into the same
    folder is refused at once (a :class:`design.files.FileBusy`, exit 2)
    naming the process that writes it, and every file the run writes there
    through the one writer is staged and replaces the earlier ones only when
    the run ends without error. An error, a refusal or a signal leaves the
    folder as it was: a folder the run created (it holds the lock meanwhile)
    is removed again, with the parents it created, where it is still empty.
    :func:`design.study.entry.run_main` runs every study in it.

    Parameters
    ----------
    study : str
        The study's name (its parser's ``prog``, e.g. ``networks.py``).
    """
    after, created, held = [], [], set()
    committed = False
    try:
        with contextlib.ExitStack() as stack:
            token = _RUN.set((study, stack, held, after, created))
            try:
                yield
            finally:
                _RUN.reset(token)
        committed = True
    finally:
        if not committed:  # refused, failed or stopped: no folder of its own left behind
            for folder in created:  # deepest first; a folder another writer uses is not empty
                with contextlib.suppress(OSError):
                    folder.rmdir()
    if not held:  # no set: what reads the outputs back, now (with a set: its after calls)
        for call in after:
            call()


def held(folder):
    """Whether the running study holds ``folder``'s outputs (:func:`output_dir`
    within :func:`study_outputs`): what it writes there is staged until the run ends.

    Parameters
    ----------
    folder : str or path-like
    """
    run = _RUN.get()
    return run is not None and Path(folder).resolve() in run[2]


def after_outputs(call, *args):
    """Call ``call(*args)`` once the run's outputs are in place: at the end of
    :func:`study_outputs` when it ends without error (its sets replaced), or now
    outside a run. For what reads the outputs back from their folder, such as
    the HTML page (:func:`design.study.html.write`).

    Parameters
    ----------
    call : callable
    *args
        Its arguments.
    """
    run = _RUN.get()
    if run is None:
        call(*args)
    else:
        run[3].append(lambda: call(*args))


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
        Within :func:`study_outputs` it is the first file of a set of the run,
        locked (``.<name>.lock`` beside it: a second run writing the same file
        is refused at once) and replaced, with what else the run writes
        beside it, when the run ends without error.
    """
    path = Path(text)
    if path.suffix.lower() != suffix:
        raise UsageError(f"{flag} {text}: the file name must end in {suffix}{why}")
    if not path.parent.is_dir():
        raise UsageError(f"{flag} {text}: folder {str(path.parent)!r} does not exist")
    check_writable(path, flag)
    _take(path, path.resolve(), f"{flag} {text}")
    return path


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
