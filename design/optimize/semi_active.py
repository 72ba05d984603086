r"""Semi-active design problems: a law's gains (and the damper) on a vehicle.

:func:`semi_active_problem` is a :class:`~design.problem.problem.TimeDomainProblem`
of the semi-active car (:func:`models.semi_active.semi_active`) with

* the law's gains as design variables, in bounds scaled to the vehicle
  (:func:`gain_bounds`; ``free`` adds ``c_min``, ``c_max``, ``k1``,
  ``bandwidth``), the cost normalised by the vehicle's reference passive car;
* a warm-up (:data:`WARMUP`): every road is simulated :data:`WARMUP` seconds
  longer and the criteria are taken after it (:func:`warmed`). The start is
  the stationary sample of the car linearised at the damper's mid range
  (:class:`design.evaluate.start.CompanionStart`): it removes the bulk of the
  transient, the warm-up the rest. Measured on 100 seeds of 2 s windows
  (table3, skyhook, class D; the same window after a 10 s lead-in from rest
  as the reference, so the road is common): without a warm-up the mean
  squares are 11-20 % high (from rest 13-17 % low), after 1 s 1-3 %, after
  2 s within 0.5 % (their standard error).

With ``network`` and ``damper`` the strut is a network of :mod:`models.network`
whose damper ``damper`` is the valve (:func:`models.semi_active.semi_active_network`),
at the vehicle's static stiffness ``k1`` (the first spring on a spring path solved
from it); its other elements keep the start of :mod:`design.problem.network_box`,
and ``free`` may name them (in that module's box).

On a half car (a :class:`models.vehicles.HalfCar` as ``vehicle``) the law goes at
each axle of ``axles``, its gains per axle, the start the companion's exact delayed
one (:class:`design.evaluate.delayed.DelayedStart`), the cost normalised by the
vehicle's passive half car.

:func:`law_for` gives a built-in law, ``clipped_optimal`` with the LQ gain of
the limit of :mod:`design.optimize.limits` for the vehicle and road (the
controller of :func:`~design.optimize.limits.limit` at the reference car's
travel and RMS acceleration).
"""

import functools
import math

from design.paper import RANDOM, WEIGHTS
from design.problem.problem import TimeDomainProblem
from models import passive
from models.laws import LAWS, clipped_optimal, law as named_law
from models.semi_active import semi_active, semi_active_network, semi_active_parameters
from models.vehicles import HalfCar, vehicle as named_vehicle

__all__ = ["WARMUP", "FREE", "gain_bounds", "law_for", "warmed", "semi_active_strut",
           "semi_active_problem",
           "half_car_design",
           "lq_controller", "start_bias", "sharpness_continuation", "held_out"]

WARMUP = 2.0
"""Warm-up of every semi-active simulation, s (simulated, not counted)."""

FREE = ("c_min", "c_max", "k1", "bandwidth")
"""Strut parameters that a problem may free besides the gains."""

_SCALED = {"c_sky": ("damping", 1.0, (0.0, 3.0)), "c_gnd": ("damping", 0.25, (0.0, 3.0)),
           "alpha": ("frequency", 2.0, (0.2, 10.0))}
"""Built-in gains scaled to the vehicle: (kind, default, bounds) as multiples of the
critical damping 2 sqrt(k1 ms) or the body frequency sqrt(k1/ms)."""


def gain_bounds(law, params):
    """Defaults and bounds of a law's gains on a car: ``({gain: default}, {gain: (lo, hi)})``.

    The built-in damping gains scale with the critical damping
    :math:`2\\sqrt{k_1 m_s}`, ``alpha`` with the body frequency
    :math:`\\sqrt{k_1/m_s}`; ``c`` (the constant law) lies in the damper's range
    ``[c_min, c_max]`` (the passive car with ``c`` free in that range);
    other gains keep their :class:`models.laws.Gain`.

    Parameters
    ----------
    law : models.laws.Law
    params : ParameterSet
        The car (``ms``, ``k1``, ``c_min``, ``c_max``).
    """
    crit, omega = 2 * math.sqrt(params.k1 * params.ms), math.sqrt(params.k1 / params.ms)
    defaults, bounds = {}, {}
    for name, gain in law.gains.items():
        if name == "c" and law is LAWS["constant"]:
            defaults[name] = min(max(gain.default, params.c_min), params.c_max)
            bounds[name] = (params.c_min, params.c_max)
        elif name in _SCALED and law is LAWS.get(law.name):
            kind, d, (lo, hi) = _SCALED[name]
            unit = crit if kind == "damping" else omega
            defaults[name], bounds[name] = d * unit, (lo * unit, hi * unit)
        else:
            defaults[name], bounds[name] = gain.default, tuple(gain.bounds)
    return defaults, bounds


