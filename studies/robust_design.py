"""How the ES optimum of the twin-accumulator design moves with speed, road class and seeds.

The evolution strategy (:func:`design.optimize.methods.minimize`) minimises the
normalised cost averaged over several realisations of the ISO 8608 random
road (:func:`design.sweep.robust.robust_problem`, a :class:`~design.problem.problem.MeanProblem`
with one problem per seed), for four series of roads
(:func:`design.problem.scenario.road_series`):

* ``seeds``: the base road (``--class``, ``--speed``) with 1, 2, 4, 8 seeds
  (``--seed-counts``): how many realisations are needed before the optimum
  stops moving (successive optima closer than ``--tol`` of every bound range);
* ``speed``: the base class at ``--speeds`` with the paper's road, f0 = 0;
* ``speed_cutoff``: the same speeds with the road's corner at a fixed spatial
  frequency, f0 = ``--cutoff`` x speed (the low-frequency cut-off of the
  filtered-white-noise road models, 0.011 cycles/m; ``--cutoff 0`` skips it);
* ``class``: ``--classes`` at the base speed.

Every point uses the seeds 1..``--road-seeds`` (common random numbers across
speeds and classes). Each optimum is then evaluated on held-out seeds
(``--validation-seeds``, seeds 1001, 1002, ... through :func:`design.sweep.sweep`)
and with the exact stationary criteria, and compared with the stationary
optimum of its road (IPOPT on the Lyapunov cost, cross-checked by the ES): the
seed-averaged optimum should approach it as seeds are added, up to the bias of
the finite horizon from rest. Distances are the largest difference of a design
variable, as a fraction of its bound range.

What to expect from the model: with a linear suspension and a cost normalised
by the passive car on the same road, scaling the road amplitude changes
nothing. Class and speed only scale the ISO 8608 profile (sigma^2 is
proportional to G_d(n0) v) as long as f0 is fixed in Hz, so those series can only
move through rounding; a speed-dependent corner (``speed_cutoff``) changes the
spectrum's shape and is the physical way speed enters.

Outputs in ``--out`` (default ``results``): ``robust_design.csv`` (one row
per optimum: series, method, road, seeds, design, normalised design, training
mean and spread, held-out and stationary costs, distances),
``robust_design.png`` and ``robust_design.json`` (inputs and findings).

``--vehicle NAME`` puts the masses and tyre of that car of
:mod:`models.vehicles` under every design and normalises by its reference
passive car (default Table 3, the paper's).

Examples, from the project root::

    python studies/robust_design.py
    python studies/robust_design.py --seed-counts 1 2 4 8 16 --horizon 40
    python studies/robust_design.py --quick --road-seeds 2

Bad arguments give a one-line error on stderr and exit code 2.
"""

import sys
import time
from pathlib import Path

from design.study import cli
from design import files
from design.study import report

import numpy as np
import pandas as pd

from design.optimize.movement import box_distance, settled_from
from design.problem.box import to_unit
from design.optimize.methods import ES_DEFAULTS, agreement, minimize
from design.paper import DESIGN_VARIABLES, RANDOM, TABLE5_BOUNDS, WEIGHTS
from design.problem.problem import StationaryProblem
from design.problem.scenario import Scenario, road_series
from design.sweep import robust_cost, robust_problem, sweep
from models import twin
from models.road import ISO8608_GD

RESULTS = Path(__file__).resolve().parents[1] / "results"
"""The default output folder, ``results/`` of the project."""

VARIABLES = list(DESIGN_VARIABLES)
BOUNDS = np.array([TABLE5_BOUNDS[v] for v in VARIABLES])
DEFAULTS = {"horizon": RANDOM.horizon, "dt": RANDOM.dt, "max_generations": ES_DEFAULTS["max_generations"],
            "mu": ES_DEFAULTS["mu"], "lam": ES_DEFAULTS["lam"], "seed_counts": [1, 2, 4, 8],
            "road_seeds": 4, "validation_seeds": 8, "speeds": [10.0, 20.0, 30.0],
            "classes": ["C", "D", "E"]}
