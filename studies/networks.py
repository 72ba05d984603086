"""Which strut network is best at equal static stiffness: springs, dampers and inerters on the quarter car.

Every strut is a series-parallel network (:mod:`models.network`, text form
``"k | c - b"``: ``|`` parallel, ``-`` series, names starting with k, c, b
for springs, dampers, inerters). The twin accumulator looked better than the
passive car because it was softer; this study compares networks **at equal
static stiffness**: the first spring on a spring path of each network (``k``
of the layouts, ``k1`` of the twin) is not a design variable but solved from
the static stiffness ``--static-stiffness`` (:meth:`Network.spring_for`),
so every design of every network has exactly that stiffness at rest. The
other elements are optimised for ``--objective`` (subject to
``--constraint``), by the evolution strategy, IPOPT, or both, on each
vehicle of ``--vehicles`` and each road roll-off of ``--rolloff``.

Without ``--network`` the layouts with one inerter that the literature
compares (Smith & Wang 2004), the twin, and the passive car::

    k | c               passive
    k | c | b           b parallel with k and c
    k | c - b           b in series with c, parallel with k
    k | k2 - (b | c)    b parallel with c, in series with k2, parallel with k
    k | c | k2 - b      b in series with k2, parallel with k and c
    c1 | k1 - (k2 | c2) twin accumulator (k1 solved from the static stiffness)

Bounds: dampers 10..30000 N s/m, inerters 0.1..2000 kg, free springs
100 N/m..max(200 kN/m, 20 K), a spring in series with the solved one (the
twin's ``k2``) from 1.05 K, so that the solved spring stays positive, one
beside it up to 0.95 K: wide enough that every layout reaches the passive car
in a limit (b -> 0, k2 -> 0 or -> infinity); ``--bounds NAME=LO:HI``
overrides. The start is the middle of the kind's
default (15 kN/m, 1000 N s/m, 50 kg) clipped into the bounds.

``--rolloff HZ``: a first-order low-pass between road and tyre (the tyre's
enveloping, :func:`models.network.network_model`); 0 is the white road
velocity of ISO 8608. A lightly damped internal mode (a spring in series
with an inerter) keeps taking body-acceleration variance on a white road
however high its frequency; the roll-off shows how much a layout's result
depends on that idealisation.

Outputs in ``--out`` (default ``results/``): ``networks.csv`` (one row per
vehicle, roll-off, network, static stiffness and method: ``es``, ``ipopt``
(from the start), and with both ``ipopt_from_es`` (IPOPT from the ES
optimum) and ``best``, the lowest of the three, feasible first; the
network text,
``static_stiffness``, the objective, ``improvement`` over the passive car
of the same vehicle, roll-off, static stiffness and method (a fraction,
positive = better), every criterion, the element values as columns named
after the elements, ``nfev``, ``nit``, ``success``, ``max_violation``, and
for IPOPT ``es_rel_diff``, its objective's relative difference to the ES
one, negative where IPOPT is lower),
``networks_improvement.png`` (improvement vs static stiffness, a panel per vehicle and
roll-off) with its data ``networks_improvement.csv``, ``networks_inputs.json``
and ``networks_timing.json`` (wall times, the only file a rerun changes).

``--search N``, the structure search: every reduced series-parallel network
of 2..N elements (:func:`models.network.structures`: no two like elements
side by side in one connection; 6, 20, 90, 432 structures of 2, 3, 4, 5
elements, of which 1, 4, 21, 109 have a damper and a spring path), each
optimised at each ``--static-stiffness`` (default 40000 N/m) under a travel
limit (default ``sws_rms <=`` that of the passive car's optimum, else
``--constraint``) by the ES and IPOPT from its optimum (``--method both``),
the lower feasible one kept, ranked by the objective. Outputs
``networks_search.csv`` (``rank``, ``network``, ``structure`` (canonical key),
``n_elements``, ``method``, ``objective``, ``improvement``, ``feasible``,
``limit``, the criteria and element values), ``networks_search_skipped.csv``
(networks refused, with the reason), ``networks_search_inputs.json`` (with
the counts per N) and ``networks_search_timing.json``.

Examples, from the project root::

    python studies/networks.py --quick
    python studies/networks.py --vehicles smith_wang --static-stiffness 20000 60000
    python studies/networks.py --network "k | c | k2 - b" --objective dtl_rms \\
        --constraint sws_rms<=0.03 --method ipopt
    python studies/networks.py --search 4 --rolloff 0 20
    python studies/networks.py --search 5 --vehicles smith_wang --workers 2   # on Dask

Bad arguments give a one-line error on stderr and exit code 2.
"""

