"""Bad input is refused at the boundary instead of giving meaningless numbers:
bools and strings as parameters, raw parameter vectors outside the
dataclass rules, non-finite road samples.

Oracles: the physical rules stated in the README (positive masses,
stiffnesses and damping; non-negative gains; a positive force limit), the
exact values placed in the input, and the dataclass itself for the claim that
raw vectors follow the same rules.
"""

import math
import re

import numpy as np
import pytest

from design.evaluate.shooting import MultipleShooting
from design.evaluate.stationary import Stationary
from models import active, active_pi, passive, twin
from models.parameters import ActiveParameters, PassiveParameters, TwinParameters
from models.road import RandomRoad

CLASSES = (PassiveParameters, TwinParameters, ActiveParameters)
FIELDS = [(cls, name) for cls in CLASSES for name in cls.names()]

# Rules as the README states them, independent of the code's tables.
POSITIVE = {"ms", "mu", "kt", "c1", "k1", "c2", "k2"}
NONNEGATIVE = {"kp", "ki"}


def test_every_field_of_every_class_has_a_rule():
    for cls in CLASSES:
        assert set(cls.rules()) == set(cls.names())


@pytest.mark.parametrize("cls, name", FIELDS)
@pytest.mark.parametrize("bad", [True, False])
def test_bools_are_refused_in_every_field(cls, name, bad):
    with pytest.raises(ValueError, match=rf"{cls.__name__}\.{name} = {bad!r} is not "
                       r"allowed: it must be .*got a bool, give a number"):
        cls(**{name: bad})


@pytest.mark.parametrize("cls, name", FIELDS)
@pytest.mark.parametrize("bad", [True, np.True_, "300", 1 + 0j])
def test_replace_does_not_convert_bools_strings_or_complex(cls, name, bad):
    with pytest.raises(ValueError, match=rf"{cls.__name__}\.{name} = .* is not allowed"):
        cls().replace(**{name: bad})


@pytest.mark.parametrize("cls, name", FIELDS)
def test_accepted_values_are_stored_as_floats(cls, name):
    value = 7 if name != "fmax" else 12  # an int, admitted by every rule
    p = cls(**{name: np.int64(value)})
    assert type(getattr(p, name)) is float and getattr(p, name) == value


def _admitted(name, v):
    """The README's rule for field ``name`` (independent of the code)."""
    if math.isnan(v):
        return False
    if name in POSITIVE:
        return math.isfinite(v) and v > 0
    if name in NONNEGATIVE:
        return math.isfinite(v) and v >= 0
    return v > 0  # fmax: inf allowed


EDGE = [0.0, -0.0, 1e-300, -1e-300, -1.0, 1.0, 1e300, math.inf, -math.inf, math.nan]


@pytest.mark.parametrize("factory", [passive, twin, lambda: active_pi(saturated=True),
                                     lambda: active_pi("skyhook"), active])
def test_raw_vectors_follow_the_stated_rules(factory):
    m = factory()
    base = m.p(fmax=5000.0) if "fmax" in m.parameters else m.p()
    rows, verdicts = [], []
    for j, name in enumerate(m.parameters):
        for v in EDGE:
            row = base.copy()
            row[j] = v
            rows.append(row)
            verdicts.append(_admitted(name, v))
            if verdicts[-1]:
                m.check_p(row)
            else:
                with pytest.raises(ValueError, match=rf"model {m.name!r}: {name} = "
                                   rf"{re_float(v)} is not allowed: it must be"):
                    m.check_p(row)
    good = np.array([r for r, ok in zip(rows, verdicts) if ok])
    np.testing.assert_array_equal(m.check_p(good), good)
    bad = np.vstack([good, rows[verdicts.index(False)]])
    with pytest.raises(ValueError, match=rf"row {len(good)} of the parameter vectors"):
        m.check_p(bad)


