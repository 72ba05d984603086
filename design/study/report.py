"""The report of the study scripts: numbers, tables, verdicts, JSON files.

A study script imports it as ``from design.study import report``.

Data files (CSV, Markdown, inputs JSON) hold only what a rerun reproduces
byte for byte; wall times go to ``<prefix>_timing.json`` (:func:`write_timing`).
"""

import json
import math
import string
from pathlib import Path

import numpy as np
import pandas as pd

from design import files
from design.study.timing import software

__all__ = ["fmt", "cell", "format_table", "md_table", "frame_table", "fill", "verdict_mark",
           "verdict_lines", "agreement_section",
           "json_ready", "dumps", "write_json", "write_timing", "write_results", "versions", "shown",
           "design_row", "result_row", "result_stats", "table", "CRITERIA", "UNITS", "MEANING"]

CRITERIA = ("acc_rms", "acc_wk_rms", "dtl_rms", "sws_rms")
"""The criteria of a results row, in column order (SI units)."""

UNITS = {"ms": "kg", "mu": "kg", "kt": "N/m", "c1": "N s/m", "k1": "N/m", "c2": "N s/m",
         "k2": "N/m", "kp": "kg", "ki": "N s/m"}
"""Unit of every parameter and design variable."""

MEANING = {  # criterion: (unit, meaning)
    "acc_rms": ("m/s^2", "body acceleration, RMS"),
    "acc_wk_rms": ("m/s^2", "body acceleration, ISO 2631-1 Wk weighted, RMS"),
    "sws_rms": ("m", "suspension working space (travel), RMS"),
    "dtl_rms": ("N", "dynamic tire load, RMS"),
    "acc_peak": ("m/s^2", "body acceleration, peak |.|"),
    "acc_wk_peak": ("m/s^2", "Wk-weighted body acceleration, peak |.|"),
    "travel_peak": ("m", "suspension travel, peak |.|"),
    "dtl_peak": ("N", "dynamic tire load, peak |.|"),
    "lift_off_fraction": ("-", "fraction of samples with -dtl > the static tire load"),
    "fa_rms": ("N", "actuator force, RMS"),
    "fa_peak": ("N", "actuator force, peak |.|"),
    "power_mean": ("W", "actuator power delivered to the suspension, mean"),
}
"""Unit and meaning of every reported criterion (SI units)."""


def design_row(problem, x, method, criteria=CRITERIA, **extra):
    """The flat row of a results CSV for design ``x`` of ``problem``.

    Columns: ``method``, the variables, ``cost``, the ``criteria`` the
    problem evaluates (:data:`CRITERIA` by default), then ``extra``.

    Parameters
    ----------
    problem : design.problem.problem.Problem
        Evaluates the design.
    x : array_like
        The design, in ``problem.variables`` order (physical units).
    method : str
        The ``method`` column.
    criteria : sequence of str
        The criteria columns wanted; those the problem does not evaluate are
        left out.
    **extra
        Further columns (they win over the computed ones).

    Returns
    -------
    dict
        The row, numbers as Python floats.
    """
    x = np.asarray(x, float)
    frame = problem.evaluate(x[None, :])
    row = {"method": method, **{v: float(xi) for v, xi in zip(problem.variables, x)},
           "cost": float(frame["cost"].iloc[0])}
    row.update({k: float(frame[k].iloc[0]) for k in criteria if k in frame})
    return row | extra


def result_row(problem, result, method=None, **extra):
    """The flat row of a results CSV for a :class:`design.optimize.methods.OptimizeResult`:
    the design and its criteria, then :func:`result_stats`, then ``extra``.

    Parameters
    ----------
    problem : design.problem.problem.Problem
        Evaluates ``result.x`` (:func:`design_row`).
    result : design.optimize.methods.OptimizeResult
    method : str, optional
        The ``method`` column; default ``result.method``.
    **extra
        Further columns.

    Returns
    -------
    dict
        The row.
    """
    return design_row(problem, result.x, method or result.method, **result_stats(result),
                      **extra)


def result_stats(result):
    """The optimiser's own columns of a row: ``nfev``, ``nit``, ``seconds``,
    ``success``, ``message``, the active bounds as ``"name:side;..."`` and
    (ES) ``n_failed`` or (IPOPT) ``max_gap``.

    Parameters
    ----------
    result : design.optimize.methods.OptimizeResult
        Of any method; the ES's and IPOPT's counts, success and message are
        their solvers' own (``result.solver``).

    Returns
    -------
    dict
        The columns; ``seconds`` is the wall time of the run, s, and the
        active bounds are in ``active_bounds``.
    """
    s = result.solver if result.method in ("es", "ipopt") else result
    out = dict(nfev=int(s.nfev), nit=int(s.nit), seconds=float(result.seconds),
               success=bool(s.success), message=s.message)
    active = ";".join(f"{v}:{side}" for v, side in result.active_bounds.items())
    if result.method == "es":
        out.update(n_failed=int(s.n_failed), active_bounds=active)
    else:
        out.update(active_bounds=active, max_gap=result.get("max_gap"))
    return out


