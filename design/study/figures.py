"""Shared plotting for the study scripts: one palette, one way to save.

A study script imports it as ``from design.study import figures``.

The three suspensions of the paper have the same colour, line style and
label in every figure (:data:`COLOURS`, :data:`LABELS`): passive grey/black,
twin accumulator blue, active twin accumulator with PI orange-red. Every
figure is saved by :func:`save`, which writes the PNG and the data plotted
in it as a CSV of the same stem beside it (SI units, the column names say
what each column is), so a reader can check a curve without the code.

The figures are ``matplotlib.figure.Figure`` objects outside pyplot: they
need no backend, the studies only write files, and importing this module
leaves the backend of a notebook or an application as it is.
"""

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from design import files

__all__ = ["SYSTEMS", "COLOURS", "LABELS", "STYLES", "SHORT", "EXTRA", "unit", "new_figure",
           "plot_systems", "plot_extra", "finish", "bars", "legend_above", "system_handles", "save",
           "CSV_FLOAT_FORMAT", "HISTORY_FLOAT_FORMAT", "ENVELOPE_BINS", "envelope"]

SYSTEMS = ("passive", "twin", "active")
"""The paper's three suspensions, in plotting (and legend) order."""

COLOURS = {"passive": "#404040", "twin": "#1f5fbf", "active": "#e0531f"}
"""Colour of each system: passive dark grey, twin blue, active PI orange-red."""

LABELS = {"passive": "passive (Table 3)",
          "twin": "twin accumulator, optimised",
          "active": "active twin + PI"}
"""Legend label of each system."""

STYLES = {"passive": "-", "twin": "-", "active": "-"}
"""Line style of each system."""

SHORT = {"passive": "passive", "twin": "twin", "active": "active PI"}
"""Axis (tick) label of each system."""


def unit(text):
    """A unit as every figure writes it: powers in mathtext (``m/s^2`` -> ``m/s$^2$``)."""
    import re
    return re.sub(r"\^(-?\d+)", r"$^{\1}$", text)

EXTRA = {
    "skyhook": {"color": "#7a1f00", "ls": (0, (3, 3)), "label": "skyhook, c_sky = Ki"},
    "paper": {"color": "#8a3fb0", "ls": "--", "label": "paper"},
    "road": {"color": "#8c6d3f", "ls": ":", "label": "road xo"},
    "iso": {"color": "#2a8a3a", "ls": "-", "label": "ISO 8608"},
    "reference": {"color": "#999999", "ls": "--", "label": "reference"},
}
"""Styles of the other curves that recur: the skyhook realisation of the PI
loop (the active colour, dashed), the paper's values, the road input, the
ISO 8608 line and a generic reference. The skyhook is a dark red dashed line
so that it stays visible on top of the PI curve it coincides with."""

CSV_FLOAT_FORMAT = "%.10g"
"""Floats in the CSVs: 10 significant digits."""
HISTORY_FLOAT_FORMAT = "%.7g"
"""Floats in long time-history CSVs: 7 significant digits (RMS of a column to
~1e-7), to keep 20 000-sample files small."""

ENVELOPE_BINS = 1000
"""Bins of :func:`envelope` across a horizon: more than the pixel columns of
a figure's axes (9 in at 110 dpi: about 800)."""


def envelope(frame, x="t", bins=ENVELOPE_BINS, by=None):
    """A time history at a figure's resolution: per bin of ``x``, its min and max.

    ``x`` is cut into ``bins`` equal bins; each bin becomes two rows, at its
    first and last sample, holding each column's extreme values in the order
    they occur. A line through them covers, in every pixel column, the range
    the full series covers, so it draws the same figure (Fig. 10 of
    ``compare_paper.py``: 0.8 % of the pixels differ, the curves' edges), in
    ``2 bins`` rows instead of one per sample.

    Parameters
    ----------
    frame : pandas.DataFrame
        The series: ``x`` increasing, numeric columns (others take their
        first value in a bin).
    x : str
        The abscissa column (time, s).
    bins : int
        Bins across the span of ``x``; a shorter frame is returned as it is.
    by : str, optional
        A column of groups (e.g. ``road``), each enveloped on its own.

    Returns
    -------
    pandas.DataFrame
        The same columns, ``2 bins`` rows per group.
    """
    import pandas as pd

    if by is not None:
        return pd.concat([envelope(g, x, bins) for _, g in frame.groupby(by, sort=False)],
                         ignore_index=True)
    n = len(frame)
    if n <= 2 * bins:
        return frame
    t = frame[x].to_numpy(float)
    k = np.minimum(((t - t[0]) / (t[-1] - t[0]) * bins).astype(int), bins - 1)
    start = np.flatnonzero(np.r_[True, k[1:] != k[:-1]])  # each bin's first sample
    size = np.diff(np.r_[start, n])
    index = np.arange(n)
    out = {}
    for c in frame.columns:
        v = frame[c].to_numpy()
        if c == x:
            pair = (v[start], v[start + size - 1])
        elif v.dtype.kind not in "iuf":
            pair = (v[start], v[start])
        else:
            lo, hi = np.minimum.reduceat(v, start), np.maximum.reduceat(v, start)
            at = [np.minimum.reduceat(np.where(v == np.repeat(e, size), index, n), start)
                  for e in (lo, hi)]  # where each extreme first occurs
            first = at[0] <= at[1]
            pair = (np.where(first, lo, hi), np.where(first, hi, lo))
        out[c] = np.column_stack(pair).ravel()
    return pd.DataFrame(out)


def new_figure(nrows=1, ncols=1, width=9.0, row_height=2.6, sharex=False, title=None):
    """A figure and its axes as a 2-D array ``(nrows, ncols)``."""
    fig = Figure(figsize=(width, 1.0 + row_height * nrows))
    axes = fig.subplots(nrows, ncols, sharex=sharex, squeeze=False)
    if title:
        fig.suptitle(title, fontsize="medium")
    return fig, axes


