"""Speed of the nonlinear hydro-pneumatic strut against scipy, measured in the same run.

Cases (class-D road at 20 m/s, seed 1, 20 s at 1 ms, Table 3 sizing):

* one evaluation with the multiple-shooting evaluator (RK4, one step per
  sample, compiled when a C compiler exists; the ISO 2631-1 Wk filter off so
  both sides compute the same thing);
* the peers, on the same equations written again here in numpy, criteria
  from numpy: the same fixed-step RK4 in a numpy loop (the speed peer: same
  arithmetic), and :func:`scipy.integrate.solve_ivp` (RK45, rtol 1e-8,
  atol 1e-10, at most one sample per step, the road held over each sample;
  the accuracy reference; its error control restarts at every jump of the
  held road, so it is slow);
* a 50-generation (4, 24)-ES on the nonlinear design problem (1200
  evaluations, batched), against 1200 times the numpy RK4 peer.

The criteria of the two evaluations are compared (relative difference).
:func:`benchmark_nonlinear` returns the rows; the script prints them and
writes ``results/benchmark_nonlinear.csv`` (``--out DIR`` elsewhere).
Needs scipy (``pip install ".[test]"``).

Example, from the project root::

    python studies/benchmark_nonlinear.py
"""

import sys
import time
from pathlib import Path

from design.study import cli
from design.study import report

import numpy as np
import pandas as pd

from design.optimize import minimize
from design.problem import TimeDomainProblem
from design.shooting import MultipleShooting
from models import hydropneumatic
from models.hydropneumatic import HYDROPNEUMATIC_BOUNDS
from models.parameters import GRAVITY
from models.road import RandomRoad

COMPARED = ("acc_rms", "travel_rms", "dtl_rms", "acc_peak", "travel_peak", "dtl_peak",
            "f_stop_peak", "stop_contact_mean")


def _ramp(z, w):
    s = min(max((z + w) / (2 * w), 0.0), 1.0)
    return z if z >= w else (0.0 if z <= -w else 2 * w * (s ** 3 - s ** 4 / 2))


def numpy_rhs(P):
    """``(t, x, xo) -> (xdot, outputs)`` of the strut in plain numpy (the peer's equations)."""
    g = GRAVITY
    p0 = [P.p_atm + P.ms * g / a for a in (P.area1, P.area2)]
    V0 = [P.n * p * a ** 2 / k for p, a, k in zip(p0, (P.area1, P.area2), (P.k1, P.k2))]
    A = (P.area1, P.area2)
    L = (P.ms + P.mu) * g
    eps = P.v_smooth

    def f(x, xo):
        xs, vs, xu, vu, x3 = x
        F1 = A[0] * p0[0] * ((V0[0] / (V0[0] - A[0] * (x3 - xs))) ** P.n - 1)
        F2 = A[1] * p0[1] * ((V0[1] / (V0[1] - A[1] * (xu - x3))) ** P.n - 1)
        v = vu - vs
        Fc1 = P.c1 * v + P.cq1 * v * (np.sqrt(v * v + eps * eps) - eps)
        Fc2 = F1 - F2
        fe = P.c2 * eps
        w = 2 * Fc2 / (P.c2 + np.sqrt(P.c2 ** 2 + 4 * P.cq2 * (np.sqrt(Fc2 ** 2 + fe ** 2) - fe)))
        e = xs - xu
        Fs = P.k_stop * (_ramp(P.travel_compression - e, P.s_smooth) ** 2
                         - _ramp(e - P.travel_rebound, P.s_smooth) ** 2)
        Ft = _ramp(P.kt * (xo - xu) + L, P.f_smooth)
        strut = F1 + Fc1 + Fs  # dynamic part: the weights balance at rest
        acc = strut / P.ms
        wacc = (Ft - L - strut) / P.mu
        return np.array([vs, acc, vu, wacc, vu - w]), (acc, xu - xs, Ft - L, Fs)
    return f


def _criteria(Y):
    crit = {}
    for j, name in enumerate(("acc", "travel", "dtl", "f_stop")):
        crit[f"{name}_rms"] = float(np.sqrt(np.mean(Y[:, j] ** 2)))
        crit[f"{name}_peak"] = float(np.max(np.abs(Y[:, j])))
    crit["stop_contact_mean"] = float(np.mean(Y[:, 3] != 0))
    return crit


def numpy_rk4_run(P, road, dt):
    """Simulate with RK4, one step per sample, in a numpy loop; return the criteria."""
    f = numpy_rhs(P)
    n = len(road) - 1
    x, Y = np.zeros(5), []
    for k in range(n):
        u = road[k]
        k1, y = f(x, u)
        Y.append(y)
        k2 = f(x + dt / 2 * k1, u)[0]
        k3 = f(x + dt / 2 * k2, u)[0]
        k4 = f(x + dt * k3, u)[0]
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return _criteria(np.array(Y)), 4 * n


