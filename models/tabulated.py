r"""Tabulated strut elements: damper force-velocity curves, spring curves, end stops.

A damper supplier sells a force-velocity curve, asymmetric between bump and
rebound and digressive at high speed; a spring maker a force-deflection
curve; a strut has bump and rebound stops with an engagement gap. These laws
are the elements of the network text form (:func:`tabulate` gives a ``c``
element of a :mod:`models.network` a :class:`DamperCurve`, a ``k`` element a
:class:`SpringCurve` or :class:`Stops`: :class:`Tabulated`) and of
:func:`tabulated_car`, the passive quarter car with a tabulated strut.

Sign convention
    The relative quantity is that of the network, wheel minus body:
    :math:`z = x_u - x_s` (the ``travel`` output) for springs and stops,
    :math:`z = \dot x_u - \dot x_s` for dampers, positive in **bump**
    (compression), negative in **rebound** (extension); the force is the one
    on the body, + up, so a law :math:`F(z)` is increasing and passes
    through zero. Positions are measured from the static (design) position:
    the spring carries the static load there (its preload), so
    :math:`F(0) = 0` for every law.

The smoothed piecewise-linear law
    Knots :math:`0 < t_1 < \dots < t_{n-1}` (bump) cut the bump side into
    :math:`n` segments of slopes :math:`b_1 \dots b_n` (N s/m or N/m), the
    last one extended beyond the last knot; the rebound side likewise
    (knots :math:`u_i`, slopes :math:`r_i`). With :math:`\rho` the C2 smooth
    ramp of width :math:`\delta` (:func:`models.hydropneumatic.smooth_ramp`:
    exactly :math:`\max(z, 0)` outside :math:`|z| < \delta`),

    .. math::

        F(z) = r_1 z + (b_1 - r_1)\,[\rho(z) - \rho(0)]
               + \sum_i (b_{i+1} - b_i)\,\rho(z - t_i)
               - \sum_i (r_{i+1} - r_i)\,\rho(-z - u_i),

    with :math:`\rho(0) = 3\delta/16`, so that :math:`F(0) = 0` exactly (the
    car rests at :math:`x = 0`). Inside a band the slope moves continuously
    from one segment's to the next; outside the bands the curve is the
    polyline through the knots shifted by :math:`-(b_1 - r_1)\,3\delta/16`
    (5.6 N for a bump/rebound step of 3000 N s/m at the default 0.01 m/s). Its
    slope :math:`F'(z)` is a convex combination of the segment slopes at every
    :math:`z` (the ramps' slopes :math:`\rho' \in [0, 1]` are ordered along
    the sorted knots), so **every positive set of slopes gives a monotone
    curve**: the slopes are the design variables, monotone by construction.
    A symmetric law (``rebound=None``) mirrors the bump side with one set of
    slopes. Equal slopes make every difference zero, so a linear law is
    :math:`F = s_1 z` exactly (the linear passive car to the bit).

    Why not a monotone cubic (Fritsch-Carlson)? Its knot slopes are clipped
    by min/max rules, so the curve is not differentiable with respect to the
    knot forces where a limiter switches (IPOPT's derivatives jump), it is
    only C1 in :math:`z` (the Jacobian of the dynamics jumps at knots), and it
    is monotone only after the clipping, not for any design. The smoothed
    polyline is C2 in :math:`z`, linear (so smooth) in the slopes, and
    monotone for every design in the box; it passes within
    :math:`3 \delta |\Delta s| / 16` of each knot (the ramp's value at its
    centre; 1.9 N for a 1000 N s/m change at the default 0.01 m/s) plus the
    shift above.

End stops
    A bump stop engages at travel :math:`g_b` (its gap, > 0) with the
    progressive force :math:`F = k p + q p^2` of its penetration
    :math:`p = \rho(z - g_b)` (tangent stiffness :math:`k + 2 q p`); a rebound
    stop at :math:`z = -g_r` pulls the body down by the same law of
    :math:`p = \rho(-z - g_r)`. The gap must exceed :math:`2 \delta`, so the
    static position is free of the stops (they change nothing there).

Default values are ours (typical of a passenger-car corner, not a published
strut): velocity width 0.01 m/s, deflection width 1 mm; stops
:data:`STOP_DEFAULTS`.
"""

