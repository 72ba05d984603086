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
overrides (for every network with an element of that name). The start is
the kind's default (15 kN/m, 1000 N s/m, 50 kg) clipped into the middle 90 %
of its default range, moved into a ``--bounds`` range that leaves it outside
(:attr:`design.problem.problem.Problem.x0`); ``--x0 NAME=VALUE`` sets it
(for every network with that element; in the search, it replaces the kinds'
scales start). The inputs file records a start that is not the default.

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
of 2..N elements (:func:`models.structures.structures`: no two like elements
side by side in one connection; 6, 20, 90, 432 structures of 2, 3, 4, 5
elements, of which 1, 4, 21, 109 have a damper and a spring path), each
optimised at each ``--static-stiffness`` (default 40000 N/m) under a travel
limit (default ``sws_rms <=`` that of the passive car's optimum, else
``--constraint``), ranked by the objective. Every optimum is verified:

* **The box** reaches every limit: each element ranges over five decades
  either side of its kind's scale (springs the static stiffness K, dampers
  ``sqrt(K ms)``, inerters ``ms``), on a log scale (IPOPT moves evenly in its
  decades), so that a spring, damper or inerter can be made negligible (an open
  element) or rigid, as the special cases of a network need; a spring beside
  the solved one stays below ``(1 - 1e-5) K`` and one in series with it above
  ``(1 + 1e-5) K`` (the solved spring stays positive: at the ends it is
  negligible or rigid itself). Wider, the stationary evaluator refuses the
  car as ill-conditioned (time constants 1e10 apart). ``--bounds`` overrides.
* **The multi-start rule** (:func:`design.optimize.multistart.multistart`):
  IPOPT on the exact stationary criteria from the optimum of every smaller
  structure the network contains as a limit
  (:func:`models.structures.special_cases`: one element at zero or infinity,
  like elements merged), embedded with the dropped elements at the box's ends,
  from the kinds' scales, from the optima of a global stage (``--es-starts``
  seeded ES runs in the physical box of the networks study, each polished by
  IPOPT there: a narrow valley, e.g. an inerter and a spring in parallel tuned
  near the wheel hop, is missed by random starts of the log box and left by
  IPOPT's steps in decades), and from ``--random-starts`` seeded points of the
  box (``--seed``); the best run, feasible first. The structures are optimised
  by size, so every smaller optimum is known (with Dask: one task per
  structure of a size).
