"""Speed of the nonlinear hydro-pneumatic strut against scipy, measured in the same run.

Cases (class-D road at 20 m/s, seed 1, 20 s at 1 ms, Table 3 sizing):

* one evaluation with the multiple-shooting evaluator (RK4, one step per
  sample, the generated-C fast path of :mod:`design.evaluate.nonlinear_kernel` when a
  C compiler exists; the ISO 2631-1 Wk filter off so both sides compute the
  same thing): every criterion, and only those the C loop computes;
* "the limit": the same RK4 and criteria as a plain C loop
  (``studies/limit_nonlinear.c``, compiled here with the fast path's flags
  and the C library's vector ``pow``), one design and 40 designs in lockstep,
  against ours on one design and on 40 designs per call (1 and 2 threads),
  with the largest criteria difference between the two;
* the peers, on the same equations written again in numpy
  (:mod:`models.hydropneumatic_numpy`), criteria from numpy: the same
  fixed-step RK4 in a numpy loop (the speed peer: same arithmetic), and
  :func:`scipy.integrate.solve_ivp` (RK45, rtol 1e-8, atol 1e-10, at most
  one sample per step, the road held over each sample; the accuracy
  reference; its error control restarts at every jump of the held road, so
  it is slow);
* a 50-generation (4, 24)-ES on the nonlinear design problem (1200
  evaluations, batched), against 1200 times the numpy RK4 peer.

The criteria of the evaluations are compared (relative difference). The
millisecond cases are the median of many calls, the C loop's and ours alike.
:func:`benchmark_nonlinear` returns the rows; the script prints them and
writes ``results/benchmark_nonlinear.csv`` (``--out DIR`` elsewhere).
Needs scipy: the bench extra, ``pip install -e ".[bench]"``.

Example, from the project root::

    python studies/benchmark_nonlinear.py
"""

import ctypes
import sys
from pathlib import Path

from design.study import cli
from design import files
from design.study import report

import numpy as np
import pandas as pd

from design.evaluate.jit import compile_library
from design.evaluate.nonlinear_kernel import MATH_FLAGS
from design.optimize.methods import minimize
from design.paper import WEIGHTS
from design.problem.problem import TimeDomainProblem
from design.evaluate.shooting import MultipleShooting
from design.study.timing import median_time, timed
from models import hydropneumatic
from models.hydropneumatic import HYDROPNEUMATIC_BOUNDS, HydropneumaticParameters
from models.hydropneumatic_numpy import rk4_criteria, solve_ivp_criteria
from models.road import RandomRoad

RESULTS = Path(__file__).resolve().parents[1] / "results"
"""The default output folder, ``results/`` of the project."""

COMPARED = ("acc_rms", "travel_rms", "dtl_rms", "acc_peak", "travel_peak", "dtl_peak",
            "f_stop_peak", "stop_contact_mean")
LIMIT_C = Path(__file__).resolve().parent / "limit_nonlinear.c"
LIMIT_CRITERIA = tuple(f"{o}_{s}" for s in ("rms", "peak") for o in
                       ("acc", "travel", "dtl", "f_stop")) + ("stop_contact_mean",)
"""What the C loop computes, in the order of its accumulators (sums of squares
and peaks of four outputs, the fraction of samples on a stop)."""


class Limit:
    """The plain C loop of ``studies/limit_nonlinear.c``, one design and ``D``
    in lockstep."""

    D = 40

    def __init__(self):
        lib = compile_library(f"#define D {self.D}\n" + LIMIT_C.read_text(), flags=MATH_FLAGS,
                              libs=("-lmvec",))
        vp = ctypes.c_void_p
        self._one, self._many = lib.limit_one, lib.limit_lockstep
        for fn in (self._one, self._many):
            fn.argtypes = [ctypes.c_int, ctypes.c_double, vp, vp, vp]
            fn.restype = None

    @staticmethod
    def parameters(model, P):
        """The loop's parameter rows ``(k, NPRM)`` of the designs ``P`` ``(k, n_p)``."""
        rows = []
        for p in P:
            q = HydropneumaticParameters(**dict(zip(model.parameters, map(float, p))))
            rows.append([q.ms, q.mu, q.kt, q.c1, q.cq1, q.c2, q.cq2, q.area1, q.area2,
                         q.static_pressure(1), q.static_pressure(2), q.gas_volume(1),
                         q.gas_volume(2), q.n, q.v_smooth, q.travel_compression,
                         q.travel_rebound, q.k_stop, q.s_smooth, q.f_smooth])
        return np.array(rows)

    def call(self, model, road, dt, P):
        """A call running the loop on ``road`` for the designs ``P`` (one, or ``D``
        in lockstep), and a function of its result giving the criteria per design."""
        u = np.ascontiguousarray(road[:-1], float)
        n, k = u.size, P.shape[0]
        if k not in (1, self.D):
            raise ValueError(f"the loop runs 1 or {self.D} designs, not {k}")
        prm = np.ascontiguousarray(self.parameters(model, P).T if k > 1
                                   else self.parameters(model, P)[0])
        acc = np.zeros((9, k))
        fn = self._one if k == 1 else self._many

        def run():
            fn(n, dt, u.ctypes.data, prm.ctypes.data, acc.ctypes.data)
            return acc

        def criteria(a):
            out = np.concatenate([np.sqrt(a[:4] / n), a[4:8], a[8:] / n])
            return [dict(zip(LIMIT_CRITERIA, map(float, col))) for col in out.T]
        return run, criteria


