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
   (``ipopt_stationary_random``);
3. ``--fmax F`` limits the actuator force, ``|Fa| <= F``
   (models.active_pi(saturated=True)); the loop is then nonlinear, so only
   the ES tunes it (the gradient runs and the stationary cost are skipped,
   with a note) and the paper's gains are evaluated with the limit too.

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
is in ``tune_pi_timing.json``.

Examples, from the project root::

    python studies/tune_pi.py
    python studies/tune_pi.py --fmax 1000
    python studies/tune_pi.py --twin-from-results
    python studies/tune_pi.py --quick --out quick_results

Bad arguments give a one-line error on stderr and exit code 2.
"""

import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # studies/ is not a package
import _cli  # noqa: E402
import _report  # noqa: E402

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from design.optimize import ES_DEFAULTS, agreement, minimize  # noqa: E402
from design.paper import (DESIGN_VARIABLES, PAPER_TABLES, PI_BOUNDS, TABLE5_BOUNDS,  # noqa: E402
                          pi_problem, twin_problem)
from design.problem import StationaryProblem, TimeDomainProblem  # noqa: E402
from design.scenario import Scenario  # noqa: E402
from models import ActiveParameters, TwinParameters, active_pi  # noqa: E402
from models.road import RandomRoad, StepRoad  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_OUT = "results"
"""Output folder, relative to the project root unless ``--out`` says otherwise."""

ROADS = ("random", "step")
GAINS = ("kp", "ki")
UNITS = _report.UNITS
_T8 = PAPER_TABLES["table8_pi"]
PAPER_INITIAL = {g: float(_T8[g][0]) for g in GAINS}
"""Table 8, initial gains (kp = 0, ki = 1)."""
PAPER_GAINS = {"random": {g: float(_T8[g][1]) for g in GAINS},
               "step": {g: float(_T8[g][2]) for g in GAINS}}
"""Table 8, tuned gains: kp = 0; ki = 1904 N s/m random, 800 N s/m step."""

COLUMNS = ("method", "kp", "ki", "cost", "acc_rms", "acc_wk_rms", "dtl_rms", "sws_rms",
           "fa_rms", "fa_peak")
"""The leading columns of ``tune_pi.csv``, in this order."""
EXTRA = ("power_mean", "nfev", *DESIGN_VARIABLES, "road", "fmax", "nit",
         "success", "message", "active_bounds", "stationary_cost")
"""The further columns, in this order."""
CRITERIA = ("acc_wk_rms", "acc_rms", "dtl_rms", "sws_rms", "fa_rms", "fa_peak", "power_mean")
"""The criteria of the Markdown table, in its order."""

PAPER = {"generations": ES_DEFAULTS["generations"], "mu": ES_DEFAULTS["mu"],
         "lam": ES_DEFAULTS["lam"], "shooting": 20,
         "horizon": {"random": 20.0, "step": 10.0}}
"""Default settings: a (4, 24)-ES for 50 generations (the paper's longest
run), 20 s random road / 10 s step at 1 ms, 20 shooting intervals."""
QUICK = {"generations": 6, "mu": 2, "lam": 12, "shooting": 4,
         "horizon": {"random": 2.0, "step": 3.0}}
"""``--quick``: a smoke run of the whole study in seconds (a test runs it)."""


# ---------------------------------------------------------------- command line

def build_parser():
    """The command-line parser."""
    p = _cli.Parser(
        prog="tune_pi.py",
        description="Tune the PI gains (kp, ki) of the active twin-accumulator suspension "
                    "on the paper's cost (Table 8) with the ES and IPOPT, on the "
                    "ES-optimised twin of each road.")
    g = p.add_argument_group("roads (paper section 4)")
    g.add_argument("--road-seed", type=_cli.nonnegative_int, default=1,
                   help="seed of the ISO 8608 class-D random road (20 m/s, f0 = 0)")
    g.add_argument("--horizon-random", type=_cli.positive_float, default=None,
                   help=f"random-road horizon, s (default {PAPER['horizon']['random']:g}, "
                        f"--quick {QUICK['horizon']['random']:g})")
    g.add_argument("--horizon-step", type=_cli.positive_float, default=None,
                   help=f"step-road horizon, s, beyond the step at {StepRoad().time:g} s "
                        f"(default {PAPER['horizon']['step']:g}, "
                        f"--quick {QUICK['horizon']['step']:g})")
    g.add_argument("--dt", type=_cli.positive_float, default=1e-3, help="sample time, s")
    g = p.add_argument_group("twin-accumulator network the controller acts on")
    g.add_argument("--twin-from-results", action="store_true",
                   help="read (c1, k1, c2, k2) from the 'es' rows of optimize_random.csv "
                        "and optimize_step.csv in --out instead of optimising them here "
                        "(default: optimise them with the ES, same settings and seed)")
    g = p.add_argument_group("evolution strategy")
    g.add_argument("--generations", type=_cli.positive_int, default=None,
                   help=f"ES generations, twin and PI runs (default {PAPER['generations']}, "
                        f"--quick {QUICK['generations']})")
    g.add_argument("--mu", type=_cli.positive_int, default=None,
                   help=f"parents (default {PAPER['mu']}, --quick {QUICK['mu']})")
    g.add_argument("--lam", type=_cli.positive_int, default=None,
                   help=f"offspring per generation, > --mu (default {PAPER['lam']}, "
                        f"--quick {QUICK['lam']})")
    g.add_argument("--sigma0", type=_cli.positive_float, default=ES_DEFAULTS["sigma0"],
                   help="initial step size, as a fraction of each bound range (<= 0.5)")
    g.add_argument("--seed", type=_cli.nonnegative_int, default=1, help="seed of the ES runs")
    g = p.add_argument_group("IPOPT cross-check")
    g.add_argument("--shooting", type=_cli.positive_int, default=None, metavar="N",
                   help="multiple-shooting intervals; must divide the samples of both "
                        f"roads (default {PAPER['shooting']}, --quick {QUICK['shooting']})")
    g.add_argument("--hessian", choices=("limited-memory", "exact"), default="limited-memory",
                   help="IPOPT Hessian")
    g.add_argument("--max-iter", type=_cli.positive_int, default=200,
                   help="IPOPT iteration limit")
    g = p.add_argument_group("actuator")
    g.add_argument("--fmax", type=_cli.positive_float, default=None, metavar="F",
                   help="actuator force limit |Fa| <= F, N (default: no limit); makes the "
                        "loop nonlinear: ES only, IPOPT skipped")
    g = p.add_argument_group("output")
    _cli.add_output(g)
    g.add_argument("--quick", action="store_true",
                   help=f"short smoke run: defaults --generations {QUICK['generations']}, "
                        f"--mu {QUICK['mu']}, --lam {QUICK['lam']}, --shooting "
                        f"{QUICK['shooting']}, horizons {QUICK['horizon']['random']:g} s "
                        f"random / {QUICK['horizon']['step']:g} s step; explicit flags win")
    return p


def resolve(args):
    """Settings of the run: the flags with the paper's or ``--quick`` defaults.

    Raises
    ------
    _cli.UsageError
        A combination argparse cannot check.
    """
    base = dict(PAPER)
    if args.quick:
        base.update(QUICK)
    pick = lambda name: getattr(args, name) if getattr(args, name) is not None else base[name]
    s = {"generations": pick("generations"), "mu": pick("mu"), "lam": pick("lam"),
         "sigma0": args.sigma0, "seed": args.seed, "dt": args.dt,
         "shooting": pick("shooting"), "hessian": args.hessian, "max_iter": args.max_iter,
         "road_seed": args.road_seed, "fmax": args.fmax, "quick": args.quick,
         "twin_from_results": args.twin_from_results}
    _cli.check_es(s["mu"], s["lam"], args.sigma0)
    s["horizon"] = {
        "random": args.horizon_random if args.horizon_random is not None
        else base["horizon"]["random"],
        "step": args.horizon_step if args.horizon_step is not None else base["horizon"]["step"]}
    s["n"] = {road: _cli.samples(s["horizon"][road], s["dt"], f"--horizon-{road}")
              for road in ROADS}
    step = StepRoad()
    _cli.check_step(step.height, step.time, s["horizon"]["step"], s["dt"])
    for road in ROADS:
        if s["n"][road] % s["shooting"]:
            raise _cli.UsageError(f"--shooting {s['shooting']} must divide the "
                                  f"{s['n'][road]} samples of the {road} road (horizon/dt)")
    s["out"] = out = _cli.output_dir(args.out, default=ROOT / DEFAULT_OUT)
    s["twins"] = ({road: twin_from_results(out, road) for road in ROADS}
                  if args.twin_from_results else None)
    return s


# ---------------------------------------------------------------- helpers

def twin_from_results(out, road):
    """``{c1, k1, c2, k2}`` of the ``es`` row of ``optimize_<road>.csv`` in ``out``."""
    path = out / f"optimize_{road}.csv"
    if not path.is_file():
        raise _cli.UsageError(f"--twin-from-results: no optimize_{road}.csv in --out; run "
                              f"studies/optimize_{road}.py first or drop the flag")
    frame = pd.read_csv(path)
    missing = [c for c in ("method", *DESIGN_VARIABLES) if c not in frame]
    rows = frame[frame["method"] == "es"] if "method" in frame else frame.iloc[:0]
    if missing or rows.empty:
        raise _cli.UsageError(f"--twin-from-results: optimize_{road}.csv has no 'es' row "
                              f"with columns {', '.join(DESIGN_VARIABLES)}")
    return {v: float(rows.iloc[0][v]) for v in DESIGN_VARIABLES}


_fmt = _report.cell


# ---------------------------------------------------------------- the study

class RoadStudy:
    """The twin and the PI problems of one road, and the rows of its optimisers.

    Parameters
    ----------
    road : {"random", "step"}
    settings : dict
        From :func:`resolve`.
    log : callable
        Prints a progress line.
    """

    def __init__(self, road, settings, log=print):
        self.road, self.s, self.log = road, settings, log
        self.scenario = Scenario(road, seeds=(settings["road_seed"],),
                                 horizon=settings["horizon"][road], dt=settings["dt"])
        self.x_paper = np.array([PAPER_GAINS[road][g] for g in GAINS], float)
        self.twin = None
        self.twin_info = {}

    # ---- the twin ----
    def optimise_twin(self):
        """ES on (c1, k1, c2, k2) from Table 3, or the ``es`` row of the optimize study."""
        s = self.s
        if s["twin_from_results"]:
            self.twin = dict(s["twins"][self.road])
            self.twin_info = {"source": f"optimize_{self.road}.csv, row es",
                              **self.twin}
            self.log(f"[{self.road}] twin from optimize_{self.road}.csv: "
                     + ", ".join(f"{v} = {self.twin[v]:.6g}" for v in DESIGN_VARIABLES))
            return
        problem = twin_problem(self.scenario)
        self.log(f"[{self.road}] twin-accumulator network: ({s['mu']}, {s['lam']})-ES, "
                 f"{s['generations']} generations, seed {s['seed']}, from Table 3, "
                 "Table 5 bounds")
        res = minimize(problem, "es", generations=s["generations"], mu=s["mu"],
                       lam=s["lam"], sigma0=s["sigma0"], seed=s["seed"],
                       callback=self._progress(f"[{self.road}] twin es"))
        row = _report.result_row(problem, res)
        self.twin = {v: float(row[v]) for v in DESIGN_VARIABLES}
        self.twin_info = {"source": "evolution strategy (this study)",
                          **{k: row[k] for k in ("cost", "acc_rms", "acc_wk_rms", "dtl_rms",
                                                 "sws_rms", "nfev", "nit",
                                                 "success", "message", "active_bounds")},
                          **self.twin}
        self.log(f"[{self.road}] twin optimum: cost {row['cost']:.6f}, "
                 + ", ".join(f"{v} = {self.twin[v]:.6g}" for v in DESIGN_VARIABLES)
                 + (f" (on bounds: {row['active_bounds']})" if row["active_bounds"] else ""))

    def _progress(self, label):
        t0 = time.perf_counter()

        def progress(h):
            self.log(f"  {label} gen {h['generation']:3d}  nfev {h['nfev']:5d}  "
                     f"best {h['best']:.6f}  best so far {h['best_so_far']:.6f}  "
                     f"step {h['sigma_mean']:.3g}  {time.perf_counter() - t0:6.1f} s")
        return progress

    # ---- the PI problem ----
    def build(self):
        """The time-domain PI problem on the twin (saturated with ``--fmax``)."""
        s = self.s
        twin = TwinParameters().replace(**self.twin)
        if s["fmax"] is None:
            self.problem = pi_problem(self.scenario, twin, N=s["shooting"])
        else:
            params = ActiveParameters.from_twin(twin, fmax=s["fmax"])
            self.problem = TimeDomainProblem(active_pi(saturated=True), self.scenario,
                                             variables=GAINS, bounds=PI_BOUNDS, params=params,
                                             N=s["shooting"])
        self.params = self.problem.params

    def row(self, x, method, **extra):
        """Row of gains ``x`` evaluated on the road's time-domain PI problem."""
        frame = self.problem.evaluate(np.asarray(x, float)[None, :])
        r = {"method": method, **{g: float(v) for g, v in zip(GAINS, x)}}
        for k in ("cost", "acc_rms", "acc_wk_rms", "dtl_rms", "sws_rms", "fa_rms",
                  "fa_peak", "power_mean"):
            r[k] = float(frame[k].iloc[0])
        r.update(self.twin, road=self.road,
                 fmax=self.s["fmax"] if self.s["fmax"] is not None else math.inf)
        r.update(extra)
        return r

    def paper(self):
        """The paper's Table 8 gains for this road."""
        t0 = time.perf_counter()
        r = self.row(self.x_paper, f"paper_{self.road}", nfev=1, nit=0, success=True,
                     message="evaluated (paper Table 8)", active_bounds="")
        r["seconds"] = time.perf_counter() - t0
        return r

    def uncontrolled(self):
        """The optimised twin without control (kp = ki = 0), for the report."""
        return self.row(np.zeros(2), f"twin_{self.road}")

    def es(self):
        """ES on (kp, ki) from the paper's gains."""
        s = self.s
        self.log(f"[{self.road}] PI gains: ({s['mu']}, {s['lam']})-ES, {s['generations']} "
                 f"generations, seed {s['seed']}, from kp = {self.x_paper[0]:g}, "
                 f"ki = {self.x_paper[1]:g}")
        res = minimize(self.problem, "es", x0=self.x_paper, generations=s["generations"],
                       mu=s["mu"], lam=s["lam"], sigma0=s["sigma0"], seed=s["seed"],
                       callback=self._progress(f"[{self.road}] pi es"))
        row = _report.result_row(self.problem, res)
        return self.row(res.x, f"es_{self.road}", nfev=row["nfev"], seconds=row["seconds"],
                        nit=row["nit"], success=row["success"], message=row["message"],
                        active_bounds=row["active_bounds"])

    def ipopt(self, stationary=False):
        """IPOPT from the paper's gains, time domain or stationary; None if it raised."""
        s = self.s
        if stationary:
            problem = StationaryProblem(active_pi("skyhook"), self.scenario, variables=GAINS,
                                        bounds=PI_BOUNDS, params=self.params)
            method, what = f"ipopt_stationary_{self.road}", "the stationary cost (skyhook form)"
        else:
            problem = self.problem
            method = f"ipopt_{self.road}"
            what = f"the multiple-shooting NLP, N = {s['shooting']} intervals"
        self.log(f"[{self.road}] PI gains: IPOPT on {what}, {s['hessian']} Hessian, from "
                 f"kp = {self.x_paper[0]:g}, ki = {self.x_paper[1]:g}")
        try:
            res = minimize(problem, "ipopt", x0=self.x_paper, hessian=s["hessian"],
                           max_iter=s["max_iter"])
            own = _report.result_row(problem, res)
        except RuntimeError as exc:  # a CasADi failure: report it, keep the study
            self.log(f"  IPOPT ({method}) failed: {_cli.one_line(exc)}")
            return None
        extra = {k: own[k] for k in ("nfev", "seconds", "nit", "success", "message",
                                     "active_bounds")}
        if stationary:
            extra["stationary_cost"] = own["cost"]
        x = res.x  # on the box: design.nlp clips IPOPT's relaxed bounds
        r = self.row(x, method, **extra)
        self.log(f"  {res.message} after {res.nit} iterations, {res.seconds:.1f} s: cost "
                 f"{r['cost']:.6f}, kp = {x[0]:.6g}, ki = {x[1]:.6g}")
        return r