* **The nested rule**: a structure reaches every structure it contains in a
  limit, so none may come out worse than one of them. Where a contained
  optimum beats its best design in the box by more than :data:`NESTED_TOL`,
  its optimum is that limit (``method`` ``"limit"``, the dropped elements 0 or
  inf, the contained optimum's criteria), confirmed by the box: its designs
  come within :data:`LIMIT_GAP` of it, or their objective falls towards it
  over every decade the stationary evaluator accepts (an inerter in series
  with a spring made rigid leaves a lightly damped internal mode that it
  refuses as ill-conditioned near the limit: the pull locates the evaluator's
  edge within its decade, :data:`PULL_BISECTIONS` bisections). A structure worse than one it
  contains whose limit is not confirmed is an optimiser's failure, not a
  result: the study says so on stderr and exits 1 without writing the table
  (:func:`design.optimize.verify.check_bound` for the final order); the
  violation count, 0, is printed.

``--network TEXT`` (repeatable) restricts the search to those structures and every
structure they contain.

Outputs ``networks_search.csv`` (``rank``, ``network``, ``structure`` (canonical
key), ``n_elements``, ``method`` (``ipopt``, ``start`` or ``limit``), ``start``
(the winning start), ``runs``, ``objective``, ``improvement``, ``feasible``,
``limit``, ``own_objective`` (the best design in the box), ``nested_bound``
(the best optimum of the structures it contains), ``nested_from`` (which) and
``limit_gap`` (for a limit: how close the box came to it, relative),
the criteria and element values), ``networks_search_skipped.csv`` (networks
refused, with the reason), ``networks_search_inputs.json`` (with the counts
per N, the box and start rules and the nested check's count) and
``networks_search_timing.json``.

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

from design import files
from design.study import cli, design_flags, figures, report

from design.optimize.methods import minimize
from design.optimize import best_result
from design.optimize.multistart import multistart
from design.optimize.verify import BoundViolated, bound_violations, check_bound
from design.study.groups import add_dask, check_dask
from design.problem.network_box import (SPAN, default_bounds, network_for, search_bounds,
                                        search_start, start, static_spring)
from design.sweep import dask_client
from design.paper import WEIGHTS
from design.problem.problem import Constraint, StationaryProblem, TimeDomainProblem
from design.problem.scenario import Scenario
from models import passive
from models.network import KINDS, parse
from models.structures import canonical, special_cases, structures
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

RANDOM_STARTS = {"default": 4, "quick": 2}
"""Seeded random starts per structure of the search (``--random-starts``)."""

ES_STARTS = {"default": 2, "quick": 1}
"""Seeded ES runs per structure of the search (``--es-starts``) in the study's
physical box (:func:`default_bounds`), each polished by IPOPT there, both optima
further IPOPT starts in the log box: a global stage, since a narrow basin (e.g. an
inerter and a spring in parallel tuned to the wheel hop) is rarely met by a random
start of the log box (none of 32 on the light truck), yet the ES's population finds
it (:func:`_multistart`)."""

SEARCH_GENERATIONS = {"default": 10, "quick": 6}
"""ES generations of each of those runs (``--max-generations`` overrides)."""

NESTED_TOL = 1e-6
"""Relative tolerance of the nested rule: a structure whose best design in the box is
worse than a structure it contains by more than this has that limit as its optimum."""

PULL = 5
"""Decades an embedded optimum's dropped elements are pulled in from the box's end
until the stationary evaluator accepts the car (an undamped internal mode, e.g. an
inerter in series with a spring made rigid, is ill-conditioned near the limit)."""

PULL_BISECTIONS = 8
"""Bisections of the decade in which the pull first meets a design the evaluator
accepts (its edge located to 1/256 of a decade)."""

LIMIT_GAP = 1e-2
"""How close (relative) the box must come to a contained optimum that beats the
structure's own designs, for the limit to count as confirmed."""


def build_parser():
    """The command-line parser."""
    p = cli.Parser(prog="networks.py", description=__doc__.splitlines()[0])
    p.add_argument("--network", action="append", metavar="TEXT", dest="networks",
                   help="a strut network, e.g. 'k | c | k2 - b' (repeatable; default: the "
                        "layouts of the docstring); the passive car 'k | c' is always added; "
                        "with --search: search only these structures and those they contain")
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
    p.add_argument("--random-starts", type=cli.int_at_least(0), default=None, metavar="N",
                   help="--search: seeded random starts per structure besides the embedded "
                        f"optima (default {RANDOM_STARTS['default']}, --quick "
                        f"{RANDOM_STARTS['quick']})")
    p.add_argument("--es-starts", type=cli.int_at_least(0), default=None, metavar="N",
                   help="--search: seeded ES runs per structure (seeds --seed, --seed + 1, "
                        "...), each optimum a further IPOPT start (default "
                        f"{ES_STARTS['default']}, --quick {ES_STARTS['quick']}; "
                        f"{SEARCH_GENERATIONS['default']} generations unless "
                        "--max-generations)")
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

def named(args):
    """The elements that ``--bounds`` and ``--x0`` name."""
    return {n for n, *_ in args.bounds or []} | {n for n, _ in getattr(args, "x0", [])}


def check_named(args, nets, cars, stiffness, search=False):
    """UsageError, before any work, unless each element ``--bounds`` and ``--x0``
    name is a free element of a network of the run (the static spring is solved)
    and each ``--x0`` lies in the box of every network, vehicle and stiffness
    that has it (:func:`design.study.checks.check_x0`)."""
    free = {net.text: [e.name for e in net.elements if e.name != static_spring(net)]
            for net in nets}
    every = sorted({n for names in free.values() for n in names})
    for flag, names in (("--bounds", [n for n, *_ in args.bounds or []]),
                        ("--x0", [n for n, _ in getattr(args, "x0", [])])):
        for n in names:
            if n not in every:
                raise cli.UsageError(f"{flag} {n}: no network of this run has a free element "
                                     f"{n} (the first spring on a spring path is solved "
                                     f"from --static-stiffness): choose from {', '.join(every)}")
    if not hasattr(args, "x0"):
        return
    given = {n: (lo, hi) for n, lo, hi in args.bounds or []}
    for net in nets:
        static = static_spring(net)
        for car in cars:
            for K in stiffness:
                box = (search_bounds(net, static, K, car) if search
                       else default_bounds(net, static, K))
                cli.check_x0(args.x0, {n: given.get(n, b) for n, b in box.items()}, every)


def problem_for(args, net, car, K, rolloff, settings, constraints=None, search=False):
    """The design problem of ``net`` on ``car`` at static stiffness ``K`` (with
    ``constraints`` instead of ``--constraint`` if given; ``search``: the search box
    on a log scale); ``--bounds`` and ``--x0`` of elements ``net`` lacks are skipped
    (:func:`check_named` checked them)."""
    model, static, bounds = network_for(net, car, K, rolloff, search)
    variables = tuple(bounds)
    kw = design_flags.problem_kwargs(args, variables, model.defaults, bounds,
                                     named(args) - set(variables))
    if constraints is not None:
        kw["constraints"] = tuple(constraints)
    if search:
        kw["log"] = variables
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
    line = "best" if "best" in set(frame["method"]) else frame["method"].iloc[0]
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
    settings["random"] = (args.random_starts if args.random_starts is not None else
                          RANDOM_STARTS["quick" if args.quick else "default"])
    settings["es_starts"] = (args.es_starts if args.es_starts is not None else
                             ES_STARTS["quick" if args.quick else "default"])
    cli.check_needs(args, ("--workers", "--scheduler", "--random-starts", "--es-starts"),
                    args.search is not None, "--search N", "the structure search's settings")
    if args.search and args.max_generations is None:
        settings["max_generations"] = SEARCH_GENERATIONS["quick" if args.quick else "default"]
    cli.check_es(settings["mu"], settings["lam"], args.sigma0)
    if args.evaluator == "time":
        cli.samples(settings["horizon"], args.dt)
    stiffness = tuple(float(k) for k in (
        args.static_stiffness or (SEARCH_K,) if args.search else pick("static_stiffness")))
    cars = [vehicle(v) for v in dict.fromkeys(pick("vehicles"))]
    if args.search:
        return search(args, argv, settings, stiffness, cars, t_all)
    texts = list(dict.fromkeys([PASSIVE] + [parse(t).text for t in (args.networks or LAYOUTS)]))
    nets = [parse(t).check() for t in texts]
    methods = ("es", "ipopt") if args.method == "both" else (args.method,)
    check_named(args, nets, cars, stiffness)
    log = cli.progress(args.quiet)
    # every problem built (and its flags checked) before any optimisation or output
    problems = {}
    for car in cars:
        for fr in args.rolloff:
            for net in nets:
                for K in stiffness:
                    problems[car.name, fr, net.text, K] = problem_for(args, net, car, K, fr,
                                                                      settings)
    out = cli.output_dir(args.out, RESULTS)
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
    starts = {f"{k[0]}|{k[1]:g}|{k[2]}|{k[3]:g}": design_flags.start_used(args, p)
              for k, (p, _) in problems.items()}
    if any(x is not None for x in starts.values()):  # not the default start: recorded
        inputs["x0"] = {k: x for k, x in starts.items() if x is not None}
    report.write_json(out / "networks_inputs.json", inputs)

    # ---- optimise ----
    rows, timing, reported = [], {}, []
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
        chosen = best_result(found.values())  # the lowest optimum, feasible first
        m = next(m for m in found if found[m] is chosen)
        if len(found) > 1:
            rows.append({**here[m], "method": "best", "es_rel_diff": math.nan})
        reported.append((f"{veh}, {fr:g} Hz, {text}, K = {K:g} N/m", here[m]["objective"],
                         found[m].feasible))
        log(f"networks.py: {veh}, roll-off {fr:g} Hz, {text}, K = {K:g} N/m: "
            + ", ".join(f"{m} {found[m].fun:.6g}" for m in runs))
    cli.check_reported(reported, "networks")  # exit 1, nothing written: no optimum to compare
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
    files.write_csv(frame[cols], out / "networks.csv", index=False,
                    float_format=figures.CSV_FLOAT_FORMAT)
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


def within(nets, texts):
    """The structures of ``nets`` that ``texts`` name, with every structure of ``nets``
    they contain as special cases (recursively): ``--search N --network TEXT``."""
    by_key = {canonical(n): n for n in nets}
    todo = []
    for t in texts:
        key = canonical(parse(t))
        if key not in by_key:
            raise cli.UsageError(f"--network {t!r} is not one of the valid structures of "
                                 "--search (at most that many elements, a damper and a "
                                 "spring path)")
        todo.append(key)
    keep = set()
    while todo:
        key = todo.pop()
        if key in keep:
            continue
        keep.add(key)
        todo += [c.key for c in special_cases(by_key[key]) if c.key in by_key]
    return [n for n in nets if canonical(n) in keep]


def search(args, argv, settings, stiffness, cars, t_all):
    """``--search N``: optimise every structure by size (multi-start), check the nested
    rule, rank by the objective."""
    # ---- setup ----
    nets, counts = candidates(args.search)
    if args.networks:
        nets = within(nets, args.networks)
    dask = check_dask(args)  # before anything is written
    check_named(args, nets, cars, stiffness, search=True)
    out = cli.output_dir(args.out, RESULTS)
    log = cli.progress(args.quiet)
    inputs = {
        "study": "networks.py", "argv": list(argv), "search": args.search,
        "counts": {str(n): c for n, c in counts.items()}, "static_stiffness": list(stiffness),
        "vehicles": {c.name: c.body for c in cars}, "rolloff": list(args.rolloff),
        "objective": args.objective, "constraints": [c.label for c in args.constraints]
        or "sws_rms <= the passive optimum's", "evaluator": args.evaluator,
        "method": "IPOPT from every start (design.optimize.multistart), the best run, "
                  "feasible first",
        "box": f"each element within {SPAN:g} either side of its kind's scale (K, "
               "sqrt(K ms), ms), log scale; a spring beside the solved one below "
               "(1 - 1/SPAN) K, one in series above (1 + 1/SPAN) K",
        "starts": "the optimum of every contained structure embedded (dropped elements "
                  "at the box's ends), the kinds' scales, the optima of seeded ES runs, and "
                  "seeded random points",
        "random_starts": settings["random"], "es_starts": settings["es_starts"],
        "es": {k: settings[k] for k in ("max_generations", "mu", "lam", "sigma0")},
        "seed": args.seed, "nested_tol": NESTED_TOL,
        "road": {"class": args.road_class, "speed": args.speed, "f0": args.f0},
        "versions": report.versions()}
    inputs["networks"] = [n.text for n in nets] if args.networks else "every structure"
    if hasattr(args, "x0"):  # the kinds' scales start replaced where a structure has them
        inputs["x0"] = dict(args.x0)
    report.write_json(out / "networks_search_inputs.json", inputs)
    log(f"networks.py: searching {len(nets)} networks of 2..{args.search} elements")

    # ---- optimise ----
    rows, skipped, timing = [], [], {}
    with dask_client(args.workers, args.scheduler) if dask else nullcontext() as client:
        _search_all(args, nets, settings, stiffness, cars, client, rows, skipped, timing, log)
    frame = pd.DataFrame(rows)
    # ---- check: no structure worse than one it contains, every limit confirmed ----
    labels = frame["vehicle"] + ", " + frame["network"]
    worse = bound_violations(frame["objective"], frame["nested_bound"], sense="<=",
                             tol=NESTED_TOL, labels=labels)
    unconfirmed = frame[frame["nested_violation"]]
    pairs = int(frame["nested_bound"].notna().sum())
    violations = len(worse) + len(unconfirmed)
    log(f"networks.py: nested check: {violations} violations among {pairs} structures with "
        f"a special case ({int((frame['method'] == 'limit').sum())} at a limit)")
    if len(unconfirmed):
        raise BoundViolated(
            f"{len(unconfirmed)} structure(s) worse than a structure they contain, whose "
            f"limit the box neither approaches within {LIMIT_GAP:g} nor falls towards, an "
            "optimiser's failure (or a singular limit), not a result: " + "; ".join(f"{r.vehicle}, {r.network} {r.own_objective:.10g} "
                                         f"vs {r.nested_bound:.10g} ({r.nested_from}, closest "
                                         f"{r.limit_gap:.2e})" for r in unconfirmed.itertuples()))
    check_bound(frame["objective"], frame["nested_bound"], "the optimum of a network it "
                "contains", sense="<=", tol=NESTED_TOL, labels=labels)
    elements = sorted({n for t in frame["network"] for n in parse(t).names})
    first = ["vehicle", "rolloff", "static_stiffness", "rank", "network", "structure",
             "n_elements", "method", "start", "runs", "objective", "improvement", "feasible",
             "max_violation", "limit", "own_objective", "nested_bound", "nested_from",
             "limit_gap"]
    cols = first + [c for c in CRITERIA if c in frame] + elements + ["nfev", "nit", "success"]
    files.write_csv(frame[cols], out / "networks_search.csv", index=False,
                    float_format=figures.CSV_FLOAT_FORMAT)
    files.write_csv(pd.DataFrame(skipped, columns=["vehicle", "rolloff", "static_stiffness",
                                                   "network", "reason"]),
                    out / "networks_search_skipped.csv", index=False)
    timing["total_seconds"] = time.perf_counter() - t_all
    report.write_json(out / "networks_search_timing.json", timing)

    # ---- report ----
    print(f"structure search, 2..{args.search} elements: "
          + ", ".join(f"N = {n}: {c['valid']} valid of {c['structures']}"
                      for n, c in counts.items()) + f"; {len(skipped)} refused; nested "
          f"check: 0 violations among {pairs} structures with a special case, "
          f"{int((frame['method'] == 'limit').sum())} with a limit as their optimum")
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


def _search_all(args, nets, settings, stiffness, cars, client, rows, skipped, timing, log):
    """Every structure of ``nets`` optimised per vehicle, roll-off and static stiffness,
    by size (each size's structures on Dask when ``client``), ranked; fills ``rows``,
    ``skipped`` and ``timing``."""
    sizes = sorted({len(n.elements) for n in nets})
    for car in cars:
        for fr in args.rolloff:
            for K in stiffness:
                t0 = time.perf_counter()
                base, _ = problem_for(args, parse(PASSIVE), car, K, fr, settings, search=True,
                                      constraints=() if not args.constraints else None)
                physical, _ = problem_for(args, parse(PASSIVE), car, K, fr, settings,
                                          constraints=() if not args.constraints else None)
                ref = _multistart(base, [], settings, args.seed, physical)
                limit = tuple(args.constraints) or (
                    Constraint("sws_rms", "<=", float(ref.criteria["sws_rms"])),)
                here, known = [], {}
                task = (args, car, K, fr, settings, limit)
                for n in sizes:
                    texts = [net.text for net in nets if len(net.elements) == n]
                    done = ([optimise_structure(t, *task, known) for t in texts]
                            if client is None else
                            client.gather(client.map(optimise_structure, texts,
                                                     *([x] * len(texts) for x in task),
                                                     [known] * len(texts))))
                    for kind, row in done:
                        if kind == "refused":
                            skipped.append(row)
                            continue
                        row["improvement"] = (ref.fun - row["objective"]) / ref.fun
                        if row["feasible"]:
                            known[row["structure"]] = dict(row)
                        row.pop("_values")
                        here.append(row)
                here.sort(key=lambda r: (not r["feasible"], r["objective"], r["n_elements"]))
                for i, r in enumerate(here):
                    r["rank"] = i + 1
                rows += here
                timing[f"{car.name}|{fr:g}|{K:g}"] = time.perf_counter() - t0
                log(f"networks.py: {car.name}, roll-off {fr:g} Hz, K = {K:g} N/m: "
                    f"{len(here)} networks in {timing[f'{car.name}|{fr:g}|{K:g}']:.1f} s")


def embedded_starts(net, problem, known):
    """The optimum of every structure ``net`` contains as a special case, embedded:
    its elements at the optimum's values, the dropped ones at the box's end (pulled in
    a decade at a time, up to :data:`PULL` decades, until the stationary evaluator
    accepts the car, then out again by bisection of that decade,
    :data:`PULL_BISECTIONS` times, to the evaluator's edge). ``known``: ``{key: row}``
    of the smaller structures' optima.

    Returns
    -------
    list of dict
        ``label``, ``x`` (the design), ``objective`` (the evaluated objective at ``x``,
        inf if refused), ``path`` (the objectives of the evaluable designs of the
        pull, in the order they approach the limit), ``bound`` (the contained
        optimum), ``row`` (its row) and ``case``
        (:class:`models.network.SpecialCase`), best contained first.
    """
    out = []
    for case in special_cases(net):
        if case.key not in known:
            continue
        T = known[case.key]
        x = dict(zip(problem.variables, problem.x0))
        limits = {s: lim for s, lim in case.limits.items() if s in x}
        for t, s in case.names.items():
            if s in x:
                x[s] = T["_values"][t]
                if x[s] in (0.0, math.inf):  # the contained optimum is a limit itself
                    limits[s] = "zero" if x[s] == 0 else "infinity"
        lo, hi = problem.bounds[:, 0], problem.bounds[:, 1]
        U = problem.to_unit(np.clip([x[v] for v in problem.variables], lo, hi))

        def pulled(m):  # the design m decades in from the box's end
            Ui = U.copy()
            for s, lim in limits.items():
                j = problem.variables.index(s)
                decades = math.log10(hi[j] / lo[j])
                Ui[j] = m / decades if lim == "zero" else 1 - m / decades
            return problem.from_unit(Ui)

        frame = problem.evaluate(np.array([pulled(m) for m in range(PULL + 1)]))
        good = frame["failure"].to_numpy() == ""
        # (m, objective) of the designs the evaluator accepts
        seen = [(m, float(frame["objective"].iloc[m])) for m in range(PULL + 1) if good[m]]
        if seen and seen[0][0] > 0:
            # the evaluator's edge lies inside the decade before the first accepted
            # one: bisect it, so that the closest approach is not up to a decade short
            out_m, in_m = seen[0][0] - 1, seen[0][0]
            for _ in range(PULL_BISECTIONS):
                m = (out_m + in_m) / 2
                f = problem.evaluate(np.array([pulled(m)]))
                if f["failure"].iloc[0] == "":
                    in_m = m
                    seen.append((m, float(f["objective"].iloc[0])))
                else:
                    out_m = m
        seen.sort()
        m_close = seen[0][0] if seen else 0
        path = np.array([v for _, v in seen])[::-1]  # evaluable, towards the limit
        label = f"{T['network']} ({', '.join(f'{s} -> ' + ('0' if v == 'zero' else 'inf') for s, v in case.limits.items())})"
        out.append({"label": label, "x": pulled(m_close), "case": case, "row": T,
                    "bound": float(T["objective"]), "path": path,
                    "objective": seen[0][1] if seen else math.inf})
    return sorted(out, key=lambda e: e["bound"])


def _multistart(problem, starts, settings, seed, physical=None):
    """IPOPT from the embedded optima, the kinds' scales, the global stage's optima
    and the random starts (each start also a candidate itself). The global stage
    (:data:`ES_STARTS`): ``settings["es_starts"]`` seeded ES runs in ``physical``
    (the same problem in the study's physical box, linear, inside the log box),
    each polished by IPOPT there; IPOPT in the log box moves in decades and from a
    narrow valley (an inerter and a spring in parallel tuned to the wheel hop) can
    step out of it to the box's refused corner, where in the physical box it
    converges."""
    stage = []
    for i in range(settings.get("es_starts", 0) if physical is not None else 0):
        e = optimise(physical, "es", settings, seed + i)
        r = optimise(physical, "ipopt", settings, seed, e.x)
        stage += [(f"es {i}", e.x), (f"es {i} + ipopt", r.x)]
    return multistart(problem, [*((e["label"], e["x"]) for e in starts),
                                ("scales", problem.x0), *stage],
                      random=settings["random"], seed=seed, method="ipopt", keep_starts=True)


def optimise_structure(text, args, car, K, rolloff, settings, limit, known):
    """One structure of the search: its optimum at static stiffness ``K`` under
    ``limit``, given the optima ``known`` of the smaller structures (``{key: row}``);
    ``("row", row)``, or ``("refused", why)`` for a network the builder refuses. A
    function of picklable arguments, so that a Dask worker can run it.

    The best design of the multi-start rule, unless a structure it contains does
    better by more than :data:`NESTED_TOL`: then the structure's optimum is that
    limit (``method`` ``"limit"``, the dropped elements 0 or inf, the contained
    optimum's criteria), which its designs approach but the box (where the
    evaluator trusts the car) does not reach; ``limit_gap`` says how close the box
    came. ``nested_violation``: the contained optimum does better, yet the box's
    closest approach to it is not within :data:`LIMIT_GAP` of it and the objective
    does not fall towards it over the decades the evaluator accepts: the limit is
    not confirmed (an optimiser's failure, or a singular limit).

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
    known : dict
    """
    net = parse(text)
    try:
        problem, static = problem_for(args, net, car, K, rolloff, settings, limit, search=True)
        embedded = embedded_starts(net, problem, known)
        physical, _ = problem_for(args, net, car, K, rolloff, settings, limit)
        r = _multistart(problem, embedded, settings, args.seed, physical)
    except ValueError as err:
        return "refused", {"vehicle": car.name, "rolloff": rolloff, "static_stiffness": K,
                           "network": net.text, "reason": cli.one_line(err)}
    row = row_of(problem, r, net, static, car, K, rolloff)
    row.update(method=r.method, start=r.start, runs=len(r.runs), structure=canonical(net),
               n_elements=len(net.elements), feasible=bool(r.feasible),
               limit="; ".join(c.label for c in limit), own_objective=row["objective"],
               nested_bound=math.nan, nested_from="", limit_gap=math.nan,
               nested_violation=False)
    if embedded:
        e = embedded[0]  # the best contained optimum
        row.update(nested_bound=e["bound"], nested_from=e["row"]["network"])
        beaten = not r.feasible or r.fun > e["bound"] * (1 + NESTED_TOL)
        if beaten:
            same = [d for d in embedded if d["bound"] == e["bound"]]
            gap = min(d["objective"] for d in same) / e["bound"] - 1
            # confirmed: the box comes within LIMIT_GAP of the limit, or the objective
            # falls towards it over every decade the evaluator accepts
            trend = any(len(d["path"]) >= 2 and (np.diff(d["path"]) < 0).all()
                        and d["path"][-1] >= e["bound"] * (1 - NESTED_TOL) for d in same)
            T, case = e["row"], e["case"]
            values = {s: (0.0 if case.limits[s] == "zero" else math.inf) for s in case.limits}
            values.update({s: T["_values"][t] for t, s in case.names.items()})
            row.update({c: T[c] for c in CRITERIA if c in T})
            row.update({n: values.get(n, math.nan) for n in net.names})
            row.update(method="limit", start=e["label"], objective=T["objective"],
                       feasible=True, max_violation=T["max_violation"], limit_gap=gap,
                       nested_violation=not (gap <= LIMIT_GAP or trend))
    row["_values"] = {n: row[n] for n in net.names}
    return "row", row


main = cli.entry(build_parser, run)
"""``main(argv=None)``: run the command line ``argv``; return the exit code."""

if __name__ == "__main__":
    sys.exit(main())
