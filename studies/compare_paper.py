"""Passive, optimised twin-accumulator and active PI quarter cars: the paper reproduced.

Hassan et al. compare three suspensions of one quarter car on an ISO 8608
class-D random road (20 m/s) and on a 0.02 m step at 2 s: the passive car of
Table 3, the twin-accumulator strut optimised by an evolution strategy
(Tables 5-7), and the same strut with an actuator driven by a PI controller
on body acceleration (Table 8). This script computes all of it itself,
seeded, and writes every figure and table of the paper (PNG + CSV) and a
report, ``REPORT.md``, into ``--out``:

* the twin strut optimised by the (mu, lambda)-ES on each road
  (:func:`design.paper.twin_problem`, Table 5 bounds, Table 4 weights);
* the PI gains tuned by the same ES on each road, on the optimised strut
  (:func:`design.paper.pi_problem`), next to the paper's gains;
* Fig. 4 (the road and its PSD against ISO 8608), Fig. 9-13 (time
  histories, three systems overlaid), Fig. 14 (RMS bars), Tables 6-8; the
  CSVs of the time histories (Fig. 4a, 9-13) hold them at the figures'
  resolution (:func:`design.study.figures.envelope`: the min and max of each
  of 1000 bins of the horizon), every sample with ``--full-series``;
* beyond the paper: frequency responses of the three systems, the cost
  landscape around both optima, the ES convergence, the literal printed
  equations (3)-(8) against the network, and the road-realisation noise.

Every number in the report comes from this run; re-running with the same
seeds gives the same ``REPORT.md`` bit for bit (wall times go to
``compare_paper_timing.json`` only). The report's fixed text is the template
``compare_paper_report.md`` beside this script: ``str.format`` fields, where
``{x:5}`` is ``x`` in 5 significant figures; the code computes the numbers,
the tables and the sentences that depend on the results.

Examples, from the project root::

    python studies/compare_paper.py                  # full run into results/
    python studies/compare_paper.py --quick --out quick_results   # a smoke test

Bad arguments give a one-line error on stderr and exit code 2.
"""

import argparse
import math
import sys
import time
from pathlib import Path
from dataclasses import replace
from types import SimpleNamespace

from design.study import cli
from design.study import files
from design.study import report
from design.study import figures

import numpy as np
import pandas as pd

from design.optimize.convergence import best_within
from design.problem.cost import weighted_cost
from design.optimize.landscape import slice_minima, slices
from design.evaluate.quantities import static_stiffness
from design.optimize.methods import ES_DEFAULTS, minimize
from design.paper import (DESIGN_VARIABLES, OPTIMA, PAPER_TABLES, PI_BOUNDS,
                          PI_GAINS, PI_INITIAL, RANDOM, STEP, TABLE4, TABLE5_BOUNDS, WEIGHTS,
                          pi_problem, twin_problem)
from design.problem.scenario import Scenario
from design.evaluate.shooting import MultipleShooting
from models import ActiveParameters, TwinParameters, active_pi, passive, twin
from models.frequency import eigenvalues, transmissibility
from models.printed import printed_twin, static_and_momentum
from models.road import ISO8608_GD, ISO8608_N0, RandomRoad, iso8608_psd, spatial_psd
from models.weighting import wk_gain

ROOT = Path(__file__).resolve().parents[1]
ROADS = ("random", "step")
DT = RANDOM.dt
"""Road sample time, s (the paper's scenarios)."""
HORIZON = {"random": RANDOM.horizon, "step": STEP.horizon}
QUICK_HORIZON = {"random": 4.0, "step": 4.0}
"""Simulated time per road, s (full run and ``--quick``)."""
QUICK_GENERATIONS = 3
PSD_LENGTH = 400.0
"""Seconds of the random road (8 km at 20 m/s) whose PSD Fig. 4b shows."""
WELCH_SEGMENT = 4096
"""Welch segment, samples (4.1 s, 82 m: resolution 0.012 cycles/m)."""
BUDGETS = (5, 10, 50)
"""ES generations the paper reports (its "5, 10 and 50 iterations")."""
PAPER_X = {road: [OPTIMA[road][v] for v in DESIGN_VARIABLES] for road in ROADS}
"""The paper's optimal designs (Tables 6 and 7) as design vectors."""
PAPER_PI = {road: [PI_GAINS[road][k] for k in ("kp", "ki")] for road in ROADS}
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


