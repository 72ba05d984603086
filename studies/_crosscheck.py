"""The study of ``optimize_random.py`` and ``optimize_step.py`` (and the runs of ``tune_pi.py``).

A private module of the studies (``studies/_crosscheck.py``), not of the
library: it is these studies' question, flags and report.

The two studies ask the same question on two roads: which twin-accumulator
design ``(c1, k1, c2, k2)`` within the Table 5 bounds minimises the paper's
cost ``J = wa ACC/ACC_ref + wd DTL/DTL_ref + ws SWS/SWS_ref`` (Table 4
weights, each criterion normalised by the passive car of Table 3 on the same
road), and do the evolution strategy (the paper's optimiser) and IPOPT (a
gradient cross-check) find the same answer? ``--methods`` runs any methods of
the registry (:data:`design.optimize.methods.METHODS`, default ``es ipopt``):
each from Table 3, every pair of optima compared (:func:`pairs`).

This module holds what the two scripts share, in the order they use it:

* :func:`add_arguments` and :func:`resolve`: the common flags (ES, cost,
  simulation, IPOPT, output) with the paper's defaults and the ``--quick``
  ones, and the checks argparse cannot do (the ES and IPOPT part,
  :func:`optimiser_settings`, is also ``tune_pi.py``'s);
* :class:`Study`: the rows of one design problem: of a given design, of an
  ES run (a progress line per generation), of an IPOPT run (shooting NLP or
  stationary cost); ``tune_pi.py`` builds its PI-gain study on it;
* :class:`TwinStudy`: the twin-accumulator problems (time domain, optionally
  stationary, ``--fix``), the ES runs of every budget;
* :func:`pairs`, :func:`verdicts` and :func:`compare`: the agreement verdicts, with the cost
  along the worst variable when two optima disagree;
* :func:`write_outputs` and :func:`print_report`: the files in ``--out`` and
  the text report (the latter also ``tune_pi.py``'s);
* :func:`entry` and :func:`run`: the whole flow around each study's own
  setup (its road).

The goal flags of ``design_flags`` (``--bounds NAME=LO:HI``, ``--objective
NAME``, ``--constraint NAME<=VALUE``) set the problem every row is solved
under (ES, IPOPT, stationary IPOPT); the results CSV then has ``objective``
(the value minimised), ``max_violation`` (the largest constraint violation,
criterion units) and ``multiplier[<constraint>]`` (IPOPT rows: the fall of
the objective per unit relaxation of the limit; nan for the other rows).

Every row is evaluated by the same time-domain problem (the same road
realisations, the same passive reference), so the ``cost`` column of every
row is the same function of the design; the stationary optimum is evaluated
on it too (its own objective is in ``cost_stationary``). IPOPT may stop up
to 1e-8 of a range outside a bound (its bound relaxation); design.optimize.nlp clips
its design onto the bounds before it is evaluated and reported.
"""

import math
import sys
import time

import numpy as np
import pandas as pd

from design.study import cli
from design import files
from design.study import design_flags
from design.study import report

from design.problem.cost import Weights
from design.optimize.methods import (ES_DEFAULTS, METHODS, agreement, diagnose, explain,
                                     minimize)
from design.paper import (DESIGN_VARIABLES, OPTIMA, RANDOM, STEP, TABLE4, TABLE5_BOUNDS,
                          cost_formula)
from design.problem.problem import StationaryProblem, TimeDomainProblem
from models import TwinParameters, twin

__all__ = ["VARIABLES", "UNITS", "COLUMNS", "PAPER", "QUICK", "DEFAULT_METHODS",
           "add_arguments", "add_methods", "methods_from", "optimiser_settings", "resolve",
           "entry", "run", "Study", "TwinStudy", "optima", "pairs", "verdicts", "compare",
           "write_outputs", "print_report"]

VARIABLES = DESIGN_VARIABLES
UNITS = report.UNITS
CRITERIA = ("acc_wk_rms", "acc_rms", "dtl_rms", "sws_rms")
"""The criteria of the Markdown table, in its order."""
COLUMNS = ("method", *VARIABLES, "cost", "acc_rms", "acc_wk_rms", "dtl_rms", "sws_rms",
           "nfev", "objective", "max_violation")
"""The leading columns of the results CSV, in this order."""
EXTRA = ("nit", "success", "message", "active_bounds", "generations", "sigma_final",
         "n_failed", "max_gap", "cost_stationary")

DEFAULT_METHODS = ("es", "ipopt")
"""The optimisers of ``--methods``: the paper's ES and its gradient cross-check."""

PAPER = {"max_generations": ES_DEFAULTS["max_generations"], "runs": (5, 10), "mu": ES_DEFAULTS["mu"],
         "lam": ES_DEFAULTS["lam"], "shooting": 20}
"""The paper's settings: ES runs of 5, 10 and 50 generations; (4, 24)-ES."""
QUICK = {"max_generations": 12, "runs": (3, 6), "shooting": 4,
         "horizon": {"random": 2.0, "step": 3.0}}
"""``--quick``: a smoke run of the whole study in seconds (a test runs it)."""

# ---------------------------------------------------------------- command line

