"""Where is the trade-off between comfort and road holding, and where do the paper's designs sit on it?

Traces the Pareto front of two or three criteria of a quarter car (passive,
twin accumulator, or the active twin with the PI skyhook loop) over its
design variables, within bounds and under constraints, with both
optimisers of the project:

* ``ipopt``: the epsilon-constraint front (``design.fronts.epsilon.ipopt_front``):
  minimise the first objective subject to the second <= eps for ``--points``
  limits between the two ends of the front, each solve warm-started from the
  previous one; with a third objective, on a grid of limits on it;
* ``es``: the multi-objective evolution strategy (``design.fronts.moes``,
  non-dominated sorting with crowding distance, population ``--population``
  for ``--max-generations``, seeded).

Each method's points are filtered to the non-dominated ones
(``design.fronts.dominance.nondominated``). The paper's designs (Table 3, the Table 6
and Table 7 optima for the twin; Table 8's gains on the Table 6 twin for the
active car) and the weighted-cost optimum under the same bounds and
constraints are evaluated on the same criteria, and their distance to the
front is measured (``design.fronts.dominance.front_gap``): ``gap`` is how much lower
the first objective is on the front at the design's value of the second
(interpolated along the IPOPT front, or the ES front without IPOPT; a
design beyond the front's end is compared with that end): 0 on the front,
0.05 when the front is 5 % better (the front is interpolated linearly
between its points, so on a convex front a design on it can show a small
negative gap of the order of the interpolation error, larger with fewer
``--points``);
``gap_<second>`` the same for the second objective at the design's first.

Outputs in ``--out`` (default ``results/``): ``pareto_<model>.csv`` (one row
per non-dominated point: ``method``, the design variables, every criterion,
``cost``, ``feasible``, and for IPOPT ``eps`` and ``multiplier``, the slope
of the front), ``pareto_<model>_designs.csv`` (the paper's designs and the
weighted-cost optimum with their ``gap``), ``pareto_<model>.png`` (the
front, the third objective or ``sws_rms`` as colour, the designs marked),
``pareto_<model>_inputs.json`` and ``pareto_<model>_timing.json``.

Runtimes on the 2-core machine: the default (twin, stationary, 30 IPOPT
points, population 40 for 100 generations) about 10 s; ``--evaluator
time`` (5 s road at 2 ms, 10 shooting intervals) about 3.5 s per IPOPT point
(one ``minimize`` per limit) and under a second for 20 ES generations.

Examples, from the project root::

    python studies/pareto.py
    python studies/pareto.py --model passive --constraint sws_rms<=0.015
    python studies/pareto.py --objectives acc_wk_rms dtl_rms sws_rms --points 25
    python studies/pareto.py --bounds c1=300:5000 --bounds c2=300:5000 --method ipopt
    python studies/pareto.py --evaluator time --quick

Bad arguments give a one-line error on stderr and exit code 2.
"""

import math
import sys
import time
from pathlib import Path

from design.study import cli
from design import files
from design.study import design_flags
from design.study import figures
from design.study import report
import numpy as np

from design.fronts.epsilon import with_goal
from design.fronts.pareto import check_front_size, front as trace_front
from design.fronts.points import check_objectives
from design.optimize.methods import minimize
from design.fronts.dominance import front_gap
from design.paper import OPTIMA, PI_BOUNDS, PI_GAINS, TABLE5_BOUNDS, WEIGHTS
from design.problem.problem import design_problem
from models import ActiveParameters, active_pi, passive, twin

RESULTS = Path(__file__).resolve().parents[1] / "results"
"""The default output folder, ``results/`` of the project."""

MODELS = ("passive", "twin", "active")
DEFAULT_VARS = {"passive": ("c1", "k1"), "twin": ("c1", "k1", "c2", "k2"),
                "active": ("kp", "ki")}
DEFAULT_BOUNDS = {**TABLE5_BOUNDS, **design_flags.WIDE_BOUNDS, **PI_BOUNDS}


