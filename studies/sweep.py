"""Batch parameter sweeps of the twin-accumulator design, with a cost heat map.

Any subset of the design variables (``--vars``, Table 5 bounds; the others stay
at their Table 3 values) is swept on a full-factorial grid (``--grid SIZE``
points per variable) or a Latin hypercube (``--lhs N``, ``--lhs-seed``), over one or
several realisations of the ISO 8608 random road (``--road-seeds``) or a step
(``--road step``), simulated (``--horizon``, ``--dt``) or with the exact
stationary criteria (``--stationary``). The evaluations run in batched chunks
through :func:`design.sweep.sweep`, locally or on Dask (``--workers N`` starts a
local cluster, ``--scheduler ADDRESS`` uses a running one; both need the
``dask`` extra, ``pip install .[dask]``).

Outputs in the folder ``--out`` (default ``results/``):

* ``sweep.csv``: one row per (design, road seed) with the design, the scenario, the
  normalised cost and every criterion (SI units), and the ``sweep_spec`` hash;
  rerunning the same command resumes an interrupted sweep from it;
* ``sweep.png``: the cost (mean over the road seeds) over two variables
  (``--heat X Y``; the other swept variables at the best grid point) with the
  best design and the ES and IPOPT optima marked. The optima come from
  ``--optima`` (default ``results/optimize_<road>.csv``, rows ``method`` =
  ``es`` and ``ipopt``) when that file exists; otherwise they are computed
  here on the sweep's own problem (design.optimize.minimize: the ES on the seed-mean problem and
  IPOPT on the multi-road shooting NLP, or on the stationary cost), and
  the JSON says which;
* ``sweep.json``: the inputs, the best design and where the optima came from;
* ``sweep_timing.json``: the wall time and the designs per second (the only
  file a rerun does not reproduce byte for byte).

Examples, from the project root::

    python studies/sweep.py --grid 5
    python studies/sweep.py --vars c2 k2 --grid 21 --heat c2 k2
    python studies/sweep.py --lhs 2000 --road-seeds 1 2 3 4 --workers 2
    python studies/sweep.py --stationary --vars c1 k2 --grid 41 --optima none

Bad arguments give a one-line error on stderr and exit code 2.
"""

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # studies/ is not a package
import _cli  # noqa: E402
import _report  # noqa: E402

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from design.cost import Weights  # noqa: E402
from design.optimize import minimize  # noqa: E402
from design.paper import DESIGN_VARIABLES, TABLE5_BOUNDS, twin_problem  # noqa: E402
from design.scenario import Scenario  # noqa: E402
from design.sweep import (ProgressPrinter, dask_client, grid, latin_hypercube,  # noqa: E402
                          robust_cost, robust_problem, sweep)
from models import twin  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
UNITS = _report.UNITS
QUICK = {"horizon": 2.0, "dt": 2e-3, "grid": 3, "generations": 4, "lam": 12, "mu": 2}
"""--quick: a short horizon, a coarse grid and a few ES generations (for the tests)."""
DEFAULT_GRID = 5


