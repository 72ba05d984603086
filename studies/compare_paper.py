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
  histories, three systems overlaid), Fig. 14 (RMS bars), Tables 6-8;
* beyond the paper: frequency responses of the three systems, the cost
  landscape around both optima, the ES convergence, the literal printed
  equations (3)-(8) against the network, and the road-realisation noise.

Every number in the report comes from this run; re-running with the same
seeds gives the same ``REPORT.md`` bit for bit (wall times go to
``compare_paper_timing.json`` only).

Examples, from the project root::

    python studies/compare_paper.py                  # full run into results/
    python studies/compare_paper.py --quick --out quick_results   # a smoke test

Bad arguments give a one-line error on stderr and exit code 2.
"""

import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # studies/ is not a package
import _cli  # noqa: E402
import _report  # noqa: E402
import _figures  # noqa: E402

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from design.cost import Weights, weighted_cost  # noqa: E402
from design.optimize import ES_DEFAULTS, minimize  # noqa: E402
from design.paper import (DESIGN_VARIABLES, PAPER_TABLES, PI_BOUNDS, TABLE5_BOUNDS,  # noqa: E402
                          pi_problem, twin_problem)
from design.scenario import Scenario  # noqa: E402
from design.shooting import MultipleShooting  # noqa: E402
from models import ActiveParameters, TwinParameters, active_pi, passive, twin  # noqa: E402
from models.frequency import frequency_response  # noqa: E402
from models.printed import printed_twin, static_and_momentum  # noqa: E402
from models.road import ISO8608_GD, ISO8608_N0, RandomRoad, iso8608_psd, welch_psd  # noqa: E402
from models.weighting import wk_gain  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
ROADS = ("random", "step")
DT = 1e-3
"""Road sample time, s (the paper's scenarios)."""
HORIZON = {"random": 20.0, "step": 10.0}
QUICK_HORIZON = {"random": 4.0, "step": 4.0}
"""Simulated time per road, s (full run and ``--quick``)."""
QUICK_GENERATIONS = 3
PSD_LENGTH = 400.0
"""Seconds of the random road (8 km at 20 m/s) whose PSD Fig. 4b shows."""
WELCH_SEGMENT = 4096
"""Welch segment, samples (4.1 s, 82 m: resolution 0.012 cycles/m)."""
BUDGETS = (5, 10, 50)
"""ES generations the paper reports (its "5, 10 and 50 iterations")."""
PAPER_OPT = {road: {v: float(PAPER_TABLES[table][v][1]) for v in DESIGN_VARIABLES}
             for road, table in (("random", "table6_random"), ("step", "table7_step"))}
PAPER_KI = {"random": float(PAPER_TABLES["table8_pi"]["ki"][1]),
            "step": float(PAPER_TABLES["table8_pi"]["ki"][2])}
PI_X0 = (float(PAPER_TABLES["table8_pi"]["kp"][0]), float(PAPER_TABLES["table8_pi"]["ki"][0]))
"""The ES starts the PI gains at the paper's initial values (kp, ki) = (0, 1)."""
CLASS = "D"
CRITERIA = (  # key, label, unit: Fig. 14 and the criteria table
    ("acc_wk_rms", "ACC (Wk weighted)", "m/s^2"),
    ("acc_rms", "ACC (unweighted)", "m/s^2"),
    ("dtl_rms", "DTL", "N"),
    ("sws_rms", "SWS", "m"),
)
FIG_FILES = ("fig04a_road_profile", "fig04b_road_psd", "fig09_body_displacement",
             "fig10_random_response", "fig11_random_tire_deflection", "fig12_step_response",
             "fig13_step_tire_deflection", "fig14_rms", "freq_response", "cost_landscape",
             "es_convergence", "printed_eigenvalues", "printed_step")
"""Every figure written (PNG, and CSV beside it)."""
TABLE_FILES = ("criteria", "table6_random", "table7_step", "table8_pi", "es_budget",
               "road_noise")
"""Every table written as CSV (and in REPORT.md as Markdown)."""


def g(v, digits=5):
    """A number in ``digits`` significant figures, the report's only float format."""
    return _report.fmt(float(v), digits)


def build_parser():
    """The command-line parser."""
    p = _cli.Parser(
        prog="compare_paper.py",
        description="Optimise the twin accumulator and tune the PI loop on both roads, "
                    "then reproduce the paper's figures and tables and write REPORT.md.")
    p.add_argument("--seed", type=_cli.nonnegative_int, default=1,
                   help="seed of the evolution strategy")
    p.add_argument("--road-seed", type=_cli.nonnegative_int, default=1,
                   help="seed of the random road the designs are optimised on")
    p.add_argument("--generations", type=_cli.positive_int, default=None,
                   help=f"ES generations per optimisation (default {ES_DEFAULTS['generations']}; "
                        f"{QUICK_GENERATIONS} with --quick)")
    p.add_argument("--noise-seeds", type=_cli.positive_int, default=None,
                   help="road seeds for the realisation-noise study (default 5; 2 with --quick)")
    p.add_argument("--quick", action="store_true",
                   help=f"short horizons ({QUICK_HORIZON['random']:g} s) and few generations: "
                        "a smoke test")
    _cli.add_output(p.add_argument_group("output"))
    return p


# ---------------------------------------------------------------- helpers

def simulate(model, params, profile, window=None):
    """One run from rest: (history DataFrame, criteria)."""
    ev = MultipleShooting(model, len(profile) - 1, DT)
    res = ev.run(profile, model.p(params), window=window)
    return res.history, res.criteria


def cost_of(crit, ref, weights=Weights()):
    """The paper's normalised cost J of one criteria dict."""
    return float(weighted_cost(crit, ref, weights))


class Clock:
    """Wall times of the sections (written to the timing JSON only), logged as they end."""

    def __init__(self, log):
        self.t0 = self.last = time.perf_counter()
        self.sections, self.log = {}, log

    def lap(self, name):
        now = time.perf_counter()
        self.sections[name] = round(now - self.last, 3)
        self.last = now
        self.log(f"compare_paper.py: {name} done ({self.sections[name]:.1f} s)")

    def total(self):
        return round(time.perf_counter() - self.t0, 3)


# ---------------------------------------------------------------- the study

def _run(args, argv):
    # ---- setup ----
    # Horizons, budgets and the two scenarios. The random road is the ISO
    # 8608 class-D road of eq. (10) at 20 m/s with f0 = 0 and white-noise
    # intensity 1/2 (models.road), one seeded realisation; every cost is
    # normalised by the passive car of Table 3 on that same realisation.
    out = _cli.output_dir(args.out, default=ROOT / "results")
    quick = args.quick
    horizon = QUICK_HORIZON if quick else HORIZON
    generations = args.generations or (QUICK_GENERATIONS if quick else ES_DEFAULTS["generations"])
    n_noise = args.noise_seeds or (2 if quick else 5)
    n_slice = 5 if quick else 17
    clock = Clock(_cli.progress(args.quiet))
    road = RandomRoad(road_class=CLASS)
    scen = {"random": Scenario("random", CLASS, seeds=(args.road_seed,),
                               horizon=horizon["random"], dt=DT),
            "step": Scenario("step", horizon=horizon["step"], dt=DT)}
    profiles = {k: s.profiles()[0].values for k, s in scen.items()}
    table3 = TwinParameters()
    files = []

    # ---- optimise ----
    # The twin strut by the ES on each road (start: Table 3, the paper's
    # "initial values"), then the PI gains on the optimised strut (start:
    # the paper's initial gains kp = 0, ki = 1). The paper's gains are
    # evaluated on the same strut.
    twin_prob, twin_row, twin_hist, twin_opt = {}, {}, {}, {}
    pi_prob, pi_row, pi_hist, pi_paper_row, pi_initial_row = {}, {}, {}, {}, {}
    for r in ROADS:
        twin_prob[r] = twin_problem(scen[r])
        res = minimize(twin_prob[r], "es", generations=generations, seed=args.seed)
        twin_row[r], twin_hist[r] = _report.result_row(twin_prob[r], res), res.history
        twin_opt[r] = table3.replace(**{v: twin_row[r][v] for v in DESIGN_VARIABLES})
        pi_prob[r] = pi_problem(scen[r], twin_opt[r])
        res = minimize(pi_prob[r], "es", x0=np.array(PI_X0), generations=generations,
                       seed=args.seed)
        pi_row[r], pi_hist[r] = _report.result_row(pi_prob[r], res), res.history
        pi_paper_row[r] = _report.design_row(pi_prob[r], [0.0, PAPER_KI[r]], "paper")
        pi_initial_row[r] = _report.design_row(pi_prob[r], list(PI_X0), "initial")
    clock.lap("optimise")

    # ---- simulate ----
    # The three systems from rest on each road; the criteria are RMS values
    # over every sample of the horizon (the step road's 2 s at rest included).
    systems = {r: {"passive": (passive(), passive().defaults),
                   "twin": (twin(), twin_opt[r]),
                   "active": (active_pi(), ActiveParameters.from_twin(
                       twin_opt[r], kp=pi_row[r]["kp"], ki=pi_row[r]["ki"]))}
               for r in ROADS}
    hist, crit = {r: {} for r in ROADS}, {r: {} for r in ROADS}
    for r in ROADS:
        for s, (model, params) in systems[r].items():
            hist[r][s], crit[r][s] = simulate(model, params, profiles[r])
    cost = {r: {s: cost_of(crit[r][s], crit[r]["passive"]) for s in _figures.SYSTEMS}
            for r in ROADS}
    clock.lap("simulate")

    # ---- figures of the paper ----
    files += _fig04(out, road, args.road_seed, profiles["random"], horizon["random"])
    files += _fig_time(out, hist)
    files += _fig14(out, crit, cost)
    clock.lap("paper figures")

    # ---- beyond the paper: frequency responses ----
    # Transmissibility per unit road height of the random-road designs, from
    # the linearisations; the PI loop in both realisations (integral and
    # skyhook, c_sky = Ki), which must coincide for a start from rest.
    f = np.logspace(-1, math.log10(50.0), 300)
    fr_outputs = ("acc", "travel", "dtl")
    fr = {}
    for s, (model, params) in systems["random"].items():
        fr[s] = {o: np.abs(h) for o, h in
                 frequency_response(model, model.p(params), f, fr_outputs).items()}
    sky = active_pi("skyhook")
    fr["skyhook"] = {o: np.abs(h) for o, h in frequency_response(
        sky, sky.p(systems["random"]["active"][1]), f, fr_outputs).items()}
    files += _fig_freq(out, f, fr)
    skyhook_fr_gap = max(float(np.max(np.abs(fr["active"][o] - fr["skyhook"][o])
                                      / np.abs(fr["skyhook"][o]))) for o in fr_outputs)
    h_sky, _ = simulate(sky, systems["random"]["active"][1], profiles["random"])
    skyhook_time_gap = float(np.max(np.abs(h_sky["acc"] - hist["random"]["active"]["acc"]))
                             / np.max(np.abs(hist["random"]["active"]["acc"])))
    clock.lap("frequency responses")

    # ---- differences (a): the printed equations ----
    printed = {"3-5": printed_twin("3-5"), "6-8": printed_twin("6-8")}
    eig_sets = {"network (ours)": twin(), "printed eq. (3)-(5)": printed["3-5"],
                "printed eq. (6)-(8), Fa = 0": printed["6-8"], "passive": passive()}
    designs_a = {"Table 3": table3, "paper optimum, random": table3.replace(**PAPER_OPT["random"]),
                 "paper optimum, step": table3.replace(**PAPER_OPT["step"])}
    eig = {}
    for dname, dp in designs_a.items():
        for mname, model in eig_sets.items():
            params = passive().defaults if mname == "passive" else dp
            if mname == "passive" and dname != "Table 3":
                continue
            A = model.linearize(model.p(params))[0]
            eig[(dname, mname)] = np.sort_complex(np.linalg.eigvals(A))
    statics = {(dname, mname): static_and_momentum(model, model.p(dp))
               for dname, dp in designs_a.items()
               for mname, model in (("network (ours)", twin()),
                                    ("printed eq. (3)-(5)", printed["3-5"]),
                                    ("printed eq. (6)-(8), Fa = 0", printed["6-8"]))}
    h_printed, _ = simulate_weightless(printed["3-5"], table3, profiles["step"])
    files += _fig_printed(out, eig, h_printed, profiles["step"],
                          simulate_weightless(twin(), table3, profiles["step"])[0])
    clock.lap("printed equations")

    # ---- differences (b): the PSD convention ----
    psd = pd.read_csv(out / "fig04b_road_psd.csv")
    band = (psd["n"] >= 0.1) & (psd["n"] <= 2.0)
    ratio_half = psd["G_welch"][band] / psd["Gd"][band]
    ratio_unit = psd["G_welch_unit_intensity"][band] / psd["Gd"][band]
    scaled = {}  # the same road doubled in PSD (x sqrt 2): RMS x sqrt 2, J unchanged
    for s in ("passive", "twin"):
        model, params = systems["random"][s]
        scaled[s] = simulate(model, params, math.sqrt(2.0) * profiles["random"])[1]
    scaled_cost = cost_of(scaled["twin"], scaled["passive"])
    clock.lap("psd convention")

    # ---- differences (c): the cost landscape ----
    # Slices of our cost through our optimum and through the paper's, one
    # design variable at a time over its Table 5 range.
    landscape = []
    for r in ROADS:
        prob = twin_prob[r]
        for through, centre in (("ours", [twin_row[r][v] for v in DESIGN_VARIABLES]),
                                ("paper", [PAPER_OPT[r][v] for v in DESIGN_VARIABLES])):
            for i, v in enumerate(DESIGN_VARIABLES):
                grid = np.linspace(*TABLE5_BOUNDS[v], n_slice)
                X = np.tile(centre, (n_slice, 1))
                X[:, i] = grid
                for xv, j in zip(grid, prob(X)):
                    landscape.append({"road": r, "through": through, "variable": v,
                                      "value": float(xv), "cost": float(j)})
    landscape = pd.DataFrame(landscape)
    paper_rows = {r: _report.design_row(twin_prob[r], [PAPER_OPT[r][v] for v in DESIGN_VARIABLES],
                                  "paper") for r in ROADS}
    initial_rows = {r: _report.design_row(twin_prob[r], twin_prob[r].x0, "initial") for r in ROADS}
    stat_opt = {}
    for measure in ("acc_wk", "acc"):
        sp = twin_problem(scen["random"], stationary=True, weights=Weights(measure=measure))
        stat_opt[measure] = (_report.result_row(sp, minimize(sp, "ipopt"), "ipopt_stationary"),
                             _report.design_row(sp, [PAPER_OPT["random"][v] for v in DESIGN_VARIABLES],
                                          "paper"))
    files += _fig_landscape(out, landscape, twin_row, paper_rows)
    clock.lap("landscape")

    # ---- differences (d): the ES budget ----
    budget_rows = []
    for label, hists in (("twin", twin_hist), ("PI", pi_hist)):
        for r in ROADS:
            h = hists[r]
            for b in sorted(set(BUDGETS + (generations,))):
                if b > generations:
                    continue
                reached = h[h["generation"] <= b]
                budget_rows.append({"problem": label, "road": r, "generations": b,
                                    "ran": int(reached["generation"].iloc[-1]),
                                    "nfev": int(reached["nfev"].iloc[-1]),
                                    "best_cost": float(reached["best_so_far"].iloc[-1])})
    budget = pd.DataFrame(budget_rows)
    files += _fig_es(out, twin_hist, pi_hist)
    clock.lap("budget")

    # ---- differences (e): road-realisation noise ----
    # Our optimum (found on one realisation), the paper's, Table 3 and the
    # stationary optimum, each on several road seeds (each normalised by the
    # passive car on its own seed), and their exact stationary cost.
    noise_designs = {
        "ours (ES, seed %d)" % args.road_seed: [twin_row["random"][v] for v in DESIGN_VARIABLES],
        "paper (Table 6)": [PAPER_OPT["random"][v] for v in DESIGN_VARIABLES],
        "Table 3": list(twin_prob["random"].x0),
        "stationary optimum": [stat_opt["acc_wk"][0][v] for v in DESIGN_VARIABLES]}
    seeds = [args.road_seed + i for i in range(n_noise)]
    X = np.array(list(noise_designs.values()))
    per_seed = np.array([twin_problem(scen["random"].replace(seeds=(s,)))(X) for s in seeds])
    stat_twin = twin_problem(scen["random"], stationary=True)(X)
    noise = pd.DataFrame({"design": list(noise_designs)}
                         | {v: X[:, i] for i, v in enumerate(DESIGN_VARIABLES)}
                         | {f"cost_seed{s}": per_seed[k] for k, s in enumerate(seeds)}
                         | {"mean": per_seed.mean(axis=0),
                            "std": per_seed.std(axis=0, ddof=1) if n_noise > 1
                            else np.zeros(len(X)),
                            "stationary": stat_twin})
    clock.lap("road noise")

    # ---- differences (f): PI ----
    pi_stat_prob = pi_problem(scen["random"], twin_opt["random"], stationary=True)
    pi_stat = {"ours": _report.design_row(pi_stat_prob, [pi_row["random"]["kp"], pi_row["random"]["ki"]],
                                    "ours"),
               "paper": _report.design_row(pi_stat_prob, [0.0, PAPER_KI["random"]], "paper")}
    # (ES, not IPOPT: the stationary gradient is NaN at kp = 0, a bound)
    pi_stat["optimum"] = _report.result_row(pi_stat_prob, minimize(
        pi_stat_prob, "es", x0=np.array(PI_X0), generations=generations, seed=args.seed))
    clock.lap("pi")

    # ---- report ----
    tables = _tables(twin_row, paper_rows, initial_rows, pi_row, pi_paper_row, pi_initial_row,
                     crit, cost, stat_opt, stat_twin, noise_designs)
    for name, frame in tables.items():
        frame.to_csv(out / f"{name}.csv", index=False, float_format=_figures.CSV_FLOAT_FORMAT)
        files.append(out / f"{name}.csv")
    budget.to_csv(out / "es_budget.csv", index=False, float_format=_figures.CSV_FLOAT_FORMAT)
    noise.to_csv(out / "road_noise.csv", index=False, float_format=_figures.CSV_FLOAT_FORMAT)
    files += [out / "es_budget.csv", out / "road_noise.csv"]
    ctx = dict(args=args, quick=quick, horizon=horizon, generations=generations,
               n_slice=n_slice, seeds=seeds, twin_row=twin_row, pi_row=pi_row,
               pi_paper_row=pi_paper_row, paper_rows=paper_rows, initial_rows=initial_rows,
               crit=crit, cost=cost, tables=tables, eig=eig, statics=statics,
               h_printed=h_printed, ratio_half=ratio_half, ratio_unit=ratio_unit,
               scaled=scaled, scaled_cost=scaled_cost, landscape=landscape, stat_opt=stat_opt,
               budget=budget, noise=noise, pi_stat=pi_stat, skyhook_fr_gap=skyhook_fr_gap,
               skyhook_time_gap=skyhook_time_gap, twin_opt=twin_opt)
    ctx["markdown"] = {}
    report = _report_text(ctx)
    (out / "REPORT.md").write_text(report, encoding="utf-8")
    for name, text in ctx["markdown"].items():  # Tables 6-8 also on their own
        (out / f"{name}.md").write_text(text + "\n", encoding="utf-8")
        files.append(out / f"{name}.md")
    files.append(out / "REPORT.md")
    clock.lap("report")
    total = clock.total()
    _report.write_timing(out, "compare_paper", total, sections=clock.sections, quick=quick,
                         generations=generations)
    print(f"compare_paper.py: wrote {len(files) + 1} files into {out} in {total:.0f} s")
    for r in ROADS:
        print(f"  {r}: J twin {cost[r]['twin']:.4f}, J active {cost[r]['active']:.4f} "
              f"(kp {pi_row[r]['kp']:.4g} kg, ki {pi_row[r]['ki']:.4g} N s/m)")
    return 0


def simulate_weightless(model, params, profile):
    """One run from rest without the Wk filter (models whose response may diverge)."""
    ev = MultipleShooting(model, len(profile) - 1, DT, weighting=False)
    res = ev.run(profile, model.p(params))
    return res.history, res.criteria


# ---------------------------------------------------------------- figures

def _fig04(out, road, seed, profile, horizon):
    """Fig. 4: the class-D road in time (a) and its PSD against ISO 8608 (b)."""
    t = np.arange(profile.size) * DT
    fig, axes = _figures.new_figure(1, 1, row_height=3.0)
    ax = axes[0, 0]
    ax.plot(t, profile, color=_figures.EXTRA["road"]["color"], lw=0.8,
            label=f"class {road.road_class}, {road.speed:g} m/s, seed {seed}")
    _figures.finish(ax, "time t (s)", "road elevation xo (m)",
                    "Fig. 4a: ISO 8608 class-D random road (eq. 10, f0 = 0)")
    files = _figures.save(fig, out / "fig04a_road_profile.png",
                          pd.DataFrame({"t": t, "distance": road.speed * t, "xo": profile}),
                          float_format=_figures.HISTORY_FLOAT_FORMAT)

    # The PSD of a long stretch of the same realisation (its first `horizon`
    # seconds are the simulated road: same seed, same leading samples), and of
    # the same road driven by unit-intensity noise (plain randn / sqrt(dt)).
    long = road.profile(DT, max(PSD_LENGTH, horizon), seed)
    if not np.array_equal(long[:profile.size], profile):
        raise RuntimeError("the long road does not start with the simulated one")
    fq, G = welch_psd(long, DT, WELCH_SEGMENT)
    keep = fq > 0
    n, Gn = fq[keep] / road.speed, road.speed * G[keep]  # G(n) = v G(f), n = f / v
    Gn_unit = 2.0 * Gn  # intensity 1 instead of 1/2: the same samples times sqrt(2)
    gd = iso8608_psd(n, road.road_class)
    lower, upper = gd / 2.0, gd * 2.0  # class limits: 512e-6 .. 2048e-6 m^3 at n0 (class D)
    fig, axes = _figures.new_figure(1, 1, row_height=4.0, width=8)
    ax = axes[0, 0]
    ax.fill_between(n, lower, upper, color=_figures.EXTRA["iso"]["color"], alpha=0.15,
                    lw=0, label="class D band (limits 512e-6 .. 2048e-6 m$^3$ at n0)")
    ax.loglog(n, lower, color=_figures.EXTRA["iso"]["color"], lw=0.6, ls=":")
    ax.loglog(n, upper, color=_figures.EXTRA["iso"]["color"], lw=0.6, ls=":")
    ax.loglog(n, gd, color=_figures.EXTRA["iso"]["color"], lw=1.5,
              label=f"ISO 8608 Gd(n), Gd(n0) = {ISO8608_GD[road.road_class]:g} m$^3$")
    ax.loglog(n, Gn, color=_figures.EXTRA["road"]["color"], lw=0.8,
              label=f"Welch of our road ({max(PSD_LENGTH, horizon):g} s), intensity 1/2")
    ax.loglog(n, Gn_unit, color=_figures.EXTRA["reference"]["color"], lw=0.6, ls="--",
              label="same road with unit-intensity noise (randn/sqrt(dt))")
    ax.axvline(ISO8608_N0, color="0.6", lw=0.5)
    ax.set_xlim(n[0], 10.0)  # above ~10 cycles/m (200 Hz) the 1 kHz sampling aliases
    _figures.finish(ax, "spatial frequency n (cycles/m)", "displacement PSD G(n) (m$^3$)",
                    "Fig. 4b: road PSD against ISO 8608 class D", loc="lower left")
    data = pd.DataFrame({"n": n, "f": fq[keep], "G_welch": Gn, "G_welch_unit_intensity": Gn_unit,
                         "Gd": gd, "class_lower": lower, "class_upper": upper})
    return files + _figures.save(fig, out / "fig04b_road_psd.png", data)


PANELS = {  # output: (y label, title)
    "xs": ("body displacement xs (m)", "body displacement"),
    "acc": ("body acceleration (m/s$^2$)", "body acceleration"),
    "dtl": ("dynamic tire load (N)", "dynamic tire load"),
    "travel": ("suspension travel xu - xs (m)", "suspension travel"),
    "tire_deflection": ("wheel (tire) deflection xo - xu (m)", "wheel deflection"),
}
ROAD_TITLE = {"random": "class-D random road, 20 m/s", "step": "0.02 m step at 2 s"}


def _wide(h, outputs):
    """A wide CSV frame: t, xo, then <output>_<system> for the three systems."""
    data = {"t": h["passive"]["t"].to_numpy(), "xo": h["passive"]["xo"].to_numpy()}
    for o in outputs:
        for s in _figures.SYSTEMS:
            data[f"{o}_{s}"] = h[s][o].to_numpy()
    return pd.DataFrame(data)


def _panels(out, name, title, h, outputs, road, csv_outputs=None, road_on=()):
    fig, axes = _figures.new_figure(len(outputs), 1, row_height=2.2, sharex=True, title=title)
    t = h["passive"]["t"].to_numpy()
    for k, (ax, o) in enumerate(zip(axes[:, 0], outputs)):
        _figures.plot_systems(ax, t, {s: h[s][o].to_numpy() for s in _figures.SYSTEMS},
                              lw=0.6 if road == "random" else 1.0)
        if o in road_on:
            st = _figures.EXTRA["road"]
            ax.plot(t, h["passive"]["xo"], color=st["color"], ls=st["ls"], lw=0.8,
                    label=st["label"])
        _figures.finish(ax, "time t (s)" if k == len(outputs) - 1 else None, PANELS[o][0],
                        f"({'abcd'[k]}) {PANELS[o][1]}" if len(outputs) > 1 else None,
                        legend=False)
    handles = _figures.system_handles()
    if road_on:
        handles += axes[list(outputs).index(road_on[0]), 0].get_lines()[-1:]
    _figures.legend_above(fig, handles)
    return _figures.save(fig, out / f"{name}.png", _wide(h, csv_outputs or outputs),
                         float_format=_figures.HISTORY_FLOAT_FORMAT)


def _fig_time(out, hist):
    """Fig. 9-13: time histories, three systems overlaid."""
    files = []
    # Fig. 9: body displacement on both roads; long CSV with a road column.
    fig, axes = _figures.new_figure(2, 1, row_height=2.8,
                                    title="Fig. 9: body displacement, (a) random road, (b) step")
    frames = []
    for k, r in enumerate(ROADS):
        ax = axes[k, 0]
        h = hist[r]
        t = h["passive"]["t"].to_numpy()
        _figures.plot_systems(ax, t, {s: h[s]["xs"].to_numpy() for s in _figures.SYSTEMS},
                              lw=0.7 if r == "random" else 1.0)
        st = _figures.EXTRA["road"]
        ax.plot(t, h["passive"]["xo"], color=st["color"], ls=st["ls"], lw=0.8, label=st["label"])
        _figures.finish(ax, "time t (s)", "body displacement xs (m)",
                        f"({'ab'[k]}) {ROAD_TITLE[r]}", legend=False)
        frames.append(pd.concat([pd.DataFrame({"road": r}, index=range(len(t))),
                                 _wide(h, ("xs",)).rename(columns=lambda c: c.replace("xs_", ""))],
                                axis=1))
    _figures.legend_above(fig, _figures.system_handles() + axes[0, 0].get_lines()[-1:])
    files += _figures.save(fig, out / "fig09_body_displacement.png", pd.concat(frames),
                           float_format=_figures.HISTORY_FLOAT_FORMAT)
    four = ("acc", "dtl", "travel", "xs")
    files += _panels(out, "fig10_random_response",
                     "Fig. 10: suspension performance on the class-D random road",
                     hist["random"], four, "random", csv_outputs=("acc", "acc_wk") + four[1:])
    files += _panels(out, "fig11_random_tire_deflection",
                     "Fig. 11: wheel (tire) deflection on the random road",
                     hist["random"], ("tire_deflection",), "random")
    four = ("xs", "acc", "travel", "dtl")
    files += _panels(out, "fig12_step_response",
                     "Fig. 12: suspension performance on the 0.02 m step at 2 s",
                     hist["step"], four, "step", csv_outputs=("xs", "acc", "acc_wk", "travel", "dtl"),
                     road_on=("xs",))
    files += _panels(out, "fig13_step_tire_deflection",
                     "Fig. 13: wheel (tire) deflection on the step",
                     hist["step"], ("tire_deflection",), "step")
    return files


def _fig14(out, crit, cost):
    """Fig. 14: RMS bars of the criteria and the normalised cost, both roads."""
    items = CRITERIA + (("J", "J (normalised cost)", "-"),)
    fig, axes = _figures.new_figure(2, len(items), width=14, row_height=2.8,
                                    title="Fig. 14: RMS values over (top) the random road, "
                                          "(bottom) the step")
    rows = []
    for i, r in enumerate(ROADS):
        for j, (key, label, unit) in enumerate(items):
            vals = {s: (cost[r][s] if key == "J" else crit[r][s][key]) for s in _figures.SYSTEMS}
            _figures.bars(axes[i, j], vals,
                          f"{label} ({_figures.unit(unit)})" if unit != "-" else label,
                          title=f"{r}: {label}")
            rows.append({"road": r, "criterion": key, "unit": unit, **vals})
    _figures.legend_above(fig, _figures.system_handles(kind="patch"))
    files = _figures.save(fig, out / "fig14_rms.png", pd.DataFrame(rows))
    return files


def _fig_freq(out, f, fr):
    """Transmissibility per unit road height, three systems (and the skyhook), with |Wk|."""
    items = (("acc", "body acceleration / road\n|xs''/xo| (1/s$^2$)"),
             ("travel", "travel / road\n|(xu - xs)/xo| (-)"),
             ("dtl", "tire load / road\n|dtl/xo| (N/m)"))
    fig, axes = _figures.new_figure(3, 1, width=8, row_height=2.8, sharex=True,
                                    title="Transmissibility per unit road height "
                                          "(random-road designs)")
    data = {"f": f, "wk_gain": wk_gain(f)}
    for k, (o, ylabel) in enumerate(items):
        ax = axes[k, 0]
        _figures.plot_systems(ax, f, {s: fr[s][o] for s in _figures.SYSTEMS}, lw=1.2)
        st = _figures.EXTRA["skyhook"]
        ax.plot(f, fr["skyhook"][o], color=st["color"], ls=st["ls"], lw=1.2, label=st["label"])
        ax.set_xscale("log")
        ax.set_yscale("log")
        if o == "acc":
            ax2 = ax.twinx()
            ref = _figures.EXTRA["reference"]
            ax2.semilogx(f, data["wk_gain"], color=ref["color"], ls=ref["ls"], lw=1.0,
                         label="ISO 2631-1 |Wk| (right axis)")
            ax2.set_ylabel("|Wk| (-)")
            ax2.set_ylim(0, 1.2)
            ax2.legend(loc="lower right", fontsize="small")
        _figures.finish(ax, "frequency f (Hz)" if k == 2 else None, ylabel,
                        legend=(k == 0), loc="upper left")
        for s in _figures.SYSTEMS + ("skyhook",):
            data[f"{o}_{s}"] = fr[s][o]
    axes[2, 0].set_xlim(f[0], f[-1])
    return _figures.save(fig, out / "freq_response.png", pd.DataFrame(data))


def _fig_landscape(out, landscape, twin_row, paper_rows):
    fig, axes = _figures.new_figure(2, len(DESIGN_VARIABLES), width=14, row_height=2.7,
                                    title="Our cost J along each design variable, through our "
                                          "optimum and through the paper's")
    units = {"c1": "N s/m", "k1": "N/m", "c2": "N s/m", "k2": "N/m"}
    for i, r in enumerate(ROADS):
        for j, v in enumerate(DESIGN_VARIABLES):
            ax = axes[i, j]
            for through, colour, ls, label, row in (
                    ("ours", _figures.COLOURS["twin"], "-", "through our optimum", twin_row[r]),
                    ("paper", _figures.EXTRA["paper"]["color"], "--",
                     "through the paper's optimum", paper_rows[r])):
                d = landscape[(landscape.road == r) & (landscape.through == through)
                              & (landscape.variable == v)]
                ax.plot(d["value"], d["cost"], color=colour, ls=ls, marker=".", label=label)
                ax.plot([row[v]], [row["cost"]], marker="o" if through == "ours" else "s",
                        color=colour, ms=7, ls="none")
            _figures.finish(ax, f"{v} ({units[v]})", "cost J (-)" if j == 0 else None,
                            f"{r} road", legend=(i == 0 and j == 0))
    return _figures.save(fig, out / "cost_landscape.png", landscape)


def _fig_es(out, twin_hist, pi_hist):
    fig, axes = _figures.new_figure(1, 2, width=11, row_height=3.2,
                                    title="ES convergence: best cost so far")
    rows = []
    for ax, label, hists, system in ((axes[0, 0], "twin", twin_hist, "twin"),
                                     (axes[0, 1], "PI", pi_hist, "active")):
        for r, ls in (("random", "-"), ("step", "--")):
            h = hists[r]
            ax.plot(h["generation"], h["best_so_far"], color=_figures.COLOURS[system], ls=ls,
                    marker=".", label=f"{r} road")
            rows += [{"problem": label, "road": r, "generation": int(a), "nfev": int(b),
                      "best": float(c), "best_so_far": float(d)}
                     for a, b, c, d in zip(h["generation"], h["nfev"], h["best"], h["best_so_far"])]
        for b in BUDGETS:
            ax.axvline(b, color="0.7", lw=0.5)
        _figures.finish(ax, "generation (24 evaluations each)", "best cost J (-)",
                        f"{'twin strut (c1, k1, c2, k2)' if label == 'twin' else 'PI gains (kp, ki)'}")
    return _figures.save(fig, out / "es_convergence.png", pd.DataFrame(rows))


def _fig_printed(out, eig, h_printed, step_profile, h_twin_t3):
    markers = {"network (ours)": ("o", _figures.COLOURS["twin"]),
               "printed eq. (3)-(5)": ("x", _figures.EXTRA["paper"]["color"]),
               "printed eq. (6)-(8), Fa = 0": ("+", "#b8860b"),
               "passive": ("s", _figures.COLOURS["passive"])}
    fig, axes = _figures.new_figure(1, 1, width=9.5, row_height=4.0,
                                    title="Eigenvalues, Table 3 parameters: the network "
                                          "against the printed equations")
    ax = axes[0, 0]
    rows = []
    for (dname, mname), lam in eig.items():
        if dname == "Table 3":
            m, c = markers[mname]
            ax.plot(lam.real, lam.imag, marker=m, color=c, ls="none", ms=8, mfc="none",
                    label=mname)
        rows += [{"design": dname, "model": mname, "re": float(z.real), "im": float(z.imag)}
                 for z in lam]
    ax.axvline(0, color="k", lw=0.8)
    ax.axvspan(0, ax.get_xlim()[1], color="#e0531f", alpha=0.07, lw=0, label="unstable half-plane")
    _figures.finish(ax, "real part (1/s)", "imaginary part (rad/s)", legend=False)
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize="small")
    files = _figures.save(fig, out / "printed_eigenvalues.png", pd.DataFrame(rows))

    t = h_printed["t"].to_numpy()
    fig, axes = _figures.new_figure(1, 1, width=8, row_height=3.6,
                                    title="Body displacement on the step, Table 3 parameters")
    ax = axes[0, 0]
    ax.semilogy(t, np.abs(h_twin_t3["xs"]), color=_figures.COLOURS["twin"], lw=1.2,
                label="network (ours), Table 3")
    ax.semilogy(t, np.abs(h_printed["xs"]), color=_figures.EXTRA["paper"]["color"], lw=1.2,
                ls="--", label="printed eq. (3)-(5), Table 3")
    st = _figures.EXTRA["road"]
    ax.semilogy(t, step_profile[:t.size], color=st["color"], ls=st["ls"], label=st["label"])
    ax.set_ylim(1e-4, None)
    _figures.finish(ax, "time t (s)", "|body displacement xs| (m)", loc="upper left")
    data = pd.DataFrame({"t": t, "xo": step_profile[:t.size], "xs_network": h_twin_t3["xs"],
                         "xs_printed_3_5": h_printed["xs"]})
    return files + _figures.save(fig, out / "printed_step.png", data,
                                 float_format=_figures.HISTORY_FLOAT_FORMAT)


