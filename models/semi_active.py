r"""Semi-active quarter car: a spring in parallel with a continuously variable damper.

The strut (:class:`SemiActiveStrut`) between body :math:`x_s` and wheel
:math:`x_u` has a spring :math:`k_1` and a damper of variable coefficient
:math:`c(t)`; its force on the body (+ up) is

.. math::

    F = k_1 d + c\, v, \qquad d = x_u - x_s, \quad v = \dot x_u - \dot x_s .

A law (:mod:`models.laws`) commands :math:`c_{cmd} = \mathrm{clip}(\text{raw},
c_{min}, c_{max})` from the measurements; the valve follows it with its
bandwidth :math:`f_v` (a first-order lag),

.. math::

    \dot c = 2\pi f_v\, (c_{cmd} - c),

so :math:`c` stays in :math:`[c_{min}, c_{max}]` (to the integrator's error)
and the damper absorbs :math:`c\, v^2 \ge 0` at every instant: it can only
dissipate. The lag also makes the measured accelerations explicit (no
algebraic loop: :math:`a_s = F/m_s` with :math:`c` a state). The body
velocity estimate of the ECU, :math:`\dot{\hat v}_s = a_s - 2\pi f_{est} \hat
v_s`, is a state when the law uses ``vs`` or ``vu``; a law's controller
states follow. Newton, as for the passive car:

.. math::

    m_s \ddot x_s = F, \qquad m_u \ddot x_u = k_t (x_o - x_u) - F .

States: ``xs, vs, xu, vu``, then ``dc_kN`` :math:`= (c - c_{ref})/1000`
(kN s/m, from the coefficient :math:`c_{ref}` of the law's reference, mid
range by default: the states stay of order one), ``vs_est`` (when used), the
law's states. ``x = 0`` is at rest for the car; the valve then relaxes to the
law's command at rest. With ``law=None`` the command is an input (``u = (xo,
c_cmd)``, clipped to the range): the strut of the clairvoyant bound
(:mod:`design.optimize.clairvoyant`).

**In a network** (:func:`semi_active_network`): any damper of a network strut of
:mod:`models.network` takes the valve's coefficient, the law reading the same
strut measurements.

**Stationary start**: the car is linearised at :math:`c_{ref}` (the passive
car :math:`(c_1 = c_{ref}, k_1)`, :attr:`models.model.Model.companion`) and its
stationary sample embedded, with :math:`c = c_{ref}`, :math:`\hat v_s = \dot
x_s` and the law's states at 0 (:class:`design.evaluate.start.StationaryStart`):
every law and the clairvoyant bound start the car from the same state on a road
seed, and a constant law is the passive car exactly. The strut declares the same
companion (:attr:`models.strut.Strut.companion`), so a half car with it at either
axle starts alike (:class:`design.evaluate.delayed.DelayedStart`). The stationary
evaluator refuses a semi-active model (it is not linear).

**Defaults** (:func:`semi_active_parameters`, ours, on the vehicle's spring
and sprung mass, with the critical damping :math:`c_{crit} = 2\sqrt{k_1
m_s}`): :math:`c_{min} = 0.1\,c_{crit}`, :math:`c_{max} = 0.8\,c_{crit}`
(damping ratios 0.1 and 0.8 of the body mode, about the reference strut's
0.24-0.3: a soft-to-hard spread of 8 at a given damper velocity, the order of
production CDC maps; rounded to 10 N s/m), valve bandwidth 20 Hz (time
constant 8 ms: suppliers state "milliseconds"; the study also runs a slower
valve to price the bandwidth), estimator corner 0.2 Hz (a sixth of the body
mode: 9.5 degrees of phase there, no drift below). These are labelled ours:
no one published corner has them all.
"""

from dataclasses import field, make_dataclass
import math

import casadi as ca
import numpy as np

from .laws import Measurements, clip, law as _law
from .model import OUTPUTS, Companion, Model, quarter_car_load, quarter_car_outputs
from .parameters import ParameterSet, is_real
from .vehicles import vehicle as _vehicle

__all__ = ["SemiActiveStrut", "semi_active", "semi_active_network", "semi_active_parameters",
           "is_semi_active",
           "EXTRA_OUTPUTS", "STRUT", "RANGE", "BANDWIDTH", "F_EST"]