from dataclasses import dataclass, field, replace
import math

import casadi as ca
import numpy as np

from .hydropneumatic import smooth_ramp
from .network import Element, network_model, parse
from .parameters import NONNEGATIVE, POSITIVE, Rule, is_real

__all__ = ["DamperCurve", "SpringCurve", "Stop", "Stops", "Tabulated", "tabulate",
           "tabulated_car", "STOP_DEFAULTS", "LAWS"]


def _numbers(owner, name, values, rule=">0"):
    """``values`` as a tuple of floats, each finite and (rule) > 0 or >= 0."""
    try:
        out = tuple(values)
    except TypeError:
        raise ValueError(f"{owner}.{name} = {values!r}: give a sequence of numbers") from None
    for v in out:
        ok = is_real(v) and math.isfinite(v) and (v > 0 if rule == ">0" else v >= 0)
        if not ok:
            raise ValueError(f"{owner}.{name} = {values!r}: every entry must be a finite "
                             f"number {'> 0' if rule == '>0' else '>= 0'} (got {v!r})")
    return tuple(float(v) for v in out)


@dataclass(frozen=True)
class _Curve:
    """A smoothed piecewise-linear law (base of :class:`DamperCurve` and :class:`SpringCurve`)."""

    bump_knots: tuple = ()
    bump_slopes: tuple = None
    rebound_knots: tuple = None
    rebound_slopes: tuple = None
    width: float = None

    KIND = None
    QUANTITY = None     # "velocity" or "deflection"
    UNIT = None         # of z
    SLOPE_UNIT = None
    DEFAULT_SLOPE = None
    DEFAULT_WIDTH = None

    def __post_init__(self):
        own = type(self).__name__
        width = self.DEFAULT_WIDTH if self.width is None else self.width
        if not (is_real(width) and math.isfinite(width) and width > 0):
            raise ValueError(f"{own}.width = {self.width!r}: the smoothing width must be a "
                             f"finite number > 0, {self.UNIT}")
        object.__setattr__(self, "width", float(width))
        slopes = (self.DEFAULT_SLOPE,) if self.bump_slopes is None else self.bump_slopes
        sides = [("bump", self.bump_knots, slopes)]
        if (self.rebound_knots is None) != (self.rebound_slopes is None):
            raise ValueError(f"{own}: give both rebound_knots and rebound_slopes (an "
                             "asymmetric law) or neither (a symmetric one)")
        if self.rebound_knots is not None:
            sides.append(("rebound", self.rebound_knots, self.rebound_slopes))
        for side, knots, slopes in sides:
            knots = _numbers(own, f"{side}_knots", knots)
            slopes = _numbers(own, f"{side}_slopes", slopes)
            if len(slopes) != len(knots) + 1:
                raise ValueError(f"{own}: {len(knots)} {side} knot(s) cut the {side} side "
                                 f"into {len(knots) + 1} segments, but {len(slopes)} slope(s) "
                                 "were given")
            edges = (0.0,) + knots
            for a, b in zip(edges, edges[1:]):
                if not b - a >= 2 * self.width:
                    raise ValueError(
                        f"{own}: {side} knots {knots} {self.UNIT} must increase from 0 by at "
                        f"least twice the smoothing width ({2 * self.width:g} {self.UNIT}; "
                        f"{a:g} to {b:g} is closer): merge them or narrow the width")
            object.__setattr__(self, f"{side}_knots", knots)
            object.__setattr__(self, f"{side}_slopes", slopes)

    # ---------------------------------------------------------------- structure
    @property
    def symmetric(self):
        """True when rebound mirrors bump (one set of slopes)."""
        return self.rebound_knots is None

    @property
    def linear(self):
        """True for one slope (symmetric, no knot): the force is ``slope * z``."""
        return self.symmetric and not self.bump_knots

    @property
    def suffixes(self):
        """Parameter suffixes in order: ``1, 2, ...`` (symmetric) or ``b1, ..., r1, ...``."""
        if self.symmetric:
            return tuple(str(i + 1) for i in range(len(self.bump_slopes)))
        return (tuple(f"b{i + 1}" for i in range(len(self.bump_slopes)))
                + tuple(f"r{i + 1}" for i in range(len(self.rebound_slopes))))

    def defaults(self):
        """``{suffix: slope}`` of this law."""
        return dict(zip(self.suffixes, self.bump_slopes + (() if self.symmetric
                                                           else self.rebound_slopes)))

    def rules(self):
        """``{suffix: Rule}``: every slope finite and > 0 (monotone by construction)."""
        return {s: Rule(hint=f"a {self.KIND} slope, {self.SLOPE_UNIT}; > 0 keeps the curve "
                             "monotone") for s in self.suffixes}

    def with_values(self, values):
        """The same knots with other slopes.

        Parameters
        ----------
        values : mapping
            ``{suffix: slope}``; a suffix left out keeps its slope.
        """
        v = {**self.defaults(), **dict(values)}
        n = len(self.bump_slopes)
        if self.symmetric:
            return replace(self, bump_slopes=tuple(v[s] for s in self.suffixes))
        return replace(self, bump_slopes=tuple(v[s] for s in self.suffixes[:n]),
                       rebound_slopes=tuple(v[s] for s in self.suffixes[n:]))

    def _sides(self, values):
        """Bump and rebound ``(knots, slopes)`` with slopes from ``values`` (suffix -> value)."""
        get = [values[s] for s in self.suffixes]
        n = len(self.bump_slopes)
        bump = (self.bump_knots, get[:n])
        return bump, (bump if self.symmetric else (self.rebound_knots, get[n:]))

    # ------------------------------------------------------------------- values
    def force(self, z, values=None):
        """The force of relative quantity ``z`` (CasADi symbolic or numeric).

        Parameters
        ----------
        z : casadi.SX or casadi.MX
            Relative velocity (damper) or deflection (spring), bump positive.
        values : mapping, optional
            ``{suffix: slope}`` (numbers or symbols); default :meth:`defaults`.

        Returns
        -------
        casadi expression
            The force on the body, N.
        """
        values = self.defaults() if values is None else values
        (tb, b), (tr, r) = self._sides(values)
        rho = lambda e: smooth_ramp(e, self.width)
        if self.symmetric:  # the mirrored knots: odd in z
            f = b[0] * z
            for t, lo, hi in zip(tb, b, b[1:]):
                f = f + (hi - lo) * (rho(z - t) - rho(-z - t))
            return f
        f = r[0] * z + (b[0] - r[0]) * (rho(z) - 3 * self.width / 16)  # F(0) = 0
        for t, lo, hi in zip(tb, b, b[1:]):
            f = f + (hi - lo) * rho(z - t)
        for t, lo, hi in zip(tr, r, r[1:]):
            f = f - (hi - lo) * rho(-z - t)
        return f

    def tangent(self, values=None):
        """Slope at ``z = 0`` (the linearisation): ``s1``, or ``(b1 + r1) / 2``.

        Parameters
        ----------
        values : mapping, optional
            ``{suffix: slope}`` (numbers or symbols); default :meth:`defaults`.
        """
        values = self.defaults() if values is None else values
        (_, b), (_, r) = self._sides(values)
        return b[0] if self.symmetric else (b[0] + r[0]) / 2

    def __call__(self, z, values=None):
        """The force at numeric ``z`` (numpy array in, array out).

        Parameters
        ----------
        z : array_like
            Relative velocity (m/s) or deflection (m).
        values : mapping, optional
            ``{suffix: slope}`` numbers; default :meth:`defaults`.
        """
        zs = ca.SX.sym("z")
        f = ca.Function("law", [zs], [self.force(zs, values)])
        z = np.asarray(z, float)
        return np.array(f.map(max(z.size, 1))(z.reshape(1, -1)).full()).reshape(z.shape)

    def polyline(self, values=None, extent=None):
        """The knots as a table: ``(z, F)`` of the unsmoothed polyline.

        Parameters
        ----------
        values : mapping, optional
            ``{suffix: slope}`` numbers; default :meth:`defaults`.
        extent : float, optional
            The outermost ``|z|`` (default: 1.5 times the last knot, or 1 m/s
            / 0.1 m for a law without knots).

        Returns
        -------
        z, F : numpy.ndarray
            Increasing ``z`` from ``-extent`` to ``extent`` through 0.
        """
        values = self.defaults() if values is None else values
        (tb, b), (tr, r) = self._sides(values)
        last = max(tb + tr, default=0.0)
        extent = (1.5 * last if last else (1.0 if self.QUANTITY == "velocity" else 0.1)) \
            if extent is None else float(extent)

        def side(knots, slopes):
            z, f, out = 0.0, 0.0, [(0.0, 0.0)]
            for t, s in zip(list(knots) + [extent], slopes):
                t = min(t, extent)
                f, z = f + float(s) * (t - z), t
                out.append((z, f))
            return out

        up = side(tb, b)
        down = [(-z, -f) for z, f in side(tr, r)][1:]
        pts = sorted(set(down + up))
        return np.array([p[0] for p in pts]), np.array([p[1] for p in pts])

    @classmethod
    def linear_law(cls, slope, width=None):
        """The linear symmetric law ``F = slope * z``.

        Parameters
        ----------
        slope : float
            N s/m (damper) or N/m (spring), > 0.
        width : float, optional
            Smoothing width (unused by a linear law; kept for its knots).
        """
        return cls((), (slope,), width=width)

    @classmethod
    def from_table(cls, z, force, width=None):
        """The law through a supplier's table of points.

        Parameters
        ----------
        z : sequence of float
            Velocities (m/s, damper) or deflections from the design position
            (m, spring), strictly increasing; negative in rebound, positive in
            bump; 0 may be given (its force must then be 0) or is implied.
        force : sequence of float
            The force at each point, N (rebound negative, bump positive).
        width : float, optional
            Smoothing width (the class default when omitted).

        Returns
        -------
        DamperCurve or SpringCurve
            Asymmetric (its rebound side from the negative points): the
            slopes between consecutive points, the last ones extended.

        Raises
        ------
        ValueError
            Unsorted or repeated points, a curve that does not pass through
            zero or is not monotone, a side without a point.
        """
        own = cls.__name__
        z = np.asarray(z, float).ravel()
        f = np.asarray(force, float).ravel()
        if z.size != f.size or z.size < 2 or not (np.all(np.isfinite(z))
                                                  and np.all(np.isfinite(f))):
            raise ValueError(f"{own}.from_table: give as many finite {cls.QUANTITY} points "
                             f"as forces (at least one bump and one rebound point)")
        if not np.all(np.diff(z) > 0):
            i = int(np.argmax(~(np.diff(z) > 0)))
            raise ValueError(f"{own}.from_table: the {cls.QUANTITY} points must increase "
                             f"strictly (point {i + 1}: {z[i + 1]:g} after {z[i]:g} "
                             f"{cls.UNIT}): sort them and drop repeats")
        if np.any(z == 0) and f[z == 0][0] != 0:
            raise ValueError(f"{own}.from_table: the curve must pass through zero (force "
                             f"{f[z == 0][0]:g} N at 0 {cls.UNIT}): forces are measured "
                             "from the design position")
        keep = z != 0
        z, f = np.concatenate([z[keep], [0.0]]), np.concatenate([f[keep], [0.0]])
        order = np.argsort(z)
        z, f = z[order], f[order]
        slopes = np.diff(f) / np.diff(z)
        if not np.all(slopes > 0):
            i = int(np.argmax(~(slopes > 0)))
            raise ValueError(f"{own}.from_table: the curve is not monotone (force {f[i]:g} N "
                             f"at {z[i]:g} {cls.UNIT}, {f[i + 1]:g} N at {z[i + 1]:g} "
                             f"{cls.UNIT}): a {cls.KIND}'s force must rise with its "
                             f"{cls.QUANTITY}")
        zero = int(np.flatnonzero(z == 0)[0])
        if zero == 0 or zero == z.size - 1:
            raise ValueError(f"{own}.from_table: give at least one bump (> 0) and one "
                             f"rebound (< 0) point")
        bump, rebound = slopes[zero:], slopes[:zero][::-1]
        return cls(tuple(z[zero + 1:-1]), tuple(bump), tuple(-z[1:zero][::-1]),
                   tuple(rebound), width=width)


