"""The argument parser of a study and the types of its arguments.

* :class:`Parser`: an ``argparse.ArgumentParser`` whose errors are one line
  (``prog: error: message``) with exit code 2, no usage block, and whose
  help shows a default only where it says something (:class:`HelpFormatter`);
* argument types that name the rule they check: :func:`finite_float`,
  :func:`positive_float`, :func:`nonnegative_float`, :func:`positive_int`,
  :func:`nonnegative_int`, :func:`int_at_least`, :func:`param_assignment`
  (``--param NAME=VALUE``) and the goal flags' :func:`bound`,
  :func:`constraint` and :func:`criterion` (:func:`criterion_names`: every
  criterion a problem can have), and a half car's axle, :func:`strut_choice` (a
  network alone: :func:`network_text`).
"""

import argparse
import difflib
import functools
import math

from design.study.errors import USAGE_ERROR, one_line

__all__ = ["HelpFormatter", "Parser", "finite_float", "positive_float", "nonnegative_float",
           "positive_int", "nonnegative_int", "int_at_least", "param_assignment",
           "criterion_names", "criterion", "bound", "constraint", "strut_choice",
           "network_text"]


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
    and of the half car (with the Wk-weighted ``acc_wk_*`` and its pooled
    criteria), the design quantities and the loop
    margins; the problem of a study has a subset of them."""
    import numpy as np

    from design.evaluate.criteria import accumulator_layout, criteria_from_accumulators
    from design.evaluate.design_criteria import QUANTITIES
    from design.evaluate.margins import MARGINS
    from models import MODELS
    from models.half_car import half_car
    names = {"cost", *QUANTITIES, *MARGINS}
    for m in [make() for make in MODELS.values()] + [half_car("passive"), half_car("active")]:
        out = (*m.outputs, "acc_wk")
        names.update(criteria_from_accumulators(
            np.ones(len(accumulator_layout(out, m.pools)[0])), np.ones(len(out)), out,
            pools=m.pools))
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
        "loop margins: docs/optimisation.md)")


def bound(text):
    """``NAME=LO:HI`` as ``(name, lo, hi)``: finite numbers with ``LO < HI``, a
    range that is no point (:func:`design.problem.box.is_point`).

    Parameters
    ----------
    text : str
        The option's value as typed, e.g. ``c1=300:5000``.

    Raises
    ------
    argparse.ArgumentTypeError
        Malformed, not finite, empty (``LO > HI``) or a point; the message
        quotes the range as typed.
    """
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
    from design.problem.box import is_point
    if lo > hi:
        raise argparse.ArgumentTypeError(f"{text.strip()} is empty: LO must be < HI for {name}")
    if is_point(lo, hi):
        raise argparse.ArgumentTypeError(
            f"{text.strip()} is a point (its ends agree to 9 significant digits): give LO < HI "
            f"for {name}, or hold it fixed (--fix, where the study has it)")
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


def strut_choice(text):
    """The strut of a half car's axle: a name of :data:`models.half_car.STRUTS`, or a
    network in the text form of :mod:`models.network` (``k | c - b``), returned as
    the network's own text.

    Parameters
    ----------
    text : str
        The option's value as typed, e.g. ``twin`` or ``"k | c - b"``.

    Raises
    ------
    argparse.ArgumentTypeError
        Neither a name nor a valid network (the message says why).
    """
    from models.half_car import STRUTS
    if text in STRUTS:
        return text
    return _network(text, f"a strut name ({', '.join(STRUTS)}) nor ")


def network_text(text):
    """A network in the text form of :mod:`models.network` (``k | c - b``), returned as
    the network's own text (as :func:`strut_choice` reads one).

    Parameters
    ----------
    text : str
        The option's value as typed.

    Raises
    ------
    argparse.ArgumentTypeError
        Not a valid network (the message says why).
    """
    return _network(text)


def _network(text, other=""):
    """The network's own text; else the error, ``other`` what else ``text`` is not."""
    from models.network import parse
    try:
        return parse(text).check().text
    except ValueError as exc:
        raise argparse.ArgumentTypeError(
            f"{text!r}: not {other}a network (models.network, e.g. 'k | c - b'): "
            f"{one_line(str(exc))}") from None
