"""What the physical hydro-pneumatic strut changes: linear vs nonlinear twin accumulator.

The nonlinear model (:mod:`models.hydropneumatic`: polytropic gas springs,
quadratic orifices, end stops, a tire that can only push) linearises exactly
to the twin of Table 3, so the two agree on smooth roads and part on rough
ones. Three questions:

(a) **criteria**: linear vs nonlinear at Table 3 over ISO 8608 classes
    (``--classes``, default A-F) at ``--speed`` and over step heights
    (``--steps``, default 0.01-0.1 m), with the lift-off fraction (samples
    where the unsmoothed tire force would be negative) and the end-stop
    contacts (fraction of samples on a stop, number of contacts);
(b) **the optimal nonlinear strut per class**: the (mu, lambda)-ES over
    (c1, k1, c2, k2) (laminar valve coefficients and tangent gas
    stiffnesses; ``--box table5``, the Table 5 box, or ``--box wide``) on ``--road-seeds`` road realisations per class
    (common random numbers: every candidate sees the same roads), IPOPT on
    the multiple-shooting NLP from the ES optimum as a cross-check for
    ``--ipopt-classes``, against the linear optimum (one ES on the linear
    twin: its normalised cost does not depend on the class);
(c) **figures**: gas-spring force-travel curves at the optima, time
    histories at the roughest class, the optimum versus class.

The cost is the paper's normalised J (0.5 ACC_wk + 0.45 DTL + 0.05 SWS, each
divided by the linear passive car of Table 3 on the same road). ``--vehicle
NAME`` puts the masses and tyre of that car of :mod:`models.vehicles` under the
same struts and divides by its reference passive car instead. Outputs in
``--out`` (default: ``results/`` of the project, created if missing): ``nonlinear_classes.csv``,
``nonlinear_steps.csv``, ``nonlinear_optima.csv``, four PNGs each with its
CSV (``nonlinear_criteria``, ``nonlinear_force_travel``,
``nonlinear_history``, ``nonlinear_optimum``), ``nonlinear.json`` (inputs
and findings) and ``nonlinear_timing.json`` (wall-clock times only). (a)
does not depend on the box: ``--box wide`` runs (b) and its figures only,
into ``nonlinear_wide_optima.csv``, ``nonlinear_wide_force_travel`` and
``nonlinear_wide_optimum`` (PNG + CSV), ``nonlinear_wide.json`` and
``nonlinear_wide_timing.json``.

Examples, from the project root::

    python studies/nonlinear.py
    python studies/nonlinear.py --classes D F --max-generations 20 --ipopt-classes none
    python studies/nonlinear.py --quick --out my_folder

Bad arguments give a one-line error on stderr and exit code 2.
"""

import contextlib
import os
import sys
import time
from pathlib import Path
from unittest import mock

from design.study import cli
from design import files
from design.study import report
from design.study import figures
from studies._nonlinear_report import (findings as findings_of, plot_criteria,
                                       plot_force_travel, plot_history, plot_optimum)

import numpy as np
import pandas as pd

from design.optimize.methods import agreement, minimize
from design.paper import DESIGN_VARIABLES, RANDOM, WEIGHTS
from design.problem.problem import TimeDomainProblem
from design.evaluate.shooting import MultipleShooting
from models import hydropneumatic, twin
from models.hydropneumatic import HYDROPNEUMATIC_BOUNDS, require_finite
from models.road import ISO8608_GD, RandomRoad, StepRoad

RESULTS = Path(__file__).resolve().parents[1] / "results"
"""The default output folder, ``results/`` of the project."""
VARIABLES = DESIGN_VARIABLES
WIDE_LOWER = {"c1": 300.0, "k1": 7500.0, "c2": 300.0, "k2": 7500.0}
BOXES = {"table5": HYDROPNEUMATIC_BOUNDS,
         "wide": {v: (WIDE_LOWER[v], HYDROPNEUMATIC_BOUNDS[v][1]) for v in VARIABLES}}
"""Design boxes: Table 5 (comparable with the linear studies), and a wider one
(valves down to 300 N s/m, gas springs down to 7.5 kN/m: static stiffness >=
3.75 kN/m, body frequency >= 0.56 Hz, gas volumes <= 0.51 L each)."""
CRITERIA = ("acc_wk_rms", "acc_rms", "dtl_rms", "sws_rms", "travel_peak", "dtl_peak")
DEFAULTS = {"classes": ["A", "B", "C", "D", "E", "F"],
            "steps": [0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08, 0.09, 0.1],
            "horizon": RANDOM.horizon, "horizon_step": 5.0, "opt_horizon": 5.0, "dt": RANDOM.dt,
            "max_generations": 30, "mu": 4, "lam": 24, "road_seeds": 2, "ipopt_classes": ["D", "F"],
            "shooting": 10, "max_iter": 50}
