"""Tune the PI controller of the active twin-accumulator suspension (paper section 8, Table 8).

The paper closes a PI loop on the body acceleration of the optimised
twin-accumulator car (unity feedback, set point 0, error
``e = -acc``, actuator force ``Fa = kp e + ki * integral(e)``) and reports,
after Simulink's "robust response" auto-tuning, ``kp = 0`` on both roads and
``ki = 1904 N s/m`` (random road) or ``800 N s/m`` (step), from an initial
``kp = 0, ki = 1`` (Table 8). This study asks whether those gains are optimal
for the paper's own cost and tunes them by the same weighted cost the twin
was optimised with:

1. the twin-accumulator network ``(c1, k1, c2, k2)`` is optimised first on
   each road by the evolution strategy (design.paper.twin_problem, Table 5
   bounds, seeded), so the study is self-contained; ``--twin-from-results``
   reads the ``es`` rows of ``optimize_random.csv`` / ``optimize_step.csv`` in
   ``--out`` instead (written by optimize_random.py / optimize_step.py, which
   must then have used the same road settings);
2. on that twin the paper's Table 8 gains are evaluated (rows
   ``paper_random``, ``paper_step``) and ``(kp, ki)`` are tuned within
   ``0 <= kp <= 1000`` kg and ``0 <= ki <= 10000`` N s/m
   (design.paper.PI_BOUNDS: kp is an added body mass in kg, ki a skyhook
   damping in N s/m, see models.active) by the ES (``es_random``,
   ``es_step``) and by IPOPT on the multiple-shooting NLP of the same
   simulated cost (``ipopt_random``, ``ipopt_step``), both started from the
   paper's gains; on the random road also IPOPT on the exact stationary cost
   (Lyapunov equation) of the equivalent skyhook realisation
   (``ipopt_stationary_random``); ``--methods`` names the tuners (default
   ``es ipopt``; any registered method gives rows ``<name>_<road>``, every
   pair of tuned gains of a road compared);
3. ``--fmax F`` limits the actuator force, ``|Fa| <= F``
   (models.active_pi(saturated=True)); the loop is then nonlinear, so only
   the ES tunes it (the gradient runs and the stationary cost are skipped,
   with a note) and the paper's gains are evaluated with the limit too.

4. the closed-loop stability margins of every row (design.evaluate.margins: largest
   eigenvalue real part, smallest damping, gain, phase and delay margins of
   the loop broken at the actuator force) for the ideal loop and for a
   realisable actuator (``--actuator-delay``, default 5 ms, exact in the
   frequency response and a Pade approximant of ``--pade-order`` in the
   eigenvalues; ``--actuator-bandwidth``, a first-order lag, default none);
   with ``--min-delay-margin S`` a further ES run per road tunes the gains
   under the constraint ``delay_margin >= S`` of the loop with that
   actuator (rows ``es_margin_random``, ``es_margin_step``).

``--vehicle NAME`` puts the masses and tyre of that car of
:mod:`models.vehicles` under the same strut and start, and normalises by
its reference passive car (default Table 3, the paper's).

Every row is evaluated by the same time-domain problem of its road (the same
road realisation, the same passive reference; the stationary optimum is
re-evaluated on it, its own objective in ``stationary_cost``), so ``cost``
is ``J = 0.5 ACC/ACC_ref + 0.45 DTL/DTL_ref + 0.05 SWS/SWS_ref`` (Table 4,
ACC the ISO 2631-1 Wk-weighted RMS, references the passive car of Table 3 on
the same road) for every row. Next to the criteria: the actuator force RMS
and peak (``fa_rms``, ``fa_peak``, N) and the mean power the actuator
delivers to the suspension (``power_mean``, W; negative: it dissipates).

Outputs in ``--out`` (default ``results/``): ``tune_pi.csv`` (rows
``paper_random``, ``paper_step``, ``es_random``, ``ipopt_random``,
``ipopt_stationary_random``, ``es_step``, ``ipopt_step``; columns
``method, kp, ki, cost, acc_rms, acc_wk_rms, dtl_rms, sws_rms, fa_rms,
fa_peak``, then ``power_mean, nfev, c1, k1, c2, k2`` (the twin
used) and ``road, fmax, nit, success, message, active_bounds,
stationary_cost``), ``tune_pi_table.md`` (Table 8 with our columns, the
criteria, the ES/IPOPT verdicts) and ``tune_pi_inputs.json`` (every input,
the twin optimisation, the passive references, the verdicts); the wall time
is in ``tune_pi_timing.json``; ``tune_pi_margins.csv`` has the margins (columns
``method, road, kp, ki, actuator, bandwidth, delay, pade_order``, then
``max_real, min_damping, gain_margin, phase_margin, delay_margin, crossover``;
two rows per design: ``actuator`` ``ideal`` and ``realisable``).

Examples, from the project root::

    python studies/tune_pi.py
    python studies/tune_pi.py --fmax 1000
    python studies/tune_pi.py --twin-from-results
    python studies/tune_pi.py --min-delay-margin 0.02
    python studies/tune_pi.py --quick --out quick_results

Bad arguments give a one-line error on stderr and exit code 2.
"""

