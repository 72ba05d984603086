r"""Integrators by name: fixed-step schemes written here, adaptive ones from CasADi.

A fixed-step scheme advances :math:`\dot x = f(x, u(t), p)` over one road
sample :math:`\Delta t` with :math:`M` steps of :math:`h = \Delta t / M`,
the input linear over the sample, :math:`u(t_k + s\Delta t) = u_k + s\,\Delta u_k`
(:math:`\Delta u_k = 0` for a held input; :mod:`models.road` derives why the
random road is linear between its samples and the step held), each stage
reading the input at its own time:

* ``"euler"``: :math:`x^+ = x + h f(x, u(t))` (order 1);
* ``"rk4"``: the classical Runge-Kutta scheme (order 4 for the linear input:
  stages at :math:`t`, :math:`t + h/2` (twice) and :math:`t + h`).

For a model whose state equation is affine in ``(x, u)`` a fixed-step scheme
is itself an affine map :math:`x^+ = \Phi(p) x + \Gamma(p) u + \Gamma_1(p)\,\Delta u`
(:math:`\Gamma` the held input's map); the shooting evaluator then builds
:math:`\Phi, \Gamma, \Gamma_1` once per interval (the same arithmetic, far
fewer operations per sample). ``"cvodes"`` and ``"idas"`` use
``casadi.integrator`` over each sample, the input a function of its time.

Stability: on :math:`\dot x = A x` one step is :math:`x^+ = R(hA) x` with the
scheme's stability polynomial :math:`R` (:func:`amplification`), so one
sample of :math:`M` steps has the eigenvalues :math:`R(h\lambda_i)^M`; the
recursion is stable when every :math:`|R(h\lambda_i)| \le 1`
(:func:`stable_steps` finds the smallest such :math:`M`).
"""

import casadi as ca
import numpy as np

__all__ = ["FIXED_STEP", "ADAPTIVE", "INTEGRATORS", "input_at", "fixed_step", "one_sample_map",
           "check_integrator", "amplification", "stable_steps"]


def _euler(f, x, u, p, h):
    return x + h * f(x, u(0), p)


def _rk4(f, x, u, p, h):
    k1 = f(x, u(0), p)
    um = u(0.5)
    k2 = f(x + h / 2 * k1, um, p)
    k3 = f(x + h / 2 * k2, um, p)
    k4 = f(x + h * k3, u(1), p)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


FIXED_STEP = {"euler": (_euler, 1), "rk4": (_rk4, 4)}
"""Fixed-step schemes: name -> (step, order); a step reads the input as ``u(c)``,
at the fraction ``c`` of its own length."""


def input_at(u, du, s):
    """The input ``u + s du`` at the fraction ``s`` of a sample (``u`` itself at 0,
    ``u + du`` at 1: no rounding where none is needed).

    Parameters
    ----------
    u, du : casadi.SX or float
        The input at the start of the sample and its change over it.
    s : float
        Fraction of the sample, in ``[0, 1]``.
    """
    if s == 0:
        return u
    return u + du if s == 1 else u + s * du

ADAPTIVE = ("cvodes", "idas")
"""Adaptive schemes provided by ``casadi.integrator``."""

INTEGRATORS = tuple(FIXED_STEP) + ADAPTIVE


def check_integrator(name, M):
    """Validate an integrator name and the number of steps per sample.

    Parameters
    ----------
    name : str
        One of :data:`INTEGRATORS` (``"euler"``, ``"rk4"``, ``"cvodes"``,
        ``"idas"``).
    M : int
        Fixed steps per road sample (a Python ``int``, 1 to
        :data:`design.evaluate.sizes.MAX_SUBSTEPS`).

    Raises
    ------
    ValueError
        Unknown name, ``M`` not a positive integer or above the limit.
    """
    if name not in INTEGRATORS:
        raise ValueError(f"integrator {name!r} is not known: choose from "
                         f"{', '.join(INTEGRATORS)}")
    if not (isinstance(M, int) and M >= 1):
        raise ValueError(f"M = {M!r} steps per sample: it must be an integer >= 1")
    from design.evaluate.sizes import MAX_SUBSTEPS, check_size
    check_size(M, MAX_SUBSTEPS, "M, steps per sample (each is built into the symbolic step)",
               "a smaller dt with fewer steps per sample gives the same accuracy")


