r"""Numeric fast path for nonlinear models: the fixed-step scheme in generated C.

For a model whose state equation is not affine the symbolic shooting block
(:class:`design.evaluate.shooting.MultipleShooting`) is a chain of SX Functions run by
CasADi. :class:`NonlinearKernel` writes the same arithmetic as one C loop:

* the scalar graph of one sample, ``(x, (u, du), p) -> (x^+, y_j)``, is the SX
  Function of the fixed-step scheme (:func:`design.evaluate.integrators.fixed_step`,
  the same substeps, the input ``u + s du`` over the sample) and of the
  model's outputs, only those the request needs;
  each of its instructions is written as one C statement, exactly the
  operation CasADi's virtual machine performs (``expm1``, ``log``, ``sqrt``,
  comparisons, ``if_else``);
* the instructions that depend on the parameters only (gas volumes, static
  pressures, the static load) are computed once per design before the loop;
* the criteria accumulators (``sum w y^2``, ``sum w y``, ``max w |y|``, the
  lift-off count) are summed per block of ``S`` samples and the block sums
  added in turn, in the order of the symbolic block;
* ``batch`` advances groups of :data:`~design.evaluate.linear_kernel.LANES` designs in
  lockstep on the same road, designs in the inner loop: the compiler
  vectorises across them, with the vector ``log`` and ``expm1`` of the C
  library's vector math (``libmvec``) where it has them; groups are split over
  threads (ctypes releases the GIL).

Without ``libmvec`` the batch calls the scalar functions (same results as the
one-design loop ``run1``, slower). With it, a batch's ``log`` and ``expm1``
are those of the vector library (a few units in the last place from the
scalar ones), so a design's criteria in a batch and alone agree to rounding,
not to the bit. Both agree with the symbolic path to 1e-12 relative.

The kernel is compiled once per process and request, ``run1`` and ``batch``
each when first used (:func:`design.evaluate.jit.compile_library`; multiply-adds
fused where the compiler likes, as in CasADi's compiled code, so the last
bits differ from it); without a C compiler the caller keeps
the symbolic path. An operation the emitter does not know raises
:class:`~design.evaluate.linear_kernel.NotSupported` (the symbolic path applies).
"""

import ctypes
import functools
import math
import re

import casadi as ca
import numpy as np

from design.evaluate.integrators import FIXED_STEP, fixed_step
from design.evaluate.jit import compile_library
from design.evaluate.linear_kernel import (LANES, NotSupported, check_inputs, in_lanes,
                                          run_in_lanes, run_one)

__all__ = ["NonlinearKernel", "supported", "MATH_FLAGS"]

MATH_FLAGS = ("-fno-math-errno", "-ffp-contract=fast")
"""Flags after :data:`design.evaluate.jit.FLAGS`: ``sqrt`` without ``errno`` (so that it
vectorises; no value changes) and multiply-adds fused as in CasADi's compiled
code (compiled with the compiler's default contraction)."""

_VECTOR_MATH = ("log", "expm1", "exp", "sin", "cos", "tan", "atan", "asin", "acos",
                "tanh", "sinh", "cosh", "log1p", "pow", "atan2")
"""Functions declared with vector variants (``libmvec``) in the batch."""

_UNARY = {ca.OP_NEG: "(-{0})", ca.OP_SQ: "({0}*{0})", ca.OP_TWICE: "(2.*{0})",
          ca.OP_INV: "(1./{0})", ca.OP_FABS: "fabs({0})", ca.OP_SQRT: "sqrt({0})",
          ca.OP_EXP: "exp({0})", ca.OP_LOG: "log({0})", ca.OP_EXPM1: "expm1({0})",
          ca.OP_LOG1P: "log1p({0})", ca.OP_SIN: "sin({0})", ca.OP_COS: "cos({0})",
          ca.OP_TAN: "tan({0})", ca.OP_ATAN: "atan({0})", ca.OP_ASIN: "asin({0})",
          ca.OP_ACOS: "acos({0})", ca.OP_TANH: "tanh({0})", ca.OP_SINH: "sinh({0})",
          ca.OP_COSH: "cosh({0})", ca.OP_NOT: "((double)(!{0}))", ca.OP_ASSIGN: "{0}",
          ca.OP_SIGN: "(({0})>0 ? 1. : (({0})<0 ? -1. : {0}))",
          ca.OP_FLOOR: "floor({0})", ca.OP_CEIL: "ceil({0})"}
