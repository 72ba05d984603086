r"""Semi-active damping laws: the commanded coefficient from what a damper ECU measures.

A law is a CasADi expression of the :class:`Measurements` and of its gains
(design variables, parameters of the model): the *raw* command, in N s/m.
The strut (:mod:`models.semi_active`) clips it to the damper's range,
:math:`c_{cmd} = \mathrm{clip}(\text{raw}, c_{min}, c_{max})` (or smooths the clip,
:func:`clip`), and the valve follows :math:`c_{cmd}` with its lag.

**What is measured** (the sensor set of a production system with a body and
a wheel accelerometer and a ride-height sensor at the corner):

* ``acc`` :math:`a_s` body acceleration, ``wheel_acc`` :math:`a_u` wheel (hub)
  acceleration, m/s^2;
* ``travel`` :math:`d = x_u - x_s` (ride-height sensor), m, and
  ``travel_rate`` :math:`v = \dot x_u - \dot x_s` (its derivative, assumed
  exact), m/s;
* ``vs`` :math:`\hat v_s`, the body velocity estimated as an ECU does, by
  band-limited integration of the body acceleration,
  :math:`\dot{\hat v}_s = a_s - 2\pi f_{est} \hat v_s` (a leaky integrator:
  the integral above :math:`f_{est}`, no drift below), and ``vu``
  :math:`\hat v_u = \hat v_s + v` (the estimate plus the relative velocity), m/s.

**Full information** (not measured by an ECU; for laws that assume the state,
as the LQ does): ``vs_state``, ``vu_state`` the true velocities, and
``tire_deflection`` :math:`x_o - x_u`, m. A law using them is an ideal one:
with an observer it can only do as well or worse.

Sign convention: the damper force on the body is :math:`F_d = c\,v`, the
force on the wheel :math:`-F_d`; the power it absorbs is :math:`c\,v^2 \ge 0`.

**The laws** (:data:`LAWS`; gains in N s/m unless stated):

=================  =========================================================  ===========
name               raw command                                                gains
=================  =========================================================  ===========
``constant``       :math:`c` (the passive car)                                ``c``
``skyhook``        :math:`-c_{sky} \hat v_s / v` (the skyhook force           ``c_sky``
                   :math:`-c_{sky}\hat v_s` divided by the damper velocity)
``skyhook_onoff``  :math:`c_{max}` if :math:`\hat v_s v < 0`, else            --
                   :math:`c_{min}` (two-state skyhook)
``groundhook``     :math:`c_{gnd} \hat v_u / v` (force :math:`-c_{gnd}        ``c_gnd``
                   \hat v_u` on the wheel)
``hybrid``         :math:`(-c_{sky}\hat v_s + c_{gnd}\hat v_u)/v`             ``c_sky, c_gnd``
``add``            :math:`c_{max}` if :math:`a_s v < 0`, else :math:`c_{min}`  --
``sh_add``         :math:`c_{max}` if :math:`a_s^2 \le \alpha^2 \hat v_s^2`   ``alpha`` (rad/s)
                   and :math:`\hat v_s v < 0`, or :math:`a_s^2 > \alpha^2
                   \hat v_s^2` and :math:`a_s v < 0`; else :math:`c_{min}`
``clipped_optimal``  :math:`(F_{LQ} - k_1 d)/v`, :math:`F_{LQ} = -K z`          -- (K given)
=================  =========================================================  ===========

Sources: skyhook, D. Karnopp, M. J. Crosby, R. A. Harwood, "Vibration control
using semi-active force generators", J. Eng. Ind. 96 (1974) 619-626 (on-off
and continuous); groundhook and the hybrid, M. Ahmadian, C. A. Pare, "A
quarter-car experimental analysis of alternative semiactive control methods",
J. Intell. Mater. Syst. Struct. 11 (2000) 604-612 (here in the clipped-force
form: the sum of the two ideal forces, clipped); ADD, S. M. Savaresi et al.,
"Acceleration-driven damper (ADD): an optimal control algorithm for
comfort-oriented semiactive suspensions", J. Dyn. Sys., Meas., Control 127
(2005) 218-229 (:math:`c_{max}` where :math:`\ddot x_s (\dot x_s - \dot x_u)
> 0`); the mixed law, S. M. Savaresi, C. Spelta, "Mixed sky-hook and ADD:
approaching the filtering limits of a semi-active suspension", same journal
129 (2007) 382-392 (the switching rule above, :math:`\alpha` the crossover
frequency between the two); clipped optimal control, S. J. Dyke, B. F.
Spencer, M. K. Sain, J. D. Carlson, "Modeling and control of
magnetorheological dampers for seismic response reduction", Smart Mater.
Struct. 5 (1996) 565-575 (here continuous: the coefficient nearest to the
LQ force, :func:`clipped_optimal`, with the gain of
:mod:`design.optimize.limits`). A quotient by :math:`v` is taken with
:math:`v = 0` replaced by 1 (there every coefficient gives zero force; the
clip then gives :math:`c_{min}` for a zero desired force).

**Smoothing** (for gradients): with a ``sharpness`` :math:`\beta > 0` the clip
becomes :math:`c_{min} + (c_{max} - c_{min})\, S_\beta(z)`,
:math:`z = (\text{raw} - c_{min})/(c_{max} - c_{min})`,
:math:`S_\beta(z) = [\mathrm{sp}(\beta z) - \mathrm{sp}(\beta (z - 1))]/\beta`
with the softplus :math:`\mathrm{sp}(t) = \ln(1 + e^t)`, within
:math:`\ln 2/\beta` of the clip (of the range) everywhere, inside the
range; and a switch :math:`H(x)` becomes the logistic
:math:`1/(1 + e^{-\beta x/x_{ref}})` with the law's reference magnitude
:math:`x_{ref}` (products of :data:`ACC_REF` and :data:`VELOCITY_REF`).
Both tend to the exact law as :math:`\beta \to \infty`.

A new law is a few lines (:class:`Law`)::

    relative = Law("relative", lambda m, g: g["c0"] + g["g_d"] * m.travel ** 2,
                   gains={"c0": Gain(1000.0, (100.0, 5000.0)),
                          "g_d": Gain(1e6, (0.0, 1e7), "N s/m^3")})
"""

