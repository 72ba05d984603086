r"""Transient-free random-road simulations: a start from the stationary distribution.

A simulation from rest sees the response build up: over the first seconds
the car's variance grows from zero towards its stationary value, and the
time-domain mean square is biased low (by the time-varying Lyapunov
solution, :math:`\dot P = A_z P + P A_z^T + G W G^T`, :math:`P(0) = 0`).
Drawing the initial state from the stationary distribution removes the bias
at any horizon: the expected mean square then equals the stationary one.

For a linear model :math:`\dot x = A x + B q` driven by the road of
:mod:`models.road`, :math:`\dot q = -a q + \sigma w`, in the relative
coordinates :math:`e = x - T q` with :math:`A T + B = 0`
(:mod:`design.evaluate.stationary`), the state :math:`z = (e, q)` is Gaussian with
the covariance that solves

.. math::

    A_z P + P A_z^T + G W G^T = 0, \qquad
    A_z = \begin{pmatrix} A & a T \\ 0 & -a \end{pmatrix}, \qquad
    G = \begin{pmatrix} -T\sigma \\ \sigma \end{pmatrix}

(for :math:`a = 0` the road state drops out: :math:`\dot e = A e - T\sigma w`,
and the road starts at :math:`q_0 = 0` as the generated profile does). The
state is that of the evaluator's model, the ISO 2631-1 :math:`W_k` filter
included, so the weighted acceleration starts stationary too. The
evaluators take the random road linear between its samples
(:mod:`models.road`): the grid chain they step has the stationary covariance
:math:`P - P_b`, :math:`P_b = \tfrac{\Delta t^2}{12}\sigma^2 W W_c +
O(\Delta t^3)` (:math:`W_c` the controllability Gramian of :math:`(A, B)`:
the bridges between the samples, below 6e-4 of any output's mean square at
1 ms), so the sample is the chain's own stationary distribution to that
order.

The sample: :math:`\xi \sim N(0, I_{1 + n_x})` from
``numpy.random.default_rng(numpy.random.SeedSequence(seed).spawn(1)[0])``,
the road's seed (same seed, same sample; a stream independent of the
road's own normals). :math:`q_0 = \sqrt{P_{qq}}\,\xi_0` (design
independent: the road is the same for every design and the reference) and
:math:`e_0 = (P_{eq}/P_{qq})\, q_0 + S^{1/2} \xi_{1:}` with :math:`S` the
Schur complement (for :math:`a = 0`, :math:`e_0 = P^{1/2} \xi_{1:}`);
:math:`x_0 = e_0 + T q_0`, and for :math:`a > 0` the generated profile (from
:math:`q = 0`) gets the free response :math:`q_0 e^{-a t_k}` of the filter
added, which makes the road stationary too. The square roots are symmetric
(eigen-decomposition), continuous in the design, so the common random
numbers stay common.

A conserved quantity of the model (the PI loop's integral form keeps
:math:`z + \dot x_s`) is a zero eigenvalue of :math:`A` that the road does
not excite; the covariance is then the one on the invariant set of the
start at rest (the zero modes projected out). An unstable model, or a zero
mode the road excites, has no stationary distribution (ValueError).

**Nonlinear models** (the hydro-pneumatic strut, a saturated PI loop): the
start is drawn from the stationary distribution of the model's
linearisation at static equilibrium (``Model.linearize``): a linearised
start. It removes the bulk of the transient, not all of it: the residual is
the difference between the nonlinear and the linearised stationary
distributions, small where the strut works near its equilibrium; a
warm-up (simulate a lead-in and discard it with the RMS ``window``) is the
alternative where it is not.

**A model with a companion** (:attr:`models.model.Model.companion`, a
semi-active damper): the sample is the companion's, a linear model (the
passive car at the damper's reference coefficient), drawn with the first
``1 + n_c`` normals of the same seed and embedded into the model's states
(:class:`CompanionStart`; ``StationaryStart`` returns one for such a model).
Every model with the same companion then starts the car from the same state.
"""

