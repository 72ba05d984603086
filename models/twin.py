r"""Twin-accumulator quarter car (Fig. 1-2b): the implemented physics.

The strut is :math:`c_1` in parallel with the series branch
[:math:`k_1` in series with (:math:`k_2 \parallel c_2`)]. The branch has a
massless node :math:`x_3` between :math:`k_1` (body side) and
:math:`k_2 \parallel c_2` (wheel side). States from static equilibrium
:math:`x = (x_s, \dot x_s, x_u, \dot x_u, x_3)`, input :math:`x_o`,
parameters :math:`p = (m_s, m_u, k_t, c_1, k_1, c_2, k_2)`.

A massless node carries no net force, so the force in :math:`k_1` equals the
force in :math:`k_2 \parallel c_2`:

.. math::

    k_1 (x_3 - x_s) &= k_2 (x_u - x_3) + c_2 (\dot x_u - \dot x_3) \\
    \dot x_3 &= \dot x_u + \frac{k_2 (x_u - x_3) - k_1 (x_3 - x_s)}{c_2} \\
    F &= c_1 (\dot x_u - \dot x_s) + k_1 (x_3 - x_s) \\
    m_s \ddot x_s &= F \\
    m_u \ddot x_u &= k_t (x_o - x_u) - F

The paper's printed eq. (3)-(5) differ (eq. (3) writes :math:`k_1 (x_u - x_3)`,
eq. (4) has :math:`-k_2`): see the README section "Where we differ from the
paper". Limits: :math:`c_2 \to \infty` locks the node to the wheel and gives the
passive car with :math:`k = k_1`; the static stiffness is
:math:`k_1 k_2 / (k_1 + k_2)`.
"""

import casadi as ca

from .model import OUTPUTS, Model, quarter_car_load, quarter_car_outputs
from .parameters import TwinParameters
from .strut import strut

__all__ = ["twin", "twin_strut", "twin_strut_piece", "TWIN_STRUT_FIELDS"]

TWIN_STRUT_FIELDS = ("c1", "k1", "c2", "k2")
"""The parameters of the twin network, in the order of ``p[3:7]``."""

TWIN_STATES = ("xs", "vs", "xu", "vu", "x3")


def twin_strut(x, p):
    """Strut force on the body and node velocity of the twin network.

    Parameters
    ----------
    x : casadi.SX
        ``(xs, vs, xu, vu, x3, ...)``.
    p : casadi.SX
        ``(ms, mu, kt, c1, k1, c2, k2, ...)``.

    Returns
    -------
    strut, x3dot : casadi.SX
    """
    xs, vs, xu, vu, x3 = (x[i] for i in range(5))
    c1, k1, c2, k2 = (p[i] for i in range(3, 7))
    branch = k1 * (x3 - xs)  # = k2 (xu - x3) + c2 (xu' - x3'): massless node
    x3dot = vu + (k2 * (xu - x3) - branch) / c2
    return c1 * (vu - vs) + branch, x3dot


def twin_strut_piece(defaults=None):
    """The twin network as a :class:`models.strut.Strut` (state ``x3``, the node).

    Parameters
    ----------
    defaults : TwinParameters, optional
        Where its default ``c1, k1, c2, k2`` come from (Table 3 when omitted).
    """
    d = defaults or TwinParameters()
    rules = TwinParameters.rules()

    def law(b, w, z, P, load):
        x = [b[0], b[1], w[0], w[1], z[0]]
        p = [None, None, None] + [P[n] for n in TWIN_STRUT_FIELDS]
        force, x3dot = twin_strut(x, p)
        return force, [x3dot], []
    return strut("twin", law, ("x3",), TWIN_STRUT_FIELDS,
                 defaults={n: getattr(d, n) for n in TWIN_STRUT_FIELDS},
                 rules={n: rules[n] for n in TWIN_STRUT_FIELDS})


def twin(defaults=None):
    """Twin-accumulator quarter-car model.

    Parameters
    ----------
    defaults : TwinParameters, optional
        Default parameter values (Table 3 when omitted).

    Returns
    -------
    Model
        ``f: (x[5], u[1] = xo, p[7]) -> (xdot, y)``.
    """
    x = ca.SX.sym("x", 5)
    u = ca.SX.sym("u", 1)
    p = ca.SX.sym("p", 7)
    ms, mu, kt = p[0], p[1], p[2]
    xs, vs, xu, vu = x[0], x[1], x[2], x[3]
    strut, x3dot = twin_strut(x, p)
    acc = strut / ms
    wheel_acc = (kt * (u[0] - xu) - strut) / mu
    xdot = ca.vertcat(vs, acc, vu, wheel_acc, x3dot)
    y = ca.vertcat(*quarter_car_outputs(xs, xu, u[0], acc, wheel_acc, kt))
    f = ca.Function("twin", [x, u, p], [xdot, y], ["x", "u", "p"], ["xdot", "y"])
    names = TwinParameters.names()[:7]
    return Model("twin", f, TWIN_STATES, ("xo",), OUTPUTS, names,
                 defaults or TwinParameters(), quarter_car_load(names),
                 strut=twin_strut_piece(defaults))
