r"""The half car (pitch plane): body heave and pitch, two axles, any strut at each.

The body is rigid, of mass :math:`m` and pitch inertia :math:`I` about its
centre of gravity, which lies :math:`a` behind the front axle and :math:`b`
ahead of the rear one (:class:`models.vehicles.HalfCar`). States from static
equilibrium: heave :math:`z` of the centre of gravity (+ up) and pitch
:math:`\theta` (ISO 8855: + nose down), so a point :math:`s` ahead of the
centre of gravity is at :math:`z - s\,\theta`; the body points of the axles are

.. math::

    x_f = z - a\,\theta, \qquad x_r = z + b\,\theta .

At each axle a strut (:class:`models.strut.Strut`, any of the quarter cars'),
force :math:`F_i` on the body point (+ up), :math:`-F_i` on the wheel, and a
linear tyre :math:`k_{ti}` on the road :math:`x_{oi}`. Newton and Euler:

.. math::

    m \ddot z &= F_f + F_r \\
    I \ddot\theta &= -a F_f + b F_r \\
    m_{ui} \ddot x_{ui} &= k_{ti} (x_{oi} - x_{ui}) - F_i, \qquad i = f, r

with :math:`F_i` evaluated at the ends :math:`(x_i, \dot x_i, \ddot x_i)` and
:math:`(x_{ui}, \dot x_{ui}, \ddot x_{ui})`, :math:`\ddot x_f = \ddot z - a
\ddot\theta`, :math:`\ddot x_r = \ddot z + b \ddot\theta`. A strut may hold
the end accelerations (an inerter, the PI loop's :math:`-K_p \ddot x_i`) in
its force only affinely, so the four accelerations solve one linear system,
exactly (symbolically, for every design); the strut's state rates and outputs
are then evaluated at them, in any form (the semi-active damper's law and
valve: :meth:`models.semi_active.SemiActiveStrut.piece`).

**Decoupling.** The front body point accelerates by
:math:`\ddot x_f = F_f (1/m + a^2/I) + F_r (1/m - a b/I)`. With the dynamic
index :math:`I/(m a b) = 1` the cross term vanishes and
:math:`\ddot x_f = F_f L/(m b)`: each end is a quarter car of sprung mass
:math:`m b/L` (front) and :math:`m a/L` (rear), whatever the struts.

**Outputs.** ``acc`` is the vertical acceleration at the driver's seat
(``seat`` m ahead of the centre of gravity), so that the evaluators'
:math:`W_k` (``acc_wk``) is the seat's; ``heave_acc``, ``pitch_acc``
(rad/s^2), ``acc_rear_seat``; ``pitch_we``, the :math:`W_e`-weighted pitch
acceleration (rad/s^2, the filter's 6 states in the model,
:data:`models.weighting.WE`); ``z``, ``theta``; per axle (suffix ``_f``,
``_r``) ``travel`` :math:`x_{ui} - x_i`, ``tire_deflection``, ``dtl``
:math:`k_{ti}(x_{oi} - x_{ui})`, ``wheel_acc``, ``strut_force`` and the
strut's own outputs. Pooled criteria (:attr:`models.model.Model.pools`):
``dtl_rms``, ``travel_rms`` (= ``sws_rms``) and ``tire_deflection_rms``, the
RMS over both axles :math:`\sqrt{(\mathrm{MS}_f + \mathrm{MS}_r)/2}`, and
``av_rms``, the ISO 2631-1 vibration total value of the seat,
:math:`\sqrt{a_{wz}^2 + (0.40\, a_{w\theta})^2}`
(:data:`models.weighting.PITCH_FACTOR`), and ``av_unweighted_rms``, the same
of the unweighted accelerations (the force level, as the quarter car's
``acc_rms``). Each tyre's static load, :math:`(m b/L + m_{uf}) g` and
:math:`(m a/L + m_{ur}) g` (:attr:`models.model.Model.load`), gives its lift-off
fraction, ``lift_off_fraction_f``/``_r``, and ``lift_off_fraction`` their mean.

Parameters ``m, I, mu_f, mu_r, kt_f, kt_r``, then the front strut's with
suffix ``_f`` and the rear strut's with ``_r``. The geometry (``a``, ``b``,
the seats) is the model's structure, not a parameter: the wheelbase fixes the
delay of the rear road (:attr:`models.model.Model.wheelbase`,
:mod:`models.wheelbase`).
"""

from dataclasses import field, make_dataclass

import casadi as ca
import numpy as np

from .model import Companion, Model
from .parameters import GRAVITY, POSITIVE, ParameterSet
from .strut import Strut, mount
from .vehicles import half_car_vehicle
from .weighting import PITCH_FACTOR, WE, wk_state_space