NO_VEHICLE = ("this study reproduces the paper's figures and tables, whose car is Table 3; "
              "run the other studies with --vehicle")
"""Why ``--vehicle`` is refused here."""


def build_parser():
    """The command-line parser."""
    p = cli.Parser(
        prog="compare_paper.py",
        description="Optimise the twin accumulator and tune the PI loop on both roads, "
                    "then reproduce the paper's figures and tables and write REPORT.md.")
    cli.flag(p, "--vehicle", f"refused: {NO_VEHICLE}", default=argparse.SUPPRESS)
    cli.flag(p, "--seed")
    cli.flag(p, "--road-seed", "the road the designs are optimised on")
    cli.flag(p, "--max-generations", f"per optimisation; default {ES_DEFAULTS['max_generations']}, "
                                 f"--quick {QUICK_GENERATIONS}")
    p.add_argument("--noise-seeds", type=cli.positive_int, default=None,
                   help="road seeds for the realisation-noise study (default 5; 2 with --quick)")
    cli.flag(p, "--quick", f"short horizons ({QUICK_HORIZON['random']:g} s), few "
                           "generations")
    g = p.add_argument_group("output")
    cli.add_output(g)
    g.add_argument("--full-series", action="store_true",
                   help="write every sample in the time-history CSVs (Fig. 4a, 9-13; "
                        "default: their min and max per 1/1000 of the horizon, as plotted)")
    return p


# ---------------------------------------------------------------- helpers

def simulate(model, params, profile, weighting=True):
    """One run from rest: (history DataFrame, criteria); ``weighting=False``
    leaves out the Wk filter (for models whose response may diverge)."""
    ev = MultipleShooting(model, len(profile) - 1, DT, weighting=weighting)
    res = ev.run(profile, model.p(params))
    return res.history, res.criteria


def _es(R, problem, x0=None):
    """``problem`` minimised by the ES of this run (its generations and seed),
    from ``x0`` (default: the problem's start)."""
    return cli.check_optimum(minimize(problem, "es", x0=None if x0 is None else np.array(x0),
                                      max_generations=R.max_generations, seed=R.args.seed),
                             f"the {R.max_generations}-generation ES run")


# ---------------------------------------------------------------- the study

def _setup(args, out):
    """The run's settings and scenarios (and the folder ``out``), as the
    namespace the sections fill in.

    The random road is the ISO 8608 class-D road of eq. (10) at 20 m/s with
    f0 = 0 and white-noise intensity 1/2 (models.road), one seeded
    realisation; every cost is normalised by the passive car of Table 3 on
    that same realisation.
    """
    quick = args.quick
    horizon = QUICK_HORIZON if quick else HORIZON
    scen = {"random": Scenario("random", CLASS, seeds=(args.road_seed,),  # the paper's start
                               horizon=horizon["random"], dt=DT, start="rest"),
            "step": Scenario("step", horizon=horizon["step"], dt=DT)}
    pick = cli.flag_or(args, {"max_generations": ES_DEFAULTS["max_generations"], "noise_seeds": 5},
                       {"max_generations": QUICK_GENERATIONS, "noise_seeds": 2})
    n_noise = pick("noise_seeds")
    return SimpleNamespace(
        args=args, out=out, quick=quick, horizon=horizon, scen=scen,
        max_generations=pick("max_generations"),
        n_slice=5 if quick else 17, seeds=[args.road_seed + i for i in range(n_noise)],
        road=RandomRoad(road_class=CLASS), table3=TwinParameters(),
        profiles={k: s.profiles()[0] for k, s in scen.items()})  # with their holds


def _optimise(R):
    """The twin strut by the ES on each road (start: Table 3, the paper's
    "initial values"), then the PI gains on the optimised strut (start: the
    paper's initial gains kp = 0, ki = 1); the paper's gains are evaluated
    on the same strut."""
    R.twin_prob, R.twin_row, R.twin_hist, R.twin_opt = {}, {}, {}, {}
    R.pi_row, R.pi_hist, R.pi_paper_row, R.pi_initial_row = {}, {}, {}, {}
    for r in ROADS:
        prob = R.twin_prob[r] = twin_problem(R.scen[r])
        res = _es(R, prob)
        R.twin_row[r], R.twin_hist[r] = report.result_row(prob, res), res.history
        R.twin_opt[r] = R.table3.replace(**{v: R.twin_row[r][v] for v in DESIGN_VARIABLES})
        prob = pi_problem(R.scen[r], R.twin_opt[r])
        res = _es(R, prob, PI_X0)
        R.pi_row[r], R.pi_hist[r] = report.result_row(prob, res), res.history
        R.pi_paper_row[r] = report.design_row(prob, PAPER_PI[r], "paper")
        R.pi_initial_row[r] = report.design_row(prob, list(PI_X0), "initial")


