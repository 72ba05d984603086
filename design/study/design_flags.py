"""The design-space and goal flags shared by the optimisation studies.

One helper for every optimisation study::

    from design.study import design_flags
    design_flags.add(parser)                  # --bounds, --x0, --objective, --constraint
    args = parser.parse_args()
    kw = design_flags.problem_kwargs(args, variables, params, defaults)
    problem = SomeProblem(model, ..., **kw)    # bounds, x0, objective, constraints

* ``--bounds NAME=LO:HI`` (repeatable): the range of a design variable;
  finite, ``LO < HI`` (checked when parsed), both ends allowed by the
  parameter dataclass and ``NAME`` a design variable (checked by
  :func:`problem_kwargs`, which knows the model); the other variables keep
  the study's default bounds (Table 5 and the PI bounds). A range that is
  empty or a point (:func:`design.problem.box.is_point`) is refused as typed.
* ``--x0 NAME=VALUE ...``: the start of the optimisers (the ES's initial
  mean, IPOPT's start) for some design variables, finite and within the box
  (checked by :func:`start_from`, :func:`~design.study.checks.check_x0`);
  the others keep the study's start. Without it the study's start is used,
  moved into the box where ``--bounds`` leaves it outside
  (:attr:`design.problem.problem.Problem.x0`); :func:`start_used` is what the
  inputs file records when the start is not the study's own.
* ``--objective NAME``: the criterion minimised (``cost``, the paper's
  weighted cost, by default).
* ``--constraint NAME<=VALUE`` or ``NAME>=VALUE`` (repeatable): a limit on
  a criterion, ``VALUE`` a finite number in the criterion's unit (m, N,
  m/s^2, Hz, ...).

The flags themselves are declared once, in :data:`design.study.flags.FLAGS`,
their parsers are :func:`~design.study.arguments.bound`, :func:`~design.study.arguments.constraint` and
:func:`~design.study.arguments.criterion`.
A malformed flag, or a criterion that no model has (:func:`~design.study.arguments.criterion_names`),
is a one-line ``prog: error: ...`` with exit code 2 when the command line
is parsed (the study's :class:`~design.study.arguments.Parser`), naming the closest criteria; a
criterion that the study's problem does not have is refused by the problem
itself with the list of its criteria (the study's :func:`~design.study.entry.run_main` makes
that one line and exit code 2 too).
"""

import numpy as np

from design.problem.problem import check_bounds
from design.study.checks import check_x0
from design.study.flags import flag

WIDE_BOUNDS = {"c1": (300.0, 5000.0), "k1": (5000.0, 80000.0), "c2": (300.0, 5000.0),
               "k2": (5000.0, 80000.0)}
"""The wide box of the strut (dampers N s/m, springs N/m) of the fronts and
co-design studies: within Table 5 the comfort and road-holding optima both sit
on its soft corner (c = 900, k = 15000), and the front is one point."""

__all__ = ["add", "problem_kwargs", "bounds_from", "start_from", "start_used"]


def add(parser, objective="cost", box="Table 5"):
    """Add ``--bounds``, ``--x0``, ``--objective`` and ``--constraint`` to `parser` (or a group).

    Parameters
    ----------
    parser : argparse.ArgumentParser or argument group
    objective : str or None
        Default of ``--objective``; None: no ``--objective`` flag (a study
        with objectives of its own, such as ``pareto.py``'s ``--objectives``).
    box : str
        The study's default bounds, named in the help of ``--bounds``.
    """
    flag(parser, "--bounds", f"the other variables keep the default box: {box}")
    flag(parser, "--x0")
    if objective is not None:
        flag(parser, "--objective", "cost: the paper's weighted cost, or e.g. acc_wk_rms, "
                 "dtl_rms, sws_rms, fa_rms", default=objective)
    flag(parser, "--constraint", "e.g. sws_rms<=0.02, tire_load_margin>=0")


def bounds_from(args, variables, params, defaults, known=()):
    """The bounds of `variables`: `defaults` overridden by ``--bounds``, validated.

    Parameters
    ----------
    args : argparse.Namespace
        With ``bounds`` (a list of ``(name, lo, hi)``).
    variables : sequence of str
        The design variables.
    params : parameter dataclass
        Checks the physical sign of both ends.
    defaults : mapping
        ``{name: (lo, hi)}``.
    known : collection of str
        The design variables of the study's other problems (e.g. the other
        networks): a ``--bounds`` of one of them is skipped, not refused.

    Raises
    ------
    ValueError
        ``--bounds`` names a variable that is not designed or twice, or an
        end the parameter dataclass refuses (naming the variable).
    """
    out = {v: tuple(defaults[v]) for v in variables if v in defaults}
    given = set()
    for name, lo, hi in getattr(args, "bounds", []) or []:
        if name in given:  # the later one silently won
            raise ValueError(f"--bounds {name}: given twice; give the bounds of each "
                             "variable once")
        given.add(name)
        if name not in variables and name in known:
            continue
        if name not in variables:
            raise ValueError(f"--bounds {name}={lo:g}:{hi:g}: {name} is not a design variable "
                             f"of this run: choose from "
                             f"{', '.join(dict.fromkeys([*variables, *sorted(known)]))}")
        out[name] = (lo, hi)
    try:
        check_bounds(variables, out, params)
    except ValueError as err:
        raise ValueError(f"--bounds: {err}") from None
    return out


def start_from(args, bounds, known=()):
    """``{name: value}`` of ``--x0`` for the variables of ``bounds`` (empty without
    the flag), checked against that box (:func:`~design.study.checks.check_x0`).

    Parameters
    ----------
    args : argparse.Namespace
        With or without ``x0`` (a list of ``(name, value)``).
    bounds : mapping
        ``{name: (lo, hi)}`` of the run's design variables (:func:`bounds_from`).
    known : collection of str
        As for :func:`bounds_from`.
    """
    return check_x0(getattr(args, "x0", []), bounds, known)


def start_used(args, problem):
    """The start of ``problem``'s optimisers, ``{name: value}``, where it is not the
    study's own: given by ``--x0``, or the study's start moved into the box
    (:attr:`~design.problem.problem.Problem.x0`); None where it is (the inputs
    file then records nothing more).

    Parameters
    ----------
    args : argparse.Namespace
    problem : design.problem.problem.Problem
    """
    x = problem.x0
    if hasattr(args, "x0") or not np.array_equal(x, problem.p0[problem.index]):
        return problem.design(x)
    return None


def problem_kwargs(args, variables, params, defaults, known=()):
    """``bounds``, ``objective``, ``constraints`` and (with ``--x0``) ``x0`` for a
    problem, from the flags.

    Parameters
    ----------
    args : argparse.Namespace
        From a parser given :func:`add`.
    variables, params, defaults, known
        As for :func:`bounds_from`.

    Returns
    -------
    dict
    """
    kw = {"bounds": bounds_from(args, variables, params, defaults, known),
          "constraints": tuple(args.constraints)}
    x0 = start_from(args, kw["bounds"], known)
    return kw | ({"objective": args.objective} if hasattr(args, "objective") else {}) | (
        {"x0": x0} if x0 else {})

