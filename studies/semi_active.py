"""Semi-active suspension: each law optimised, placed between the passive car, the clairvoyant bound and the active limit.

On one vehicle (``--vehicle``) the continuously variable damper
(:mod:`models.semi_active`: spring ``k1`` in parallel with a damper whose
coefficient follows the law's command within ``[c_min, c_max]`` through the
valve's lag; with ``--semi-network TEXT --semi-damper NAME`` a network strut whose
damper ``NAME`` is the valve, :func:`models.semi_active.semi_active_network`) runs each
law of ``--laws`` (:mod:`models.laws`). For each:

* **design**: the evolution strategy on the law's gains (and ``--free``
  strut parameters) on ``--road-seeds`` random roads of ``--horizon`` s, each
  after a warm-up (``--warmup``) from the stationary start of the car at mid
  range (:mod:`design.optimize.semi_active`); the cost normalised by the
  vehicle's reference passive car; by default under the limit's conditions,
  the reference car's RMS travel and RMS unweighted acceleration on the
  training roads (``--constraint`` replaces them). A law without gains (``skyhook_onoff``,
  ``add``, ``clipped_optimal``) is evaluated at the damper's range unless
  ``--free`` frees some of it;
* **held-out roads**: the design's cost on ``--held-out`` unseen seeds
  (101, 102, ...) against the seed-to-seed spread of the training ones; the
  table reports the held-out values;
* **the passive optimum**: the constant law, ``c`` free in ``[c_min, c_max]``;
* **the active references**: the LQ limit of :mod:`design.optimize.limits`
  (stationary, exact, and simulated on the held-out roads, its controller
  :func:`models.active.lq_active`) and a realisable PI loop (20 Hz lag, 5 ms
  Pade delay, delay margin >= 5 ms; gains by the ES on the stationary cost,
  on the vehicle's reference twin strut);
* **the clairvoyant bound** (:mod:`design.optimize.clairvoyant`) on one road
  (``--clairvoyant-seed``, ``--clairvoyant-horizon`` after ``--clairvoyant-warmup``): the
  commanded coefficient as a free trajectory, IPOPT on the multiple-shooting
  problem (``--shooting`` intervals, 1: single shooting), from the best law's
  command. Every law evaluated from the bound's start on that road must come
  out at or above it (checked: a contradiction is refused, exit 1,
  :func:`design.optimize.verify.check_bound`), and the
  bound's command re-simulated must give its cost. Its scaling with the
  horizon (and one multiple-shooting transcription) goes to
  ``semi_active_clairvoyant.csv``;
* **smoothing**: IPOPT on the smoothed laws of ``--continuation`` (a smooth
  clip and switches of sharpness ``--sharpness``), single shooting, on one
  road of ``--smooth-horizon``, against the ES optimum of the exact law on
  that road (``semi_active_smooth.csv``);
* **the valve and the range**: the best law re-optimised with a ``--slow-valve``
  bandwidth, and with ``c_min`` and ``c_max`` free (half to twice their values);
* **the start**: the bias of 2 s windows by start and warm-up
  (``semi_active_start.csv``, :func:`design.optimize.semi_active.start_bias`).

Outputs (``--out``): ``semi_active.csv`` (one row per system: J on the
training and held-out roads, ACC Wk and unweighted, DTL, SWS, dissipated
power, the fractions of the time at ``c_min`` / ``c_max``, the improvement
over the passive optimum, the share of the passive-to-LQ gap closed, J on the
bound's road), ``semi_active_costs.png`` (J per system; on the bound's road,
every law and the bound), ``semi_active_trace.png`` (c(t) of the best law and of the
bound), their data CSVs, the tables above, ``semi_active_inputs.json``,
``semi_active_timing.json`` and ``semi_active.html``.

Examples, from the project root::

    python studies/semi_active.py --vehicle compact
    python studies/semi_active.py --laws skyhook sh_add --road-seeds 2 --quick

Bad arguments give a one-line error on stderr and exit code 2.
"""

from dataclasses import replace
import math
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from design.evaluate.margins import LoopMargins
from design.evaluate.shooting import MultipleShooting
from design.evaluate.start import StationaryStart, start_normals
from design.optimize import minimize
from design.optimize.clairvoyant import (clairvoyant_bound, clairvoyant_model,
                                         clairvoyant_start, law_start)
from design.optimize.limits import passive_reference
from design.optimize.semi_active import (FREE, WARMUP, held_out, law_for, lq_controller,
                                         semi_active_problem, semi_active_strut,
                                         sharpness_continuation, start_bias, warmed)
