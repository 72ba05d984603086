"""How fast are the evaluators and optimisers, against peers measured in the same run?

Every speed is a ratio against a peer timed in the same process on the same
input, never an absolute promise:

* one twin-accumulator evaluation (20 s class-D road at 1 ms, Wk filter on)
  by our evaluator (the linear fast path; the symbolic path compiled and in
  CasADi's virtual machine) versus ``scipy.signal.lsim`` of the exact
  system, the road linear between its samples (``interp=True``, as every
  evaluator takes the random road, :mod:`models.road`), plus numpy criteria,
  with the criteria compared;
* "the limit": the same recursion and criteria as a plain dense C loop
  (``studies/limit.c``, -O3, multiply-adds fused), one design and 40 designs
  in lockstep, against one fast-path evaluation and a 40-design batch (1 and
  2 threads); the
  largest criteria difference between the fast and the symbolic path;
* the stationary (Lyapunov) evaluation, one call and per design in a batch;
* the half car (twin struts, the rear road delayed): one evaluation, its
  recursion alone and one evaluation of the paper's criteria only against the quarter
  car's (the median and the fastest call), batches of 64 and 256 designs per
  design and state against the quarter car's, and the stationary evaluator with
  the exact delay per design (``--half-car``: this section alone, into
  ``benchmark_half_car.csv``);
* ES throughput: a lambda = 40 batch in one mapped call versus the same 40
  one by one;
* ``problem(x)`` and ``problem.evaluate(x)`` (one design, and 40) against the
  kernel they wrap, the evaluator's fast path on the objective's criteria;
* wall time of a full 50-generation ES and of the IPOPT cross-checks (where
  the shooting NLP's time goes: IPOPT's timing statistics), and of the
  shooting NLP of ``min ACC`` with ``sws_rms <= 0.02`` against the same
  without the constraint;
* designs per second of a sweep: serial, batched with threads, on a
  2-worker Dask LocalCluster (when ``distributed`` is installed), through
  :func:`design.sweep.sweep`, and with the stationary evaluator;
* the compile cache (:mod:`design.evaluate.jit`): a new process's first
  ``problem(x)`` (the fast path's kernel), its first symbolic compiled
  evaluation and a whole ``optimize_random.py --quick`` run, each with an empty
  cache folder (cold: it compiles, the peer) and with the folder it filled (warm);
  ``--quick``: the first ``problem(x)`` alone.

Writes ``results/benchmark.csv`` (and prints the table) and
``results/benchmark_inputs.json`` (the inputs and the machine: CPU model,
cores, load average), the same pair ``benchmark_half_car*`` for the half car, then runs ``benchmark_nonlinear.py`` (the nonlinear
strut against numpy RK4 and ``scipy.integrate.solve_ivp``, and a
50-generation ES on it), ``benchmark_pareto.py`` (the IPOPT and
evolutionary Pareto fronts), ``benchmark_dampers.py`` (the shock measures
and the tabulated strut against the plain car), ``benchmark_semi_active.py``
(a semi-active law against the nonlinear strut) and ``benchmark_preview.py`` (the LQ
limits with preview against the limit without), which write tables of their own, unless
``--core-only``. ``--quick`` shrinks
every case for the test. The peers need the bench extra (scipy) and the Dask
row the dask extra: ``pip install -e ".[bench,dask]"``.
"""

import ctypes
import math
import os
import sys
from pathlib import Path

from design.study import cli
from design import files
from design.study import report
import numpy as np
import pandas as pd

from design.evaluate.criteria import PAPER_CRITERIA, criteria_from_history
from design.evaluate.jit import compile_library
from design.optimize.methods import minimize
from design.paper import RANDOM, TABLE5_BOUNDS, twin_problem
from design.evaluate.shooting import MultipleShooting
from design.evaluate.stationary import Stationary
from design.study.timing import machine, median_time, timed
from models import twin
from models.road import RandomRoad
from models.weighting import with_wk


