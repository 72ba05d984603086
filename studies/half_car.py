"""The half car: struts designed for pitch and the wheelbase, Olley's rule, and preview.

On a half car (``--vehicle``, a key of :data:`models.vehicles.HALF_CARS`; the
``compact`` car by default) on the ISO 8608 random road with a white road
velocity (class D at 20 m/s), every system is judged by the paper's cost on a
half car, ``J = 0.5 ACC + 0.45 DTL + 0.05 SWS`` with ACC the ISO 2631-1
vibration total value of the driver's seat (vertical :math:`W_k` and pitch
:math:`W_e` times 0.40 m/rad, ``av_rms``), DTL and SWS the RMS over both
axles, normalised by the vehicle's passive half car (J = 1), on the exact
stationary criteria with the rear road delayed by L/V
(:class:`design.evaluate.delayed.DelayedStationary`). Every design keeps
(``--constraint``; by default) the travel and the unweighted total value
(the force level) of the reference car, the limits under which the LQ
limits are computed, so that every row can be placed against them.

Rows of ``half_car.csv``:

* ``reference``: the passive half car at the vehicle's reference struts;
* ``quarter_optimal``: each axle's strut (``--front``, ``--rear``)
  optimised on its own quarter car (the corner mass, wheel and tyre; the
  quarter car's cost normalised by that corner's reference, at its travel
  and unweighted acceleration), then placed on the half car;
* ``half_optimal_es``, ``half_optimal_ipopt``: the same struts optimised on
  the half car (the ES and IPOPT, cross-checked: ``agreement``);
* ``pi_half``: the PI loop (skyhook realisation) at each axle on the
  corner's reference twin network, its gains designed on the half car;
* ``lq_no_memory``: the LQ controller of the fully active half car that
  keeps no record of the road (each wheel's road a surprise): a controller,
  not a limit;
* ``lq_wheelbase``: the limit of any causal half car: the rear axle knows the
  road the front wheel met (wheelbase preview,
  :func:`design.optimize.preview.preview_limit`); every causal row must be
  at or above it (checked by :func:`design.optimize.verify.check_bound`: the
  study refuses to write a contradiction);
* ``lq_lookahead``: with the road known ``--preview`` s ahead (one row per
  time, by default those of :data:`TABLE_PREVIEW`; ``half_car_preview.csv``
  has every time of :data:`PREVIEW` and the quarter car's, the front
  corner, against its passive quarter car): the limit of that preview, at
  most the wheelbase-preview limit and non-increasing in the preview time
  (checked).

``--front`` and ``--rear`` take a strut name or a network in the text form of
:mod:`models.network` (``"k | c - b"``): the networks study's at the corner's static
stiffness ``k1`` (its first spring on a spring path solved from it, the other elements
free in that study's box from its start,
:func:`design.problem.network_box.network_for`), designed like the other struts; a network
the half car cannot take (a floating chain) is refused, naming the axle.

With ``--front semi_active`` or ``--rear semi_active`` (opt-in: the default
run does not simulate), the semi-active damper (:mod:`models.semi_active`, the
law ``--law``; with ``--semi-network TEXT --semi-damper NAME`` a network whose damper
``NAME`` is the valve, :func:`models.semi_active.semi_active_network`) at those axles,
the other axle the corner's passive strut (the stationary rows then have the passive
strut at a semi-active axle):

* ``semi_active_es``: the law's gains per axle by the ES in the time domain
  (:func:`design.optimize.semi_active.semi_active_problem` on a half car:
  ``--road-seeds`` roads of ``--horizon`` s after ``--warmup``, each from the
  companion's exact delayed start, the cost normalised by the passive half car
  on the same roads, at the reference car's travel and unweighted total value
  on those roads; ``--bounds`` and ``--x0`` of its gains with the axle's suffix,
  ``--free`` strut parameters freed at each semi-active axle), its cost on
  ``--held-out`` unseen roads (seeds 101, ...);
  it is causal, so at or above the wheelbase-preview limit within three
  standard errors of its roads (checked);
* ``half_car_semi_active_smooth.csv``: the gradient cross-check of the
  semi-active quarter-car study, IPOPT on the smoothed law (single shooting,
  sharpness ``--sharpness`` increasing) from the ES optimum on one road of
  ``--smooth-horizon`` s, the exact law's cost at each smoothed optimum
  against the ES optimum
  (:func:`design.optimize.semi_active.sharpness_continuation`).

``ratio_to_limit`` is each row's cost over the limit with the preview it uses
(``limit``: the look-ahead time, s, 0 for the wheelbase-preview limit): a
causal row over the wheelbase-preview limit, a look-ahead limit 1.

Olley's flat-ride rule (the front softer than the rear, so that the body
pitches less when the rear wheel meets the front's bump): the body
frequencies of each corner :math:`\\sqrt{k/m_i}/2\\pi` of the passive designs,
their ratio front/rear, for the half-car optimum at ``--speeds`` (the
wheelbase delay L/v changes with the speed) and for the quarter-car
optimum, in ``half_car_olley.csv``.

Outputs in ``--out`` (default ``results/``): ``half_car.csv``,
``half_car_preview.csv``, ``half_car_olley.csv``, ``half_car_preview.png``
(J against the preview time, with the passive, PI and limit rows; its data in
``half_car_preview.csv``), ``half_car.png`` (the rows' costs) with
``half_car_bars.csv``, ``half_car_inputs.json``, ``half_car_timing.json`` and
``half_car.html`` (the one-page report).

Examples, from the project root::

    python studies/half_car.py
    python studies/half_car.py --vehicle suv --front twin --rear twin
    python studies/half_car.py --preview 0 0.1 0.3 --speeds 15 25
    python studies/half_car.py --quick --out quick_results
    python studies/half_car.py --front semi_active --law hybrid
    python studies/half_car.py --front "k | c - b" --rear "k | c"

Bad arguments give a one-line error on stderr and exit code 2.
"""

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from design.study import cli, design_flags, figures, html, report
from design.study.timing import split_times

