"""Real dampers on real roads: the best linear damper against asymmetric and digressive curves.

For each vehicle (``--vehicles``, realistic cars by default) the damper of the
passive strut is designed as a force-velocity curve (:mod:`models.tabulated`,
the spring the vehicle's reference, linear) in three nested design spaces:

* ``linear``: one coefficient ``c1`` (N s/m), symmetric;
* ``asymmetric``: bump ``cb1`` and rebound ``cr1``, each linear;
* ``digressive``: two slopes per side, knee at ``--knee`` (m/s): ``cb1, cb2``
  in bump, ``cr1, cr2`` in rebound (digressive where the second is lower);

on two road sets: ``random`` (the ISO 8608 road of ``--class`` at
``--speed``, ``--road-seeds`` realisations of ``--horizon`` from the
stationary start) and ``events`` (a speed hump, a pothole, a cosine bump and
a kerb, each at its own speed, from rest; ``--event`` replaces the set; a
measured profile of ``--profile`` adds a road set ``profile``), without and
with bump and rebound stops (:data:`models.tabulated.STOP_DEFAULTS`).

Each problem minimises the paper's normalised cost J (0.5 ACC_wk + 0.45 DTL
+ 0.05 SWS over the vehicle's reference passive car on the same road). The
linear optimum is found first; the asymmetric and the digressive curves are
then optimised **at equal travel**, under ``sws_rms`` (random road) or the
mean peak ``travel_peak`` (events; RMS on a measured profile) of the linear
optimum (to 1e-9), each ES
started from the smaller space's optimum embedded in the larger one (so
``J_digressive <= J_asymmetric <= J_linear``, checked), with stops under
``--stop-force`` on the mean peak stop force if given. IPOPT cross-checks the
spaces of ``--ipopt`` on each road set without stops (the stops' 1 mm
engagement band makes the NLP stiff and slow), from the linear optimum (not
from the ES's result); the verdict of :func:`design.optimize.methods.agreement`
is recorded.

Every optimum is simulated again on its roads for the comfort measures made
for shocks (ISO 2631-1, 6.3; :func:`design.evaluate.criteria.shock_measures`):
crest factor, MTVV (1 s running RMS), VDV and eVDV, the two ratios and
whether the standard asks for the additional methods.

Outputs in ``--out``: ``real_dampers.csv`` (one row per vehicle, road set,
stops, space and method), ``real_dampers_runs.csv`` (each optimum on each
road and event: criteria and shock measures), ``real_dampers_curves`` and
``real_dampers_loops`` (PNG and CSV: the optimal force-velocity curves;
damper and stop force against travel over an event), ``real_dampers_gain`` (PNG and CSV), ``real_dampers.md``
(the findings), ``real_dampers_inputs.json``, ``real_dampers_timing.json``
and ``real_dampers.html`` (the page of :mod:`design.study.html`).

Examples, from the project root::

    python studies/real_dampers.py
    python studies/real_dampers.py --vehicles compact --event pothole:0.06:0.5:15
    python studies/real_dampers.py --profile my_road.csv --speed 15 --quick

Bad input (an event the tyre cannot follow, a profile file with gaps, NaNs,
unsorted or repeated distances or elevations that cannot be metres) is
refused before anything is written: one line on stderr, exit code 2.
"""

import argparse
import contextlib
import os
import sys
import time
from pathlib import Path
from unittest import mock

import numpy as np
import pandas as pd

from design.evaluate.criteria import shock_measures
from design.evaluate.shooting import MultipleShooting
from design.optimize.methods import agreement, minimize
from design.paper import WEIGHTS
from design.problem.problem import TimeDomainProblem
from design.problem.scenario import Scenario
from design.study import cli, figures, html, report
from models.events import EVENTS, TYRE_RADIUS, event_profile
from models.measured import MeasuredProfile
from models.road import RoadProfile
from models.tabulated import DamperCurve, SpringCurve, Stops, tabulated_car
from models.vehicles import VEHICLES, vehicle

from design import files

RESULTS = Path(__file__).resolve().parents[1] / "results"
"""The default output folder, ``results/`` of the project."""

SPACES = {"linear": ("c1",), "asymmetric": ("cb1", "cr1"),
          "digressive": ("cb1", "cb2", "cr1", "cr2")}
"""The nested design spaces and their variables (N s/m)."""