def add_arguments(p):
    """Add the flags both studies share to parser ``p``."""
    cli.add_vehicle(p.add_argument_group("vehicle"))
    g = p.add_argument_group("evolution strategy (the paper's optimiser)")
    cli.flag(g, "--max-generations", f"of the longest run; default {PAPER['max_generations']}, "
                                 f"--quick {QUICK['max_generations']}")
    g.add_argument("--runs", type=cli.positive_int, nargs="+", default=None, metavar="G",
                   help="generation budgets of the shorter ES runs, each a separate run "
                        "with the same --seed; budgets >= --max-generations are dropped "
                        f"(default {' '.join(map(str, PAPER['runs']))}, "
                        f"--quick {' '.join(map(str, QUICK['runs']))})")
    cli.add_es(g, PAPER["mu"], PAPER["lam"], ES_DEFAULTS["sigma0"])
    g = p.add_argument_group("cost (paper Table 4, normalised by the vehicle's passive car, Table 3's)")
    g.add_argument("--weights", type=cli.nonnegative_float, nargs=3, metavar=("A", "D", "S"),
                   default=[TABLE4[k] for k in ("acc", "dtl", "sws")],
                   help="weights of ACC, DTL and SWS")
    cli.flag(g, "--acc")
    design_flags.add(g)
    g.add_argument("--fix", type=cli.param_assignment, action="append", default=[],
                   metavar="NAME=VALUE",
                   help="hold a design variable (c1, k1, c2, k2) at VALUE within its "
                        "Table 5 bounds, SI units (repeatable)")
    g = p.add_argument_group("time-domain simulation")
    cli.flag(g, "--horizon", f"default {RANDOM.horizon:g} random, {STEP.horizon:g} step; "
                             f"--quick {QUICK['horizon']['random']:g} / "
                             f"{QUICK['horizon']['step']:g}")
    cli.flag(g, "--dt", default=RANDOM.dt)
    cli.flag(g, "--substeps")
    g = p.add_argument_group("IPOPT cross-check")
    cli.flag(g, "--shooting", f"default {PAPER['shooting']}, --quick {QUICK['shooting']}")
    cli.flag(g, "--hessian")
    g.add_argument("--no-ipopt", action="store_true", help="skip the IPOPT runs")
    add_methods(p, "Table 3")
    g = p.add_argument_group("output")
    cli.add_output(g)
    cli.flag(g, "--quick", f"defaults --max-generations {QUICK['max_generations']}, "
                        f"--runs {' '.join(map(str, QUICK['runs']))}, --shooting "
                        f"{QUICK['shooting']}, --horizon {QUICK['horizon']['random']:g} "
                        f"(random) / {QUICK['horizon']['step']:g} (step)")


def add_methods(p, start):
    """Add ``--methods`` to parser ``p``: the registry's methods at parse time
    (read by :func:`methods_from`).

    Parameters
    ----------
    p : argparse.ArgumentParser
    start : str
        Where each method starts, for the help text.
    """
    p.add_argument_group("methods (design.optimize.methods.register adds one)").add_argument(
        "--methods", nargs="+", choices=list(METHODS), default=list(DEFAULT_METHODS),
        metavar="NAME", help=f"the optimisers run, each from {start}, every pair of optima "
                             f"compared; choose from {', '.join(METHODS)}")


def optimiser_settings(args, base):
    """The ES and IPOPT settings, checked: each flag, or ``base[flag]`` (the
    paper's or the ``--quick`` default) where it is None; ``(settings, pick)``
    with ``pick(flag)`` that rule for the study's other flags.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed flags of :func:`add_arguments` (``max_generations``, ``mu``,
        ``lam``, ``sigma0``, ``seed``, ``dt``, ``shooting``, ``hessian``).
    base : mapping
        ``{flag: default}``, at least ``max_generations``, ``mu``, ``lam`` and
        ``shooting``, with the ``--quick`` values already merged in.

    Returns
    -------
    settings : dict
        ``max_generations``, ``mu``, ``lam``, ``sigma0``, ``seed``, ``dt`` (s),
        ``shooting`` (intervals) and ``hessian``.
    pick : callable
        ``pick(flag)``: ``args.<flag>``, or ``base[flag]`` where it is None
        (:func:`design.study.flags.flag_or`).

    Raises
    ------
    cli.UsageError
        ``mu >= lam`` or ``sigma0 > 0.5`` (:func:`design.study.checks.check_es`).
    """
    pick = cli.flag_or(args, base)
    s = {"max_generations": pick("max_generations"), "mu": pick("mu"), "lam": pick("lam"),
         "sigma0": args.sigma0, "seed": args.seed, "dt": args.dt,
         "shooting": pick("shooting"), "hessian": args.hessian,
         "substeps": getattr(args, "substeps", 1)}
    cli.check_es(s["mu"], s["lam"], s["sigma0"])
    return s, pick


def resolve(args, kind, results):
    """Settings of the run: the flags, with the paper's or ``--quick`` defaults;
    the output folder ``--out``, else ``results``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed flags of :func:`add_arguments` and of the road (for the
        step road ``height``, m, and ``step_time``, s).
    kind : {"random", "step"}
        The road; chooses the default horizon and the step checks.
    results : str or pathlib.Path
        The study's default output folder.

    Returns
    -------
    dict
        ``max_generations``, ``budgets`` (the ES runs, ascending, the last one
        ``max_generations``), ``methods`` (:func:`methods_from`), ``mu``, ``lam``,
        ``sigma0``, ``seed``, ``horizon`` (s), ``dt`` (s), ``n`` (samples),
        ``shooting``, ``hessian``, ``ipopt`` (bool), ``weights`` (Weights),
        ``bounds`` ({name: (lo, hi)}), ``objective``, ``constraints`` (tuple), ``fixed`` ({name:
        value}), ``x0`` ({name: value} of ``--x0``, checked against the box of
        the free variables), ``out`` (Path).

    Raises
    ------
    cli.UsageError
        A combination argparse cannot check.
    """
    base = dict(PAPER, horizon={"random": RANDOM.horizon, "step": STEP.horizon})
    base |= QUICK if args.quick else {}
    s, pick = optimiser_settings(args, base)
    s["methods"] = methods_from(args)
    s["ipopt"] = "ipopt" in s["methods"]
    s["budgets"] = sorted({g for g in pick("runs") if g < s["max_generations"]}) + [s["max_generations"]]
    s["horizon"] = args.horizon if args.horizon is not None else base["horizon"][kind]
    s["n"] = cli.samples(s["horizon"], s["dt"])
    if kind == "step":
        cli.check_step(args.height, args.step_time, s["horizon"], s["dt"])
    cli.check_shooting(s["n"], s["shooting"])
    try:
        s["weights"] = Weights(*args.weights, measure=args.acc)
    except ValueError as exc:
        raise cli.UsageError(f"--weights: {cli.one_line(exc)}") from None
    s["bounds"] = design_flags.bounds_from(args, VARIABLES, TwinParameters(), TABLE5_BOUNDS)
    s["objective"], s["constraints"] = args.objective, tuple(args.constraints)
    fixed = dict(args.fix)
    if len(fixed) < len(args.fix):
        twice = sorted({n for n, _ in args.fix if [m for m, _ in args.fix].count(n) > 1})
        raise cli.UsageError(f"--fix {', '.join(twice)}: given twice; fix each variable once")
    unknown = sorted(set(fixed) - set(VARIABLES))
    if unknown:
        raise cli.UsageError(f"--fix: unknown design variable(s) {', '.join(unknown)}; "
                              f"choose from {', '.join(VARIABLES)}")
    for name, value in fixed.items():
        lo, hi = s["bounds"][name]
        if not lo <= value <= hi:
            raise cli.UsageError(f"--fix {name}={value:g}: outside the bounds "
                                  f"[{lo:g}, {hi:g}] {UNITS[name]}")
    if len(fixed) == len(VARIABLES):
        raise cli.UsageError("--fix: every design variable is fixed, nothing to optimise")
    s["fixed"] = {v: float(fixed[v]) for v in VARIABLES if v in fixed}
    s["x0"] = design_flags.start_from(args, {v: b for v, b in s["bounds"].items()
                                             if v not in fixed})
    s["out"] = cli.output_dir(args.out, results)
    return s


