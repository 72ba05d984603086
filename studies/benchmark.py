"""How fast are the evaluators and optimisers, against peers measured in the same run?

Every speed is a ratio against a peer timed in the same process on the same
input, never an absolute promise:

* one twin-accumulator evaluation (20 s class-D road at 1 ms, Wk filter on)
  by our compiled evaluator versus ``scipy.signal.lsim`` of the exact ZOH
  system plus numpy criteria, with the criteria compared;
* the stationary (Lyapunov) evaluation, one call and per design in a batch;
* ES throughput: a lambda = 40 batch in one mapped call versus the same 40
  one by one;
* wall time of a full 50-generation ES and of the IPOPT cross-checks;
* designs per second of a sweep: serial, batched with threads, on a
  2-worker Dask LocalCluster (when ``distributed`` is installed), and with the
  stationary evaluator.

Writes ``results/benchmark.csv`` (and prints the table). ``--quick`` shrinks
every case for the test. The peers need the test extra (scipy) and the Dask
row the dask extra: ``pip install ".[test,dask]"``.
"""

import json
import platform
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import _cli  # noqa: E402
import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from design.criteria import criteria_from_history  # noqa: E402
from design.optimize import run_es, run_ipopt  # noqa: E402
from design.scenarios import Scenario, twin_problem  # noqa: E402
from design.shooting import MultipleShooting  # noqa: E402
from design.stationary import Stationary  # noqa: E402
from models import twin  # noqa: E402
from models.road import RandomRoad  # noqa: E402
from models.weighting import with_wk  # noqa: E402


def median_time(fn, repeat):
    """Median wall time of ``fn()`` over ``repeat`` calls, after one warm-up."""
    fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def lsim_criteria(model, road, p, dt, n):
    """The peer: exact ZOH simulation with scipy.signal.lsim, criteria by numpy."""
    try:
        from scipy import signal
    except ImportError as exc:
        raise ValueError("the benchmark's peer is scipy.signal.lsim: install the test "
                         'extra, pip install ".[test]"') from exc
    A, B, C, D = model.linearize(p)
    t = np.arange(n) * dt
    _, y, _ = signal.lsim(signal.StateSpace(A, B, C, D), road[:n], t, interp=False)
    return criteria_from_history(y, model.outputs, model.static_load(p))


def build_parser():
    parser = _cli.Parser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=_cli.positive_int, default=7,
                        help="timed repetitions per case (the median is reported)")
    parser.add_argument("--designs", type=_cli.positive_int, default=10000,
                        help="designs of the sweep benchmark")
    parser.add_argument("--quick", action="store_true", help="tiny cases (for the test)")
    parser.add_argument("--out", default="results", help="output folder")
    return parser


def main(argv=None):
    return _cli.run_main(build_parser(), run, argv)


