"""Speed of the semi-active car against the compiled nonlinear strut, measured in the same run.

Cases (class-D road at 20 m/s, seed 1, 20 s at 1 ms, RK4 with one step per
sample, the ISO 2631-1 Wk filter on, every criterion; Table 3):

* one evaluation of a law (``--law``, continuous skyhook by default) on the
  generated-C fast path (:mod:`design.evaluate.nonlinear_kernel`) against one
  evaluation of the nonlinear hydro-pneumatic strut on the same path (the
  peer: the target is at most 1.5x its time);
* 40 designs per call, 2 threads, per design, against the peer's batch per
  design (target: at least as fast);
* a 50-generation (4, 24)-ES on the law's gain (1201 evaluations, batched,
  from the stationary start, no warm-up: the road as the ES of the other
  benchmarks sees it), against 1201 single evaluations of the peer (target:
  under 5 s);
* the clairvoyant bound on a 1 s road (single shooting, 20 IPOPT iterations):
  seconds per iteration, against one law evaluation of the same road.

The millisecond cases are the median of many calls. Writes
``results/benchmark_semi_active.csv`` (``--out DIR`` elsewhere).

Example, from the project root::

    python studies/benchmark_semi_active.py
"""

import sys
from pathlib import Path

import numpy as np

from design.evaluate.shooting import MultipleShooting
from design.optimize.clairvoyant import clairvoyant_bound
from design.optimize.methods import minimize
from design.optimize.semi_active import gain_bounds, law_for, semi_active_problem
from design.paper import RANDOM
from design.study import cli, report
from design.study.timing import median_time, timed
from models import hydropneumatic
from models.laws import LAWS
from models.road import RandomRoad
from models.semi_active import semi_active, semi_active_parameters

RESULTS = Path(__file__).resolve().parents[1] / "results"
"""The default output folder, ``results/`` of the project."""


def benchmark_semi_active(law="skyhook", horizon=20.0, dt=1e-3, generations=50, repeat=5,
                          clairvoyant_iterations=20, log=None):
    """Rows ``case, seconds, ratio, note`` (see the module docstring); ``log(text)``
    (optional) is told each case as it starts."""
    def start(what):
        if log is not None:
            log(f"benchmark_semi_active.py: {what} ...")
    road = RandomRoad("D", 20.0).profile(dt, horizon, np.random.default_rng(1))
    n = len(road) - 1
    the_law = law_for(law)
    params = semi_active_parameters(the_law)
    params = params.replace(**gain_bounds(the_law, params)[0])
    model = semi_active(the_law, defaults=params)
    peer = hydropneumatic()
    evs = MultipleShooting(model, n, dt)
    evp = MultipleShooting(peer, n, dt)
    p, q = model.p(), peer.p()
    start("compiling both kernels")
    _, build = timed(lambda: (evs.criteria(road, p[None]), evp.criteria(road, q[None])))
    many = 10 * repeat
    start("one evaluation each")
    one_p = median_time(lambda: evp.criteria(road, q[None]), many)
    one_s = median_time(lambda: evs.criteria(road, p[None]), many)
    lam = 40
    rng = np.random.default_rng(0)
    Ps = np.tile(p, (lam, 1))
    Qs = np.tile(q, (lam, 1))
    gain = model.parameters.index(next(iter(the_law.gains))) if the_law.gains else \
        model.parameters.index("c_max")
    Ps[:, gain] *= rng.uniform(0.5, 1.5, lam)
    Qs[:, peer.parameters.index("c1")] *= rng.uniform(0.7, 1.5, lam)
    start("40 designs per call")
    evs.criteria(road, Ps), evp.criteria(road, Qs)
    many_p = median_time(lambda: evp.criteria(road, Qs, threads=2), 2 * repeat) / lam
    many_s = median_time(lambda: evs.criteria(road, Ps, threads=2), 2 * repeat) / lam
    rows = [{"case": "one evaluation, hydro-pneumatic strut (fast path)", "seconds": one_p,
             "ratio": 1.0, "note": "peer"},
            {"case": f"one evaluation, semi-active {the_law.name} (fast path)", "seconds": one_s,
             "ratio": one_s / one_p, "note": "x the peer's time (target <= 1.5)"},
            {"case": f"{lam} designs per call, 2 threads, per design, hydro-pneumatic",
             "seconds": many_p, "ratio": 1.0, "note": "peer of the next row"},
            {"case": f"{lam} designs per call, 2 threads, per design, semi-active",
             "seconds": many_s, "ratio": many_s / many_p,
             "note": "x the peer's time per design (target <= 1)"},
            {"case": "build and compile both kernels (once)", "seconds": build,
             "ratio": float("nan"), "note": "generated C"}]
    if the_law.gains:
        prob = semi_active_problem(the_law, "table3", RANDOM.replace(horizon=horizon, dt=dt),
                                   warmup=0.0)
        start(f"a {generations}-generation (4, 24)-ES on {the_law.name}")
        prob(np.vstack([prob.x0, prob.x0]))  # build (compile) the batch: not timed
        res, es = timed(lambda: minimize(prob, "es", max_generations=generations, mu=4, lam=24,
                                         seed=1, tol_sigma=0, tol_fun=0))
        rows.append({"case": f"{generations}-generation (4, 24)-ES on {the_law.name}, "
                             f"{res.nfev} evaluations", "seconds": es,
                     "ratio": es / (res.nfev * one_p),
                     "note": f"x {res.nfev} single peer evaluations (target: under 5 s); "
                             f"cost {res.fun:.5f}"})
    if clairvoyant_iterations:
        start("the clairvoyant bound on a 1 s road")
        pb = semi_active_problem(the_law, "table3", RANDOM.replace(horizon=min(1.0, horizon),
                                                                   dt=dt), warmup=0.0,
                                 variables=None if the_law.gains else ("c_max",))
        b = clairvoyant_bound(pb, max_iter=clairvoyant_iterations)
        per = b.seconds / max(b.iterations, 1)
        one = median_time(lambda: pb.evaluator.criteria(pb.roads[0], pb.full(pb.x0[None])),
                          many)
        rows.append({"case": f"clairvoyant bound, {pb.evaluator.n} samples, single shooting, per "
                             "IPOPT iteration", "seconds": per, "ratio": per / one,
                     "note": f"x one law evaluation of the road; {b.iterations} iterations, "
                             f"build {b.build_seconds:.2f} s"})
    return rows


def main(argv=None):
    """Print the table and write the CSV; return the exit code."""
    parser = cli.Parser(prog="benchmark_semi_active.py",
                        description="Time the semi-active car against the nonlinear strut.")
    cli.add_output(parser)
    parser.add_argument("--law", choices=tuple(n for n in LAWS), default="skyhook",
                        help="the law timed")
    parser.add_argument("--max-generations", type=cli.positive_int, default=50,
                        help="ES generations")
    parser.add_argument("--quick", action="store_true",
                        help="tiny cases (1 s road, 2 generations; for the test)")

    def body(args):
        out = cli.output_dir(args.out, RESULTS)
        log = cli.progress(args.quiet)
        rows = (benchmark_semi_active(args.law, horizon=1.0, generations=2, repeat=1,
                                      clairvoyant_iterations=2, log=log) if args.quick
                else benchmark_semi_active(args.law, generations=args.max_generations,
                                           log=log))
        report.write_benchmark(out, "benchmark_semi_active", rows)
        return 0

    return cli.run_main(parser, body, argv)


if __name__ == "__main__":
    sys.exit(main())
