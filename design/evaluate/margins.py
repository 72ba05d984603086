r"""Closed-loop stability margins of the PI loop on body acceleration.

Broken at the actuator force, the loop of :mod:`models.active` /
:mod:`models.actuator` is

.. math::

    L(s) = K(s)\, G_a(s)\, P(s), \qquad K(s) = K_p + \frac{K_i}{s}, \qquad
    G_a(s) = \frac{e^{-sT}}{1 + s/\omega_a},

with :math:`P(s) = \ddot X_s(s)/F_a(s)` the open-loop active twin
(:func:`models.active.active`, linearised), and the closed loop is
:math:`1 + L(s) = 0` (negative feedback, :math:`F_a = -G_a K \ddot x_s`).
:math:`P(s) \to 1/m_s` at high frequency (a force on the body mass), so
:math:`|L(i\infty)| = K_p/m_s` without a lag: with :math:`K_p \ge m_s` the
loop gain never falls below one, and any delay destabilises it
(:math:`m_s + K_p e^{-sT} = 0` has :math:`\mathrm{Re}\, s = \ln(K_p/m_s)/T`).

:func:`loop_margins` reports, per design,

* ``max_real`` (1/s) and ``min_damping`` (--): the largest eigenvalue real
  part and the smallest damping ratio :math:`-\mathrm{Re}\,\lambda/|\lambda|`
  of the closed loop (skyhook realisation, the delay by its Padé approximant
  of order :math:`n` in :func:`models.actuator.actuated_pi`), over the
  eigenvalues with :math:`|\lambda| T \le n`: beyond, the approximant's
  roots are artefacts whose real parts grow with :math:`n` (with
  :math:`K_p > m_s` and a 5 ms delay: 420, 878, 1513 1/s for :math:`n` = 4, 6,
  8, against the exact :math:`\ln(K_p/m_s)/T` = 108 1/s);
* ``gain_margin`` (factor), ``phase_margin`` (deg), ``delay_margin`` (s),
  ``crossover`` (rad/s): from the frequency response :math:`L(i\omega)`
  with the *exact* delay :math:`e^{-i\omega T}`, on a logarithmic grid of
  :math:`10^{-2}` to :math:`10^4` rad/s refined by bisection. The phase
  margin is the smallest over the gain crossovers
  (:math:`|L| = 1`); the delay margin is the smallest extra delay that
  brings a crossover onto :math:`-1`, :math:`\min_c \phi_c/\omega_c` with
  :math:`\phi_c \in [0, 2\pi)` the phase margin at crossover :math:`c`;
  the gain margin the smallest :math:`1/|L|` at a phase crossover
  (:math:`\angle L = -180^\circ`), including the limit :math:`m_s/K_p` of a
  delayed loop without lag. An unstable closed loop, or a loop gain that
  never falls below one (:math:`|L(i\infty)| \ge 1`), has delay margin 0; a
  loop without a crossover has an infinite phase and delay margin.
"""

import casadi as ca
import numpy as np
import pandas as pd

from models.active import active, active_pi
from models.actuator import actuated_pi, check_actuator

__all__ = ["LoopMargins", "loop_margins", "loop_response", "margin_table", "MARGINS",
           "MARGIN_COLUMNS"]

MARGINS = ("max_real", "min_damping", "gain_margin", "phase_margin", "delay_margin",
           "crossover")
"""The margin criteria, in column order."""

UNITS = {"max_real": "1/s", "min_damping": "-", "gain_margin": "-", "phase_margin": "deg",
         "delay_margin": "s", "crossover": "rad/s"}
"""Unit of each margin."""

MARGIN_COLUMNS = ("kp", "ki", "actuator", "bandwidth", "delay", "pade_order", *MARGINS)
"""The columns of :func:`margin_table` after the caller's keys."""

_GRID = np.logspace(-2, 4, 12001)
_STRUT = ("ms", "mu", "kt", "c1", "k1", "c2", "k2")


