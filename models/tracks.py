r"""Both wheel tracks of a road: left and right profiles with their coherence.

ISO 8608 describes one track. For two parallel tracks a distance :math:`B`
apart (the track width) the literature's standard model is the homogeneous
and **isotropic** road of C. J. Dodds and J. D. Robson, "The description of
road surface roughness", *Journal of Sound and Vibration* 31 (1973) 175-183:
the surface's two-dimensional spectrum depends on the wavenumber's
magnitude only, so the one-track PSD fixes the cross-spectrum of the two
tracks. For the ISO spectrum :math:`G(n) = G_d(n_0)(n/n_0)^{-2}` (a 2-D
spectrum :math:`\propto k^{-3}`) the integrals along the other axis,
:math:`G(n) = \int S(\sqrt{n^2 + m^2})\,dm` and
:math:`G_{LR}(n) = \int S(\sqrt{n^2 + m^2}) \cos(2\pi m B)\,dm`, give the
coherence (the cross-spectrum over the PSD, real for an isotropic road)

.. math::

    \gamma(n) = \frac{G_{LR}(n)}{G(n)} = \rho\, K_1(\rho),
    \qquad \rho = 2\pi n B,

with :math:`K_1` the modified Bessel function of the second kind: 1 at long
wavelengths, :math:`\approx 0.5` at :math:`n B = 0.2`, vanishing for
wavelengths much shorter than the track width. (Measured roads are often
less coherent than isotropic at long wavelengths, e.g. through crossfall;
the isotropic model is the reference, not a bound.)

Generation. The left track is the :class:`models.road.RandomRoad` profile of
the seed (the same road a quarter car sees); an independent track of the
same class is drawn from a second stream of the same seed. Their increments
(stationary, white for :math:`f_0 = 0`) are combined in the frequency domain,
:math:`\Delta R = \gamma\,\Delta L + \sqrt{1 - \gamma^2}\,\Delta I`, and summed:
the right track has the ISO PSD and the cross-spectrum
:math:`\gamma G` (filtering commutes with differencing; the circular
convolution's wrap-around is confined to about :math:`B` at the ends).
"""

from dataclasses import dataclass
import math

import numpy as np

from .parameters import POSITIVE
from .road import RandomRoad, RoadProfile

__all__ = ["bessel_k1", "isotropic_coherence", "TwoTrackRoad", "TwoTrackProfile",
           "TRACK_WIDTH"]

TRACK_WIDTH = 1.5
"""Default track width (left to right wheel), m: a passenger car's 1.45-1.60 m."""


def bessel_k1(x):
    """The modified Bessel function of the second kind :math:`K_1(x)`, ``x > 0``.

    Abramowitz and Stegun 9.8.3 and 9.8.7-9.8.8 (polynomials; relative error
    below about 2e-7).

    Parameters
    ----------
    x : array_like
        Arguments, > 0.
    """
    x = np.asarray(x, float)
    out = np.empty_like(x)
    lo = x <= 2.0
    t = x[lo] / 3.75
    t2 = t * t
    i1 = x[lo] * (0.5 + t2 * (0.87890594 + t2 * (0.51498869 + t2 * (0.15084934 + t2 * (
        0.02658733 + t2 * (0.00301532 + t2 * 0.00032411))))))
    y = (x[lo] / 2) ** 2
    out[lo] = (x[lo] * np.log(x[lo] / 2) * i1 + (1 + y * (0.15443144 + y * (-0.67278579 + y * (
        -0.18156897 + y * (-0.01919402 + y * (-0.00110404 + y * -0.00004686))))))) / x[lo]
    z = 2.0 / x[~lo]
    out[~lo] = np.exp(-x[~lo]) / np.sqrt(x[~lo]) * (1.25331414 + z * (0.23498619 + z * (
        -0.03655620 + z * (0.01504268 + z * (-0.00780353 + z * (0.00325614 + z * -0.00068245))))))
    return out


def isotropic_coherence(n, track_width=TRACK_WIDTH):
    """The isotropic road's coherence of two tracks, :math:`\\rho K_1(\\rho)`, ``rho = 2 pi n B``.

    Parameters
    ----------
    n : array_like
        Spatial frequencies, cycles/m (>= 0; 1 at 0).
    track_width : float
        Distance between the tracks, m (> 0).
    """
    B = POSITIVE.check("isotropic_coherence: track_width", track_width)
    n = np.abs(np.asarray(n, float))
    rho = 2 * np.pi * n * B
    out = np.ones_like(rho)
    pos = rho > 0
    out[pos] = rho[pos] * bessel_k1(rho[pos])
    return np.clip(out, 0.0, 1.0)


@dataclass(frozen=True, eq=False)
class TwoTrackProfile:
    """The two tracks of a road on one time grid.

    Attributes
    ----------
    left, right : models.road.RoadProfile
    track_width : float
        m.
    """

    left: RoadProfile
    right: RoadProfile
    track_width: float

    @property
    def values(self):
        """``(2, n + 1)``: left, right."""
        return np.vstack([self.left.values, self.right.values])

    @property
    def dt(self):
        """Sample time, s."""
        return self.left.dt


@dataclass(frozen=True)
class TwoTrackRoad:
    """An ISO 8608 road on both wheel tracks, coherent as the isotropic road (module docstring).

    Attributes
    ----------
    road : models.road.RandomRoad
        The class, speed and filter of each track.
    track_width : float
        m (default :data:`TRACK_WIDTH`).
    """

    road: RandomRoad = RandomRoad()
    track_width: float = TRACK_WIDTH

    def __post_init__(self):
        if not isinstance(self.road, RandomRoad):
            raise ValueError(f"TwoTrackRoad.road = {self.road!r}: give a RandomRoad")
        object.__setattr__(self, "track_width",
                           POSITIVE.check("TwoTrackRoad.track_width", self.track_width))

    def coherence(self, n):
        """:func:`isotropic_coherence` at spatial frequencies ``n`` (cycles/m).

        Parameters
        ----------
        n : array_like
        """
        return isotropic_coherence(n, self.track_width)

    def sample(self, dt, horizon, rng):
        """Both tracks on :func:`models.road.time_grid`.

        Parameters
        ----------
        dt, horizon : float
            Sample time and simulated time, s.
        rng : int
            Seed: the left track is ``road.sample(dt, horizon, rng)``; the
            independent part comes from ``numpy.random.default_rng([rng, 1])``.

        Returns
        -------
        TwoTrackProfile
        """
        if not (isinstance(rng, (int, np.integer)) and not isinstance(rng, bool)):
            raise TypeError(f"TwoTrackRoad.sample: rng = {rng!r}: give an int seed (the left "
                            "track is the quarter car's road of that seed)")
        left = self.road.sample(dt, horizon, rng)
        other = self.road.profile(dt, horizon, np.random.default_rng([int(rng), 1]))
        dl, di = np.diff(left.values), np.diff(other)
        f = np.fft.rfftfreq(dl.size, dt)
        g = self.coherence(f / self.road.speed)
        dr = np.fft.irfft(g * np.fft.rfft(dl) + np.sqrt(1 - g ** 2) * np.fft.rfft(di), dl.size)
        right = np.concatenate([[0.0], np.cumsum(dr)])
        return TwoTrackProfile(left, RoadProfile(right, dt), self.track_width)
