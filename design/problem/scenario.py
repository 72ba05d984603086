"""One road scenario: what a design problem, a sweep and a study drive the car over.

A :class:`Scenario` is a frozen, validated, picklable value: the road kind
(``"random"``, ISO 8608 class, speed and filter corner ``f0``, one profile per
seed; or ``"step"``, height and time), the grid (``horizon``, ``dt``) and the
RMS ``window``. :meth:`Scenario.profiles` samples its road profiles
(:class:`models.road.RoadProfile`, one per seed), :meth:`Scenario.per_seed`
splits it into one-seed scenarios (the unit of a sweep), and
:meth:`Scenario.columns` gives the fields a sweep writes per row. The paper's
two scenarios are :data:`design.paper.RANDOM` and :data:`design.paper.STEP`.

The road fields default to those of :class:`models.road.RandomRoad` and
:class:`models.road.StepRoad`. Fields a road kind does not use (the random-road
fields for a step, the step fields and seeds for a random road) are kept as
given and ignored.
"""

from dataclasses import dataclass, fields

import numpy as np

from design.problem.box import is_integer
from models.parameters import is_real
from models.road import RandomRoad, StepRoad, time_grid

__all__ = ["Scenario", "ROADS", "DEFAULT_HORIZON", "road_series"]

ROADS = ("random", "step")
"""Road kinds of a scenario."""

DEFAULT_HORIZON = {"random": 20.0, "step": 10.0}
"""Simulated time by road kind when ``horizon`` is not given, s."""


