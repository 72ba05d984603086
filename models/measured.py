r"""A measured longitudinal road profile: read, checked, resampled, classified.

A profiler writes elevation against distance along one wheel track
(constant spacing, typically 25-250 mm). :class:`MeasuredProfile` holds such
a profile (from a CSV file with :meth:`MeasuredProfile.read_csv`), refuses
data that cannot be a road (gaps, NaNs, unsorted or repeated distances,
elevations that cannot be metres), and gives

* the time-domain input at a vehicle speed, :meth:`MeasuredProfile.at_speed`
  (a :class:`models.road.RoadProfile` on the grid :math:`x_k = v k \Delta t`);
* its displacement PSD by Welch's method, :meth:`MeasuredProfile.psd`
  (:func:`models.road.welch_psd` in space: m\ :sup:`3` against cycles/m);
* its ISO 8608 class, :func:`fit_iso8608`: the degree of roughness
  :math:`G_d(n_0)` at :math:`n_0 = 0.1` cycles/m and the waviness :math:`w`
  of the straight line :math:`\log G_d = \log G_d(n_0) - w \log(n/n_0)`;
* its International Roughness Index, :meth:`MeasuredProfile.iri`
  (:func:`models.iri.iri`).

Class fit. ISO 8608 fits the PSD over :math:`0.011 \le n \le 2.83`
cycles/m (:data:`ISO8608_BAND`) with a straight line in log-log axes. The
Welch estimate is first averaged in one-third-octave bands (so that every
band counts once, not every linearly spaced bin), keeping the bands above
four cycles per Welch segment (the linear detrend of each segment biases the
lowest bins) and below a quarter of the spatial sampling frequency; the
line is fitted by weighted least squares (:func:`fit_iso8608`), with the
standard error of :math:`\log G_d(n_0)` from the Welch statistics. The class is the one whose range
(a factor of 2 either side of the geometric mean of
:data:`models.road.ISO8608_GD`, ISO 8608 Table 1) holds the fitted
:math:`G_d(n_0)`. ``waviness=2`` fixes :math:`w` at ISO's value and fits the
level only.
"""

from dataclasses import dataclass
import math
from pathlib import Path

import numpy as np

from .parameters import POSITIVE
from .road import ISO8608_GD, ISO8608_N0, RoadProfile, check_samples, welch_psd

__all__ = ["MeasuredProfile", "Iso8608Fit", "fit_iso8608", "iso8608_class",
           "ISO8608_BAND", "GAP_FACTOR", "MAX_DEVIATION"]

ISO8608_BAND = (0.011, 2.83)
"""Spatial frequencies over which ISO 8608 fits the displacement PSD, cycles/m."""

GAP_FACTOR = 1.5
"""A spacing more than this times the median spacing is a gap in the data."""

MAX_DEVIATION = 1.0
"""Largest RMS of the elevation about its moving average over the longest ISO
8608 wavelength (1 / 0.011 cycles/m = 91 m), m: a road's roughness is
centimetres (class H, the roughest: 0.5 m); metres mean millimetres read as
metres."""


def iso8608_class(gd0):
    """The ISO 8608 class letter of a degree of roughness.

    Parameters
    ----------
    gd0 : float
        :math:`G_d(n_0)`, m\\ :sup:`3` (> 0).

    Returns
    -------
    str
        'A' ... 'H': the class whose range (geometric mean / 2 to geometric
        mean x 2) holds ``gd0`` ('A' below, 'H' above the table).
    """
    gd0 = POSITIVE.check("iso8608_class: gd0", gd0)
    for letter, mean in ISO8608_GD.items():
        if gd0 < 2 * mean:
            return letter
    return "H"


@dataclass(frozen=True)
class Iso8608Fit:
    """The ISO 8608 straight-line fit of a displacement PSD.

    Attributes
    ----------
    gd0 : float
        Degree of roughness :math:`G_d(n_0)`, m\\ :sup:`3`.
    waviness : float
        Exponent :math:`w` (2 for ISO's roads).
    gd0_se : float
        Standard error of :math:`\\log G_d(n_0)` (from the Welch statistics).
    gd0_interval : (float, float)
        95 % interval of :math:`G_d(n_0)`, a factor :math:`e^{\\pm 1.96\\,s}`.
    bands : int
        One-third-octave bands in the fit.
    n : numpy.ndarray
        Band centres, cycles/m.
    G : numpy.ndarray
        Band means of the PSD, m\\ :sup:`3`.
    """

    gd0: float
    waviness: float
    gd0_se: float
    gd0_interval: tuple
    bands: int
    n: np.ndarray
    G: np.ndarray

    @property
    def road_class(self):
        """The ISO 8608 class of :attr:`gd0` (:func:`iso8608_class`)."""
        return iso8608_class(self.gd0)

    def psd(self, n):
        """The fitted line :math:`G_d(n_0) (n / n_0)^{-w}` at ``n`` (cycles/m), m\\ :sup:`3`.

        Parameters
        ----------
        n : array_like
            Spatial frequencies, cycles/m.
        """
        return self.gd0 * (np.asarray(n, float) / ISO8608_N0) ** -self.waviness


