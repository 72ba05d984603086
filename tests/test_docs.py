"""Documentation checks: every public object is documented, the README and docs/ are true.

* every public function, class and method of ``models`` and ``design`` (with
  ``design.study``) has a
  docstring (numpydoc), and every function with parameters documents them in a
  ``Parameters`` section unless its docstring is a one-liner of a trivial
  accessor;
* the README is a front page (at most 250 lines) whose test command is the one
  ``.ci/run`` runs; every page of ``docs/`` is listed in its index
  (``docs/README.md``, the one place that names them), and every relative link
  of the README and the pages leads to a file that exists;
* every study the README or a page names exists and answers ``--help`` with
  exit code 0;
* every ``python`` block of the README and of the pages runs as written, from a
  temporary working directory, and writes nothing there.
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


DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
"""The README and every page of docs/."""


def doc_text():
    return "\n".join(p.read_text() for p in DOCS)


def test_readme_is_a_front_page():
    assert len((ROOT / "README.md").read_text().splitlines()) <= 250


def test_every_page_is_in_the_index():
    index = (ROOT / "docs" / "README.md").read_text()
    listed = set(re.findall(r"\]\(([\w-]+\.md)\)", index))
    pages = {p.name for p in (ROOT / "docs").glob("*.md")} - {"README.md"}
    assert listed == pages
    assert "(docs/README.md)" in (ROOT / "README.md").read_text()


def test_relative_links_lead_to_files():
    bad = []
    for page in DOCS:
        for target in re.findall(r"\]\(([^)\s]+)\)", page.read_text()):
            if target.startswith(("http://", "https://", "mailto:", "#")):
                continue
            path = (page.parent / target.partition("#")[0]).resolve()
            if not path.exists():
                bad.append(f"{page.relative_to(ROOT)}: {target}")
    assert bad == []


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
    scripts = sorted(set(re.findall(r"python (studies/\w+\.py)", doc_text())))
    assert len(scripts) >= 5
    for script in scripts:
        assert (ROOT / script).is_file(), f"the docs name {script}, which does not exist"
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


BLOCKS = [(f"{page.relative_to(ROOT)}:{i}", block) for page in DOCS
          for i, block in enumerate(re.findall(r"```python\n(.*?)```", page.read_text(), re.S))]
"""Every python block of the README and the pages, named ``<file>:<index>``."""


def test_the_docs_have_python_blocks():
    assert any(name.startswith("README.md:") for name, _ in BLOCKS) and len(BLOCKS) >= 4


@pytest.mark.parametrize("name,block", BLOCKS, ids=[n for n, _ in BLOCKS])
@pytest.mark.slow
def test_python_block_runs_as_written(name, block, tmp_path):
    # from a temporary working directory: no relative path may be needed
    res = subprocess.run([sys.executable, "-c", block], cwd=tmp_path,
                         capture_output=True, text=True, timeout=600,
                         env={**os.environ, "MPLBACKEND": "Agg"})
    assert res.returncode == 0, f"python block {name}:\n{res.stderr[-2000:]}"
    assert not any(tmp_path.iterdir()), f"python block {name} wrote into the working directory"