import math
import sys
import time
from contextlib import nullcontext
from pathlib import Path

import numpy as np
import pandas as pd

from design.study import cli, design_flags, figures, report

from design.optimize.methods import minimize
from design.study.groups import add_dask, check_dask
from design.sweep import dask_client
from design.paper import WEIGHTS
from design.problem.problem import Constraint, StationaryProblem, TimeDomainProblem
from design.problem.scenario import Scenario
from models import passive
from models.network import (BOUNDS, DEFAULTS, STATIC, canonical, network_model, parse,
                            structures)
from models.road import RandomRoad
from models.vehicles import VEHICLES, vehicle

RESULTS = Path(__file__).resolve().parents[1] / "results"
"""The default output folder, ``results/`` of the project."""

PASSIVE = "k | c"
"""The passive car, the reference of ``improvement``."""

LAYOUTS = {PASSIVE: "passive",
           "k | c | b": "b || k, c",
           "k | c - b": "(c - b) || k",
           "k | k2 - (b | c)": "(k2 - (b || c)) || k",
           "k | c | k2 - b": "(k2 - b) || k, c",
           "c1 | k1 - (k2 | c2)": "twin"}
"""The default networks and their labels."""

CRITERIA = ("cost", "acc_wk_rms", "acc_rms", "dtl_rms", "sws_rms", "wheel_acc_rms",
            "tire_load_margin", "body_frequency", "body_damping", "wheel_frequency",
            "wheel_damping")
"""The criteria columns of ``networks.csv`` (those the evaluator has)."""

DEFAULT_K = (10000.0, 20000.0, 40000.0, 80000.0, 120000.0)
SEARCH_K = 40000.0
QUICK_K = (20000.0, 60000.0)


def build_parser():
    """The command-line parser."""
    p = cli.Parser(prog="networks.py", description=__doc__.splitlines()[0])
    p.add_argument("--network", action="append", metavar="TEXT", dest="networks",
                   help="a strut network, e.g. 'k | c | k2 - b' (repeatable; default: the "
                        "layouts of the docstring); the passive car 'k | c' is always added")
    p.add_argument("--static-stiffness", type=cli.positive_float, nargs="+", metavar="K",
                   default=None, help="static strut stiffness(es), N/m (default "
                   f"{' '.join(f'{k:g}' for k in DEFAULT_K)}; --quick "
                   f"{' '.join(f'{k:g}' for k in QUICK_K)})")
    p.add_argument("--vehicles", nargs="+", choices=tuple(VEHICLES), default=None,
                   metavar="NAME", help=f"vehicles of models.vehicles: {', '.join(VEHICLES)} "
                                        "(default all; --vehicle, one car, in the other "
                                        "studies)")
    p.add_argument("--rolloff", type=cli.nonnegative_float, nargs="+", default=[0.0],
                   metavar="HZ", help="road roll-off corner(s), Hz; 0: white road velocity")
    design_flags.add(p, objective="acc_wk_rms",
                     box="per element kind, the docstring's (models.network.BOUNDS)")
    p.add_argument("--evaluator", choices=("stationary", "time"), default="stationary",
                   help="exact stationary criteria, or simulations on one road realisation")
    p.add_argument("--method", choices=("es", "ipopt", "both"), default="both",
                   help="the optimiser of each network: the ES, IPOPT, or both (IPOPT from "
                        "the ES optimum)")
    p.add_argument("--search", type=cli.int_at_least(2), default=None, metavar="N",
                   help="structure search: every valid reduced series-parallel network of "
                        "2..N elements, ranked (default static stiffness 40000 N/m and a "
                        "travel limit: the passive optimum's sws_rms, unless --constraint)")
    add_dask(p.add_argument_group("the search on Dask (one task per structure)"))
    g = p.add_argument_group("evolution strategy")
    cli.flag(g, "--max-generations", "default 30, --quick 6")
    cli.add_es(g, quick={"mu": 3, "lam": 12})
    g = p.add_argument_group("random road (ISO 8608, paper eq. 10)")
    cli.add_random_road(g)
    cli.flag(g, "--horizon", "time evaluator; default 10, --quick 2")
    cli.flag(g, "--dt", "time evaluator", default=1e-3)
    cli.flag(g, "--substeps", "time evaluator")
    cli.flag(g, "--shooting", "time evaluator", default=20)
    g = p.add_argument_group("output")
    cli.add_output(g)
    cli.flag(g, "--quick", "two static stiffnesses, few generations")
    return p


