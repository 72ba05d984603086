"""Command-line helpers shared by the study scripts.

A study script imports it as ``from design.study import cli``.

What it provides:

* :class:`Parser`, an ``argparse.ArgumentParser`` whose errors are one line
  (``prog: error: message``) with exit code 2, no usage block;
* argument types that name the rule they check (:func:`positive_float`,
  :func:`nonnegative_float`, :func:`finite_float`, :func:`positive_int`,
  :func:`nonnegative_int`, :func:`param_assignment`; the goal flags
  :func:`bound`, :func:`constraint` and :func:`criterion`);
* :func:`apply_params` for repeated ``--param NAME=VALUE`` options, validated
  by the parameter dataclass;
* the shared flags, declared once in :data:`FLAGS` (:class:`Flag`: name,
  meaning, unit, default and how argparse parses it), added by :func:`flag`
  and tabulated for the README by :func:`flag_table`;
* their groups and checks: :func:`add_vehicle` (with
  :func:`vehicle_of`, :func:`on_vehicle`), :func:`add_random_road`,
  :func:`add_step_road`, :func:`add_es`, :func:`add_output` (``--out DIR``,
  ``--quiet``), :func:`check_es`, :func:`samples` (the road grid and the
  memory limit), :func:`check_step`, :func:`check_stationary`,
  :func:`check_shooting`, :func:`output_dir` (a writable folder, checked
  before any work; by default :func:`results_folder`), :func:`output_file`
  and :func:`check_writable` (a file to write, checked likewise),
  :func:`check_installed` (an optional dependency, naming its extra),
  :func:`check_count` (the limits of :mod:`design.evaluate.sizes`),
  :func:`check_optimum` (finite, feasible, converged: else exit 1),
  :func:`check_stable_step` (an unstable ``--dt`` names the ``--substeps``
  that fix it);
* :func:`progress`, progress lines on stderr (silenced by ``--quiet``), and
  :func:`library_progress`, the library's progress records (a slow
  compilation, IPOPT's iterations every few seconds: module loggers under
  ``design``) on stderr while a study runs, unless ``--quiet``;
* :func:`run_main`, the top level: library ``ValueError``/``TypeError`` and
  an ``OSError`` of the file system become a one-line error with exit code 2,
  a :class:`StudyError` (no finite or no feasible result), an infeasible
  problem or a failed solver (``RuntimeError``) a one-line error with exit
  code 1, SIGINT / SIGTERM / SIGHUP one line and 130 / 143 / 129; never a
  traceback.

The report (tables, numbers, JSON, timings) is :mod:`report`.
"""

import argparse
import contextlib
import difflib
import functools
import logging
import math
import sys
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

from design.evaluate import sizes


__all__ = ["Flag", "FLAGS", "PER_STUDY", "flag", "flag_table", "Parser", "HelpFormatter",
           "UsageError", "StudyError", "Terminated", "one_line", "positive_float",
           "nonnegative_float", "finite_float", "positive_int", "nonnegative_int",
           "int_at_least", "param_assignment", "bound", "constraint", "criterion",
           "criterion_names", "add_vehicle", "vehicle_of", "on_vehicle", "add_random_road",
           "add_step_road", "add_es", "add_output", "flag_or", "check_es", "samples",
           "check_step", "check_stationary", "check_shooting", "check_installed", "check_count",
           "check_optimum", "check_stable_step", "results_folder", "output_dir", "output_file",
           "check_writable", "progress", "library_progress",
           "apply_params", "entry", "run_main", "MAX_SAMPLES", "MAX_POINTS"]

USAGE_ERROR = 2
"""Exit code of a bad command line (as argparse uses)."""


STUDY_FAILED = 1
"""Exit code of a study that ran but produced no finite result."""
MAX_SAMPLES, MAX_POINTS = sizes.MAX_SAMPLES, sizes.MAX_DESIGNS
"""The library's limits (:mod:`design.evaluate.sizes`): road samples per simulation,
designs per sweep."""


class UsageError(ValueError):
    """A bad combination of arguments, found after parsing."""


class StudyError(RuntimeError):
    """The study ran, but its results are meaningless (no finite cost): exit 1."""


def one_line(text):
    """``text`` with every run of whitespace (newlines too) made one space."""
    return " ".join(str(text).split())


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Shows ``(default: ...)`` only for defaults worth showing (not None,
    False or empty) and when the help text does not state it already; a list
    default as a user types it (``a b``, not ``['a', 'b']``)."""

    def _get_help_string(self, action):
        default = action.default
        if (default is None or default is False or default == [] or "default" in
                (action.help or "") or default is argparse.SUPPRESS):
            return action.help
        if isinstance(default, (list, tuple)):
            typed = " ".join(map(str, default)).replace("%", "%%")
            return f"{action.help or ''} (default: {typed})"
        return super()._get_help_string(action)


class Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are a single line on stderr, exit code 2.

    ``allow_abbrev`` is off by default, so adding an option later never
    breaks a command line that used an abbreviation.
    """

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("epilog", "Bad arguments give a one-line error and exit code 2.")
        kwargs.setdefault("allow_abbrev", False)
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message):
        """Print ``prog: error: message`` (one line) and exit with code 2."""
        self.exit(USAGE_ERROR, f"{self.prog}: error: {one_line(message)}\n")


# ---------------------------------------------------------------- argument types

def _number(text, kind=float):
    try:
        value = kind(text)
    except (TypeError, ValueError):
        name = "an integer" if kind is int else "a number"
        raise argparse.ArgumentTypeError(f"{text!r} is not {name}") from None
    if kind is float and not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not finite")
    return value


