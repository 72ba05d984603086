"""The figures of ``compare_paper.py``: the paper's Fig. 4 and 9-14 and those beyond it.

A private module of the study (``studies/_paper_figures.py``): each function
draws from the numbers the study put on its namespace ``R`` and returns the
files written (PNG and its CSV).
"""

import numpy as np
import pandas as pd

from design.paper import DESIGN_VARIABLES
from design.study import figures, report
from models.road import ISO8608_GD, ISO8608_N0
from models.weighting import wk_gain
from studies._paper_report import BUDGETS, CRITERIA, DT, FR_OUTPUTS, ROADS, g

def paper_figures(R):
    """The paper's figures: Fig. 4, Fig. 9-13 and Fig. 14."""
    return (_fig04(R) + _history_figure(R, *FIG9, data=_fig09_data(R), row_height=2.8,
                                        sharex=False, lw=(0.7, 1.0))
            + [f for spec in PANEL_FIGURES for f in _panels(R, *spec)] + _fig14(R))


def _fig04(R):
    """Fig. 4: the class-D road in time (a) and its PSD against ISO 8608 (b)."""
    road, seed, profile = R.road, R.args.road_seed, R.profiles["random"]
    t = np.arange(profile.size) * DT
    fig, axes = figures.new_figure(1, 1, row_height=3.0)
    figures.plot_extra(axes[0, 0], t, profile, "road", ls="-", lw=0.8,
                        label=f"class {road.road_class}, {road.speed:g} m/s, seed {seed}")
    figures.finish(axes[0, 0], "time t (s)", "road elevation xo (m)",
                    "Fig. 4a: ISO 8608 class-D random road (eq. 10, f0 = 0)")
    files = figures.save(fig, R.out / "fig04a_road_profile.png", _series(R, pd.DataFrame(
        {"t": t, "distance": road.speed * t, "xo": profile})),
                          float_format=figures.HISTORY_FLOAT_FORMAT)

    data, n, length = R.psd, R.psd["n"].to_numpy(), R.psd_length
    fig, axes = figures.new_figure(1, 1, row_height=4.0, width=8)
    ax = axes[0, 0]
    ax.fill_between(n, data["class_lower"], data["class_upper"],
                    color=figures.EXTRA["iso"]["color"], alpha=0.15, lw=0,
                    label="class D band (limits 512e-6 .. 2048e-6 m$^3$ at n0)")
    for column, kind, lw, ls, label in (
            ("class_lower", "iso", 0.6, ":", None), ("class_upper", "iso", 0.6, ":", None),
            ("Gd", "iso", 1.5, "-",
             f"ISO 8608 Gd(n), Gd(n0) = {ISO8608_GD[road.road_class]:g} m$^3$"),
            ("G_welch", "road", 0.8, "-", f"Welch of our road ({length:g} s), intensity 1/2"),
            ("G_welch_unit_intensity", "reference", 0.6, "--",
             "same road with unit-intensity noise (randn/sqrt(dt))")):
        ax.loglog(n, data[column], color=figures.EXTRA[kind]["color"], lw=lw, ls=ls,
                  label=label)
    ax.axvline(ISO8608_N0, color="0.6", lw=0.5)
    ax.set_xlim(n[0], 10.0)  # above ~10 cycles/m (200 Hz) the 1 kHz sampling aliases
    figures.finish(ax, "spatial frequency n (cycles/m)", "displacement PSD G(n) (m$^3$)",
                    "Fig. 4b: road PSD against ISO 8608 class D", loc="lower left")
    return files + figures.save(fig, R.out / "fig04b_road_psd.png", data)


PANELS = {  # output: (y label, title)
    "xs": ("body displacement xs (m)", "body displacement"),
    "acc": ("body acceleration (m/s$^2$)", "body acceleration"),
    "dtl": ("dynamic tire load (N)", "dynamic tire load"),
    "travel": ("suspension travel xu - xs (m)", "suspension travel"),
    "tire_deflection": ("wheel (tire) deflection xo - xu (m)", "wheel deflection"),
}
FIG9 = ("fig09_body_displacement", "Fig. 9: body displacement, (a) random road, (b) step",
        (("random", "xs", "(a) class-D random road, 20 m/s", True),
         ("step", "xs", "(b) 0.02 m step at 2 s", True)))
