"""The design-space and goal flags shared by the optimisation studies.

One helper for every optimisation study::

    from design.study import design_flags
    design_flags.add(parser)                  # --bounds, --objective, --constraint
    args = parser.parse_args()
    kw = design_flags.problem_kwargs(args, variables, params, defaults)
    problem = SomeProblem(model, ..., **kw)    # bounds, objective, constraints

* ``--bounds NAME=LO:HI`` (repeatable): the range of a design variable;
  finite, ``LO < HI`` (checked when parsed), both ends allowed by the
  parameter dataclass and ``NAME`` a design variable (checked by
  :func:`problem_kwargs`, which knows the model); the other variables keep
  the study's default bounds (Table 5 and the PI bounds).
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

from design.problem.problem import check_bounds
from design.study.flags import flag

WIDE_BOUNDS = {"c1": (300.0, 5000.0), "k1": (5000.0, 80000.0), "c2": (300.0, 5000.0),
               "k2": (5000.0, 80000.0)}
"""The wide box of the strut (dampers N s/m, springs N/m) of the fronts and
co-design studies: within Table 5 the comfort and road-holding optima both sit
on its soft corner (c = 900, k = 15000), and the front is one point."""

__all__ = ["add", "problem_kwargs", "bounds_from"]


def add(parser, objective="cost", box="Table 5"):
    """Add ``--bounds``, ``--objective`` and ``--constraint`` to `parser` (or a group).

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
    if objective is not None:
        flag(parser, "--objective", "cost: the paper's weighted cost, or e.g. acc_wk_rms, "
                 "dtl_rms, sws_rms, fa_rms", default=objective)
    flag(parser, "--constraint", "e.g. sws_rms<=0.02, tire_load_margin>=0")


def bounds_from(args, variables, params, defaults):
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
        if name not in variables:
            raise ValueError(f"--bounds {name}={lo:g}:{hi:g}: {name} is not a design variable "
                             f"of this run: choose from {', '.join(variables)}")
        out[name] = (lo, hi)
    try:
        check_bounds(variables, out, params)
    except ValueError as err:
        raise ValueError(f"--bounds: {err}") from None
    return out


def problem_kwargs(args, variables, params, defaults):
    """``bounds``, ``objective`` and ``constraints`` for a problem, from the flags.

    Parameters
    ----------
    args : argparse.Namespace
        From a parser given :func:`add`.
    variables, params, defaults
        As for :func:`bounds_from`.

    Returns
    -------
    dict
    """
    kw = {"bounds": bounds_from(args, variables, params, defaults),
          "constraints": tuple(args.constraints)}
    return kw | ({"objective": args.objective} if hasattr(args, "objective") else {})

