"""The PI loop of :func:`models.actuator.actuated_pi` with the exact delay, in the time domain.

A pure delay cannot be a state of a :class:`~models.model.Model` (it has no
memory of past states), so the realisable loop's models use a Padé
approximant; this fixed-step simulation of the delay-differential equation
is the reference it is checked against (derivation: :mod:`models.actuator`).
"""

import numpy as np

from models.active import active
from models.actuator import check_actuator
from models.road import hold_of, increments

__all__ = ["simulate_delayed"]


def simulate_delayed(p, road, dt, delay, bandwidth=None, form="integral"):
    r"""The PI loop with the exact delay, in the time domain.

    The delay-differential equation (module docstring) integrated by RK4
    with step ``dt``, the delay a whole number of steps. The open-loop
    active model (:func:`models.active.active`) gives the derivatives; the
    controller's command :math:`u_c` is kept on a half-step grid (RK4 reads
    it at :math:`t - T`, :math:`t - T + dt/2` and :math:`t - T + dt`; at
    the midpoint the mean of the two RK4 midpoint stages is stored). Before
    :math:`t = 0` the command is 0 (the car at rest). Without a lag the
    force is the delayed command itself; with one it is the lag's state.

    Parameters
    ----------
    p : array_like, shape (9,)
        ``(ms, mu, kt, c1, k1, c2, k2, kp, ki)``.
    road : RoadProfile or array_like, shape (n + 1,)
        Road height at the samples, m, between them by its hold as in every
        evaluator (:mod:`models.road`: a plain array linear, a profile by its
        own hold).
    dt : float
        Step, s.
    delay : float
        Delay, s, a positive multiple of ``dt``.
    bandwidth : float, optional
        Lag corner frequency, Hz.
    form : {"integral", "skyhook"}
        The command's integral term ``ki z`` or ``-ki vs``.

    Returns
    -------
    dict
        ``t`` (n + 1,), ``x`` (n + 1, 5) twin states, ``fa`` and ``acc``
        (n + 1,).
    """
    bandwidth, delay, _ = check_actuator(bandwidth, delay)
    if delay is None:
        raise ValueError("simulate_delayed: give a delay > 0 s")
    if form not in ("integral", "skyhook"):
        raise ValueError(f"form = {form!r}: choose 'integral' or 'skyhook'")
    d = delay / dt
    if not (dt > 0 and abs(d - round(d)) < 1e-9 and round(d) >= 1):
        raise ValueError(f"delay = {delay!r} s must be a positive multiple of dt = {dt!r} s")
    d = int(round(d))
    p = np.asarray(p, float)
    if p.shape != (9,):
        raise ValueError(f"p has shape {p.shape}; give the 9 parameters "
                         "(ms, mu, kt, c1, k1, c2, k2, kp, ki)")
    du = increments(road, np.asarray(road).size - 1, hold_of(road))
    road = np.asarray(road, float)
    n = road.size - 1
    f = active().f
    ms, kp, ki = p[0], p[7], p[8]
    wa = None if bandwidth is None else 2 * np.pi * bandwidth
    # state: twin (5), z, fa (lag); command history on the half-step grid
    hist = np.zeros(2 * (n + d) + 3)  # index 2 (k + d) + j: command at (k + j/2) dt

    def deriv(s, xo, cmd_delayed):
        fa = s[6] if wa is not None else cmd_delayed
        xdot, y = f(s[:5], [xo, fa], p[:7])
        xdot = np.asarray(xdot).ravel()
        acc = float(np.asarray(y)[0, 0])
        integral = ki * s[5] if form == "integral" else -ki * s[1]
        cmd = -kp * acc + integral
        out = np.concatenate([xdot, [-acc], [wa * (cmd_delayed - s[6])] if wa else [0.0]])
        return out, cmd, fa, acc

    s = np.zeros(7)
    X, FA, ACC = np.zeros((n + 1, 5)), np.zeros(n + 1), np.zeros(n + 1)
    for k in range(n + 1):
        h0 = hist[2 * k]  # command at (k - d) dt, by the index offset 2 d
        k1, c0, FA[k], ACC[k] = deriv(s, road[k], h0)
        X[k] = s[:5]
        hist[2 * (k + d)] = c0
        if k == n:
            break
        xm = road[k] + 0.5 * du[k]
        hm, h1 = hist[2 * k + 1], hist[2 * k + 2]
        k2, c2, *_ = deriv(s + 0.5 * dt * k1, xm, hm)
        k3, c3, *_ = deriv(s + 0.5 * dt * k2, xm, hm)
        k4, *_ = deriv(s + dt * k3, road[k] + du[k], h1)
        hist[2 * (k + d) + 1] = 0.5 * (c2 + c3)
        s = s + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return {"t": dt * np.arange(n + 1), "x": X, "fa": FA, "acc": ACC}