__all__ = ["half_car", "STRUTS", "VEHICLE_FIELDS", "strut_for"]

VEHICLE_FIELDS = ("m", "I", "mu_f", "mu_r", "kt_f", "kt_r")
"""The half car's own parameters (kg, kg m^2, kg, kg, N/m, N/m)."""

STRUTS = ("passive", "twin", "active", "hydropneumatic", "semi_active")
"""Strut names :func:`half_car` takes (``active``: the PI loop in its skyhook
realisation, which the stationary evaluator accepts; ``semi_active``: the
skyhook damper of :func:`models.semi_active.semi_active`, another law through
its quarter car, ``semi_active(law, vehicle=car.corner("front"))``, or in a network,
:func:`models.semi_active.semi_active_network`); any quarter-car
:class:`~models.model.Model` that declares its strut, or a
:class:`~models.strut.Strut`, is taken too."""


def strut_for(spec, corner):
    """The strut and its default values for one axle.

    Parameters
    ----------
    spec : str, models.Model or models.strut.Strut
        A name of :data:`STRUTS` (its values those of the vehicle's corner:
        :meth:`models.vehicles.Vehicle.passive` and the like), a quarter car
        (its strut, at its own default values) or a strut.
    corner : models.vehicles.Vehicle
        The quarter car of the axle.

    Returns
    -------
    models.strut.Strut

    Raises
    ------
    ValueError
        An unknown name, or a model that declares no strut.
    """
    if isinstance(spec, Strut):
        return spec
    if isinstance(spec, str):
        from . import hydropneumatic, passive, twin
        from .active import active_pi
        from .semi_active import semi_active
        make = {"passive": lambda: passive(corner.passive()),
                "twin": lambda: twin(corner.twin()),
                "active": lambda: active_pi("skyhook", defaults=corner.active()),
                "hydropneumatic": lambda: hydropneumatic(corner.hydropneumatic()),
                "semi_active": lambda: semi_active("skyhook", vehicle=corner)}
        if spec not in make:
            raise ValueError(f"strut {spec!r} is not known: choose from {', '.join(STRUTS)}, "
                             "or give a quarter-car model or a models.strut.Strut")
        return make[spec]().strut
    if isinstance(spec, Model):
        if spec.strut is None:
            raise ValueError(f"model {spec.name!r} declares no strut (Model.strut), so the half "
                             "car cannot take it: a force limit on a command that reads an "
                             "acceleration, a network with a floating chain, a tyre "
                             "roll-off (which belongs to the quarter car's tyre), a "
                             "semi-active law that reads the tyre deflection or a command "
                             "input; use the unsaturated loop, another network, no "
                             "roll-off or a law of the strut's measurements")
        return spec.strut
    raise ValueError(f"strut {spec!r}: give a name ({', '.join(STRUTS)}), a quarter-car "
                     "model or a models.strut.Strut")


def _parameters(vehicle, struts):
    """The half car's parameter dataclass and its defaults."""
    names = list(VEHICLE_FIELDS)
    values = {"m": vehicle.m, "I": vehicle.I, "mu_f": vehicle.mu_f, "mu_r": vehicle.mu_r,
              "kt_f": vehicle.kt_f, "kt_r": vehicle.kt_r}
    rules = {n: POSITIVE for n in VEHICLE_FIELDS}
    for s, tag in zip(struts, ("f", "r")):
        for n in s.parameters:
            names.append(f"{n}_{tag}")
            values[f"{n}_{tag}"] = float(s.defaults[n])
            if s.validate is None:
                rules[f"{n}_{tag}"] = s.rules.get(n, POSITIVE)
    a, b = vehicle.a, vehicle.b
    L = a + b

    def post_init(self):
        for n in VEHICLE_FIELDS:
            object.__setattr__(self, n, POSITIVE.check(f"HalfCarParameters.{n}",
                                                       getattr(self, n)))
        for s, tag, share in zip(struts, ("f", "r"), (b / L, a / L)):
            vals = {n: getattr(self, f"{n}_{tag}") for n in s.parameters}
            s.check(vals, self.m * share, f"{'front' if tag == 'f' else 'rear'} strut: ",
                    f"_{tag}")
            for n in s.parameters:
                object.__setattr__(self, f"{n}_{tag}", float(getattr(self, f"{n}_{tag}")))

    namespace = {"__post_init__": post_init,
                 "__doc__": f"Parameters of the half car {vehicle.name!r} ({struts[0].name} "
                            f"front, {struts[1].name} rear): m (kg), I (kg m^2), mu (kg), "
                            "kt (N/m), then each strut's with suffix _f and _r."}
    if all(s.validate is None for s in struts):  # the vectorised check of Model.check_p
        namespace["rules"] = classmethod(lambda cls: {n: rules[n] for n in names})
    cls = make_dataclass("HalfCarParameters", [(n, float, field(default=values[n]))
                                               for n in names],
                         bases=(ParameterSet,), frozen=True, namespace=namespace)
    return cls(), tuple(names)


