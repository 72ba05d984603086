r"""International Roughness Index by the standard quarter car (ASTM E1926).

The IRI of a longitudinal profile is the accumulated suspension stroke of a
reference quarter car, the "golden car", driven over it at 80 km/h, divided
by the distance (m/km). Its parameters, normalised by the sprung mass, are
those of ASTM E1926-08, *Standard Practice for Computing International
Roughness Index of Roads from Longitudinal Profile Measurements*, after
M. W. Sayers, "On the calculation of International Roughness Index from
longitudinal road profile", Transportation Research Record 1501 (1995)
47-56 (:data:`GOLDEN_CAR`):

.. math::

    \ddot z_s &= -k_2 (z_s - z_u) - c (\dot z_s - \dot z_u) \\
    \mu \ddot z_u &= k_2 (z_s - z_u) + c (\dot z_s - \dot z_u) - k_1 (z_u - y)

with :math:`k_1 = 653\ \mathrm{s^{-2}}` (tyre), :math:`k_2 = 63.3\
\mathrm{s^{-2}}` (spring), :math:`c = 6.0\ \mathrm{s^{-1}}` (damper),
:math:`\mu = 0.15` (unsprung over sprung mass), :math:`V = 80` km/h.

The algorithm of the standard, as implemented here:

* the profile slope is smoothed by a 250 mm moving average (the tyre's
  enveloping): :math:`s_i = (y_{i+k} - y_i)/(k \Delta x)` with
  :math:`k = \max(1, \mathrm{round}(0.25\,\mathrm{m}/\Delta x))`;
* the car is linear, so its derivative states
  :math:`w = (\dot z_s, \ddot z_s, \dot z_u, \ddot z_u)` obey the same
  equations driven by the road's vertical velocity :math:`\dot y = V s`,
  constant over each interval: the exact zero-order-hold recursion
  :math:`w_{i+1} = \Phi w_i + \Gamma V s_i`, :math:`\Phi = e^{A \Delta t}`,
  :math:`\Gamma = A^{-1}(\Phi - I) B`, :math:`\Delta t = \Delta x / V`
  (the standard's state-transition matrices);
* initial state: the car on the mean slope of the first 11 m,
  :math:`\dot z_s = \dot z_u = V (y(11\,\mathrm m) - y(0))/11\,\mathrm m`,
  no acceleration;
* :math:`\mathrm{IRI} = \frac{1}{N} \sum_i |\dot z_{s,i} - \dot z_{u,i}| / V`
  over the :math:`N` steps, times 1000 for m/km.
"""

import math

import numpy as np

__all__ = ["GOLDEN_CAR", "golden_car_matrices", "iri", "BASE_LENGTH", "START_LENGTH"]

GOLDEN_CAR = {"k1": 653.0, "k2": 63.3, "c": 6.0, "mu": 0.15, "speed": 80.0 / 3.6}
"""ASTM E1926's reference quarter car: tyre and spring stiffness over the sprung
mass (1/s^2), damping over the sprung mass (1/s), unsprung over sprung mass
(-), and the speed (m/s, 80 km/h)."""

BASE_LENGTH = 0.25
"""Base length of the moving average of the profile slope, m."""

START_LENGTH = 11.0
"""Length over which the initial slope is taken, m (0.5 s at 80 km/h)."""


def golden_car_matrices(car=GOLDEN_CAR):
    r"""The golden car as :math:`\dot x = A x + B y`, :math:`x = (z_s, \dot z_s, z_u, \dot z_u)`.

    Parameters
    ----------
    car : mapping
        ``k1, k2, c, mu`` (:data:`GOLDEN_CAR`).

    Returns
    -------
    A : numpy.ndarray, shape (4, 4)
    B : numpy.ndarray, shape (4,)
        Input: the profile elevation :math:`y` (or, for the derivative
        states, its rate).
    """
    k1, k2, c, mu = car["k1"], car["k2"], car["c"], car["mu"]
    A = np.array([[0.0, 1.0, 0.0, 0.0],
                  [-k2, -c, k2, c],
                  [0.0, 0.0, 0.0, 1.0],
                  [k2 / mu, c / mu, -(k1 + k2) / mu, -c / mu]])
    B = np.array([0.0, 0.0, 0.0, k1 / mu])
    return A, B


def _zoh(A, B, dt):
    """``Phi = expm(A dt)`` and ``Gamma = A^-1 (Phi - I) B`` by eigen-decomposition
    (the golden car's four eigenvalues are distinct)."""
    lam, V = np.linalg.eig(A)
    Vi = np.linalg.inv(V)
    Phi = (V * np.exp(lam * dt)) @ Vi
    Gam = (V * (np.expm1(lam * dt) / lam)) @ (Vi @ B)
    return Phi.real, Gam.real


def iri(distance, elevation, car=GOLDEN_CAR):
    """The International Roughness Index of a profile (module docstring), m/km.

    Parameters
    ----------
    distance : array_like
        Distances, m, increasing at a constant spacing (at most 0.25 m
        recommended by the standard; checked to 1e-6 relative).
    elevation : array_like
        Elevations, m.
    car : mapping
        The reference car (:data:`GOLDEN_CAR`).

    Returns
    -------
    float
        IRI, m/km (mm/m).

    Raises
    ------
    ValueError
        Unequal lengths, a non-uniform spacing, or a profile shorter than the
        11 m of the initial slope plus one base length.
    """
    x = np.asarray(distance, float).ravel()
    y = np.asarray(elevation, float).ravel()
    if x.size != y.size or x.size < 3 or not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise ValueError("iri: give as many finite distances as elevations (at least 3)")
    step = np.diff(x)
    dx = float(np.mean(step))
    if not (dx > 0 and np.all(np.abs(step - dx) <= 1e-6 * dx)):
        raise ValueError("iri: the distances must increase at a constant spacing (resample "
                         "the profile first)")
    k = max(1, round(BASE_LENGTH / dx))
    i11 = round(START_LENGTH / dx)
    if x.size <= max(i11, k) + 1:
        raise ValueError(f"iri: the profile ({x[-1] - x[0]:g} m) must be longer than "
                         f"{START_LENGTH:g} m plus one base length")
    slope = (y[k:] - y[:-k]) / (k * dx)   # the moving average of the slope
    V = car["speed"]
    A, B = golden_car_matrices(car)
    Phi, Gam = _zoh(A, B, dx / V)
    w0 = w2 = V * (y[i11] - y[0]) / (i11 * dx)
    w1 = w3 = 0.0
    (p00, p01, p02, p03), (p10, p11, p12, p13), (p20, p21, p22, p23), (p30, p31, p32, p33) = \
        Phi.tolist()
    g0, g1, g2, g3 = Gam.tolist()
    total = 0.0
    for s in (V * slope).tolist():  # w <- Phi w + Gamma s, in floats (4 states)
        w0, w1, w2, w3 = (p00 * w0 + p01 * w1 + p02 * w2 + p03 * w3 + g0 * s,
                          p10 * w0 + p11 * w1 + p12 * w2 + p13 * w3 + g1 * s,
                          p20 * w0 + p21 * w1 + p22 * w2 + p23 * w3 + g2 * s,
                          p30 * w0 + p31 * w1 + p32 * w2 + p33 * w3 + g3 * s)
        total += abs(w0 - w2)
    return 1000.0 * total / (slope.size * V)