def methods_from(args):
    """The methods of ``--methods`` in their order, without ``ipopt`` under
    ``--no-ipopt``.

    Parameters
    ----------
    args : argparse.Namespace
        With ``methods`` and, if the study has it, ``no_ipopt``.

    Returns
    -------
    tuple of str

    Raises
    ------
    cli.UsageError
        A name given twice, or no method left.
    """
    drop = getattr(args, "no_ipopt", False)
    methods = tuple(m for m in args.methods if not (drop and m == "ipopt"))
    twice = sorted({m for m in methods if methods.count(m) > 1})
    if twice:
        raise cli.UsageError(f"--methods {', '.join(twice)}: given twice; name each method once")
    if not methods:
        raise cli.UsageError("--methods ipopt --no-ipopt: no method left; name another in "
                             f"--methods ({', '.join(METHODS)})")
    return methods


def inputs_record(script, argv, args, settings, scenario_info):
    """Every input of the run as a JSON-ready dict (no machine paths)."""
    from design.evaluate.jit import compiler
    flags = vars(args).copy()
    flags["constraints"] = [c.label for c in args.constraints]
    return report.json_ready({
        "script": script,
        "argv": list(argv),
        "flags": flags,
        "resolved": {k: v for k, v in settings.items()
                     if k not in ("weights", "out", "bounds", "constraints", "x0", "start")},
        "objective": settings["objective"],
        "constraints": [c.label for c in settings["constraints"]],
        "es": {"seed": settings["seed"], "runs": settings["budgets"], "mu": settings["mu"],
               "lam": settings["lam"], "sigma0": settings["sigma0"],
               "start": settings.get("start") or "Table 3 design (with --fix applied)"},
        "scenario": scenario_info,
        "weights": {"acc": settings["weights"].acc, "dtl": settings["weights"].dtl,
                    "sws": settings["weights"].sws, "acc_measure": settings["weights"].measure},
        "bounds": {k: list(v) for k, v in settings["bounds"].items()},
        "fixed": settings["fixed"],
        "model": {"name": "twin", "table3": TwinParameters().as_dict()},
        "reference": {"name": "passive", "table3": {k: v for k, v in TwinParameters()
                                                    .as_dict().items() if k in
                                                    ("ms", "mu", "kt", "c1", "k1")}},
        "ipopt": {"run": settings["ipopt"], "shooting_intervals": settings["shooting"],
                  "hessian": settings["hessian"]},
        "versions": report.versions(),
        "jit_compiler": compiler(),
        **({"vehicle": cli.vehicle_of(args).as_dict()} if hasattr(args, "vehicle") else {}),
    })


# ---------------------------------------------------------------- the flow

def entry(kind, description, road, add_road, setup, results):
    """``(main, build_parser)`` of the study on the ``kind`` road, writing into
    ``results`` unless ``--out`` is given.

    The parser has the argument group ``road`` of the road's flags
    (``add_road(group)``), then the shared ones (:func:`add_arguments`);
    ``main(argv=None) -> exit code`` runs :func:`run`.

    Parameters
    ----------
    kind : {"random", "step"}
        The road; the program is ``optimize_<kind>.py``.
    description : str
        The parser's description (``--help``).
    road : str
        Title of the argument group of the road's flags.
    add_road : callable
        ``add_road(group)`` adds the road's flags to that group.
    setup : callable
        ``setup(args, settings) -> (scenario, scenario_text, info, title)``,
        as in :func:`run`.
    results : str or pathlib.Path
        The default output folder.

    Returns
    -------
    main : callable
        ``main(argv=None) -> int``, the exit code.
    build_parser : callable
        ``build_parser() -> cli.Parser``.
    """
    def build_parser():
        """The command-line parser."""
        p = cli.Parser(prog=f"optimize_{kind}.py", description=description)
        add_road(p.add_argument_group(road))
        add_arguments(p)
        return p
    return cli.entry(build_parser, lambda args, argv: run(kind, args, argv, setup, results)), build_parser