_BINARY = {ca.OP_ADD: "({0}+{1})", ca.OP_SUB: "({0}-{1})", ca.OP_MUL: "({0}*{1})",
           ca.OP_DIV: "({0}/{1})", ca.OP_POW: "pow({0},{1})", ca.OP_CONSTPOW: "pow({0},{1})",
           # fmin/fmax as comparisons (they vectorise; a NaN operand gives the other one)
           ca.OP_FMIN: "(({0}<{1} || {1}!={1}) ? {0} : {1})",
           ca.OP_FMAX: "(({0}>{1} || {1}!={1}) ? {0} : {1})",
           ca.OP_LT: "((double)({0}<{1}))", ca.OP_LE: "((double)({0}<={1}))",
           ca.OP_EQ: "((double)({0}=={1}))", ca.OP_NE: "((double)({0}!={1}))",
           ca.OP_AND: "((double)({0}&&{1}))", ca.OP_OR: "((double)({0}||{1}))",
           ca.OP_IF_ELSE_ZERO: "({0} ? {1} : 0.)", ca.OP_ATAN2: "atan2({0},{1})",
           ca.OP_COPYSIGN: "copysign({0},{1})", ca.OP_FMOD: "fmod({0},{1})"}


def _lit(v):
    """A C literal of ``v`` (a negative one in parentheses: ``a - (-1.0)``)."""
    v = float(v)
    if math.isnan(v):
        return "NAN"
    if math.isinf(v):
        return "INFINITY" if v > 0 else "(-INFINITY)"
    return f"({v!r})" if math.copysign(1.0, v) < 0 else repr(v)


def _sample_function(model, dt, method, M, outputs, lift):
    """SX Function ``(x, [u; du], p) -> [x^+; y_outputs; (lift-off bounds)]`` of one
    sample (the input ``u + s du`` over it): the model's contact force (lift-off
    where it is <= 0, :attr:`models.Model.contact`) or, for the linear tire,
    ``-load`` (lift-off where ``dtl <= -load``)."""
    x = ca.SX.sym("x", model.nx)
    ud = ca.SX.sym("u", 2 * model.nu)
    u, du = ud[:model.nu], ud[model.nu:]
    p = ca.SX.sym("p", len(model.parameters))
    parts = [fixed_step(model, dt, method, M)(x, u, du, p)]
    y = model.f(x, u, p)[1]
    parts += [y[j] for j in outputs]
    if lift:  # one bound per tyre of ``lift`` (the contact force: one tyre)
        if model.contact is not None:
            parts.append(model.contact(x, u, p))
        else:
            load = ca.vec(ca.SX(model.static_load(p)))
            rows = [model.output_index(t) for t in model.tyres]
            parts += [-load[rows.index(j)] for j in lift]
    # common subexpressions once (the outputs share the first stage's forces); the
    # same operations on the same values, so the same results
    return ca.Function("sample", [x, ud, p], [ca.cse(ca.vertcat(*parts))])


class _Program:
    """The instructions of one sample as C statements, split into per-design
    setup (parameters only) and per-sample code."""

    def __init__(self, f):
        self.setup, self.body, self.out = [], [], {}
        name, kind = {}, {}                   # work index -> C name, "c"/"p"/"x"
        used_in_loop = set()
        instr = []
        for k in range(f.n_instructions()):
            op = f.instruction_id(k)
            ins, outs = f.instruction_input(k), f.instruction_output(k)
            if op == ca.OP_OUTPUT:
                instr.append((op, [name[ins[0]]], outs[1], kind[ins[0]]))
                if kind[ins[0]] == "p":
                    used_in_loop.add(name[ins[0]])
                continue
            t = f"t{k}"
            if op == ca.OP_CONST:
                expr, kd = _lit(f.instruction_constant(k)), "c"
            elif op == ca.OP_INPUT:
                expr = ("xs%d" % ins[1] if ins[0] == 0 else
                        "u%d" % ins[1] if ins[0] == 1 else "@p%d" % ins[1])
                kd = "x" if ins[0] < 2 else "p"
            else:
                args = [name[i] for i in ins]
                kinds = [kind[i] for i in ins]
                if op in _UNARY and len(args) >= 1 and op not in _BINARY:
                    expr = _UNARY[op].format(args[0])
                    kinds = kinds[:1]
                elif op in _BINARY:
                    expr = _BINARY[op].format(*args[:2])
                    kinds = kinds[:2]
                else:
                    raise NotSupported(f"CasADi operation {op} has no C emitter")
                kd = "x" if "x" in kinds else ("p" if "p" in kinds else "c")
                if kd == "x":
                    used_in_loop.update(a for a, kk in zip(args, kinds) if kk == "p")
            if kd == "c" and op != ca.OP_CONST:
                kd = "p"    # an operation on constants: computed once, like a parameter
            name[outs[0]], kind[outs[0]] = t, kd
            instr.append((op, t, expr, kd))
        for op, *rest in instr:
            if op == ca.OP_OUTPUT:
                (src,), nz, kd = rest
                self.out[nz] = src
                continue
            t, expr, kd = rest
            if kd == "c":
                continue
            (self.setup if kd == "p" else self.body).append((t, expr))
        self.stored = [t for t, _ in self.setup if t in used_in_loop]
        self.const = {t: expr for op, *rest in instr if op != ca.OP_OUTPUT
                      for t, expr, kd in [rest] if kd == "c"}