STRUT = ("k1", "c_min", "c_max", "bandwidth")
"""The strut's own parameters (then ``f_est``, the law's gains, ``sharpness``)."""

RANGE = (0.1, 0.8)
"""Default ``c_min``, ``c_max`` as damping ratios of the body mode (ours)."""
BANDWIDTH = 20.0
"""Default valve bandwidth, Hz (ours)."""
F_EST = 0.2
"""Default corner of the body-velocity estimator, Hz (ours)."""

EXTRA_OUTPUTS = ("c", "c_cmd", "damper_force", "power_diss", "at_c_min", "at_c_max",
                 "travel_rate", "vs", "vu")
"""Outputs after :data:`models.OUTPUTS`: the actual and the commanded
coefficient (N s/m), the damper's force on the body :math:`c v` (N), the
power it absorbs :math:`c v^2` (W, >= 0), 1 where the command is within
1 % of the range of ``c_min`` (``at_c_min``) or ``c_max`` (``at_c_max``), else
0 (their means are the fractions of the time at the ends), the damper
velocity :math:`v` and the body and wheel velocities (m/s); then ``vs_est``,
the ECU's body-velocity estimate (m/s), for a law that uses it."""

_KN = 1e3


def is_semi_active(model):
    """True for a model with a semi-active strut (output ``c_cmd``, ``c_cmd_f`` or ``c_cmd_r``)."""
    return bool({"c_cmd", "c_cmd_f", "c_cmd_r"} & set(getattr(model, "outputs", ())))


