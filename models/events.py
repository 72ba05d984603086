r"""Discrete road events: speed humps, cosine bumps, potholes, kerbs, at a speed.

An event is an elevation :math:`h(x)` over a distance :math:`x` from its
start, driven over at speed :math:`v` (:math:`x = v (t - t_0)`). The shapes:

* :class:`SpeedHump`: the round-top (parabolic) road hump of the Institute of
  Transportation Engineers' *Guidelines for the Design and Application of
  Speed Humps* (ITE, 1993, updated 2007): 12 ft (3.66 m) long, 3 to 3.5 in
  (76-89 mm) high, :math:`h(x) = H\,[1 - (2x/L - 1)^2]`; UK practice (Highways
  (Road Humps) Regulations 1999) allows 25-100 mm and at least 900 mm;
* :class:`CosineBump`: :math:`h(x) = \frac{H}{2}(1 - \cos 2\pi x/L)` (the
  haversine bump of the ride-dynamics literature; no standard shape);
* :class:`Pothole`: a rectangular hole of depth :math:`D` and length
  :math:`L` with vertical edges (no standard shape);
* :class:`Kerb`: a step of height :math:`H` (negative: down a kerb).

The tyre envelope. A tyre does not follow a vertical edge: its contact with
a short obstacle is spread along its circumference. The effective profile
is taken as that of a rigid wheel of radius :math:`R` rolling on the road
(its centre traces the upper envelope of circles of radius :math:`R` about
the road points, minus :math:`R`),

.. math::

    h_e(x) = \max_{|s| \le R} \big[h(x + s) + \sqrt{R^2 - s^2}\big] - R,

the simplest enveloping filter (a real tyre, being flexible, smooths more):
it turns a kerb into a circular ramp of length :math:`\sqrt{2 R H - H^2}`
and limits a pothole's depth to what the wheel reaches,
:math:`R - \sqrt{R^2 - L^2/4}`. It is exact on the grid (the maximum over
the profile's points within :math:`R`, on a spacing at most
:data:`ENVELOPE_SPACING`). An event at least as tall as the tyre radius
cannot be rolled over (the wheel meets the edge at or above its axle) and is
refused.

Hold. The enveloped profile is continuous (a kink at a kerb's foot), so a
first-order hold of the samples follows it to the grid's accuracy; without
the envelope (``tyre_radius=None``) a kerb is a discontinuity placed on the
grid, which only the zero-order hold carries exactly (the value jumps at the
sample; a first-order hold would ramp it over one sample).

:func:`event_profile` samples events on a time grid (a
:class:`models.road.RoadProfile`), :func:`superpose` adds one to a random
road.
"""

from dataclasses import dataclass
import math

import numpy as np

from .parameters import FINITE, NONNEGATIVE, POSITIVE
from .road import RoadProfile, time_grid

__all__ = ["SpeedHump", "CosineBump", "Pothole", "Kerb", "EVENTS", "event_profile",
           "envelope", "superpose", "TYRE_RADIUS", "ENVELOPE_SPACING"]

TYRE_RADIUS = 0.3
"""Default loaded radius of the rigid-wheel envelope, m (a 205/55 R16 tyre: 0.30 m)."""

ENVELOPE_SPACING = 0.005
"""Largest spacing of the points on which the envelope is taken, m."""


@dataclass(frozen=True)
class _Event:
    """Base: ``height`` (m) over ``length`` (m); :meth:`elevation` of the distance."""

    def __post_init__(self):
        own = type(self).__name__
        for name in self._positive:
            object.__setattr__(self, name, POSITIVE.check(f"{own}.{name}", getattr(self, name)))

    _positive = ("height", "length")

    @property
    def extent(self):
        """The distance over which it differs from its start level, m."""
        return self.length

    def elevation(self, x):
        """The elevation at distances ``x`` from the event's start, m.

        Parameters
        ----------
        x : array_like
            Distance, m (outside ``[0, extent]`` the level before or after).
        """
        u = np.asarray(x, float) / self.length  # a bump: height times its shape on (0, 1)
        return np.where((u > 0) & (u < 1), self.height * self._shape(np.clip(u, 0, 1)), 0.0)

    @property
    def peak(self):
        """The largest excursion from the level before the event, m."""
        return self.height

    @property
    def edges(self):
        """Distances where the elevation jumps (vertical edges), m."""
        return ()