from design.optimize.verify import check_bound
from design.paper import PI_BOUNDS, WEIGHTS
from design.problem.problem import Constraint, StationaryProblem
from design.problem.scenario import Scenario
from design.study import cli, figures, html, report
from design.study.timing import split_times
from models import active_pi
from models.active import lq_active
from models.laws import LAWS

RESULTS = Path(__file__).resolve().parents[1] / "results"
"""The default folder, ``results/`` of the project."""

NAMES = tuple(n for n in LAWS if n != "constant") + ("clipped_optimal",)
"""The laws the study can run (the constant law is the passive row)."""

DEFAULTS = {"horizon": 10.0, "dt": 1e-3, "road_seeds": 4, "held_out": 6, "max_generations": 40,
            "mu": 4, "lam": 24, "warmup": WARMUP, "clairvoyant_horizon": 2.0,
            "clairvoyant_warmup": 1.0, "shooting": 1, "max_iter": 150, "smooth_horizon": 3.0,
            "pi_generations": 15, "bias_seeds": 30, "limit_search": True, "smooth_iter": 25}
QUICK = {"horizon": 1.0, "road_seeds": 2, "held_out": 2, "max_generations": 2, "mu": 2,
         "lam": 6, "warmup": 0.5, "clairvoyant_horizon": 0.25, "clairvoyant_warmup": 0.25,
         "max_iter": 30, "smooth_iter": 4, "smooth_horizon": 0.5, "pi_generations": 0,
         "bias_seeds": 3, "limit_search": False}
"""``--quick``: seconds, not results (the LQ design at unit normalised weights stands in
for the limit, no search over the weights; the PI loop's integral gain is the critical
damping, not tuned)."""
SHARPNESS = (3.0, 10.0, 30.0, 100.0)
PI_ACTUATOR = {"bandwidth": 20.0, "delay": 0.005, "pade_order": 6, "min_delay_margin": 0.005}
"""The realisable PI loop of the limits study."""
REPORTED = ("acc_wk_rms", "acc_rms", "dtl_rms", "sws_rms", "power_diss_mean", "at_c_min_mean",
            "at_c_max_mean")


def build_parser():
    """The command-line parser."""
    p = cli.Parser(prog="semi_active.py", description=__doc__.splitlines()[0])
    g = p.add_argument_group("vehicle, damper and laws")
    cli.add_vehicle(g)
    g.add_argument("--laws", nargs="+", choices=NAMES, default=list(NAMES), metavar="NAME",
                   help=f"the laws: {', '.join(NAMES)}")
    g.add_argument("--c-min", type=cli.positive_float, metavar="NSM",
                   help="damper's softest coefficient, N s/m (default 0.1 of the critical "
                        "damping 2 sqrt(k1 ms))")
    g.add_argument("--c-max", type=cli.positive_float, metavar="NSM",
                   help="damper's hardest coefficient, N s/m (default 0.8 of it)")
    g.add_argument("--valve-bandwidth", type=cli.positive_float, default=20.0, metavar="HZ",
                   help="corner of the valve's first-order lag, Hz")
    g.add_argument("--slow-valve", type=cli.positive_float, default=5.0, metavar="HZ",
                   help="the best law again with this valve bandwidth, Hz (what the bandwidth "
                        "costs)")
    cli.flag(g, "--free")
    cli.flag(g, "--semi-network", "; the stationary start's bias and the realisable PI loop "
                                  "keep the plain strut")
    cli.flag(g, "--semi-damper")
    g = p.add_argument_group("roads")
    cli.add_random_road(g)
    cli.flag(g, "--acc")
    cli.add_training_roads(g, DEFAULTS, QUICK)
    cli.flag(g, "--dt", default=DEFAULTS["dt"])
    g = p.add_argument_group("design")
    from design.study import design_flags
    design_flags.add(g, box="the law's gains scaled to the vehicle")
    cli.flag(g, "--max-generations", f"default {DEFAULTS['max_generations']}, --quick "
                                     f"{QUICK['max_generations']}")
    cli.add_es(g, DEFAULTS["mu"], DEFAULTS["lam"], 0.3, quick=QUICK)
    g = p.add_argument_group("clairvoyant bound and smoothing (IPOPT)")
    g.add_argument("--clairvoyant-seed", type=cli.nonnegative_int, default=1, metavar="S",
                   help="the road of the bound")
    g.add_argument("--clairvoyant-horizon", type=cli.positive_float, metavar="S",
                   help=f"measured horizon of the bound, s (default "
                        f"{DEFAULTS['clairvoyant_horizon']:g}, --quick {QUICK['clairvoyant_horizon']:g})")
    g.add_argument("--clairvoyant-warmup", type=cli.nonnegative_float, metavar="S",
                   help=f"its warm-up, s (default {DEFAULTS['clairvoyant_warmup']:g})")
    cli.flag(g, "--shooting", "of the bound (1: single shooting); default 1")
    cli.flag(g, "--max-iter", f"of the bound and of each smoothed law; default "
                              f"{DEFAULTS['max_iter']} and {DEFAULTS['smooth_iter']}, --quick "
                              f"{QUICK['max_iter']} and {QUICK['smooth_iter']}")
    g.add_argument("--continuation", nargs="*", choices=NAMES, default=["skyhook", "sh_add"],
                   metavar="NAME", help="laws of the sharpness continuation (none: skip)")
    g.add_argument("--sharpness", nargs="+", type=cli.positive_float, default=list(SHARPNESS),
                   metavar="B", help="sharpness of the smoothed laws, increasing")
    g.add_argument("--smooth-horizon", type=cli.positive_float, metavar="S",
                   help=f"measured horizon of the continuation's road, s (default "
                        f"{DEFAULTS['smooth_horizon']:g})")
    g = p.add_argument_group("output")
    cli.add_output(g)
    cli.flag(g, "--quick", "seconds: two short roads, a few generations and iterations")
    return p


