r"""A strut: the piece between a body point and a wheel that every car is built from.

A quarter car has one strut, a half car one at each axle
(:mod:`models.half_car`). A :class:`Strut` is a named :class:`casadi.Function`

.. math::

    (e_b, e_w, z, p, m) \mapsto (F, \dot z, y_s), \qquad
    e_b = (x_b, \dot x_b, \ddot x_b), \quad e_w = (x_w, \dot x_w, \ddot x_w),

of the motion of its two ends (positions from static equilibrium, + up;
:math:`b` the body point it is attached to, :math:`w` the wheel), its own
states :math:`z` (an internal node, a controller's integrator, an actuator's
lag), its parameters :math:`p` and the static sprung mass :math:`m` it carries
(kg; only a strut whose law depends on its preload uses it: the gas springs of
the hydro-pneumatic strut). :math:`F` is the force on the body point (+ up);
the strut is massless, so the wheel gets :math:`-F`. :math:`y_s` are the
strut's own outputs (an actuator force, its power).

The force may depend on the end accelerations (an inerter, :math:`b(\ddot
x_w - \ddot x_b)`; the PI loop's :math:`-K_p \ddot x_b`, a skyhook
inerter), but only affinely: the car that mounts the strut then solves one
linear system for its accelerations from the forces, exactly, and evaluates
the state rates and the outputs at them afterwards, so these may depend on the
accelerations in any way (the semi-active damper, :math:`F = k_1 d + c\,v`
with :math:`c` a state, whose valve and law read the accelerations through a
clip and switches: :meth:`models.semi_active.SemiActiveStrut.piece`). A strut
whose force is not affine in them (a force limit applied to a command that
reads the acceleration) is refused here, where it is built.

Each quarter-car factory declares the strut it is made of
(:attr:`models.model.Model.strut`): the strut's physics is written once, in
the module of the quarter car (:func:`models.passive.passive_strut`,
:data:`models.twin.TWIN_STRUT`, :func:`models.actuator.pi_strut`,
:func:`models.network.network_strut`,
:func:`models.hydropneumatic.hydropneumatic_strut`).
"""

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

__all__ = ["Strut", "StrutCompanion", "strut", "mount"]


@dataclass(frozen=True)
class StrutCompanion:
    """A linear strut whose car's stationary start, embedded, starts a nonlinear one.

    The strut-level :class:`models.model.Companion` (a semi-active damper: the
    passive strut at the reference coefficient): a car that mounts a strut with
    a companion has the car with the companion strut as its own companion
    (:func:`models.half_car.half_car`).

    Attributes
    ----------
    strut : Strut
        The linear strut.
    parameters : casadi.Function
        ``p_s -> p_c``: its parameters from the strut's.
    embedding : numpy.ndarray, shape (nz, 4 + nz_c)
        The strut's states from the positions and velocities of its ends and
        the companion's states, ``z = E (x_b, v_b, x_w, v_w, z_c)``.
    """

    strut: object
    parameters: ca.Function
    embedding: np.ndarray


