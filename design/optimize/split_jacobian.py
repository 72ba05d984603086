r"""An IPOPT NLP whose constraint Jacobian is formed in two parts, for the constrained shooting NLP.

CasADi forms a Jacobian with one-directional graph colouring: forward
sweeps, one per group of columns that share no row, or reverse sweeps, one
per group of rows that share no column. The multiple-shooting gaps
:math:`X_{k+1} - F(X_k, U_k, p)` are banded in the node states and dense in
the few design variables: about :math:`4 + 2 n_x` forward colours. A
constraint on a criterion of the whole horizon (e.g. ``sws_rms <= 0.02``)
adds a row that reads every node state and the design, so no two columns may
share a colour any more and every decision variable costs its own forward
sweep through the horizon; reverse sweeps do not help either, the design
columns being dense. On the twin-accumulator NLP of ``studies/optimize_random.py``
(N = 20) one Jacobian took 8.0 s that way against 0.58 s for the gaps alone
(forward) and 0.30 s for the constraint row alone (one reverse sweep).

:func:`split_jacobian_nlp` therefore gives IPOPT the same NLP with a
Jacobian assembled from the two parts, each in its own mode (a CasADi
``custom_jacobian``). Only first derivatives are provided, so it serves
IPOPT's limited-memory Hessian. IPOPT's Jacobian of the returned Function
evaluates the custom one once (all directions in one batch, ``max_num_dir``):
in batches of CasADi's default 64 directions it was evaluated once per batch
(twice on that NLP, 5 times in a wrapper that counts the calls).
"""
import casadi as ca

__all__ = ["split_jacobian_nlp"]


def split_jacobian_nlp(z, f, g_forward, g_reverse):
    """The NLP ``min f(z) s.t. g(z) = [g_forward; g_reverse]`` as a CasADi Function.

    Parameters
    ----------
    z : casadi.MX
        The decision variables (symbols, or a concatenation of symbols).
    f : casadi.MX
        The objective.
    g_forward : casadi.MX
        Constraint rows whose Jacobian CasADi forms well alone (e.g. the
        shooting gaps).
    g_reverse : casadi.MX
        A few rows dense in ``z`` (e.g. constraints on criteria of the whole
        horizon), differentiated alone (CasADi picks reverse sweeps).

    Returns
    -------
    casadi.Function
        Inputs ``x`` (``z``) and ``p`` (empty), outputs ``f`` and ``g``; for
        ``casadi.nlpsol(name, "ipopt", nlp, opts)`` with
        ``ipopt.hessian_approximation = "limited-memory"``.
    """
    nz, ng = z.numel(), g_forward.numel() + g_reverse.numel()
    x = ca.MX.sym("x", nz)
    rows = ca.Function("g_rows", [z], [ca.vertcat(g_forward, g_reverse)])
    parts = ca.Function("g_rows_jacobian", [z], [ca.vertcat(ca.jacobian(g_forward, z),
                                                            ca.jacobian(g_reverse, z))])
    jac = ca.Function("jac_g_split", [x, ca.MX.sym("g", ng)], [parts(x)])
    g = ca.Function("g_split", [x], [rows(x)],
                    {"custom_jacobian": jac, "jac_penalty": 0, "never_inline": True,
                     "enable_forward": False, "enable_reverse": False, "enable_fd": False})
    obj = ca.Function("f", [z], [f])
    # IPOPT's constraint Jacobian is this Function's, formed by forward directions (up
    # to one per variable, the dense rows colouring apart every column), each batch of
    # max_num_dir (64 by default) evaluating the custom Jacobian anew: one batch for all
    return ca.Function("nlp", [x, ca.MX.sym("p", 0)], [obj(x), g(x)], ["x", "p"], ["f", "g"],
                       {"max_num_dir": max(64, nz)})
