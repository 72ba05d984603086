r"""Any strut as a series-parallel mechanical network of springs, dampers and inerters.

A network is a one-port between the body (end :math:`i`) and the wheel
(end :math:`j`). Its elements, with their named parameters, are

* a spring ``k``: :math:`F = k (x_j - x_i)`, admittance :math:`k/s`;
* a damper ``c``: :math:`F = c (\dot x_j - \dot x_i)`, admittance :math:`c`;
* an inerter ``b`` (inertance in kg): :math:`F = b (\ddot x_j - \ddot x_i)`,
  admittance :math:`b s`;

where :math:`F` is the force on end :math:`i` (on the body: + up) and
:math:`-F` the force on end :math:`j`. In parallel the forces add,
:math:`Y = \sum Y_l`; in series the force is common and the velocities add,
:math:`1/Y = \sum 1/Y_l`. The admittance :math:`Y(s) = F(s)/V(s)` relates
the force on the body to the relative velocity :math:`v = \dot x_u - \dot x_s`.

Text form
    Element names are identifiers whose first letter gives the kind:
    ``k...`` a spring, ``c...`` a damper, ``b...`` an inerter (``k1``,
    ``c_low``, ``b``). ``a | b`` is a parallel connection, ``a - b`` a series
    connection (from the body to the wheel), parentheses group, and ``-``
    binds tighter than ``|``::

        "k | c"                 the passive car
        "c1 | k1 - (k2 | c2)"   the twin-accumulator strut
        "k | c | k2 - b"        an inerter in series with a spring, beside k and c

    ``ms``, ``mu`` and ``kt`` are the vehicle's and cannot name an element.

Tabulated elements
    :func:`models.tabulated.tabulate` gives elements nonlinear laws (a damper
    curve, a spring curve, end stops); admittance and static stiffness are
    those of the tangent at rest.

Static stiffness
    The DC limit :math:`\lim_{s \to 0} s Y(s)`: a spring gives :math:`k`, a
    damper or an inerter 0; in parallel they add, in series
    :math:`1/\sum 1/K_l` (0 when one part has no spring path).

State-space realisation
    Elements of one kind in one series connection act as one element,
    :math:`1/x = \sum 1/x_l`, and are lumped first (so no node sits between
    two springs or two dampers). A series connection of :math:`m` parts then
    has :math:`m - 1` massless
    internal nodes :math:`n` (position :math:`x_n`). A massless node carries
    no net force: :math:`R = F_{right} - F_{left} = 0`, which is linear in
    the node's acceleration, velocity and position. By the first of them it
    contains:

    * :math:`\ddot x_n` (an inerter on either side): a second-order node,
      :math:`\ddot x_n = \alpha \ddot x_i + \beta \ddot x_j + \rho` with
      :math:`\alpha, \beta` from the inertances (``alpha = 0, beta = 1`` for
      an inerter on the wheel side only). Its states are :math:`x_n` and the
      relative velocity :math:`w_n = \dot x_n - \alpha \dot x_i - \beta \dot
      x_j` (the inerter's velocity), with :math:`\dot w_n = \rho` free of
      accelerations;
    * else :math:`\dot x_n` (a damper on either side): a first-order node,
      state :math:`x_n`, :math:`\dot x_n` solved from :math:`R = 0` (the
      twin's :math:`x_3`);
    * else only positions (springs on both sides): :math:`x_n` solved from
      :math:`R = 0`, no state, and its velocity from the time derivative of
      that solution.

    The top level has the two masses,

    .. math::

        m_s \ddot x_s = F, \qquad m_u \ddot x_u = k_t (x_o - x_u) - F,

    where :math:`F` may contain :math:`b_\infty (\ddot x_u - \ddot x_s)`
    (the network's direct inertance), solved as a 2x2 linear system. A node
    position that nothing depends on (the node between a damper and an
    inerter in series) is not kept as a state, nor the common position and
    velocity of a chain that can translate without stretching a spring
    (:func:`_quotient`). Each step solves an equation
    that is linear by construction, through CasADi's symbolic Jacobians, so
    the realisation holds for symbolic parameters (IPOPT) as well.

Validity
    Every element value must be finite and > 0; a network needs a damper (else
    nothing dissipates) and a spring path from body to wheel (else the body has
    no static equilibrium); :func:`network_model` refuses a car that is not
    asymptotically stable at its default values and names the undamped parts
    (:meth:`Network.undamped_parts`, e.g. an inerter in series with a spring
    and no damper beside them only).
"""

import re
from dataclasses import dataclass, field, make_dataclass
from itertools import accumulate

import casadi as ca
import numpy as np

from .model import OUTPUTS, Model, quarter_car_load, quarter_car_outputs
from .parameters import POSITIVE, ParameterSet, PassiveParameters, is_real
from .strut import strut as _strut
from .vehicles import vehicle as _vehicle

__all__ = ["Network", "Element", "Series", "Parallel", "spring", "damper", "inerter",
           "series", "parallel", "parse", "network_model", "network_parameters",
           "network_strut",
           "parameter_names", "KINDS", "DEFAULTS", "BOUNDS", "RESERVED", "STATIC",
           "MAX_ELEMENTS", "MAX_DEPTH"]

KINDS = {"k": "spring", "c": "damper", "b": "inerter"}
"""Element kind by the first letter of its name."""

DEFAULTS = {"spring": 15000.0, "damper": 1000.0, "inerter": 50.0}
"""Default value by kind: N/m, N s/m, kg (Table 3's strut; a 50 kg inerter)."""