# ---------------------------------------------------------------- tables

def _tables(twin_row, paper_rows, initial_rows, pi_row, pi_paper_row, pi_initial_row, crit,
            cost, stat_opt, stat_twin, noise_designs):
    """The tables as DataFrames (numbers), in report order."""
    rows = []
    for r in ROADS:
        for s in _figures.SYSTEMS:
            rows.append({"road": r, "system": s, **{k: crit[r][s][k] for k, _, _ in CRITERIA},
                         "J": cost[r][s],
                         "fa_rms": crit[r][s].get("fa_rms", 0.0),
                         "power_mean": crit[r][s].get("power_mean", 0.0)})
        pr = pi_paper_row[r]
        rows.append({"road": r, "system": "active_paper_gains",
                     **{k: pr[k] for k, _, _ in CRITERIA}, "J": pr["cost"],
                     "fa_rms": math.nan, "power_mean": math.nan})
    tables = {"criteria": pd.DataFrame(rows)}
    units = {"c1": "N s/m", "k1": "N/m", "c2": "N s/m", "k2": "N/m"}
    for r, name in (("random", "table6_random"), ("step", "table7_step")):
        table = PAPER_TABLES[name]
        t = [{"parameter": v, "unit": units[v], "initial": float(table[v][0]),
              "paper_optimal": float(table[v][1]), "our_optimal": twin_row[r][v],
              "lower": TABLE5_BOUNDS[v][0], "upper": TABLE5_BOUNDS[v][1]}
             for v in DESIGN_VARIABLES]
        t.append({"parameter": "J (our evaluator)", "unit": "-", "initial": initial_rows[r]["cost"],
                  "paper_optimal": paper_rows[r]["cost"], "our_optimal": twin_row[r]["cost"],
                  "lower": math.nan, "upper": math.nan})
        if r == "random":
            t.append({"parameter": "J (stationary)", "unit": "-", "initial": stat_twin[2],
                      "paper_optimal": stat_twin[1], "our_optimal": stat_twin[0],
                      "lower": math.nan, "upper": math.nan})
        tables[name] = pd.DataFrame(t)
    t8 = PAPER_TABLES["table8_pi"]
    t = []
    for v, unit in (("kp", "kg"), ("ki", "N s/m")):
        t.append({"gain": v, "unit": unit, "initial": float(t8[v][0]),
                  "paper_random": float(t8[v][1]), "paper_step": float(t8[v][2]),
                  "ours_random": pi_row["random"][v], "ours_step": pi_row["step"][v]})
    t.append({"gain": "J (our evaluator)", "unit": "-", "initial": math.nan,
              "paper_random": pi_paper_row["random"]["cost"],
              "paper_step": pi_paper_row["step"]["cost"],
              "ours_random": pi_row["random"]["cost"], "ours_step": pi_row["step"]["cost"]})
    t.append({"gain": "J at the initial gains", "unit": "-", "initial": math.nan,
              "paper_random": math.nan, "paper_step": math.nan,
              "ours_random": pi_initial_row["random"]["cost"],
              "ours_step": pi_initial_row["step"]["cost"]})
    tables["table8_pi"] = pd.DataFrame(t)
    return tables


