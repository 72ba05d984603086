r"""A realisable actuator in the PI loop: a first-order lag and a pure delay.

The ideal PI loop of :mod:`models.active` applies its command at once, which
makes the loop algebraic and lets :math:`K_p` act as added body mass. A real
actuator (servo valve, motor and its current loop) has a bandwidth and a
latency. Between the PI command :math:`u_c` and the force :math:`F_a` this
module puts

.. math::

    F_a(s) = G_a(s)\, u_c(s), \qquad
    G_a(s) = \frac{e^{-sT}}{1 + s/\omega_a}, \qquad \omega_a = 2\pi f_a,

with :math:`u_c = K_p e + K_i z`, :math:`e = -\ddot x_s`, :math:`\dot z = e`
(``form="integral"``) or, for :math:`z(0) = 0` and :math:`\dot x_s(0) = 0`,
:math:`u_c = -K_p \ddot x_s - K_i \dot x_s` (``form="skyhook"``, one state
fewer and no zero eigenvalue). Body and wheel are the open-loop active twin
of :func:`models.active.active`: :math:`m_s \ddot x_s = F + F_a`,
:math:`m_u \ddot x_u = k_t (x_o - x_u) - F - F_a`.

**Lag** (``bandwidth`` :math:`f_a`, Hz): a state :math:`F_a`,
:math:`\dot F_a = \omega_a (w - F_a)`, where :math:`w` is the delayed
command. :math:`F_a` is then a state, :math:`\ddot x_s = (F + F_a)/m_s` and
:math:`u_c` are explicit: the algebraic loop is gone.

**Delay** (``delay`` :math:`T`, s) in this linear model: the diagonal
:math:`(n, n)` Padé approximant (``pade_order`` :math:`n`)

.. math::

    e^{-sT} \approx \frac{\sum_k c_k (-sT)^k}{\sum_k c_k (sT)^k}, \qquad
    c_k = \frac{(2n-k)!\, n!}{(2n)!\, k!\, (n-k)!},

realised in the scaled variable :math:`\sigma = sT` (the balanced
realisation :math:`A_\sigma, B_\sigma, C, D` with :math:`D = (-1)^n`, in which
both Gramians of the all-pass approximant are the identity; then
:math:`A = A_\sigma/T`, :math:`B = B_\sigma/T`) so the states stay of the
order of the command for any order and any :math:`T`. It is all-pass and has a direct
feedthrough :math:`D`; with a delay and no lag the loop stays algebraic and
is solved exactly,

.. math::

    F_a = \frac{C x_d + D (K_i z - K_p F/m_s)}{1 + D K_p/m_s},

which is singular at :math:`K_p = m_s` for an odd order (:math:`D = -1`):
use an even order there, or a lag.

The exact delay cannot be a state of a :class:`~models.model.Model` (a
Function of the present ``x, u, p`` has no memory of the past), so the time
domain with the exact delay is :func:`design.evaluate.delay.simulate_delayed`, a fixed-step
integrator of the delay-differential equation that reuses the open-loop
model's Function. Without a lag it is a *neutral* equation,
:math:`m_s \ddot x_s(t) = F(t) - K_p \ddot x_s(t-T) + K_i z(t-T)`, whose
high-frequency roots solve :math:`m_s + K_p e^{-sT} = 0`:
:math:`s = (\ln(K_p/m_s) + i (2k+1)\pi)/T`, unstable for every
:math:`T > 0` once :math:`K_p > m_s`.
"""

from math import factorial

import casadi as ca
import numpy as np

from .model import OUTPUTS, Model, quarter_car_load, quarter_car_outputs
from .parameters import ActiveParameters, is_real
from .strut import strut
from .twin import TWIN_STATES, TWIN_STRUT_FIELDS, twin_strut

__all__ = ["MAX_BANDWIDTH", "pade", "pade_phase_error", "max_pade_delay", "PADE_PHASE_TOLERANCE", "actuated_pi",
           "check_actuator", "pi_strut", "KN"]

KN = 1e3
"""N per kN: the actuator states are held in kN, of the order of the car's
other states (m, m/s), so that the Lyapunov operator of the stationary
evaluator stays well conditioned."""


MAX_BANDWIDTH = 1e6
"""Hz: the fastest lag :func:`check_actuator` takes (a pole 10^4 times a car's
fastest mode). Measured: at 10^8 Hz the realisable rows of ``studies/limits.py`` lose
their finite cost, at 10^9 Hz the stationary evaluator finds the loop unstable (the
lag's pole swamps the car's eigenvalues in the state matrix's rounding); up to 10^7 Hz
they run."""