@functools.lru_cache(maxsize=16)
def lq_controller(vehicle="table3", road=None, weights=WEIGHTS, search=True):
    """The limit's LQ design (:func:`design.optimize.limits.limit`) of a vehicle.

    At the reference passive car's RMS travel and (Wk) RMS acceleration, as
    the limits study.

    Parameters
    ----------
    vehicle : str or models.vehicles.Vehicle
    road : models.road.RandomRoad, optional
        With ``f0 = 0`` (default: :data:`design.paper.RANDOM`'s road).
    weights : design.problem.cost.Weights
    search : bool
        The limit's search (:func:`~design.optimize.limits.limit`); False: none,
        the LQ design at unit weights on the normalised mean squares (and 1e-2 on
        the unweighted acceleration with Wk), a quick stand-in.

    Returns
    -------
    design.optimize.limits.Limit
    """
    from design.optimize.limits import Limit, limit, lq, passive_reference
    from design.problem.cost import weighted_cost
    road = RANDOM.road_model() if road is None else road
    v = named_vehicle(vehicle)
    ref = passive_reference(v, road)
    acc_max = ref["acc_rms"] if weights.measure == "acc_wk" else None
    if not search:
        acc = weights.keys[0][:-4]
        rho = {acc: 1 / ref[weights.keys[0]] ** 2, "dtl": 1 / ref["dtl_rms"] ** 2,
               "sws": 1 / ref["sws_rms"] ** 2}
        if acc == "acc_wk":
            rho["acc"] = 1e-2 / ref["acc_rms"] ** 2
        best = lq(v, road, rho)
        return Limit(float(weighted_cost(best.rms, ref, weights)), best, rho, None, None,
                     1e-2 if acc == "acc_wk" else 0.0, 1)
    return limit(v, road, weights, reference=ref, sws_max=ref["sws_rms"], acc_max=acc_max)


def law_for(name, vehicle="table3", road=None, weights=WEIGHTS, search=True):
    """A built-in law by name; ``clipped_optimal`` with the LQ gain of the vehicle's limit.

    Parameters
    ----------
    name : str or models.laws.Law
    vehicle : str or models.vehicles.Vehicle
    road : models.road.RandomRoad, optional
        For ``clipped_optimal`` (default: the class-D road of :data:`design.paper.RANDOM`).
    weights : design.problem.cost.Weights
    search : bool
        The limit's search (:func:`lq_controller`).
    """
    if name == "clipped_optimal":
        return clipped_optimal(lq_controller(named_vehicle(vehicle), road, weights,
                                             search).best.K)
    return named_law(name)


def warmed(scenario, warmup=WARMUP):
    """``scenario`` simulated ``warmup`` s longer, its criteria after the warm-up.

    Parameters
    ----------
    scenario : design.problem.scenario.Scenario
        Its ``horizon`` is the measured time (a window of its own is refused).
    warmup : float
        s, >= 0 and a multiple of ``dt``.
    """
    if scenario.window is not None:
        raise ValueError("warmed: the scenario has a window already; give the measured "
                         "horizon and the warm-up instead")
    if not (isinstance(warmup, (int, float)) and math.isfinite(warmup) and warmup >= 0):
        raise ValueError(f"warm-up = {warmup!r} s must be a finite number >= 0")
    if warmup == 0:
        return scenario
    return scenario.replace(horizon=scenario.horizon + warmup,
                            window=(warmup, scenario.horizon + warmup))


