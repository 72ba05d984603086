"""Just-in-time compilation of CasADi Functions with the system C compiler.

The time-domain evaluator is a loop over tens of thousands of samples;
compiled, it runs about an order of magnitude faster than CasADi's virtual
machine. Compilation needs a C compiler (``gcc``, ``cc`` or ``clang`` on PATH);
without one the Function runs in the virtual machine and a
``RuntimeWarning`` says so, once per process. Set ``SUSPENSION_JIT=0`` to
switch compilation off (and the warning with it).

:func:`compile_library` builds a C source into a shared library loaded with
``ctypes`` (the linear fast path, :mod:`design.evaluate.linear_kernel`), cached per
process by source. :func:`compile_function` generates a Function's C code
(``casadi.CodeGenerator``), builds it the same way and loads it with
``casadi.external`` (the same code and flags as CasADi's own jit: the same
floats, tested).

Every build runs in a temporary folder ``<prefix><pid>_*`` that is removed as soon
as the library is loaded, with the compiler as a child process of ours: an
interrupt (Ctrl-C, SIGTERM through the studies' handler) stops it at once and
kills the compiler; the folder of a process that was killed outright (SIGKILL)
is removed by the next build of any process (:func:`process_alive`).

A build still running after :data:`SLOW_BUILD` seconds says so: an INFO record
``compiling <what> with <cc> ...`` of the module logger (and ``compiled ... in
N s`` when done); the library adds no handler, the studies show it on stderr
(``design.study.cli.run_main``, silenced by ``--quiet``).
"""

import ctypes
import functools
import hashlib
import logging
import os
import shutil
import subprocess
import tempfile
import threading
import time
import warnings

import casadi as ca

__all__ = ["compiler", "warn_no_compiler", "compile_function", "compile_library", "FLAGS",
           "COMPILERS", "process_alive", "SLOW_BUILD"]

logger = logging.getLogger(__name__)

FLAGS = ("-O3", "-march=native")
"""Optimisation flags of every compilation."""

COMPILERS = ("gcc", "cc", "clang")
"""The C compilers looked for on PATH, in this order."""

SLOW_BUILD = 2.0
"""Seconds after which a build still running is logged (INFO) as it goes on."""

PREFIXES = ("casadi_jit_", "suspension_kernel_")
"""Name prefixes of the build folders (followed by the builder's process id)."""

_LIBRARIES = {}
_LOCK = threading.Lock()
_WARNED = False


def compiler():
    """The C compiler found on PATH, or None."""
    if os.environ.get("SUSPENSION_JIT", "1") == "0":
        return None
    return _which(os.environ.get("PATH", ""))


@functools.lru_cache(maxsize=8)
def _which(path):
    for name in COMPILERS:
        if shutil.which(name, path=path):
            return name
    return None


def _no_compiler_message():
    return (f"no C compiler found on PATH (looked for {', '.join(COMPILERS)}): CasADi "
            "Functions run in its virtual machine, so simulations and optimisations are "
            "slower; install one of them, or set SUSPENSION_JIT=0 to run without "
            "compilation and silence this warning")


def warn_no_compiler():
    """Warn (``RuntimeWarning``, once per process) that compilation is wanted
    (``SUSPENSION_JIT`` is not ``0``) but no C compiler is on PATH; True if
    that is the case."""
    global _WARNED
    if os.environ.get("SUSPENSION_JIT", "1") == "0" or compiler() is not None:
        return False
    if not _WARNED:
        _WARNED = True
        warnings.warn(_no_compiler_message(), RuntimeWarning, stacklevel=3)
    return True


def compile_function(f, jit=None):
    """Return ``f`` compiled (``jit=True``/None with a compiler) or as is.

    Parameters
    ----------
    f : casadi.Function
    jit : bool or None
        None: compile when a compiler is available (without one, warn once
        per process unless ``SUSPENSION_JIT=0``, see :func:`warn_no_compiler`);
        True: compile (warn and fall back when there is none); False: never.
    """
    if jit is False:
        return f
    cc = compiler()
    if cc is None:
        if jit is None:
            warn_no_compiler()
        else:
            warnings.warn(_no_compiler_message() if os.environ.get("SUSPENSION_JIT", "1")
                          != "0" else "jit=True but SUSPENSION_JIT=0 switches compilation "
                          "off: the Function runs in CasADi's virtual machine",
                          RuntimeWarning, stacklevel=2)
        return f
    names_in = [f.name_in(i) for i in range(f.n_in())]
    names_out = [f.name_out(i) for i in range(f.n_out())]
    sym = [ca.MX.sym(n, f.sparsity_in(i)) for i, n in enumerate(names_in)]
    g = ca.Function(f.name() + "_jit", sym, f.call(sym), names_in, names_out)
    with _build_folder(PREFIXES[0]) as folder:
        generator = ca.CodeGenerator(g.name() + ".c")
        generator.add(g)
        generator.generate(folder + os.sep)
        so_file = os.path.join(folder, g.name() + ".so")
        _build(cc, [os.path.join(folder, g.name() + ".c")], so_file, (), (), f"CasADi's "
               f"{f.name()} (generated C)")
        return ca.external(g.name(), so_file)   # loaded: the file can go