@dataclass(frozen=True)
class Strut:
    """A strut between a body point and a wheel (see the module docstring).

    Attributes
    ----------
    name : str
    f : casadi.Function
        ``(body[3], wheel[3], z[nz], p[np], load) -> (force, zdot[nz], y[ny])``.
    states, parameters, outputs : tuple of str
        Labels of ``z``, ``p`` and ``y``.
    defaults : dict
        ``{parameter: value}``, the values of the quarter car it came from.
    rules : dict
        ``{parameter: models.parameters.Rule}``: the admissible values.
    validate : callable, optional
        ``validate(values, load)``: raises ValueError for values the rules
        cannot state (bounds that depend on one another or on the load the
        strut carries); when given, it is the check and ``rules`` may be empty.
    companion : StrutCompanion, optional
        The linear strut of the stationary start (a semi-active damper's).
    """

    name: str
    f: ca.Function
    states: tuple
    parameters: tuple
    outputs: tuple
    defaults: dict = field(default_factory=dict)
    rules: dict = field(default_factory=dict)
    validate: object = None
    companion: StrutCompanion = None

    def __post_init__(self):
        f = self.f
        c = self.companion
        if c is not None and (np.shape(c.embedding) != (len(self.states), 4 + c.strut.nz)
                              or c.parameters.numel_in(0) != len(self.parameters)
                              or c.parameters.numel_out(0) != len(c.strut.parameters)):
            raise ValueError(f"strut {self.name!r}: its companion must map its "
                             f"{len(self.parameters)} parameters to the companion's and embed "
                             f"into its {len(self.states)} states from (ends, companion states)")
        if f.has_free():
            raise ValueError(f"strut {self.name!r}: f has free symbols {f.get_free()}")
        sizes = tuple(f.size1_in(i) for i in range(5))
        want = (3, 3, len(self.states), len(self.parameters), 1)
        if sizes != want or f.size1_out(1) != len(self.states) \
                or f.size1_out(2) != len(self.outputs):
            raise ValueError(f"strut {self.name!r}: labels do not match the Function sizes")
        missing = sorted(set(self.parameters) - set(self.defaults))
        if missing:
            raise ValueError(f"strut {self.name!r}: no default for {', '.join(missing)}")
        b, w = ca.SX.sym("b", 3), ca.SX.sym("w", 3)
        z = ca.SX.sym("z", len(self.states))
        p, m = ca.SX.sym("p", len(self.parameters)), ca.SX.sym("m")
        force, zdot, _ = f(b, w, z, p, m)
        acc = ca.vertcat(b[2], w[2])  # only the force: the rates are evaluated after the solve
        if ca.depends_on(ca.jacobian(force, acc), acc):
            raise ValueError(f"strut {self.name!r}: its force is not affine in the end "
                             "accelerations (a limit on a command that reads an "
                             "acceleration), so no car can solve for them exactly")

    def check(self, values, load, where="", suffix=""):
        """Refuse strut values its rules (or :attr:`validate`) do not admit.

        Parameters
        ----------
        values : mapping
            ``{parameter: value}``.
        load : float
            The static sprung mass it carries, kg.
        where : str
            A prefix naming the strut in the message (e.g. ``"front strut: "``).
        suffix : str
            Appended to each parameter's name in the message (the car's name
            of it, e.g. ``"_f"``).
        """
        if self.validate is not None:
            try:
                self.validate(dict(values), load)
            except ValueError as err:
                raise ValueError(f"{where}{err}") from None
            return
        for n, v in values.items():
            if n in self.rules:
                self.rules[n].check(f"{where}{n}{suffix}", v)

    @property
    def nz(self):
        """Number of the strut's own states."""
        return len(self.states)


def strut(name, law, states=(), parameters=(), outputs=(), defaults=None, rules=None,
          validate=None, companion=None):
    """Build a :class:`Strut` from its law written in CasADi symbols.

    Parameters
    ----------
    name : str
    law : callable
        ``law(body, wheel, z, P, load) -> (force, zdot, y)``: ``body`` and
        ``wheel`` are ``(x, v, a)`` triples of scalars, ``z`` a list of the
        state symbols, ``P`` ``{parameter: symbol}``, ``load`` the static
        sprung mass (kg); returns the force on the body (scalar), the state
        rates and the outputs (sequences, in the order of ``states`` and
        ``outputs``).
    states, parameters, outputs : sequence of str
    defaults : mapping, optional
        ``{parameter: value}``.
    rules : mapping, optional
        ``{parameter: Rule}``.
    validate : callable, optional
        See :attr:`Strut.validate`.
    companion : StrutCompanion, optional
        See :attr:`Strut.companion`.

    Returns
    -------
    Strut
    """
    b, w = ca.SX.sym("body", 3), ca.SX.sym("wheel", 3)
    z = ca.SX.sym("z", len(states))
    p, m = ca.SX.sym("p", len(parameters)), ca.SX.sym("load")
    force, zdot, y = law(tuple(b[i] for i in range(3)), tuple(w[i] for i in range(3)),
                         [z[i] for i in range(len(states))],
                         {n: p[i] for i, n in enumerate(parameters)}, m)
    f = ca.Function("strut", [b, w, z, p, m],
                    [force, ca.vertcat(*zdot) if len(zdot) else ca.SX(0, 1),
                     ca.vertcat(*y) if len(y) else ca.SX(0, 1)],
                    ["body", "wheel", "z", "p", "load"], ["force", "zdot", "y"])
    return Strut(name, f, tuple(states), tuple(parameters), tuple(outputs),
                 dict(defaults or {}), dict(rules or {}), validate, companion)


def mount(s, body, wheel, z, p, load):
    """The strut's ``(force, zdot, y)`` at symbolic ends (what a car calls).

    Parameters
    ----------
    s : Strut
    body, wheel : sequence of 3 casadi.SX
        ``(x, v, a)`` of the body point and of the wheel.
    z, p : casadi.SX
        The strut's states and parameters.
    load : casadi.SX or float
        The static sprung mass it carries, kg.
    """
    return s.f(ca.vertcat(*body), ca.vertcat(*wheel), z, p, load)
