r"""ISO 2631-1:1997 frequency weighting :math:`W_k` (vertical whole-body vibration).

The weighting is the product of four second-order sections, with
:math:`\omega_i = 2\pi f_i` (ISO 2631-1:1997 Annex A; parameters as in
ISO 8041 Table 3.1):

.. math::

    H_h(s) &= \frac{s^2}{s^2 + s\,\omega_1/Q_1 + \omega_1^2}
        \quad\text{(high-pass band limit)} \\
    H_l(s) &= \frac{\omega_2^2}{s^2 + s\,\omega_2/Q_2 + \omega_2^2}
        \quad\text{(low-pass band limit)} \\
    H_t(s) &= \frac{s/\omega_3 + 1}{s^2/\omega_4^2 + s/(Q_4\,\omega_4) + 1}
        \quad\text{(acceleration-velocity transition)} \\
    H_s(s) &= \frac{s^2 + s\,\omega_5/Q_5 + \omega_5^2}
                   {s^2 + s\,\omega_6/Q_6 + \omega_6^2}
        = \left(\frac{\omega_5}{\omega_6}\right)^2
          \frac{s^2/\omega_5^2 + s/(Q_5\,\omega_5) + 1}
               {s^2/\omega_6^2 + s/(Q_6\,\omega_6) + 1}
        \quad\text{(upward step)} \\
    W_k(s) &= H_h(s)\,H_l(s)\,H_t(s)\,H_s(s)

with ISO defaults :math:`f_1 = 0.4`, :math:`f_2 = 100`,
:math:`f_3 = f_4 = 12.5`, :math:`f_5 = 2.37`, :math:`f_6 = 3.35` Hz,
:math:`Q_1 = Q_2 = 1/\sqrt{2}`, :math:`Q_4 = 0.63`, :math:`Q_5 = Q_6 = 0.91`.

Normalisation of the upward step: :math:`H_s` has unit gain at high
frequency and gain :math:`(f_5/f_6)^2 \approx 0.50` at DC. This is the form
that reproduces ISO 2631-1 Table 3 (:math:`|W_k| \approx 0.482` at 1 Hz,
1.039 at 5 Hz, 1.054 at 6.3 Hz). The DC-normalised alternative,
:math:`(\omega_6/\omega_5)^2` times the above, doubles every value and is wrong.

State space: each section :math:`(b_0 s^2 + b_1 s + b_2)/(s^2 + a_1 s + a_2)`
with :math:`a_1 = \omega/Q`, :math:`a_2 = \omega^2` is realised as

.. math::

    A_i = \begin{bmatrix} 0 & \omega \\ -\omega & -\omega/Q \end{bmatrix},\;
    B_i = \begin{bmatrix} 0 \\ \omega \end{bmatrix},\;
    C_i = \begin{bmatrix} (b_2 - a_2 b_0)/\omega^2 & (b_1 - a_1 b_0)/\omega
          \end{bmatrix},\; D_i = b_0,

a scaled companion form whose states are accelerations of order one (better
conditioned than the plain companion form, whose entries reach
:math:`\omega_2^2 \approx 4\times 10^5`). The sections are cascaded in the
order :math:`H_h, H_l, H_t, H_s`, giving 8 states.

**W_e** (rotational vibration, ISO 2631-1 Table 4 and Annex A) is the same
cascade with :math:`f_3 = f_4 = 1` Hz, :math:`Q_4 = 0.63` and no upward step
(:data:`WE`, 6 states; ``f5 = f6 = None``): :math:`|W_e| = 0.880` at 1 Hz,
0.100 at 10 Hz (Table 4). For comfort on the seat surface ISO 2631-1 (8.2)
multiplies a weighted rotational acceleration (rad/s^2) by a factor in m/rad,
:data:`PITCH_FACTOR` = 0.40 for pitch (:math:`r_y`), and combines the axes as
the vibration total value :math:`a_v = (\sum_i k_i^2 a_{wi}^2)^{1/2}`, here
:math:`a_v = (a_{wz}^2 + (0.40\, a_{w\theta})^2)^{1/2}` for the vertical
seat acceleration and the pitch of a half car (:mod:`models.half_car`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

import casadi as ca
import numpy as np

from .parameters import is_real

N_STATES = 8
"""Number of states of the :math:`W_k` realisation."""

PITCH_FACTOR = 0.40
"""ISO 2631-1 multiplying factor of the :math:`W_e`-weighted pitch acceleration for
comfort on the seat surface, m/rad (roll 0.63, yaw 0.20)."""


@dataclass(frozen=True)
class WkSections:
    """Corner frequencies (Hz) and quality factors of the :math:`W_k` sections.

    Parameters
    ----------
    f1, Q1 : float
        High-pass band limit.
    f2, Q2 : float
        Low-pass band limit.
    f3, f4, Q4 : float
        Acceleration-velocity transition (zero at ``f3``, pole pair at ``f4``).
    f5, Q5, f6, Q6 : float or None
        Upward step (zero pair at ``f5``, pole pair at ``f6``); all four None:
        no step (:data:`WE`).

    Raises
    ------
    ValueError
        If any field is not a finite real number > 0 (the step's four may
        all be None).
    """

    f1: float = 0.4
    Q1: float = 1.0 / math.sqrt(2.0)
    f2: float = 100.0
    Q2: float = 1.0 / math.sqrt(2.0)
    f3: float = 12.5
    f4: float = 12.5
    Q4: float = 0.63
    f5: float = 2.37
    Q5: float = 0.91
    f6: float = 3.35
    Q6: float = 0.91

    def __post_init__(self):
        step = ("f5", "Q5", "f6", "Q6")
        if all(getattr(self, n) is None for n in step):
            names = [fld.name for fld in fields(self) if fld.name not in step]
        else:
            names = [fld.name for fld in fields(self)]
        for name in names:
            v = getattr(self, name)
            ok = is_real(v)
            if not (ok and math.isfinite(v) and v > 0):
                raise ValueError(
                    f"WkSections.{name} must be a finite real number > 0, got {v!r} (f5, "
                    "Q5, f6, Q6 may be all None: no upward step)")


WE = WkSections(f3=1.0, f4=1.0, Q4=0.63, f5=None, Q5=None, f6=None, Q6=None)
"""The :math:`W_e` weighting (rotational vibration) as sections."""


def _biquads(sections):
    """Coefficients ``(b0, b1, b2, w, Q)`` of each section, denominator
    ``s^2 + s w/Q + w^2``, in the cascade order h, l, t, s."""
    p = WkSections() if sections is None else sections
    if not isinstance(p, WkSections):
        raise TypeError(f"sections must be a WkSections or None, got {p!r}")
    w1, w2, w3, w4 = (2.0 * math.pi * f for f in (p.f1, p.f2, p.f3, p.f4))
    out = [
        (1.0, 0.0, 0.0, w1, p.Q1),                     # H_h
        (0.0, 0.0, w2**2, w2, p.Q2),                   # H_l
        (0.0, w4**2 / w3, w4**2, w4, p.Q4),            # H_t (times w4^2/w4^2)
    ]
    if p.f5 is None:                                   # no upward step (W_e)
        return out
    w5, w6 = 2.0 * math.pi * p.f5, 2.0 * math.pi * p.f6
    return out + [(1.0, w5 / p.Q5, w5**2, w6, p.Q6)]   # H_s


def wk_state_space(sections=None):
    """State-space realisation of :math:`W_k`.

    Parameters
    ----------
    sections : WkSections, optional
        Section parameters; ISO 2631-1 defaults if None.

    Returns
    -------
    A : ndarray, shape (8, 8)
        Hurwitz state matrix (1/s); (6, 6) without the upward step (:data:`WE`).
    B : ndarray, shape (8, 1)
        Input matrix; the input is the acceleration (m/s^2, or rad/s^2).
    C : ndarray, shape (1, 8)
        Output matrix; the output is the weighted acceleration (m/s^2).
    D : ndarray, shape (1, 1)
        Feedthrough (zero, since the low-pass section is strictly proper).
    """
    A = np.zeros((0, 0))
    B = np.zeros((0, 1))
    C = np.zeros((1, 0))
    D = np.ones((1, 1))
    for b0, b1, b2, w, Q in _biquads(sections):
        a1, a2 = w / Q, w**2
        Ai = np.array([[0.0, w], [-w, -a1]])
        Bi = np.array([[0.0], [w]])
        Ci = np.array([[(b2 - a2 * b0) / w**2, (b1 - a1 * b0) / w]])
        Di = np.array([[b0]])
        # series connection: previous output y feeds the new section.
        n = A.shape[0]
        A = np.block([[A, np.zeros((n, 2))], [Bi @ C, Ai]])
        B = np.vstack([B, Bi @ D])
        C = np.hstack([Di @ C, Ci])
        D = Di @ D
    return A, B, C, D


def wk_gain(f, sections=None):
    r"""Analytic gain :math:`|W_k(j 2\pi f)|` from the section transfer functions.

    Parameters
    ----------
    f : float or array_like
        Frequency in Hz, finite and >= 0.
    sections : WkSections, optional
        Section parameters; ISO 2631-1 defaults if None.

    Returns
    -------
    float or ndarray
        Gain (dimensionless), same shape as `f`.

    Raises
    ------
    ValueError
        If any frequency is negative or not finite.
    """
    f = np.asarray(f, dtype=float)
    bad = ~np.isfinite(f) | (f < 0)
    if np.any(bad):
        raise ValueError(
            f"f must be finite and >= 0 Hz, got {f[bad].tolist()}")
    s = 2j * np.pi * f
    H = np.ones_like(s)
    for b0, b1, b2, w, Q in _biquads(sections):
        H = H * (b0 * s**2 + b1 * s + b2) / (s**2 + s * w / Q + w**2)
    g = np.abs(H)
    return float(g) if g.ndim == 0 else g


def wk_function(sections=None):
    """CasADi function of the :math:`W_k` filter dynamics.

    Parameters
    ----------
    sections : WkSections, optional
        Section parameters; ISO 2631-1 defaults if None.

    Returns
    -------
    casadi.Function
        ``wk(x[8], u) -> (xdot[8], y)`` (``x[6]`` for :data:`WE`) with ``xdot = A x + B u`` and
        ``y = C x + D u``; `u` is the acceleration and `y` the weighted
        acceleration, both in m/s^2.
    """
    A, B, C, D = (ca.DM(M) for M in wk_state_space(sections))
    x = ca.SX.sym("x", A.shape[0])
    u = ca.SX.sym("u")
    f = ca.Function("wk", [x, u], [A @ x + B @ u, C @ x + D @ u],
                    ["x", "u"], ["xdot", "y"])
    assert not f.has_free()
    return f


def with_wk(model, sections=None):
    """Append the :math:`W_k` filter, driven by body acceleration, to a model.

    Parameters
    ----------
    model : models.Model
        Must have an output ``acc``.
    sections : WkSections, optional

    Returns
    -------
    models.Model
        States ``model.states + ("wk0", ..., "wk7")``, outputs
        ``model.outputs + ("acc_wk",)`` (ISO 2631-1 weighted body
        acceleration, m/s^2); same inputs and parameters. A model that
        already has ``acc_wk`` is returned as it is.
    """
    from .model import Model

    if "acc_wk" in model.outputs:  # weighted already (e.g. by with_shock): once only
        return model
    wk = wk_function(sections)
    x = ca.SX.sym("x", model.nx + N_STATES)
    u = ca.SX.sym("u", model.nu)
    p = ca.SX.sym("p", len(model.parameters))
    xdot, y = model.f(x[:model.nx], u, p)
    wdot, acc_wk = wk(x[model.nx:], y[model.output_index("acc")])
    f = ca.Function(model.f.name() + "_wk", [x, u, p],
                    [ca.vertcat(xdot, wdot), ca.vertcat(y, acc_wk)],
                    ["x", "u", "p"], ["xdot", "y"])
    states = model.states + tuple(f"wk{i}" for i in range(N_STATES))
    contact = None
    if model.contact is not None:  # the tire's contact force reads the car's states only
        contact = ca.Function("contact", [x, u, p], [model.contact(x[:model.nx], u, p)],
                              ["x", "u", "p"], ["contact"])
    companion = None
    if model.companion is not None:  # the companion weighted too, its Wk states embedded
        companion = model.companion.with_states(with_wk(model.companion.model, sections),
                                                N_STATES)
    return Model(model.name + "_wk", f, states, model.inputs,
                 model.outputs + ("acc_wk",), model.parameters, model.defaults, model.load,
                 stiffness=model.stiffness, contact=contact, companion=companion,
                 strut=model.strut, pools=model.pools, wheelbase=model.wheelbase)


def with_shock(model, tau=1.0, running=True, sections=None):
    r"""The :math:`W_k`-weighted model with what the shock measures accumulate.

    Appends :func:`with_wk` (if the model is not weighted yet), the output
    ``acc_wk_sq`` :math:`= a_w^2` (an evaluator's mean square of it is the
    mean fourth power, so VDV :math:`= (T\,\mathrm{rms}(a_w^2)^2)^{1/4}`,
    :func:`design.evaluate.criteria.shock_criteria`) and, with ``running``,
    the state ``wk_ms`` of the exponential running mean square of ISO 2631-1
    (eq. 3), :math:`\dot r = (a_w^2 - r)/\tau`, with the output
    ``acc_wk_running`` :math:`= \sqrt{r}` whose peak is the MTVV.

    The square is written as the product of two linear forms, so a linear
    model keeps its compiled linear fast path without ``running`` (the
    running state makes the model nonlinear: the nonlinear fast path).

    Parameters
    ----------
    model : models.Model
        With an output ``acc``.
    tau : float
        Running-RMS integration time, s (ISO 2631-1: 1 s).
    running : bool
        Add the running-RMS state.
    sections : WkSections, optional

    Returns
    -------
    models.Model
        The weighted model with outputs ``acc_wk``, ``acc_wk_sq`` and
        ``acc_wk_running`` (with ``running``), states ``wk0..wk7`` and
        ``wk_ms`` (with ``running``; from rest ``r = 0``).
    """
    from .model import Model

    if not (is_real(tau) and math.isfinite(tau) and tau > 0):
        raise ValueError(f"with_shock: tau = {tau!r} s must be a finite time > 0")
    if "acc_wk_sq" in model.outputs:
        return model
    m = with_wk(model, sections)
    nx = m.nx + (1 if running else 0)
    x = ca.SX.sym("x", nx)
    u = ca.SX.sym("u", m.nu)
    p = ca.SX.sym("p", len(m.parameters))
    xdot, y = m.f(x[:m.nx], u, p)
    aw = y[m.output_index("acc_wk")]
    sq = (0.5 * aw) * (2.0 * aw)  # a product of linear forms (not OP_SQ): the linear path
    outs, rates, states, names = [sq], [], (), ("acc_wk_sq",)
    if running:
        r = x[m.nx]
        rates, outs = [(sq - r) / tau], outs + [ca.sqrt(ca.fmax(r, 0))]
        states, names = ("wk_ms",), names + ("acc_wk_running",)
    f = ca.Function(m.f.name() + "_shock", [x, u, p],
                    [ca.vertcat(xdot, *rates), ca.vertcat(y, *outs)],
                    ["x", "u", "p"], ["xdot", "y"])
    contact = None
    if m.contact is not None:
        contact = ca.Function("contact", [x, u, p], [m.contact(x[:m.nx], u, p)],
                              ["x", "u", "p"], ["contact"])
    return Model(m.name + "_shock", f, m.states + states, m.inputs, m.outputs + names,
                 m.parameters, m.defaults, m.load, stiffness=m.stiffness, contact=contact,
                 strut=m.strut, pools=m.pools, wheelbase=m.wheelbase)
