"""Structures of series-parallel networks: every reduced network of n elements,
the canonical key of a structure, and the smaller networks a network contains as
the limits of its elements (its special cases).

A network (:mod:`models.network`) is a multiset of parts per connection, so a
structure has one canonical key (:func:`canonical`); :func:`structures` lists
the keys of n elements once and :func:`from_key` builds the network of a key.
:func:`special_cases` gives, for each element set to zero or infinity, the
reduced network it reaches and which of its elements play the smaller
network's: the nesting the structure search checks its optima against.
"""

from dataclasses import dataclass

from .network import KINDS, Element, Network, Parallel, Series, parse

__all__ = ["structures", "canonical", "from_key", "special_cases", "SpecialCase"]


def structures(n):
    """Every reduced series-parallel network of exactly ``n`` elements, once.

    Series and parallel connections are commutative for the port, so a
    network is one multiset of parts per connection; it is *reduced* when no
    connection holds two elements of one kind side by side (two springs in
    series are one spring). Elements are named by kind in the order of the
    text: ``k1, k2, ..., c1, ..., b1, ...``.

    Parameters
    ----------
    n : int
        Number of elements, >= 1.

    Returns
    -------
    list of Network
        In a fixed order (sorted canonical keys); not checked for validity
        (see :meth:`Network.check`).
    """
    if not (isinstance(n, int) and n >= 1):
        raise ValueError(f"structures: n = {n!r} must be an integer >= 1")
    keys = _shapes(1, "") if n == 1 else sorted(set(_shapes(n, "S") + _shapes(n, "P")))
    return [from_key(key) for key in keys]


def canonical(net):
    """The canonical key of a network's structure: kinds, connections, sorted parts.

    Parameters
    ----------
    net : Network or str

    Returns
    -------
    str
        E.g. ``"P(S(b,k),c,k)"`` for ``"k | c | k2 - b"``; two networks that
        differ only by the order of parts or the names have the same key.
    """
    net = parse(net)
    if isinstance(net, Element):
        return {v: k for k, v in KINDS.items()}[net.kind]
    top = "S" if isinstance(net, Series) else "P"
    return f"{top}(" + ",".join(sorted(canonical(p) for p in net.parts)) + ")"


@dataclass(frozen=True)
class SpecialCase:
    """A smaller network that a network reaches in the limit of some of its elements.

    Attributes
    ----------
    network : Network
        The reduced network, with the names of the original's elements it keeps.
    key : str
        Its canonical structure (:func:`canonical`), that of a network of
        :func:`structures`.
    names : dict
        ``{name in structures(...)'s network of key: name in network}``: which
        element of the original plays each element of the structure built from
        ``key`` (:func:`structures` names them by kind in text order).
    limits : dict
        ``{element: "zero" | "infinity"}`` of the original's elements it drops:
        the one set to a limit and those merged into a like element beside them
        (in parallel: zero, their values added to the kept one's; in series:
        infinity, their compliances added).
    """

    network: object
    key: str
    names: dict
    limits: dict


def special_cases(network):
    """The networks of one element fewer (or less) a network contains as limits.

    Setting an element to zero opens it (it carries no force: a series chain
    through it drops out of its parallel connection) and to infinity makes it
    rigid (its ends move together: it drops out of its series chain, a parallel
    connection holding it becomes rigid); like elements then side by side in one
    connection act as one (:func:`structures`' reduction). Every design of the
    smaller network is the limit of designs of the original with the dropped
    elements at their limits and the kept ones at its values
    (:attr:`SpecialCase.names`).

    Parameters
    ----------
    network : Network or str

    Returns
    -------
    list of SpecialCase
        One per element and limit whose result is a network with at least one
        element (a rigid or an open strut is none), once per canonical key
        and kept-element mapping; not checked for validity.
    """
    net = parse(network)
    out, seen = [], set()
    for e in net.elements:
        for limit in ("zero", "infinity"):
            limits = {e.name: limit}
            reduced = _reduce(_drop(net, e.name, limit), limits)
            if not isinstance(reduced, Network):
                continue
            key = canonical(reduced)
            built = from_key(key)
            names = dict(zip(_leaves(built), _leaves(reduced)))
            tag = (key, tuple(sorted(names.items())), tuple(sorted(limits.items())))
            if tag not in seen:
                seen.add(tag)
                out.append(SpecialCase(reduced, key, names, limits))
    return out