import math
import sys
import time
from pathlib import Path

from design import files
from design.study import cli
from studies import _crosscheck as crosscheck
from studies._tune_pi_report import GAINS, compare, inputs_record, markdown, notes_on
from design.study import report

import numpy as np
import pandas as pd

from design.evaluate.margins import LoopMargins, margin_table
from design.optimize.methods import ES_DEFAULTS
from design.paper import (DESIGN_VARIABLES, PI_BOUNDS, PI_GAINS, RANDOM, STEP, TABLE5_BOUNDS,
                          pi_problem, twin_problem)
from design.problem.scenario import ROADS, Scenario
from design.sweep import read_optima
from models import TwinParameters
from models.road import RandomRoad, StepRoad

RESULTS = Path(__file__).resolve().parents[1] / "results"
"""The default output folder, ``results/`` of the project."""

COLUMNS = ("method", "kp", "ki", "cost", "acc_rms", "acc_wk_rms", "dtl_rms", "sws_rms",
           "fa_rms", "fa_peak")
"""The leading columns of ``tune_pi.csv``, in this order."""
EXTRA = ("power_mean", "nfev", *DESIGN_VARIABLES, "road", "fmax", "nit",
         "success", "message", "active_bounds", "stationary_cost")
"""The further columns, in this order."""
PI_CRITERIA = (*report.CRITERIA, "fa_rms", "fa_peak", "power_mean")
"""The criteria of a row, in column order."""
STATS = ("nfev", "seconds", "nit", "success", "message", "active_bounds")
"""The optimiser's columns of a row (:func:`report.result_stats`)."""

PAPER = {"max_generations": ES_DEFAULTS["max_generations"], "mu": ES_DEFAULTS["mu"],
         "lam": ES_DEFAULTS["lam"], "shooting": 20,
         "horizon": {"random": RANDOM.horizon, "step": STEP.horizon}}
"""Default settings: a (4, 24)-ES for 50 generations (the paper's longest
run), 20 s random road / 10 s step at 1 ms, 20 shooting intervals."""
QUICK = {"max_generations": 6, "mu": 2, "lam": 12, "shooting": 4,
         "horizon": {"random": 2.0, "step": 3.0}}
"""``--quick``: a smoke run of the whole study in seconds (a test runs it)."""


# ---------------------------------------------------------------- command line