@dataclass(frozen=True)
class Scenario:
    """A road scenario: road, grid, seeds and RMS window.

    Attributes
    ----------
    road : {"random", "step"}
    road_class : str
        ISO 8608 class 'A'-'H' (random road; stored upper-case).
    speed : float
        Vehicle speed, m/s (random road).
    f0 : float
        Road filter corner frequency, Hz (random road, eq. 10; 0: the pure
        :math:`n^{-2}` spectrum).
    seeds : tuple of int
        Seeds of the road realisations, integers >= 0, at least one (random
        road; a problem averages the cost over them). An int is taken as a
        one-seed tuple.
    horizon : float
        Simulated time, s; a multiple of ``dt`` (default by road,
        :data:`DEFAULT_HORIZON`).
    dt : float
        Road sample time, s.
    height, step_time : float
        Step height (m) and time (s) (step road).
    window : (float, float), optional
        RMS window ``(start, end)``, s (the whole horizon by default).
    start : {"stationary", "rest"}, optional
        Where a simulation starts (:mod:`design.evaluate.start`): from a
        sample of the stationary distribution (the default on a random road)
        or at rest (the default, and the only start, of a step).

    Raises
    ------
    ValueError
        For a field that breaks its rule, naming it.
    """

    road: str = "random"
    road_class: str = RandomRoad.road_class
    speed: float = RandomRoad.speed
    f0: float = RandomRoad.f0
    seeds: tuple = (1,)
    horizon: float = None
    dt: float = 1e-3
    height: float = StepRoad.height
    step_time: float = StepRoad.time
    window: tuple = None
    start: str = None

    def __post_init__(self):
        if self.road not in ROADS:
            raise ValueError(f"Scenario.road = {self.road!r}: choose 'random' or 'step'")
        seeds = (self.seeds,) if is_integer(self.seeds) else self.seeds
        try:
            seeds = tuple(seeds)
        except TypeError:
            raise ValueError(f"Scenario.seeds = {self.seeds!r}: give a tuple of integers "
                             ">= 0") from None
        horizon = DEFAULT_HORIZON.get(self.road) if self.horizon is None else self.horizon
        if len(seeds) > 1 and is_real(horizon) and is_real(self.dt) \
                and np.isfinite([horizon, self.dt]).all() and self.dt > 0:  # before any
            # work per seed (one seed: the one simulation's own limit, time_grid, below)
            from design.evaluate.sizes import MAX_ROAD_SAMPLES, check_size
            check_size(len(seeds) * (round(horizon / self.dt) + 1), MAX_ROAD_SAMPLES,
                       f"road samples of {len(seeds)} seed(s) x {horizon:g} s at "
                       f"dt = {self.dt:g} s (the profiles are held at once)",
                       "fewer road seeds or a shorter horizon")
        if not seeds or not all(is_integer(s) and s >= 0 for s in seeds):
            raise ValueError(f"Scenario.seeds = {self.seeds!r}: give at least one seed, "
                             "each an integer >= 0")
        rr = RandomRoad(self.road_class, self.speed, f0=self.f0)  # validates
        sr = StepRoad(self.height, self.step_time)
        horizon = DEFAULT_HORIZON[self.road] if self.horizon is None else self.horizon
        if not is_real(horizon) or not is_real(self.dt):
            raise ValueError(f"Scenario: horizon = {horizon!r} and dt = {self.dt!r} "
                             "must be numbers, s")
        set_ = lambda k, v: object.__setattr__(self, k, v)
        set_("road_class", rr.road_class)
        set_("speed", rr.speed)
        set_("f0", rr.f0)
        set_("seeds", tuple(int(s) for s in seeds))
        set_("height", sr.height)
        set_("step_time", sr.time)
        set_("horizon", float(horizon))
        set_("dt", float(self.dt))
        start = ("stationary" if self.road == "random" else "rest") if self.start is None \
            else self.start
        if start not in ("stationary", "rest"):
            raise ValueError(f"Scenario.start = {self.start!r}: choose 'stationary' or 'rest'")
        if start == "stationary" and self.road != "random":
            raise ValueError("Scenario.start = 'stationary' needs a random road: a step "
                             "starts at rest")
        set_("start", start)
        time_grid(self.dt, self.horizon)  # horizon a multiple of dt, both > 0
        if len(set(self.seeds)) < len(self.seeds):  # a repeated seed would count twice
            raise ValueError(f"Scenario.seeds = {self.seeds!r}: seed(s) "
                             f"{sorted({s for s in self.seeds if self.seeds.count(s) > 1})} "
                             "repeated; each realisation counts once, give distinct seeds")
        if self.road == "step":
            sr.profile(self.dt, self.horizon)  # step time on the grid, within the horizon
        if self.window is not None:
            try:
                t0, t1 = (float(t) for t in self.window)
            except (TypeError, ValueError):
                raise ValueError(f"Scenario.window = {self.window!r}: give (start, end) "
                                 "in s") from None
            if not (0 <= t0 < t1 <= self.horizon * (1 + 1e-12)):
                raise ValueError(f"Scenario.window = ({t0:g}, {t1:g}) s: it needs 0 <= start "
                                 f"< end <= horizon = {self.horizon:g} s")
            set_("window", (t0, t1))

    # ------------------------------------------------------------------ values

    def replace(self, **changes):
        """A copy with some fields changed (validated again).

        Parameters
        ----------
        **changes
            Field values; ``seed=s`` is short for ``seeds=(s,)``; a new ``road``
            takes its default ``start`` unless one is given.
        """
        if "seed" in changes:
            if "seeds" in changes:
                raise ValueError("Scenario.replace: give seed or seeds, not both")
            changes["seeds"] = (changes.pop("seed"),)
        unknown = sorted(set(changes) - set(Scenario.names()))
        if unknown:
            raise ValueError(f"Scenario: unknown field(s) {', '.join(unknown)}; choose "
                             f"from {', '.join(Scenario.names())}")
        if "road" in changes and "start" not in changes:  # the new road's default start
            changes["start"] = None
        return self._copy(**changes)

    def _copy(self, **changes):
        return Scenario(**{**{k: getattr(self, k) for k in Scenario.names()}, **changes})

    @classmethod
    def names(cls):
        """Field names in declaration order."""
        return tuple(f.name for f in fields(cls))

    @property
    def seed(self):
        """The seed of a one-seed scenario.

        Raises
        ------
        ValueError
            If the scenario has several seeds (use :meth:`per_seed`).
        """
        if len(self.seeds) != 1:
            raise ValueError(f"this scenario has {len(self.seeds)} seeds {self.seeds}: "
                             "split it with per_seed()")
        return self.seeds[0]

    def per_seed(self):
        """One-seed scenarios, one per seed, in order (a step scenario: itself)."""
        if self.road == "step":
            return [self._copy()]
        return [self._copy(seeds=(s,)) for s in self.seeds]

    COLUMNS = ("road", "road_class", "speed", "f0", "seed", "horizon", "dt", "height",
               "step_time", "start")
    """The scenario columns of a sweep row (a one-seed scenario)."""

    def columns(self):
        """``{column: value}`` for a sweep row, in :attr:`COLUMNS` order.

        The window, when set, adds ``window_start`` and ``window_end``.
        """
        out = {k: getattr(self, k) for k in self.COLUMNS}
        if self.window is not None:
            out["window_start"], out["window_end"] = self.window
        return out

    @property
    def label(self):
        """Short description, e.g. ``random D 20 m/s seed 1``."""
        if self.road == "step":
            return f"step {self.height:g} m at {self.step_time:g} s"
        f0 = f" f0 {self.f0:g} Hz" if self.f0 else ""
        seeds = (f"seed {self.seeds[0]}" if len(self.seeds) == 1
                 else "seeds " + ",".join(str(s) for s in self.seeds))
        return f"random {self.road_class} {self.speed:g} m/s{f0} {seeds}"

    # -------------------------------------------------------------------- roads

    def road_model(self):
        """The road: :class:`~models.road.RandomRoad` or :class:`~models.road.StepRoad`."""
        if self.road == "random":
            return RandomRoad(self.road_class, self.speed, f0=self.f0)
        return StepRoad(self.height, self.step_time)

    def profiles(self):
        """Road profiles: one :class:`~models.road.RoadProfile` per seed (step: one).

        Each random profile is drawn from ``numpy.random.default_rng(seed)``.
        """
        road = self.road_model()
        if self.road == "step":
            return [road.sample(self.dt, self.horizon)]
        return [road.sample(self.dt, self.horizon, np.random.default_rng(s))
                for s in self.seeds]