@dataclass(frozen=True)
class DamperCurve(_Curve):
    """A damper's force-velocity curve (smoothed piecewise-linear, module docstring).

    Attributes
    ----------
    bump_knots : tuple of float
        Velocities where the bump slope changes, m/s, increasing from > 0.
    bump_slopes : tuple of float
        Damping of each bump segment, N s/m (> 0; one more than the knots).
    rebound_knots, rebound_slopes : tuple of float, optional
        The same for rebound (speeds as positive numbers); None: symmetric.
    width : float
        Smoothing width of each knot, m/s (default 0.01).

    Examples
    --------
    A digressive, asymmetric curve (rebound three times bump, knee at 0.1 m/s):
    ``DamperCurve((0.1,), (1500, 500), (0.1,), (4500, 1500))``.
    """

    KIND = "damper"
    QUANTITY = "velocity"
    UNIT = "m/s"
    SLOPE_UNIT = "N s/m"
    DEFAULT_SLOPE = 1000.0
    DEFAULT_WIDTH = 0.01

    @classmethod
    def linear(cls, c, width=None):
        """``F = c v``: a linear symmetric damper of ``c`` N s/m.

        Parameters
        ----------
        c : float
            Damping coefficient, N s/m.
        width : float, optional
            Smoothing width, m/s.
        """
        return cls.linear_law(c, width)