class LoopMargins:
    """The margins of the PI loop with one actuator, for batches of designs.

    Parameters
    ----------
    bandwidth, delay, pade_order
        The actuator (:func:`models.actuator.check_actuator`); None for the
        ideal loop.
    """

    names = MARGINS

    def __init__(self, bandwidth=None, delay=None, pade_order=4):
        self.bandwidth, self.delay, self.pade_order = check_actuator(bandwidth, delay,
                                                                     pade_order)
        closed = (active_pi("skyhook") if self.bandwidth is None and self.delay is None
                  else actuated_pi("skyhook", self.bandwidth, self.delay, self.pade_order))
        self._plant, self._closed = _jacobians(active()), _jacobians(closed)

    def response(self, p, omega):
        """:math:`L(i\\omega)` at parameters ``p`` (``ms .. ki``, 9 entries).

        Parameters
        ----------
        p : array_like, shape (9,)
        omega : array_like
            Angular frequencies, rad/s (> 0).
        """
        return self._loop(np.asarray(p, float))(omega)

    def _loop(self, p):
        """``omega -> L(i omega)`` at ``p``, the plant linearised once."""
        A, B, C, D = (np.array(m.full()) for m in self._plant(p[:7]))
        b, c, d = B[:, 1], C[0], D[0, 1]  # input fa, output acc
        n = A.shape[0]

        def L(omega):
            s = 1j * np.atleast_1d(np.asarray(omega, float))
            M = s[:, None, None] * np.eye(n) - A  # (k, n, n)
            plant = np.linalg.solve(M, np.broadcast_to(b, (s.size, n))[..., None])[..., 0] @ c
            act = (p[7] + p[8] / s) * np.ones_like(s)
            if self.bandwidth is not None:
                act = act / (1 + s / (2 * np.pi * self.bandwidth))
            if self.delay is not None:
                act = act * np.exp(-s * self.delay)
            return act * (plant + d)
        return L

    def eigenvalues(self, p):
        """Closed-loop eigenvalues (skyhook realisation) at ``p`` (9 entries)."""
        return np.linalg.eigvals(np.array(self._closed(np.asarray(p, float)[:9])[0].full()))

    def margins(self, p):
        """The :data:`MARGINS` of one design ``p`` (``ms .. ki``) as a dict."""
        p = np.asarray(p, float)
        lam = self.eigenvalues(p)
        if self.delay is not None:  # the roots the Pade approximant resolves (module docstring)
            lam = lam[np.abs(lam) * self.delay <= self.pade_order]
        max_real = float(lam.real.max())
        mag = np.abs(lam)
        nz = mag > 1e-9 * max(1.0, mag.max())
        min_damping = float((-lam.real[nz] / mag[nz]).min()) if nz.any() else np.nan
        loop = self._loop(p)
        L = loop(_GRID)
        g = np.abs(L) - 1
        crossings = self._bisect(loop, lambda Lv: np.abs(Lv) - 1,
                                 np.flatnonzero(np.sign(g[:-1]) != np.sign(g[1:])))
        phase_m, delay_m = np.inf, np.inf
        w_c = np.nan
        for w, Lw in zip(crossings, loop(crossings) if crossings.size else []):
            phi = np.mod(np.angle(Lw) + np.pi, 2 * np.pi)
            pm = np.degrees(phi if phi <= np.pi else phi - 2 * np.pi)
            if abs(pm) < abs(phase_m):
                phase_m = float(pm)
            if phi / w < delay_m:
                delay_m, w_c = float(phi / w), float(w)
        high = p[7] / p[0] * (1.0 if self.bandwidth is None else 0.0)  # |L(i inf)|
        if max_real > 0 or high >= 1:
            delay_m = 0.0
        im = L.imag
        pc = self._bisect(loop, lambda Lv: Lv.imag,
                          np.flatnonzero(np.sign(im[:-1]) != np.sign(im[1:])))
        gm = [1 / abs(Lv) for Lv in (loop(pc) if pc.size else [])
              if Lv.real < 0 and abs(Lv) > 1e-9]
        if self.delay is not None and self.bandwidth is None and p[7] > 0:
            gm.append(p[0] / p[7])
        gain_m = float(min(gm)) if gm else np.inf
        return {"max_real": max_real, "min_damping": min_damping, "gain_margin": gain_m,
                "phase_margin": phase_m, "delay_margin": delay_m, "crossover": w_c}

    @staticmethod
    def _bisect(loop, fun, i, steps=60):
        """The roots of ``fun(L(i w))`` between grid points ``i`` and ``i + 1``,
        every bracket of the index array ``i`` bisected at once."""
        i = np.asarray(i, int)
        if i.size == 0:
            return np.empty(0)
        lo, hi = np.log(_GRID[i]), np.log(_GRID[i + 1])
        flo = fun(loop(np.exp(lo)))
        for _ in range(steps):
            mid = 0.5 * (lo + hi)
            fm = fun(loop(np.exp(mid)))
            same = np.sign(fm) == np.sign(flo)
            lo, flo, hi = np.where(same, mid, lo), np.where(same, fm, flo), np.where(same, hi, mid)
        return np.exp(0.5 * (lo + hi))

    def evaluate(self, P, parameters):
        """The margins of parameter vectors ``P`` ``(k, n_p)`` labelled ``parameters``.

        Parameters
        ----------
        P : array_like, shape (k, n_p)
        parameters : sequence of str
            Labels of the columns of ``P``; must include ``ms .. k2, kp, ki``.

        Returns
        -------
        pandas.DataFrame
            One column per name of :data:`MARGINS`; NaN for a design whose
            matrices are not finite.
        """
        missing = [n for n in _STRUT + ("kp", "ki") if n not in parameters]
        if missing:
            raise ValueError(f"loop margins need the parameters {', '.join(missing)} "
                             "(a PI-controlled active model)")
        idx = [list(parameters).index(n) for n in _STRUT + ("kp", "ki")]
        rows = []
        for p in np.atleast_2d(np.asarray(P, float)):
            try:
                rows.append(self.margins(p[idx]))
            except (np.linalg.LinAlgError, ValueError, FloatingPointError):
                rows.append({n: np.nan for n in MARGINS})
        return pd.DataFrame(rows, columns=list(MARGINS))


