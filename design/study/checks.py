"""Checks of a study's inputs that argparse cannot make, and of its results.

Each raises a :class:`~design.study.errors.UsageError` (exit 2) naming the
flag, the rule and the fix, before any work: :func:`check_es`,
:func:`samples` (the road grid and the memory limit), :func:`check_step`,
:func:`check_stable_step` (an unstable ``--dt`` names the ``--substeps`` that
fix it), :func:`check_stationary`, :func:`check_shooting`,
:func:`check_installed` (an optional dependency, naming its extra),
:func:`check_count` (the limits of :mod:`design.evaluate.sizes`),
:func:`apply_params` (``--param`` values, by the parameter dataclass),
:func:`check_x0` (``--x0``: the start, within the box), :func:`semi_strut`
(``--semi-network`` and ``--semi-damper``). One
checks a result: :func:`check_optimum` (finite, feasible, converged; else a
:class:`~design.study.errors.StudyError`, exit 1).
"""

import math

from design.evaluate import sizes
from design.study.errors import StudyError, UsageError, one_line

__all__ = ["MAX_SAMPLES", "MAX_POINTS", "check_es", "samples", "check_step", "check_needs",
           "check_stable_step", "check_stationary", "check_shooting", "check_installed",
           "check_count", "check_optimum", "check_reported", "apply_params", "check_x0",
           "semi_strut"]


MAX_SAMPLES, MAX_POINTS = sizes.MAX_SAMPLES, sizes.MAX_DESIGNS
"""The library's limits (:mod:`design.evaluate.sizes`): road samples per simulation,
designs per sweep."""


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


def check_needs(args, flags, present, needed, why=""):
    """UsageError for the first of ``flags`` given (its value not None) while
    ``present`` is False: it means something only with ``needed``, and a flag a
    run ignores would be recorded as if it had acted.

    Parameters
    ----------
    args : argparse.Namespace
    flags : sequence of str
        The dependent flags, e.g. ``("--workers",)``; their defaults are None.
    present : bool
        Whether ``needed`` is in force.
    needed : str
        What they need, as the user gives it (``"--search N"``).
    why : str
        Why, in the message.
    """
    for name in flags:
        if not present and getattr(args, name.lstrip("-").replace("-", "_")) is not None:
            raise UsageError(f"{name} is for {needed}{f' ({why})' if why else ''}; without "
                             f"it the flag would be ignored: drop {name} or give {needed}")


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


def check_reported(rows, what, hint="the simulations diverge or the box is absurd; check "
                   "the time step (--dt), the road and the --bounds",
                   relax="relax the --constraint or widen the --bounds"):
    """StudyError unless every optimum a study reports is finite and feasible.

    The rule of :func:`check_optimum` (exit 1: the study ran but has no
    result to report) for a study that reports a table of optima (one per
    network, vehicle or system): one that is not finite or breaks a
    constraint makes the whole table no result, named in the message;
    raised before the table is written, so that (in the study's output set,
    :func:`design.study.folders.study_outputs`) no output of the run is
    replaced.

    Parameters
    ----------
    rows : iterable of (str, float, bool)
        Each reported optimum: its label, its objective and whether it is
        feasible.
    what : str
        What the rows are, in the message (e.g. ``networks``).
    hint, relax : str
        The likely cause and fix of a non-finite and of an infeasible row.
    """
    rows = list(rows)
    bad = [label for label, value, _ in rows if not math.isfinite(value)]
    if bad:
        raise StudyError(f"{len(bad)} of {len(rows)} {what} have no finite objective "
                         f"({', '.join(bad)}): {hint}")
    bad = [label for label, _, ok in rows if not ok]
    if bad:
        raise StudyError(f"infeasible: {len(bad)} of {len(rows)} {what} break a limit "
                         f"({', '.join(bad)}): {relax}")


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


def _typed(value):
    """``value`` as a user types it: ``%g`` where that is exact, else every digit."""
    return f"{value:g}" if float(f"{value:g}") == value else repr(value)


def check_x0(assignments, bounds, known=(), widen=True):
    """``{name: value}`` of ``--x0``, checked against the box before any work.

    Parameters
    ----------
    assignments : iterable of (str, float)
        The ``--x0`` pairs as parsed (:func:`~design.study.arguments.param_assignment`).
    bounds : mapping
        ``{name: (lo, hi)}``: the box of the run's design variables (with
        ``--bounds`` applied).
    known : collection of str
        Names of design variables of the study's other problems (e.g. the
        other networks): skipped here, not refused.
    widen : bool
        The study has ``--bounds``: the message of a start outside the box
        names it as the other fix.

    Returns
    -------
    dict
        ``{name: value}`` of the variables of ``bounds`` that ``--x0`` sets.

    Raises
    ------
    UsageError
        A name given twice or no design variable, a value that is not finite
        or outside its range; the message names the variable, the value and
        the range.
    """
    out, seen = {}, set()
    for name, value in assignments:
        if name in seen:
            raise UsageError(f"--x0 {name}: given twice; give the start of each variable once")
        seen.add(name)
        if name not in bounds:
            if name in known:
                continue
            raise UsageError(f"--x0 {name}={_typed(value)}: {name} is not a design variable of "
                             f"this run: choose from {', '.join(sorted({*bounds, *known}))}")
        lo, hi = bounds[name]
        if not math.isfinite(value):
            raise UsageError(f"--x0 {name}={value}: the start must be a finite number, within "
                             f"{_typed(lo)}..{_typed(hi)}")
        if not lo <= value <= hi:
            raise UsageError(f"--x0 {name}={_typed(value)} is outside the box "
                             f"{_typed(lo)}..{_typed(hi)} of {name}: give a start within it"
                             + (f" or widen it (--bounds {name}=LO:HI)" if widen else ""))
        out[name] = float(value)
    return out


def semi_strut(args):
    """The semi-active strut of ``--semi-network TEXT --semi-damper NAME``, as
    :func:`design.optimize.semi_active.semi_active_problem` takes it.

    Parameters
    ----------
    args : argparse.Namespace
        ``semi_network`` (a network's own text) and ``semi_damper``, None where not given.

    Returns
    -------
    dict
        ``{"network": text, "damper": name}``, empty without the flags.

    Raises
    ------
    UsageError
        One flag without the other, a damper that is not one of the network's.
    """
    network, damper = args.semi_network, args.semi_damper
    if network is None and damper is None:
        return {}
    if network is None or damper is None:
        given, other = ("--semi-network", "--semi-damper NAME") if damper is None else \
            ("--semi-damper", "--semi-network TEXT")
        raise UsageError(f"{given} needs {other}: the network and the one of its dampers "
                         "that is the valve go together")
    from models.network import parse
    dampers = parse(network).of_kind("damper")
    if damper not in dampers:
        raise UsageError(f"--semi-damper {damper}: not a damper of --semi-network "
                         f"{network!r}: choose from {', '.join(dampers)}")
    return {"network": network, "damper": damper}