def semi_active_strut(law, car, smooth=False, values=None, network=None, damper=None,
                      tag=None):
    """The semi-active quarter car of a design problem, its values and its box.

    Parameters
    ----------
    law : models.laws.Law
    car : models.vehicles.Vehicle
        The vehicle (a half car's corner).
    smooth : bool
    values : mapping, optional
        Parameter values; with ``tag`` (a half car's axle suffix, ``"_f"``) those of
        this strut's parameters, ``name + tag`` before ``name``, the others ignored.
    network : str or models.network.Network, optional
        A network strut whose damper ``damper`` is the valve
        (:func:`models.semi_active.semi_active_network`), at the car's static
        stiffness ``k1``; its other elements at the start of
        :func:`design.problem.network_box.network_for`.
    damper : str, optional
        One of the network's dampers (given with ``network`` only).

    Returns
    -------
    model : models.Model
    params : ParameterSet
        Its values: the gains' defaults (:func:`gain_bounds`), then ``values``.
    box : dict
        ``{name: (lo, hi)}`` of the gains and every parameter that ``free`` may name.
    freeable : tuple of str
        Those parameters: :data:`FREE` (without ``k1`` in a network, whose static
        stiffness is the car's), then the network's other elements.

    Raises
    ------
    ValueError
        ``damper`` without ``network`` or the reverse, a damper that is not one of
        the network's.
    """
    from design.problem.network_box import network_for
    from models.network import STATIC, parse
    values = dict(values or {})
    plain = semi_active_parameters(law, car, smooth)
    defaults, box = gain_bounds(law, plain)
    if (network is None) != (damper is None):
        raise ValueError("network and damper go together: give the network and the one of "
                         "its dampers that is the valve, or neither")
    others, nbox = {}, {}
    if network is not None:
        net = parse(network)
        dampers = net.of_kind("damper")
        if damper not in dampers:
            raise ValueError(f"damper {damper!r} is not one of the dampers of network "
                             f"{net.text!r} ({', '.join(dampers) or 'none'})")
        passive_net, static, nbox = network_for(net, car, car.k1)
        nbox = {n: b for n, b in nbox.items() if n != damper}
        others = {STATIC: car.k1, **{n: getattr(passive_net.defaults, n) for n in nbox}}
    names = (semi_active_parameters(law, car, smooth, network=others) if others
             else plain).names()
    if tag is not None:
        values = {n: values[n + tag] if n + tag in values else values[n]
                  for n in names[3:] if n + tag in values or n in values}
    start = {**others, **defaults, **values}
    if network is None:
        params = plain.replace(**start)
        model = semi_active(law, car, smooth, defaults=params)
    else:
        model = semi_active_network(net, damper, law, car, smooth, static=static, **start)
        params = model.defaults
    box.update({"c_min": (0.5 * params.c_min, 2 * params.c_min),
                "c_max": (0.5 * params.c_max, 2 * params.c_max),
                **({"k1": (0.5 * params.k1, 2 * params.k1)} if network is None else {}),
                "bandwidth": (2.0, 100.0), **nbox})
    return model, params, box, tuple(f for f in FREE if f in box) + tuple(nbox)


