r"""Nonlinear hydro-pneumatic twin-accumulator strut: gas springs, orifices, end stops, lift-off.

The network is the linear twin's (Fig. 1-2b, :mod:`models.twin`): the main
valve :math:`c_1` between body :math:`x_s` and wheel :math:`x_u`, in parallel
with the series branch [gas spring 1 between the body and a massless node
:math:`x_3`] + [gas spring 2 in parallel with the second valve :math:`c_2`
between the node and the wheel]. Every element is made physical. States
:math:`x = (x_s, \dot x_s, x_u, \dot x_u, x_3)` are measured from static
equilibrium (positions up), input the road height :math:`x_o`.

**Gas springs.** Accumulator :math:`i` holds a gas volume behind an
equivalent hydraulic area :math:`A_i`; its compression from equilibrium is
:math:`d_1 = x_3 - x_s` and :math:`d_2 = x_u - x_3` (positive: the gas is
compressed). At static equilibrium both series springs carry the body weight
(the parallel valve carries nothing), which fixes the static pressures and,
with the tangent stiffness :math:`k_i` (Table 3), the static gas volumes:

.. math::

    (p_{0i} - p_a) A_i = m_s g, \qquad
    k_i = \frac{n p_{0i} A_i^2}{V_{0i}} \;\Rightarrow\;
    V_{0i} = \frac{n p_{0i} A_i^2}{k_i}, \qquad
    p_i = p_{0i} \Big(\frac{V_{0i}}{V_{0i} - A_i d_i}\Big)^{n}

(polytropic :math:`p V^n = \text{const}`, absolute pressures, ambient
:math:`p_a` on the other side). The spring force is
:math:`(p_i - p_a) A_i = m_s g + F_i` with the increment
:math:`F_i = A_i (p_i - p_{0i})`, whose slope at :math:`d_i = 0` is exactly
:math:`k_i`. The precharge :math:`p_{ci} < p_{0i}` (gas pressure with the
accumulator empty of oil) sets the accumulator size
:math:`V_{ai} = V_{0i} (p_{0i}/p_{ci})^{1/n}`; the separator seat beyond it
is not modelled (with the defaults it lies 0.14 m of gas stroke away, beyond
the rebound stop).

**Orifices.** Each valve has a laminar and a turbulent (quadratic) term,
the quadratic one smoothed with the velocity width :math:`\varepsilon`
(``v_smooth``) so that its slope at zero flow is exactly zero:

.. math::

    F_{c1} = c_1 v + c_{q1} v \big(\sqrt{v^2 + \varepsilon^2} - \varepsilon\big),
    \qquad v = \dot x_u - \dot x_s

(within :math:`\varepsilon/|v|` relative of :math:`c_{q1} v |v|`). The node
is massless: the force through gas spring 1 equals the force through gas
spring 2 plus the valve :math:`c_2`, :math:`F_{c2} = F_1 - F_2` (the static
parts cancel), and the valve's flow velocity
:math:`w = \dot x_u - \dot x_3` follows from the exact inverse of
:math:`F = c_2 w + c_{q2} w |w|` (the root of the quadratic, written without
cancellation), with :math:`|F|` smoothed with the force width
:math:`c_2 \varepsilon`:

.. math::

    w = \frac{2 F_{c2}}{c_2 + \sqrt{c_2^2 + 4 c_{q2}
        \big(\sqrt{F_{c2}^2 + c_2^2\varepsilon^2} - c_2 \varepsilon\big)}},
    \qquad \dot x_3 = \dot x_u - w

so :math:`dw/dF = 1/c_2` at zero flow, exactly the linear twin's node law.
No node mass is needed.

**End stops** act on the strut extension :math:`e = x_s - x_u`
(= -``travel``; compression < 0 < rebound): beyond the limits
:math:`e_c < 0 < e_r` a progressive (quadratic) bump stop pushes the body
away from the wheel,

.. math::

    F_s = k_s\, r(e_c - e)^2 - k_s\, r(e - e_r)^2,

**Tire.** It can only push: with :math:`z = k_t (x_o - x_u) + (m_s + m_u) g`,
the contact force is :math:`F_t = r(z)` (zero, i.e. lift-off, for
:math:`z \le -\delta`). Here :math:`r` is the C2 smooth ramp of width
:math:`\delta` (``s_smooth`` for the stops, ``f_smooth`` for the tire):
:math:`r(z) = 0` for :math:`z \le -\delta`, :math:`z` for :math:`z \ge \delta`,
:math:`2\delta (s^3 - s^4/2)` with :math:`s = (z + \delta)/(2\delta)` between
(value, slope and curvature continuous). Being exactly the identity or zero
outside the band, it changes nothing at equilibrium.

**Newton**, gravity explicit, grouped so that :math:`f(0, 0, p) = 0` holds
to the bit (each bracket is zero at rest):

.. math::

    F &= (m_s g + F_1) + F_{c1} + F_s \quad\text{(strut force on the body)}\\
    m_s \ddot x_s &= F - m_s g \\
    m_u \ddot x_u &= [F_t - (m_s + m_u) g] - [F - m_s g]

At equilibrium the Jacobians :math:`(A, B, C, D)` are exactly those of
:func:`models.twin` with the same :math:`m_s, m_u, k_t, c_1, k_1, c_2, k_2`
(to rounding).

**Sizing of the defaults** (Table 3 for the masses, tire, ``c1, k1, c2, k2``;
the rest ours, in the ranges of passenger-car hydro-pneumatic struts
described by W. Bauer, *Hydropneumatic Suspension Systems*, Springer 2011):

* equivalent areas: piston diameter 35 mm for both accumulators,
  :math:`A = 9.62\,\mathrm{cm^2}` (ours);
* static pressures :math:`p_0 = p_a + m_s g / A = 31.6` bar absolute
  (30.6 bar gauge), within the usual 20-60 bar;
* polytropic index :math:`n = 1.3` (ours: between isothermal 1 and adiabatic
  1.4, as for gas springs at ride frequencies);
* static gas volumes :math:`V_0 = n p_0 A^2 / k = 0.253` L each (k = 15 kN/m),
  precharge 18 bar, accumulator size :math:`V_a = 0.39` L (ours);
* quadratic coefficients :math:`c_{qi} = c_i / v_q` with :math:`v_q = 0.5`
  m/s: the turbulent term equals the laminar one at 0.5 m/s, inside the
  0.1-1 m/s damper velocity range of road driving (ours). With an orifice
  :math:`\Delta p = \rho Q^2 / (2 C_d^2 A_o^2)`, :math:`Q = A v`, it is
  :math:`c_q = \rho A^3 / (2 C_d^2 A_o^2)`: oil :math:`\rho = 860` kg/m^3,
  :math:`C_d = 0.7` give an equivalent orifice diameter of 5.0 mm
  (:meth:`HydropneumaticParameters.orifice_diameter`);
* end stops at -0.08 m (compression) and +0.08 m (rebound) of strut
  extension, a quadratic bump stop :math:`k_s = 2.5 \cdot 10^7` N/m^2
  (10 kN at 20 mm, tangent 1 MN/m there; ours);
* smoothing widths: 0.01 m/s (valves: the quadratic term is within 2 % of
  :math:`c_q v|v|` at 0.5 m/s), 1 mm (stops), 10 N (tire, 0.3 % of the
  static load).
"""