def check_actuator(bandwidth=None, delay=None, pade_order=4):
    """Validate the actuator options; return ``(bandwidth, delay, pade_order)``.

    Parameters
    ----------
    bandwidth : float or None
        Corner frequency of the first-order lag, Hz (None: no lag).
    delay : float or None
        Pure delay, s (None or 0: no delay).
    pade_order : int
        Order of the Padé approximant of the delay (1 to 10).

    Raises
    ------
    ValueError
        A non-positive, non-finite or above :data:`MAX_BANDWIDTH` bandwidth, a
        negative or non-finite delay, an order outside 1..10.
    """
    if bandwidth is not None:
        if not (is_real(bandwidth) and np.isfinite(bandwidth) and bandwidth > 0):
            raise ValueError(f"bandwidth = {bandwidth!r} Hz: give a finite number > 0 "
                             "(or None for no lag)")
        if bandwidth > MAX_BANDWIDTH:
            raise ValueError(f"bandwidth = {bandwidth:g} Hz: above {MAX_BANDWIDTH:g} Hz a lag "
                             "is no lag at a car's frequencies and its pole swamps the "
                             "car's in the state matrix; give None for an ideal actuator "
                             "(no --actuator-bandwidth)")
        bandwidth = float(bandwidth)
    if delay is not None:
        if not (is_real(delay) and np.isfinite(delay) and delay >= 0):
            raise ValueError(f"delay = {delay!r} s: give a finite number >= 0 "
                             "(or None for no delay)")
        delay = float(delay) if delay > 0 else None
    if isinstance(pade_order, bool) or not isinstance(pade_order, (int, np.integer)) \
            or not 1 <= pade_order <= 10:
        raise ValueError(f"pade_order = {pade_order!r}: give an integer from 1 to 10")
    return bandwidth, delay, int(pade_order)


def pade(delay, order):
    r"""State space ``(A, B, C, D)`` of the ``(order, order)`` Padé approximant
    of :math:`e^{-s T}`, ``T = delay``.

    Parameters
    ----------
    delay : float
        s, > 0.
    order : int
        1 to 10.

    Returns
    -------
    A, B, C, D : numpy.ndarray
        Shapes ``(n, n)``, ``(n, 1)``, ``(1, n)``, ``(1, 1)``.
    """
    check_actuator(delay=delay, pade_order=order)
    if not delay:
        raise ValueError("pade: give a delay > 0 s")
    n = order
    c = np.array(_pade_coefficients(n))
    num = c * (-1.0) ** np.arange(n + 1)  # coefficients of sigma^k, sigma = s T
    den = c
    num, den = num / den[n], den / den[n]  # monic denominator
    d = num[n]
    r = num[:n] - d * den[:n]  # strictly proper remainder
    A = np.zeros((n, n))
    A[:-1, 1:] = np.eye(n - 1)
    A[-1, :] = -den[:n]
    B = np.zeros((n, 1))
    B[-1, 0] = 1.0
    A, B, C = _balanced(A, B, r[None, :])
    return A / delay, B / delay, C, np.array([[d]])


PADE_PHASE_TOLERANCE = 5.0
"""Degrees: the largest phase error of the Padé approximant at the car's wheel-hop
frequency for which a delay is modelled (:func:`max_pade_delay`)."""


def _pade_coefficients(n):
    """:math:`c_0 .. c_n` of the module docstring."""
    return [factorial(2 * n - k) * factorial(n) / (factorial(2 * n) * factorial(k)
                                                   * factorial(n - k)) for k in range(n + 1)]


def pade_phase_error(delay, order, frequency):
    r"""Degrees by which the ``(order, order)`` Padé approximant of a ``delay`` s delay
    misses its phase :math:`-\omega T` at ``frequency`` Hz (its gain is exact, 1).

    The approximant's phase is :math:`-2 \sum_k \arg(j\omega T - r_k)`, ``r_k`` the
    roots of :math:`\sum_k c_k \sigma^k` (left half plane, so each term is
    continuous in :math:`\omega`); the error grows with :math:`\omega T`.

    Parameters
    ----------
    delay : float
        s, >= 0.
    order : int
        1 to 10.
    frequency : float
        Hz, >= 0.

    Returns
    -------
    float
    """
    _, delay, order = check_actuator(delay=delay, pade_order=order)
    x = 2 * np.pi * float(frequency) * (delay or 0.0)
    roots = np.roots(_pade_coefficients(order)[::-1])
    return float(np.degrees(abs(x - 2 * np.sum(np.angle(1j * x - roots)))))


def max_pade_delay(order, frequency, tolerance=PADE_PHASE_TOLERANCE):
    """The longest delay whose Padé approximant of ``order`` misses the phase by at
    most ``tolerance`` degrees at ``frequency`` Hz (:func:`pade_phase_error`), s.

    Parameters
    ----------
    order : int
    frequency : float
        Hz, > 0.
    tolerance : float
        Degrees, > 0.

    Returns
    -------
    float
    """
    lo, hi = 0.0, 1.0 / frequency
    while pade_phase_error(hi, order, frequency) <= tolerance:
        lo, hi = hi, 2 * hi
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if pade_phase_error(mid, order, frequency) <= tolerance else (lo, mid)
    return lo