def _band_variance(bins, segments):
    """Relative variance of a one-third-octave band mean of a Welch estimate:
    ``segments`` half-overlapping Hann segments (power correlation 0.028
    between neighbours), ``bins`` adjacent bins (power correlations 4/9 and
    1/36 at one and two bins apart)."""
    k_eff = segments / (1 + 2 * 0.028 * (1 - 1 / segments))
    m = np.asarray(bins, float)
    return (1 + (8 / 9) * (1 - 1 / m) + (1 / 18) * np.maximum(1 - 2 / m, 0)) / (m * k_eff)


def fit_iso8608(n, G, spacing, segment, segments, waviness=None, band=ISO8608_BAND):
    """Fit ISO 8608's straight line to a Welch estimate of a displacement PSD.

    The PSD is averaged in one-third-octave bands (module docstring); the
    line is fitted to the logarithms of the band means by weighted least
    squares, each band weighted by the inverse of its variance (from the
    number of bins it averages and the Welch segments), with the Jensen
    correction ``+ var / 2`` of the logarithm of an average. The standard
    error of :math:`\\log G_d(n_0)` follows from the same variances (calibrated
    on generated roads: 200 class-D roads of 2 km give errors of standard
    deviation 1.00 standard errors, mean -0.08).

    Parameters
    ----------
    n, G : array_like
        Spatial frequencies (cycles/m, > 0) and the one-sided PSD there
        (m\\ :sup:`3`), e.g. from :meth:`MeasuredProfile.psd`.
    spacing : float
        Sample spacing of the profile, m (the fit stays below ``1 / (4 spacing)``).
    segment : float
        Length of one Welch segment, m (the fit starts at ``4 / segment``).
    segments : int
        Number of Welch segments averaged (half-overlapping, Hann).
    waviness : float, optional
        Fix :math:`w` (e.g. 2); default: fit it.
    band : (float, float)
        The fitting band, cycles/m (:data:`ISO8608_BAND`).

    Returns
    -------
    Iso8608Fit

    Raises
    ------
    ValueError
        Fewer than three one-third-octave bands inside the band that the
        data resolve (a profile too short or too coarse).
    """
    n, G = np.asarray(n, float), np.asarray(G, float)
    lo, hi = max(band[0], 4.0 / segment), min(band[1], 0.25 / spacing)
    k = np.arange(math.floor(3 * math.log2(lo / ISO8608_N0)),
                  math.ceil(3 * math.log2(hi / ISO8608_N0)) + 1)
    rows = []
    for c in ISO8608_N0 * 2.0 ** (k / 3):
        edge = (c * 2 ** (-1 / 6), c * 2 ** (1 / 6))
        pick = (n >= edge[0]) & (n < edge[1])
        if edge[0] >= lo and edge[1] <= hi and pick.sum() >= 2:
            rows.append((c, G[pick].mean(), pick.sum()))
    if len(rows) < 3:
        raise ValueError(f"the profile resolves {len(rows)} one-third-octave band(s) between "
                         f"{lo:.3g} and {hi:.3g} cycles/m: too few for an ISO 8608 fit (give "
                         "a longer profile, a finer spacing, or longer Welch segments)")
    nc, Gc, bins = (np.array(v, float) for v in zip(*rows))
    var = _band_variance(bins, segments)
    x, y = np.log(nc / ISO8608_N0), np.log(Gc) + var / 2
    if waviness is None:
        X = np.column_stack([np.ones_like(x), -x])
    else:
        w = POSITIVE.check("fit_iso8608: waviness", waviness)
        X, y = np.ones((len(x), 1)), y + w * x
    cov = np.linalg.inv(X.T @ (X / var[:, None]))
    coef = cov @ (X.T @ (y / var))
    se = math.sqrt(cov[0, 0])
    gd0 = math.exp(coef[0])
    return Iso8608Fit(gd0, float(coef[1]) if waviness is None else w, se,
                      (gd0 * math.exp(-1.96 * se), gd0 * math.exp(1.96 * se)), len(x), nc, Gc)


