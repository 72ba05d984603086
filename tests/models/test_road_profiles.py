"""Measured profiles, the ISO 8608 class fit, the IRI, road events and two tracks.

References: the ISO 8608 class table (the generator's classes); the golden
car's frequency response from its equations (a complex solve written here)
and the moving average's sinc; hand geometry of a rigid wheel (a kerb's
circular ramp, a pothole's reach); scipy.special.k1 and scipy.integrate.quad
for the isotropic coherence; scipy.signal.csd for the generated tracks.
"""

import math

import numpy as np
import pandas as pd
import pytest
import scipy.integrate
import scipy.signal
import scipy.special

from models.events import CosineBump, Kerb, Pothole, SpeedHump, event_profile, superpose
from models.iri import GOLDEN_CAR, iri
from models.measured import MeasuredProfile
from models.road import ISO8608_GD, RandomRoad
from models.tracks import TwoTrackRoad, bessel_k1, isotropic_coherence


def generated(road_class, seed, length=2000.0, speed=20.0, dt=1e-3):
    q = RandomRoad(road_class, speed).profile(dt, length / speed, seed)
    return MeasuredProfile(speed * dt * np.arange(q.size), q)


def test_each_class_classifies_back_over_seeds():
    inside, z = 0, []
    for i, c in enumerate(ISO8608_GD):
        for seed in (3 * i + 1, 3 * i + 2, 3 * i + 3):
            fit = generated(c, seed).iso8608()
            assert fit.road_class == c
            z.append(math.log(fit.gd0 / ISO8608_GD[c]) / fit.gd0_se)
            inside += fit.gd0_interval[0] < ISO8608_GD[c] < fit.gd0_interval[1]
            assert abs(fit.waviness - 2) < 0.06
    assert max(map(abs, z)) < 3.3          # within the stated error (99.9 %)
    assert inside >= 20                    # of 24 in the stated 95 % interval


def test_iri_of_a_sinusoid_against_the_golden_cars_response():
    """The steady accumulation (the IRI sums of two lengths differenced, so the
    start's transient cancels) against (2 / pi) A w |H(jw)| sinc(pi B / L) / V."""
    V, A = GOLDEN_CAR["speed"], 0.004
    a = np.array([[0, 1, 0, 0], [-63.3, -6.0, 63.3, 6.0], [0, 0, 0, 1],
                  [63.3 / 0.15, 6.0 / 0.15, -(653 + 63.3) / 0.15, -6.0 / 0.15]])
    b = np.array([0, 0, 0, 653 / 0.15])
    for wavelength, dx in ((0.5, 0.005), (2.2, 0.01), (18.0, 0.05)):  # wheel hop, body
        n1 = round(100 / dx)
        n2 = n1 + round(10 * wavelength / dx)   # ten more periods
        x = dx * np.arange(n2 + 1)
        y = A * np.sin(2 * np.pi * x / wavelength)
        k = round(0.25 / dx)
        got = (iri(x, y) * (n2 - k) - iri(x[:n1 + 1], y[:n1 + 1]) * (n1 - k)) / (n2 - n1)
        w = 2 * np.pi * V / wavelength
        H = np.linalg.solve(1j * w * np.eye(4) - a, b)
        sinc = abs(np.sin(np.pi * 0.25 / wavelength) / (np.pi * 0.25 / wavelength))
        want = 1000 * (2 / np.pi) * A * w * abs(H[0] - H[2]) * sinc / V
        assert got == pytest.approx(want, rel=5e-4)


def test_csv_profile_resampled_and_checked(tmp_path):
    q = generated("C", 5, length=400.0)
    path = tmp_path / "road.csv"
    pd.DataFrame({"distance": q.distance[::5], "elevation": q.elevation[::5]}).to_csv(
        path, index=False)
    m = MeasuredProfile.read_csv(path)
    assert m.spacing == pytest.approx(0.1) and m.source == "road.csv"
    r = m.at_speed(25.0, 2e-3)                 # 5 cm: linear between the points
    np.testing.assert_allclose(r.values[::2], m.elevation[:r.values[::2].size], atol=1e-15)
    coarse = m.at_speed(25.0, 8e-3)            # 20 cm: the mean over each 20 cm
    x = 0.2 * 7
    lo, hi = x - 0.1, x + 0.1
    s = np.linspace(lo, hi, 20001)
    assert coarse.values[7] == pytest.approx(np.trapezoid(np.interp(s, m.distance,
                                                                    m.elevation), s) / 0.2)


@pytest.mark.parametrize("distance, elevation, message", [
    (np.r_[0:10, 12:20] * 0.1, np.zeros(18), "a gap"),
    (np.arange(20) * 0.1, np.r_[np.zeros(5), np.nan, np.zeros(14)], "not finite"),
    (np.r_[0:10, 9, 10:19] * 0.1, np.zeros(20), "repeated"),
    (np.r_[0:10, 8.5, 11:20] * 0.1, np.zeros(20), "unsorted"),
    (np.arange(400) * 0.25, 20 * np.sin(np.arange(400)), "give them in metres"),
])
def test_bad_profiles_one_line(distance, elevation, message, tmp_path):
    with pytest.raises(ValueError, match=message) as err:
        MeasuredProfile(distance, elevation)
    assert "\n" not in str(err.value)