EVENT_SET = {"hump": ("hump", 0.08, 3.66, 30 / 3.6), "pothole": ("pothole", 0.04, 0.6, 40 / 3.6),
             "bump": ("cosine", 0.03, 0.5, 50 / 3.6), "kerb": ("kerb", -0.08, 0.0, 10 / 3.6)}
"""The default events: (shape, height m, length m, speed m/s): the ITE hump at 30
km/h, a 40 mm pothole 0.6 m long at 40 km/h, a 30 mm cosine bump 0.5 m long at
50 km/h, down an 80 mm kerb at 10 km/h."""

EVENT_HORIZON, EVENT_START = 3.0, 0.5
"""Simulated time of each event and the time the wheel reaches it, s."""

CRITERIA = ("acc_wk_rms", "acc_rms", "dtl_rms", "sws_rms", "travel_peak", "travel_mean",
            "dtl_peak", "acc_wk_peak", "c_force_peak", "kstop_force_peak", "lift_off_fraction")
SHOCK = ("crest_factor", "mtvv", "vdv", "evdv", "mtvv_ratio", "vdv_ratio", "additional_methods")

DEFAULTS = {"vehicles": ("compact", "suv", "light_truck"), "horizon": 10.0, "dt": 1e-3,
            "road_seeds": 2, "max_generations": 40, "mu": 4, "lam": 24, "shooting": 10,
            "max_iter": 60, "event_names": tuple(EVENT_SET),
            "ipopt_cases": (("random", False), ("events", False), ("profile", False))}
QUICK = {"vehicles": ("compact",), "horizon": 1.0, "dt": 2e-3, "road_seeds": 1,
         "max_generations": 4, "mu": 2, "lam": 6, "shooting": 2, "max_iter": 4,
         "event_names": ("pothole", "kerb"), "ipopt_cases": (("random", False),)}
"""--quick: one car, 1 s at 2 ms, two events, four generations, IPOPT on the random
road without stops only, no compilation (for the tests)."""

BOX = (0.2, 4.0)
"""Each slope's range as multiples of the vehicle's reference damping."""

TRAVEL = {"random": "sws_rms", "profile": "sws_rms", "events": "travel_peak"}
"""The travel held equal on each road set: RMS on roads, the mean peak over events."""

EQUAL_TRAVEL = 1e-9
"""Relative slack of the equal-travel limit (the kernels of the linear and the
nonlinear curve agree to 1e-12, not to the bit)."""


def _event(text):
    """``NAME:HEIGHT:LENGTH:SPEED`` (a shape of models.events.EVENTS, m, m, m/s)."""
    parts = text.split(":")
    if len(parts) != 4 or parts[0] not in EVENTS:
        raise argparse.ArgumentTypeError(
            f"expected NAME:HEIGHT:LENGTH:SPEED with NAME one of {', '.join(EVENTS)}, got "
            f"{text!r}")
    try:
        h, L, v = (float(p) if p else 0.0 for p in parts[1:])
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: height, length and speed must be "
                                             "numbers (m, m, m/s)") from None
    return parts[0], h, L, v