def table(rows):
    """Rows as a DataFrame, the required columns first (timings go to the timing JSON)."""
    frame = pd.DataFrame(rows).drop(columns="seconds", errors="ignore")
    cols = [c for c in COLUMNS + EXTRA if c in frame]
    return frame[cols + [c for c in frame if c not in cols]]


# ---------------------------------------------------------------- report

def compare(studies, by, rtol=1e-3, xtol=0.01):
    """ES vs IPOPT per road (must agree) and the time-domain vs stationary optimum."""
    out = []
    for road, st in studies.items():
        pairs = [(f"es_{road}", f"ipopt_{road}", "check")]
        if road == "random":
            pairs.append((f"ipopt_{road}", f"ipopt_stationary_{road}", "info"))
        for a, b, kind in pairs:
            if a in by and b in by:
                v = agreement(st.problem, by[a], by[b], rtol=rtol, xtol=xtol)
                v.update(road=road, a=a, b=b, kind=kind)
                if kind == "info":
                    v["verdict"] += (" (different objectives: the simulated realisation "
                                     "from rest vs the exact stationary expectation)")
                out.append(v)
    return out


def bound_notes(rows):
    """Lines naming every tuned gain that ends on a bound."""
    notes = []
    for r in rows:
        if r.get("active_bounds"):
            notes.append(f"{r['method']}: on a bound ({r['active_bounds']}); PI_BOUNDS "
                         f"kp in [{PI_BOUNDS['kp'][0]:g}, {PI_BOUNDS['kp'][1]:g}] kg, "
                         f"ki in [{PI_BOUNDS['ki'][0]:g}, {PI_BOUNDS['ki'][1]:g}] N s/m")
    return notes