def _simulate(R):
    """The three systems from rest on each road; the criteria are RMS values
    over every sample of the horizon (the step road's 2 s at rest included)."""
    R.systems = {r: {"passive": (passive(), passive().defaults),
                     "twin": (twin(), R.twin_opt[r]),
                     "active": (active_pi(), ActiveParameters.from_twin(
                         R.twin_opt[r], kp=R.pi_row[r]["kp"], ki=R.pi_row[r]["ki"]))}
                 for r in ROADS}
    R.hist, R.crit = {r: {} for r in ROADS}, {r: {} for r in ROADS}
    for r in ROADS:
        for s, (model, params) in R.systems[r].items():
            R.hist[r][s], R.crit[r][s] = simulate(model, params, R.profiles[r])
    R.cost = {r: {s: float(weighted_cost(c, R.crit[r]["passive"], WEIGHTS)) for s, c in R.crit[r].items()}
              for r in ROADS}


def _frequency(R):
    """Transmissibility per unit road height of the random-road designs, from
    the linearisations; the PI loop in both realisations (integral and
    skyhook, c_sky = Ki), which must coincide for a start from rest."""
    R.f = np.logspace(-1, math.log10(50.0), 300)
    sky, active = active_pi("skyhook"), R.systems["random"]["active"][1]
    R.fr = {s: transmissibility(model, model.p(params), R.f, FR_OUTPUTS) for s, (model, params)
            in (R.systems["random"] | {"skyhook": (sky, active)}).items()}
    R.skyhook_fr_gap = max(float(np.max(np.abs(R.fr["active"][o] - R.fr["skyhook"][o])
                                        / np.abs(R.fr["skyhook"][o]))) for o in FR_OUTPUTS)
    acc, acc_sky = R.hist["random"]["active"]["acc"], simulate(sky, active,
                                                               R.profiles["random"])[0]["acc"]
    R.skyhook_time_gap = float(np.max(np.abs(acc_sky - acc)) / np.max(np.abs(acc)))


def _printed(R):
    """Difference (a): eigenvalues, static stiffness and momentum balance of our
    network and of the printed equations (3)-(8), and the printed car on the step."""
    models = {"network (ours)": twin(), "printed eq. (3)-(5)": printed_twin("3-5"),
              "printed eq. (6)-(8), Fa = 0": printed_twin("6-8")}
    designs = {"Table 3": R.table3} | {f"paper optimum, {r}": R.table3.replace(**OPTIMA[r])
                                       for r in ROADS}
    cases = [(d, m, model, dp) for d, dp in designs.items() for m, model in models.items()]
    cases.insert(len(models), ("Table 3", "passive", passive(), passive().defaults))
    R.eig = {(d, m): eigenvalues(model, model.p(p)) for d, m, model, p in cases}
    R.statics = {(d, m): static_and_momentum(model, model.p(p))
                 for d, m, model, p in cases if m != "passive"}
    R.h_printed, R.h_twin_t3 = (
        simulate(models[m], R.table3, R.profiles["step"], weighting=False)[0]
        for m in ("printed eq. (3)-(5)", "network (ours)"))


def _road_psd(R):
    """Fig. 4b's numbers: the PSD of a long stretch of the same realisation (its
    first ``horizon`` seconds are the simulated road: same seed, same leading
    samples) and of the same road driven by unit-intensity noise (plain
    randn / sqrt(dt)), against ISO 8608 Gd(n) and the class band."""
    road, profile = R.road, R.profiles["random"].values
    R.psd_length = max(PSD_LENGTH, R.horizon["random"])
    long = road.profile(DT, R.psd_length, R.args.road_seed)
    if not np.array_equal(long[:profile.size], profile):
        raise RuntimeError("the long road does not start with the simulated one")
    n, Gn, fq = spatial_psd(long, DT, road.speed, WELCH_SEGMENT)
    gd = iso8608_psd(n, road.road_class)
    R.psd = pd.DataFrame({"n": n, "f": fq, "G_welch": Gn,
                          "G_welch_unit_intensity": 2.0 * Gn,  # the same samples x sqrt(2)
                          "Gd": gd, "class_lower": gd / 2.0, "class_upper": gd * 2.0})