def build_parser():
    """The command-line parser."""
    p = cli.Parser(prog="pareto.py", description=__doc__.splitlines()[0])
    p.add_argument("--model", choices=MODELS, default="twin",
                   help="passive car, twin accumulator, or the active twin with PI skyhook")
    cli.add_vehicle(p)
    p.add_argument("--vars", nargs="+", metavar="NAME",
                   help="design variables (default: passive c1 k1; twin c1 k1 c2 k2; "
                        "active kp ki on the Table 6 twin); default bounds c 300..5000 "
                        "N s/m, k 5000..80000 N/m (Table 5's box holds a one-point front), "
                        "the PI bounds for kp, ki")
    p.add_argument("--objectives", nargs="+", metavar="NAME", type=cli.criterion,
                   default=["acc_wk_rms", "dtl_rms"], help="two or three criteria to minimise")
    design_flags.add(p, objective=None,  # the objectives are --objectives
                     box="c 300..5000 N s/m, k 5000..80000 N/m, the PI bounds for kp, ki")
    p.add_argument("--evaluator", choices=("stationary", "time"), default="stationary",
                   help="exact stationary criteria, or simulations on a road realisation")
    p.add_argument("--method", choices=("ipopt", "es", "both"), default="both",
                   help="ipopt: the epsilon-constraint front; es: the multi-objective ES "
                        "front; both: each, compared")
    p.add_argument("--points", type=cli.int_at_least(2), default=None,
                   help="points of the IPOPT front (default 30, --quick 5)")
    p.add_argument("--population", type=cli.int_at_least(4), default=None,
                   help="population of the evolutionary front (default 40, --quick 12)")
    cli.flag(p, "--max-generations", "of the evolutionary front; default 100, --quick 8")
    cli.flag(p, "--seed", "of the evolutionary front")
    g = p.add_argument_group("random road (ISO 8608, paper eq. 10)")
    cli.add_random_road(g)
    cli.flag(g, "--horizon", "time evaluator; default 5, --quick 0.5")
    cli.flag(g, "--dt", "time evaluator", default=2e-3)
    cli.flag(g, "--substeps", "time evaluator")
    cli.flag(g, "--shooting", "time evaluator; default 10, --quick 5")
    g = p.add_argument_group("output")
    cli.add_output(g)
    cli.flag(g, "--quick", "a few points and generations")
    return p


def paper_twin():
    """The Table 6 (random road) twin optimum."""
    return twin().defaults.replace(**OPTIMA["random"])


def setup(args):
    """The problem of the model and the paper's designs ``{name: params}``."""
    if args.model == "passive":
        model, params = passive(), passive().defaults
        designs = {"table3": params}
    elif args.model == "twin":
        model, params = twin(), twin().defaults
        designs = {"table3": params, "table6": paper_twin(),
                   "table7": params.replace(**OPTIMA["step"])}
    else:
        model = active_pi("skyhook") if args.evaluator == "stationary" else active_pi()
        params = ActiveParameters.from_twin(paper_twin())
        designs = {"table8_random": params.replace(**PI_GAINS["random"])}
    if hasattr(args, "vehicle"):  # the vehicle's masses and tyre under the same struts
        params = cli.on_vehicle(params, args)
        designs = {k: cli.on_vehicle(d, args) for k, d in designs.items()}
    variables = tuple(args.vars or DEFAULT_VARS[args.model])
    unknown = [v for v in variables if v not in model.parameters]
    if unknown:
        raise cli.UsageError(f"--vars {' '.join(unknown)}: not parameters of the {args.model} "
                              f"model: choose from {', '.join(model.parameters)}")
    kw = {**design_flags.problem_kwargs(args, variables, params, DEFAULT_BOUNDS),
          "objective": args.objectives[0], "variables": variables, "params": params,
          "weights": WEIGHTS}
    if hasattr(args, "vehicle"):  # normalised by the vehicle's reference passive car
        kw["reference_params"] = cli.vehicle_of(args).passive()
    scenario = cli.random_scenario(args, horizon=args.horizon, dt=args.dt)
    problem = design_problem(model, scenario, args.evaluator == "stationary",
                             {"N": args.shooting, "M": args.substeps}, **kw)
    if args.evaluator == "time":
        cli.check_stable_step(problem.evaluator, problem.p0, "the starting design")
    return problem, designs


def label(name):
    """An axis label: the criterion and its unit."""
    from design.evaluate.design_criteria import UNITS
    unit = report.MEANING.get(name, (UNITS.get(name, ""),))[0]
    return f"{name} ({unit})" if unit and unit != "-" else name