def _checked(kind, low, strict, doc):
    """An argument type: a number of ``kind`` that is > ``low`` (``strict``) or >= ``low``."""
    rule = f"{'>' if strict else '>='} {low}" if low is not None else None

    def check(text):
        value = _number(text, kind)
        if low is not None and not (value > low if strict else value >= low):
            what = "an integer " if kind is int else ""
            raise argparse.ArgumentTypeError(f"must be {what}{rule}, got {text!r}")
        return value
    check.__doc__ = doc
    return check


finite_float = _checked(float, None, False, "A finite real number.")
positive_float = _checked(float, 0, True, "A finite real number > 0.")
nonnegative_float = _checked(float, 0, False, "A finite real number >= 0.")
positive_int = _checked(int, 1, False, "An integer >= 1.")
nonnegative_int = _checked(int, 0, False, "An integer >= 0.")


def int_at_least(low):
    """An argument type: an integer >= ``low`` (e.g. the points of a front, >= 2)."""
    return _checked(int, low, False, f"An integer >= {low}.")


def param_assignment(text):
    """``NAME=VALUE`` as ``(name, value)``; the value a number.

    Whether the name exists, and whether the value is allowed (``nan`` never,
    ``inf`` only where the parameter admits it, such as ``fmax``), is checked
    later by :func:`apply_params`, which knows the model and its parameter rules.

    Parameters
    ----------
    text : str
        The option's value as typed, e.g. ``c1=1500``.

    Returns
    -------
    name : str
        The text before the first ``=``, stripped of surrounding whitespace.
    value : float
        The text after it, parsed as a number.

    Raises
    ------
    argparse.ArgumentTypeError
        No ``=``, an empty name, or a value that is not a number.
    """
    name, sep, value = text.partition("=")
    name = name.strip()
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    try:
        number = float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{name}={value!r}: the value is not a number") from None
    return name, number


@functools.lru_cache(maxsize=1)
def criterion_names():
    """Every criterion a problem of some model can have: ``cost``, the
    simulated and stationary criteria of each model of :data:`models.MODELS`
    (with the Wk-weighted ``acc_wk_*``), the design quantities and the loop
    margins; the problem of a study has a subset of them."""
    import numpy as np

    from design.evaluate.criteria import criteria_from_accumulators
    from design.evaluate.design_criteria import QUANTITIES
    from design.evaluate.margins import MARGINS
    from models import MODELS
    from models.half_car import half_car
    names = {"cost", *QUANTITIES, *MARGINS}
    for m in [make() for make in MODELS.values()] + [half_car("passive"), half_car("active")]:
        out = (*m.outputs, "acc_wk")
        names.update(criteria_from_accumulators(np.ones(2 * len(out) + 2), np.ones(len(out)),
                                                out, pools=m.pools))
    return tuple(sorted(names))


def criterion(text):
    """``text`` (stripped) if it names a criterion of :func:`criterion_names`.

    Parameters
    ----------
    text : str
        The criterion as typed.

    Raises
    ------
    argparse.ArgumentTypeError
        An unknown name; the message names the closest ones (difflib) and
        where the full list is.
    """
    name = text.strip()
    names = criterion_names()
    if name in names:
        return name
    close = difflib.get_close_matches(name, names, n=3, cutoff=0.5)
    hint = f"did you mean {', '.join(close)}? " if close else ""
    raise argparse.ArgumentTypeError(
        f"unknown criterion {name!r}: {hint}the criteria of a design are those printed by "
        "`python studies/simulate.py --json` (and cost, the design quantities and the "
        "loop margins: README, Optimisation, constraints and fronts)")


def bound(text):
    """``NAME=LO:HI`` as ``(name, lo, hi)``: finite numbers with ``LO < HI``."""
    name, sep, rng = text.partition("=")
    name = name.strip()
    lo, sep2, hi = rng.partition(":")
    if not sep or not sep2 or not name:
        raise argparse.ArgumentTypeError(f"expected NAME=LO:HI, got {text!r}")
    try:
        lo, hi = float(lo), float(hi)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: LO and HI of {name} must be numbers") \
            from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise argparse.ArgumentTypeError(f"{text!r}: the bounds of {name} must be finite")
    if not lo < hi:
        raise argparse.ArgumentTypeError(f"{text!r}: LO must be < HI for {name}")
    return name, lo, hi


def constraint(text):
    """``NAME<=VALUE`` or ``NAME>=VALUE`` as a :class:`design.problem.problem.Constraint`."""
    for sense in ("<=", ">="):
        name, sep, value = text.partition(sense)
        if sep:
            break
    else:
        raise argparse.ArgumentTypeError(f"expected NAME<=VALUE or NAME>=VALUE, got {text!r}")
    name = name.strip()
    if not name:
        raise argparse.ArgumentTypeError(f"{text!r}: the criterion name is missing")
    if not value.strip():
        raise argparse.ArgumentTypeError(f"{text!r}: the limit of {name} is missing")
    try:
        limit = float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: the limit {value.strip()!r} of {name} is "
                                         "not a number") from None
    if not math.isfinite(limit):
        raise argparse.ArgumentTypeError(f"{text!r}: the limit of {name} must be finite")
    from design.problem.problem import Constraint
    return Constraint(criterion(name), sense, limit)



# ---------------------------------------------------------------- the shared flags

PER_STUDY = type("PerStudy", (), {"__repr__": lambda self: "PER_STUDY"})()
"""The :attr:`Flag.value` of a flag whose default each study sets."""