class SemiActiveStrut:
    """The reusable strut: spring, variable damper, valve lag, estimator, law.

    A vehicle model places it between a body point and a wheel: it gives the
    force from the positions and velocities of the two ends and its own
    states (:meth:`force`), then, with the accelerations the vehicle computed,
    the rates of its states and its outputs (:meth:`rates`).

    Parameters
    ----------
    law : str or models.laws.Law or None
        The law (:func:`models.laws.law`); None: the command is an input.
    smooth : bool
        Smooth clip and switches, with the parameter ``sharpness``.
    """

    def __init__(self, law="skyhook", smooth=False):
        self.law = None if law is None else _law(law)
        self.smooth = bool(smooth)
        probe = self._probe()
        self.uses_estimate = probe

    @property
    def gains(self):
        """The law's gain names."""
        return tuple(self.law.gains) if self.law is not None else ()

    @property
    def parameters(self):
        """The strut's parameter names: :data:`STRUT`, ``f_est`` (if the law
        estimates velocities), the gains, ``sharpness`` (if smooth)."""
        return (STRUT + (("f_est",) if self.uses_estimate else ()) + self.gains
                + (("sharpness",) if self.smooth else ()))

    @property
    def states(self):
        """The strut's state names: ``dc_kN``, ``vs_est`` (if used), the law's."""
        return (("dc_kN",) + (("vs_est",) if self.uses_estimate else ())
                + (self.law.states if self.law is not None else ()))

    def _probe(self):
        """Whether the law reads the velocity estimates (and that it is a valid law);
        sets ``reads_road``: whether it reads the tyre deflection."""
        self.reads_road = False
        if self.law is None:
            return False
        sym = {n: ca.SX.sym(n) for n in ("acc", "wheel_acc", "travel", "travel_rate", "vs",
                                         "vu", "vs_state", "vu_state", "tire_deflection",
                                         "c_min", "c_max", "spring")}
        xc = ca.SX.sym("xc", len(self.law.states))
        m = Measurements(sym["acc"], sym["wheel_acc"], sym["travel"], sym["travel_rate"],
                         sym["vs"], sym["vu"], sym["vs_state"], sym["vu_state"],
                         sym["tire_deflection"], sym["c_min"], sym["c_max"], sym["spring"],
                         xc, ca.SX.sym("beta") if self.smooth else None)
        g = {n: ca.SX.sym(n) for n in self.law.gains}
        raw = self.law.raw(m, g)
        dyn = ca.vertcat(*self._list(self.law.dynamics(m, g))) if self.law.dynamics \
            is not None else ca.SX(0, 1)
        self.reads_road = bool(ca.depends_on(ca.vertcat(raw, dyn), sym["tire_deflection"]))
        used = ca.vertcat(sym["vs"], sym["vu"])
        return bool(ca.depends_on(raw, used)) or bool(ca.depends_on(dyn, used))

    @staticmethod
    def _list(v):
        return list(ca.vertsplit(v)) if isinstance(v, (ca.SX, ca.DM)) else list(v)

    def coefficient(self, P, own):
        """The actual coefficient :math:`c = c_{ref} + 1000\\, x_{dc}`, N s/m.

        Parameters
        ----------
        P : dict
            ``{parameter name: symbol}`` for :attr:`parameters`.
        own : casadi.SX
            The strut's states (:attr:`states`).
        """
        return self.c_ref(P) + _KN * own[0]

    def c_ref(self, P):
        """The start's linearisation coefficient (the law's reference, else mid range)."""
        g = {n: P[n] for n in self.gains}
        if self.law is None:
            return 0.5 * (P["c_min"] + P["c_max"])
        return self.law.c_ref(g, P["c_min"], P["c_max"])

    def force(self, P, own, d, v):
        """The strut force on the body :math:`k_1 d + c v` (N) and the damper's part.

        Parameters
        ----------
        P : dict
        own : casadi.SX
        d, v : casadi.SX
            Travel :math:`x_u - x_s` (m) and its rate (m/s).
        """
        damper = self.coefficient(P, own) * v
        return P["k1"] * d + damper, damper

    def rates(self, P, own, signals, command=None):
        """The rates of the strut's states and its outputs.

        Parameters
        ----------
        P : dict
        own : casadi.SX
        signals : dict
            ``acc``, ``wheel_acc`` (of the strut's ends), ``travel``,
            ``travel_rate``, ``vs_state``, ``vu_state``, ``tire_deflection``.
        command : casadi.SX, optional
            The commanded coefficient when the strut has no law (an input).

        Returns
        -------
        rates : list of casadi.SX
        outputs : dict
            :data:`EXTRA_OUTPUTS` by name.
        """
        c_min, c_max = P["c_min"], P["c_max"]
        beta = P["sharpness"] if self.smooth else None
        i = 1
        vs_hat = signals["vs_state"]
        extra = []
        if self.uses_estimate:
            vs_hat = own[i]
            extra.append(signals["acc"] - 2 * math.pi * P["f_est"] * vs_hat)
            i += 1
        xc = own[i:]
        v = signals["travel_rate"]
        if self.law is None:
            raw = command
        else:
            m = Measurements(signals["acc"], signals["wheel_acc"], signals["travel"], v,
                             vs_hat, vs_hat + v, signals["vs_state"], signals["vu_state"],
                             signals["tire_deflection"], c_min, c_max,
                             P["k1"] * signals["travel"], xc, beta)
            g = {n: P[n] for n in self.gains}
            raw = self.law.raw(m, g)
            if self.law.dynamics is not None:
                extra += self._list(self.law.dynamics(m, g))
        c_cmd = clip(raw, c_min, c_max, beta)
        c = self.coefficient(P, own)
        rate = [2 * math.pi * P["bandwidth"] * (c_cmd - c) / _KN] + extra
        tol = 0.01 * (c_max - c_min)
        outputs = {"c": c, "c_cmd": c_cmd, "damper_force": c * v, "power_diss": c * v * v,
                   "at_c_min": c_cmd <= c_min + tol, "at_c_max": c_cmd >= c_max - tol,
                   "travel_rate": v, "vs": signals["vs_state"], "vu": signals["vu_state"]}
        if self.uses_estimate:
            outputs["vs_est"] = vs_hat
        return rate, outputs

    @property
    def outputs(self):
        """The strut's output names: :data:`EXTRA_OUTPUTS` (and ``vs_est``)."""
        return EXTRA_OUTPUTS + (("vs_est",) if self.uses_estimate else ())

    def piece(self, defaults):
        r"""This strut as a :class:`models.strut.Strut`, for any car (a half car).

        Its ends are the body point and the wheel: ``acc``, ``wheel_acc``,
        ``vs_state``, ``vu_state`` are theirs. The force :math:`k_1 d + c v`
        does not read the accelerations; the rates of the valve, the
        estimator and the law do (nonlinearly: clip, switches), so the car
        solves its accelerations from the forces first and evaluates the
        rates at them (:mod:`models.strut`).

        Parameters
        ----------
        defaults : ParameterSet
            Of :func:`semi_active_parameters` (its values of
            :attr:`parameters` are the strut's defaults; every check of the
            strut's values is that dataclass's).

        Raises
        ------
        ValueError
            A law that reads the tyre deflection (``clipped_optimal``'s full
            state): a strut does not see the road.
        """
        from .strut import strut as _strut
        tag = self.law.name if self.law is not None else "input"
        if self.law is None:
            raise ValueError("a semi-active strut whose command is an input cannot be "
                             "mounted on another car: give it a law")
        if self.reads_road:
            raise ValueError(f"law {tag!r} reads the tyre deflection, which a strut does not "
                             "see (its ends are the body point and the wheel): give the car a "
                             "law of the strut's measurements")
        base = defaults.as_dict()

        def law(body, wheel, z, P, load):
            own = ca.vertcat(*z)
            signals = _end_signals(body, wheel)
            force, _ = self.force(P, own, signals["travel"], signals["travel_rate"])
            rates, out = self.rates(P, own, signals)
            return force, rates, [out[n] for n in self.outputs]

        def validate(values, load):  # the dataclass's checks, at the car's other values
            type(defaults)(**{**base, **values})

        return _strut(f"semi_active({tag})", law, self.states, self.parameters, self.outputs,
                      {n: float(base[n]) for n in self.parameters}, validate=validate,
                      companion=self._companion())

    def _companion(self):
        """The passive strut at :meth:`c_ref`, embedded as the quarter car's companion is
        (``c = c_ref``, the velocity estimate at the body point's velocity, the law's
        states at 0): :class:`models.strut.StrutCompanion`."""
        from .passive import passive_strut
        from .strut import StrutCompanion
        ps = ca.SX.sym("p", len(self.parameters))
        P = dict(zip(self.parameters, ca.vertsplit(ps)))
        pc = ca.Function("companion_parameters", [ps], [ca.vertcat(self.c_ref(P), P["k1"])],
                         ["p"], ["pc"])
        E = np.zeros((len(self.states), 4))  # from (x_b, v_b, x_w, v_w)
        if self.uses_estimate:
            E[1, 1] = 1.0
        return StrutCompanion(passive_strut(), pc, E)


