"""Batch parameter sweeps of the twin-accumulator design, with a cost heat map.

Any subset of the design variables (``--vars``, Table 5 bounds; the others stay
at their Table 3 values) is swept on a full-factorial grid (``--grid SIZE``
points per variable) or a Latin hypercube (``--lhs N``, ``--lhs-seed``), over one or
several realisations of the ISO 8608 random road (``--road-seeds K``: seeds
1..K, or ``--seeds S ...``) or a step
(``--road step``), simulated (``--horizon``, ``--dt``) or with the exact
stationary criteria (``--stationary``). The evaluations run in batched chunks
through :func:`design.sweep.sweep`, locally or on Dask (``--workers N`` starts a
local cluster, ``--scheduler ADDRESS`` uses a running one; both need the
``dask`` extra, ``pip install ".[dask]"``).

Outputs in the folder ``--out`` (default ``results/``):

* ``sweep.csv``: one row per (design, road seed) with the design, the scenario, the
  normalised cost and every criterion (SI units), and the ``sweep_spec`` hash;
  rerunning the same command resumes an interrupted sweep from it;
* ``sweep.png``: the cost (mean over the road seeds) over two variables
  (``--heat X Y``; the other swept variables at the best grid point) with the
  best design and the ES and IPOPT optima marked. The optima come from
  ``--optima`` (default ``results/optimize_<road>.csv``, rows ``method`` =
  ``es`` and ``ipopt``) when that file exists (not with ``--vehicle``); otherwise they are computed
  here on the sweep's own problem (design.optimize.methods.minimize: the ES on the seed-mean problem and
  IPOPT on the multi-road shooting NLP, or on the stationary cost), and
  the JSON says which;
* ``sweep.json``: the inputs, the best design and where the optima came from;
* ``sweep_timing.json``: the wall time and the designs per second (the only
  file a rerun does not reproduce byte for byte).

The outputs are locked while the study runs (a second run into the same
``--out`` is refused) and replaced as one when it ends
(:class:`design.files.OutputSet`): an error or a signal leaves the
earlier files as they were. Without ``--overwrite`` the CSV is also the
sweep's checkpoint, rewritten as the chunks finish, so a rerun resumes it;
with ``--overwrite`` the new CSV replaces the earlier one only with the rest,
when the new sweep has finished (interrupted, its work is discarded and the
earlier outputs stay).

Examples, from the project root::

    python studies/sweep.py --grid 5
    python studies/sweep.py --vars c2 k2 --grid 21 --heat c2 k2
    python studies/sweep.py --lhs 2000 --road-seeds 4 --workers 2
    python studies/sweep.py --vehicle compact --stationary --optima none
    python studies/sweep.py --stationary --vars c1 k2 --grid 41 --optima none

Bad arguments give a one-line error on stderr and exit code 2.
"""

import os
import sys
import time
from contextlib import nullcontext
from pathlib import Path
from types import SimpleNamespace

from design.study import cli
from design import files
from design.study import report

import numpy as np
import pandas as pd

from design.evaluate import sizes
from design.paper import DESIGN_VARIABLES, TABLE5_BOUNDS, WEIGHTS
from design.problem.scenario import DEFAULT_HORIZON, Scenario
from design.sweep import (OPTIMA_METHODS, SPEC_COLUMN, ProgressPrinter, SweepFileBusy,
                          dask_client,
                          grid, grid_slice, latin_hypercube, read_optima,
                          robust_cost, sweep, sweep_optima)
from models import twin

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results"
"""The default output folder, ``results/`` of the project."""
QUICK = {"horizon": 2.0, "dt": 2e-3, "grid": 3, "max_generations": 4, "lam": 12, "mu": 2}
"""--quick: a short horizon, a coarse grid and a few ES generations (for the tests)."""
DEFAULT_GRID = 5
DEFAULT_GENERATIONS = 30
"""ES generations when the optima are computed here (``--optima none``)."""


