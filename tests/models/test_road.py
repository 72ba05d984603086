"""Tests of models.road against independent references (scipy Welch PSD,
chi-square statistics, Lyapunov equation)."""
import math

import numpy as np
import pytest
from scipy import linalg, signal, stats

from models.road import (ISO8608_GD, RandomRoad, RoadProfile, StepRoad, hold_of, increments,
                         iso8608_psd, time_grid)

BAND = (0.1, 2.83)       # cycles/m, band over which the PSD ratio is averaged
NPERSEG = 2**15
P_FAIL = 1e-6            # two-sided false-alarm rate of chi-square checks


def chi2_bounds(dof):
    """Bounds on (sample variance / true variance) for `dof` independent
    zero-mean normal samples, false-alarm probability P_FAIL."""
    return (stats.chi2.ppf(P_FAIL / 2, dof) / dof,
            stats.chi2.ppf(1 - P_FAIL / 2, dof) / dof)


def band_ratio(q, dt, speed, road_class, band=BAND, reference=None):
    """Mean over `band` of (Welch spatial PSD of q) / ISO Gd(n).

    The f0 = 0 profile is a random walk, not stationary. Each Welch segment,
    however, is an offset plus a Brownian path: ``detrend='linear'`` removes
    the offset and the segment's mean slope, whose energy sits in the lowest
    bins, and the Hann window's spectral leakage (|W(f)|^2 ~ f^-6) falls far
    faster than the f^-2 spectrum grows, so bins more than ~10 above the
    first are unbiased. BAND starts at bin >= 30 for the speeds used here.
    """
    f, g_f = signal.welch(q, fs=1.0 / dt, window="hann", nperseg=NPERSEG,
                          detrend="linear", scaling="density")  # one-sided
    n, g_n = f / speed, speed * g_f          # temporal -> spatial PSD
    sel = (n >= band[0]) & (n <= band[1])
    assert f[sel][0] * NPERSEG * dt >= 30    # first bin used, see above
    ref = iso8608_psd(n[sel], road_class)
    if reference is not None:
        ref = ref * reference(f[sel])
    return float(np.mean(g_n[sel] / ref))


# dt = 1 ms keeps v * 2.83 cycles/m (<= 57 Hz) far below Nyquist, so the
# aliasing of the sampled 1/f^2 spectrum, factor (x / sin x)^2 with
# x = pi f dt, stays below 1.1 % at the top of the band.
DT, HORIZON, SEEDS = 1e-3, 200.0, (1, 2)


@pytest.mark.parametrize("road_class", ["D", "B"])
@pytest.mark.parametrize("speed", [10.0, 20.0])
def test_welch_psd_matches_iso(road_class, speed):
    road = RandomRoad(road_class, speed)
    ratios = [band_ratio(road.profile(DT, HORIZON, s), DT, speed, road_class)
              for s in SEEDS]
    assert 0.9 <= np.mean(ratios) <= 1.1, ratios
    assert all(0.85 <= r <= 1.15 for r in ratios), ratios


def test_unit_intensity_noise_fails_by_factor_two():
    """Negative control: randn / sqrt(dt) noise (W = 1) through the same
    filter gives twice the ISO PSD and fails the test above."""
    road = RandomRoad("D", 20.0)
    rng = np.random.default_rng(3)
    n = round(HORIZON / DT)
    w = rng.standard_normal(n) / math.sqrt(DT)         # E[w w] = delta
    q = np.concatenate([[0.0], np.cumsum(road.sigma * w * DT)])
    ratio = band_ratio(q, DT, road.speed, "D")
    assert not 0.9 <= ratio <= 1.1
    assert 1.8 <= ratio <= 2.2, ratio


def test_coarse_dt_follows_aliased_iso():
    """At dt = 10 ms the samples follow the aliased spectrum
    Gd(n) (x / sin x)^2, x = pi f dt (exact for sampled Brownian motion),
    not Gd(n) itself; checked below Nyquist (n <= 2 cycles/m at 20 m/s)."""
    dt, speed, band = 0.01, 20.0, (0.1, 2.0)
    q = RandomRoad("D", speed).profile(dt, 4 * NPERSEG * dt, 4)

    def alias(f):
        return (np.pi * f * dt / np.sin(np.pi * f * dt)) ** 2

    aliased = band_ratio(q, dt, speed, "D", band, reference=alias)
    plain = band_ratio(q, dt, speed, "D", band)
    assert 0.9 <= aliased <= 1.1, aliased
    assert plain > 1.1, plain


def test_random_walk_increment_variance():
    """f0 = 0: increments are iid N(0, 2 pi^2 Gd n0^2 v dt)."""
    road = RandomRoad("D", 20.0)
    dt = 0.01
    dq = np.diff(road.profile(dt, 100.0, 5))
    expected = 2 * math.pi**2 * 1024e-6 * 0.1**2 * 20.0 * dt
    assert road.sigma**2 * road.intensity * dt == pytest.approx(expected)
    lo, hi = chi2_bounds(dq.size)
    assert lo <= np.mean(dq**2) / expected <= hi


