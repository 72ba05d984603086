"""How fast and how exact are the Pareto fronts: IPOPT epsilon-constraint and the multi-objective ES?

Cases, each against a peer timed in the same run:

* a 30-point stationary IPOPT front of the twin (ACC (Wk) versus DTL over
  c1, k1, c2, k2 in a box wider than Table 5), warm-started along the front,
  against the same 30 solves started cold;
* an evolutionary front of the twin (population 40, 100 generations,
  stationary), against the bare cost of its evaluations (the same number of
  designs through the batched stationary evaluator);
* the accuracy of both methods on the passive car, whose front is known in
  closed form (``design.evaluate.closed_form``): relative distance of every point to
  the exact front (worst, median) and hypervolume against the exact front's.
  No point may lie below the exact front by more than :data:`FRONT_TOL`: the
  benchmark refuses such a front and exits 1
  (:func:`design.optimize.verify.check_bound`).

Every front is traced on a ``StationaryProblem`` by ``design.fronts.pareto``
(``ipopt_front``, ``es_front``), the IPOPT fronts started from the centre of
the box.

Writes ``results/benchmark_pareto.csv`` (and prints the table) and the
inputs beside it. ``--quick`` shrinks every case for a smoke test.
"""

import sys
from pathlib import Path

from design.study import cli
from design import files
from design.study import design_flags
from design.study import report
import numpy as np
import pandas as pd

from design.evaluate.closed_form import (front_distance, front_end, front_slope, pareto_set,
                                road_intensity)
from design.fronts.dominance import hypervolume
from design.fronts import es_front, ipopt_front
from design.optimize.verify import check_bound
from design.paper import WEIGHTS
from design.problem.problem import StationaryProblem
from design.study.timing import machine, timed
from models import passive, twin
from models.road import RandomRoad

RESULTS = Path(__file__).resolve().parents[1] / "results"
"""The default output folder, ``results/`` of the project."""

TWIN_VARS = ("c1", "k1", "c2", "k2")
PASSIVE_BOUNDS = {"c1": (50.0, 3000.0), "k1": (10.0, 40000.0)}
FRONT_TOL = 1e-6
"""How far (relative) a front point may lie below the exact front before the
benchmark refuses it: IPOPT's constraint tolerance (it meets the exact front to
about 1e-11)."""


def stationary(model, road, variables, bounds, constraints=()):
    """The stationary problem of `model` over `variables` and the centre of its box."""
    problem = StationaryProblem(model, road, variables=variables, bounds=bounds,
                                weights=WEIGHTS, constraints=constraints)
    return problem, problem.bounds.mean(axis=1)


def build_parser():
    parser = cli.Parser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=cli.positive_int, default=30,
                        help="points of the IPOPT fronts")
    parser.add_argument("--max-generations", type=cli.positive_int, default=100,
                        help="generations of the evolutionary fronts")
    parser.add_argument("--population", type=cli.positive_int, default=40,
                        help="population of the evolutionary fronts")
    parser.add_argument("--seed", type=cli.nonnegative_int, default=1,
                        help="seed of the evolutionary runs")
    parser.add_argument("--quick", action="store_true", help="tiny cases (smoke test)")
    cli.add_output(parser)
    return parser


