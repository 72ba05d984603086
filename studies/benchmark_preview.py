"""Speed of the LQ limits with preview against the limit without, measured in the same run.

Cases (class-D road at 20 m/s, the compact half car and its front corner as a quarter
car, the paper's weights, the passive car's RMS travel and force level as the limits:
as ``studies/half_car.py`` computes them):

* the front corner's no-preview limit (:func:`design.optimize.limits.limit`, exact
  sensitivities, two Lyapunov equations per weight): the peer;
* the front corner's look-ahead limit at each preview time of a curve (``--preview``,
  default 0 to 0.5 s in steps of 0.05 s;
  :func:`design.optimize.preview.preview_limit`, exact derivatives of the preview LQ),
  and the whole curve;
* the half car's limits: without a record of the road, with wheelbase preview, and the
  look-ahead curve (the preview time 0 is the wheelbase-preview limit).

Each row: the wall time of one limit, its ratio to the peer's, the LQ problems the
search solved and the (KKT) certificate; the curve rows their sum. The costs are in
``note`` (each curve non-increasing, checked). ``--quick``: two preview times, no force
limit (for the test). Writes ``results/benchmark_preview.csv`` (``--out DIR``
elsewhere).

Example, from the project root::

    python studies/benchmark_preview.py
"""

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from design.optimize import preview as pv
from design.optimize.limits import limit, passive_reference
from design.optimize.verify import check_bound
from design.paper import WEIGHTS
from design.study import cli, report
from design.study.timing import timed
from models.road import RandomRoad
from models.vehicles import half_car_vehicle

RESULTS = Path(__file__).resolve().parents[1] / "results"
"""The default output folder, ``results/`` of the project."""

PREVIEW = tuple(np.round(np.arange(0.0, 0.501, 0.05), 2))
"""The default curve of preview times, s."""


def benchmark_preview(previews=PREVIEW, force_limit=True, log=None):
    """Rows ``case, seconds, ratio, note`` (see the module docstring); ``log(text)``
    (optional) is told each case as it starts."""
    def start(what):
        if log is not None:
            log(f"benchmark_preview.py: {what} ...")
    road = RandomRoad("D", 20.0)
    car = half_car_vehicle("compact")
    corner = car.corner("front")
    qref, href = passive_reference(corner, road), pv.half_car_reference(car, road)
    q_kw = dict(sws_max=qref["sws_rms"], acc_max=qref["acc_rms"] if force_limit else None)
    h_kw = dict(sws_max=href["sws_rms"], acc_max=href["acc_rms"] if force_limit else None)
    h_weights = replace(WEIGHTS, measure="av")
    start("the no-preview limit of the front corner (the peer)")
    peer, t_peer = timed(lambda: limit(corner, road, WEIGHTS, **q_kw))
    rows = [{"case": "quarter car (front corner), no-preview limit", "seconds": t_peer,
             "ratio": 1.0, "note": f"peer; J {peer.cost:.10f}, {peer.evaluations} LQ, "
                                   f"kkt {peer.kkt:.1g}"}]

    def row(case, lim, seconds):
        rows.append({"case": case, "seconds": seconds, "ratio": seconds / t_peer,
                     "note": f"J {lim.cost:.10f}, {lim.evaluations} LQ, kkt {lim.kkt:.1g}"})
        return lim.cost

    curves = {}
    for name, make in (("quarter car (front corner)", lambda tp: pv.preview_limit(
            corner, road, WEIGHTS, tp, **q_kw)), ("half car", lambda tp: pv.preview_limit(
                car, road, h_weights, tp, mode="lookahead" if tp > 0 else "wheelbase",
                **h_kw))):
        if name == "half car":
            start("the half car without a record of the road")
            lim, t = timed(lambda: pv.preview_limit(car, road, h_weights, 0.0, mode="none",
                                                    **h_kw))
            row("half car, no road memory (the lower of two local minima)", lim, t)
        costs, total = [], 0.0
        for tp in previews:
            start(f"the {name}'s limit with {tp:g} s of look-ahead")
            lim, t = timed(lambda: make(tp))
            what = "wheelbase preview" if name == "half car" and tp == 0 else \
                f"look-ahead {tp:g} s"
            costs.append(row(f"{name}, limit, {what}", lim, t))
            total += t
        rows.append({"case": f"{name}, the curve of {len(previews)} preview times",
                     "seconds": total, "ratio": total / t_peer,
                     "note": f"{total / len(previews):.2f} s a point"})
        curves[name] = costs
        check_bound(costs[1:], costs[:-1], f"the {name}'s limit with less preview",
                    sense="<=", labels=[f"look-ahead {t:g} s" for t in previews[1:]])
    if previews[0] == 0:  # zero preview: the no-preview limit
        for sense in ("<=", ">="):
            check_bound([curves["quarter car (front corner)"][0]], peer.cost,
                        "the no-preview limit", sense=sense, tol=1e-9)
    return rows


def main(argv=None):
    """Print the table and write the CSV; return the exit code."""
    parser = cli.Parser(prog="benchmark_preview.py",
                        description="Time the LQ limits with preview against the limit "
                                    "without.")
    cli.add_output(parser)
    parser.add_argument("--preview", type=float, nargs="+", default=PREVIEW,
                        help="the curve's preview times, s (>= 0, increasing)")
    parser.add_argument("--quick", action="store_true",
                        help="preview times 0 and 0.1 s, no force limit (for the test)")

    def body(args):
        previews = (0.0, 0.1) if args.quick else tuple(args.preview)
        if any(t < 0 for t in previews) or list(previews) != sorted(set(previews)):
            raise cli.UsageError(f"--preview {previews}: preview times >= 0 s, increasing")
        out = cli.output_dir(args.out, RESULTS)
        rows = benchmark_preview(previews, force_limit=not args.quick,
                                 log=cli.progress(args.quiet))
        report.write_benchmark(out, "benchmark_preview", rows)
        return 0

    return cli.run_main(parser, body, argv)


if __name__ == "__main__":
    sys.exit(main())