def run(kind, args, argv, setup, results):
    """The study: settings, road, optimise, compare, write, report; the exit code (0).

    The settings (:func:`resolve`) and the study's own road,
    ``setup(args, settings) -> (scenario, scenario_text, info, title)`` (the
    scenario, a sentence, its record for the inputs JSON, the report's
    title); then the start and the paper's design are evaluated and each of
    ``--methods`` runs: the ES runs, IPOPT from Table 3 and from the ES
    optimum (and on the stationary cost for the random road), any other
    method from Table 3; the verdicts, the files ``optimize_<kind>*`` in
    ``settings["out"]`` and the text report on stdout.

    Parameters
    ----------
    kind : {"random", "step"}
        The road.
    args : argparse.Namespace
        The parsed command line.
    argv : list of str
        The command line, recorded in the inputs JSON.
    setup : callable
        ``setup(args, settings) -> (scenario, scenario_text, info, title)``.
    results : str or pathlib.Path
        The default output folder (without ``--out``).

    Returns
    -------
    int
        The exit code: 0, or 1 when an IPOPT run did not solve the problem
        (its row is written with ``success`` False and no multipliers, and is
        not compared).
    """
    t_start = time.perf_counter()
    settings = resolve(args, kind, results)
    scenario, scenario_text, info, title = setup(args, settings)
    prefix = f"optimize_{kind}"
    log = cli.progress(args.quiet)
    vehicle = cli.vehicle_of(args) if hasattr(args, "vehicle") else None
    study = TwinStudy(kind, scenario, settings, stationary=kind == "random", log=log,
                      vehicle=vehicle)
    # the start of every run: Table 3, or --x0 / Table 3 moved into the box (recorded)
    settings["start"] = design_flags.start_used(args, study.problem)
    study.start = ("Table 3" if settings["start"] is None else "--x0" if hasattr(args, "x0")
                   else "Table 3 moved into the box")
    # every input checked (the problems refuse a bad objective or constraint): record them
    report.write_json(settings["out"] / f"{prefix}_inputs.json",  # before the runs
                       inputs_record(f"{prefix}.py", argv, args, settings, info))
    log(f"twin-accumulator design, {kind} road: {scenario_text}")

    # ---- optimise ----
    rows = [study.evaluate(study.initial_x, "initial"), study.evaluate(study.paper_x, "paper")]
    methods = settings["methods"]
    runs, history = {}, None
    if "es" in methods:  # first: its optimum starts ipopt_from_es
        runs["es"], history = study.es_runs()
    for m in methods:
        if m == "ipopt":
            x0 = study.problem.x0
            runs[m] = [study.ipopt(x0, "ipopt")]
            if "es" in runs:
                runs[m].append(study.ipopt([runs["es"][-1][v] for v in study.free],
                                           "ipopt_from_es"))
            if study.stationary is not None:
                runs[m].append(study.ipopt(x0, "ipopt_stationary", study.stationary))
        elif m != "es":
            runs[m] = [study.optimum(m, study.problem.x0, m, what=f"{m}, from {study.start}")]
    rows += [r for m in methods for r in runs[m] if r is not None]

    # ---- report ----
    verdicts = compare(study, solved(rows), methods)
    reproducible = {} if history is None else es_reproducibility(history)
    wall = time.perf_counter() - t_start
    md = markdown(kind, title, rows, verdicts, reproducible, settings, scenario_text,
                  study.start)
    paths = write_outputs(prefix, settings["out"], rows, history, verdicts, md, title,
                          reproducible, wall, study.start)
    lines = [] if verdicts else [f"agreement: not checked ({not_checked(methods)})"]
    lines += [f"ES run of {g} generations: {'repeats' if same else 'DIFFERS from'} the first "
              f"{g} generations of the longest run" for g, same in reproducible.items()]
    print_report(rows, (*VARIABLES, "cost", "acc_wk_rms", "dtl_rms", "sws_rms"), verdicts,
                 lines, paths, wall)
    return failed_runs(f"{prefix}.py", study.failed)


def solved(rows):
    """The rows that are optima or given designs: a row of a method other than
    the ES that did not succeed (``success`` False: IPOPT did not converge) is
    left out of the comparisons (an ES run always has its best design).

    Parameters
    ----------
    rows : list of dict
        The results rows (with ``method`` and ``success``).

    Returns
    -------
    list of dict
        ``rows`` without the failed runs, in their order.
    """
    return [r for r in rows if r["success"] or r["method"] == "es"
            or r["method"].startswith("es_")]


def failed_runs(prog, failed):
    """The exit code of a study whose outputs are written.

    Parameters
    ----------
    prog : str
        The program, named in the line.
    failed : list of str
        One line per optimiser run that did not solve the problem
        (:attr:`Study.failed`).

    Returns
    -------
    int
        0, or :data:`cli.STUDY_FAILED` with one line on stderr naming the runs.
    """
    if not failed:
        return 0
    print(f"{prog}: error: {len(failed)} optimiser run(s) failed: {'; '.join(failed)}",
          file=sys.stderr)
    return cli.STUDY_FAILED


# ---------------------------------------------------------------- the studies