def semi_active_problem(law="skyhook", vehicle="table3", scenario=RANDOM, *, free=(),
                        bounds=None, values=None, smooth=False, warmup=WARMUP,
                        weights=WEIGHTS, variables=None, x0=None, axles=("front", "rear"),
                        network=None, damper=None, **kw):
    """The design problem of a semi-active law on a vehicle (time domain).

    Parameters
    ----------
    law : str or models.laws.Law
        By name (:func:`law_for`) or a user's law.
    vehicle : str or models.vehicles.Vehicle or models.vehicles.HalfCar
        A half car (:func:`models.half_car.half_car`) gets the law at each axle
        of ``axles`` (the others keep the corner's passive strut), its gains
        and freed parameters per axle (suffix ``_f``, ``_r``), its start the
        companion's exact delayed one (:class:`design.evaluate.delayed.DelayedStart`),
        the cost normalised by the vehicle's passive half car; a value without
        a suffix sets that parameter at every semi-active axle.
    scenario : design.problem.scenario.Scenario
        The measured roads (:func:`warmed` adds the warm-up).
    free : sequence of str
        Strut parameters designed besides the gains (:data:`FREE`; with a network
        not ``k1``, but its other elements, :func:`semi_active_strut`).
    bounds : mapping, optional
        ``{name: (lo, hi)}`` replacing the default box of a variable
        (:func:`gain_bounds`; ``c_min`` and ``c_max`` default to half and twice
        their values, ``k1`` to half and twice, ``bandwidth`` 2-100 Hz).
    values : mapping, optional
        Parameter values of the car (``c_min``, ``bandwidth``, a gain, ...).
    smooth : bool
        The smoothed law (``sharpness`` among ``values``).
    warmup : float
        s (:data:`WARMUP`).
    weights : design.problem.cost.Weights
    variables : sequence of str, optional
        The design variables (default: the gains, then ``free``); a law
        without gains needs ``free``.
    x0 : mapping, optional
        ``{name: value}``: the start of the design variables it names (the
        others keep theirs; names the problem lacks are ignored, so that one
        start serves the problems of several laws).
    axles : sequence of {"front", "rear"}
        The semi-active axles of a half car.
    network, damper : str, optional
        The strut: a network and its damper that is the valve
        (:func:`semi_active_strut`; at every semi-active axle of a half car).
    **kw
        Passed to :class:`~design.problem.problem.TimeDomainProblem`
        (``objective``, ``constraints``, ``N``, ``M``, ``threads``, ...).

    Returns
    -------
    design.problem.problem.TimeDomainProblem
        With ``law``, ``vehicle``, ``measured`` (``scenario``), ``warmup``,
        ``network`` (its text or None) and ``damper`` as attributes.

    Raises
    ------
    ValueError
        An unknown free parameter, a law without variables, overlapping
        ``c_min`` / ``c_max`` bounds, a bad network or damper
        (:func:`semi_active_strut`), a network a half car cannot take.
    """
    if isinstance(vehicle, HalfCar):
        return _half_car_problem(law, vehicle, scenario, free, bounds, values, smooth, warmup,
                                 weights, variables, axles, x0, network, damper, kw)
    road = scenario.road_model() if scenario.road == "random" else None
    the_law = law_for(law, vehicle, road if road is not None and road.f0 == 0 else None,
                      weights)
    car = named_vehicle(vehicle)
    model, params, box, freeable = semi_active_strut(the_law, car, smooth, values, network,
                                                     damper)
    _check_free(free, freeable)
    if variables is None and not the_law.gains and not free:
        raise ValueError(f"law {the_law.name!r} has no gains: free some of "
                         f"{', '.join(freeable)} to design it")
    return _problem(model, params, box, bounds, variables, tuple(the_law.gains) + tuple(
        f for f in freeable if f in free), ("",), scenario, warmup, weights, passive(),
        car.passive(), x0, kw, the_law, car, network, damper)


def _problem(model, params, box, bounds, variables, own, tags, scenario, warmup, weights,
             reference, reference_params, x0, kw, law, vehicle, network, damper):
    """The :class:`TimeDomainProblem` of both :func:`semi_active_problem` branches: the
    variables (``own`` by default) in ``box`` with ``bounds`` applied, the damper's range
    of each axle (suffix of ``tags``) refused where it can turn over, its attributes."""
    box = {**box, **dict(bounds or {})}
    variables = tuple(variables) if variables is not None else tuple(own)
    if not variables:
        raise ValueError(f"law {law.name!r} has no gains: free some of the strut's "
                         "parameters to design it")
    missing = [n for n in variables if n not in box]
    if missing:
        raise ValueError(f"variables {', '.join(missing)}: not a gain or freed parameter of "
                         f"the semi-active {'axles' if len(tags) > 1 else 'strut'} "
                         f"({', '.join(sorted(box))})")
    for lo, hi in ((f"c_min{t}", f"c_max{t}") for t in tags):
        if lo in variables and hi in variables and box[lo][1] > box[hi][0]:
            raise ValueError(f"bounds of {lo} {box[lo]} and {hi} {box[hi]} overlap: a design "
                             f"could have {lo} > {hi}; keep {lo}'s upper bound below {hi}'s "
                             "lower bound")
    problem = TimeDomainProblem(model, warmed(scenario, warmup), params=params,
                                variables=variables, bounds={n: box[n] for n in variables},
                                weights=weights, reference=reference,
                                reference_params=reference_params,
                                x0={n: x0[n] for n in variables if n in x0} if x0 else None,
                                **kw)
    problem.law, problem.vehicle, problem.measured, problem.warmup = law, vehicle, scenario, \
        warmup
    problem.network, problem.damper = _text(network), damper
    return problem