BOUNDS = {"spring": (100.0, 200000.0), "damper": (10.0, 30000.0), "inerter": (0.1, 2000.0)}
"""Default design bounds by kind (same units as :data:`DEFAULTS`)."""

RESERVED = ("ms", "mu", "kt")
"""Parameter names of the vehicle, which an element cannot take."""

STATIC = "kstatic"
"""The parameter that replaces a spring expressed from the static stiffness (N/m)."""

MAX_ELEMENTS = 40
"""Largest number of elements of a network (:meth:`Network.check`, :func:`parse`): each
may add a node and two states, and the work of every evaluation and search grows with
them (a 61-element chain: 33 states, about 10 s to build and evaluate its stationary
problem once)."""

MAX_DEPTH = 50
"""Deepest nesting of a network: parentheses in the text, or series and parallel
connections inside each other (every method walks it recursively)."""

_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")


def _is_number(value):
    """A number given by the user (not a CasADi expression): checked by the rules."""
    return not isinstance(value, (ca.SX, ca.MX, ca.DM))


class Network:
    """A series-parallel network of named springs, dampers and inerters (base class)."""

    @property
    def elements(self):
        """The elements in the order of the text form (tuple of :class:`Element`)."""
        return tuple(e for p in self.parts for e in p.elements)

    @property
    def names(self):
        """Element names, in the order of :attr:`elements`."""
        return tuple(e.name for e in self.elements)

    def count(self, kind):
        """Number of elements of ``kind`` (``"spring"``, ``"damper"``, ``"inerter"``)."""
        return len(self.of_kind(kind))

    def of_kind(self, kind):
        """Names of the elements of ``kind``, in the order of :attr:`elements`."""
        return tuple(e.name for e in self.elements if e.kind == kind)

    def __str__(self):
        return self.text

    def _values(self, values):
        """``{name: value}`` for every element (:meth:`Element.value`)."""
        values = dict(values or {})
        return {e.name: e.value(values) for e in self.elements}

    def _checked(self, values):
        """:meth:`_values`, after refusing values of its elements that are numbers
        but not finite and > 0 (CasADi expressions pass; names of no element are
        left out, so one mapping may serve several networks)."""
        values = dict(values or {})
        for name, value in values.items():
            if name in self.names and _is_number(value):
                values[name] = POSITIVE.check(f"network {self.text!r}: {name}", value)
        return self._values(values)

    def admittance(self, s, values=None):
        """The admittance :math:`Y(s) = F/V` (N s/m) at complex frequencies ``s``.

        Parameters
        ----------
        s : complex or array_like of complex
            Laplace variable, 1/s (``1j * omega`` on the frequency axis; not 0).
        values : mapping, optional
            ``{name: value}``; an element left out takes :data:`DEFAULTS`.

        Returns
        -------
        complex or numpy.ndarray
            ``inf`` at a pole (an undamped resonance of a series part).

        Raises
        ------
        ValueError
            ``s`` not complex numbers, not finite or 0; a value that is not
            finite and > 0, or names no element.
        """
        try:
            z = np.asarray(s, complex)
            ok = np.all(np.isfinite(z)) and not np.any(z == 0)
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise ValueError(f"network {self.text!r}: s = {s!r}: give complex frequencies "
                             "(1j * omega, 1/s), finite and not 0 (a spring's k/s is "
                             "infinite there)")
        v = self._checked(values)
        with np.errstate(divide="ignore", invalid="ignore"):
            return self._admittance(z, v)

    def static_stiffness(self, values=None):
        """The DC limit :math:`\\lim_{s\\to 0} s Y(s)`, N/m; numeric or symbolic.

        Parameters
        ----------
        values : mapping, optional
            ``{name: value}`` (numbers or CasADi symbols); defaults by kind.

        Returns
        -------
        float or casadi expression
            0 when no spring path joins the two ends.
        """
        k = self._static(self._checked(values))
        return 0.0 if k is None else k

    def spring_for(self, name, target, values=None):
        """The value of spring ``name`` that gives the network the static stiffness ``target``.

        Solved part by part from the top: in parallel the part holding the
        spring takes ``target`` minus the others' static stiffness, in series
        ``1 / (1/target - sum 1/K_others)``. Numeric or symbolic.

        Parameters
        ----------
        name : str
            A spring of the network on a spring path from body to wheel.
        target : float or casadi expression
            Static stiffness, N/m.
        values : mapping, optional
            Values of the other elements (defaults by kind).

        Returns
        -------
        float or casadi expression
            Not checked for sign: it is <= 0 when the other springs make the
            target unreachable (a series spring softer than the target), and
            ``inf`` when they give exactly the target (the spring would be
            rigid).

        Raises
        ------
        ValueError
            ``name`` is not a spring of the network, or no spring path passes
            it; a numeric ``target`` or value that is not finite and > 0.
        """
        if not isinstance(name, str) or name not in self.names \
                or KINDS.get(name[0]) != "spring":
            raise ValueError(f"network {self.text!r}: {name!r} is not one of its springs "
                             f"({', '.join(n for n in self.names if n[0] == 'k')})")
        if _is_number(target):
            target = POSITIVE.check(f"network {self.text!r}: the static stiffness (N/m)",
                                    target)
        return self._solve(name, target, self._checked(values))

    def _part_with(self, name):
        return next(p for p in self.parts if name in p.names)

    def undamped_parts(self):
        """Texts of the sub-networks with internal dynamics and no damper.

        A series connection that holds an inerter and a spring but no damper
        is a lossless resonator: it keeps its mode undamped unless the rest
        of the car damps it through the ends.

        Returns
        -------
        list of str
        """
        out = [p for part in self.parts for p in part.undamped_parts()]
        if (isinstance(self, Series) and self.count("damper") == 0
                and self.count("inerter") and self.count("spring")):
            out.insert(0, self.text)
        return out

    def check(self):
        """Refuse a network that cannot be a car's strut; return it.

        Raises
        ------
        ValueError
            Repeated or reserved element names, no damper, or no spring path
            from body to wheel, with what to change.
        """
        names = self.names
        _check_size(len(names), self.text)
        seen = sorted({n for n in names if names.count(n) > 1})
        if seen:
            raise ValueError(f"network {self.text!r}: element name(s) {', '.join(seen)} "
                             "repeat: every element is its own parameter, give it its own name")
        bad = [n for n in names if n in RESERVED + (STATIC,)]
        if bad:
            raise ValueError(f"network {self.text!r}: {', '.join(bad)} is reserved for the "
                             f"vehicle and the static stiffness ({', '.join(RESERVED)}, "
                             f"{STATIC}): rename the element (e.g. k1)")
        if not self.count("damper"):
            raise ValueError(f"network {self.text!r} has no damper: nothing dissipates "
                             "energy and the car would oscillate for ever (marginally "
                             "stable); add a damper c")
        if self._static({n: 1.0 for n in names}) is None:
            raise ValueError(f"network {self.text!r} has no spring path from body to wheel "
                             "(static stiffness 0): the body has no static equilibrium; "
                             "put a spring in parallel")
        return self