def largest_difference(a, b):
    """Largest relative difference of two lists of criteria dicts (over the keys of ``b``)."""
    return max(abs(x[k] - y[k]) / max(abs(y[k]), 1e-300) for x, y in zip(a, b) for k in y)


def _best(fun, repeat):
    """The fastest of ``repeat`` calls of ``fun()``: ``(seconds, result)``."""
    result, seconds = min((timed(fun) for _ in range(repeat)), key=lambda run: run[1])
    return seconds, result


def benchmark_nonlinear(horizon=20.0, dt=1e-3, generations=50, repeat=5, log=None):
    """Rows ``case, seconds, ratio, note`` (see the module docstring); ``log(text)``
    (optional) is told each case as it starts."""
    def start(what):
        if log is not None:
            log(f"benchmark_nonlinear.py: {what} ...")
    model = hydropneumatic()
    P = model.defaults
    road = RandomRoad("D", 20.0).profile(dt, horizon, np.random.default_rng(1))
    ev = MultipleShooting(model, len(road) - 1, dt, weighting=False)
    p = model.p()
    # build and compile once what criteria evaluates (the fast path's kernel, else the
    # symbolic one)
    start("building and compiling the evaluator")
    _, build = timed(lambda: ev.criteria(road, p[None, :]) if ev.fast else ev.kernel)
    many = 10 * repeat   # millisecond cases: the median of many calls
    start("one evaluation, ours")
    res = ev.criteria(road, p[None, :])[0]
    ours = median_time(lambda: ev.criteria(road, p[None, :]), many)
    start("one evaluation, numpy RK4 loop (peer)")
    (rk4, nrk), peer = timed(lambda: rk4_criteria(P, road, dt))
    start("one evaluation, solve_ivp RK45 (accuracy reference)")
    (crit, nfev), ivp = timed(lambda: solve_ivp_criteria(P, road, dt))

    def diff(a, b):
        return max(abs(a[k] - b[k]) / max(abs(b[k]), 1e-12) for k in COMPARED)

    rows = [{"case": "one evaluation, numpy RK4 loop (same scheme)", "seconds": peer,
             "ratio": 1.0, "note": f"speed peer; {nrk} right-hand sides"},
            {"case": "one evaluation, solve_ivp RK45 (rtol 1e-8)", "seconds": ivp,
             "ratio": peer / ivp, "note": f"accuracy reference; {nfev} right-hand sides"},
            {"case": "one evaluation, ours (RK4, M = 1)", "seconds": ours, "ratio": peer / ours,
             "note": f"x faster than numpy RK4; criteria differ from it by {diff(res, rk4):.1e}"
                     f" and from solve_ivp by {diff(res, crit):.1e} relative at most"},
            {"case": "build and compile the evaluator (once)", "seconds": build,
             "ratio": float("nan"),
             "note": "fast path (generated C)" if ev.fast else "symbolic path"}]
    start("the limit: a plain C loop (compiling it), one design and 40 in lockstep")
    rows += _limit_rows(model, ev, road, dt, p, ours, many, repeat)
    for k in COMPARED:
        rows.append({"case": f"criterion {k}: ours / solve_ivp", "seconds": float("nan"),
                     "ratio": res[k] / crit[k] if crit[k] else float("nan"),
                     "note": f"ours {res[k]:.8g}, solve_ivp {crit[k]:.8g}"
                             + ("" if crit[k] else " (no ratio: solve_ivp's is 0)")})
    prob = TimeDomainProblem(model, [road], dt, variables=("c1", "k1", "c2", "k2"),
                             bounds=HYDROPNEUMATIC_BOUNDS, weights=WEIGHTS)
    start(f"a {generations}-generation (4, 24)-ES")
    prob(np.vstack([prob.x0, prob.x0]))  # build (compile) the batch: not timed
    res, es = timed(lambda: minimize(prob, "es", max_generations=generations, mu=4, lam=24, seed=1,
                                     tol_sigma=0, tol_fun=0))
    rows.append({"case": f"{generations}-generation (4, 24)-ES, {res.nfev} evaluations",
                 "seconds": es, "ratio": res.nfev * peer / es,
                 "note": f"x faster than {res.nfev} x numpy RK4; cost {res.criteria['cost']:.5f}"})
    return rows