from dataclasses import dataclass
import math

import casadi as ca
import numpy as np

from .model import OUTPUTS, Model, quarter_car_load, quarter_car_outputs
from .parameters import GRAVITY, ParameterSet, is_real

__all__ = ["HydropneumaticParameters", "hydropneumatic", "hydropneumatic_strut", "smooth_ramp",
           "EXTRA_OUTPUTS", "STRUT_FIELDS",
           "HYDROPNEUMATIC_BOUNDS", "require_finite", "OIL_DENSITY", "DISCHARGE_COEFFICIENT"]

OIL_DENSITY = 860.0
"""Hydraulic oil density used to express the quadratic coefficients as orifices, kg/m^3."""
DISCHARGE_COEFFICIENT = 0.7
"""Orifice discharge coefficient used for the same, -."""

STATES = ("xs", "vs", "xu", "vu", "x3")
EXTRA_OUTPUTS = ("contact_force", "p1", "p2", "gas1", "gas2", "f_stop", "stop_contact",
                 "lift_off", "vs", "vu", "x3", "power_diss")
"""Outputs after :data:`models.OUTPUTS`: tire contact force :math:`F_t` (N),
absolute gas pressures (Pa), gas volumes relative to static ``V/V0`` (-),
end-stop force on the body (N), end-stop contact (1 on a stop, else 0),
lift-off (1 where the unsmoothed tire force ``z`` <= 0, else 0), body and
wheel velocity (m/s), node position (m) and the power dissipated in the two
valves (W)."""

