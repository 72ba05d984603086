"""Simulate one quarter-car design on a road and report its criteria.

One design (``--model`` with its Table 3 parameters, or those of the vehicle
``--vehicle`` of :mod:`models.vehicles` with its reference strut, changed by ``--param``)
runs over an ISO 8608 random road (from a stationary sample) or a step (from rest),
and the script prints the paper's criteria: body acceleration RMS, unweighted
(``acc_rms``) and ISO 2631-1 Wk weighted (``acc_wk_rms``), suspension working
space (``sws_rms``) and dynamic tire load (``dtl_rms``), all in SI units, with
the peaks and the wheel lift-off fraction (and the actuator force and mean
power for the active suspension).

``--stationary`` gives the exact stationary values on the random road
(a Lyapunov equation, :mod:`design.evaluate.stationary`) instead of a finite sample
of them; for the active PI loop it uses the equivalent skyhook realisation
``models.active_pi("skyhook")`` (same response from rest, no integrator
state). ``--plot FILE.png`` saves the time histories, and their data as
``FILE.csv`` beside it (one row per sample ``t_k = k dt``, SI units, columns
as the model outputs: ``xo`` road, ``xs`` body displacement, ``acc`` body
acceleration, ``acc_wk`` its Wk-weighted value, ``travel`` suspension travel,
``dtl`` dynamic tire load, ...). The criteria are computed on exactly these
samples (:mod:`design.evaluate.criteria`).

On the random road the simulation starts from a sample of the stationary
distribution of the car-plus-road-filter state (:mod:`design.evaluate.start`;
drawn from the road's seed: same seed, same sample), so the expected mean
square is the stationary value at any horizon; for the nonlinear
hydro-pneumatic model (and a saturated loop) the sample is of its
linearisation at equilibrium (a linearised start). ``--start rest`` starts at
rest at static equilibrium, as the paper does.

Examples, from the project root::

    python studies/simulate.py
    python studies/simulate.py --model passive --stationary --json
    python studies/simulate.py --model active --road step --plot results/step.png
    python studies/simulate.py --model twin --param c1=2000 --param k2=30000
    python studies/simulate.py --model twin --start rest --horizon 5
    python studies/simulate.py --model passive --vehicle compact --stationary
    python studies/simulate.py --model semi_active --law sh_add --param alpha=20 --horizon 5

``--model semi_active`` is the continuously variable damper
(:mod:`models.semi_active`) with the law ``--law`` (:mod:`models.laws`; its
gains scaled to the vehicle, :func:`design.optimize.semi_active.gain_bounds`,
changed by ``--param``); the stationary evaluator refuses it (its damper clips
and switches: simulate it).

Bad arguments give a one-line error on stderr and exit code 2.
"""

import sys

from design.study import cli
from design import files
from design.study import report

import numpy as np

import models
from design.evaluate.criteria import PAPER_CRITERIA
from design.paper import PI_GAINS, RANDOM
from design.problem.scenario import DEFAULT_HORIZON
from design.evaluate.integrators import ADAPTIVE, INTEGRATORS
from design.evaluate.shooting import MultipleShooting
from design.evaluate.start import StationaryStart, road_offset, start_normals
from design.evaluate.stationary import Stationary
from models.laws import LAWS
from models.road import RandomRoad, StepRoad

LAW_NAMES = tuple(LAWS) + ("clipped_optimal",)
"""The laws of ``--law``."""

TITLES = {
    "passive": "passive quarter car",
    "twin": "twin-accumulator quarter car",
    "active": "active twin-accumulator quarter car, PI loop on body acceleration",
    "hydropneumatic": "nonlinear hydro-pneumatic twin-accumulator quarter car",
    "semi_active": "semi-active quarter car, continuously variable damper",
}

REPORTED = report.MEANING
"""The reported criteria: (unit, meaning), in report order."""
assert set(PAPER_CRITERIA) <= set(REPORTED)

SKYHOOK_NOTE = ("active PI loop evaluated as its equivalent skyhook realisation "
                "models.active_pi('skyhook'): c_sky = ki, added body mass kp")