@dataclass(frozen=True)
class Flag:
    """A flag that several studies share: one spelling, one meaning.

    Attributes
    ----------
    name : str
        The option, e.g. ``--road-seeds``.
    meaning : str
        What it sets: the start of its help in every study.
    unit : str
        SI unit of the value ("" for none).
    default : str
        The default as a user types it; ``per study`` where each study sets
        its own (its help says which).
    value : object
        The parsed default every study has (:data:`PER_STUDY`: each its own).
    options : dict
        The ``add_argument`` keywords that fix the meaning (``type``,
        ``nargs``, ``action``, ``dest``, ``choices``, ``metavar``); a study
        may only change ``default``, ``metavar`` and add to the help.
    """

    name: str
    meaning: str
    unit: str = ""
    default: str = "per study"
    value: object = None
    options: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.default == "per study" and self.value is None:
            object.__setattr__(self, "value", PER_STUDY)

    @property
    def dest(self):
        """The attribute of the parsed namespace."""
        return self.options.get("dest", self.name.lstrip("-").replace("-", "_"))

    def add(self, group, more="", **changes):
        """Add the flag to ``group``; ``more`` is appended to its help.

        Parameters
        ----------
        group : argparse argument group or argparse.ArgumentParser
        more : str
            The study's own words after the meaning (its default, a rule).
        **changes
            ``metavar``, and ``default`` where the flag's is :data:`PER_STUDY`.
        """
        bad = set(changes) - {"default", "metavar"}
        if self.value is not PER_STUDY and changes.get("default", self.value) != self.value:
            bad.add("default")
        if bad:
            raise TypeError(f"{self.name}: a study may not change its "
                            f"{', '.join(sorted(bad))} (design.study.cli.FLAGS)")
        text = self.meaning + (f", {self.unit}" if self.unit else "") + (
            f"; {more}" if more else "")
        value = None if self.value is PER_STUDY else self.value
        kw = {**self.options, "default": value, **changes}
        return group.add_argument(self.name, help=text.replace("%", "%%"), **kw)


def _vehicles():
    from models.vehicles import VEHICLES
    return tuple(VEHICLES)


def _classes():
    from models.road import ISO8608_GD
    return tuple(ISO8608_GD)


FLAGS = {f.name: f for f in (
    Flag("--out", "folder of the output files, created if missing", default="results/",
         value=None, options={"metavar": "DIR"}),
    Flag("--quiet", "no progress lines on stderr", default="off", value=False,
         options={"action": "store_true"}),
    Flag("--quick", "smoke-test settings in seconds (explicit flags win)", default="off",
         value=False, options={"action": "store_true"}),
    Flag("--vehicle", "quarter car of models.vehicles: masses, tyre, reference passive car",
         default="table3", value=argparse.SUPPRESS,
         options={"choices": _vehicles(), "metavar": "NAME"}),
    Flag("--road", "road input", default="random", value="random",
         options={"choices": ("random", "step")}),
    Flag("--class", "ISO 8608 road class", default="D", value="D",
         options={"dest": "road_class", "choices": _classes(), "type": str.upper,
                  "metavar": "{A..H}"}),
    Flag("--speed", "vehicle speed", "m/s", "20", 20.0, {"type": positive_float}),
    Flag("--f0", "road filter corner frequency (0: pure n^-2 spectrum)", "Hz", "0", 0.0,
         {"type": nonnegative_float}),
    Flag("--road-seed", "seed of the one random-road realisation", default="1", value=1,
         options={"type": nonnegative_int, "metavar": "S"}),
    Flag("--road-seeds", "random-road realisations, seeds 1..K; the cost is their mean",
         options={"type": positive_int, "metavar": "K"}),
    Flag("--start", "where a simulation starts: a sample of the stationary distribution "
         "drawn from the road's seed, or at rest (the paper's start)",
         default="stationary (random road), rest (step)", value=None,
         options={"choices": ("stationary", "rest")}),
    Flag("--height", "step height", "m", "0.02", 0.02, {"type": finite_float}),
    Flag("--step-time", "time of the step, a multiple of --dt", "s", "2", 2.0,
         {"type": nonnegative_float}),
    Flag("--horizon", "simulated time, a multiple of --dt", "s",
         options={"type": positive_float}),
    Flag("--horizon-step", "simulated time on the step road", "s",
         options={"type": positive_float}),
    Flag("--dt", "road sample time", "s", options={"type": positive_float}),
    Flag("--substeps", "integrator steps per road sample (M); more keep a long --dt stable",
         default="1", value=1, options={"type": positive_int, "metavar": "M"}),
    Flag("--stationary", "exact stationary criteria (Lyapunov) instead of simulations",
         default="off", value=False, options={"action": "store_true"}),
    Flag("--acc", "ACC of the cost: ISO 2631-1 Wk-weighted (the paper's) or unweighted RMS",
         default="acc_wk", value="acc_wk", options={"choices": ("acc_wk", "acc")}),
    Flag("--sws-rms", "RMS travel limit", "m", options={"type": positive_float,
                                                        "metavar": "M"}),
    Flag("--sag", "static-sag limit", "m", options={"type": positive_float, "metavar": "M"}),
    Flag("--bounds", "range of a design variable, SI units (repeatable)", value=[],
         options={"type": bound, "action": "append", "metavar": "NAME=LO:HI"}),
    Flag("--objective", "criterion to minimise", options={"type": criterion,
                                                          "metavar": "NAME"}),
    Flag("--constraint", "NAME<=VALUE or NAME>=VALUE on a criterion, VALUE in its unit "
         "(repeatable)", "", "none", [], {"type": constraint, "action": "append",
                                         "dest": "constraints", "metavar": "EXPR"}),
    Flag("--max-generations", "ES generations, at most (the ES may stop earlier on its tolerances)",
         options={"type": positive_int}),
    Flag("--mu", "ES parents", options={"type": positive_int}),
    Flag("--lam", "ES offspring per generation (> --mu)", options={"type": positive_int}),
    Flag("--sigma0", "initial ES step, a fraction of each bound range (<= 0.5)",
         options={"type": positive_float}),
    Flag("--seed", "seed of the ES", default="1", value=1,
         options={"type": nonnegative_int}),
    Flag("--shooting", "multiple-shooting intervals of the IPOPT NLP; divide the samples",
         options={"type": positive_int, "metavar": "N"}),
    Flag("--max-iter", "IPOPT iteration limit", options={"type": positive_int}),
    Flag("--hessian", "IPOPT Hessian", default="limited-memory", value="limited-memory",
         options={"choices": ("limited-memory", "exact")}),
    Flag("--actuator-delay", "actuator delay", "s", "0.005", 0.005,
         {"type": positive_float, "metavar": "S"}),
    Flag("--actuator-bandwidth", "corner of the actuator's first-order lag (none: no lag)",
         "Hz", options={"type": positive_float, "metavar": "HZ"}),
    Flag("--pade-order", "Pade order of the delay (1 to 10)",
         default="6", value=6, options={"type": positive_int, "metavar": "N"}),
    Flag("--front", "strut at the front axle of a half car (models.half_car)",
         options={"choices": ("passive", "twin", "active", "hydropneumatic")}),
    Flag("--rear", "strut at the rear axle of a half car (models.half_car)",
         options={"choices": ("passive", "twin", "active", "hydropneumatic")}),
    Flag("--preview", "look-ahead preview times of the limit (the road known that far "
         "ahead of the front wheel)", "s", options={"type": nonnegative_float, "nargs": "+",
                                                    "metavar": "S"}),
)}
"""The shared flags, by name: each means the same in every study
(``tests/studies/test_flags.py`` checks every study's parser against it);
the README's table of them is :func:`flag_table`."""