HYDROPNEUMATIC_BOUNDS = {"c1": (900.0, 2500.0), "k1": (15000.0, 40000.0),
                         "c2": (900.0, 2500.0), "k2": (15000.0, 40000.0)}
"""Design box: laminar valve coefficients (N s/m) and tangent gas stiffnesses
(N/m), the Table 5 box of the linear twin, so both optima are comparable."""

_POSITIVE = ("ms", "mu", "kt", "c1", "k1", "c2", "k2", "area1", "area2", "precharge1",
             "precharge2", "p_atm", "k_stop", "v_smooth", "f_smooth", "s_smooth")
_NONNEGATIVE = ("cq1", "cq2")


@dataclass(frozen=True)
class HydropneumaticParameters(ParameterSet):
    """Hydro-pneumatic twin-accumulator quarter car (defaults sized from Table 3).

    Sign convention of the travel limits: strut extension ``xs - xu`` from
    static equilibrium (the negative of the ``travel`` output), compression
    < 0 < rebound.
    """

    ms: float = 300.0
    """Sprung (body) mass, kg."""
    mu: float = 40.0
    """Unsprung (wheel) mass, kg."""
    kt: float = 20000.0
    """Tire stiffness (while in contact), N/m."""
    c1: float = 1000.0
    """Laminar coefficient of the main valve (slope at zero flow), N s/m."""
    k1: float = 15000.0
    """Tangent stiffness of gas spring 1 at static equilibrium, N/m (sets its gas volume)."""
    c2: float = 1000.0
    """Laminar coefficient of the second valve (parallel to gas spring 2), N s/m."""
    k2: float = 15000.0
    """Tangent stiffness of gas spring 2 at static equilibrium, N/m (sets its gas volume)."""
    n: float = 1.3
    """Polytropic index of the gas, - (1 isothermal ... 1.4 adiabatic)."""
    area1: float = math.pi * 0.035 ** 2 / 4
    """Equivalent hydraulic area of accumulator 1 (35 mm piston), m^2."""
    area2: float = math.pi * 0.035 ** 2 / 4
    """Equivalent hydraulic area of accumulator 2 (35 mm piston), m^2."""
    precharge1: float = 18e5
    """Gas precharge of accumulator 1 (empty of oil), Pa absolute; below the static pressure."""
    precharge2: float = 18e5
    """Gas precharge of accumulator 2 (empty of oil), Pa absolute; below the static pressure."""
    p_atm: float = 1.01325e5
    """Ambient pressure on the other side of the pistons, Pa."""
    cq1: float = 2000.0
    """Quadratic (turbulent) coefficient of the main valve, N s^2/m^2 (c1 / 0.5 m/s)."""
    cq2: float = 2000.0
    """Quadratic (turbulent) coefficient of the second valve, N s^2/m^2 (c2 / 0.5 m/s)."""
    travel_compression: float = -0.08
    """Compression end-stop position in strut extension xs - xu, m (< 0)."""
    travel_rebound: float = 0.08
    """Rebound end-stop position in strut extension xs - xu, m (> 0)."""
    k_stop: float = 2.5e7
    """Quadratic end-stop coefficient, force k_stop * penetration^2, N/m^2."""
    v_smooth: float = 0.01
    """Velocity width of the smoothed quadratic valve terms, m/s."""
    f_smooth: float = 10.0
    """Force width of the smooth tire lift-off, N."""
    s_smooth: float = 1e-3
    """Penetration width of the smooth end-stop contact, m."""

    def __post_init__(self):
        name = type(self).__name__
        for f in self.names():
            v = getattr(self, f)
            if not (is_real(v) and math.isfinite(v)):
                raise ValueError(f"{name}.{f} = {v!r} is not allowed: it must be a finite "
                                 "number (not a bool)")
        for f in _POSITIVE:
            if not getattr(self, f) > 0:
                raise ValueError(f"{name}.{f} = {getattr(self, f)!r} is not allowed: it "
                                 "must be > 0")
        for f in _NONNEGATIVE:
            if not getattr(self, f) >= 0:
                raise ValueError(f"{name}.{f} = {getattr(self, f)!r} is not allowed: it "
                                 "must be >= 0 (0: a purely laminar valve)")
        if not 1.0 <= self.n <= 1.4:
            raise ValueError(f"{name}.n = {self.n!r} is not allowed: the polytropic index "
                             "must lie in [1, 1.4] (isothermal ... adiabatic)")
        for i in (1, 2):
            pc, p0 = getattr(self, f"precharge{i}"), self.static_pressure(i)
            if not self.p_atm < pc < p0:
                raise ValueError(
                    f"{name}.precharge{i} = {pc!r} Pa is not allowed: it must lie between "
                    f"ambient {self.p_atm:g} Pa and the static pressure {p0:.6g} Pa = p_atm "
                    f"+ ms g / area{i}, or the gas cannot carry the static load (lower the "
                    f"precharge or reduce area{i})")
        margin = 2 * self.s_smooth
        if not self.travel_compression < -margin:
            raise ValueError(f"{name}.travel_compression = {self.travel_compression!r} m is "
                             f"not allowed: compression is negative strut extension, it must "
                             f"be < -2 s_smooth = {-margin:g} m")
        if not self.travel_rebound > margin:
            raise ValueError(f"{name}.travel_rebound = {self.travel_rebound!r} m is not "
                             f"allowed: rebound is positive strut extension, it must be > "
                             f"2 s_smooth = {margin:g} m")
        if not self.f_smooth < self.static_tire_load / 2:
            raise ValueError(f"{name}.f_smooth = {self.f_smooth!r} N is not allowed: it "
                             f"must be < half the static tire load ({self.static_tire_load / 2:g}"
                             " N) so that the tire law is linear at rest")

    def static_pressure(self, i):
        """Absolute gas pressure of accumulator ``i`` at rest, p_atm + ms g / A_i, Pa."""
        return self.p_atm + self.ms * GRAVITY / getattr(self, f"area{i}")

    def gas_volume(self, i):
        """Static gas volume of accumulator ``i``, V0 = n p0 A^2 / k, m^3."""
        a = getattr(self, f"area{i}")
        return self.n * self.static_pressure(i) * a ** 2 / getattr(self, f"k{i}")

    def gas_force(self, i, d):
        """Force of gas spring ``i`` at compression ``d`` from rest (polytropic law, numpy).

        Parameters
        ----------
        i : {1, 2}
            The accumulator.
        d : float or numpy.ndarray
            Compression of its gas from static equilibrium, m (positive: compressed).

        Returns
        -------
        numpy.ndarray
            :math:`(p_i - p_a) A_i` with :math:`p_i = p_{0i} (V_{0i} / (V_{0i} - A_i d))^n`,
            N (``m_s g`` at rest, slope ``k_i`` there); NaN where the gas volume
            :math:`V_{0i} - A_i d` is not positive.
        """
        a = getattr(self, f"area{i}")
        p0, V0 = self.static_pressure(i), self.gas_volume(i)
        d = np.asarray(d, dtype=float)
        V = V0 - a * d
        with np.errstate(divide="ignore", invalid="ignore"):
            f = (p0 * (V0 / V) ** self.n - self.p_atm) * a
        return np.where(V > 0, f, np.nan)

    def accumulator_volume(self, i):
        """Accumulator size (gas volume at the precharge), V0 (p0 / pc)^(1/n), m^3."""
        return self.gas_volume(i) * (self.static_pressure(i)
                                     / getattr(self, f"precharge{i}")) ** (1 / self.n)

    def orifice_diameter(self, i, rho=OIL_DENSITY, cd=DISCHARGE_COEFFICIENT):
        """Equivalent orifice diameter of valve ``i`` from c_q = rho A^3 / (2 Cd^2 A_o^2), m."""
        a, cq = getattr(self, f"area{i}"), getattr(self, f"cq{i}")
        if cq == 0:
            return math.inf
        return math.sqrt(4 / math.pi * math.sqrt(rho * a ** 3 / (2 * cd ** 2 * cq)))


