r"""Active twin-accumulator quarter car (Fig. 2c) and its PI closed loop.

Open loop (:func:`active`): the twin network of :mod:`models.twin` plus an
actuator force :math:`F_a` between body and wheel, an input of the model:

.. math::

    m_s \ddot x_s = F + F_a, \qquad
    m_u \ddot x_u = k_t (x_o - x_u) - F - F_a

with :math:`F = c_1 (\dot x_u - \dot x_s) + k_1 (x_3 - x_s)` and the node
equation of the twin model. The printed eq. (6) keeps only
:math:`k_2 (x_u - x_3)` of the series branch and drops :math:`k_1`; we use the
network (README, "Where we differ from the paper").

PI closed loop (:func:`active_pi`, section 8): unity feedback on body
acceleration with set point 0, :math:`e = -\ddot x_s`, and
:math:`F_a = K_p e + K_i z` with :math:`\dot z = e`. The loop is algebraic
(:math:`\ddot x_s` depends on :math:`F_a`); solved exactly,

.. math::

    \ddot x_s = \frac{F + K_i z}{m_s + K_p}, \qquad
    F_a = \frac{m_s K_i z - K_p F}{m_s + K_p},

so :math:`K_p` acts as added body mass. With :math:`z(0) = 0` and
:math:`\dot x_s(0) = 0`, :math:`z = -\dot x_s`: the controller is an ideal
skyhook damper :math:`F_a = -K_i \dot x_s - K_p \ddot x_s` with
:math:`c_{sky} = K_i` (``form="skyhook"`` builds that realisation; it has one
state fewer and no zero eigenvalue, which the stationary evaluator needs).

With ``saturated=True`` the force is limited, :math:`|F_a| \le F_{max}`. The
loop map :math:`F_a \mapsto \mathrm{sat}(K_p e(F_a) + K_i z)` is monotone
decreasing, so its unique fixed point is the clipped unsaturated solution,
:math:`F_a = \mathrm{clip}(F_a^*, -F_{max}, F_{max})`: still exact, no delay.
Actuator power delivered to the suspension: :math:`P = F_a (\dot x_s - \dot x_u)`.
"""

import casadi as ca

from .model import OUTPUTS, Model, quarter_car_load, quarter_car_outputs
from .parameters import ActiveParameters
from .twin import TWIN_STATES, twin_strut

__all__ = ["active", "active_pi", "lq_active"]


def _build(name, x, xo, p, strut, x3dot, fa, acc, extra_xdot, inputs, states, params,
           defaults, u, piece=None):
    mu, kt = p[1], p[2]
    xs, vs, xu, vu = x[0], x[1], x[2], x[3]
    wheel_acc = (kt * (xo - xu) - strut - fa) / mu
    xdot = ca.vertcat(vs, acc, vu, wheel_acc, x3dot, *extra_xdot)
    y = ca.vertcat(*quarter_car_outputs(xs, xu, xo, acc, wheel_acc, kt),
                   fa, fa * (vs - vu))
    f = ca.Function(name, [x, u, p], [xdot, y], ["x", "u", "p"], ["xdot", "y"])
    return Model(name, f, states, inputs, OUTPUTS + ("fa", "power"), params,
                 defaults or ActiveParameters(), quarter_car_load(params), strut=piece)


def active(defaults=None):
    """Open-loop active twin-accumulator model, actuator force as an input.

    Parameters
    ----------
    defaults : ActiveParameters, optional
        Default parameter values (``ActiveParameters()``, Table 3, when
        omitted); only the strut fields ``ms, mu, kt, c1, k1, c2, k2`` are
        parameters of this model (no controller: ``kp``, ``ki`` and ``fmax``
        are not used).

    Returns
    -------
    Model
        ``f: (x[5], u = (xo, fa), p[7]) -> (xdot, y)``; outputs add ``fa``
        (N) and ``power`` (W).
    """
    x = ca.SX.sym("x", 5)
    u = ca.SX.sym("u", 2)
    p = ca.SX.sym("p", 7)
    strut, x3dot = twin_strut(x, p)
    acc = (strut + u[1]) / p[0]
    return _build("active", x, u[0], p, strut, x3dot, u[1], acc, [], ("xo", "fa"),
                  TWIN_STATES, ActiveParameters.names()[:7], defaults, u)