def markdown(rows, extra_rows, verdicts, notes, settings, scenario_text):
    """The Table 8-like Markdown report."""
    by = {r["method"]: r for r in rows}
    cols = [("paper_random", "paper tuned, random"), ("paper_step", "paper tuned, step"),
            ("es_random", "our ES, random"), ("ipopt_random", "our IPOPT, random"),
            ("ipopt_stationary_random", "our IPOPT stationary, random"),
            ("es_step", "our ES, step"), ("ipopt_step", "our IPOPT, step")]
    cols = [(m, h) for m, h in cols if m in by]
    sat = (f", actuator limit |Fa| <= {settings['fmax']:g} N" if settings["fmax"] is not None
           else "")
    lines = ["# PI controller gains of the active twin-accumulator suspension, cf. paper "
             "Table 8", "", scenario_text + sat, "",
             "| gain | unit | paper initial | " + " | ".join(h for _, h in cols) + " |",
             "|---|---|---:|" + "---:|" * len(cols)]
    for g in GAINS:
        lines.append(f"| {g} | {UNITS[g]} | {_fmt(PAPER_INITIAL[g])} | "
                     + " | ".join(_fmt(by[m][g], 5) for m, _ in cols) + " |")
    lines += ["", "Criteria of every row on its road (SI units; the optimised twin without "
              "control, kp = ki = 0, for comparison):", ""]
    all_rows = rows + extra_rows
    heads = ["method", "road", "kp", "ki", "J (cost)", *CRITERIA]
    lines += ["| " + " | ".join(heads) + " |", "|---|---|" + "---:|" * (len(heads) - 2)]
    for road in ROADS:
        for r in all_rows:
            if r["road"] == road:
                lines.append(f"| {r['method']} | {road} | {_fmt(r['kp'], 5)} | "
                             f"{_fmt(r['ki'], 5)} | **{_fmt(r['cost'])}** | "
                             + " | ".join(_fmt(r[c]) for c in CRITERIA) + " |")
    lines += ["", "Twin network used (N s/m, N/m):", ""]
    for road in ROADS:
        r = next(r for r in rows if r["road"] == road)
        lines.append(f"- {road}: " + ", ".join(f"{v} = {_fmt(r[v], 6)}" for v in DESIGN_VARIABLES))
    lines += ["", "J = 0.5 ACC/ACC_ref + 0.45 DTL/DTL_ref + 0.05 SWS/SWS_ref (Table 4), ACC = "
              "acc_wk_rms, each criterion normalised by the passive car of Table 3 on the "
              "same road (J(passive) = 1). Every row is evaluated on the same simulated cost "
              "of its road; the stationary optimum's own objective is in the CSV column "
              "stationary_cost. Bounds (design.paper.PI_BOUNDS): "
              f"{PI_BOUNDS['kp'][0]:g} <= kp <= {PI_BOUNDS['kp'][1]:g} kg, "
              f"{PI_BOUNDS['ki'][0]:g} <= ki <= {PI_BOUNDS['ki'][1]:g} N s/m.", "",
              "## Agreement (cost within 1e-3 relative, gains within 1 % of each bound range)",
              ""]
    if not verdicts:
        lines.append("- not checked: IPOPT was not run")
    for v in verdicts:
        mark = _report.verdict_mark(v)
        lines.append(f"- **{v['road']}: {v['a']} vs {v['b']}: {mark}**: {v['verdict']}")
    if notes:
        lines += ["", "## Notes", ""] + [f"- {n}" for n in notes]
    lines += [""]
    return "\n".join(lines)