def half_car(front="passive", rear=None, vehicle="compact", pitch_weighting=True):
    """The half car with a strut at each axle, a :class:`~models.model.Model`.

    Parameters
    ----------
    front, rear : str, models.Model or models.strut.Strut
        The strut of each axle (:func:`strut_for`); ``rear`` defaults to the
        front's kind.
    vehicle : str or models.vehicles.HalfCar
        A key of :data:`models.vehicles.HALF_CARS` or a half car.
    pitch_weighting : bool
        Put the :math:`W_e` filter of the pitch acceleration in the model
        (output ``pitch_we`` and the pooled ``av``).

    Returns
    -------
    Model
        Inputs ``xo_f``, ``xo_r`` (the road under each wheel, m); states,
        outputs and parameters as in the module docstring; ``wheelbase`` set.

    Raises
    ------
    ValueError
        A vehicle with ``a``, ``b`` or ``I`` not positive (from
        :class:`~models.vehicles.HalfCar`), an unknown strut or a model without
        a strut (the message names the axle), strut values their rules refuse at the load of their axle.
    """
    car = half_car_vehicle(vehicle)
    rear = front if rear is None else rear
    if isinstance(rear, Model) and rear is front:
        rear = front
    struts = []
    for spec, axle in ((front, "front"), (rear, "rear")):
        try:
            struts.append(strut_for(spec, car.corner(axle)))
        except ValueError as exc:  # which axle
            raise ValueError(f"{axle} axle: {exc}") from None
    struts = tuple(struts)
    defaults, names = _parameters(car, struts)
    a, b, L = car.a, car.b, car.wheelbase
    nf, nr = struts[0].nz, struts[1].nz
    Aw, Bw, Cw, _ = wk_state_space(WE)
    nw = Aw.shape[0] if pitch_weighting else 0
    nx = 8 + nf + nr + nw
    x, u, p = ca.SX.sym("x", nx), ca.SX.sym("u", 2), ca.SX.sym("p", len(names))
    P = {n: p[i] for i, n in enumerate(names)}
    z, vz, th, om, xuf, vuf, xur, vur = (x[i] for i in range(8))
    zf, zr = x[8:8 + nf], x[8 + nf:8 + nf + nr]
    acc = ca.SX.sym("acc", 4)  # heave, pitch, front wheel, rear wheel accelerations
    az, ath, auf, aur = (acc[i] for i in range(4))
    ends = {"f": ((z - a * th, vz - a * om, az - a * ath), (xuf, vuf, auf)),
            "r": ((z + b * th, vz + b * om, az + b * ath), (xur, vur, aur))}
    out = {}
    for s, tag, zs, share in ((struts[0], "f", zf, b / L), (struts[1], "r", zr, a / L)):
        ps = ca.vertcat(*(P[f"{n}_{tag}"] for n in s.parameters)) if s.parameters \
            else ca.SX(0, 1)
        out[tag] = mount(s, *ends[tag], zs, ps, P["m"] * share)
    Ff, Fr = out["f"][0], out["r"][0]
    tyre_f, tyre_r = P["kt_f"] * (u[0] - xuf), P["kt_r"] * (u[1] - xur)
    E = ca.vertcat(P["m"] * az - Ff - Fr, P["I"] * ath + a * Ff - b * Fr,
                   P["mu_f"] * auf - tyre_f + Ff, P["mu_r"] * aur - tyre_r + Fr)
    J = ca.jacobian(E, acc)
    E0 = ca.substitute(E, acc, ca.SX.zeros(4))
    diagonal = all(J[i, j].is_zero() for i in range(4) for j in range(4) if i != j)
    sol = -E0 / ca.diag(J) if diagonal else ca.solve(J, -E0)
    sub = lambda e: ca.substitute(e, acc, sol)
    az_, ath_, auf_, aur_ = (sol[i] for i in range(4))
    xdot = [vz, az_, om, ath_, vuf, auf_, vur, aur_, sub(out["f"][1]), sub(out["r"][1])]
    y, outputs = [], []

    def emit(name, e):
        outputs.append(name)
        y.append(e)
    point = lambda s: az_ - s * ath_  # vertical acceleration s ahead of the centre of gravity
    emit("acc", point(car.seat))
    emit("heave_acc", az_)
    emit("pitch_acc", ath_)
    emit("acc_rear_seat", point(car.rear_seat))
    if pitch_weighting:
        xw = x[8 + nf + nr:]
        xdot.append(ca.mtimes(ca.DM(Aw), xw) + ca.DM(Bw) * ath_)
        emit("pitch_we", ca.mtimes(ca.DM(Cw), xw))
    emit("z", z)
    emit("theta", th)
    for tag, (body, wheel), xo, kt, aw, s in (
            ("f", ends["f"], u[0], P["kt_f"], auf_, struts[0]),
            ("r", ends["r"], u[1], P["kt_r"], aur_, struts[1])):
        emit(f"travel_{tag}", wheel[0] - body[0])
        emit(f"tire_deflection_{tag}", xo - wheel[0])
        emit(f"dtl_{tag}", kt * (xo - wheel[0]))
        emit(f"wheel_acc_{tag}", aw)
        emit(f"strut_force_{tag}", sub(out[tag][0]))
        for k, o in enumerate(s.outputs):
            emit(f"{o}_{tag}", sub(out[tag][2][k]))
    f = ca.Function("half_car", [x, u, p], [ca.vertcat(*xdot), ca.vertcat(*y)],
                    ["x", "u", "p"], ["xdot", "y"])
    states = (("z", "vz", "theta", "omega", "xu_f", "vu_f", "xu_r", "vu_r")
              + tuple(f"{n}_f" for n in struts[0].states)
              + tuple(f"{n}_r" for n in struts[1].states)
              + tuple(f"we{i}" for i in range(nw)))
    half = (0.5, 0.5)
    pools = tuple((n, tuple(zip((f"{n}_f", f"{n}_r"), half)))
                  for n in ("dtl", "travel", "tire_deflection"))
    pools += (("av_unweighted", (("acc", 1.0), ("pitch_acc", PITCH_FACTOR ** 2))),)
    if pitch_weighting:
        pools += (("av", (("acc_wk", 1.0), ("pitch_we", PITCH_FACTOR ** 2))),)
    # each tyre's static load, for its lift-off count (dtl_f, dtl_r: Model.tyres)
    load = ca.Function("static_load", [p], [ca.vertcat(
        (P["m"] * b / L + P["mu_f"]) * GRAVITY, (P["m"] * a / L + P["mu_r"]) * GRAVITY)],
        ["p"], ["load"])
    return Model(f"half_car({struts[0].name}, {struts[1].name})", f, states, ("xo_f", "xo_r"),
                 tuple(outputs), names, defaults, load=load, pools=pools, wheelbase=L,
                 companion=_companion(struts, car, pitch_weighting, names, states))


