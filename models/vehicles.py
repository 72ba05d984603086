r"""Named quarter-car vehicles: the masses, the tyre and a reference strut.

Table 3 of the paper (:data:`VEHICLES` ``["table3"]``, the default of every
model) has a 20 kN/m tyre, about a tenth of a passenger-car tyre
(150-300 kN/m): the static tyre deflection is 167 mm and the wheel-hop mode
sits near 4.7 Hz, inside the peak of the ISO 2631-1 :math:`W_k` weighting,
instead of 10-12 Hz. The other entries are quarter cars with a realistic
tyre, so that a finding can be checked on a realistic vehicle.

==================  ======  =====  ========  ======  =======  ======  =======  ========
name                ms kg   mu kg  kt kN/m   k kN/m  c kNs/m  body Hz  hop Hz  tyre mm
==================  ======  =====  ========  ======  =======  ======  =======  ========
table3              300     40     20        15      1.0      0.84    4.77     167
table3_stiff_tyre   300     40     200       15      1.0      1.09    11.7     16.7
smith_wang          250     35     150       14.2    1.13     1.15    10.9     18.6
compact             280     35     180       15.9    1.27     1.15    11.9     17.2
suv                 480     60     260       27.3    2.17     1.14    11.0     20.4
light_truck         700     90     400       62.2    3.96     1.39    11.4     19.4
==================  ======  =====  ========  ======  =======  ======  =======  ========

(``body`` and ``hop``: the undamped natural frequencies of
:meth:`Vehicle.frequencies`; ``tyre``: the static tyre deflection
:attr:`Vehicle.static_deflection`.)

Sources. ``table3`` is the paper's Table 3; ``table3_stiff_tyre`` the same
car with a 200 kN/m tyre (the one change the issue's check made).
``smith_wang`` has the masses and tyre of the quarter car of M. C. Smith and
F.-C. Wang, "Performance benefits in passive vehicle suspensions employing
inerters", Vehicle System Dynamics 42 (2004) 235-257 (ms = 250 kg,
mu = 35 kg, kt = 150 kN/m). ``compact``, ``suv`` and ``light_truck`` are
*typical values*, not one published car: corner masses of a 1.2 t compact
car, a 2.2 t large car / SUV and a loaded light truck (heavier, solid-axle
unsprung mass), tyres of 180, 260 and 400 kN/m, chosen so that the modes
fall where textbooks place them for such vehicles (body 1-1.5 Hz, wheel hop
10-12 Hz; e.g. T. D. Gillespie, *Fundamentals of Vehicle Dynamics*, SAE 1992,
ch. 5). The reference struts of every vehicle but ``table3`` (whose strut is
Table 3's) are ours: the spring for a body frequency of 1.2 Hz on the sprung
mass alone (1.5 Hz for the truck), :math:`k = m_s (2\pi f_b)^2`, and the
damper for a damping ratio of 0.3 on it, :math:`c = 0.6 \sqrt{k m_s}`
(rounded).

None has tyre damping (``ct = 0``): the project's models have no tyre
damper. A vehicle with ``ct > 0`` can be described (the LQ limit of
:mod:`design.optimize.limits` uses it), but the strut models refuse it.

A :class:`Vehicle` gives the parameter dataclasses of every model on it
(:meth:`Vehicle.passive`, :meth:`Vehicle.twin`, :meth:`Vehicle.active`,
:meth:`Vehicle.hydropneumatic`): the vehicle's masses and tyre, the strut
values given, else the vehicle's reference strut (the twin's two branches
both at the reference, as Table 3's twin is).

Half cars
---------
:data:`HALF_CARS` are pitch-plane cars (:class:`HalfCar`, for
:mod:`models.half_car`): half the sprung mass :math:`m` of the car, its pitch
inertia :math:`I` (half the car's), the centre of gravity :math:`a` behind the
front axle and :math:`b` ahead of the rear one (wheelbase :math:`L = a + b`),
each axle's wheel and tyre, a reference strut per axle and two seats (m ahead
of the centre of gravity, negative behind). The static load puts the corner
masses :math:`m b / L` (front) and :math:`m a / L` (rear) on the axles; the
dynamic index :math:`I / (m a b)` is 1 when the body is two such masses with
nothing between them (the two ends then decouple).

==========  =====  ======  ====  ====  =====  =====  =====  =====  ======  ======
name        m kg   I kgm2  a m   b m   front  rear   DI     mu kg  kt kN/m  body Hz
==========  =====  ======  ====  ====  =====  =====  =====  =====  ======  ======
table3      600    1014    1.30  1.30  300    300    1.000  40/40  20      1.13/1.13
compact     470    840     1.05  1.55  280.2  189.8  1.098  35/30  180     1.2/1.2
suv         873    1800    1.30  1.60  481.7  391.3  0.991  60/60  260     1.2/1.2
==========  =====  ======  ====  ====  =====  =====  =====  =====  ======  ======

(``front``/``rear``: the corner masses, kg; ``body``: each corner's
:math:`\sqrt{k/m}/2\pi` with its reference spring.) All three are ours, not one
published car: ``table3`` puts the paper's quarter car at both axles of a
symmetric body with dynamic index 1 (the paper has no half car); ``compact``
and ``suv`` carry the quarter cars ``compact`` and ``suv`` of :data:`VEHICLES`
at their front axle (60 % and 55 % of the weight on the front axle, wheelbases
2.6 and 2.9 m, dynamic indices near 1 as textbooks give for passenger cars,
e.g. Gillespie ch. 5), the driver's hip point 1.35 / 1.45 m and the rear
passenger's 2.25 / 2.40 m behind the front axle. The reference struts give
both corners the same 1.2 Hz body frequency and damping ratio 0.3, as the
quarter cars' do: no front-to-rear frequency ratio is built in, so the one
an optimiser finds is its own (Olley's flat-ride rule asks for the front
softer than the rear).
"""