def flag(group, name, more="", **changes):
    """Add the shared flag ``name`` of :data:`FLAGS` to ``group`` (:meth:`Flag.add`)."""
    return FLAGS[name].add(group, more, **changes)


def flag_table():
    """The Markdown table of :data:`FLAGS`: flag, meaning, unit, default."""
    rows = ["| flag | meaning | unit | default |", "| --- | --- | --- | --- |"]
    for f in FLAGS.values():
        arg = f.options.get("metavar", "") if f.options.get("action") != "store_true" else ""
        if not arg and "choices" in f.options:
            arg = "{" + ",".join(f.options["choices"]) + "}"
        rows.append(f"| `{f.name}{' ' + arg if arg else ''}` | {f.meaning} | {f.unit or '-'} "
                    f"| {f.default} |")
    return "\n".join(rows) + "\n"


# ---------------------------------------------------------------- parameters

DEFAULT_VEHICLE = "table3"
"""The vehicle of a study run without ``--vehicle``: the paper's Table 3."""


def add_vehicle(group):
    """Add ``--vehicle NAME`` (a key of :data:`models.vehicles.VEHICLES`) to ``group``.

    Without the flag the namespace has no ``vehicle`` attribute (argparse's
    SUPPRESS), so a study that records ``vars(args)`` writes the same inputs
    file as before the flag existed; read it with :func:`vehicle_of`.

    Parameters
    ----------
    group : argparse argument group or argparse.ArgumentParser
        Receives the flag.
    """
    flag(group, "--vehicle", f"default {DEFAULT_VEHICLE}, the paper's",
         default=argparse.SUPPRESS)


def vehicle_of(args):
    """The :class:`models.vehicles.Vehicle` of ``--vehicle`` (Table 3 without it).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (with or without ``vehicle``).

    Returns
    -------
    models.vehicles.Vehicle
    """
    from models.vehicles import vehicle
    return vehicle(getattr(args, "vehicle", DEFAULT_VEHICLE))


def on_vehicle(params, args):
    """``params`` with the masses and tyre (``ms``, ``mu``, ``kt``) of ``--vehicle``.

    Parameters
    ----------
    params : parameter dataclass
        Any of :mod:`models.parameters` (the strut fields are kept).
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    parameter dataclass
        ``params`` itself when the flag was not given.
    """
    if not hasattr(args, "vehicle"):
        return params
    return params.replace(**vehicle_of(args).body)


def add_random_road(group, start=True):
    """Add ``--class``, ``--speed`` and ``--f0`` of the ISO 8608 road (eq. 10).

    Parameters
    ----------
    group : argparse argument group or argparse.ArgumentParser
        Receives the flags.
    start : bool
        Also add ``--start`` (a study that simulates on the road).
    """
    flag(group, "--class", default="D")
    flag(group, "--speed", default=20.0)
    flag(group, "--f0", default=0.0)
    if start:
        flag(group, "--start")


def add_step_road(group):
    """Add ``--height`` and ``--step-time`` of the step road (paper Fig. 5) to ``group``."""
    flag(group, "--height", default=0.02)
    flag(group, "--step-time", default=2.0)


