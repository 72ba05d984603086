"""The package as installed: the studies are a package with one console script
each, the version has one source, and a built wheel carries both.

The references are the files themselves: the study scripts in ``studies/``,
``pyproject.toml`` read with ``tomllib``, and the wheel's own
``entry_points.txt`` and ``METADATA``.
"""

import configparser
import importlib
import importlib.metadata
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from design.study import cli

ROOT = Path(__file__).resolve().parents[1]
STUDIES = sorted(p.stem for p in (ROOT / "studies").glob("*.py")
                 if not p.stem.startswith("_"))  # _name: the studies' private modules


def pyproject():
    tomllib = pytest.importorskip("tomllib", reason="tomllib is Python 3.11+")
    return tomllib.loads((ROOT / "pyproject.toml").read_text())


def test_every_study_has_a_console_script_running_its_main(capsys):
    scripts = pyproject()["project"]["scripts"]
    expected = {f"suspension-{s.replace('_', '-')}": f"studies.{s}:main" for s in STUDIES}
    assert scripts == expected
    for target in scripts.values():
        module, _, name = target.partition(":")
        main = getattr(importlib.import_module(module), name)
        assert main(["--help"]) == 0, target
        assert "usage" in capsys.readouterr().out.lower()


def test_studies_are_a_package_with_their_data():
    tool = pyproject()["tool"]["setuptools"]
    assert "studies" in tool["packages"]
    data = tool["package-data"]["studies"]
    # what the studies read at run time, beside their code
    needed = {"limit.c", "limit_nonlinear.c", "compare_paper_report.md"}
    assert needed <= {p.name for pattern in data for p in (ROOT / "studies").glob(pattern)}


def test_version_is_the_metadata_version():
    import design
    assert pyproject()["tool"]["setuptools"]["dynamic"]["version"] == {
        "attr": "design.__version__"}
    assert design.__version__ == importlib.metadata.version("suspension-design")


def test_default_output_folder_outside_a_checkout_is_the_current_one(tmp_path):
    """``results/`` of the project in a checkout (a ``pyproject.toml`` beside
    it); installed elsewhere (site-packages) ``./results``."""
    assert cli.results_folder(tmp_path / "results") == Path("results")
    (tmp_path / "pyproject.toml").write_text("")
    assert cli.results_folder(tmp_path / "results") == tmp_path / "results"
    assert cli.results_folder(ROOT / "results") == ROOT / "results"
    assert cli.results_folder(tmp_path / "mine") == tmp_path / "mine"   # any other folder as given


@pytest.mark.slow
def test_wheel_has_the_studies_and_their_console_scripts(tmp_path):
    pytest.importorskip("setuptools", minversion="77",
                        reason="the build backend of pyproject.toml (the test extra has it)")
    res = subprocess.run([sys.executable, "-m", "pip", "wheel", str(ROOT), "--no-deps",
                          "--no-build-isolation", "-w", str(tmp_path)],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    wheel, = tmp_path.glob("suspension_design-*.whl")
    with zipfile.ZipFile(wheel) as zf:
        names = set(zf.namelist())
        info = next(n.split("/")[0] for n in names if n.endswith(".dist-info/METADATA"))
        entry = configparser.ConfigParser()
        entry.read_string(zf.read(f"{info}/entry_points.txt").decode())
        metadata = zf.read(f"{info}/METADATA").decode()
    for study in STUDIES:
        assert f"studies/{study}.py" in names
    assert {"studies/__init__.py", "studies/limit.c", "studies/limit_nonlinear.c",
            "studies/compare_paper_report.md"} <= names
    assert dict(entry["console_scripts"]) == pyproject()["project"]["scripts"]
    import design
    assert f"\nVersion: {design.__version__}\n" in metadata
    assert "\nLicense-Expression: MIT\n" in metadata


def test_a_missing_extra_is_named_with_a_quoted_install_command():
    with pytest.raises(cli.UsageError, match=r'the peer needs no_such_module, the bench extra: '
                                             r'pip install -e "\.\[bench\]"$'):
        cli.check_installed("no_such_module.sub", "bench", "the peer")
    cli.check_installed("json", "bench", "the peer")   # installed: nothing