from dataclasses import dataclass
import math

from .parameters import (GRAVITY, ActiveParameters, PassiveParameters, TwinParameters,
                         is_real)

__all__ = ["Vehicle", "VEHICLES", "vehicle", "HalfCar", "HALF_CARS", "half_car_vehicle"]


@dataclass(frozen=True)
class Vehicle:
    """One quarter car: body, wheel and tyre, a reference strut, its source.

    Attributes
    ----------
    name : str
        Its key in :data:`VEHICLES`.
    ms : float
        Sprung (body) mass of the quarter car, kg.
    mu : float
        Unsprung (wheel, hub, brake, part of the links) mass, kg.
    kt : float
        Vertical tyre stiffness, N/m.
    source : str
        Where the numbers come from.
    k1 : float
        Stiffness of the reference (passive) strut, N/m (Table 3's by default).
    c1 : float
        Damping of the reference strut, N s/m (Table 3's by default).
    ct : float
        Tyre damping, N s/m (>= 0; the strut models need 0).
    """

    name: str
    ms: float
    mu: float
    kt: float
    source: str
    k1: float = PassiveParameters.k1
    c1: float = PassiveParameters.c1
    ct: float = 0.0

    def __post_init__(self):
        for field in ("ms", "mu", "kt", "k1", "c1", "ct"):
            v = getattr(self, field)
            low = 0 if field == "ct" else None
            ok = is_real(v) and math.isfinite(v) and (v >= 0 if low == 0 else v > 0)
            if not ok:
                rule = ">= 0" if field == "ct" else "> 0"
                raise ValueError(f"Vehicle {self.name!r}: {field} = {v!r} must be finite "
                                 f"and {rule}")
            object.__setattr__(self, field, float(v))

    @property
    def body(self):
        """``{"ms": ..., "mu": ..., "kt": ...}``, the fields every model shares."""
        return {"ms": self.ms, "mu": self.mu, "kt": self.kt}

    @property
    def static_load(self):
        """Static tyre load :math:`(m_s + m_u) g`, N."""
        return (self.ms + self.mu) * GRAVITY

    @property
    def static_deflection(self):
        """Static tyre deflection :math:`(m_s + m_u) g / k_t`, m."""
        return self.static_load / self.kt

    def frequencies(self, k=None):
        r"""Undamped body and wheel-hop natural frequencies, Hz.

        The roots :math:`\omega^2` of
        :math:`m_s m_u \omega^4 - (k m_u + (k + k_t) m_s)\,\omega^2 + k k_t = 0`,
        the undamped two-mass system with strut stiffness :math:`k`.

        Parameters
        ----------
        k : float, optional
            Static strut stiffness, N/m (default :attr:`k1`).

        Returns
        -------
        (float, float)
            Body (lower) and wheel-hop (higher) frequency, Hz.
        """
        k = self.k1 if k is None else k
        if not (is_real(k) and math.isfinite(k) and k > 0):
            raise ValueError(f"frequencies: k = {k!r} must be a finite stiffness > 0, N/m")
        a, b, c = self.ms * self.mu, k * self.mu + (k + self.kt) * self.ms, k * self.kt
        root = math.sqrt(b * b - 4 * a * c)  # > 0: the discriminant is a sum of squares
        low, high = 2 * c / (b + root), (b + root) / (2 * a)  # without cancellation
        return math.sqrt(low) / (2 * math.pi), math.sqrt(high) / (2 * math.pi)

    def _strut(self, model):  # an unknown strut field: ValueError from replace()
        if self.ct != 0:
            raise ValueError(f"Vehicle {self.name!r}: ct = {self.ct:g} N s/m, but the {model} "
                             "model has no tyre damper; use a vehicle with ct = 0")

    def passive(self, **strut):
        """:class:`~models.parameters.PassiveParameters` on this vehicle.

        Parameters
        ----------
        **strut
            ``c1``, ``k1`` (the reference strut when omitted).
        """
        self._strut("passive")
        return PassiveParameters(**self.body).replace(**{"c1": self.c1, "k1": self.k1, **strut})

    def _twin_strut(self, strut):
        return {"c1": self.c1, "k1": self.k1, "c2": self.c1, "k2": self.k1, **strut}

    def twin(self, **strut):
        """:class:`~models.parameters.TwinParameters` on this vehicle.

        Parameters
        ----------
        **strut
            ``c1``, ``k1``, ``c2``, ``k2`` (omitted: ``c1 = c2`` and
            ``k1 = k2`` the reference strut's, as in Table 3).
        """
        self._strut("twin")
        return TwinParameters(**self.body).replace(**self._twin_strut(strut))

    def active(self, **strut):
        """:class:`~models.parameters.ActiveParameters` on this vehicle.

        Parameters
        ----------
        **strut
            Strut fields (as :meth:`twin`) and gains (the dataclass defaults
            when omitted).
        """
        self._strut("active")
        return ActiveParameters(**self.body).replace(**self._twin_strut(strut))

    def hydropneumatic(self, **strut):
        """:class:`~models.hydropneumatic.HydropneumaticParameters` on this vehicle.

        Parameters
        ----------
        **strut
            Any field of the dataclass (the strut as :meth:`twin`, the rest at
            the dataclass defaults when omitted).
        """
        from .hydropneumatic import HydropneumaticParameters
        self._strut("hydropneumatic")
        return HydropneumaticParameters(**self.body).replace(**self._twin_strut(strut))

    def as_dict(self):
        """The fields and the derived quantities, for a study's inputs file."""
        body, hop = self.frequencies()
        return {"name": self.name, "ms": self.ms, "mu": self.mu, "kt": self.kt,
                "k1": self.k1, "c1": self.c1, "ct": self.ct, "source": self.source,
                "static_load": self.static_load, "static_deflection": self.static_deflection,
                "body_hz": body, "wheel_hop_hz": hop}