def _check_free(free, freeable):
    unknown = sorted(set(free) - set(freeable))
    if unknown:
        raise ValueError(f"free: {', '.join(unknown)} cannot be freed: choose from "
                         f"{', '.join(freeable)}")


def _text(network):
    """A network's own text (None: none)."""
    from models.network import parse
    return None if network is None else parse(network).text


def half_car_design(law, vehicle, free=(), values=None, smooth=False,
                    axles=("front", "rear"), network=None, damper=None):
    """The semi-active half car of :func:`semi_active_problem` before its roads: its
    model, values, the default box and the default design variables.

    Parameters
    ----------
    law, vehicle, free, values, smooth, axles, network, damper
        As for :func:`semi_active_problem` (``vehicle`` a half car).

    Returns
    -------
    model : models.Model
    params : ParameterSet
        The model's values with ``values`` applied.
    box : dict
        ``{name: (lo, hi)}`` of every gain and strut parameter of the semi-active
        axles that a problem may design (suffix ``_f``, ``_r``).
    variables : tuple of str
        The gains, then ``free``, per semi-active axle.

    Raises
    ------
    ValueError
        No axle or an unknown one, ``clipped_optimal``, an unknown free parameter, a
        bad network or damper, a network the half car cannot take (naming the axle).
    """
    from models.half_car import half_car
    axles = tuple(dict.fromkeys(axles))
    if not axles or set(axles) - {"front", "rear"}:
        raise ValueError(f"axles = {axles!r}: give 'front', 'rear' or both")
    the_law = named_law(law) if not isinstance(law, str) or law != "clipped_optimal" else None
    if the_law is None:
        raise ValueError("law 'clipped_optimal' reads the tyre deflection, which a half car's "
                         "strut does not see: choose a law of the strut's measurements")
    values = dict(values or {})
    struts, box, own = {}, {}, []
    for ax in ("front", "rear"):
        tag = "_" + ax[0]
        if ax not in axles:
            struts[ax] = "passive"
            continue
        struts[ax], _, mine, freeable = semi_active_strut(
            the_law, vehicle.corner(ax), smooth, values, network, damper, tag)
        _check_free(free, freeable)
        box.update({n + tag: b for n, b in mine.items()})
        own += [n + tag for n in the_law.gains] + [f + tag for f in freeable if f in free]
    model = half_car(struts["front"], struts["rear"], vehicle=vehicle)
    params = model.defaults.replace(**{n: x for n, x in values.items()
                                       if n in model.parameters})
    return model, params, box, tuple(own)


def _half_car_problem(law, v, scenario, free, bounds, values, smooth, warmup, weights,
                      variables, axles, x0, network, damper, kw):
    """:func:`semi_active_problem` on a half car (its ``vehicle`` parameter)."""
    from models.half_car import half_car
    model, params, box, own = half_car_design(law, v, free, values, smooth, axles, network,
                                              damper)
    problem = _problem(model, params, box, bounds, variables, own, ("_f", "_r"), scenario,
                       warmup, weights, half_car("passive", vehicle=v), None, x0, kw,
                       named_law(law), v, network, damper)
    problem.axles = tuple(dict.fromkeys(axles))
    return problem