# ---------------------------------------------------------------- the networks

def static_spring(net):
    """The first spring of ``net`` on a spring path (the one solved from the stiffness)."""
    for e in net.elements:
        if e.kind == "spring":
            try:
                net.spring_for(e.name, 1.0)
                return e.name
            except ValueError:
                continue
    raise ValueError(f"network {net.text!r} has no spring path from body to wheel")


def default_bounds(net, static, K):
    """Bounds of the free elements of ``net`` at static stiffness ``K`` (see the docstring)."""
    out = {}
    for e in net.elements:
        if e.name == static:
            continue
        lo, hi = BOUNDS[e.kind]
        if e.kind == "spring":
            hi = max(hi, 20 * K)
            ones = {n: 1e3 for n in net.names}
            moves = (net.spring_for(static, K, {**ones, e.name: 1e3})
                     != net.spring_for(static, K, {**ones, e.name: 2e3}))
            if moves and net.spring_for(static, K, {**ones, e.name: 1e15}) > 0:
                lo = 1.05 * K                              # in series with the solved spring
            elif moves:
                hi = 0.95 * K                              # beside it
        out[e.name] = (lo, hi)
    return out


def start(net, bounds):
    """The kind's default value clipped into the middle 90 % of each range."""
    kinds = {e.name: e.kind for e in net.elements}
    return {n: float(np.clip(DEFAULTS[kinds[n]], lo + 0.05 * (hi - lo), hi - 0.05 * (hi - lo)))
            for n, (lo, hi) in bounds.items()}


def problem_for(args, net, car, K, rolloff, settings, constraints=None):
    """The design problem of ``net`` on ``car`` at static stiffness ``K`` (with
    ``constraints`` instead of ``--constraint`` if given)."""
    static = static_spring(net)
    bounds = default_bounds(net, static, K)
    x0 = start(net, bounds)
    try:
        model = network_model(net, car, static=static, rolloff=rolloff or None,
                              **{STATIC: K}, **x0)
    except ValueError:  # like parts with like values can share a mode no end sees: spread them
        x0 = {n: v * (1 + 0.1 * i) if bounds[n][0] <= v * (1 + 0.1 * i) <= bounds[n][1] else v
              for i, (n, v) in enumerate(x0.items())}
        model = network_model(net, car, static=static, rolloff=rolloff or None,
                              **{STATIC: K}, **x0)
    variables = tuple(bounds)
    kw = design_flags.problem_kwargs(args, variables, model.defaults, bounds)
    if constraints is not None:
        kw["constraints"] = tuple(constraints)
    ref = {"reference": passive(), "reference_params": car.passive(), "weights": WEIGHTS}
    if args.evaluator == "stationary":
        road = RandomRoad(args.road_class, args.speed, f0=args.f0)
        return StationaryProblem(model, road, variables=variables, **ref, **kw), static
    scenario = Scenario("random", road_class=args.road_class, speed=args.speed, f0=args.f0,
                        seeds=(1,), horizon=settings["horizon"], dt=args.dt, start=args.start)
    return TimeDomainProblem(model, scenario, N=args.shooting, M=args.substeps,
                             variables=variables, **ref, **kw), static


# ---------------------------------------------------------------- the study

def optimise(problem, method, settings, seed, x0=None):
    """One optimisation (IPOPT from ``x0``, default the problem's start); an OptimizeResult."""
    if method == "es":
        return minimize(problem, "es", max_generations=settings["max_generations"],
                        mu=settings["mu"], lam=settings["lam"], sigma0=settings["sigma0"],
                        seed=seed)
    return minimize(problem, "ipopt", x0=x0)