@dataclass(frozen=True)
class SpringCurve(_Curve):
    """A spring's force-deflection curve from the design position (module docstring).

    Attributes
    ----------
    bump_knots : tuple of float
        Deflections (compression) where the stiffness changes, m.
    bump_slopes : tuple of float
        Stiffness of each bump segment, N/m (> 0).
    rebound_knots, rebound_slopes : tuple of float, optional
        The same in extension; None: symmetric.
    width : float
        Smoothing width of each knot, m (default 0.001).
    """

    KIND = "spring"
    QUANTITY = "deflection"
    UNIT = "m"
    SLOPE_UNIT = "N/m"
    DEFAULT_SLOPE = 15000.0
    DEFAULT_WIDTH = 1e-3

    @classmethod
    def linear(cls, k, width=None):
        """``F = k z``: a linear spring of ``k`` N/m.

        Parameters
        ----------
        k : float
            Stiffness, N/m.
        width : float, optional
            Smoothing width, m.
        """
        return cls.linear_law(k, width)

    @classmethod
    def from_free_length(cls, deflection, force, static_load, width=None):
        """The curve about the design position from a table measured from free length.

        The design position is where the table's polyline carries
        ``static_load``; the points are shifted to it (deflection and force
        increments), so the spring carries the load at rest.

        Parameters
        ----------
        deflection : sequence of float
            Compression from the free length, m, increasing from 0.
        force : sequence of float
            Spring force at each, N, increasing from 0.
        static_load : float
            The load the spring carries at the design position, N (> 0).
        width : float, optional
            Smoothing width, m.

        Raises
        ------
        ValueError
            A table that does not start at (0, 0), is not monotone, or cannot
            carry the load within its range.
        """
        d = np.asarray(deflection, float).ravel()
        f = np.asarray(force, float).ravel()
        if not (is_real(static_load) and math.isfinite(static_load) and static_load > 0):
            raise ValueError(f"SpringCurve.from_free_length: static_load = {static_load!r} "
                             "must be a finite force > 0, N")
        if d.size != f.size or d.size < 3 or d[0] != 0 or f[0] != 0:
            raise ValueError("SpringCurve.from_free_length: give at least 3 points from "
                             "(0 m, 0 N) at the free length")
        if not (np.all(np.diff(d) > 0) and np.all(np.diff(f) > 0)):
            raise ValueError("SpringCurve.from_free_length: deflections and forces must "
                             "increase strictly (a spring is monotone)")
        if not f[-2] > static_load:
            raise ValueError(f"SpringCurve.from_free_length: the table reaches "
                             f"{f[-1]:g} N, it cannot carry the static load {static_load:g} N "
                             "with travel to spare: extend the table")
        s0 = float(np.interp(static_load, f, d))
        return cls.from_table(d - s0, f - static_load, width)