import functools

import casadi as ca
import numpy as np

__all__ = ["START", "check_start", "start_normals", "road_offset", "StationaryStart",
           "CompanionStart"]

START = ("rest", "stationary")
"""The starts of a random-road simulation."""


def check_start(start):
    """``start`` if it is one of :data:`START`; ValueError otherwise.

    Parameters
    ----------
    start : str
    """
    if start not in START:
        raise ValueError(f"start = {start!r}: choose 'rest' or 'stationary'")
    return start


def start_normals(seed, n):
    """The ``n`` standard normals of the start of the road with ``seed``.

    Parameters
    ----------
    seed : int
        The road's seed (>= 0).
    n : int
        How many.
    """
    return _normals(int(seed), int(n)).copy()


@functools.lru_cache(maxsize=256)
def _normals(seed, n):
    """:func:`start_normals`, computed once per ``(seed, n)`` (read only)."""
    rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0])
    xi = rng.standard_normal(n)
    xi.flags.writeable = False
    return xi


def road_offset(road, xi0, t):
    """The road filter's free response :math:`q_0 e^{-a t}`, to add to a profile
    generated from :math:`q = 0` (zero for ``f0 = 0``).

    Parameters
    ----------
    road : models.road.RandomRoad
    xi0 : float
        The first normal of :func:`start_normals`.
    t : array_like
        Sample times, s.
    """
    if road.a == 0:
        return np.zeros_like(np.asarray(t, float))
    q0 = np.sqrt(road.sigma ** 2 * road.intensity / (2 * road.a)) * xi0
    return q0 * np.exp(-road.a * np.asarray(t, float))


def _T(M):
    """The transpose of each matrix of a stack (or of one matrix)."""
    return np.swapaxes(M, -1, -2)


def psd_sqrt(P):
    """Symmetric square root of symmetric positive semi-definite matrices (a stack)."""
    lam, V = np.linalg.eigh(0.5 * (P + _T(P)))
    return (V * np.sqrt(np.clip(lam, 0.0, None))[..., None, :]) @ _T(V)


def _has_zero_mode(A):
    """Whether ``A`` (or each matrix of a stack) is singular to 1e-10 of its largest
    singular value: a conserved quantity, which :meth:`StationaryStart.samples`
    and its Jacobian treat through the projected :meth:`StationaryStart.covariance`."""
    sv = np.linalg.svd(A, compute_uv=False)
    return np.any(sv <= 1e-10 * np.maximum(1.0, sv.max(axis=-1))[..., None], axis=-1)


def _dsqrtm(M, dM):
    """The derivative of :func:`psd_sqrt` at ``M`` in the direction ``dM``:
    ``X dX + dX X = dM`` in the eigenbasis of ``M`` (0 on a pair of zero
    eigenvalues)."""
    lam, V = np.linalg.eigh(0.5 * (M + M.T))
    r = np.sqrt(np.clip(lam, 0.0, None))
    den = r[:, None] + r[None, :]
    dMt = V.T @ (0.5 * (dM + dM.T)) @ V
    tiny = den <= 1e-12 * max(den.max(), 1e-300)
    return V @ np.where(tiny, 0.0, dMt / np.where(tiny, 1.0, den)) @ V.T


def _lyapunov(A, Q, eigenvalues=False):
    r"""Solve ``A P + P A' + Q = 0`` in the eigenbasis of ``A`` (diagonalisable; a
    stack of matrices, or one): :math:`\tilde P_{ij} = -\tilde Q_{ij}/(\lambda_i +
    \bar\lambda_j)`, with the entries of a pair of zero modes (a consistent
    singular operator) set to 0; with ``eigenvalues``, also the eigenvalues of ``A``."""
    lam, V = np.linalg.eig(A)
    Vi = np.linalg.inv(V)
    Qt = Vi @ Q @ _T(Vi.conj())
    den = lam[..., :, None] + lam.conj()[..., None, :]
    big = np.maximum(1.0, np.abs(lam).max(axis=-1))[..., None, None]
    tiny = np.abs(den) <= 1e-10 * big
    Pt = np.where(tiny, 0.0, -Qt / np.where(tiny, 1.0, den))
    P = (V @ Pt @ _T(V.conj())).real
    P = 0.5 * (P + _T(P))
    return (P, lam) if eigenvalues else P


