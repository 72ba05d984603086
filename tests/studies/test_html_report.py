"""The HTML report of a study (studies/html_report.py, design.study.html).

Run on copies of the tracked results of ``optimize_random`` and
``pareto_twin``: the page is well-formed HTML (every element closed in
order, read by the standard ``html.parser``), every image it links is a file
beside it and every figure of the study is linked, every input appears with
its value, and the numbers of a table equal those of its CSV as pandas reads
it; a long CSV is cut at ``--max-rows`` with a link; a study without results
is refused with one line and exit code 2.
"""

import json
import shutil
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from _study import load_study

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / "results"
VOID = {"meta", "img", "br", "hr", "link", "input"}


class Page(HTMLParser):
    """Reads a page: checks that elements nest, collects images, links, tables."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.stack, self.errors, self.images, self.links = [], [], [], []
        self.tables, self.headings = [], []  # tables: (heading before it, rows of cells)
        self._cell = None
        self._heading = None

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag not in VOID:
            self.stack.append(tag)
        if tag == "img":
            self.images.append(attrs.get("src"))
        elif tag == "a":
            self.links.append(attrs.get("href"))
        elif tag == "table":
            self.tables.append((self.headings[-1] if self.headings else None, []))
        elif tag == "tr":
            self.tables[-1][1].append([])
        elif tag in ("td", "th"):
            self._cell = {"text": "", "title": attrs.get("title"), "tag": tag}
        elif tag in ("h1", "h2", "h3"):
            self._heading = ""

    def handle_endtag(self, tag):
        if tag in VOID:
            return
        if not self.stack or self.stack[-1] != tag:
            self.errors.append(f"</{tag}> closes {self.stack[-1:] or 'nothing'}")
        else:
            self.stack.pop()
        if tag in ("td", "th"):
            self.tables[-1][1][-1].append(self._cell)
            self._cell = None
        elif tag in ("h1", "h2", "h3"):
            self.headings.append(self._heading.strip())
            self._heading = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell["text"] += data
        if self._heading is not None:
            self._heading += data


@pytest.fixture(scope="module")
def study():
    return load_study("html_report")


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("results")
    for name in ("optimize_random", "pareto_twin", "nonlinear"):
        for path in RESULTS.glob(f"{name}*"):
            if path.suffix != ".html":
                shutil.copy(path, out / path.name)
    return out


def _page(study, folder, name, *extra):
    assert study.main(["--study", name, "--out", str(folder), "--quiet", *extra]) == 0
    page = Page()
    page.feed((folder / f"{name}.html").read_text(encoding="utf-8"))
    page.close()
    return page


@pytest.mark.parametrize("name", ["optimize_random", "pareto_twin"])
def test_page_parses_and_links_every_figure(study, folder, name):
    page = _page(study, folder, name)
    assert page.errors == [] and page.stack == []
    assert page.images and all((folder / src).is_file() for src in page.images)
    figures = sorted(p.name for p in folder.glob(f"{name}*.png"))
    assert sorted(page.images) == figures
    links = [h for h in page.links if not h.startswith("#")]
    assert all((folder / h).is_file() for h in links)
    assert {p.name for p in folder.glob(f"{name}*.csv")} <= set(links)


@pytest.mark.parametrize("name", ["optimize_random", "pareto_twin"])
def test_inputs_appear_with_their_values(study, folder, name):
    page = _page(study, folder, name)
    inputs = json.loads((folder / f"{name}_inputs.json").read_text())
    table = next(rows for heading, rows in page.tables if heading == "Inputs")
    shown = {row[0]["text"]: row[1]["text"] for row in table}
    assert set(shown) == set(inputs)
    for key, value in inputs.items():
        assert (shown[key] == value if isinstance(value, str)
                else json.loads(shown[key]) == value), key


def test_table_numbers_equal_the_csv(study, folder):
    page = _page(study, folder, "optimize_random")
    frame = pd.read_csv(folder / "optimize_random.csv", keep_default_na=False, dtype=str)
    rows = next(rows for heading, rows in page.tables if heading == "optimize_random.csv")
    assert [c["text"] for c in rows[0]] == list(frame.columns)
    assert len(rows) - 1 == len(frame)
    checked = 0
    for row, (_, expected) in zip(rows[1:], frame.iterrows()):
        for cell, text in zip(row, expected):
            exact = cell["title"] if cell["title"] is not None else cell["text"]
            assert exact == text  # the exact CSV text, on hover
            try:
                value = float(text)
            except ValueError:
                continue
            assert np.isclose(float(cell["text"]), value, rtol=5e-6, equal_nan=True)
            checked += 1
    assert checked > 50


def test_long_csv_is_cut_with_a_link(study, folder):
    page = _page(study, folder, "optimize_random", "--max-rows", "7")
    name = "optimize_random_convergence.csv"
    rows = next(rows for heading, rows in page.tables if heading == name)
    frame = pd.read_csv(folder / name)
    assert len(frame) > 7 and len(rows) == 1 + 7
    assert float(rows[-1][3]["text"]) == pytest.approx(frame["best_so_far"].iloc[6], rel=5e-6)
    text = (folder / "optimize_random.html").read_text()
    assert f"The first 7 of {len(frame)} rows" in text and f'href="{name}"' in text


def test_markdown_report_is_rendered(study, folder):
    page = _page(study, folder, "optimize_random")
    markdown = (folder / "optimize_random_table.md").read_text()
    title = markdown.splitlines()[0].lstrip("# ")
    assert title in page.headings
    cost = next(line for line in markdown.splitlines() if line.startswith("| **J (cost)**"))
    values = [c.strip().strip("*") for c in cost.strip("|").split("|")][2:]
    rendered = next(row for _, rows in page.tables for row in rows
                    if row and row[0]["text"] == "J (cost)")
    assert [c["text"] for c in rendered[2:]] == values


def test_longer_study_with_same_prefix_is_left_out(study, folder):
    (folder / "nonlinear_wide_inputs.json").write_text("{}")
    (folder / "nonlinear_wide_x.png").write_bytes((folder / "nonlinear_criteria.png").read_bytes())
    page = _page(study, folder, "nonlinear")
    assert "nonlinear_wide_x.png" not in page.images and "nonlinear_criteria.png" in page.images


@pytest.mark.parametrize("argv,words", [
    (["--study", "no_such_study"], ["no results of study 'no_such_study'", "optimize_random"]),
    (["--study", "../x"], ["expected a study name"]),
    (["--study", "optimize_random", "--max-rows", "0"], ["--max-rows"]),
])
def test_bad_input_is_one_line_exit_2(study, folder, capsys, argv, words):
    assert study.main([*argv, "--out", str(folder)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("html_report.py: error: ")
    assert all(w in err[0] for w in words), err


def test_missing_folder_is_refused(study, tmp_path, capsys):
    assert study.main(["--study", "optimize_random", "--out", str(tmp_path / "none")]) == 2
    assert "no such folder" in capsys.readouterr().err
    assert not (tmp_path / "none").exists()


@pytest.mark.parametrize("name, content", [
    ("x_table.md", "caf\xe9 au lait\n"), ("x.csv", "a,b\n1,caf\xe9\n"),
    ("x_inputs.json", '{"where": "caf\xe9"}\n'), ("x_timing.json", '{"s": "caf\xe9"}\n')])
def test_a_file_that_is_not_utf8_is_named_with_its_byte(study, tmp_path, capsys, name,
                                                        content):
    """Today: UnicodeDecodeError naming no file (a traceback for the page)."""
    (tmp_path / "x_inputs.json").write_text('{"a": 1}\n')
    (tmp_path / name).write_bytes(content.encode("latin-1"))
    assert study.main(["--study", "x", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{name}: not UTF-8 text (byte 0xe9 at position" in err[0], err
    assert not (tmp_path / "x.html").exists()
