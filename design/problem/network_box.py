"""The box and start of a network strut's free elements at a static stiffness.

The rules are the networks study's (``studies/networks.py``, its docstring: the
physical box of :func:`default_bounds` and :func:`start`, the search box of
:func:`search_bounds` and :func:`search_start`); :func:`network_for` builds the
quarter car at them. Shared by that study, the half car's network axles and the
semi-active network strut (:func:`design.optimize.semi_active.semi_active_problem`).
"""

import math

import numpy as np

from models.network import BOUNDS, DEFAULTS, STATIC, network_model

SPAN = 1e5
"""The search box: each element within this factor either side of its kind's scale."""


def static_spring(net):
    """The first spring of ``net`` on a spring path (the one solved from the stiffness)."""
    for e in net.elements:
        if e.kind == "spring":
            try:
                net.spring_for(e.name, 1.0)
                return e.name
            except ValueError:
                continue
    raise ValueError(f"network {net.text!r} has no spring path from body to wheel")


def spring_side(net, static, K, name):
    """Where the spring ``name`` sits against the spring ``static`` solved from the static
    stiffness ``K``.

    Parameters
    ----------
    net : models.network.Network
    static : str
        The spring solved from the stiffness (:func:`static_spring`).
    K : float
        The static stiffness, N/m.
    name : str
        Another spring of ``net``.

    Returns
    -------
    str or None
        ``"series"`` (the solved spring must then be stiffer than ``K``), ``"beside"``
        (it takes part of ``K``) or None (the solved spring does not depend on it).
    """
    ones = {n: 1e3 for n in net.names}
    moves = (net.spring_for(static, K, {**ones, name: 1e3})
             != net.spring_for(static, K, {**ones, name: 2e3}))
    if not moves:
        return None
    return "series" if net.spring_for(static, K, {**ones, name: 1e15}) > 0 else "beside"


def default_bounds(net, static, K):
    """Bounds of the free elements of ``net`` at static stiffness ``K`` (see the docstring)."""
    out = {}
    for e in net.elements:
        if e.name == static:
            continue
        lo, hi = BOUNDS[e.kind]
        if e.kind == "spring":
            hi = max(hi, 20 * K)
            side = spring_side(net, static, K, e.name)
            if side == "series":
                lo = 1.05 * K                              # in series with the solved spring
            elif side == "beside":
                hi = 0.95 * K                              # beside it
        out[e.name] = (lo, hi)
    return out


def start(net, bounds):
    """The kind's default value clipped into the middle 90 % of each range."""
    kinds = {e.name: e.kind for e in net.elements}
    return {n: float(np.clip(DEFAULTS[kinds[n]], lo + 0.05 * (hi - lo), hi - 0.05 * (hi - lo)))
            for n, (lo, hi) in bounds.items()}


def search_bounds(net, static, K, car):
    """The search box of the free elements of ``net`` (see the docstring)."""
    scale = {"spring": K, "damper": math.sqrt(K * car.ms), "inerter": car.ms}
    out = {}
    for e in net.elements:
        if e.name == static:
            continue
        lo, hi = scale[e.kind] / SPAN, scale[e.kind] * SPAN
        if e.kind == "spring":
            side = spring_side(net, static, K, e.name)
            if side == "series":
                lo = (1 + 1 / SPAN) * K                    # in series with the solved spring
            elif side == "beside":
                hi = (1 - 1 / SPAN) * K                    # beside it
        out[e.name] = (lo, hi)
    return out


def search_start(net, bounds, K, car):
    """Each element at its kind's scale (the search box's centre), within the box."""
    scale = {"spring": K, "damper": math.sqrt(K * car.ms), "inerter": car.ms}
    kinds = {e.name: e.kind for e in net.elements}
    return {n: float(np.clip(scale[kinds[n]], lo * (hi / lo) ** 0.05, lo * (hi / lo) ** 0.95))
            for n, (lo, hi) in bounds.items()}


def network_for(net, car, K, rolloff=None, search=False):
    """The quarter car of ``net`` on ``car`` at static stiffness ``K``, its solved
    spring and the box of its free elements (the docstring's rules; ``search``: the
    search box), at the start's values: ``(model, static, bounds)``.

    Parameters
    ----------
    net : models.network.Network
    car : models.vehicles.Vehicle
    K : float
        The static stiffness, N/m.
    rolloff : float, optional
        Hz (:func:`models.network.network_model`).
    search : bool
        The search box and start (:func:`search_bounds`, :func:`search_start`).

    Raises
    ------
    ValueError
        No spring path, or a car that is not stable at the start (from
        :func:`models.network.network_model`).
    """
    static = static_spring(net)
    bounds = search_bounds(net, static, K, car) if search else default_bounds(net, static, K)
    x0 = search_start(net, bounds, K, car) if search else start(net, bounds)
    try:
        model = network_model(net, car, static=static, rolloff=rolloff or None,
                              **{STATIC: K}, **x0)
    except ValueError:  # like parts with like values can share a mode no end sees: spread them
        x0 = {n: v * (1 + 0.1 * i) if bounds[n][0] <= v * (1 + 0.1 * i) <= bounds[n][1] else v
              for i, (n, v) in enumerate(x0.items())}
        model = network_model(net, car, static=static, rolloff=rolloff or None,
                              **{STATIC: K}, **x0)
    return model, static, bounds