def _settings(args):
    """The study's settings from the flags, ``--quick`` and the defaults."""
    pick = cli.flag_or(args, DEFAULTS, QUICK)
    s = {k: pick(k) for k in ("horizon", "dt", "road_seeds", "held_out", "max_generations",
                              "mu", "lam", "warmup", "clairvoyant_horizon", "clairvoyant_warmup",
                              "shooting", "max_iter", "smooth_horizon")}
    s.update({k: (QUICK if args.quick else DEFAULTS)[k]
              for k in ("pi_generations", "bias_seeds", "limit_search", "smooth_iter")})
    if args.max_iter is not None:
        s["smooth_iter"] = s["max_iter"]
    cli.check_es(s["mu"], s["lam"], args.sigma0)
    if list(args.sharpness) != sorted(args.sharpness):
        raise cli.UsageError(f"--sharpness {' '.join(map(str, args.sharpness))}: give them "
                             "increasing")
    for name in ("horizon", "warmup", "clairvoyant_horizon", "clairvoyant_warmup", "smooth_horizon"):
        if s[name] > 0:
            cli.samples(s[name], s["dt"], f"--{name.replace('_', '-')}")
    n = cli.samples(s["clairvoyant_horizon"] + s["clairvoyant_warmup"], s["dt"], "--clairvoyant-horizon")
    cli.check_shooting(n, s["shooting"], " of the bound's road")
    return s


def _cost_on(problem, model, p, fast=None):
    """Mean cost and criteria of a fixed design of ``model`` on ``problem``'s roads (with
    the substeps the fixed step needs for it: the PI loop's Pade delay is fast);
    ``fast=False``: CasADi's virtual machine (short roads: no compilation)."""
    from design.evaluate.shooting import UnstableStep
    opts = {} if fast is None else {"fast": fast, "jit": fast}
    ev = MultipleShooting(model, problem.evaluator.n, problem.evaluator.dt, **opts)
    try:
        ev.check_stable(p)
    except UnstableStep as exc:
        ev = MultipleShooting(model, problem.evaluator.n, problem.evaluator.dt, M=exc.stable_M,
                              **opts)
    road = problem.scenario.road_model()
    start = StationaryStart(ev.model, road)
    costs, crits = [], []
    for r, (q, ref) in enumerate(zip(problem.roads, problem.reference)):
        x0 = start.sample(p, start_normals(problem.scenario.seeds[r], 1 + ev.model.nx))
        c = ev.criteria(q, p, window=problem.window, X0=x0[None])
        costs.append(problem.cost_from(c, ref))
        crits.append(c)
    mean = {k: float(np.mean([c[k] for c in crits])) for k in crits[0]}
    return float(np.mean(costs)), mean


