"""Does designing the strut and the PI controller together beat designing them one after the other?

The paper designs the twin-accumulator strut first (Table 6) and then the PI
gains on it (Table 8). This study compares, on each random road and under
the same constraints:

* ``sequential``: (1) the strut ``c1, k1, c2, k2`` of the passive twin,
  minimising the objective (``--objective``, the paper's weighted cost by
  default) subject to the travel limit; (2) the gains ``kp, ki`` of the PI
  skyhook loop on that strut, minimising the same objective under the same
  travel limit;
* ``simultaneous``: all six together on the active car, minimising the
  objective subject to the travel limit and the actuator-force limit.

``--vehicle NAME`` designs on that car of :mod:`models.vehicles` (its
masses and tyre, started from its reference twin) and normalises by its
reference passive car; the default limits are then that car's.

Default box: c 300..5000 N s/m, k 5000..80000 N/m, the PI bounds (within
Table 5 both designs sit on its soft corner and differ by 0.01 % in cost).

Default constraints, and why: the travel limit is the RMS suspension working
space of the passive car of Table 3 on the same road (``sws_rms <=
passive``): no design may need more rattle space than the car it replaces;
the force limit is the RMS actuator force of the sequential design on that
road (``fa_rms <= sequential``): the co-design may not buy its gain with a
bigger actuator; the static sag is at most the Table 3 twin's (0.3924 m,
a static stiffness of 7500 N/m): without it both designs run to the softest
springs of the box and the car sits a metre low. ``--sws-rms``, ``--fa-rms``
and ``--sag`` set the limits in m, N and m instead; ``--constraint`` adds more (to both designs). Every design is the
exact stationary optimum (Lyapunov equation, IPOPT, ``active_pi("skyhook")``);
the simultaneous design is solved from the sequential design and from
Table 3 and the better feasible one kept.

Outputs in ``--out`` (default ``results/``): ``codesign.csv`` (rows
``sequential``, ``simultaneous`` for each road: the six variables, every
criterion, the limits, the constraint values, ``multiplier[<criterion>]``
(IPOPT's: the fall of the objective per unit relaxation of that limit),
``gain``, the relative fall of the objective from sequential to
simultaneous), ``codesign.md`` (a short table), ``codesign_inputs.json`` and
``codesign_timing.json``; ``codesign_margins.csv``: the closed-loop stability
margins of every design (design.evaluate.margins.margin_table: columns ``road_class,
speed, f0, design``, then ``kp, ki, actuator, bandwidth, delay, pade_order,
max_real, min_damping, gain_margin, phase_margin, delay_margin, crossover``)
for the ideal loop and for the realisable actuator of ``--actuator-delay``
(default 5 ms), ``--actuator-bandwidth`` and ``--pade-order``.

Examples, from the project root::

    python studies/codesign.py
    python studies/codesign.py --random-road D:20 --random-road C:30 --fa-rms 400
    python studies/codesign.py --vehicle compact
    python studies/codesign.py --objective acc_wk_rms --quick --out quick_results

Bad arguments give a one-line error on stderr and exit code 2.
"""

import argparse
import sys
import time
from pathlib import Path

from design.study import cli
from design import files
from design.study import design_flags
from design.study import figures
from design.study import report
import numpy as np
import pandas as pd

from design.evaluate.margins import margin_table
from design.optimize import best_result
from design.optimize.methods import feasible, minimize
from design.paper import DESIGN_VARIABLES, PI_BOUNDS, PI_VARIABLES, TABLE5_BOUNDS, WEIGHTS
from design.problem.box import into_box
from design.problem.problem import Constraint, StationaryProblem
from design.evaluate.quantities import static_sag
from design.evaluate.stationary import Stationary
from models import ActiveParameters, active_pi, passive, twin
from models.road import ISO8608_GD, RandomRoad

RESULTS = Path(__file__).resolve().parents[1] / "results"
"""The default output folder, ``results/`` of the project."""

VARIABLES = DESIGN_VARIABLES + PI_VARIABLES


