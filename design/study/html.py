"""A one-page HTML report of what a study wrote in its output folder.

A study ``NAME`` writes its files into one folder (``results/`` by default),
each named ``NAME.<ext>`` or ``NAME_<part>.<ext>``. :func:`write` gathers
them into ``NAME.html`` in the same folder, to open in a browser:

* the inputs (``NAME_inputs.json``, or the ``inputs`` of ``NAME.json``) as a
  table of names and values;
* the Markdown reports (``*.md``), rendered (headings, tables, lists, bold);
* the figures (``*.png``), linked by relative path (the page and its
  figures move together), each with its file name as caption;
* the CSV tables, at most ``max_rows`` rows each (a note and a link to the
  file say how many more there are); numbers shown to 6 significant digits,
  the exact CSV text in the cell's ``title`` (shown on hover);
* the other JSON files (findings, summaries, wall times) as text.

Files of a longer study that shares the prefix (``nonlinear_wide_*`` next to
``nonlinear_*``) are left out when that study has its own inputs file.
Only the standard library is used, and the project's one reader and writer of
files (:mod:`design.files`: an input that is not UTF-8 is named, the page
is written whole).
"""

import csv
import html
import io
import json
import re
from pathlib import Path

from design.files import FileLock, read_text, write_atomic
from design.study.folders import after_outputs, held

__all__ = ["study_files", "studies_in", "build", "write", "MAX_ROWS"]

MAX_ROWS = 50
"""Rows of a CSV table shown in the page; the rest is in the linked file."""

_STYLE = """
body { font-family: sans-serif; margin: 1.5em auto; max-width: 75em; padding: 0 1em; }
table { border-collapse: collapse; margin: 0.5em 0 1em; font-size: 0.85em; }
th, td { border: 1px solid #bbb; padding: 0.15em 0.5em; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
th { background: #eee; }
.scroll { overflow-x: auto; }
figure { margin: 1em 0; } img { max-width: 100%; border: 1px solid #ddd; }
pre { background: #f6f6f6; padding: 0.5em; overflow-x: auto; font-size: 0.85em; }
.note { color: #555; font-style: italic; }
"""


def _inputs_name(study):
    return f"{study}_inputs.json"


def _has_inputs(folder, study):
    """The study's inputs file, or None: ``NAME_inputs.json`` or a ``NAME.json``
    with an ``inputs`` entry."""
    path = folder / _inputs_name(study)
    if path.is_file():
        return path
    path = folder / f"{study}.json"
    if path.is_file():
        try:
            record = json.loads(read_text(path))
        except (OSError, ValueError):
            return None
        if isinstance(record, dict) and "inputs" in record:
            return path
    return None


def studies_in(folder):
    """The names of the studies whose inputs file is in ``folder``, sorted."""
    folder = Path(folder)
    names = {p.name[:-len("_inputs.json")] for p in folder.glob("*_inputs.json")}
    names |= {p.stem for p in folder.glob("*.json") if _has_inputs(folder, p.stem)}
    return sorted(names)


def study_files(folder, study):
    """The files that study ``study`` wrote in ``folder``, by kind.

    Parameters
    ----------
    folder : path-like
        The study's output folder.
    study : str
        The study's name, the prefix of its files (e.g. ``optimize_random``).

    Returns
    -------
    dict
        ``inputs`` (a Path), and lists of Paths sorted by name: ``markdown``,
        ``figures``, ``tables`` (CSV), ``json`` (every other JSON file).

    Raises
    ------
    ValueError
        ``folder`` is not a folder, ``study`` is not a plain name, or the
        study has no inputs file in ``folder`` (the message lists the
        studies that have one).
    """
    folder = Path(folder)
    if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]*", study or ""):
        raise ValueError(f"study {study!r}: expected a study name such as optimize_random "
                         "(letters, digits, _ . -)")
    if not folder.is_dir():
        raise ValueError(f"folder {folder}: does not exist or is not a folder")
    inputs = _has_inputs(folder, study)
    if inputs is None:
        found = studies_in(folder)
        raise ValueError(f"no results of study {study!r} in {folder}: neither "
                         f"{_inputs_name(study)} nor {study}.json with its inputs; run the "
                         f"study with --out {folder} first; studies there: "
                         f"{', '.join(found) if found else 'none'}")
    others = [s for s in studies_in(folder) if s.startswith(study + "_")]
    files = []
    for path in sorted(folder.iterdir()):
        name = path.name
        if not path.is_file() or name == f"{study}.html" or name.startswith("."):
            continue
        if not (name.startswith(study + "_") or name.startswith(study + ".")):
            continue
        if any(name.startswith(s + "_") or name.startswith(s + ".") for s in others):
            continue  # a longer study's file (nonlinear_wide_* is not nonlinear's)
        files.append(path)
    kinds = {"markdown": ".md", "figures": ".png", "tables": ".csv", "json": ".json"}
    found = {kind: [p for p in files if p.suffix.lower() == ext] for kind, ext in kinds.items()}
    found["json"] = [p for p in found["json"] if p != inputs]
    return {"inputs": inputs, **found}