class NonlinearKernel:
    """A compiled fixed-step simulation of a nonlinear model for one request.

    Parameters
    ----------
    model : models.Model
        The model as simulated (with the Wk filter appended when wanted).
    dt : float
        Road sample time, s.
    method : {"rk4", "euler"}
    M : int
        Steps per sample.
    S : int
        Samples per accumulator block (the symbolic block's; divides ``n``).
    stats : sequence of (int, str)
        ``(output index, kind)`` with kind ``"sq"``, ``"sum"`` or ``"max"``.
    lift : sequence of int
        Output index of each tyre's ``dtl`` whose lift-off count is wanted (the
        model must declare its static loads; empty: none).
    history : bool
        ``run1`` computes and writes every output at every sample.

    Raises
    ------
    NotSupported
        The model uses an operation without a C emitter.
    RuntimeError
        No compiler, or the compilation failed (at the first :meth:`run1` or
        :meth:`run_many`: each entry point is compiled when first used).
    """

    def __init__(self, model, dt, method, M, S, stats, lift=(), history=False):
        if method not in FIXED_STEP:
            raise NotSupported(f"{method!r} is not a fixed-step scheme")
        self.model, self.S = model, int(S)
        self.stats, self.lift, self.history = tuple(stats), tuple(lift), history
        self.nx, self.nu, self.np = model.nx, model.nu, len(model.parameters)
        self.na = len(self.stats) + len(self.lift)
        wanted = {j for j, _ in self.stats} | set(self.lift)
        self.outputs = tuple(range(model.ny)) if history else tuple(sorted(wanted))
        f = _sample_function(model, dt, method, M, self.outputs, self.lift)
        self.program = _Program(f)

    # each entry point compiled on first use (one design only: no batch to build)
    @functools.cached_property
    def _run1(self):
        fn = compile_library(self.source("run1"), flags=MATH_FLAGS,
                             what=f"the one-design kernel of {self.model.name}").run1
        vp, ci = ctypes.c_void_p, ctypes.c_int
        fn.argtypes, fn.restype = [ci, vp, vp, vp, vp, vp, vp], None
        return fn

    @functools.cached_property
    def _batch(self):
        vector = _vector_math()
        fn = compile_library(self.source("batch", vector), flags=MATH_FLAGS,
                             libs=("-lmvec",) if vector else (),
                             what=f"the batch kernel of {self.model.name}").batch
        vp, ci = ctypes.c_void_p, ctypes.c_int
        fn.argtypes, fn.restype = [ci, ci, vp, vp, vp, vp, vp], None
        return fn

    # ---- code generation ----
    def _code(self, L):
        """Setup and per-sample statements for ``L`` lanes (``d`` the lane)."""
        pg, lane = self.program, (" + d" if L > 1 else "")
        ref = {t: f"cc[{i * L}{lane}]" for i, t in enumerate(pg.stored)}
        ref.update(pg.const)

        # parameter i of lane d: p[i * L + d]
        par = (lambda m: f"pp[{m.group(1)}]") if L == 1 else \
            (lambda m: f"pq[{int(m.group(1)) * L} + d]")
        setup = [f"const double {t} = {_names(_PARAM.sub(par, expr), pg.const)};"
                 for t, expr in pg.setup]
        setup += [f"cc[{i * L}{lane}] = {t};" for i, t in enumerate(pg.stored)]
        body = [f"const double {t} = {_names(expr, ref)};" for t, expr in pg.body]
        return setup, body, ref

    def _function(self, name, L):
        pg, nx, nu, S = self.program, self.nx, self.nu, self.S
        nf = len(self.outputs)
        setup, body, ref = self._code(L)
        lane, dl = (" + d" if L > 1 else ""), ("for (int d = 0; d < %d; ++d) " % L
                                                if L > 1 else "")
        out = lambda nz: _names(pg.out[nz], ref)
        y_of = {j: out(nx + i) for i, j in enumerate(self.outputs)}
        acc = []
        for a, (j, kind) in enumerate(self.stats):
            part = f"part[{a * L}{lane}]"
            if kind == "sq":
                acc.append(f"{part} += wk * ({y_of[j]}*{y_of[j]});")
            elif kind == "sum":
                acc.append(f"{part} += wk * {y_of[j]};")
            else:
                # fmax as a comparison (vectorises; a NaN is skipped, as by fmax)
                acc.append(f"{{ const double m = fabs({y_of[j]}) * wk; "
                           f"tot[{a * L}{lane}] = m > tot[{a * L}{lane}] ? m : "
                           f"tot[{a * L}{lane}]; }}")
        for i, j in enumerate(self.lift):
            a = len(self.stats) + i
            test = (f"{out(nx + nf)} <= 0." if self.model.contact is not None
                    else f"{y_of[j]} <= {out(nx + nf + i)}")
            acc.append(f"part[{a * L}{lane}] += wk * ((double)({test}));")
        hist = []
        if self.history and L == 1:
            hist = ["if (Y) {"] + [f"    Y[(long)k * {nf} + {i}] = {y_of[j]};"
                                   for i, j in enumerate(self.outputs)] + ["}"]
        load = [f"const double xs{i} = xl[{i * L}{lane}];" for i in range(nx)]
        store = [f"xl[{i * L}{lane}] = {out(i)};" for i in range(nx)]
        inner = "\n                ".join(load + body + acc + hist + store)
        sums = [a for a, (_, kind) in enumerate(self.stats) if kind != "max"] + \
            [len(self.stats) + i for i in range(len(self.lift))]
        na = max(self.na, 1)
        nc = max(len(pg.stored), 1)
        pin = "pq" if L > 1 else "pp"
        setup_s = "\n        ".join(setup)
        zero = "\n        ".join(f"for (int d = 0; d < {L}; ++d) part[{a * L} + d] = 0.;"
                                  for a in sums)
        add = "\n        ".join(f"for (int d = 0; d < {L}; ++d) tot[{a * L} + d] += "
                                 f"part[{a * L} + d];" for a in sums)
        ins = " ".join(f"const double u{i} = u[(long){i} * n + k];"
                       for i in range(2 * nu))  # u (2 nu, n): the inputs, then their changes
        static = "" if name == "run1" else "static "
        return f"""
{static}void {name}(int n, const double *restrict u, const double *restrict w,
        const double *restrict {pin}, double *restrict X, double *restrict A, double *restrict Y)
{{
    /* state and accumulators in local arrays (the vectoriser keeps them apart) */
    double cc[{nc * L}], part[{na * L}], tot[{na * L}], xl[{nx * L}];
    (void)Y;
    for (int i = 0; i < {na * L}; ++i) tot[i] = A[i];
    for (int i = 0; i < {nx * L}; ++i) xl[i] = X[i];
    {dl}{{
        {setup_s}
    }}
    for (int b = 0; b < n; b += {S}) {{
        {zero}
        for (int k = b; k < b + {S}; ++k) {{
            const double wk = w[k];
            {ins}
            {dl}{{
                {inner}
            }}
        }}
        {add}
    }}
    for (int i = 0; i < {na * L}; ++i) A[i] = tot[i];
    for (int i = 0; i < {nx * L}; ++i) X[i] = xl[i];
}}
"""

    def source(self, entry="batch", vector=True):
        """The C source of one entry point.

        Parameters
        ----------
        entry : {"batch", "run1"}
            ``run1``: one design; ``batch``: groups of
            :data:`~design.evaluate.linear_kernel.LANES` designs in lockstep.
        vector : bool
            Declare the vector variants of the math functions (the batch).

        Returns
        -------
        str
            C99 source.
        """
        head = ("/* generated by design.evaluate.nonlinear_kernel: one fixed-step sample per "
                "iteration, criteria accumulators */\n#include <math.h>\n#include <stddef.h>\n")
        if entry == "run1":
            return head + self._function("run1", 1)
        decl = "".join(f'__attribute__((simd("notinbranch"))) double {fn}(double);\n'
                       for fn in _VECTOR_MATH if fn not in ("pow", "atan2")) + \
            "".join(f'__attribute__((simd("notinbranch"))) double {fn}(double, double);\n'
                    for fn in ("pow", "atan2"))
        L = LANES
        return (head
                + ("\n/* the batch: vector variants of the C library's math */\n" + decl
                   if vector else "")
                + self._function("lanes", L)
                + f"""
void batch(int groups, int n, const double *u, const double *w, const double *p,
           double *X, double *A)
{{
    for (int g = 0; g < groups; ++g)
        lanes(n, u, w, p + (long)g * {self.np * L}, X + (long)g * {self.nx * L},
              A + (long)g * {max(self.na, 1) * L}, NULL);
}}
""")

    # ---- numeric use ----
    def run1(self, u, w, p, history=False, x0=None):
        """One design: ``u`` ``(2 nu, n)``, ``w`` ``(n,)``, ``p`` ``(n_p,)``.

        Parameters
        ----------
        u : numpy.ndarray, shape (2 nu, n)
            Each input at the start of each sample, then its change over it
            (:mod:`models.road`); float64, C-contiguous.
        w : numpy.ndarray, shape (n,)
            Window weight per sample; float64, contiguous.
        p : array_like, shape (n_p,)
            Parameter vector.
        history : bool
            Also return the outputs at every sample (the kernel built with
            ``history=True``).
        x0 : array_like, shape (nx,), optional
            Initial state (default 0, at rest).

        Returns
        -------
        x_final : numpy.ndarray, shape (nx,)
        accumulators : numpy.ndarray, shape (na,)
            The ``stats`` accumulators in order, then the lift-off count.
        y : numpy.ndarray, shape (n, ny)
            Only when ``history``.
        """
        check_inputs(u, w, self.nu)
        return run_one(self._run1, u, w, p, self.nx, self.na, len(self.outputs), history, x0)

    def run_many(self, u, w, P, threads=2, X0=None):
        """Accumulators ``(na, k)`` of the designs ``P`` ``(k, n_p)``.

        Parameters
        ----------
        u, w : numpy.ndarray
            As for :meth:`run1`.
        P : numpy.ndarray, shape (k, n_p)
        threads : int
        X0 : numpy.ndarray, shape (nx, k), optional
            Initial states, one column per design (default 0, at rest).
        """
        check_inputs(u, w, self.nu)
        k = P.shape[0]
        L = LANES
        groups = -(-k // L)
        X = (np.zeros((groups, self.nx, L)) if X0 is None
             else in_lanes(np.asarray(X0, float).reshape(self.nx, k), groups))
        na = max(self.na, 1)
        A = np.zeros((groups, na, L))
        run_in_lanes(self._batch, w.size, u, w, in_lanes(np.asarray(P).T, groups), X, A, threads)
        return A.transpose(1, 0, 2).reshape(na, groups * L)[:self.na, :k]


def _names(expr, ref):
    """``expr`` with the stored setup names replaced by their array entries."""
    return _NAME.sub(lambda m: ref.get(m.group(0), m.group(0)), expr)


_NAME = re.compile(r"\bt\d+\b")
_PARAM = re.compile(r"@p(\d+)")


@functools.lru_cache(maxsize=1)
def _vector_math():
    """True when a batch can use the C library's vector math (compiles and links)."""
    src = ('#include <math.h>\n__attribute__((simd("notinbranch"))) double log(double);\n'
           "void f(double *restrict a) { for (int d = 0; d < 8; ++d) a[d] = log(a[d]); }\n")
    try:
        compile_library(src, flags=MATH_FLAGS, libs=("-lmvec",))
    except (RuntimeError, OSError):
        return False
    return True


def supported(model):
    """Whether :class:`NonlinearKernel` can write ``model`` as C.

    Parameters
    ----------
    model : models.Model

    Returns
    -------
    bool
        True when ``model.f`` is an SX Function whose every operation has a C
        emitter (else the symbolic path applies).
    """
    if not model.f.is_a("SXFunction"):
        return False
    try:
        _Program(_sample_function(model, 1.0, "euler", 1, range(model.ny), False))
    except NotSupported:
        return False
    return True
