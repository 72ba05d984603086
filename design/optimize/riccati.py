r"""The Riccati and Lyapunov equations of the LQ limit (:mod:`design.optimize.limits`), in numpy.

:func:`care` solves the continuous algebraic Riccati equation from the stable
invariant subspace of the Hamiltonian matrix and polishes it by Newton-Kleinman
steps; :func:`lyapunov` and :class:`Lyapunov` the Lyapunov equations by
diagonalisation, or by the matrix sign function where the eigenbasis is
ill-conditioned (an eigendecomposition serves every right-hand side of one
matrix, both the equation and its adjoint).
"""

import numpy as np

__all__ = ["care", "lyapunov", "Lyapunov"]


class Lyapunov:
    r"""Lyapunov equations of one stable matrix, from one decomposition.

    With :math:`A = V \Lambda V^{-1}`, ``solve`` (:math:`A P + P A^T + Q = 0`)
    is :math:`\tilde P_{ij} = -\tilde Q_{ij} / (\lambda_i + \bar\lambda_j)` for
    :math:`\tilde P = V^{-1} P V^{-H}`, and ``adjoint``
    (:math:`A^T X + X A + Q = 0`) the same for :math:`\tilde X = V^H X V`.
    When :math:`V` is ill-conditioned (cond > 1e6: a nearly defective
    :math:`A`, as at extreme LQ weights) the matrix sign function is used
    instead (Roberts 1971): :math:`A_{k+1} = (A_k / c_k + c_k A_k^{-1})/2`,
    :math:`Q_{k+1} = (Q_k / c_k + c_k A_k^{-1} Q_k A_k^{-T})/2` with
    :math:`c_k = |\det A_k|^{1/n}`, so :math:`A_k \to -I` and
    :math:`Q_k \to 2P` quadratically, for a stable :math:`A`.
    """

    def __init__(self, A):
        self.A = np.asarray(A, float)
        lam, V = np.linalg.eig(self.A)
        self.lam = lam
        self.diagonal = np.linalg.cond(V) < 1e6
        if self.diagonal:
            self.V, self.Vi = V, np.linalg.inv(V)
            self.den = lam[:, None] + lam.conj()[None, :]

    def _steps(self):
        """The sign iteration's ``(A_k^{-1}, c_k)`` of ``A``, computed once: every
        right-hand side (and the adjoint's, with the transposes) reuses them."""
        if getattr(self, "_iterates", None) is None:
            A, n, out = self.A, self.A.shape[0], []
            for _ in range(100):
                Ai = np.linalg.inv(A)
                c = abs(np.linalg.det(A)) ** (1.0 / n)
                out.append((Ai, c))
                A_new = (A / c + c * Ai) / 2
                done = np.abs(A_new - A).max() <= 1e-14 * np.abs(A_new).max()
                A = A_new
                if done:
                    break
            self._iterates = out
        return self._iterates

    def _sign(self, Q, adjoint=False):
        for Ai, c in self._steps():
            Ai = Ai.T if adjoint else Ai
            Q = (Q / c + c * Ai @ Q @ Ai.T) / 2
        return Q / 2

    def solve(self, Q):
        """``P`` with ``A P + P A' + Q = 0``."""
        Q = np.asarray(Q, float)
        if not self.diagonal:
            return self._sign(Q)
        Qt = self.Vi @ Q @ self.Vi.conj().T
        return np.real(self.V @ (-Qt / self.den) @ self.V.conj().T)

    def adjoint(self, Q):
        """``X`` with ``A' X + X A + Q = 0``."""
        Q = np.asarray(Q, float)
        if not self.diagonal:
            return self._sign(Q, adjoint=True)
        Qt = self.V.conj().T @ Q @ self.V
        return np.real(self.Vi.conj().T @ (-Qt / self.den.T) @ self.Vi)


def lyapunov(A, Q):
    r"""Solve ``A P + P A' + Q = 0`` (numpy; small ``n``).

    By diagonalisation of ``A``, or, when its eigenvectors are ill-conditioned
    (cond > 1e6), by the matrix sign function (:class:`Lyapunov`); ``A``
    stable.

    Parameters
    ----------
    A, Q : array_like, shape (n, n)

    Returns
    -------
    numpy.ndarray, shape (n, n)
        The solution (symmetrised for a symmetric ``Q``).
    """
    Q = np.asarray(Q, float)
    P = Lyapunov(A).solve(Q)
    return (P + P.T) / 2 if np.allclose(Q, Q.T) else P


def care(A, B, Q, R, S=None, polish=3):
    r"""Stabilising solution of the continuous algebraic Riccati equation.

    :math:`A^T X + X A - (X B + S) R^{-1} (B^T X + S^T) + Q = 0`, from the
    eigenvectors of the Hamiltonian matrix of its stable eigenvalues, then
    ``polish`` Newton-Kleinman steps (each a Lyapunov solve).

    Parameters
    ----------
    A : array_like, shape (n, n)
    B : array_like, shape (n, m)
    Q : array_like, shape (n, n)
        Symmetric, positive semidefinite (with ``S``: the joint weight must be).
    R : array_like, shape (m, m)
        Symmetric positive definite.
    S : array_like, shape (n, m), optional
        Cross weight (zero when omitted).
    polish : int
        Newton-Kleinman steps after the eigenvector solution.

    Returns
    -------
    numpy.ndarray, shape (n, n)
        The symmetric stabilising solution ``X``.

    Raises
    ------
    ValueError
        ``R`` not positive definite, or no stabilising solution (the
        Hamiltonian has eigenvalues on the imaginary axis: an unstabilisable
        or undetectable mode, e.g. no weight on the working space).
    """
    A, B = np.asarray(A, float), np.atleast_2d(np.asarray(B, float))
    Q, R = np.asarray(Q, float), np.atleast_2d(np.asarray(R, float))
    n, m = B.shape
    S = np.zeros((n, m)) if S is None else np.asarray(S, float).reshape(n, m)
    if not (np.all(np.isfinite(R)) and np.all(np.linalg.eigvalsh((R + R.T) / 2) > 0)):
        raise ValueError(f"care: R = {R.tolist()} must be positive definite (a weight on the "
                         "force, or on the unweighted acceleration)")
    Ri = np.linalg.inv(R)
    Ab, Qb = A - B @ Ri @ S.T, Q - S @ Ri @ S.T
    H = np.block([[Ab, -B @ Ri @ B.T], [-Qb, -Ab.T]])
    lam, U = np.linalg.eig(H)
    scale = max(1.0, np.abs(lam).max())
    if np.abs(lam.real).min() <= 1e-10 * scale:
        raise ValueError("care: the Hamiltonian has an eigenvalue on the imaginary axis, so no "
                         "stabilising solution exists (an unstabilisable or undetectable "
                         "mode: give the working space a weight > 0)")
    stable = U[:, lam.real < 0]
    X = np.real(stable[n:] @ np.linalg.inv(stable[:n]))
    X = (X + X.T) / 2
    for _ in range(polish):  # Newton-Kleinman: quadratic convergence from a stabilising X
        K = Ri @ (B.T @ X + S.T)
        L = Lyapunov((A - B @ K).T)
        if L.lam.real.max() >= 0:
            break
        new = L.solve(Q - S @ K - K.T @ S.T + K.T @ R @ K)
        new = (new + new.T) / 2
        done = np.abs(new - X).max() <= 1e-15 * np.abs(new).max()
        X = new
        if done:  # converged to rounding
            break
    return X