@dataclass(frozen=True)
class Stop:
    """One end stop: engaged beyond ``gap``, force ``k p + q p^2`` of its penetration ``p``.

    Attributes
    ----------
    gap : float
        Travel from the design position at which it engages, m (> 2 width).
    k : float
        Stiffness at engagement, N/m (>= 0).
    q : float
        Progression, N/m^2 (>= 0): the tangent stiffness is ``k + 2 q p``.
    """

    gap: float
    k: float
    q: float

    def __post_init__(self):
        for name, rule in (("gap", ">0"), ("k", ">=0"), ("q", ">=0")):
            _numbers("Stop", name, (getattr(self, name),), rule)
            object.__setattr__(self, name, float(getattr(self, name)))
        if self.k == 0 and self.q == 0:
            raise ValueError("Stop: k = q = 0 is no stop: give a stiffness or a progression")


STOP_DEFAULTS = {"bump": Stop(0.06, 20e3, 5e6), "rebound": Stop(0.08, 50e3, 5e6)}
"""Default stops (ours, typical of a passenger-car corner): a polyurethane bump
stop 60 mm from the design position (2.4 kN and 220 kN/m at 20 mm of
penetration), a rebound stop at 80 mm of extension."""


@dataclass(frozen=True)
class Stops:
    """Bump and rebound stops of a strut, one ``k`` element of a network.

    Attributes
    ----------
    bump, rebound : Stop or None
        At travel ``+gap`` (compression) and ``-gap`` (extension); None: none.
    width : float
        Penetration width of the smooth engagement, m (default 0.001).
    """

    bump: Stop = STOP_DEFAULTS["bump"]
    rebound: Stop = STOP_DEFAULTS["rebound"]
    width: float = 1e-3

    KIND = "stops"

    def __post_init__(self):
        if self.bump is None and self.rebound is None:
            raise ValueError("Stops: give a bump or a rebound stop (or leave the stops out)")
        for side in ("bump", "rebound"):
            s = getattr(self, side)
            if s is not None and not isinstance(s, Stop):
                raise ValueError(f"Stops.{side} = {s!r}: give a Stop(gap, k, q) or None")
        _numbers("Stops", "width", (self.width,))
        for side in ("bump", "rebound"):
            s = getattr(self, side)
            if s is not None and not s.gap > 2 * self.width:
                raise ValueError(f"Stops.{side}.gap = {s.gap:g} m: a stop must engage beyond "
                                 f"twice its smoothing width ({2 * self.width:g} m), so that "
                                 "the design position is free of it")

    @property
    def suffixes(self):
        """``_bump_gap, _bump_k, _bump_q`` and the same for rebound (those present)."""
        return tuple(f"_{side}_{f}" for side in ("bump", "rebound")
                     if getattr(self, side) is not None for f in ("gap", "k", "q"))

    def defaults(self):
        """``{suffix: value}`` of these stops."""
        return {f"_{side}_{f}": getattr(getattr(self, side), f) for side in ("bump", "rebound")
                if getattr(self, side) is not None for f in ("gap", "k", "q")}

    def rules(self):
        """``{suffix: Rule}``: the gap beyond twice the width, ``k`` and ``q`` >= 0."""
        gap = Rule(lower=2 * self.width, hint="a stop engages beyond twice its smoothing "
                                              "width, m")
        return {s: gap if s.endswith("gap") else NONNEGATIVE for s in self.suffixes}

    def with_values(self, values):
        """The same stops with other values.

        Parameters
        ----------
        values : mapping
            ``{suffix: value}``; a suffix left out keeps its value.
        """
        v = {**self.defaults(), **dict(values)}
        new = {side: Stop(v[f"_{side}_gap"], v[f"_{side}_k"], v[f"_{side}_q"])
               for side in ("bump", "rebound") if getattr(self, side) is not None}
        return replace(self, **new)

    def force(self, z, values=None):
        """The stops' force on the body at travel ``z`` (CasADi).

        Parameters
        ----------
        z : casadi expression
            Travel (compression > 0), m.
        values : mapping, optional
            ``{suffix: value}`` (numbers or symbols); default :meth:`defaults`.
        """
        v = self.defaults() if values is None else values
        f = 0
        for side, sign in (("bump", 1), ("rebound", -1)):
            if getattr(self, side) is not None:
                pen = smooth_ramp(sign * z - v[f"_{side}_gap"], self.width)
                f = f + sign * (v[f"_{side}_k"] * pen + v[f"_{side}_q"] * pen ** 2)
        return f

    def tangent(self, values=None):
        """0: the stops carry nothing at the design position.

        Parameters
        ----------
        values : mapping, optional
            Unused.
        """
        return 0.0

    def __call__(self, z, values=None):
        """The force at numeric travel ``z``, N.

        Parameters
        ----------
        z : array_like
            Travel, m.
        values : mapping, optional
            ``{suffix: value}``; default :meth:`defaults`.
        """
        return _Curve.__call__(self, z, values)