def active_pi(form="integral", saturated=False, defaults=None, bandwidth=None, delay=None,
              pade_order=4):
    """Active twin-accumulator model in closed loop with the PI controller.

    Parameters
    ----------
    form : {"integral", "skyhook"}
        ``"integral"``: the PI integrator ``z`` is a state (6 states).
        ``"skyhook"``: the equivalent skyhook realisation for ``z(0) = 0``,
        ``vs(0) = 0`` (5 states).
    saturated : bool
        Limit ``|Fa| <= fmax`` (``fmax`` becomes a parameter); the model is
        then nonlinear.
    defaults : ActiveParameters, optional
    bandwidth, delay, pade_order : optional
        A realisable actuator between the command and the force: a
        first-order lag of corner ``bandwidth`` Hz and a pure ``delay`` s (a
        Padé approximant of order ``pade_order``), see
        :func:`models.actuator.actuated_pi`. Without them (the default) the
        ideal, algebraic loop above.

    Returns
    -------
    Model
        Parameters ``(ms, mu, kt, c1, k1, c2, k2, kp, ki[, fmax])``.
    """
    if bandwidth is not None or delay:
        from .actuator import actuated_pi
        return actuated_pi(form, bandwidth, delay, pade_order, saturated, defaults)
    if form not in ("integral", "skyhook"):
        raise ValueError(f"form = {form!r}: choose 'integral' or 'skyhook'")
    if saturated and form == "skyhook":
        raise ValueError("the skyhook form is the unsaturated loop only: "
                         "use form='integral' with saturated=True")
    params = ActiveParameters.names()[:9] + (("fmax",) if saturated else ())
    p = ca.SX.sym("p", len(params))
    u = ca.SX.sym("u", 1)
    ms, kp, ki = p[0], p[7], p[8]
    if form == "integral":
        x = ca.SX.sym("x", 6)
        strut, x3dot = twin_strut(x, p)
        z = x[5]
        fa = (ms * ki * z - kp * strut) / (ms + kp)  # exact algebraic loop
        if saturated:
            fa = ca.fmin(p[9], ca.fmax(-p[9], fa))
        acc = (strut + fa) / ms
        extra, states = [-acc], TWIN_STATES + ("z",)
    else:
        x = ca.SX.sym("x", 5)
        strut, x3dot = twin_strut(x, p)
        acc = (strut - ki * x[1]) / (ms + kp)  # skyhook c_sky = ki, added mass kp
        fa = -ki * x[1] - kp * acc
        extra, states = [], TWIN_STATES
    name = "active_pi" if form == "integral" else "active_skyhook"
    from .actuator import pi_strut
    return _build(name, x, u[0], p, strut, x3dot, fa, acc, extra, ("xo",), states,
                  params, defaults, u, None if saturated else pi_strut(form, defaults=defaults))


def lq_active(K, defaults=None):
    r"""The fully active quarter car under an LQ state feedback (the limit's controller).

    The actuator force is the whole strut force,
    :math:`F = -K z - K_w x_w` with :math:`z = (x_u - x_s, \dot x_s, x_o - x_u,
    \dot x_u)` and, when the gain weights them, the states :math:`x_w` of a
    :math:`W_k` filter of the body acceleration carried by the controller
    (:mod:`design.optimize.limits`, :class:`~design.optimize.limits.LQResult`).
    :math:`m_s \ddot x_s = F`, :math:`m_u \ddot x_u = k_t (x_o - x_u) - F`.

    Parameters
    ----------
    K : array_like, shape (4,) or (12,)
        The gain, N per state unit.
    defaults : PassiveParameters, optional
        Masses and tyre (Table 3 by default; the strut fields are unused).

    Returns
    -------
    Model
        Parameters ``ms, mu, kt``; outputs those of :func:`active` (``fa`` the
        force, ``power`` the actuator's power).
    """
    import numpy as np
    from .parameters import PassiveParameters as Defaults
    from .weighting import wk_state_space
    K = np.asarray(K, float).ravel()
    if K.size not in (4, 12) or not np.all(np.isfinite(K)):
        raise ValueError(f"lq_active: K has {K.size} entries; give the 4 (or 12) finite gains "
                         "of limits.LQResult.K")
    wk = K.size == 12 and np.any(K[4:] != 0)
    nw = 8 if wk else 0
    x = ca.SX.sym("x", 4 + nw)
    u = ca.SX.sym("u", 1)
    p = ca.SX.sym("p", 3)
    ms, mu, kt = p[0], p[1], p[2]
    xs, vs, xu, vu = x[0], x[1], x[2], x[3]
    z = ca.vertcat(xu - xs, vs, u[0] - xu, vu)
    fa = -ca.dot(ca.DM(K[:4]), z)
    extra = []
    if wk:
        Aw, Bw, _, _ = wk_state_space()
        fa -= ca.dot(ca.DM(K[4:]), x[4:])
    acc = fa / ms
    if wk:
        extra = [ca.mtimes(ca.DM(Aw), x[4:]) + ca.DM(Bw) * acc]
    wheel_acc = (kt * (u[0] - xu) - fa) / mu
    xdot = ca.vertcat(vs, acc, vu, wheel_acc, *extra)
    y = ca.vertcat(*quarter_car_outputs(xs, xu, u[0], acc, wheel_acc, kt), fa, fa * (vs - vu))
    f = ca.Function("lq_active", [x, u, p], [xdot, y], ["x", "u", "p"], ["xdot", "y"])
    names = ("ms", "mu", "kt")
    return Model("lq_active", f, ("xs", "vs", "xu", "vu") + tuple(f"wk_c{i}" for i in range(nw)),
                 ("xo",), OUTPUTS + ("fa", "power"), names, defaults or Defaults(),
                 quarter_car_load(names))