def print_report(rows, verdicts, notes, paths, wall):
    """The text report on stdout."""
    print()
    heads = ("method", "kp", "ki", "cost", "acc_wk_rms", "dtl_rms", "sws_rms", "fa_rms",
             "fa_peak", "power_mean")
    print(_report.format_table([[r["method"]] + [_fmt(r[h]) for h in heads[1:]] for r in rows],
                            heads))
    print()
    for v in verdicts:
        mark = _report.verdict_mark(v)
        print(f"{v['road']}: {v['a']} vs {v['b']}: {mark}: {v['verdict']}")
    for n in notes:
        print(f"note: {n}")
    print(f"\nwrote {', '.join(p.name for p in paths.values())} in {paths['results'].parent}"
          f" ({wall:.1f} s)")


# ---------------------------------------------------------------- main

def _run(args, argv):
    t_start = time.perf_counter()
    # ---- setup ----
    # The flags with the paper's (or --quick) defaults, checked before any work.
    s = resolve(args)
    road = RandomRoad()
    step = StepRoad()
    scenario_text = (f"Roads: ISO 8608 class {road.road_class} random road at {road.speed:g} "
                     f"m/s (f0 = {road.f0:g} Hz, seed {s['road_seed']}), "
                     f"{s['horizon']['random']:g} s; step of {step.height:g} m at "
                     f"{step.time:g} s, {s['horizon']['step']:g} s; dt = {s['dt']:g} s, "
                     "from rest, RK4.")
    log = _cli.progress(args.quiet)
    log("PI tuning of the active twin-accumulator suspension. " + scenario_text)
    notes = []
    if s["fmax"] is not None:
        notes.append(f"actuator limit |Fa| <= {s['fmax']:g} N: the loop is nonlinear "
                     "(models.active_pi(saturated=True)), so only the ES tunes it; the "
                     "IPOPT rows (shooting NLP and stationary cost) are skipped")
    studies = {r: RoadStudy(r, s, log=log) for r in ROADS}

    # ---- the twin network ----
    # Optimised by the ES on each road (or read from the optimize studies).
    for st in studies.values():
        st.optimise_twin()
        st.build()

    # ---- tune the PI gains ----
    # The paper's gains, the ES and IPOPT (time domain; stationary on the
    # random road), all from the paper's gains, all rows on the same cost.
    rows, extra_rows = [], []
    for name, st in studies.items():
        rows.append(st.paper())
        extra_rows.append(st.uncontrolled())
    for name, st in studies.items():
        rows.append(st.es())
        if s["fmax"] is None:
            for stationary in ((False, True) if name == "random" else (False,)):
                r = st.ipopt(stationary)
                if r is not None:
                    rows.append(r)
                else:
                    notes.append(f"IPOPT ({'stationary' if stationary else 'shooting'}, "
                                 f"{name}) raised an error: no row")
    for r in rows:
        if r["method"].startswith("ipopt") and not r["success"]:
            notes.append(f"{r['method']}: IPOPT did not converge ({r['message']})")

    # ---- report ----
    by = {r["method"]: r for r in rows}
    verdicts = compare(studies, by)
    notes += bound_notes(rows)
    for name in ROADS:
        tuned = [by[m]["cost"] for m in (f"es_{name}", f"ipopt_{name}") if m in by]
        paper = by[f"paper_{name}"]
        if tuned:
            gain = 1 - min(tuned) / paper["cost"]
            notes.append(f"{name}: the tuned gains lower J by {gain:.1%} from the paper's "
                         f"(kp = {paper['kp']:g}, ki = {paper['ki']:g}: J = "
                         f"{paper['cost']:.4f})")
    wall = time.perf_counter() - t_start
    md = markdown(rows, extra_rows, verdicts, notes, s, scenario_text)
    out = s["out"]
    paths = {"results": out / "tune_pi.csv", "table": out / "tune_pi_table.md",
             "inputs": out / "tune_pi_inputs.json"}
    table(rows).to_csv(paths["results"], index=False)
    paths["table"].write_text(md)
    record = {
        "script": "tune_pi.py", "argv": list(argv), "flags": vars(args).copy(),
        "resolved": {k: v for k, v in s.items() if k not in ("out", "twins")},
        "roads": {"random": {"kind": "random", "road_class": road.road_class,
                             "speed": road.speed, "f0": road.f0, "n0": road.n0,
                             "seed": s["road_seed"], "horizon": s["horizon"]["random"],
                             "generator": "models.road.RandomRoad().profile(dt, horizon, "
                                          "numpy.random.default_rng(seed))"},
                  "step": {"kind": "step", "height": step.height, "time": step.time,
                           "horizon": s["horizon"]["step"]},
                  "dt": s["dt"], "integrator": "rk4"},
        "weights": {"acc": 0.5, "dtl": 0.45, "sws": 0.05, "acc_measure": "acc_wk"},
        "bounds": {"pi": {k: list(v) for k, v in PI_BOUNDS.items()},
                   "twin": {k: list(v) for k, v in TABLE5_BOUNDS.items()}},
        "paper_table8": {"initial": PAPER_INITIAL, **PAPER_GAINS},
        "es": {"generations": s["generations"], "mu": s["mu"], "lam": s["lam"],
               "sigma0": s["sigma0"], "seed": s["seed"],
               "start": {"twin": "Table 3", "pi": "the paper's Table 8 gains of the road"}},
        "ipopt": {"run": s["fmax"] is None, "shooting_intervals": s["shooting"],
                  "hessian": s["hessian"], "max_iter": s["max_iter"]},
        "fmax": s["fmax"],
        "twin": {name: st.twin_info for name, st in studies.items()},
        "parameters": {name: dict(zip(st.problem.model.parameters, st.problem.p0))
                       for name, st in studies.items()},
        "passive_reference": {name: {k: st.problem.reference[0][k] for k in
                                     ("acc_rms", "acc_wk_rms", "dtl_rms", "sws_rms")}
                              for name, st in studies.items()},
        "uncontrolled_twin": extra_rows,
        "verdicts": verdicts, "notes": notes, "versions": _report.versions(),
    }
    _report.write_json(paths["inputs"], record)
    paths["timing"] = _report.write_timing(out, "tune_pi", wall, methods={
        r["method"]: r.get("seconds") for r in rows})
    print_report(rows, verdicts, notes, paths, wall)
    bad = [r["method"] for r in rows if not math.isfinite(r["cost"])]
    if len(bad) == len(rows):
        raise _cli.StudyError("no tuned or paper gains have a finite cost: the simulations "
                              "diverge; check --dt and the horizons")
    if bad:
        print(f"tune_pi.py: warning: non-finite cost for {len(bad)} of {len(rows)} rows "
              f"({', '.join(bad)})", file=sys.stderr)
        return 1
    return 0


main = _cli.entry(build_parser, _run)
"""``main(argv=None)``: run the command line ``argv``; return the exit code."""

if __name__ == "__main__":
    sys.exit(main())
