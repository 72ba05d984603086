r"""Numeric fast path for models whose state equation is linear.

For such a model a fixed-step scheme (:mod:`design.evaluate.integrators`) is a linear
one-sample map, :math:`x_{k+1} = \Phi(p) x_k + \Gamma(p) u_k + \Gamma_1(p)\,\Delta u_k`,
with :math:`\Phi, \Gamma, \Gamma_1` the Jacobians of the scheme (exactly as the
symbolic shooting block computes them) and :math:`\Delta u_k` the change of
the input over the sample (0 for a held input, :mod:`models.road`).

An input linear between its samples, :math:`\Delta u_k = u_{k+1} - u_k`, costs
nothing extra: in the shifted state :math:`\xi_k = x_k - G u_k`,
:math:`G = \Gamma_1 L` (:math:`L` selects the linear inputs),

.. math::

    \xi_{k+1} = \Phi\,\xi_k + (\Gamma + \Phi G - G)\,u_k, \qquad
    y_k = h(\xi_k + G u_k, u_k),

the recursion of a held input with other coefficients (for a held input
:math:`G = 0`, :math:`\xi = x`); the kernel starts from
:math:`\xi_0 = x_0 - G u_0` and returns :math:`x_n = \xi_n + G u_n`.
:class:`LinearMap` splits every entry of the recursion's matrices and of
the outputs into three kinds:

* zero: left out;
* constant (does not depend on ``p``, e.g. the whole ISO 2631-1 :math:`W_k`
  block, driven by the body acceleration only): written into the C source;
* per design: one row of the coefficient matrix, computed once per design by
  a CasADi Function mapped over the parameter columns.

Outputs must be linear in ``(x, u)`` or a product of two linear forms (the
actuator power :math:`F_a (\dot x_s - \dot x_u)`); anything else is refused
and the caller keeps the symbolic path.

:class:`Kernel` generates a C recursion specialised to that structure and to
the criteria a request needs (``sum w y^2``, ``sum w y``, ``max w |y|`` per
output, the lift-off count), compiles it once per process
(:func:`design.evaluate.jit.compile_library`), and runs ``LANES`` designs in lockstep
(designs in the inner loop, so the compiler vectorises across them); groups of
designs are split over threads (ctypes releases the GIL). ``run1`` advances
one design and can write the output history; there the sums of one pattern (the
same inputs in the same order, e.g. a half car's dense body-and-wheel rows), and the
per-design starts of the sums that share one (a weighting filter's rows, which
read every body state, :func:`side_by_side`), are computed side by side,
:data:`GROUP` at a time, from a copy of their coefficients made once per call, in a
loop the compiler vectorises, and so are the accumulators of one kind: each row's
operations are those of the row alone. Every sum is written left to
right, the terms of coefficient +-1 first, then the inputs (they do not wait
for the state), with each product fused into it (C99 ``fma``, one rounding), so one
design alone and the same design in a batch give the same bits, whatever the
compiler would contract; on a machine without a fused multiply-add
instruction the unfused form is used.

The spectral radius of :math:`\Phi` per design (:meth:`LinearMap.spectral_radius`)
uses the block-triangular structure: the eigenvalues are those of the
diagonal blocks (strongly connected components of the sparsity pattern);
constant blocks are solved once.
"""

import ctypes
import functools
import os
import threading
from concurrent.futures import ThreadPoolExecutor

import casadi as ca
import numpy as np

from design.evaluate.integrators import one_sample_map
from design.evaluate.jit import compile_library

__all__ = ["LinearMap", "Kernel", "NotSupported", "LANES", "GROUP", "STABILITY_TOL",
           "side_by_side"]

LANES = 4
"""Designs advanced in lockstep by the batched kernel (one 256-bit vector of doubles).

Four, not eight: the lanes' coefficients (``8 nc LANES`` bytes) must stay in the
level-1 cache; at eight lanes a half car's (392 coefficients, 25 KB) did not, and its
batch ran slower per design than one design alone (``studies/benchmark.py``)."""

GROUP = 4
"""Sums of one pattern that one design's kernel computes side by side (a vector)."""

STABILITY_TOL = 1e-9
"""A map is unstable when its spectral radius exceeds ``1 + STABILITY_TOL``."""


class NotSupported(ValueError):
    """The model's structure has no fast path (the symbolic path applies)."""


