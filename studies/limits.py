"""How far is each suspension from the best that any active suspension without preview can do?

On one vehicle (``--vehicle``, Table 3 by default) and the ISO 8608 random
road with a white road velocity (class D at 20 m/s, f0 = 0), every system is
designed for the paper's passive-normalised cost ``J = 0.5 ACC + 0.45 DTL +
0.05 SWS`` (``--acc acc_wk``: ACC Wk-weighted, the paper's; ``--acc acc``: unweighted)
at the same travel limit ``sws_rms <= --sws-rms`` (default: the vehicle's
reference passive car's), all on the exact stationary criteria (Lyapunov):

* ``reference``: the vehicle's reference passive car (:mod:`models.vehicles`),
  the denominator of J (J = 1);
* ``passive``: the best passive strut ``c1, k1``;
* ``twin``: the best twin-accumulator strut ``c1, k1, c2, k2``;
* ``pi``: the PI gains ``kp, ki`` (skyhook realisation) on that twin strut,
  as the paper designs them (strut first, then the controller), with the
  ideal, algebraic loop; its ``kp`` is above ``ms`` on Table 3, which no
  actuator with a delay can realise (:mod:`design.evaluate.margins`);
* ``pi_realisable``: the same, with an actuator between command and force
  (a first-order lag of ``--actuator-bandwidth`` Hz and a delay of
  ``--actuator-delay`` s as a Padé approximant of ``--pade-order``,
  :func:`models.actuator.actuated_pi`) and the loop's delay margin at
  least ``--min-delay-margin`` s: the criteria are the stationary ones of
  that actuated closed loop;
* ``codesign``, ``codesign_realisable``: the strut and the gains together
  (no actuator-force limit, as for the LQ row), ideal and realisable;
* ``lq``: the limit, the H2 / LQ optimal full-state feedback of the fully
  active car minimising the same J (:func:`design.optimize.limits.limit`: the
  limits met exactly, Newton's method on the remaining weights, certified by
  the first-order conditions of the convex problem); no causal controller
  without preview does better. It stays the ideal bound of every row,
  realisable or not (an actuator only adds constraints).

A bound is a bound: if any row's cost comes out below the limit by more
than :data:`design.optimize.verify.TOLERANCE` (relative), or the limits without
``--acc-max`` are not ordered by their regularisation (a smaller force weight
costs no more), the study says so on stderr and exits 1 without writing a
table (:func:`design.optimize.verify.check_bound`): such a row is an
optimiser's failure, not a result.

The ideal rows keep their names (``pi``, ``codesign``: earlier tables and
results) and the realisable ones sit beside them. A realisable row is
IPOPT on the actuated loop from the ideal row's design and from ``kp = 0``
(the stationary cost grows without bound towards the stability limit); if
that optimum's delay margin is short, the ES (``--max-generations``, ``--mu``,
``--lam``, ``--sigma0``, ``--seed``) refines the best feasible design so far
(the starts included) under the constraint
``delay_margin >= --min-delay-margin`` as ``tune_pi.py
--min-delay-margin`` does (the problem reports the loop margins,
:class:`design.evaluate.margins.LoopMargins`); the best feasible design is
kept and ``optimiser`` names its method. Every PI row reports the margins
of its own loop (``max_real``, ``delay_margin``, ``gain_margin``,
``phase_margin``; the ideal loop's delay margin is 0 once ``kp >= ms``).

With ``--acc wk`` the LQ problem is singular (the Wk filter is strictly
proper): force where Wk is small is free, and without a bound the Wk cost
falls without limit towards controllers of unbounded force. So in the Wk case
every system, the LQ one included, also keeps its RMS unweighted body
acceleration (= RMS total strut force / ms) at most ``--acc-max`` (default:
the reference passive car's), and the LQ search includes the weight of the
unweighted acceleration (:func:`design.optimize.limits.limit`); ``limits_lq.csv``
also gives the limit without that bound at three fixed weights
(:data:`REGULARISATIONS`), to show how it drifts.

The strut designs also keep the static sag at most the reference car's
(``--sag``, m; ``--no-sag`` drops it): a softer static spring than the car
it replaces would make the car sit lower, and within the wide box the optimum
runs to the softest springs otherwise. The LQ design needs no static spring
of its own (a parallel static spring can carry the weight). Every strut design
is IPOPT on the stationary problem from two starts (the reference strut and
the box centre), the best feasible run kept, the starts themselves counted as
runs (:func:`design.optimize.multistart.multistart`, ``keep_starts``): a design
is never worse than its start, so the co-design, started from the twin strut
with the PI gains, is never worse than the PI row where IPOPT fails; its bounds are the wide box
of the fronts (:data:`design.study.design_flags.WIDE_BOUNDS`) scaled by the
vehicle's reference strut, the PI bounds scaled by its body mass and damper.

Outputs in ``--out`` (default ``results/``): ``limits.csv`` (one row per
system: the design, ``acc_wk_rms`` or ``acc_rms``, ``dtl_rms``,
``sws_rms``, the other criteria, ``cost``, ``ratio_to_limit`` = cost / the
LQ limit's cost, ``static_sag``, ``feasible``, the margins, ``optimiser``),
``limits_lq.csv`` (the LQ gain on each state, the weights, the certificate
``kkt``, the convergence of the search, the active limits and the limit's
sensitivity to each, and the limit at each regularisation),
``limits.png`` with its data ``limits_bars.csv``, ``limits_inputs.json`` and
``limits_timing.json``.

Examples, from the project root::

    python studies/limits.py
    python studies/limits.py --vehicle compact --acc acc
    python studies/limits.py --vehicle suv --sws-rms 0.02 --out results/limits_suv
    python studies/limits.py --actuator-bandwidth 10 --min-delay-margin 0.02
    python studies/limits.py --quick --out quick_results

Bad arguments give a one-line error on stderr and exit code 2.
"""