"""The settings the command line leaves open."""
QUICK = {"horizon": 2.0, "dt": 2e-3, "max_generations": 6, "mu": 2, "lam": 12,
         "seed_counts": [1, 2], "road_seeds": 1, "validation_seeds": 2, "speeds": [10.0, 30.0],
         "classes": ["C", "E"]}
"""--quick: a short horizon, few generations and small series (for the tests)."""
VALIDATION_SEED0 = 1000


def build_parser():
    """The command-line parser."""
    p = cli.Parser(
        prog="robust_design.py",
        description="Move the ES optimum of the twin-accumulator design with speed, road "
                    "class and the number of road seeds; compare with the stationary optimum.")
    cli.add_vehicle(p.add_argument_group("vehicle"))
    g = p.add_argument_group("roads")
    cli.flag(g, "--class", "of the base road", default=RANDOM.road_class)
    cli.flag(g, "--speed", "of the base road", default=RANDOM.speed)
    g.add_argument("--speeds", type=cli.positive_float, nargs="+", default=None,
                   help="speeds of the speed series, m/s (default 10 20 30)")
    g.add_argument("--classes", type=str.upper, nargs="+", choices=tuple(ISO8608_GD),
                   default=None, metavar="{A..H}", help="classes of the class series "
                                                         "(default C D E)")
    g.add_argument("--cutoff", type=cli.nonnegative_float, default=0.011,
                   help="spatial corner of the speed_cutoff series, cycles/m "
                        "(f0 = cutoff x speed; 0 skips the series)")
    cli.flag(g, "--road-seeds", "per point of the speed and class series; default 4")
    cli.flag(g, "--start")
    g.add_argument("--seed-counts", type=cli.positive_int, nargs="+", default=None,
                   help="numbers of seeds of the seeds series (default 1 2 4 8)")
    g.add_argument("--validation-seeds", type=cli.nonnegative_int, default=None,
                   help="held-out seeds every optimum is evaluated on (default 8; 0: none)")
    g = p.add_argument_group("evaluation and optimiser")
    cli.flag(g, "--horizon", "default 20, --quick 2")
    cli.flag(g, "--dt", "default 1e-3, --quick 2e-3")
    cli.flag(g, "--max-generations", "default 50")
    cli.add_es(g, DEFAULTS["mu"], DEFAULTS["lam"], sigma0=None, quick=QUICK)
    cli.flag(g, "--x0", "of every ES and IPOPT run (default Table 3)")
    g.add_argument("--tol", type=cli.positive_float, default=0.02,
                   help="the optimum has stopped moving when successive optima differ by "
                        "less than this fraction of every bound range")
    cli.add_output(p.add_argument_group("output"))
    cli.flag(p, "--quick", "2 s horizon at 2 ms, 6 generations, short series")
    return p


def _road(sc):
    """The road of a scenario: ``(road_class, speed, f0)``."""
    return sc.road_class, sc.speed, sc.f0


def _row(series, method, road, n_seeds, r, **costs):
    """A row of the CSV: the road, the design of row ``r`` (also in the unit
    box), ``costs``, the optimiser's columns."""
    unit = to_unit([r[n] for n in VARIABLES], BOUNDS)
    return {"series": series, "method": method, **dict(zip(("road_class", "speed", "f0"), road)),
            "n_seeds": n_seeds, **{n: r[n] for n in VARIABLES},
            **{f"s_{n}": u for n, u in zip(VARIABLES, unit)},
            **costs, **{k: r[k] for k in ("nfev", "message", "active_bounds")}}