from dataclasses import dataclass, field
from numbers import Real
import math

import casadi as ca
import numpy as np

__all__ = ["Gain", "Law", "Measurements", "LAWS", "MEASURED", "FULL_INFORMATION", "law",
           "clip", "step", "safe_quotient", "clipped_optimal", "ACC_REF", "VELOCITY_REF"]

MEASURED = ("acc", "wheel_acc", "travel", "travel_rate", "vs", "vu")
"""The sensor signals a law may use (:class:`Measurements`)."""

FULL_INFORMATION = ("vs_state", "vu_state", "tire_deflection")
"""State signals no ECU measures, for laws that assume full information."""

ACC_REF = 1.0
"""Reference acceleration of a smoothed switch, m/s^2."""
VELOCITY_REF = 0.1
"""Reference velocity of a smoothed switch, m/s."""


@dataclass(frozen=True)
class Gain:
    """A gain of a law: its default, its design bounds, its unit.

    Attributes
    ----------
    default : float
    bounds : (float, float)
        The design range (lower < upper), in ``unit``.
    unit : str
    lower_rule : float
        Values below are refused (default 0: gains are >= 0).
    """

    default: float
    bounds: tuple = (0.0, 1e4)
    unit: str = "N s/m"
    lower_rule: float = 0.0

    def __post_init__(self):
        lo, hi = self.bounds
        ok = all(isinstance(v, Real) and not isinstance(v, bool) and math.isfinite(v)
                 for v in (self.default, lo, hi, self.lower_rule))
        if not ok or not (self.lower_rule <= lo < hi):
            raise ValueError(f"Gain(default={self.default!r}, bounds={self.bounds!r}): give "
                             f"finite numbers with {self.lower_rule:g} <= lower < upper")
        if self.default < self.lower_rule:
            raise ValueError(f"Gain default {self.default!r} must be >= {self.lower_rule:g}")