def build_parser():
    """The command-line parser."""
    p = cli.Parser(prog="real_dampers.py", description=__doc__.splitlines()[0])
    p.add_argument("--vehicles", nargs="+", choices=tuple(VEHICLES), default=None,
                   metavar="NAME", help="vehicles of models.vehicles (default compact suv "
                                        "light_truck; --quick compact)")
    g = p.add_argument_group("damper")
    g.add_argument("--knee", type=cli.positive_float, default=0.1,
                   help="knee velocity of the digressive curve, m/s")
    g.add_argument("--spaces", nargs="+", choices=tuple(SPACES), default=list(SPACES),
                   help="design spaces (nested; linear is always run)")
    g.add_argument("--stop-force", type=cli.positive_float, default=None, metavar="N",
                   help="limit on the mean peak stop force with stops, N (default: none)")
    g = p.add_argument_group("random road (ISO 8608)")
    cli.add_random_road(g)
    cli.flag(g, "--road-seeds", "default 2, --quick 1")
    cli.flag(g, "--horizon", "per random road; default 10, --quick 1")
    cli.flag(g, "--dt", "default 1e-3, --quick 2e-3")
    g = p.add_argument_group("events")
    g.add_argument("--event", type=_event, action="append", dest="events", default=None,
                   metavar="NAME:HEIGHT:LENGTH:SPEED",
                   help="an event (repeatable; replaces the default set): "
                        f"{', '.join(EVENTS)}, height m (kerb: negative down), length m, "
                        "speed m/s")
    g.add_argument("--tyre-radius", type=cli.positive_float, default=TYRE_RADIUS,
                   help="radius of the rigid-wheel envelope of the events, m")
    g.add_argument("--profile", default=None, metavar="CSV",
                   help="a measured profile (columns distance, elevation, m) driven at "
                        "--speed for --horizon: a third road set")
    g = p.add_argument_group("optimisers")
    cli.flag(g, "--max-generations", "default 40, --quick 4")
    cli.add_es(g, quick={"mu": 2, "lam": 6})
    cli.flag(g, "--x0", "of the linear damper c1 on every vehicle, ES and IPOPT (default the "
                        "vehicle's; the larger spaces start from the smaller optimum)")
    g.add_argument("--ipopt", nargs="*", choices=tuple(SPACES), default=["digressive"],
                   help="spaces cross-checked by IPOPT, each road set without stops (none "
                        "given: no cross-check; --quick: the random road only)")
    cli.flag(g, "--shooting", "default 10, --quick 2")
    cli.flag(g, "--max-iter", "default 60, --quick 6")
    g = p.add_argument_group("output")
    cli.add_output(g)
    cli.flag(g, "--quick", "compact car, 1 s at 2 ms, 4 generations")
    return p


# ---------------------------------------------------------------- roads and cars

def _events(args, dt, default):
    """The event road profiles ``{name: RoadProfile}`` (refused: one line, exit 2)."""
    given = args.events or [EVENT_SET[k] for k in default]
    names = list(default) if args.events is None else [f"{e[0]}_{i + 1}"
                                                       for i, e in enumerate(given)]
    out = {}
    for name, (shape, h, L, v) in zip(names, given):
        try:
            cls = EVENTS[shape]
            ev = cls(h) if shape == "kerb" else cls(h, L)
            if not v > 0:
                raise ValueError(f"speed {v:g} m/s must be > 0")
            out[name] = event_profile(ev, v, dt, EVENT_HORIZON, EVENT_START, args.tyre_radius)
        except ValueError as err:
            raise cli.UsageError(f"--event {shape}:{h:g}:{L:g}:{v:g}: {cli.one_line(err)}") \
                from None
    return out


def _profile(args, dt, horizon):
    """The measured road of ``--profile`` at ``--speed``, its class fit and IRI."""
    try:
        m = MeasuredProfile.read_csv(args.profile)
        road = m.at_speed(args.speed, dt, horizon)
    except ValueError as err:
        raise cli.UsageError(f"--profile {args.profile}: {cli.one_line(err)}") from None
    info = {"file": m.source, "length_m": m.length, "spacing_m": m.spacing}
    try:  # what the profile is; a short one is still a road
        fit = m.iso8608()
        info |= {"iso8608_class": fit.road_class, "gd0": fit.gd0, "gd0_se": fit.gd0_se,
                 "waviness": fit.waviness}
    except ValueError as err:
        info["iso8608_class"] = f"not fitted: {cli.one_line(err)}"
    try:
        info["iri_m_per_km"] = m.iri()
    except ValueError as err:
        info["iri_m_per_km"] = f"not computed: {cli.one_line(err)}"
    return road, info


def curve(space, c, knee):
    """The damper curve of ``space`` with every slope ``c`` (N s/m)."""
    if space == "linear":
        return DamperCurve.linear(c)
    if space == "asymmetric":
        return DamperCurve((), (c,), (), (c,))
    return DamperCurve((knee,), (c, c), (knee,), (c, c))


def embed(space, design):
    """The design of the next smaller space, ``design``, in ``space``."""
    if space == "asymmetric":
        return [design["c1"], design["c1"]]
    return [design["cb1"], design["cb1"], design["cr1"], design["cr1"]]


def _car(space, car, knee, stops):
    return tabulated_car(curve(space, car.c1, knee), SpringCurve.linear(car.k1),
                         Stops() if stops else None, car)


# ---------------------------------------------------------------- the study