from design.optimize import agreement, best_result, minimize
from design.optimize import preview as pv
from design.optimize.limits import passive_reference
from design.optimize.semi_active import (WARMUP, half_car_design, held_out,
                                         semi_active_problem, sharpness_continuation)
from design.optimize.verify import check_bound
from design.paper import PI_BOUNDS, RANDOM, WEIGHTS
from design.problem import StationaryProblem
from design.problem.problem import Constraint
from models import active_pi, passive, twin
from models.half_car import half_car, strut_for
from models.laws import LAWS
from models.network import parse
from models.road import RandomRoad
from models.vehicles import HALF_CARS, half_car_vehicle
from design.problem.network_box import network_for

RESULTS = Path(__file__).resolve().parents[1] / "results"
"""The default output folder, ``results/`` of the project."""

VARIABLES = {"passive": ("c1", "k1"), "twin": ("c1", "k1", "c2", "k2"), "active": ("kp", "ki")}
"""The designed parameters of each strut the study takes (the PI loop's gains on the
corner's reference twin network)."""

PREVIEW = (0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.8)
"""Default look-ahead preview times, s: the curve to where it saturates (0.8 s)."""

TABLE_PREVIEW = (0.05, 0.1, 0.2, 0.4, 0.8)
"""The default times that also get an ``lq_lookahead`` row in the table (a user's
``--preview`` times all do)."""

ES = {"max_generations": 60, "mu": 4, "lam": 24, "sigma0": 0.2}
QUICK = {"max_generations": 3, "mu": 2, "lam": 6, "preview": (0.0, 0.1), "speeds": (),
         "max_iter": 3}
"""``--quick``: a smoke run (a test runs it): a short ES, two preview times, no speed
series, the LQ limits without the force limit (at the regularisation 1e-4)."""

SEMI = {"law": "skyhook", "horizon": 10.0, "road_seeds": 4, "warmup": WARMUP, "held_out": 4,
        "sharpness": (3.0, 10.0, 30.0, 100.0), "smooth_horizon": 3.0, "smooth_iter": 25}
SEMI_QUICK = {"horizon": 1.0, "road_seeds": 2, "warmup": 0.5, "held_out": 2,
              "sharpness": (30.0,), "smooth_horizon": 0.5, "smooth_iter": 3}
"""The semi-active rows (``--front``/``--rear semi_active``): time-domain roads, the
warm-up and the cross-check of the semi-active quarter-car study; ``--quick`` values."""
LAW_NAMES = tuple(n for n, law in LAWS.items() if law.gains)
"""The laws ``--law`` takes: those with gains to design (``constant``: the passive damper
with ``c`` in the damper's range)."""

COLOURS = {"reference": "#999999", "quarter_optimal": "#8fb3d9",
           "half_optimal_es": figures.COLOURS["passive"],
           "half_optimal_ipopt": figures.COLOURS["passive"],
           "pi_half": figures.COLOURS["active"], "lq_no_memory": "#9ccf9c",
           "lq_wheelbase": "#2a8a3a", "lq_lookahead": "#1f5e28",
           "semi_active_es": "#b5651d"}


