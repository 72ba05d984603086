"""Test configuration: headless plotting; one BLAS thread per test process; one
compile cache for the session.

The suite runs one process per core (pytest-xdist), so each keeps BLAS to one
thread (``OPENBLAS_NUM_THREADS`` and its kin, unless given): with a pool per
process the pools' spinning threads outnumber the cores, and the many small
matrix products of the limits study ran up to nine times slower.

The compile cache (:mod:`design.evaluate.jit`) goes to a folder of this test
session (``SUSPENSION_JIT_CACHE``, inherited by the studies that tests launch
as subprocesses, which then load what an earlier test compiled), removed at
the end; a cache folder given in the environment is used as it is.
"""

import atexit
import os
import shutil
import tempfile

os.environ.setdefault("MPLBACKEND", "Agg")
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # before numpy is imported

if "SUSPENSION_JIT_CACHE" not in os.environ:
    _CACHE = tempfile.mkdtemp(prefix="suspension-jit-cache-")
    os.environ["SUSPENSION_JIT_CACHE"] = _CACHE
    atexit.register(shutil.rmtree, _CACHE, ignore_errors=True)