def road_spec(text):
    """``CLASS:SPEED[:F0]`` (ISO 8608 class A..H, speed m/s > 0, corner frequency Hz >= 0)."""
    parts = text.split(":")
    cls = parts[0].strip().upper()
    if len(parts) not in (2, 3) or cls not in ISO8608_GD:
        raise argparse.ArgumentTypeError(f"expected CLASS:SPEED[:F0] with CLASS in A..H, "
                                         f"got {text!r}")
    v = cli.positive_float(parts[1])
    f0 = cli.nonnegative_float(parts[2]) if len(parts) == 3 else 0.0
    return cls, v, f0


def build_parser():
    """The command-line parser."""
    p = cli.Parser(prog="codesign.py", description=__doc__.splitlines()[0])
    cli.add_vehicle(p)
    p.add_argument("--random-road", type=road_spec, action="append", dest="roads",
                   metavar="CLASS:SPEED[:F0]",
                   help="random road(s): ISO 8608 class, speed m/s, road filter corner Hz "
                        "(default D:20 and D:20:0.5; with f0 = 0 the normalised cost of a "
                        "linear car is the same on every class and speed)")
    cli.flag(p, "--sws-rms", "default: the vehicle's passive car's on each road")
    p.add_argument("--fa-rms", type=cli.positive_float, metavar="N",
                   help="actuator-force limit, N (default: the sequential design's on each road)")
    cli.flag(p, "--sag", "default: the vehicle's reference twin's; Table 3's 0.3924 m")
    design_flags.add(p, box="c 300..5000 N s/m, k 5000..80000 N/m, the PI bounds for kp, ki")
    cli.add_actuator(p.add_argument_group("actuator of the reported loop margins"))
    g = p.add_argument_group("output")
    cli.add_output(g)
    cli.flag(g, "--quick", "one road")
    return p


def best_of(problem, starts):
    """IPOPT from each start (moved into the box, :func:`design.problem.box.into_box`);
    the best result (:func:`design.optimize.best_result`)."""
    return best_result(minimize(problem, "ipopt", x0=into_box(x, problem.bounds, problem.log))
                       for x in starts)


def car(args):
    """``(twin parameters, problem keywords)`` of ``--vehicle``: its reference
    twin, and its passive car as the reference (Table 3's without the flag)."""
    if not hasattr(args, "vehicle"):
        return twin().defaults, {}
    v = cli.vehicle_of(args)
    return v.twin(), {"reference_params": v.passive()}


def design_road(road, args, bounds, extra, x0=None):
    """The sequential and simultaneous designs on one road: two rows (``x0``: the
    ``--x0`` start of each problem that has its variables)."""
    start, ref = car(args)
    x0 = x0 or {}

    def own(names):  # the --x0 values of a problem's variables
        return {v: x0[v] for v in names if v in x0} or None
    sws_limit = args.sws_rms or Stationary(passive(), road).criteria(
        passive().p(ref.get("reference_params")))["sws_rms"]
    travel = Constraint("sws_rms", "<=", float(sws_limit))
    sag = args.sag or static_sag(twin(), twin().p(start))
    extra = (Constraint("static_sag", "<=", float(sag)), *extra)
    # (1) the strut on the passive twin
    strut = StationaryProblem(twin(), road, variables=DESIGN_VARIABLES, bounds=bounds,
                              weights=WEIGHTS, params=start, **ref, x0=own(DESIGN_VARIABLES),
                              objective=args.objective, constraints=(travel, *extra))
    where = f"class {road.road_class} at {road.speed:g} m/s, f0 {road.f0:g} Hz"
    relax = "relax --sws-rms, --fa-rms, --sag or the --constraint, or widen the --bounds"
    r1 = cli.check_optimum(best_of(strut, [strut.x0]), f"IPOPT on the strut ({where})", relax=relax)
    # (2) the gains on that strut
    base = ActiveParameters.from_twin(start.replace(**r1.design))
    gains = StationaryProblem(active_pi("skyhook"), road, variables=PI_VARIABLES, bounds=bounds,
                              weights=WEIGHTS, **ref,
                              params=base, objective=args.objective, x0=own(PI_VARIABLES),
                              constraints=(travel, *extra))
    r2 = cli.check_optimum(best_of(gains, [gains.x0, gains.from_unit(np.full(2, 0.5))]),
                           f"IPOPT on the PI gains of that strut ({where})", relax=relax)
    seq = np.array([r1.design[v] for v in DESIGN_VARIABLES] + [r2.design[v] for v in PI_VARIABLES])
    fa_limit = args.fa_rms if args.fa_rms is not None else float(r2.criteria["fa_rms"])
    force = Constraint("fa_rms", "<=", float(fa_limit))
    both = StationaryProblem(active_pi("skyhook"), road, variables=VARIABLES, bounds=bounds,
                             weights=WEIGHTS, **ref,
                             params=ActiveParameters.from_twin(start), objective=args.objective,
                             constraints=(travel, force, *extra), x0=own(VARIABLES))
    r3 = cli.check_optimum(best_of(both, [seq, both.x0]),
                           f"IPOPT on the strut and the gains together ({where})", relax=relax)
    rows = []
    for name, x, res in (("sequential", seq, r2), ("simultaneous", r3.x, r3)):
        frame = both.evaluate(np.asarray(x)[None, :])
        fr = frame.iloc[0]
        row = {"road_class": road.road_class, "speed": road.speed, "f0": road.f0,
               "design": name}
        row.update({v: float(fr[v]) for v in VARIABLES})
        row.update({k: float(fr[k]) for k in both.criteria_names})
        row.update(objective=float(fr["objective"]), sws_limit=float(sws_limit),
                   fa_limit=float(fa_limit), max_violation=float(fr["max_violation"]),
                   feasible=bool(feasible(frame, both.constraints)[0]),
                   success=bool(res.success))
        sens = res.sensitivities
        for c in both.constraints:   # objective fall per unit relaxation (nan: not imposed)
            row[f"multiplier[{c.criterion}]"] = float(sens.get(c.label, np.nan))
        rows.append(row)
    gain = (rows[0]["objective"] - rows[1]["objective"]) / rows[0]["objective"]
    for r in rows:
        r["gain"] = gain
    return rows