class StationaryStart:
    """Stationary initial states of one model on one random road.

    Parameters
    ----------
    model : models.Model
        The model as the evaluator simulates it (with the :math:`W_k`
        filter when it is weighted), one input: the road height.
    road : models.road.RandomRoad

    Raises
    ------
    ValueError
        A model with more than one input.
    """

    def __new__(cls, model, road):
        if cls is StationaryStart and getattr(model, "companion", None) is not None:
            cls = CompanionStart  # the companion's sample, embedded
        return super().__new__(cls)

    def __init__(self, model, road):
        if model.nu != 1:
            raise ValueError(f"model {model.name!r} has {model.nu} inputs: the stationary "
                             "start needs the road height as the only input")
        self.model, self.road = model, road
        self._road = (road.a, road.sigma, road.intensity)  # (a, sigma, W), once
        x, u = ca.SX.sym("x", model.nx), ca.SX.sym("u", 1)
        p = ca.SX.sym("p", len(model.parameters))
        xdot, _ = model.f(x, u, p)
        jac = [ca.substitute(ca.jacobian(xdot, v), ca.vertcat(x, u), ca.SX.zeros(model.nx + 1))
               for v in (x, u)]
        self._jac = ca.Function("linearization", [p], jac)
        n = model.nx
        self._djac = ca.Function("linearization_derivative", [p],  # d vec(A) / dp, dB / dp
                                 [ca.jacobian(ca.vec(jac[0]), p), ca.jacobian(ca.vec(jac[1]), p)])

    def covariance(self, p):
        """``(T, P)``: the static shift ``T`` (``A T + B = 0``) and the stationary
        covariance of ``(e, q)`` (of ``e`` alone for ``f0 = 0``).

        Parameters
        ----------
        p : array_like, shape (n_p,)

        Raises
        ------
        ValueError
            No stationary distribution (an eigenvalue with a positive real
            part, or a zero mode that the road excites).
        """
        A, B = (np.array(m.full()) for m in self._jac(np.asarray(p, float)))
        n = A.shape[0]
        lam = np.linalg.eigvals(A)
        scale = max(1.0, np.abs(lam).max())
        if lam.real.max() > 1e-9 * scale:
            raise ValueError(f"model {self.model.name!r}: an eigenvalue with real part "
                             f"{lam.real.max():+.3g} 1/s > 0: no stationary start exists")
        # zero modes (conserved quantities): right null space R, left null space Lt
        U, s, Vt = np.linalg.svd(A)
        k = int(np.sum(s <= 1e-10 * scale))
        Pi = np.eye(n)
        T = np.linalg.lstsq(A, -B, rcond=None)[0] if k else np.linalg.solve(A, -B)
        if k:
            R, Lt = Vt[-k:].T, U[:, -k:].T
            Pi = np.eye(n) - R @ np.linalg.solve(Lt @ R, Lt)
            if np.abs(Lt @ B).max() > 1e-9 * max(1.0, np.abs(B).max()):
                raise ValueError(f"model {self.model.name!r}: the road drives a zero mode "
                                 "(a drifting state): no stationary start exists")
        T = Pi @ T
        a, sigma, W = self._road
        if a == 0:
            Az, G, Piz = A, -T * sigma, Pi
        else:
            Az = np.block([[A, a * T], [np.zeros((1, n)), -a * np.ones((1, 1))]])
            G = np.vstack([-T * sigma, [[sigma]]])
            Piz = np.block([[Pi, np.zeros((n, 1))], [np.zeros((1, n)), np.ones((1, 1))]])
        P = _lyapunov(Az, W * G @ G.T)
        return T, Piz @ P @ Piz.T

    def sample(self, p, xi):
        """The initial state ``x0`` of design ``p`` for the normals ``xi``.

        Parameters
        ----------
        p : array_like, shape (n_p,)
        xi : array_like, shape (1 + nx,)
            From :func:`start_normals`.

        Returns
        -------
        numpy.ndarray, shape (nx,)
        """
        return self.samples(np.asarray(p, float)[None, :], xi)[0]

    def samples(self, P, xi):
        """:meth:`sample` for each row of ``P``; ``(k, nx)``.

        One batched linear-algebra call per step for the designs without a
        zero mode (a row does not depend on the others); a design with one
        takes :meth:`covariance`.

        Parameters
        ----------
        P : array_like, shape (k, n_p)
        xi : array_like, shape (1 + nx,)
        """
        P, xi = np.atleast_2d(np.asarray(P, float)), np.asarray(xi, float)
        n, k = self.model.nx, P.shape[0]
        if xi.shape != (1 + n,):
            raise ValueError(f"xi has shape {xi.shape}; give {1 + n} normals")
        if k == 1:  # one design: no map to build
            A, B = (m.full()[None] for m in self._jac(P[0]))
        else:
            A, B = (np.array(m.full()) for m in self._jac.map(k)(P.T))
            A = A.reshape(n, k, n).transpose(1, 0, 2)
            B = B.T[:, :, None]
        zero = _has_zero_mode(A)
        X0 = np.empty((k, n))
        for i in np.flatnonzero(zero):  # a conserved quantity: the projected covariance
            T, Pz = self.covariance(P[i])
            X0[i] = self._from_covariance(T, Pz[None], xi)[0]
        reg = np.flatnonzero(~zero)
        if reg.size:
            T = np.linalg.solve(A[reg], -B[reg])
            a, sigma, W = self._road
            if a == 0:
                Az, G = A[reg], -T * sigma
            else:
                m = reg.size
                Az = np.zeros((m, n + 1, n + 1))
                Az[:, :n, :n], Az[:, :n, n:], Az[:, n, n] = A[reg], a * T, -a
                G = np.concatenate([-T * sigma, np.full((m, 1, 1), sigma)], axis=1)
            Pz, lam = _lyapunov(Az, W * G @ G.transpose(0, 2, 1), eigenvalues=True)
            scale = np.maximum(1.0, np.abs(lam).max(axis=1))
            if np.any(lam.real.max(axis=1) > 1e-9 * scale):
                i = int(np.argmax(lam.real.max(axis=1) / scale))
                raise ValueError(f"model {self.model.name!r}: an eigenvalue with real part "
                                 f"{lam[i].real.max():+.3g} 1/s > 0: no stationary start "
                                 "exists")
            X0[reg] = self._from_covariance(T[:, :, 0], Pz, xi)
        return X0

    def _from_covariance(self, T, P, xi):
        """The samples ``(k, nx)`` from shifts ``T`` ``(k, nx)`` (or ``(nx, 1)``)
        and covariances ``P`` ``(k, ., .)``."""
        n = self.model.nx
        T = np.asarray(T).reshape(-1, n)
        if self.road.a == 0:
            return psd_sqrt(P) @ xi[1:]
        q0 = float(road_offset(self.road, xi[0], 0.0))
        Peq, Pqq = P[:, :n, n], P[:, n, n][:, None]
        S = P[:, :n, :n] - Peq[:, :, None] * Peq[:, None, :] / Pqq[:, :, None]
        return Peq / Pqq * q0 + psd_sqrt(S) @ xi[1:] + T * q0

    def sample_jacobian(self, p, xi):
        r"""The Jacobian :math:`\partial x_0 / \partial p` of :meth:`sample`, ``(nx, n_p)``.

        Differentiated through each step: :math:`dT = -A^{-1}(dA\,T + dB)`; the
        Lyapunov equation :math:`A_z\,dP + dP\,A_z^T + dA_z P + P\,dA_z^T +
        d(G W G^T) = 0`; the square root :math:`X = M^{1/2}` by
        :math:`X\,dX + dX\,X = dM`, in the eigenbasis of :math:`M`:
        :math:`d\tilde X_{ij} = d\tilde M_{ij} / (\sqrt{\lambda_i} + \sqrt{\lambda_j})`.
        A model with a zero mode (a conserved quantity) takes the five-point
        central difference of :meth:`sample` instead (step :math:`10^{-3}
        \max(|p_j|, 1)`).

        Parameters
        ----------
        p : array_like, shape (n_p,)
        xi : array_like, shape (1 + nx,)
        """
        p, xi = np.asarray(p, float), np.asarray(xi, float)
        A, B = (np.array(m.full()) for m in self._jac(p))
        n, n_p = A.shape[0], p.size
        if _has_zero_mode(A):  # the projected covariance of samples(): differences
            J = np.empty((n, n_p))
            for j in range(n_p):
                h = 1e-3 * max(abs(p[j]), 1.0)
                f = [self.sample(p + k * h * np.eye(n_p)[j], xi) for k in (-2, -1, 1, 2)]
                J[:, j] = (f[0] - 8 * f[1] + 8 * f[2] - f[3]) / (12 * h)
            return J
        dA, dB = (np.array(m.full()) for m in self._djac(p))
        T, P = self.covariance(p)
        a, sigma, W = self._road
        Ainv_T = np.linalg.solve(A, np.eye(n))
        J = np.empty((n, n_p))
        for j in range(n_p):
            dAj = dA[:, j].reshape(n, n, order="F")
            dT = -Ainv_T @ (dAj @ T + dB[:, j].reshape(n, 1))
            if a == 0:
                dAz, dG = dAj, -dT * sigma
                G, Az = -T * sigma, A
            else:
                Az = np.block([[A, a * T], [np.zeros((1, n)), -a * np.ones((1, 1))]])
                dAz = np.block([[dAj, a * dT], [np.zeros((1, n + 1))]])
                G = np.vstack([-T * sigma, [[sigma]]])
                dG = np.vstack([-dT * sigma, [[0.0]]])
            dQ = W * (dG @ G.T + G @ dG.T)
            dP = _lyapunov(Az, dAz @ P + P @ dAz.T + dQ)
            if a == 0:
                J[:, j] = _dsqrtm(P, dP) @ xi[1:]
                continue
            q0 = float(road_offset(self.road, xi[0], 0.0))
            Peq, Pqq = P[:n, n], P[n, n]
            dPeq = dP[:n, n]
            S = P[:n, :n] - np.outer(Peq, Peq) / Pqq
            dS = dP[:n, :n] - (np.outer(dPeq, Peq) + np.outer(Peq, dPeq)) / Pqq
            J[:, j] = dPeq / Pqq * q0 + _dsqrtm(S, dS) @ xi[1:] + dT[:, 0] * q0
        return J

    def function(self, xi):
        """``x0(p)`` as a CasADi Function for a shooting NLP, its Jacobian
        :meth:`sample_jacobian` (first derivatives only: use IPOPT's
        limited-memory Hessian).

        Parameters
        ----------
        xi : array_like, shape (1 + nx,)
            From :func:`start_normals`.

        Returns
        -------
        casadi.Function
            ``x0(p)``, ``(n_p,) -> (nx,)``.
        """
        return sample_callback(self, xi)