def _jacobians(model):
    """``p -> (A, B, C, D)`` of ``model`` at rest, one CasADi Function (built once)."""
    x, u = ca.SX.sym("x", model.nx), ca.SX.sym("u", model.nu)
    p = ca.SX.sym("p", len(model.parameters))
    xdot, y = model.f(x, u, p)
    jac = [ca.jacobian(e, v) for e in (xdot, y) for v in (x, u)]
    jac = [ca.substitute(j, ca.vertcat(x, u), ca.SX.zeros(model.nx + model.nu)) for j in jac]
    return ca.Function("linearization", [p], jac)


def margin_table(P, parameters, actuator, keys):
    """The margins of designs ``P`` for the ideal loop and for ``actuator``, long form.

    Parameters
    ----------
    P : array_like, shape (k, n_p)
        Parameter vectors of a PI-controlled active model.
    parameters : sequence of str
        Their labels.
    actuator : mapping
        ``bandwidth``, ``delay``, ``pade_order`` of the realisable actuator.
    keys : list of dict, length k
        Columns that name each design (e.g. ``method``, ``road``), first.

    Returns
    -------
    pandas.DataFrame
        ``2 k`` rows (all ``ideal`` rows, then all ``realisable``): the keys,
        then :data:`MARGIN_COLUMNS` (``bandwidth`` inf without a lag,
        ``delay`` 0 and ``pade_order`` 0 without a delay).
    """
    P = np.atleast_2d(np.asarray(P, float))
    if len(keys) != len(P):
        raise ValueError(f"margin_table: {len(keys)} keys for {len(P)} designs")
    ideal = {"bandwidth": None, "delay": None, "pade_order": actuator["pade_order"]}
    gains = [list(parameters).index(n) for n in ("kp", "ki")]
    out = []
    for label, act in (("ideal", ideal), ("realisable", actuator)):
        frame = LoopMargins(**act).evaluate(P, parameters)
        for key, p, m in zip(keys, P, frame.to_dict("records")):
            out.append({**key, "kp": p[gains[0]], "ki": p[gains[1]], "actuator": label,
                        "bandwidth": act["bandwidth"] if act["bandwidth"] else np.inf,
                        "delay": act["delay"] or 0.0,
                        "pade_order": act["pade_order"] if act["delay"] else 0, **m})
    return pd.DataFrame(out)


def loop_margins(p, bandwidth=None, delay=None, pade_order=4):
    """The :data:`MARGINS` of one PI design (see :class:`LoopMargins`).

    Parameters
    ----------
    p : array_like, shape (9,)
        ``(ms, mu, kt, c1, k1, c2, k2, kp, ki)``.
    bandwidth, delay, pade_order : optional
        The actuator.

    Returns
    -------
    dict
    """
    return LoopMargins(bandwidth, delay, pade_order).margins(p)


def loop_response(p, omega, bandwidth=None, delay=None):
    """:math:`L(i\\omega)` of one PI design (see :class:`LoopMargins`).

    Parameters
    ----------
    p : array_like, shape (9,)
    omega : array_like
        rad/s.
    bandwidth, delay : optional
        The actuator (the delay exact).
    """
    return LoopMargins(bandwidth, delay).response(p, omega)