def row_of(problem, result, net, static, car, K, rolloff):
    """The CSV row of one optimum."""
    frame = problem.evaluate(result.x[None, :]).iloc[0]
    values = {**result.design, static: float(net.spring_for(static, K, result.design))}
    row = {"vehicle": car.name, "rolloff": rolloff, "network": net.text,
           "layout": LAYOUTS.get(net.text, net.text), "static_stiffness": K,
           "method": result.method, "objective": float(frame["objective"]),
           "improvement": math.nan}
    row.update({c: float(frame[c]) for c in CRITERIA if c in frame})
    row.update({n: values[n] for n in net.names})
    row.update({"nfev": int(result.nfev), "nit": int(result.nit),
                "success": bool(result.success), "max_violation": float(result.max_violation)})
    return row


def plot(path, frame, objective):
    """Improvement over the passive car vs static stiffness, a panel per vehicle and roll-off:
    lines the best optimum, crosses the ES's."""
    panels = list(dict.fromkeys(zip(frame["vehicle"], frame["rolloff"])))
    fig, axes = figures.new_figure(nrows=1, ncols=len(panels), width=4.6 * len(panels),
                                   row_height=3.6)
    data = frame[frame["network"] != PASSIVE]
    colours = dict(zip(dict.fromkeys(data["network"]), [f"C{i}" for i in range(10)]))
    line = "best" if "best" in set(data["method"]) else data["method"].iloc[0]
    for ax, (veh, fr) in zip(axes[0], panels):
        here = data[(data["vehicle"] == veh) & (data["rolloff"] == fr)]
        for net, f in here.groupby("network", sort=False):
            f = f.sort_values("static_stiffness")
            b = f[f["method"] == line]
            ax.plot(b["static_stiffness"] / 1e3, 100 * b["improvement"], color=colours[net],
                    marker="o", ms=3, label=LAYOUTS.get(net, net))
            if line == "best":  # the ES optimum alone, where it differs
                e = f[f["method"] == "es"]
                ax.plot(e["static_stiffness"] / 1e3, 100 * e["improvement"], ls="none",
                        marker="x", ms=6, color=colours[net])
        ax.axhline(0, color="k", lw=0.6)
        road = "white road velocity" if not fr else f"road roll-off {fr:g} Hz"
        road += " (x: ES)" if line == "best" else ""
        figures.finish(ax, "static stiffness (kN/m)", f"improvement of {objective} (%)",
                       f"{veh}, {road}", legend=ax is axes[0, 0])
    cols = ["vehicle", "rolloff", "network", "method", "static_stiffness", "improvement"]
    figures.save(fig, path, data[cols])