@dataclass(frozen=True)
class SpeedHump(_Event):
    """The ITE round-top (parabolic) hump (module docstring).

    Attributes
    ----------
    height : float
        m (default 0.08: 3.15 in, ITE's 3-3.5 in).
    length : float
        m (default 3.66: 12 ft).
    """

    height: float = 0.08
    length: float = 3.66

    @staticmethod
    def _shape(u):
        return 1 - (2 * u - 1) ** 2


@dataclass(frozen=True)
class CosineBump(_Event):
    """A cosine (haversine) bump (module docstring).

    Attributes
    ----------
    height : float
        m (default 0.05).
    length : float
        m (default 1.0).
    """

    height: float = 0.05
    length: float = 1.0

    @staticmethod
    def _shape(u):
        return (1 - np.cos(2 * np.pi * u)) / 2


@dataclass(frozen=True)
class Pothole(_Event):
    """A rectangular pothole with vertical edges (module docstring).

    Attributes
    ----------
    depth : float
        m (default 0.05).
    length : float
        m, along the track (default 0.5).
    """

    depth: float = 0.05
    length: float = 0.5

    _positive = ("depth", "length")

    @property
    def height(self):
        """The depth, m (its largest excursion)."""
        return self.depth

    @property
    def edges(self):
        """The near and far edges, m."""
        return (0.0, self.length)

    def elevation(self, x):
        """The elevation at distances ``x`` from the hole's near edge, m.

        Parameters
        ----------
        x : array_like
            Distance, m.
        """
        x = np.asarray(x, float)
        return np.where((x >= 0) & (x < self.length), -self.depth, 0.0)


@dataclass(frozen=True)
class Kerb(_Event):
    """A kerb: a step of ``height`` (negative: down a kerb) at the start.

    Attributes
    ----------
    height : float
        m, non-zero (default 0.1).
    """

    height: float = 0.1

    def __post_init__(self):
        h = FINITE.check("Kerb.height", self.height)
        if h == 0:
            raise ValueError("Kerb.height = 0 is no kerb: give a step height, m (negative: "
                             "down)")
        object.__setattr__(self, "height", h)

    @property
    def length(self):
        """0: a step has no length."""
        return 0.0

    @property
    def peak(self):
        """The step's size, m."""
        return abs(self.height)

    @property
    def edges(self):
        """The kerb's edge, m."""
        return (0.0,)

    def elevation(self, x):
        """The elevation at distances ``x`` from the kerb, m.

        Parameters
        ----------
        x : array_like
            Distance, m.
        """
        return np.where(np.asarray(x, float) >= 0, self.height, 0.0)


EVENTS = {"hump": SpeedHump, "cosine": CosineBump, "pothole": Pothole, "kerb": Kerb}
"""The event shapes by name."""


def envelope(x, h, radius, corners=()):
    """The rigid-wheel envelope of a profile sampled at constant spacing (module docstring).

    Parameters
    ----------
    x : array_like
        Distances, m, increasing at a constant spacing.
    h : array_like
        Elevations there, m.
    radius : float
        Wheel radius, m (> 0).
    corners : sequence of (float, float)
        Points ``(distance, elevation)`` off the grid that the wheel can rest
        on (the upper corner of a vertical edge), so that an edge between two
        grid points is met exactly.

    Returns
    -------
    numpy.ndarray
        :math:`h_e` at ``x``: the road beyond the ends is taken level.
    """
    x, h = np.asarray(x, float), np.asarray(h, float)
    dx = x[1] - x[0]
    m = int(math.floor(radius / dx))
    s = dx * np.arange(-m, m + 1)
    lift = np.sqrt(np.maximum(radius ** 2 - s ** 2, 0.0)) - radius
    padded = np.concatenate([np.full(m, h[0]), h, np.full(m, h[-1])])
    out = np.full(h.size, -np.inf)
    for j, d in enumerate(lift):  # max over the disc's footprint, one offset at a time
        np.maximum(out, padded[j:j + h.size] + d, out=out)
    for c, hc in corners:
        near = np.abs(x - c) <= radius
        np.maximum(out, np.where(near, hc + np.sqrt(np.maximum(
            radius ** 2 - (x - c) ** 2, 0.0)) - radius, -np.inf), out=out)
    return out


