"""The findings and figures of ``nonlinear.py``.

A private module of the study (``studies/_nonlinear_report.py``): the numbers
worth a sentence, measured on the run (:func:`findings`), and its four
figures, each written with its data.
"""

import numpy as np
import pandas as pd

from design.paper import DESIGN_VARIABLES
from design.study import figures
from models.parameters import GRAVITY

VARIABLES = DESIGN_VARIABLES
COLOURS = {"linear": figures.COLOURS["twin"], "nonlinear": "#c0392b"}
"""The two struts' colours in every figure."""


def findings(classes, steps, optima, lin_row):
    """Numbers worth a sentence, measured on this run (of (a) when ``classes``
    and ``steps`` are given)."""
    out = {"summary": []}
    if classes is not None:
        out |= _findings_a(classes, steps)
    return _findings_b(out, optima, lin_row)


def _findings_a(classes, steps):
    """(a)'s numbers: the nonlinear/linear ratios per class and step."""
    out = {"summary": []}
    wide = classes.pivot(index="road_class", columns="model")
    ratio = {k: (wide[(k, "nonlinear")] / wide[(k, "linear")]).to_dict()
             for k in ("acc_wk_rms", "dtl_rms", "sws_rms")}
    out["class_ratio_nonlinear_to_linear"] = ratio
    out["lift_off_fraction"] = {m: wide[("lift_off_fraction", m)].to_dict()
                                for m in ("linear", "nonlinear")}
    out["stop_fraction_nonlinear"] = wide[("stop_fraction", "nonlinear")].to_dict()
    for c in wide.index:
        out["summary"].append(
            f"class {c}: nonlinear/linear ACC_wk {ratio['acc_wk_rms'][c]:.3f}, DTL "
            f"{ratio['dtl_rms'][c]:.3f}, SWS {ratio['sws_rms'][c]:.3f}; lift-off "
            f"{wide.loc[c, ('lift_off_fraction', 'nonlinear')]:.2%} (linear tire would pull "
            f"{wide.loc[c, ('lift_off_fraction', 'linear')]:.2%}); on a stop "
            f"{wide.loc[c, ('stop_fraction', 'nonlinear')]:.2%}")
    sw = steps.pivot(index="height", columns="model")
    sr = {k: (sw[(k, "nonlinear")] / sw[(k, "linear")]).to_dict()
          for k in ("acc_rms", "dtl_rms", "sws_rms")}
    out["step_ratio_nonlinear_to_linear"] = sr
    for h in sw.index:
        out["summary"].append(f"step {h:g} m: nonlinear/linear ACC {sr['acc_rms'][h]:.3f}, DTL "
                              f"{sr['dtl_rms'][h]:.3f}, SWS {sr['sws_rms'][h]:.3f}; stop "
                              f"contacts {int(sw.loc[h, ('stop_contacts', 'nonlinear')])}")
    return out


def _findings_b(out, optima, lin_row):
    """``out`` with (b)'s numbers: the optima per class against the linear one."""
    es = optima[optima.method == "es"]
    gain = (1 - es.cost / es.cost_linear_optimum).to_numpy()
    out["optimum"] = {r.road_class: {**{v: getattr(r, v) for v in VARIABLES}, "cost": r.cost,
                                     "cost_linear_optimum": r.cost_linear_optimum,
                                     "active_bounds": r.active_bounds}
                      for r in es.itertuples()}
    out["linear_optimum"] = {**{v: lin_row[v] for v in VARIABLES}, "cost": lin_row["cost"]}
    lc = optima.linear_cost_of_linear_optimum
    out["linear_cost_spread_over_classes"] = float(lc.max() - lc.min())
    out["summary"].append(
        "linear optimum " + ", ".join(f"{v} = {lin_row[v]:.5g}" for v in VARIABLES)
        + f"; its linear cost over the classes varies by {lc.max() - lc.min():.2e}")
    for r, g in zip(es.itertuples(), gain):
        out["summary"].append(
            f"class {r.road_class}: nonlinear optimum " + ", ".join(
                f"{v} = {getattr(r, v):.5g}" for v in VARIABLES)
            + f"; cost {r.cost:.4f} vs {r.cost_linear_optimum:.4f} with the linear optimum "
              f"({g:.2%} better)")
    for r in optima[optima.method == "ipopt"].itertuples():
        out["summary"].append(f"class {r.road_class}: IPOPT cross-check: {r.verdict}")
    return out