def _settings(args):
    """The settings: each flag, or its ``--quick`` or default value; checked
    before any work."""
    pick = cli.flag_or(args, DEFAULTS, QUICK)
    s = {k: pick(k) for k in ("horizon", "dt", "road_seeds", "validation_seeds")}
    s["es"] = {"max_generations": pick("max_generations"), "mu": pick("mu"), "lam": pick("lam"),
               "seed": args.seed}
    cli.check_es(s["es"]["mu"], s["es"]["lam"])
    s["seed_counts"] = sorted(set(pick("seed_counts")))
    s["speeds"], s["classes"] = (list(dict.fromkeys(pick(k))) for k in ("speeds", "classes"))
    cli.samples(s["horizon"], s["dt"])
    s["x0"] = cli.check_x0(getattr(args, "x0", []), TABLE5_BOUNDS, widen=False)
    s["out"] = cli.output_dir(args.out, RESULTS)
    s["validation"] = tuple(VALIDATION_SEED0 + 1 + i for i in range(s["validation_seeds"]))
    s["start"] = args.start or "stationary"
    # --vehicle: its masses and tyre under every design, its passive car the reference
    s["car"] = {} if not hasattr(args, "vehicle") else {
        "params": cli.on_vehicle(twin().defaults, args),
        "reference_params": cli.vehicle_of(args).passive()}
    if s["x0"]:  # the start of every run: the design values of the parameters
        s["car"]["params"] = s["car"].get("params", twin().defaults).replace(**s["x0"])
    return s


def _optimise(points, es, weights, log, car):
    """The ES optimum of the seed-mean problem (one TimeDomainProblem per seed)
    of every point; a point shared by two series runs once. The ES rows."""
    runs, rows = {}, []
    for series, sc in points:
        if sc not in runs:
            problem = robust_problem(sc.per_seed(), weights=weights, **car)
            row = report.result_row(problem, cli.check_optimum(
                minimize(problem, "es", **es), f"the ES on class {sc.road_class} at "
                f"{sc.speed:g} m/s", "the simulations diverge; check --dt"))
            spread = problem.evaluate(np.array([[row[n] for n in VARIABLES]])).iloc[0]
            runs[sc] = row, {s: float(spread[s]) for s in ("cost_std", "cost_min", "cost_max")}
            log(f"ES {series:>12}: class {sc.road_class}, {sc.speed:g} m/s, f0 {sc.f0:.3g} Hz, "
                f"{len(sc.seeds)} seed(s): cost {row['cost']:.5f} in {row['seconds']:.1f} s")
        row, spread = runs[sc]
        rows.append(_row(series, "es", _road(sc), len(sc.seeds), row, cost=row["cost"], **spread))
    return pd.DataFrame(rows)


def _stationary(roads, es, weights, car):
    """The stationary optimum of every road: IPOPT on the Lyapunov cost and the
    ES on the same cost; ``({road: problem, x, cost, agreement}, rows)``."""
    stat, rows = {}, []
    for road in roads:
        sp = StationaryProblem(twin(), Scenario("random", *road), variables=DESIGN_VARIABLES,
                               bounds=TABLE5_BOUNDS, weights=weights, **car)
        ip = report.result_row(sp, minimize(sp, "ipopt"), "ipopt_stationary")
        er = report.result_row(sp, minimize(sp, "es", **es))
        stat[road] = {"problem": sp, "x": np.array([ip[n] for n in VARIABLES]),
                      "cost": ip["cost"], "agreement": agreement(sp, ip, er)}
        rows += [_row("stationary", method, road, 0, r, cost=r["cost"], cost_stationary=r["cost"])
                 for method, r in (("ipopt_stationary", ip), ("es_stationary", er))]
    return stat, rows


def _held_out(frame, roads, s, weights):
    """``cost_valid`` and ``cost_valid_std``: every optimum of a road on the same
    unseen realisations, through the sweep API (one batched chunk per seed)."""
    keys, parts = ["road_class", "speed", "f0", *VARIABLES], []
    for road in roads if s["validation"] else ():
        designs = frame.loc[[_road(r) == road for r in frame.itertuples()], VARIABLES]
        designs = designs.drop_duplicates().reset_index(drop=True)
        sc = Scenario("random", *road, s["validation"], s["horizon"], s["dt"], start=s["start"])
        rc = robust_cost(sweep(designs, sc.per_seed(), weights=weights,
                               chunk_size=max(len(designs), 1), **s["car"]))
        parts.append(rc.assign(**dict(zip(keys, road))))
    cols = {"cost_mean": "cost_valid", "cost_std": "cost_valid_std"}
    valid = pd.concat(parts) if parts else pd.DataFrame(columns=keys + list(cols))
    valid = valid[keys + list(cols)].astype(dict.fromkeys(keys[1:] + list(cols), float))
    return frame.merge(valid.rename(columns=cols), on=keys, how="left")