LAWS = (DamperCurve, SpringCurve, Stops)
"""The tabulated laws: a ``c`` element takes a DamperCurve, a ``k`` element a
SpringCurve or Stops."""


@dataclass(frozen=True)
class Tabulated(Element):
    """A spring, damper or stop element with a tabulated law (:mod:`models.tabulated`).

    Its force is ``law.force(z)`` of the relative deflection (springs, stops)
    or velocity (dampers) ``z`` from the body to the wheel, with the law's
    parameters named ``<element><suffix>`` (``c`` with a symmetric curve:
    ``c1, c2, ...``; asymmetric: ``cb1, ..., cr1, ...``; stops
    ``kstop_bump_gap, ...``). Admittance and static stiffness use its tangent
    at rest (a stop's is 0: no static path); a tabulated element cannot set
    a massless node's velocity (a damper) or position (between springs only),
    which would need the inverse of its curve.

    Attributes
    ----------
    law : DamperCurve, SpringCurve or Stops
    realised : list
        The force expressions of its realisations, the last one the network
        model's (its ``<name>_force`` output).
    """

    law: object = None
    realised: list = field(default_factory=list, compare=False, repr=False)

    def __post_init__(self):
        super().__post_init__()
        fits = {"damper": ("damper",), "spring": ("spring", "stops"), "inerter": ()}
        names = {"damper": "DamperCurve", "spring": "SpringCurve or Stops",
                 "inerter": "no tabulated law"}
        if getattr(self.law, "KIND", None) not in fits[self.kind]:  # the laws of models.tabulated
            raise ValueError(f"element {self.name!r} is a {self.kind}: it takes "
                             f"{names[self.kind]}, not {type(self.law).__name__}")

    @property
    def parameters(self):
        """``{<name><suffix>: (default, rule)}`` of the law."""
        defaults = self.law.defaults()
        return {self.name + s: (defaults[s], rule) for s, rule in self.law.rules().items()}

    def value(self, values):
        """The tangent at rest from ``{parameter: value}``."""
        return self.law.tangent(self.law_values(values))

    def law_values(self, values):
        """``{suffix: value}`` of the law from ``{parameter: value}`` (its defaults if absent).

        Parameters
        ----------
        values : mapping
            Values by parameter name (numbers or symbols).
        """
        return {s: values.get(self.name + s, d) for s, d in self.law.defaults().items()}

    def _admittance(self, s, v):  # the tangent's; a stop's is 0
        return 0 * s if self.law.KIND == "stops" else super()._admittance(s, v)

    def _static(self, v):
        return None if self.law.KIND == "stops" else super()._static(v)

    def _solve(self, name, target, v):
        raise ValueError(f"the tabulated spring {name!r} cannot be solved from the static "
                         "stiffness; give a linear spring")

    def _realise(self, i, j, p):
        k = 1 if self.kind == "damper" else 0  # velocity, or deflection
        force = self.law.force(j[k] - i[k], self.law_values(p))
        self.realised.append(force)
        return force, []