def plot(path, front, designs, objectives, colour, title):
    """The fronts, first objective against second, coloured by `colour`; the designs marked."""
    from matplotlib.colors import Normalize
    fig, axes = figures.new_figure(width=6.4, row_height=3.6)
    ax = axes[0, 0]
    a, b = objectives[0], objectives[1]
    c = front[colour].to_numpy(float)
    norm = Normalize(np.nanmin(c), np.nanmax(c)) if len(c) else None
    sc = None
    for method, marker in (("ipopt", "o"), ("es", "^")):
        f = front[front["method"] == method]
        if len(f):
            sc = ax.scatter(f[b], f[a], c=f[colour], cmap="viridis", norm=norm, marker=marker,
                            s=28 if method == "ipopt" else 22, edgecolors="k",
                            linewidths=0.3, label=f"front ({method})")
    for name, r in designs.iterrows():
        marker = "*" if name == "weighted_cost" else "s"
        ax.scatter([r[b]], [r[a]], marker=marker, s=110 if marker == "*" else 50,
                   facecolors="none" if marker == "s" else "red", edgecolors="red")
        ax.annotate(name, (r[b], r[a]), textcoords="offset points", xytext=(5, 4), fontsize=8)
    if sc is not None:
        fig.colorbar(sc, ax=ax, label=label(colour))
    ax.set_xlabel(label(b))
    ax.set_ylabel(label(a))
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=8, loc="best")
    ax.grid(alpha=0.3)
    figures.save(fig, path, dpi=120)