from dataclasses import replace
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from design import files
from design.study import cli, figures, report
from design.study.design_flags import WIDE_BOUNDS

from design.evaluate.margins import LoopMargins
from design.optimize.limits import STATES, LimitUnmet, limit, passive_reference
from design.optimize.verify import TOLERANCE, check_bound
from design.optimize import best_result
from design.optimize.methods import feasibility_tol, feasible, minimize, optimize_result
from design.optimize.multistart import multistart
from design.paper import DESIGN_VARIABLES, PI_BOUNDS, PI_VARIABLES, WEIGHTS
from design.problem.problem import Constraint, StationaryProblem
from design.evaluate.quantities import static_sag
from models import active_pi, passive, twin
from models.road import RandomRoad

RESULTS = Path(__file__).resolve().parents[1] / "results"
"""The default output folder, ``results/`` of the project."""

SYSTEMS = ("reference", "passive", "twin", "pi", "pi_realisable", "codesign",
           "codesign_realisable", "lq")
"""The rows of ``limits.csv``, in order."""

COLOURS = {"reference": "#999999", "passive": figures.COLOURS["passive"],
           "twin": figures.COLOURS["twin"], "pi": figures.COLOURS["active"],
           "pi_realisable": figures.COLOURS["active"], "codesign": "#b03a8a",
           "codesign_realisable": "#b03a8a", "lq": "#2a8a3a"}
"""Bar colours: the paper's systems in the shared palette (a realisable row
in its ideal row's colour, hatched)."""

LABELS = {"reference": "reference", "passive": "passive", "twin": "twin",
          "pi": "PI\nideal", "pi_realisable": "PI\nrealisable", "codesign": "co-design\nideal",
          "codesign_realisable": "co-design\nrealisable", "lq": "LQ limit\n(ideal)"}
"""Tick label of each row."""

MARGIN_COLUMNS = ("max_real", "delay_margin", "gain_margin", "phase_margin")
"""The loop margins of every PI row (:data:`design.evaluate.margins.MARGINS`)."""

ACTUATOR = {"bandwidth": 20.0, "delay": cli.ACTUATOR["delay"], "min_delay_margin": 0.005}
"""Default realisable actuator: a 20 Hz lag and a 5 ms delay, and a delay
margin of 5 ms (the loop stays stable when the latency doubles)."""

ES = {"max_generations": 20, "mu": 3, "lam": 12, "sigma0": 0.05}
"""The ES that refines a realisable row under the delay margin: a local
search (small step) from the best feasible design of the IPOPT stage."""
QUICK = {"max_generations": 3, "mu": 2, "lam": 6}
"""``--quick``: a smoke run (a test runs it)."""

