"""Tests of the optima and the scheduler check of design.sweep.run, and of the road
descriptions of models.road.

The computed optima are checked against a brute-force minimum of the
stationary cost written out by hand (the criteria of
:class:`design.evaluate.stationary.Stationary`, the passive reference and the weights
of Table 4), not against the optimisers; the optima files are written here by
hand; the scheduler check against a socket listening on this machine.
"""
import socket

import numpy as np
import pytest

from design.paper import TABLE3, TABLE5_BOUNDS, WEIGHTS
from design.problem.scenario import Scenario
from design.evaluate.stationary import Stationary
from design.sweep import check_scheduler, read_optima, sweep_optima
from models import passive, twin
from models.road import RandomRoad, StepRoad


# ----------------------------------------------------------------- read_optima

def test_read_optima_takes_the_first_row_of_each_method_exactly(tmp_path):
    path = tmp_path / "opt.csv"
    path.write_text("method,c2,k2,cost,k1\n"
                    "es,950.1234567890123,17000.000000000004,0.30000000000000004,15000\n"
                    "ipopt,900,18000.5,0.6999999999999999,15001\n"
                    "es,1,2,3,4\n")
    optima = read_optima(path, ["c2", "k2"])
    assert list(optima) == ["ES", "IPOPT"]
    assert optima["ES"] == {"k1": 15000.0, "c2": 950.1234567890123, "k2": 17000.000000000004,
                            "cost": 0.30000000000000004}  # Table 5 order, then the cost
    assert list(optima["ES"]) == ["k1", "c2", "k2", "cost"]
    assert optima["IPOPT"]["cost"] == 0.6999999999999999


@pytest.mark.parametrize("text, match", [
    ("method,cost\nes,0.7\nipopt,0.69\n", "no column.*c2"),
    ("method,c2,cost\nes,900,0.7\n", "no rows method = es and ipopt"),
    (None, "not a readable CSV"),
])
def test_read_optima_refuses_a_file_without_the_optima(tmp_path, text, match):
    path = tmp_path / "opt.csv"
    if text is None:
        path.mkdir()
    else:
        path.write_text(text)
    with pytest.raises(ValueError, match=match):
        read_optima(path, ["c2"])


# ----------------------------------------------------------------- sweep_optima

def _stationary_cost(c2, scenario):
    """The normalised stationary cost of the twin car with ``c2``, by hand."""
    road = RandomRoad(scenario.road_class, scenario.speed, f0=scenario.f0)
    m, ref = twin(), passive()
    c = Stationary(m, road).criteria(m.p(**{**TABLE3["twin"].__dict__, "c2": c2}))
    cr = Stationary(ref, road).criteria(ref.p())
    return (WEIGHTS.acc * c["acc_wk_rms"] / cr["acc_wk_rms"]
            + WEIGHTS.dtl * c["dtl_rms"] / cr["dtl_rms"]
            + WEIGHTS.sws * c["sws_rms"] / cr["sws_rms"])


def test_sweep_optima_reach_the_brute_force_minimum():
    scenarios = Scenario(seeds=(1, 2), speed=15.0).per_seed()
    bounds = {"c2": TABLE5_BOUNDS["c2"]}
    optima, sources = sweep_optima(scenarios, ["c2"], bounds, stationary=True,
                                   max_generations=15, lam=12, mu=3)
    c2 = np.linspace(*bounds["c2"], 401)
    cost = np.array([_stationary_cost(x, scenarios[0]) for x in c2])
    step = c2[1] - c2[0]
    for name in ("ES", "IPOPT"):
        assert optima[name]["cost"] <= cost.min() + 1e-6
        assert optima[name]["cost"] == pytest.approx(_stationary_cost(optima[name]["c2"],
                                                                      scenarios[0]), rel=1e-9)
        assert abs(optima[name]["c2"] - c2[cost.argmin()]) <= step
    assert "mean over 1 scenario(s)" in sources["ES"]  # one road: the seeds are the same
    assert "ipopt_stationary" in sources["IPOPT"]


# ----------------------------------------------------------------- check_scheduler

@pytest.mark.parametrize("address", ["http://host:8786", "tcp://:8786", "tcp://host:0",
                                     "tcp://host:99999", "tcp://host:port", "host"])
def test_check_scheduler_refuses_a_malformed_address(address):
    with pytest.raises(ValueError, match="expected tcp://HOST:PORT") as err:
        check_scheduler(address)
    assert not isinstance(err.value, ConnectionError)


def test_check_scheduler_connects():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=0, processes=False, protocol="tcp",
                                  dashboard_address=None) as cluster:
        address = cluster.scheduler_address
        check_scheduler(address)
        check_scheduler(address.removeprefix("tcp://"))  # tcp by default
    # a listener that accepts but is no scheduler (it used to pass, then hung)
    with socket.socket() as server:
        server.bind(("127.0.0.1", 0))
        server.listen()
        port = server.getsockname()[1]
        with pytest.raises(ConnectionError, match="not a Dask scheduler"):
            check_scheduler(f"tcp://127.0.0.1:{port}", timeout=0.5)
    with pytest.raises(ConnectionError, match=f"127.0.0.1:{port}: no scheduler answers"):
        check_scheduler(f"tcp://127.0.0.1:{port}", timeout=1.0)


# ----------------------------------------------------------------- road descriptions

def test_road_descriptions():
    assert RandomRoad("e", 12.5, f0=0.05).description == \
        "ISO 8608 class E random road, 12.5 m/s, f0 = 0.05 Hz"
    assert StepRoad(-0.01, 1.5).description == "step of -0.01 m at t = 1.5 s"
