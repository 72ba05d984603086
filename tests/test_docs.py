"""Documentation checks: every public object is documented, the README is true.

* every public function, class and method of ``models`` and ``design`` (with
  ``design.study``) has a
  docstring (numpydoc), and every function with parameters documents them in a
  ``Parameters`` section unless its docstring is a one-liner of a trivial
  accessor;
* every study the README names exists and answers ``--help`` with exit code 0;
* the README's test command is the one ``.ci/run`` runs;
* every ``python`` block of the README runs as written, from a temporary
  working directory, and writes nothing there.
"""

import importlib
import os
import inspect
import pkgutil
import re
import subprocess
import sys
from pathlib import Path

import pytest

import design
import models

ROOT = Path(__file__).resolve().parents[1]


def public_objects():
    for pkg in (models, design):  # and their subpackages (design.study)
        for info in pkgutil.walk_packages(pkg.__path__, prefix=f"{pkg.__name__}."):
            if any(part.startswith("_") for part in info.name.split(".")):
                continue
            mod = importlib.import_module(info.name)
            names = getattr(mod, "__all__", [n for n in vars(mod) if not n.startswith("_")])
            for name in names:
                obj = getattr(mod, name)
                if (inspect.isfunction(obj) or inspect.isclass(obj)) and \
                        getattr(obj, "__module__", "") == mod.__name__:
                    yield f"{mod.__name__}.{name}", obj
                    if inspect.isclass(obj):
                        for mname, meth in vars(obj).items():
                            if not mname.startswith("_") and inspect.isfunction(meth):
                                yield f"{mod.__name__}.{name}.{mname}", meth


OBJECTS = sorted(dict(public_objects()).items())


@pytest.mark.parametrize("name,obj", OBJECTS, ids=[n for n, _ in OBJECTS])
def test_public_objects_have_docstrings(name, obj):
    doc = inspect.getdoc(obj)
    assert doc and doc.strip(), f"{name} has no docstring"
    if inspect.isfunction(obj):
        params = [p for p in inspect.signature(obj).parameters if p not in ("self", "cls")]
        if params and len(doc.strip().splitlines()) > 1:  # more than a one-line accessor
            assert re.search(r"^Parameters\n-{10}", doc, re.M), \
                f"{name} documents no Parameters section ({', '.join(params)})"


# Each script run as ``python <script> --help`` would run it (``__main__``, its folder
# first on sys.path), all in one interpreter: one start-up instead of one per study.
HELP = """
import contextlib, io, json, os, runpy, sys
for script in sys.argv[1:]:
    out = io.StringIO()
    sys.argv, sys.path[0] = [script, "--help"], os.path.dirname(script)
    try:
        with contextlib.redirect_stdout(out):
            runpy.run_path(script, run_name="__main__")
        code = "returned without exiting"
    except SystemExit as exc:
        code = exc.code
    print(json.dumps([script, code, out.getvalue()]), flush=True)
"""


def test_readme_studies_exist_and_answer_help():
    import json
    readme = (ROOT / "README.md").read_text()
    scripts = sorted(set(re.findall(r"python (studies/\w+\.py)", readme)))
    assert len(scripts) >= 5
    for script in scripts:
        assert (ROOT / script).is_file(), f"README names {script}, which does not exist"
    res = subprocess.run([sys.executable, "-c", HELP, *(str(ROOT / s) for s in scripts)],
                         cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-2000:]
    answers = [json.loads(line) for line in res.stdout.splitlines()]
    assert [Path(a[0]).relative_to(ROOT).as_posix() for a in answers] == scripts
    for script, code, out in answers:
        assert code in (0, None), f"{script} --help: exit {code}"
        assert "usage" in out.lower(), f"{script} --help printed no usage"


def test_ci_runs_the_readme_test_command():
    readme = (ROOT / "README.md").read_text()
    ci = (ROOT / ".ci" / "run").read_text()
    command = 'pip install ".[test,dask]" && python -m pytest'
    assert command in readme and command in ci


README_BLOCKS = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)


def test_readme_has_python_blocks():
    assert len(README_BLOCKS) >= 3


@pytest.mark.parametrize("index", range(len(README_BLOCKS)))
@pytest.mark.slow
def test_readme_python_block_runs_as_written(index, tmp_path):
    # from a temporary working directory: no relative path may be needed
    res = subprocess.run([sys.executable, "-c", README_BLOCKS[index]], cwd=tmp_path,
                         capture_output=True, text=True, timeout=600,
                         env={**os.environ, "MPLBACKEND": "Agg"})
    assert res.returncode == 0, f"README python block {index}:\n{res.stderr[-2000:]}"
    assert not any(tmp_path.iterdir()), "a README block wrote into the working directory"