class Study:
    """Optimiser runs on one design problem, each reported as a results row.

    The rows of a given design (:meth:`evaluate`), an ES run (:meth:`es`) and
    an IPOPT run (:meth:`ipopt`), with progress lines; a subclass adds its
    columns in :meth:`row` (:class:`TwinStudy`, ``tune_pi.RoadStudy``).

    Parameters
    ----------
    problem : design.problem.problem.Problem
        The (time-domain) problem the optimisers search and every row is evaluated on.
    settings : dict
        ``mu``, ``lam``, ``sigma0``, ``seed``, ``hessian``, ``shooting``.
    log : callable
        Prints a progress line.
    label : str
        Prefix of the progress lines.
    """

    criteria = report.CRITERIA
    """The criteria of a row (those the problem evaluates)."""
    stats = None
    """The optimiser's columns of a row (None: all of :func:`report.result_stats`)."""
    stationary_column = "cost_stationary"
    """The column of a stationary optimum's own objective."""
    start = "Table 3"
    """What the problem's start is, in the progress lines and the report."""

    def __init__(self, problem, settings, log=print, label=""):
        self.problem, self.s, self.log, self.label = problem, settings, log, label
        self.failed = []
        """One line per IPOPT run that did not solve the problem (not converged, infeasible)."""

    def row(self, x, method, problem=None, **extra):
        """Row of design ``x`` of ``problem`` (default the study's), then ``extra``."""
        return report.design_row(self.problem if problem is None else problem, x, method,
                                  criteria=self.criteria, **extra)

    def evaluate(self, x, method, message="evaluated", problem=None, **extra):
        """Row of a given design ``x``: one evaluation, no optimiser."""
        t0 = time.perf_counter()
        row = self.row(x, method, problem, nfev=1, **extra, success=True, message=message,
                       active_bounds="")
        row["seconds"] = time.perf_counter() - t0
        return row

    def _stats(self, result):
        stats = report.result_stats(result)
        return stats if self.stats is None else {k: stats[k] for k in self.stats}

    def _design(self, x):
        return ", ".join(f"{v} = {xi:.6g}" for v, xi in zip(self.problem.variables, x))

    def es(self, method, generations, x0=None, start=None, what="es"):
        """One ES run of ``generations`` from ``x0`` (default the problem's);
        ``(result, row)``.

        Parameters
        ----------
        method : str
            The row's ``method``.
        generations : int
            Generations of the run.
        x0 : array_like, optional
            Start, in the problem's variables (physical units); default
            ``problem.x0``.
        start : str, optional
            What the start is, for the progress line (default :attr:`start`).
        what : str
            Name of the run in the progress lines.

        Returns
        -------
        result : design.optimize.methods.OptimizeResult
            The ES result (with its ``history``).
        row : dict
            Its results row (:meth:`row`, with :func:`report.result_stats`).
        """
        s = self.s
        self.log(f"{self.label}{what}: ({s['mu']}, {s['lam']})-ES, {generations} generations, "
                 f"seed {s['seed']}, sigma0 {s['sigma0']:g}, from {start or self.start}")
        res = minimize(self.problem, "es", x0=x0, max_generations=generations, mu=s["mu"],
                       lam=s["lam"], sigma0=s["sigma0"], seed=s["seed"],
                       callback=cli.es_progress(self.log, self.label + what, generations))
        cli.check_optimum(res, f"the {generations}-generation ES run", feasible=False)
        return res, self.row(res.x, method, **self._stats(res))

    def ipopt(self, x0, method, stationary=None, **options):
        """One IPOPT run from ``x0``, on the multiple-shooting NLP of the study's
        problem or on the ``stationary`` problem: :meth:`optimum` of ``"ipopt"``.

        Parameters
        ----------
        x0 : array_like
            Start, in the problem's variables (physical units).
        method : str
            The row's ``method``.
        stationary : design.problem.problem.StationaryProblem, optional
            Optimise this problem (same variables) instead of the study's.
        **options
            Further IPOPT options of :func:`design.optimize.methods.minimize`
            (``max_iter``, ``tol``, ``verbose``); the Hessian is
            ``settings["hessian"]``.

        Returns
        -------
        dict or None
            The row; None if IPOPT raised a RuntimeError (logged).
        """
        what = ("the stationary cost" if stationary else
                f"the multiple-shooting NLP, N = {self.s['shooting']} intervals")
        return self.optimum("ipopt", x0, method, stationary,
                            f"IPOPT ({method}) on {what}, {self.s['hessian']} Hessian",
                            hessian=self.s["hessian"], **options)

    def optimum(self, name, x0, method, stationary=None, what=None, **options):
        """One run of the registered method ``name`` from ``x0``
        (:func:`design.optimize.methods.minimize`), on the study's problem or on
        the ``stationary`` problem; its row (None if it raised).

        The design (IPOPT's on the bounds: design.optimize.nlp clips its
        relaxation) is evaluated on the study's problem; the row has the
        multiplier of every constraint the method reports (the fall of the
        objective per unit relaxation of its limit, nan without) and, for a
        stationary run, its own objective in :attr:`stationary_column`. A run
        that does not succeed or is infeasible is recorded in :attr:`failed`.

        Parameters
        ----------
        name : str
            A key of :data:`design.optimize.methods.METHODS`.
        x0 : array_like
            Start, in the problem's variables (physical units).
        method : str
            The row's ``method``.
        stationary : design.problem.problem.StationaryProblem, optional
            Optimise this problem (same variables) instead of the study's.
        what : str, optional
            The run in the progress lines; default ``"<name> (<method>)"``.
        **options
            Options of the method (:func:`design.optimize.methods.minimize`).

        Returns
        -------
        dict or None
            The row; None if the method raised a RuntimeError (logged).
        """
        problem = self.problem if stationary is None else stationary
        who = "IPOPT" if name == "ipopt" else name
        self.log(f"{self.label}{what or f'{who} ({method})'}, from " + self._design(x0))
        try:
            res = minimize(problem, name, x0=x0, **options)
        except RuntimeError as exc:  # a CasADi failure: report it, keep the study
            self.log(f"  {who} ({method}) failed: {cli.one_line(exc)}")
            return None
        solved = res.success and res.feasible
        # a failed solve's multipliers are not sensitivities of an optimum: nan
        extra = {f"multiplier[{c.label}]": float(res.sensitivities.get(c.label, math.nan))
                 if solved else math.nan for c in problem.constraints}
        if not solved:
            self.failed.append(f"{who} ({method}) did not solve the problem: "
                               f"{cli.one_line(res.message)}")
            print(f"{self.label}warning: {self.failed[-1]}; its row is no optimum and is not "
                  "compared", file=sys.stderr, flush=True)
        if stationary is not None:
            extra[self.stationary_column] = float(problem(res.x[None, :])[0])
        row = self.row(res.x, method, **self._stats(res), **extra)
        self.log(f"  {res.message} after {res.nit} iterations, {res.seconds:.1f} s: cost "
                 f"{row['cost']:.6f}, " + self._design(res.x))
        return row


