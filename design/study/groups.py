"""Groups of shared flags that studies add together, and the readers of their values.

* the car: :func:`add_vehicle` (``--vehicle``), read by :func:`vehicle_of` and
  :func:`on_vehicle`;
* the road: :func:`add_random_road` (``--class``, ``--speed``, ``--f0``,
  ``--start``), read by :func:`random_scenario` and :func:`start_of`;
  :func:`add_step_road` (``--height``, ``--step-time``);
* the simulated roads of a design and its held-out roads: :func:`add_training_roads`
  (``--road-seeds``, ``--held-out``, ``--horizon``, ``--warmup``);
* the optimiser: :func:`add_es` (``--mu``, ``--lam``, ``--sigma0``, ``--seed``);
* the realisable actuator: :func:`add_actuator`, read by :func:`actuator_from`;
* Dask: :func:`add_dask` (``--workers`` or ``--scheduler``), checked by
  :func:`check_dask`;
* the output: :func:`add_output` (``--out``, ``--quiet``).

The goal flags (``--bounds``, ``--objective``, ``--constraint``) are
:mod:`design.study.design_flags`.
"""

import argparse
import os

from design.evaluate.sizes import max_workers
from design.study.arguments import nonnegative_float, positive_int
from design.study.checks import check_count
from design.study.errors import UsageError
from design.study.flags import flag

__all__ = ["DEFAULT_VEHICLE", "add_vehicle", "vehicle_of", "on_vehicle", "add_random_road",
           "random_scenario", "start_of", "add_step_road", "add_training_roads", "add_es",
           "ACTUATOR", "add_actuator",
           "actuator_from", "add_dask", "check_dask", "add_output"]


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


def random_scenario(args, seeds=(1,), horizon=None, dt=1e-3):
    """The random-road scenario of the flags of :func:`add_random_road`.

    Parameters
    ----------
    args : argparse.Namespace
        With ``road_class``, ``speed`` and, if the study has them, ``f0`` (else
        0: the pure spectrum) and ``start`` (else the road's default).
    seeds : sequence of int
        The road realisations.
    horizon, dt : float
        Simulated time and road sample time, s (``horizon`` None: the
        scenario's default).

    Returns
    -------
    design.problem.scenario.Scenario
    """
    from design.problem.scenario import Scenario
    return Scenario("random", args.road_class, args.speed, getattr(args, "f0", 0.0),
                    tuple(seeds), horizon, dt, start=getattr(args, "start", None))


def add_training_roads(group, defaults, quick):
    """Add ``--road-seeds``, ``--held-out``, ``--horizon`` and ``--warmup``: the
    training roads of a time-domain design (seeds 1..K, each ``--warmup`` s simulated
    before the measured ``--horizon``) and the unseen roads it is reported on.

    Parameters
    ----------
    group : argparse argument group or argparse.ArgumentParser
        Receives the flags (each None when not given: read them with
        :func:`design.study.flags.flag_or`).
    defaults, quick : mapping
        The study's values of ``road_seeds``, ``held_out``, ``horizon`` and
        ``warmup`` by default and with ``--quick`` (named in the help).
    """
    both = lambda n, f="": f"default {defaults[n]:{f}}, --quick {quick[n]:{f}}"
    flag(group, "--road-seeds", f"training roads; {both('road_seeds')}")
    group.add_argument("--held-out", type=positive_int, metavar="K",
                       help=f"unseen roads, seeds 101..100+K ({both('held_out')})")
    flag(group, "--horizon", f"measured per road; {both('horizon', 'g')}")
    group.add_argument("--warmup", type=nonnegative_float, metavar="S",
                       help=f"simulated before the measured horizon, s ({both('warmup', 'g')})")


def start_of(args):
    """Where the simulations of ``--road`` start: ``--start``, else the road's default
    (a stationary sample on the random road, rest on a step).

    Parameters
    ----------
    args : argparse.Namespace
        With ``start`` and ``road`` (absent: the random road).

    Raises
    ------
    UsageError
        ``--start stationary`` on a step (the stationary distribution is the
        random road's).
    """
    road, start = getattr(args, "road", "random"), getattr(args, "start", None)
    if start == "stationary" and road != "random":
        raise UsageError(f"--road {road} --start stationary: a step starts at rest (the "
                         "stationary distribution is the random road's); drop --start or "
                         "give --start rest")
    return start or ("stationary" if road == "random" else "rest")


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
        A Pade order outside 1..10 (the other flags are checked by argparse), or
        a delay longer than its Padé approximant models at the wheel-hop
        frequency of ``--vehicle`` (:func:`models.actuator.max_pade_delay`).
    """
    from models.actuator import (PADE_PHASE_TOLERANCE, check_actuator, max_pade_delay,
                                 pade_phase_error)
    try:
        bw, delay, order = check_actuator(args.actuator_bandwidth, args.actuator_delay,
                                          args.pade_order)
    except ValueError as err:
        raise UsageError(f"--actuator-bandwidth/--actuator-delay/--pade-order: {err}") from None
    hop = vehicle_of(args).frequencies()[1]
    if delay is not None and pade_phase_error(delay, order, hop) > PADE_PHASE_TOLERANCE:
        longest = {n: max_pade_delay(n, hop) for n in (order, 10)}
        raise UsageError(
            f"--actuator-delay {delay:g}: its Pade approximant of order {order} misses the "
            f"delay's phase by {pade_phase_error(delay, order, hop):.3g} degrees at the "
            f"car's wheel-hop frequency ({hop:.3g} Hz), so the loop would be the "
            f"approximant's, not the delay's; give a delay of at most {longest[order]:.3g} s "
            f"({longest[10]:.3g} s with --pade-order 10)")
    return {"bandwidth": bw, "delay": delay, "pade_order": order}


def add_dask(parser):
    """``--workers N`` (a local Dask cluster) or ``--scheduler ADDRESS`` (a running one),
    mutually exclusive; checked by :func:`check_dask`, opened by
    :func:`design.sweep.run.dask_client`.

    Parameters
    ----------
    parser : argparse.ArgumentParser or argument group
    """
    d = parser.add_mutually_exclusive_group()
    d.add_argument("--workers", type=positive_int, default=None,
                   help="run on a local Dask cluster of this many worker processes")
    d.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on the Dask scheduler at ADDRESS (e.g. tcp://host:8786)")


def check_dask(args):
    """UsageError for too many ``--workers`` or a ``--scheduler`` that is not a Dask
    scheduler answering within 3 s (:func:`design.sweep.run.check_scheduler`); True
    when the run goes to Dask.

    Parameters
    ----------
    args : argparse.Namespace
        With ``workers`` and ``scheduler`` (:func:`add_dask`).
    """
    from design.sweep.run import check_scheduler
    if args.workers is not None:
        check_count(args.workers, max_workers(), f"--workers (this machine has "
                    f"{os.cpu_count()} CPUs)", "use fewer, or --scheduler of a cluster")
    if args.scheduler is not None:
        try:
            check_scheduler(args.scheduler)
        except ConnectionError as exc:
            raise UsageError(f"--scheduler {exc}; start one (dask scheduler) or use "
                             "--workers N") from None
        except ValueError as exc:
            raise UsageError(f"--scheduler {exc}") from None
    return args.workers is not None or args.scheduler is not None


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