QUICK = {"classes": ["C", "F"], "steps": [0.01, 0.1], "horizon": 1.0, "horizon_step": 1.0,
         "opt_horizon": 1.0, "dt": 2e-3, "max_generations": 3, "mu": 2, "lam": 6, "road_seeds": 1,
         "ipopt_classes": ["F"], "shooting": 2, "max_iter": 3}
"""--quick: 1 s at 2 ms, two classes, two steps, 3 generations (for the tests)."""
STEP_TIME = 0.5
"""Time of the step, s."""


def build_parser():
    """The command-line parser."""
    p = cli.Parser(
        prog="nonlinear.py",
        description="Linear vs nonlinear (hydro-pneumatic) twin-accumulator strut: criteria "
                    "over road classes and steps, the optimum per class, figures.")
    cli.add_vehicle(p.add_argument_group("vehicle"))
    g = p.add_argument_group("roads")
    g.add_argument("--classes", type=str.upper, nargs="+", choices=tuple(ISO8608_GD),
                   default=None, metavar="{A..H}", help="ISO 8608 classes (default A-F)")
    cli.flag(g, "--speed", default=20.0)
    g.add_argument("--steps", type=cli.positive_float, nargs="+", default=None,
                   help="step heights, m (default 0.01 ... 0.1 by 0.01)")
    cli.flag(g, "--road-seeds", "per class, in the optimisation (b); default 2")
    cli.flag(g, "--start", "of the optimisation (b): the nonlinear strut from its "
                           "linearisation's stationary distribution")
    g = p.add_argument_group("evaluation")
    cli.flag(g, "--horizon", "of the class comparison (a); default 20")
    cli.flag(g, "--horizon-step", f"of the steps, the step at {STEP_TIME:g} s; default 5")
    g.add_argument("--opt-horizon", type=cli.positive_float, default=None,
                   help="simulated time per road in the optimisation (b), s (default 5)")
    cli.flag(g, "--dt", "default 1e-3")
    g = p.add_argument_group("optimisers")
    cli.flag(g, "--max-generations", "default 30")
    cli.flag(g, "--mu", "default 4")
    cli.flag(g, "--lam", "default 24")
    cli.flag(g, "--seed")
    cli.flag(g, "--x0", "of the optimisation (b), every class and both cars (default Table 3)")
    g.add_argument("--ipopt-classes", type=str.upper, nargs="+", default=None,
                   metavar="{A..H|NONE}",
                   help="classes with an IPOPT cross-check (default: D F, those of them "
                        "among --classes; NONE: skip)")
    cli.flag(g, "--shooting", "of --opt-horizon; default 10")
    cli.flag(g, "--max-iter", "default 50")
    g.add_argument("--box", choices=tuple(BOXES), default="table5",
                   help="design box of (b): table5, or wide (c >= 300 N s/m, k >= 7500 N/m; "
                        "(b) only, files nonlinear_wide_*)")
    g = p.add_argument_group("output")
    cli.add_output(g)
    cli.flag(g, "--quick", "1 s at 2 ms, classes C F, steps 0.01 0.1, 3 generations, no "
                           "compilation")
    return p


def _settings(args):
    pick = cli.flag_or(args, DEFAULTS, QUICK)
    s = {k: pick(k) for k in DEFAULTS}
    s["start"] = args.start or "stationary"  # of the optimisation (b)
    if s["ipopt_classes"] == ["NONE"]:
        s["ipopt_classes"] = []
    s["classes"] = list(dict.fromkeys(s["classes"]))
    s["steps"] = sorted(set(s["steps"]))
    if args.ipopt_classes is None:  # the default: its classes among those run
        s["ipopt_classes"] = [c for c in s["ipopt_classes"] if c in s["classes"]]
    bad = [c for c in s["ipopt_classes"] if c not in s["classes"]]
    if bad:
        raise cli.UsageError(f"--ipopt-classes {' '.join(bad)}: not among the classes "
                              f"{' '.join(s['classes'])} (or give NONE)")
    cli.check_es(s["mu"], s["lam"])
    n = {k: cli.samples(s[k], s["dt"], flag=f"--{k.replace('_', '-')}")
         for k in ("horizon", "horizon_step", "opt_horizon")}
    short = [k for k in n if n[k] < 2]
    if short:
        raise cli.UsageError(f"--{short[0].replace('_', '-')} {s[short[0]]:g}: at least 2 "
                              f"samples of dt = {s['dt']:g} s")
    if not STEP_TIME < s["horizon_step"]:
        raise cli.UsageError(f"--horizon-step {s['horizon_step']:g}: the step is at "
                              f"{STEP_TIME:g} s, the horizon must be longer")
    cli.check_shooting(n["opt_horizon"], s["shooting"], " of --opt-horizon")
    x0 = cli.check_x0(getattr(args, "x0", []), BOXES[args.box], widen=False)
    if x0:  # recorded with the settings; without it they are as before
        s["x0"] = x0
    return s