class TwinStudy(Study):
    """The twin-accumulator design problems of one scenario and the optimisers run on them.

    Parameters
    ----------
    kind : {"random", "step"}
    scenario : design.problem.scenario.Scenario
    settings : dict
        From :func:`resolve`.
    stationary : bool
        Also build the stationary problem (random road).
    log : callable
        Prints a progress line.
    vehicle : models.vehicles.Vehicle, optional
        Its masses and tyre replace Table 3's (the strut start stays Table 3's)
        and its reference passive car normalises the cost; None: Table 3.
    """

    def __init__(self, kind, scenario, settings, stationary=False, log=print, vehicle=None):
        fixed, N, M = settings["fixed"], settings["shooting"], settings["substeps"]
        self.fixed = fixed
        self.free = tuple(v for v in VARIABLES if v not in fixed)
        base = TwinParameters() if vehicle is None else TwinParameters().replace(**vehicle.body)
        params = base.replace(**fixed)
        # The problem of all four variables evaluates any full design (initial,
        # paper); the optimisers search the free ones (the same problem if
        # nothing is fixed: same roads, same reference, same cost), every row
        # (ES, IPOPT, stationary IPOPT) under the same objective and constraints.
        kw = dict(bounds=settings["bounds"], weights=settings["weights"],
                  objective=settings["objective"], constraints=settings["constraints"],
                  x0=settings.get("x0") or None)
        if vehicle is not None:
            kw["reference_params"] = vehicle.passive()
        model, free = twin(), dict(variables=self.free, params=params)
        full = {} if vehicle is None else {"params": base}
        self.full = TimeDomainProblem(model, scenario, variables=VARIABLES, N=N, M=M, **full,
                                      **kw)
        super().__init__(self.full if not fixed else TimeDomainProblem(
            model, scenario, N=N, M=M, **free, **kw), settings, log)
        self.stationary = self.stationary_full = None
        if stationary:
            self.stationary_full = StationaryProblem(model, scenario, variables=VARIABLES,
                                                     **full, **kw)
            self.stationary = (self.stationary_full if not fixed else StationaryProblem(
                model, scenario, **free, **kw))
        self.paper_x = np.array([OPTIMA[kind][v] for v in VARIABLES], float)
        self.initial_x = self.complete(self.problem.x0)
        cli.check_stable_step(self.full.evaluator, self.full.full(self.initial_x)[0],
                              "the initial design (Table 3's strut)")

    def complete(self, x_free):
        """Full design vector (c1, k1, c2, k2) from the free variables."""
        d = dict(zip(self.free, np.asarray(x_free, float)))
        return np.array([d.get(v, self.fixed.get(v)) for v in VARIABLES], float)

    def row(self, x, method, problem=None, **extra):
        """Row with all four variables (the fixed ones added to a row of the free
        problem), the objective and the largest constraint violation (on the
        study's problem) and the stationary cost.

        Parameters
        ----------
        x : array_like
            Design in the variables of ``problem`` (physical units).
        method : str
            The row's ``method``.
        problem : design.problem.problem.Problem, optional
            The problem ``x`` belongs to; default the study's (free variables).
        **extra
            Further columns.

        Returns
        -------
        dict
            The row; ``multiplier[<constraint>]`` is nan unless ``extra`` has it,
            ``cost_stationary`` is there when the study has a stationary problem.
        """
        row = super().row(x, method, problem, **extra)
        for v, value in self.fixed.items():  # a full design keeps its own value
            row.setdefault(v, value)
        at = self.full.evaluate(np.array([[row[v] for v in VARIABLES]], float)).iloc[0]
        row["objective"], row["max_violation"] = float(at["objective"]), float(at["max_violation"])
        for c in self.full.constraints:
            row.setdefault(f"multiplier[{c.label}]", math.nan)
        if self.stationary_full is not None and "cost_stationary" not in row:
            x = np.array([row[v] for v in VARIABLES], float)
            row["cost_stationary"] = float(self.stationary_full(x[None, :])[0])
        return row

    def evaluate(self, x, method):
        """Row of a full design ``x`` evaluated on the study's cost."""
        row = super().evaluate(x, method, problem=self.full)
        if not math.isfinite(row["cost"]):
            raise cli.StudyError(
                f"the {method} design has no finite cost ({row['cost']}): the simulation "
                "diverges or the passive reference is zero; check the road and --dt")
        return row

    def es_runs(self):
        """The ES runs (separate, same seed); rows (longest last) and histories."""
        budgets = self.s["budgets"]
        rows, histories = [], []
        for g in budgets:
            res, row = self.es("es" if g == budgets[-1] else f"es_{g}", g, what=f"es[{g}]")
            hist = res.history
            row.update(generations=g, sigma_final=float(hist["sigma_mean"].iloc[-1]))
            # every run has a finite cost; the longest, the study's optimum, is feasible
            # (a shorter run may still be on its way to the feasible region)
            if g == budgets[-1]:  # the study's optimum (a shorter run may be on its way)
                cli.check_optimum(res, f"the {g}-generation ES run")
            if row["n_failed"]:
                self.log(f"  es[{g}]: {row['n_failed']} of {row['nfev']} candidates failed "
                         "(non-finite cost, counted as inf)")
            rows.append(row)
            hist.insert(0, "run", g)
            histories.append(hist)
        return rows, pd.concat(histories, ignore_index=True)


# ---------------------------------------------------------------- agreement

def optima(methods):
    """The rows of the optima of ``methods``, in order: ``es`` (the longest
    run), ``ipopt`` with ``ipopt_from_es`` and ``ipopt_stationary``, any other
    method under its name.

    Parameters
    ----------
    methods : sequence of str
        Keys of :data:`design.optimize.methods.METHODS`.

    Returns
    -------
    list of str
    """
    more = {"ipopt": ("ipopt", "ipopt_from_es", "ipopt_stationary")}
    return [name for m in methods for name in more.get(m, (m,))]


def pairs(methods):
    """The compared optima of ``methods``, ``(a, b, kind)``: every pair of
    :func:`optima` but ``ipopt_stationary``, in order, must agree (``check``);
    ``ipopt`` vs ``ipopt_stationary`` optimise different costs (``info``: the
    stationary expectation vs the simulated realisations).

    Every pair rather than each against the first: agreement within a
    tolerance is not transitive, and a pair that disagrees is named even when
    the first method is the one that failed.

    Parameters
    ----------
    methods : sequence of str
        Keys of :data:`design.optimize.methods.METHODS`.

    Returns
    -------
    list of (str, str, str)
    """
    names = [m for m in optima(methods) if m != "ipopt_stationary"]
    return [(a, b, "check") for i, a in enumerate(names) for b in names[i + 1:]] \
        + [("ipopt", "ipopt_stationary", "info")]


def not_checked(methods):
    """Why a study of ``methods`` has no verdicts."""
    return f"only {', '.join(methods)} was run; name more with --methods"