def build_parser():
    """The command-line parser."""
    p = cli.Parser(
        prog="tune_pi.py",
        description="Tune the PI gains (kp, ki) of the active twin-accumulator suspension "
                    "on the paper's cost (Table 8) with the ES and IPOPT, on the "
                    "ES-optimised twin of each road.")
    cli.add_vehicle(p.add_argument_group("vehicle"))
    g = p.add_argument_group("roads (paper section 4)")
    cli.flag(g, "--road-seed", "the ISO 8608 class-D road at 20 m/s, f0 = 0")
    cli.flag(g, "--start")
    g.add_argument("--horizon-random", type=cli.positive_float, default=None,
                   help=f"random-road horizon, s (default {PAPER['horizon']['random']:g}, "
                        f"--quick {QUICK['horizon']['random']:g})")
    cli.flag(g, "--horizon-step", f"beyond the step at {StepRoad().time:g} s; default "
                                  f"{PAPER['horizon']['step']:g}, --quick "
                                  f"{QUICK['horizon']['step']:g}")
    cli.flag(g, "--dt", default=RANDOM.dt)
    cli.flag(g, "--substeps")
    g = p.add_argument_group("twin-accumulator network the controller acts on")
    g.add_argument("--twin-from-results", action="store_true",
                   help="read (c1, k1, c2, k2) from the 'es' rows of optimize_random.csv "
                        "and optimize_step.csv in --out instead of optimising them here "
                        "(default: optimise them with the ES, same settings and seed)")
    g = p.add_argument_group("evolution strategy")
    cli.flag(g, "--max-generations", f"twin and PI runs; default {PAPER['max_generations']}, "
                                 f"--quick {QUICK['max_generations']}")
    cli.add_es(g, PAPER["mu"], PAPER["lam"], ES_DEFAULTS["sigma0"], quick=QUICK)
    cli.flag(g, "--x0", "of the twin's ES (c1, k1, c2, k2; default Table 3) and of every run "
                        "on the PI gains (kp, ki; default the paper's gains of each road)")
    g = p.add_argument_group("IPOPT cross-check")
    cli.flag(g, "--shooting", f"of both roads; default {PAPER['shooting']}, --quick "
                              f"{QUICK['shooting']}")
    cli.flag(g, "--hessian")
    cli.flag(g, "--max-iter", default=200)
    crosscheck.add_methods(p, "the paper's gains")
    g = p.add_argument_group("actuator")
    g.add_argument("--fmax", type=cli.positive_float, default=None, metavar="F",
                   help="actuator force limit |Fa| <= F, N (default: no limit); makes the "
                        "loop nonlinear: ES only, IPOPT skipped")
    cli.add_actuator(g)
    g.add_argument("--min-delay-margin", type=cli.positive_float, default=None, metavar="S",
                   help="also tune the gains by the ES under delay_margin >= S of the loop "
                        "with the actuator (rows es_margin_<road>; default: not run)")
    g = p.add_argument_group("output")
    cli.add_output(g)
    cli.flag(g, "--quick", f"defaults --max-generations {QUICK['max_generations']}, "
                        f"--mu {QUICK['mu']}, --lam {QUICK['lam']}, --shooting "
                        f"{QUICK['shooting']}, horizons {QUICK['horizon']['random']:g} s "
                        f"random / {QUICK['horizon']['step']:g} s step")
    return p


def resolve(args):
    """Settings of the run: the flags with the paper's or ``--quick`` defaults.

    Raises
    ------
    cli.UsageError
        A combination argparse cannot check.
    """
    base = PAPER | (QUICK if args.quick else {})
    s, _ = crosscheck.optimiser_settings(args, base)
    s.update(methods=crosscheck.methods_from(args), max_iter=args.max_iter,
             road_seed=args.road_seed, start=args.start or "stationary", fmax=args.fmax,
             quick=args.quick,
             twin_from_results=args.twin_from_results, min_delay_margin=args.min_delay_margin)
    s["actuator"] = cli.actuator_from(args)
    given = {"random": args.horizon_random, "step": args.horizon_step}
    s["horizon"] = {road: given[road] if given[road] is not None else base["horizon"][road]
                    for road in ROADS}
    s["n"] = {road: cli.samples(s["horizon"][road], s["dt"], f"--horizon-{road}")
              for road in ROADS}
    step = StepRoad()
    cli.check_step(step.height, step.time, s["horizon"]["step"], s["dt"])
    for road in ROADS:
        cli.check_shooting(s["n"][road], s["shooting"], f" of the {road} road")
    x0 = cli.check_x0(getattr(args, "x0", []), {**TABLE5_BOUNDS, **PI_BOUNDS}, widen=False)
    if x0:  # recorded with the settings; without it they are as before
        s["x0"] = x0
    s["out"] = out = cli.output_dir(args.out, RESULTS)
    s["twins"] = ({road: twin_from_results(out, road) for road in ROADS}
                  if args.twin_from_results else None)
    return s