def smooth_ramp(z, width):
    """C2 smooth ``max(z, 0)``: 0 below ``-width``, ``z`` above ``width`` (CasADi)."""
    s = (z + width) / (2 * width)
    band = 2 * width * (s ** 3 - s ** 4 / 2)
    return ca.if_else(z >= width, z, ca.if_else(z <= -width, 0, band))


def _smooth_abs(v, width):
    """|v| with a zero slope at 0: sqrt(v^2 + width^2) - width."""
    return ca.sqrt(v ** 2 + width ** 2) - width


def _strut_law(P, ms, xs, vs, xu, vu, x3):
    """The strut's forces (the module docstring): gas springs preloaded by the
    static sprung mass ``ms``, the two valves (the node's rate) and the end stops."""
    n, g = P["n"], GRAVITY
    eps = P["v_smooth"]

    # gas springs: static pressure from the load, static volume from the tangent stiffness
    def gas(i, d):
        area = P[f"area{i}"]
        p0 = P["p_atm"] + ms * g / area
        v0 = n * p0 * area ** 2 / P[f"k{i}"]
        ratio = 1 - area * d / v0  # V / V0; log of a ratio <= 0 is not finite
        rise = ca.expm1(-n * ca.log(ratio))  # p / p0 - 1
        return area * p0 * rise, p0 * (1 + rise), ratio

    F1, p1, r1 = gas(1, x3 - xs)
    F2, p2, r2 = gas(2, xu - x3)

    # main valve on the relative velocity, second valve from the node balance
    v = vu - vs
    Fc1 = P["c1"] * v + P["cq1"] * v * _smooth_abs(v, eps)
    Fc2 = F1 - F2
    c2 = P["c2"]
    w = 2 * Fc2 / (c2 + ca.sqrt(c2 ** 2 + 4 * P["cq2"] * _smooth_abs(Fc2, c2 * eps)))
    x3dot = vu - w

    # end stops on the strut extension e = xs - xu
    e, width = xs - xu, P["s_smooth"]
    pen_c = smooth_ramp(P["travel_compression"] - e, width)
    pen_r = smooth_ramp(e - P["travel_rebound"], width)
    Fs = P["k_stop"] * (pen_c ** 2 - pen_r ** 2)
    return F1, p1, r1, F2, p2, r2, Fc1, Fc2, w, x3dot, Fs, pen_c, pen_r, v


