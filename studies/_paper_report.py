"""The report of ``compare_paper.py``: its tables and the text of ``REPORT.md``.

A private module of the study (``studies/_paper_report.py``): the roads,
criteria and number format it shares with the figures
(``studies/_paper_figures.py``), the criteria table and Tables 6-8, and the
report: the template ``compare_paper_report.md`` (the text that does not
depend on the run) filled with this run's numbers, tables and verdicts, one
function per part.
"""

import math
from pathlib import Path

import numpy as np
import pandas as pd

from design import files
from design.optimize.landscape import slice_minima
from design.optimize.methods import ES_DEFAULTS
from design.paper import (DESIGN_VARIABLES, OPTIMA, PAPER_TABLES, PI_BOUNDS, PI_GAINS, PI_INITIAL,
                          RANDOM, TABLE4, TABLE5_BOUNDS)
from design.study import figures, report
from models.road import ISO8608_GD, ISO8608_N0

ROADS = ("random", "step")
DT = RANDOM.dt
"""Road sample time, s (the paper's scenarios)."""
BUDGETS = (5, 10, 50)
"""ES generations the paper reports (its "5, 10 and 50 iterations")."""
PI_X0 = (PI_INITIAL["kp"], PI_INITIAL["ki"])
"""The ES starts the PI gains at the paper's initial values (Table 8)."""
CLASS = RANDOM.road_class
CRITERIA = (  # key, label, unit: Fig. 14 and the criteria table
    ("acc_wk_rms", "ACC (Wk weighted)", "m/s^2"),
    ("acc_rms", "ACC (unweighted)", "m/s^2"),
    ("dtl_rms", "DTL", "N"),
    ("sws_rms", "SWS", "m"),
)
FR_OUTPUTS = ("acc", "travel", "dtl")
"""Outputs of the frequency responses."""


def g(v, digits=5):
    """A number in ``digits`` significant figures, the report's only float format."""
    return report.fmt(float(v), digits)


def write_tables(R):
    """The tables as CSV, Tables 6-8 as Markdown (``R.markdown``, also in the
    report) and REPORT.md; the files written."""
    out = R.out
    R.tables = _tables(R) | {"es_budget": R.budget, "road_noise": R.noise}
    R.markdown = {name: report.frame_table(R.tables[name], columns) for name, columns in (
        ("table6_random", TWIN_MD), ("table7_step", TWIN_MD), ("table8_pi", PI_MD))}
    written = []
    for name, frame in R.tables.items():
        files.write_csv(frame, out / f"{name}.csv", index=False,
                        float_format=figures.CSV_FLOAT_FORMAT)
        written.append(out / f"{name}.csv")
    files.write_atomic(out / "REPORT.md", _report_text(R))
    for name, text in R.markdown.items():  # Tables 6-8 also on their own
        files.write_atomic(out / f"{name}.md", text + "\n")
        written.append(out / f"{name}.md")
    return written + [out / "REPORT.md"]


def _tables(R):
    """The criteria table and Tables 6-8 as DataFrames (numbers), in report order."""
    nan = math.nan
    rows = []
    for r in ROADS:
        for s in figures.SYSTEMS:
            c = R.crit[r][s]
            rows.append({"road": r, "system": s, **{k: c[k] for k, _, _ in CRITERIA},
                         "J": R.cost[r][s], "fa_rms": c.get("fa_rms", 0.0),
                         "power_mean": c.get("power_mean", 0.0)})
        pr = R.pi_paper_row[r]
        rows.append({"road": r, "system": "active_paper_gains",
                     **{k: pr[k] for k, _, _ in CRITERIA}, "J": pr["cost"],
                     "fa_rms": nan, "power_mean": nan})
    tables = {"criteria": pd.DataFrame(rows)}
    stationary = R.noise["stationary"]  # ours, paper, Table 3, ...
    for r, name in (("random", "table6_random"), ("step", "table7_step")):
        table = PAPER_TABLES[name]
        rows = [(v, report.UNITS[v], float(table[v][0]), float(table[v][1]), R.twin_row[r][v],
                 *TABLE5_BOUNDS[v]) for v in DESIGN_VARIABLES]
        rows.append(("J (our evaluator)", "-", R.initial_rows[r]["cost"], R.paper_rows[r]["cost"],
                     R.twin_row[r]["cost"], nan, nan))  # the J rows: no range
        if r == "random":
            rows.append(("J (stationary)", "-", *stationary[[2, 1, 0]], nan, nan))
        tables[name] = pd.DataFrame(rows, columns=["parameter", "unit", "initial",
                                                   "paper_optimal", "our_optimal", "lower",
                                                   "upper"])
    t8, ours, paper, start = PAPER_TABLES["table8_pi"], R.pi_row, R.pi_paper_row, R.pi_initial_row
    rows = [(v, report.UNITS[v], *(float(x) for x in t8[v][:3]), ours["random"][v],
             ours["step"][v]) for v in ("kp", "ki")] + [
        ("J (our evaluator)", "-", nan, paper["random"]["cost"], paper["step"]["cost"],
         ours["random"]["cost"], ours["step"]["cost"]),
        ("J at the initial gains", "-", nan, nan, nan, start["random"]["cost"],
         start["step"]["cost"])]
    tables["table8_pi"] = pd.DataFrame(rows, columns=["gain", "unit", "initial", "paper_random",
                                                      "paper_step", "ours_random", "ours_step"])
    return tables


