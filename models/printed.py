r"""The twin-accumulator car exactly as the paper prints it (eq. 3-8).

Kept as a model of its own so that the differences from the implemented
network (:mod:`models.twin`) can be shown, not as a suspension to design
with: the printed equations are unstable at Table 3 and their strut forces
on body and wheel do not cancel (README, "Where we differ from the paper").

States :math:`x = (x_s, \dot x_s, x_u, \dot x_u, x_3)`, inputs
:math:`u = (x_o, F_a)` (:math:`F_a = 0` is the printed passive limit of
eq. 6-8), parameters :math:`p = (m_s, m_u, k_t, c_1, k_1, c_2, k_2)`:

.. math::

    m_s \ddot x_s &= k_1 (x_u - x_3) + c_1 (\dot x_u - \dot x_s) + F_a
        \quad\text{(3)};\qquad
        c_1 (\dot x_u - \dot x_s) + k_2 (x_u - x_3) + F_a \quad\text{(6)} \\
    k_1 (x_3 - x_s) &= c_2 (\dot x_u - \dot x_3) - k_2 (x_u - x_3)
        \quad\text{(4), (7)} \\
    m_u \ddot x_u &= k_t (x_o - x_u) - c_1 (\dot x_u - \dot x_s)
        - c_2 (\dot x_u - \dot x_3) - k_2 (x_u - x_3) - F_a \quad\text{(5), (8)}
"""

import casadi as ca
import numpy as np

from .model import OUTPUTS, Model, quarter_car_load, quarter_car_outputs
from .parameters import TwinParameters

__all__ = ["FORMS", "printed_twin", "static_and_momentum"]

FORMS = ("3-5", "6-8")
"""The printed forms: passive eq. (3)-(5) and active eq. (6)-(8)."""


def printed_twin(form="3-5"):
    """The printed twin-accumulator car as a :class:`models.Model`.

    Parameters
    ----------
    form : {"3-5", "6-8"}
        Eq. (3)-(5) (body force ``k1 (xu - x3)``) or eq. (6)-(8) (body force
        ``k2 (xu - x3)``), both with the node equation (4).

    Returns
    -------
    models.Model
        Named ``printed_3_5`` or ``printed_6_8``, inputs ``(xo, fa)``.

    Raises
    ------
    ValueError
        An unknown ``form``.
    """
    if form not in FORMS:
        raise ValueError(f"printed form {form!r}: choose '3-5' or '6-8'")
    x = ca.SX.sym("x", 5)
    u = ca.SX.sym("u", 2)
    p = ca.SX.sym("p", 7)
    xs, vs, xu, vu, x3 = ca.vertsplit(x)
    xo, fa = u[0], u[1]
    ms, mu, kt, c1, k1, c2, k2 = ca.vertsplit(p)
    x3dot = vu - (k1 * (x3 - xs) + k2 * (xu - x3)) / c2  # eq. (4) solved for x3'
    if form == "3-5":
        body = k1 * (xu - x3) + c1 * (vu - vs)  # eq. (3)
    else:
        body = c1 * (vu - vs) + k2 * (xu - x3)  # eq. (6)
    acc = (body + fa) / ms
    wheel_acc = (kt * (xo - xu) - c1 * (vu - vs) - c2 * (vu - x3dot) - k2 * (xu - x3) - fa) / mu
    xdot = ca.vertcat(vs, acc, vu, wheel_acc, x3dot)
    y = ca.vertcat(*quarter_car_outputs(xs, xu, xo, acc, wheel_acc, kt))
    name = "printed_" + form.replace("-", "_")
    f = ca.Function(name, [x, u, p], [xdot, y], ["x", "u", "p"], ["xdot", "y"])
    names = TwinParameters.names()[:7]
    return Model(name, f, ("xs", "vs", "xu", "vu", "x3"), ("xo", "fa"), OUTPUTS,
                 names, TwinParameters(), quarter_car_load(names))


def static_and_momentum(model, p):
    """Static strut stiffness and Newton's-third-law residual of a twin-type model.

    Static stiffness: hold a unit travel ``xu - xs = 1`` at rest (velocities
    0), put the node ``x3`` where the node equation is in equilibrium
    (``x3' = 0``) and read the strut force on the body. It is not defined
    (None) when ``x3`` drops out of the node equation.

    Residual: ``ms xs'' + mu xu'' - kt (xo - xu)`` is zero for a strut whose
    forces on body and wheel are equal and opposite; its gradient in the
    positions ``(xs, xu, x3)`` is returned (N/m).

    Parameters
    ----------
    model : models.Model
        States ``(xs, vs, xu, vu, x3)``, parameters with ``ms``, ``mu``, ``kt``.
    p : array_like
        Parameter vector.

    Returns
    -------
    k_static : float or None
        N/m.
    residual : ndarray, shape (3,)
    """
    p = np.asarray(p, float)
    A = model.linearize(p)[0]
    names = model.parameters
    ms, mu, kt = (p[names.index(k)] for k in ("ms", "mu", "kt"))
    node = A[4]  # x3' = node . (xs, vs, xu, vu, x3)
    if abs(node[4]) <= 1e-12 * np.abs(node).max():
        k_static = None
    else:
        x = np.array([0.0, 0.0, 1.0, 0.0, -node[2] / node[4]])  # x3' = 0 at xu - xs = 1
        k_static = float(ms * A[1] @ x)  # body force per unit travel
    residual = ms * A[1] + mu * A[3]
    residual[2] += kt
    return k_static, residual[[0, 2, 4]]