def _classify(e, p):
    """``("zero", 0)``, ``("const", value)`` or ``("var", expr)`` for a scalar SX."""
    if e.is_zero():
        return "zero", 0.0
    if not ca.depends_on(e, p):
        v = float(ca.Function("v", [], [e])()["o0"])
        if not np.isfinite(v):
            raise NotSupported(f"a constant coefficient is {v}")
        return ("zero", 0.0) if v == 0.0 else ("const", v)
    return "var", e


def _fill(entries, C):
    """The matrices ``(k, rows, columns)`` of the classified ``entries`` (rows of
    ``(kind, value)``) for the coefficient columns ``C`` ``(nc, k)``."""
    out = np.zeros((C.shape[1], len(entries), len(entries[0])))
    for i, row in enumerate(entries):
        for j, (kind, v) in enumerate(row):
            if kind == "const":
                out[:, i, j] = v
            elif kind == "var":
                out[:, i, j] = C[v]
    return out


class LinearMap:
    """The one-sample map and the outputs of a linear model, split by kind.

    Parameters
    ----------
    model : models.Model
        ``model.is_linear`` must hold.
    dt : float
    method : {"rk4", "euler"}
    M : int
    linear : sequence of bool, optional
        Per input: linear between its samples (True) or held (False, the
        default for every input); module docstring.

    Attributes
    ----------
    coef : casadi.Function
        ``p -> c``: the per-design coefficients (a column).
    outputs_supported : bool
        False when an output is neither linear nor a product of linear forms
        (then only :meth:`spectral_radius` is available).
    """

    def __init__(self, model, dt, method="rk4", M=1, linear=None):
        m = model
        nx, nu = m.nx, m.nu
        self.nx, self.nu, self.ny = nx, nu, m.ny
        self.linear = (False,) * nu if linear is None else tuple(bool(v) for v in linear)
        if len(self.linear) != nu:
            raise ValueError(f"linear has {len(self.linear)} entries; give one per input "
                             f"({nu})")
        x, u = ca.SX.sym("x", nx), ca.SX.sym("u", nu)
        p = ca.SX.sym("p", len(m.parameters))
        z, zero = ca.vertcat(x, u), ca.DM.zeros(nx + nu)
        Phi, Gam, Gam1 = one_sample_map(m, dt, method, M)(p)
        G = ca.horzcat(*[Gam1[:, j] if self.linear[j] else ca.SX.zeros(nx, 1)
                         for j in range(nu)])
        Gam = Gam + ca.mtimes(Phi, G) - G   # the shifted state's input map
        self._var = []                      # per-design expressions
        self.phi = [[self._entry(Phi[i, j], p) for j in range(nx)] for i in range(nx)]
        self.gamma = [[self._entry(Gam[i, j], p) for j in range(nu)] for i in range(nx)]
        self.shift = [[self._entry(G[i, j], p) for j in range(nu)] for i in range(nx)]
        self.shifted = any(kind != "zero" for row in self.shift for kind, _ in row)
        # the shift's constant entries, and the (row, column, coefficient) of the others
        self._shift_const = _fill(self.shift, np.zeros((len(self._var), 1)))[0]
        self._shift_var = tuple(np.array(t, int) for t in zip(*[
            (i, j, v) for i, row in enumerate(self.shift) for j, (kind, v) in enumerate(row)
            if kind == "var"])) or None
        self.outputs_supported = True
        self.y = []     # per output: ("lin", offset, row) or ("mul", a, b, sign)
        y = m.f(x + ca.mtimes(G, u), u, p)[1]   # of the shifted state x - G u
        try:
            for j in range(m.ny):
                self.y.append(self._output(y[j], z, zero, p))
            self.tyre_rows = [m.output_index(t) for t in m.tyres]  # of self.load
            load = None if m.load is None else ca.vec(ca.SX(m.static_load(p)))
            self.load = None if load is None else [self._entry(load[i], p)
                                                   for i in range(load.numel())]
        except NotSupported:
            self.outputs_supported = False
        self.nc = len(self._var)
        self.coef = ca.Function("coef", [p], [ca.vertcat(*self._var) if self._var
                                              else ca.SX.zeros(0, 1)], ["p"], ["c"])
        self._maps = {}
        self._blocks = self._diagonal_blocks()
        self._const_rho = None

    def _entry(self, e, p):
        kind, v = _classify(e, p)
        if kind == "var":
            self._var.append(v)
            return "var", len(self._var) - 1
        return kind, v

    def _linear(self, e, z, zero, p):
        """``(offset, row)`` of an affine scalar, or NotSupported."""
        J = ca.jacobian(e, z)
        if ca.depends_on(J, z):
            raise NotSupported("output not affine")
        J = ca.substitute(J, z, zero)
        return (self._entry(ca.substitute(e, z, zero), p),
                [self._entry(J[0, i], p) for i in range(z.numel())])

    def _output(self, e, z, zero, p):
        if not ca.depends_on(ca.jacobian(e, z), z):
            return ("lin",) + self._linear(e, z, zero, p)
        sign = 1.0
        while e.is_op(ca.OP_NEG):
            e, sign = e.dep(0), -sign
        if e.is_op(ca.OP_MUL):
            return ("mul", self._linear(e.dep(0), z, zero, p), self._linear(e.dep(1), z, zero, p),
                    sign)
        raise NotSupported("output neither affine nor a product of affine forms")

    # ---- numeric use ----
    def coefficients(self, P):
        """Coefficient matrix ``(nc, k)`` of the designs ``P`` ``(k, n_p)``."""
        k = P.shape[0]
        if k not in self._maps:
            if len(self._maps) > 16:
                self._maps.clear()
            self._maps[k] = self.coef.map(k)
        return np.array(self._maps[k](P.T).full()).reshape(self.nc, k)

    def matrices(self, C):
        """``Phi`` ``(k, nx, nx)``, ``Gamma`` and ``G`` ``(k, nx, nu)`` of the
        recursion (of the shifted state, module docstring) from coefficient
        columns ``C`` ``(nc, k)``.

        Parameters
        ----------
        C : numpy.ndarray, shape (nc, k)
            Per-design coefficients, one column per design (as from
            :meth:`coefficients`).

        Returns
        -------
        Phi : numpy.ndarray, shape (k, nx, nx)
            One-sample state transition matrix of each design.
        Gamma : numpy.ndarray, shape (k, nx, nu)
            One-sample input matrix of each design (of the shifted state).
        G : numpy.ndarray, shape (k, nx, nu)
            The shift ``x = xi + G u`` (0 for held inputs).
        """
        return (_fill(self.phi, C), _fill(self.gamma, C), _fill(self.shift, C))

    def shifts(self, C):
        """The shift ``G`` ``(k, nx, nu)`` of each design (:meth:`matrices`), or None
        when every input is held.

        Parameters
        ----------
        C : numpy.ndarray, shape (nc, k)
            Per-design coefficients (:meth:`coefficients`).
        """
        if not self.shifted:
            return None
        G = np.repeat(self._shift_const[None], C.shape[1], axis=0)
        if self._shift_var is not None:
            i, j, v = self._shift_var
            G[:, i, j] = C[v].T
        return G

    def _diagonal_blocks(self):
        """Diagonal blocks of ``Phi`` (strongly connected components of its pattern)."""
        n = self.nx
        S = np.array([[kind != "zero" for kind, _ in row] for row in self.phi])
        S |= np.eye(n, dtype=bool)
        R = S.copy()
        for _ in range(int(np.ceil(np.log2(max(n, 2)))) + 1):   # transitive closure
            R = R | ((R.astype(int) @ R.astype(int)) > 0)
        seen, blocks = set(), []
        for i in range(n):
            if i not in seen:
                comp = [j for j in range(n) if R[i, j] and R[j, i]]
                seen.update(comp)
                const = all(self.phi[a][b][0] != "var" for a in comp for b in comp)
                blocks.append((comp, const))
        return blocks

    @functools.cached_property
    def _var_blocks(self):
        """Per diagonal block with per-design entries: its constant entries and the
        (row, column, coefficient) indices of the others."""
        out = []
        for comp, const in self._blocks:
            if const:
                continue
            base, var = np.zeros((len(comp), len(comp))), []
            for a, i in enumerate(comp):
                for b, j in enumerate(comp):
                    kind, v = self.phi[i][j]
                    if kind == "const":
                        base[a, b] = v
                    elif kind == "var":
                        var.append((a, b, v))
            out.append((base, tuple(np.array(t, int) for t in zip(*var))))
        return out

    def spectral_radius(self, C):
        """Spectral radius of ``Phi`` per design, ``(k,)``, from coefficients ``C``."""
        k = C.shape[1]
        if self._const_rho is None:     # the constant blocks, once
            Phi = self.matrices(np.zeros((self.nc, 1)))[0][0]
            self._const_rho = max([np.max(np.abs(np.linalg.eigvals(Phi[np.ix_(c, c)])))
                                   for c, const in self._blocks if const] or [0.0])
        rho = np.full(k, self._const_rho)
        for base, (ai, bi, vi) in self._var_blocks if k else ():
            B = np.repeat(base[None], k, axis=0)
            B[:, ai, bi] = C[vi].T
            ok = np.all(np.isfinite(B), axis=(1, 2))
            r = np.full(k, np.inf)
            if ok.any():
                r[ok] = np.max(np.abs(np.linalg.eigvals(B[ok])), axis=1)
            rho = np.maximum(rho, r)
        return rho