def twin_from_results(out, road):
    """``{c1, k1, c2, k2}`` of the ``es`` row of ``optimize_<road>.csv`` in ``out``
    (:func:`design.sweep.robust.read_optima`)."""
    path = out / f"optimize_{road}.csv"
    if not path.is_file():
        raise cli.UsageError(f"--twin-from-results: no optimize_{road}.csv in --out; run "
                              f"studies/optimize_{road}.py first or drop the flag")
    try:
        return read_optima(path, DESIGN_VARIABLES, DESIGN_VARIABLES, {"ES": "es"})["ES"]
    except ValueError:
        raise cli.UsageError(f"--twin-from-results: optimize_{road}.csv has no 'es' row "
                              f"with columns {', '.join(DESIGN_VARIABLES)}") from None


# ---------------------------------------------------------------- the study

class RoadStudy(crosscheck.Study):
    """The twin and the PI problems of one road, and the rows of its optimisers.

    The rows (:class:`crosscheck.Study`) are of the PI problem on the road's
    twin, with the twin's network, the road and the force limit as columns;
    the problem exists once :meth:`optimise_twin` has run.

    Parameters
    ----------
    road : {"random", "step"}
    settings : dict
        From :func:`resolve`.
    log : callable
        Prints a progress line.
    """

    criteria = PI_CRITERIA
    stats = STATS
    stationary_column = "stationary_cost"

    def __init__(self, road, settings, log=print, vehicle=None):
        super().__init__(None, settings, log, label=f"[{road}] ")
        self.road = road
        # the vehicle's masses and tyre under Table 3's strut, its passive car the reference
        self.base = TwinParameters() if vehicle is None else TwinParameters().replace(
            **vehicle.body)
        self.reference = {} if vehicle is None else {"reference_params": vehicle.passive()}
        self.scenario = Scenario(road, seeds=(settings["road_seed"],),
                                 horizon=settings["horizon"][road], dt=settings["dt"],
                                 start=settings["start"] if road == "random" else None)
        self.x_paper = np.array([PI_GAINS[road][g] for g in GAINS], float)
        x0 = settings.get("x0", {})  # --x0 of the gains replaces the paper's as the start
        self.x_start = np.array([x0.get(g, x) for g, x in zip(GAINS, self.x_paper)])
        self.start = f"kp = {self.x_start[0]:g}, ki = {self.x_start[1]:g}"

    def optimise_twin(self):
        """The twin (c1, k1, c2, k2): the ES from Table 3, or the ``es`` row of
        the optimize study; then the PI problem on it (saturated with ``--fmax``)."""
        s = self.s
        if s["twin_from_results"]:
            self.twin = dict(s["twins"][self.road])
            self.twin_info = {"source": f"optimize_{self.road}.csv, row es", **self.twin}
        else:
            x0 = {v: x for v, x in s.get("x0", {}).items() if v in DESIGN_VARIABLES}
            problem = twin_problem(self.scenario, params=self.base, M=s["substeps"],
                                   x0=x0 or None, **self.reference)
            cli.check_stable_step(problem.evaluator, problem.p0, "the initial twin (Table 3)")
            net = crosscheck.Study(problem, s, self.log, self.label)
            _, row = net.es("es", s["max_generations"], start=f"{'--x0' if x0 else 'Table 3'}, "
                            "Table 5 bounds",
                            what="twin-accumulator network")
            self.twin = {v: float(row[v]) for v in DESIGN_VARIABLES}
            self.twin_info = {"source": "evolution strategy (this study)", **{k: row[k] for k in (
                "cost", *report.CRITERIA, "nfev", "nit", "success", "message", "active_bounds")},
                **self.twin}
        self.log(f"{self.label}twin ({self.twin_info['source']}): "
                 + ", ".join(f"{v} = {self.twin[v]:.6g}" for v in DESIGN_VARIABLES))
        self.network = twin = self.base.replace(**self.twin)
        self.problem = pi_problem(self.scenario, twin, fmax=s["fmax"], N=s["shooting"],
                                  M=s["substeps"], **self.reference)
        cli.check_stable_step(self.problem.evaluator, self.problem.full(self.x_paper)[0],
                              "the paper's gains on the twin")

    def row(self, x, method, problem=None, **extra):
        """Row of gains ``x`` on the road's PI problem, with the twin, road and limit."""
        fmax = self.s["fmax"] if self.s["fmax"] is not None else math.inf
        return super().row(x, method, problem, **self.twin, road=self.road, fmax=fmax,
                           **extra)

    def rows(self):
        """The rows of the road, each of ``--methods`` from the paper's gains:
        the ES, (without ``--fmax``) IPOPT, on the random road also on the
        stationary cost (skyhook form), any other method as ``<name>_<road>``;
        ``(rows, notes)``."""
        rows, notes, road = [], [], self.road
        for m in self.s["methods"]:
            if m == "es":
                rows.append(self.es(f"es_{road}", self.s["max_generations"], self.x_start,
                                    self.start, what="PI gains")[1])
                if self.s["min_delay_margin"] is not None:
                    rows.append(self.es_margin())
            elif m != "ipopt":
                r = self.optimum(m, self.x_start, f"{m}_{road}", what=f"{m} (PI gains)")
                rows += [r] if r is not None else []
                notes += [] if r is not None else [f"{m} ({road}) raised an error: no row"]
            elif self.s["fmax"] is None:
                runs = [(f"ipopt_{road}", None, "shooting")]
                if road == "random":
                    runs.append((f"ipopt_stationary_{road}", pi_problem(
                        self.scenario, self.network, stationary=True, **self.reference),
                        "stationary"))
                for method, stationary, what in runs:
                    r = self.ipopt(self.x_start, method, stationary, max_iter=self.s["max_iter"])
                    rows += [r] if r is not None else []
                    if r is None:
                        notes.append(f"IPOPT ({what}, {road}) raised an error: no row")
        return rows, notes


    def es_margin(self):
        """The ES under ``delay_margin >= --min-delay-margin`` (loop with the
        actuator), from the paper's gains; its row on the road's problem."""
        s = self.s
        problem = pi_problem(self.scenario, self.network, fmax=s["fmax"], N=s["shooting"],
                             M=s["substeps"], **self.reference,
                             margins=LoopMargins(**s["actuator"]),
                             constraints=[("delay_margin", ">=", s["min_delay_margin"])])
        run = crosscheck.Study(problem, s, self.log, self.label)
        res, _ = run.es(f"es_margin_{self.road}", s["max_generations"], self.x_start, self.start,
                        what=f"PI gains, delay margin >= {s['min_delay_margin']:g} s")
        return self.row(res.x, f"es_margin_{self.road}", **self._stats(res),
                        max_violation=float(res.max_violation))

    def margin_rows(self, rows):
        """The margins of the road's ``rows`` (:func:`design.evaluate.margins.margin_table`)."""
        P = self.problem.full(np.array([[r["kp"], r["ki"]] for r in rows], float))
        return margin_table(P, self.problem.model.parameters, self.s["actuator"],
                            [{"method": r["method"], "road": self.road} for r in rows])