def scipy_run(P, road, dt):
    """Simulate with solve_ivp (RK45) and return the criteria (numpy)."""
    from scipy.integrate import solve_ivp
    f = numpy_rhs(P)
    n = len(road) - 1
    x, Y = np.zeros(5), []
    T = n * dt

    def rhs(t, x):
        return f(x, road[min(int(t / dt * (1 + 1e-12)), n - 1)])[0]

    t_eval = np.arange(n) * dt
    sol = solve_ivp(rhs, (0.0, T), x, method="RK45", t_eval=t_eval, rtol=1e-8, atol=1e-10,
                    max_step=dt)
    for k in range(n):
        Y.append(f(sol.y[:, k], road[k])[1])
    return _criteria(np.array(Y)), sol.nfev


def _best(fun, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fun()
        times.append(time.perf_counter() - t0)
    return min(times), out


def benchmark_nonlinear(horizon=20.0, dt=1e-3, generations=50, repeat=5):
    """Rows ``case, seconds, ratio, note`` (see the module docstring)."""
    model = hydropneumatic()
    P = model.defaults
    road = RandomRoad("D", 20.0).profile(dt, horizon, np.random.default_rng(1))
    ev = MultipleShooting(model, len(road) - 1, dt, weighting=False)
    t0 = time.perf_counter()
    ev.kernel  # build and compile once what run_batch evaluates
    build = time.perf_counter() - t0
    p = model.p()
    ours, res = _best(lambda: ev.run_batch(road, p[None, :])[0], repeat)
    peer, (rk4, nrk) = _best(lambda: numpy_rk4_run(P, road, dt), 1)
    ivp, (crit, nfev) = _best(lambda: scipy_run(P, road, dt), 1)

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
             "ratio": float("nan"), "note": ""}]
    for k in COMPARED:
        rows.append({"case": f"criterion {k}: ours / solve_ivp", "seconds": float("nan"),
                     "ratio": res[k] / crit[k] if crit[k] else float("nan"),
                     "note": f"ours {res[k]:.8g}, solve_ivp {crit[k]:.8g}"})
    prob = TimeDomainProblem(model, [road], dt, variables=("c1", "k1", "c2", "k2"),
                             bounds=HYDROPNEUMATIC_BOUNDS)
    prob(prob.x0[None, :])  # build the batch
    t0 = time.perf_counter()
    res = minimize(prob, "es", generations=generations, mu=4, lam=24, seed=1,
                   tol_sigma=0, tol_fun=0)
    es = time.perf_counter() - t0
    rows.append({"case": f"{generations}-generation (4, 24)-ES, {res.nfev} evaluations",
                 "seconds": es, "ratio": res.nfev * peer / es,
                 "note": f"x faster than {res.nfev} x numpy RK4; cost {res.criteria['cost']:.5f}"})
    return rows


def main(argv=None):
    """Print the table and write the CSV; return the exit code."""
    parser = cli.Parser(prog="benchmark_nonlinear.py",
                         description="Time the nonlinear strut against scipy.solve_ivp.")
    parser.add_argument("--out", default="results", metavar="DIR", help="output folder")
    parser.add_argument("--generations", type=cli.positive_int, default=50,
                        help="ES generations")
    parser.add_argument("--quick", action="store_true",
                        help="tiny cases (1 s road, 2 generations; for the test)")

    def body(args):
        out = Path(args.out)
        if not out.is_dir():
            raise cli.UsageError(f"--out {args.out}: folder does not exist")
        try:
            import scipy  # noqa: F401
        except ImportError:
            raise cli.UsageError("the peer needs scipy: pip install '.[test]'") from None
        rows = (benchmark_nonlinear(horizon=1.0, generations=2, repeat=1) if args.quick
                else benchmark_nonlinear(generations=args.generations))
        frame = pd.DataFrame(rows)
        frame.to_csv(out / "benchmark_nonlinear.csv", index=False, float_format="%.6g")
        body_ = [[r["case"], report.fmt(r["seconds"], 4), report.fmt(r["ratio"], 4), r["note"]]
                 for r in rows]
        print(report.format_table(body_, ["case", "seconds", "ratio", "note"], "lrrl"))
        print(f"\nwrote {out / 'benchmark_nonlinear.csv'}")
        return 0

    return cli.run_main(parser, body, argv)


if __name__ == "__main__":
    sys.exit(main())