REGULARISATIONS = (1e-2, 1e-4, 1e-6)
"""The Wk case's regularisations at which the limit is also reported."""


def build_parser():
    """The command-line parser."""
    p = cli.Parser(prog="limits.py", description=__doc__.splitlines()[0])
    g = p.add_argument_group("vehicle and road")
    cli.add_vehicle(g)
    cli.add_random_road(g, start=False)  # stationary criteria only
    g = p.add_argument_group("cost and limits")
    cli.flag(g, "--acc")
    cli.flag(g, "--sws-rms", "default: the vehicle's reference passive car's")
    cli.flag(g, "--sag", "of the strut designs; default: the reference passive car's")
    g.add_argument("--no-sag", action="store_true", help="no static-sag limit")
    g.add_argument("--acc-max", type=cli.positive_float, metavar="M_S2",
                   help="--acc acc_wk: RMS unweighted body-acceleration limit, m/s^2 (default: "
                        "the reference passive car's)")
    g = p.add_argument_group("realisable PI loop")
    cli.add_actuator(g, bandwidth=ACTUATOR["bandwidth"], where="of the realisable rows")
    g.add_argument("--min-delay-margin", type=cli.positive_float,
                   default=ACTUATOR["min_delay_margin"], metavar="S",
                   help="delay margin the realisable rows keep, s (default "
                        f"{ACTUATOR['min_delay_margin']:g})")
    cli.flag(g, "--max-generations", f"of a realisable row whose IPOPT optimum has too short "
                                     f"a delay margin; default {ES['max_generations']}, "
                                     f"--quick {QUICK['max_generations']}")
    cli.add_es(g, ES["mu"], ES["lam"], ES["sigma0"], quick=QUICK)
    g = p.add_argument_group("output")
    cli.add_output(g)
    cli.flag(g, "--quick", f"the realisable rows' ES: {QUICK['max_generations']} generations, "
                           f"({QUICK['mu']}, {QUICK['lam']})")
    return p


def _bounds(v):
    """The wide strut box scaled by the vehicle's reference strut, the PI box by its mass."""
    sc = {"c": v.c1 / 1000.0, "k": v.k1 / 15000.0}
    box = {n: (lo * sc[n[0]], hi * sc[n[0]]) for n, (lo, hi) in WIDE_BOUNDS.items()}
    box["kp"] = (PI_BOUNDS["kp"][0], PI_BOUNDS["kp"][1] * v.ms / 300.0)
    box["ki"] = (PI_BOUNDS["ki"][0], PI_BOUNDS["ki"][1] * v.c1 / 1000.0)
    return box


def _row(system, problem, x, success=True, fixed=None, optimiser="ipopt"):
    frame = problem.evaluate(np.asarray(x, float)[None, :])
    fr = frame.iloc[0]
    row = {"system": system}
    fixed = fixed or {}
    row.update({n: float(fr[n]) if n in fr else fixed.get(n, np.nan)
                for n in DESIGN_VARIABLES + PI_VARIABLES})
    row.update({k: float(fr[k]) for k in ("acc_rms", "acc_wk_rms", "dtl_rms", "sws_rms")})
    row["fa_rms"] = float(fr["fa_rms"]) if "fa_rms" in fr else 0.0
    row["cost"] = float(fr["cost"])
    row["static_sag"] = float(fr["static_sag"]) if "static_sag" in fr else np.nan
    row["max_violation"] = float(fr["max_violation"])
    row["feasible"] = bool(feasible(frame, problem.constraints)[0])  # the one rule
    row["success"] = bool(success)
    row.update({k: float(fr[k]) if k in fr else np.nan for k in MARGIN_COLUMNS})
    row["optimiser"] = optimiser
    return row