def _settings(args):
    pick = cli.flag_or(args, DEFAULTS, QUICK)
    own = ("event_names", "ipopt_cases")  # no flags: --event, --ipopt choose
    s = {k: pick(k) for k in DEFAULTS if k not in own}
    s.update({k: (QUICK if args.quick else DEFAULTS)[k] for k in own})
    s["vehicles"] = list(dict.fromkeys(s["vehicles"]))
    cli.check_es(s["mu"], s["lam"], args.sigma0)
    n = cli.samples(s["horizon"], s["dt"])
    cli.check_shooting(n, s["shooting"], " of --horizon")
    cli.check_shooting(cli.samples(EVENT_HORIZON, s["dt"], "the events' 3 s"), s["shooting"],
                       " of the events (3 s)")
    s["spaces"] = [sp for sp in SPACES if sp == "linear" or sp in args.spaces]
    s["ipopt"] = [sp for sp in s["spaces"] if sp in (args.ipopt or [])]
    return s


def _roads(args, s):
    """``{road set: (Scenario or list of RoadProfile, names)}``."""
    roads = {"random": (Scenario("random", args.road_class, args.speed, args.f0,
                                 tuple(range(1, s["road_seeds"] + 1)), s["horizon"], s["dt"],
                                 start=args.start or "stationary"), None)}
    events = _events(args, s["dt"], s["event_names"])
    roads["events"] = (list(events.values()), list(events))
    info = None
    if args.profile is not None:
        prof, info = _profile(args, s["dt"], s["horizon"])
        roads["profile"] = ([prof], ["profile"])
    return roads, info


def _problem(model, space, road, car, s, constraints):
    kind, _ = road
    box = {v: (BOX[0] * car.c1, BOX[1] * car.c1) for v in SPACES[space]}
    kw = dict(variables=SPACES[space], bounds=box, weights=WEIGHTS, params=model.defaults,
              reference_params=car.passive(), N=s["shooting"], constraints=constraints)
    if isinstance(kind, Scenario):
        return TimeDomainProblem(model, kind, **kw)
    return TimeDomainProblem(model, kind, dt=s["dt"], **kw)


def _optimise(args, s, car, road_name, road, stops, log):
    """The rows of one vehicle, road set and stop choice, every space and method."""
    travel = TRAVEL[road_name]
    es_kw = {"max_generations": s["max_generations"], "mu": s["mu"], "lam": s["lam"],
             "seed": args.seed, **({"sigma0": args.sigma0} if args.sigma0 else {})}
    rows, designs, results = [], {}, {}
    limit = None
    stop_limit = ([("kstop_force_peak", "<=", args.stop_force)]
                  if stops and args.stop_force else [])
    for space in s["spaces"]:
        model = _car(space, car, args.knee, stops)
        cons = stop_limit + ([(travel, "<=", limit)] if limit is not None else [])
        prob = _problem(model, space, road, car, s, cons)
        x0 = (s.get("x0") and [s["x0"]["c1"]]) if space == "linear" else embed(
            space, designs[prev])
        what = f"{car.name}, {road_name}, {'stops' if stops else 'no stops'}, {space}"
        es = cli.check_optimum(minimize(prob, "es", x0=x0, **es_kw), f"the ES ({what})")
        row = _result_row(prob, es)
        if space == "linear":
            limit = row[travel] * (1 + EQUAL_TRAVEL)
        else:  # the larger space is at least as good as the smaller one, checked
            smaller = results[prev][1]
            if not es.fun <= smaller["cost"] * (1 + 1e-12):
                raise cli.StudyError(f"{what}: the ES optimum J = {es.fun:.8g} is above the "
                                     f"{prev} optimum {smaller['cost']:.8g} that it contains")
        designs[space], results[space], prev = es.design, (prob, row, model), space
        mirror = {}
        if space != "linear":  # bump and rebound swapped: the road's asymmetry, if any
            m = dict(zip(SPACES[space], es.x))
            swapped = [m["c" + {"b": "r", "r": "b"}[v[1]] + v[2:]] for v in SPACES[space]]
            mirror = {"cost_mirrored": float(prob(np.array(swapped)[None, :])[0])}
        rows.append(_row(row, car, road_name, stops, space, limit, travel, **mirror))
        log(f"{what}: ES J {es.fun:.5f}")
        if space in s["ipopt"] and (s["ipopt_cases"] is None
                                    or (road_name, bool(stops)) in s["ipopt_cases"]):
            start = (s.get("x0") and [s["x0"]["c1"]]) if space == "linear" else embed(
                space, designs["linear"]) \
                if space == "asymmetric" else embed(space, dict(zip(
                    SPACES["asymmetric"], embed("asymmetric", designs["linear"]))))
            ip = minimize(prob, "ipopt", x0=start, max_iter=s["max_iter"])
            verdict = agreement(prob, es, ip)
            iprow = _result_row(prob, ip)
            rows.append(_row(iprow, car, road_name, stops, space, limit, travel,
                             verdict=verdict["verdict"], agree=verdict["agree"]))
            log(f"{what}: IPOPT J {ip.fun:.5f}: {verdict['verdict']}")
    return rows, results