STRUT_FIELDS = tuple(n for n in HydropneumaticParameters.names() if n not in ("ms", "mu", "kt"))
"""The strut's parameters: every field but the vehicle's ``ms``, ``mu``, ``kt``."""


def hydropneumatic_strut(defaults=None):
    r"""The nonlinear strut as a :class:`models.strut.Strut` (state ``x3``, the node).

    Its force on the body is the increment from static equilibrium,
    :math:`F_1 + F_{c1} + F_s` (the preload :math:`m g` of the gas springs
    carries the static load :math:`m`, the strut's ``load``); outputs the gas
    pressures ``p1``, ``p2`` (Pa), the stop force ``f_stop`` (N) and the power
    dissipated in the valves ``power_diss`` (W). The precharges must stay below
    the static pressures of the load it carries (checked by the car).

    Parameters
    ----------
    defaults : HydropneumaticParameters, optional
    """
    from .strut import strut
    d = defaults or HydropneumaticParameters()

    def law(b, w_, z, P, load):
        F1, p1, _, _, p2, _, Fc1, Fc2, w, x3dot, Fs, _, _, v = _strut_law(
            P, load, b[0], b[1], w_[0], w_[1], z[0])
        return F1 + Fc1 + Fs, [x3dot], [p1, p2, Fs, Fc1 * v + Fc2 * w]

    def validate(values, load):  # the dataclass's checks, at the load the strut carries
        d.replace(ms=load, **values)
    return strut("hydropneumatic", law, ("x3",), STRUT_FIELDS,
                 ("p1", "p2", "f_stop", "power_diss"),
                 defaults={n: getattr(d, n) for n in STRUT_FIELDS}, validate=validate)


