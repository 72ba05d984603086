"""Test configuration: headless plotting; one compile cache for the session.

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

if "SUSPENSION_JIT_CACHE" not in os.environ:
    _CACHE = tempfile.mkdtemp(prefix="suspension-jit-cache-")
    os.environ["SUSPENSION_JIT_CACHE"] = _CACHE
    atexit.register(shutil.rmtree, _CACHE, ignore_errors=True)