def run(args, argv):
    t_all = time.perf_counter()
    # ---- setup ----
    # explicit flags win over the --quick defaults (cli.flag_or)
    pick = cli.flag_or(args, {"points": 30, "population": 40, "max_generations": 100,
                              "horizon": 5.0, "shooting": 10},
                       {"points": 3 if args.evaluator == "time" else 5, "population": 12,
                        "max_generations": 8, "horizon": 0.5, "shooting": 5})
    args.points, args.population, args.max_generations, args.horizon, args.shooting = map(
        pick, ("points", "population", "max_generations", "horizon", "shooting"))
    if args.evaluator == "time":
        cli.samples(args.horizon, args.dt)  # the library's limit, named as flags
    try:
        check_front_size(args.points, args.population)  # the library's limit
    except ValueError as exc:
        raise cli.UsageError(str(exc)) from None
    problem, paper_designs = setup(args)
    objectives = check_objectives(problem, args.objectives)
    if args.method != "es" and args.evaluator == "time" and len(objectives) == 3:
        raise cli.UsageError("three objectives in the time domain: use --method es")
    colour = objectives[2] if len(objectives) == 3 else (
        "sws_rms" if "sws_rms" not in objectives else "cost")
    out = cli.output_dir(args.out, RESULTS)
    stem = f"pareto_{args.model}"
    inputs = {"study": "pareto.py", "argv": list(argv), "model": args.model,
              "model_name": problem.model.name, "variables": list(problem.variables),
              "bounds": {v: list(b) for v, b in zip(problem.variables, problem.bounds)},
              "objectives": list(objectives), "colour": colour,
              "constraints": [c.label for c in problem.constraints],
              "evaluator": args.evaluator, "method": args.method, "points": args.points,
              "population": args.population, "max_generations": args.max_generations,
              "seed": args.seed, "road": {"class": args.road_class, "speed": args.speed,
                                          "f0": args.f0},
              "params": problem.params.as_dict(), "weights": problem.weights.__dict__
              if hasattr(problem.weights, "__dict__") else str(problem.weights),
              "versions": report.versions()}
    if hasattr(args, "vehicle"):
        inputs["vehicle"] = cli.vehicle_of(args).as_dict()
    if design_flags.start_used(args, problem) is not None:  # not the study's own start
        inputs["x0"] = design_flags.start_used(args, problem)
    if args.evaluator == "time":
        inputs.update(horizon=args.horizon, dt=args.dt, shooting=args.shooting, road_seed=1,
                      substeps=args.substeps)
    report.write_json(out / f"{stem}_inputs.json", inputs)

    # ---- fronts: each method's non-dominated feasible points ----
    import pandas as pd
    timing, frames, log = {}, [], cli.progress(args.quiet)
    for m in ("ipopt", "es"):
        if args.method in (m, "both"):
            log(f"pareto.py: {m} front of {' vs '.join(objectives)} ...")
            t0 = time.perf_counter()
            frames.append(trace_front(problem, objectives, m, points=args.points,
                                       mu=args.population, max_generations=args.max_generations,
                                       seed=args.seed))
            timing[f"{m}_seconds"] = time.perf_counter() - t0
            log(f"pareto.py: {m} front done ({timing[f'{m}_seconds']:.1f} s)")
    front = pd.concat(frames, ignore_index=True)
    if not front["feasible"].any():
        raise cli.StudyError(f"infeasible: no design meets {', '.join(c.label for c in problem.constraints)}; "
                              f"the smallest violation found is {front['max_violation'].min():.6g}")
    names = list(problem.criteria_names)
    keep = (["method", *problem.variables] + names + ["max_violation", "feasible"]
            + [c for c in ("eps", "multiplier") if c in front])
    files.write_csv(front[keep], out / f"{stem}.csv", index=False,
                    float_format=figures.CSV_FLOAT_FORMAT)

    # ---- the paper's designs and the weighted-cost optimum ----
    t0 = time.perf_counter()
    X = np.array([[getattr(d, v) for v in problem.variables] for d in paper_designs.values()])
    dframe = problem.evaluate(X)
    dframe.index = list(paper_designs)
    method = "ipopt" if args.method != "es" else "es"
    wc = with_goal(problem, "cost", problem.constraints)
    try:
        r = minimize(wc, method, **({"max_generations": args.max_generations} if method == "es" else {}))
    except ValueError:   # e.g. a constraint IPOPT cannot differentiate
        r = minimize(wc, "es", max_generations=args.max_generations)
    best = problem.evaluate(r.x[None, :])
    best.index = ["weighted_cost"]
    dframe = pd.concat([dframe, best])
    timing["designs_seconds"] = time.perf_counter() - t0
    ref = front[front["method"] == ("ipopt" if (front["method"] == "ipopt").any() else "es")]
    dframe["gap"] = [front_gap(ref, row, objectives[:2]) for _, row in dframe.iterrows()]
    dframe[f"gap_{objectives[1]}"] = [front_gap(ref, row, objectives[1::-1])
                                      for _, row in dframe.iterrows()]
    dframe.insert(0, "design", dframe.index)
    dcols = ["design", *problem.variables] + names + ["max_violation", "gap",
                                                     f"gap_{objectives[1]}"]
    files.write_csv(dframe[dcols], out / f"{stem}_designs.csv", index=False,
                    float_format=figures.CSV_FLOAT_FORMAT)
    title = (f"{problem.model.name}: {objectives[0]} vs {objectives[1]} ({args.evaluator}"
             + (f"; {', '.join(c.label for c in problem.constraints)}" if problem.constraints
                else "") + ")")
    plot(out / f"{stem}.png", front, dframe.set_index("design"), objectives, colour, title)
    timing["total_seconds"] = time.perf_counter() - t_all
    report.write_json(out / f"{stem}_timing.json", timing)

    # ---- report ----
    print(f"{problem.model.name}, {', '.join(problem.variables)}: front of "
          f"{' vs '.join(objectives)} ({args.evaluator})")
    for m, f in front.groupby("method", sort=False):
        print(f"  {m}: {len(f)} non-dominated points, {objectives[0]} "
              f"{f[objectives[0]].min():.6g} .. {f[objectives[0]].max():.6g}, "
              f"{objectives[1]} {f[objectives[1]].min():.6g} .. "
              f"{f[objectives[1]].max():.6g}")
    pct = lambda g: "nan" if not math.isfinite(g) else f"{100 * g:.2f} %"  # noqa: E731
    rows = [[n, report.fmt(r[objectives[0]]), report.fmt(r[objectives[1]]),
             report.fmt(r["cost"]), pct(r["gap"]), pct(r[f"gap_{objectives[1]}"])]
            for n, r in dframe.set_index("design").iterrows()]
    print(report.format_table(rows, ["design", objectives[0], objectives[1], "cost",
                                   f"{objectives[0]} gap", f"{objectives[1]} gap"]))
    print(f"wrote {out / stem}.csv, _designs.csv, .png, _inputs.json, _timing.json "
          f"({timing['total_seconds']:.1f} s)")
    return 0


main = cli.entry(build_parser, run)

if __name__ == "__main__":
    sys.exit(main())