def lsim_criteria(model, road, p, dt, n):
    """The peer: exact simulation with scipy.signal.lsim, the road linear between its
    samples (first-order hold, ``interp=True``), criteria by numpy."""
    cli.check_installed("scipy.signal", "bench", "the peer scipy.signal.lsim")
    from scipy import signal
    A, B, C, D = model.linearize(p)
    t = np.arange(n) * dt
    _, y, _ = signal.lsim(signal.StateSpace(A, B, C, D), np.asarray(road)[:n], t, interp=True)
    return criteria_from_history(y, model.outputs, model.static_load(p))


LIMIT_C = Path(__file__).resolve().parent / "limit.c"
RESULTS = Path(__file__).resolve().parents[1] / "results"
"""The default output folder, ``results/`` of the project."""


class Limit:
    """The plain C loop of ``studies/limit.c`` for the evaluator ``ev``'s map:
    dense ``Phi, Gamma`` of the same fixed-step scheme (of the shifted state of the
    road linear between its samples, :mod:`design.evaluate.linear_kernel`), ``C``
    and ``D + C G`` from ``model.linearize`` (the outputs of the twin car are
    linear)."""

    D = 40

    def __init__(self, ev, model):
        self.ev, self.model = ev, model
        lm = ev.linear_map
        head = "".join(f"#define {k} {v}\n" for k, v in
                       dict(NX=lm.nx, NU=lm.nu, NY=lm.ny, D=self.D).items())
        # the compiler free to fuse multiply-adds, as ours writes them out
        lib = compile_library(head + LIMIT_C.read_text(), flags=["-ffp-contract=fast"])
        vp = ctypes.c_void_p
        self._one, self._many = lib.limit_one, lib.limit_lockstep
        self._one.argtypes = [ctypes.c_int] + [vp] * 6 + [ctypes.c_double, ctypes.c_int, vp]
        self._many.argtypes = [ctypes.c_int] + [vp] * 7 + [ctypes.c_int, vp]
        self.idtl = model.output_index("dtl")

    def matrices(self, P):
        lm = self.ev.linear_map
        Phi, Gam, G = lm.matrices(lm.coefficients(P))
        CD = [self.model.linearize(p)[2:] for p in P]
        C = np.array([c for c, _ in CD])
        load = np.array([self.model.static_load(p) for p in P])
        return Phi, Gam, C, np.array([d for _, d in CD]) + C @ G, load

    def _bind(self, fn, road, arrs, load, acc):
        """A call of the C function ``fn`` on the prepared arrays, its result in ``acc``."""
        u = np.ascontiguousarray(self.ev.inputs(road)[:self.ev.model.nu].T)  # starts at rest
        w = np.ascontiguousarray(self.ev.window().ravel())
        args = (w.size, *(a.ctypes.data for a in arrs), u.ctypes.data, w.ctypes.data,
                load if isinstance(load, float) else load.ctypes.data, self.idtl,
                acc.ctypes.data)

        keep = (arrs, u, w, load)   # the pointers in args stay valid while call lives

        def call():
            fn(*args)
            return acc if keep else None
        return call

    def one(self, road, p):
        """A call running the loop for design ``p`` (matrices prepared outside)."""
        Phi, Gam, C, Dm, load = self.matrices(p[None, :])
        arrs = [np.ascontiguousarray(a[0]) for a in (Phi, Gam, C, Dm)]
        return self._bind(self._one, road, arrs, float(load[0]),
                          np.zeros(3 * self.model.ny + 1))

    def lockstep(self, road, P):
        """A call running the loop for the ``D`` designs ``P`` in lockstep."""
        Phi, Gam, C, Dm, load = self.matrices(P)
        assert P.shape[0] == self.D
        arrs = [np.ascontiguousarray(np.moveaxis(a, 0, -1)) for a in (Phi, Gam, C, Dm)]
        return self._bind(self._many, road, arrs, np.ascontiguousarray(load),
                          np.zeros((3 * self.model.ny + 1, self.D)))

    def difference(self, road, P, crit):
        """Largest relative difference of the RMS values against ours."""
        acc = self.one(road, P[0])()
        count = self.ev.window().sum()
        return max(abs(np.sqrt(acc[j] / count) / crit[f"{o}_rms"] - 1)
                   for j, o in enumerate(self.model.outputs))