@dataclass(frozen=True)
class Element(Network):
    """One spring, damper or inerter.

    Attributes
    ----------
    kind : {"spring", "damper", "inerter"}
    name : str
        Its parameter name.
    """

    kind: str
    name: str

    def __post_init__(self):
        if self.kind not in KINDS.values():
            raise ValueError(f"element kind {self.kind!r}: choose from "
                             f"{', '.join(KINDS.values())}")
        if not isinstance(self.name, str) or not _NAME.match(self.name):
            raise ValueError(f"element name {self.name!r}: give an identifier (a letter, "
                             "then letters, digits or _)")

    @property
    def elements(self):
        return (self,)

    @property
    def parts(self):
        return ()

    @property
    def text(self):
        """The name."""
        return self.name

    def _admittance(self, s, v):
        x = v[self.name]
        return {"spring": x / s, "damper": x + 0 * s, "inerter": x * s}[self.kind]

    def _static(self, v):
        return v[self.name] if self.kind == "spring" else None

    def undamped_parts(self):
        return []

    def _solve(self, name, target, v):
        return target

    def _realise(self, i, j, p):
        return _Lumped(self.kind, p[self.name])._realise(i, j, p)

    @property
    def parameters(self):
        """``{parameter: (default, rule)}``: its name (a tabulated law's own,
        :class:`models.tabulated.Tabulated`)."""
        return {self.name: (DEFAULTS[self.kind], POSITIVE)}

    def value(self, values):
        """Its linear value (N/m, N s/m, kg) from ``{parameter: value}`` (default if absent)."""
        return values.get(self.name, DEFAULTS[self.kind])


def _flatten(cls, parts):
    out = []
    for part in parts:
        if not isinstance(part, Network):
            raise ValueError(f"{cls.__name__.lower()}: {part!r} is not a network; build parts "
                             "with spring(), damper(), inerter(), series(), parallel()")
        out.extend(part.parts if isinstance(part, cls) else (part,))
    if len(out) < 2:
        raise ValueError(f"{cls.__name__.lower()} needs at least two parts, got {len(out)}")
    depth = 1 + max(getattr(p, "_depth", 0) for p in out)
    if depth > MAX_DEPTH:
        raise ValueError(f"{cls.__name__.lower()}: series and parallel connections nested "
                         f"{depth} deep, more than the limit of {MAX_DEPTH}: flatten the network")
    return tuple(out), depth


@dataclass(frozen=True)
class Parallel(Network):
    """Parts side by side between the same two ends: the forces add."""

    parts: tuple = field(default=())

    def __post_init__(self):
        parts, depth = _flatten(Parallel, self.parts)
        object.__setattr__(self, "parts", parts)
        object.__setattr__(self, "_depth", depth)

    @property
    def text(self):
        """``"a | b | ..."``."""
        return " | ".join(p.text for p in self.parts)

    def _admittance(self, s, v):
        return sum(p._admittance(s, v) for p in self.parts)

    def _static(self, v):
        ks = [k for k in (p._static(v) for p in self.parts) if k is not None]
        return sum(ks[1:], ks[0]) if ks else None

    def _solve(self, name, target, v):
        part = self._part_with(name)
        for q in self.parts:
            k = q._static(v) if q is not part else None
            target = target - k if k is not None else target
        return part._solve(name, target, v)

    def _realise(self, i, j, p):
        forces, states = zip(*(part._realise(i, j, p) for part in self.parts))
        return sum(forces[1:], forces[0]), [s for st in states for s in st]


