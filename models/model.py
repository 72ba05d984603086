"""The :class:`Model` container shared by every suspension concept.

A model is a named :class:`casadi.Function` ``f: (x, u, p) -> (xdot, y)``
plus the labels of its states, inputs, outputs and parameters. The design
variables live in the ``p`` input, so the simulator, the evolution strategy,
IPOPT and any sensitivity analysis share one Function. States are measured
from static equilibrium, so ``x = 0`` with ``u = 0`` is at rest.
"""

from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from .parameters import Rule, admitted, is_real

_FLOAT_MAX = float(np.finfo(float).max)

__all__ = ["Model", "Companion", "tyre_outputs", "quarter_car_outputs", "quarter_car_load",
           "OUTPUTS", "pooled"]

OUTPUTS = ("acc", "xs", "xu", "travel", "tire_deflection", "dtl", "wheel_acc")
"""Outputs every quarter-car model provides, in this order.

``acc`` body acceleration (m/s^2), ``xs``/``xu`` body and wheel displacement
(m), ``travel`` suspension travel xu - xs (m), ``tire_deflection`` tire
compression xo - xu (m), ``dtl`` dynamic tire load kt (xo - xu) (N),
``wheel_acc`` wheel acceleration (m/s^2).
"""


def quarter_car_outputs(xs, xu, xo, acc, wheel_acc, kt):
    """Stack the common outputs of :data:`OUTPUTS` (symbolic)."""
    return [acc, xs, xu, xu - xs, xo - xu, kt * (xo - xu), wheel_acc]


def quarter_car_load(parameters):
    """``p -> (ms + mu) g``: the static tire load of a quarter car whose
    parameter vector ``p`` (labels ``parameters``) holds ``ms`` and ``mu``.

    Parameters
    ----------
    parameters : sequence of str
        Labels of the entries of ``p``; must include ``"ms"`` and ``"mu"``
        (masses, kg).

    Returns
    -------
    casadi.Function
        ``static_load: p -> load``, the static tire load in N (with
        :data:`models.parameters.GRAVITY`), for :attr:`Model.load`.
    """
    from .parameters import GRAVITY
    ps = ca.SX.sym("p", len(parameters))
    load = (ps[parameters.index("ms")] + ps[parameters.index("mu")]) * GRAVITY
    return ca.Function("static_load", [ps], [load], ["p"], ["load"])


def pooled(rms, pools, sqrt=np.sqrt):
    """The pooled criteria ``<name>_rms`` of :attr:`Model.pools` from RMS values.

    Parameters
    ----------
    rms : mapping
        ``{"<output>_rms": value}`` (numbers or CasADi symbols).
    pools : tuple
        :attr:`Model.pools`.
    sqrt : callable
        ``numpy.sqrt`` for numbers, ``casadi.sqrt`` for symbols.

    Returns
    -------
    dict
        ``{"<name>_rms": value}`` for every pool whose outputs are all in ``rms``.
    """
    out = {}
    for name, parts in pools:
        if all(f"{o}_rms" in rms for o, _ in parts):
            out[f"{name}_rms"] = sqrt(sum(w * rms[f"{o}_rms"] ** 2 for o, w in parts))
    return out


def tyre_outputs(outputs, pools=()):
    """The dynamic tyre loads whose lift-off is counted, one per tyre.

    ``("dtl",)`` for a quarter car; for a car with several tyres (a half car) the
    outputs of its ``dtl`` pool (:attr:`Model.pools`), ``("dtl_f", "dtl_r")``; ``()``
    without either.

    Parameters
    ----------
    outputs : sequence of str
        Output names of the model.
    pools : tuple
        :attr:`Model.pools`.
    """
    if "dtl" in outputs:
        return ("dtl",)
    parts = dict(pools).get("dtl", ())
    return tuple(o for o, _ in parts if o in outputs)


@dataclass(frozen=True)
class Companion:
    """A linear model whose stationary start, embedded, starts a nonlinear one.

    For a model whose linearisation at ``x = 0`` is not where it should start
    (a semi-active damper: the passive car at a reference coefficient), the
    stationary start (:class:`design.evaluate.start.StationaryStart`) samples
    the companion and maps the sample into the model's states,
    ``x0 = embedding @ x0_companion``.

    Attributes
    ----------
    model : Model
        The linear companion (one input, the road).
    parameters : casadi.Function
        ``p -> p_companion``, the companion's parameters of a design.
    embedding : numpy.ndarray, shape (nx, nx_companion)
        The map of the companion's states into the model's.
    """

    model: object
    parameters: ca.Function
    embedding: np.ndarray

    def __post_init__(self):
        E = np.asarray(self.embedding, float)
        if E.ndim != 2 or E.shape[1] != self.model.nx:
            raise ValueError(f"Companion: the embedding has shape {E.shape}; it needs "
                             f"{self.model.nx} columns, one per state of the companion")
        if self.parameters.numel_out(0) != len(self.model.parameters):
            raise ValueError("Companion: parameters must map p to the companion's "
                             f"{len(self.model.parameters)} parameters")
        object.__setattr__(self, "embedding", E)

    def with_states(self, companion_model, extra):
        """The companion of a model with ``extra`` states appended to both (the Wk filter)."""
        n, m = self.embedding.shape
        E = np.zeros((n + extra, m + extra))
        E[:n, :m], E[n:, m:] = self.embedding, np.eye(extra)
        return Companion(companion_model, self.parameters, E)