# ---------------------------------------------------------------- report

def _num(key, digits=5):
    """A cell of a Markdown table: ``row[key]`` in ``digits`` figures, blank if NaN."""
    return lambda row: "" if math.isnan(row[key]) else g(row[key], digits)


SYSTEM_NAMES = {"passive": "passive (Table 3)", "twin": "twin, optimised",
                "active": "active twin + PI (our gains)",
                "active_paper_gains": "active twin + PI (paper gains)"}
CRITERIA_MD = ([("road", "road"), ("system", lambda row: SYSTEM_NAMES[row["system"]])]
               + [(f"{label} ({unit})", _num(k)) for k, label, unit in CRITERIA]
               + [("J", _num("J"))])
TWIN_MD = (("parameter", "parameter"), ("unit", "unit"), ("initial", _num("initial")),
           ("paper optimal", _num("paper_optimal")), ("our optimal (ES)", _num("our_optimal")),
           ("Table 5 range", lambda row: "" if math.isnan(row["lower"])
            else f"{g(row['lower'])} .. {g(row['upper'])}"))
PI_MD = (("gain", "gain"), ("unit", "unit"), ("initial", _num("initial")),
         ("paper, random", _num("paper_random")), ("paper, step", _num("paper_step")),
         ("ours (ES), random", _num("ours_random")), ("ours (ES), step", _num("ours_step")))
BUDGET_MD = (("problem", "problem"), ("road", "road"),
             ("generations", lambda row: int(row["generations"])),
             ("evaluations", lambda row: int(row["nfev"])), ("best J reached", _num("best_cost")),
             ("note", lambda row: f"stopped at {int(row['ran'])}"
              if row["ran"] < row["generations"] else ""))
"""The Markdown tables: (header, cell) per column."""


def _eig_text(lam):
    """Eigenvalues as text, one of each complex pair (``a ± bj``)."""
    return ", ".join(g(z.real, 4) if abs(z.imag) < 1e-9 else f"{g(z.real, 4)} ± {g(z.imag, 4)}j"
                     for z in lam if abs(z.imag) < 1e-9 or z.imag > 0)


def _report_text(R):
    """REPORT.md: its template (``compare_paper_report.md`` beside this script,
    the text that does not depend on the run) filled with this run's numbers,
    tables and verdicts, one function per part."""
    template = Path(__file__).with_name("compare_paper_report.md").read_text(encoding="utf-8")
    parts = (_what_was_run, _results, _printed_notes, _psd_notes, _landscape_notes,
             _noise_notes, _pi_notes)
    return report.fill(template, vars(R) | {k: v for part in parts for k, v in part(R).items()})


def _what_was_run(R):
    """The settings."""
    return dict(
        quick_note="**Quick run** (`--quick`): short horizons and few ES generations, a smoke "
                   "test. The numbers are not the study's results.\n" if R.quick else "",
        quick_flag=(" --quick" if R.quick else "")
        + (" --full-series" if R.args.full_series else ""), n_seeds=len(R.seeds),
        gd0=ISO8608_GD[CLASS],
        n0=ISO8608_N0, dt=DT, weights=TABLE4, es=ES_DEFAULTS, pi_bounds=PI_BOUNDS, pi_x0=PI_X0,
        pi_gains=PI_GAINS)


def _results(R):
    """The criteria table, the PI loop's gain on each road in words, Tables 6-8."""
    crit, cost = R.crit, R.cost
    return dict(
        R.markdown, criteria=report.frame_table(R.tables["criteria"], CRITERIA_MD),
        bounds={r: R.twin_row[r]["active_bounds"] or "none" for r in ROADS},
        result_bullets="\n".join(
            f"* {r}: the optimised twin gives J = {g(cost[r]['twin'])}; the PI loop lowers the "
            f"Wk-weighted body acceleration of that strut by "
            f"{g(100 * (1 - crit[r]['active']['acc_wk_rms'] / crit[r]['twin']['acc_wk_rms']), 3)}"
            f" % (J = {g(cost[r]['active'])}), with an actuator force of "
            f"{g(crit[r]['active']['fa_rms'])} N RMS." for r in ROADS))