@dataclass(frozen=True)
class Series(Network):
    """Parts in a chain from the body to the wheel: the force is common."""

    parts: tuple = field(default=())

    def __post_init__(self):
        parts, depth = _flatten(Series, self.parts)
        object.__setattr__(self, "parts", parts)
        object.__setattr__(self, "_depth", depth)

    @property
    def text(self):
        """``"a - b - ..."``, a parallel part in parentheses."""
        return " - ".join(f"({p.text})" if isinstance(p, Parallel) else p.text
                          for p in self.parts)

    def _admittance(self, s, v):
        return 1 / sum(1 / p._admittance(s, v) for p in self.parts)

    def _static(self, v):
        ks = [p._static(v) for p in self.parts]
        if any(k is None for k in ks):
            return None
        return 1 / sum(1 / k for k in ks)

    def _solve(self, name, target, v):
        part = self._part_with(name)
        compliance = 1 / target
        for q in self.parts:
            if q is not part:
                k = q._static(v)
                if k is None:
                    raise ValueError(f"spring {name!r} is in series with {q.text!r}, which has "
                                     "no static stiffness: it cannot set the network's")
                compliance = compliance - 1 / k
        if _is_number(compliance) and compliance == 0:  # the others give exactly the target
            return part._solve(name, np.inf, v)
        return part._solve(name, 1 / compliance, v)

    def _realise(self, i, j, p):
        # elements of one kind in series act as one (1/x = sum 1/x_l): lump them, so
        # that no node sits between two springs or two dampers
        lumped = []
        for kind in KINDS.values():
            xs = [p[e.name] for e in self.parts if type(e) is Element and e.kind == kind]
            if xs:
                lumped.append(_Lumped(kind, xs[0] if len(xs) == 1
                                      else 1 / sum(1 / x for x in xs)))
        parts = lumped + [q for q in self.parts if type(q) is not Element]  # tabulated: own
        if len(parts) == 1:
            return parts[0]._realise(i, j, p)
        # the first part between i and a node n, the rest (a series itself) between n and j
        first = parts[0]
        rest = parts[1] if len(parts) == 2 else _Chain(tuple(parts[1:]))
        return _node(self, first, rest, i, j, p)


def _node(chain, first, rest, i, j, p):
    """Realise ``first`` (from i to a new massless node n) in series with ``rest``
    (from n to j): the force on i and the states (name, symbol, rate)."""
    tag = f"n{next(_COUNTER)}"
    n = tuple(ca.SX.sym(f"{q}_{tag}") for q in ("x", "v", "a"))
    f_left, s_left = first._realise(i, n, p)
    f_right, s_right = rest._realise(n, j, p)
    states = s_left + s_right
    R = f_right - f_left  # net force on the massless node
    zero = ca.SX.zeros(1)
    if ca.depends_on(R, n[2]):        # an inerter: a second-order node
        acc = ca.vertcat(n[2], i[2], j[2])
        r = ca.jacobian(R, acc)
        alpha, beta = -r[1] / r[0], -r[2] / r[0]
        rho = -ca.substitute(R, acc, ca.SX.zeros(3)) / r[0]
        w = ca.SX.sym(f"w_{tag}")
        v_n = w + alpha * i[1] + beta * j[1]
        a_n = alpha * i[2] + beta * j[2] + rho
        new = [(f"x_{tag}", n[0], v_n), (f"w_{tag}", w, rho)]
        old, value = ca.vertcat(n[1], n[2]), ca.vertcat(v_n, a_n)
        value = ca.substitute(value, old, value)  # rho holds v_n; v_n no node symbol
    elif ca.depends_on(R, n[1]):      # a damper: a first-order node
        q = ca.jacobian(R, n[1])
        if ca.depends_on(q, n[1]):
            raise ValueError(f"series {chain.text!r}: a tabulated damper fixes the velocity "
                             "of the node beside it, which would need the inverse of its "
                             "curve: put it in parallel with a spring path, or beside a "
                             "linear damper")
        v_n = -ca.substitute(R, n[1], zero) / q
        new = [(f"x_{tag}", n[0], v_n)]
        old, value = n[1], v_n
    else:                             # springs only: the node follows the ends
        q = ca.jacobian(R, n[0])
        if ca.depends_on(q, n[0]):
            raise ValueError(f"series {chain.text!r}: a tabulated spring or stop between "
                             "springs only fixes its node's position through the inverse of "
                             "its curve: put a damper beside it")
        x_n = -ca.substitute(R, n[0], zero) / q
        # its velocity: d/dt x_n(x_i, x_j, states), the states' rates holding v_n
        ends = ca.vertcat(i[0], j[0], *(s[1] for s in states))
        rates = ca.vertcat(i[1], j[1], *(s[2] for s in states))
        rates = ca.substitute(rates, n[0], x_n)
        rhs = ca.mtimes(ca.jacobian(x_n, ends), rates)
        g = ca.jacobian(rhs, n[1])
        v_n = ca.substitute(rhs, n[1], zero) / (1 - g)
        new = []
        old, value = ca.vertcat(n[0], n[1]), ca.vertcat(x_n, v_n)
    out = [(name, sym, ca.substitute(rate, old, value)) for name, sym, rate in new + states]
    f = ca.substitute(f_left, old, value)
    if any(ca.depends_on(e, n[2]) for e in [f] + [s[2] for s in out]):
        raise ValueError(f"series {chain.text!r}: its node acceleration could not be "
                         "eliminated (report this network)")
    return f, out


class _Lumped:
    """Elements of one kind in series as one element of value ``value`` (an expression)."""

    def __init__(self, kind, value):
        self.kind, self.value = kind, value

    def _realise(self, i, j, p):
        k = list(KINDS.values()).index(self.kind)  # spring: x, damper: v, inerter: a
        return self.value * (j[k] - i[k]), []