def build_parser():
    """The command-line parser."""
    p = cli.Parser(prog="half_car.py", description=__doc__.splitlines()[0])
    g = p.add_argument_group("vehicle, struts and road")
    cli.flag(g, "--vehicle", f"here a half car: {', '.join(HALF_CARS)}; default compact",
             default=argparse.SUPPRESS)
    cli.flag(g, "--front", "default passive")
    cli.flag(g, "--rear", "default: the front's")
    cli.add_random_road(g, start=False)  # stationary criteria only
    g.add_argument("--speeds", type=cli.positive_float, nargs="+", default=None,
                   metavar="V", help="speeds of Olley's series, m/s (default 10 20 30; "
                                     "--quick none)")
    g = p.add_argument_group("semi-active axles (--front/--rear semi_active; time domain)")
    g.add_argument("--law", choices=LAW_NAMES, metavar="NAME",
                   help=f"the law at each semi-active axle, its gains designed: "
                        f"{', '.join(LAW_NAMES)}; default {SEMI['law']}")
    cli.flag(g, "--free")
    cli.flag(g, "--semi-network", "; the stationary rows keep the corner's passive strut")
    cli.flag(g, "--semi-damper")
    cli.add_training_roads(g, SEMI, SEMI_QUICK)
    g.add_argument("--sharpness", nargs="+", type=cli.positive_float, metavar="B",
                   help="sharpness of the smoothed law of the IPOPT cross-check, increasing "
                        f"(default {' '.join(map(str, SEMI['sharpness']))}, --quick "
                        f"{' '.join(map(str, SEMI_QUICK['sharpness']))})")
    g.add_argument("--smooth-horizon", type=cli.positive_float, metavar="S",
                   help=f"measured horizon of the cross-check's road, s (default "
                        f"{SEMI['smooth_horizon']:g}, --quick {SEMI_QUICK['smooth_horizon']:g})")
    g = p.add_argument_group("goal")
    design_flags.add(g, box="the wide box scaled by each corner's reference strut (a "
                            "network's elements: the networks study's; the semi-active gains "
                            "and --free: the semi-active problem's, names with the axle's "
                            "suffix _f, _r)")
    cli.flag(g, "--preview", f"default {' '.join(map(str, PREVIEW))}; --quick 0 0.1")
    g = p.add_argument_group("optimisers")
    cli.flag(g, "--max-generations", f"default {ES['max_generations']}, --quick "
                                     f"{QUICK['max_generations']}")
    cli.add_es(g, ES["mu"], ES["lam"], ES["sigma0"], quick=QUICK)
    cli.flag(g, "--max-iter", "default: IPOPT's")
    g = p.add_argument_group("output")
    cli.add_output(g)
    cli.flag(g, "--quick", "a short ES, two preview times, no speed series, the LQ "
                           "limits without the force limit")
    return p


def _bounds(corner, kind, tag):
    """The wide box scaled by the corner's reference strut, the PI box by its mass."""
    sc = {"c": corner.c1 / 1000.0, "k": corner.k1 / 15000.0}
    box = {n: (lo * sc[n[0]], hi * sc[n[0]]) for n, (lo, hi) in design_flags.WIDE_BOUNDS.items()}
    box["kp"] = (PI_BOUNDS["kp"][0], PI_BOUNDS["kp"][1] * corner.ms / 300.0)
    box["ki"] = (PI_BOUNDS["ki"][0], PI_BOUNDS["ki"][1] * corner.c1 / 1000.0)
    return {f"{n}{tag}": box[n] for n in VARIABLES[kind]}


def _quarter(kind, corner):
    """The quarter car of a strut on an axle's corner and the box of its design variables
    (a network: at the corner's static stiffness ``k1``, its free elements' box and start
    the networks study's, :func:`design.problem.network_box.network_for`)."""
    if kind not in VARIABLES:
        model, _, box = network_for(parse(kind), corner, corner.k1)
        return model, box
    return {"passive": lambda: passive(corner.passive()), "twin": lambda: twin(corner.twin()),
            "active": lambda: active_pi("skyhook", defaults=corner.active())}[kind](), \
        _bounds(corner, kind, "")


def _kind(args, which, corner):
    """The strut of an axle (``semi_active``: its passive strut), its quarter car and box."""
    kind = getattr(args, which) or (args.front if which == "rear" else None) or "passive"
    if kind == "semi_active":  # the stationary rows: its passive strut (the constant law)
        kind = "passive"
    if kind == "hydropneumatic":
        raise cli.UsageError(f"--{which} {kind}: this study designs {', '.join(VARIABLES)} "
                             "struts and networks on exact stationary criteria (the "
                             "hydro-pneumatic strut is nonlinear: simulate it with the "
                             "time-domain problems)")
    try:
        q, box = _quarter(kind, corner)
        strut_for(q, corner)  # a network the half car can take
    except ValueError as exc:
        raise cli.UsageError(f"--{which} {kind!r}: {exc}") from None
    return kind, q, box


def _evaluate(problem, x):
    """The exact criteria of one design, a Series."""
    return problem.evaluate(np.asarray(x, float)[None, :]).iloc[0]


ROW_COLUMNS = ("av_rms", "acc_wk_rms", "pitch_we_rms", "dtl_rms", "sws_rms",
               "av_unweighted_rms", "dtl_f_rms", "dtl_r_rms", "travel_f_rms", "travel_r_rms")


def _row(system, fr, method, design=None, **extra):
    row = {"system": system, "method": method, "cost": float(fr["cost"])}
    row.update({k: float(fr[k]) for k in ROW_COLUMNS})
    row["max_violation"] = float(fr.get("max_violation", 0.0))
    row["design"] = "" if design is None else " ".join(f"{k}={v:.6g}" for k, v in design.items())
    return {**row, **extra}