def _psd_convention(R):
    """Difference (b): our road's PSD over ISO Gd(n) (from Fig. 4b) with both
    noise intensities, and the same road doubled in PSD (x sqrt 2): RMS x sqrt 2,
    J unchanged."""
    psd = R.psd
    band = (psd["n"] >= 0.1) & (psd["n"] <= 2.0)
    R.ratio_half = psd["G_welch"][band] / psd["Gd"][band]
    R.ratio_unit = psd["G_welch_unit_intensity"][band] / psd["Gd"][band]
    doubled = R.profiles["random"].replace(math.sqrt(2.0) * R.profiles["random"].values)
    R.scaled = {s: simulate(*R.systems["random"][s], doubled)[1] for s in ("passive", "twin")}
    R.scaled_cost = float(weighted_cost(R.scaled["twin"], R.scaled["passive"], WEIGHTS))


def _landscape(R):
    """Difference (c): slices of our cost through our optimum and through the
    paper's, one design variable at a time over its Table 5 range; and the
    exact stationary optimum with either ACC measure."""
    R.landscape = pd.concat([slices(R.twin_prob[r], centre, R.n_slice).assign(
        road=r, through=through)[["road", "through", "variable", "value", "cost"]]
        for r in ROADS for through, centre in (
            ("ours", [R.twin_row[r][v] for v in DESIGN_VARIABLES]), ("paper", PAPER_X[r]))],
        ignore_index=True)
    R.paper_rows = {r: report.design_row(R.twin_prob[r], PAPER_X[r], "paper") for r in ROADS}
    R.initial_rows = {r: report.design_row(R.twin_prob[r], R.twin_prob[r].x0, "initial")
                      for r in ROADS}
    R.stat_opt = {}
    for measure in ("acc_wk", "acc"):
        sp = twin_problem(R.scen["random"], stationary=True, weights=replace(WEIGHTS, measure=measure))
        R.stat_opt[measure] = (report.result_row(sp, minimize(sp, "ipopt"), "ipopt_stationary"),
                               report.design_row(sp, PAPER_X["random"], "paper"))


def _budget(R):
    """Difference (d): the best cost each ES run had reached after the
    paper's budgets of generations (and after all of them)."""
    budgets = sorted(b for b in set(BUDGETS + (R.max_generations,)) if b <= R.max_generations)
    R.budget = pd.concat([best_within(hists[r], budgets).assign(problem=label, road=r)
                          for label, hists in (("twin", R.twin_hist), ("PI", R.pi_hist))
                          for r in ROADS], ignore_index=True)[
        ["problem", "road", "generations", "ran", "nfev", "best_cost"]]


def _noise(R):
    """Difference (e): our optimum (found on one realisation), the paper's,
    Table 3 and the stationary optimum, each on several road seeds (each
    normalised by the passive car on its own seed), and their exact
    stationary cost."""
    designs = {
        "ours (ES, seed %d)" % R.args.road_seed: [R.twin_row["random"][v]
                                                  for v in DESIGN_VARIABLES],
        "paper (Table 6)": PAPER_X["random"],
        "Table 3": list(R.twin_prob["random"].x0),
        "stationary optimum": [R.stat_opt["acc_wk"][0][v] for v in DESIGN_VARIABLES]}
    X = np.array(list(designs.values()))
    per_seed = np.array([twin_problem(R.scen["random"].replace(seeds=(s,)))(X)
                         for s in R.seeds])
    R.noise = pd.DataFrame(
        {"design": list(designs)} | {v: X[:, i] for i, v in enumerate(DESIGN_VARIABLES)}
        | {f"cost_seed{s}": per_seed[k] for k, s in enumerate(R.seeds)}
        | {"mean": per_seed.mean(axis=0),
           "std": per_seed.std(axis=0, ddof=1) if len(R.seeds) > 1 else np.zeros(len(X)),
           "stationary": twin_problem(R.scen["random"], stationary=True)(X)})


