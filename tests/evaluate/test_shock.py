"""Comfort measures for shocks (design.evaluate.criteria, models.weighting.with_shock).

References: hand computations on a short signal; the Gaussian value of the
VDV, E[a^4] = 3 sigma^4, with sigma from the exact stationary evaluator
(Lyapunov) and the Monte Carlo error from batch means; the exponential
running mean square solved in closed form for a held input.
"""

import math

import numpy as np
import pytest

from design.evaluate.criteria import running_rms, shock_criteria, shock_measures
from design.evaluate.shooting import MultipleShooting
from design.evaluate.stationary import Stationary
from models import passive
from models.road import RandomRoad
from models.vehicles import vehicle
from models.weighting import with_shock


def test_mtvv_crest_factor_and_vdv_by_hand():
    dt = 0.25                                  # tau = 1 s: four samples
    a = np.array([0.0, 1.0, -2.0, 0.0, 0.0, 0.0, 3.0, 0.0])
    run = running_rms(a, dt)
    by_hand = [0, 1, 5, 5, 5, 4, 9, 9]         # sum of the last four squares
    np.testing.assert_allclose(run, np.sqrt(np.array(by_hand) * dt), rtol=1e-15)
    m = shock_measures(a, dt)
    rms = math.sqrt(14 / 8)
    assert m["crest_factor"] == pytest.approx(3 / rms, rel=1e-15)
    assert m["mtvv"] == pytest.approx(math.sqrt(9 * 0.25), rel=1e-15)
    assert m["vdv"] == pytest.approx((98 * 0.25) ** 0.25, rel=1e-15)
    assert m["evdv"] == pytest.approx(1.4 * rms * 2.0 ** 0.25, rel=1e-15)
    assert m["mtvv_ratio"] == pytest.approx(1.5 / rms, rel=1e-15)
    # exponential: r_k+1 = e^(-dt) r_k + (1 - e^(-dt)) a_k^2
    r, want = 0.0, []
    for x in a:
        r = math.exp(-dt) * r + (1 - math.exp(-dt)) * x * x
        want.append(math.sqrt(r))
    np.testing.assert_allclose(running_rms(a, dt, integration="exponential"), want,
                               rtol=1e-14)


def test_iso_decides_on_the_additional_methods():
    t = np.arange(0, 20, 1e-3)
    smooth = np.sin(2 * np.pi * 1.3 * t)
    assert shock_measures(smooth, 1e-3)["additional_methods"] == 0.0
    shock = smooth * 0.05
    shock[10000:10020] += 5.0                  # a 20 ms shock
    m = shock_measures(shock, 1e-3)
    assert m["crest_factor"] > 9 and m["additional_methods"] == 1.0


@pytest.fixture(scope="module")
def gaussian():
    """Wk acceleration of the compact car on a long class-D road, after 10 s."""
    car = passive(vehicle("compact").passive())
    model = with_shock(car)
    dt, T = 2e-3, 410.0
    road = RandomRoad("D", 20.0).sample(dt, T, 11)
    ev = MultipleShooting(model, road.samples, dt)
    res = ev.run(road, model.p(), window=(10.0, T))
    sigma = Stationary(car, RandomRoad("D", 20.0)).criteria(car.p())["acc_wk_rms"]
    return ev, res, sigma, dt, T - 10.0


def test_accumulated_vdv_and_mtvv_equal_the_history(gaussian):
    ev, res, _, dt, T = gaussian
    assert ev.fast  # the fast path accumulates them
    got = shock_criteria(res.criteria, T)
    aw = res.history["acc_wk"].to_numpy()[round(10.0 / dt):]
    ref = shock_measures(aw, dt, integration="exponential")
    for k in ("crest_factor", "vdv", "evdv", "vdv_ratio"):
        assert got[f"acc_wk_{k}"] == pytest.approx(ref[k], rel=1e-11), k
    # the running state (RK4 of the ODE) against the closed form for held samples
    assert got["acc_wk_mtvv"] == pytest.approx(ref["mtvv"], rel=1e-3)


def test_vdv_of_a_gaussian_acceleration(gaussian):
    _, res, sigma, dt, T = gaussian
    aw = res.history["acc_wk"].to_numpy()[round(10.0 / dt):]
    vdv = shock_criteria(res.criteria, T)["acc_wk_vdv"]
    # batch means of a^4 over 20 s blocks: the Monte Carlo error of the dose
    blocks = (aw[: aw.size // 10000 * 10000] ** 4).reshape(-1, 10000).mean(axis=1)
    rel = blocks.std(ddof=1) / math.sqrt(blocks.size) / blocks.mean() / 4  # of the 4th root
    assert rel < 0.03
    assert vdv == pytest.approx(3 ** 0.25 * sigma * T ** 0.25, rel=4 * rel)


def test_the_square_keeps_the_linear_fast_path():
    model = with_shock(passive(), running=False)
    ev = MultipleShooting(model, 100, 1e-3)
    assert ev.linear and ev.fast and "acc_wk_running" not in model.outputs
    with pytest.raises(ValueError, match="with_shock"):
        shock_criteria({"acc_wk_rms": 1.0, "acc_wk_peak": 2.0}, 1.0)