def path_difference(fast, slow, road, P):
    """Largest difference of the criteria between the two paths: relative for
    RMS, peak and fractions; for means, relative to the output's RMS."""
    rel = scaled = 0.0
    for a, b in zip(fast.criteria(road, P), slow.criteria(road, P)):
        for k, v in b.items():
            if k.endswith("_mean"):
                scaled = max(scaled, abs(a[k] - v) / b[k[:-5] + "_rms"])
            elif v != 0:
                rel = max(rel, abs(a[k] / v - 1))
            else:
                rel = max(rel, abs(a[k]))
    return rel, scaled


def ipopt_summary(result):
    """Where an IPOPT run's time went, from its statistics (``solve(...).stats``)."""
    st, total = result.stats, result.seconds
    parts = {k: st.get(f"t_wall_nlp_{k}", 0.0) for k in ("f", "grad_f", "g", "jac_g")}
    rest = total - sum(parts.values()) - result.build_seconds
    return (" ".join(f"{k} {v:.2f}s" for k, v in parts.items())
            + f" setup {result.build_seconds:.2f}s ipopt+linear solver+other {rest:.2f}s"
            + f" ({st.get('iter_count', -1)} it)")


def build_parser():
    parser = cli.Parser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=cli.positive_int, default=7,
                        help="timed repetitions per case (the median is reported)")
    parser.add_argument("--designs", type=cli.positive_int, default=10000,
                        help="designs of the sweep benchmark")
    parser.add_argument("--quick", action="store_true", help="tiny cases (for the test)")
    cli.add_output(parser)
    parser.add_argument("--half-car", action="store_true",
                        help="only the half car against the quarter car "
                             "(benchmark_half_car.csv)")
    parser.add_argument("--core-only", action="store_true",
                        help="skip the nonlinear strut's, the Pareto fronts' and the semi-active "
                             "benchmarks (benchmark_nonlinear.py, benchmark_pareto.py, "
                             "benchmark_semi_active.py)")
    return parser