def verdicts(problem, by, pairs, rtol=1e-3, xtol=0.01, **fields):
    """Agreement (design.optimize.methods.agreement on ``problem``) of every pair
    ``(a, b, kind)`` of methods in ``by`` (rows by method), ``kind`` ``check``
    (must agree) or ``info``; each verdict has ``fields``, then ``a``, ``b``, ``kind``.

    Parameters
    ----------
    problem : design.problem.problem.Problem
        Gives the variables and their bound ranges.
    by : mapping
        ``{method: row}``; a pair with a method missing from it is skipped.
    pairs : iterable of (str, str, str)
        ``(a, b, kind)``, e.g. :func:`pairs`.
    rtol : float
        Relative cost tolerance.
    xtol : float
        Design tolerance, a fraction of each bound range.
    **fields
        Added to every verdict (e.g. ``road="step"``).

    Returns
    -------
    list of dict
        One verdict per available pair, in the order of ``pairs``.
    """
    out = []
    for a, b, kind in pairs:
        if a in by and b in by:
            v = agreement(problem, by[a], by[b], rtol=rtol, xtol=xtol)
            v.update(fields, a=a, b=b, kind=kind)
            out.append(v)
    return out


def compare(study, rows, methods=DEFAULT_METHODS, rtol=1e-3, xtol=0.01):
    """Agreement of the optima (:func:`verdicts` on :func:`pairs`), with explanations.

    Parameters
    ----------
    study : TwinStudy
        Its ``problem`` (free variables) judges the pairs, ``full`` is diagnosed.
    rows : list of dict
        The results rows, one per ``method``.
    methods : sequence of str
        The methods run (``--methods``).
    rtol : float
        Relative cost tolerance.
    xtol : float
        Design tolerance, a fraction of each bound range.

    Returns
    -------
    list of dict
        One per available pair: the fields of :func:`verdicts`,
        ``explanation`` (why they differ, empty if they agree,
        :func:`design.optimize.methods.explain`) and ``diagnosis``
        (:func:`design.optimize.methods.diagnose` on the four-variable problem, when
        they do not agree).
    """
    by = {r["method"]: r for r in rows}
    out = verdicts(study.problem, by, pairs(methods), rtol, xtol)
    for v in out:
        v.update(explanation="", diagnosis=None)
        if not v["agree"]:
            pair = {v["a"]: by[v["a"]], v["b"]: by[v["b"]]}
            v["diagnosis"] = diagnose(study.full, *pair.values(), v["worst_variable"],
                                      variables=study.free)
            v["explanation"] = explain(v, pair, v["diagnosis"], rtol, xtol,
                                       different_costs=v["kind"] == "info", units=UNITS,
                                       more_generations="more generations (--max-generations)")
    return out


def es_reproducibility(history):
    """Whether each shorter ES run repeats the first generations of the longest."""
    longest = history["run"].max()
    ref = history[history["run"] == longest].drop(columns="run").reset_index(drop=True)
    out = {}
    for g, h in history.groupby("run"):
        if g == longest:
            continue
        h = h.drop(columns="run").reset_index(drop=True)
        out[int(g)] = bool(np.array_equal(h.to_numpy(float), ref.iloc[:len(h)].to_numpy(float),
                                          equal_nan=True))
    return out


# ---------------------------------------------------------------- outputs

_fmt = report.cell


def markdown(kind, title, rows, verdicts, reproducible, settings, scenario_text,
             start="Table 3"):
    """The Table 6/7-like Markdown report (``start``: what the runs start from)."""
    by = {r["method"]: r for r in rows}
    number = {"random": 6, "step": 7}[kind]
    heads = {"initial": f"initial ({start})", "paper": f"paper optimum (Table {number})",
             "es": f"our ES ({settings['max_generations']} gen)",
             "ipopt": f"our IPOPT (from {start})", "ipopt_from_es": "our IPOPT (from ES)",
             "ipopt_stationary": "our IPOPT (stationary cost)"}
    cols = [(m, heads.get(m, f"our {m} (from {start})"))
            for m in ("initial", "paper", *optima(settings["methods"])) if m in by]
    cell = lambda key, *digits, bold="{}": [bold.format(_fmt(by[m].get(key), *digits))
                                            for m, _ in cols]
    body = [[v + (" (fixed)" if v in settings["fixed"] else ""), UNITS[v], *cell(v, 5)]
            for v in VARIABLES]
    body += [[c, report.MEANING[c][0], *cell(c)] for c in CRITERIA]
    body.append(["**J (cost)**", "-", *cell("cost", bold="**{}**")])
    if any("cost_stationary" in by[m] for m, _ in cols):
        body.append(["J, stationary (expected)", "-", *cell("cost_stationary")])
    lines = [f"# {title}", "", scenario_text, "", report.md_table(
        ["parameter", "unit", *(h for _, h in cols)], body, "ll" + "r" * len(cols))]
    w = settings["weights"]
    note = (f"{cost_formula(w)}, ACC = {w.measure}_rms, each criterion normalised by the passive car of Table 3 "
            "on the same road (J(passive) = 1). Every column is evaluated on the same "
            "simulated cost (the criteria are SI RMS values of that simulation).")
    if "cost_stationary" in by["initial"]:
        note += (" The last row is the exact stationary expectation of J (Lyapunov "
                 "equation) of each design.")
    lines += ["", note, ""]
    lines += report.agreement_section(verdicts, "design", not_checked(settings["methods"]))
    if "es" not in settings["methods"]:
        return "\n".join(lines + [""])
    lines += ["", "## ES runs", "",
              f"Separate runs of {', '.join(map(str, settings['budgets']))} generations, "
              f"each a ({settings['mu']}, {settings['lam']})-ES from {start} with seed "
              f"{settings['seed']} and sigma0 {settings['sigma0']:g}."]
    for g, same in reproducible.items():
        lines.append(f"- the {g}-generation run {'repeats exactly' if same else 'differs from'}"
                     f" the first {g} generations of the {settings['max_generations']}-generation run")
    es_rows = [r for r in rows if r["method"].startswith("es")]
    lines += ["", report.md_table(
        ["run", "generations", "nfev", "cost", *VARIABLES],
        [[r["method"], r["generations"], r["nfev"], _fmt(r["cost"])]
         + [_fmt(r[v], 5) for v in VARIABLES]
         for r in sorted(es_rows, key=lambda r: r["generations"])],
        "lrrr" + "r" * len(VARIABLES)), ""]
    return "\n".join(lines)