def _pi_stationary(R):
    """Difference (f): the PI gains on the stationary cost (skyhook
    realisation), ours, the paper's and the stationary optimum (by the ES,
    not IPOPT: the stationary gradient is NaN at kp = 0, a bound); the static
    stiffness of the random-road strut, for the skyhook damping ratio."""
    R.k_series = static_stiffness(twin(), twin().p(R.twin_opt["random"]))  # k1 k2 / (k1 + k2)
    prob = pi_problem(R.scen["random"], R.twin_opt["random"], stationary=True)
    R.pi_stat = {"ours": report.design_row(prob, [R.pi_row["random"][k] for k in ("kp", "ki")],
                                            "ours"),
                 "paper": report.design_row(prob, PAPER_PI["random"], "paper"),
                 "optimum": report.result_row(prob, _es(R, prob, PI_X0))}


def _write_tables(R):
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


DOING = {
    "optimise": "the twin strut by the ES on each road, then the PI gains on it",
    "simulate": "the three systems from rest on each road",
    "paper figures": "the road's PSD (Fig. 4b) and the paper's Fig. 4, 9-14",
    "frequency responses": "transmissibilities of the random-road designs",
    "printed equations": "eigenvalues and the step of the printed eq. (3)-(8) against ours",
    "psd convention": "our road's PSD over ISO 8608 with both noise intensities",
    "landscape": "slices of the cost through our optimum and the paper's",
    "budget": "the best cost after the paper's generation budgets",
    "road noise": "the optima on several road seeds, and the exact stationary costs",
    "pi": "the PI gains on the stationary cost", "report": "the tables and REPORT.md"}
"""What each section of :func:`_run` computes, said as it starts."""


def _run(args, argv):
    if hasattr(args, "vehicle"):
        raise cli.UsageError(f"--vehicle {args.vehicle}: {NO_VEHICLE}")
    out = cli.output_dir(args.out, ROOT / "results")
    log, seconds, t0 = cli.progress(args.quiet), {}, time.perf_counter()
    R, files = _setup(args, out), []
    for name, compute, draw in (  # each section: its numbers into R, then its figures
            ("optimise", _optimise, None), ("simulate", _simulate, None),
            ("paper figures", _road_psd, _paper_figures),
            ("frequency responses", _frequency, _fig_freq),
            ("printed equations", _printed, _fig_printed),
            ("psd convention", _psd_convention, None), ("landscape", _landscape, _fig_landscape),
            ("budget", _budget, _fig_es), ("road noise", _noise, None),
            ("pi", _pi_stationary, None), ("report", None, _write_tables)):
        log(f"compare_paper.py: {name}: {DOING[name]} ...")
        start = time.perf_counter()
        if compute:
            compute(R)
        if draw:
            files += draw(R)
        seconds[name] = round(time.perf_counter() - start, 3)  # to the timing JSON only
        log(f"compare_paper.py: {name} done ({seconds[name]:.1f} s)")
    total = round(time.perf_counter() - t0, 3)
    report.write_timing(out, "compare_paper", total, sections=seconds, quick=R.quick,
                         generations=R.max_generations)
    print(f"compare_paper.py: wrote {len(files) + 1} files into {out} in {total:.0f} s")
    for r in ROADS:
        print(f"  {r}: J twin {R.cost[r]['twin']:.4f}, J active {R.cost[r]['active']:.4f} "
              f"(kp {R.pi_row[r]['kp']:.4g} kg, ki {R.pi_row[r]['ki']:.4g} N s/m)")
    return 0


# ---------------------------------------------------------------- figures

def _paper_figures(R):
    """The paper's figures: Fig. 4, Fig. 9-13 and Fig. 14."""
    return (_fig04(R) + _history_figure(R, *FIG9, data=_fig09_data(R), row_height=2.8,
                                        sharex=False, lw=(0.7, 1.0))
            + [f for spec in PANEL_FIGURES for f in _panels(R, *spec)] + _fig14(R))


def _fig04(R):
    """Fig. 4: the class-D road in time (a) and its PSD against ISO 8608 (b)."""
    road, seed, profile = R.road, R.args.road_seed, R.profiles["random"].values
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


def _fig_freq(R):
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


def _fig_landscape(R):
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


def _fig_es(R):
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


def _fig_printed(R):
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
    xo = R.profiles["step"].values[:t.size]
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


main = cli.entry(build_parser, _run)
"""``main(argv=None)``: run the command line ``argv``; return the exit code."""

if __name__ == "__main__":
    sys.exit(main())