def _contacts(flag):
    """Number of separate contacts (rising edges) of a 0/1 history."""
    f = np.asarray(flag) > 0.5
    return int(np.sum(f[1:] & ~f[:-1]) + f[0])



def _in_processes(jobs, processes=2):
    """The values of ``jobs`` (callables returning picklable values), in order, each
    run in a forked process, at most ``processes`` at a time (in this process where
    fork is unavailable or there is one job): the same computation, on two cores.

    Parameters
    ----------
    jobs : list of callable
    processes : int

    Raises
    ------
    RuntimeError
        A job that raised, with its message.
    """
    import multiprocessing as mp
    if len(jobs) < 2 or processes < 2 or "fork" not in mp.get_all_start_methods():
        return [job() for job in jobs]
    ctx = mp.get_context("fork")

    def child(job, conn):
        try:
            conn.send(("ok", job()))
        except BaseException as err:  # noqa: BLE001 - reported to the parent
            conn.send(("error", f"{type(err).__name__}: {err}"))
        finally:
            conn.close()

    values, running, queue = [None] * len(jobs), [], list(enumerate(jobs))
    while queue or running:
        while queue and len(running) < processes:
            i, job = queue.pop(0)
            parent, conn = ctx.Pipe(duplex=False)
            proc = ctx.Process(target=child, args=(job, conn), daemon=True)
            proc.start()
            conn.close()
            running.append((i, proc, parent))
        i, proc, parent = running.pop(0)
        kind, value = parent.recv()
        proc.join()
        if kind == "error":
            raise RuntimeError(value)
        values[i] = value
    return values

def _compare(name, roads, models, n, dt, log=None):
    """Criteria, lift-off and stop contacts of each model on each road.

    ``roads`` yields ``(value, road)`` of ``n`` samples at ``dt``, ``models``
    holds ``(label, model, p)`` (``linear``, then ``nonlinear``); returns the
    frame of one row per value and model, and the histories per value and label.
    ``log(value, rows)`` after each value.
    """
    P = models[-1][1].defaults
    evaluators = [(label, MultipleShooting(model, n, dt), p) for label, model, p in models]
    rows, histories = [], {}
    for value, road in roads:
        out, histories[value] = [], {}
        for label, ev, p in evaluators:
            res = ev.run(road, p)
            crit = require_finite(res.criteria, f"{label} strut on {name} {value}")
            h = res.history
            row = {name: value, "model": label, **{k: crit[k] for k in CRITERIA}}
            e = -h["travel"].to_numpy()  # strut extension xs - xu
            if label == "linear":  # where the linear strut would be beyond the stops
                on = (e < P.travel_compression) | (e > P.travel_rebound)
                row["lift_off_fraction"] = crit["lift_off_fraction"]
            else:
                on = h["stop_contact"].to_numpy() > 0.5
                row["lift_off_fraction"] = crit["lift_off_mean"]
            row["stop_fraction"] = float(np.mean(on))
            row["stop_contacts"] = _contacts(on)
            out.append(row)
            histories[value][label] = h
        if log:
            log(value, out)
        rows += out
    return pd.DataFrame(rows), histories


def _run(args, argv):
    # ---- setup ----
    s = _settings(args)
    out = cli.output_dir(args.out, RESULTS)
    # short runs compile slower than they evaluate: CasADi's VM, not the C compiler
    no_jit = mock.patch.dict(os.environ, {"SUSPENSION_JIT": "0"})
    with no_jit if args.quick else contextlib.nullcontext():
        return _study(args, s, out)


