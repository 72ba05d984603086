r"""The road at the two axles of a half car: the rear wheel meets the front's road later.

At speed :math:`v` the rear wheel of a car of wheelbase :math:`L` runs over the
road the front wheel met :math:`\tau = L/v` earlier:
:math:`x_{or}(t) = x_{of}(t - \tau)` (one track; both wheels of a half car).

**Time domain** (:func:`axle_inputs`). The front wheel's input is the sampled
profile :math:`q_k = q(t_k)` of the scenario's seed, as for a quarter car (the
same road). The rear's at :math:`t_k` is the profile at :math:`t_k - \tau`:
exactly the sample :math:`q_{k-d}` when :math:`\tau = d\,\Delta t` is a whole
number of samples, else the linear interpolation between the two samples
around it (the rule: the road is the piecewise-linear interpolant of its
samples, the first-order hold of the profile). Before :math:`t = 0` the rear
wheel needs the road behind the front wheel: :math:`D = \lceil \tau/\Delta t
\rceil` samples :func:`road_behind` draws from the same road law, backwards
from :math:`q_0` (the increments of the random walk are independent; the
Ornstein-Uhlenbeck road for :math:`f_0 > 0` is reversible), from a stream of
the seed that neither the road nor the stationary start uses. The stationary
start of a delayed car (:class:`design.evaluate.delayed.DelayedStart`)
conditions the car's state on that road behind the wheel.

**Frequency domain.** :math:`e^{-s\tau}` is not rational; the exact stationary
criteria are :class:`design.evaluate.delayed.DelayedStationary` (closed form
with the matrix exponential of the car), and :func:`pade_delayed` is the
rational approximation, a one-input model whose rear road is the
:math:`(n, n)` Padé approximant of the delayed front road
(:func:`models.actuator.pade`, balanced; all-pass, DC gain 1), for the
Lyapunov evaluator (:class:`design.evaluate.stationary.Stationary`) and IPOPT;
its error falls fast with :math:`n` (``docs/half_car.md``).
"""

import math

import casadi as ca
import numpy as np

from .model import Model

__all__ = ["rear_delay", "lead_samples", "road_behind", "axle_inputs", "pade_delayed",
           "behind_normals"]


def rear_delay(model, speed):
    """The delay :math:`\\tau = L / v` of the rear road, s.

    Parameters
    ----------
    model : models.Model or float
        A model with a :attr:`~models.model.Model.wheelbase`, or the wheelbase (m).
    speed : float
        m/s, > 0.

    Raises
    ------
    ValueError
        A model without a wheelbase, or a speed that is not finite and > 0.
    """
    L = model.wheelbase if isinstance(model, Model) else model
    if L is None:
        raise ValueError(f"model {model.name!r} has one road input (no wheelbase): it has "
                         "no rear road to delay")
    if not (isinstance(speed, (int, float)) and math.isfinite(speed) and speed > 0):
        raise ValueError(f"speed = {speed!r} m/s must be finite and > 0")
    return float(L) / float(speed)


def lead_samples(tau, dt):
    """:math:`D = \\lceil \\tau / \\Delta t \\rceil`, the samples of road behind the front wheel.

    Parameters
    ----------
    tau : float
        The delay, s (a whole number of samples within 1e-9 counts as one).
    dt : float
        Sample time, s.
    """
    return int(math.ceil(tau / dt - 1e-9))


def behind_normals(seed, n):
    """The standard normals of the road behind the front wheel.

    Parameters
    ----------
    seed : int
        The road's seed: the stream ``SeedSequence(seed).spawn(2)[1]``, apart
        from the road's own (``default_rng(seed)``) and the stationary start's
        (``spawn(1)[0]``).
    n : int
        How many.
    """
    rng = np.random.default_rng(np.random.SeedSequence(int(seed)).spawn(2)[1])
    return rng.standard_normal(int(n))