def _drop(node, name, limit):
    """``node`` with element ``name`` at ``limit``: a Network, "open" or "rigid"."""
    if isinstance(node, Element):
        return ("open" if limit == "zero" else "rigid") if node.name == name else node
    parts = [_drop(p, name, limit) for p in node.parts]
    if isinstance(node, Parallel):
        if "rigid" in parts:
            return "rigid"
        parts = [p for p in parts if p != "open"]
        empty = "open"
    else:
        if "open" in parts:
            return "open"
        parts = [p for p in parts if p != "rigid"]
        empty = "rigid"
    if not parts:
        return empty
    return parts[0] if len(parts) == 1 else type(node)(tuple(parts))


def _reduce(node, limits):
    """Merge like elements side by side in one connection (the first kept, the others
    to ``limits``: zero in parallel, infinity in series), until none are."""
    if not isinstance(node, Network) or isinstance(node, Element):
        return node
    parts = [_reduce(p, limits) for p in node.parts]
    kept, kinds = [], set()
    for p in parts:
        if isinstance(p, Element):
            if p.kind in kinds:
                limits[p.name] = "zero" if isinstance(node, Parallel) else "infinity"
                continue
            kinds.add(p.kind)
        kept.append(p)
    if len(kept) == 1:
        return kept[0]
    return type(node)(tuple(kept))


def _leaves(net):
    """Element names in the canonical order of the structure (parts sorted by key)."""
    if isinstance(net, Element):
        return [net.name]
    return [n for p in sorted(net.parts, key=canonical) for n in _leaves(p)]


def _partitions(n, largest=None):
    """Partitions of n into >= 2 parts of at most ``largest`` (default n - 1),
    each non-increasing, as tuples."""
    largest = n - 1 if largest is None else largest
    out = []
    for first in range(min(n - 1, largest), 0, -1):
        rest = n - first
        if rest <= first:
            out.append((first, rest))
        out.extend((first,) + tail for tail in _partitions(rest, first))
    return out


_SHAPES = {}


def _shapes(n, top):
    """Canonical keys of the reduced networks of ``n`` elements whose top
    connection is ``top`` (``"S"`` or ``"P"``); for ``n == 1`` the kinds."""
    from collections import Counter
    from itertools import combinations_with_replacement, product
    if n == 1:
        return tuple(KINDS)
    if (n, top) in _SHAPES:
        return _SHAPES[n, top]
    other = "P" if top == "S" else "S"
    out = set()
    for sizes in _partitions(n):
        pools = [list(combinations_with_replacement(
            sorted(_shapes(1, "") if size == 1 else _shapes(size, other)), count))
            for size, count in Counter(sizes).items()]
        for choice in product(*pools):
            parts = [q for group in choice for q in group]
            single = [q for q in parts if len(q) == 1]
            if len(single) == len(set(single)):     # reduced: no two like elements side by side
                out.add(f"{top}(" + ",".join(sorted(parts)) + ")")
    _SHAPES[n, top] = tuple(sorted(out))
    return _SHAPES[n, top]


def from_key(key):
    """The network of a canonical key (:func:`canonical`), elements named by kind in
    text order, as :func:`structures` names them.

    Parameters
    ----------
    key : str

    Returns
    -------
    models.network.Network
    """
    count = {k: 0 for k in KINDS}
    pos = 0

    def node():
        nonlocal pos
        ch = key[pos]
        if ch in KINDS:
            pos += 1
            count[ch] += 1
            return Element(KINDS[ch], f"{ch}{count[ch]}")
        pos += 2                                    # "S(" or "P("
        parts = [node()]
        while key[pos] == ",":
            pos += 1
            parts.append(node())
        pos += 1                                    # ")"
        return (Series if ch == "S" else Parallel)(tuple(parts))
    return node()