def re_float(v):
    """``repr(v)`` as a regular expression."""
    return re.escape(repr(float(v)))



@pytest.mark.parametrize("bad", [[True] * 7, np.ones(7, bool), ["1"] * 7,
                                 np.ones(7, complex)])
def test_raw_vectors_of_bools_strings_or_complex_are_refused(bad):
    with pytest.raises(ValueError, match=r"ms = .* is not allowed: it must be a real number"):
        twin().check_p(bad)


def test_a_bool_inside_a_list_is_refused():
    p = list(twin().p())
    p[3] = True
    with pytest.raises(ValueError, match=r"c1 = True is not allowed: it must be a real number"):
        twin().check_p(p)


@pytest.fixture(scope="module")
def short():
    m = twin()
    return m, MultipleShooting(m, 200, 1e-3, jit=False), np.zeros(201)


def test_run_refuses_a_negative_body_mass(short):
    m, ev, road = short
    p = m.p()
    p[0] = -300.0
    with pytest.raises(ValueError, match=r"ms = -300\.0 is not allowed: it must be finite and > 0"):
        ev.run(road, p)


def test_criteria_refuses_a_nan_design_naming_its_row(short):
    m, ev, road = short
    P = np.tile(m.p(), (4, 1))
    P[2, m.parameters.index("k2")] = np.nan
    with pytest.raises(ValueError, match=r"row 2 of the parameter vectors, k2 = nan"):
        ev.criteria(road, P)


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_a_non_finite_road_sample_is_refused_with_its_index(short, value):
    m, ev, road = short
    road = np.sin(np.arange(201) * 1e-2) * 0.01
    road[123] = value
    with pytest.raises(ValueError, match=rf"road has a non-finite value {re_float(float(value))}"
                       r" at sample 123 \(t = 0\.123 s"):
        ev.run(road, m.p())
    with pytest.raises(ValueError, match=r"at sample 123"):
        ev.criteria(road, m.p()[None, :])


def test_a_non_finite_input_matrix_entry_is_refused_with_input_and_sample():
    m = active()
    ev = MultipleShooting(m, 50, 1e-3, jit=False)
    U = np.zeros((2, 50))
    U[1, 7] = np.nan
    with pytest.raises(ValueError, match=r"at input 1 \(fa\), sample 7"):
        ev.run(U, m.p())


@pytest.mark.parametrize("factory, name, value", [(twin, "c1", -200.0),
                                                  (lambda: active_pi("skyhook"), "ki", -1900.0),
                                                  (twin, "ms", np.nan)])
def test_stationary_refuses_raw_vectors_outside_the_rules(factory, name, value):
    m = factory()
    st = Stationary(m, RandomRoad())
    p = m.p()
    p[m.parameters.index(name)] = value
    with pytest.raises(ValueError, match=rf"{name} = {re_float(value)} is not allowed"):
        st.criteria(p)
    with pytest.raises(ValueError, match=rf"row 1 of the parameter vectors, {name}"):
        st.criteria(np.vstack([m.p(), p]))


@pytest.mark.parametrize("cls, name", [(TwinParameters, "ms"), (ActiveParameters, "fmax")])
def test_an_int_too_large_for_a_float_is_refused_not_overflowed(cls, name):
    with pytest.raises(ValueError, match=rf"{cls.__name__}\.{name} = 1000.* is not allowed"):
        cls(**{name: 10 ** 400})
    row = [1.0] * 6 + [-10 ** 400]
    with pytest.raises(ValueError, match=r"row 1 of the parameter vectors, k2 = -1000.* it "
                       r"must be finite"):
        twin().check_p([[1.0] * 7, row])


@pytest.mark.parametrize("road", [np.full(201, 1j), np.zeros(201, bool)])
def test_a_complex_or_bool_road_is_refused(short, road):
    m, ev, _ = short
    with pytest.raises(ValueError, match=r"road must hold real numbers"):
        ev.run(road, m.p())