def build_parser():
    """The command-line parser."""
    p = _cli.Parser(
        prog="sweep.py",
        description="Sweep twin-accumulator design variables over a grid or a Latin "
                    "hypercube; write every criterion as CSV and a cost heat map.")
    g = p.add_argument_group("designs")
    g.add_argument("--vars", nargs="+", choices=DESIGN_VARIABLES, default=list(DESIGN_VARIABLES),
                   metavar="NAME", help="design variables to sweep (Table 5 bounds), "
                                        f"from {', '.join(DESIGN_VARIABLES)}; default all four")
    m = g.add_mutually_exclusive_group()
    m.add_argument("--grid", type=_cli.positive_int, default=None, metavar="SIZE",
                   help=f"full-factorial grid, SIZE points per variable (default {DEFAULT_GRID})")
    m.add_argument("--lhs", type=_cli.positive_int, default=None, metavar="N",
                   help="Latin hypercube of N designs instead of a grid")
    g.add_argument("--lhs-seed", type=_cli.nonnegative_int, default=1,
                   help="seed of the Latin hypercube")
    g = p.add_argument_group("road")
    g.add_argument("--road", choices=("random", "step"), default="random", help="road input")
    _cli.add_random_road(g)
    g.add_argument("--road-seeds", type=_cli.nonnegative_int, nargs="+", default=[1],
                   metavar="SEED", help="random-road realisations; the heat map shows the "
                                        "mean cost over them")
    _cli.add_step_road(g)
    g = p.add_argument_group("evaluation")
    g.add_argument("--horizon", type=_cli.positive_float, default=None,
                   help="simulated time, s (default 20 random, 10 step; 2 with --quick)")
    g.add_argument("--dt", type=_cli.positive_float, default=None,
                   help="road sample time, s (default 1e-3; 2e-3 with --quick)")
    g.add_argument("--stationary", action="store_true",
                   help="exact stationary criteria (random road) instead of simulations")
    g.add_argument("--chunk-size", type=_cli.positive_int, default=50,
                   help="designs per batched evaluation (and per Dask task)")
    d = g.add_mutually_exclusive_group()
    d.add_argument("--workers", type=_cli.positive_int, default=None,
                   help="run on a local Dask cluster of this many worker processes")
    d.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on the Dask scheduler at ADDRESS (e.g. tcp://host:8786)")
    g = p.add_argument_group("output")
    _cli.add_output(g)
    g.add_argument("--overwrite", action="store_true",
                   help="start afresh instead of resuming the sweep.csv in --out")
    g.add_argument("--heat", nargs=2, default=None, metavar=("X", "Y"),
                   help="the two variables of the heat map (default: the first two of --vars)")
    g.add_argument("--optima", default=None, metavar="FILE.csv",
                   help="optima to mark (rows method = es, ipopt); default "
                        "results/optimize_<road>.csv; 'none' computes them here")
    g.add_argument("--generations", type=_cli.positive_int, default=30,
                   help="ES generations when the optima are computed here")
    p.add_argument("--quick", action="store_true",
                   help="smoke-test settings: 2 s horizon at 2 ms, grid 3, 4 ES generations")
    return p


def _run(args, argv):
    # ---- setup ----
    # Combinations argparse cannot check, then the settings of --quick (only
    # where the command line leaves them open).
    variables = list(dict.fromkeys(args.vars))
    _cli.check_stationary(args)
    heat = args.heat or variables[:2]
    if args.heat is not None:
        bad = [v for v in heat if v not in variables]
        if bad or heat[0] == heat[1]:
            raise _cli.UsageError(f"--heat {' '.join(heat)}: give two different variables "
                                  f"of --vars ({' '.join(variables)})")
    horizon = args.horizon if args.horizon is not None else (
        QUICK["horizon"] if args.quick else (20.0 if args.road == "random" else 10.0))
    dt = args.dt if args.dt is not None else (QUICK["dt"] if args.quick else 1e-3)
    size = args.grid or (QUICK["grid"] if args.quick else DEFAULT_GRID)
    _cli.check_count(args.lhs if args.lhs is not None else size ** len(variables),
                     _cli.MAX_POINTS, f"designs of the {'--lhs' if args.lhs else '--grid'}",
                     "sweep fewer designs (or fewer --vars) per run")
    if not args.stationary:
        _cli.samples(horizon, dt)
    if args.road == "step":
        _cli.check_step(args.height, args.step_time, horizon, dt)
    if args.scheduler is not None:
        _check_scheduler(args.scheduler)
    optima_table = _read_optima(args.optima, args.road, variables)
    folder = _cli.output_dir(args.out)
    out, png, meta = folder / "sweep.csv", folder / "sweep.png", folder / "sweep.json"
    if args.overwrite and out.exists():
        out.unlink()

    # The designs: a grid or a Latin hypercube in the Table 5 box.
    bounds = {v: TABLE5_BOUNDS[v] for v in variables}
    if args.lhs is not None:
        designs, plan = latin_hypercube(bounds, args.lhs, args.lhs_seed), \
            {"kind": "lhs", "n": args.lhs, "seed": args.lhs_seed}
    else:
        designs, plan = grid(bounds, size), {"kind": "grid", "size": size}

    # The scenarios: one per road seed (a step, or the stationary road, is one).
    notes = []
    if args.road == "step":
        scenarios = [Scenario("step", horizon=horizon, dt=dt, height=args.height,
                              step_time=args.step_time)]
        if args.road_seeds != [1]:
            notes.append("--road-seeds ignored: the step road has no realisations")
    else:
        seeds = list(dict.fromkeys(args.road_seeds))
        if args.stationary and len(seeds) > 1:
            notes.append("--road-seeds: the stationary criteria do not depend on the "
                         "seed; one scenario evaluated")
            seeds = seeds[:1]
        scenarios = [Scenario("random", args.road_class, args.speed, args.f0, (s,),
                              horizon, dt) for s in seeds]
    weights = Weights()

    # ---- sweep ----
    # Chunks of designs through the batched evaluator; finished chunks go to
    # the CSV as they come, so a rerun resumes.
    last = {}

    def progress(info):
        last["info"] = info
        if printer is not None:
            printer(info)

    printer = None if args.quiet else ProgressPrinter()
    t0 = time.perf_counter()
    kw = dict(chunk_size=args.chunk_size, progress=progress, out=out,
              stationary=args.stationary)
    try:
        if args.workers is not None or args.scheduler is not None:
            with dask_client(args.workers, args.scheduler) as client:
                frame = sweep(designs, scenarios, weights=weights, client=client, **kw)
            runner = (f"Dask LocalCluster, {args.workers} workers" if args.workers
                      else f"Dask scheduler {args.scheduler}")
        else:
            frame = sweep(designs, scenarios, weights=weights, **kw)
            runner = "local, batched threads"
    except ImportError as exc:
        raise _cli.UsageError(str(exc)) from None
    seconds = time.perf_counter() - t0
    info = last.get("info")
    computed = len(frame) - (info.resumed if info else len(frame))
    rate = computed / seconds if computed else float("nan")
    failed = int((~np.isfinite(frame["cost"].to_numpy(float))).sum())
    if failed == len(frame):
        raise _cli.StudyError(f"none of the {len(frame)} evaluations has a finite cost: the "
                              "simulations diverge or the passive reference is zero; check "
                              "the road (--height, --step-time) and --dt")
    if failed:
        notes.append(f"{failed} of {len(frame)} evaluations failed (non-finite cost); the "
                     "heat map leaves them blank")

    # ---- optima ----
    # The mean cost per design over the road seeds, its best design, and the
    # ES / IPOPT optima to mark: from the optimisation study's CSV when it
    # exists, computed here otherwise.
    mean = robust_cost(frame, variables)
    best = mean.loc[mean["cost_mean"].idxmin()]
    optima, source = _optima(args, optima_table, variables, scenarios, weights)
    if any(s.startswith("read") for s in source.values()):
        notes.append("optima read from a file belong to the problem that file was computed "
                     "for (its horizon, seeds and variables), which may differ from this sweep's")

    # ---- report ----
    title = _describe(args, scenarios, horizon, dt)
    _plot(mean, variables, heat, best, optima, plan, png, title, len(scenarios))
    inputs = {"script": "studies/sweep.py", "variables": variables, "bounds": bounds,
              "fixed": {k: float(v) for k, v in zip(twin().parameters, twin().p())
                        if k not in variables},
              "plan": plan,
              "scenarios": [s.columns() for s in scenarios], "stationary": args.stationary,
              "weights": weights.__dict__, "chunk_size": args.chunk_size, "runner": runner,
              "quick": args.quick, "heat": heat, "spec": None,
              "files": {"csv": out.name, "png": png.name, "json": meta.name}}
    spec = pd.read_csv(out, usecols=["sweep_spec"], nrows=1)["sweep_spec"].iloc[0]
    inputs["spec"] = str(spec)
    summary = {"evaluations": len(frame), "failed": failed,
               "best": {**{v: float(best[v]) for v in variables},
                        "cost_mean": float(best["cost_mean"]),
                        "cost_std": float(best["cost_std"])},
               "optima_source": source, "optima": optima, "notes": notes}
    _report.write_json(meta, {"inputs": inputs, "summary": summary})
    timing = _report.write_timing(folder, "sweep", seconds, computed=computed,
                                  designs_per_second=rate)

    print(title)
    print(f"designs: {len(designs)} ({plan['kind']}), scenarios: {len(scenarios)}, "
          f"evaluations: {len(frame)} ({computed} computed in {seconds:.1f} s, "
          f"{rate:.1f} designs/s, {runner})")
    top = mean.nsmallest(5, "cost_mean")
    rows = [[_report.fmt(r[v], 5) for v in variables] + [_report.fmt(r["cost_mean"]),
            _report.fmt(r["cost_std"], 3)] for _, r in top.iterrows()]
    print()
    print(_report.format_table(rows, variables + ["cost mean", "cost std"],
                            "r" * (len(variables) + 2)))
    print()
    for name, opt in optima.items():
        print(f"{name} optimum ({source[name]}): " + ", ".join(
            f"{v} = {opt[v]:.5g}" for v in variables if v in opt) + f", cost {opt['cost']:.6g}")
    for n in notes:
        print(f"note: {n}")
    print(f"\nwrote {out}, {png}, {meta} and {timing}")
    return 0


def _describe(args, scenarios, horizon, dt):
    """One line: road and evaluation."""
    if args.road == "step":
        road = f"step of {args.height:g} m at {args.step_time:g} s"
    else:
        road = (f"ISO 8608 class {args.road_class} random road, {args.speed:g} m/s, "
                f"f0 = {args.f0:g} Hz, seeds {', '.join(str(s.seeds[0]) for s in scenarios)}")
    how = ("exact stationary criteria" if args.stationary
           else f"simulation {horizon:g} s at dt {dt:g} s")
    return f"twin-accumulator sweep: {road}; {how}"


def _check_scheduler(address, timeout=3.0):
    """Refuse a Dask scheduler address that is malformed or does not answer."""
    import socket
    from urllib.parse import urlsplit
    parts = urlsplit(address if "://" in address else f"tcp://{address}")
    try:
        port = parts.port
    except ValueError:
        port = -1
    if parts.scheme not in ("tcp", "tls") or not parts.hostname or port is None \
            or not 1 <= port <= 65535:
        raise _cli.UsageError(f"--scheduler {address}: expected tcp://HOST:PORT with a port "
                              "in 1..65535")
    try:
        socket.create_connection((parts.hostname, port), timeout=timeout).close()
    except OSError as exc:
        raise _cli.UsageError(f"--scheduler {address}: no scheduler answers there "
                              f"({exc.strerror or exc}); start one (dask scheduler) or use "
                              "--workers N") from None


def _read_optima(path, road, variables):
    """The optima table named by ``--optima`` (None: computed here).

    An explicit file must be a CSV with the columns ``method``, ``cost`` and
    the swept variables, and rows ``es`` and ``ipopt``; anything else is
    refused. Without ``--optima`` the optimisation study's CSV is used when it
    exists and has them.
    """
    explicit = path is not None
    if path is None:
        path = str(_cli.RESULTS / f"optimize_{road}.csv")
    if path.lower() == "none":
        return None
    need = ["method", "cost", *variables]
    try:
        table = _report.read_csv(path)
    except (OSError, UnicodeDecodeError, pd.errors.ParserError,
            pd.errors.EmptyDataError) as exc:
        if not explicit:
            return None
        raise _cli.UsageError(f"--optima {path}: not a readable CSV file "
                              f"({_cli.one_line(exc)}); give the CSV of optimize_random.py "
                              "or optimize_step.py, or 'none'") from None
    missing = [c for c in need if c not in table]
    methods = set(table["method"]) if "method" in table else set()
    if missing or not {"es", "ipopt"} <= methods:
        if not explicit:
            return None
        what = (f"no column(s) {', '.join(missing)}" if missing
                else "no rows method = es and ipopt")
        raise _cli.UsageError(f"--optima {path}: {what}; give the CSV of optimize_random.py "
                              "or optimize_step.py, or 'none'")
    return table.assign(_path=path)


def _optima(args, table, variables, scenarios, weights):
    """``({"ES": row, "IPOPT": row}, {"ES": source, ...})``: read or computed."""
    rows, source = {}, {}
    if table is not None:
        path = table["_path"].iloc[0]
        for name, method in (("ES", "es"), ("IPOPT", "ipopt")):
            hit = table[table["method"] == method]
            if len(hit) and all(v in hit for v in variables):
                rows[name] = {k: float(hit.iloc[0][k]) for k in
                              list(DESIGN_VARIABLES) + ["cost"] if k in hit}
                shown = Path(path).resolve().relative_to(ROOT) if Path(path).resolve().is_relative_to(ROOT) \
                    else Path(path).name
                source[name] = f"read from {shown} (method {method})"
    if len(rows) == 2:
        return rows, source

    # Computed on this sweep's problem: the seed-mean cost over the swept
    # variables (the others at their Table 3 values).
    bounds = {v: TABLE5_BOUNDS[v] for v in variables}
    settings = ({"generations": QUICK["generations"], "lam": QUICK["lam"], "mu": QUICK["mu"]}
                if args.quick else {"generations": args.generations})
    problem = robust_problem(scenarios, variables=variables, bounds=bounds,
                             weights=weights, stationary=args.stationary)
    if "ES" not in rows:
        res = minimize(problem, "es", **settings)
        rows["ES"] = {**res.design, "cost": res.criteria["cost"]}
        source["ES"] = (f"computed: design.optimize.minimize(method='es', {settings}) on the "
                        f"mean over {len(problem.problems)} scenario(s)")
    if "IPOPT" not in rows:
        if args.stationary:
            nlp = problem.problems[0]
        else:
            sc = scenarios[0].replace(seeds=tuple(s.seeds[0] for s in scenarios))
            nlp = twin_problem(sc, variables=variables, bounds=bounds, weights=weights)
        res = minimize(nlp, "ipopt")
        rows["IPOPT"] = {**res.design, "cost": res.criteria["cost"]}
        source["IPOPT"] = (f"computed: design.optimize.minimize(method='ipopt') "
                           f"({'ipopt_stationary' if args.stationary else 'ipopt'}, "
                           f"{res.solver.message})")
    return rows, source


def _plot(mean, variables, heat, best, optima, plan, path, title, n_scenarios):
    """The heat map (or, for one variable, the cost curve) as a PNG."""
    import _figures

    label = lambda v: f"{v} ({UNITS.get(v, '')})"  # noqa: E731
    what = ("cost J (passive car = 1)" if n_scenarios == 1
            else f"cost J (passive car = 1), mean over {n_scenarios} road seeds")
    marks = {"ES": ("o", "#8a3fb0"), "IPOPT": ("^", "#c9a100")}  # apart from the systems
    fig, axes = _figures.new_figure(1, 1, width=7.5, row_height=5.0)
    ax = axes[0, 0]
    if len(variables) == 1:
        v = variables[0]
        m = mean.sort_values(v)
        ax.plot(m[v], m["cost_mean"], "k.-", lw=1)
        for name, opt in optima.items():
            ax.axvline(opt[v], color=marks[name][1], ls="--", label=f"{name} optimum")
        ax.plot(best[v], best["cost_mean"], "*", color="k", ms=14, label="best design")
        ax.set_xlabel(label(v))
        ax.set_ylabel(what)
        sub = ""
    else:
        x, y = heat
        others = [v for v in variables if v not in heat]
        if plan["kind"] == "grid":
            sl = mean
            for v in others:
                sl = sl[sl[v] == best[v]]
            Z = sl.pivot_table(index=y, columns=x, values="cost_mean")
            mesh = ax.pcolormesh(Z.columns.to_numpy(), Z.index.to_numpy(), Z.to_numpy(),
                                 shading="nearest", cmap="viridis")
            if min(Z.shape) >= 3 and np.isfinite(Z.to_numpy()).all():
                lines = ax.contour(Z.columns.to_numpy(), Z.index.to_numpy(), Z.to_numpy(),
                                   levels=8, colors="w", linewidths=0.6, alpha=0.8)
                ax.clabel(lines, fmt="%.4g", fontsize="x-small", colors="w")
            sub = ("others at the best grid point: " + ", ".join(
                f"{v} = {best[v]:.5g}" for v in others)) if others else ""
        else:
            mesh = ax.scatter(mean[x], mean[y], c=mean["cost_mean"], s=18, cmap="viridis")
            sub = (f"projection of {len(mean)} Latin hypercube designs" +
                   (f" (over {', '.join(others)})" if others else ""))
        fig.colorbar(mesh, ax=ax, label=what)
        ax.plot(best[x], best[y], "*", color="w", mec="k", ms=16, label="best design")
        for name, opt in optima.items():
            mk, col = marks[name]
            ax.plot(opt[x], opt[y], mk, color=col, mec="k", ms=10, label=f"{name} optimum")
        ax.set_xlabel(label(x))
        ax.set_ylabel(label(y))
    ax.legend(loc="best", fontsize="small", framealpha=0.85)
    ax.set_title(title + ("\n" + sub if sub else ""), fontsize="small")
    _figures.save(fig, path)


main = _cli.entry(build_parser, _run)
"""``main(argv=None)``: run the command line ``argv``; return the exit code."""

if __name__ == "__main__":
    sys.exit(main())