def tabulate(network, curves):
    """The network with some elements given tabulated laws.

    Parameters
    ----------
    network : Network or str
    curves : mapping or None
        ``{element name: law}`` (:data:`models.tabulated.LAWS`); None or
        empty: the network as it is.

    Returns
    -------
    Network
        The same structure, the named elements :class:`Tabulated`.

    Raises
    ------
    ValueError
        A name that is not an element of the network, a law that does not fit
        the element's kind, or law parameters whose names collide.
    """
    net = parse(network)
    curves = dict(curves or {})
    unknown = sorted(set(curves) - set(net.names))
    if unknown:
        raise ValueError(f"network {net.text!r} has no element {', '.join(unknown)} to "
                         f"tabulate: choose from {', '.join(net.names)}")

    def rebuild(part):
        if isinstance(part, Element):
            if part.name in curves and curves[part.name] is not None:
                return Tabulated(part.kind, part.name, curves[part.name])
            return part
        return type(part)(tuple(rebuild(q) for q in part.parts))

    out = rebuild(net)
    names = [n for e in out.elements for n in e.parameters]
    seen = sorted({n for n in names if names.count(n) > 1})
    if seen:
        raise ValueError(f"network {net.text!r}: parameter name(s) {', '.join(seen)} of the "
                         "tabulated laws collide with other elements: rename the elements")
    return out