def run(args, argv):
    # ---- setup ----
    out = cli.output_dir(args.out, RESULTS)
    points = 5 if args.quick else args.points
    generations = 5 if args.quick else args.max_generations
    mu = args.population
    road = RandomRoad("D", 20.0)
    rows = []
    log = cli.progress(args.quiet)

    def start(what):
        log(f"benchmark_pareto.py: {what} ...")

    def record(section, case, seconds=np.nan, peer=np.nan, value=np.nan, note=""):
        rows.append({"section": section, "case": case, "seconds": seconds,
                     "speedup_vs_peer": peer / seconds if np.isfinite(peer) else np.nan,
                     "value": value, "note": note})
        # a row without a time or a value (a time or an accuracy only) shows "-"
        time = f"{seconds:.4g} s" if np.isfinite(seconds) else "-"
        print(f"{section:<10} {case:<52} {time:>11}  value {report.cell(value, 4):<11} "
              f"{note}".rstrip(), flush=True)

    # ---- twin: IPOPT front, warm versus cold ----
    objectives = ("acc_wk_rms", "dtl_rms")
    tw, centre = stationary(twin(), road, TWIN_VARS, design_flags.WIDE_BOUNDS)
    start(f"twin: {points}-point IPOPT fronts, warm-started and cold")
    ip, t_warm = timed(lambda: ipopt_front(tw, objectives, points=points, x0=centre))
    cold, t_cold = timed(lambda: ipopt_front(tw, objectives, points=points, x0=centre,
                                             warm_start=False))
    record("ipopt", "twin, cold starts (peer)", t_cold,
           note=f"{int(cold['success'].sum())}/{len(cold)} solved, "
                f"{int(cold['iterations'].sum())} iterations")
    record("ipopt", f"twin, {points}-point front, warm-started", t_warm, peer=t_cold,
           note=f"{int(ip['success'].sum())}/{len(ip)} solved, "
                f"{int(ip['iterations'].sum())} iterations (anchors included)")

    # ---- twin: evolutionary front versus its bare evaluations ----
    start(f"twin: evolutionary front, population {mu}, {generations} generations")
    es, t_es = timed(lambda: es_front(tw, objectives, mu=mu, max_generations=generations,
                                      seed=args.seed).frame)
    nfev = es.attrs["nfev"]
    X = np.random.default_rng(0).uniform(tw.bounds[:, 0], tw.bounds[:, 1],
                                         (nfev, len(TWIN_VARS)))
    # the same evaluations as es_front's, in batches of the population
    start(f"twin: {nfev} evaluations alone (peer)")
    _, t_eval = timed(lambda: [tw.evaluate(X[i:i + mu], needed=set(objectives))
                               for i in range(0, len(X), mu)])
    record("es", f"twin evaluations alone, {nfev} designs (peer)", t_eval)
    F_es = es[list(objectives)].to_numpy()
    record("es", f"twin front, population {mu}, {generations} generations", t_es,
           peer=t_eval, note=f"{len(F_es)} non-dominated points")
    F_ip = ip[list(objectives)].to_numpy()
    ref = np.maximum(F_ip.max(axis=0), F_es.max(axis=0)) * 1.05
    hv_ip, hv_es = hypervolume(F_ip, ref), hypervolume(F_es, ref)
    record("twin", "hypervolume ES / IPOPT front", value=hv_es / hv_ip,
           note=f"reference {ref[0]:.4g} m/s^2, {ref[1]:.4g} N")

    # ---- passive: both methods against the closed form ----
    start("passive: the exact front (closed form)")
    mp = passive()
    p = mp.p()
    pp, pcentre = stationary(mp, road, ("c1", "k1"), PASSIVE_BOUNDS)
    car = (p[0], p[1], p[2], road_intensity(road))
    end = front_end(*car)
    dtl_max = 1.6 * end["dtl_rms"]
    REF = (1.1 * end["acc_rms"], dtl_max)
    exact = pareto_set(*car, points=20001, dtl_max=dtl_max)[["acc_rms", "dtl_rms"]].to_numpy()
    hv_exact = hypervolume(exact, REF)   # 20001 points: within 1e-7 of the continuous front
    eps = np.linspace(dtl_max, end["dtl_rms"] * (1 + 1e-6), points)
    start(f"passive: {points}-point IPOPT front")
    pf, t_pf = timed(lambda: ipopt_front(pp, ("acc_rms", "dtl_rms"), eps=eps, x0=pcentre))
    Fp = pf[["acc_rms", "dtl_rms"]].to_numpy()
    d = front_distance(Fp, *car)
    # no design beats the exact front (a point below it is a failure, not a result)
    check_bound(1 + d, 1.0, "the passive car's closed-form front", tol=FRONT_TOL)
    d = np.abs(d)
    record("passive", f"IPOPT {points}-point front, worst distance", t_pf, value=d.max())
    record("passive", "IPOPT front, median distance", value=float(np.median(d)))
    record("passive", "IPOPT front, hypervolume / exact", value=hypervolume(Fp, REF) / hv_exact)
    same = pareto_set(*car, points=points, dtl_max=dtl_max)[["acc_rms", "dtl_rms"]].to_numpy()
    record("passive", f"exact front at the same {points} limits, hypervolume / exact",
           value=hypervolume(same, REF) / hv_exact, note="the deficit of a finite sample")
    pc, _ = stationary(mp, road, ("c1", "k1"), PASSIVE_BOUNDS,
                       constraints=[("dtl_rms", "<=", dtl_max)])
    for seed in (args.seed, args.seed + 1, args.seed + 2):
        start(f"passive: evolutionary front, seed {seed}")
        pr, t_pr = timed(lambda: es_front(pc, ("acc_rms", "dtl_rms"), mu=mu,
                                          max_generations=generations, seed=seed).frame)
        Fr = pr[["acc_rms", "dtl_rms"]].to_numpy()
        dc = front_distance(Fr, *car)
        check_bound(1 + dc, 1.0, "the passive car's closed-form front", tol=FRONT_TOL)
        ds = front_distance(Fr, *car, surface=True)
        record("passive", f"ES front seed {seed}, worst distance to the curve", t_pr,
               value=float(np.abs(dc).max()),
               note=f"to the dominated region: {ds.max():.2e}; {len(Fr)} points")
        record("passive", f"ES front seed {seed}, median distance", value=float(np.median(dc)))
        record("passive", f"ES front seed {seed}, hypervolume / exact",
               value=hypervolume(Fr, REF) / hv_exact)
    # the slope of the front: multiplier against the closed form's dA/dD
    slope = front_slope(Fp[1:-1, 0], *car)
    rel = np.max(np.abs(pf["multiplier"].to_numpy()[1:-1] / -slope - 1))
    record("passive", "IPOPT multiplier vs closed-form slope, max rel diff", value=float(rel))

    # ---- report ----
    files.write_csv(pd.DataFrame(rows), out / "benchmark_pareto.csv", index=False)
    report.write_json(out / "benchmark_pareto_inputs.json", {
        **machine(), "points": points, "max_generations": generations, "population": mu,
        "seed": args.seed, "twin_bounds": design_flags.WIDE_BOUNDS,
        "passive_bounds": PASSIVE_BOUNDS,
        "road": {"class": road.road_class, "speed": road.speed, "f0": road.f0},
        "quick": args.quick})
    print(f"\nwrote {out / 'benchmark_pareto.csv'}")
    return 0


main = cli.entry(build_parser, run)

if __name__ == "__main__":
    sys.exit(main())
