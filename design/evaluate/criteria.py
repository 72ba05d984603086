r"""Performance criteria from sampled outputs.

Every criterion is computed from the outputs on the road grid,
:math:`y_k = y(t_k)`, :math:`t_k = k \Delta t`, :math:`k = 0 \dots n-1`
(between the samples the input follows its profile's hold, :mod:`models.road`),
with window weights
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
the wheel would leave, or has left, the ground (per tyre on a car of several,
:func:`lift_off_names`, and pooled as their mean). One rule for every model:
the tire's contact force, unsmoothed, is zero or below. A model whose tire
law is nonlinear (it can only push, smoothed at lift-off) declares that
force (:attr:`models.Model.contact`; the hydro-pneumatic model's
:math:`z = k_t (x_o - x_u) + (m_s + m_u) g`) and the count reads it, never a
difference of two computed loads that is zero by construction at lift-off;
for the linear tire the contact force is the static load plus the dynamic
one, :math:`(m_s + m_u) g + \mathrm{DTL} \le 0`, evaluated as
:math:`\mathrm{DTL} \le -(m_s + m_u) g` (a continuous quantity against a
threshold: no tie).

Shocks (ISO 2631-1:1997, 6.3): where the crest factor of the weighted
acceleration exceeds 9 the RMS may underestimate the effect of shocks, and
the standard adds the running RMS with its maximum, the MTVV, and the
fourth-power vibration dose value VDV, asking for them when MTVV / a_w > 1.5
or VDV / (a_w T^(1/4)) > 1.75. :func:`shock_measures` computes them from a
history; :func:`shock_criteria` from the accumulators of a model with the
outputs of :func:`models.weighting.with_shock` (the fourth power as the sum
of squares of the squared acceleration, the MTVV as the peak of an
exponential running-RMS state), so the compiled fast paths accumulate them
like any output.
"""

import numpy as np

from models.model import pooled, tyre_outputs

__all__ = ["accumulator_layout", "lift_off_names", "criteria_from_accumulators",
           "criteria_from_history", "PAPER_CRITERIA", "running_rms", "shock_measures", "shock_criteria", "SHOCK_CRITERIA",
           "TAU", "CREST_LIMIT", "MTVV_RATIO_LIMIT", "VDV_RATIO_LIMIT", "EVDV_FACTOR"]

PAPER_CRITERIA = ("acc_rms", "acc_wk_rms", "sws_rms", "dtl_rms")
"""The paper's three criteria (ACC unweighted and Wk-weighted), SI units."""


def lift_off_names(tyres):
    """The lift-off criterion of each tyre: ``lift_off_fraction`` for a quarter car's
    ``dtl``, ``lift_off_fraction_f``/``_r`` for a half car's ``dtl_f``/``dtl_r``.

    Parameters
    ----------
    tyres : sequence of str
        :attr:`models.Model.tyres`.
    """
    return tuple("lift_off_fraction" + t[3:] for t in tyres)