def run(args):
    # ---- setup ----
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

    def record(section, case, seconds, items=1, peer=None, note=""):
        row = {"section": section, "case": case, "seconds": seconds,
               "per_item_s": seconds / items, "items_per_s": items / seconds,
               "speedup_vs_peer": (peer / seconds) if peer else np.nan, "note": note}
        rows.append(row)
        print(f"{section:<12} {case:<38} {seconds:10.4g} s  "
              f"{row['items_per_s']:10.4g}/s  "
              + (f"x{row['speedup_vs_peer']:.1f}" if peer else "") + f"  {note}", flush=True)

    # ---- evaluator versus scipy.signal.lsim ----
    ev = MultipleShooting(model, n, dt)
    kernel = ev.kernel
    U, W, x0 = ev.inputs(road), ev.window(), np.zeros(ev.model.nx)
    ours = median_time(lambda: kernel(x0, U, W, p), repeat)
    vm = MultipleShooting(model, n, dt, jit=False).kernel
    ours_vm = median_time(lambda: vm(x0, U, W, p), max(1, repeat // 2))
    aug = with_wk(model)
    peer = median_time(lambda: lsim_criteria(aug, road, p, dt, n), max(1, repeat // 2))
    _, q, qmax = kernel(x0, U, W, p)
    crit, ref = ev.criteria(q, qmax), lsim_criteria(aug, road, p, dt, n)
    keys = ["acc_rms", "acc_wk_rms", "sws_rms", "dtl_rms"]
    rel = max(abs(crit[k] / ref[k] - 1) for k in keys)
    record("evaluator", "scipy.signal.lsim + numpy (peer)", peer)
    record("evaluator", "ours, virtual machine", ours_vm, peer=peer)
    record("evaluator", "ours, compiled", ours, peer=peer,
           note=f"criteria max rel diff {rel:.1e}")

    # ---- stationary ----
    st = Stationary(model, RandomRoad())
    one = median_time(lambda: st.function(p), 50 * repeat)
    k = 1000
    P = np.tile(p[:, None], (1, k))
    batch = st.function.map(k, "thread", 2)
    many = median_time(lambda: batch(P), repeat)
    record("stationary", "one call", one, peer=ours, note="peer: one time-domain evaluation")
    record("stationary", f"batch of {k} (2 threads), per design", many, items=k, peer=ours * k)

    # ---- ES throughput: a batch of 40 versus one by one ----
    lam = 40
    rng = np.random.default_rng(0)
    prob = twin_problem(Scenario("random", horizon=horizon))
    X = prob.bounds[:, 0] + rng.random((lam, 4)) * np.ptp(prob.bounds, axis=1)
    one_by_one = median_time(lambda: [prob(x[None, :]) for x in X], max(1, repeat // 2))
    batched = median_time(lambda: prob(X), repeat)
    record("es", "40 candidates one by one (peer)", one_by_one, items=lam)
    record("es", "40 candidates in one batched call", batched, items=lam, peer=one_by_one)

    # ---- full ES and IPOPT ----
    t0 = time.perf_counter()
    row, hist, _ = run_es(prob, generations=generations, seed=1)
    es_time = time.perf_counter() - t0
    record("es", f"full ES, {generations} generations (4, 24)", es_time, items=row["nfev"],
           note=f"cost {row['cost']:.6f}")
    shoot = twin_problem(Scenario("random", horizon=horizon), N=20)
    ip, res = run_ipopt(shoot)
    record("ipopt", "multiple shooting N = 20, L-BFGS", ip["seconds"], peer=es_time,
           note=f"{res.message}, cost {ip['cost']:.6f}, peer: the full ES")
    ips, res_s = run_ipopt(twin_problem(Scenario("random", horizon=horizon), stationary=True))
    record("ipopt", "stationary cost", ips["seconds"], peer=es_time,
           note=f"{res_s.message}, cost {ips['cost']:.6f}, peer: the full ES")

    # ---- sweep throughput ----
    rows.extend(sweep_rows(prob, designs, st, record, quick=args.quick))

    # ---- report ----
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    frame = pd.DataFrame(rows)
    frame.to_csv(out / "benchmark.csv", index=False)
    info = {"python": platform.python_version(), "casadi": ca.__version__,
            "numpy": np.__version__, "machine": platform.machine(),
            "horizon_s": horizon, "dt_s": dt, "repeat": repeat, "designs": designs,
            "quick": args.quick}
    (out / "benchmark_inputs.json").write_text(json.dumps(info, indent=2) + "\n")
    print(f"\nwrote {out / 'benchmark.csv'}")
    return 0


def sweep_rows(prob, designs, st, record, quick=False):
    """Designs per second of a sweep: serial, threads, Dask, stationary."""
    rng = np.random.default_rng(1)
    X = prob.bounds[:, 0] + rng.random((designs, 4)) * np.ptp(prob.bounds, axis=1)
    chunk = 200
    ev, road = prob.evaluator, prob.roads[0]
    P = prob.full(X)

    def serial():
        for i in range(0, designs, chunk):
            ev.run_batch(road, P[i:i + chunk], threads=1)

    def threads():
        for i in range(0, designs, chunk):
            ev.run_batch(road, P[i:i + chunk], threads=2)

    t_serial = median_time(serial, 1) if designs <= 2000 else _once(serial)
    record("sweep", f"{designs} designs, serial", t_serial, items=designs)
    t_thr = _once(threads)
    record("sweep", f"{designs} designs, 2 threads", t_thr, items=designs, peer=t_serial)
    try:
        from design.sweep import SweepScenario, sweep
        from distributed import Client, LocalCluster
    except ImportError as exc:
        record("sweep", "Dask LocalCluster (skipped)", np.nan, note=str(exc))
    else:
        frame = pd.DataFrame(X, columns=list(prob.variables))
        scen = [SweepScenario(road="random", horizon=prob.evaluator.n * prob.dt, seed=1)]
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True) as cluster, \
                Client(cluster) as client:
            sweep(frame.iloc[:chunk], scen, client=client, chunk_size=chunk)  # warm up
            t0 = time.perf_counter()
            sweep(frame, scen, client=client, chunk_size=chunk)
            t_dask = time.perf_counter() - t0
        record("sweep", f"{designs} designs, Dask 2 workers", t_dask, items=designs,
               peer=t_serial)
    Ps = P.T
    fs = st.function.map(designs, "thread", 2)
    t_st = _once(lambda: fs(Ps))
    record("sweep", f"{designs} designs, stationary (2 threads)", t_st, items=designs,
           peer=t_serial)
    return []


def _once(fn):
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


if __name__ == "__main__":
    sys.exit(main())