def _limit_rows(model, ev, road, dt, p, ours, many, repeat):
    """Ours against the plain C loop: one design, and 40 designs per call."""
    limit = Limit()
    need = LIMIT_CRITERIA
    run, crit = limit.call(model, road, dt, p[None, :])
    c_one = median_time(run, many)
    ours_need = median_time(lambda: ev.criteria(road, p[None, :], needed=need), many)
    d_one = largest_difference(ev.criteria(road, p[None, :], needed=need), crit(run()))
    lam = limit.D
    prob = TimeDomainProblem(model, [road], dt, variables=("c1", "k1", "c2", "k2"),
                             bounds=HYDROPNEUMATIC_BOUNDS, weights=WEIGHTS)
    P40 = prob.full(prob.from_unit(np.random.default_rng(0).random((lam, 4))))
    run40, crit40 = limit.call(model, road, dt, P40)
    c_many = median_time(run40, 2 * repeat)
    b1 = median_time(lambda: ev.criteria(road, P40, threads=1, needed=need), 2 * repeat)
    b2 = median_time(lambda: ev.criteria(road, P40, threads=2, needed=need), 2 * repeat)
    d_many = largest_difference(ev.criteria(road, P40, needed=need), crit40(run40()))
    nan = float("nan")
    return [
        {"case": "the limit: plain C loop, one design", "seconds": c_one, "ratio": 1.0,
         "note": "peer of the rows below; studies/limit_nonlinear.c"},
        {"case": "one evaluation, ours, the C loop's 9 criteria", "seconds": ours_need,
         "ratio": ours_need / c_one, "note": f"x the C loop's time (target <= 1.5); criteria "
                                            f"differ from it by {d_one:.1e} relative at most"},
        {"case": "one evaluation, ours, every criterion", "seconds": ours,
         "ratio": ours / c_one, "note": "x the C loop's time (more outputs than it computes)"},
        {"case": f"the limit: plain C loop, {lam} designs in lockstep, per design",
         "seconds": c_many / lam, "ratio": c_many / lam / c_one,
         "note": "x the one-design C loop's time per design"},
        {"case": f"{lam} designs per call, ours, 1 thread, per design", "seconds": b1 / lam,
         "ratio": b1 / lam / c_one, "note": "x the one-design C loop's time per design"},
        {"case": f"{lam} designs per call, ours, 2 threads, per design", "seconds": b2 / lam,
         "ratio": b2 / lam / c_one,
         "note": f"x the one-design C loop's time per design (target <= 0.5); criteria "
                 f"differ from the lockstep C loop by {d_many:.1e} relative at most"},
        {"case": "largest criteria difference, ours vs the C loop", "seconds": nan,
         "ratio": max(d_one, d_many), "note": "relative, one design and 40"}]


def main(argv=None):
    """Print the table and write the CSV; return the exit code."""
    parser = cli.Parser(prog="benchmark_nonlinear.py",
                         description="Time the nonlinear strut against scipy.solve_ivp.")
    cli.add_output(parser)
    parser.add_argument("--max-generations", type=cli.positive_int, default=50,
                        help="ES generations")
    parser.add_argument("--quick", action="store_true",
                        help="tiny cases (1 s road, 2 generations; for the test)")

    def body(args):
        out = cli.output_dir(args.out, RESULTS)
        cli.check_installed("scipy.integrate", "bench", "the peer solve_ivp")
        log = cli.progress(args.quiet)
        rows = (benchmark_nonlinear(horizon=1.0, generations=2, repeat=1, log=log) if args.quick
                else benchmark_nonlinear(generations=args.max_generations, log=log))
        files.write_csv(pd.DataFrame(rows), out / "benchmark_nonlinear.csv", index=False,
                                  float_format="%.6g")
        # a row without a time (an accuracy check) or a ratio shows "-"
        body_ = [[r["case"], report.cell(r["seconds"], 4), report.cell(r["ratio"], 4),
                  r["note"]] for r in rows]
        print(report.format_table(body_, ["case", "seconds", "ratio", "note"], "lrrl"))
        print(f"\nwrote {out / 'benchmark_nonlinear.csv'}")
        return 0

    return cli.run_main(parser, body, argv)


if __name__ == "__main__":
    sys.exit(main())