# ---------------------------------------------------------------- report

def _eig_text(lam):
    parts = []
    for z in lam:
        if abs(z.imag) < 1e-9:
            parts.append(g(z.real, 4))
        elif z.imag > 0:
            parts.append(f"{g(z.real, 4)} ± {g(z.imag, 4)}j")
    return ", ".join(parts)


def _report_text(c):
    a = c["args"]
    flags = (f"--seed {a.seed} --road-seed {a.road_seed} --generations {c['generations']} "
             f"--noise-seeds {len(c['seeds'])}" + (" --quick" if c["quick"] else ""))
    H, crit, cost = c["horizon"], c["crit"], c["cost"]
    twin_row, pi_row, pi_paper_row = c["twin_row"], c["pi_row"], c["pi_paper_row"]
    L = []
    w = L.append
    w("# Passive, optimised twin-accumulator and active PI quarter cars: the paper reproduced\n")
    w("Generated by `studies/compare_paper.py`; do not edit by hand. Every number below "
      "was computed by that run; the paper's values are quoted from its Tables 3-8.\n")
    if c["quick"]:
        w("**Quick run** (`--quick`): short horizons and few ES generations, a smoke test. "
          "The numbers are not the study's results.\n")

    # ---- what was run
    w("## What was run\n")
    w("```\npython studies/compare_paper.py " + flags + "\n```\n")
    w("(the figures, CSVs and this report are in the folder of this file).\n")
    w(f"* **Roads.** Random: ISO 8608 class D, Gd(n0) = {g(ISO8608_GD[CLASS])} m^3 at "
      f"n0 = {g(ISO8608_N0)} cycles/m, 20 m/s, eq. (10) with f0 = 0 (a random walk), road seed "
      f"{a.road_seed}, {g(H['random'])} s. Step: 0.02 m at t = 2 s, {g(H['step'])} s.")
    w(f"* **Simulation.** From rest at static equilibrium, dt = {g(DT)} s, classical RK4 with "
      "one step per road sample (the road held over each sample), "
      "`design.shooting.MultipleShooting`.")
    w("* **PSD convention.** ISO 8608 Gd(n) is one-sided; eq. (10) is driven by white noise "
      "of two-sided intensity W = 1/2, which makes the one-sided spatial PSD of the profile "
      "equal to Gd(n) (plain `randn/sqrt(dt)`, W = 1, doubles it: difference (b)).")
    w("* **Criteria.** RMS over every sample of the horizon (the step road's 2 s at rest "
      "included): ACC = ISO 2631-1 Wk-weighted RMS body acceleration (the paper's section 6.1 "
      "says \"frequency weighted\"; the unweighted RMS is also shown), DTL = RMS of "
      "kt (xo - xu), SWS = RMS of xu - xs.")
    w("* **Cost.** J = 0.5 ACC/ACC_p + 0.45 DTL/DTL_p + 0.05 SWS/SWS_p (Table 4), normalised "
      "by the passive car of Table 3 on the same road realisation, so J(passive) = 1.")
    w(f"* **Optimiser.** Self-adaptive (mu, lambda) = ({ES_DEFAULTS['mu']}, {ES_DEFAULTS['lam']}) "
      f"evolution strategy, step 0.3 of the box, {c['generations']} generations, ES seed "
      f"{a.seed}. Twin strut: c1, k1, c2, k2 in the Table 5 box, start at Table 3. PI gains: "
      f"kp in [{g(PI_BOUNDS['kp'][0])}, {g(PI_BOUNDS['kp'][1])}] kg, ki in "
      f"[{g(PI_BOUNDS['ki'][0])}, {g(PI_BOUNDS['ki'][1])}] N s/m, start at the paper's initial "
      f"gains (kp, ki) = ({g(PI_X0[0])}, {g(PI_X0[1])}), on the strut optimised for the same road.")
    w("* **Models.** Passive eq. (1)-(2); the twin strut as the network of Fig. 1-2b "
      "(c1 parallel to k1 in series with k2 || c2, massless node x3), not the printed "
      "eq. (3)-(8) (difference (a)); the PI loop on body acceleration solved exactly "
      "(`models.active_pi`).\n")

    # ---- results
    w("## Results\n")
    w("Criteria of the three systems on each road (our tuned PI; the paper's gains "
      "kp = 0, ki = 1904 / 800 N s/m on the same strut in the last row of each road).\n")
    names = {"passive": "passive (Table 3)", "twin": "twin, optimised",
             "active": "active twin + PI (our gains)", "active_paper_gains":
             "active twin + PI (paper gains)"}
    rows = []
    for _, row in c["tables"]["criteria"].iterrows():
        rows.append([row["road"], names[row["system"]]] + [g(row[k]) for k, _, _ in CRITERIA]
                    + [g(row["J"])])
    w(_report.md_table(["road", "system"] + [f"{lab} ({u})" for _, lab, u in CRITERIA] + ["J"], rows))
    w("")
    for r in ROADS:
        acc_gain = 1 - crit[r]["active"]["acc_wk_rms"] / crit[r]["twin"]["acc_wk_rms"]
        w(f"* {r}: the optimised twin gives J = {g(cost[r]['twin'])}; the PI loop lowers the "
          f"Wk-weighted body acceleration of that strut by {g(100 * acc_gain, 3)} % "
          f"(J = {g(cost[r]['active'])}), with an actuator force of "
          f"{g(crit[r]['active']['fa_rms'])} N RMS.")
    w("")

    # ---- tables 6-8
    for r, name, label in (("random", "table6_random", "Table 6: optimal strut, random road"),
                           ("step", "table7_step", "Table 7: optimal strut, step road")):
        w(f"### {label}\n")
        rows = [[row["parameter"], row["unit"], g(row["initial"]), g(row["paper_optimal"]),
                 g(row["our_optimal"]),
                 "" if math.isnan(row["lower"]) else f"{g(row['lower'])} .. {g(row['upper'])}"]
                for _, row in c["tables"][name].iterrows()]
        c["markdown"][name] = _report.md_table(["parameter", "unit", "initial", "paper optimal",
                                        "our optimal (ES)", "Table 5 range"], rows)
        w(c["markdown"][name])
        w(f"\nOur ES optimum sits on the bounds `{twin_row[r]['active_bounds'] or 'none'}`. "
          "J is evaluated on our evaluator (this road realisation)"
          + ("; J (stationary) is the exact infinite-horizon value (Lyapunov equation)."
             if r == "random" else ".") + "\n")
    w("### Table 8: PI gains\n")
    rows = [[row["gain"], row["unit"], g(row["initial"]) if not math.isnan(row["initial"]) else "",
             *[g(row[k]) if not math.isnan(row[k]) else "" for k in
               ("paper_random", "paper_step", "ours_random", "ours_step")]]
            for _, row in c["tables"]["table8_pi"].iterrows()]
    c["markdown"]["table8_pi"] = _report.md_table(["gain", "unit", "initial", "paper, random",
                                           "paper, step", "ours (ES), random", "ours (ES), step"],
                                          rows)
    w(c["markdown"]["table8_pi"])
    w("\nBoth gain sets act on our optimised strut of the same road; \"J at the initial gains\" "
      "is (kp, ki) = (0, 1), practically the optimised twin.\n")

    # ---- figures
    w("## Figures\n")
    captions = {
        "fig04a_road_profile": "Fig. 4a: the class-D road of the random-road simulations.",
        "fig04b_road_psd": "Fig. 4b: its PSD (Welch, 8 km of the same realisation) against "
                           "ISO 8608 Gd(n) and the class-D band.",
        "fig09_body_displacement": "Fig. 9: body displacement, random road and step.",
        "fig10_random_response": "Fig. 10: body acceleration, dynamic tire load, suspension "
                                 "travel, body displacement on the random road.",
        "fig11_random_tire_deflection": "Fig. 11: wheel (tire) deflection, random road.",
        "fig12_step_response": "Fig. 12: body displacement, acceleration, travel, tire load "
                               "on the step.",
        "fig13_step_tire_deflection": "Fig. 13: wheel (tire) deflection, step.",
        "fig14_rms": "Fig. 14: RMS bars and the cost J, both roads.",
        "freq_response": "Beyond the paper: transmissibility per unit road height "
                         "(random-road designs) with the ISO 2631-1 Wk gain.",
        "cost_landscape": "Difference (c): our cost along each variable through both optima.",
        "es_convergence": "Difference (d): ES convergence.",
        "printed_eigenvalues": "Difference (a): eigenvalues of the network and of the printed "
                               "equations.",
        "printed_step": "Difference (a): the printed eq. (3)-(5) on the step.",
    }
    for name in FIG_FILES:
        w(f"![{captions[name]}]({name}.png)\n")
        w(f"*{captions[name]}* Data: [{name}.csv]({name}.csv).\n")

    # ---- differences
    w("## Where our results differ from the paper and why\n")
    eig, statics = c["eig"], c["statics"]
    w("### (a) The printed equations (3)-(8) are not the network of Fig. 1-2\n")
    w("We build the twin car exactly as printed (eq. 3: body force k1 (xu - x3) + c1 (xu' - xs'); "
      "eq. 4: k1 (x3 - xs) = c2 (xu' - x3') - k2 (xu - x3); eq. 5 for the wheel; eq. 6 keeps "
      "k2 (xu - x3) on the body) and compare its eigenvalues with our network's (1/s):\n")
    rows = []
    for (dname, mname), lam in eig.items():
        rows.append([dname, mname, _eig_text(lam), g(max(lam.real), 4)])
    w(_report.md_table(["parameters", "model", "eigenvalues", "max real part"], rows))
    lam_p = eig[("Table 3", "printed eq. (3)-(5)")]
    unstable = max(lam_p.real)
    printed_max = [max(lam.real) for (d, m), lam in eig.items() if m.startswith("printed")]
    ours_max = [max(lam.real) for (d, m), lam in eig.items() if m == "network (ours)"]
    w("")
    if min(printed_max) > 0:
        w(f"* The printed system is **unstable** for every design the paper reports (largest "
          f"real parts {g(min(printed_max), 4)} .. {g(max(printed_max), 4)} 1/s; ours "
          f"{g(max(ours_max), 4)} at most): with Table 3 a body mode grows as "
          f"exp({g(unstable, 4)} t), doubling every {g(math.log(2) / unstable, 3)} s "
          f"(figure `printed_step.png`: on the step its body displacement reaches "
          f"{g(np.max(np.abs(c['h_printed']['xs'])), 3)} m within {g(H['step'])} s, for a "
          "0.02 m step). A network of springs and dampers cannot be unstable, so the "
          "printed equations cannot be what the paper simulated.")
    else:
        w(f"* Largest real parts of the printed system: {g(min(printed_max), 4)} .. "
          f"{g(max(printed_max), 4)} 1/s (ours at most {g(max(ours_max), 4)}).")
    rows = []
    for (dname, mname), (k_static, res) in statics.items():
        ks = ("undefined (k1 = k2: x3 drops out of eq. 4)" if k_static is None
              else g(k_static))
        rows.append([dname, mname, ks, ", ".join(g(x, 4) for x in res)])
    w("* Static strut stiffness (the strut force on the body per unit static travel, the "
      "node x3 in equilibrium; for the network k1 k2 / (k1 + k2)) and Newton's third law "
      "(the residual ms xs'' + mu xu'' - kt (xo - xu), zero when the strut pushes body and "
      "wheel equally and oppositely):\n")
    w(_report.md_table(["parameters", "model", "static stiffness (N/m)",
                "residual d/d(xs, xu, x3) (N/m)"], rows))
    w("\n  The sign of k2 in eq. (4) turns the series stiffness k1 k2 / (k1 + k2) into "
      "k1^2 / (k1 - k2) (eq. 3) or k1 k2 / (k1 - k2) (eq. 6): undefined for Table 3 "
      "(k1 = k2) and negative for both of the paper's optima (k2 > k1). The printed strut "
      "also creates momentum (nonzero residual). We simulate the network, whose residual "
      "is zero and whose static stiffness is the series value.\n")

    w("### (b) The PSD convention (factor 2)\n")
    rh, ru = c["ratio_half"], c["ratio_unit"]
    w(f"Over 0.1-2 cycles/m the Welch PSD of our road divided by ISO Gd(n) has mean "
      f"{g(rh.mean(), 4)} (range {g(rh.min(), 3)} .. {g(rh.max(), 3)}, Fig. 4b); the same "
      f"generator driven by plain `randn/sqrt(dt)` (unit intensity) gives {g(ru.mean(), 4)}, "
      "i.e. class D read as twice its geometric mean (2048e-6 m^3 at n0, the class's upper "
      "limit, which several public generators use). For these linear models every RMS scales "
      "with the square root of the PSD level:")
    s, base = c["scaled"], crit["random"]
    w(f"doubling the PSD multiplies the passive car's ACC by "
      f"{g(s['passive']['acc_wk_rms'] / base['passive']['acc_wk_rms'])}, DTL by "
      f"{g(s['passive']['dtl_rms'] / base['passive']['dtl_rms'])} and SWS by "
      f"{g(s['passive']['sws_rms'] / base['passive']['sws_rms'])} (sqrt 2 = {g(math.sqrt(2))}), "
      f"while J(twin) stays {g(c['scaled_cost'])} (vs {g(cost['random']['twin'])}): "
      "the normalised cost and hence the optimum do not depend on the convention, the "
      "absolute RMS values of Fig. 14 do.\n")

    w("### (c) The cost landscape near the paper's optimum\n")
    rows = []
    ls = c["landscape"]
    for r in ROADS:
        pr, orow = c["paper_rows"][r], twin_row[r]
        best_at = []
        for v in DESIGN_VARIABLES:
            d = ls[(ls.road == r) & (ls.through == "paper") & (ls.variable == v)]
            best_at.append(f"{v} = {g(d['value'].iloc[int(np.argmin(d['cost']))])}")
        rows.append([r, g(orow["cost"]), g(pr["cost"]),
                     f"{g(100 * (pr['cost'] / orow['cost'] - 1), 3)} %",
                     f"`{orow['active_bounds'] or 'none'}`", "; ".join(best_at)])
    w(_report.md_table(["road", "J, our optimum", "J, paper optimum", "paper worse by",
                "our active bounds", "minimum of each slice through the paper optimum "
                f"({c['n_slice']} points)"], rows))
    so = c["stat_opt"]
    w("")
    for r in ROADS:
        d = ls[(ls.road == r) & (ls.through == "paper")]
        j_paper = c["paper_rows"][r]["cost"]
        moves = sorted({v for v, j in zip(d["variable"], d["cost"]) if j < j_paper * (1 - 1e-9)})
        w(f"* {r}: " + (f"the paper's optimum is not a minimum of our cost: changing "
                        f"{', '.join(moves)} alone lowers J (lowest slice value "
                        f"{g(d['cost'].min())} vs {g(j_paper)}; `cost_landscape.png`)."
                        if moves else "no single-variable move on the slice grid lowers J "
                        "below the paper's optimum."))
    soft = all({"k1:lower", "k2:lower"} <= set(twin_row[r]["active_bounds"].split(";"))
               for r in ROADS)
    if soft:
        w("* Our optima are the softest struts the Table 5 box allows (k1 and k2 on their "
          "lower bounds on both roads): the cost, dominated by ACC (weight 0.5) and DTL "
          "(0.45), keeps falling toward softer springs; the optimum is set by the box, "
          "not by a trade-off inside it.")
    w(f"* The exact stationary optimum (IPOPT on the Lyapunov cost, random road): with "
      f"Wk-weighted ACC ({', '.join(g(so['acc_wk'][0][v]) for v in DESIGN_VARIABLES)}), bounds "
      f"`{so['acc_wk'][0]['active_bounds'] or 'none'}`, J = {g(so['acc_wk'][0]['cost'])} vs "
      f"{g(so['acc_wk'][1]['cost'])} at the paper's optimum; with unweighted ACC "
      f"({', '.join(g(so['acc'][0][v]) for v in DESIGN_VARIABLES)}), bounds "
      f"`{so['acc'][0]['active_bounds'] or 'none'}`, J = {g(so['acc'][0]['cost'])} vs "
      f"{g(so['acc'][1]['cost'])}.")
    if all(abs(so[m][0]["k2"] - TABLE5_BOUNDS["k2"][0]) < 1e-3 * TABLE5_BOUNDS["k2"][0]
           for m in so):
        w("  Neither ACC measure gives the paper's interior k2 = 18801 N/m: the choice of "
          "measure does not explain it; the printed equations (a), with their negative "
          "static stiffness, describe a different system altogether.")
    w("")

    w("### (d) The ES budget\n")
    rows = [[row["problem"], row["road"], int(row["generations"]), int(row["nfev"]),
             g(row["best_cost"])] + ([f"stopped at {int(row['ran'])}"]
                                     if row["ran"] < row["generations"] else [""])
            for _, row in c["budget"].iterrows()]
    w(_report.md_table(["problem", "road", "generations", "evaluations", "best J reached", "note"], rows))
    w("\nThe first g generations of one seeded run are exactly a run stopped at g. The paper "
      "reports 5, 10 and 50 iterations without their costs; figure `es_convergence.png`.\n")

    w("### (e) Road-realisation noise and the stationary value\n")
    nz = c["noise"]
    seed_cols = [f"cost_seed{s}" for s in c["seeds"]]
    rows = [[row["design"], ", ".join(g(row[v]) for v in DESIGN_VARIABLES)]
            + [g(row[k], 4) for k in seed_cols] + [g(row["mean"], 4), g(row["std"], 2),
                                                   g(row["stationary"], 4)]
            for _, row in nz.iterrows()]
    w(_report.md_table(["design", "c1, k1, c2, k2"] + [f"J seed {s}" for s in c["seeds"]]
               + ["mean", "std", "stationary"], rows))
    ours, paper, stat = nz.iloc[0], nz.iloc[1], nz.iloc[3]
    wins = int(np.sum(ours[seed_cols].to_numpy() < paper[seed_cols].to_numpy()))
    stat_wins = int(np.sum(stat[seed_cols].to_numpy() < ours[seed_cols].to_numpy()))
    n_s = len(c["seeds"])
    gap = paper["mean"] - ours["mean"]
    text = (f"\nEach J is normalised by the passive car on its own seed ({g(H['random'])} s "
            f"each). Across {n_s} seeds J of our optimum varies by {g(ours['std'], 2)} (std) "
            f"around {g(ours['mean'], 4)}; the paper's optimum minus ours is {g(gap, 2)} in "
            f"the mean, and ours is the better of the two on {wins} of {n_s} seeds")
    if gap > 0 and ours["std"] > gap:
        text += (f": the seed-to-seed spread is {g(ours['std'] / gap, 2)} times the gap, but "
                 "on each seed both designs see the same road (common random numbers), so "
                 "the gap is measured with far less noise than J itself")
    text += (f". The exact stationary costs ({g(ours['stationary'], 4)} ours, "
             f"{g(paper['stationary'], 4)} paper's, {g(stat['stationary'], 4)} at the "
             "stationary optimum) are what an infinitely long road gives.")
    if stat[seed_cols[0]] > ours[seed_cols[0]] and stat["mean"] < ours["mean"]:
        text += (" Our ES optimum is partly fitted to its realisation: it beats the "
                 f"stationary optimum on the seed it was optimised on (seed {c['seeds'][0]}), "
                 f"but the stationary optimum beats it on {stat_wins} of {n_s} seeds (mean "
                 f"{g(stat['mean'], 4)} vs {g(ours['mean'], 4)}).")
    w(text + "\n")

    w("### (f) The PI loop is a skyhook damper: c_sky = Ki\n")
    ps = c["pi_stat"]
    tw = c["twin_opt"]["random"]
    k_s = tw.k1 * tw.k2 / (tw.k1 + tw.k2)
    zeta = lambda ki: ki / (2 * math.sqrt(k_s * tw.ms))  # noqa: E731
    w(f"With unity feedback of -xs'' and the integrator starting at 0 from rest, "
      f"z = -xs', so Fa = -Ki xs' - Kp xs'': a skyhook damper c_sky = Ki plus an added body "
      f"mass Kp. Checked on our designs: the frequency responses of the integral and the "
      f"skyhook realisations differ by at most {g(c['skyhook_fr_gap'], 2)} (relative, "
      f"`freq_response.csv`), the random-road body accelerations by "
      f"{g(c['skyhook_time_gap'], 2)} of their peak.\n")
    rows = []
    for label, kp, ki, rr, stat in (
            ("paper, random", 0.0, PAPER_KI["random"], pi_paper_row["random"], ps["paper"]),
            ("ours (ES), random", pi_row["random"]["kp"], pi_row["random"]["ki"], pi_row["random"],
             ps["ours"]),
            ("stationary optimum (ES)", ps["optimum"]["kp"], ps["optimum"]["ki"], None,
             ps["optimum"]),
            ("paper, step", 0.0, PAPER_KI["step"], pi_paper_row["step"], None),
            ("ours (ES), step", pi_row["step"]["kp"], pi_row["step"]["ki"], pi_row["step"], None)):
        rows.append([label, g(kp), g(ki), g(zeta(ki), 3), g(rr["cost"]) if rr else "",
                     g(stat["cost"]) if stat else ""])
    w(_report.md_table(["gains", "kp (kg)", "ki = c_sky (N s/m)",
                "skyhook damping ratio on the random-road strut", "J (time domain)",
                "J (stationary, random)"], rows))
    w(f"\nThe damping ratio is c_sky / (2 sqrt(k ms)) with the static stiffness "
      f"k = k1 k2 / (k1 + k2) = {g(k_s)} N/m of the random-road strut. The paper does not "
      "state the objective of its \"robust response tuning\" (MATLAB's PID tuner), so its "
      "gains cannot be re-derived; our ES minimises the paper's own cost J instead. "
      "A positive kp is acceleration feedback (a virtual body mass), which the paper's "
      "tuning left at 0. The cost has no actuator limit or energy term (Table 4), so the "
      "gains are limited only by the trade-off with DTL and SWS.\n")

    w("### (g) Suspension travel with the PI loop\n")
    rows = []
    for r in ROADS:
        tw_, ac_, pp_ = crit[r]["twin"]["sws_rms"], crit[r]["active"]["sws_rms"], \
            pi_paper_row[r]["sws_rms"]
        rows.append([r, g(tw_), g(ac_), f"{g(100 * (ac_ / tw_ - 1), 3)} %", g(pp_),
                     f"{g(100 * (pp_ / tw_ - 1), 3)} %"])
    w(_report.md_table(["road", "SWS twin (m)", "SWS PI, our gains (m)", "change",
                "SWS PI, paper gains (m)", "change"], rows))
    paper_lower = all(pi_paper_row[r]["sws_rms"] < crit[r]["twin"]["sws_rms"] for r in ROADS)
    ours_higher = all(crit[r]["active"]["sws_rms"] > crit[r]["twin"]["sws_rms"] for r in ROADS)
    text = "\nThe paper reports that the PI loop lowers the suspension working space."
    if paper_lower:
        text += " With its gains (kp = 0) we find the same on both roads."
    if ours_higher:
        text += (" Our gains raise it: they minimise J, where SWS weighs only 0.05, and "
                 "trade travel for body acceleration (the skyhook holds the body still and "
                 "lets the wheel move under it).")
    w(text + "\n")
    w("## Files\n")
    w(", ".join(f"`{n}.png`/`.csv`" for n in FIG_FILES) + "; tables "
      + ", ".join(f"`{n}.csv`" for n in TABLE_FILES)
      + " (Tables 6-8 also as `table6_random.md`, `table7_step.md`, `table8_pi.md`)"
      + "; this `REPORT.md`; wall times in `compare_paper_timing.json` (not in this report, "
        "so that it is reproducible bit for bit).")
    return "\n".join(L) + "\n"


main = _cli.entry(build_parser, _run)
"""``main(argv=None)``: run the command line ``argv``; return the exit code."""

if __name__ == "__main__":
    sys.exit(main())
