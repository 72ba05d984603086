"""The compile cache on disk: a second build of the same code loads the entry
without compiling, any change of code, flags, libraries or compiler builds anew,
processes building one entry at once compile it once, a damaged entry is
rebuilt, stale entries go, and ``SUSPENSION_JIT_CACHE=0`` switches it off."""

import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from design.evaluate import jit

ROOT = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.skipif(jit.compiler() is None, reason="no C compiler")


class Folder(type(Path())):
    """A path with the list ``builds`` of the compilations made."""


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """An empty cache folder, no library of this process remembered, and a count
    of the compilations (``builds``)."""
    folder = Folder(tmp_path / "cache")
    monkeypatch.setenv("SUSPENSION_JIT_CACHE", str(folder))
    monkeypatch.setattr(jit, "_LIBRARIES", {})
    builds = []
    build = jit._build

    def counted(*args):
        builds.append(args)
        return build(*args)
    monkeypatch.setattr(jit, "_build", counted)
    folder.builds = builds
    return folder


def _source(value):
    return f"double cache_probe(void) {{ return {value!r}; }}\n"


def _value(lib):
    lib.cache_probe.restype = jit.ctypes.c_double
    return lib.cache_probe()


def _forget(monkeypatch):
    monkeypatch.setattr(jit, "_LIBRARIES", {})  # as a new process would


def test_the_second_build_loads_the_entry(cache, monkeypatch):
    value = float(time.time_ns())
    assert _value(jit.compile_library(_source(value))) == value
    assert len(cache.builds) == 1
    entries = list(cache.glob("*.so"))
    assert len(entries) == 1 and not list(cache.glob("*.tmp"))
    _forget(monkeypatch)
    assert _value(jit.compile_library(_source(value))) == value
    assert len(cache.builds) == 1                     # loaded, not compiled


def test_code_flags_libraries_and_compiler_are_in_the_key(cache, monkeypatch):
    value = float(time.time_ns())
    jit.compile_library(_source(value))
    variants = [lambda: jit.compile_library(_source(value * 3)),
                lambda: jit.compile_library(_source(value), flags=["-fno-fast-math"]),
                lambda: jit.compile_library(_source(value), libs=["-lc"])]
    for n, build in enumerate(variants, start=2):
        _forget(monkeypatch)
        build()
        assert len(cache.builds) == n
    _forget(monkeypatch)
    identity = jit._identity
    monkeypatch.setattr(jit, "_identity", lambda cc, path: identity(cc, path) + " upgraded")
    jit.compile_library(_source(value))
    assert len(cache.builds) == 5                     # another compiler: built again
    assert len(list(cache.glob("*.so"))) == 5


def test_a_function_from_the_cache_gives_the_same_floats(cache):
    x = ca.SX.sym("x", 3)
    f = ca.Function("cache_f", [x], [ca.sin(x) * ca.exp(x[0]) / (1 + x ** 2)], ["x"], ["y"])
    v = np.array([0.3, -1.7, 2.9])
    first = jit.compile_function(f)
    second = jit.compile_function(f)
    assert len(cache.builds) == 1
    a, b = first(v).full(), second(v).full()
    assert a.tobytes() == b.tobytes()
    np.testing.assert_allclose(a, f(v).full(), rtol=1e-15, atol=0)


def test_a_damaged_entry_is_built_again(cache, monkeypatch):
    value = float(time.time_ns())
    jit.compile_library(_source(value))
    (entry,) = cache.glob("*.so")
    entry.write_bytes(b"not a library")
    _forget(monkeypatch)
    assert _value(jit.compile_library(_source(value))) == value
    assert len(cache.builds) == 2 and entry.read_bytes()[:4] == b"\x7fELF"


def test_switched_off_nothing_is_kept(cache, monkeypatch):
    monkeypatch.setenv("SUSPENSION_JIT_CACHE", "0")
    assert jit.cache_folder() is None
    value = float(time.time_ns())
    jit.compile_library(_source(value))
    _forget(monkeypatch)
    jit.compile_library(_source(value))
    assert len(cache.builds) == 2 and not cache.exists()


def test_the_folder_is_per_user_and_follows_xdg(monkeypatch, tmp_path):
    monkeypatch.delenv("SUSPENSION_JIT_CACHE")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert jit.cache_folder() == str(tmp_path / "suspension-design" / "jit")
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert jit.cache_folder() == str(tmp_path / "home" / ".cache" / "suspension-design" / "jit")


def test_stale_entries_go_by_age_then_by_size(tmp_path):
    now = time.time()

    def entry(name, days_unused, size):
        path = tmp_path / name
        path.write_bytes(b"x" * size)
        os.utime(path, (now - days_unused * 86400,) * 2)
        return path
    old = entry("a" * 64 + ".so", jit.CACHE_DAYS + 1, 10)
    old_lock = entry("a" * 64 + ".lock", jit.CACHE_DAYS + 1, 0)
    used = [entry(c * 64 + ".so", d, 100) for c, d in (("b", 3), ("c", 2), ("d", 1))]
    writer = entry(".e.123.tmp", 0.1, 5)        # a writer killed two hours ago
    live = entry(".f.456.tmp", 0.0, 5)          # one writing now
    jit.clean_cache(str(tmp_path), size=250)
    assert not old.exists() and not old_lock.exists() and not writer.exists()
    assert live.exists()
    assert [p.exists() for p in used] == [False, True, True]  # least recently used first


CONCURRENT = textwrap.dedent("""
    import sys
    from design.evaluate import jit
    build, built = jit._build, []
    jit._build = lambda *a: (built.append(1), build(*a))
    body = "\\n".join(f"  x = x * 1.0000001 + {i}.5 / (x + {i % 7 + 1});" for i in range(1500))
    lib = jit.compile_library("double conc(double x) {\\n" + body + "\\n  return x;\\n}\\n"
                              + sys.argv[1])
    lib.conc.restype = jit.ctypes.c_double
    lib.conc.argtypes = [jit.ctypes.c_double]
    print(len(built), repr(lib.conc(1.0)))
""")


def test_processes_building_one_entry_at_once_compile_it_once(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT), "SUSPENSION_JIT_CACHE": str(tmp_path)}
    tag = f"/* {time.time_ns()} */\n"
    procs = [subprocess.Popen([sys.executable, "-c", CONCURRENT, tag], env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for _ in range(3)]
    outs = [p.communicate(timeout=300) for p in procs]
    assert all(p.returncode == 0 for p in procs), [e for _, e in outs]
    built, values = zip(*(o.split() for o, _ in outs))
    assert sorted(built) == ["0", "0", "1"] and len(set(values)) == 1
    assert len(list(tmp_path.glob("*.so"))) == 1 and not list(tmp_path.glob("*.tmp"))