def run(args, argv):
    # ---- setup ----
    out = cli.output_dir(args.out, RESULTS)
    cli.check_installed("scipy.signal", "bench", "the peer scipy.signal.lsim")  # before any work
    horizon = 2.0 if args.quick else 20.0
    dt = 1e-3
    n = int(round(horizon / dt))
    repeat = 2 if args.quick else args.repeat
    designs = min(args.designs, 200) if args.quick else args.designs
    generations = 3 if args.quick else 50
    road = RandomRoad().profile(dt, horizon, 1)
    model = twin()
    p = model.p()
    rows = []
    log = cli.progress(args.quiet)

    def start(what):
        log(f"benchmark.py: {what} ...")

    def record(section, case, seconds, items=1, peer=None, note=""):
        row = {"section": section, "case": case, "seconds": seconds,
               "per_item_s": seconds / items, "items_per_s": items / seconds,
               "speedup_vs_peer": (peer / seconds) if peer else np.nan, "note": note}
        rows.append(row)
        print(table_line(row), flush=True)

    def write(name):
        files.write_csv(pd.DataFrame(rows), out / name, index=False)
        report.write_json(out / name.replace(".csv", "_inputs.json"), {
            **machine(), "load_average_at_end": [round(v, 2) for v in os.getloadavg()],
            "horizon_s": horizon, "dt_s": dt, "repeat": repeat, "designs": designs,
            "quick": args.quick})
        print(f"\nwrote {out / name}")
        rows.clear()

    if args.half_car:  # the half car against the quarter car, measured in this run
        prob = twin_problem(RANDOM.replace(horizon=horizon))
        half_car_rows(MultipleShooting(model, n, dt), prob, road, dt, n, repeat, 50 * repeat,
                      record, start)
        write("benchmark_half_car.csv")
        return 0

    # ---- one evaluation: fast path, symbolic path, lsim, the limit ----
    start("one evaluation: the fast path, the symbolic path (compiled, virtual machine)")
    ev = MultipleShooting(model, n, dt)                       # the fast path
    slow = MultipleShooting(model, n, dt, fast=False)         # symbolic, compiled
    vm = MultipleShooting(model, n, dt, fast=False, jit=False)
    P1 = p[None, :]
    cost = PAPER_CRITERIA
    fast = 50 * repeat  # millisecond cases: the median of many calls (ours and the limit alike)
    ours = median_time(lambda: ev.criteria(road, P1), fast)
    ours_cost = median_time(lambda: ev.criteria(road, P1, needed=cost), fast)
    ours_sym = median_time(lambda: slow.criteria(road, P1), repeat)
    ours_vm = median_time(lambda: vm.criteria(road, P1), max(1, repeat // 2))
    aug = with_wk(model)
    start("one evaluation: scipy.signal.lsim (peer)")
    peer = median_time(lambda: lsim_criteria(aug, road, p, dt, n), repeat)
    crit, ref = ev.criteria(road, P1)[0], lsim_criteria(aug, road, p, dt, n)
    rel = max(abs(crit[k] / ref[k] - 1) for k in cost)
    start("the limit: a plain C loop (compiling it), one design")
    limit = Limit(ev, aug)
    lim_one = median_time(limit.one(road, p), fast)
    lim_rel = limit.difference(road, P1, crit)
    record("evaluator", "scipy.signal.lsim + numpy (peer)", peer)
    record("evaluator", "ours, symbolic, virtual machine", ours_vm, peer=peer)
    record("evaluator", "ours, symbolic, compiled", ours_sym, peer=peer)
    record("evaluator", "ours, fast path, all criteria", ours, peer=peer,
           note=f"criteria vs lsim max rel diff {rel:.1e}")
    record("evaluator", "ours, fast path, the cost's 4 criteria", ours_cost, peer=peer)
    record("limit", "plain C loop, one design", lim_one, peer=ours,
           note=f"peer: ours all criteria; criteria vs ours {lim_rel:.1e}")

    # ---- 40 designs in lockstep ----
    lam = 40
    start("40 designs: the C loop in lockstep, ours on 1 and 2 threads")
    scenario = RANDOM.replace(horizon=horizon)
    prob = twin_problem(scenario)
    X = prob.from_unit(np.random.default_rng(0).random((lam, 4)))
    P40 = prob.full(X)
    lim40 = median_time(limit.lockstep(road, P40), 5 * repeat)
    b1 = median_time(lambda: ev.criteria(road, P40, threads=1), 5 * repeat)
    b2 = median_time(lambda: ev.criteria(road, P40, threads=2), 5 * repeat)
    record("limit", "plain C loop, 40 designs in lockstep", lim40, items=lam)
    record("batch", "ours, 40 designs, 1 thread", b1, items=lam, peer=lim40,
           note="peer: the limit's lockstep")
    record("batch", "ours, 40 designs, 2 threads", b2, items=lam, peer=lim40,
           note="peer: the limit's lockstep")
    diff = path_difference(ev, slow, road, P40)
    record("batch", "largest criteria difference, fast vs symbolic", np.nan,
           note=f"rms/peak/fraction rel {diff[0]:.1e}, means {diff[1]:.1e} of their rms")

    # ---- stationary ----
    start("stationary evaluation: one call, a batch of 1000")
    st = Stationary(model, RandomRoad())
    one = median_time(lambda: st.function(p), 50 * repeat)
    k = 1000
    P = np.tile(p[:, None], (1, k))
    batch = st.function.map(k, "thread", 2)
    many = median_time(lambda: batch(P), repeat)
    record("stationary", "one call", one, peer=ours, note="peer: one time-domain evaluation")
    record("stationary", f"batch of {k} (2 threads), per design", many, items=k, peer=ours * k)


    # ---- ES throughput: a batch of 40 versus one by one ----
    start("ES candidates: 40 one by one, 40 in one call")
    one_by_one = median_time(lambda: [prob(x[None, :]) for x in X], max(1, repeat // 2))
    batched = median_time(lambda: prob(X), repeat)
    record("es", "40 candidates one by one (peer)", one_by_one, items=lam)
    record("es", "40 candidates in one batched call", batched, items=lam, peer=one_by_one)

    # ---- problem(x): the objective without the criteria table, against the kernel ----
    start("problem(x) and problem.evaluate(x) against their kernel")
    problem_rows(prob, X, fast, repeat, record)

    # ---- full ES and IPOPT ----
    start(f"a full {generations}-generation ES")
    es, es_time = timed(lambda: minimize(prob, "es", max_generations=generations, seed=1))
    record("es", f"full ES, {generations} generations (4, 24)", es_time, items=es.nfev,
           note=f"cost {es.criteria['cost']:.6f}")
    start("IPOPT on the shooting NLP, N = 20")
    ip = minimize(twin_problem(scenario, N=20), "ipopt")
    record("ipopt", "multiple shooting N = 20, L-BFGS", ip.solver.seconds, peer=es_time,
           note=f"{ip.message}, cost {ip.criteria['cost']:.6f}, peer: the full ES; "
                + ipopt_summary(ip.solver))
    constrained_ipopt_rows(scenario, record, start)
    start("IPOPT on the stationary cost")
    ips = minimize(twin_problem(scenario, stationary=True), "ipopt")
    record("ipopt", "stationary cost", ips.solver.seconds, peer=es_time,
           note=f"{ips.message}, cost {ips.criteria['cost']:.6f}, peer: the full ES")

    # ---- sweep throughput ----
    sweep_rows(prob, designs, st, record, start)

    # ---- the compile cache: a new process, cold and warm ----
    cache_rows(horizon, record, start, study=not args.quick)

    # ---- report ----
    write("benchmark.csv")

    # ---- the half car: twice the states (a table of its own) ----
    half_car_rows(ev, prob, road, dt, n, repeat, fast, record, start)
    write("benchmark_half_car.csv")

    # ---- the nonlinear strut and the Pareto fronts: tables of their own ----
    if not args.core_only:
        from importlib import import_module
        # the companions: studies.<name> when installed, else the scripts beside this one
        package = f"{__package__}." if __package__ else ""
        extra = (["--out", str(out)] + (["--quick"] if args.quick else [])
                 + (["--quiet"] if args.quiet else []))
        for part in (import_module(package + name)
                     for name in ("benchmark_nonlinear", "benchmark_pareto",
                                  "benchmark_dampers", "benchmark_semi_active",
                                  "benchmark_preview")):
            print(f"\n---- {Path(part.__file__).name} ----", flush=True)
            code = part.main(extra)
            if code:
                return code
    return 0


def half_car_rows(ev, prob, road, dt, n, repeat, fast, record, start):
    """Record the half car (twin struts at both axles, compact, W_k and W_e) against
    the quarter car in the same run: one evaluation (the rear road the front's
    delayed), its recursion alone (the generated C without the per-design setup) and
    one evaluation of :data:`~design.evaluate.criteria.PAPER_CRITERIA` only, batches of 64 and 256 designs per design and state, and the stationary evaluator
    with the exact delay (one design, and per design of a batch of 64)."""
    from design.evaluate.delayed import DelayedStationary
    from design.evaluate.linear_kernel import Kernel, LinearMap
    from models.half_car import half_car
    from models.vehicles import HALF_CARS
    from models.wheelbase import axle_inputs, lead_samples, rear_delay, road_behind
    start("the half car: one evaluation, batches, the stationary evaluator with the delay")
    car = half_car("twin", vehicle=HALF_CARS["compact"])
    rr = RandomRoad()
    tau = rear_delay(car, rr.speed)
    U = axle_inputs(road, road_behind(rr, dt, lead_samples(tau, dt), 1, road[0]), tau, dt)
    hev = MultipleShooting(car, n, dt)
    p = car.p()
    rng = np.random.default_rng(2)

    def half_designs(k):  # the struts' values within 20 %, the body and tyres fixed
        P = np.tile(p, (k, 1)) * rng.uniform(0.8, 1.2, (k, p.size))
        P[:, :6] = p[:6]
        return P

    def recursion(e, r, P):  # the generated recursion of every criterion, one design
        m, w = e.model, np.ascontiguousarray(e.window().ravel())
        u = e.inputs(r)
        lm = LinearMap(m, dt, linear=(True,) * m.nu)
        kern = Kernel(lm, [(j, kind) for j in range(m.ny) for kind in ("max", "sq", "sum")],
                      [m.output_index(t) for t in m.tyres])
        c = lm.coefficients(P[:1])[:, 0]
        return lambda: kern.run1(u, w, c)

    Pq = prob.full(prob.from_unit(rng.random((256, 4))))
    Ph = half_designs(256)
    states = f"{hev.model.nx} states against {ev.model.nx}"
    for fastest in (False, True):
        quarter = median_time(lambda: ev.criteria(road, Pq[:1]), fast, fastest)
        one = median_time(lambda: hev.criteria(U, Ph[:1]), fast, fastest)
        rq = median_time(recursion(ev, road, Pq), fast, fastest)
        rh = median_time(recursion(hev, U, Ph), fast, fastest)
        how = ", fastest call" if fastest else ""
        record("half car", f"one evaluation, fast path{how}", one, peer=quarter,
               note=f"peer: the quarter car's; {states}")
        record("half car", f"one evaluation, the recursion alone{how}", rh, peer=rq,
               note=f"peer: the quarter car's; setup {one - rh:.2g} s against "
                    f"{quarter - rq:.2g} s")
        cost_q = median_time(lambda: ev.criteria(road, Pq[:1], needed=PAPER_CRITERIA), fast,
                             fastest)
        cost_h = median_time(lambda: hev.criteria(U, Ph[:1], needed=PAPER_CRITERIA), fast,
                             fastest)
        record("half car", f"one evaluation of the paper's criteria{how}", cost_h, peer=cost_q,
               note=f"peer: the quarter car's; {', '.join(PAPER_CRITERIA)} (the dtl and "
                    "travel pools of both axles)")
    for k in (64, 256):
        reps = max(1, 5 * repeat * 64 // k)
        many = median_time(lambda: hev.criteria(U, Ph[:k], threads=2), reps)
        many_q = median_time(lambda: ev.criteria(road, Pq[:k], threads=2), reps)
        record("half car", f"{k} designs, 2 threads, per design and state", many,
               items=k * hev.model.nx, peer=many_q / ev.model.nx * hev.model.nx,
               note=f"peer: the quarter car's {k} designs, per design and state")
    ds = DelayedStationary(car, rr)
    exact = median_time(lambda: ds.criteria(p), 10 * repeat)
    batch = median_time(lambda: ds.criteria(Ph[:64]), repeat)
    record("half car", "stationary, exact delay, one design", exact,
           note=f"tau = {tau:g} s, closed form (design.evaluate.delayed)")
    record("half car", "stationary, exact delay, per design of 64", batch, items=64,
           peer=exact * 64, note="peer: one design at a time")


def constrained_ipopt_rows(scenario, record, start):
    """Record the shooting NLP of ``min ACC (Wk)`` with and without ``sws_rms <= 0.02``
    (dampers 100..5000 N s/m, the constrained command of ``optimize_random.py``)."""
    bounds = dict(TABLE5_BOUNDS, c1=(100.0, 5000.0), c2=(100.0, 5000.0))
    solved = {}
    for label, con in (("no constraint", ()), ("sws_rms <= 0.02", [("sws_rms", "<=", 0.02)])):
        start(f"IPOPT on the shooting NLP, min ACC, {label}")
        prob = twin_problem(scenario, N=20, objective="acc_wk_rms", bounds=bounds,
                            constraints=con)
        solved[label] = minimize(prob, "ipopt").solver
    free, con = solved["no constraint"], solved["sws_rms <= 0.02"]
    record("ipopt", "shooting N = 20, min ACC (peer)", free.seconds,
           note=f"{free.message}; " + ipopt_summary(free))
    record("ipopt", "shooting N = 20, min ACC, sws_rms <= 0.02", con.seconds, peer=free.seconds,
           note=f"{con.message}; {con.seconds / free.seconds:.2f}x the unconstrained solve; "
                + ipopt_summary(con))


FIRST_CALLS = """
import sys, time
from design.paper import RANDOM, twin_problem
from design.evaluate.shooting import MultipleShooting
from models import twin
from models.road import RandomRoad
horizon = float(sys.argv[1])
prob = twin_problem(RANDOM.replace(horizon=horizon))
x = prob.x0[None, :]
t0 = time.perf_counter(); prob(x); t1 = time.perf_counter()
print(t1 - t0)
if sys.argv[2] == "fast only":
    sys.exit()
m = twin()
n = int(round(horizon / 1e-3))
ev = MultipleShooting(m, n, 1e-3, fast=False)
road = RandomRoad().profile(1e-3, horizon, 1)
t2 = time.perf_counter(); ev.criteria(road, m.p()[None, :]); t3 = time.perf_counter()
print(t3 - t2)
"""
"""A new process's first ``problem(x)`` and first symbolic compiled evaluation."""


def cache_rows(horizon, record, start, study=True):
    """Record a new process's first calls and an ``optimize_random.py --quick`` run,
    with an empty compile cache (cold, the peer) and with the one it filled (warm);
    without ``study`` (``--quick``) the first ``problem(x)`` alone."""
    import subprocess
    import tempfile
    import time
    root = Path(__file__).resolve().parents[1]
    script = Path(__file__).resolve().parent / "optimize_random.py"
    runs = {"first calls": [sys.executable, "-c", FIRST_CALLS, str(horizon),
                            "all" if study else "fast only"],
            "optimize_random.py": [sys.executable, str(script), "--quick", "--quiet",
                                   "--no-ipopt"]}
    if not study:
        del runs["optimize_random.py"]
    times = {"cold": [], "warm": []}
    with tempfile.TemporaryDirectory(prefix="benchmark_cache_") as tmp:
        for what, cmd in runs.items():  # each with a cache folder of its own
            env = {**os.environ, "SUSPENSION_JIT_CACHE": str(Path(tmp) / what)}
            env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(root),
                                                              env.get("PYTHONPATH")]))
            for state in ("cold", "warm"):
                start(f"the compile cache, {state}: {what} in a new process")
                extra = ["--out", str(Path(tmp) / f"{what}-{state}")] if what != "first calls" \
                    else []
                t0 = time.perf_counter()
                res = subprocess.run(cmd + extra, env=env, capture_output=True, text=True,
                                     check=True)
                wall = time.perf_counter() - t0
                times[state] += [float(v) for v in res.stdout.split()] if not extra else [wall]
    cases = ("first problem(x) of a new process", "first symbolic compiled evaluation",
             "optimize_random.py --quick --no-ipopt")
    for j, case in enumerate(cases[:len(times["cold"])]):  # --quick: the first alone
        cold, warm = times["cold"][j], times["warm"][j]
        record("cache", f"{case}, cold (peer)", cold, note="an empty compile cache: compiles")
        record("cache", f"{case}, warm", warm, peer=cold,
               note=f"{warm / cold:.2f} of the cold start: loaded from the cache")


def problem_rows(prob, X, fast, repeat, record):
    """Record ``problem(x)`` and ``problem.evaluate(x)`` for one design and for the batch
    ``X``, each against the kernel it wraps: the stationary start and the
    evaluator's fast path on the objective's criteria, timed alternately with it in
    the same run; and the start alone."""
    ev, road = prob.evaluator, prob.profiles[0]
    needed = sorted(prob.goal_criteria()) + ["unstable"]
    for Xs, label, calls in ((X[:1], "one design", fast), (X, f"{len(X)} designs", 7 * repeat)):
        P = prob.full(Xs)

        def kernel():  # the start (the stationary sample) and the simulation
            x0 = prob.initial_states(P)[0]
            return ev.criteria(road, P, needed=needed, **({} if x0 is None else {"X0": x0}))

        cases = {"kernel": kernel, "start": lambda: prob.initial_states(P),
                 "call": lambda: prob(Xs),
                 "table": lambda: prob.evaluate(Xs, needed=prob.goal_criteria())}
        t = {k: [] for k in cases}
        for _ in range(7):  # alternate, so that a change of load hits every case alike
            for k, fn in cases.items():
                t[k].append(median_time(fn, max(1, calls // 7)))
        t = {k: float(np.median(v)) for k, v in t.items()}
        items = len(Xs)
        record("problem", f"kernel, {label} (peer)", t["kernel"], items=items,
               note="the stationary start and the evaluator's fast path on the objective's "
                    "criteria")
        record("problem", f"the stationary start of {label}", t["start"], items=items,
               peer=t["kernel"], note=f"{t['start'] / t['kernel']:.2f} of the kernel")
        record("problem", f"problem(x), {label}", t["call"], items=items, peer=t["kernel"],
               note=f"{t['call'] / t['kernel']:.2f}x the kernel")
        record("problem", f"problem.evaluate(x), {label}", t["table"], items=items,
               peer=t["kernel"], note=f"{t['table'] / t['kernel']:.2f}x the kernel (the table)")


def table_line(row):
    """The printed line of a benchmark row: its time and throughput (``-`` for a
    case without a time, such as an accuracy check) and its ratio to the peer in 3
    significant figures (a ratio below 1: slower than the peer)."""
    timed_case = math.isfinite(row["seconds"])
    seconds = f"{row['seconds']:10.4g} s" if timed_case else f"{'-':>10}  "
    rate = f"{row['items_per_s']:10.4g}/s" if timed_case else f"{'-':>10}  "
    ratio = row["speedup_vs_peer"]
    speedup = f"x{ratio:.3g}" if math.isfinite(ratio) else ""
    return (f"{row['section']:<12} {row['case']:<38} {seconds}  {rate}  {speedup:<7}  "
            f"{row['note']}").rstrip()


def sweep_rows(prob, designs, st, record, start):
    """Record the designs per second of a sweep: serial, threads, Dask, stationary."""
    X = prob.from_unit(np.random.default_rng(1).random((designs, 4)))
    chunk = 200
    ev, road = prob.evaluator, prob.profiles[0]
    P = prob.full(X)

    def batches(threads):
        for i in range(0, designs, chunk):
            ev.criteria(road, P[i:i + chunk], threads=threads)

    start(f"sweep of {designs} designs: serial, 2 threads")
    serial = lambda: batches(1)  # noqa: E731
    t_serial = median_time(serial, 1) if designs <= 2000 else timed(serial)[1]
    record("sweep", f"{designs} designs, serial", t_serial, items=designs)
    t_thr = timed(lambda: batches(2))[1]
    record("sweep", f"{designs} designs, 2 threads", t_thr, items=designs, peer=t_serial)
    from design.problem.scenario import Scenario
    from design.sweep import sweep
    frame = pd.DataFrame(X, columns=list(prob.variables))
    scen = [Scenario("random", horizon=prob.evaluator.n * prob.dt, seeds=(1,))]
    start(f"sweep of {designs} designs: design.sweep.sweep")
    sweep(frame.iloc[:chunk], scen, chunk_size=chunk)           # warm up (compiles)
    t_sw = timed(lambda: sweep(frame, scen, chunk_size=chunk))[1]
    record("sweep", f"{designs} designs, design.sweep.sweep (2 threads)", t_sw, items=designs,
           peer=t_serial)
    try:
        from distributed import Client, LocalCluster
    except ImportError as exc:
        record("sweep", "Dask LocalCluster (skipped)", np.nan, note=str(exc))
    else:
        start(f"sweep of {designs} designs: a Dask LocalCluster of 2 workers")
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True) as cluster, \
                Client(cluster) as client:
            sweep(frame.iloc[:chunk], scen, client=client, chunk_size=chunk)  # warm up
            t_dask = timed(lambda: sweep(frame, scen, client=client, chunk_size=chunk))[1]
        record("sweep", f"{designs} designs, Dask 2 workers", t_dask, items=designs,
               peer=t_serial)
    start(f"sweep of {designs} designs: stationary")
    Ps = P.T
    fs = st.function.map(designs, "thread", 2)
    t_st = timed(lambda: fs(Ps))[1]
    record("sweep", f"{designs} designs, stationary (2 threads)", t_st, items=designs,
           peer=t_serial)


main = cli.entry(build_parser, run)

if __name__ == "__main__":
    sys.exit(main())
