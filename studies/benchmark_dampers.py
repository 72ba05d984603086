"""What the shock measures and the tabulated strut cost, against the plain car in the same run.

Cases (class-D road at 20 m/s, seed 1, 20 s at 1 ms, the compact car, the
multiple-shooting evaluator with the ISO 2631-1 Wk filter, every criterion):

* the peer: the plain passive car ``k | c`` (:func:`models.passive`), one
  design, and per design in a batch of 16;
* the shock measures (:func:`models.weighting.with_shock`): the fourth power
  ``acc_wk_sq`` alone (still the linear fast path), and with the running-RMS
  state of the MTVV (nonlinear: the nonlinear fast path);
* the tabulated strut (:func:`models.tabulated.tabulated_car`): linear
  symmetric laws (the passive car again, its criteria compared with the
  peer's), and a digressive asymmetric damper with bump and rebound stops,
  one design and per design in a batch of 16, without and with the shock
  measures.

Each ratio is the case's time over the plain car's in the same run (> 1:
slower); building and compiling each evaluator is done before timing. The
cases are timed in interleaved rounds, medians. Writes
``results/benchmark_dampers.csv`` and ``benchmark_dampers_inputs.json`` (the
inputs and the machine; ``--out DIR`` elsewhere) and prints the table.

Example, from the project root::

    python studies/benchmark_dampers.py
"""

import os
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from design import files
from design.evaluate.shooting import MultipleShooting
from design.study import cli, report
from design.study.timing import machine, timed
from models import passive
from models.road import RandomRoad
from models.tabulated import DamperCurve, SpringCurve, Stops, tabulated_car
from models.vehicles import vehicle
from models.weighting import with_shock

RESULTS = Path(__file__).resolve().parents[1] / "results"
"""The default output folder, ``results/`` of the project."""

BATCH = 16
"""Designs per call in the batch rows."""


def _cases(car):
    """``(case, model)`` of the rows, the plain car first."""
    digressive = DamperCurve((0.1,), (1.5 * car.c1, 0.5 * car.c1), (0.1,),
                             (4.5 * car.c1, 1.5 * car.c1))
    spring = SpringCurve.linear(car.k1)
    strut = tabulated_car(digressive, spring, Stops(), car)
    return [("plain passive car (peer)", passive(car)),
            ("+ acc_wk_sq (VDV), linear fast path", with_shock(passive(car), running=False)),
            ("+ acc_wk_sq and the running RMS (MTVV), nonlinear path",
             with_shock(passive(car))),
            ("tabulated car, linear symmetric laws", tabulated_car(
                DamperCurve.linear(car.c1), spring, None, car)),
            ("tabulated car, digressive asymmetric damper and stops", strut),
            ("the same with every shock measure (running RMS)", with_shock(strut))]


def benchmark_dampers(horizon=20.0, dt=1e-3, repeat=200, log=None):
    """Rows ``case, seconds, ratio, note`` (see the module docstring); ``log(text)``
    (optional) is told each case as it starts.

    The cases are timed in rounds, one call of each per round (a batch every
    fifth round), so that every case and its peer see the same load; each
    time is the median over the rounds.
    """
    car = vehicle("compact")
    road = RandomRoad("D", 20.0).sample(dt, horizon, 1)
    built = []
    for case, model in _cases(car):
        if log is not None:
            log(f"benchmark_dampers.py: building {case} ...")
        ev = MultipleShooting(model, road.samples, road.dt)
        p = model.p()
        P = np.tile(p, (BATCH, 1))
        crit = ev.criteria(road, p[None, :])[0]  # builds and compiles: not timed
        ev.criteria(road, P)
        built.append((case, ev, p, P, crit))
    if log is not None:
        log(f"benchmark_dampers.py: {repeat} rounds of every case ...")
    one = {case: [] for case, *_ in built}
    many = {case: [] for case, *_ in built}
    for r in range(repeat):
        for case, ev, p, P, _ in built:
            one[case].append(timed(lambda: ev.criteria(road, p[None, :]))[1])
            if r % 5 == 0:
                many[case].append(timed(lambda: ev.criteria(road, P))[1] / BATCH)
    plain = built[0][0]
    t1, tb = ({c: float(np.median(v)) for c, v in t.items()} for t in (one, many))
    rows = []
    for case, ev, p, P, crit in built:
        note = f"{len(crit)} criteria, {'fast' if ev.fast else 'symbolic'} path"
        rows.append({"case": f"{case}, one design", "seconds": t1[case],
                     "ratio": t1[case] / t1[plain], "note": f"x the plain car's time; {note}"})
        rows.append({"case": f"{case}, per design of {BATCH}", "seconds": tb[case],
                     "ratio": tb[case] / tb[plain],
                     "note": f"x the plain car's time per design of {BATCH}"})
    ref, lin = built[0][4], next(b[4] for b in built if b[0].startswith("tabulated car, lin"))
    diff = max(abs(lin[k] / ref[k] - 1) for k in ref if ref[k])
    rows.append({"case": "largest criteria difference, linear tabulated vs plain car",
                 "seconds": float("nan"), "ratio": diff,
                 "note": "relative, over the plain car's criteria"})
    return rows


def main(argv=None):
    """Print the table and write the CSV; return the exit code."""
    parser = cli.Parser(prog="benchmark_dampers.py",
                        description="Time the shock measures and the tabulated strut against "
                                    "the plain car.")
    cli.add_output(parser)
    parser.add_argument("--quick", action="store_true",
                        help="tiny cases (2 s road, 3 calls; for a check)")

    def body(args):
        out = cli.output_dir(args.out, RESULTS)
        log = cli.progress(args.quiet)
        setting = dict(horizon=2.0, repeat=3) if args.quick else dict(horizon=20.0, repeat=200)
        rows = benchmark_dampers(dt=1e-3, log=log, **setting)
        files.write_csv(pd.DataFrame(rows), out / "benchmark_dampers.csv", index=False,
                        float_format="%.6g")
        report.write_json(out / "benchmark_dampers_inputs.json", {
            **machine(), "load_average_at_end": [round(v, 2) for v in os.getloadavg()],
            "vehicle": "compact", "road": "ISO 8608 class D, 20 m/s, seed 1", "dt_s": 1e-3,
            "horizon_s": setting["horizon"], "repeat": setting["repeat"], "batch": BATCH,
            "quick": args.quick})
        body_ = [[r["case"], report.cell(r["seconds"], 4), report.cell(r["ratio"], 4),
                  r["note"]] for r in rows]
        print(report.format_table(body_, ["case", "seconds", "ratio", "note"], "lrrl"))
        print(f"\nwrote {out / 'benchmark_dampers.csv'}")
        return 0

    return cli.run_main(parser, body, argv)


if __name__ == "__main__":
    sys.exit(main())