def _check_events(events, radius):
    if isinstance(events, _Event):
        events = [(0.0, events)]
    out = []
    for item in events:
        try:
            at, ev = item
        except (TypeError, ValueError):
            raise ValueError(f"event {item!r}: give (distance in m, event) pairs") from None
        if not isinstance(ev, _Event):
            raise ValueError(f"event {ev!r}: give a SpeedHump, CosineBump, Pothole or Kerb")
        at = NONNEGATIVE.check("event distance", at)
        if radius is not None and ev.peak >= radius:
            raise ValueError(f"{type(ev).__name__} of {ev.peak:g} m at {at:g} m: the tyre "
                             f"(radius {radius:g} m) cannot follow an event as tall as its "
                             "radius (it meets the edge at its axle): lower it or give the "
                             "tyre radius")
        out.append((at, ev))
    return out


def event_profile(events, speed, dt, horizon, start=0.5, tyre_radius=TYRE_RADIUS):
    """Events on a level road, driven at ``speed`` and sampled every ``dt``.

    Parameters
    ----------
    events : event or sequence of (float, event)
        One event (at distance 0), or ``(distance, event)`` pairs (m from the
        first event's reference, >= 0; their elevations add).
    speed : float
        Vehicle speed, m/s (> 0).
    dt, horizon : float
        Sample time and simulated time, s (:func:`models.road.time_grid`).
    start : float
        Time at which the wheel reaches distance 0, s (>= 0; the car rests
        before).
    tyre_radius : float or None
        Radius of the rigid-wheel envelope, m; None: the tyre follows the
        profile point by point (a kerb is then a step: use the zero-order
        hold).

    Returns
    -------
    models.road.RoadProfile

    Raises
    ------
    ValueError
        A bad event, speed or grid, an event as tall as the tyre radius, or
        an event that the horizon does not reach.
    """
    v = POSITIVE.check("event_profile: speed", speed)
    start = NONNEGATIVE.check("event_profile: start", start)
    if tyre_radius is not None:
        tyre_radius = POSITIVE.check("event_profile: tyre_radius", tyre_radius)
    events = _check_events(events, tyre_radius)
    t = time_grid(dt, horizon)
    x = v * (t - start)
    last = max(at for at, _ in events)
    if x[-1] < last:
        raise ValueError(f"event_profile: the last event at {last:g} m is reached at "
                         f"{start + last / v:g} s, beyond the horizon {horizon:g} s")
    if tyre_radius is None:
        return RoadProfile(sum(ev.elevation(x - at) for at, ev in events), dt)
    step = min(v * dt, ENVELOPE_SPACING)  # a fine grid, the envelope, back to the samples
    r = tyre_radius
    fine = np.arange(x[0] - r, x[-1] + r + step / 2, step)
    total = lambda d: sum(ev.elevation(d - at) for at, ev in events)
    edges = np.array([at + e for at, ev in events for e in ev.edges])
    eps = 1e-9 * max(1.0, float(np.abs(edges).max(initial=0.0)))
    corners = [(e, max(float(total(e - eps)), float(total(e + eps)))) for e in edges]
    values = np.interp(x, fine, envelope(fine, total(fine), r))
    if corners:  # the edges met exactly at the samples themselves
        values = np.maximum(values, envelope(x, np.full(x.size, -np.inf), r, corners))
    return RoadProfile(values, dt)


def superpose(road, profile):
    """A random road with an event on it: the elevations added sample by sample.

    Parameters
    ----------
    road, profile : models.road.RoadProfile
        On the same grid (``dt`` and samples).

    Returns
    -------
    models.road.RoadProfile
    """
    if not (isinstance(road, RoadProfile) and isinstance(profile, RoadProfile)):
        raise ValueError("superpose: give two RoadProfiles")
    if road.dt != profile.dt or road.samples != profile.samples:
        raise ValueError(f"superpose: grids differ ({road.samples} samples of {road.dt:g} s "
                         f"and {profile.samples} of {profile.dt:g} s): sample both alike")
    return RoadProfile(road.values + profile.values, road.dt)