def add_es(group, mu=4, lam=24, sigma0=0.2, seed=True, quick=None):
    """Add ``--mu``, ``--lam``, ``--sigma0`` (and ``--seed``) of the evolution strategy.

    With ``quick`` (the ``--quick`` values, ``{"mu": ..., "lam": ...}``)
    ``--mu`` and ``--lam`` default to None (the study resolves them) and
    their help names both defaults.

    Parameters
    ----------
    group : argparse argument group or argparse.ArgumentParser
        Receives the flags.
    mu, lam : int
        Defaults of ``--mu`` (parents) and ``--lam`` (offspring per
        generation); with ``quick`` only named in the help.
    sigma0 : float or None
        Default of ``--sigma0``, the initial step size as a fraction of each
        bound range; None adds no ``--sigma0``.
    seed : bool
        Also add ``--seed`` (an integer >= 0, default 1).
    quick : mapping, optional
        ``{"mu": int, "lam": int}``, the ``--quick`` values.
    """
    for name, value in (("mu", mu), ("lam", lam)):
        both = f"default {value}, --quick {quick[name]}" if quick else ""
        flag(group, f"--{name}", both, default=None if quick else value)
    if sigma0 is not None:
        flag(group, "--sigma0", default=sigma0)
    if seed:
        flag(group, "--seed", default=1)


ACTUATOR = {"bandwidth": None, "delay": 0.005, "pade_order": 6}
"""Default realisable actuator of the reported loop margins: a 5 ms delay, no lag."""


def add_actuator(group, bandwidth=ACTUATOR["bandwidth"], where="in the loop margins"):
    """Add ``--actuator-bandwidth HZ``, ``--actuator-delay S`` and
    ``--pade-order N``: the realisable actuator of the reported loop margins
    (:mod:`design.evaluate.margins`; defaults :data:`ACTUATOR`).

    Parameters
    ----------
    group : argparse argument group or argparse.ArgumentParser
        Receives the flags.
    bandwidth : float or None
        Default of ``--actuator-bandwidth``, Hz (None: no lag).
    where : str
        What the actuator is for, in the help.
    """
    lag = "no lag" if bandwidth is None else f"{bandwidth:g} Hz"
    flag(group, "--actuator-bandwidth", f"{where}; default: {lag}", default=bandwidth)
    flag(group, "--actuator-delay", where, default=ACTUATOR["delay"])
    flag(group, "--pade-order", where, default=ACTUATOR["pade_order"])


def actuator_from(args):
    """``{bandwidth, delay, pade_order}`` of the flags of :func:`add_actuator`.

    Parameters
    ----------
    args : argparse.Namespace

    Raises
    ------
    UsageError
        A Pade order outside 1..10 (the other flags are checked by argparse).
    """
    from models.actuator import check_actuator
    try:
        bw, delay, order = check_actuator(args.actuator_bandwidth, args.actuator_delay,
                                          args.pade_order)
    except ValueError as err:
        raise UsageError(f"--actuator-bandwidth/--actuator-delay/--pade-order: {err}") from None
    return {"bandwidth": bw, "delay": delay, "pade_order": order}


def add_output(group, default="results/ of the project; ./results when installed outside "
               "it", quiet=True):
    """Add ``--out DIR`` (always a folder; fixed file names inside) and, unless
    ``quiet`` is False (a study without progress lines), ``--quiet``.

    Parameters
    ----------
    group : argparse argument group or argparse.ArgumentParser
        Receives the flags.
    default : str
        How the help of ``--out`` names the default folder (text only: the
        flag's value stays None, :func:`output_dir` supplies the folder).
    quiet : bool
        Also add ``--quiet``.
    """
    flag(group, "--out", f"default: {default}")
    if quiet:
        flag(group, "--quiet")


def flag_or(args, defaults, quick=None):
    """``pick(name)``: the flag ``args.<name>`` if given (not None), else its
    ``--quick`` value (``quick[name]``, when ``args.quick`` and it has one),
    else ``defaults[name]``; the one rule of every study's defaults.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line; ``args.quick`` (absent: False) selects the
        ``quick`` values.
    defaults : mapping
        ``{name: value}``, the study's default of each flag that ``pick`` is
        asked for.
    quick : mapping, optional
        ``{name: value}``, the ``--quick`` defaults (may omit names).

    Returns
    -------
    callable
        ``pick(name) -> value``; KeyError for a name without a default when
        the flag is None.
    """
    fallback = {**defaults, **(quick or {})} if getattr(args, "quick", False) else defaults

    def pick(name):
        value = getattr(args, name)
        return value if value is not None else fallback[name]
    return pick


def check_es(mu, lam, sigma0=None):
    """The (mu, lambda) and step-size rules of the ES; UsageError naming the fix."""
    if not mu < lam:
        raise UsageError(f"--lam {lam} must be > --mu {mu}: (mu, lambda) selection needs "
                         "more offspring than parents")
    if sigma0 is not None and sigma0 > 0.5:
        raise UsageError(f"--sigma0 {sigma0:g}: the step size is a fraction of the bound "
                         "range and is capped at 0.5; choose 0 < sigma0 <= 0.5")


def samples(horizon, dt, flag="--horizon"):
    """Samples ``n`` of the road grid ``horizon / dt``, checked before allocating.

    Parameters
    ----------
    horizon : float
        Simulated time, s.
    dt : float
        Sample time, s.
    flag : str
        The flag of the horizon, named in the messages.

    Returns
    -------
    int
        The number of samples ``n`` (the grid has ``n + 1`` times, 0 to
        ``horizon``).

    Raises
    ------
    UsageError
        ``horizon`` not a multiple of ``dt``, or more than :data:`MAX_SAMPLES`
        samples (the message gives the size and the limit).
    """
    from models.road import check_samples, time_grid
    try:
        check_samples(horizon, dt, (flag, "--dt"))  # the library's limit, named as flags
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    try:
        return time_grid(dt, horizon).size - 1  # the road's own grid check
    except ValueError as exc:
        raise UsageError(f"{flag}: {one_line(exc)}") from None


