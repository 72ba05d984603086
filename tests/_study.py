"""Load a study script (``studies/<name>.py``, not a package) as a module, so
that a test can call its ``main(argv)`` in the same process."""

import importlib.util
from pathlib import Path

STUDIES = Path(__file__).resolve().parents[1] / "studies"


def load_study(name):
    """The module of ``studies/<name>.py``, freshly executed."""
    spec = importlib.util.spec_from_file_location(f"{name}_study", STUDIES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