def build_parser():
    """The command-line parser."""
    p = cli.Parser(
        prog="simulate.py",
        description="Simulate one quarter-car design on a random or step road and "
                    "print its criteria (SI units).")
    p.add_argument("--model", choices=tuple(models.MODELS), default="twin",
                   help="suspension concept (active = PI closed loop, paper Table 8 "
                        f"gains kp = {PI_GAINS['random']['kp']:g}, ki = "
                        f"{PI_GAINS['random']['ki']:g} N s/m random / "
                        f"{PI_GAINS['step']['ki']:g} N s/m step)")
    p.add_argument("--law", choices=LAW_NAMES, default=None, metavar="NAME",
                   help=f"--model semi_active: its law, one of {', '.join(LAW_NAMES)} "
                        "(default skyhook)")
    cli.add_vehicle(p)
    cli.flag(p, "--road")
    g = p.add_argument_group("random road (ISO 8608, paper eq. 10)")
    cli.add_random_road(g)
    cli.flag(g, "--road-seed")
    g = p.add_argument_group("step road")
    cli.add_step_road(g)
    g = p.add_argument_group("time-domain simulation")
    cli.flag(g, "--horizon", f"default {DEFAULT_HORIZON['random']:g} random, "
                             f"{DEFAULT_HORIZON['step']:g} step")
    cli.flag(g, "--dt", default=RANDOM.dt)
    g.add_argument("--window", type=cli.finite_float, nargs=2, metavar=("T0", "T1"),
                   default=None, help="criteria over samples T0 <= t < T1 only, s "
                                      "(default: the whole horizon)")
    g.add_argument("--integrator", choices=INTEGRATORS, default="rk4",
                   help="integration scheme")
    cli.flag(g, "--substeps", "renamed from --M")
    p.add_argument("--param", type=cli.param_assignment, action="append", default=[],
                   metavar="NAME=VALUE",
                   help="set a model parameter (repeatable): ms, mu, kt, c1, k1, "
                        "and c2, k2 (twin, active), kp, ki (active); semi_active: k1, c_min, "
                        "c_max, bandwidth, f_est and the law's gains; SI units")
    cli.flag(p, "--stationary", "random road only")
    p.add_argument("--no-weighting", action="store_true",
                   help="skip the ISO 2631-1 Wk filter (no acc_wk criteria)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", metavar="FILE.png", default=None,
                   help="save the time histories as a PNG, and their data as CSV "
                        "beside it (same stem, .csv)")
    cli.flag(p, "--quiet", "no progress lines on stderr (only a compilation longer than 2 s has one)")
    return p


def _run(args, argv):
    plot = _plot_files(args)
    model, p, parameters, notes = _model(args)
    road, settings = _road(args)
    weighting = not args.no_weighting
    if args.stationary:  # the exact stationary RMS values
        criteria, history = Stationary(model, road, weighting=weighting).criteria(p), None
    else:  # one run from rest, the criteria sums over the samples of the RMS window
        result = _simulate(args, model, p, road, settings)
        criteria, history = result.criteria, result.history
    settings["weighting"] = weighting
    # The reported criteria that this evaluation provides (the stationary one
    # gives RMS values only; its power would be linearised away, so it is left out).
    reported = {k: float(criteria[k]) for k in REPORTED if k in criteria}
    written = {}
    if plot is not None:
        files.write_csv(history, plot[1], index=False)
        _plot(history, plot[0], args)
        written = {"png": str(plot[0]), "csv": str(plot[1])}
    _print(args, model, road, settings, parameters, reported, notes, written)
    diverged = [k for k, v in reported.items() if not np.isfinite(v)]
    if diverged:
        print("simulate.py: warning: the simulation "
              f"is not finite ({', '.join(diverged)}): reduce --dt or increase --substeps",
              file=sys.stderr)
        return 1
    return 0


def _print(args, model, road, settings, parameters, reported, notes, files):
    """The report on stdout: one JSON object (``--json``) or a header and a table."""
    if args.json:
        out = {"model": args.model, "road": args.road,
               "evaluation": "stationary" if args.stationary else "simulation",
               "realisation": model.name, **settings, "parameters": parameters,
               "criteria": reported}
        out.update({k: v for k, v in (("notes", notes), ("files", files)) if v})
        print(report.dumps(out))
    else:
        print(_describe(args, road, settings, parameters, notes))
        print()
        rows = [(k, report.fmt(v), *REPORTED[k]) for k, v in reported.items()]
        print(report.format_table(rows, ("criterion", "value", "unit", "meaning"), "lrll"))
        if files:
            print(f"\nwrote {files['png']} and {files['csv']}")