def road_behind(road, dt, count, seed, q0=0.0):
    """The road behind the front wheel at :math:`t = 0`, drawn backwards from ``q0``.

    Parameters
    ----------
    road : models.road.RandomRoad
    dt : float
        Sample time, s.
    count : int
        Samples :math:`D` (:func:`lead_samples`).
    seed : int
        The road's seed (:func:`behind_normals`).
    q0 : float
        The road at :math:`t = 0` (the front profile's first sample), m.

    Returns
    -------
    numpy.ndarray, shape (count + 1,)
        :math:`q(-D\\Delta t), \\dots, q(-\\Delta t), q(0)`, m.
    """
    a = road.a
    intensity = road.sigma ** 2 * road.intensity
    if a == 0:
        phi, var = 1.0, intensity * dt
    else:
        phi, var = math.exp(-a * dt), intensity * -math.expm1(-2 * a * dt) / (2 * a)
    e = math.sqrt(var) * behind_normals(seed, count)
    q = np.empty(count + 1)
    q[-1] = q0
    for k in range(count - 1, -1, -1):  # reversed in time: the same law
        q[k] = phi * q[k + 1] + e[count - 1 - k]
    return q


def axle_inputs(front, behind, tau, dt):
    """The input matrix of a half car: the front profile and the rear one delayed.

    Parameters
    ----------
    front : array_like, shape (n + 1,)
        The front wheel's road :math:`q_0 \\dots q_n`, m.
    behind : array_like, shape (D + 1,)
        :func:`road_behind`: :math:`q(-D\\Delta t) \\dots q(0)` (its last value is
        ``front[0]``).
    tau : float
        The delay, s (>= 0).
    dt : float
        Sample time, s.

    Returns
    -------
    numpy.ndarray, shape (2, n + 1)
        Row 0 the front road, row 1 the road at :math:`t_k - \\tau` (the linear
        interpolation of the samples; exact for a whole number of samples).

    Raises
    ------
    ValueError
        A road behind shorter than the delay, or one that does not end at
        the front profile's first sample.
    """
    front, behind = np.asarray(front, float), np.asarray(behind, float)
    D = behind.size - 1
    if tau < 0 or tau > D * dt * (1 + 1e-9):
        raise ValueError(f"a delay of {tau:g} s needs {lead_samples(tau, dt)} samples of road "
                         f"behind the front wheel; got {D}")
    if behind[-1] != front[0]:
        raise ValueError("the road behind the front wheel must end at the front profile's "
                         "first sample")
    road = np.concatenate([behind[:-1], front])  # q(t_j), t_j = (j - D) dt
    s = np.arange(front.size) + D - tau / dt      # fractional index of t_k - tau
    j = np.clip(np.floor(s + 1e-9).astype(int), 0, road.size - 1)
    frac = np.clip(s - j, 0.0, None)
    nxt = np.minimum(j + 1, road.size - 1)
    rear = np.where(frac > 1e-9, road[j] + frac * (road[nxt] - road[j]), road[j])
    return np.vstack([front, rear])


def pade_delayed(model, tau, order=8):
    """The rational approximation of a delayed rear road: a one-input model.

    The rear input is the output of the balanced ``(order, order)`` Padé
    approximant of :math:`e^{-s\\tau}` (:func:`models.actuator.pade`) driven by
    the front road, its states (``pade<i>``, m) appended after the model's.

    Parameters
    ----------
    model : models.Model
        Inputs ``(front, rear)`` (a half car).
    tau : float
        The delay, s (> 0).
    order : int
        1 to 10.

    Returns
    -------
    models.Model
        Input ``xo`` (the front road), the model's outputs and pools, no
        wheelbase (one road input).
    """
    from .actuator import pade
    if model.nu != 2:
        raise ValueError(f"model {model.name!r} has {model.nu} inputs: the delayed road needs "
                         "a front and a rear input")
    Ad, Bd, Cd, Dd = (ca.DM(m) for m in pade(tau, order))
    n = model.nx
    x, u = ca.SX.sym("x", n + order), ca.SX.sym("u", 1)
    p = ca.SX.sym("p", len(model.parameters))
    xd = x[n:]
    rear = ca.mtimes(Cd, xd) + Dd * u[0]
    xdot, y = model.f(x[:n], ca.vertcat(u[0], rear), p)
    f = ca.Function(model.f.name() + "_pade", [x, u, p],
                    [ca.vertcat(xdot, ca.mtimes(Ad, xd) + Bd * u[0]), y],
                    ["x", "u", "p"], ["xdot", "y"])
    return Model(f"{model.name}_pade{order}", f,
                 model.states + tuple(f"pade{i + 1}" for i in range(order)), ("xo",),
                 model.outputs, model.parameters, model.defaults, model.load,
                 pools=model.pools)