"""Fig. 9: name, title and panels ``(road, output, title, with the road input)``."""
PANEL_FIGURES = (  # name, title, road, outputs (a panel each), CSV outputs, panels with the road
    ("fig10_random_response", "Fig. 10: suspension performance on the class-D random road",
     "random", ("acc", "dtl", "travel", "xs"), ("acc", "acc_wk", "dtl", "travel", "xs"), ()),
    ("fig11_random_tire_deflection", "Fig. 11: wheel (tire) deflection on the random road",
     "random", ("tire_deflection",), None, ()),
    ("fig12_step_response", "Fig. 12: suspension performance on the 0.02 m step at 2 s", "step",
     ("xs", "acc", "travel", "dtl"), ("xs", "acc", "acc_wk", "travel", "dtl"), ("xs",)),
    ("fig13_step_tire_deflection", "Fig. 13: wheel (tire) deflection on the step", "step",
     ("tire_deflection",), None, ()),
)
"""Fig. 10-13: one figure of panels per entry, the three systems overlaid."""


def _wide(h, outputs, **constant):
    """A wide CSV frame: the ``constant`` columns, t, xo, then <output>_<system>
    for the three systems."""
    data = constant | {"t": h["passive"]["t"].to_numpy(), "xo": h["passive"]["xo"].to_numpy()}
    for o in outputs:
        for s in figures.SYSTEMS:
            data[f"{o}_{s}"] = h[s][o].to_numpy()
    return pd.DataFrame(data)


def _fig09_data(R):
    """Fig. 9's CSV: the body displacements of both roads, long, with a road column."""
    return pd.concat([_wide(R.hist[r], ("xs",), road=r).rename(
        columns=lambda c: c.replace("xs_", "")) for r in ROADS])


def _series(R, data, by=None):
    """A time history's CSV frame: every sample with ``--full-series``, else
    at the figure's resolution (:func:`design.study.figures.envelope`)."""
    return data if R.args.full_series else figures.envelope(data, by=by)


def _history_figure(R, name, title, panels, data, row_height=2.2, sharex=True, lw=(0.6, 1.0)):
    """Time histories, a panel per ``(road, output, title, with_road)`` of
    ``panels``, the three systems overlaid (and the road input where asked),
    with the CSV ``data``; ``lw`` is the line width on the random road and on
    the step. One legend above; the time label on every panel or, with a
    shared axis, on the last."""
    fig, axes = figures.new_figure(len(panels), 1, row_height=row_height, sharex=sharex,
                                    title=title)
    road_lines = []
    for k, (ax, (road, o, subtitle, with_road)) in enumerate(zip(axes[:, 0], panels)):
        h = R.hist[road]
        t = h["passive"]["t"].to_numpy()
        figures.plot_systems(ax, t, h, column=o, lw=lw[ROADS.index(road)])
        if with_road:
            road_lines += figures.plot_extra(ax, t, h["passive"]["xo"], "road", lw=0.8)
        figures.finish(ax, "time t (s)" if k == len(panels) - 1 or not sharex else None,
                        PANELS[o][0], subtitle, legend=False)
    figures.legend_above(fig, _system_handles(R) + road_lines[:1])
    return figures.save(fig, R.out / f"{name}.png",
                         _series(R, data, "road" if "road" in data else None),
                         float_format=figures.HISTORY_FLOAT_FORMAT)


def _panels(R, name, title, road, outputs, csv_outputs=None, road_on=()):
    """One panel per output of the three systems on ``road``, one figure (Fig. 10-13)."""
    panels = [(road, o, f"({'abcd'[k]}) {PANELS[o][1]}" if len(outputs) > 1 else None,
               o in road_on) for k, o in enumerate(outputs)]
    return _history_figure(R, name, title, panels, _wide(R.hist[road], csv_outputs or outputs))