_TABLE3 = PassiveParameters()

_TYPICAL = ("typical values (ours, not one published car): {what}, modes in the ranges of "
            "Gillespie, Fundamentals of Vehicle Dynamics (SAE 1992), ch. 5; reference strut "
            "for a {fb} Hz body, damping ratio 0.3")

VEHICLES = {
    "table3": Vehicle("table3", _TABLE3.ms, _TABLE3.mu, _TABLE3.kt,
                      "Hassan et al., Table 3 (the paper's quarter car; a soft 20 kN/m tyre)",
                      _TABLE3.k1, _TABLE3.c1),
    "table3_stiff_tyre": Vehicle("table3_stiff_tyre", _TABLE3.ms, _TABLE3.mu, 200e3,
                                 "Table 3 with a 200 kN/m passenger-car tyre (nothing else "
                                 "changed)", _TABLE3.k1, _TABLE3.c1),
    "smith_wang": Vehicle("smith_wang", 250.0, 35.0, 150e3,
                          "M. C. Smith, F.-C. Wang, Performance benefits in passive vehicle "
                          "suspensions employing inerters, Vehicle System Dynamics 42 (2004): "
                          "the quarter car of the inerter literature; reference strut ours "
                          "(1.2 Hz body, damping ratio 0.3)", 14200.0, 1130.0),
    "compact": Vehicle("compact", 280.0, 35.0, 180e3,
                       _TYPICAL.format(what="front corner of a 1.2 t compact car", fb=1.2),
                       15900.0, 1270.0),
    "suv": Vehicle("suv", 480.0, 60.0, 260e3,
                   _TYPICAL.format(what="corner of a 2.2 t large car / SUV", fb=1.2),
                   27300.0, 2170.0),
    "light_truck": Vehicle("light_truck", 700.0, 90.0, 400e3,
                           _TYPICAL.format(what="loaded rear corner of a light truck, "
                                           "solid axle", fb=1.5), 62200.0, 3960.0),
}
"""The named vehicles, by the name ``--vehicle`` takes."""