# ---------------------------------------------------------------- rendering

def _esc(text):
    return html.escape(str(text), quote=True)


def _number_cell(text):
    """``<td>`` of one CSV cell: a number to 6 significant digits (exact text in
    ``title``), anything else as it is."""
    try:
        value = float(text)
    except ValueError:
        return f"<td>{_esc(text)}</td>"
    if text.strip().lower() in ("nan", "inf", "-inf", "+inf") or text.strip() == "":
        return f'<td class="num">{_esc(text)}</td>'
    shown = f"{value:.6g}"
    if shown == text:
        return f'<td class="num">{_esc(text)}</td>'
    return f'<td class="num" title="{_esc(text)}">{_esc(shown)}</td>'


def _csv_table(path, max_rows):
    rows = list(csv.reader(io.StringIO(read_text(path), newline="")))
    if not rows:
        return '<p class="note">(empty file)</p>'
    header, body = rows[0], rows[1:]
    parts = ['<div class="scroll"><table>',
             "<tr>" + "".join(f"<th>{_esc(h)}</th>" for h in header) + "</tr>"]
    for row in body[:max_rows]:
        parts.append("<tr>" + "".join(_number_cell(c) for c in row) + "</tr>")
    parts.append("</table></div>")
    link = f'<a href="{_esc(path.name)}">{_esc(path.name)}</a>'
    if len(body) > max_rows:
        parts.append(f'<p class="note">The first {max_rows} of {len(body)} rows; '
                     f"all of them in {link}.</p>")
    else:
        parts.append(f'<p class="note">{len(body)} rows, from {link}.</p>')
    return "\n".join(parts)


def _inline(text):
    """Markdown inline markup of the reports: ``**bold**`` and ```code```."""
    text = _esc(text)
    text = re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", text)
    return re.sub(r"`([^`]+)`", r"<code>\1</code>", text)


def _cells(line):
    return [c.strip() for c in line.strip().strip("|").split("|")]


def _markdown(text):
    """HTML of the Markdown the studies write: headings, pipe tables, lists
    (nested by indentation), paragraphs."""
    out, lines, i = [], text.splitlines(), 0
    while i < len(lines):
        line = lines[i]
        if not line.strip():
            i += 1
        elif line.startswith("#"):
            level = min(len(line) - len(line.lstrip("#")) + 1, 6)  # the page's h1 is its title
            out.append(f"<h{level}>{_inline(line.lstrip('#').strip())}</h{level}>")
            i += 1
        elif line.lstrip().startswith("|"):
            block = []
            while i < len(lines) and lines[i].lstrip().startswith("|"):
                block.append(lines[i])
                i += 1
            rule = len(block) > 1 and set("".join(_cells(block[1]))) <= set("-:")
            header = _cells(block[0]) if rule else None
            body = block[2:] if rule else block
            right = ([c.endswith(":") for c in _cells(block[1])] if rule else [])
            rows = ['<div class="scroll"><table>']
            if header:
                rows.append("<tr>" + "".join(f"<th>{_inline(c)}</th>" for c in header) + "</tr>")
            for row in body:
                cells = _cells(row)
                kinds = [' class="num"' if j < len(right) and right[j] else ""
                         for j in range(len(cells))]
                rows.append("<tr>" + "".join(f"<td{k}>{_inline(c)}</td>"
                                             for k, c in zip(kinds, cells)) + "</tr>")
            rows.append("</table></div>")
            out.append("\n".join(rows))
        elif re.match(r"\s*[-*] ", line):
            depth, items = 0, []
            while i < len(lines) and re.match(r"\s*[-*] ", lines[i]):
                indent = (len(lines[i]) - len(lines[i].lstrip())) // 2
                while depth < indent + 1:
                    items.append("<ul>")
                    depth += 1
                while depth > indent + 1:
                    items.append("</ul>")
                    depth -= 1
                items.append(f"<li>{_inline(lines[i].lstrip()[2:])}</li>")
                i += 1
            items.extend(["</ul>"] * depth)
            out.append("\n".join(items))
        else:
            para = []
            while i < len(lines) and lines[i].strip() and not (
                    lines[i].startswith("#") or lines[i].lstrip().startswith("|")
                    or re.match(r"\s*[-*] ", lines[i])):
                para.append(lines[i].strip())
                i += 1
            out.append(f"<p>{_inline(' '.join(para))}</p>")
    return "\n".join(out)


def _value(value):
    if isinstance(value, str):
        return _esc(value)
    return f"<code>{_esc(json.dumps(value, separators=(', ', ': ')))}</code>"