def _evaluate(frame, stat, roads, s, weights):
    """The ES rows with their stationary cost and distance to the stationary
    optimum of their road, their held-out costs and how far each optimum moved
    from the previous point of its series."""
    X, keys = frame[VARIABLES].to_numpy(), [_road(r) for r in frame.itertuples()]
    frame["cost_stationary"] = [float(stat[k]["problem"](x[None, :])[0]) for k, x in zip(keys, X)]
    frame["stationary_optimum_cost"] = [stat[k]["cost"] for k in keys]
    stationary_x = np.array([stat[k]["x"] for k in keys])
    frame["distance_to_stationary"] = box_distance(X, stationary_x, BOUNDS)
    frame = _held_out(frame, roads, s, weights)
    previous = frame.groupby("series", sort=False)[VARIABLES].shift()
    frame["movement"] = box_distance(X, previous, BOUNDS)
    return frame


def _run(args, argv):
    # ---- setup ----
    s = _settings(args)
    out_dir, log, weights = s["out"], cli.progress(args.quiet), WEIGHTS
    csv, png, meta = (out_dir / f"robust_design.{ext}" for ext in ("csv", "png", "json"))
    base = cli.random_scenario(args, horizon=s["horizon"], dt=s["dt"])
    points = road_series(base, s["seed_counts"], s["speeds"], s["classes"], s["road_seeds"],
                         args.cutoff)
    roads = list(dict.fromkeys(_road(sc) for _, sc in points))

    # ---- optimise, cross-check ----
    t_start = time.perf_counter()
    frame = _optimise(points, s["es"], weights, log, s["car"])
    stat, stat_rows = _stationary(roads, s["es"], weights, s["car"])
    frame = _evaluate(frame, stat, roads, s, weights)
    seconds = time.perf_counter() - t_start

    # ---- report ----
    findings = _findings(frame, stat, args.tol)
    files.write_csv(pd.concat([frame, pd.DataFrame(stat_rows)], ignore_index=True), csv,
                    index=False)
    _plot(frame, stat, findings, png, _road(base), s["horizon"], s["dt"], args.cutoff)
    inputs = {"script": "studies/robust_design.py", "base_road": {"road_class": base.road_class,
              "speed": base.speed, "start": base.start}, "speeds": s["speeds"], "classes": s["classes"],
              "cutoff": args.cutoff, "seeds_per_point": s["road_seeds"],
              "seed_counts": s["seed_counts"], "validation_seeds": list(s["validation"]),
              "horizon": s["horizon"], "dt": s["dt"], "es": s["es"], "tol": args.tol,
              "bounds": TABLE5_BOUNDS, "weights": weights.__dict__, "quick": args.quick,
              "files": {"csv": csv.name, "png": png.name, "json": meta.name},
              **({"vehicle": cli.vehicle_of(args).as_dict()} if hasattr(args, "vehicle")
                 else {}), **({"x0": s["x0"]} if s["x0"] else {})}
    report.write_json(meta, {"inputs": inputs, "findings": findings})
    timing = report.write_timing(out_dir, "robust_design", seconds)
    es = s["es"]
    print(f"twin-accumulator robust design: base road class {base.road_class}, {base.speed:g} "
          f"m/s; {s['horizon']:g} s at dt {s['dt']:g} s; ES ({es['mu']}, {es['lam']}) x "
          f"{es['max_generations']} generations; {seconds:.0f} s\n")
    cols = ["series", "road_class", "speed", "f0", "n_seeds"] + VARIABLES + [
        "cost", "cost_std", "cost_valid", "cost_stationary", "distance_to_stationary"]
    body = [[r["series"], r["road_class"], report.fmt(r["speed"], 3), report.fmt(r["f0"], 3),
             str(r["n_seeds"])] + [report.fmt(r[v], 5) for v in VARIABLES]
            + [report.fmt(r[c], 4) for c in cols[-5:]] for _, r in frame.iterrows()]
    print(report.format_table(body, cols, "ll" + "r" * (len(cols) - 2)) + "\n")
    print("\n".join(findings["summary"]))
    print(f"\nwrote {csv}, {png}, {meta} and {timing}")
    return 0