def _plot_files(args):
    """``(png, csv)`` of ``--plot``, checked writable now (not after the run), or
    None; with the combinations argparse cannot see."""
    cli.check_stationary(args)
    if args.stationary and args.window is not None:
        raise cli.UsageError("--window applies to time-domain runs, not --stationary")
    if args.stationary and args.plot is not None:
        raise cli.UsageError("--plot needs time histories: drop --stationary")
    if args.plot is None:
        return None
    png = cli.output_file(args.plot, "--plot", ".png", " (the data go beside it as .csv)")
    return png, cli.check_writable(png.with_suffix(".csv"), "--plot")


def _model(args):
    """The model, its parameter vector ``p`` and values, and the notes.

    The active PI loop takes the paper's integral gain for the road unless
    ``--param ki=...`` says otherwise. The stationary evaluator needs a loop
    without the integrator's zero eigenvalue: the skyhook form.
    """
    if args.law is not None and args.model != "semi_active":
        raise cli.UsageError(f"--law applies to --model semi_active, not {args.model}")
    if args.model == "semi_active":
        return _semi_active(args)
    skyhook = args.model == "active" and args.stationary
    model = models.active_pi("skyhook") if skyhook else models.MODELS[args.model]()
    params = model.defaults
    if hasattr(args, "vehicle"):  # the vehicle's own parameters of this model
        params = getattr(cli.vehicle_of(args), args.model)()
    if args.model == "active":
        params = params.replace(**PI_GAINS[args.road])
    p = model.p(cli.apply_params(params, args.param, model.parameters))
    return (model, p, {name: float(v) for name, v in zip(model.parameters, p)},
            [SKYHOOK_NOTE] if skyhook else [])


def _semi_active(args):
    """The semi-active car of ``--law`` on the vehicle, its gains scaled to it."""
    from design.optimize.semi_active import gain_bounds, law_for
    from models.semi_active import semi_active, semi_active_parameters
    car = cli.vehicle_of(args)
    road = RandomRoad(args.road_class, args.speed, f0=args.f0)
    law = law_for(args.law or "skyhook", car, road if road.f0 == 0 else None)
    params = semi_active_parameters(law, car)
    params = params.replace(**gain_bounds(law, params)[0])
    model = semi_active(law, car, defaults=params)
    p = model.p(cli.apply_params(params, args.param, model.parameters))
    return model, p, {name: float(v) for name, v in zip(model.parameters, p)}, \
        [f"law {law.name}: {law.description}"]


def _road(args):
    """The road and its settings as reported."""
    if args.road == "random":
        road = RandomRoad(road_class=args.road_class, speed=args.speed, f0=args.f0)
        return road, {"road_class": road.road_class, "speed": road.speed, "f0": road.f0}
    road = StepRoad(height=args.height, time=args.step_time)
    return road, {"height": road.height, "step_time": road.time}


def _simulate(args, model, p, road, settings):
    """The run on the road's sample grid (its settings added to
    ``settings``); StudyError (a one-line error, exit 1) if the integration failed."""
    horizon = args.horizon if args.horizon is not None else DEFAULT_HORIZON[args.road]
    cli.samples(horizon, args.dt)
    start = cli.start_of(args)
    if args.road == "random":  # linear between its samples; the step held (models.road)
        profile = road.sample(args.dt, horizon, args.road_seed)
        settings["seed"] = args.road_seed
    else:
        profile = road.sample(args.dt, horizon)
    # (an adaptive integrator cannot be code generated: no JIT for it)
    evaluator = MultipleShooting(model, len(profile) - 1, args.dt, M=args.substeps,
                                 integrator=args.integrator, weighting=not args.no_weighting,
                                 jit=False if args.integrator in ADAPTIVE else None)
    cli.check_stable_step(evaluator, p, "this design")
    if not evaluator.window(args.window).any():
        raise cli.UsageError(f"--window {args.window[0]:g} {args.window[1]:g} holds "
                              f"no sample of the dt = {args.dt:g} s grid")
    settings.update(horizon=horizon, dt=args.dt, integrator=args.integrator, M=args.substeps,
                    window=args.window)
    x0 = None
    settings["start"] = start
    if start == "stationary":
        xi = start_normals(args.road_seed, 1 + evaluator.model.nx)
        profile = profile.replace(profile.values + road_offset(road, xi[0], profile.time))
        try:
            x0 = StationaryStart(evaluator.model, road).sample(p, xi)
        except ValueError as exc:
            raise cli.StudyError(f"--start stationary: {exc}") from None
    try:
        return evaluator.run(profile, p, window=args.window, x0=x0)
    except RuntimeError as exc:  # a solver failure inside CasADi, not a bad argument
        reason = str(exc).strip().splitlines()[-1]
        raise cli.StudyError(f"the {args.integrator} integration failed: {reason}") from None