def build_parser():
    """The command-line parser."""
    p = cli.Parser(
        prog="sweep.py",
        description="Sweep twin-accumulator design variables over a grid or a Latin "
                    "hypercube; write every criterion as CSV and a cost heat map.")
    cli.add_vehicle(p.add_argument_group("vehicle"))
    g = p.add_argument_group("designs")
    g.add_argument("--vars", nargs="+", choices=DESIGN_VARIABLES, default=list(DESIGN_VARIABLES),
                   metavar="NAME", help="design variables to sweep (Table 5 bounds), "
                                        f"from {', '.join(DESIGN_VARIABLES)}; default all four")
    m = g.add_mutually_exclusive_group()
    m.add_argument("--grid", type=cli.positive_int, default=None, metavar="SIZE",
                   help=f"full-factorial grid, SIZE points per variable (default {DEFAULT_GRID})")
    m.add_argument("--lhs", type=cli.positive_int, default=None, metavar="N",
                   help="Latin hypercube of N designs instead of a grid")
    g.add_argument("--lhs-seed", type=cli.nonnegative_int, default=1,
                   help="seed of the Latin hypercube")
    g = p.add_argument_group("road")
    cli.flag(g, "--road")
    cli.add_random_road(g)
    m = g.add_mutually_exclusive_group()
    cli.flag(m, "--road-seeds", "default 1")
    m.add_argument("--seeds", type=cli.nonnegative_int, nargs="+", default=None,
                   metavar="S", help="explicit random-road seeds instead of 1..K (e.g. "
                                     "--seeds 3 7)")
    cli.add_step_road(g)
    g = p.add_argument_group("evaluation")
    cli.flag(g, "--horizon", "default 20 random, 10 step; --quick 2")
    cli.flag(g, "--dt", "default 1e-3, --quick 2e-3")
    cli.flag(g, "--stationary", "random road")
    g.add_argument("--chunk-size", type=cli.positive_int, default=50,
                   help="designs per batched evaluation (and per Dask task)")
    cli.add_dask(g)
    g = p.add_argument_group("output")
    cli.add_output(g)
    g.add_argument("--overwrite", action="store_true",
                   help="start afresh instead of resuming the sweep.csv in --out (the "
                        "earlier files are replaced only when the new sweep has finished)")
    g.add_argument("--heat", nargs=2, default=None, metavar=("X", "Y"),
                   help="the two variables of the heat map (default: the first two of --vars)")
    g.add_argument("--optima", default=None, metavar="FILE.csv",
                   help="optima to mark (rows method = es, ipopt); default "
                        "results/optimize_<road>.csv; 'none' computes them here")
    cli.flag(g, "--max-generations", f"when the optima are computed here; default "
                                 f"{DEFAULT_GENERATIONS}, --quick {QUICK['max_generations']}")
    cli.flag(p, "--quick", "2 s horizon at 2 ms, grid 3, 4 ES generations")
    return p


def _run(args, argv):
    s = _setup(args)
    # Every check has passed: lock the outputs and replace them as one at the end
    # (the CSV too with --overwrite; else it is the sweep's own checkpoint).
    with files.OutputSet(s.out, SweepFileBusy, "sweep") as outputs:
        s.csv = outputs.path(s.out) if args.overwrite else s.out
        frame, seconds, computed, runner = _evaluate(args, s)
        # The mean cost per design over the road seeds, its best design, and the
        # ES / IPOPT optima to mark.
        mean = robust_cost(frame, s.variables)
        best = mean.loc[mean["cost_mean"].idxmin()]
        optima, source = _optima(args, s)
        title = _describe(args, s)
        _plot(mean, s.variables, s.heat, best, optima, s.plan, s.png, title, len(s.scenarios))
        summary = _write(args, s, frame, best, optima, source, runner)
        timing = report.write_timing(s.folder, "sweep", seconds, computed=computed,
                                      designs_per_second=s.rate)
    print(title)
    print(f"designs: {len(s.designs)} ({s.plan['kind']}), scenarios: {len(s.scenarios)}, "
          f"evaluations: {len(frame)} ({computed} computed in {seconds:.1f} s, "
          f"{s.rate:.1f} designs/s, {runner})")
    _print_results(mean, s.variables, optima, source, summary["notes"])
    print(f"\nwrote {s.out}, {s.png}, {s.meta} and {timing}")
    return 0