def _realisable(smooth, full, starts, es, log, fallback=None):
    """The realisable design of an actuated loop: ``(x, success, optimiser)``.

    IPOPT (:func:`design.optimize.multistart.multistart`) from ``starts`` on ``smooth``, the loop without the
    delay-margin constraint (not differentiable). If its optimum keeps too
    short a margin, the ES on ``full``, the same problem with the loop
    margins and ``delay_margin >= limit`` (as ``tune_pi.py``), from the best
    feasible design so far. Kept: the feasible design of lowest cost on
    ``full`` among the starts (``optimiser`` ``"start"``), IPOPT's and the ES's;
    ``fallback`` (the loop without feedback, stable with any actuator) is one
    more candidate, not an IPOPT start: what is kept where every start's loop is
    unstable (a long delay).
    """
    limit = next(c.limit for c in full.constraints if c.criterion == "delay_margin")
    r = multistart(smooth, starts)
    cands = [(np.asarray(x, float), True, "start") for x in starts]
    if fallback is not None:
        cands.append((np.asarray(fallback, float), True, "start"))
    cands.append((r.x, bool(r.success), "ipopt"))

    def best():  # the project's one rule (design.optimize.best_result) on ``full``
        runs = [optimize_result(full, "start", x, None, 1, 0, ok, how, None, t0)
                for x, ok, how in cands]
        won = best_result(runs)
        return next(c for c, q in zip(cands, runs) if q is won)
    t0 = time.perf_counter()
    pick = best()
    ipopt = full.evaluate(np.asarray(r.x, float)[None, :]).iloc[0]
    if not (np.isfinite(ipopt["objective"]) and ipopt["delay_margin"] >= limit):
        log(f"limits.py: IPOPT's optimum has a delay margin of {ipopt['delay_margin']:.4g} s "
            f"(< {limit:g} s): the ES under that constraint")
        e = minimize(full, "es", x0=pick[0], **es)
        cands.append((e.x, bool(e.success), "es"))
        pick = best()
    return pick


def design_all(v, road, weights, sws_max, acc_max, sag, actuator, es, log):
    """The strut and controller designs: rows ``reference`` .. ``codesign_realisable``."""
    box = _bounds(v)
    cons = [Constraint("sws_rms", "<=", float(sws_max))]
    if acc_max is not None:
        cons.append(Constraint("acc_rms", "<=", float(acc_max)))
    if sag is not None:
        cons.append(Constraint("static_sag", "<=", float(sag)))

    def problem(model, variables, params, margins=None, extra=(), sag=True):
        own = [c for c in cons if sag or c.criterion != "static_sag"]
        return StationaryProblem(model, road, variables=variables, params=params,
                                 bounds={n: box[n] for n in variables},
                                 constraints=(*own, *extra), margins=margins,
                                 reference=passive(), reference_params=v.passive(),
                                 weights=weights)
    rows = []
    ref = problem(passive(), ("c1", "k1"), v.passive())
    rows.append(_row("reference", ref, [v.c1, v.k1], optimiser=""))
    mid = lambda pr: pr.from_unit(np.full(len(pr.variables), 0.5))
    r = multistart(ref, [ref.x0, mid(ref)], keep_starts=True)
    rows.append(_row("passive", ref, r.x, r.success))
    log(f"limits.py: passive designed (cost {r.fun:.6f})")
    tw = problem(twin(), DESIGN_VARIABLES, v.twin())
    start = tw.x0.copy()
    start[list(DESIGN_VARIABLES).index("c2")] *= 2  # the reference twin, c2 off its bound
    r_tw = multistart(tw, [tw.x0, mid(tw), start], keep_starts=True)
    rows.append(_row("twin", tw, r_tw.x, r_tw.success))
    log(f"limits.py: twin designed (cost {r_tw.fun:.6f})")
    sky = active_pi("skyhook")
    loop = {k: actuator[k] for k in ("bandwidth", "delay", "pade_order")}
    # its defaults without feedback: a loop stable with any actuator (the stationary
    # evaluator reads the model at them); the gains are always given
    act = active_pi("skyhook", defaults=v.active(kp=0.0, ki=0.0), **loop)
    margin = (Constraint("delay_margin", ">=", actuator["min_delay_margin"]),)

    def designs(variables, params, starts, label, fixed=None, more=()):
        """The ideal row (IPOPT from ``starts``) and the realisable row
        (:func:`_realisable`, from the ideal design, it without ``kp`` and ``more``)."""
        ideal = problem(sky, variables, params, margins=LoopMargins())
        r = multistart(ideal, [s(ideal) if callable(s) else s for s in starts], keep_starts=True)
        rows.append(_row(label, ideal, r.x, r.success, fixed=fixed))
        log(f"limits.py: {label} designed (cost {r.fun:.6f})")
        # the gains do not move the static sag: with the strut fixed at a design that
        # meets it to IPOPT's tolerance (a few nm over) every ES candidate would be infeasible
        sag = "k1" in variables
        full = problem(act, variables, params, LoopMargins(**loop), margin, sag=sag)
        no_kp = r.x.copy()
        no_kp[list(variables).index("kp")] = 0.0  # no added mass: stable with any actuator
        off = no_kp.copy()
        off[list(variables).index("ki")] = 0.0  # no feedback: stable with any actuator
        x, ok, how = _realisable(problem(act, variables, params, sag=sag), full,
                                 [r.x, no_kp, *more], es, log, fallback=off)
        rows.append(_row(f"{label}_realisable", full, x, ok, fixed=fixed, optimiser=how))
        log(f"limits.py: {label}_realisable designed (cost {rows[-1]['cost']:.6f}, {how})")
        return r.x, x

    x_pi, x_pi_act = designs(PI_VARIABLES, v.active(**r_tw.design),
                             [lambda pr: pr.x0, mid], "pi", fixed=r_tw.design)
    designs(DESIGN_VARIABLES + PI_VARIABLES, v.active(),
            [np.r_[r_tw.x, x_pi], lambda pr: pr.x0, mid], "codesign",
            more=[np.r_[r_tw.x, x_pi_act]])
    return rows