# ---------------------------------------------------------------- main

def _run(args, argv):
    t_start = time.perf_counter()
    # ---- setup ----
    # The flags with the paper's (or --quick) defaults, checked before any work.
    s = resolve(args)
    road, step = RandomRoad(), StepRoad()
    scenario_text = (f"Roads: ISO 8608 class {road.road_class} random road at {road.speed:g} "
                     f"m/s (f0 = {road.f0:g} Hz, seed {s['road_seed']}), "
                     f"{s['horizon']['random']:g} s; step of {step.height:g} m at "
                     f"{step.time:g} s, {s['horizon']['step']:g} s; dt = {s['dt']:g} s, "
                     f"random road from {s['start']} (step from rest), RK4.")
    log = cli.progress(args.quiet)
    log("PI tuning of the active twin-accumulator suspension. " + scenario_text)
    notes = []
    if s["fmax"] is not None:
        notes.append(f"actuator limit |Fa| <= {s['fmax']:g} N: the loop is nonlinear "
                     "(models.active_pi(saturated=True)), so only the ES tunes it; the "
                     "IPOPT rows (shooting NLP and stationary cost) are skipped")
    vehicle = cli.vehicle_of(args) if hasattr(args, "vehicle") else None
    studies = {r: RoadStudy(r, s, log=log, vehicle=vehicle) for r in ROADS}

    # ---- the twin network ----
    # Optimised by the ES on each road (or read from the optimize studies).
    for st in studies.values():
        st.optimise_twin()

    # ---- tune the PI gains ----
    # The paper's gains, the ES and IPOPT (time domain; stationary on the
    # random road), all from the paper's gains, all rows on the same cost.
    rows = [st.evaluate(st.x_paper, f"paper_{name}", "evaluated (paper Table 8)", nit=0)
            for name, st in studies.items()]
    extra_rows = [st.row(np.zeros(2), f"twin_{name}") for name, st in studies.items()]
    for st in studies.values():
        more, failed = st.rows()
        rows += more
        notes += failed

    # ---- report ----
    verdicts = compare(studies, {r["method"]: r for r in rows}, s["methods"])
    notes += notes_on(rows, s["methods"])
    wall = time.perf_counter() - t_start
    md = markdown(rows, extra_rows, verdicts, notes, s, scenario_text)
    paths = report.write_results(s["out"], "tune_pi", rows, COLUMNS + EXTRA, md, wall)
    margins = [st.margin_rows(
        [r for r in rows + extra_rows if r["road"] == name]) for name, st in studies.items()]
    paths["margins"] = s["out"] / "tune_pi_margins.csv"
    files.write_csv(pd.concat(margins), paths["margins"], index=False)
    paths["inputs"] = report.write_json(s["out"] / "tune_pi_inputs.json", inputs_record(
        argv, args, s, studies, extra_rows, verdicts, notes))
    crosscheck.print_report(rows, ("kp", "ki", "cost", "acc_wk_rms", "dtl_rms", "sws_rms",
                                  "fa_rms", "fa_peak", "power_mean"), verdicts,
                           [f"note: {n}" for n in notes], paths, wall)
    bad = [r["method"] for r in rows if not math.isfinite(r["cost"])]
    if len(bad) == len(rows):
        raise cli.StudyError("no tuned or paper gains have a finite cost: the simulations "
                              "diverge; check --dt and the horizons")
    if bad:
        print(f"tune_pi.py: warning: non-finite cost for {len(bad)} of {len(rows)} rows "
              f"({', '.join(bad)})", file=sys.stderr)
        return 1
    return 0


main = cli.entry(build_parser, _run)
"""``main(argv=None)``: run the command line ``argv``; return the exit code."""

if __name__ == "__main__":
    sys.exit(main())