def check_step(height, step_time, horizon, dt, normalised=True):
    """One rule for every study on the step road.

    The horizon must extend at least one sample beyond the step (else the
    response is never seen), and a cost normalised by the passive car needs a
    nonzero height (else the reference criteria are 0).

    Parameters
    ----------
    height : float
        Step height, m.
    step_time, horizon, dt : float
        Time of the step, simulated time and sample time, s.
    normalised : bool
        The study's cost is normalised by the passive car (a zero height is
        then refused).

    Raises
    ------
    UsageError
        A zero height (when ``normalised``) or a horizon that ends before
        ``step_time + dt``.
    """
    if normalised and height == 0:
        raise UsageError("--height 0: a zero step excites nothing and the passive reference "
                         "criteria are 0; give a nonzero height, m")
    if not horizon > step_time + dt * (1 - 1e-9):
        raise UsageError(f"the horizon {horizon:g} s must extend beyond the step at "
                         f"--step-time {step_time:g} s by at least one sample (--dt {dt:g} s): "
                         "lengthen the horizon or step earlier")


def check_stable_step(evaluator, p, what="the initial design"):
    """UsageError naming ``--dt`` and the ``--substeps`` that make the
    fixed-step recursion of ``evaluator`` stable for design ``p``, if it is not.

    Parameters
    ----------
    evaluator : design.evaluate.shooting.MultipleShooting
        E.g. a time-domain problem's ``evaluator``.
    p : array_like
        Full parameter vector of the design.
    what : str
        The design, named in the message.
    """
    from design.evaluate.shooting import UnstableStep
    try:
        evaluator.check_stable(p)
    except UnstableStep as exc:
        fix = (f"use --substeps {exc.stable_M} or a smaller --dt" if exc.stable_M
               else "use a smaller --dt")
        raise UsageError(f"--dt {exc.dt:g}: the {exc.integrator} step with --substeps {exc.M} "
                         f"is unstable for {what} (spectral radius {exc.rho:.4g} > 1): "
                         f"{fix}") from None


def check_stationary(args):
    """UsageError if ``--stationary`` is asked for on a road other than the random one."""
    if args.stationary and args.road != "random":
        raise UsageError("--stationary needs the random road (the step response has no "
                         "stationary state): drop --stationary or use --road random")


def check_shooting(n, shooting, where=""):
    """UsageError unless ``shooting`` intervals divide the ``n`` samples (of ``where``)."""
    if n % shooting:
        divisors = [d for d in (1, 2, 4, 5, 8, 10, 20, 25, 40, 50, 100) if n % d == 0]
        raise UsageError(f"--shooting {shooting} must divide the {n} samples{where} "
                         f"(horizon/dt), e.g. {', '.join(map(str, divisors[-4:]))}")


def check_installed(module, extra, what):
    """UsageError unless ``module`` can be imported, naming the extra that installs it.

    Parameters
    ----------
    module : str
        E.g. ``scipy.signal``.
    extra : str
        The optional dependencies of ``pyproject.toml`` that have it, e.g. ``bench``.
    what : str
        What needs it, e.g. ``the peer scipy.signal.lsim``.
    """
    import importlib
    try:
        importlib.import_module(module)
    except ImportError:
        raise UsageError(f"{what} needs {module.split('.')[0]}, the {extra} extra: "
                         f'pip install -e ".[{extra}]"') from None


def check_count(count, limit, what, fix):
    """Refuse ``count`` above ``limit`` before allocating (UsageError naming both)."""
    try:
        return sizes.check_size(count, limit, what, fix)  # the library's check
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def check_optimum(result, what, hint="the simulations diverge or the reference is zero; "
                  "check the road (--height), the time step (--dt) and the --bounds",
                  feasible=True, relax="relax the --constraint or widen the --bounds"):
    """``result``, or StudyError unless it is an optimum worth reporting.

    A result whose objective is not finite (for the ES: every candidate
    failed, so ``x`` is only the start), that breaks a constraint or (IPOPT)
    that did not converge is no optimum, whatever its ``x``.

    Parameters
    ----------
    result : design.optimize.methods.OptimizeResult
    what : str
        The run, named in the message (e.g. ``the 12-generation ES run``).
    hint : str
        The likely cause and fix of a non-finite objective.
    feasible : bool
        Also require the result to be feasible.
    relax : str
        The fix of an infeasible result.

    Returns
    -------
    design.optimize.methods.OptimizeResult
        ``result``, unchanged.

    Raises
    ------
    StudyError
        No finite objective, infeasible (the message gives the smallest
        violation found) or an IPOPT run that did not converge.
    """
    if not math.isfinite(result.fun) or (result.n_failed and result.n_failed >= result.nfev - 1
                                         and not result.success):
        raise StudyError(f"no candidate of {what} has a finite cost ({result.n_failed} of "
                         f"{result.nfev} evaluations failed, the start aside): {hint}")
    if feasible and not result.feasible:
        raise StudyError(f"infeasible: {what} found no design that meets every constraint; "
                         f"the best breaks one by {result.max_violation:.6g} (criterion "
                         f"units): {relax}")
    if result.method == "ipopt" and not result.success:
        raise StudyError(f"{what} did not converge ({one_line(result.message)}): its design "
                         "is no optimum")
    return result


def results_folder(default):
    """The default output folder of a study: ``default`` (``results/`` of the
    project) in a source checkout, ``./results`` in the current folder for a
    ``results/`` outside one; any other folder as given.

    A study installed as a package (``pip install .``) lies in
    ``site-packages``, where ``<its parent>/results`` is no place to write; a
    checkout is recognised by the ``pyproject.toml`` beside ``default``.

    Parameters
    ----------
    default : str or path-like
        The study's ``results/``, ``<project>/results``.

    Returns
    -------
    pathlib.Path
    """
    default = Path(default)
    installed = default.name == "results" and not (default.parent / "pyproject.toml").is_file()
    return Path("results") if installed else default