def _inputs_table(record):
    rows = "\n".join(f"<tr><th>{_esc(k)}</th><td>{_value(v)}</td></tr>"
                     for k, v in record.items())
    return f'<div class="scroll"><table>\n{rows}\n</table></div>'


def build(folder, study, max_rows=MAX_ROWS):
    """The HTML page of study ``study`` from its files in ``folder``.

    Parameters
    ----------
    folder : path-like
        The study's output folder (the page's links are relative to it).
    study : str
        The study's name (:func:`study_files`).
    max_rows : int
        Rows shown of each CSV table (>= 1).

    Returns
    -------
    str
        The page, a complete HTML5 document.

    Raises
    ------
    ValueError
        As :func:`study_files`; ``max_rows`` < 1; an inputs file that is not
        valid JSON.
    """
    if not (isinstance(max_rows, int) and max_rows >= 1):
        raise ValueError(f"max_rows {max_rows!r}: must be an integer >= 1")
    files = study_files(folder, study)
    inputs_path = files["inputs"]
    try:
        text = read_text(inputs_path)   # a file that is not UTF-8: named
        record = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{inputs_path}: not valid JSON ({exc})") from None
    extra = None
    if inputs_path.name == f"{study}.json":  # {"inputs": ..., "findings": ...}
        extra = {k: v for k, v in record.items() if k != "inputs"}
        record = record["inputs"]
    title = f"Results of the study {study}"
    parts = ["<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8">',
             f"<title>{_esc(title)}</title>", f"<style>{_STYLE}</style>", "</head>", "<body>",
             f"<h1>{_esc(title)}</h1>",
             f'<p class="note">Built from the files of the study in this folder; each '
             f"section names its file.</p>"]
    contents = ["inputs"] + [k for k in ("markdown", "figures", "tables", "json") if files[k]]
    names = {"inputs": "Inputs", "markdown": "Report", "figures": "Figures",
             "tables": "Tables", "json": "Other records"}
    parts.append("<p>" + " · ".join(f'<a href="#{k}">{names[k]}</a>' for k in contents)
                 + "</p>")
    parts.append(f'<h2 id="inputs">Inputs</h2>\n<p class="note">From '
                 f'<a href="{_esc(inputs_path.name)}">{_esc(inputs_path.name)}</a>.</p>')
    parts.append(_inputs_table(record) if isinstance(record, dict)
                 else f"<pre>{_esc(json.dumps(record, indent=2))}</pre>")
    if files["markdown"]:
        parts.append('<h2 id="markdown">Report</h2>')
        for path in files["markdown"]:
            parts.append(f'<p class="note">From <a href="{_esc(path.name)}">'
                         f"{_esc(path.name)}</a>.</p>")
            parts.append(_markdown(read_text(path)))
    if files["figures"]:
        parts.append('<h2 id="figures">Figures</h2>')
        for path in files["figures"]:
            parts.append(f'<figure><img src="{_esc(path.name)}" alt="figure {_esc(path.stem)}">'
                         f"<figcaption>{_esc(path.name)}</figcaption></figure>")
    if files["tables"]:
        parts.append('<h2 id="tables">Tables</h2>')
        for path in files["tables"]:
            parts.append(f"<h3>{_esc(path.name)}</h3>")
            parts.append(_csv_table(path, max_rows))
    if files["json"] or extra:
        parts.append('<h2 id="json">Other records</h2>')
        if extra:
            parts.append(f"<h3>{_esc(inputs_path.name)} (besides the inputs)</h3>")
            parts.append(f"<pre>{_esc(json.dumps(extra, indent=2))}</pre>")
        for path in files["json"]:
            note = " (wall times: a rerun does not reproduce them)" if (
                path.stem.endswith("_timing")) else ""
            parts.append(f"<h3>{_esc(path.name)}{note}</h3>")
            parts.append(f"<pre>{_esc(read_text(path).strip())}</pre>")
    parts.extend(["</body>", "</html>", ""])
    return "\n".join(parts)


def write(folder, study, max_rows=MAX_ROWS):
    """Write :func:`build`'s page to ``folder/<study>.html``; return its Path.

    Within a study's run whose outputs in ``folder`` are not in place yet
    (:func:`design.study.folders.study_outputs`), the page is built once they
    are (:func:`design.study.folders.after_outputs`): it reads them back, while
    the run still holds their lock. The page itself is written under its own lock
    (``.<study>.html.lock``, as ``html_report.py`` takes it): a second writer of
    the page is refused (:class:`design.files.FileBusy`), the page left as it was.

    Parameters
    ----------
    folder : str or path-like
    study : str
    max_rows : int
        Rows shown of each CSV table.
    """
    path = Path(folder) / f"{study}.html"

    def page():
        lock = FileLock(path, writer="writer of this page", shown=f"page {str(path)!r}")
        try:
            write_atomic(path, build(folder, study, max_rows))
        finally:
            lock.release()
    if held(folder):
        after_outputs(page)
    else:
        page()
    return path