class _Chain:
    """A series of parts already lumped (realised as given)."""

    text = "(a lumped chain)"

    def __init__(self, parts):
        self.parts = parts

    def _realise(self, i, j, p):
        first = self.parts[0]
        rest = self.parts[1] if len(self.parts) == 2 else _Chain(self.parts[1:])
        return _node(self, first, rest, i, j, p)


class _Counter:
    def __init__(self):
        self.k = 0

    def reset(self):
        self.k = 0

    def __next__(self):
        self.k += 1
        return self.k


_COUNTER = _Counter()


# ----------------------------------------------------------------- builder

def spring(name="k"):
    """A spring (N/m) named ``name``."""
    return Element("spring", name)


def damper(name="c"):
    """A damper (N s/m) named ``name``."""
    return Element("damper", name)


def inerter(name="b"):
    """An inerter (inertance, kg) named ``name``."""
    return Element("inerter", name)


def series(*parts):
    """Parts in series, from the body to the wheel (nested series are flattened)."""
    return Series(parts)


def parallel(*parts):
    """Parts in parallel (nested parallels are flattened)."""
    return Parallel(parts)


# ----------------------------------------------------------------- text form

_TOKEN = re.compile(r"\s*(?:([A-Za-z][A-Za-z0-9_]*)|(.))")


def parse(text):
    """The network of a text form (see the module docstring).

    Parameters
    ----------
    text : str or Network
        E.g. ``"k | c | k2 - b"``; a Network is returned as it is.

    Returns
    -------
    Network

    Raises
    ------
    ValueError
        An unknown character, a name whose first letter is not k, c or b,
        an operator without an operand, unbalanced parentheses, or a
        repeated name, with the position.
    """
    if isinstance(text, Network):
        return text
    if not isinstance(text, str) or not text.strip():
        raise ValueError(f"network {text!r}: give a text such as 'k | c | k2 - b'")
    tokens = []
    for m in _TOKEN.finditer(text.rstrip()):
        name, op = m.groups()
        if op is not None and op not in "|-()":
            raise ValueError(f"network {text!r}: unexpected {op!r} at position {m.start(2)}; "
                             "use names, '|' (parallel), '-' (series) and parentheses")
        tokens.append((name or op, m.start(1) if name else m.start(2)))
    tokens.append(("", len(text)))
    _check_size(sum(tok[0] not in "|-()" for tok in tokens[:-1]), text)
    deepest = max(accumulate((tok == "(") - (tok == ")") for tok, _ in tokens))
    if deepest > MAX_DEPTH:
        raise ValueError(f"network {_short(text)}: parentheses nested {deepest} deep, more "
                         f"than the limit of {MAX_DEPTH}: flatten the network")
    pos = 0

    def fail(why):
        tok, at = tokens[pos]
        got = f"{tok!r}" if tok else "the end"
        raise ValueError(f"network {text!r}: {why} at position {at} (found {got})")

    def alternatives():
        nonlocal pos
        parts = [chain()]
        while tokens[pos][0] == "|":
            pos += 1
            parts.append(chain())
        return parts[0] if len(parts) == 1 else Parallel(tuple(parts))

    def chain():
        nonlocal pos
        parts = [atom()]
        while tokens[pos][0] == "-":
            pos += 1
            parts.append(atom())
        return parts[0] if len(parts) == 1 else Series(tuple(parts))

    def atom():
        nonlocal pos
        tok = tokens[pos][0]
        if tok == "(":
            pos += 1
            inner = alternatives()
            if tokens[pos][0] != ")":
                fail("expected ')'")
            pos += 1
            return inner
        if tok and tok not in "|-()":
            if tok[0] not in KINDS:
                fail(f"element {tok!r} must start with k (spring), c (damper) or b (inerter)")
            pos += 1
            return Element(KINDS[tok[0]], tok)
        fail("expected an element name or '('")

    net = alternatives()
    if tokens[pos][0]:
        fail("expected '|', '-' or the end")
    names = net.names
    seen = sorted({n for n in names if names.count(n) > 1})
    if seen:
        raise ValueError(f"network {text!r}: element name(s) {', '.join(seen)} repeat: "
                         "give every element its own name")
    return net


def _short(text):
    """A network's text for a message, shortened when long."""
    return repr(text if len(text) <= 80 else text[:60] + " ... " + text[-15:])


def _check_size(count, text):
    if count > MAX_ELEMENTS:  # the work of every evaluation and search grows with them
        raise ValueError(f"network {_short(text)}: {count} elements, more than the limit of "
                         f"{MAX_ELEMENTS}: give a smaller network")


# ----------------------------------------------------------------- model

def parameter_names(network, static=None):
    """The parameters of :func:`network_model`.

    Parameters
    ----------
    network : Network or str
    static : str, optional
        The spring expressed from the static stiffness.

    Returns
    -------
    tuple of str
        ``ms, mu, kt``, then the elements' (:attr:`Element.parameters`), with
        :data:`STATIC` in the place of spring ``static`` if given.
    """
    net = parse(network)
    if static is not None:
        net.spring_for(static, 1.0)  # a (linear) spring on a spring path, else ValueError
    return RESERVED + tuple(STATIC if n == static else n for e in net.elements
                            for n in e.parameters)