def plot_criteria(classes, steps, png):
    fig, axes = figures.new_figure(2, 2, width=10, row_height=3.2,
                                    title="nonlinear / linear twin accumulator at Table 3")
    data = []

    def keep(key, index, quantity, value):  # one series of the CSV
        data.append(pd.DataFrame({"series": key, "x": list(map(str, index)),
                                  "quantity": quantity, "value": value}))

    for frame, key, xlabel, ax_r, ax_l in (
            (classes, "road_class", "ISO 8608 class (20 m/s)", axes[0, 0], axes[0, 1]),
            (steps, "height", "step height (m)", axes[1, 0], axes[1, 1])):
        w = frame.pivot(index=key, columns="model")
        x = np.arange(len(w.index)) if key == "road_class" else w.index.to_numpy()
        for k, style in (("acc_wk_rms" if key == "road_class" else "acc_rms", "o-"),
                         ("dtl_rms", "s-"), ("sws_rms", "^-")):
            r = (w[(k, "nonlinear")] / w[(k, "linear")]).to_numpy()
            ax_r.plot(x, r, style, label=k)
            keep(key, w.index, f"ratio_{k}", r)
        ax_r.axhline(1.0, color="0.6", lw=0.8)
        for m in ("linear", "nonlinear"):
            v = w[("lift_off_fraction", m)].to_numpy()
            ax_l.plot(x, 100 * v, "o-", color=COLOURS[m], label=f"lift-off, {m}")
            keep(key, w.index, f"lift_off_{m}", v)
        v = w[("stop_fraction", "nonlinear")].to_numpy()
        ax_l.plot(x, 100 * v, "s--", color=COLOURS["nonlinear"], label="on an end stop")
        keep(key, w.index, "stop_fraction_nonlinear", v)
        fractions = w[[("lift_off_fraction", m) for m in ("linear", "nonlinear")]
                      + [("stop_fraction", "nonlinear")]].to_numpy()
        if not np.any(fractions > 0):  # a time fraction is >= 0: no axis around 0 +- eps
            ax_l.set_ylim(-2, 100)
            ax_l.text(0.5, 0.5, "0 % at every point: no lift-off\n(linear or nonlinear tire) "
                      "and no end-stop contact", transform=ax_l.transAxes, ha="center",
                      va="center", fontsize="small", color="0.3")
        else:
            ax_l.set_ylim(bottom=-0.04 * 100 * np.nanmax(fractions))
        if key == "road_class":
            for ax in (ax_r, ax_l):
                ax.set_xticks(x, list(w.index))
        figures.finish(ax_r, xlabel, "nonlinear / linear")
        figures.finish(ax_l, xlabel, "time fraction (%)")
    return figures.save(fig, png, pd.concat(data))


def plot_force_travel(P, optima, png):
    fig, axes = figures.new_figure(1, 2, width=10, row_height=3.6,
                                    title="gas springs: force vs compression (polytropic, "
                                          f"n = {P.n:g})")
    axes = axes[0]
    d = np.linspace(-0.1, 0.12, 221)
    cols = {"compression_m": d}
    designs = [("Table 3", P)] + [(f"optimum {c}", q) for c, q in optima.items()]
    for i, ax in zip((1, 2), axes):
        for j, (label, q) in enumerate(designs):
            f = q.gas_force(i, d)
            line, = ax.plot(d, f / 1e3, lw=1.2 if j else 2.0, label=label)
            cols[f"{label.replace(' ', '_')}_spring{i}_N"] = f
            if j == 0:
                lin = P.ms * GRAVITY + getattr(q, f"k{i}") * d
                ax.plot(d, lin / 1e3, ls="--", color=line.get_color(), lw=0.8,
                        label="Table 3, linear (tangent)")
                cols[f"Table_3_linear_spring{i}_N"] = lin
        ax.axhline(P.ms * GRAVITY / 1e3, color="0.7", lw=0.6)
        ax.set_ylim(0, 4 * P.ms * GRAVITY / 1e3)
        figures.finish(ax, f"compression of gas spring {i} (m)", "force (kN)",
                        loc="upper left")
    return figures.save(fig, png, pd.DataFrame(cols))


