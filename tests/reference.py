"""Independent references shared by the tests: the quarter-car state-space
matrices written out by hand from the free-body diagrams, the ISO 2631-1 Wk
filter rebuilt from its four section transfer functions with scipy.signal,
and exact zero-order-hold simulation (scipy.linalg.expm / scipy.signal).

Nothing here calls the package: a test compares the package with these.
"""

import math

import numpy as np
from scipy import linalg, signal

MS, MU, KT = 300.0, 40.0, 20000.0


# ------------------------------------------------------- hand-built references

def passive_relative(ms=MS, mu=MU, kt=KT, c=1000.0, k=15000.0):
    """Passive car in relative coordinates z = (xs - xo, vs, xu - xo, vu) driven
    by the road velocity w = xo': z' = A z + B w."""
    A = np.array([[0.0, 1.0, 0.0, 0.0],
                  [-k / ms, -c / ms, k / ms, c / ms],
                  [0.0, 0.0, 0.0, 1.0],
                  [k / mu, c / mu, -(k + kt) / mu, -c / mu]])
    B = np.array([[-1.0], [0.0], [-1.0], [0.0]])
    C = {"acc": A[1:2], "travel": np.array([[-1.0, 0.0, 1.0, 0.0]]),
         "tire_deflection": np.array([[0.0, 0.0, -1.0, 0.0]])}   # xo - xu
    return A, B, C


def closed_form_variances(q, ms=MS, mu=MU, kt=KT, c=1000.0, k=15000.0):
    """Gobbi & Mastinu type closed forms, white road velocity of two-sided
    intensity q (m^2/s)."""
    M = ms + mu
    return {
        "acc": q * (c**2 * kt + k**2 * M) / (2 * c * ms**2),
        "travel": q * M / (2 * c),
        "tire_deflection": q * (c**2 * kt * M**2 + k**2 * M**3 - 2 * k * kt * ms * mu * M
                                + kt**2 * ms**2 * mu) / (2 * c * kt**2 * ms**2),
    }


def twin_abs(ms=MS, mu=MU, kt=KT, c1=1000.0, k1=15000.0, c2=1000.0, k2=15000.0):
    """Twin car, states (xs, vs, xu, vu, x3), input xo, the seven common outputs."""
    A = np.array([[0, 1, 0, 0, 0],
                  [-k1 / ms, -c1 / ms, 0, c1 / ms, k1 / ms],
                  [0, 0, 0, 1, 0],
                  [k1 / mu, c1 / mu, -kt / mu, -c1 / mu, -k1 / mu],
                  [k1 / c2, 0, k2 / c2, 1, -(k1 + k2) / c2]], float)
    B = np.array([[0], [0], [0], [kt / mu], [0]], float)
    C = np.vstack([A[1], [1, 0, 0, 0, 0], [0, 0, 1, 0, 0], [-1, 0, 1, 0, 0],
                   [0, 0, -1, 0, 0], [0, 0, -kt, 0, 0], A[3]])
    D = np.array([[0], [0], [0], [0], [1], [kt], [kt / mu]], float)
    return A, B, C, D


def wk_scipy():
    """ISO 2631-1 Wk as a cascade of the four sections (tf2ss of each)."""
    w1, w2, w3, w4, w5, w6 = (2 * np.pi * f for f in (0.4, 100.0, 12.5, 12.5, 2.37, 3.35))
    q12, q4, q56 = 1 / math.sqrt(2), 0.63, 0.91
    sections = [([1, 0, 0], [1, w1 / q12, w1**2]),                  # high-pass
                ([w2**2], [1, w2 / q12, w2**2]),                     # low-pass
                ([w4**2 / w3, w4**2], [1, w4 / q4, w4**2]),          # transition
                ([1, w5 / q56, w5**2], [1, w6 / q56, w6**2])]        # upward step
    sys = None
    for num, den in sections:
        s = signal.tf2ss(num, den)
        sys = s if sys is None else series(sys, s)
    return sys