FLAG_OF = {"sws_max": "--sws-rms", "acc_max": "--acc-max"}
"""The flag of each limit of :func:`design.optimize.limits.limit`."""


def _limits(v, road, weights, ref, sws_max, acc_max, args):
    """The LQ limit and, with ``acc_max``, the limit at each of :data:`REGULARISATIONS`
    without it; a limit that no LQ design meets is refused at once, naming its flag
    (the LQ limit is the best of every row: no row could meet it either)."""
    try:
        lim = limit(v, road, weights, reference=ref, sws_max=sws_max, acc_max=acc_max)
        others = []
        for eps in REGULARISATIONS if acc_max is not None else ():
            e = limit(v, road, weights, reference=ref, sws_max=sws_max, regularisation=eps)
            others.append({"regularisation": eps, "cost": e.cost,
                           "acc_rms": e.best.rms["acc_rms"], "force_rms": e.best.rms["force_rms"]})
    except LimitUnmet as exc:
        name = exc.limits[0]
        flag, value = FLAG_OF[name], {"sws_max": sws_max, "acc_max": acc_max}[name]
        given = getattr(args, name.replace("_max", "_rms" if name == "sws_max" else "_max"))
        shown = f"{flag} {value:g}" if given is not None else \
            f"{flag} (default {value:g}, the reference car's)"
        also = f" at --sws-rms {sws_max:g}" if name == "acc_max" else ""
        raise cli.UsageError(f"{shown}: not even the LQ limit (the best active suspension "
                             f"without preview, any force) meets it{also}, so no row can "
                             f"({exc}); raise {flag}") from None
    return lim, others