def _setup(args):
    """Every setting of the run, checked before any work: the variables, the
    designs, the scenarios, the optima file and the output files."""
    for flag, values in (("--vars", args.vars), ("--seeds", args.seeds or [])):
        twice = sorted({str(v) for v in values if values.count(v) > 1})
        if twice:
            raise cli.UsageError(f"{flag}: {', '.join(twice)} given twice; give each once")
    s = SimpleNamespace(variables=list(args.vars), notes=[])
    cli.check_stationary(args)
    s.heat = args.heat or s.variables[:2]
    if args.heat is not None and (set(s.heat) - set(s.variables) or s.heat[0] == s.heat[1]):
        raise cli.UsageError(f"--heat {' '.join(s.heat)}: give two different variables "
                              f"of --vars ({' '.join(s.variables)})")
    pick = cli.flag_or(args, {"horizon": DEFAULT_HORIZON[args.road], "dt": 1e-3,
                              "grid": DEFAULT_GRID}, QUICK)
    s.horizon, s.dt, size = pick("horizon"), pick("dt"), pick("grid")
    cli.check_count(args.lhs if args.lhs is not None else size ** len(s.variables),
                     cli.MAX_POINTS, f"designs of the {'--lhs' if args.lhs else '--grid'}",
                     "sweep fewer designs (or fewer --vars) per run")
    if not args.stationary:
        cli.samples(s.horizon, s.dt)
    s.start = cli.start_of(args)
    if args.road == "step":
        cli.check_step(args.height, args.step_time, s.horizon, s.dt)
    cli.check_dask(args)
    # --vehicle: its masses and tyre under every design, its passive car the reference
    s.car = {} if not hasattr(args, "vehicle") else {
        "params": cli.on_vehicle(twin().defaults, args),
        "reference_params": cli.vehicle_of(args).passive()}
    s.optima = _read_optima(args.optima, args.road, s.variables, default=not s.car)
    s.folder = cli.output_dir(args.out, RESULTS)
    s.out, s.png, s.meta = (s.folder / f"sweep.{ext}" for ext in ("csv", "png", "json"))
    s.bounds = {v: TABLE5_BOUNDS[v] for v in s.variables}
    s.designs, s.plan = _designs(args, s.bounds, size)
    s.scenarios = _scenarios(args, s)
    if not args.stationary:
        try:
            sizes.check_sweep(len(s.designs), s.scenarios)  # the library's estimate
        except ValueError as exc:
            raise cli.UsageError(str(exc)) from None
    return s


def _designs(args, bounds, size):
    """The designs, a grid or a Latin hypercube in the Table 5 box, and the plan."""
    if args.lhs is not None:
        return (latin_hypercube(bounds, args.lhs, args.lhs_seed),
                {"kind": "lhs", "n": args.lhs, "seed": args.lhs_seed})
    return grid(bounds, size), {"kind": "grid", "size": size}


def _scenarios(args, s):
    """One scenario per road seed (a step, or the stationary road, is one)."""
    flag = "--seeds" if args.seeds is not None else "--road-seeds"
    if args.road == "step":
        if args.seeds is not None or args.road_seeds is not None:
            s.notes.append(f"{flag} ignored: the step road has no realisations")
        return [Scenario("step", horizon=s.horizon, dt=s.dt, height=args.height,
                         step_time=args.step_time, start=s.start)]
    seeds = (list(args.seeds) if args.seeds is not None
             else list(range(1, (args.road_seeds or 1) + 1)))
    if args.stationary and len(seeds) > 1:
        s.notes.append(f"{flag}: the stationary criteria do not depend on the "
                       "seed; one scenario evaluated")
        seeds = seeds[:1]
    return cli.random_scenario(args, seeds, s.horizon, s.dt).per_seed()


def _evaluate(args, s):
    """The sweep, in chunks through the batched evaluator, locally or on Dask;
    finished chunks go to the CSV as they come, so a rerun resumes.

    Returns the frame, the wall time, the evaluations computed (not resumed)
    and the runner's description.
    """
    last, printer = {}, (lambda info: None) if args.quiet else ProgressPrinter()

    def progress(info):
        last["info"] = info
        printer(info)

    dask = args.workers is not None or args.scheduler is not None
    t0 = time.perf_counter()
    try:
        with dask_client(args.workers, args.scheduler) if dask else nullcontext() as client:
            frame = sweep(s.designs, s.scenarios, weights=WEIGHTS, chunk_size=args.chunk_size,
                          progress=progress, out=s.csv, stationary=args.stationary,
                          client=client, **s.car)
    except ImportError as exc:
        raise cli.UsageError(str(exc)) from None
    runner = ("local, batched threads" if not dask
              else f"Dask LocalCluster, {args.workers} workers" if args.workers
              else f"Dask scheduler {args.scheduler}")
    seconds = time.perf_counter() - t0
    computed = len(frame) - (last["info"].resumed if last.get("info") else len(frame))
    s.rate = computed / seconds if computed else float("nan")
    s.failed = _failed(frame, s.notes)
    return frame, seconds, computed, runner


def _failed(frame, notes):
    """The evaluations with a non-finite cost, counted in ``notes``; StudyError if all."""
    failed = int((~np.isfinite(frame["cost"].to_numpy(float))).sum())
    if failed == len(frame):
        raise cli.StudyError(f"none of the {len(frame)} evaluations has a finite cost: the "
                              "simulations diverge or the passive reference is zero; check "
                              "the road (--height, --step-time) and --dt")
    if failed:
        notes.append(f"{failed} of {len(frame)} evaluations failed (non-finite cost); the "
                     "heat map leaves them blank")
    return failed