def _findings(frame, stat, tol):
    """Movement of the optimum per series, seeds needed, distance to stationary."""
    out = {"series": {}, "summary": []}
    say = out["summary"].append
    for series, grp in frame.groupby("series", sort=False):
        X, cost = grp[VARIABLES].to_numpy(), [float(grp.cost.min()), float(grp.cost.max())]
        spread = box_distance(X[:, None], X[None], BOUNDS).max()
        out["series"][series] = {"max_distance_between_optima": spread, "cost_range": cost}
        say(f"{series}: the optima differ by at most {spread:.3g} of a bound range; cost "
            f"{cost[0]:.5f} .. {cost[1]:.5f}")
    seeds = frame[frame.series == "seeds"].sort_values("n_seeds")
    counts, moves = [int(k) for k in seeds["n_seeds"]], seeds["movement"].to_numpy()[1:]
    needed = settled_from(counts, moves, tol)  # every later move is <= tol
    dist = dict(zip(counts, seeds["distance_to_stationary"]))
    out["seeds"] = {"counts": counts, "movement": [float(m) for m in moves], "tol": tol,
                    "seeds_needed": needed, "distance_to_stationary": dist}
    if len(seeds) < 2:
        say("seeds: one count only, no convergence to judge")
    elif needed is None:
        say(f"seeds: the optimum still moves by {moves[-1]:.3g} of a bound range from "
            f"{counts[-2]} to {counts[-1]} seeds: more are needed (tol {tol:g})")
    else:
        say(f"seeds: from {needed} seed(s) on, successive optima differ by <= {tol:g} of every "
            "bound range (moves: " + ", ".join(f"{m:.3g}" for m in moves) + ")")
    say("distance of the seed-mean optimum to the stationary optimum: "
        + ", ".join(f"{k} seed(s) {d:.3g}" for k, d in dist.items()))
    active = frame["active_bounds"].fillna("")
    common = active.mode().iloc[0] if len(active) else ""
    n_common = int((active == common).sum())
    out["active_bounds"] = {"most_common": common, "count": n_common, "of": int(len(active))}
    say(f"active bounds at the ES optima: {common} in {n_common} of {len(active)} "
        "optimisations (there the optimum sits on the Table 5 box and can move only along "
        "the free variables)" if common else
        f"no bound is active at {n_common} of {len(active)} ES optima")
    out["stationary"] = {f"{c} {v:g} m/s f0 {f0:.3g} Hz": {
        **{n: float(x) for n, x in zip(VARIABLES, s["x"])}, "cost": s["cost"],
        "es_agreement": s["agreement"]["verdict"]} for (c, v, f0), s in stat.items()}
    return out