def run(args, argv):
    t_all = time.perf_counter()
    # ---- setup ----
    pick = cli.flag_or(args, {"static_stiffness": DEFAULT_K, "vehicles": tuple(VEHICLES),
                              "max_generations": 30, "mu": 4, "lam": 24, "horizon": 10.0},
                       {"static_stiffness": QUICK_K, "max_generations": 6, "mu": 3, "lam": 12,
                        "horizon": 2.0})
    settings = {k: pick(k) for k in ("max_generations", "mu", "lam", "horizon")}
    settings["sigma0"] = args.sigma0
    cli.check_es(settings["mu"], settings["lam"], args.sigma0)
    if args.evaluator == "time":
        cli.samples(settings["horizon"], args.dt)
    stiffness = tuple(float(k) for k in (
        args.static_stiffness or (SEARCH_K,) if args.search else pick("static_stiffness")))
    cars = [vehicle(v) for v in dict.fromkeys(pick("vehicles"))]
    if args.search:
        if args.networks:
            raise cli.UsageError("--search enumerates the networks: leave out --network")
        return search(args, argv, settings, stiffness, cars, t_all)
    texts = list(dict.fromkeys([PASSIVE] + [parse(t).text for t in (args.networks or LAYOUTS)]))
    nets = [parse(t).check() for t in texts]
    methods = ("es", "ipopt") if args.method == "both" else (args.method,)
    out = cli.output_dir(args.out, RESULTS)
    log = cli.progress(args.quiet)
    # every problem built (and its flags checked) before any optimisation
    problems = {}
    for car in cars:
        for fr in args.rolloff:
            for net in nets:
                for K in stiffness:
                    problems[car.name, fr, net.text, K] = problem_for(args, net, car, K, fr,
                                                                      settings)
    inputs = {"study": "networks.py", "argv": list(argv), "networks": texts,
              "static_stiffness": list(stiffness), "vehicles": {c.name: c.body for c in cars},
              "rolloff": list(args.rolloff), "objective": args.objective,
              "constraints": [c.label for c in args.constraints],
              "evaluator": args.evaluator, "methods": list(methods),
              "es": {**{k: settings[k] for k in ("max_generations", "mu", "lam", "sigma0")},
                     "seed": args.seed},
              "road": {"class": args.road_class, "speed": args.speed, "f0": args.f0},
              "static_spring": {t: static_spring(n) for t, n in zip(texts, nets)},
              "bounds": {f"{k[0]}|{k[1]:g}|{k[2]}|{k[3]:g}": {v: list(b) for v, b in
                                                             zip(p.variables, p.bounds)}
                         for k, (p, _) in problems.items()},
              "versions": report.versions()}
    if args.evaluator == "time":
        inputs.update(horizon=settings["horizon"], dt=args.dt, shooting=args.shooting,
                      road_seed=1, substeps=args.substeps)
    report.write_json(out / "networks_inputs.json", inputs)

    # ---- optimise ----
    rows, timing = [], {}
    for (veh, fr, text, K), (problem, static) in problems.items():
        net, car = parse(text), vehicle(veh)
        found, here = {}, {}
        runs = list(methods) + (["ipopt_from_es"] if len(methods) == 2 else [])
        for method in runs:
            t0 = time.perf_counter()
            r = (optimise(problem, "ipopt", settings, args.seed, found["es"].x)
                 if method == "ipopt_from_es" else optimise(problem, method, settings, args.seed))
            timing[f"{veh}|{fr:g}|{text}|{K:g}|{method}"] = time.perf_counter() - t0
            found[method] = r
            row = {**row_of(problem, r, net, static, car, K, fr), "method": method}
            if method != "es" and "es" in found:
                row["es_rel_diff"] = (r.fun - found["es"].fun) / abs(found["es"].fun)
            here[method] = row
            rows.append(row)
        if len(found) > 1:  # the lowest optimum, feasible first
            m = min(found, key=lambda m: (not found[m].feasible, found[m].fun))
            rows.append({**here[m], "method": "best", "es_rel_diff": math.nan})
        log(f"networks.py: {veh}, roll-off {fr:g} Hz, {text}, K = {K:g} N/m: "
            + ", ".join(f"{m} {found[m].fun:.6g}" for m in runs))
    frame = pd.DataFrame(rows)
    key = ["vehicle", "rolloff", "static_stiffness", "method"]
    base = frame[frame["network"] == PASSIVE].set_index(key)["objective"]
    ref = base.reindex(pd.MultiIndex.from_frame(frame[key])).to_numpy()
    frame["improvement"] = (ref - frame["objective"].to_numpy()) / ref
    elements = list(dict.fromkeys(n for t in texts for n in parse(t).names))
    first = ["vehicle", "rolloff", "network", "layout", "static_stiffness", "method",
             "objective", "improvement"]
    tail = ["nfev", "nit", "success", "max_violation"] + (
        ["es_rel_diff"] if "es_rel_diff" in frame else [])
    cols = first + [c for c in CRITERIA if c in frame] + elements + tail
    frame[cols].to_csv(out / "networks.csv", index=False, float_format=figures.CSV_FLOAT_FORMAT)
    plot(out / "networks_improvement.png", frame, args.objective)
    timing["total_seconds"] = time.perf_counter() - t_all
    report.write_json(out / "networks_timing.json", timing)

    # ---- report ----
    best = "best" if len(methods) == 2 else methods[0]
    show = frame[frame["method"] == best]
    print(f"{args.objective} at equal static stiffness ({args.evaluator}, {best}); improvement "
          "over the passive car in %:")
    for (veh, fr), f in show.groupby(["vehicle", "rolloff"], sort=False):
        table = f.pivot(index="network", columns="static_stiffness", values="improvement")
        table = table.reindex([t for t in texts if t in table.index])
        head = ["network"] + [f"{k / 1e3:g} kN/m" for k in table.columns]
        body = [[LAYOUTS.get(t, t)] + [f"{100 * v:.2f}" for v in table.loc[t]]
                for t in table.index]
        print(f"\n{veh}, roll-off {fr:g} Hz:")
        print(report.format_table(body, head))
    if "es_rel_diff" in frame:
        for m, f in frame.dropna(subset=["es_rel_diff"]).groupby("method", sort=False):
            d = f["es_rel_diff"][np.isfinite(f["es_rel_diff"])]
            print(f"\n{m} vs ES objective: relative difference {d.min():.2e} .. {d.max():.2e}"
                  f" (negative: IPOPT lower); within 1e-3: {int((d.abs() <= 1e-3).sum())} of "
                  f"{len(f)}; not finite (refused by the evaluator): {len(f) - len(d)}")
    print(f"wrote {report.shown(out / 'networks.csv')}, networks_improvement.png and .csv, "
          f"networks_inputs.json, networks_timing.json ({timing['total_seconds']:.1f} s)")
    return 0