def start_bias(law="skyhook", vehicle="compact", scenario=RANDOM, seeds=range(1, 21),
               measured=2.0, warmups=(0.0, 0.5, 1.0, 2.0), lead_in=10.0,
               criteria=("acc_wk_rms", "dtl_rms", "sws_rms")):
    """The bias of a short simulation's mean squares, by start and warm-up.

    For each seed the reference is the same ``measured`` window of the same
    road after a ``lead_in`` from rest (long enough to forget the start), so
    the road is common and only the start differs. The runs under test start
    at the beginning of the window's road (shifted to zero height, which a
    car relative to its road does not see) from the stationary start
    (:class:`~design.evaluate.start.CompanionStart`) or from rest, and count
    the window after a ``warmup``.

    Parameters
    ----------
    law : str or models.laws.Law
    vehicle : str or models.vehicles.Vehicle
    scenario : design.problem.scenario.Scenario
        Its road (class, speed, f0) and dt.
    seeds : iterable of int
    measured, lead_in : float
        s, multiples of dt.
    warmups : sequence of float
        s.
    criteria : sequence of str

    Returns
    -------
    pandas.DataFrame
        Rows ``warmup, start, criterion, bias, stderr``: the mean over the seeds of
        (mean square / reference mean square - 1), and its standard error.
    """
    import numpy as np
    import pandas as pd
    from design.evaluate.shooting import MultipleShooting
    from design.evaluate.start import StationaryStart, start_normals
    the_law = law_for(law, vehicle)
    base = semi_active_parameters(the_law, vehicle)
    model = semi_active(the_law, vehicle, defaults=base.replace(**gain_bounds(the_law,
                                                                              base)[0]))
    p, road, dt = model.p(), scenario.road_model(), scenario.dt
    steps = lambda t: int(round(t / dt))
    rows, seeds = [], list(seeds)
    for w in warmups:
        ref_ev = MultipleShooting(model, steps(lead_in + w + measured), dt)
        ev = MultipleShooting(model, steps(w + measured), dt)
        start = StationaryStart(ev.model, road)
        win = (w, w + measured) if w > 0 else None
        ratio = {"stationary": [], "rest": []}
        for s in seeds:
            q = road.profile(dt, lead_in + w + measured, np.random.default_rng(s))
            ref = ref_ev.criteria(q, p, window=(lead_in + w, lead_in + w + measured))
            seg = q[steps(lead_in):] - q[steps(lead_in)]
            x0 = start.sample(p, start_normals(s, 1 + ev.model.nx))
            for kind, X0 in (("stationary", x0[None]), ("rest", None)):
                got = ev.criteria(seg, p, window=win, **({} if X0 is None else {"X0": X0}))
                ratio[kind].append([got[c] ** 2 / ref[c] ** 2 - 1 for c in criteria])
        for kind, r in ratio.items():
            r = np.array(r)
            for j, c in enumerate(criteria):
                rows.append({"warmup": w, "start": kind, "criterion": c,
                             "bias": float(r[:, j].mean()),
                             "stderr": float(r[:, j].std(ddof=1) / np.sqrt(len(seeds)))})
    return pd.DataFrame(rows)