def vehicle(name):
    """The :class:`Vehicle` called ``name``.

    Parameters
    ----------
    name : str or Vehicle
        A key of :data:`VEHICLES` (a Vehicle is returned as it is).

    Raises
    ------
    ValueError
        An unknown name, with the choices.
    """
    return _named(name, VEHICLES, Vehicle, "vehicle")


def _named(name, table, cls, what):
    """``name`` itself if a ``cls``, else ``table[name]``; ValueError naming the choices."""
    if isinstance(name, cls):
        return name
    if not isinstance(name, str) or name not in table:
        raise ValueError(f"{what} {name!r} is not known: choose from {', '.join(table)}")
    return table[name]


@dataclass(frozen=True)
class HalfCar:
    """A pitch-plane half car: the body, two axles, two seats, its source.

    Attributes
    ----------
    name : str
        Its key in :data:`HALF_CARS`.
    m : float
        Sprung mass of the half car, kg.
    I : float
        Pitch inertia about the centre of gravity, kg m^2 (> 0).
    a, b : float
        Distance of the centre of gravity behind the front axle and ahead of
        the rear axle, m (> 0).
    mu_f, mu_r : float
        Unsprung mass of the front and rear wheel, kg.
    kt_f, kt_r : float
        Tyre stiffness, N/m.
    k_f, c_f, k_r, c_r : float
        Reference strut of each axle, N/m and N s/m.
    seat, rear_seat : float
        The driver's and the rear passenger's seat, m ahead of the centre of
        gravity (negative: behind).
    source : str
    """

    name: str
    m: float
    I: float
    a: float
    b: float
    mu_f: float
    mu_r: float
    kt_f: float
    kt_r: float
    k_f: float
    c_f: float
    k_r: float
    c_r: float
    seat: float
    rear_seat: float
    source: str

    def __post_init__(self):
        for field in ("m", "I", "a", "b", "mu_f", "mu_r", "kt_f", "kt_r", "k_f", "c_f",
                      "k_r", "c_r", "seat", "rear_seat"):
            v = getattr(self, field)
            if not (is_real(v) and math.isfinite(v)):
                raise ValueError(f"HalfCar {self.name!r}: {field} = {v!r} must be a finite "
                                 "number")
            if field not in ("seat", "rear_seat") and not v > 0:
                why = {"a": " (the centre of gravity lies between the axles)",
                       "b": " (the centre of gravity lies between the axles)",
                       "I": " (a body has a positive pitch inertia)"}.get(field, "")
                raise ValueError(f"HalfCar {self.name!r}: {field} = {v!r} must be > 0{why}")
            object.__setattr__(self, field, float(v))

    @property
    def wheelbase(self):
        """:math:`L = a + b`, m."""
        return self.a + self.b

    @property
    def dynamic_index(self):
        """:math:`I / (m a b)`: 1 decouples the two ends of the body."""
        return self.I / (self.m * self.a * self.b)

    def corner_mass(self, axle):
        """The static sprung mass on one axle, kg.

        Parameters
        ----------
        axle : {"front", "rear"}
            :math:`m b/L` at the front, :math:`m a/L` at the rear.
        """
        return self.m * (self.b if _axle(axle) == "front" else self.a) / self.wheelbase

    def corner(self, axle):
        """The quarter car of one axle: its corner mass, wheel, tyre and strut.

        Parameters
        ----------
        axle : {"front", "rear"}

        Returns
        -------
        Vehicle
            Named ``<name>_front`` / ``<name>_rear``; at dynamic index 1 that
            axle of the half car is this quarter car exactly.
        """
        s = "f" if _axle(axle) == "front" else "r"
        return Vehicle(f"{self.name}_{axle}", self.corner_mass(axle), getattr(self, f"mu_{s}"),
                       getattr(self, f"kt_{s}"), f"the {axle} axle of {self.name}",
                       getattr(self, f"k_{s}"), getattr(self, f"c_{s}"))

    def replace(self, **changes):
        """A copy with some fields changed (validated again)."""
        from dataclasses import replace
        return replace(self, **changes)

    def as_dict(self):
        """The fields and the derived quantities, for a study's inputs file."""
        out = {k: getattr(self, k) for k in self.__dataclass_fields__}
        out.update(wheelbase=self.wheelbase, dynamic_index=self.dynamic_index,
                   mass_front=self.corner_mass("front"), mass_rear=self.corner_mass("rear"),
                   body_hz_front=self.corner("front").frequencies()[0],
                   body_hz_rear=self.corner("rear").frequencies()[0])
        return out