def _printed_notes(R):
    """Difference (a): the eigenvalue and statics tables, and the stability verdict."""
    eig = R.eig
    unstable = max(eig[("Table 3", "printed eq. (3)-(5)")].real)
    printed = [max(lam.real) for (d, m), lam in eig.items() if m.startswith("printed")]
    ours = max(max(lam.real) for (d, m), lam in eig.items() if m == "network (ours)")
    span = f"{g(min(printed), 4)} .. {g(max(printed), 4)} 1/s"
    return dict(
        eigenvalue_table=report.md_table(
            ["parameters", "model", "eigenvalues", "max real part"],
            [[d, m, _eig_text(lam), g(max(lam.real), 4)] for (d, m), lam in eig.items()]),
        statics_table=report.md_table(
            ["parameters", "model", "static stiffness (N/m)", "residual d/d(xs, xu, x3) (N/m)"],
            [[d, m, "undefined (k1 = k2: x3 drops out of eq. 4)" if k is None else g(k),
              ", ".join(g(x, 4) for x in res)] for (d, m), (k, res) in R.statics.items()]),
        stability_verdict=(
            f"* The printed system is **unstable** for every design the paper reports (largest "
            f"real parts {span}; ours {g(ours, 4)} at most): with Table 3 a body mode grows as "
            f"exp({g(unstable, 4)} t), doubling every {g(math.log(2) / unstable, 3)} s (figure "
            f"`printed_step.png`: on the step its body displacement reaches "
            f"{g(np.max(np.abs(R.h_printed['xs'])), 3)} m within {g(R.horizon['step'])} s, for "
            "a 0.02 m step). A network of springs and dampers cannot be unstable, so the "
            "printed equations cannot be what the paper simulated." if min(printed) > 0 else
            f"* Largest real parts of the printed system: {span} (ours at most {g(ours, 4)})."))


def _psd_notes(R):
    """Difference (b): the PSD ratios and the effect of doubling the PSD."""
    return dict(ratio_half={k: getattr(R.ratio_half, k)() for k in ("mean", "min", "max")},
                ratio_unit={"mean": R.ratio_unit.mean()}, sqrt2=math.sqrt(2),
                scale={k: R.scaled["passive"][k] / R.crit["random"]["passive"][k]
                       for k in ("acc_wk_rms", "dtl_rms", "sws_rms")})


def _landscape_notes(R):
    """Difference (c): the slice table, what the slices and the stationary
    optimum say about the paper's optimum."""
    so, rows, bullets = R.stat_opt, [], []
    for r in ROADS:
        ours, j_paper = R.twin_row[r], R.paper_rows[r]["cost"]
        lowest = slice_minima(R.landscape[(R.landscape.road == r)
                                          & (R.landscape.through == "paper")])
        rows.append([r, g(ours["cost"]), g(j_paper),
                     f"{g(100 * (j_paper / ours['cost'] - 1), 3)} %",
                     f"`{ours['active_bounds'] or 'none'}`",
                     "; ".join(f"{v} = {g(x)}" for v, x in lowest["value"].items())])
        moves = sorted(lowest.index[lowest["cost"] < j_paper * (1 - 1e-9)])
        bullets.append(f"* {r}: " + (
            f"the paper's optimum is not a minimum of our cost: changing {', '.join(moves)} "
            f"alone lowers J (lowest slice value {g(lowest['cost'].min())} vs {g(j_paper)}; "
            "`cost_landscape.png`)." if moves else
            "no single-variable move on the slice grid lowers J below the paper's optimum."))
    k2_low = TABLE5_BOUNDS["k2"][0]
    return dict(
        landscape_table=report.md_table(
            ["road", "J, our optimum", "J, paper optimum", "paper worse by", "our active bounds",
             f"minimum of each slice through the paper optimum ({R.n_slice} points)"], rows),
        slice_bullets="\n".join(bullets),
        box_note="* Our optima are the softest struts the Table 5 box allows (k1 and k2 on "
                 "their lower bounds on both roads): the cost, dominated by ACC (weight "
                 f"{TABLE4['acc']:g}) and DTL ({TABLE4['dtl']:g}), keeps falling toward softer "
                 "springs; the optimum is set by the box, not by a trade-off inside it."
                 if all({"k1:lower", "k2:lower"} <= set(R.twin_row[r]["active_bounds"].split(";"))
                        for r in ROADS) else "",
        stat_x={m: ", ".join(g(so[m][0][v]) for v in DESIGN_VARIABLES) for m in so},
        stat_bounds={m: so[m][0]["active_bounds"] or "none" for m in so},
        k2_note=f"  Neither ACC measure gives the paper's interior k2 = "
                f"{g(OPTIMA['random']['k2'])} N/m: the choice of measure does not explain it; "
                "the printed equations (a), with their negative static stiffness, describe a "
                "different system altogether."
                if all(abs(so[m][0]["k2"] - k2_low) < 1e-3 * k2_low for m in so) else "")


