r"""Passive quarter car, the paper's eq. (1)-(2).

States from static equilibrium :math:`x = (x_s, \dot x_s, x_u, \dot x_u)`,
input the road elevation :math:`x_o`, parameters
:math:`p = (m_s, m_u, k_t, c_1, k_1)`:

.. math::

    F &= k_1 (x_u - x_s) + c_1 (\dot x_u - \dot x_s) \\
    m_s \ddot x_s &= F \\
    m_u \ddot x_u &= k_t (x_o - x_u) - F

This is the printed system exactly; Newton's third law gives the opposite
strut force on the wheel.
"""

import casadi as ca

from .model import OUTPUTS, Model, quarter_car_load, quarter_car_outputs
from .parameters import PassiveParameters
from .strut import mount, strut

__all__ = ["passive", "passive_strut"]


def passive_strut(defaults=None):
    """The spring-damper strut ``k1 | c1`` (:class:`models.strut.Strut`).

    Parameters
    ----------
    defaults : PassiveParameters, optional
        Where its default ``c1``, ``k1`` come from (Table 3 when omitted).
    """
    d = defaults or PassiveParameters()
    rules = PassiveParameters.rules()
    law = lambda b, w, z, P, load: (P["k1"] * (w[0] - b[0]) + P["c1"] * (w[1] - b[1]), [], [])
    return strut("passive", law, parameters=("c1", "k1"),
                 defaults={"c1": d.c1, "k1": d.k1}, rules={n: rules[n] for n in ("c1", "k1")})


def passive(defaults=None):
    """Passive quarter-car model.

    Parameters
    ----------
    defaults : PassiveParameters, optional
        Default parameter values (Table 3 when omitted).

    Returns
    -------
    Model
        ``f: (x[4], u[1] = xo, p[5]) -> (xdot, y)``.
    """
    x = ca.SX.sym("x", 4)
    u = ca.SX.sym("u", 1)
    p = ca.SX.sym("p", 5)
    xs, vs, xu, vu = ca.vertsplit(x)
    xo = u[0]
    ms, mu, kt, c1, k1 = ca.vertsplit(p)
    s = passive_strut(defaults)
    force = mount(s, (xs, vs, 0), (xu, vu, 0), ca.SX(0, 1), ca.vertcat(c1, k1), ms)[0]
    acc = force / ms
    wheel_acc = (kt * (xo - xu) - force) / mu
    xdot = ca.vertcat(vs, acc, vu, wheel_acc)
    y = ca.vertcat(*quarter_car_outputs(xs, xu, xo, acc, wheel_acc, kt))
    f = ca.Function("passive", [x, u, p], [xdot, y], ["x", "u", "p"], ["xdot", "y"])
    names = PassiveParameters.names()
    return Model("passive", f, ("xs", "vs", "xu", "vu"), ("xo",), OUTPUTS, names,
                 defaults or PassiveParameters(), quarter_car_load(names), strut=s)