def test_ou_stationary_variance_and_lag_correlation():
    """f0 > 0 at a coarse step (a dt = 1.26, where Euler would be badly
    wrong): after 25 time constants, the value at the horizon of independent
    paths has variance sigma^2 W / (2 a), the Lyapunov solution, and lag-one
    correlation exp(-a dt)."""
    road = RandomRoad("C", 15.0, f0=2.0)
    dt, horizon, paths = 0.1, 2.0, 4000
    rng = np.random.default_rng(6)
    last = np.array([road.profile(dt, horizon, rng)[-2:]
                     for _ in range(paths)])
    var = road.sigma**2 * road.intensity / (2 * road.a)
    A, B, W = road.state_space()
    P = linalg.solve_continuous_lyapunov(A, -B @ B.T * W)
    assert P[0, 0] == pytest.approx(var, rel=1e-12)
    lo, hi = chi2_bounds(paths)
    assert lo <= np.mean(last[:, 1] ** 2) / var <= hi
    phi = math.exp(-road.a * dt)
    rho = np.mean(last[:, 0] * last[:, 1]) / var
    assert abs(rho - phi) < 5 * (1 + phi**2) ** 0.5 / paths**0.5


def test_seed_repeatability():
    for f0 in (0.0, 1.0):
        road = RandomRoad(f0=f0)
        q = road.profile(0.01, 5.0, 42)
        assert np.array_equal(q, road.profile(0.01, 5.0, 42))
        assert np.array_equal(
            q, road.profile(0.01, 5.0, np.random.default_rng(42)))
        assert not np.array_equal(q, road.profile(0.01, 5.0, 43))
    assert np.array_equal(RandomRoad().profile(0.01, 1.0, np.int64(7)),
                          RandomRoad().profile(0.01, 1.0, 7))


def test_profile_grid_and_initial_value():
    q = RandomRoad().profile(0.01, 3.0, 0)
    assert q.shape == time_grid(0.01, 3.0).shape == (301,)
    assert q[0] == 0.0 and np.all(q[1:] != 0.0)


def test_parameters_and_n0_invariance():
    road = RandomRoad("d")
    assert road.road_class == "D"
    assert road.gd0 == 1024e-6
    assert road.a == 0.0 and road.intensity == 0.5
    assert road.sigma == pytest.approx(2 * math.pi * 0.1 * math.sqrt(
        1024e-6 * 20.0))
    assert RandomRoad(f0=0.5).a == pytest.approx(math.pi)
    # Gd(n0) n0^2 is constant, so the reference n0 does not change the road
    other = RandomRoad(n0=0.25)
    assert other.gd0 == pytest.approx(1024e-6 * (0.25 / 0.1) ** -2)
    assert other.sigma == pytest.approx(road.sigma, rel=1e-14)
    A, B, W = road.state_space()
    assert A.shape == B.shape == (1, 1) and A[0, 0] == 0.0
    assert B[0, 0] == road.sigma and W == 0.5
    with pytest.raises(AttributeError):
        road.speed = 10.0


def test_iso8608_table_and_psd():
    assert list(ISO8608_GD) == list("ABCDEFGH")
    assert ISO8608_GD["A"] == 16e-6 and ISO8608_GD["D"] == 1024e-6
    values = list(ISO8608_GD.values())
    assert np.allclose(np.divide(values[1:], values[:-1]), 4.0)
    with pytest.raises(TypeError):
        ISO8608_GD["D"] = 2048e-6
    assert iso8608_psd(0.1, "d") == 1024e-6
    g = iso8608_psd([0.05, 0.1, 0.2], "B")
    assert np.allclose(g, [4 * 64e-6, 64e-6, 64e-6 / 4], rtol=1e-14)
    assert isinstance(iso8608_psd(1.0), float)


def test_step_road_values_and_grid_landing():
    t = time_grid(0.01, 5.0)
    q = StepRoad().profile(0.01, 5.0)
    k = 200
    assert np.all(q[:k] == 0.0) and np.all(q[k:] == 0.02)
    assert t[k - 1] < 2.0 and t[k] == pytest.approx(2.0, abs=1e-12)
    # 0.3 / 0.1 = 2.9999999999999996 in floating point: still index 3
    q = StepRoad(-0.05, 0.3).profile(0.1, 1.0)
    assert np.array_equal(q, [0, 0, 0, -0.05, -0.05, -0.05, -0.05,
                              -0.05, -0.05, -0.05, -0.05])
    assert np.all(StepRoad(time=0).profile(0.5, 2.0) == 0.02)
    q = StepRoad(time=2.0).profile(0.5, 2.0)
    assert np.array_equal(q, [0, 0, 0, 0, 0.02])