def _noise_notes(R):
    """Differences (d) and (e): the ES budget table; the road-noise table and
    how our optimum, the paper's and the stationary one compare across seeds."""
    seed_cols = [f"cost_seed{s}" for s in R.seeds]
    ours, paper, stat = (R.noise.iloc[i] for i in (0, 1, 3))
    gap, n_s = paper["mean"] - ours["mean"], len(R.seeds)
    stat_wins = int(np.sum(stat[seed_cols].to_numpy() < ours[seed_cols].to_numpy()))
    columns = ([("design", "design"),
                ("c1, k1, c2, k2", lambda row: ", ".join(g(row[v]) for v in DESIGN_VARIABLES))]
               + [(f"J seed {s}", _num(c, 4)) for s, c in zip(R.seeds, seed_cols)]
               + [("mean", _num("mean", 4)), ("std", _num("std", 2)),
                  ("stationary", _num("stationary", 4))])
    return dict(
        budget_table=report.frame_table(R.budget, BUDGET_MD), noise_table=report.frame_table(R.noise, columns),
        ours=ours, paper=paper, stat=stat, gap=gap,
        wins=int(np.sum(ours[seed_cols].to_numpy() < paper[seed_cols].to_numpy())),
        spread_note=f": the seed-to-seed spread is {g(ours['std'] / gap, 2)} times the gap, but "
                    "on each seed both designs see the same road (common random numbers), so "
                    "the gap is measured with far less noise than J itself"
                    if gap > 0 and ours["std"] > gap else "",
        overfit_note=" Our ES optimum is partly fitted to its realisation: it beats the "
                     f"stationary optimum on the seed it was optimised on (seed {R.seeds[0]}), "
                     f"but the stationary optimum beats it on {stat_wins} of {n_s} seeds (mean "
                     f"{g(stat['mean'], 4)} vs {g(ours['mean'], 4)})."
                     if stat[seed_cols[0]] > ours[seed_cols[0]] and stat["mean"] < ours["mean"]
                     else "")


def _pi_notes(R):
    """Differences (f) and (g): the gains as skyhook dampers; what the PI loop
    does to the suspension travel."""
    ours, paper, ps, ms = R.pi_row, R.pi_paper_row, R.pi_stat, R.twin_opt["random"].ms
    gains = (("paper, random", paper["random"], ps["paper"]),  # (time domain, stationary)
             ("ours (ES), random", ours["random"], ps["ours"]),
             ("stationary optimum (ES)", None, ps["optimum"]),
             ("paper, step", paper["step"], None), ("ours (ES), step", ours["step"], None))
    sws = {r: (R.crit[r]["twin"]["sws_rms"], R.crit[r]["active"]["sws_rms"],
               paper[r]["sws_rms"]) for r in ROADS}
    note = ""
    if all(p < t for t, _, p in sws.values()):
        note += (f" With its gains (kp = {g(PI_GAINS['random']['kp'])}) we find the same on "
                 "both roads.")
    if all(a > t for t, a, _ in sws.values()):
        note += (" Our gains raise it: they minimise J, where SWS weighs only "
                 f"{TABLE4['sws']:g}, and trade travel for body acceleration (the skyhook "
                 "holds the body still and lets the wheel move under it).")
    return dict(
        skyhook_table=report.md_table(
            ["gains", "kp (kg)", "ki = c_sky (N s/m)",
             "skyhook damping ratio on the random-road strut", "J (time domain)",
             "J (stationary, random)"],
            [[label, g((row or stat)["kp"]), g((row or stat)["ki"]),
              g((row or stat)["ki"] / (2 * math.sqrt(R.k_series * ms)), 3),
              g(row["cost"]) if row else "", g(stat["cost"]) if stat else ""]
             for label, row, stat in gains]),
        travel_table=report.md_table(
            ["road", "SWS twin (m)", "SWS PI, our gains (m)", "change",
             "SWS PI, paper gains (m)", "change"],
            [[r, g(t), g(a), f"{g(100 * (a / t - 1), 3)} %", g(p),
              f"{g(100 * (p / t - 1), 3)} %"] for r, (t, a, p) in sws.items()]),
        travel_note=note)