# ------------------------------------------------------------------ C kernel

FMA_MACRO = """/* every multiply-add fused, written out (FMA(a, b, s) = a b + s rounded once), so
   that the sums do not depend on what the compiler contracts; where the machine
   has no fused multiply-add instruction, fma() would be a slow library call, and
   the unfused form is used (the last bits then differ) */
#ifdef FP_FAST_FMA
#define FMA(a, b, s) fma(a, b, s)
#else
#define FMA(a, b, s) ((a) * (b) + (s))
#endif
"""
"""The fused multiply-add of the generated code (C99 ``fma`` where it is fast)."""


def _lit(v):
    return repr(float(v))


def _unit(kind, v):
    """A coefficient of +-1, written as an addition."""
    return kind == "const" and abs(v) == 1.0


def _position(zn):
    """The place of an input (``u``) or a state (``x``) in the order of a sum's terms."""
    return (zn[0] == "x", int(zn[1:]))


def side_by_side(rows):
    """The sums of one design that the kernel computes side by side, :data:`GROUP` at a time.

    A group is either the rows of one term pattern, or the rows whose sums start with
    per-design terms (the coupling of a filter to the body) over one set of inputs and
    states: their common start, each row's missing terms given a coefficient of zero,
    is computed side by side and each row goes on from its own running sum. A zero
    term ``FMA(0, z, s)`` returns ``s`` exactly, and every row keeps its own terms in
    their order, so the bits are those of each row alone.

    Parameters
    ----------
    rows : sequence of (str, list, tuple)
        ``(target, terms, offset)``: the terms ``((kind, value), name)`` of each sum in
        the kernel's order (coefficients of +-1, then inputs, then states).

    Returns
    -------
    list of (list, tuple, list)
        Per group ``(head, offset, members)``: the terms of the sum computed side by side,
        its offset, and per row ``(target, coefficients, tail)``: the coefficients of the
        head's non-unit terms (the offset first), and the terms that follow.
    """
    out, patterns = [], {}
    for r in rows:
        key = (r[0][0], r[2][0] != "zero", tuple(
            (zn, ("+" if v > 0 else "-") if _unit(kind, v) else "*") for (kind, v), zn in r[1]))
        patterns.setdefault(key, []).append(r)
    taken = set()
    for members in patterns.values():
        if len(members) >= GROUP:
            out.append((members[0][1], members[0][2], [
                (r[0], [r[2]] * (r[2][0] != "zero")
                 + [kv for kv, _ in r[1] if not _unit(*kv)], []) for r in members]))
            taken.update(r[0] for r in members)
    for kind in ("x", "y"):   # states, outputs: the rows that start with per-design terms
        heads = []
        for r in rows:
            n = next((i for i, (kv, _) in enumerate(r[1]) if kv[0] != "var"), len(r[1]))
            names = [zn for _, zn in r[1][:n]]
            if (r[0][0] == kind and r[0] not in taken and r[2][0] == "zero" and n >= 2
                    and names == sorted(names, key=_position)):
                heads.append((r, n, set(names)))
        union = set().union(*[h for _, _, h in heads])
        heads = [h for h in heads if 2 * len(h[2]) >= len(union)]
        if len(heads) < GROUP:
            continue
        union = sorted(set().union(*[h for _, _, h in heads]), key=_position)
        out.append(([(("var", 0), zn) for zn in union], ("zero", 0.0), [
            (r[0], [dict((zn, kv) for kv, zn in r[1][:n]).get(zn, ("const", 0.0))
                    for zn in union], r[1][n:]) for r, n, _ in heads]))
    return out