def _roughness_rms(x, z, h):
    """RMS of ``z`` about its centred moving average over 1 / 0.011 m (or the
    profile's linear trend when it is shorter); ``h`` the (uniform) spacing."""
    t = x - x.mean()
    z = z - (z.mean() + t * (t @ (z - z.mean())) / (t @ t))
    m = int(round(0.5 / ISO8608_BAND[0] / h))  # half the window, samples
    if z.size > 2 * m + 1:
        c = np.concatenate([[0.0], np.cumsum(z)])
        k = np.arange(z.size)
        lo, hi = np.maximum(k - m, 0), np.minimum(k + m + 1, z.size)
        z = z - (c[hi] - c[lo]) / (hi - lo)
    return float(np.sqrt(np.mean(z ** 2)))


@dataclass(frozen=True, eq=False)
class MeasuredProfile:
    """A measured longitudinal profile: elevation (m) against distance (m).

    Attributes
    ----------
    distance : numpy.ndarray
        Distances along the track, m, strictly increasing at a constant
        spacing (read-only).
    elevation : numpy.ndarray
        Elevation at each distance, m (read-only).
    source : str
        Where it comes from (a file name), for reports.

    Raises
    ------
    ValueError
        One line: fewer than 16 points, a NaN or infinite value, unsorted or
        repeated distances, a gap (a spacing above :data:`GAP_FACTOR` times
        the median), or elevations more than :data:`MAX_DEVIATION` from their
        straight line (not metres).
    """

    distance: np.ndarray
    elevation: np.ndarray
    source: str = "profile"

    def __post_init__(self):
        x = np.array(self.distance, dtype=float).ravel()
        z = np.array(self.elevation, dtype=float).ravel()
        where = f"profile {self.source!r}"
        if x.size != z.size or x.size < 16:
            raise ValueError(f"{where}: {x.size} distances and {z.size} elevations; give as "
                             "many of each, at least 16")
        for name, v in (("distance", x), ("elevation", z)):
            bad = np.flatnonzero(~np.isfinite(v))
            if bad.size:
                raise ValueError(f"{where}: {name} {bad.size} value(s) missing or not finite "
                                 f"(first at row {bad[0] + 1}): fill or cut the gap")
        step = np.diff(x)
        if not np.all(step > 0):
            i = int(np.argmax(~(step > 0)))
            what = "repeated" if step[i] == 0 else "unsorted"
            raise ValueError(f"{where}: distances {what} at row {i + 2} ({x[i + 1]:g} m after "
                             f"{x[i]:g} m): sort the profile and drop repeated points")
        h = float(np.median(step))
        gap = np.flatnonzero(step > GAP_FACTOR * h)
        if gap.size:
            i = int(gap[0])
            raise ValueError(f"{where}: a gap of {step[i]:g} m after {x[i]:g} m (spacing "
                             f"{h:g} m; {gap.size} gap(s)): the profile must be sampled "
                             "without gaps; cut it into whole pieces")
        dev = _roughness_rms(x, z, h)
        if dev > MAX_DEVIATION:
            raise ValueError(f"{where}: the elevations vary by {dev:.3g} m RMS at wavelengths "
                             f"under {1 / ISO8608_BAND[0]:.0f} m, more than {MAX_DEVIATION:g} m: "
                             "give them in metres (not mm)")
        for name, v in (("distance", x), ("elevation", z)):
            v.setflags(write=False)
            object.__setattr__(self, name, v)
        object.__setattr__(self, "_spacing", h)

    @classmethod
    def read_csv(cls, path, distance="distance", elevation="elevation"):
        """Read a profile from a CSV file with a header row.

        Parameters
        ----------
        path : str or pathlib.Path
        distance, elevation : str
            Column names (metres both).

        Returns
        -------
        MeasuredProfile

        Raises
        ------
        ValueError
            A missing file or column, a value that is not a number, or a
            profile the class refuses.
        """
        import pandas as pd
        path = Path(path)
        if not path.is_file():
            what = "is a folder, not a file" if path.is_dir() else "does not exist"
            raise ValueError(f"profile file {str(path)!r} {what}")
        import io
        try:
            frame = pd.read_csv(io.StringIO(path.read_text(encoding="utf-8-sig")))
        except UnicodeDecodeError as err:  # as design.files.not_utf8 words it
            byte = err.object[err.start:err.start + 1].hex() if err.object else "?"
            raise ValueError(f"profile file {path.name!r}: not UTF-8 text (byte 0x{byte} at "
                             f"position {err.start}): save it as UTF-8") from None
        except (ValueError, OSError) as err:
            raise ValueError(f"profile file {path.name!r} is not a CSV table: "
                             f"{str(err).splitlines()[0]}") from None
        missing = [c for c in (distance, elevation) if c not in frame.columns]
        if missing:
            raise ValueError(f"profile file {path.name!r} has no column {', '.join(missing)}: "
                             f"its columns are {', '.join(map(str, frame.columns))}")
        cols = {}
        for c in (distance, elevation):
            v = pd.to_numeric(frame[c], errors="coerce")
            bad = np.flatnonzero(v.isna() & frame[c].notna())
            if bad.size:
                raise ValueError(f"profile file {path.name!r}: column {c} row {bad[0] + 1} "
                                 f"is {frame[c].iloc[bad[0]]!r}, not a number")
            cols[c] = v.to_numpy(float)
        return cls(cols[distance], cols[elevation], source=path.name)

    @property
    def spacing(self):
        """The sample spacing (median), m."""
        return self._spacing

    @property
    def length(self):
        """Length of the profile, m."""
        return float(self.distance[-1] - self.distance[0])

    def at_speed(self, speed, dt, horizon=None):
        """The profile driven at ``speed``, sampled every ``dt``: a RoadProfile.

        The vehicle passes ``x_k = x_0 + v k dt``; the elevation there is
        linear between measured points. Where ``v dt`` is longer than the
        spacing the elevation is first averaged over each ``v dt`` (a moving
        average, so wavelengths the time grid cannot carry are not aliased).

        Parameters
        ----------
        speed : float
            Vehicle speed, m/s (> 0).
        dt : float
            Sample time, s (> 0).
        horizon : float, optional
            Simulated time, s (default: the whole profile, rounded down to a
            whole number of samples).

        Returns
        -------
        models.road.RoadProfile

        Raises
        ------
        ValueError
            A horizon that drives past the end of the profile.
        """
        v = POSITIVE.check("at_speed: speed", speed)
        dt = POSITIVE.check("at_speed: dt", dt)
        n = math.floor(self.length / (v * dt) + 1e-9)
        if horizon is not None:
            horizon = POSITIVE.check("at_speed: horizon", horizon)
            k = round(horizon / dt)
            if k > n:
                raise ValueError(f"at_speed: {horizon:g} s at {v:g} m/s is {v * horizon:g} m, "
                                 f"longer than the profile ({self.length:g} m)")
            n = k
        if n < 1:
            raise ValueError(f"at_speed: the profile ({self.length:g} m) is shorter than one "
                             f"sample of {v * dt:g} m")
        check_samples(n * dt, dt)
        x = self.distance[0] + v * dt * np.arange(n + 1)
        z = self.elevation
        step = v * dt
        if step > self.spacing:  # the mean over [x - step/2, x + step/2]
            s = self.distance
            area = np.concatenate([[0.0], np.cumsum(np.diff(s) * (z[1:] + z[:-1]) / 2)])
            lo = np.clip(x - step / 2, s[0], s[-1])
            hi = np.clip(x + step / 2, s[0], s[-1])
            values = (np.interp(hi, s, area) - np.interp(lo, s, area)) / (hi - lo)
        else:
            values = np.interp(x, self.distance, z)
        return RoadProfile(values, dt)

    def psd(self, segment=None):
        """The spatial displacement PSD by Welch's method.

        Parameters
        ----------
        segment : float, optional
            Welch segment length, m (default: the longest power-of-two number
            of samples within a quarter of the profile, so that at least
            seven half-overlapping segments are averaged).

        Returns
        -------
        n : numpy.ndarray
            Spatial frequencies, cycles/m (> 0).
        G : numpy.ndarray
            One-sided PSD, m\\ :sup:`3`.
        """
        nper = self._segment_samples(segment)
        z = np.interp(self.distance[0] + self.spacing * np.arange(self.elevation.size),
                      self.distance, self.elevation)
        n, G = welch_psd(z, self.spacing, nper)
        return n[1:], G[1:]

    def _segment_samples(self, segment):
        if segment is None:
            return 2 ** int(math.floor(math.log2(max(self.elevation.size // 4, 16))))
        seg = POSITIVE.check("psd: segment", segment)
        nper = int(round(seg / self.spacing))
        if not 16 <= nper <= self.elevation.size:
            raise ValueError(f"psd: a segment of {seg:g} m is {nper} samples of {self.spacing:g}"
                             f" m; give between 16 samples and the profile ({self.length:g} m)")
        return nper

    def iso8608(self, waviness=None, segment=None):
        """The ISO 8608 class fit of this profile (:func:`fit_iso8608`).

        Parameters
        ----------
        waviness : float, optional
            Fix :math:`w` (default: fit it).
        segment : float, optional
            Welch segment length, m (:meth:`psd`).
        """
        n, G = self.psd(segment)
        nper = self._segment_samples(segment)
        segments = (self.elevation.size - nper) // (nper // 2) + 1
        return fit_iso8608(n, G, self.spacing, nper * self.spacing, segments, waviness)

    def iri(self):
        """The International Roughness Index, m/km (:func:`models.iri.iri`)."""
        from .iri import iri
        return iri(self.distance, self.elevation)
