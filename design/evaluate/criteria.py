r"""Performance criteria from sampled outputs.

Every criterion is computed from the outputs on the road grid,
:math:`y_k = y(t_k)`, :math:`t_k = k \Delta t`, :math:`k = 0 \dots n-1`
(the input is held constant over each sample), with window weights
:math:`w_k \in \{0, 1\}` (the RMS window; the whole horizon by default):

.. math::

    \mathrm{RMS}(y) = \sqrt{\frac{\sum_k w_k y_k^2}{\sum_k w_k}}, \qquad
    \mathrm{peak}(y) = \max_k w_k |y_k|, \qquad
    \mathrm{mean}(y) = \frac{\sum_k w_k y_k}{\sum_k w_k}

i.e. the quadrature :math:`\frac{1}{T}\int y^2 dt` by the left Riemann sum on
the road grid, the same for every integrator, so criteria of two integrators
differ only by their state error. Names: ``<output>_rms``, ``<output>_peak``,
``<output>_mean`` for every model output, the model's pooled criteria
(:attr:`models.model.Model.pools`: ``<name>_rms`` over several outputs, a
half car's ``dtl_rms`` over its two tyres), the paper's aliases ``sws_rms``
(= ``travel_rms``), and ``lift_off_fraction``, the fraction of samples where
the wheel would leave, or has left, the ground. One rule for every model:
the tire's contact force, unsmoothed, is zero or below. A model whose tire
law is nonlinear (it can only push, smoothed at lift-off) declares that
force (:attr:`models.Model.contact`; the hydro-pneumatic model's
:math:`z = k_t (x_o - x_u) + (m_s + m_u) g`) and the count reads it, never a
difference of two computed loads that is zero by construction at lift-off;
for the linear tire the contact force is the static load plus the dynamic
one, :math:`(m_s + m_u) g + \mathrm{DTL} \le 0`, evaluated as
:math:`\mathrm{DTL} \le -(m_s + m_u) g` (a continuous quantity against a
threshold: no tie).
"""

import numpy as np

from models.model import pooled

__all__ = ["accumulator_layout", "criteria_from_accumulators", "criteria_from_history",
           "PAPER_CRITERIA"]

PAPER_CRITERIA = ("acc_rms", "acc_wk_rms", "sws_rms", "dtl_rms")
"""The paper's three criteria (ACC unweighted and Wk-weighted), SI units."""


def accumulator_layout(outputs):
    """Names of the entries of the accumulator vectors ``q`` and ``qmax``.

    ``q`` holds ``sum w y^2`` for every output, then ``sum w y``, then the
    lift-off count and ``sum w``; ``qmax`` holds ``max w |y|``.

    Parameters
    ----------
    outputs : sequence of str
        Output names of the model, in the order of ``y``.

    Returns
    -------
    q_names : tuple of str
        ``"<output>:sq"`` for every output, then ``"<output>:sum"``, then
        ``"lift_off:count"`` and ``"window:count"`` (``2 ny + 2`` names).
    qmax_names : tuple of str
        ``"<output>:max"`` for every output.
    """
    q = [f"{o}:sq" for o in outputs] + [f"{o}:sum" for o in outputs]
    return tuple(q + ["lift_off:count", "window:count"]), tuple(f"{o}:max" for o in outputs)


def criteria_from_accumulators(q, qmax, outputs, sqrt=np.sqrt, pools=()):
    """Criteria dict from accumulator vectors (numeric or CasADi symbols).

    Parameters
    ----------
    q, qmax : array_like or casadi.MX
        As laid out by :func:`accumulator_layout`.
    outputs : tuple of str
        Output names of the model.
    sqrt : callable
        ``numpy.sqrt`` for numbers, ``casadi.sqrt`` for symbols.
    pools : tuple
        The model's pooled criteria (:attr:`models.model.Model.pools`).
    """
    ny = len(outputs)
    count = q[2 * ny + 1]
    crit = {}
    for j, name in enumerate(outputs):
        crit[f"{name}_rms"] = sqrt(q[j] / count)
        crit[f"{name}_mean"] = q[ny + j] / count
        crit[f"{name}_peak"] = qmax[j]
    crit.update(pooled(crit, pools, sqrt))
    if "travel_rms" in crit:
        crit["sws_rms"] = crit["travel_rms"]
    crit["lift_off_fraction"] = q[2 * ny] / count
    return crit


def criteria_from_history(y, outputs, static_load, window=None, contact=None):
    """The same criteria from an output history, with numpy (a reference).

    Parameters
    ----------
    y : ndarray, shape (n, len(outputs))
        Outputs at the samples.
    outputs : tuple of str
    static_load : float
        (ms + mu) g, N.
    window : ndarray of bool, shape (n,), optional
    contact : ndarray, shape (n,), optional
        The model's unsmoothed contact force at the samples, N (a model that
        declares :attr:`models.Model.contact`); lift-off where it is <= 0.
    """
    y = np.asarray(y, dtype=float)
    w = np.ones(len(y), bool) if window is None else np.asarray(window, bool)
    yw = y[w]
    crit = {}
    for j, name in enumerate(outputs):
        crit[f"{name}_rms"] = float(np.sqrt(np.mean(yw[:, j] ** 2)))
        crit[f"{name}_mean"] = float(np.mean(yw[:, j]))
        crit[f"{name}_peak"] = float(np.max(np.abs(yw[:, j])))
    crit["sws_rms"] = crit["travel_rms"]
    if contact is not None:
        crit["lift_off_fraction"] = float(np.mean(np.asarray(contact, float)[w] <= 0))
    else:
        crit["lift_off_fraction"] = float(np.mean(yw[:, outputs.index("dtl")] <= -static_load))
    return crit