def run(args, argv):
    t0 = time.perf_counter()
    # ---- setup ----
    v = cli.vehicle_of(args)
    road = RandomRoad(args.road_class, args.speed, f0=args.f0)
    if road.f0 != 0:
        raise cli.UsageError(f"--f0 {road.f0:g}: the LQ limit here needs a white road "
                             "velocity (f0 = 0)")
    if args.no_sag and args.sag is not None:
        raise cli.UsageError("--sag and --no-sag contradict each other: give one")
    weights = replace(WEIGHTS, measure=args.acc)
    ref = passive_reference(v, road)
    sws_max = args.sws_rms if args.sws_rms is not None else ref["sws_rms"]
    cli.check_needs(args, ("--acc-max",), args.acc == "acc_wk", "--acc acc_wk",
                    "with unweighted ACC the acceleration is in the cost and bounds the "
                    "force already")
    acc_max = None if args.acc != "acc_wk" else (args.acc_max if args.acc_max is not None
                                              else ref["acc_rms"])
    m = passive()
    sag = None if args.no_sag else (args.sag if args.sag is not None
                                    else float(static_sag(m, m.p(v.passive()))))
    actuator = {**cli.actuator_from(args), "min_delay_margin": args.min_delay_margin}
    pick = cli.flag_or(args, ES, QUICK)
    es = {"max_generations": pick("max_generations"), "mu": pick("mu"), "lam": pick("lam"),
          "sigma0": args.sigma0, "seed": args.seed}
    cli.check_es(es["mu"], es["lam"], es["sigma0"])
    # ---- the LQ limit first: a second, and no design meets a limit that it cannot ----
    t = time.perf_counter()
    lim, others = _limits(v, road, weights, ref, sws_max, acc_max, args)
    limit_seconds = time.perf_counter() - t
    out = cli.output_dir(args.out, RESULTS)
    log = cli.progress(args.quiet)
    inputs = {"study": "limits.py", "argv": list(argv), "vehicle": v.as_dict(),
              "road": {"class": road.road_class, "speed": road.speed, "f0": road.f0,
                       "n0": road.n0},
              "weights": {"acc": weights.acc, "dtl": weights.dtl, "sws": weights.sws,
                          "measure": weights.measure},
              "sws_max": sws_max, "acc_max": acc_max, "sag_max": sag,
              "regularisations_without_acc_max": list(REGULARISATIONS) if acc_max else [],
              "bounds": {n: list(b) for n, b in _bounds(v).items()},
              "actuator": actuator, "es": es,
              "reference": {k: ref[k] for k in ("acc_rms", "acc_wk_rms", "dtl_rms", "sws_rms")},
              "evaluator": "stationary (Lyapunov); strut designs IPOPT, realisable rows IPOPT "
                           "then the ES under the delay margin, LQ numpy Riccati (limits met "
                           "exactly, Newton on the remaining weights, KKT certificate)",
              "limit_tolerance": TOLERANCE,
              "versions": report.versions()}
    report.write_json(out / "limits_inputs.json", inputs)
    timing = {}
    # ---- design ----
    t = time.perf_counter()
    rows = design_all(v, road, weights, sws_max, acc_max, sag, actuator, es, log)
    timing["designs_seconds"] = time.perf_counter() - t
    lq_row = {"system": "lq", **{n: np.nan for n in DESIGN_VARIABLES + PI_VARIABLES}}
    lq_row.update({k: lim.best.rms[k] for k in ("acc_rms", "acc_wk_rms", "dtl_rms", "sws_rms")})
    met = [Constraint("sws_rms", "<=", sws_max)] + (
        [Constraint("acc_rms", "<=", acc_max)] if acc_max is not None else [])
    over = [lim.best.rms[c.criterion] - c.limit for c in met]  # the limits it meets
    lq_row.update(fa_rms=lim.best.rms["force_rms"], cost=lim.cost, static_sag=np.nan,
                  max_violation=max(0.0, *over),
                  feasible=all(o <= feasibility_tol(c) for o, c in zip(over, met)),
                  success=True, optimiser="riccati", **{k: np.nan for k in MARGIN_COLUMNS})
    rows.append(lq_row)
    timing["limit_seconds"] = limit_seconds
    log(f"limits.py: LQ limit {lim.cost:.6f} ({lim.evaluations} Riccati solves, "
        f"certificate {lim.kkt:.1e})")
    # ---- check: no row below the limit, the regularised limits in order ----
    frame = pd.DataFrame(rows)
    check_bound(frame["cost"], lim.cost, f"the LQ limit {lim.cost:.10g}",
                labels=frame["system"])
    if others:
        J = [o["cost"] for o in others]  # REGULARISATIONS falls: each costs at most the last
        check_bound(J[1:], J[:-1], "the limit at the next larger regularisation", sense="<=",
                    labels=[f"regularisation {o['regularisation']:g}" for o in others[1:]])
    # ---- report ----
    designed = frame[frame["system"] != "reference"]  # the car as it is: no design, no limit
    cli.check_reported(zip(designed["system"], designed["cost"], designed["feasible"]),
                       "designed systems",
                       relax="relax --sws-rms, --acc-max, --sag or --min-delay-margin")
    frame["ratio_to_limit"] = frame["cost"] / lim.cost
    acc_key = weights.keys[0]
    drop = "acc_rms" if acc_key == "acc_wk_rms" else "acc_wk_rms"
    cols = ["system", acc_key, "dtl_rms", "sws_rms", "cost", "ratio_to_limit", drop, "fa_rms",
            *DESIGN_VARIABLES, *PI_VARIABLES, "static_sag", "feasible", "success",
            *MARGIN_COLUMNS, "optimiser"]
    frame = frame[cols]
    frame.insert(1, "vehicle", v.name)
    files.write_csv(frame, out / "limits.csv", index=False, float_format=figures.CSV_FLOAT_FORMAT)
    gain = pd.DataFrame({"state": STATES + tuple(f"wk{i}" for i in range(8)),
                         "gain": lim.best.K})
    lq_rows = [{"item": f"gain[{s}]", "value": g} for s, g in zip(gain.state, gain.gain)]
    lq_rows += [{"item": f"rho[{k}]", "value": r} for k, r in lim.rho.items()]
    lq_rows.append({"item": "regularisation", "value": lim.regularisation})
    lq_rows.append({"item": "kkt", "value": lim.kkt})
    lq_rows += [{"item": f"convergence[{k}]", "value": v} for k, v in lim.convergence.items()]
    lq_rows += [{"item": f"active[{k}]", "value": float(k in lim.active)}
                for k in lim.sensitivity]
    lq_rows += [{"item": f"sensitivity[{k}]", "value": v} for k, v in lim.sensitivity.items()]
    for o in others:
        for k in ("cost", "acc_rms", "force_rms"):
            lq_rows.append({"item": f"without_acc_max[regularisation={o['regularisation']:g}]."
                                    f"{k}", "value": o[k]})
    files.write_csv(pd.DataFrame(lq_rows), out / "limits_lq.csv", index=False,
                    float_format=figures.CSV_FLOAT_FORMAT)
    bw = actuator["bandwidth"]
    fig, axes = figures.new_figure(width=8.5, row_height=3.4, title=(
        f"Passive-normalised cost at equal travel (SWS <= {sws_max * 1e3:.2f} mm), vehicle "
        f"{v.name}, ACC {'Wk' if args.acc == 'acc_wk' else 'unweighted'}\nrealisable: "
        f"{'no lag' if bw is None else f'{bw:g} Hz lag'}, "
        f"{(actuator['delay'] or 0) * 1e3:g} ms delay, delay margin >= "
        f"{actuator['min_delay_margin'] * 1e3:g} ms"))
    ax = axes[0, 0]
    x = np.arange(len(frame))
    ax.bar(x, frame["cost"], color=[COLOURS[s] for s in frame["system"]], width=0.7,
           hatch=["//" if s.endswith("_realisable") else "" for s in frame["system"]],
           edgecolor="white")
    for xi, c, rl in zip(x, frame["cost"], frame["ratio_to_limit"]):
        ax.annotate(f"{c:.4f}\n({rl:.3f}x)", (xi, c), ha="center", va="bottom",
                    fontsize="x-small", xytext=(0, 1), textcoords="offset points")
    ax.axhline(lim.cost, color=COLOURS["lq"], ls="--", lw=0.8, label="LQ limit")
    ax.set_xticks(x)
    ax.set_xticklabels([LABELS[s] for s in frame["system"]], fontsize="x-small")
    ax.set_ylim(0, 1.25 * frame["cost"].max())
    figures.finish(ax, ylabel="cost J (passive = 1), -", legend=False)
    figures.save(fig, out / "limits.png")  # its data: limits_bars.csv (limits.csv is the table)
    files.write_csv(frame[["system", "cost", "ratio_to_limit"]], out / "limits_bars.csv",
                    index=False, float_format=figures.CSV_FLOAT_FORMAT)
    timing["total_seconds"] = time.perf_counter() - t0
    report.write_json(out / "limits_timing.json", timing)
    show = frame[["system", acc_key, "dtl_rms", "sws_rms", "cost", "ratio_to_limit",
                  "feasible", "delay_margin", "max_real"]]
    print(show.to_string(index=False, float_format=lambda f: f"{f:.6g}"))
    for o in others:
        print(f"LQ without --acc-max at regularisation {o['regularisation']:g}: cost "
              f"{o['cost']:.6f}, acc_rms {o['acc_rms']:.4g} m/s^2, force {o['force_rms']:.4g} N")
    print(f"wrote {out / 'limits.csv'}, limits_lq.csv, limits.png, limits_bars.csv, "
          f"limits_inputs.json, limits_timing.json ({timing['total_seconds']:.1f} s)")
    return 0


main = cli.entry(build_parser, run)
"""``main(argv=None)``: run the command line ``argv``; return the exit code."""

if __name__ == "__main__":
    sys.exit(main())
