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

**The compile cache.** A built library is kept on disk, in
:func:`cache_folder` (``$XDG_CACHE_HOME/suspension-design/jit``, by default
``~/.cache/suspension-design/jit``; ``SUSPENSION_JIT_CACHE=<folder>`` puts it
elsewhere, ``SUSPENSION_JIT_CACHE=0`` switches it off), so that the next
process (a study's next run, a test's subprocess) loads it instead of
compiling again. An entry is named by the SHA-256 of everything that makes
the library: the C code, the compiler's identity (its ``--version`` and what
it makes of :data:`FLAGS` on this CPU, ``-###``), the flags, the libraries
and CasADi's version. It is written under a temporary name and renamed into
place (atomic), so that a process never loads a partly written library;
processes building the same entry at once take turns (a lock file beside it),
the second loading what the first built. An entry that fails to load is
removed and built again. Stale entries go (:func:`clean_cache`, after each new
entry): those unused for :data:`CACHE_DAYS` days, then the least recently
used until the folder holds at most :data:`CACHE_BYTES`.

Every build runs in a temporary folder ``<prefix><pid>_*`` that is removed as soon
as the library is loaded, with the compiler as a child process of ours in a
process group of its own: an interrupt (Ctrl-C, SIGTERM through the studies'
handler) stops it at once and kills the whole group (the driver and the
compiler proper, ``cc1``, which outlives a driver that is only terminated);
an interrupt that arrives while the compiler is being started is held until
it has started, then handled the same way. The folder of a process that was
killed outright (SIGKILL) is removed by the next build of any process
(:func:`process_alive`).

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
import selectors
import shutil
import signal
import subprocess
import tempfile
import threading
import time
import warnings

import casadi as ca

try:
    import fcntl
except ImportError:  # not POSIX: no lock, the atomic rename alone keeps entries whole
    fcntl = None

__all__ = ["compiler", "warn_no_compiler", "compile_function", "compile_library", "FLAGS",
           "COMPILERS", "process_alive", "SLOW_BUILD", "cache_folder", "clean_cache",
           "CACHE_DAYS", "CACHE_BYTES"]

logger = logging.getLogger(__name__)

FLAGS = ("-O3", "-march=native")
"""Optimisation flags of every compilation."""

COMPILERS = ("gcc", "cc", "clang")
"""The C compilers looked for on PATH, in this order."""

SLOW_BUILD = 2.0
"""Seconds after which a build still running is logged (INFO) as it goes on."""

PREFIXES = ("casadi_jit_", "suspension_kernel_")
"""Name prefixes of the build folders (followed by the builder's process id)."""

CACHE_DAYS = 30
"""An entry of the compile cache not used for this many days is removed."""

CACHE_BYTES = 256 * 2 ** 20
"""The compile cache's size limit: past it, the least recently used entries go."""

CACHE_VERSION = 1
"""The layout of a cache entry; part of every key."""

_LIBRARIES = {}
_LOCK = threading.Lock()
_WARNED = False
_HELD = (signal.SIGINT, signal.SIGTERM)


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


def cache_folder():
    """The folder of the compile cache, or None when ``SUSPENSION_JIT_CACHE=0``.

    ``SUSPENSION_JIT_CACHE`` when set (to a folder), else
    ``suspension-design/jit`` in ``XDG_CACHE_HOME`` (by default ``~/.cache``).
    """
    where = os.environ.get("SUSPENSION_JIT_CACHE", "")
    if where == "0":
        return None
    if where:
        return os.path.abspath(os.path.expanduser(where))
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "suspension-design", "jit")


@functools.lru_cache(maxsize=8)
def _identity(cc, path):
    """What names the compiler ``cc`` (found on ``path``) in a cache key: where it is,
    its ``--version`` and the commands that :data:`FLAGS` make on this CPU (``-###``,
    ``-march=native`` resolved; ``-S`` to a named output, so no temporary's name)."""
    exe = shutil.which(cc, path=path) or cc
    parts = [os.path.realpath(exe)]
    for args in (["--version"], ["-###", *FLAGS, "-x", "c", "-S", os.devnull, "-o", os.devnull]):
        try:
            res = subprocess.run([exe, *args], capture_output=True, text=True, timeout=60,
                                 stdin=subprocess.DEVNULL)
            parts.append(res.stdout + res.stderr)
        except (OSError, subprocess.SubprocessError) as exc:
            parts.append(repr(exc))
    return "\n".join(parts)


