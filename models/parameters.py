"""Quarter-car parameters as frozen dataclasses (defaults: the paper's Table 3).

Every field carries its unit in its docstring. Validation happens in
``__post_init__`` and raises a :class:`ValueError` that names the field, the
value and the rule, so a bad ``--param`` on the command line or a bad design in
a sweep fails at the boundary, not deep inside a simulation.
"""

from dataclasses import asdict, dataclass, fields, replace
import math

import numpy as np

__all__ = ["PassiveParameters", "TwinParameters", "ActiveParameters", "GRAVITY"]

GRAVITY = 9.81
"""Gravitational acceleration used for the static tire load, m/s^2."""


def _check_positive(obj, names, hint=None):
    for name in names:
        value = getattr(obj, name)
        if not (isinstance(value, (int, float, np.floating, np.integer))
                and math.isfinite(value) and value > 0):
            extra = f" ({hint[name]})" if hint and name in hint else ""
            raise ValueError(
                f"{type(obj).__name__}.{name} = {value!r} is not allowed: "
                f"it must be finite and > 0{extra}")


def _check_nonnegative(obj, names):
    for name in names:
        value = getattr(obj, name)
        if not (isinstance(value, (int, float, np.floating, np.integer))
                and math.isfinite(value) and value >= 0):
            raise ValueError(
                f"{type(obj).__name__}.{name} = {value!r} is not allowed: "
                f"it must be finite and >= 0")


@dataclass(frozen=True)
class PassiveParameters:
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

    _positive = ("ms", "mu", "kt", "c1", "k1")
    _hints = {}

    def __post_init__(self):
        _check_positive(self, self._positive, self._hints)

    @classmethod
    def names(cls):
        """Field names in declaration order."""
        return tuple(f.name for f in fields(cls))

    def as_dict(self):
        """Plain ``{name: value}`` mapping."""
        return asdict(self)

    def replace(self, **changes):
        """A copy with some fields changed (validated again).

        Raises
        ------
        ValueError
            For a name that is not a field of this parameter set.
        """
        unknown = sorted(set(changes) - set(self.names()))
        if unknown:
            raise ValueError(
                f"unknown parameter(s) {', '.join(unknown)} for "
                f"{type(self).__name__}: choose from {', '.join(self.names())}")
        return replace(self, **{k: float(v) for k, v in changes.items()})

    @property
    def static_tire_load(self):
        """Static wheel load (ms + mu) g, N."""
        return (self.ms + self.mu) * GRAVITY


@dataclass(frozen=True)
class TwinParameters(PassiveParameters):
    """Twin-accumulator strut: c1 in parallel with [k1 in series with (k2 || c2)]."""

    c2: float = 1000.0
    """Damping of the second throttle valve (in parallel with k2), N s/m."""
    k2: float = 15000.0
    """Stiffness of the second accumulator (in parallel with c2), N/m."""

    _positive = PassiveParameters._positive + ("c2", "k2")
    _hints = {"c2": "c2 -> 0 makes the massless node equation "
                    "k1 (x3 - xs) = k2 (xu - x3) + c2 (xu' - x3') singular"}


@dataclass(frozen=True)
class ActiveParameters(TwinParameters):
    """Active twin-accumulator strut with a PI controller on body acceleration."""

    kp: float = 0.0
    """Proportional gain on the body-acceleration error, N s^2/m (= kg)."""
    ki: float = 1904.0
    """Integral gain on the body-acceleration error, N s/m (paper, random road)."""
    fmax: float = math.inf
    """Actuator force limit |Fa| <= fmax, N (inf: no saturation)."""

    def __post_init__(self):
        super().__post_init__()
        _check_nonnegative(self, ("kp", "ki"))
        if not (isinstance(self.fmax, (int, float, np.floating)) and self.fmax > 0
                and not math.isnan(self.fmax)):
            raise ValueError(
                f"ActiveParameters.fmax = {self.fmax!r} is not allowed: it must "
                "be > 0 (use inf for an unlimited actuator)")


def _active_from_twin(cls, twin_params, kp=0.0, ki=1904.0, **extra):
    """The PI loop (gains ``kp``, ``ki``) on the strut ``twin_params``.

    Parameters
    ----------
    twin_params : TwinParameters
        The strut (any fields of an ActiveParameters beyond the strut's are
        ignored: the gains come from ``kp``, ``ki``).
    kp : float
        Proportional gain, kg (N s^2/m).
    ki : float
        Integral gain, N s/m.
    **extra
        Other ActiveParameters fields (``fmax``).

    Returns
    -------
    ActiveParameters
    """
    strut = {k: getattr(twin_params, k) for k in TwinParameters.names()}
    return cls(**strut, kp=float(kp), ki=float(ki), **extra)


ActiveParameters.from_twin = classmethod(_active_from_twin)
