"""One flag vocabulary: every study parses each shared flag as
design.study.cli.FLAGS declares it, no two studies give one flag name two
meanings, and the table of the shared flags in docs/studies.md is the
rendered declaration."""
import argparse
import os
import re
from pathlib import Path

import pytest

from design.study import cli

from _study import load_study

ROOT = Path(__file__).resolve().parents[2]
STUDIES = sorted(p.stem for p in (ROOT / "studies").glob("*.py")
                 if not p.stem.startswith(("benchmark", "_")))  # the benchmarks have their own


@pytest.fixture(scope="module")
def parsers():
    os.environ.setdefault("MPLBACKEND", "Agg")
    return {name: load_study(name).build_parser() for name in STUDIES}


def options(parser):
    """``{option string: action}`` of a parser (help excluded)."""
    return {o: a for a in parser._actions for o in a.option_strings
            if not isinstance(a, argparse._HelpAction)}


def kind(action):
    """What makes two actions the same flag: class, dest, type, nargs, choices."""
    choices = tuple(action.choices) if action.choices is not None else None
    return type(action), action.dest, action.type, action.nargs, choices


def declared(flag):
    """The action ``flag`` adds to an empty parser (its declared meaning)."""
    return flag.add(argparse.ArgumentParser())


def test_the_docs_table_is_the_declaration():
    text = (ROOT / "docs" / "studies.md").read_text()
    start = text.index("| flag | meaning | unit | default |")
    table = re.match(r"(\|.*\|\n)+", text[start:]).group(0)
    assert table == cli.flag_table()


def test_every_study_has_a_parser(parsers):
    assert {"simulate", "optimize_random", "sweep", "compare_paper", "networks"} <= set(parsers)


@pytest.mark.parametrize("name", STUDIES)
def test_each_shared_flag_has_its_declared_meaning(parsers, name):
    for option, action in options(parsers[name]).items():
        flag = cli.FLAGS.get(option)
        if flag is None:
            continue
        assert kind(action) == kind(declared(flag)), (name, option)
        assert action.help.startswith(flag.meaning), (name, option, action.help)
        if flag.value is not cli.PER_STUDY:
            assert action.default == flag.value, (name, option)


@pytest.mark.parametrize("name", STUDIES)
def test_no_other_flag_takes_the_place_of_a_shared_one(parsers, name):
    """A shared flag's attribute (``road_seeds``, ``seed``, ...) is set by that flag only."""
    dests = {f.dest: f.name for f in cli.FLAGS.values()}
    for option, action in options(parsers[name]).items():
        if action.dest in dests and option.startswith("--"):
            assert option == dests[action.dest], (name, option, action.dest)


def test_a_flag_name_means_the_same_in_every_study(parsers):
    seen = {}
    for name, parser in parsers.items():
        for option, action in options(parser).items():
            seen.setdefault(option, {}).setdefault(kind(action)[:4], []).append(name)
    clashes = {o: k for o, k in seen.items() if len(k) > 1}
    assert not clashes


def test_flags_are_lower_case(parsers):
    upper = [(n, o) for n, p in parsers.items() for o in options(p) if o != o.lower()]
    assert not upper


def test_a_list_default_is_shown_as_typed():
    p = cli.Parser(prog="x")
    p.add_argument("--objectives", nargs="+", default=["acc_wk_rms", "dtl_rms"], help="what")
    text = " ".join(p.format_help().split())
    assert "(default: acc_wk_rms dtl_rms)" in text and "['" not in text


def test_a_study_may_not_change_a_declared_meaning():
    with pytest.raises(TypeError, match="--speed"):
        cli.flag(argparse.ArgumentParser(), "--speed", default=30.0)
    with pytest.raises(TypeError, match="type"):
        cli.flag(argparse.ArgumentParser(), "--dt", type=float)