def plot_convergence(history, rows, path, title, reproducible=None, start="Table 3"):
    """Best cost so far per generation of each ES run, with reference levels.

    The longest run is drawn first and widest (all in the twin's colour), so
    shorter runs that repeat its first generations stay visible on top of it.
    """
    from design.study import figures

    by = {r["method"]: r for r in rows}
    reproducible = reproducible or {}
    fig, axes = figures.new_figure(1, 1, width=8, row_height=4.0, title=title)
    ax = axes[0, 0]
    runs = sorted(history["run"].unique(), reverse=True)
    for i, g in enumerate(runs):
        h = history[history["run"] == g]
        note = " (= start of the longest)" if reproducible.get(int(g)) else ""
        ax.step(h["generation"], h["best_so_far"], where="post", marker="os^vDx"[i % 6],
                ms=3 + 2 * (len(runs) - i), lw=1 + 1.5 * (len(runs) - 1 - i), alpha=0.8,
                color=("#1f5fbf", "#6f9be0", "#a9c4ef", "#0b2f66")[i % 4],
                label=f"ES, {g} generations{note}")
    styles = {"initial": ("0.5", ":", f"initial ({start})"),
              "paper": (figures.EXTRA["paper"]["color"], "-.", "paper optimum"),
              "ipopt": ("k", "--", f"IPOPT (from {start})")}
    more = [m for m in by if m in METHODS and m not in ("es", "ipopt")]
    styles |= {m: (f"C{i + 2}", (0, (3, 1, 1, 1)), f"{m} (from {start})")
               for i, m in enumerate(more)}
    for m, (color, ls, label) in styles.items():
        if m in by:
            ax.axhline(by[m]["cost"], color=color, ls=ls, lw=1,
                       label=f"{label}: {by[m]['cost']:.4f}")
    figures.finish(ax, "generation", "best cost so far, J (-) (passive car = 1)")
    figures.save(fig, path)


def write_outputs(prefix, out, rows, history, verdicts, md, title, reproducible=None, wall=None,
                  start="Table 3"):
    """Write the results CSV, the Markdown table, the timing JSON
    (:func:`report.write_results`), the ES history, the agreement CSV and
    the convergence plot with its data; return the paths.

    Parameters
    ----------
    prefix : str
        Stem of every file name (``optimize_<kind>``).
    out : pathlib.Path
        The output folder.
    rows : list of dict
        The results rows.
    history : pandas.DataFrame or None
        The ES histories, with their ``run`` (generation budget) column; None
        without the ES (no history, no convergence plot).
    verdicts : list of dict
        From :func:`compare`.
    md : str
        The Markdown report.
    title : str
        Title of the convergence plot.
    reproducible : mapping, optional
        ``{budget: bool}`` of :func:`es_reproducibility`, for the plot legend.
    wall : float, optional
        Wall time of the study, s (timing JSON).
    start : str
        What the runs start from, in the plot legend.

    Returns
    -------
    dict
        ``{name: pathlib.Path}``: ``results``, ``table``, ``timing``,
        ``history``, ``agreement``, ``plot``, ``plot_data`` (the ES's three only
        with a history).
    """
    paths = report.write_results(out, prefix, rows, COLUMNS + EXTRA, md, wall)
    if history is not None:
        paths["history"] = out / f"{prefix}_es_history.csv"
        files.write_csv(history, paths["history"], index=False)
    paths["agreement"] = out / f"{prefix}_agreement.csv"
    agree = pd.DataFrame([{k: v for k, v in d.items() if k != "diagnosis"}
                          | ({"line_spread": d["diagnosis"]["spread"],
                              "path_bump": d["diagnosis"]["bump"]} if d["diagnosis"] else {})
                          for d in verdicts])
    cols = ["a", "b", "kind", "agree", "cost_rel_diff", "max_design_diff", "worst_variable",
            "line_spread", "path_bump", "verdict", "explanation"]
    files.write_csv(agree.reindex(columns=cols), paths["agreement"], index=False)
    if history is not None:
        paths.update(plot=out / f"{prefix}_convergence.png",
                     plot_data=out / f"{prefix}_convergence.csv")
        curves = history[["run", "generation", "nfev", "best_so_far", "best", "mean",
                          "sigma_mean"]]
        files.write_csv(curves, paths["plot_data"], index=False)
        plot_convergence(history, rows, paths["plot"], title, reproducible, start)
    return paths


def print_report(rows, columns, verdicts, lines, paths, wall, file=None):
    """The text report on ``file`` (stdout): the rows (method, ``columns``,
    nfev, seconds), the verdicts, ``lines``, the files written.

    Parameters
    ----------
    rows : list of dict
        The results rows (with ``method``, ``nfev`` and ``seconds``).
    columns : sequence of str
        The columns shown between ``method`` and ``nfev``.
    verdicts : list of dict
        The agreement verdicts (:func:`report.verdict_lines`).
    lines : iterable of str
        Further lines, after the verdicts.
    paths : mapping
        ``{name: path}`` of the files written.
    wall : float
        Wall time of the study, s.
    file : file-like, optional
        Where to print; default ``sys.stdout``.
    """
    file = file or sys.stdout
    show = [(r["method"], *(_fmt(r.get(c)) for c in columns), r["nfev"], f"{r['seconds']:.1f}")
            for r in rows]
    print("", file=file)
    print(report.format_table(show, ("method", *columns, "nfev", "s")), file=file)
    print("", file=file)
    for line in report.verdict_lines(verdicts) + list(lines):
        print(line, file=file)
    print(f"\nwall time {wall:.1f} s; wrote "
          + ", ".join(report.shown(p) for p in paths.values()), file=file)