def _pi_design(v, road, weights, constraints, settings, seed):
    """The realisable PI loop tuned by the ES on the stationary cost: ``(model, p, J)``."""
    loop = {k: PI_ACTUATOR[k] for k in ("bandwidth", "delay", "pade_order")}
    model = active_pi("skyhook", **loop)
    cons = list(constraints) + [Constraint("delay_margin", ">=", PI_ACTUATOR["min_delay_margin"])]
    bounds = {"kp": (PI_BOUNDS["kp"][0], PI_BOUNDS["kp"][1] * v.ms / 300.0),
              "ki": (PI_BOUNDS["ki"][0], PI_BOUNDS["ki"][1] * v.c1 / 1000.0)}
    problem = StationaryProblem(model, road, variables=("kp", "ki"), params=v.active(kp=0.0),
                                bounds=bounds, constraints=cons, margins=LoopMargins(**loop),
                                reference=_passive(), reference_params=v.passive(),
                                weights=weights)
    if not settings["pi_generations"]:  # --quick: a skyhook gain, not tuned
        x = np.array([0.0, min(2 * math.sqrt(v.k1 * v.ms), bounds["ki"][1])])
        j = float(problem(x[None])[0])
        es = type("Untuned", (), {"design": problem.design(x), "fun": j, "nit": 0})()
    else:
        es = minimize(problem, "es", max_generations=settings["pi_generations"],
                      mu=settings["mu"], lam=settings["lam"], seed=seed)
    return model, model.p(v.active(**es.design)), es


def _passive():
    from models import passive
    return passive()


def _row(system, train_j, held, crit, optimiser, design, bound_j=np.nan, stationary=np.nan):
    row = {"system": system, "cost_train": train_j, "cost": held["held_out_mean"]
           if isinstance(held, dict) else held, "cost_std": held.get("held_out_std", np.nan)
           if isinstance(held, dict) else np.nan, "cost_stationary": stationary}
    row.update({k: crit.get(k, np.nan) for k in REPORTED})
    row.update(cost_clairvoyant_road=bound_j, optimiser=optimiser,
               design=" ".join(f"{k}={v:.6g}" for k, v in design.items()),
               held_out_within=held.get("within", np.nan) if isinstance(held, dict) else np.nan)
    return row