def _lq_row(system, lim, **extra):
    r = lim.best.rms
    row = {"system": system, "method": "riccati", "cost": float(lim.cost),
           "av_rms": r["av_rms"], "acc_wk_rms": r["seat_acc_wk_rms"],
           "pitch_we_rms": r["pitch_we_rms"], "dtl_rms": r["dtl_rms"], "sws_rms": r["sws_rms"],
           "av_unweighted_rms": r["av_unweighted_rms"], "dtl_f_rms": r["dtl_f_rms"],
           "dtl_r_rms": r["dtl_r_rms"], "travel_f_rms": r["sws_f_rms"],
           "travel_r_rms": r["sws_r_rms"], "max_violation": 0.0, "design": ""}
    return {**row, **extra}


def _semi_axles(args):
    """The axles given ``semi_active`` (``--rear`` defaults to ``--front``); the flags of
    the semi-active rows refused without one."""
    raw = {"front": args.front or "passive", "rear": args.rear or args.front or "passive"}
    axles = tuple(ax for ax in ("front", "rear") if raw[ax] == "semi_active")
    others = {ax: k for ax, k in raw.items() if ax not in axles}
    if axles and any(k != "passive" for k in others.values()):
        ax, k = next((a, k) for a, k in others.items() if k != "passive")
        raise cli.UsageError(f"--{ax} {k} with a semi-active {'rear' if ax == 'front' else 'front'}"
                             f" axle: the semi-active half car keeps the corner's passive strut "
                             f"at the other axle; give --{ax} passive or semi_active")
    given = [f"--{n.replace('_', '-')}" for n in SEMI if getattr(args, n, None) is not None]
    given += ["--free"] * bool(args.free)
    given += [f for f in ("--semi-network", "--semi-damper")
              if getattr(args, f[2:].replace("-", "_")) is not None]
    if given and not axles:
        raise cli.UsageError(f"{' '.join(given)}: for the semi-active rows; give --front or "
                             "--rear semi_active")
    return axles


def _semi_settings(args, quick, road):
    """The settings of the semi-active rows from the flags (:data:`SEMI`)."""
    pick = cli.flag_or(args, SEMI, SEMI_QUICK)
    s = {n: pick(n) for n in SEMI if n != "smooth_iter"}
    s["sharpness"] = [float(b) for b in s["sharpness"]]
    s["smooth_iter"] = args.max_iter if args.max_iter is not None else \
        (SEMI_QUICK if quick else SEMI)["smooth_iter"]
    if s["sharpness"] != sorted(s["sharpness"]):
        raise cli.UsageError(f"--sharpness {' '.join(map(str, s['sharpness']))}: give them "
                             "increasing")
    for n in ("horizon", "warmup", "smooth_horizon"):
        if s[n] > 0:
            cli.samples(s[n], RANDOM.dt, f"--{n.replace('_', '-')}")
    s["scenario"] = {"class": road.road_class, "speed": road.speed, "f0": road.f0,
                     "dt": RANDOM.dt, "training_seeds": list(range(1, s["road_seeds"] + 1)),
                     "held_out_seeds": list(range(101, 101 + s["held_out"]))}
    return s


def _semi_active(s, design, axles, v, weights, objective, args, es, log):
    """The ES row of the semi-active axles on held-out roads and the IPOPT cross-check
    on one road (the semi-active quarter-car study's wiring, on the half car; ``design``:
    ``free``, ``bounds`` and ``x0`` of its variables, from the flags)."""
    sc = s["scenario"]
    base = RANDOM.replace(road_class=sc["class"], speed=sc["speed"], f0=sc["f0"],
                          seeds=tuple(sc["training_seeds"]), horizon=s["horizon"])
    kw = dict(warmup=s["warmup"], weights=weights, axles=axles, **design)
    seen = semi_active_problem(s["law"], v, base, **kw).reference
    constraints = list(args.constraints) or [  # the reference car's, on the training roads
        Constraint(k, "<=", float(np.mean([r[k] for r in seen])))
        for k in ("sws_rms", "av_unweighted_rms")]
    pb = semi_active_problem(s["law"], v, base, objective=objective, constraints=constraints,
                             **kw)
    r = cli.check_optimum(minimize(pb, "es", x0=pb.x0, **es),
                          f"the ES on the semi-active {s['law']} half car", feasible=False)
    ho = held_out(pb, r.x, sc["held_out_seeds"])
    n = len(ho["held_out"])
    row = _row("semi_active_es", {**ho["criteria"], "cost": ho["held_out_mean"],
                                  "max_violation": r.max_violation},
               f"es (time domain, {s['law']}, held-out roads)", r.design,
               cost_train=r.fun, cost_stderr=ho["held_out_std"] / np.sqrt(n)
               if n > 1 else 0.0)
    log(f"half_car.py: semi-active {s['law']} ({', '.join(axles)}): J {r.fun:.6f} (train), "
        f"{ho['held_out_mean']:.6f} (held out)")
    exact = semi_active_problem(s["law"], v, base.replace(seeds=(1,),
                                                          horizon=s["smooth_horizon"]), **kw)
    r1 = minimize(exact, "es", **es)
    smooth = sharpness_continuation(exact, s["sharpness"], x0=r1.x, es=r1,
                                    max_iter=s["smooth_iter"])
    smooth.insert(0, "law", s["law"])
    smooth.insert(1, "es_cost", r1.fun)
    log(f"half_car.py: smoothed {s['law']}: exact cost at the largest sharpness "
        f"{smooth['cost_exact'].iloc[-1]:.6f} vs the ES {r1.fun:.6f}")
    return row, smooth


