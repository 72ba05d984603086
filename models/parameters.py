"""Quarter-car parameters as frozen dataclasses (defaults: the paper's Table 3).

Every field carries its unit in its docstring and its admissible values in a
:class:`Rule`. The rules are data (:meth:`PassiveParameters.rules`), so the
same rule checks one dataclass in ``__post_init__`` and, vectorised, a whole
array of raw parameter vectors (:meth:`models.Model.check_p`). A refused value
raises a :class:`ValueError` that names the field, the value and the rule, so a
bad ``--param`` on the command line or a bad design in a sweep fails at the
boundary, not deep inside a simulation.

A value must be a real number: ``bool`` and ``numpy.bool_`` (which Python
counts as integers), strings, complex numbers and NaN are refused, whatever
the bounds. Accepted values are stored as ``float``.
"""

from dataclasses import asdict, dataclass, fields, replace
import math
from numbers import Real

import numpy as np

__all__ = ["ParameterSet", "PassiveParameters", "TwinParameters", "ActiveParameters",
           "GRAVITY", "Rule", "admitted", "is_real", "POSITIVE", "NONNEGATIVE", "FINITE"]

GRAVITY = 9.81
"""Gravitational acceleration used for the static tire load, m/s^2."""


@dataclass(frozen=True)
class Rule:
    """Admissible values of one parameter field.

    A value is admitted when it is a real number (not a bool), not NaN,
    ``> lower`` (``>= lower`` when ``strict`` is False) and finite (``+inf``
    admitted when ``finite`` is False).

    Attributes
    ----------
    lower : float
        Lower bound.
    strict : bool
        The bound itself is excluded.
    finite : bool
        ``+inf`` is refused.
    hint : str
        Why, or what to give instead (appended to the message in brackets).
    """

    lower: float = 0.0
    strict: bool = True
    finite: bool = True
    hint: str = ""

    @property
    def text(self):
        """The rule in words, e.g. ``finite and > 0``."""
        return (("finite and " if self.finite else "") + (">" if self.strict else ">=")
                + f" {self.lower:g}" + (f" ({self.hint})" if self.hint else ""))

    def admits(self, values):
        """Boolean mask of the admitted entries of a float array (vectorised)."""
        return admitted(values, self.lower, self.strict, self.finite)

    def message(self, where, value):
        """The refusal ``<where> = <value> is not allowed: it must be <rule>``."""
        kind = ""
        if isinstance(value, (complex, np.complexfloating)):
            kind = "; got a complex number, give a real one"
        elif not is_real(value):
            kind = f"; got a {type(value).__name__}, give a number"
        return f"{where} = {value!r} is not allowed: it must be {self.text}{kind}"

    def check(self, where, value):
        """``float(value)`` when admitted; ValueError (:meth:`message`) otherwise."""
        try:
            ok = is_real(value) and bool(self.admits(float(value)))
        except OverflowError:  # an int too large for a float
            ok = False
        if not ok:
            raise ValueError(self.message(where, value))
        return float(value)


def admitted(values, lower, strict, finite):
    """The test of :class:`Rule`, broadcast over arrays of values and of rule fields.

    ``values`` ``(..., n)`` against ``lower``, ``strict``, ``finite`` ``(n,)``
    (one rule per column) or scalars: True where the value is admitted.

    Parameters
    ----------
    values : array_like of float, shape (..., n)
        Values to test (converted to float).
    lower : float or array_like of float, shape (n,)
        Lower bound of each column (:attr:`Rule.lower`).
    strict : bool or array_like of bool, shape (n,)
        The bound itself is excluded (:attr:`Rule.strict`).
    finite : bool or array_like of bool, shape (n,)
        ``+inf`` is refused (:attr:`Rule.finite`).

    Returns
    -------
    numpy.ndarray of bool
        True where the value is admitted (NaN never is), in the broadcast
        shape of ``values`` and the rule fields.
    """
    v = np.asarray(values, float)
    with np.errstate(invalid="ignore"):
        ok = np.where(strict, v > lower, v >= lower)
        ok &= ~np.asarray(finite) | np.isfinite(v)
    return ok & ~np.isnan(v)


def is_real(value):
    """True for a real number that is not a bool (Python's or numpy's)."""
    return isinstance(value, Real) and not isinstance(value, (bool, np.bool_))


POSITIVE = Rule()
"""Finite and > 0: masses, stiffnesses, damping coefficients."""
NONNEGATIVE = Rule(strict=False)
"""Finite and >= 0: the controller gains."""
FINITE = Rule(lower=-math.inf)
"""Any finite real number (a height that may be negative)."""