def fixed_step(model, dt, method="rk4", M=1):
    """One road sample of a fixed-step scheme as a CasADi Function.

    Parameters
    ----------
    model : models.Model
    dt : float
        Sample time of the road grid, s.
    method : {"euler", "rk4"}
    M : int
        Integration steps per sample.

    Returns
    -------
    casadi.Function
        ``F: (x0, u, du, p) -> xf`` (SX): the input ``u + s du`` at the
        fraction ``s`` of the sample (``du = 0``: held).
    """
    if method not in FIXED_STEP:
        raise ValueError(f"{method!r} is not a fixed-step scheme: choose from "
                         f"{', '.join(FIXED_STEP)}")
    check_integrator(method, M)
    step, _ = FIXED_STEP[method]
    x = ca.SX.sym("x0", model.nx)
    u = ca.SX.sym("u", model.nu)
    du = ca.SX.sym("du", model.nu)
    p = ca.SX.sym("p", len(model.parameters))

    def ode(xk, uk, pk):
        return model.f(xk, uk, pk)[0]

    xf = x
    for j in range(M):  # step j reads the input at its own times (j + c) / M
        xf = step(ode, xf, lambda c, j=j: input_at(u, du, (j + c) / M), p, dt / M)
    return ca.Function("F", [x, u, du, p], [xf], ["x0", "u", "du", "p"], ["xf"])


def one_sample_map(model, dt, method="rk4", M=1):
    r"""The one-sample map of a linear model,
    :math:`x^+ = \Phi(p) x + \Gamma(p) u + \Gamma_1(p)\,\Delta u`.

    The Jacobians of :func:`fixed_step` at the origin, as a CasADi Function
    of the parameters (the map is exact for a state equation linear in
    ``(x, u)``).

    Parameters
    ----------
    model : models.Model
    dt : float
    method : {"euler", "rk4"}
    M : int

    Returns
    -------
    casadi.Function
        ``(p) -> (Phi, Gamma, Gamma1)`` (SX), shapes ``(nx, nx)``,
        ``(nx, nu)`` and ``(nx, nu)``: the maps of the state, of the input at
        the start of the sample and of its change over it.
    """
    x, u = ca.SX.sym("x", model.nx), ca.SX.sym("u", model.nu)
    du = ca.SX.sym("du", model.nu)
    p = ca.SX.sym("p", len(model.parameters))
    xf, z = fixed_step(model, dt, method, M)(x, u, du, p), ca.vertcat(x, u, du)
    zero = ca.DM.zeros(model.nx + 2 * model.nu)
    return ca.Function("one_sample_map", [p], [
        ca.substitute(ca.jacobian(xf, v), z, zero) for v in (x, u, du)], ["p"],
        ["Phi", "Gamma", "Gamma1"])


def amplification(method, z):
    """Stability polynomial ``R(z)`` of a fixed-step scheme (``z = h lambda``).

    ``"euler"``: :math:`1 + z`; ``"rk4"``: :math:`1 + z + z^2/2 + z^3/6 + z^4/24`.

    Parameters
    ----------
    method : {"euler", "rk4"}
        A fixed-step scheme (:data:`FIXED_STEP`).
    z : complex or array_like
        Step size times an eigenvalue, ``h lambda`` (dimensionless).

    Returns
    -------
    numpy.ndarray or numpy.complex128
        ``R(z)``, complex, same shape as ``z`` (a scalar for a scalar ``z``).

    Raises
    ------
    ValueError
        ``method`` is not a fixed-step scheme.
    """
    z = np.asarray(z, complex)
    if method == "euler":
        return 1 + z
    if method == "rk4":
        return 1 + z * (1 + z / 2 * (1 + z / 3 * (1 + z / 4)))
    raise ValueError(f"{method!r} is not a fixed-step scheme: choose from {', '.join(FIXED_STEP)}")


def stable_steps(method, eigenvalues, dt, tol=1e-9, at_most=10**6):
    """Smallest number of steps per sample ``M`` for which the scheme is stable.

    Parameters
    ----------
    method : {"euler", "rk4"}
    eigenvalues : array_like
        Eigenvalues of the continuous state matrix (1/s); none may have a
        positive real part.
    dt : float
        Sample time, s.
    tol : float
        Stable means ``|R(dt lambda / M)| <= 1 + tol`` for every eigenvalue.

    Returns
    -------
    int or None
        None when no ``M <= at_most`` is stable.
    """
    lam = np.asarray(eigenvalues, complex).ravel()

    def ok(M):
        return bool(np.all(np.abs(amplification(method, dt * lam / M)) <= 1 + tol))

    hi = 1
    while not ok(hi):
        hi *= 2
        if hi > at_most:
            return None
    lo = hi // 2   # unstable (or 0)
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (lo, mid) if ok(mid) else (mid, hi)
    return hi