def _write(args, s, frame, best, optima, source, runner):
    """Write sweep.json (the inputs and the summary); return the summary."""
    model = twin()
    inputs = {"script": "studies/sweep.py", "variables": s.variables, "bounds": s.bounds,
              "fixed": {k: float(v) for k, v in zip(model.parameters,
                                                     model.p(s.car.get("params")))
                        if k not in s.variables},
              **({"vehicle": cli.vehicle_of(args).as_dict()} if s.car else {}),
              "plan": s.plan,
              "scenarios": [sc.columns() for sc in s.scenarios], "stationary": args.stationary,
              "weights": WEIGHTS.__dict__, "chunk_size": args.chunk_size, "runner": runner,
              "quick": args.quick, "heat": s.heat,
              "spec": str(pd.read_csv(s.csv, usecols=[SPEC_COLUMN], nrows=1,
                                       dtype={SPEC_COLUMN: str})[SPEC_COLUMN][0]),
              "files": {"csv": s.out.name, "png": s.png.name, "json": s.meta.name}}
    summary = {"evaluations": len(frame), "failed": s.failed,
               "best": {**{v: float(best[v]) for v in s.variables},
                        "cost_mean": float(best["cost_mean"]),
                        "cost_std": float(best["cost_std"])},
               "optima_source": source, "optima": optima, "notes": s.notes}
    report.write_json(s.meta, {"inputs": inputs, "summary": summary})
    return summary


def _print_results(mean, variables, optima, source, notes):
    """The five best designs, the optima and the notes, on stdout."""
    top = mean.nsmallest(5, "cost_mean")
    rows = [[report.fmt(r[v], 5) for v in variables] + [report.fmt(r["cost_mean"]),
            report.fmt(r["cost_std"], 3)] for _, r in top.iterrows()]
    print()
    print(report.format_table(rows, variables + ["cost mean", "cost std"],
                               "r" * (len(variables) + 2)))
    print()
    for name, opt in optima.items():
        print(f"{name} optimum ({source[name]}): " + ", ".join(
            f"{v} = {opt[v]:.5g}" for v in variables if v in opt) + f", cost {opt['cost']:.6g}")
    for n in notes:
        print(f"note: {n}")


def _describe(args, s):
    """One line: road and evaluation."""
    road = s.scenarios[0].road_model().description
    if args.road == "random":
        road += f", seeds {', '.join(str(sc.seed) for sc in s.scenarios)}"
    how = ("exact stationary criteria" if args.stationary
           else f"simulation {s.horizon:g} s at dt {s.dt:g} s")
    return f"twin-accumulator sweep: {road}; {how}"


def _read_optima(path, road, variables, default=True):
    """``({"ES": row, "IPOPT": row}, {"ES": source, ...})`` of the file named by
    ``--optima``, or None: computed here.

    An explicit file must be a CSV with the columns ``method``, ``cost`` and
    the swept variables, and rows ``es`` and ``ipopt`` (:func:`read_optima`);
    anything else is refused. Without ``--optima`` the optimisation study's
    CSV is used when it exists and has them, unless not ``default`` (a
    ``--vehicle`` other than the one of that file).
    """
    explicit = path is not None
    if not explicit and not default:
        return None
    path = path if explicit else str(cli.results_folder(RESULTS) / f"optimize_{road}.csv")
    if path.lower() == "none":
        return None
    try:
        rows = read_optima(path, variables)
    except ValueError as exc:
        if not explicit:
            return None
        raise cli.UsageError(f"--optima {path}: {exc}; give the CSV of optimize_random.py "
                              "or optimize_step.py, or 'none'") from None
    resolved = Path(path).resolve()
    shown = resolved.relative_to(ROOT) if resolved.is_relative_to(ROOT) else resolved.name
    return rows, {name: f"read from {shown} (method {method})"
                  for name, method in OPTIMA_METHODS.items()}


def _optima(args, s):
    """``({"ES": row, "IPOPT": row}, {"ES": source, ...})``: read from the
    ``--optima`` file, or computed on this sweep's problem (the seed-mean
    cost over the swept variables, the others at their Table 3 values)."""
    if s.optima is not None:
        s.notes.append("optima read from a file belong to the problem that file was computed "
                       "for (its horizon, seeds and variables), which may differ from this "
                       "sweep's")
        return s.optima
    pick = cli.flag_or(args, {"max_generations": DEFAULT_GENERATIONS}, QUICK)
    es = {"max_generations": pick("max_generations"),
          **({k: QUICK[k] for k in ("lam", "mu")} if args.quick else {})}
    return sweep_optima(s.scenarios, s.variables, s.bounds, WEIGHTS, args.stationary, **s.car,
                        **es)