def run(args, argv):
    t0 = time.perf_counter()
    # ---- setup ----
    s = _settings(args)
    v = cli.vehicle_of(args)
    strut = cli.semi_strut(args)   # --semi-network, --semi-damper: the strut of every law
    # --x0: a gain of a law of the run or a freed strut value, finite (checked against
    # the box of each law it sets below, before any work)
    x0 = cli.check_x0(getattr(args, "x0", []), dict.fromkeys(
        {*FREE, *(g for n in ("constant", *args.laws) if n in LAWS for g in LAWS[n].gains),
         *(semi_active_strut(LAWS["constant"], v, **strut)[2] if strut else ())},
        (-math.inf, math.inf)))
    log = cli.progress(args.quiet)
    weights = replace(WEIGHTS, measure=args.acc)
    base = Scenario("random", road_class=args.road_class, speed=args.speed, f0=args.f0,
                    seeds=tuple(range(1, s["road_seeds"] + 1)), horizon=s["horizon"],
                    dt=s["dt"], start=args.start)
    base.replace(seeds=tuple(range(101, 101 + s["held_out"])))  # the held-out roads' size
    road = base.road_model()
    if road.f0 != 0 and "clipped_optimal" in args.laws:
        raise cli.UsageError(f"--f0 {road.f0:g}: clipped_optimal and the LQ limit need a white "
                             "road velocity (f0 = 0); drop clipped_optimal or --f0")
    ref = passive_reference(v, road) if road.f0 == 0 else None
    values = {"bandwidth": args.valve_bandwidth}
    values.update({k: getattr(args, k) for k in ("c_min", "c_max") if getattr(args, k)})
    # the limit's conditions on the training roads: the reference car's RMS travel and
    # unweighted acceleration there (its own values on the same roads, so it is feasible)
    seen = semi_active_problem("constant", v, base, values=values, weights=weights,
                               warmup=s["warmup"], **strut).reference
    constraints = list(args.constraints) if args.constraints else [
        Constraint(k, "<=", float(np.mean([r[k] for r in seen]))) for k in ("sws_rms", "acc_rms")]
    held_seeds = tuple(range(101, 101 + s["held_out"]))
    es_kw = {"max_generations": s["max_generations"], "mu": s["mu"], "lam": s["lam"],
             "sigma0": args.sigma0, "seed": args.seed}
    kw = {"objective": args.objective or "cost", "constraints": constraints}
    problem_of = lambda law, sc=base, more=None, **extra: semi_active_problem(
        law, v, sc, free=extra.pop("free", args.free), values={**values, **(more or {})},
        weights=weights,
        warmup=extra.pop("warmup", s["warmup"]),
        bounds={n: (lo, hi) for n, lo, hi in args.bounds}, x0=x0, **strut, **{**kw, **extra})
    probe = problem_of("skyhook")      # checks the damper range and the bounds before any work
    for name in [n for n in args.laws if x0 and n != "skyhook" and LAWS.get(n) is not None
                 and set(x0) & {*LAWS[n].gains, *args.free}]:
        problem_of(LAWS[name])         # and --x0 against the box of each law it sets
    damper = {k: getattr(probe.params, k) for k in ("k1", "kstatic", "c_min", "c_max",
                                                    "bandwidth") if k in probe.params.names()}
    out = cli.output_dir(args.out, RESULTS)
    report.write_json(out / "semi_active_inputs.json", {
        "study": "semi_active.py", "argv": list(argv), "vehicle": v.as_dict(),
        "road": {"class": road.road_class, "speed": road.speed, "f0": road.f0},
        "weights": {"acc": weights.acc, "dtl": weights.dtl, "sws": weights.sws,
                    "measure": weights.measure},
        "constraints": [c.label for c in constraints], "damper": damper, "laws": args.laws,
        "free": args.free, "settings": s, "es": es_kw, "training_seeds": list(base.seeds),
        "held_out_seeds": list(held_seeds), "start": probe.start,
        "pi_actuator": PI_ACTUATOR, "sharpness": list(args.sharpness),
        "continuation": list(args.continuation), "versions": report.versions(),
        **({"x0": x0} if x0 else {}),
        **({"semi_network": strut["network"], "semi_damper": strut["damper"]} if strut else {})})
    timing = {}
    # ---- laws ----
    rows, designs, problems = [], {}, {}
    for name in ["constant"] + list(args.laws):
        t = time.perf_counter()
        law = law_for(name, v, road if road.f0 == 0 else None, weights, s["limit_search"])
        gainless = not law.gains and not args.free
        pb = problem_of(law, variables=("c_max",) if gainless else None)
        if gainless:
            x, how = pb.x0, "none (no gains)"
            fun = float(pb(x[None])[0])
        else:
            es = cli.check_optimum(minimize(pb, "es", **es_kw), f"the ES on law {name}",
                                   feasible=False)
            x, how, fun = es.x, f"es ({es.nit} generations)", es.fun
        ho = held_out(pb, x, held_seeds)
        system = "passive" if name == "constant" else name
        design = pb.design(x) if not gainless else {}
        rows.append(_row(system, fun, ho, ho["criteria"], how, design))
        rows[-1]["max_violation_train"] = float(pb.evaluate(x[None])["max_violation"].iloc[0])
        designs[system], problems[system] = x, pb
        timing[f"{system}_seconds"] = time.perf_counter() - t
        log(f"semi_active.py: {system}: J {fun:.5f} (train), {ho['held_out_mean']:.5f} "
            f"(held out), {how}")
    laws_only = [r for r in rows if r["system"] != "passive"]
    best = min(laws_only, key=lambda r: r["cost"])["system"] if laws_only else "passive"
    # ---- the valve's bandwidth ----
    if laws_only:
        t = time.perf_counter()
        law = problems[best].law
        slow = problem_of(law, more={"bandwidth": args.slow_valve},
                          variables=None if law.gains or args.free else ("c_max",))
        if law.gains or args.free:
            es = minimize(slow, "es", **es_kw)
            x_slow, how = es.x, f"es ({es.nit} generations)"
        else:
            x_slow, how = slow.x0, "none (no gains)"
        ho = held_out(slow, x_slow, held_seeds)
        rows.append(_row(f"{best} ({args.slow_valve:g} Hz valve)", float(slow(x_slow[None])[0]),
                         ho, ho["criteria"], how, slow.design(x_slow)))
        timing["slow_valve_seconds"] = time.perf_counter() - t
        # ---- the damper's range: the best law with c_min and c_max free too ----
        t = time.perf_counter()
        wide = problem_of(law, free=tuple(dict.fromkeys(("c_min", "c_max", *args.free))))
        es = minimize(wide, "es", **es_kw)
        ho = held_out(wide, es.x, held_seeds)
        rows.append(_row(f"{best} (c_min, c_max free)", es.fun, ho, ho["criteria"],
                         f"es ({es.nit} generations)", wide.design(es.x)))
        timing["free_range_seconds"] = time.perf_counter() - t
    # ---- active references ----
    held_pb = held_out(problems["passive"], designs["passive"], held_seeds)["problem"]
    active = {}
    if ref is not None:
        t = time.perf_counter()
        lim = lq_controller(v, road, weights, s["limit_search"])
        lq_model = lq_active(lim.best.K, v.passive())
        vm = False if args.quick else None
        j_lq, crit = _cost_on(held_pb, lq_model, lq_model.p(), vm)
        rows.append(_row("lq_limit", np.nan, j_lq, crit, "riccati", {}, stationary=lim.cost))
        pi_model, p_pi, pi_es = _pi_design(v, road, weights, constraints, s, args.seed)
        j_pi, crit = _cost_on(held_pb, pi_model, p_pi, vm)
        active = {"lq_limit": (lq_model, lq_model.p()), "pi_realisable": (pi_model, p_pi)}
        rows.append(_row("pi_realisable", np.nan, j_pi, crit, f"es ({pi_es.nit} generations, "
                         "stationary)", pi_es.design, stationary=pi_es.fun))
        timing["active_seconds"] = time.perf_counter() - t
        log(f"semi_active.py: LQ limit {lim.cost:.5f} (stationary), {j_lq:.5f} (held out); "
            f"realisable PI {pi_es.fun:.5f}, {j_pi:.5f}")
    # ---- the clairvoyant bound ----
    t = time.perf_counter()
    pv = Scenario("random", road_class=args.road_class, speed=args.speed, f0=args.f0,
                  seeds=(args.clairvoyant_seed,), horizon=s["clairvoyant_horizon"], dt=s["dt"])
    bound_rows, trace, best_here = _clairvoyant(args, s, problem_of, problems, designs, best, pv,
                                            rows, log, active)
    timing["clairvoyant_seconds"] = time.perf_counter() - t
    # ---- smoothing ----
    t = time.perf_counter()
    smooth = []
    for name in [n for n in args.continuation if n in args.laws and LAWS.get(n) is not None
                 and LAWS[n].gains]:
        sc = base.replace(seeds=(1,), horizon=s["smooth_horizon"])
        exact = problem_of(LAWS[name], sc, constraints=[])
        es = minimize(exact, "es", **es_kw)
        frame = sharpness_continuation(exact, args.sharpness, x0=es.x, es=es,
                                       max_iter=s["smooth_iter"])
        frame.insert(0, "law", name)
        frame.insert(1, "es_cost", es.fun)
        smooth.append(frame)
        log(f"semi_active.py: smoothed {name}: cost at the largest sharpness "
            f"{frame['cost_exact'].iloc[-1]:.6f} vs ES {es.fun:.6f}")
    timing["smooth_seconds"] = time.perf_counter() - t
    # ---- the start ----
    t = time.perf_counter()
    bias = start_bias("skyhook", v, base, seeds=range(1, s["bias_seeds"] + 1),
                      measured=2.0 if not args.quick else 0.5,
                      warmups=(0.0, 0.5, 1.0, 2.0) if not args.quick else (0.0, 0.5),
                      lead_in=10.0 if not args.quick else 1.0)
    timing["start_seconds"] = time.perf_counter() - t
    # ---- report ----
    frame = pd.DataFrame(rows)
    passive_j = frame.loc[frame.system == "passive", "cost"].iloc[0]
    frame["improvement_pct"] = 100 * (1 - frame["cost"] / passive_j)
    lq_j = frame.loc[frame.system == "lq_limit", "cost"]
    frame["gap_share_pct"] = (100 * (passive_j - frame["cost"]) / (passive_j - lq_j.iloc[0])
                              if len(lq_j) and passive_j > lq_j.iloc[0] else np.nan)
    frame.insert(0, "vehicle", v.name)
    fmt = figures.CSV_FLOAT_FORMAT
    frame.to_csv(out / "semi_active.csv", index=False, float_format=fmt)
    split_times(pd.DataFrame(bound_rows), timing, "clairvoyant").to_csv(
        out / "semi_active_clairvoyant.csv", index=False, float_format=fmt)
    if smooth:
        split_times(pd.concat(smooth), timing, "smooth").to_csv(
            out / "semi_active_smooth.csv", index=False, float_format=fmt)
    bias.to_csv(out / "semi_active_start.csv", index=False, float_format=fmt)
    _figures(out, frame, trace, v, best_here, s["clairvoyant_warmup"])
    timing["total_seconds"] = time.perf_counter() - t0
    report.write_json(out / "semi_active_timing.json", timing)
    html.write(out, "semi_active")
    show = frame[["system", "cost", "cost_train", "cost_clairvoyant_road", "acc_wk_rms", "dtl_rms",
                  "sws_rms", "improvement_pct", "gap_share_pct"]]
    print(show.to_string(index=False, float_format=lambda f: f"{f:.5g}"))
    print(f"wrote {report.shown(out / 'semi_active.csv')} and the semi_active_* files "
          f"({timing['total_seconds']:.1f} s)")
    return 0