def _end_signals(body, wheel):
    """What a strut's law reads at its ends, ``(x, v, a)`` of the body point and the wheel
    (the tyre deflection NaN: a law that reads it cannot be a strut's, ``reads_road``)."""
    return {"acc": body[2], "wheel_acc": wheel[2], "travel": wheel[0] - body[0],
            "travel_rate": wheel[1] - body[1], "vs_state": body[1], "vu_state": wheel[1],
            "tire_deflection": ca.SX(np.nan)}


def _check_range(name, values):
    lo, hi = values["c_min"], values["c_max"]
    if not lo <= hi:
        raise ValueError(f"{name}: c_min = {lo!r} > c_max = {hi!r} N s/m is not allowed: the "
                         "damper's range needs c_min <= c_max (equal: a passive damper)")


def semi_active_parameters(law="skyhook", vehicle="table3", smooth=False, network=None,
                           **values):
    """The parameter dataclass of the semi-active car with ``law``, and an instance.

    Parameters
    ----------
    law : str or models.laws.Law or None
    vehicle : str or models.vehicles.Vehicle
        Masses, tyre and spring ``k1`` (its reference strut's); the damper
        range from the body mode (:data:`RANGE`).
    smooth : bool
        Add ``sharpness`` (default 30).
    network : mapping, optional
        ``{element: default}``: the other elements of a network strut
        (:func:`semi_active_network`), in place of the spring ``k1``.
    **values
        Field values (validated).

    Returns
    -------
    ParameterSet
        Fields ``ms, mu, kt`` and :attr:`SemiActiveStrut.parameters`, each
        finite; masses, tyre, spring, range, bandwidth, ``f_est`` and
        ``sharpness`` > 0, gains >= their rule; ``c_min <= c_max``.
    """
    strut = law if isinstance(law, SemiActiveStrut) else SemiActiveStrut(law, smooth)
    car = _vehicle(vehicle)
    if car.ct != 0:
        raise ValueError(f"Vehicle {car.name!r}: ct = {car.ct:g} N s/m, but the semi-active "
                         "model has no tyre damper; use a vehicle with ct = 0")
    crit = 2 * math.sqrt(car.k1 * car.ms)
    default = {"k1": car.k1, "c_min": round(RANGE[0] * crit, -1),
               "c_max": round(RANGE[1] * crit, -1), "bandwidth": BANDWIDTH, "f_est": F_EST,
               "sharpness": 30.0}
    gains = strut.law.gains if strut.law is not None else {}
    default.update({n: gain.default for n, gain in gains.items()})
    if "c" in gains:  # the constant law: the vehicle's reference damper
        default["c"] = car.c1
    own = strut.parameters if network is None else \
        tuple(network) + tuple(n for n in strut.parameters if n != "k1")
    default.update(network or {})
    names = ("ms", "mu", "kt") + own
    floor = {n: (gains[n].lower_rule, False) if n in gains else (0.0, True) for n in names}
    unknown = sorted(set(values) - set(names))
    if unknown:
        raise ValueError(f"unknown parameter(s) {', '.join(unknown)} of the semi-active car "
                         f"({strut.law.name if strut.law else 'command input'}): choose "
                         f"from {', '.join(names)}")
    title = f"SemiActiveParameters({strut.law.name if strut.law else 'input'})"

    def post_init(self):
        for n in self.names():
            v = getattr(self, n)
            lo, strict = floor[n]
            if not (is_real(v) and math.isfinite(v) and (v > lo if strict else v >= lo)):
                raise ValueError(f"{title}.{n} = {v!r} is not allowed: it must be finite and "
                                 f"{'>' if strict else '>='} {lo:g}")
            object.__setattr__(self, n, float(v))
        _check_range(title, {"c_min": self.c_min, "c_max": self.c_max})

    cls = make_dataclass("SemiActiveParameters",
                         [(n, float, field(default=v)) for n, v in car.body.items()]
                         + [(n, float, field(default=default[n])) for n in own],
                         bases=(ParameterSet,), frozen=True,
                         namespace={"__post_init__": post_init,
                                    "__doc__": f"Parameters of the semi-active car on "
                                               f"{car.name}: ms, mu (kg), kt, k1 (N/m), "
                                               "c_min, c_max (N s/m), bandwidth, f_est (Hz), "
                                               "the law's gains, sharpness (-)."})
    return cls(**values)