def output_dir(path, default, flag="--out"):
    """The output folder ``path`` (or, when ``--out`` is not given,
    :func:`results_folder` of ``default``, the study's own ``results/``),
    created and checked writable now.

    A probe file is created and removed, so that an unwritable folder, a file
    in its place or a name the file system refuses is reported before any
    work, as a :class:`UsageError`.

    Parameters
    ----------
    path : str or path-like or None
        The value of ``--out``; None when the flag was not given.
    default : str or path-like
        The folder used when ``path`` is None.
    flag : str
        The flag named in the messages.

    Returns
    -------
    pathlib.Path
        The folder, existing and writable (with its parents created).
    """
    import tempfile
    if path is not None and not str(path).strip():
        raise UsageError(f"{flag} {str(path)!r}: an empty folder name (it would write into "
                         f"the current folder); name the folder, e.g. {flag} .")
    folder = Path(path) if path is not None else results_folder(default)
    shown = f"{flag} {path}" if path is not None else f"output folder {folder}"
    try:
        if folder.exists() and not folder.is_dir():
            raise UsageError(f"{shown}: exists and is not a folder")
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".probe"):
            pass
    except OSError as exc:
        raise UsageError(f"{shown}: cannot write there ({exc.strerror or exc}); choose a "
                         "writable folder") from None
    return folder


def output_file(text, flag, suffix, why=""):
    """The file ``text`` that ``flag`` names, checked now: its name ends in
    ``suffix`` (``why`` says why, after it), its folder exists and it can be
    written (:func:`check_writable`); UsageError otherwise.

    Parameters
    ----------
    text : str
        The flag's value, a file path.
    flag : str
        The flag, named in the messages (e.g. ``--plot``).
    suffix : str
        The required extension, lower case with its dot (e.g. ``.png``); the
        file name's extension is compared case-insensitively.
    why : str
        Appended to the message of a wrong extension (start it with a space).

    Returns
    -------
    pathlib.Path
        The file (not created: a probe of a new file is removed again).
    """
    path = Path(text)
    if path.suffix.lower() != suffix:
        raise UsageError(f"{flag} {text}: the file name must end in {suffix}{why}")
    if not path.parent.is_dir():
        raise UsageError(f"{flag} {text}: folder {str(path.parent)!r} does not exist")
    return check_writable(path, flag)


def check_writable(path, flag):
    """``path``, or UsageError unless it can be created (removed again if new)."""
    existed = path.exists()
    try:
        with open(path, "a"):
            pass
    except OSError as exc:
        raise UsageError(f"{flag} {path}: cannot write there ({exc.strerror or exc})") from None
    if not existed:
        path.unlink()
    return path


def progress(quiet):
    """A ``log(text)`` printing progress lines on stderr, or nothing if ``quiet``.

    The library's own progress (:func:`library_progress`) goes the same way
    while a study runs (:func:`run_main`).

    Parameters
    ----------
    quiet : bool
        ``--quiet``: print nothing.
    """
    if quiet:
        return lambda text: None
    return lambda text: print(text, file=sys.stderr, flush=True)


class _ProgressHandler(logging.StreamHandler):
    """The handler of :func:`library_progress` (recognised, so never attached twice)."""


@contextlib.contextmanager
def library_progress(quiet, name="design"):
    """While in the block, unless ``quiet``, the INFO records of the library's
    loggers (``name`` and below) are lines on stderr, and only there.

    The library logs without a handler of its own (a slow compilation in
    :mod:`design.evaluate.jit`, IPOPT's iterations in
    :mod:`design.optimize.nlp`, each at most every few seconds), so a notebook
    or a program decides where they go; a study shows them as its own
    progress lines. Level, handlers and propagation are restored on exit; in
    a block that shows them already (a study run by another) nothing changes.

    Parameters
    ----------
    quiet : bool
        ``--quiet``: leave the loggers as they are.
    name : str
        The logger to show.
    """
    logger = logging.getLogger(name)
    if quiet or any(isinstance(h, _ProgressHandler) for h in logger.handlers):
        yield
        return
    handler = _ProgressHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(message)s"))
    old = logger.level, logger.propagate
    logger.addHandler(handler)
    logger.setLevel(logging.INFO)
    logger.propagate = False   # not twice where the program has a root handler
    try:
        yield
    finally:
        logger.removeHandler(handler)
        logger.setLevel(old[0])
        logger.propagate = old[1]


def es_progress(log, label, generations):
    """An ES ``callback`` logging one line per generation, prefixed by ``label``."""
    t0 = time.perf_counter()

    def progress(h):
        log(f"  {label} gen {h['generation']:3d}/{generations}  nfev {h['nfev']:5d}  "
            f"best {h['best']:.6f}  best so far {h['best_so_far']:.6f}  "
            f"mean {h['mean']:.6f}  step {h['sigma_mean']:.3g}  "
            f"{time.perf_counter() - t0:6.1f} s")
    return progress


def apply_params(params, assignments, allowed=None):
    """Apply ``(name, value)`` pairs to a frozen parameter dataclass.

    Parameters
    ----------
    params : dataclass with ``replace(**changes)`` (models.parameters)
        The dataclass validates the values.
    assignments : iterable of (str, float)
        From repeated ``--param``; a later value of a name wins.
    allowed : sequence of str, optional
        The names that may be set (default: every field of ``params``), e.g.
        ``model.parameters`` to refuse fields the model does not use.

    Returns
    -------
    The new dataclass instance.

    Raises
    ------
    UsageError
        A name outside ``allowed`` or a value the dataclass refuses; the
        message names the allowed parameters.
    """
    allowed = tuple(allowed if allowed is not None else params.names())
    changes = dict(assignments)
    choices = f"allowed parameters: {', '.join(allowed)}"
    unknown = sorted(set(changes) - set(allowed))
    if unknown:
        raise UsageError(f"--param: unknown parameter(s) {', '.join(unknown)}; {choices}")
    try:
        return params.replace(**changes) if changes else params
    except (TypeError, ValueError) as exc:
        raise UsageError(f"--param: {one_line(exc)}; {choices}") from None