def sample_callback(sampler, xi):
    """``x0(p)`` as a CasADi Function: ``sampler.sample(p, xi)`` at fixed normals,
    its Jacobian ``sampler.sample_jacobian(p, xi)`` (a :class:`StationaryStart`,
    or any object with those two methods, ``model``)."""
    cb = _SampleCallback(sampler, np.asarray(xi, float))
    _ALIVE.append(cb)  # CasADi holds no reference to a Python callback
    return cb


class CompanionStart(StationaryStart):
    """The stationary start of a model through its linear companion.

    ``x0 = E x0_c(p_c(p))``: the companion's stationary sample
    (:class:`StationaryStart` of ``model.companion.model``) at its parameters
    ``p_c(p)``, from the first ``1 + n_c`` normals of ``xi``, embedded by
    ``E = model.companion.embedding``.

    Parameters
    ----------
    model : models.Model
        With a :attr:`~models.model.Model.companion`.
    road : models.road.RandomRoad
    """

    def __init__(self, model, road):
        comp = model.companion
        if comp is None:
            raise ValueError(f"model {model.name!r} declares no companion")
        self.model, self.road = model, road
        self.inner = StationaryStart(comp.model, road)
        self._pc, self._E, self._maps = comp.parameters, comp.embedding, {}
        p = ca.SX.sym("p", len(model.parameters))
        self._dpc = ca.Function("companion_parameters_jacobian", [p],
                                [ca.jacobian(self._pc(p), p)])

    def _companion(self, P):
        P = np.atleast_2d(np.asarray(P, float))
        k = P.shape[0]
        if k not in self._maps:
            self._maps[k] = self._pc.map(k)
        return np.array(self._maps[k](P.T).full()).T

    def _xi(self, xi):
        xi = np.asarray(xi, float)
        if xi.shape != (1 + self.model.nx,):
            raise ValueError(f"xi has shape {xi.shape}; give {1 + self.model.nx} normals")
        return xi[:1 + self.inner.model.nx]

    def covariance(self, p):
        """``(T, P)`` of the companion, embedded (see :meth:`StationaryStart.covariance`).

        Parameters
        ----------
        p : array_like, shape (n_p,)
        """
        T, Pc = self.inner.covariance(self._companion(p)[0])
        E = self._E
        if Pc.shape[0] > E.shape[1]:  # the road state, last
            E = np.block([[E, np.zeros((E.shape[0], 1))], [np.zeros((1, E.shape[1])),
                                                            np.ones((1, 1))]])
        return self._E @ T, E @ Pc @ E.T

    def samples(self, P, xi):
        """The embedded companion samples, ``(k, nx)``.

        Parameters
        ----------
        P : array_like, shape (k, n_p)
        xi : array_like, shape (1 + nx,)
        """
        return self.inner.samples(self._companion(P), self._xi(xi)) @ self._E.T

    def sample_jacobian(self, p, xi):
        r""":math:`E\, \partial x_{0c}/\partial p_c\, \partial p_c/\partial p`, ``(nx, n_p)``.

        Parameters
        ----------
        p : array_like, shape (n_p,)
        xi : array_like, shape (1 + nx,)
        """
        p = np.asarray(p, float)
        Jc = self.inner.sample_jacobian(self._companion(p)[0], self._xi(xi))
        return self._E @ Jc @ np.array(self._dpc(p).full())