def road_series(base, seed_counts=(), speeds=(), classes=(), n_seeds=1, cutoff=0.0):
    """Series of random-road scenarios around a base road, each point a named scenario.

    Parameters
    ----------
    base : Scenario
        The base random road (class, speed, f0, horizon, dt).
    seed_counts : sequence of int
        Series ``seeds``: the base road with the seeds 1..k, for every k.
    speeds : sequence of float
        Series ``speed``: the base road at every speed v, m/s.
    classes : sequence of str
        Series ``class``: the base road of every ISO 8608 class.
    n_seeds : int
        Seeds 1..``n_seeds`` of every point of the speed and class series.
    cutoff : float
        Series ``speed_cutoff`` (when > 0): the speeds of ``speeds`` with the
        road's corner at the fixed spatial frequency ``cutoff`` (cycles/m),
        ``f0 = cutoff * v`` (Hz).

    Returns
    -------
    list of (str, Scenario)
        ``(series, scenario)`` in the order seeds, speed, speed_cutoff, class.
    """
    seeds = lambda k: tuple(range(1, k + 1))
    points = [("seeds", base.replace(seeds=seeds(k))) for k in seed_counts]
    points += [("speed", base.replace(speed=v, seeds=seeds(n_seeds))) for v in speeds]
    if cutoff > 0:
        points += [("speed_cutoff", base.replace(speed=v, f0=cutoff * v, seeds=seeds(n_seeds)))
                   for v in speeds]
    return points + [("class", base.replace(road_class=c, seeds=seeds(n_seeds)))
                     for c in classes]