def network_parameters(network, vehicle="table3", static=None, **values):
    """The parameter dataclass of a network on a vehicle, and an instance.

    Parameters
    ----------
    network : Network or str
    vehicle : str or models.vehicles.Vehicle
    static : str, optional
        A spring expressed from the static stiffness: the field
        :data:`STATIC` (N/m) replaces it (default: the static stiffness of
        the default values).
    **values
        Element values (the :data:`DEFAULTS` of their kind when omitted).

    Returns
    -------
    ParameterSet
        A frozen dataclass with fields :func:`parameter_names` (unit by
        kind), each finite and > 0 (a tabulated law's: by its rules).
    """
    net = parse(network).check()
    car = _vehicle(vehicle)
    names = parameter_names(net, static)[3:]
    unknown = sorted(set(values) - set(names))
    if unknown:
        raise ValueError(f"network {net.text!r} has no element {', '.join(unknown)}"
                         + (f" (the spring {static} is set by {STATIC})" if static else "")
                         + f": choose from {', '.join(names)}")
    own = {n: dr for e in net.elements for n, dr in e.parameters.items()}
    start = net._values({})
    default = {n: float(net.static_stiffness(start)) if n == STATIC else own[n][0]
               for n in names}
    rules = {n: own[n][1] if n in own else POSITIVE for n in RESERVED + names}
    cls = make_dataclass(
        "NetworkParameters",
        [(n, float, field(default=v)) for n, v in car.body.items()]
        + [(n, float, field(default=default[n])) for n in names],
        bases=(ParameterSet,), frozen=True,
        namespace={"_rules": rules,
                   "__post_init__": PassiveParameters.__post_init__,
                   "rules": classmethod(PassiveParameters.rules.__func__),
                   "__doc__": f"Parameters of the network {net.text!r} on {car.name}: "
                              "ms, mu (kg), kt (N/m), springs N/m, dampers N s/m, "
                              f"inerters kg, {STATIC} the static stiffness (N/m)."})
    return cls(**values)