def test_profile_files_that_cannot_be_read_are_named(tmp_path):
    """A file that is not UTF-8 names the file and the byte (it gave pandas' codec
    error); a folder is a folder, not a missing file; a BOM is no column name."""
    bad = tmp_path / "road.csv"
    bad.write_bytes(b"distance,elevation\n0,\xff\n")
    with pytest.raises(ValueError, match=r"'road.csv': not UTF-8 text \(byte 0xff at "
                                         r"position 21\)"):
        MeasuredProfile.read_csv(bad)
    with pytest.raises(ValueError, match="is a folder, not a file"):
        MeasuredProfile.read_csv(tmp_path)
    bom = tmp_path / "bom.csv"
    bom.write_bytes(b"\xef\xbb\xbf" + "".join(f"{0.1 * i:.1f},0\n" for i in range(20)).join(
        [b"distance,elevation\n".decode(), ""]).encode())
    assert MeasuredProfile.read_csv(bom).distance.size == 20


def test_event_shapes_and_the_rigid_wheel():
    dt, v, R = 1e-3, 10.0, 0.3
    hump = event_profile(SpeedHump(), v, dt, 2.0, start=0.5, tyre_radius=None)
    assert hump.hold == "linear"  # continuous point by point; a kerb is a step, held
    assert event_profile(Kerb(0.1), v, dt, 2.0, tyre_radius=None).hold == "zero"
    t = hump.time
    assert hump.values.max() == pytest.approx(0.08, rel=1e-6)
    assert t[np.argmax(hump.values)] == pytest.approx(0.5 + 3.66 / 2 / v, abs=dt)
    bump = event_profile(CosineBump(0.05, 1.0), v, dt, 2.0, tyre_radius=None)
    x = v * (t - 0.5)
    np.testing.assert_allclose(bump.values, np.where((x > 0) & (x < 1), 0.025 * (
        1 - np.cos(2 * np.pi * x)), 0.0), atol=1e-15)
    # a kerb of H: a circular ramp of length sqrt(2 R H - H^2) ending at the kerb
    H = 0.1
    kerb = event_profile(Kerb(H), v, dt, 2.0, tyre_radius=R)
    assert kerb.hold == "linear"  # the envelope is continuous
    with pytest.raises(ValueError, match="holds differ"):
        superpose(kerb, event_profile(Kerb(H), v, dt, 2.0, tyre_radius=None))
    kerb = kerb.values
    x0 = -math.sqrt(2 * R * H - H * H)
    xs = x[(x > x0) & (x < 0)]
    ramp = kerb[(x > x0) & (x < 0)]
    np.testing.assert_allclose(ramp, np.sqrt(R * R - xs ** 2) - (R - H), atol=2e-4)
    assert np.all(kerb[x <= x0 - 0.01] == 0)
    np.testing.assert_allclose(kerb[x >= 0], H, rtol=1e-12)
    # a pothole longer than the wheel reaches its bottom; a short one only R - sqrt(R^2 - L^2/4)
    assert event_profile(Pothole(0.05, 1.0), v, dt, 2.0).values.min() == pytest.approx(-0.05)
    short = event_profile(Pothole(0.1, 0.3), v, dt, 2.0).values.min()
    assert short == pytest.approx(-(R - math.sqrt(R * R - 0.15 ** 2)), rel=2e-3)
    rough = RandomRoad("C", v).sample(dt, 2.0, 1)
    both = superpose(rough, hump)
    np.testing.assert_array_equal(both.values, rough.values + hump.values)


@pytest.mark.parametrize("build, message", [
    (lambda: event_profile(Kerb(0.3), 10.0, 1e-3, 2.0), "cannot follow"),
    (lambda: event_profile(SpeedHump(0.4, 3.66), 10.0, 1e-3, 2.0), "cannot follow"),
    (lambda: event_profile([(30.0, SpeedHump())], 10.0, 1e-3, 2.0), "beyond the horizon"),
    (lambda: SpeedHump(-0.08), "> 0"),
    (lambda: Kerb(0.0), "no kerb"),
])
def test_bad_events_one_line(build, message):
    with pytest.raises(ValueError, match=message) as err:
        build()
    assert "\n" not in str(err.value)


def test_isotropic_coherence_against_quadrature():
    x = np.logspace(-3, 1.5, 50)
    np.testing.assert_allclose(bessel_k1(x), scipy.special.k1(x), rtol=3e-7)
    B = 1.5
    for n in (0.02, 0.1, 0.3, 1.0):
        G = 2 / n ** 2  # integral of (n^2 + m^2)^(-3/2) over m
        cross = 2 * scipy.integrate.quad(lambda m: (n * n + m * m) ** -1.5, 0, np.inf,
                                         weight="cos", wvar=2 * np.pi * B)[0]
        assert isotropic_coherence(n, B) == pytest.approx(cross / G, rel=1e-6, abs=1e-9)


def test_two_tracks_have_the_psd_and_the_coherence():
    road = TwoTrackRoad(RandomRoad("D", 20.0), 1.5)
    pair = road.sample(5e-3, 500.0, 7)
    np.testing.assert_array_equal(pair.left.values, RandomRoad("D", 20.0).sample(
        5e-3, 500.0, 7).values)
    f, Pxy = scipy.signal.csd(pair.left.values, pair.right.values, 200, nperseg=4096,
                              detrend="linear")
    _, Pxx = scipy.signal.welch(pair.left.values, 200, nperseg=4096, detrend="linear")
    _, Pyy = scipy.signal.welch(pair.right.values, 200, nperseg=4096, detrend="linear")
    n = f / 20.0
    for lo, hi in ((0.03, 0.06), (0.06, 0.12), (0.12, 0.2)):  # coherence 0.9 ... 0.3
        band = (n >= lo) & (n < hi)
        want = np.mean(isotropic_coherence(n[band]) * Pxx[band])
        assert np.mean(Pxy[band].real) == pytest.approx(want, rel=0.15)
        assert np.mean(Pyy[band]) == pytest.approx(np.mean(Pxx[band]), rel=0.15)