@pytest.mark.parametrize("kwargs, match", [
    ({"road_class": "Z"},
     r"RandomRoad\.road_class must be one of 'A'-'H' .*got 'Z'"),
    ({"road_class": 4}, r"road_class must be one of .*got 4"),
    ({"speed": 0.0}, r"RandomRoad\.speed must be a finite real number > 0, "
                     r"got 0\.0"),
    ({"speed": math.inf}, r"RandomRoad\.speed .*> 0, got inf"),
    ({"speed": "20"}, r"RandomRoad\.speed .*got '20'"),
    ({"n0": -0.1}, r"RandomRoad\.n0 must be a finite real number > 0, "
                   r"got -0\.1"),
    ({"n0": math.nan}, r"RandomRoad\.n0 .*got nan"),
    ({"f0": -1.0}, r"RandomRoad\.f0 must be a finite real number >= 0, "
                   r"got -1\.0"),
    ({"f0": True}, r"RandomRoad\.f0 .*got True"),
])
def test_random_road_validation(kwargs, match):
    with pytest.raises(ValueError, match=match):
        RandomRoad(**kwargs)


@pytest.mark.parametrize("kwargs, match", [
    ({"height": math.nan}, r"StepRoad\.height must be a finite real number, "
                           r"got nan"),
    ({"height": None}, r"StepRoad\.height .*got None"),
    ({"time": -1.0}, r"StepRoad\.time must be a finite real number >= 0, "
                     r"got -1\.0"),
    ({"time": math.inf}, r"StepRoad\.time .*got inf"),
])
def test_step_road_validation(kwargs, match):
    with pytest.raises(ValueError, match=match):
        StepRoad(**kwargs)


@pytest.mark.parametrize("dt, horizon, match", [
    (0.0, 1.0, r"dt must be a finite real number > 0, got 0\.0"),
    (math.nan, 1.0, r"dt .*got nan"),
    (0.1, -1.0, r"horizon must be a finite real number > 0, got -1\.0"),
    (0.1, None, r"horizon .*got None"),
    (0.3, 1.0, r"horizon = 1\.0 must be an integer multiple of dt = 0\.3 "
               r"\(got horizon/dt = 3\.33+\d*\); choose e\.g\. "
               r"horizon = 3 \* dt"),
    (1.0, 1e-12, r"horizon = 1e-12 is shorter than dt = 1\.0; "
                 r"choose horizon >= dt"),
    (1.0, 1.5, r"horizon = 1\.5 must be an integer multiple of dt"),
])
def test_time_grid_validation(dt, horizon, match):
    with pytest.raises(ValueError, match=match):
        time_grid(dt, horizon)
    with pytest.raises(ValueError, match=match):
        RandomRoad().profile(dt, horizon, 0)
    with pytest.raises(ValueError, match=match):
        StepRoad(time=0.0).profile(dt, horizon)


def test_time_grid_tolerance():
    # 1e-9 relative: 0.7 / 0.1 = 6.999999999999999 is accepted
    assert time_grid(0.1, 0.7).size == 8
    assert time_grid(0.1, 0.7 * (1 + 5e-10)).size == 8
    with pytest.raises(ValueError, match="integer multiple"):
        time_grid(0.1, 0.7 * (1 + 5e-9))


def test_step_road_grid_errors():
    with pytest.raises(ValueError, match=r"StepRoad\.time = 2\.005 must be an "
                       r"integer multiple of dt = 0\.01 .*choose e\.g\."):
        StepRoad(time=2.005).profile(0.01, 5.0)
    with pytest.raises(ValueError, match=r"StepRoad\.time = 2\.0 is beyond "
                       r"horizon = 1\.0; use horizon >= 2\.0"):
        StepRoad().profile(0.01, 1.0)


@pytest.mark.parametrize(
    "rng", [None, 1.5, "0", True, np.random.RandomState(0)])
def test_profile_rejects_bad_rng(rng):
    with pytest.raises(TypeError, match=r"rng must be a numpy\.random\."
                       r"Generator or an int seed, got .*default_rng"):
        RandomRoad().profile(0.01, 1.0, rng)


@pytest.mark.parametrize("n, match", [
    (0.0, r"n must be finite and > 0 cycles/m, got \[0\.0\]"),
    ([0.1, -1.0, math.inf], r"got \[-1\.0, inf\]"),
])
def test_iso8608_psd_validation(n, match):
    with pytest.raises(ValueError, match=match):
        iso8608_psd(n)
    with pytest.raises(ValueError, match=r"road_class must be one of"):
        iso8608_psd(0.1, "I")


# ---------------------------------------------------------------- RoadProfile