def plot_history(hist, c, P, png, dt, span=5.0):
    k = min(len(hist["linear"]), round(span / dt))
    hl, hn = hist["linear"].iloc[:k], hist["nonlinear"].iloc[:k]
    t = hn["t"].to_numpy()
    L = P.static_tire_load
    fig, axes = figures.new_figure(4, 1, width=9, row_height=2.2, sharex=True,
                                    title=f"class {c} road, Table 3 design: linear vs nonlinear")
    axes = axes[:, 0]
    panels = [("xo", "road height xo (m)", None, hn["xo"]),
              ("acc", "body acceleration (m/s$^2$)", hl["acc"], hn["acc"]),
              ("extension", "strut extension xs - xu (m)", -hl["travel"], -hn["travel"]),
              ("tire_force", "tire force (N)", hl["dtl"] + L, hn["contact_force"])]
    data = {"t": t}
    for ax, (name, label, a, b) in zip(axes, panels):
        if a is None:
            ax.plot(t, b, color=figures.EXTRA["road"]["color"], lw=0.8)
            data[name] = b.to_numpy()
        else:
            ax.plot(t, a, color=COLOURS["linear"], lw=0.7, label="linear twin")
            ax.plot(t, b, color=COLOURS["nonlinear"], lw=0.7, label="hydro-pneumatic")
            data.update({f"{name}_linear": a.to_numpy(), f"{name}_nonlinear": b.to_numpy()})
        figures.finish(ax, None, label, legend=a is not None, loc="upper right")
    data["f_stop_nonlinear"] = hn["f_stop"].to_numpy()
    for lim in (P.travel_compression, P.travel_rebound):
        axes[2].axhline(lim, color="0.4", ls=":", lw=0.8)
    axes[3].axhline(0.0, color="0.4", ls=":", lw=0.8)
    axes[-1].set_xlabel("time t (s)")
    return figures.save(fig, png, pd.DataFrame(data), float_format=figures.HISTORY_FLOAT_FORMAT)


def plot_optimum(optima, lin_row, box, png):
    fig, axes = figures.new_figure(1, 2, width=10, row_height=3.6,
                                    title="optimal strut vs road class (ES; IPOPT open markers)")
    axes = axes[0]
    es = optima[optima.method == "es"]
    ip = optima[optima.method == "ipopt"]
    order = list(es.road_class)
    x = np.arange(len(order))
    for v, m in zip(VARIABLES, "osD^"):
        line, = axes[0].plot(x, es[f"s_{v}"], m + "-", label=f"{v} nonlinear")
        lo, hi = box[v]
        axes[0].axhline((lin_row[v] - lo) / (hi - lo), color=line.get_color(), ls="--", lw=0.8)
        xi = [order.index(c) for c in ip.road_class]
        axes[0].plot(xi, ip[f"s_{v}"], m, mfc="none", ms=10, color=line.get_color())
    axes[0].set_xticks(x, order)
    axes[0].set_ylim(-0.05, 1.05)
    figures.finish(axes[0], "ISO 8608 class", "design in the box (0 lower, 1 upper)\n"
                    "dashed: linear optimum", loc="best")
    axes[1].plot(x, es.cost, "o-", color=COLOURS["nonlinear"], label="nonlinear optimum")
    axes[1].plot(x, es.cost_linear_optimum, "s--", color=COLOURS["linear"],
                 label="linear optimum on the nonlinear strut")
    axes[1].set_xticks(x, order)
    figures.finish(axes[1], "ISO 8608 class", "normalised cost J")
    cols = ["road_class", "method", *VARIABLES, *[f"s_{v}" for v in VARIABLES], "cost",
            "cost_linear_optimum", *[f"linear_{v}" for v in VARIABLES]]
    return figures.save(fig, png, optima[cols])