def _frequencies(design, v):
    """Body frequency of each corner from the passive springs, Hz, and the ratio."""
    ff = np.sqrt(design["k1_f"] / v.corner_mass("front")) / (2 * np.pi)
    fr = np.sqrt(design["k1_r"] / v.corner_mass("rear")) / (2 * np.pi)
    return ff, fr, ff / fr


def run(args, argv):
    t0 = time.perf_counter()
    # ---- setup ----
    name = getattr(args, "vehicle", "compact")
    if name not in HALF_CARS:
        raise cli.UsageError(f"--vehicle {name}: no half car of that name; choose from "
                             f"{', '.join(HALF_CARS)}")
    v = half_car_vehicle(name)
    semi_axles = _semi_axles(args)
    corners = {ax: v.corner(ax) for ax in ("front", "rear")}
    axle = {ax: _kind(args, ax, corners[ax]) for ax in ("front", "rear")}
    front, rear = axle["front"][0], axle["rear"][0]
    road = RandomRoad(args.road_class, args.speed, f0=args.f0)
    if road.f0 != 0:
        raise cli.UsageError(f"--f0 {road.f0:g}: the LQ limits need a white road velocity "
                             "(f0 = 0)")
    quick = getattr(args, "quick", False)
    pick = cli.flag_or(args, {**ES, "preview": PREVIEW, "speeds": (10.0, 20.0, 30.0),
                              "max_iter": None}, QUICK)
    previews = tuple(sorted(set(float(t) for t in pick("preview"))))
    if any(t < 0 for t in previews):
        raise cli.UsageError(f"--preview {previews}: a preview time is >= 0 s")
    speeds = tuple(pick("speeds"))
    es = {"max_generations": pick("max_generations"), "mu": pick("mu"), "lam": pick("lam"),
          "sigma0": args.sigma0, "seed": args.seed}
    cli.check_es(es["mu"], es["lam"], es["sigma0"])
    ipopt = {} if pick("max_iter") is None else {"max_iter": pick("max_iter")}
    weights = replace(WEIGHTS, measure="av")
    out = cli.output_dir(args.out, RESULTS)
    log = cli.progress(args.quiet)
    ref_car = half_car("passive", vehicle=v)
    # the struts of the stationary rows and the semi-active axles' design, every
    # --bounds and --x0 checked against one of them before any work
    tag = {"front": "_f", "rear": "_r"}
    car = half_car(axle["front"][1], axle["rear"][1], vehicle=v)
    variables = tuple(f"{n}{tag[ax]}" for ax in ("front", "rear") for n in axle[ax][2])
    box = {f"{n}{tag[ax]}": b for ax in ("front", "rear") for n, b in axle[ax][2].items()}
    semi = _semi_settings(args, quick, road) if semi_axles else None
    semi_box, design = {}, None
    if semi is not None:  # the law's gains and --free, their box and start
        strut = cli.semi_strut(args)   # --semi-network, --semi-damper: at each semi axle
        _, semi_params, semi_box, semi_vars = half_car_design(semi["law"], v, args.free,
                                                              axles=semi_axles, **strut)
        semi_box = design_flags.bounds_from(args, semi_vars, semi_params, semi_box, variables)
        design = {"free": list(args.free), "bounds": semi_box,
                  "x0": design_flags.start_from(args, semi_box, variables), **strut}
    bounds = design_flags.bounds_from(args, variables, car.defaults, box, tuple(semi_box))
    x0 = design_flags.start_from(args, bounds, tuple(semi_box))  # --x0: the ES start
    ref = pv.half_car_reference(v, road)
    sws_max, acc_max = ref["sws_rms"], ref["acc_rms"]
    default_goal = [Constraint("sws_rms", "<=", sws_max)] + (
        [] if quick else [Constraint("av_unweighted_rms", "<=", acc_max)])
    constraints = tuple(args.constraints) or tuple(default_goal)
    objective = args.objective
    inputs = {"study": "half_car.py", "argv": list(argv), "vehicle": v.as_dict(),
              "front": front, "rear": rear,
              "road": {"class": road.road_class, "speed": road.speed, "f0": road.f0},
              "delay": v.wheelbase / road.speed, "weights": {
                  "acc": weights.acc, "dtl": weights.dtl, "sws": weights.sws,
                  "measure": weights.measure}, "objective": objective,
              "constraints": [c.label for c in constraints], "preview": list(previews),
              "speeds": list(speeds), "es": es, "ipopt": ipopt,
              "lq_limits": {"sws_max": sws_max, "acc_max": None if quick else acc_max},
              "reference": ref, "evaluator": "exact stationary, rear road delayed by L/v "
              "(DelayedStationary); IPOPT on the Pade approximation (order 10), every design "
              "re-evaluated exactly", "versions": report.versions()}
    if semi is not None:  # the design flags where given
        given = {n for n, *_ in args.bounds or []}
        inputs["semi_active"] = {"axles": list(semi_axles), **semi, **{k: x for k, x in (
            ("free", design["free"]), ("x0", design["x0"]),
            ("network", design.get("network")), ("damper", design.get("damper")),
            ("bounds", {n: b for n, b in semi_box.items() if n in given})) if x}}
    report.write_json(out / "half_car_inputs.json", inputs)
    timing = {}

    def problem(car, variables, bounds, speed_road=road):
        pr = StationaryProblem(car, speed_road, variables=variables, bounds=bounds,
                               weights=weights, reference=ref_car, objective=objective,
                               constraints=constraints)
        return pr

    # ---- design ----
    rows = []
    half = problem(car, variables, bounds)
    rows.append(_row("reference", _evaluate(problem(ref_car, ("c1_f",), {
        "c1_f": _bounds(corners["front"], "passive", "_f")["c1_f"]}), [v.c_f]), "", None))
    # each axle on its own quarter car
    t = time.perf_counter()
    quarter_x, quarter_cost = {}, {}
    for ax in ("front", "rear"):
        c, (_, q, qbox) = corners[ax], axle[ax]
        qref = passive_reference(c, road)
        qp = StationaryProblem(q, road, variables=tuple(qbox), bounds=qbox,
                               weights=WEIGHTS, reference=passive(), reference_params=c.passive(),
                               constraints=[("sws_rms", "<=", qref["sws_rms"])]
                               + ([] if quick else [("acc_rms", "<=", qref["acc_rms"])]))
        r = minimize(qp, "ipopt", **ipopt)
        quarter_x[ax] = r.design
        quarter_cost[ax] = float(_evaluate(qp, r.x)["cost"])
        log(f"half_car.py: {ax} axle optimised on its quarter car (J {quarter_cost[ax]:.6f})")
    xq = np.array([quarter_x[ax][n] for ax in ("front", "rear") for n in axle[ax][2]])
    xq = np.clip(xq, half.bounds[:, 0], half.bounds[:, 1])
    rows.append(_row("quarter_optimal", _evaluate(half, xq), "ipopt (quarter cars)",
                     half.design(xq)))
    timing["quarter_seconds"] = time.perf_counter() - t
    # on the half car: the ES and IPOPT
    t = time.perf_counter()
    r_es = minimize(half, "es", x0=[x0.get(n, x) for n, x in zip(variables, xq)], **es)
    log(f"half_car.py: ES on the half car (J {r_es.fun:.6f})")
    r_ip = minimize(half, "ipopt", x0=r_es.x, **ipopt)
    log(f"half_car.py: IPOPT on the half car (J {r_ip.fun:.6f})")
    verdict = agreement(half, r_es, r_ip)
    rows.append(_row("half_optimal_es", _evaluate(half, r_es.x), "es", r_es.design))
    rows.append(_row("half_optimal_ipopt", _evaluate(half, r_ip.x), "ipopt", r_ip.design))
    timing["half_seconds"] = time.perf_counter() - t
    # the PI loop at each axle, gains on the half car
    t = time.perf_counter()
    pi_car = half_car(_quarter("active", corners["front"])[0],
                      _quarter("active", corners["rear"])[0], vehicle=v)
    pi_vars = ("kp_f", "ki_f", "kp_r", "ki_r")
    pi_bounds = {**_bounds(corners["front"], "active", "_f"),
                 **_bounds(corners["rear"], "active", "_r")}
    pi = problem(pi_car, pi_vars, pi_bounds)
    x_pi = np.array([0.0, corners["front"].c1, 0.0, corners["rear"].c1])
    r_pi_es = minimize(pi, "es", x0=np.clip(x_pi, pi.bounds[:, 0], pi.bounds[:, 1]), **es)
    r_pi = minimize(pi, "ipopt", x0=r_pi_es.x, **ipopt)
    best_pi = best_result((r_pi_es, r_pi))
    rows.append(_row("pi_half", _evaluate(pi, best_pi.x), best_pi["method"], best_pi.design))
    timing["pi_seconds"] = time.perf_counter() - t
    log(f"half_car.py: PI gains on the half car (J {best_pi.fun:.6f})")
    # ---- the semi-active axles (time domain) ----
    smooth = None
    if semi is not None:
        t = time.perf_counter()
        row, smooth = _semi_active(semi, design, semi_axles, v, weights, objective, args,
                                   es, log)
        rows.append(row)
        timing["semi_active_seconds"] = time.perf_counter() - t
    # ---- limits ----
    t = time.perf_counter()
    lim_kw = dict(sws_max=sws_max, acc_max=None if quick else acc_max)
    none = pv.preview_limit(v, road, weights, 0.0, mode="none", **lim_kw)
    wheelbase = pv.preview_limit(v, road, weights, 0.0, mode="wheelbase", **lim_kw)
    rows.append(_lq_row("lq_no_memory", none))
    rows.append(_lq_row("lq_wheelbase", wheelbase))
    log(f"half_car.py: LQ no road memory {none.cost:.6f}, wheelbase preview "
        f"{wheelbase.cost:.6f}")
    curve = []
    qc = corners["front"]
    qref = passive_reference(qc, road)
    q_kw = dict(sws_max=qref["sws_rms"], acc_max=None if quick else qref["acc_rms"])
    for tp in previews:
        h = wheelbase if tp == 0 else pv.preview_limit(v, road, weights, tp, **lim_kw)
        qlim = pv.preview_limit(qc, road, WEIGHTS, tp, **q_kw)
        if tp > 0 and (args.preview is not None or quick or tp in TABLE_PREVIEW):
            rows.append(_lq_row("lq_lookahead", h, preview=tp))
        curve.append({"preview": tp, "half_car_limit": h.cost, "quarter_car_limit": qlim.cost,
                      "half_car_rear_dtl_rms": h.best.rms["dtl_r_rms"]})
        log(f"half_car.py: preview {tp:g} s: half car {h.cost:.6f}, quarter car "
            f"{qlim.cost:.6f}")
    timing["limits_seconds"] = time.perf_counter() - t
    # ---- Olley ----
    t = time.perf_counter()
    olley = []
    if front == rear == "passive":
        for label, x in (("quarter_optimal", xq), ("half_optimal", r_ip.x)):
            ff, fr, ratio = _frequencies(half.design(x), v)
            olley.append({"design": label, "speed": road.speed, "front_hz": ff, "rear_hz": fr,
                          "front_over_rear": ratio})
        for speed in speeds:
            if speed == road.speed:
                continue
            rd = RandomRoad(args.road_class, speed)
            pr = problem(car, variables, bounds, rd)
            rs = minimize(pr, "es", x0=r_ip.x, **es)
            ri = minimize(pr, "ipopt", x0=rs.x, **ipopt)
            best = best_result((rs, ri))
            ff, fr, ratio = _frequencies(pr.design(best.x), v)
            olley.append({"design": "half_optimal", "speed": speed, "front_hz": ff,
                          "rear_hz": fr, "front_over_rear": ratio})
            log(f"half_car.py: Olley at {speed:g} m/s: front/rear {ratio:.4f}")
    timing["olley_seconds"] = time.perf_counter() - t
    # ---- report ----
    frame = pd.DataFrame(rows)
    if "preview" not in frame:  # no look-ahead row (--preview 0)
        frame["preview"] = np.nan
    # each row against the limit with the preview it uses: a causal row against the
    # wheelbase-preview limit, a look-ahead limit is its own preview's limit
    ahead = (frame["system"] == "lq_lookahead").to_numpy()
    frame["limit"] = np.where(ahead, frame.get("preview", np.nan), 0.0)
    frame["ratio_to_limit"] = frame["cost"] / np.where(ahead, frame["cost"], wheelbase.cost)
    tol = 1e-6
    q_limit = curve[0]["quarter_car_limit"]  # the front corner at zero preview
    simulated = (frame["system"] == "semi_active_es").to_numpy()
    if objective == "cost" and not args.constraints:  # the limits' own constraints
        causal = frame[~ahead & ~simulated & (frame["system"] != "lq_wheelbase")
                       & (frame["max_violation"] <= tol)]
        check_bound(causal["cost"], wheelbase.cost,
                    f"the wheelbase-preview limit {wheelbase.cost:.10g}", tol=tol,
                    labels=causal["system"])
        # more of the road known: a limit no higher (each time of the curve and the next,
        # both cars)
        for car in ("half_car_limit", "quarter_car_limit"):
            J = [c[car] for c in curve]
            check_bound(J[1:], J[:-1], "the limit with less preview", sense="<=", tol=tol,
                        labels=[f"{car}, look-ahead {c['preview']:g} s" for c in curve[1:]])
        for _, r in frame[simulated].iterrows():  # simulated: within its roads' error
            check_bound([r["cost"]], wheelbase.cost, f"the wheelbase-preview limit "
                        f"{wheelbase.cost:.10g}", labels=[r["system"]],
                        tol=max(tol, 3 * r["cost_stderr"] / wheelbase.cost))
        if front != "active":  # a passive strut or network
            check_bound([quarter_cost["front"]], q_limit,
                        f"the front quarter car's limit {q_limit:.10g}", tol=tol,
                        labels=[f"the front quarter car's {front} optimum"])
    frame.insert(1, "vehicle", v.name)
    frame.to_csv(out / "half_car.csv", index=False, float_format=figures.CSV_FLOAT_FORMAT)
    curve = pd.DataFrame(curve)
    for name in ("half_optimal_ipopt", "pi_half", "quarter_optimal"):
        curve[name] = float(frame.loc[frame["system"] == name, "cost"].iloc[0])
    curve["quarter_car_front_optimal"] = quarter_cost["front"]  # on its own quarter car
    curve.to_csv(out / "half_car_preview.csv", index=False,
                 float_format=figures.CSV_FLOAT_FORMAT)
    pd.DataFrame(olley, columns=["design", "speed", "front_hz", "rear_hz",
                                 "front_over_rear"]).to_csv(
        out / "half_car_olley.csv", index=False, float_format=figures.CSV_FLOAT_FORMAT)
    if smooth is not None:
        split_times(smooth, timing, "semi_active_smooth").to_csv(
            out / "half_car_semi_active_smooth.csv", index=False,
            float_format=figures.CSV_FLOAT_FORMAT)
    _figures(frame, curve, none.cost, v, road, out)
    timing["total_seconds"] = time.perf_counter() - t0
    report.write_json(out / "half_car_timing.json", timing)
    html.write(out, "half_car")
    show = frame[["system", "cost", "av_rms", "dtl_rms", "sws_rms", "ratio_to_limit"]]
    print(show.to_string(index=False, float_format=lambda f: f"{f:.6g}"))
    print(verdict["verdict"])
    for o in olley:
        print(f"Olley, {o['design']} at {o['speed']:g} m/s: front {o['front_hz']:.3f} Hz, rear "
              f"{o['rear_hz']:.3f} Hz, front/rear {o['front_over_rear']:.3f}")
    print(f"wrote {out / 'half_car.csv'}, half_car_preview.csv, half_car_olley.csv, "
          f"half_car.png, half_car_preview.png, half_car.html ({timing['total_seconds']:.1f} s)")
    return 0