@dataclass(frozen=True)
class Measurements:
    """The signals of one strut a law is written in (CasADi symbols or expressions).

    Attributes
    ----------
    acc, wheel_acc, travel, travel_rate, vs, vu
        The sensor signals (:data:`MEASURED`; see the module docstring).
    vs_state, vu_state, tire_deflection
        Full information (:data:`FULL_INFORMATION`).
    c_min, c_max
        The damper's range, N s/m.
    spring_force
        The spring's force on the body, :math:`k_1 d`, N (the spring rate is known).
    states : casadi.SX
        The law's own controller states (:attr:`Law.states`), empty if none.
    sharpness : casadi.SX or None
        The smoothing of :func:`clip` and :func:`step` (None: exact).
    """

    acc: object
    wheel_acc: object
    travel: object
    travel_rate: object
    vs: object
    vu: object
    vs_state: object
    vu_state: object
    tire_deflection: object
    c_min: object
    c_max: object
    spring_force: object = 0.0
    states: object = None
    sharpness: object = None

    def step(self, x, scale=1.0):
        """Heaviside :math:`H(x)` (1 for x > 0), or its logistic smoothing (:func:`step`)."""
        return step(x, scale, self.sharpness)

    def switch(self, on, scale=1.0):
        """``c_max`` where ``on > 0``, else ``c_min`` (smoothed with the sharpness)."""
        return self.c_min + (self.c_max - self.c_min) * self.step(on, scale)


def safe_quotient(num, den):
    """``num / den`` with ``den = 0`` replaced by 1 (a force over the damper velocity)."""
    return num / (den + (den == 0))


def step(x, scale=1.0, sharpness=None):
    r"""Heaviside step of ``x`` (1 where x > 0, else 0); smoothed: :math:`1/(1 + e^{-\beta x/s})`.

    Parameters
    ----------
    x : casadi.SX
    scale : float
        The reference magnitude :math:`s` of ``x`` (of the smoothing only).
    sharpness : casadi.SX or float, optional
        :math:`\beta`; None: the exact step.
    """
    if sharpness is None:
        return x > 0
    return 0.5 + 0.5 * ca.tanh(0.5 * sharpness * x / scale)


def _softplus(t):
    """ln(1 + e^t) without overflow."""
    return ca.fmax(t, 0) + ca.log1p(ca.exp(-ca.fabs(t)))


def clip(x, lo, hi, sharpness=None):
    r"""``x`` clipped to ``[lo, hi]``, or its smooth version of sharpness :math:`\beta`.

    Parameters
    ----------
    x, lo, hi : casadi.SX
    sharpness : casadi.SX or float, optional
        :math:`\beta` of the module docstring (the error is at most
        :math:`\ln 2/\beta` of the range); None: exact.

    Returns
    -------
    casadi.SX
        In ``[lo, hi]``.
    """
    if sharpness is None:
        return ca.fmin(ca.fmax(x, lo), hi)
    span = ca.fmax(hi - lo, 1e-12 * (1 + ca.fabs(hi)))  # lo = hi: the constant lo
    z = (x - lo) / span
    return lo + span * (_softplus(sharpness * z) - _softplus(sharpness * (z - 1))) / sharpness