def _describe(args, road, settings, parameters, notes):
    """The header of the text report: model, road, evaluation, parameters."""
    lines = [f"model: {TITLES[args.model]}", f"road: {road.description}"]
    wk = "on" if settings["weighting"] else "off"
    if args.stationary:
        lines.append(f"evaluation: exact stationary values (Lyapunov equation), Wk weighting {wk}")
    else:
        window = ("whole horizon" if settings["window"] is None
                  else "{:g} s <= t < {:g} s".format(*settings["window"]))
        seed = f", seed {settings['seed']}" if "seed" in settings else ""
        origin = ("a stationary sample" if settings.get("start") == "stationary" else "rest")
        lines.append(f"evaluation: simulation from {origin}, horizon {settings['horizon']:g} s, "
                     f"dt {settings['dt']:g} s, {settings['integrator']} with M = "
                     f"{settings['M']}{seed}, criteria over {window}, Wk weighting {wk}")
    lines.append("parameters: " + ", ".join(
        f"{k} = {v:g} {report.UNITS.get(k, '')}".rstrip() for k, v in parameters.items()))
    lines += [f"note: {n}" for n in notes]
    return "\n".join(lines)


def _plot(history, path, args):
    """Save the time histories as a PNG in the system's colour (the shared palette)."""
    from design.study import figures

    t = history["t"].to_numpy()
    panels = [(["xo"], "road\nxo (m)"),
              (["xs"], "body displacement\nxs (m)"),
              (["acc", "acc_wk"], "body acceleration\n(m/s$^2$)"),
              (["travel"], "suspension travel\nxu - xs (m)"),
              (["dtl"], "dynamic tire load\nkt (xo - xu) (N)"),
              (["fa"], "actuator force\nFa (N)"),
              (["c", "c_cmd"], "damper coefficient\n(N s/m)")]
    panels = [(c, y) for c, y in panels if any(k in history for k in c)]
    colour = figures.COLOURS.get(args.model, figures.COLOURS["twin"])  # a new model: blue
    styles = {"xo": figures.EXTRA["road"] | {"ls": "-"},
              "acc_wk": {"color": figures.EXTRA["reference"]["color"], "ls": "-",
                         "label": "acc_wk (Wk weighted)"},
              "c_cmd": {"color": figures.EXTRA["reference"]["color"], "ls": "-",
                        "label": "c_cmd (commanded)"}}
    fig, axes = figures.new_figure(len(panels), 1, width=8, row_height=1.6, sharex=True)
    for ax, (columns, ylabel) in zip(axes[:, 0], panels):
        shown = [c for c in columns if c in history]
        for c in shown:
            st = styles.get(c, {"color": colour, "ls": "-", "label": c})
            ax.plot(t, history[c].to_numpy(), lw=0.8, color=st["color"], ls=st["ls"],
                    label=st["label"])
        if args.window is not None:
            ax.axvspan(*args.window, color="0.9", zorder=0)
        figures.finish(ax, None, ylabel, legend=len(shown) > 1, loc="upper right")
    axes[-1, 0].set_xlabel("time t (s)")
    road = (f"ISO 8608 class {args.road_class}, {args.speed:g} m/s, seed {args.road_seed}"
            if args.road == "random" else f"step {args.height:g} m at {args.step_time:g} s")
    fig.suptitle(f"{TITLES[args.model]}\n{road}"
                 + ("  (shaded: criteria window)" if args.window is not None else ""),
                 fontsize="medium")
    fig.align_ylabels(axes[:, 0])
    figures.save(fig, path)


main = cli.entry(build_parser, _run)
"""``main(argv=None)``: run the command line ``argv``; return the exit code."""

if __name__ == "__main__":
    sys.exit(main())