def _cache_key(cc, code, flags, libs):
    """The SHA-256 naming the library built from ``code`` with ``flags`` and ``libs``."""
    text = "\n".join([f"format {CACHE_VERSION}", f"casadi {ca.__version__}",
                      _identity(cc, os.environ.get("PATH", "")), " ".join(FLAGS + flags),
                      " ".join(libs), code])
    return hashlib.sha256(text.encode()).hexdigest()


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
        c_file = os.path.join(folder, g.name() + ".c")
        with open(c_file) as fh:
            code = fh.read()
        return _cached(cc, code, (), (), lambda so: _build(
            cc, [c_file], so, (), (), f"CasADi's {f.name()} (generated C)"),
            lambda so: ca.external(g.name(), so), folder)  # loaded: the file can go


def compile_library(source, flags=(), libs=(), what="a kernel"):
    """Compile C ``source`` into a shared library and load it (cached per process
    and on disk, see the module's docstring).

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

            def build(so_file):
                with open(c_file, "w") as fh:
                    fh.write(source)
                _build(cc, [c_file], so_file, ("-std=c99", *flags), libs,
                       f"{what} ({len(source.splitlines())} lines of C)")

            # mapped in memory once loaded: the file can be removed
            lib = _cached(cc, source, ("-std=c99", *flags), libs, build, ctypes.CDLL, folder)
        _LIBRARIES[key] = lib
        return lib


def _cached(cc, code, flags, libs, build, load, folder):
    """``load(file)`` of the library built from ``code``: the cache's entry when there
    is one, else ``build(file)`` into ``folder`` and the result put into the cache."""
    cache = cache_folder()
    own = os.path.join(folder, "library.so")
    if cache is None:
        build(own)
        return load(own)
    key = _cache_key(cc, code, tuple(flags), tuple(libs))
    entry = os.path.join(cache, key + ".so")
    try:
        os.makedirs(cache, exist_ok=True)
        lock = open(os.path.join(cache, key + ".lock"), "a")
    except OSError as exc:  # a cache that cannot be written: build as without one
        logger.debug("compile cache %s not used: %s", cache, exc)
        build(own)
        return load(own)
    with lock:
        if fcntl is not None:
            fcntl.flock(lock, fcntl.LOCK_EX)  # another process building it: wait for it
        if os.path.exists(entry):
            try:
                lib = load(entry)
            except (OSError, RuntimeError) as exc:  # a damaged entry: build it again
                logger.debug("compile cache entry %s not loaded (%s): rebuilt", entry, exc)
            else:
                _touch(entry)
                return lib
        build(own)
        lib = load(own)
        try:
            tmp = os.path.join(cache, f".{key}.{os.getpid()}.tmp")
            shutil.copyfile(own, tmp)
            os.replace(tmp, entry)  # atomic: a reader sees no entry or a whole one
        except OSError as exc:
            logger.debug("compile cache entry %s not written: %s", entry, exc)
    clean_cache(cache)
    return lib


def _touch(path):
    """Mark a cache entry as used now (its modification time)."""
    try:
        os.utime(path)
    except OSError:
        pass


def clean_cache(folder=None, days=None, size=None):
    """Remove the stale entries of the compile cache.

    First the entries (``.so`` and their lock files) not used for ``days`` days,
    and temporary files of writers that stopped an hour ago or more; then, while
    the entries add up to more than ``size`` bytes, the least recently used.

    Parameters
    ----------
    folder : str, optional
        Default :func:`cache_folder` (nothing to do when the cache is off).
    days : float, optional
        Default :data:`CACHE_DAYS`.
    size : int, optional
        Default :data:`CACHE_BYTES`.
    """
    folder = cache_folder() if folder is None else folder
    if folder is None:
        return
    days = CACHE_DAYS if days is None else days
    size = CACHE_BYTES if size is None else size
    now = time.time()
    entries = []
    try:
        names = os.listdir(folder)
    except OSError:
        return
    for name in names:
        path = os.path.join(folder, name)
        try:
            st = os.stat(path)
        except OSError:
            continue
        age = now - st.st_mtime
        if name.endswith(".tmp") and age > 3600:
            _remove(path)
        elif name.endswith(".so"):
            if age > days * 86400:
                _remove(path)
                _remove(path[:-3] + ".lock")
            else:
                entries.append((st.st_mtime, st.st_size, path))
        elif name.endswith(".lock") and age > days * 86400 and not os.path.exists(
                path[:-5] + ".so"):
            _remove(path)
    total = sum(e[1] for e in entries)
    for _, nbytes, path in sorted(entries):
        if total <= size:
            break
        _remove(path)
        total -= nbytes


def _remove(path):
    try:
        os.remove(path)
    except OSError:
        pass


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


class _Held:
    """Hold SIGINT and SIGTERM while the block runs (in the main thread, where Python
    handles signals, for those with a Python handler): one that arrives meanwhile is
    recorded and raised again, to its own handler, when the block ends."""

    def __enter__(self):
        self.old, self.got = {}, []
        if threading.current_thread() is threading.main_thread():
            for sig in _HELD:
                handler = signal.getsignal(sig)
                if callable(handler):
                    self.old[sig] = signal.signal(sig, lambda n, _: self.got.append(n))
        return self

    def __exit__(self, *exc):
        for sig, handler in self.old.items():
            signal.signal(sig, handler)
        for sig in self.got:
            signal.raise_signal(sig)


def _spawn(cmd, env, out_fd):
    """Start ``cmd`` in a new session (its own process group) with its output on
    ``out_fd``; its process id."""
    exe = shutil.which(cmd[0], path=env.get("PATH")) or cmd[0]
    actions = [(os.POSIX_SPAWN_OPEN, 0, os.devnull, os.O_RDONLY, 0),
               (os.POSIX_SPAWN_DUP2, out_fd, 1), (os.POSIX_SPAWN_DUP2, out_fd, 2)]
    return os.posix_spawn(exe, cmd, env, file_actions=actions, setsid=True)


def _stop(pid):
    """Terminate the process group ``pid`` (the compiler and its own children) and reap
    its leader: SIGTERM (the compiler removes its files), SIGKILL after 2 s."""
    try:
        os.killpg(pid, signal.SIGTERM)
    except ProcessLookupError:
        pass
    deadline = time.monotonic() + 2.0
    while time.monotonic() < deadline:
        try:
            if os.waitpid(pid, os.WNOHANG)[0]:
                break
        except ChildProcessError:  # reaped already
            break
        time.sleep(0.01)
    try:
        os.killpg(pid, signal.SIGKILL)  # whatever of the group is left
    except ProcessLookupError:
        pass
    try:
        os.waitpid(pid, 0)
    except ChildProcessError:
        pass


def _build(cc, sources, so_file, flags, libs, what):
    """Compile ``sources`` into ``so_file`` with the compiler as our child process, in
    a process group of its own: an exception here (an interrupt included, also one
    that arrives while the compiler starts) kills the group before it propagates."""
    cmd = [cc, *FLAGS, *flags, "-shared", "-fPIC", *sources, "-o", so_file, "-lm", *libs]
    env = {**os.environ, "TMPDIR": os.path.dirname(so_file)}  # its own temporary files too
    pid = None
    read_fd, write_fd = os.pipe()
    t0 = time.perf_counter()
    slow, chunks = False, []
    try:
        with _Held():  # no interrupt lost between the start and the try: held
            try:
                pid = _spawn(cmd, env, write_fd)
            finally:
                os.close(write_fd)
        with selectors.DefaultSelector() as sel:
            sel.register(read_fd, selectors.EVENT_READ)
            while True:
                if not sel.select(None if slow else max(0.0, t0 + SLOW_BUILD
                                                        - time.perf_counter())):
                    slow = True  # still compiling: say what
                    logger.info("compiling %s with %s ...", what, cc)
                    continue
                data = os.read(read_fd, 65536)
                if not data:
                    break
                chunks.append(data)
        status = os.waitpid(pid, 0)[1]
    except BaseException:
        if pid is not None:
            _stop(pid)
        raise
    finally:
        os.close(read_fd)
    if os.waitstatus_to_exitcode(status) != 0:
        err = b"".join(chunks).decode(errors="replace")
        raise RuntimeError(f"{cc} failed to compile {what}: {err.strip()}")
    if slow:
        logger.info("compiled %s in %.1f s", what, time.perf_counter() - t0)