@dataclass(frozen=True)
class Law:
    """A semi-active law: the raw commanded coefficient as a CasADi expression.

    Attributes
    ----------
    name : str
    command : callable
        ``command(m, g) -> raw`` with ``m`` the :class:`Measurements` and ``g``
        ``{gain name: symbol}``; N s/m (clipped by the strut).
    gains : dict
        ``{name: Gain}``, the law's parameters (design variables).
    states : tuple of str
        Names of the law's controller states (``m.states``), if any.
    dynamics : callable, optional
        ``dynamics(m, g) -> rates`` of :attr:`states` (a list or SX vector).
    reference : callable, optional
        ``reference(g, c_min, c_max) -> c_ref``: the coefficient at which the
        car is linearised for its stationary start (default the mid range,
        :math:`(c_{min} + c_{max})/2`; the constant law: its own command, so it is
        the passive car exactly).
    description : str
        One line for reports.
    """

    name: str
    command: object
    gains: dict = field(default_factory=dict)
    states: tuple = ()
    dynamics: object = None
    reference: object = None
    description: str = ""

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name.isidentifier():
            raise ValueError(f"law name {self.name!r}: give an identifier (letters, digits, _)")
        if not callable(self.command):
            raise ValueError(f"law {self.name!r}: command must be a function (m, g) -> the "
                             "raw coefficient, a CasADi expression of the measurements m "
                             f"({', '.join(MEASURED)}) and the gains g; got "
                             f"{type(self.command).__name__}")
        for g, gain in dict(self.gains).items():
            if not isinstance(gain, Gain):
                raise ValueError(f"law {self.name!r}: gain {g!r} must be a Gain(default, "
                                 f"bounds, unit), got {gain!r}")
            if not g.isidentifier():
                raise ValueError(f"law {self.name!r}: gain name {g!r} is not an identifier")
        if bool(self.states) != (self.dynamics is not None):
            raise ValueError(f"law {self.name!r}: give both states and their dynamics, or "
                             "neither")
        object.__setattr__(self, "gains", dict(self.gains))
        object.__setattr__(self, "states", tuple(self.states))

    def c_ref(self, g, c_min, c_max):
        """The linearisation coefficient of the start (:attr:`reference`)."""
        if self.reference is None:
            return 0.5 * (c_min + c_max)
        return self.reference(g, c_min, c_max)

    def raw(self, m, g):
        """The checked raw command: a scalar CasADi expression of ``m`` and ``g`` only.

        Parameters
        ----------
        m : Measurements
        g : dict
            ``{gain: symbol}``.

        Raises
        ------
        ValueError
            Not a scalar expression, or one that depends on symbols other than
            the measurements, the gains, the range and the law's states.
        """
        try:
            out = self.command(m, g)
        except (TypeError, KeyError, AttributeError, NotImplementedError) as err:
            raise ValueError(f"law {self.name!r}: its command failed on the measurements "
                             f"({type(err).__name__}: {err}); write it as command(m, g) "
                             f"with m.{', m.'.join(MEASURED)} and the gains g[...]") from None
        if isinstance(out, (bool, np.bool_)) or not isinstance(out, (Real, ca.SX, ca.DM)):
            raise ValueError(f"law {self.name!r}: its command gave {type(out).__name__}, not "
                             "a CasADi expression of the measurements")
        out = ca.SX(out)
        if out.numel() != 1:
            raise ValueError(f"law {self.name!r}: its command has {out.numel()} entries; give "
                             "one coefficient, N s/m")
        known = [v for v in (m.acc, m.wheel_acc, m.travel, m.travel_rate, m.vs, m.vu,
                             m.vs_state, m.vu_state, m.tire_deflection, m.c_min, m.c_max,
                             m.spring_force, m.sharpness) if v is not None]
        inputs = ca.symvar(ca.vertcat(*known, *g.values(),
                                      *([m.states] if m.states is not None else [])))
        free = ca.Function("law", inputs, [out], {"allow_free": True}).get_free()
        if free:
            raise ValueError(f"law {self.name!r} is not a function of the measurements: it "
                             f"depends on {', '.join(free)}; use m.{', m.'.join(MEASURED)} "
                             "(or the full information m.vs_state, m.vu_state, "
                             "m.tire_deflection) and its gains g[...]")
        return out


def _constant(m, g):
    return g["c"]


def _skyhook(m, g):
    return safe_quotient(-g["c_sky"] * m.vs, m.travel_rate)


def _skyhook_onoff(m, g):
    return m.switch(-m.vs * m.travel_rate, VELOCITY_REF ** 2)


def _groundhook(m, g):
    return safe_quotient(g["c_gnd"] * m.vu, m.travel_rate)


def _hybrid(m, g):
    return safe_quotient(-g["c_sky"] * m.vs + g["c_gnd"] * m.vu, m.travel_rate)


def _add(m, g):
    return m.switch(-m.acc * m.travel_rate, ACC_REF * VELOCITY_REF)


def _sh_add(m, g):
    # Savaresi and Spelta (2007): skyhook where the body velocity dominates the
    # acceleration (below the crossover alpha), ADD where the acceleration does
    above = m.step(m.acc ** 2 - (g["alpha"] * m.vs) ** 2, ACC_REF ** 2)
    on = (1 - above) * m.step(-m.vs * m.travel_rate, VELOCITY_REF ** 2) + \
        above * m.step(-m.acc * m.travel_rate, ACC_REF * VELOCITY_REF)
    return m.c_min + (m.c_max - m.c_min) * on