_ALIVE = []
"""Every sample callback made, kept alive for the expressions that use it."""


class _SampleCallback(ca.Callback):
    """:meth:`StationaryStart.sample` at fixed normals, with a difference Jacobian."""

    def __init__(self, start, xi, jacobian=False):
        ca.Callback.__init__(self)
        self.start, self.xi, self.jac = start, xi, jacobian
        self.n_p, self.nx = len(start.model.parameters), start.model.nx
        self._refs = []
        self.construct("stationary_start_jac" if jacobian else "stationary_start", {})

    def get_n_in(self):
        return 2 if self.jac else 1

    def get_n_out(self):
        return 1

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(self.n_p if i == 0 else self.nx, 1)

    def get_sparsity_out(self, i):
        return ca.Sparsity.dense(self.nx, self.n_p) if self.jac else ca.Sparsity.dense(self.nx, 1)

    def eval(self, arg):
        p = np.array(arg[0], float).ravel()
        if not self.jac:
            return [self.start.sample(p, self.xi)]
        return [self.start.sample_jacobian(p, self.xi)]

    def has_jacobian(self):
        return not self.jac

    def get_jacobian(self, name, inames, onames, opts):
        cb = _SampleCallback(self.start, self.xi, jacobian=True)
        self._refs.append(cb)  # the Function must outlive this call
        return cb