def _fig14(R):
    """Fig. 14: RMS bars of the criteria and the normalised cost, both roads."""
    items = CRITERIA + (("J", "J (normalised cost)", "-"),)
    fig, axes = figures.new_figure(2, len(items), width=14, row_height=2.8,
                                    title="Fig. 14: RMS values over (top) the random road, "
                                          "(bottom) the step")
    rows = []
    for i, r in enumerate(ROADS):
        for j, (key, label, unit) in enumerate(items):
            vals = {s: (R.cost[r][s] if key == "J" else R.crit[r][s][key])
                    for s in figures.SYSTEMS}
            figures.bars(axes[i, j], vals,
                          f"{label} ({figures.unit(unit)})" if unit != "-" else label,
                          title=f"{r}: {label}")
            rows.append({"road": r, "criterion": key, "unit": unit, **vals})
    figures.legend_above(fig, _system_handles(R, kind="patch", values=True))
    return figures.save(fig, R.out / "fig14_rms.png", pd.DataFrame(rows))


def _system_handles(R, kind="line", values=False):
    """The legend of the three systems, the active one saying whose PI gains it
    has: ours, tuned by the ES on each road (not the paper's Table 8 gains), with
    their values if ``values``."""
    handles = figures.system_handles(kind=kind)
    gains = "; ".join(f"{r}: kp = {g(R.pi_row[r]['kp'], 3)} kg, ki = {g(R.pi_row[r]['ki'], 4)} "
                      "N s/m" for r in ROADS)
    handles[figures.SYSTEMS.index("active")].set_label(
        f"{figures.LABELS['active']}, our ES-tuned gains"
        + (f" ({gains})" if values else " (not the paper's)"))
    return handles


FR_LABELS = {"acc": "body acceleration / road\n|xs''/xo| (1/s$^2$)",
             "travel": "travel / road\n|(xu - xs)/xo| (-)",
             "dtl": "tire load / road\n|dtl/xo| (N/m)"}
"""Axis label of each transmissibility of :data:`FR_OUTPUTS`."""


def fig_freq(R):
    """Transmissibility per unit road height, three systems (and the skyhook), with |Wk|."""
    f, fr = R.f, R.fr
    fig, axes = figures.new_figure(3, 1, width=8, row_height=2.8, sharex=True,
                                    title="Transmissibility per unit road height "
                                          "(random-road designs)")
    data = {"f": f, "wk_gain": wk_gain(f)}
    for k, (ax, o) in enumerate(zip(axes[:, 0], FR_OUTPUTS)):
        figures.plot_systems(ax, f, fr, column=o, lw=1.2)
        figures.plot_extra(ax, f, fr["skyhook"][o], "skyhook", lw=1.2)
        ax.set_xscale("log")
        ax.set_yscale("log")
        if o == "acc":
            ax2 = ax.twinx()
            ref = figures.EXTRA["reference"]
            ax2.semilogx(f, data["wk_gain"], color=ref["color"], ls=ref["ls"], lw=1.0,
                         label="ISO 2631-1 |Wk| (right axis)")
            ax2.set_ylabel("|Wk| (-)")
            ax2.set_ylim(0, 1.2)
            ax2.legend(loc="lower right", fontsize="small")
        figures.finish(ax, "frequency f (Hz)" if k == 2 else None, FR_LABELS[o],
                        legend=(k == 0), loc="upper left")
        data |= {f"{o}_{s}": fr[s][o] for s in figures.SYSTEMS + ("skyhook",)}
    axes[2, 0].set_xlim(f[0], f[-1])
    return figures.save(fig, R.out / "freq_response.png", pd.DataFrame(data))


def fig_landscape(R):
    """Difference (c): our cost along each design variable through both optima."""
    fig, axes = figures.new_figure(2, len(DESIGN_VARIABLES), width=14, row_height=2.7,
                                    title="Our cost J along each design variable, through our "
                                          "optimum and through the paper's")
    ls = R.landscape
    for i, r in enumerate(ROADS):
        for j, v in enumerate(DESIGN_VARIABLES):
            ax = axes[i, j]
            for through, colour, style, marker, label, row in (
                    ("ours", figures.COLOURS["twin"], "-", "o", "through our optimum",
                     R.twin_row[r]),
                    ("paper", figures.EXTRA["paper"]["color"], "--", "s",
                     "through the paper's optimum", R.paper_rows[r])):
                d = ls[(ls.road == r) & (ls.through == through) & (ls.variable == v)]
                ax.plot(d["value"], d["cost"], color=colour, ls=style, marker=".", label=label)
                ax.plot([row[v]], [row["cost"]], marker=marker, color=colour, ms=7, ls="none")
            figures.finish(ax, f"{v} ({report.UNITS[v]})", "cost J (-)" if j == 0 else None,
                            f"{r} road", legend=(i == 0 and j == 0))
    return figures.save(fig, R.out / "cost_landscape.png", ls)