# ---------------------------------------------------------------- structure search

def candidates(n_max):
    """The valid reduced structures of 2..n_max elements and the counts per size."""
    nets, counts = [], {}
    for n in range(2, n_max + 1):
        every = structures(n)
        valid = []
        for net in every:
            try:
                valid.append(net.check())
            except ValueError:
                pass
        counts[n] = {"structures": len(every), "valid": len(valid)}
        nets += valid
    return nets, counts


def search(args, argv, settings, stiffness, cars, t_all):
    """``--search N``: optimise every structure, rank by the best objective."""
    # ---- setup ----
    nets, counts = candidates(args.search)
    dask = check_dask(args)  # before anything is written
    out = cli.output_dir(args.out, RESULTS)
    log = cli.progress(args.quiet)
    methods = {"es": ("es",), "ipopt": ("ipopt",), "both": ("es", "ipopt_from_es")}[args.method]
    report.write_json(out / "networks_search_inputs.json", {
        "study": "networks.py", "argv": list(argv), "search": args.search,
        "counts": {str(n): c for n, c in counts.items()}, "static_stiffness": list(stiffness),
        "vehicles": {c.name: c.body for c in cars}, "rolloff": list(args.rolloff),
        "objective": args.objective, "constraints": [c.label for c in args.constraints]
        or "sws_rms <= the passive optimum's", "evaluator": args.evaluator,
        "methods": list(methods), "es": {**{k: settings[k] for k in ("max_generations", "mu", "lam",
                                                                     "sigma0")},
                                         "seed": args.seed},
        "road": {"class": args.road_class, "speed": args.speed, "f0": args.f0},
        "versions": report.versions()})
    log(f"networks.py: searching {len(nets)} networks of 2..{args.search} elements")

    # ---- optimise ----
    rows, skipped, timing = [], [], {}
    with dask_client(args.workers, args.scheduler) if dask else nullcontext() as client:
        _search_all(args, nets, methods, settings, stiffness, cars, client, rows, skipped,
                    timing, log)
    frame = pd.DataFrame(rows)
    elements = sorted({n for t in frame["network"] for n in parse(t).names})
    first = ["vehicle", "rolloff", "static_stiffness", "rank", "network", "structure",
             "n_elements", "method", "objective", "improvement", "feasible", "max_violation",
             "limit"]
    cols = first + [c for c in CRITERIA if c in frame] + elements + ["nfev", "nit", "success"]
    frame[cols].to_csv(out / "networks_search.csv", index=False,
                       float_format=figures.CSV_FLOAT_FORMAT)
    pd.DataFrame(skipped, columns=["vehicle", "rolloff", "static_stiffness", "network",
                                   "reason"]).to_csv(out / "networks_search_skipped.csv",
                                                     index=False)
    timing["total_seconds"] = time.perf_counter() - t_all
    report.write_json(out / "networks_search_timing.json", timing)

    # ---- report ----
    print(f"structure search, 2..{args.search} elements: "
          + ", ".join(f"N = {n}: {c['valid']} valid of {c['structures']}"
                      for n, c in counts.items()) + f"; {len(skipped)} refused")
    for (veh, fr, K), f in frame.groupby(["vehicle", "rolloff", "static_stiffness"],
                                         sort=False):
        print(f"\n{veh}, roll-off {fr:g} Hz, K = {K:g} N/m, {f['limit'].iloc[0]}: "
              f"{args.objective}")
        top = f.head(10)
        body = [[int(r["rank"]), r["network"], report.fmt(r["objective"]),
                 f"{100 * r['improvement']:.2f} %", "yes" if r["feasible"] else "no"]
                for _, r in top.iterrows()]
        print(report.format_table(body, ["rank", "network", args.objective, "improvement",
                                         "feasible"]))
    print(f"wrote {report.shown(out / 'networks_search.csv')}, networks_search_skipped.csv, "
          f"_inputs.json, _timing.json ({timing['total_seconds']:.1f} s)")
    return 0