def _balanced(A, B, C):
    """The balanced realisation of a stable minimal ``(A, B, C)`` (square-root
    method; for the all-pass Padé approximant both Gramians become the
    identity, so its states are of one size)."""
    n = A.shape[0]
    K = np.kron(np.eye(n), A) + np.kron(A, np.eye(n))

    def gramian(M, Q):  # M G + G M' + Q = 0
        G = np.linalg.solve(K if M is A else np.kron(np.eye(n), M) + np.kron(M, np.eye(n)),
                            -Q.reshape(-1, order="F")).reshape(n, n, order="F")
        return 0.5 * (G + G.T)

    Lc = np.linalg.cholesky(gramian(A, B @ B.T))
    Lo = np.linalg.cholesky(gramian(A.T, C.T @ C))
    U, sv, Vt = np.linalg.svd(Lo.T @ Lc)
    T = Lc @ Vt.T / np.sqrt(sv)
    Ti = (U / np.sqrt(sv)).T @ Lo.T
    return Ti @ A @ T, Ti @ B, C @ T


def pi_strut(form="integral", bandwidth=None, delay=None, pade_order=4, defaults=None):
    r"""The active twin strut with its PI loop as a :class:`models.strut.Strut`.

    The law of :mod:`models.active` and of this module at the strut's own
    body point: the PI loop feeds back the vertical acceleration
    :math:`\ddot x_b` of the point it is attached to, :math:`u_c = -K_p
    \ddot x_b + K_i z`, :math:`\dot z = -\ddot x_b` (``form="integral"``;
    ``"skyhook"``: :math:`u_c = -K_p \ddot x_b - K_i \dot x_b`), and
    :math:`F = F_{twin} + F_a` with :math:`F_a = u_c` (ideal), or through the
    lag and the Padé delay (``bandwidth``, ``delay``, ``pade_order``). On a
    quarter car this is :func:`models.active.active_pi` and
    :func:`actuated_pi` (which solve the same law in closed form); on a half
    car the two axles' loops are solved together (:mod:`models.half_car`).
    Affine in the accelerations, so without a force limit only.

    Parameters
    ----------
    form : {"integral", "skyhook"}
    bandwidth, delay, pade_order
        The actuator (:func:`check_actuator`); none: the ideal loop.
    defaults : ActiveParameters, optional

    Returns
    -------
    models.strut.Strut
        Parameters ``c1, k1, c2, k2, kp, ki``; states ``x3``, ``z`` (integral
        form), the Padé states ``d<i>_kN`` and the lag's ``fa_kN``; outputs
        ``fa`` (N) and ``power`` (W, delivered to the suspension).
    """
    if form not in ("integral", "skyhook"):
        raise ValueError(f"form = {form!r}: choose 'integral' or 'skyhook'")
    bandwidth, delay, pade_order = check_actuator(bandwidth, delay, pade_order)
    d = defaults or ActiveParameters()
    rules = ActiveParameters.rules()
    names = TWIN_STRUT_FIELDS + ("kp", "ki")
    nd = pade_order if delay is not None else 0
    states = ("x3",) + (("z",) if form == "integral" else ()) + tuple(
        f"d{i + 1}_kN" for i in range(nd)) + (("fa_kN",) if bandwidth is not None else ())
    if delay is not None:
        Ad, Bd, Cd, Dd = (ca.DM(m) for m in pade(delay, pade_order))

    def law(b, w, z, P, load):
        x = [b[0], b[1], w[0], w[1], z[0]]
        force, x3dot = twin_strut(x, [None, None, None] + [P[n] for n in TWIN_STRUT_FIELDS])
        i, rates = 1, [x3dot]
        if form == "integral":
            integral, i = P["ki"] * z[1], 2
            rates.append(-b[2])
        else:
            integral = -P["ki"] * b[1]
        command = -P["kp"] * b[2] + integral
        xd = KN * ca.vertcat(*z[i:i + nd]) if nd else None
        w_cmd = command if delay is None else ca.mtimes(Cd, xd) + Dd * command
        if delay is not None:
            rates += ca.vertsplit((ca.mtimes(Ad, xd) + Bd * command) / KN)
        if bandwidth is not None:
            fa = KN * z[i + nd]
            rates.append(2 * np.pi * bandwidth * (w_cmd - fa) / KN)
        else:
            fa = w_cmd
        return force + fa, rates, [fa, fa * (b[1] - w[1])]
    return strut("pi" if form == "integral" else "skyhook", law, states, names,
                 ("fa", "power"), {n: getattr(d, n) for n in names},
                 {n: rules[n] for n in names})