class ParameterSet:
    """What every frozen parameter dataclass offers: field names, a plain
    mapping, a validated copy and the static tire load (``ms``, ``mu``)."""

    @classmethod
    def names(cls):
        """Field names in declaration order."""
        return tuple(f.name for f in fields(cls))

    def as_dict(self):
        """Plain ``{name: value}`` mapping."""
        return asdict(self)

    def replace(self, **changes):
        """A copy with some fields changed (validated again, by the same rules).

        Parameters
        ----------
        **changes
            New field values by name, in the field's unit; real numbers are
            stored as ``float``.

        Returns
        -------
        ParameterSet
            A new instance of the same class; ``self`` is unchanged.

        Raises
        ------
        ValueError
            For a name that is not a field of this parameter set, or a value
            its rule refuses (a bool or a string is not converted).
        """
        unknown = sorted(set(changes) - set(self.names()))
        if unknown:
            raise ValueError(
                f"unknown parameter(s) {', '.join(unknown)} for "
                f"{type(self).__name__}: choose from {', '.join(self.names())}")
        return replace(self, **{k: float(v) if is_real(v) else v for k, v in changes.items()})

    @property
    def static_tire_load(self):
        """Static wheel load (ms + mu) g, N."""
        return (self.ms + self.mu) * GRAVITY


@dataclass(frozen=True)
class PassiveParameters(ParameterSet):
    """Passive quarter car: body, wheel, tire spring and one spring-damper strut."""

    ms: float = 300.0
    """Sprung (body) mass, kg."""
    mu: float = 40.0
    """Unsprung (wheel) mass, kg."""
    kt: float = 20000.0
    """Tire stiffness, N/m."""
    c1: float = 1000.0
    """Suspension damping coefficient, N s/m."""
    k1: float = 15000.0
    """Suspension stiffness, N/m."""

    _rules = {"ms": POSITIVE, "mu": POSITIVE, "kt": POSITIVE, "c1": POSITIVE,
              "k1": POSITIVE}

    def __post_init__(self):
        rules = self.rules()
        for name in self.names():
            value = rules[name].check(f"{type(self).__name__}.{name}", getattr(self, name))
            object.__setattr__(self, name, value)

    @classmethod
    def rules(cls):
        """``{field: Rule}`` for every field, in declaration order.

        Raises
        ------
        TypeError
            A field without a rule (a defect of the class, found at first use).
        """
        missing = [n for n in cls.names() if n not in cls._rules]
        if missing:
            raise TypeError(f"{cls.__name__}: field(s) {', '.join(missing)} have no Rule in "
                            "_rules: every parameter must declare its admissible values")
        return {n: cls._rules[n] for n in cls.names()}

@dataclass(frozen=True)
class TwinParameters(PassiveParameters):
    """Twin-accumulator strut: c1 in parallel with [k1 in series with (k2 || c2)]."""

    c2: float = 1000.0
    """Damping of the second throttle valve (in parallel with k2), N s/m."""
    k2: float = 15000.0
    """Stiffness of the second accumulator (in parallel with c2), N/m."""

    _rules = {**PassiveParameters._rules, "k2": POSITIVE,
              "c2": Rule(hint="c2 -> 0 makes the massless node equation "
                              "k1 (x3 - xs) = k2 (xu - x3) + c2 (xu' - x3') singular")}


@dataclass(frozen=True)
class ActiveParameters(TwinParameters):
    """Active twin-accumulator strut with a PI controller on body acceleration."""

    kp: float = 0.0
    """Proportional gain on the body-acceleration error, N s^2/m (= kg)."""
    ki: float = 1904.0
    """Integral gain on the body-acceleration error, N s/m (the paper's Table 8,
    random road; ``design.paper.TABLE8`` reads it from here)."""
    fmax: float = math.inf
    """Actuator force limit |Fa| <= fmax, N (inf: no saturation)."""

    _rules = {**TwinParameters._rules, "kp": NONNEGATIVE, "ki": NONNEGATIVE,
              "fmax": Rule(finite=False, hint="use inf for an unlimited actuator")}

    @classmethod
    def from_twin(cls, twin_params, **gains):
        """The active strut on a twin-accumulator network.

        Parameters
        ----------
        twin_params : TwinParameters or mapping
            The passive network the controller acts on (fields beyond the
            strut's, such as another design's gains, are ignored; strut
            fields a mapping leaves out keep their defaults).
        **gains
            ``kp``, ``ki``, ``fmax`` (the defaults of this class when omitted).

        Returns
        -------
        ActiveParameters
        """
        tp = twin_params if isinstance(twin_params, dict) else twin_params.as_dict()
        return cls(**{k: v for k, v in tp.items() if k in TwinParameters.names()}, **gains)