def compile_library(source, flags=(), libs=(), what="a kernel"):
    """Compile C ``source`` into a shared library and load it (cached per process).

    Parameters
    ----------
    source : str
        C99 source.
    flags : sequence of str
        Compiler flags after :data:`FLAGS` (e.g. ``-ffp-contract=fast``).
    libs : sequence of str
        Libraries to link after ``-lm`` (e.g. ``-lmvec``).
    what : str
        The library, named in the progress record of a slow build and in the
        error of a failed one.

    Returns
    -------
    ctypes.CDLL

    Raises
    ------
    RuntimeError
        No compiler, or the compilation failed (with the compiler's message).
    """
    flags, libs = tuple(flags), tuple(libs)
    key = hashlib.sha256((" ".join(flags + libs) + "\n" + source).encode()).hexdigest()
    with _LOCK:
        if key in _LIBRARIES:
            return _LIBRARIES[key]
        cc = compiler()
        if cc is None:
            raise RuntimeError("compilation is switched off (SUSPENSION_JIT=0): unset it"
                               if os.environ.get("SUSPENSION_JIT", "1") == "0"
                               else f"no C compiler found on PATH (looked for "
                               f"{', '.join(COMPILERS)}): install one of them")
        with _build_folder(PREFIXES[1]) as folder:
            c_file = os.path.join(folder, "kernel.c")
            so_file = os.path.join(folder, "kernel.so")
            with open(c_file, "w") as fh:
                fh.write(source)
            _build(cc, [c_file], so_file, ("-std=c99", *flags), libs,
                   f"{what} ({len(source.splitlines())} lines of C)")
            lib = ctypes.CDLL(so_file)   # mapped in memory: the file can be removed
        _LIBRARIES[key] = lib
        return lib


def process_alive(pid):
    """True when process ``pid`` exists on this machine.

    Parameters
    ----------
    pid : int
    """
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # e.g. PermissionError: it exists, owned by another user
        pass
    return True


def _build_folder(prefix):
    """A temporary build folder ``<prefix><pid>_*``, after removing those of dead processes."""
    tmp = tempfile.gettempdir()
    try:
        names = os.listdir(tmp)
    except OSError:
        names = []
    for name in names:
        if not name.startswith(PREFIXES):
            continue
        pid = name[len(next(x for x in PREFIXES if name.startswith(x))):].split("_", 1)[0]
        if pid.isdigit() and not process_alive(int(pid)):
            shutil.rmtree(os.path.join(tmp, name), ignore_errors=True)
    return tempfile.TemporaryDirectory(prefix=f"{prefix}{os.getpid()}_")


def _build(cc, sources, so_file, flags, libs, what):
    """Compile ``sources`` into ``so_file`` with the compiler as our child process: an
    exception here (an interrupt included) kills it before it propagates."""
    cmd = [cc, *FLAGS, *flags, "-shared", "-fPIC", *sources, "-o", so_file, "-lm", *libs]
    env = {**os.environ, "TMPDIR": os.path.dirname(so_file)}  # its own temporary files too
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env)
    t0 = time.perf_counter()
    try:
        try:
            _, err = proc.communicate(timeout=SLOW_BUILD)
            slow = False
        except subprocess.TimeoutExpired:  # still compiling: say what
            slow = True
            logger.info("compiling %s with %s ...", what, cc)
            _, err = proc.communicate()
    except BaseException:
        proc.terminate()  # the compiler removes its files on SIGTERM; kill it if it lingers
        try:
            proc.wait(timeout=2)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        raise
    if proc.returncode != 0:
        raise RuntimeError(f"{cc} failed to compile {what}: {err.strip()}")
    if slow:
        logger.info("compiled %s in %.1f s", what, time.perf_counter() - t0)