def accumulator_layout(outputs, pools=()):
    """Names of the entries of the accumulator vectors ``q`` and ``qmax``.

    ``q`` holds ``sum w y^2`` for every output, then ``sum w y``, then the
    lift-off count of each tyre (one for a quarter car) and ``sum w``; ``qmax``
    holds ``max w |y|``.

    Parameters
    ----------
    outputs : sequence of str
        Output names of the model, in the order of ``y``.
    pools : tuple
        The model's pooled criteria (:attr:`models.Model.pools`): a half car's
        ``dtl`` pool names its tyres (:func:`models.model.tyre_outputs`).

    Returns
    -------
    q_names : tuple of str
        ``"<output>:sq"`` for every output, then ``"<output>:sum"``, then
        ``"lift_off:count"`` (one tyre) or ``"lift_off:<tyre>"`` per tyre, and
        ``"window:count"``.
    qmax_names : tuple of str
        ``"<output>:max"`` for every output.
    """
    tyres = tyre_outputs(outputs, pools)
    lift = ["lift_off:count"] if len(tyres) <= 1 else [f"lift_off:{t}" for t in tyres]
    q = [f"{o}:sq" for o in outputs] + [f"{o}:sum" for o in outputs]
    return tuple(q + lift + ["window:count"]), tuple(f"{o}:max" for o in outputs)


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

    Notes
    -----
    A car of several tyres has a lift-off fraction per tyre
    (:func:`lift_off_names`) and the pooled ``lift_off_fraction``, their mean:
    the fraction of wheel-samples off the ground (the weights of its ``dtl``
    pool, 1/2 each for a half car).
    """
    ny = len(outputs)
    tyres = tyre_outputs(outputs, pools)
    nl = max(1, len(tyres))
    count = q[2 * ny + nl]
    crit = {}
    for j, name in enumerate(outputs):
        crit[f"{name}_rms"] = sqrt(q[j] / count)
        crit[f"{name}_mean"] = q[ny + j] / count
        crit[f"{name}_peak"] = qmax[j]
    crit.update(pooled(crit, pools, sqrt))
    if "travel_rms" in crit:
        crit["sws_rms"] = crit["travel_rms"]
    if nl == 1:
        crit["lift_off_fraction"] = q[2 * ny] / count
    else:
        each = [q[2 * ny + i] / count for i in range(nl)]
        crit.update(zip(lift_off_names(tyres), each))
        crit["lift_off_fraction"] = sum(each) / nl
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


# ---------------------------------------------------------------- shocks (ISO 2631-1, 6.3)

TAU = 1.0
"""Integration time of the running RMS for the MTVV, s (ISO 2631-1's recommendation)."""

CREST_LIMIT = 9.0
"""Crest factor above which ISO 2631-1 says the basic (RMS) method may underestimate."""

MTVV_RATIO_LIMIT = 1.5
"""MTVV / a_w above which ISO 2631-1 asks for the additional methods."""

VDV_RATIO_LIMIT = 1.75
"""VDV / (a_w T^(1/4)) above which ISO 2631-1 asks for the additional methods."""

EVDV_FACTOR = 1.4
"""The estimated VDV, eVDV = 1.4 a_w T^(1/4) (ISO 2631-1; the Gaussian value is 3^(1/4) = 1.316)."""

SHOCK_CRITERIA = ("crest_factor", "mtvv", "vdv", "evdv", "mtvv_ratio", "vdv_ratio",
                  "additional_methods")
"""The shock measures of one weighted acceleration, in order (see :func:`shock_measures`)."""


def running_rms(a, dt, tau=TAU, integration="linear"):
    r"""The running RMS :math:`a_w(t_0)` of ISO 2631-1 (6.3.1) at every sample.

    ``"linear"``: :math:`\{\frac{1}{\tau}\int_{t_0-\tau}^{t_0} a^2 dt\}^{1/2}`
    (eq. 2) by the left Riemann sum of the samples over the last
    ``round(tau / dt)`` of them, zero before the record (a simulation from
    rest); ``"exponential"``: :math:`\{\frac{1}{\tau}\int_{-\infty}^{t_0} a^2
    e^{(t - t_0)/\tau} dt\}^{1/2}` (eq. 3), exactly for :math:`a^2` held over
    each sample, :math:`r_{k+1} = e^{-\Delta t/\tau} r_k + (1 - e^{-\Delta t/\tau}) a_k^2`.

    Parameters
    ----------
    a : array_like
        Weighted acceleration at the samples, m/s^2.
    dt : float
        Sample time, s.
    tau : float
        Integration time, s (> 0; ``round(tau / dt) >= 1`` for linear).
    integration : {"linear", "exponential"}

    Returns
    -------
    numpy.ndarray
        :math:`a_w(t_k)` after sample ``k`` (its square integrated through
        :math:`t_{k+1}`), m/s^2.
    """
    a = np.asarray(a, float).ravel()
    if not (np.isfinite(dt) and dt > 0 and np.isfinite(tau) and tau > 0):
        raise ValueError(f"running_rms: dt = {dt!r} and tau = {tau!r} s must be finite and > 0")
    sq = a * a
    if integration == "linear":
        m = round(tau / dt)
        if m < 1:
            raise ValueError(f"running_rms: tau = {tau:g} s is shorter than one sample of "
                             f"{dt:g} s")
        c = np.concatenate([[0.0], np.cumsum(sq)])
        k = np.arange(1, a.size + 1)
        return np.sqrt((c[k] - c[np.maximum(k - m, 0)]) * dt / tau)
    if integration == "exponential":
        phi = np.exp(-dt / tau)
        r, out = 0.0, np.empty_like(sq)
        for k, s in enumerate(sq.tolist()):
            r = phi * r + (1 - phi) * s
            out[k] = r
        return np.sqrt(out)
    raise ValueError(f"running_rms: integration = {integration!r}: choose 'linear' or "
                     "'exponential'")


def shock_measures(a, dt, tau=TAU, integration="linear"):
    r"""Crest factor, MTVV, VDV, estimated VDV and ISO 2631-1's ratios of a weighted acceleration.

    With :math:`a_w` the RMS, :math:`T` the duration (samples times ``dt``):
    crest factor :math:`\max|a| / a_w`; MTVV the largest running RMS
    (:func:`running_rms`); :math:`\mathrm{VDV} = (\int a^4 dt)^{1/4}` (left
    Riemann sum, the rule of every criterion here); eVDV
    :math:`= 1.4\,a_w T^{1/4}`; the ratios :math:`\mathrm{MTVV}/a_w` and
    :math:`\mathrm{VDV}/(a_w T^{1/4})`, and ``additional_methods``: 1.0 where
    the crest factor exceeds :data:`CREST_LIMIT` or a ratio its limit
    (:data:`MTVV_RATIO_LIMIT`, :data:`VDV_RATIO_LIMIT`), so that the RMS alone
    may underestimate the shocks, else 0.0.

    Parameters
    ----------
    a : array_like
        Frequency-weighted acceleration (Wk) at the samples, m/s^2.
    dt : float
        Sample time, s.
    tau : float
        Running-RMS integration time, s.
    integration : {"linear", "exponential"}
        Of the running RMS.

    Returns
    -------
    dict
        ``{name: value}`` for :data:`SHOCK_CRITERIA` (m/s^2, m/s^1.75, -).
    """
    a = np.asarray(a, float).ravel()
    T = a.size * dt
    rms = float(np.sqrt(np.mean(a * a)))
    mtvv = float(np.max(running_rms(a, dt, tau, integration)))
    vdv = float(np.sum(a ** 4) * dt) ** 0.25
    return _shock_dict(rms, float(np.max(np.abs(a))), mtvv, vdv, T)


def _shock_dict(rms, peak, mtvv, vdv, T):
    with np.errstate(divide="ignore", invalid="ignore"):
        out = {"crest_factor": peak / rms if rms > 0 else np.nan, "mtvv": mtvv, "vdv": vdv,
               "evdv": EVDV_FACTOR * rms * T ** 0.25,
               "mtvv_ratio": mtvv / rms if rms > 0 else np.nan,
               "vdv_ratio": vdv / (rms * T ** 0.25) if rms > 0 else np.nan}
    out["additional_methods"] = float(out["crest_factor"] > CREST_LIMIT
                                      or out["mtvv_ratio"] > MTVV_RATIO_LIMIT
                                      or out["vdv_ratio"] > VDV_RATIO_LIMIT)
    return out


def shock_criteria(criteria, duration, output="acc_wk"):
    """The shock measures of :func:`shock_measures` from an evaluator's criteria.

    The evaluators accumulate what the measures need when the model carries
    the outputs of :func:`models.weighting.with_shock`: ``<output>_sq`` (the
    square, whose RMS squared is the mean fourth power) and, with a running
    state, ``<output>_running`` (the exponential running RMS, ISO 2631-1
    eq. 3, whose peak is the MTVV); the crest factor reads ``<output>_peak``
    and ``<output>_rms``.

    Parameters
    ----------
    criteria : mapping
        From :meth:`design.evaluate.shooting.MultipleShooting.run` or
        ``criteria`` (or a problem's criteria row).
    duration : float
        The RMS window's length :math:`T`, s.
    output : str
        The weighted acceleration (``acc_wk``).

    Returns
    -------
    dict
        ``{"<output>_<name>": value}`` for :data:`SHOCK_CRITERIA`; the MTVV
        and its ratio are NaN without the running state.

    Raises
    ------
    ValueError
        The criteria lack ``<output>_sq_rms`` (the model has no
        :func:`~models.weighting.with_shock` outputs).
    """
    if f"{output}_sq_rms" not in criteria:
        raise ValueError(f"the criteria hold no {output}_sq_rms: evaluate "
                         f"models.weighting.with_shock(model) to accumulate the fourth power")
    rms, peak = float(criteria[f"{output}_rms"]), float(criteria[f"{output}_peak"])
    vdv = (duration * float(criteria[f"{output}_sq_rms"]) ** 2) ** 0.25
    mtvv = float(criteria.get(f"{output}_running_peak", np.nan))
    return {f"{output}_{k}": v for k, v in _shock_dict(rms, peak, mtvv, vdv, duration).items()}