def _search_all(args, nets, methods, settings, stiffness, cars, client, rows, skipped, timing,
                log):
    """Every structure of ``nets`` optimised per vehicle, roll-off and static stiffness
    (on Dask when ``client``), ranked; fills ``rows``, ``skipped`` and ``timing``."""
    for car in cars:
        for fr in args.rolloff:
            for K in stiffness:
                t0 = time.perf_counter()
                base, _ = problem_for(args, parse(PASSIVE), car, K, fr, settings)
                ref = best_of(base, methods, settings, args.seed)[1]
                limit = tuple(args.constraints) or (
                    Constraint("sws_rms", "<=", float(ref.criteria["sws_rms"])),)
                if args.constraints:
                    base, _ = problem_for(args, parse(PASSIVE), car, K, fr, settings, limit)
                    ref = best_of(base, methods, settings, args.seed)[1]
                here = []
                task = (args, car, K, fr, settings, limit, methods)
                texts = [net.text for net in nets]
                done = ([optimise_structure(t, *task) for t in texts] if client is None else
                        client.gather(client.map(optimise_structure, texts, *([x] * len(texts)
                                                                              for x in task))))
                for kind, row in done:
                    if kind == "refused":
                        skipped.append(row)
                        continue
                    row["improvement"] = (ref.fun - row["objective"]) / ref.fun
                    here.append(row)
                here.sort(key=lambda r: (not r["feasible"], r["objective"]))
                for i, r in enumerate(here):
                    r["rank"] = i + 1
                rows += here
                timing[f"{car.name}|{fr:g}|{K:g}"] = time.perf_counter() - t0
                log(f"networks.py: {car.name}, roll-off {fr:g} Hz, K = {K:g} N/m: "
                    f"{len(here)} networks in {timing[f'{car.name}|{fr:g}|{K:g}']:.1f} s")


def optimise_structure(text, args, car, K, rolloff, settings, limit, methods):
    """One structure of the search: its best design at static stiffness ``K`` under
    ``limit``; ``("row", row)``, or ``("refused", why)`` for a network the builder
    refuses. A function of picklable arguments, so that a Dask worker can run it.

    Parameters
    ----------
    text : str
        The network (:func:`models.network.parse`).
    args : argparse.Namespace
    car : models.vehicles.Vehicle
    K : float
        Static stiffness, N/m.
    rolloff : float
        Road roll-off, Hz (0: none).
    settings : dict
    limit : tuple of Constraint
    methods : tuple of str
    """
    net = parse(text)
    try:
        problem, static = problem_for(args, net, car, K, rolloff, settings, limit)
        method, r = best_of(problem, methods, settings, args.seed)
    except ValueError as err:
        return "refused", {"vehicle": car.name, "rolloff": rolloff, "static_stiffness": K,
                           "network": net.text, "reason": cli.one_line(err)}
    row = row_of(problem, r, net, static, car, K, rolloff)
    row.update(method=method, structure=canonical(net), n_elements=len(net.elements),
               feasible=bool(r.feasible), limit="; ".join(c.label for c in limit))
    return "row", row

def best_of(problem, methods, settings, seed):
    """``(method, result)``: the lowest optimum of ``methods``, feasible first
    (:attr:`OptimizeResult.feasible`: IPOPT may touch a limit from outside by
    its tolerance); ``ipopt_from_es`` starts from the ES optimum."""
    found = {}
    for m in methods:
        found[m] = (optimise(problem, "ipopt", settings, seed, found["es"].x)
                    if m == "ipopt_from_es" else optimise(problem, m, settings, seed))
    name = min(found, key=lambda m: (not found[m].feasible, found[m].fun))
    return name, found[name]


main = cli.entry(build_parser, run)
"""``main(argv=None)``: run the command line ``argv``; return the exit code."""

if __name__ == "__main__":
    sys.exit(main())