def series(s1, s2):
    """s2 after s1 (state space)."""
    A1, B1, C1, D1 = s1
    A2, B2, C2, D2 = s2
    n1, n2 = A1.shape[0], A2.shape[0]
    return (np.block([[A1, np.zeros((n1, n2))], [B2 @ C1, A2]]),
            np.vstack([B1, B2 @ D1]), np.hstack([D2 @ C1, C2]), D2 @ D1)


def twin_with_wk():
    """Twin car plus Wk driven by its body acceleration: outputs are the seven
    common ones then acc_wk."""
    A, B, C, D = twin_abs()
    Aw, Bw, Cw, Dw = wk_scipy()
    nw = Aw.shape[0]
    Aa = np.block([[A, np.zeros((5, nw))], [Bw @ C[:1], Aw]])
    Ba = np.vstack([B, Bw @ D[:1]])
    Ca = np.block([[C, np.zeros((7, nw))], [Dw @ C[:1], Cw]])
    Da = np.vstack([D, Dw @ D[:1]])
    return Aa, Ba, Ca, Da


def zoh_simulate(A, B, C, D, u, dt):
    """Exact ZOH response from rest: y_k = C x_k + D u_k, k = 0..n-1."""
    sysd = signal.cont2discrete((A, B, C, D), dt, method="zoh")
    _, y, x = signal.dlsim(sysd[:4] + (dt,), np.asarray(u, float).reshape(-1, 1))
    return np.atleast_2d(y), np.atleast_2d(x)


def zoh_final_state(A, B, u, dt):
    """Exact x_n with u held over each sample, from scipy.linalg.expm."""
    n, m = A.shape[0], B.shape[1]
    E = linalg.expm(np.block([[A, B], [np.zeros((m, n + m))]]) * dt)
    Ad, Bd = E[:n, :n], E[:n, n:]
    x = np.zeros(n)
    for uk in np.asarray(u, float).reshape(-1, m):
        x = Ad @ x + Bd @ uk
    return x


def rms(v):
    return float(np.sqrt(np.mean(np.asarray(v, float) ** 2)))


# =================================================== random road closed forms


def stationary_sample(A, B, q, seed):
    """The documented stationary start for a white road velocity (f0 = 0):
    ``x0 = sqrtm(P) xi`` with ``A P + P A' + q T T' = 0``, ``T = -A^{-1} B`` and
    ``xi`` the normals 1..n of ``default_rng(SeedSequence(seed).spawn(1)[0])``
    (``q``: the road velocity's intensity, sigma^2 W)."""
    n = A.shape[0]
    T = -np.linalg.solve(A, B)
    P = linalg.solve_continuous_lyapunov(A, -q * T @ T.T)
    xi = np.random.default_rng(np.random.SeedSequence(int(seed)).spawn(1)[0]).standard_normal(1 + n)
    return np.real(linalg.sqrtm(0.5 * (P + P.T))) @ xi[1:]


# ===================================================== the LQ limit, by scipy


def active_quarter_car(ms, mu, kt, wk):
    """The fully active quarter car from its free-body diagrams, z = (xu - xs, vs,
    xo - xu, vu), then (``wk``) the Wk cascade of :func:`wk_scipy` driven by the body
    acceleration u / ms: ``z' = A z + B u + G w`` (w the road velocity) and the
    output rows ``{name: (c, d)}``, y = c z + d u, of acc, acc_wk, dtl and sws."""
    Aw, Bw, Cw, Dw = wk_scipy() if wk else (np.zeros((0, 0)), np.zeros((0, 1)),
                                             np.zeros((1, 0)), np.zeros((1, 1)))
    assert np.allclose(Dw, 0)  # strictly proper: acc_wk has no feedthrough
    nw = Aw.shape[0]
    A = np.zeros((4 + nw, 4 + nw))
    A[0, 1], A[0, 3], A[2, 3], A[3, 2] = -1.0, 1.0, -1.0, kt / mu
    A[4:, 4:] = Aw
    B = np.zeros((4 + nw, 1))
    B[1, 0], B[3, 0] = 1 / ms, -1 / mu
    B[4:, 0] = Bw[:, 0] / ms
    G = np.zeros((4 + nw, 1))
    G[2, 0] = 1.0
    e = np.eye(4 + nw)
    rows = {"acc": (np.zeros(4 + nw), 1 / ms), "dtl": (kt * e[2], 0.0), "sws": (e[0], 0.0)}
    if wk:
        rows["acc_wk"] = (np.r_[np.zeros(4), Cw[0]], 0.0)
    return A, B, G, rows


