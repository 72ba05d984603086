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
from design.study import report

import numpy as np
import pandas as pd

from design.optimize.convergence import best_within
from design.problem.cost import weighted_cost
from design.optimize.landscape import slices
from design.evaluate.quantities import static_stiffness
from design.optimize.methods import ES_DEFAULTS, minimize
from design.paper import (DESIGN_VARIABLES, OPTIMA, PI_GAINS, RANDOM, STEP, WEIGHTS,
                          pi_problem, twin_problem)
from design.problem.scenario import Scenario
from design.evaluate.shooting import MultipleShooting
from models import ActiveParameters, TwinParameters, active_pi, passive, twin
from models.frequency import eigenvalues, transmissibility
from models.printed import printed_twin, static_and_momentum
from models.road import RandomRoad, iso8608_psd, spatial_psd
from studies import _paper_figures as plots, _paper_report as prose
from studies._paper_report import BUDGETS, CLASS, DT, FR_OUTPUTS, PI_X0, ROADS

ROOT = Path(__file__).resolve().parents[1]
HORIZON = {"random": RANDOM.horizon, "step": STEP.horizon}
QUICK_HORIZON = {"random": 4.0, "step": 4.0}
"""Simulated time per road, s (full run and ``--quick``)."""
QUICK_GENERATIONS = 3
PSD_LENGTH = 400.0
"""Seconds of the random road (8 km at 20 m/s) whose PSD Fig. 4b shows."""
WELCH_SEGMENT = 4096
"""Welch segment, samples (4.1 s, 82 m: resolution 0.012 cycles/m)."""
PAPER_X = {road: [OPTIMA[road][v] for v in DESIGN_VARIABLES] for road in ROADS}
"""The paper's optimal designs (Tables 6 and 7) as design vectors."""
PAPER_PI = {road: [PI_GAINS[road][k] for k in ("kp", "ki")] for road in ROADS}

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
        profiles={k: s.profiles()[0].values for k, s in scen.items()})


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
    road, profile = R.road, R.profiles["random"]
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
    R.scaled = {s: simulate(*R.systems["random"][s], math.sqrt(2.0) * R.profiles["random"])[1]
                for s in ("passive", "twin")}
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
            ("paper figures", _road_psd, plots.paper_figures),
            ("frequency responses", _frequency, plots.fig_freq),
            ("printed equations", _printed, plots.fig_printed),
            ("psd convention", _psd_convention, None),
            ("landscape", _landscape, plots.fig_landscape),
            ("budget", _budget, plots.fig_es), ("road noise", _noise, None),
            ("pi", _pi_stationary, None), ("report", None, prose.write_tables)):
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


main = cli.entry(build_parser, _run)
"""``main(argv=None)``: run the command line ``argv``; return the exit code."""

if __name__ == "__main__":
    sys.exit(main())
