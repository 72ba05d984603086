r"""Frequency response (transmissibility) of a linear quarter-car model.

A model :math:`\dot x = f(x, u, p)`, :math:`y = h(x, u, p)` linearised at rest
(:meth:`models.Model.linearize`) gives :math:`(A, B, C, D)`; the road height
:math:`x_o` is input column 0. The transfer function of the outputs per unit
road **displacement** is

.. math::

    H_q(s) = C (sI - A)^{-1} b + d, \qquad s = j 2 \pi f,

the transmissibility engineers read (body acceleration over road height in
1/s^2, travel over road height dimensionless, tire load over road height in
N/m). Per unit road **velocity** it is :math:`H_v(s) = H_q(s) / s`: for the
ISO 8608 road with :math:`f_0 = 0` the road velocity is white, so
:math:`|H_v|^2` is the shape of each output's PSD. The poles of :math:`H` are
the eigenvalues of :math:`A` (:func:`eigenvalues`).
"""

import numpy as np

__all__ = ["PER", "frequency_response", "transmissibility", "eigenvalues"]

PER = ("displacement", "velocity")
"""The road quantities a response can be taken per unit of."""


def frequency_response(model, p, f, outputs, per="displacement"):
    """Complex frequency response of ``outputs`` to the road input.

    Parameters
    ----------
    model : models.Model
        A model whose state equation is affine in ``(x, u)`` near rest.
    p : array_like
        Parameter vector (``model.p(...)``).
    f : array_like
        Frequencies, Hz, > 0.
    outputs : sequence of str
        Output names of the model (e.g. ``("acc", "travel", "dtl")``).
    per : {"displacement", "velocity"}
        Per unit road height (default) or per unit road velocity.

    Returns
    -------
    dict
        ``{output: complex ndarray of len(f)}``; take ``np.abs`` for the gain.

    Raises
    ------
    ValueError
        An unknown ``per``, an unknown output, or a frequency that is not > 0.
    """
    if per not in PER:
        raise ValueError(f"per={per!r}: choose one of {', '.join(PER)}")
    f = np.atleast_1d(np.asarray(f, float))
    if not (np.all(np.isfinite(f)) and np.all(f > 0)):
        raise ValueError("frequencies must be finite and > 0 Hz (the velocity "
                         "response has a pole at f = 0)")
    rows = [model.output_index(o) for o in outputs]
    A, B, C, D = model.linearize(np.asarray(p, float))
    b, d = B[:, 0], D[rows, 0]
    s = 2j * np.pi * f
    # one complex solve per frequency, all at once: (s I - A) X = b
    X = np.linalg.solve(s[:, None, None] * np.eye(A.shape[0]) - A, np.broadcast_to(
        b, (f.size, b.size))[..., None].astype(complex))[..., 0]
    H = X @ C[rows].T + d
    if per == "velocity":
        H = H / s[:, None]
    return {o: H[:, i] for i, o in enumerate(outputs)}


def transmissibility(model, p, f, outputs, per="displacement"):
    """Gain ``|H(f)|`` of ``outputs`` to the road input.

    Parameters
    ----------
    model, p, f, outputs, per
        As for :func:`frequency_response`.

    Returns
    -------
    dict
        ``{output: ndarray of len(f)}``, the moduli of :func:`frequency_response`
        (e.g. body acceleration per unit road height in 1/s^2).
    """
    return {o: np.abs(h) for o, h in frequency_response(model, p, f, outputs, per).items()}


def eigenvalues(model, p):
    """Eigenvalues of the linearisation at rest, the poles of the response.

    Parameters
    ----------
    model : models.Model
    p : array_like
        Parameter vector (``model.p(...)``).

    Returns
    -------
    ndarray of complex
        The eigenvalues of ``A`` (1/s), sorted by real part, then imaginary
        part (``numpy.sort_complex``); a real part > 0 is a growing mode.
    """
    A = model.linearize(np.asarray(p, float))[0]
    return np.sort_complex(np.linalg.eigvals(A))