def _study(args, s, out):
    dt, speed, weights = s["dt"], args.speed, WEIGHTS
    box = BOXES[args.box]
    stem = "nonlinear" if args.box == "table5" else f"nonlinear_{args.box}"
    lin, nl = twin(), hydropneumatic()
    # --vehicle: its masses and tyre under the Table 3 strut, its passive car the reference
    P, lin_params = cli.on_vehicle(nl.defaults, args), cli.on_vehicle(lin.defaults, args)
    reference = ({"reference_params": cli.vehicle_of(args).passive()}
                 if hasattr(args, "vehicle") else {})
    models = (("linear", lin, lin.p(lin_params)), ("nonlinear", nl, nl.p(P)))
    log = cli.progress(args.quiet)
    timing = {}

    # ---- (a) linear vs nonlinear at Table 3 ----
    # at Table 3, whatever the box: the Table 5 run writes it, once
    t0 = time.perf_counter()
    part_a = args.box == "table5"

    def log_class(c, r):
        log(f"(a) class {c}: nonlinear/linear DTL {r[1]['dtl_rms'] / r[0]['dtl_rms']:.3f}"
            f", lift-off {r[1]['lift_off_fraction']:.3%}, stop {r[1]['stop_fraction']:.3%}")

    if part_a:
        roads = ((c, RandomRoad(c, speed).sample(dt, s["horizon"], np.random.default_rng(1)))
                 for c in s["classes"])
        classes, histories = _compare("road_class", roads, models, round(s["horizon"] / dt),
                                      dt, log_class)
        roads = ((h, StepRoad(h, STEP_TIME).sample(dt, s["horizon_step"])) for h in s["steps"])
        steps = _compare("height", roads, models, round(s["horizon_step"] / dt), dt)[0]
        log(f"(a) {len(s['steps'])} steps done")
        timing["a_criteria"] = time.perf_counter() - t0

    # ---- (b) the optimum per class ----
    t0 = time.perf_counter()
    es = {"max_generations": s["max_generations"], "mu": s["mu"], "lam": s["lam"], "seed": args.seed}
    seeds = list(range(1, s["road_seeds"] + 1))

    def roads(c):  # common random numbers: the same realisations for every candidate
        return RANDOM.replace(road_class=c, speed=speed, horizon=s["opt_horizon"], dt=dt,
                              start=s["start"],
                              seeds=tuple(seeds))

    def problem(model, c, N=1):  # from the (linearised) stationary start, by default
        return TimeDomainProblem(model, roads(c), variables=VARIABLES, bounds=box, N=N,
                                 weights=weights, params=P if model is nl else lin_params,
                                 x0=s.get("x0"), **reference)

    base = s["classes"][len(s["classes"]) // 2]  # any class: the linear cost is invariant
    lin_problem = problem(lin, base)
    lin_row = report.result_row(lin_problem, cli.check_optimum(
        minimize(lin_problem, "es", **es), "the ES of the linear twin"))
    x_lin = np.array([lin_row[v] for v in VARIABLES])
    log(f"(b) linear optimum (class {base}): cost {lin_row['cost']:.5f}")
    rows, checks = [], []
    for c in s["classes"]:
        prob = problem(nl, c, s["shooting"])
        row = report.result_row(prob, cli.check_optimum(
            minimize(prob, "es", **es), f"the ES on class {c}"))
        x = np.array([row[v] for v in VARIABLES])
        extra = {"road_class": c, "cost_linear_optimum": float(prob(x_lin[None, :])[0]),
                 "linear_cost_of_linear_optimum": float(problem(lin, c)(x_lin[None, :])[0])}
        rows.append([{**row, **extra}])
        log(f"(b) class {c}: ES cost {row['cost']:.5f} ({row['seconds']:.0f} s), "
            f"linear optimum {extra['cost_linear_optimum']:.5f}")
        if c in s["ipopt_classes"]:
            checks.append((rows[-1], c, prob, row, extra,
                           lambda prob=prob, x=x: report.result_row(
                               prob, minimize(prob, "ipopt", x0=x, max_iter=s["max_iter"]))))
    # the IPOPT cross-checks (symbolic derivatives, one core each) side by side
    for (out_rows, c, prob, row, extra, _), ip in zip(checks, _in_processes([j[-1] for j in checks])):
        agree = agreement(prob, row, ip)
        out_rows.append({**ip, **extra, "agree": agree["agree"], "verdict": agree["verdict"]})
        log(f"(b) class {c}: IPOPT cost {ip['cost']:.5f} ({ip['seconds']:.0f} s): "
            f"{agree['verdict']}")
    rows = [r for group in rows for r in group]
    optima = pd.DataFrame(rows)
    for v in VARIABLES:
        lo, hi = box[v]
        optima[f"s_{v}"] = (optima[v] - lo) / (hi - lo)
    for v in VARIABLES:
        optima[f"linear_{v}"] = lin_row[v]
    optima["linear_cost"] = lin_row["cost"]
    designs = {c: P.replace(**{v: r[v] for v in VARIABLES})
               for c, r in optima[optima.method == "es"].set_index("road_class").iterrows()}
    for i in (1, 2):  # gas volumes of the optimum (the tangent stiffness sets them)
        optima[f"gas_volume{i}_l"] = [designs[c].gas_volume(i) * 1e3 for c in optima.road_class]
    timing["b_optimise"] = time.perf_counter() - t0

    # ---- (c) figures ----
    t0 = time.perf_counter()
    rough = max(s["classes"], key=lambda c: ISO8608_GD[c])
    written = []
    if part_a:
        written += plot_criteria(classes, steps, out / f"{stem}_criteria.png")
    written += plot_force_travel(P, designs, out / f"{stem}_force_travel.png")
    if part_a:
        written += plot_history(histories[rough], rough, P, out / f"{stem}_history.png", dt)
    written += plot_optimum(optima, lin_row, box, out / f"{stem}_optimum.png")
    timing["c_figures"] = time.perf_counter() - t0

    # ---- report ----
    tables = ({"classes": classes, "steps": steps} if part_a else {}) | {
        "optima": optima.drop(columns="seconds")}
    paths = {k: out / f"{stem}_{k}.csv" for k in tables}
    for k, frame in tables.items():
        files.write_csv(frame, paths[k], index=False, float_format=figures.CSV_FLOAT_FORMAT)
    findings = findings_of(classes if part_a else None, steps if part_a else None, optima,
                         lin_row)
    inputs = {"script": "studies/nonlinear.py", "speed": speed, **s, "es": es,
              "road_seeds": seeds, "step_time": STEP_TIME, "box": args.box, "bounds": box,
              "weights": weights.__dict__, "parameters": P.as_dict(),
              "linear_optimum_class": base, "quick": args.quick,
              **({"vehicle": cli.vehicle_of(args).as_dict()} if reference else {}),
              "files": sorted(f.name for f in written + list(paths.values()))}
    report.write_json(out / f"{stem}.json", {"inputs": inputs, "findings": findings})
    timing["optimiser_seconds"] = {f"{r.method}_{r.road_class}": r.seconds
                                   for r in optima.itertuples()}
    timing["total"] = sum(v for v in timing.values() if isinstance(v, float))
    report.write_json(out / f"{stem}_timing.json", timing)

    print(f"linear vs nonlinear twin accumulator, {speed:g} m/s; (a) {s['horizon']:g} s, "
          f"(b) {len(seeds)} road(s) x {s['opt_horizon']:g} s, ES ({s['mu']}, {s['lam']}) x "
          f"{s['max_generations']}; dt {dt:g} s; {timing['total']:.0f} s")
    if part_a:
        print()
        body = [[r.road_class, r.model] + [report.fmt(getattr(r, k), 4) for k in
                                           ("acc_wk_rms", "dtl_rms", "sws_rms", "travel_peak")]
                + [f"{r.lift_off_fraction:.3%}", f"{r.stop_fraction:.3%}", str(r.stop_contacts)]
                for r in classes.itertuples()]
        print(report.format_table(body, ["class", "model", "acc_wk_rms", "dtl_rms", "sws_rms",
                                       "travel_peak", "lift-off", "on stop", "contacts"], "ll"
                                + "r" * 7))
    print()
    body = [[r.road_class, r.method] + [report.fmt(getattr(r, v), 5) for v in VARIABLES]
            + [report.fmt(r.cost, 5), report.fmt(r.cost_linear_optimum, 5)]
            for r in optima.itertuples()]
    print(report.format_table(body, ["class", "method", *VARIABLES, "cost",
                                   "cost of linear opt."], "ll" + "r" * 6))
    print()
    for line in findings["summary"]:
        print(line)
    print(f"\nwrote {len(written) + len(paths) + 2} files to {out}")
    return 0


main = cli.entry(build_parser, _run)

if __name__ == "__main__":
    sys.exit(main())