def _plot(frame, stat, findings, path, road, horizon, dt, cutoff):
    """Four panels: optimum and cost vs seeds (on the base ``road``), optimum vs
    speed, optimum vs class."""
    import textwrap

    from design.study import figures
    colors = dict(zip(VARIABLES, ("#2a8a3a", "#8a3fb0", "#c9a100", "#17a2b8")))
    fig, axes = figures.new_figure(2, 2, width=11, row_height=3.7, title="\n".join(
        textwrap.wrap("twin-accumulator robust design: " + findings["summary"][-1], 110)))
    seeds = frame[frame.series == "seeds"].sort_values("n_seeds")
    (base_c, base_v, _), base = road, stat[road]

    on_bound, notes = {}, {}  # ax: {variable: "lower"/"upper" (all within 1 %) or None}

    def optimum(ax, x, grp, xlabel, title, ls="-", legend=True, marks=None):
        """The optimum of every variable, as a fraction of its range, against ``x``;
        a note names the variables that stay on a bound (their lines overlap there)."""
        seen = on_bound.setdefault(ax, {})
        for k, n in enumerate(VARIABLES):
            s = grp[f"s_{n}"].to_numpy()
            # the later lines would hide the earlier ones: thinner and smaller on top
            ax.plot(x, s, "o" + ls, color=colors[n], label=n if legend else None,
                    ms=9 - 1.6 * k, lw=2.6 - 0.5 * k)
            if marks is not None:
                ax.axhline(marks[n], color=colors[n], ls=":", lw=1)
            side = ("lower" if np.all(s <= 0.01) else "upper" if np.all(s >= 0.99) else None)
            seen[n] = side if seen.get(n, side) == side else None
        ax.set_ylim(-0.05, 1.05)
        lines = [f"{', '.join(names)} within 1 % of the {side} bound (Table 5) at every point"
                 + (": their lines overlap" if len(names) > 1 else "")
                 for side in ("lower", "upper")
                 for names in [[n for n in VARIABLES if seen[n] == side]] if names]
        if ax in notes:  # a second series on the same panel: one note for both
            notes.pop(ax).remove()
        if lines:
            notes[ax] = ax.text(0.5, 0.5, "\n".join(w for t in lines for w in textwrap.wrap(t, 44)),
                                transform=ax.transAxes, ha="center", va="center",
                                fontsize="small", color="0.3")
        figures.finish(ax, xlabel, "optimum, fraction of bound range (-)", title,
                        legend=False)
        if legend:
            ax.legend(fontsize="small", ncol=2)

    def log2_ticks(ax):
        ax.set_xscale("log", base=2)
        ax.set_xticks(seeds.n_seeds.to_numpy(), [str(k) for k in seeds.n_seeds])

    optimum(axes[0, 0], seeds.n_seeds, seeds, "road seeds averaged",
            f"ES optimum vs seeds (dotted: stationary optimum)\nclass {base_c}, "
            f"{base_v:g} m/s, {horizon:g} s at {dt:g} s",
            marks=dict(zip(VARIABLES, to_unit(base["x"], BOUNDS))))
    log2_ticks(axes[0, 0])

    ax = axes[0, 1]
    ax.errorbar(seeds.n_seeds, seeds.cost, yerr=seeds.cost_std, fmt="o-", capsize=3,
                color="k", label="training seeds: mean +- std")
    if seeds.cost_valid.notna().any():
        ax.errorbar(seeds.n_seeds * 1.06, seeds.cost_valid, yerr=seeds.cost_valid_std,
                    fmt="s--", capsize=3, color="#8c6d3f", label="held-out seeds: mean +- std")
    ax.plot(seeds.n_seeds, seeds.cost_stationary, "^-", color="0.55",
            label="stationary cost of the optimum")
    ax.axhline(base["cost"], color="k", ls=":", lw=1, label="stationary optimum")
    log2_ticks(ax)
    figures.finish(ax, "road seeds averaged", "cost J (-)", "cost of the seed-mean optimum")

    extra = f"; dashed: f0 = {cutoff:g} cycles/m x v" if cutoff > 0 else ""
    for series, ls in (("speed", "-"), ("speed_cutoff", "--")):
        grp = frame[frame.series == series]
        optimum(axes[1, 0], grp.speed, grp, "speed (m/s)",
                f"ES optimum vs speed, class {base_c} (solid: f0 = 0{extra})", ls=ls,
                legend=series == "speed")
    grp = frame[frame.series == "class"]
    optimum(axes[1, 1], np.arange(len(grp)), grp, "ISO 8608 road class",
            f"ES optimum vs road class, {base_v:g} m/s")
    axes[1, 1].set_xticks(np.arange(len(grp)), list(grp.road_class))
    figures.save(fig, path)


main = cli.entry(build_parser, _run)
"""``main(argv=None)``: run the command line ``argv``; return the exit code."""

if __name__ == "__main__":
    sys.exit(main())