def fig_es(R):
    """Difference (d): the best cost so far of every ES run against its generation."""
    fig, axes = figures.new_figure(1, 2, width=11, row_height=3.2,
                                    title="ES convergence: best cost so far")
    columns, frames = ["generation", "nfev", "best", "best_so_far"], []
    for ax, label, hists, system, title in (
            (axes[0, 0], "twin", R.twin_hist, "twin", "twin strut (c1, k1, c2, k2)"),
            (axes[0, 1], "PI", R.pi_hist, "active", "PI gains (kp, ki)")):
        for r, ls in (("random", "-"), ("step", "--")):
            h = hists[r]
            ax.plot(h["generation"], h["best_so_far"], color=figures.COLOURS[system], ls=ls,
                    marker=".", label=f"{r} road")
            frames.append(h[columns].assign(problem=label, road=r))
        for b in BUDGETS:
            ax.axvline(b, color="0.7", lw=0.5)
        figures.finish(ax, "generation (24 evaluations each)", "best cost J (-)", title)
    data = pd.concat(frames, ignore_index=True)[["problem", "road"] + columns]
    return figures.save(fig, R.out / "es_convergence.png", data)


def fig_printed(R):
    """Difference (a): eigenvalues of the network and the printed equations
    (Table 3), and their body displacement on the step."""
    markers = {"network (ours)": ("o", figures.COLOURS["twin"]),
               "printed eq. (3)-(5)": ("x", figures.EXTRA["paper"]["color"]),
               "printed eq. (6)-(8), Fa = 0": ("+", "#b8860b"),
               "passive": ("s", figures.COLOURS["passive"])}
    fig, axes = figures.new_figure(1, 1, width=9.5, row_height=4.0,
                                    title="Eigenvalues, Table 3 parameters: the network "
                                          "against the printed equations")
    ax = axes[0, 0]
    for mname, (m, c) in markers.items():
        lam = R.eig[("Table 3", mname)]
        ax.plot(lam.real, lam.imag, marker=m, color=c, ls="none", ms=8, mfc="none", label=mname)
    ax.axvline(0, color="k", lw=0.8)
    ax.axvspan(0, ax.get_xlim()[1], color="#e0531f", alpha=0.07, lw=0, label="unstable half-plane")
    figures.finish(ax, "real part (1/s)", "imaginary part (rad/s)", legend=False)
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize="small")
    rows = [{"design": d, "model": m, "re": float(z.real), "im": float(z.imag)}
            for (d, m), lam in R.eig.items() for z in lam]
    files = figures.save(fig, R.out / "printed_eigenvalues.png", pd.DataFrame(rows))

    t = R.h_printed["t"].to_numpy()
    xo = R.profiles["step"][:t.size]
    fig, axes = figures.new_figure(1, 1, width=8, row_height=3.6,
                                    title="Body displacement on the step, Table 3 parameters")
    ax = axes[0, 0]
    ax.semilogy(t, np.abs(R.h_twin_t3["xs"]), color=figures.COLOURS["twin"], lw=1.2,
                label="network (ours), Table 3")
    ax.semilogy(t, np.abs(R.h_printed["xs"]), color=figures.EXTRA["paper"]["color"], lw=1.2,
                ls="--", label="printed eq. (3)-(5), Table 3")
    figures.plot_extra(ax, t, xo, "road")
    ax.set_ylim(1e-4, None)
    figures.finish(ax, "time t (s)", "|body displacement xs| (m)", loc="upper left")
    data = pd.DataFrame({"t": t, "xo": xo, "xs_network": R.h_twin_t3["xs"],
                         "xs_printed_3_5": R.h_printed["xs"]})
    return files + figures.save(fig, R.out / "printed_step.png", data,
                                 float_format=figures.HISTORY_FLOAT_FORMAT)


# ---------------------------------------------------------------- tables
