"""The report of ``tune_pi.py``: its verdicts, notes, Markdown table and inputs record.

A private module of the study (``studies/_tune_pi_report.py``).
"""

from design.paper import (DESIGN_VARIABLES, PI_BOUNDS, PI_GAINS, PI_INITIAL, TABLE4,
                          TABLE5_BOUNDS, WEIGHTS, cost_formula)
from design.problem.scenario import ROADS
from design.study import cli, report
from models.road import RandomRoad, StepRoad
from studies import _crosscheck as crosscheck

GAINS = ("kp", "ki")
CRITERIA = ("acc_wk_rms", "acc_rms", "dtl_rms", "sws_rms", "fa_rms", "fa_peak", "power_mean")
"""The criteria of the Markdown table, in its order."""
_fmt = report.cell


def compare(studies, by, methods, rtol=1e-3, xtol=0.01):
    """Every pair of the methods' optima per road (must agree,
    :func:`crosscheck.pairs`) and the time-domain vs stationary optimum."""
    out = []
    for road, st in studies.items():
        pairs = [(f"{a}_{road}", f"{b}_{road}", kind) for a, b, kind in crosscheck.pairs(methods)]
        out += crosscheck.verdicts(st.problem, by, pairs, rtol, xtol, road=road)
    for v in out:
        if v["kind"] == "info":
            v["verdict"] += (" (different objectives: the simulated realisation "
                             "vs the exact stationary expectation)")
    return out


def notes_on(rows, methods):
    """Lines naming every IPOPT run that did not converge and every tuned gain
    that ends on a bound, and how much the tuned gains lower the paper's J."""
    by = {r["method"]: r for r in rows}
    notes = [f"{r['method']}: IPOPT did not converge ({r['message']})" for r in rows
             if r["method"].startswith("ipopt") and not r["success"]]
    notes += [f"{r['method']}: on a bound ({r['active_bounds']}); PI_BOUNDS "
              f"kp in [{PI_BOUNDS['kp'][0]:g}, {PI_BOUNDS['kp'][1]:g}] kg, "
              f"ki in [{PI_BOUNDS['ki'][0]:g}, {PI_BOUNDS['ki'][1]:g}] N s/m"
              for r in rows if r.get("active_bounds")]
    for name in ROADS:
        tuned = [by[f"{m}_{name}"]["cost"] for m in methods if f"{m}_{name}" in by]
        paper = by[f"paper_{name}"]
        if tuned:
            notes.append(f"{name}: the tuned gains lower J by {1 - min(tuned) / paper['cost']:.1%}"
                         f" from the paper's (kp = {paper['kp']:g}, ki = {paper['ki']:g}: J = "
                         f"{paper['cost']:.4f})")
    return notes