def hydropneumatic(defaults=None):
    """Nonlinear hydro-pneumatic twin-accumulator quarter car.

    Parameters
    ----------
    defaults : HydropneumaticParameters, optional
        Default parameter values (sized from Table 3 when omitted).

    Returns
    -------
    Model
        ``f: (x[5], u[1] = xo, p[22]) -> (xdot, y)`` with the outputs
        :data:`models.OUTPUTS` + :data:`EXTRA_OUTPUTS`.
    """
    names = HydropneumaticParameters.names()
    x = ca.SX.sym("x", 5)
    u = ca.SX.sym("u", 1)
    p = ca.SX.sym("p", len(names))
    P = dict(zip(names, (p[i] for i in range(len(names)))))
    xs, vs, xu, vu, x3 = (x[i] for i in range(5))
    xo = u[0]
    ms, mu, kt, g = P["ms"], P["mu"], P["kt"], GRAVITY
    F1, p1, r1, F2, p2, r2, Fc1, Fc2, w, x3dot, Fs, pen_c, pen_r, v = _strut_law(
        P, ms, xs, vs, xu, vu, x3)

    # tire: pushes only
    load = ms * g + mu * g
    z = kt * (xo - xu) + load
    Ft = smooth_ramp(z, P["f_smooth"])

    strut = (ms * g + F1) + Fc1 + Fs
    acc = (strut - ms * g) / ms
    wheel_acc = ((Ft - load) - (strut - ms * g)) / mu
    xdot = ca.vertcat(vs, acc, vu, wheel_acc, x3dot)

    common = quarter_car_outputs(xs, xu, xo, acc, wheel_acc, kt)
    common[5] = Ft - load  # dtl: contact force minus the static load (-load at lift-off)
    extra = [Ft, p1, p2, r1, r2, Fs, ca.if_else(pen_c + pen_r > 0, 1, 0),
             ca.if_else(z <= 0, 1, 0), vs, vu, x3, Fc1 * v + Fc2 * w]
    y = ca.vertcat(*common, *extra)
    f = ca.Function("hydropneumatic", [x, u, p], [xdot, y], ["x", "u", "p"], ["xdot", "y"])
    contact = ca.Function("contact", [x, u, p], [z], ["x", "u", "p"], ["contact"])
    return Model("hydropneumatic", f, STATES, ("xo",), OUTPUTS + EXTRA_OUTPUTS, names,
                 defaults or HydropneumaticParameters(), quarter_car_load(names), contact=contact,
                 strut=hydropneumatic_strut(defaults))


def require_finite(criteria, where="simulation"):
    """Raise when a criteria dict is not finite, naming the remedy.

    Parameters
    ----------
    criteria : mapping
        From :meth:`design.evaluate.shooting.MultipleShooting.run` or ``criteria``.
    where : str
        What was simulated (for the message).

    Raises
    ------
    ValueError
        One line: a gas volume reached zero or the integrator diverged; use a
        smaller dt, more substeps M, or integrator="cvodes".
    """
    bad = sorted(k for k, v in criteria.items() if not np.isfinite(v))
    if bad:
        raise ValueError(f"{where} is not finite ({', '.join(bad[:3])}"
                         f"{', ...' if len(bad) > 3 else ''}): a gas volume reached zero or "
                         "the integrator diverged; use a smaller dt, more substeps M, or "
                         "integrator='cvodes' (and check the end stops and gas volumes)")
    return criteria