def network_model(network, vehicle="table3", defaults=None, static=None, rolloff=None,
                  **values):
    r"""The quarter car with a network strut, a :class:`~models.model.Model`.

    Parameters
    ----------
    network : Network or str
    vehicle : str or models.vehicles.Vehicle
        The masses and tyre (Table 3 by default).
    defaults : ParameterSet, optional
        Default parameters (from :func:`network_parameters` with ``vehicle``,
        ``static`` and ``values`` when omitted).
    static : str, optional
        A spring on a spring path that is not a parameter: it is solved from
        the parameter :data:`STATIC`, the static stiffness
        (:meth:`Network.spring_for`), so that a problem that fixes
        :data:`STATIC` compares designs at equal static stiffness.
    rolloff : float, optional
        Corner frequency :math:`f_r` (Hz, > 0) of a first-order low-pass
        between the road and the tyre, :math:`\dot x_c = 2\pi f_r (x_o -
        x_c)`, the tyre's enveloping of short road wavelengths: the tyre
        force is :math:`k_t (x_c - x_u)` and the outputs ``tire_deflection``
        and ``dtl`` are those of :math:`x_c`. A white road velocity then
        rolls off above :math:`f_r` (state ``xc``, last). None: the tyre
        follows the road.
    **values
        Element values of the defaults.

    Returns
    -------
    Model
        ``f: (x, u = xo, p) -> (xdot, y)`` with states ``xs, vs, xu, vu`` then
        the internal nodes (``x_n<k>`` positions, ``w_n<k>`` inerter
        velocities), parameters ``ms, mu, kt`` then the elements, and the
        outputs of :data:`models.model.OUTPUTS`, then ``strut_force`` (the
        strut's force on the body, N: ``ms * acc``), ``<name>_force`` (a
        tabulated element joining body and wheel, N) and ``x_n<k>_travel``
        (each internal node's position relative to the body, m).

    Raises
    ------
    ValueError
        An invalid network (:meth:`Network.check`), or a car that is not
        asymptotically stable at ``defaults``, naming the undamped parts.
    """
    net = parse(network).check()
    if rolloff is not None and not (is_real(rolloff) and 0 < rolloff < np.inf):
        raise ValueError(f"rolloff = {rolloff!r} Hz: give a finite corner frequency > 0 "
                         "(or None for no roll-off)")
    defaults = (defaults if defaults is not None
                else network_parameters(net, vehicle, static, **values))
    names = parameter_names(net, static)
    if tuple(defaults.names()) != names:
        raise ValueError(f"defaults have the fields {defaults.names()}; the network "
                         f"{net.text!r} needs {names}")
    x4 = ca.SX.sym("x", 4)
    xs, vs, xu, vu = ca.vertsplit(x4)
    u = ca.SX.sym("u", 1)
    p = ca.SX.sym("p", len(names))
    ps = dict(zip(names, ca.vertsplit(p)))
    if static is not None:
        ps[static] = net.spring_for(static, ps.pop(STATIC), ps)
        at = float(net.spring_for(static, defaults.kstatic, defaults.as_dict()))
        if not 0 < at < np.inf:  # inf: the springs in series give the target by themselves
            raise ValueError(f"network {net.text!r}: no positive {static} gives the static "
                             f"stiffness {defaults.kstatic:g} N/m with {defaults.as_dict()} "
                             f"({static} = {at:g}{': it would have to be rigid' * (at > 0)}): "
                             "a spring in parallel is stiffer, or one in series softer, than "
                             "(or as stiff as) the target; change it or the target")
    acc = ca.SX.sym("as"), ca.SX.sym("au")
    _COUNTER.reset()
    strut, internal = net._realise((xs, vs, acc[0]), (xu, vu, acc[1]), ps)
    forces = [(e.name, e.realised[-1]) for e in net.elements if getattr(e, "realised", None)
              and not _has_free(e.realised[-1], [x4, p])]  # tabulated, body to wheel
    # m_s a_s = F, m_u a_u = kt (xo - xu) - F, F affine in (a_s, a_u)
    a = ca.vertcat(*acc)
    xc = ca.SX.sym("xc")
    road = u[0] if rolloff is None else xc  # where the tyre touches
    E = ca.vertcat(ps["ms"] * acc[0] - strut, ps["mu"] * acc[1] - ps["kt"] * (road - xu) + strut)
    J = ca.jacobian(E, a)
    E0 = ca.substitute(E, a, ca.SX.zeros(2))
    det = J[0, 0] * J[1, 1] - J[0, 1] * J[1, 0]
    sol = ca.vertcat(-(J[1, 1] * E0[0] - J[0, 1] * E0[1]) / det,
                     -(J[0, 0] * E0[1] - J[1, 0] * E0[0]) / det)
    internal = _used(internal, [strut])
    z = ca.vertcat(*(s[1] for s in internal)) if internal else ca.SX(0, 1)
    zdot = [ca.substitute(s[2], a, sol) for s in internal]
    xdot = ca.vertcat(vs, sol[0], vu, sol[1], *zdot)
    y = ca.vertcat(*quarter_car_outputs(xs, xu, road, sol[0], sol[1], ps["kt"]),
                   ca.substitute(strut, a, sol),  # the strut's force on the body
                   *(f for _, f in forces))
    x = ca.vertcat(x4, z)
    xsym = ca.SX.sym("x", x.numel())
    xdot, y = (ca.substitute(e, x, xsym) for e in (xdot, y))
    kept = list(range(len(internal)))
    while True:  # a floating chain's velocity is an equilibrium once its position is gone
        xsym, xdot, y, keep = _quotient(xsym, xdot, y, ca.vertcat(u, xc), p, defaults)
        if len(keep) == len(kept):
            break
        kept = [kept[i] for i in keep]
    extra = ()
    if rolloff is not None:  # the contact point, last state
        xdot = ca.vertcat(xdot, 2 * np.pi * rolloff * (u[0] - xc))
        xsym, extra = ca.vertcat(xsym, xc), ("xc",)
        x = ca.SX.sym("x", xsym.numel())
        xdot, y, xsym = ca.substitute(xdot, xsym, x), ca.substitute(y, xsym, x), x
    states = ("xs", "vs", "xu", "vu") + _renumber([internal[i][0] for i in kept]) + extra
    nodes = [i for i, name in enumerate(states) if name.startswith("x_n")]
    y = ca.vertcat(y, *(xsym[i] - xsym[0] for i in nodes))  # node positions from the body
    f = ca.Function("network", [xsym, u, p], [xdot, y], ["x", "u", "p"], ["xdot", "y"])
    outputs = (OUTPUTS + ("strut_force",) + tuple(f"{n}_force" for n, _ in forces)
               + tuple(f"{states[i]}_travel" for i in nodes))
    label = net.text + (f", roll-off {rolloff:g} Hz" if rolloff is not None else "")
    stiffness = ca.Function("static_stiffness", [p], [net.static_stiffness(ps)], ["p"], ["k"])
    # a strut for other cars, unless a floating chain was taken out (its quotient is
    # the quarter car's) or a roll-off (the quarter car's tyre) is part of the model
    piece = (network_strut(net, static, defaults)
             if len(kept) == len(internal) and rolloff is None else None)
    model = Model(f"network({label})", f, states, ("xo",), outputs, names, defaults,
                  quarter_car_load(names), stiffness=stiffness, strut=piece)
    A = model.linearize(model.p())[0]
    if not np.all(np.isfinite(A)):
        raise ValueError(f"network {net.text!r}: its equations of motion are not finite at "
                         f"{defaults.as_dict()} (a value too large or too small for floating "
                         "point): give values of a real car's size")
    lam = np.linalg.eigvals(A)
    if not np.all(lam.real < -1e-9 * max(1.0, np.abs(lam).max())):
        worst = lam[np.argmax(lam.real)]
        parts = net.undamped_parts()
        raise ValueError(f"network {net.text!r}: the car is not asymptotically stable at "
                         f"{defaults.as_dict()} (eigenvalue {worst:.4g}, "
                         f"{abs(worst) / (2 * np.pi):.3g} Hz, not damped)"
                         + (f"; undamped part(s): {', '.join(parts)}: add a damper"
                            if parts else ""))
    return model


