"""The shared flags, declared once: one spelling, one meaning in every study.

:data:`FLAGS` holds each :class:`Flag` (name, meaning, unit, default and how
argparse parses it); a study adds one with :func:`flag` (it may set only the
default of a flag whose default is :data:`PER_STUDY`, its metavar and more
help) and reads a per-study default with :func:`flag_or`. :func:`flag_table`
renders the declaration as the Markdown table of ``docs/studies.md``
(``tests/studies/test_flags.py`` checks both).
"""

import argparse
from dataclasses import dataclass, field

from design.study.arguments import (bound, constraint, criterion, finite_float,
                                    nonnegative_float, nonnegative_int, param_assignment,
                                    network_text, positive_float, positive_int,
                                    strut_choice)

__all__ = ["PER_STUDY", "Flag", "FLAGS", "flag", "flag_table", "flag_or"]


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
                            f"{', '.join(sorted(bad))} (design.study.flags.FLAGS)")
        text = self.meaning + (f", {self.unit}" if self.unit else "") + (
            f"; {more}" if more else "")
        value = None if self.value is PER_STUDY else self.value
        kw = {**self.options, "default": value, **changes}
        return group.add_argument(self.name, help=text.replace("%", "%%"), **kw)


def _vehicles():
    from models.vehicles import VEHICLES
    return tuple(VEHICLES)


def _struts():
    from models.half_car import STRUTS
    return STRUTS


def _free():
    from design.optimize.semi_active import FREE
    return FREE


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
    Flag("--vehicle", "quarter car of models.vehicles (masses, tyre, reference passive "
         f"car): {', '.join(_vehicles())}",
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
    Flag("--x0", "start of the optimisers (the ES's initial mean, IPOPT's start): NAME=VALUE "
         "of design variables, SI units, each within the box (the others keep the study's "
         "start)",
         default="the study's start, moved into the box", value=argparse.SUPPRESS,
         options={"type": param_assignment, "nargs": "+", "action": "extend",
                  "metavar": "NAME=VALUE"}),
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
    *(Flag(f"--{axle}", f"strut at the {axle} axle of a half car: a name of models.half_car "
           f"({', '.join(_struts())}) or a network in the text form of models.network (as "
           "networks.py --network takes it)",
           options={"type": strut_choice, "metavar": "STRUT"}) for axle in ("front", "rear")),
    Flag("--free", f"strut parameters of the semi-active damper ({', '.join(_free())}; "
         "with --semi-network not k1 but the network's other elements) designed with the "
         "law's gains (on a half car at each semi-active axle)",
         default="none", value=[], options={"nargs": "+", "metavar": "NAME"}),
    Flag("--semi-network", "the semi-active strut as a network in the text form of "
         "models.network (as networks.py --network takes it), its damper --semi-damper the "
         "valve, at the static stiffness k1 (on a half car at each semi-active axle)",
         default="none", value=None, options={"type": network_text, "metavar": "TEXT"}),
    Flag("--semi-damper", "the damper of --semi-network that is the semi-active valve",
         default="none", value=None, options={"metavar": "NAME"}),
    Flag("--preview", "look-ahead preview times of the limit (the road known that far "
         "ahead of the front wheel)", "s", options={"type": nonnegative_float, "nargs": "+",
                                                    "metavar": "S"}),
)}
"""The shared flags, by name: each means the same in every study
(``tests/studies/test_flags.py`` checks every study's parser against it);
the table of them in docs/studies.md is :func:`flag_table`."""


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