LAWS = {
    "constant": Law("constant", _constant, {"c": Gain(1000.0, (100.0, 10000.0))},
                    reference=lambda g, lo, hi: clip(g["c"], lo, hi),
                    description="constant coefficient c: the passive car"),
    "skyhook": Law("skyhook", _skyhook, {"c_sky": Gain(2000.0, (0.0, 10000.0))},
                   description="continuous skyhook: the force -c_sky vs, clipped"),
    "skyhook_onoff": Law("skyhook_onoff", _skyhook_onoff,
                         description="two-state skyhook: c_max where vs (vs - vu) > 0"),
    "groundhook": Law("groundhook", _groundhook, {"c_gnd": Gain(2000.0, (0.0, 10000.0))},
                      description="continuous groundhook: the force -c_gnd vu on the wheel, "
                                  "clipped"),
    "hybrid": Law("hybrid", _hybrid, {"c_sky": Gain(2000.0, (0.0, 10000.0)),
                                      "c_gnd": Gain(500.0, (0.0, 10000.0))},
                  description="hybrid skyhook-groundhook: both forces, clipped"),
    "add": Law("add", _add, description="acceleration-driven damper: c_max where "
                                        "acc (vs - vu) > 0"),
    "sh_add": Law("sh_add", _sh_add, {"alpha": Gain(10.0, (1.0, 100.0), "rad/s")},
                  description="mixed skyhook-ADD, crossover alpha"),
}
"""The built-in laws by name (``clipped_optimal`` needs the LQ gain: :func:`clipped_optimal`)."""


def clipped_optimal(K):
    r"""Clipped optimal control: the coefficient nearest to the LQ force :math:`-K z`.

    The LQ force of :mod:`design.optimize.limits` is the *total* strut force on
    the body, :math:`F_{LQ} = -K z`, :math:`z` = (travel, body velocity, tyre
    deflection, wheel velocity) and the 8 states of the :math:`W_k` filter of
    the body acceleration (the law carries its own copy, driven by ``acc``,
    when ``K`` weights them). The spring :math:`k_1` in parallel gives
    :math:`k_1 d`; the damper should give the rest, so the raw command is
    :math:`(F_{LQ} - k_1 d)/v`: the coefficient in the range whose force is
    nearest to it (full information: the true state, tyre deflection included).

    Parameters
    ----------
    K : array_like, shape (4,) or (12,)
        The LQ gain (``LQResult.K``), N per state unit.

    Returns
    -------
    Law
    """
    from .weighting import wk_state_space
    K = np.asarray(K, float).ravel()
    if K.size not in (4, 12) or not np.all(np.isfinite(K)):
        raise ValueError(f"clipped_optimal: K has {K.size} entries; give the 4 (or 12, with "
                         "the Wk filter) finite gains of limits.LQResult.K")
    wk = K.size == 12 and np.any(K[4:] != 0)
    Aw, Bw, _, _ = wk_state_space()

    def lq_force(m):
        z = [m.travel, m.vs_state, m.tire_deflection, m.vu_state]
        force = -sum(float(K[i]) * z[i] for i in range(4))
        if wk:
            force -= ca.dot(ca.DM(K[4:]), m.states)
        return force

    def command(m, g):
        return safe_quotient(lq_force(m) - m.spring_force, m.travel_rate)

    dynamics = (lambda m, g: ca.mtimes(ca.DM(Aw), m.states) + ca.DM(Bw) * m.acc) if wk else None
    return Law("clipped_optimal", command, states=tuple(f"wk_c{i}" for i in range(8)) if wk
               else (), dynamics=dynamics,
               description="clipped optimal: the LQ force of the limit, clipped")


def law(name):
    """The built-in :class:`Law` called ``name`` (a Law is returned as it is).

    Parameters
    ----------
    name : str or Law

    Raises
    ------
    ValueError
        An unknown name, with the choices.
    """
    if isinstance(name, Law):
        return name
    if name == "clipped_optimal":
        raise ValueError("law 'clipped_optimal' needs the LQ gain: build it with "
                         "models.laws.clipped_optimal(K) (K from design.optimize.limits), or "
                         "design.optimize.semi_active.law_for('clipped_optimal', vehicle)")
    if not isinstance(name, str) or name not in LAWS:
        raise ValueError(f"unknown law {name!r}: choose from {', '.join(LAWS)}, "
                         "clipped_optimal, or give a models.laws.Law")
    return LAWS[name]