def _companion(struts, car, pitch_weighting, names, states):
    """The half car with each strut's companion (:attr:`models.strut.Strut.companion`) in
    its place, its parameters from the car's and its states embedded: the companion of
    the stationary start (:class:`models.model.Companion`); None if no strut has one."""
    if all(s.companion is None for s in struts):
        return None
    linear = [s if s.companion is None else s.companion.strut for s in struts]
    comp = half_car(*linear, vehicle=car, pitch_weighting=pitch_weighting)
    p = ca.SX.sym("p", len(names))
    P = {n: p[i] for i, n in enumerate(names)}
    pc = [P[n] for n in VEHICLE_FIELDS]
    for s, tag in zip(struts, ("f", "r")):
        ps = [P[f"{n}_{tag}"] for n in s.parameters]
        pc += ps if s.companion is None else \
            ca.vertsplit(s.companion.parameters(ca.vertcat(*ps)))
    pc = ca.Function("companion_parameters", [p], [ca.vertcat(*pc)], ["p"], ["pc"])
    E = np.zeros((len(states), comp.nx))
    nw = len(states) - 8 - struts[0].nz - struts[1].nz
    E[:8, :8] = np.eye(8)  # the body and the wheels
    E[len(states) - nw:, comp.nx - nw:] = np.eye(nw)  # the We filter
    arm = {"f": -car.a, "r": car.b}  # the body point above each axle: z + arm theta
    col = comp.states.index
    unit = np.eye(comp.nx)
    for s, tag, c in zip(struts, ("f", "r"), linear):
        # the ends (x_b, v_b, x_w, v_w) and the companion strut's states, in comp's states
        body_x = unit[col("z")] + arm[tag] * unit[col("theta")]
        body_v = unit[col("vz")] + arm[tag] * unit[col("omega")]
        basis = np.vstack([body_x, body_v, unit[col(f"xu_{tag}")], unit[col(f"vu_{tag}")]]
                          + [unit[col(f"{n}_{tag}")] for n in c.states])
        M = np.hstack([np.zeros((s.nz, 4)), np.eye(s.nz)]) if s.companion is None else \
            s.companion.embedding
        rows = [states.index(f"{n}_{tag}") for n in s.states]
        E[rows] = M @ basis
    return Companion(comp, pc, E)