def tabulated_car(damper=None, spring=None, stops=None, vehicle="table3", **values):
    """The passive quarter car with a tabulated strut, a :class:`~models.model.Model`.

    The network ``k | c`` (``k | c | kstop`` with stops) of
    :func:`models.network.network_model` with the laws given.

    Parameters
    ----------
    damper : DamperCurve, optional
        Default: linear at the vehicle's reference damping.
    spring : SpringCurve, optional
        Default: linear at the vehicle's reference stiffness.
    stops : Stops, optional
        Default: none.
    vehicle : str or models.vehicles.Vehicle
        Masses and tyre (Table 3 by default).
    **values
        Parameter values of the defaults (e.g. ``cb1=1500``).

    Returns
    -------
    Model
        Parameters ``ms, mu, kt``, the spring's ``k<suffix>``, the damper's
        ``c<suffix>`` and the stops' ``kstop_<side>_<field>``; outputs those of
        the network with ``k_force``, ``c_force`` (and ``kstop_force``), the
        elements' forces on the body, N. With linear symmetric laws the
        parameters are ``k1`` and ``c1`` and the car is the passive car.
    """
    from .vehicles import vehicle as _vehicle
    car = _vehicle(vehicle)
    curves = {"k": spring if spring is not None else SpringCurve.linear(car.k1),
              "c": damper if damper is not None else DamperCurve.linear(car.c1)}
    text = "k | c"
    if stops is not None:
        curves["kstop"], text = stops, "k | c | kstop"
    return network_model(tabulate(text, curves), car, **values)