def semi_active(law="skyhook", vehicle="table3", smooth=False, defaults=None, **values):
    """The semi-active quarter car, a :class:`~models.model.Model`.

    Parameters
    ----------
    law : str or models.laws.Law or None
        The law (:func:`models.laws.law`); None: the commanded coefficient is the
        second input, ``command`` (N s/m).
    vehicle : str or models.vehicles.Vehicle
        Masses, tyre, spring (the defaults, :func:`semi_active_parameters`).
    smooth : bool
        Smooth clip and switches of sharpness ``sharpness`` (for gradients).
    defaults : ParameterSet, optional
        From :func:`semi_active_parameters` (built from ``vehicle`` and
        ``values`` when omitted).
    **values
        Parameter values of the defaults.

    Returns
    -------
    Model
        ``f: (x, u = xo [, command], p) -> (xdot, y)``, outputs
        :data:`models.OUTPUTS` + :data:`EXTRA_OUTPUTS` (+ ``vs_est``), the static stiffness
        ``k1`` and the companion of the stationary start.
    """
    strut = SemiActiveStrut(law, smooth)
    defaults = defaults if defaults is not None else semi_active_parameters(
        strut, vehicle, **values)
    names = ("ms", "mu", "kt") + strut.parameters
    if tuple(defaults.names()) != names:
        raise ValueError(f"defaults have the fields {defaults.names()}; this semi-active car "
                         f"needs {names}")
    x = ca.SX.sym("x", 4 + len(strut.states))
    u = ca.SX.sym("u", 1 if strut.law is not None else 2)
    p = ca.SX.sym("p", len(names))
    P = dict(zip(names, ca.vertsplit(p)))
    xs, vs, xu, vu = (x[i] for i in range(4))
    own = x[4:]
    xo = u[0]
    d, v = xu - xs, vu - vs
    strut_force, _ = strut.force(P, own, d, v)
    acc = strut_force / P["ms"]
    wheel_acc = (P["kt"] * (xo - xu) - strut_force) / P["mu"]
    signals = {"acc": acc, "wheel_acc": wheel_acc, "travel": d, "travel_rate": v,
               "vs_state": vs, "vu_state": vu, "tire_deflection": xo - xu}
    rates, out = strut.rates(P, own, signals, None if strut.law is not None else u[1])
    xdot = ca.vertcat(vs, acc, vu, wheel_acc, *rates)
    y = ca.vertcat(*quarter_car_outputs(xs, xu, xo, acc, wheel_acc, P["kt"]),
                   *(out[n] for n in strut.outputs))
    tag = strut.law.name if strut.law is not None else "input"
    name = f"semi_active({tag}{', smooth' if smooth else ''})"
    f = ca.Function("semi_active", [x, u, p], [xdot, y], ["x", "u", "p"], ["xdot", "y"])
    stiffness = ca.Function("static_stiffness", [p], [P["k1"]], ["p"], ["k"])
    # the stationary start: the passive car at c_ref, embedded (c = c_ref, vs_est = vs)
    from .passive import passive
    pc = ca.Function("companion_parameters", [p], [ca.vertcat(
        P["ms"], P["mu"], P["kt"], strut.c_ref(P), P["k1"])], ["p"], ["pc"])
    E = np.zeros((x.numel(), 4))
    E[:4, :4] = np.eye(4)
    if strut.uses_estimate:
        E[5, 1] = 1.0
    inputs = ("xo",) if strut.law is not None else ("xo", "command")
    return Model(name, f, ("xs", "vs", "xu", "vu") + strut.states, inputs,
                 OUTPUTS + strut.outputs, names, defaults, quarter_car_load(names),
                 stiffness=stiffness, companion=Companion(passive(), pc, E),
                 strut=None if strut.law is None or strut.reads_road
                 else strut.piece(defaults))