def _result_row(prob, result):
    return report.design_row(prob, result.x, result.method, criteria=CRITERIA,
                             **report.result_stats(result))


def _row(row, car, road_name, stops, space, limit, travel, **extra):
    out = {"vehicle": car.name, "road": road_name, "stops": bool(stops), "space": space,
           "method": row["method"], "cost": row["cost"]}
    for v in ("c1", "cb1", "cb2", "cr1", "cr2"):
        out[v] = row.get(v, np.nan)
    if space == "linear":
        for v in ("cb1", "cb2", "cr1", "cr2"):
            out[v] = row["c1"]
    elif space == "asymmetric":
        out["cb2"], out["cr2"] = row["cb1"], row["cr1"]
    out["rebound_to_bump"] = out["cr1"] / out["cb1"]
    out["digressive_bump"] = out["cb2"] / out["cb1"]
    out["digressive_rebound"] = out["cr2"] / out["cr1"]
    out.update({k: row.get(k, np.nan) for k in CRITERIA})
    out["travel_limit"] = f"{travel} <= {limit:.6g}" if space != "linear" else ""
    out.update({k: row[k] for k in ("nfev", "nit", "success") if k in row})
    return out | extra


def _shocks(results, car, road_name, road, stops, s):
    """Each optimum simulated again on each road: the criteria and shock measures."""
    kind, names = road
    profiles = kind.profiles() if isinstance(kind, Scenario) else kind
    names = names or [f"seed {k}" for k in kind.seeds]
    rows, histories = [], {}
    for space, (prob, row, model) in results.items():
        p = prob.full(np.array([row[v] for v in SPACES[space]])[None, :])[0]
        ev = prob.evaluator
        starts = prob.initial_states(p[None, :])
        for name, r, x0 in zip(names, prob.profiles, starts):
            res = ev.run(r, p, x0=None if x0 is None else x0[0])
            h = res.history
            shock = shock_measures(h["acc_wk"].to_numpy(), s["dt"])
            rows.append({"vehicle": car.name, "road": road_name, "stops": bool(stops),
                         "space": space, "profile": name,
                         **{k: res.criteria[k] for k in CRITERIA if k in res.criteria},
                         **shock})
            histories[space, name] = h
    return rows, histories


def _run(args, argv):
    # short runs compile slower than they evaluate: CasADi's virtual machine, no C
    no_jit = mock.patch.dict(os.environ, {"SUSPENSION_JIT": "0"})
    with no_jit if args.quick else contextlib.nullcontext():
        return _study(args, argv)