@dataclass(frozen=True)
class Model:
    r"""A suspension model: one CasADi Function and its labels.

    Attributes
    ----------
    f : casadi.Function
        ``(x, u, p) -> (xdot, y)``.
    states, inputs, outputs, parameters : tuple of str
        Labels of the entries of ``x``, ``u``, ``y`` and ``p``.
    defaults : dataclass instance
        Default parameter values (a frozen parameter dataclass).
    load : casadi.Function, optional
        ``p -> static tire load`` (N): the contact force at static
        equilibrium, so the wheel leaves the ground where the dynamic tire
        load ``dtl`` falls below ``-load(p)``; for several tyres one load
        each, in the order of :attr:`tyres` (a half car's ``dtl_f``,
        ``dtl_r``). Without it the lift-off fraction is not defined (NaN).
    stiffness : casadi.Function, optional
        ``p -> static strut stiffness`` (N/m), for a strut whose force holds
        accelerations (an inerter between body and wheel), where the force
        cannot be read from the body's acceleration with the wheel displaced
        (:func:`design.evaluate.quantities.static_stiffness` uses it when given).
    contact : casadi.Function, optional
        ``(x, u, p) -> contact force`` (N) of a tyre whose law is nonlinear;
        lift-off where it is <= 0 (:mod:`design.evaluate.criteria`).
    strut : models.strut.Strut, optional
        The strut a quarter car is made of, so that another car (a half car,
        :mod:`models.half_car`) can mount it; None: it cannot be mounted.
    pools : tuple, optional
        Criteria pooled over several outputs, ``((name, ((output, weight),
        ...)), ...)``: ``<name>_rms`` is :math:`\sqrt{\sum_i w_i
        \mathrm{MS}(y_i)}` (a half car's ``dtl`` over its two tyres, the ISO
        2631-1 total value ``av``); an output the evaluator appends (``acc_wk``)
        may be named. :func:`pooled`.
    wheelbase : float, optional
        m, for a model whose inputs are the front and the rear road (a half
        car): the rear meets the front's road ``wheelbase / speed`` later
        (:mod:`models.wheelbase`).
    companion : Companion, optional
        The linear model whose stationary sample starts this one.
    """

    name: str
    f: ca.Function
    states: tuple
    inputs: tuple
    outputs: tuple
    parameters: tuple
    defaults: object
    load: ca.Function = None
    stiffness: ca.Function = None
    contact: ca.Function = None
    companion: Companion = None
    strut: object = None
    pools: tuple = ()
    wheelbase: float = None

    def __post_init__(self):
        if self.f.has_free():
            raise ValueError(f"model {self.name!r}: f has free symbols "
                             f"{self.f.get_free()}")
        sizes = (self.f.size1_in(0), self.f.size1_in(1), self.f.size1_out(1),
                 self.f.size1_in(2))
        labels = (self.states, self.inputs, self.outputs, self.parameters)
        if sizes != tuple(len(lab) for lab in labels):
            raise ValueError(f"model {self.name!r}: labels do not match the "
                             f"Function sizes {sizes}")
        loads = max(1, len(self.tyres))
        if self.load is not None and (self.load.n_in() != 1 or self.load.size1_in(0)
                                      != len(self.parameters)
                                      or self.load.numel_out(0) != loads):
            raise ValueError(f"model {self.name!r}: load must be a Function p[{len(self.parameters)}]"
                             f" -> static tire load ({loads} value(s): one per tyre, "
                             f"{', '.join(self.tyres) or 'dtl'})")
        if self.stiffness is not None and (
                self.stiffness.n_in() != 1 or self.stiffness.size1_in(0) != len(self.parameters)
                or self.stiffness.numel_out(0) != 1):
            raise ValueError(f"model {self.name!r}: stiffness must be a Function "
                             f"p[{len(self.parameters)}] -> static strut stiffness (a scalar)")
        if self.contact is not None and (
                self.contact.n_in() != 3 or self.contact.numel_out(0) != 1
                or (self.contact.size1_in(0), self.contact.size1_in(1), self.contact.size1_in(2))
                != sizes[:2] + sizes[3:]):
            raise ValueError(f"model {self.name!r}: contact must be a Function (x[{self.nx}], "
                             f"u[{self.nu}], p[{len(self.parameters)}]) -> contact force "
                             "(a scalar)")
        if self.companion is not None and (
                self.companion.embedding.shape[0] != sizes[0]
                or self.companion.parameters.size1_in(0) != sizes[3]):
            raise ValueError(f"model {self.name!r}: the companion must embed into {sizes[0]} "
                             f"states and read p[{sizes[3]}]")

    @property
    def tyres(self):
        """The dynamic tyre loads whose lift-off is counted (:func:`tyre_outputs`)."""
        return tyre_outputs(self.outputs, self.pools)

    @property
    def nx(self):
        """Number of states."""
        return len(self.states)

    @property
    def nu(self):
        """Number of inputs."""
        return len(self.inputs)

    @property
    def ny(self):
        """Number of outputs."""
        return len(self.outputs)

    def p(self, params=None, **overrides):
        """Numeric parameter vector in the order of :attr:`parameters`.

        Parameters
        ----------
        params : parameter dataclass, optional
            Defaults to :attr:`defaults`.
        **overrides
            Field values to change (validated by the dataclass).
        """
        params = self.defaults if params is None else params
        unused = sorted(set(overrides) - set(self.parameters))
        if unused:
            raise ValueError(f"unknown parameter(s) {', '.join(unused)} for model "
                             f"{self.name!r}: choose from {', '.join(self.parameters)}")
        if overrides:
            params = params.replace(**overrides)
        return np.array([float(getattr(params, n)) for n in self.parameters])

    def check_p(self, P):
        """Validate raw parameter vectors by the rules of the parameter dataclass.

        The rules are those of ``type(self.defaults).rules()`` (the single
        source: :class:`models.parameters.Rule`), read into arrays once and
        applied to every row at once by :func:`models.parameters.admitted`
        (about 1 ms for 10,000 designs). A model whose defaults declare no rules is checked
        row by row with ``defaults.replace``; parameters without a rule must be
        finite.

        Parameters
        ----------
        P : array_like, shape (n_p,) or (k, n_p)
            One parameter vector, or one per row, in the order of
            :attr:`parameters`.

        Returns
        -------
        numpy.ndarray
            ``P`` as floats, same shape.

        Raises
        ------
        ValueError
            A wrong shape, a bool/string/complex entry, or a value a rule
            refuses; the message names the row (for a 2-D ``P``), the
            parameter, the value and the rule.
        """
        raw = P
        P = np.asarray(P)
        n_p = len(self.parameters)
        if P.ndim not in (1, 2) or P.shape[-1] != n_p:
            raise ValueError(f"model {self.name!r}: parameter vectors of shape {P.shape}; "
                             f"give ({n_p},) or (k, {n_p}) for {', '.join(self.parameters)}")
        listed = not isinstance(raw, np.ndarray) and P.dtype.kind in "iuf"
        if P.dtype.kind not in "iuf" or (listed and any(
                isinstance(v, (bool, np.bool_)) for v in np.asarray(raw, object).flat)):
            # a bool, string, complex or other object: name the first one
            flat = np.asarray(raw, object).reshape(-1, n_p)
            bad = next(((i, j) for i in range(flat.shape[0]) for j in range(n_p)
                        if not is_real(flat[i, j])), None)
            if bad is not None:
                raise ValueError(self._refusal(bad, flat[bad], P.ndim, "a real number, not a "
                                               f"{type(flat[bad]).__name__}"))
        try:
            X = P.astype(float).reshape(-1, n_p)
        except OverflowError:  # Python ints too large for a float
            flat = np.asarray(raw, object).reshape(-1, n_p)
            bad = next((i, j) for i in range(flat.shape[0]) for j in range(n_p)
                       if abs(flat[i, j]) > _FLOAT_MAX)
            raise ValueError(self._refusal(bad, flat[bad], P.ndim, "finite")) from None
        if self._rule_table is not None:
            lower, strict, finite, texts = self._rule_table
            ok = admitted(X, lower, strict, finite)
            if not ok.all():
                i, j = np.argwhere(~ok)[0]
                raise ValueError(self._refusal((i, j), X[i, j], P.ndim, texts[j]))
        else:
            for i, row in enumerate(X):
                bad = np.flatnonzero(~np.isfinite(row))
                if bad.size:
                    raise ValueError(self._refusal((i, bad[0]), row[bad[0]], P.ndim, "finite"))
                if not hasattr(self.defaults, "replace"):
                    continue  # no rules declared at all: finite is all we know
                try:
                    self.defaults.replace(**dict(zip(self.parameters, row)))
                except ValueError as exc:
                    where = f"row {i} of the parameter vectors: " if P.ndim == 2 else ""
                    raise ValueError(f"model {self.name!r}: {where}{exc}") from None
        return X.reshape(P.shape)

    @cached_property
    def _rule_table(self):
        """The dataclass's rules as arrays over :attr:`parameters` (lower,
        strict, finite, text), or None when the defaults declare no rules. A
        parameter without a rule only has to be finite."""
        rules = getattr(type(self.defaults), "rules", None)
        if rules is None:
            return None
        rules = rules()
        free = Rule(lower=-np.inf, strict=True, finite=True)
        table = [rules.get(n, free) for n in self.parameters]
        return (np.array([r.lower for r in table]), np.array([r.strict for r in table]),
                np.array([r.finite for r in table]),
                [r.text if n in rules else "finite" for n, r in zip(self.parameters, table)])

    def _refusal(self, at, value, ndim, rule):
        i, j = at
        where = f"row {i} of the parameter vectors, " if ndim == 2 else ""
        if is_real(value) and abs(value) <= _FLOAT_MAX or isinstance(value, float):
            value = float(value)
        return (f"model {self.name!r}: {where}{self.parameters[j]} = {value!r} is not "
                f"allowed: it must be {rule}")

    def static_load(self, p):
        """Static tire load (N) at parameters ``p`` (numeric or symbolic).

        Parameters
        ----------
        p : array_like or casadi.SX or casadi.MX, shape (n_p,)
            Parameter vector in the order of :attr:`parameters`.

        Returns
        -------
        float or numpy.ndarray or casadi.SX or casadi.MX
            The load, N: a float for a numeric ``p`` (an array of one per tyre,
            :attr:`tyres`, for several), a symbol otherwise.

        Raises
        ------
        ValueError
            The model declares no ``load``.
        """
        if self.load is None:
            raise ValueError(f"model {self.name!r} declares no static tire load (Model.load)")
        out = self.load(p)
        if isinstance(out, ca.DM):
            return float(out) if out.numel() == 1 else np.array(out.full()).ravel()
        return out

    def output_index(self, name):
        """Row of output ``name`` in ``y``; ValueError naming the choices."""
        if name not in self.outputs:
            raise ValueError(f"model {self.name!r} has no output {name!r}: "
                             f"choose from {', '.join(self.outputs)}")
        return self.outputs.index(name)

    @cached_property
    def is_linear(self):
        """True when ``xdot`` is linear in ``(x, u)`` for every ``p``.

        Linear means affine with no constant term (``xdot(0, 0, p) = 0``: the
        states are measured from equilibrium). Outputs may still be nonlinear
        (e.g. actuator power); the evaluators compute them exactly from the
        states at every sample.
        """
        x = ca.SX.sym("x", self.nx)
        u = ca.SX.sym("u", self.nu)
        p = ca.SX.sym("p", len(self.parameters))
        xdot, _ = self.f(x, u, p)
        jac = ca.jacobian(xdot, ca.vertcat(x, u))
        at_rest = ca.substitute(xdot, ca.vertcat(x, u), ca.SX.zeros(self.nx + self.nu))
        return not ca.depends_on(jac, ca.vertcat(x, u)) and ca.simplify(at_rest).is_zero()

    def linearize(self, p):
        """Matrices ``(A, B, C, D)`` at the equilibrium ``x = 0, u = 0``.

        Works numerically (``p`` an array) or symbolically (``p`` a CasADi
        symbol), so the stationary evaluator stays differentiable.

        Parameters
        ----------
        p : array_like or casadi.SX or casadi.MX, shape (n_p,)
            Parameter vector in the order of :attr:`parameters`.

        Returns
        -------
        A, B, C, D : numpy.ndarray, or casadi.SX / casadi.MX for a symbolic ``p``
            Jacobians of ``xdot`` and ``y`` with respect to ``x`` and ``u``:
            shapes ``(nx, nx)``, ``(nx, nu)``, ``(ny, nx)``, ``(ny, nu)``.
        """
        x = ca.SX.sym("x", self.nx)
        u = ca.SX.sym("u", self.nu)
        ps = ca.SX.sym("p", len(self.parameters))
        xdot, y = self.f(x, u, ps)
        zero = [ca.DM.zeros(self.nx), ca.DM.zeros(self.nu)]
        jac = ca.Function("linearization", [x, u, ps], [ca.jacobian(xdot, x), ca.jacobian(xdot, u),
                                              ca.jacobian(y, x), ca.jacobian(y, u)])
        out = jac(*zero, p)
        if isinstance(p, (ca.SX, ca.MX)):
            return tuple(out)
        return tuple(np.array(m.full()) for m in out)