def _figures(frame, curve, no_memory, v, road, out):
    """``half_car.png`` (the rows' costs) and ``half_car_preview.png`` (J against preview)."""
    fig, axes = figures.new_figure(width=8.5, row_height=3.4, title=(
        f"Half car {v.name}: passive-normalised cost (ACC the seat's ISO 2631-1 total value), "
        f"class {road.road_class} at {road.speed:g} m/s"))
    ax = axes[0, 0]
    labels = [s if s != "lq_lookahead" else f"lq {p:g} s ahead"
              for s, p in zip(frame["system"], frame.get("preview", [np.nan] * len(frame)))]
    x = np.arange(len(frame))
    ax.bar(x, frame["cost"], color=[COLOURS[s] for s in frame["system"]], width=0.7)
    for xi, c in zip(x, frame["cost"]):
        ax.annotate(f"{c:.4f}", (xi, c), ha="center", va="bottom", fontsize="x-small")
    ax.set_xticks(x)
    ax.set_xticklabels([lab.replace("_", "\n") for lab in labels], fontsize="x-small")
    ax.set_ylim(0, 1.2 * frame["cost"].max())
    figures.finish(ax, ylabel="cost J (passive half car = 1), -", legend=False)
    figures.save(fig, out / "half_car.png")
    frame[["system", "cost"]].to_csv(out / "half_car_bars.csv", index=False,
                                     float_format=figures.CSV_FLOAT_FORMAT)
    fig, axes = figures.new_figure(width=7.5, row_height=3.6, title=(
        f"The limit with preview: half car {v.name} and its front corner as a quarter car"))
    ax = axes[0, 0]
    ax.plot(curve["preview"], curve["half_car_limit"], "o-", color=COLOURS["lq_lookahead"],
            label="half car limit (look-ahead; 0: wheelbase preview)")
    ax.plot(curve["preview"], curve["quarter_car_limit"], "s--", color="#2a6fb0",
            label="quarter car limit (front corner, its passive = 1)")
    ax.axhline(no_memory, color=COLOURS["lq_no_memory"], ls=":",
               label="half car LQ without road memory")
    ax.axhline(curve["half_optimal_ipopt"].iloc[0], color=COLOURS["half_optimal_ipopt"],
               label="half car, optimised struts")
    ax.axhline(curve["pi_half"].iloc[0], color=COLOURS["pi_half"], label="half car, PI")
    ax.axhline(curve["quarter_car_front_optimal"].iloc[0], color="#2a6fb0", lw=0.8,
               label="quarter car (front corner), optimised struts")
    figures.finish(ax, xlabel="preview time t_p, s", ylabel="cost J, -", loc="center right")
    figures.save(fig, out / "half_car_preview.png")


main = cli.entry(build_parser, run)
"""``main(argv=None)``: run the command line ``argv``; return the exit code."""

if __name__ == "__main__":
    sys.exit(main())