def markdown(rows, extra_rows, verdicts, notes, settings, scenario_text):
    """The Table 8-like Markdown report."""
    by = {r["method"]: r for r in rows}
    name = {"es": "ES", "ipopt": "IPOPT", "ipopt_stationary": "IPOPT stationary"}
    cols = [("paper_random", "paper tuned, random"), ("paper_step", "paper tuned, step")]
    cols += [(f"{m}_{road}", f"our {name.get(m, m)}, {road}") for road in ROADS
             for m in crosscheck.optima(settings["methods"])]
    cols = [(m, h) for m, h in cols if m in by]
    sat = (f", actuator limit |Fa| <= {settings['fmax']:g} N" if settings["fmax"] is not None
           else "")
    lines = ["# PI controller gains of the active twin-accumulator suspension, cf. paper "
             "Table 8", "", scenario_text + sat, "", report.md_table(
                 ["gain", "unit", "paper initial", *(h for _, h in cols)],
                 [[g, report.UNITS[g], _fmt(PI_INITIAL[g]),
                   *(_fmt(by[m][g], 5) for m, _ in cols)] for g in GAINS],
                 "llr" + "r" * len(cols))]
    lines += ["", "Criteria of every row on its road (SI units; the optimised twin without "
              "control, kp = ki = 0, for comparison):", ""]
    heads = ["method", "road", "kp", "ki", "J (cost)", *CRITERIA]
    lines.append(report.md_table(heads, [
        [r["method"], road, _fmt(r["kp"], 5), _fmt(r["ki"], 5), f"**{_fmt(r['cost'])}**",
         *(_fmt(r[c]) for c in CRITERIA)] for road in ROADS for r in rows + extra_rows
        if r["road"] == road], "ll" + "r" * (len(heads) - 2)))
    lines += ["", "Twin network used (N s/m, N/m):", ""]
    for road in ROADS:
        r = next(r for r in rows if r["road"] == road)
        lines.append(f"- {road}: " + ", ".join(f"{v} = {_fmt(r[v], 6)}" for v in DESIGN_VARIABLES))
    lines += ["", f"{cost_formula()} (Table 4), ACC = acc_wk_rms, each criterion "
              "normalised by the passive car of Table 3 on the same road (J(passive) = 1). "
              "Every row is evaluated on the same simulated cost of its road; the stationary optimum's own objective is in the CSV column "
              "stationary_cost. Bounds (design.paper.PI_BOUNDS): "
              f"{PI_BOUNDS['kp'][0]:g} <= kp <= {PI_BOUNDS['kp'][1]:g} kg, "
              f"{PI_BOUNDS['ki'][0]:g} <= ki <= {PI_BOUNDS['ki'][1]:g} N s/m.", ""]
    lines += report.agreement_section(verdicts, "gains", "IPOPT was not run")
    if notes:
        lines += ["", "## Notes", ""] + [f"- {n}" for n in notes]
    return "\n".join(lines + [""])


def inputs_record(argv, args, s, studies, extra_rows, verdicts, notes):
    """Every input of the run, the twin optimisation, the passive references,
    the verdicts (for ``tune_pi_inputs.json``)."""
    road, step = RandomRoad(), StepRoad()
    return {
        "script": "tune_pi.py", "argv": list(argv), "flags": vars(args).copy(),
        "resolved": {k: v for k, v in s.items() if k not in ("out", "twins")},
        "roads": {"random": {"kind": "random", "road_class": road.road_class,
                             "speed": road.speed, "f0": road.f0, "n0": road.n0,
                             "seed": s["road_seed"], "horizon": s["horizon"]["random"],
                             "start": s["start"],
                             "generator": "models.road.RandomRoad().profile(dt, horizon, "
                                          "numpy.random.default_rng(seed))",
                             "hold": "linear"},
                  "step": {"kind": "step", "height": step.height, "time": step.time,
                           "horizon": s["horizon"]["step"], "hold": "zero"},
                  "dt": s["dt"], "integrator": "rk4"},
        "weights": dict(TABLE4, acc_measure=WEIGHTS.measure),
        "bounds": {"pi": PI_BOUNDS, "twin": TABLE5_BOUNDS},  # tuples as JSON lists
        "paper_table8": {"initial": PI_INITIAL, **PI_GAINS},
        "es": {**{k: s[k] for k in ("max_generations", "mu", "lam", "sigma0", "seed")},
               "start": {"twin": "Table 3", "pi": "the paper's Table 8 gains of the road"}
               if "x0" not in s else {"twin": "Table 3", "pi": "the paper's Table 8 gains of the "
                                      "road", "replaced by --x0": s["x0"]}},
        "ipopt": {"run": s["fmax"] is None, "shooting_intervals": s["shooting"],
                  "hessian": s["hessian"], "max_iter": s["max_iter"]},
        "fmax": s["fmax"],
        "twin": {name: st.twin_info for name, st in studies.items()},
        "parameters": {name: dict(zip(st.problem.model.parameters, st.problem.p0))
                       for name, st in studies.items()},
        "passive_reference": {name: {k: st.problem.reference[0][k] for k in report.CRITERIA}
                              for name, st in studies.items()},
        "uncontrolled_twin": extra_rows,
        "verdicts": verdicts, "notes": notes, "versions": report.versions(),
        **({"vehicle": cli.vehicle_of(args).as_dict()} if hasattr(args, "vehicle") else {}),
    }