def test_road_profile_carries_its_grid():
    dt, horizon = 0.01, 0.5
    road = RandomRoad("C", 15.0)
    prof = road.sample(dt, horizon, 4)
    # the random walk rebuilt from the same numpy normals (f0 = 0: cumulative sum)
    e = math.sqrt(road.sigma**2 * road.intensity * dt) * np.random.default_rng(4).standard_normal(50)
    np.testing.assert_allclose(prof.values, np.concatenate([[0.0], np.cumsum(e)]), rtol=1e-12)
    assert prof.samples == 50 and len(prof) == 51 and prof.dt == dt
    assert prof.horizon == pytest.approx(horizon, rel=1e-15)
    np.testing.assert_allclose(prof.time, np.linspace(0.0, horizon, 51), rtol=1e-12)
    np.testing.assert_array_equal(np.asarray(prof), prof.values)
    with pytest.raises(ValueError):
        prof.values[0] = 1.0                     # read-only
    step = StepRoad(0.1, 0.2).sample(dt, horizon)
    assert step.values[19] == 0 and step.values[20] == 0.1 and step.time[20] == pytest.approx(0.2)


@pytest.mark.parametrize("values, dt, match", [
    ([0.0], 0.1, "n \\+ 1 >= 2"), ([[[0.0, 1.0]]], 0.1, "1-D"), ([[0.0], [1.0]], 0.1, "1-D"),
    ([0.0, math.nan], 0.1, "finite"),
    ([0.0, 1.0], 0.0, "dt"),
])
def test_road_profile_validation(values, dt, match):
    with pytest.raises(ValueError, match=match):
        RoadProfile(values, dt)


def test_each_road_carries_its_hold():
    """The random road is linear between its samples, the step held (models.road);
    a plain array follows the stated rule (linear); a bad hold is named."""
    assert RandomRoad().sample(0.01, 1.0, 1).hold == "linear"
    assert StepRoad(0.1, 0.2).sample(0.01, 1.0).hold == "zero"
    assert hold_of(np.zeros(3)) == "linear" and hold_of(RoadProfile([0, 1], 1.0, "zero")) == "zero"
    prof = RoadProfile([0.0, 1.0, 3.0], 0.5, "zero")
    assert prof.replace([1.0, 2.0, 4.0]).hold == "zero"
    with pytest.raises(ValueError, match="'linear' .* or 'zero'"):
        RoadProfile([0.0, 1.0], 0.1, "first")
    two = RoadProfile([[0.0, 1.0, 2.0], [5.0, 5.0, 6.0]], 0.1)   # one row per input
    assert two.samples == 2 and len(two) == 3


@pytest.mark.parametrize("hold", ["linear", "zero"])
def test_increments_over_each_sample(hold):
    """du_k = u_{k+1} - u_k for the linear hold (0 at the end of n values: the last
    interval held), 0 for the held one; rows are inputs."""
    v = np.array([0.0, 1.0, 3.0, 6.0])
    lin = hold == "linear"
    np.testing.assert_array_equal(increments(v, 3, hold), [1.0, 2.0, 3.0] if lin else 0)
    np.testing.assert_array_equal(increments(v[:3], 3, hold), [1.0, 2.0, 0.0] if lin else 0)
    np.testing.assert_array_equal(increments(np.vstack([v, -v]), 3, hold),
                                  [[1, 2, 3], [-1, -2, -3]] if lin else np.zeros((2, 3)))


def test_welch_psd_matches_scipy():
    signal = pytest.importorskip("scipy.signal")
    from models.road import welch_psd
    x = np.cumsum(np.random.default_rng(3).standard_normal(20000))
    f, G = welch_psd(x, 1e-3, 1024)
    fs, Gs = signal.welch(x, fs=1e3, window="hann", nperseg=1024, noverlap=512,
                          detrend="linear")
    np.testing.assert_allclose(f, fs)
    np.testing.assert_allclose(G, Gs, rtol=1e-10)
    with pytest.raises(ValueError, match="fewer than one Welch segment"):
        welch_psd(x[:100], 1e-3, 1024)


def test_spatial_psd_is_welch_in_space():
    """Sampling in time at speed v is sampling in space every v dt: scipy's
    Welch at that spatial rate gives G(n) directly."""
    signal = pytest.importorskip("scipy.signal")
    from models.road import spatial_psd
    x = np.cumsum(np.random.default_rng(4).standard_normal(20000))
    dt, v = 1e-3, 20.0
    n, G, f = spatial_psd(x, dt, v, 1024)
    ns, Gs = signal.welch(x, fs=1 / (v * dt), window="hann", nperseg=1024, noverlap=512,
                          detrend="linear")
    np.testing.assert_allclose(n, ns[1:])
    np.testing.assert_allclose(G, Gs[1:], rtol=1e-10)
    np.testing.assert_allclose(f, v * n)
    assert n[0] > 0