def _clairvoyant(args, s, problem_of, problems, designs, best, pv, rows, log, active):
    """The bound on its road, every law on it from the bound's start (and the
    active references from their own stationary starts, ``active``: ``{system: (model,
    p)}``), the scaling series; the rows of ``semi_active_clairvoyant.csv``, the trace and
    the best law on the bound's road (the bound's start)."""
    base = problems[best]
    values = {n: base.params.as_dict()[n] for n in base.law.gains} if base.law.gains else {}
    pb = problem_of(base.law, pv, more=values, warmup=s["clairvoyant_warmup"],
                    variables=None if base.law.gains else ("c_max",))
    x0 = clairvoyant_start(pb)
    law_cost, commands = {}, {}
    for system, x in designs.items():
        lp = problems[system]
        one = problem_of(lp.law, pv, more=dict(zip(lp.variables, x)), warmup=s["clairvoyant_warmup"],
                         variables=lp.variables)
        p = one.full(x[None])[0]
        run = one.evaluator.run(one.roads[0], p, window=one.window,
                                x0=law_start(one.evaluator.model, x0, p))
        law_cost[system] = one.cost_from(run.criteria, one.reference[0])
        commands[system] = run.history
    best = min((k for k in law_cost if k != "passive"), key=law_cost.get, default="passive")
    start = commands[best]["c_cmd"].to_numpy()   # the best law on this road
    bound = clairvoyant_bound(pb, N=s["shooting"], hold=1 if s["shooting"] == 1 else
                              pb.evaluator.n // s["shooting"], start_command=start,
                              max_iter=s["max_iter"])
    # the bound's controls are held over each sample, a law's command is not: the start
    # law's own cost and its command held measure what that representation costs
    hold_cost = max(0.0, bound.start_cost - law_cost[best])
    laws = {k: c for k, c in law_cost.items() if k not in active}
    check_bound(list(laws.values()), bound.cost - hold_cost,
                f"the clairvoyant bound {bound.cost:.10g} less the {hold_cost:.2g} of holding a "
                "command over each sample", tol=1e-12, labels=list(laws))
    if abs(bound.criteria["cost"] - bound.cost) > 1e-6 * bound.cost:
        raise cli.StudyError(f"the clairvoyant bound's command re-simulated costs "
                             f"{bound.criteria['cost']:.9g}, the NLP {bound.cost:.9g}")
    for name, (model, p) in active.items():   # causal: the LQ limit, the PI loop
        law_cost[name] = _cost_on(pb, model, p, False if args.quick else None)[0]
    for row in rows:
        row["cost_clairvoyant_road"] = law_cost.get(row["system"], np.nan)
    crit = bound.criteria
    rows.append({"system": "clairvoyant_bound", "cost_clairvoyant_road": bound.cost,
                 **{k: crit.get(k, np.nan) for k in REPORTED},
                 "optimiser": f"ipopt ({bound.iterations} iterations, {bound.status})",
                 "design": f"N={bound.N} hold={bound.hold}"})
    log(f"semi_active.py: clairvoyant bound {bound.cost:.5f} on seed {args.clairvoyant_seed} (best law "
        f"{best} {law_cost[best]:.5f}), {bound.iterations} iterations, {bound.seconds:.1f} s")
    if "lq_limit" in law_cost:
        side = "below" if bound.cost < law_cost["lq_limit"] else "above"
        log(f"semi_active.py: knowing the road, the semi-active bound lies {side} the active LQ "
            f"limit on this road ({bound.cost:.5f} vs {law_cost['lq_limit']:.5f})")
    series = [{"horizon": s["clairvoyant_horizon"], "N": bound.N, "hold": bound.hold,
               **bound.info, "iterations": bound.iterations, "seconds": bound.seconds,
               "seconds_per_iteration": bound.seconds / max(bound.iterations, 1),
               "cost_bound": bound.cost, "cost_start": bound.start_cost, "law": best,
               "cost_law": law_cost[best], "hold_cost": hold_cost, "status": bound.status}]
    horizons = [0.5 * s["clairvoyant_horizon"], 2 * s["clairvoyant_horizon"]] if not args.quick else []
    for h in horizons:
        sc = pv.replace(horizon=h)
        other = problem_of(base.law, sc, more=values, warmup=s["clairvoyant_warmup"],
                           variables=None if base.law.gains else ("c_max",))
        p = other.full(other.x0[None])[0]
        run = other.evaluator.run(other.roads[0], p, window=other.window,
                                  x0=law_start(other.evaluator.model, clairvoyant_start(other), p))
        j_law = other.cost_from(run.criteria, other.reference[0])
        for N, hold in ((1, 1),) + (((other.evaluator.n // 5, 5),) if h == horizons[0] else ()):
            b = clairvoyant_bound(other, N=N, hold=hold,
                                  start_command=run.history["c_cmd"].to_numpy(),
                                  max_iter=s["max_iter"])
            series.append({"horizon": h, "N": N, "hold": hold, **b.info,
                           "iterations": b.iterations, "seconds": b.seconds,
                           "seconds_per_iteration": b.seconds / max(b.iterations, 1),
                           "cost_bound": b.cost, "cost_start": b.start_cost,
                           "law": base.law.name, "cost_law": j_law, "status": b.status})
            log(f"semi_active.py: clairvoyant bound, {h:g} s, N = {N}: {b.cost:.5f} "
                f"({b.iterations} iterations, {b.seconds:.1f} s)")
    model = clairvoyant_model(pb)
    ev = MultipleShooting(model, pb.evaluator.n, pb.evaluator.dt)
    hist = ev.run(np.vstack([pb.roads[0][:ev.n], bound.command]), model.p(), x0=bound.x0).history
    law_hist = commands[best]
    trace = pd.DataFrame({"t": hist["t"], "c_bound": hist["c"], "c_cmd_bound": hist["c_cmd"],
                          f"c_{best}": law_hist["c"].to_numpy(),
                          f"c_cmd_{best}": law_hist["c_cmd"].to_numpy()})
    return series, trace, best


def _figures(out, frame, trace, v, best, warmup):
    """``semi_active_costs.png`` (J per system; the bound's road) and ``semi_active_trace.png``."""
    fig, axes = figures.new_figure(1, 2, width=11.0, row_height=3.6, title=(
        f"Semi-active laws on {v.name}: passive-normalised cost J (held-out roads; right: the "
        "bound's road)"))
    held = frame[frame["cost"].notna()]
    colours = ["#404040" if s == "passive" else "#e0531f" if s in ("lq_limit", "pi_realisable")
               else "#1f5fbf" for s in held["system"]]
    ax = axes[0, 0]
    x = np.arange(len(held))
    ax.bar(x, held["cost"], color=colours, width=0.7)
    for xi, c in zip(x, held["cost"]):
        ax.annotate(f"{c:.3f}", (xi, c), ha="center", va="bottom", fontsize="x-small")
    ax.set_xticks(x)
    ax.set_xticklabels(held["system"], rotation=40, ha="right", fontsize="x-small")
    ax.set_ylim(0, 1.15 * held["cost"].max())
    figures.finish(ax, ylabel="J on held-out roads, -", legend=False)
    pv = frame[frame["cost_clairvoyant_road"].notna()]
    ax = axes[0, 1]
    x = np.arange(len(pv))
    ax.bar(x, pv["cost_clairvoyant_road"], width=0.7,
           color=["#2a9d3f" if s == "clairvoyant_bound" else "#404040" if s == "passive"
                  else "#1f5fbf" for s in pv["system"]])
    ax.set_xticks(x)
    ax.set_xticklabels(pv["system"], rotation=40, ha="right", fontsize="x-small")
    ax.set_ylim(0, 1.15 * pv["cost_clairvoyant_road"].max())
    figures.finish(ax, ylabel="J on the bound's road, -", legend=False)
    data = frame[["system", "cost", "cost_clairvoyant_road"]]
    figures.save(fig, out / "semi_active_costs.png", data=data)
    fig, axes = figures.new_figure(1, 1, width=9.0, row_height=3.0, title=(
        f"Damping coefficient on the bound's road: best law ({best}) and the clairvoyant bound"))
    ax = axes[0, 0]
    ax.plot(trace["t"], trace[f"c_{best}"], color="#1f5fbf", lw=0.8, label=f"{best}, c(t)")
    ax.plot(trace["t"], trace["c_bound"], color="#2a9d3f", lw=0.8, label="clairvoyant bound, c(t)")
    if warmup > 0:
        ax.axvspan(0, warmup, color="0.92", zorder=0, label="warm-up (not counted)")
    figures.finish(ax, "time t (s)", "coefficient c (N s/m)")
    figures.save(fig, out / "semi_active_trace.png", data=trace)


main = cli.entry(build_parser, run)
"""``main(argv=None)``: run the command line ``argv``; return the exit code."""

if __name__ == "__main__":
    sys.exit(main())