def check_goal(roads, args, bounds, extra):
    """Refuse a goal (``--objective``, ``--constraint``) or an ``--x0`` that a
    problem of the study would refuse, before anything is written: the strut
    problem (twin) and the PI problem (active) are built on the first road.
    Returns ``(x0, start)``: the ``--x0`` values, and the start of the
    simultaneous design where it is not the study's own (else None,
    :func:`design.study.design_flags.start_used`)."""
    start, _ = car(args)
    x0 = design_flags.start_from(args, bounds)
    for model, variables, params in ((twin(), DESIGN_VARIABLES, start),
                                     (active_pi("skyhook"), VARIABLES,
                                      ActiveParameters.from_twin(start))):
        problem = StationaryProblem(model, roads[0], variables=variables, bounds=bounds,
                                    params=params, weights=WEIGHTS, objective=args.objective,
                                    constraints=extra,
                                    x0={v: x0[v] for v in variables if v in x0} or None)
    return x0, design_flags.start_used(args, problem)


def markdown(frame, objective):
    lines = [f"| road | design | objective ({objective}) | acc_wk_rms | dtl_rms | sws_rms (limit) | "
             "fa_rms (limit) | c1 | k1 | c2 | k2 | kp | ki |",
             "|---" * 13 + "|"]
    for _, r in frame.iterrows():
        lines.append(f"| {r.road_class} at {r.speed:g} m/s, f0 {r.f0:g} Hz | {r.design} | {r.objective:.4f} | "
                     f"{r.acc_wk_rms:.4f} | {r.dtl_rms:.1f} | {r.sws_rms * 1e3:.2f} mm "
                     f"({r.sws_limit * 1e3:.2f}) | {r.fa_rms:.1f} N ({r.fa_limit:.1f}) | "
                     f"{r.c1:.0f} | {r.k1:.0f} | {r.c2:.0f} | {r.k2:.0f} | {r.kp:.1f} | "
                     f"{r.ki:.0f} |")
    gains = frame.groupby(["road_class", "speed", "f0"], sort=False)["gain"].first()
    lines.append("")
    lines += [f"Co-design gain on {c} at {v:g} m/s (f0 {f:g} Hz): {100 * g:.2f} % lower "
              f"{objective} at equal travel and actuator force."
              for (c, v, f), g in gains.items()]
    return "\n".join(lines) + "\n"