class Kernel:
    """A compiled recursion for one :class:`LinearMap` and one request.

    Parameters
    ----------
    lmap : LinearMap
    stats : sequence of (int, str)
        ``(output index, kind)`` with kind ``"sq"``, ``"sum"`` or ``"max"``:
        the accumulators to keep, in this order.
    lift : sequence of int
        Output index of each tyre's ``dtl`` whose lift-off count is wanted
        (:attr:`models.Model.tyres`; empty: none).
    history : bool
        ``run1`` can write every output at every sample.
    """

    def __init__(self, lmap, stats, lift=(), history=False):
        self.lmap, self.stats, self.lift, self.history = lmap, tuple(stats), tuple(lift), history
        self.na = len(self.stats) + len(self.lift)
        src = self.source()
        lib = compile_library(src, what="the linear fast path's kernel")
        vp, ci = ctypes.c_void_p, ctypes.c_int
        self._run1 = lib.run1
        self._run1.argtypes = [ci, vp, vp, vp, vp, vp, vp]
        self._batch = lib.batch
        self._batch.argtypes = [ci, ci, vp, vp, vp, vp, vp]
        self._run1.restype = self._batch.restype = None

    # ---- code generation ----
    def _body(self, L, history):
        """``(setup, lines, after)``: statements before the sample loop, in it and after it."""
        lm = self.lmap
        nx, nu = lm.nx, lm.nu
        zname = [f"x{i}" for i in range(nx)] + [f"u{i}" for i in range(nu)]

        def coef(kind, v):
            return _lit(v) if kind == "const" else f"c[{v * L}{' + d' if L > 1 else ''}]"

        unit = _unit

        def ordered(terms):
            # the terms of coefficient +-1 first (each then a free start of the sum),
            # then the inputs (they do not wait for the state: a shorter chain)
            terms = list(terms)
            terms = ([t for t in terms if unit(*t[0])]
                     + [t for t in terms[nx:] if not unit(*t[0])]
                     + [t for t in terms[:nx] if not unit(*t[0])])
            return [t for t in terms if t[0][0] != "zero"]

        def chain(terms, offset, c_of, acc=None):
            # left to right, every product fused into the running sum: FMA(c, z, s),
            # from the running sum acc (None: the first term starts it)
            if offset[0] != "zero":
                acc = c_of(0, offset)
            t = offset[0] != "zero"
            for (kind, v), zn in terms:
                if unit(kind, v):
                    term = zn if v > 0 else f"-{zn}"
                    acc = term if acc is None else f"({acc} {'+' if v > 0 else '-'} {zn})"
                else:
                    c_ = c_of(t, (kind, v))
                    t += 1
                    acc = f"{c_} * {zn}" if acc is None else f"FMA({c_}, {zn}, {acc})"
            return "0.0" if acc is None else acc

        def dot(terms, offset=("zero", 0.0)):
            return chain(ordered(terms), offset, lambda t, kv: coef(*kv))

        # rows (targets) of one sum each: (target, terms in order, offset)
        rows = []
        wanted = sorted({j for j, _ in self.stats} | set(self.lift) |
                        (set(range(lm.ny)) if history else set()))
        products = []
        for j in wanted:
            out = lm.y[j]
            if out[0] == "lin":
                rows.append((f"y{j}", ordered(zip(out[2], zname)), out[1]))
            else:
                (oa, ra), (ob, rb), sign = out[1:]
                products.append(f"const double y{j} = {'-' if sign < 0 else ''}"
                                f"({dot(zip(ra, zname), oa)}) * ({dot(zip(rb, zname), ob)});")
        for i in range(nx):
            rows.append((f"x[{i * L}{' + d' if L > 1 else ''}]", ordered(
                list(zip(lm.phi[i], zname[:nx])) + list(zip(lm.gamma[i], zname[nx:]))),
                ("zero", 0.0)))
        setup, sums = [], {}
        if L == 1:  # one design: sums of one (leading) pattern side by side (module docstring)
            for g, (head, offset, members) in enumerate(side_by_side(rows)):
                width = -(-len(members) // GROUP) * GROUP
                cs = [m[1] for m in members] + [[("const", 0.0)] * len(members[0][1])] * (
                    width - len(members))
                setup.append(f"double g{g}[{len(cs[0]) * width}], s{g}[{width}];")
                setup += [f"g{g}[{t * width + i}] = {coef(*row[t])};"
                          for t in range(len(cs[0])) for i, row in enumerate(cs)]
                expr = chain(head, offset, lambda t, kv, g=g, w=width: f"g{g}[{t * w} + r]")
                sums[members[0][0]] = (
                    f"for (int r = 0; r < {width}; ++r) s{g}[r] = {expr};",
                    [(target, chain(tail, ("zero", 0.0), lambda t, kv: coef(*kv), f"s{g}[{i}]"))
                     for i, (target, _, tail) in enumerate(members)])
                for target, _, _ in members[1:]:
                    sums[target] = None
        lines = [f"const double x{i} = x[{i * L}{' + d' if L > 1 else ''}];" for i in range(nx)]

        def emit(r, declare):
            if r[0] in sums:
                if sums[r[0]] is not None:
                    loop, targets = sums[r[0]]
                    lines.append(loop)
                    lines.extend(f"{'const double ' if declare else ''}{t} = {v};"
                                 for t, v in targets)
            else:
                lines.append(f"{'const double ' if declare else ''}{r[0]} = "
                             f"{chain(r[1], r[2], lambda t, kv: coef(*kv))};")
        for r in rows[:len(rows) - nx]:
            emit(r, True)
        lines += products
        lane = " + d" if L > 1 else ""
        step = {"sq": "{q} = FMA(wk, {y} * {y}, {q});", "sum": "{q} = FMA(wk, {y}, {q});",
                "max": "{{ const double t = fabs({y}) * wk; {q} = t > {q} ? t : {q}; }}"}
        after = []
        if L == 1:  # one design: the accumulators of one kind side by side, in locals
            kinds = {}
            for a, (j, kind) in enumerate(self.stats):
                kinds.setdefault(kind, []).append((a, j))
            values = {}
            for kind, slots in kinds.items():
                width = -(-len(slots) // GROUP) * GROUP
                js = tuple(j for _, j in slots)
                if js not in values:
                    values[js] = f"v{len(values)}"
                    lines.append(f"const double {values[js]}[{width}] = {{"
                                 + ", ".join([f"y{j}" for j in js] + ["0.0"] * (width - len(js)))
                                 + "};")
                q = f"q_{kind}"
                setup.append(f"double {q}[{width}];")
                setup += [f"{q}[{i}] = {f'a[{a}]' if i < len(slots) else '0.0'};"
                          for i, a in enumerate([a for a, _ in slots]
                                                + [None] * (width - len(slots)))]
                lines.append(f"for (int r = 0; r < {width}; ++r) "
                             + step[kind].format(q=f"{q}[r]", y=f"{values[js]}[r]"))
                after += [f"a[{a}] = {q}[{i}];" for i, (a, _) in enumerate(slots)]
        else:
            for a, (j, kind) in enumerate(self.stats):
                lines.append(step[kind].format(q=f"a[{a * L}{lane}]", y=f"y{j}"))
        for i, j in enumerate(self.lift):   # each tyre against its own static load
            acc = f"a[{(len(self.stats) + i) * L}{lane}]"
            load = lm.load[lm.tyre_rows.index(j)]
            lines.append(f"{acc} += (y{j} <= -({coef(*load)})) ? wk : 0.0;")
        if history:
            lines.append("if (y) {")
            lines += [f"    y[(long)k * {lm.ny} + {j}] = y{j};" for j in range(lm.ny)]
            lines.append("}")
        for r in rows[len(rows) - nx:]:
            emit(r, False)
        return setup, lines, after

    def _function(self, name, L, history):
        nu = self.lmap.nu
        setup, body, after = self._body(L, history)
        setup, body, after = ("\n    ".join(setup), "\n            ".join(body),
                              "\n    ".join(after))
        # u is (2 nu, n), the inputs then their changes: the shifted recursion reads u alone
        ins = " ".join(f"const double u{i} = u[(long){i} * n + k];" for i in range(nu))
        loop = (f"for (int d = 0; d < {L}; ++d) {{\n            {body}\n        }}"
                if L > 1 else f"{{\n            {body}\n        }}")
        return f"""
{"" if name == "run1" else "static "}void {name}(int n, const double *restrict u, const double *restrict w,
        const double *restrict c, double *restrict x, double *restrict a, double *restrict y)
{{
    {setup}
    for (int k = 0; k < n; ++k) {{
        const double wk = w[k];
        {ins}
        {loop}
    }}
    {after}
}}
"""

    def source(self):
        """The C source of ``run1`` (one design) and ``batch`` (groups of ``LANES``)."""
        lm = self.lmap
        return ("/* generated by design.evaluate.linear_kernel: x+ = Phi x + Gamma u (the "
                "shifted state), criteria accumulators */\n"
                "#include <math.h>\n#include <stddef.h>\n" + FMA_MACRO
                + self._function("run1", 1, self.history)
                + self._function("lanes", LANES, False)
                + f"""
void batch(int groups, int n, const double *u, const double *w, const double *c,
           double *x, double *a)
{{
    for (int g = 0; g < groups; ++g)
        lanes(n, u, w, c + (long)g * {lm.nc * LANES}, x + (long)g * {lm.nx * LANES},
              a + (long)g * {self.na * LANES}, NULL);
}}
""")

    # ---- numeric use ----
    def run1(self, u, w, c, history=False, x0=None):
        """One design: ``u`` ``(2 nu, n)``, ``w`` ``(n,)``, ``c`` ``(nc,)``.

        Returns ``(x_final, accumulators[, y (n, ny)])``.

        Parameters
        ----------
        u : numpy.ndarray, shape (2 nu, n)
            Each input at the start of each sample, then its change over it
            (:mod:`models.road`; :meth:`design.evaluate.shooting.MultipleShooting.inputs`);
            float64 and C-contiguous, as it is passed to the C code without a copy.
        w : numpy.ndarray, shape (n,)
            Window weight of each sample; float64 and contiguous, as ``u``.
        c : array_like, shape (nc,)
            Coefficients of this design (a column of
            :meth:`LinearMap.coefficients`).
        history : bool
            Also return the outputs at every sample; the kernel must have
            been built with ``history=True`` (otherwise ``y`` is not written).
        x0 : array_like, shape (nx,), optional
            Initial state (default 0, at rest).

        Returns
        -------
        x_final : numpy.ndarray, shape (nx,)
            State after the ``n`` samples, from ``x0`` (default 0).
        accumulators : numpy.ndarray, shape (na,)
            The ``stats`` accumulators in their order, then the lift-off count
            of each tyre of ``lift`` (``sum w`` over samples with ``dtl <= -load``).
        y : numpy.ndarray, shape (n, ny)
            Outputs at every sample (only when ``history``).
        """
        lm = self.lmap
        check_inputs(u, w, lm.nu)
        G = lm.shifts(np.asarray(c, float).reshape(-1, 1))
        if G is None:
            return run_one(self._run1, u, w, c, lm.nx, self.na, lm.ny, history, x0)
        x0 = np.zeros(lm.nx) if x0 is None else np.asarray(x0, float).reshape(lm.nx)
        out = run_one(self._run1, u, w, c, lm.nx, self.na, lm.ny, history,
                      x0 - G[0] @ u[:lm.nu, 0])
        return (out[0] + G[0] @ _end_input(u, lm.nu),) + out[1:]

    def run_many(self, u, w, C, threads=2, X0=None):
        """Accumulators ``(na, k)`` of the designs with coefficients ``C`` ``(nc, k)``.

        Parameters
        ----------
        u, w : numpy.ndarray
            As for :meth:`run1`.
        C : numpy.ndarray, shape (nc, k)
            Coefficients, one column per design.
        threads : int
            Threads sharing the lane groups.
        X0 : array_like, shape (nx, k), optional
            Initial states, one column per design (default 0, at rest).
        """
        nc, k = C.shape
        check_inputs(u, w, self.lmap.nu)
        groups = -(-k // LANES)
        nx, G = self.lmap.nx, self.lmap.shifts(C)
        if G is not None:  # the shifted state, xi_0 = x_0 - G u_0
            X0 = (np.zeros((nx, k)) if X0 is None else np.asarray(X0, float).reshape(nx, k)
                  ) - (G @ u[:self.lmap.nu, 0]).T
        X = (np.zeros((groups, self.lmap.nx, LANES)) if X0 is None
             else in_lanes(np.asarray(X0, float).reshape(self.lmap.nx, k), groups))
        A = np.zeros((groups, self.na, LANES))
        run_in_lanes(self._batch, w.size, u, w, in_lanes(C, groups), X, A, threads)
        return A.transpose(1, 0, 2).reshape(self.na, groups * LANES)[:, :k]


def check_inputs(u, w, nu):
    """ValueError unless ``u`` is ``(2 nu, n)`` and ``w`` ``(n,)``, float64 and
    C-contiguous: what a compiled kernel reads without a copy or a bounds check.

    Parameters
    ----------
    u, w : numpy.ndarray
        Inputs and their changes, window weights.
    nu : int
        Inputs of the model.
    """
    ok = (isinstance(u, np.ndarray) and isinstance(w, np.ndarray) and u.dtype == np.float64
          and w.dtype == np.float64 and u.flags.c_contiguous and w.flags.c_contiguous
          and w.ndim == 1 and u.shape == (2 * nu, w.size))
    if not ok:
        raise ValueError(f"kernel inputs: u must be a C-contiguous float64 array of shape "
                         f"({2 * nu}, n) (each input, then its change over the sample) and w "
                         f"one of shape (n,); got u {getattr(u, 'shape', None)}, "
                         f"w {getattr(w, 'shape', None)}")


def _end_input(u, nu):
    """The input at the end of the last sample, ``u_{n-1} + du_{n-1}``, from rows ``(u, du)``."""
    return u[:nu, -1] + u[nu:, -1]


def in_lanes(M, groups):
    """The columns of ``M`` ``(rows, k)`` as ``(groups, rows, LANES)``, C-contiguous: one
    group of :data:`LANES` designs after another, the last group padded with copies of
    the last column."""
    rows, k = M.shape
    pad = groups * LANES - k
    if pad:
        M = np.concatenate([M, np.repeat(M[:, -1:], pad, axis=1)], axis=1)
    return np.ascontiguousarray(M.reshape(rows, groups, LANES).transpose(1, 0, 2))


def run_one(run1, u, w, c, nx, na, ny, history=False, x0=None):
    """Call a compiled ``run1(n, u, w, c, x, a, y)`` for one design:
    ``(x_final, accumulators[, y (n, ny)])``.

    Parameters
    ----------
    run1 : ctypes function
    u, w : numpy.ndarray
        Inputs and their changes ``(2 nu, n)`` and window weights ``(n,)``.
    c : array_like
        The design's coefficients (or parameters).
    nx, na, ny : int
        States, accumulators and outputs written (``ny`` only with ``history``).
    history : bool
    x0 : array_like, optional
        Initial state (default 0, at rest).
    """
    n = w.size
    x = np.zeros(nx) if x0 is None else np.array(x0, float).reshape(nx)
    a = np.zeros(max(na, 1))
    y = np.empty((n, ny)) if history else None
    c = np.ascontiguousarray(c, float)
    run1(n, u.ctypes.data, w.ctypes.data, c.ctypes.data, x.ctypes.data, a.ctypes.data,
         None if y is None else y.ctypes.data)
    a = a[:na]
    return (x, a, y) if history else (x, a)


def run_in_lanes(batch, n, u, w, C, X, A, threads):
    """Call a compiled ``batch(groups, n, u, w, C, X, A)`` on the groups of designs,
    split over ``threads`` threads (the first part in this thread); ``X`` and ``A``
    are updated in place.

    Parameters
    ----------
    batch : ctypes function
    n : int
        Samples.
    u, w : numpy.ndarray
        Inputs and window weights (shared by every design).
    C, X, A : numpy.ndarray, shape (groups, ., LANES)
        Per-design coefficients (or parameters), states and accumulators (:func:`in_lanes`).
    threads : int
    """
    groups = C.shape[0]
    parts = max(1, min(int(threads), groups))
    bounds = [round(i * groups / parts) for i in range(parts + 1)]

    def work(i):
        g0, g1 = bounds[i], bounds[i + 1]
        if g1 > g0:
            batch(g1 - g0, n, u.ctypes.data, w.ctypes.data, C[g0:].ctypes.data,
                  X[g0:].ctypes.data, A[g0:].ctypes.data)

    others = [thread_pool(parts - 1).submit(work, i) for i in range(1, parts)]
    work(0)
    for f in others:
        f.result()


_POOLS = {}
_POOL_LOCK = threading.Lock()


def thread_pool(threads):
    """A persistent thread pool of ``threads`` workers (per process)."""
    with _POOL_LOCK:
        key = (os.getpid(), threads)
        if key not in _POOLS:
            _POOLS[key] = ThreadPoolExecutor(threads, thread_name_prefix="linear_kernel")
        return _POOLS[key]