def network_strut(network, static=None, defaults=None):
    """The network as a :class:`models.strut.Strut`, for any car.

    The realisation of :func:`network_model` between the strut's body point and
    its wheel (internal nodes as states, in the order of the quarter car's).

    Parameters
    ----------
    network : Network or str
    static : str, optional
        A spring solved from :data:`STATIC` (as for :func:`network_model`).
    defaults : ParameterSet, optional
        Where the default element values come from (:func:`network_parameters`).

    Returns
    -------
    models.strut.Strut
        Parameters :func:`parameter_names` without ``ms, mu, kt``; output
        ``x_n<k>_travel`` for each internal node (m, from the body point).
    """
    net = parse(network).check()
    names = parameter_names(net, static)[3:]
    defaults = defaults if defaults is not None else network_parameters(net, static=static)
    state_names = []

    def law(b, w, z, P, load):
        ps = dict(P)
        if static is not None:
            ps[static] = net.spring_for(static, ps.pop(STATIC), ps)
        _COUNTER.reset()
        force, internal = net._realise(b, w, ps)
        internal = _used(internal, [force])
        names_ = _renumber([s[0] for s in internal])
        state_names.extend(names_)
        sub = [s[1] for s in internal]
        rates = [s[2] for s in internal]
        if z is None:  # the first pass: the state names only
            return force, rates, []
        zs = z
        if sub:
            old, new = ca.vertcat(*sub), ca.vertcat(*zs)
            force = ca.substitute(force, old, new)
            rates = ca.vertsplit(ca.substitute(ca.vertcat(*rates), old, new))
        nodes = [zs[i] - b[0] for i, n in enumerate(names_) if n.startswith("x_n")]
        return force, rates, nodes
    # the states are known once the network is realised: a first pass counts them
    probe = {n: ca.SX.sym(n) for n in names}
    zero = (ca.SX.sym("xb"), ca.SX.sym("vb"), ca.SX.sym("ab"))
    law(zero, tuple(ca.SX.sym(f"{q}w") for q in "xva"), None, probe, 0)
    states = tuple(state_names)
    state_names.clear()
    outputs = tuple(f"{n}_travel" for n in states if n.startswith("x_n"))
    return _strut(f"network({net.text})", law, states, names, outputs,
                  defaults={n: float(getattr(defaults, n)) for n in names},
                  rules={n: POSITIVE for n in names})


def _has_free(e, symbols):
    """True when ``e`` depends on a symbol other than those of ``symbols``."""
    try:
        return ca.Function("probe", symbols, [e]).has_free()
    except RuntimeError:
        return True


def _used(internal, outputs):
    """The internal states something other than their own rate depends on."""
    keep = list(internal)
    while True:
        drop = [s for s in keep
                if not any(ca.depends_on(e, s[1]) for e in outputs)
                and not any(ca.depends_on(t[2], s[1]) for t in keep if t is not s)]
        if not drop:
            return keep
        keep = [s for s in keep if s not in drop]


def _quotient(x, xdot, y, u, p, defaults, seed=0):
    """Drop the internal-state directions that are equilibria nothing observes.

    A chain of nodes joined to the rest by dampers or inerters only can
    translate as a whole without stretching a spring (``k | c - k2 - c2``,
    ``k | b - (k2 | c) - b2``): its common position is a direction ``N``
    with ``A N = 0`` and ``C N = 0``, an eigenvalue 0 that would make the
    car marginally stable. ``N`` is the null space of the internal columns of
    ``[A; C]`` (the same at two random designs, so structural; applied until
    none is left, as the chain's common velocity is such a direction once its
    position is gone); the states
    ``z`` are replaced by ``q = z_keep - K z_drop`` with ``K = N_keep
    N_drop^{-1}`` (rounded to integers where it is one).

    Returns
    -------
    x, xdot, y, kept
        The new state symbol and expressions, and the indices (among the
        internal states) of the states kept.
    """
    n_int = x.numel() - 4
    if n_int == 0:
        return x, xdot, y, []
    jac = ca.Function("internal_columns", [x, u, p], [ca.jacobian(ca.vertcat(xdot, y), x)[:, 4:]])
    rng = np.random.default_rng(seed)
    p0 = np.array([float(getattr(defaults, n)) for n in defaults.names()])
    G1, G2 = (np.array(jac(0, 0, p0 * rng.uniform(0.5, 2.0, p0.size))) for _ in range(2))
    _, sv, Vt = np.linalg.svd(G1)
    tol = 1e-10 * max(sv.max(initial=0.0), 1.0)
    rank = int(np.sum(sv > tol))
    N = Vt[rank:].T                                      # (n_int, r)
    if N.shape[1] == 0 or np.abs(G2 @ N).max() > 1e-8 * np.abs(G2).max():
        return x, xdot, y, list(range(n_int))
    # the r internal states to drop: pivots of N's rows
    _, _, piv = _pivots(N)
    drop = sorted(piv)
    keep = [i for i in range(n_int) if i not in drop]
    K = N[keep] @ np.linalg.inv(N[drop])
    K = np.where(np.abs(K - np.round(K)) < 1e-9, np.round(K), K)
    q = ca.SX.sym("x", 4 + len(keep))
    full = ca.SX.zeros(x.numel())
    full[:4] = q[:4]
    for j, i in enumerate(keep):
        full[4 + i] = q[4 + j]
    xdot, y = (ca.substitute(e, x, full) for e in (xdot, y))
    rates = xdot[4:]
    qdot = ca.vertcat(*(rates[i] - sum(K[j, m] * rates[d] for m, d in enumerate(drop))
                        for j, i in enumerate(keep)))
    return q, ca.vertcat(xdot[:4], qdot), y, keep


def _pivots(N):
    """Row indices of N that form an invertible square block (greedy, by size)."""
    chosen, basis = [], np.zeros((0, N.shape[1]))
    for i in np.argsort(-np.abs(N).max(axis=1), kind="stable"):
        trial = np.vstack([basis, N[i]])
        if np.linalg.matrix_rank(trial, tol=1e-9) > len(chosen):
            chosen.append(int(i))
            basis = trial
        if len(chosen) == N.shape[1]:
            break
    return None, None, chosen


def _renumber(names):
    """Node tags ``n<k>`` renumbered 1, 2, ... in the order of the states."""
    tags = list(dict.fromkeys(n.split("_")[1] for n in names))
    new = {t: f"n{i + 1}" for i, t in enumerate(tags)}
    return tuple(f"{n.split('_')[0]}_{new[n.split('_')[1]]}" for n in names)