# ---------------------------------------------------------------- top level

def entry(build_parser, run):
    """The ``main(argv=None) -> exit code`` of a study: ``run(args, argv)`` under :func:`run_main`."""
    def main(argv=None):
        """Run the command line ``argv`` (default ``sys.argv[1:]``); return the exit code."""
        argv = sys.argv[1:] if argv is None else list(argv)
        return run_main(build_parser(), lambda args: run(args, argv), argv)
    return main


def run_main(parser, body, argv=None):
    """Parse ``argv`` with ``parser`` and call ``body(args) -> int``.

    Returns the exit code instead of raising ``SystemExit``: 0 (or what
    ``body`` returns); 2 for a bad command line, a ``ValueError`` /
    ``TypeError`` raised by the library, an ``OSError`` (a file that cannot be
    written) or a ``MemoryError``; 1 for a :class:`StudyError`, a
    :class:`design.problem.failures.Infeasible` or a ``RuntimeError`` (a solver
    failed); 130 for Ctrl-C (SIGINT), 143 for SIGTERM and 129 for SIGHUP
    (turned into :class:`Terminated` while ``body`` runs); each printed as
    one line on stderr. ``--help`` returns 0. While ``body`` runs the
    library's progress records are shown on stderr unless ``args.quiet``
    (:func:`library_progress`).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        Usually a :class:`Parser` (one-line usage errors).
    body : callable
        ``body(args) -> int or None``, the study on the parsed arguments
        (None counts as 0).
    argv : list of str, optional
        The command line without the program name; None parses
        ``sys.argv[1:]``.

    Returns
    -------
    int
        The exit code.
    """
    with warnings.catch_warnings():  # a notice of casadi's numpy interop, not ours
        warnings.filterwarnings("ignore", message=r"\s*casadi: a numpy function was "
                                "called on a casadi value", category=FutureWarning)
        return _run_main(parser, body, argv)


class Terminated(SystemExit):
    """SIGTERM or SIGHUP arrived: exit with ``128 + signal number``."""

    def __init__(self, signum):
        super().__init__(128 + signum)
        self.signum = signum


def _interruption(exc):
    """The KeyboardInterrupt or :class:`Terminated` that ``exc`` is or wraps
    (CasADi's C code turns an exception raised in a Python callback into a
    SystemError whose cause it is), else None."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, (KeyboardInterrupt, Terminated)):
            return exc
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return None


def _stopped(prog, exc):
    """The one line and exit code of an interrupted run (130 SIGINT, 128 + N a signal)."""
    import signal
    if isinstance(exc, Terminated):
        name, code = signal.Signals(exc.signum).name, exc.code
    else:
        name, code = "SIGINT", 128 + signal.SIGINT
    print(f"{prog}: stopped by {name}: every file written so far is complete (outputs are "
          "replaced whole), the rest was not written", file=sys.stderr, flush=True)
    return code


@contextlib.contextmanager
def _signals_as_exceptions():
    """In the main thread, SIGTERM and SIGHUP (where they would kill the
    process) raise :class:`Terminated`, so ``finally`` blocks and the atomic
    writes clean up; the old handlers are restored on exit."""
    import signal
    import threading
    old = {}
    if threading.current_thread() is threading.main_thread():
        def stop(signum, frame):
            raise Terminated(signum)
        for name in ("SIGTERM", "SIGHUP"):
            sig = getattr(signal, name, None)
            if sig is not None and signal.getsignal(sig) == signal.SIG_DFL:
                old[sig] = signal.signal(sig, stop)
    try:
        yield
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)


def _run_main(parser, body, argv):
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: --help (0) or a usage error (2)
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    try:
        with _signals_as_exceptions(), library_progress(getattr(args, "quiet", False)):
            return int(body(args) or 0)
    except BaseException as exc:  # noqa: B902 - every way out is one line and a code
        stopped = _interruption(exc)
        if stopped is not None:
            return _stopped(parser.prog, stopped)
        if isinstance(exc, (SystemExit, GeneratorExit)) or not isinstance(exc, Exception):
            raise
        return _failed(parser.prog, exc)


def _failed(prog, exc):
    """The one line on stderr and the exit code of an exception out of a study."""
    from design.problem.failures import Infeasible
    try:
        raise exc
    except (StudyError, Infeasible) as exc:
        print(f"{prog}: error: {one_line(exc)}", file=sys.stderr)
        return STUDY_FAILED
    except (ValueError, TypeError) as exc:
        print(f"{prog}: error: {one_line(exc)}", file=sys.stderr)
        return USAGE_ERROR
    except OSError as exc:
        where = f" {exc.filename}" if exc.filename else ""
        print(f"{prog}: error: cannot write{where}: {exc.strerror or one_line(exc)}",
              file=sys.stderr)
        return USAGE_ERROR
    except MemoryError:
        print(f"{prog}: error: out of memory: reduce the problem size (horizon, "
              "designs)", file=sys.stderr)
        return USAGE_ERROR
    except RuntimeError as exc:  # a solver that failed (IPOPT, CasADi): the study failed
        print(f"{prog}: error: {one_line(exc)}", file=sys.stderr)
        return STUDY_FAILED


