"""Issue 28, class 6: valid input is not refused; a start inside any valid box.

* a study's default start outside a user's ``--bounds`` box is moved into it
  (:func:`design.problem.box.into_box`: a fraction of the range inside the
  nearest bound, of its decades on a log scale), checked against the formula
  written out here;
* ``--x0 NAME=VALUE``: the start the optimisers are handed (the ES's initial
  mean, its first evaluated point, and IPOPT's start), recorded in the inputs
  file; refused before any output folder is made when a name is unknown, a
  value not finite or outside the box;
* a ``--bounds`` range that is empty or a point is refused as typed.

The studies run in-process (``main(argv)``), on the stationary evaluator or a
one-generation ES, a few seconds in all.
"""

import json
import math

import numpy as np
import pytest

from design.optimize import methods
from design.problem.box import POINT_RTOL, START_MARGIN, check_box, into_box, is_point
from design.paper import RANDOM, TABLE5_BOUNDS, twin_problem

from _study import load_study


# ---------------------------------------------------------------- the library

def test_into_box_keeps_a_design_inside_and_moves_one_outside():
    B = np.array([[300.0, 5000.0], [1500.0, 2500.0], [10.0, 1e5]])
    x = np.array([1000.0, 1000.0, 1e6])          # inside, below, above (log)
    log = [False, False, True]
    got = into_box(x, B, log)
    assert got[0] == 1000.0                      # untouched, bit for bit
    assert got[1] == pytest.approx(1500.0 + START_MARGIN * 1000.0, rel=1e-15)
    # on a log scale the margin is of the decades: 10 * (1e4) ** 0.95
    assert got[2] == pytest.approx(10.0 * (1e5 / 10.0) ** (1 - START_MARGIN), rel=1e-12)
    assert np.all((B[:, 0] < got) & (got < B[:, 1]))


def test_a_point_range_is_refused_by_the_one_box_check():
    assert is_point(1500.0, 1500.0000001) and not is_point(1500.0, 1500.01)
    assert is_point(0.0, 0.0) and not is_point(0.0, 1e-300)
    assert POINT_RTOL < 1e-6
    with pytest.raises(ValueError, match=r"is a point"):
        check_box({"c1": (1500.0, 1500.0000001)})


def test_problem_start_is_moved_into_a_box_that_excludes_it():
    # Table 3 (c1 = 1000) lies outside c1 in 1500..2500: the start moves in, the
    # optimiser is no longer refused, the other variables keep Table 3
    p = twin_problem(RANDOM, stationary=True, bounds={**TABLE5_BOUNDS, "c1": (1500.0, 2500.0)})
    assert p.x0.tolist() == [1550.0, 15000.0, 1000.0, 15000.0]
    r = methods.minimize(p, "ipopt", max_iter=3)
    assert 1500.0 <= r.x[0] <= 2500.0


def test_problem_x0_is_the_users_start_and_is_checked():
    p = twin_problem(RANDOM, stationary=True, x0={"k2": 20000.0})
    assert p.x0.tolist() == [1000.0, 15000.0, 1000.0, 20000.0]
    with pytest.raises(ValueError, match=r"x0 k2 = 1e\+06 is outside its bounds"):
        twin_problem(RANDOM, stationary=True, x0={"k2": 1e6})
    with pytest.raises(ValueError, match=r"'ms' is not a design variable"):
        twin_problem(RANDOM, stationary=True, x0={"ms": 400.0})


# ---------------------------------------------------------------- the studies

@pytest.fixture(scope="module")
def studies():
    return {n: load_study(n) for n in ("networks", "optimize_random", "pareto", "codesign")}


@pytest.fixture
def starts(monkeypatch):
    """The start each optimiser is handed: the ES's initial mean (its first
    evaluated point) and IPOPT's start, in call order."""
    seen = []
    es, solve = methods.minimize_es, methods.solve

    def spy_es(fun, x0, *a, **k):
        seen.append(("es", np.array(x0, float)))
        return es(fun, x0, *a, **k)

    def spy_solve(problem, x0=None, *a, **k):
        seen.append(("ipopt", np.array(x0, float)))
        return solve(problem, x0, *a, **k)
    monkeypatch.setattr(methods, "minimize_es", spy_es)
    monkeypatch.setattr(methods, "solve", spy_solve)
    return seen


NET = ["--quick", "--quiet", "--vehicles", "table3", "--static-stiffness", "20000",
       "--network", "k | c | b", "--max-generations", "1"]