def plot_systems(ax, x, series, lw=0.9, systems=SYSTEMS, column=None, **kw):
    """Overlay ``series[system]`` against ``x`` in the palette, passive first.

    Parameters
    ----------
    ax : matplotlib Axes
    x : array_like
        Abscissa shared by the series (or a mapping system -> abscissa).
    series : mapping
        ``{system: y}``; systems missing from it are skipped.
    column : str, optional
        Plot ``series[system][column]`` instead: one output of a mapping of
        histories (DataFrames) or of responses (``{output: y}``) per system.
    """
    for s in systems:
        if s not in series:
            continue
        xs = x[s] if isinstance(x, dict) else x
        y = series[s] if column is None else np.asarray(series[s][column])
        ax.plot(xs, y, color=COLOURS[s], ls=STYLES[s], lw=lw, label=LABELS[s], **kw)


def plot_extra(ax, x, y, kind, **kw):
    """Plot one of the recurring other curves, ``y`` against ``x``, in its
    :data:`EXTRA` style (colour, line style, label; ``kw`` overrides them and
    adds the rest, e.g. ``lw``).

    Parameters
    ----------
    ax : matplotlib Axes
    x, y : array_like
        Abscissa and ordinate of the curve.
    kind : str
        A key of :data:`EXTRA`: ``"skyhook"``, ``"paper"``, ``"road"``,
        ``"iso"`` or ``"reference"``.
    **kw
        Keyword arguments of ``ax.plot``.

    Returns
    -------
    list of matplotlib.lines.Line2D
        As ``ax.plot``.
    """
    st = EXTRA[kind]
    return ax.plot(x, y, **({"color": st["color"], "ls": st["ls"], "label": st["label"]} | kw))


def finish(ax, xlabel=None, ylabel=None, title=None, legend=True, loc="best"):
    """Labels (with units), a light grid and the legend."""
    if xlabel:
        ax.set_xlabel(xlabel)
    if ylabel:
        ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title, fontsize="medium")
    ax.grid(True, which="major", lw=0.3)
    if ax.get_xscale() == "log" or ax.get_yscale() == "log":
        ax.grid(True, which="minor", lw=0.15)
    if legend and ax.get_legend_handles_labels()[0]:
        ax.legend(loc=loc, fontsize="small")


def bars(ax, values, ylabel, title=None, fmt="{:.3g}", systems=SYSTEMS):
    """One bar per system, labelled with its value.

    Parameters
    ----------
    values : mapping
        ``{system: value}``.
    """
    shown = [s for s in systems if s in values]
    x = np.arange(len(shown))
    heights = [values[s] for s in shown]
    rects = ax.bar(x, heights, color=[COLOURS[s] for s in shown],
                   label=[LABELS[s] for s in shown], width=0.7)
    for r, v in zip(rects, heights):
        ax.annotate(fmt.format(v), (r.get_x() + r.get_width() / 2, r.get_height()),
                    ha="center", va="bottom", fontsize="x-small",
                    xytext=(0, 1), textcoords="offset points")
    ax.set_xticks(x)
    ax.set_xticklabels([SHORT[s] for s in shown], fontsize="small")
    ax.set_ylim(0, 1.15 * max(heights))
    finish(ax, ylabel=ylabel, title=title, legend=False)


def system_handles(systems=SYSTEMS, kind="line"):
    """Legend handles of the systems (``kind`` "line" or "patch")."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    if kind == "patch":
        return [Patch(color=COLOURS[s], label=LABELS[s]) for s in systems]
    return [Line2D([], [], color=COLOURS[s], ls=STYLES[s], label=LABELS[s]) for s in systems]


def legend_above(fig, handles, ncol=4):
    """One legend for the whole figure, under the title, outside the axes.

    :func:`save` then keeps the axes below it.

    Parameters
    ----------
    fig : matplotlib Figure
    handles : list of matplotlib artists
        The legend entries, e.g. :func:`system_handles`.
    ncol : int
        Number of legend columns.
    """
    height = fig.get_figheight()
    offset = 0.35 if fig._suptitle is not None else 0.0
    fig.legend(handles=handles, loc="upper center", ncol=ncol, fontsize="small",
               frameon=False, bbox_to_anchor=(0.5, 1 - offset / height))
    fig._layout_top = 1 - 0.3 / height  # tight_layout already leaves room for the title


def save(fig, png, data=None, dpi=110, float_format=CSV_FLOAT_FORMAT):
    """Write ``fig`` as ``png`` and ``data`` (a DataFrame) as CSV beside it.

    Parameters
    ----------
    fig : matplotlib Figure
    png : str or path-like
        The PNG file; the CSV gets the same stem with ``.csv``.
    data : pandas.DataFrame, optional
        The data plotted (SI units), written without its index; None writes
        no CSV.
    dpi : int
        Resolution of the PNG, dots per inch.
    float_format : str
        Format of the CSV's floats (:data:`CSV_FLOAT_FORMAT`, or
        :data:`HISTORY_FLOAT_FORMAT` for long time histories).

    Returns
    -------
    list of pathlib.Path
        The files written (PNG, then CSV).
    """
    png = Path(png)
    fig.tight_layout(rect=(0, 0, 1, getattr(fig, "_layout_top", 1.0)))
    with files.atomic(png, "wb") as fh:  # whole or not at all
        fig.savefig(fh, format="png", dpi=dpi, metadata={"Software": None})
    written = [png]
    if data is not None:
        csv = png.with_suffix(".csv")
        files.write_csv(data, csv, index=False, float_format=float_format)
        written.append(csv)
    return written