def sharpness_continuation(exact, sharpness=(3.0, 10.0, 30.0, 100.0), x0=None, es=None,
                           max_iter=60, tol=1e-8):
    """IPOPT on the smoothed law, sharpness increasing, against the exact law.

    Each sharpness starts from the previous optimum (the first from ``x0``);
    the smoothed problem is ``exact``'s with ``smooth=True`` and single
    shooting (:class:`~design.problem.problem.TimeDomainProblem`, ``single``).

    Parameters
    ----------
    exact : design.problem.problem.TimeDomainProblem
        A semi-active problem of the exact law (:func:`semi_active_problem`).
    sharpness : sequence of float
    x0 : array_like, optional
        Start design (default ``exact.x0``).
    es : design.optimize.result.OptimizeResult, optional
        The ES optimum of ``exact``: the distances are to it.
    max_iter : int
    tol : float

    Returns
    -------
    pandas.DataFrame
        One row per sharpness: the design, ``cost_smooth`` (IPOPT's optimum),
        ``cost_exact`` (the exact law at that design), ``dcost`` (``cost_exact``
        minus the ES optimum's cost), ``dx`` (the largest distance to the ES
        design, a fraction of each bound range), iterations, seconds, status.
    """
    import numpy as np
    import pandas as pd
    from design.optimize.methods import minimize
    x = exact.x0 if x0 is None else np.asarray(x0, float)
    rows = []
    car = exact.vehicle
    for beta in sharpness:
        values = {**exact.params.as_dict(), "sharpness": float(beta)}
        smooth = semi_active_problem(exact.law, car, exact.measured, values=values,
                                     smooth=True, warmup=exact.warmup, weights=exact.weights,
                                     variables=exact.variables,
                                     bounds=dict(zip(exact.variables, map(tuple, exact.bounds))),
                                     single=True, **_same_strut(exact))
        r = minimize(smooth, "ipopt", x0=x, max_iter=max_iter, tol=tol)
        x = r.x
        j = float(exact(x[None, :])[0])
        row = {"sharpness": beta, **r.design, "cost_smooth": r.fun, "cost_exact": j,
               "iterations": r.nit, "seconds": r.seconds, "status": r.message}
        if es is not None:
            row["dcost"] = j - es.fun
            row["dx"] = float(np.max(np.abs(exact.to_unit(x) - exact.to_unit(es.x))))
        rows.append(row)
    return pd.DataFrame(rows)


def held_out(problem, x, seeds):
    """The cost of design ``x`` on the problem's seeds and on held-out ones.

    Parameters
    ----------
    problem : design.problem.problem.TimeDomainProblem
        A semi-active problem (:func:`semi_active_problem`), its seeds the training ones.
    x : array_like
        The design (optimised on the training seeds).
    seeds : sequence of int
        Held-out seeds (none of the training ones).

    Returns
    -------
    dict
        ``train`` and ``held_out`` (per-seed costs), their means and standard
        deviations, ``within``: whether the held-out mean lies within two
        standard errors of the difference of the means (the seed-to-seed
        spread), ``criteria`` (the held-out problem's evaluation of ``x``, a
        dict) and ``problem`` (the held-out problem).
    """
    import numpy as np
    overlap = sorted(set(seeds) & set(problem.scenario.seeds))
    if overlap:
        raise ValueError(f"held_out: seeds {overlap} are training seeds; give unseen ones")
    x = np.asarray(x, float)[None, :]
    train = problem.costs_per_road(x)[0]
    other = semi_active_problem(problem.law, problem.vehicle,
                                problem.measured.replace(seeds=tuple(seeds)),
                                values=problem.params.as_dict(), warmup=problem.warmup,
                                weights=problem.weights, variables=problem.variables,
                                bounds=dict(zip(problem.variables, map(tuple, problem.bounds))),
                                smooth=any(n.startswith("sharpness")
                                           for n in problem.model.parameters),
                                objective=problem.objective, constraints=problem.constraints,
                                start=problem.start, **_same_strut(problem))
    test = other.costs_per_road(x)[0]
    row = other.evaluate(x).iloc[0]
    spread = np.sqrt(train.var(ddof=1) / train.size + test.var(ddof=1) / test.size) \
        if train.size > 1 and test.size > 1 else np.inf
    return {"train": train, "held_out": test, "train_mean": float(train.mean()),
            "train_std": float(train.std(ddof=1)) if train.size > 1 else np.nan,
            "held_out_mean": float(test.mean()),
            "held_out_std": float(test.std(ddof=1)) if test.size > 1 else np.nan,
            "within": bool(abs(test.mean() - train.mean()) <= 2 * spread),
            "criteria": {k: v for k, v in row.items() if not isinstance(v, str)},
            "problem": other}


def _same_strut(problem):
    """The strut of a semi-active problem (its network and damper, a half car's semi-active
    axles), as :func:`semi_active_problem` takes it."""
    out = {"network": problem.network, "damper": problem.damper}
    return {**out, "axles": problem.axles} if hasattr(problem, "axles") else out