def _edges(centres):
    """Cell edges of a heat map around sorted ``centres``: the midpoints, and the
    first and last centre (the map ends at the swept range, not half a cell beyond)."""
    c = np.asarray(centres, dtype=float)
    if c.size < 2:
        return np.array([c[0] - 0.5, c[0] + 0.5]) if c.size else c
    return np.concatenate([c[:1], (c[1:] + c[:-1]) / 2, c[-1:]])


def _plot(mean, variables, heat, best, optima, plan, path, title, n_scenarios):
    """The heat map (or, for one variable, the cost curve) as a PNG."""
    from design.study import figures

    label = lambda v: f"{v} ({report.UNITS.get(v, '')})"  # noqa: E731
    what = ("cost J (passive car = 1)" if n_scenarios == 1
            else f"cost J (passive car = 1), mean over {n_scenarios} road seeds")
    # apart from the systems; distinct shapes and sizes, as the optima often coincide: the
    # ES a large open ring, IPOPT a small filled triangle drawn on top of it
    marks = {"ES": {"marker": "o", "color": "#8a3fb0", "mfc": "none", "ms": 17, "mew": 2.2,
                    "zorder": 4},
             "IPOPT": {"marker": "^", "color": "#c9a100", "mec": "k", "ms": 8, "zorder": 5}}
    fig, axes = figures.new_figure(1, 1, width=7.5, row_height=5.0)
    ax = axes[0, 0]
    if len(variables) == 1:
        v = variables[0]
        m = mean.sort_values(v)
        ax.plot(m[v], m["cost_mean"], "k.-", lw=1)
        for name, opt in optima.items():
            ax.axvline(opt[v], color=marks[name]["color"], ls="--" if name == "ES" else ":",
                       lw=2.2 if name == "ES" else 1.2, label=f"{name} optimum, {v} = {opt[v]:.5g}")
        ax.plot(best[v], best["cost_mean"], "*", color="k", ms=14, label="best design")
        ax.set_xlabel(label(v))
        ax.set_ylabel(what)
        sub = ""
    else:
        x, y = heat
        others = [v for v in variables if v not in heat]
        if plan["kind"] == "grid":
            Z = grid_slice(mean, x, y, {v: best[v] for v in others})
            xyz = Z.columns.to_numpy(), Z.index.to_numpy(), Z.to_numpy()
            # cells centred on the grid points, clipped to the swept range (the box)
            mesh = ax.pcolormesh(_edges(xyz[0]), _edges(xyz[1]), xyz[2], shading="flat",
                                 cmap="viridis")
            for axis, c in ((ax.set_xlim, xyz[0]), (ax.set_ylim, xyz[1])):
                pad = 0.03 * (c.max() - c.min())  # a blank margin: designs on a bound show
                axis(c.min() - pad, c.max() + pad)
            if min(Z.shape) >= 3 and np.isfinite(xyz[2]).all():
                lines = ax.contour(*xyz, levels=8, colors="w", linewidths=0.6, alpha=0.8)
                ax.clabel(lines, fmt="%.4g", fontsize="x-small", colors="w")
            sub = ("others at the best grid point: " + ", ".join(
                f"{v} = {best[v]:.5g}" for v in others)) if others else ""
        else:
            mesh = ax.scatter(mean[x], mean[y], c=mean["cost_mean"], s=18, cmap="viridis")
            sub = (f"projection of {len(mean)} Latin hypercube designs" +
                   (f" (over {', '.join(others)})" if others else ""))
        fig.colorbar(mesh, ax=ax, label=what)
        for name, opt in optima.items():
            ax.plot(opt[x], opt[y], ls="none", clip_on=False, **marks[name],
                    label=f"{name} optimum ({opt[x]:.5g}, {opt[y]:.5g})")
        ax.plot(best[x], best[y], "*", color="w", mec="k", ms=12, zorder=6, clip_on=False,
                label=f"best {'grid point' if plan['kind'] == 'grid' else 'design'} "
                      f"({best[x]:.5g}, {best[y]:.5g})")
        ax.set_xlabel(label(x))
        ax.set_ylabel(label(y))
    ax.legend(loc="best", fontsize="small", framealpha=0.85)
    ax.set_title(title + ("\n" + sub if sub else ""), fontsize="small")
    figures.save(fig, path)


main = cli.entry(build_parser, _run)
"""``main(argv=None)``: run the command line ``argv``; return the exit code."""

if __name__ == "__main__":
    sys.exit(main())