def _axle(axle):
    if axle not in ("front", "rear"):
        raise ValueError(f"axle {axle!r}: choose 'front' or 'rear'")
    return axle


_OURS = ("typical values (ours, not one published car): {what}; reference struts for a "
         "1.2 Hz body and damping ratio 0.3 at both corners (no front-to-rear ratio built in)")

HALF_CARS = {
    "table3": HalfCar("table3", 600.0, 1014.0, 1.3, 1.3, 40.0, 40.0, 20e3, 20e3, 15000.0,
                      1000.0, 15000.0, 1000.0, 0.0, -0.9,
                      "ours: the paper's Table 3 quarter car at both axles of a symmetric "
                      "body with dynamic index 1 (the paper has no half car)"),
    "compact": HalfCar("compact", 470.0, 840.0, 1.05, 1.55, 35.0, 30.0, 180e3, 180e3, 15900.0,
                       1270.0, 10800.0, 860.0, -0.30, -1.20,
                       _OURS.format(what="a 1.2 t compact car, 60 % of the weight on the "
                                    "front axle, wheelbase 2.6 m, the quarter car 'compact' "
                                    "at its front axle, dynamic index 1.1")),
    "suv": HalfCar("suv", 873.0, 1800.0, 1.3, 1.6, 60.0, 60.0, 260e3, 260e3, 27400.0, 2180.0,
                   22200.0, 1770.0, -0.15, -1.10,
                   _OURS.format(what="a 2.2 t large car / SUV, 55 % on the front axle, "
                                "wheelbase 2.9 m, the quarter car 'suv' at its front axle, "
                                "dynamic index 1.0")),
}
"""The named half cars, by the name ``--vehicle`` takes in the half-car study."""


def half_car_vehicle(name):
    """The :class:`HalfCar` called ``name``.

    Parameters
    ----------
    name : str or HalfCar
        A key of :data:`HALF_CARS` (a HalfCar is returned as it is).

    Raises
    ------
    ValueError
        An unknown name, with the choices.
    """
    return _named(name, HALF_CARS, HalfCar, "half car")