def lq_limit(ms, mu, kt, q, reference, w, measure, sws_max=None, acc_max=None, eps=None,
             starts=((0.0, 0.0, -4.0),)):
    """The LQ limit of the passive-normalised cost, independently: the mean squares
    from ``scipy.linalg.solve_continuous_are`` and ``solve_continuous_lyapunov``, and
    SLSQP from each of ``starts`` on the log10 weights of DTL and SWS (the weight of
    ACC 1) and, in the Wk case with ``acc_max``, of the unweighted acceleration (else
    held at ``eps``), under ``log(sws_rms / sws_max) <= 0`` and ``log(acc_rms /
    acc_max) <= 0``. ``reference``: the RMS values J is normalised by; ``w``: (acc,
    dtl, sws) weights; ``q``: the road velocity's intensity. Returns the lowest
    feasible J (limits met to 1e-9) and its log10 weights.
    """
    from scipy import optimize
    wk = measure == "acc_wk"
    A, B, G, rows = active_quarter_car(ms, mu, kt, wk)
    names = [measure, "dtl", "sws"] + (["acc"] if wk else [])
    scale = [reference[f"{measure}_rms"], reference["dtl_rms"], reference["sws_rms"]] + (
        [reference["acc_wk_rms"]] if wk else [])
    C = np.array([rows[o][0] / s for o, s in zip(names, scale)])
    d = np.array([rows[o][1] / s for o, s in zip(names, scale)])
    free_e = wk and eps is None
    cache = {}

    def mean_squares(theta):
        key = tuple(theta)
        if key not in cache:
            rho = np.r_[1.0, 10.0 ** np.asarray(theta, float)]
            if wk and not free_e:
                rho = np.r_[rho, eps]
            Q, S = (C.T * rho) @ C, C.T @ (rho * d)
            R = np.array([[rho @ d ** 2]])
            try:
                X = linalg.solve_continuous_are(A, B, Q, R, s=S[:, None])
                K = np.linalg.solve(R, B.T @ X + S[None, :])
                P = linalg.solve_continuous_lyapunov(A - B @ K, -q * G @ G.T)
                Ch = C - d[:, None] * K
                n = np.einsum("in,nm,im->i", Ch, P, Ch)
                cache[key] = n if (n > 0).all() else None
            except (ValueError, np.linalg.LinAlgError):
                cache[key] = None
        return cache[key]
    J = lambda t: 1e3 if mean_squares(t) is None else float(np.asarray(w) @
                                                              np.sqrt(mean_squares(t)[:3]))
    cons = []
    for i, top, r in ((2, sws_max, reference["sws_rms"]), (3, acc_max, reference["acc_wk_rms"])):
        if top is not None and (i == 2 or free_e):
            b = (top / r) ** 2
            cons.append({"type": "ineq", "fun": lambda t, i=i, b=b: -1e3 if mean_squares(t)
                         is None else -math.log(mean_squares(t)[i] / b)})
    nv = 3 if free_e else 2
    best = (math.inf, None)
    for x0 in starts:
        res = optimize.minimize(J, np.asarray(x0[:nv], float), method="SLSQP",
                                bounds=[(-8, 8), (-8, 8), (-12, 4)][:nv], constraints=cons,
                                options={"ftol": 1e-15, "maxiter": 400, "eps": 1e-6})
        if max([-c["fun"](res.x) for c in cons] + [0.0]) <= 1e-9 and res.fun < best[0]:
            best = (float(res.fun), res.x)
    return best
