"""The hydro-pneumatic strut written again in plain numpy, and two simulations of it.

An independent implementation of the equations documented in
:mod:`models.hydropneumatic` (written from that docstring, not from the
CasADi code), for two uses: a speed peer (the same fixed-step RK4, one step
per sample, in a numpy loop) and an accuracy reference
(:func:`scipy.integrate.solve_ivp`, RK45 at tight tolerances). Both take
the road between its samples as the evaluators do (its hold,
:mod:`models.road`: a plain array linear between its samples, a
:class:`~models.road.RoadProfile` by its own hold) and return the same
criteria, computed in numpy.
:func:`solve_ivp_criteria` needs scipy (the bench or test extra,
``pip install -e ".[bench]"``).
"""

import numpy as np

from .parameters import GRAVITY
from .road import hold_of, increments

__all__ = ["ramp", "rhs", "rk4_criteria", "solve_ivp_criteria", "CRITERIA"]

_OUTPUTS = ("acc", "travel", "dtl", "f_stop")
"""The outputs of :func:`rhs`, in its order."""
CRITERIA = tuple(f"{o}_{s}" for o in _OUTPUTS for s in ("rms", "peak")) + ("stop_contact_mean",)
"""The criteria both simulations return (the evaluator's names)."""


def ramp(z, width):
    """C2 smooth ``max(z, 0)`` of a float (the ramp :math:`r` of :mod:`models.hydropneumatic`).

    Parameters
    ----------
    z : float
        Argument.
    width : float
        Half-width of the smoothed band, > 0: 0 below ``-width``, ``z`` above ``width``.
    """
    s = min(max((z + width) / (2 * width), 0.0), 1.0)
    return z if z >= width else (0.0 if z <= -width else 2 * width * (s ** 3 - s ** 4 / 2))


def rhs(P):
    """The strut's right-hand side in plain numpy.

    Parameters
    ----------
    P : HydropneumaticParameters
        The strut.

    Returns
    -------
    callable
        ``f(x, xo) -> (xdot, (acc, travel, dtl, f_stop))``: the state
        derivative at states ``x = (xs, vs, xu, vu, x3)`` and road height
        ``xo`` (m), and the outputs of the same names as the model's.
    """
    g = GRAVITY
    A = (P.area1, P.area2)
    p0 = [P.static_pressure(i) for i in (1, 2)]
    V0 = [P.gas_volume(i) for i in (1, 2)]
    L = (P.ms + P.mu) * g
    eps = P.v_smooth

    def f(x, xo):
        xs, vs, xu, vu, x3 = x
        F1 = A[0] * p0[0] * ((V0[0] / (V0[0] - A[0] * (x3 - xs))) ** P.n - 1)
        F2 = A[1] * p0[1] * ((V0[1] / (V0[1] - A[1] * (xu - x3))) ** P.n - 1)
        v = vu - vs
        Fc1 = P.c1 * v + P.cq1 * v * (np.sqrt(v * v + eps * eps) - eps)
        Fc2 = F1 - F2
        fe = P.c2 * eps
        w = 2 * Fc2 / (P.c2 + np.sqrt(P.c2 ** 2 + 4 * P.cq2 * (np.sqrt(Fc2 ** 2 + fe ** 2) - fe)))
        e = xs - xu
        Fs = P.k_stop * (ramp(P.travel_compression - e, P.s_smooth) ** 2
                         - ramp(e - P.travel_rebound, P.s_smooth) ** 2)
        Ft = ramp(P.kt * (xo - xu) + L, P.f_smooth)
        strut = F1 + Fc1 + Fs  # dynamic part: the weights balance at rest
        acc = strut / P.ms
        wacc = (Ft - L - strut) / P.mu
        return np.array([vs, acc, vu, wacc, vu - w]), (acc, xu - xs, Ft - L, Fs)
    return f


def _criteria(Y):
    """RMS and peak of the outputs ``Y`` (rows: samples), and the time on a stop."""
    crit = {}
    for j, name in enumerate(_OUTPUTS):
        crit[f"{name}_rms"] = float(np.sqrt(np.mean(Y[:, j] ** 2)))
        crit[f"{name}_peak"] = float(np.max(np.abs(Y[:, j])))
    crit["stop_contact_mean"] = float(np.mean(Y[:, 3] != 0))
    return crit


def rk4_criteria(P, road, dt):
    """Simulate from rest with RK4, one step per sample, in a numpy loop.

    Parameters
    ----------
    P : HydropneumaticParameters
        The strut.
    road : numpy.ndarray or RoadProfile
        Road heights on the grid ``0, dt, ...`` (m), by their hold.
    dt : float
        Sample time, s.

    Returns
    -------
    criteria : dict
        :data:`CRITERIA` over the samples ``0 ... len(road) - 2``.
    nfev : int
        Right-hand sides evaluated.
    """
    f = rhs(P)
    values = np.asarray(road, float)
    n = len(values) - 1
    du = increments(values, n, hold_of(road))
    x, Y = np.zeros(5), []
    for k in range(n):
        u, um, u1 = values[k], values[k] + 0.5 * du[k], values[k] + du[k]
        k1, y = f(x, u)
        Y.append(y)
        k2 = f(x + dt / 2 * k1, um)[0]
        k3 = f(x + dt / 2 * k2, um)[0]
        k4 = f(x + dt * k3, u1)[0]
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return _criteria(np.array(Y)), 4 * n


def solve_ivp_criteria(P, road, dt, rtol=1e-8, atol=1e-10):
    """Simulate from rest with :func:`scipy.integrate.solve_ivp` (RK45).

    At most one sample per step, the road between its samples by its hold
    (held, the error control restarts at every jump of the road, so it is
    slow).

    Parameters
    ----------
    P : HydropneumaticParameters
        The strut.
    road : numpy.ndarray or RoadProfile
        Road heights on the grid ``0, dt, ...`` (m), by their hold.
    dt : float
        Sample time, s.
    rtol, atol : float
        Tolerances of the integrator.

    Returns
    -------
    criteria : dict
        :data:`CRITERIA` over the samples ``0 ... len(road) - 2``.
    nfev : int
        Right-hand sides evaluated.
    """
    from scipy.integrate import solve_ivp
    f = rhs(P)
    values = np.asarray(road, float)
    n = len(values) - 1
    du = increments(values, n, hold_of(road))

    def rate(t, x):
        k = min(int(t / dt * (1 + 1e-12)), n - 1)
        return f(x, values[k] + (t / dt - k) * du[k])[0]

    sol = solve_ivp(rate, (0.0, n * dt), np.zeros(5), method="RK45", t_eval=np.arange(n) * dt,
                    rtol=rtol, atol=atol, max_step=dt)
    Y = [f(sol.y[:, k], values[k])[1] for k in range(n)]
    return _criteria(np.array(Y)), sol.nfev