def _study(args, argv):
    t_all = time.perf_counter()
    # ---- setup: every input checked before anything is written ----
    s = _settings(args)
    roads, profile_info = _roads(args, s)
    cars = [vehicle(v) for v in s["vehicles"]]
    for car in cars:  # --x0: within the linear space's box of every vehicle
        x0 = cli.check_x0(getattr(args, "x0", []), {"c1": (BOX[0] * car.c1, BOX[1] * car.c1)},
                          widen=False)
    if hasattr(args, "x0"):  # recorded with the settings; without it they are as before
        s["x0"] = x0
    out = cli.output_dir(args.out, RESULTS)
    log = cli.progress(args.quiet)
    inputs = {"study": "real_dampers.py", "argv": list(argv), **s, "knee": args.knee,
              "stop_force": args.stop_force, "stops": Stops().defaults(),
              "road": {"class": args.road_class, "speed": args.speed, "f0": args.f0,
                       "start": args.start or "stationary"},
              "events": {k: list(v) for k, v in (
                  {f"{e[0]}_{i + 1}": e for i, e in enumerate(args.events)} if args.events
                  else {k: EVENT_SET[k] for k in s["event_names"]}).items()},
              "tyre_radius": args.tyre_radius, "profile": profile_info,
              "bounds_times_reference_c": list(BOX), "equal_travel_slack": EQUAL_TRAVEL,
              "es": {"seed": args.seed, "sigma0": args.sigma0},
              "vehicles_data": {c.name: c.as_dict() for c in cars}, "versions": report.versions()}
    report.write_json(out / "real_dampers_inputs.json", inputs)

    # ---- optimise ----
    rows, shock_rows, loops, timing = [], [], {}, {}
    for car in cars:
        for road_name, road in roads.items():
            for stops in (False, True):
                t0 = time.perf_counter()
                r, results = _optimise(args, s, car, road_name, road, stops, log)
                rows += r
                sh, hist = _shocks(results, car, road_name, road, stops, s)
                shock_rows += sh
                if road_name == "events" and stops:
                    loops[car.name] = hist
                timing[f"{car.name}/{road_name}/{'stops' if stops else 'free'}"] = \
                    time.perf_counter() - t0
    frame, events = pd.DataFrame(rows), pd.DataFrame(shock_rows)
    lin = frame[(frame.space == "linear") & (frame.method == "es")].set_index(
        ["vehicle", "road", "stops"]).cost
    frame["gain_over_linear"] = [1 - c / lin[(v, r, st)] for v, r, st, c in
                                 zip(frame.vehicle, frame.road, frame.stops, frame.cost)]
    files.write_csv(frame, out / "real_dampers.csv", index=False,
                    float_format=figures.CSV_FLOAT_FORMAT)
    files.write_csv(events, out / "real_dampers_runs.csv", index=False,
                    float_format=figures.CSV_FLOAT_FORMAT)

    # ---- figures and report ----
    written = _plot_curves(frame, args.knee, out / "real_dampers_curves.png")
    written += _plot_loops(loops, roads["events"][1], out / "real_dampers_loops.png")
    written += _plot_gain(frame, out / "real_dampers_gain.png")
    lines = _findings(frame, events)
    with files.atomic(out / "real_dampers.md", "w") as fh:
        fh.write("# Real dampers on real roads\n\n" + "\n".join(f"* {x}" for x in lines) + "\n")
    timing["total"] = time.perf_counter() - t_all
    report.write_json(out / "real_dampers_timing.json", timing)
    html.write(out, "real_dampers")
    print(f"real dampers: {len(cars)} vehicle(s), road sets {', '.join(roads)}; "
          f"{timing['total']:.0f} s")
    for x in lines:
        print(x)
    print(f"\nwrote {len(written) + 7} files to {out}")
    return 0


def _findings(frame, events):
    """One line per vehicle, road set and stops: the gains at equal travel, the curves."""
    out = []
    es = frame[frame.method == "es"]
    for (v, r, st), f in es.groupby(["vehicle", "road", "stops"], sort=False):
        f = f.set_index("space")
        lin = f.loc["linear"]
        parts = [f"{v}, {r}, {'with' if st else 'without'} stops: linear c = {lin.c1:.0f} "
                 f"N s/m, J {lin.cost:.4f} ({TRAVEL[r]} {lin[TRAVEL[r]]:.4g} m)"]
        for sp in ("asymmetric", "digressive"):
            if sp in f.index:
                x = f.loc[sp]
                parts.append(f"{sp} J {x.cost:.4f} ({100 * x.gain_over_linear:.2f} % better "
                             f"at equal travel; bump and rebound swapped "
                             f"{100 * (x.cost_mirrored / x.cost - 1):+.2f} %; rebound/bump "
                             f"{x.rebound_to_bump:.2f}"
                             + (f", high/low speed bump {x.digressive_bump:.2f} rebound "
                                f"{x.digressive_rebound:.2f}" if sp == "digressive" else "")
                             + ")")
        out.append("; ".join(parts))
    for r in frame[frame.method == "ipopt"].itertuples():
        out.append(f"{r.vehicle}, {r.road}, {'stops' if r.stops else 'no stops'}, {r.space}: "
                   f"IPOPT cross-check: {r.verdict}")
    need = events[events.additional_methods > 0]
    out.append(f"ISO 2631-1 asks for the additional methods (crest factor > 9, MTVV/a_w > 1.5 "
               f"or VDV/(a_w T^1/4) > 1.75) on {len(need)} of {len(events)} simulated roads "
               f"(all {len(events[events.road == 'events'])} event runs: "
               f"{int((events[events.road == 'events'].additional_methods > 0).sum())})")
    return out