def semi_active_network(network, damper, law="skyhook", vehicle="table3", smooth=False,
                        static=None, **values):
    r"""A network strut whose damper ``damper`` is semi-active (any network of :mod:`models.network`).

    The network is realised as :func:`models.network.network_model` does; its
    damper ``damper`` then takes the coefficient :math:`c(t)` of the valve (a
    state, as in :func:`semi_active`), commanded by ``law`` from the strut's
    measurements (body and wheel accelerations, the strut's travel and its
    rate: what the ECU sees, wherever the damper sits in the network). The
    damper absorbs :math:`c\, v_e^2 \ge 0` with :math:`v_e` its own velocity;
    ``damper_force`` and ``power_diss`` are output only for a damper directly
    between body and wheel (in parallel at the top), where :math:`v_e` is the
    strut's rate. The stationary start is the network's own at :math:`c_{ref}`.

    Parameters
    ----------
    network : str or models.network.Network
        E.g. ``"k | c"`` (the passive car's strut), ``"c1 | k1 - (k2 | c2)"``.
    damper : str
        The damper element made semi-active.
    law, vehicle, smooth
        As for :func:`semi_active`.
    static : str, optional
        A spring solved from the static stiffness (:func:`models.network.network_model`).
    **values
        Parameter values (the network's other elements, the damper's range, gains).

    Returns
    -------
    Model
        Parameters ``ms, mu, kt``, the network's other elements, then the
        strut's (:attr:`SemiActiveStrut.parameters` without ``k1``).
    """
    from .network import Element, Parallel, network_model, parse
    net = parse(network)
    if damper not in net.of_kind("damper"):
        raise ValueError(f"network {net.text!r}: {damper!r} is not one of its dampers "
                         f"({', '.join(net.of_kind('damper'))})")
    base = network_model(net, vehicle, static=static)
    strut = SemiActiveStrut(law, smooth)
    others = {n: getattr(base.defaults, n) for n in base.parameters[3:] if n != damper}
    defaults = semi_active_parameters(strut, vehicle, network=others, **values)
    names = defaults.names()
    nx = base.nx
    x = ca.SX.sym("x", nx + len(strut.states))
    u = ca.SX.sym("u", 1 if strut.law is not None else 2)
    p = ca.SX.sym("p", len(names))
    P = dict(zip(names, ca.vertsplit(p)))
    own = x[nx:]
    p_net = lambda c: ca.vertcat(*(c if n == damper else P[n] for n in base.parameters))
    xdot, y = base.f(x[:nx], u[0], p_net(strut.coefficient(P, own)))
    at = lambda name: y[base.output_index(name)]
    signals = {"acc": at("acc"), "wheel_acc": at("wheel_acc"), "travel": at("travel"),
               "travel_rate": x[3] - x[1], "vs_state": x[1], "vu_state": x[3],
               "tire_deflection": at("tire_deflection")}
    k_static = base.stiffness(p_net(strut.c_ref(P)))
    rates, out = strut.rates({**P, "k1": k_static}, own, signals,
                             None if strut.law is not None else u[1])
    direct = isinstance(net, Parallel) and any(isinstance(e, Element) and e.name == damper
                                               for e in net.parts)
    extra = tuple(n for n in strut.outputs if direct or n not in ("damper_force", "power_diss"))
    f = ca.Function("semi_active_network", [x, u, p],
                    [ca.vertcat(xdot, *rates), ca.vertcat(y, *(out[n] for n in extra))],
                    ["x", "u", "p"], ["xdot", "y"])
    pc = ca.Function("companion_parameters", [p], [p_net(strut.c_ref(P))], ["p"], ["pc"])
    E = np.zeros((x.numel(), nx))
    E[:nx, :nx] = np.eye(nx)
    if strut.uses_estimate:
        E[nx + 1, 1] = 1.0
    tag = strut.law.name if strut.law is not None else "input"
    piece = None if base.strut is None or strut.law is None or strut.reads_road else \
        _network_piece(strut, base, damper, defaults, extra, f"{net.text}; {damper}: {tag}")
    return Model(f"semi_active_network({net.text}; {damper}: {tag})", f,
                 base.states + strut.states, ("xo",) if strut.law is not None else
                 ("xo", "command"), base.outputs + extra, names, defaults,
                 quarter_car_load(names), companion=Companion(base, pc, E),
                 stiffness=ca.Function("static_stiffness", [p], [k_static], ["p"], ["k"]),
                 strut=piece)