def actuated_pi(form="integral", bandwidth=None, delay=None, pade_order=4, saturated=False,
                defaults=None):
    """The PI closed loop of :func:`models.active.active_pi` with an actuator.

    Parameters
    ----------
    form : {"integral", "skyhook"}
        As for :func:`models.active.active_pi`.
    bandwidth, delay, pade_order
        The actuator (:func:`check_actuator`); at least one of a lag or a delay.
    saturated : bool
        Limit the command, ``|u_c| <= fmax`` (``fmax`` becomes a parameter);
        needs a lag (with a delay alone the saturated loop would be an
        algebraic loop through a clip).
    defaults : ActiveParameters, optional

    Returns
    -------
    Model
        Parameters ``(ms, mu, kt, c1, k1, c2, k2, kp, ki[, fmax])``; states
        the twin's, ``z`` (integral form), ``d1_kN .. dn_kN`` (Padé, kN)
        and ``fa_kN`` (the lag's force, kN; :data:`KN`); outputs those of
        :func:`models.active.active_pi` (``fa`` in N).
    """
    if form not in ("integral", "skyhook"):
        raise ValueError(f"form = {form!r}: choose 'integral' or 'skyhook'")
    bandwidth, delay, pade_order = check_actuator(bandwidth, delay, pade_order)
    if bandwidth is None and delay is None:
        raise ValueError("actuated_pi: give a bandwidth or a delay (without either, "
                         "use models.active.active_pi)")
    if saturated and bandwidth is None:
        raise ValueError("saturated=True needs a lag (bandwidth): with a delay alone the "
                         "saturated loop is an algebraic loop through the limit")
    params = ActiveParameters.names()[:9] + (("fmax",) if saturated else ())
    p = ca.SX.sym("p", len(params))
    ms, mu, kt, kp, ki = p[0], p[1], p[2], p[7], p[8]
    nd = pade_order if delay is not None else 0
    extra_states = (("z",) if form == "integral" else ()) + tuple(
        f"d{i + 1}_kN" for i in range(nd)) + (("fa_kN",) if bandwidth is not None else ())
    x = ca.SX.sym("x", 5 + len(extra_states))
    u = ca.SX.sym("u", 1)
    xo = u[0]
    strut, x3dot = twin_strut(x, p)
    i = 5
    z = None
    if form == "integral":
        z, i = x[i], i + 1
    xd = KN * x[i:i + nd]  # the Pade states, N
    i += nd
    # the integral term of the command: ki z, or ki (-vs) in the skyhook form
    integral = ki * z if z is not None else -ki * x[1]
    if delay is not None:
        Ad, Bd, Cd, Dd = (ca.DM(m) for m in pade(delay, pade_order))
    if bandwidth is not None:
        fa = KN * x[i]
        acc = (strut + fa) / ms
        command = -kp * acc + integral
        if saturated:
            command = ca.fmin(p[9], ca.fmax(-p[9], command))
        w = command if delay is None else ca.mtimes(Cd, xd) + Dd * command
        wa = 2 * np.pi * bandwidth
        act_dot = [wa * (w - fa) / KN]
    else:  # delay only: F_a = C xd + D u_c, u_c = -kp (F + F_a)/ms + ki z, solved exactly
        d = float(Dd)
        fa = (ca.mtimes(Cd, xd) + d * (integral - kp * strut / ms)) / (1 + d * kp / ms)
        acc = (strut + fa) / ms
        command = -kp * acc + integral
        act_dot = []
    xdot_d = [(ca.mtimes(Ad, xd) + Bd * command) / KN] if delay is not None else []
    xs, vs, xu, vu = x[0], x[1], x[2], x[3]
    wheel_acc = (kt * (xo - xu) - strut - fa) / mu
    xdot = ca.vertcat(vs, acc, vu, wheel_acc, x3dot, *([-acc] if z is not None else []),
                      *xdot_d, *act_dot)
    y = ca.vertcat(*quarter_car_outputs(xs, xu, xo, acc, wheel_acc, kt), fa, fa * (vs - vu))
    name = "active_pi" if form == "integral" else "active_skyhook"
    tag = lambda v: f"{v:g}".replace(".", "p").replace("-", "m").replace("+", "")
    name += (f"_lag{tag(bandwidth)}Hz" if bandwidth is not None else "") + (
        f"_delay{tag(delay * 1e3)}ms_pade{pade_order}" if delay is not None else "")
    f = ca.Function(name, [x, u, p], [xdot, y], ["x", "u", "p"], ["xdot", "y"])
    return Model(name, f, TWIN_STATES + extra_states, ("xo",), OUTPUTS + ("fa", "power"),
                 params, defaults or ActiveParameters(), quarter_car_load(params),
                 strut=None if saturated else pi_strut(form, bandwidth, delay, pade_order,
                                                      defaults))