def table(rows, columns):
    """Rows as a DataFrame, ``columns`` first (those present), then the rest;
    without ``seconds`` (timings go to the timing JSON).

    Parameters
    ----------
    rows : list of dict
        The results rows.
    columns : sequence of str
        The leading columns, in order; names missing from the rows are skipped.

    Returns
    -------
    pandas.DataFrame
    """
    frame = pd.DataFrame(rows).drop(columns="seconds", errors="ignore")
    cols = [c for c in columns if c in frame]
    return frame[cols + [c for c in frame if c not in cols]]


def fmt(value, digits=6):
    """A number in ``digits`` significant figures (``nan``/``inf`` as is)."""
    if isinstance(value, (float, np.floating)) and not math.isfinite(value):
        return str(float(value))
    return f"{value:.{digits}g}"


def cell(value, digits=6):
    """A table cell: a number in ``digits`` significant figures, ``-`` if missing/NaN."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if isinstance(value, (bool, np.bool_, str)):
        return str(value)
    return fmt(float(value), digits)


def format_table(rows, headers, align=None):
    """Rows as an aligned text table with a rule under the header.

    ``align`` has one letter per column, ``"l"`` or ``"r"`` (default: the
    first column left-aligned, the others right-aligned).

    Parameters
    ----------
    rows : iterable of sequences
        The cells of each row (made strings with ``str``).
    headers : sequence
        The column headers.
    align : str, optional
        One letter per column, ``"l"`` or ``"r"`` (any other letter right-aligns).

    Returns
    -------
    str
        The table, lines joined by newlines, trailing spaces stripped.
    """
    rows = [list(map(str, r)) for r in rows]
    align = align or "l" + "r" * (len(headers) - 1)
    widths = [max(len(str(h)), *(len(r[j]) for r in rows)) if rows else len(str(h))
              for j, h in enumerate(headers)]

    def line(cells):
        return "  ".join(c.ljust(w) if a == "l" else c.rjust(w)
                         for c, w, a in zip(cells, widths, align)).rstrip()

    return "\n".join([line(list(map(str, headers))), line(["-" * w for w in widths])]
                     + [line(r) for r in rows])


def md_table(headers, rows, align=None):
    """A Markdown table (cells as strings); ``align`` like :func:`format_table`,
    default ``---`` for every column.

    Parameters
    ----------
    headers : sequence of str
        The column headers.
    rows : iterable of sequences
        The cells of each row (made strings with ``str``).
    align : str or sequence of str, optional
        One letter per column: ``"r"`` gives ``---:`` (right-aligned), any
        other ``---``.

    Returns
    -------
    str
        The table, lines joined by newlines.
    """
    rule = ("---" if a is None else ("---:" if a == "r" else "---")
            for a in (align or [None] * len(headers)))
    lines = ["| " + " | ".join(headers) + " |", "|" + "|".join(rule) + "|"]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def frame_table(frame, columns):
    """``frame`` as a Markdown table (:func:`md_table`).

    Parameters
    ----------
    frame : pandas.DataFrame
    columns : sequence of (str, str or callable)
        ``(header, cell)`` per column: ``cell`` a column name (its value as
        is) or a function of the row returning the cell.
    """
    return md_table([h for h, _ in columns], [
        [cell(row) if callable(cell) else row[cell] for _, cell in columns]
        for _, row in frame.iterrows()])


class _Template(string.Formatter):
    """``str.format`` in which a format spec of digits alone, ``{x:5}``, is
    :func:`fmt` (that many significant figures)."""

    def format_field(self, value, spec):
        if spec.isdigit():
            return fmt(float(value), int(spec))
        return super().format_field(value, spec)


def fill(template, values):
    """A report template with its ``str.format`` fields from ``values``.

    A format spec of digits alone, ``{x:5}``, is ``x`` in that many
    significant figures; a line that is a field alone and comes out empty (a
    note that does not apply) is left out, blank lines of the template stay.

    Parameters
    ----------
    template : str
    values : mapping
    """
    lines = ((line, _Template().vformat(line, (), values)) for line in template.split("\n"))
    return "\n".join(text for line, text in lines if text or not line)


def verdict_mark(verdict):
    """``AGREE`` / ``DISAGREE`` for a checked pair, ``info`` for an informative one."""
    if verdict.get("kind", "check") != "check":
        return "info"
    return "AGREE" if verdict["agree"] else "DISAGREE"


def verdict_lines(verdicts, markdown=False):
    """One line per verdict, ``[road: ]a vs b: MARK: verdict``, and its explanation.

    ``markdown``: as bullets with the head in bold, the explanation a sub-bullet.

    Parameters
    ----------
    verdicts : iterable of dict
        With ``a``, ``b``, ``agree`` and ``verdict`` (design.optimize.methods.agreement),
        optionally ``kind`` (:func:`verdict_mark`), ``road`` and ``explanation``.
    markdown : bool
        Markdown bullets instead of plain lines.

    Returns
    -------
    list of str
        The lines, without newlines.
    """
    lines = []
    for v in verdicts:
        where = f"{v['road']}: " if "road" in v else ""
        head = f"{where}{v['a']} vs {v['b']}: {verdict_mark(v)}"
        lines.append(f"- **{head}**: {v['verdict']}" if markdown else f"{head}: {v['verdict']}")
        if v.get("explanation"):
            lines.append(f"  {'- ' if markdown else ''}why: {v['explanation']}")
    return lines


def agreement_section(verdicts, variables, not_checked):
    """The Markdown section of the agreement ``verdicts`` (:func:`verdict_lines`):
    cost within 1e-3 relative, ``variables`` within 1 % of each bound range;
    ``- not checked: <not_checked>`` without verdicts.

    Parameters
    ----------
    verdicts : list of dict
        As for :func:`verdict_lines`; empty when nothing was compared.
    variables : str
        What the compared variables are called in the heading (e.g.
        ``"design"``, ``"gains"``).
    not_checked : str
        Why there are no verdicts (e.g. ``"IPOPT was not run"``).

    Returns
    -------
    list of str
        The lines of the section (heading, blank line, bullets).
    """
    return ([f"## Agreement (cost within 1e-3 relative, {variables} within 1 % of each bound "
             "range)", ""] + [f"- not checked: {not_checked}"] * (not verdicts)
            + verdict_lines(verdicts, markdown=True))


def json_ready(obj):
    """``obj`` with numpy scalars/arrays as Python values and non-finite floats
    as ``None``, so ``json.dumps(..., allow_nan=False)`` gives valid JSON.

    Parameters
    ----------
    obj : object
        A number, or dicts, lists, tuples and arrays of them (nested); other
        values are kept as they are.

    Returns
    -------
    object
        The converted copy: dict keys made strings, tuples and arrays lists.
    """
    if isinstance(obj, dict):
        return {str(k): json_ready(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, np.ndarray)):
        return [json_ready(v) for v in obj]
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    return obj


def dumps(record):
    """``record`` as indented, strictly valid JSON text (:func:`json_ready` first)."""
    return json.dumps(json_ready(record), indent=2, allow_nan=False)


def write_json(path, record):
    """Write ``record`` as :func:`dumps` does, with a final newline; return the path."""
    path = Path(path)
    files.write_atomic(path, dumps(record) + "\n")
    return path


def write_timing(out, prefix, seconds, **extra):
    """Wall times into ``out/<prefix>_timing.json`` (never into a data file)."""
    return write_json(Path(out) / f"{prefix}_timing.json", {"seconds": seconds, **extra})


def write_results(out, prefix, rows, columns, markdown, wall):
    """Write ``<prefix>.csv`` (the rows, ``columns`` first; :func:`table`), the
    Markdown report ``<prefix>_table.md`` and the wall times (total and per
    row); return their paths.

    Parameters
    ----------
    out : str or path-like
        The output folder.
    prefix : str
        Stem of the file names.
    rows : list of dict
        The results rows; their ``seconds`` go to the timing JSON only.
    columns : sequence of str
        The leading columns of the CSV.
    markdown : str
        The Markdown report.
    wall : float or None
        Total wall time, s.

    Returns
    -------
    dict
        ``{"results": Path, "table": Path, "timing": Path}``.
    """
    paths = {"results": Path(out) / f"{prefix}.csv", "table": Path(out) / f"{prefix}_table.md"}
    files.write_csv(table(rows, columns), paths["results"], index=False)
    files.write_atomic(paths["table"], markdown)
    paths["timing"] = write_timing(out, prefix, wall, methods={
        r["method"]: r.get("seconds") for r in rows})
    return paths


def versions():
    """Versions of the software that computed the results (for the inputs JSON):
    :func:`design.study.timing.software`, then ``pandas`` and ``matplotlib``."""
    import matplotlib
    return {**software(), "pandas": pd.__version__, "matplotlib": matplotlib.__version__}


def shown(path):
    """A path for the report: relative to the working directory when inside it."""
    try:
        return str(Path(path).resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)