# ---------------------------------------------------------------- figures

COLOURS = {"linear": "#404040", "asymmetric": "#1f5fbf", "digressive": "#c0392b"}


def _curve_of(r, knee):
    if r.space == "linear":
        return DamperCurve.linear(r.c1)
    if r.space == "asymmetric":
        return DamperCurve((), (r.cb1,), (), (r.cr1,))
    return DamperCurve((knee,), (r.cb1, r.cb2), (knee,), (r.cr1, r.cr2))


def _plot_curves(frame, knee, png):
    es = frame[frame.method == "es"]
    cars, roads = list(dict.fromkeys(es.vehicle)), list(dict.fromkeys(es.road))
    fig, axes = figures.new_figure(len(cars), len(roads), width=4.2 * len(roads),
                                   row_height=3.0, title="optimal damper curves (solid: "
                                                         "no stops, dashed: with stops)")
    v = np.linspace(-1.0, 1.0, 401)
    data = []
    for i, car in enumerate(cars):
        for j, road in enumerate(roads):
            ax = axes[i, j]
            for r in es[(es.vehicle == car) & (es.road == road)].itertuples():
                F = _curve_of(r, knee)(v)
                ax.plot(v, F / 1e3, ls="--" if r.stops else "-", color=COLOURS[r.space],
                        label=None if r.stops else r.space)
                data.append(pd.DataFrame({"vehicle": car, "road": road, "stops": r.stops,
                                          "space": r.space, "velocity": v, "force": F}))
            figures.finish(ax, "damper velocity vu - vs (m/s; bump > 0)", "force (kN)",
                           f"{car}, {road}", loc="upper left")
    return figures.save(fig, png, pd.concat(data))


def _plot_loops(loops, names, png):
    cars = list(loops)
    first = loops[cars[0]]  # the event that travels furthest (the likeliest on a stop)
    name = max(names, key=lambda n: np.abs(first["linear", n]["travel"]).max())
    fig, axes = figures.new_figure(len(cars), 2, width=10, row_height=3.0,
                                   title=f"force against travel over the {name} (with stops)")
    data = []
    for i, car in enumerate(cars):
        for (space, prof), h in loops[car].items():
            if prof != name:
                continue
            z = h["travel"].to_numpy()
            axes[i, 0].plot(z * 1e3, h["c_force"] / 1e3, color=COLOURS[space], lw=0.9,
                            label=space)
            axes[i, 1].plot(z * 1e3, h["kstop_force"] / 1e3, color=COLOURS[space], lw=0.9,
                            label=space)
            data.append(pd.DataFrame({"vehicle": car, "space": space, "t": h["t"],
                                      "travel": z, "damper_force": h["c_force"],
                                      "stop_force": h["kstop_force"]}))
        figures.finish(axes[i, 0], "travel xu - xs (mm; bump > 0)", "damper force (kN)", car)
        figures.finish(axes[i, 1], "travel xu - xs (mm; bump > 0)", "stop force (kN)", car)
    return figures.save(fig, png, pd.concat(data), float_format=figures.HISTORY_FLOAT_FORMAT)


def _plot_gain(frame, png):
    es = frame[(frame.method == "es") & (frame.space != "linear")]
    fig, axes = figures.new_figure(1, 1, width=9, row_height=3.2,
                                   title="J gain over the best linear damper at equal travel")
    ax = axes[0, 0]
    labels = [f"{v}\n{r}{' +stops' if st else ''}" for v, r, st in
              dict.fromkeys(zip(es.vehicle, es.road, es.stops))]
    x = np.arange(len(labels))
    for k, space in enumerate(("asymmetric", "digressive")):
        f = es[es.space == space]
        if len(f):
            ax.bar(x + (k - 0.5) * 0.38, 100 * f.gain_over_linear.to_numpy(), 0.38,
                   color=COLOURS[space], label=space)
    ax.set_xticks(x, labels, fontsize="small")
    figures.finish(ax, None, "gain in J (%)")
    return figures.save(fig, png, es[["vehicle", "road", "stops", "space",
                                      "gain_over_linear"]])


main = cli.entry(build_parser, _run)

if __name__ == "__main__":
    sys.exit(main())