def _network_piece(strut, base, damper, defaults, extra, label):
    """The semi-active network as a :class:`models.strut.Strut` (a half car's axle): the
    network's strut (:attr:`base.strut <models.model.Model.strut>`) with ``damper`` at the
    valve's coefficient, the valve and the law at the strut's ends (as
    :meth:`SemiActiveStrut.piece`); its companion the network's strut at :math:`c_{ref}`,
    embedded as the quarter car's companion is."""
    from .strut import StrutCompanion, strut as _strut
    net = base.strut
    names = defaults.names()[3:]
    p_net = lambda P, c: ca.vertcat(*(c if n == damper else P[n] for n in net.parameters))
    ones = ca.DM.ones(3)  # ms, mu, kt: the static stiffness does not read them

    def law(body, wheel, z, P, load):
        zn, own = z[:net.nz], ca.vertcat(*z[net.nz:])
        force, zdot, y = net.f(ca.vertcat(*body), ca.vertcat(*wheel),
                               ca.vertcat(*zn) if zn else ca.SX(0, 1),
                               p_net(P, strut.coefficient(P, own)), load)
        k_static = base.stiffness(ca.vertcat(ones, p_net(P, strut.c_ref(P))))
        rates, out = strut.rates({**P, "k1": k_static}, own, _end_signals(body, wheel))
        return force, [*ca.vertsplit(zdot), *rates], [*ca.vertsplit(y),
                                                       *(out[n] for n in extra)]

    ps = ca.SX.sym("p", len(names))
    P = dict(zip(names, ca.vertsplit(ps)))
    pc = ca.Function("companion_parameters", [ps], [p_net(P, strut.c_ref(P))], ["p"], ["pc"])
    E = np.zeros((net.nz + len(strut.states), 4 + net.nz))  # from (x_b, v_b, x_w, v_w, z_n)
    E[:net.nz, 4:] = np.eye(net.nz)
    if strut.uses_estimate:
        E[net.nz + 1, 1] = 1.0
    base_values = defaults.as_dict()

    def validate(values, load):  # the dataclass's checks, at the car's other values
        type(defaults)(**{**base_values, **values})

    return _strut(f"semi_active_network({label})", law, net.states + strut.states, names,
                  net.outputs + extra, {n: float(base_values[n]) for n in names},
                  validate=validate, companion=StrutCompanion(net, pc, E))