def test_networks_default_start_outside_the_bounds_is_moved_in(studies, starts, tmp_path):
    # refused on the old code: "start c = 1509.5 is outside its bounds (1e+06, 2e+06)"
    assert studies["networks"].main(NET + ["--bounds", "c=1e6:2e6", "--out",
                                           str(tmp_path)]) == 0
    inputs = json.loads((tmp_path / "networks_inputs.json").read_text())
    moved = 1e6 + START_MARGIN * 1e6
    assert inputs["x0"]["table3|0|k | c|20000"] == {"c": moved}
    first = [x for m, x in starts if m == "es"][0]
    assert first[0] == moved                      # the passive car's c: its ES starts there


def test_networks_x0_is_the_start_of_the_es_and_of_ipopt(studies, starts, tmp_path):
    argv = NET + ["--x0", "c=2000", "b=10", "--method", "both", "--out", str(tmp_path)]
    assert studies["networks"].main(argv) == 0
    inputs = json.loads((tmp_path / "networks_inputs.json").read_text())
    assert inputs["x0"]["table3|0|k | c | b|20000"] == {"c": 2000.0, "b": 10.0}
    # k | c (c), then k | c | b (c, b): the ES and IPOPT from the start, then IPOPT from
    # the ES optimum
    got = [(m, x.tolist()) for m, x in starts]
    assert got[0] == ("es", [2000.0]) and got[1] == ("ipopt", [2000.0])
    assert got[3] == ("es", [2000.0, 10.0]) and got[4] == ("ipopt", [2000.0, 10.0])


def test_optimize_random_in_a_box_without_table3_and_from_x0(studies, starts, tmp_path):
    base = ["--quick", "--quiet", "--no-ipopt", "--max-generations", "1", "--runs", "1"]
    out = tmp_path / "a"
    assert studies["optimize_random"].main(base + ["--bounds", "c1=1500:2500", "--out",
                                                   str(out)]) == 0
    assert starts[0][1].tolist() == [1550.0, 15000.0, 1000.0, 15000.0]
    starts.clear()
    out = tmp_path / "b"
    assert studies["optimize_random"].main(base + ["--x0", "c1=1200", "k2=20000", "--out",
                                                   str(out)]) == 0
    assert starts[0][1].tolist() == [1200.0, 15000.0, 1000.0, 20000.0]
    inputs = json.loads((out / "optimize_random_inputs.json").read_text())
    assert inputs["es"]["start"] == {"c1": 1200.0, "k1": 15000.0, "c2": 1000.0, "k2": 20000.0}
    initial = (out / "optimize_random.csv").read_text().splitlines()[1].split(",")
    assert initial[:5] == ["initial", "1200.0", "15000.0", "1000.0", "20000.0"]


REFUSED = [
    ("networks", ["--x0", "c=1e9"], "--x0 c=1e+09 is outside the box 10..30000 of c"),
    ("networks", ["--x0", "q=1"], "--x0 q: no network of this run has a free element q"),
    ("networks", ["--bounds", "q=1:2"], "--bounds q: no network of this run"),
    ("networks", ["--x0", "k=15000"], "the first spring on a spring path is solved"),
    ("optimize_random", ["--x0", "c1=nan"], "--x0 c1=nan: the start must be a finite number"),
    ("optimize_random", ["--x0", "c1=100"],
     "--x0 c1=100 is outside the box {:g}..{:g} of c1".format(*TABLE5_BOUNDS["c1"])),
    ("optimize_random", ["--bounds", "c1=1500:2500", "--x0", "c1=1400"],
     "--x0 c1=1400 is outside the box 1500..2500 of c1"),
    ("optimize_random", ["--x0", "c1=900", "c1=901"], "--x0 c1: given twice"),
    ("optimize_random", ["--fix", "c1=900", "--x0", "c1=900"],
     "--x0 c1=900: c1 is not a design variable of this run"),
    ("optimize_random", ["--bounds", "c1=1500:1500.0000001"], "c1=1500:1500.0000001 is a point"),
    ("optimize_random", ["--bounds", "c1=2500:1500"], "c1=2500:1500 is empty"),
    ("pareto", ["--x0", "c1=1e9"], "--x0 c1=1e+09 is outside the box"),
    ("codesign", ["--x0", "kp=-1"], "--x0 kp=-1 is outside the box 0..1000 of kp"),
]


@pytest.mark.parametrize("name, argv, message", REFUSED)
def test_a_bad_start_or_box_is_refused_before_any_output(studies, capsys, tmp_path, name,
                                                          argv, message):
    out = tmp_path / "new"
    assert studies[name].main(["--quick", "--quiet", *argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err
    assert not out.exists()                       # no folder made, no file written


def test_the_start_flag_is_declared_once():
    from design.study.flags import FLAGS
    f = FLAGS["--x0"]
    assert f.options["nargs"] == "+" and f.options["action"] == "extend"
    assert math.isnan(f.options["type"]("c1=nan")[1])   # the value is checked by check_x0