def run(args, argv):
    t0 = time.perf_counter()
    # ---- setup ----
    roads = args.roads or [("D", 20.0, 0.0), ("D", 20.0, 0.5)]
    if args.quick:
        roads = roads[:1]
    # the wide strut box: within Table 5 both designs sit on its soft corner (c = 900,
    # k = 15000) and differ by 0.01 % in cost, the box, not the method, decides;
    # --bounds restores Table 5
    start, _ = car(args)
    bounds = design_flags.bounds_from(args, VARIABLES, ActiveParameters.from_twin(start),
                                       {**TABLE5_BOUNDS, **design_flags.WIDE_BOUNDS,
                                        **PI_BOUNDS})
    extra = tuple(args.constraints)
    x0, start_used = check_goal([RandomRoad(c, v, f0=f0) for c, v, f0 in roads], args,
                                bounds, extra)
    actuator = cli.actuator_from(args)
    out = cli.output_dir(args.out, RESULTS)  # every input checked: now write
    inputs = {"study": "codesign.py", "argv": list(argv),
              "roads": [{"class": c, "speed": v, "f0": f0} for c, v, f0 in roads],
              "bounds": {v: list(b) for v, b in bounds.items()}, "objective": args.objective,
              "constraints": [c.label for c in extra], "sws_rms_limit": args.sws_rms,
              "fa_rms_limit": args.fa_rms, "evaluator": "stationary (Lyapunov), IPOPT",
              "model": "active_pi(skyhook) on the twin accumulator",
              "versions": report.versions(),
              **({"vehicle": cli.vehicle_of(args).as_dict()} if hasattr(args, "vehicle")
                 else {}),
              **({"x0": start_used} if start_used is not None else {})}
    report.write_json(out / "codesign_inputs.json", inputs)
    # ---- design ----
    rows, timing, log = [], {}, cli.progress(args.quiet)
    for cls, v, f0 in roads:
        t = time.perf_counter()
        rows += design_road(RandomRoad(cls, v, f0=f0), args, bounds, extra, x0)
        timing[f"{cls}:{v:g}:{f0:g}_seconds"] = time.perf_counter() - t
        log(f"codesign.py: class {cls} at {v:g} m/s designed "
            f"({timing[f'{cls}:{v:g}:{f0:g}_seconds']:.1f} s)")
    frame = pd.DataFrame(rows)
    # ---- report ----
    files.write_csv(frame, out / "codesign.csv", index=False,
                    float_format=figures.CSV_FLOAT_FORMAT)
    md = markdown(frame, args.objective)
    files.write_atomic(out / "codesign.md", md)
    model, base = active_pi("skyhook"), ActiveParameters.from_twin(start)
    P = [model.p(base.replace(**{v: r[v] for v in VARIABLES})) for r in rows]
    keys = [{k: r[k] for k in ("road_class", "speed", "f0", "design")} for r in rows]
    margins = margin_table(P, model.parameters, actuator, keys)
    files.write_csv(margins, out / "codesign_margins.csv", index=False)
    timing["total_seconds"] = time.perf_counter() - t0
    report.write_json(out / "codesign_timing.json", timing)
    print(md, end="")
    bad = frame[~frame["feasible"]]
    for _, r in bad.iterrows():
        print(f"infeasible: {r.design} on {r.road_class} at {r.speed:g} m/s (f0 {r.f0:g} Hz) breaks a "
              f"constraint by {r.max_violation:.6g}")
    for _, m in margins[margins["actuator"] == "realisable"].iterrows():
        print(f"{m.design} on {m.road_class} at {m.speed:g} m/s (f0 {m.f0:g} Hz), kp = {m.kp:.1f} "
              f"kg: with a {m.delay * 1e3:g} ms actuator delay the closed loop is "
              + ("stable" if m.max_real < 0 else f"UNSTABLE (max Re = {m.max_real:.3g} 1/s)")
              + f"; delay margin {m.delay_margin:.3g} s")
    print(f"wrote {out / 'codesign.csv'}, codesign.md, codesign_margins.csv, codesign_inputs.json, "
          f"codesign_timing.json ({timing['total_seconds']:.1f} s)")
    return 0


main = cli.entry(build_parser, run)

if __name__ == "__main__":
    sys.exit(main())
