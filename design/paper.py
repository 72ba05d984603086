"""Everything the paper prints, in one place.

* Table 3, the vehicle: the defaults of the parameter dataclasses,
  :data:`TABLE3` (``models.parameters``; the active system adds the PI
  gains of Table 8);
* Table 4, the weights of the normalised cost: :data:`TABLE4`, :data:`WEIGHTS`;
* Table 5, the design variables and their bounds: :data:`DESIGN_VARIABLES`,
  :data:`TABLE5_BOUNDS`; the PI gains and their bounds: :data:`PI_VARIABLES`,
  :data:`PI_BOUNDS`;
* Tables 6-8, the paper's initial and optimal designs: :data:`TABLE6`,
  :data:`TABLE7`, :data:`TABLE8` (and :data:`PAPER_TABLES`, all three), as
  values by road: :data:`OPTIMA`, :data:`PI_INITIAL`, :data:`PI_GAINS`;
* the two road scenarios: :data:`RANDOM` (ISO 8608 class D at 20 m/s, 20 s at
  1 ms, seed 1) and :data:`STEP` (0.02 m at 2 s, 10 s at 1 ms).

:func:`twin_problem` and :func:`pi_problem` are the paper's two design problems
on any scenario.
"""

from models import ActiveParameters, PassiveParameters, TwinParameters, active_pi, twin

from design.problem.cost import Weights
from design.problem.scenario import Scenario
from design.problem.problem import design_problem

__all__ = ["TABLE3", "TABLE4", "WEIGHTS", "DESIGN_VARIABLES", "TABLE5_BOUNDS", "PI_VARIABLES",
           "PI_BOUNDS", "TABLE6", "TABLE7", "TABLE8", "PAPER_TABLES", "OPTIMA", "PI_INITIAL",
           "PI_GAINS", "RANDOM", "STEP", "cost_formula", "twin_problem", "pi_problem"]

TABLE3 = {"passive": PassiveParameters(), "twin": TwinParameters(),
          "active": ActiveParameters()}
"""Table 3: the vehicle, i.e. the defaults of :mod:`models.parameters` by system."""

TABLE4 = {"acc": 0.5, "dtl": 0.45, "sws": 0.05}
"""Table 4: weights of body acceleration, dynamic tire load and suspension
working space in the normalised cost."""

WEIGHTS = Weights(**TABLE4)
"""Table 4 as :class:`~design.problem.cost.Weights` (ACC Wk-weighted)."""

DESIGN_VARIABLES = ("c1", "k1", "c2", "k2")
"""Table 5: the twin-accumulator design variables."""

TABLE5_BOUNDS = {"c1": (900.0, 2500.0), "k1": (15000.0, 40000.0),
                 "c2": (900.0, 2500.0), "k2": (15000.0, 40000.0)}
"""Table 5: lower and upper bounds (N s/m for c, N/m for k)."""

PI_VARIABLES = ("kp", "ki")
"""The PI gains of the active system."""

PI_BOUNDS = {"kp": (0.0, 1000.0), "ki": (0.0, 10000.0)}
"""Bounds of the PI gains: kp in kg (added body mass), ki in N s/m (skyhook)."""

TABLE6 = {"c1": (1000, 900), "k1": (15000, 15000), "c2": (1000, 900),
          "k2": (15000, 18801)}
"""Table 6, random road: ``{variable: (initial, optimal)}``."""

TABLE7 = {"c1": (1000, 900), "k1": (15000, 15000), "c2": (1000, 2196),
          "k2": (15000, 40000)}
"""Table 7, step road: ``{variable: (initial, optimal)}``."""

TABLE8 = {"kp": (0, int(TABLE3["active"].kp), 0), "ki": (1, int(TABLE3["active"].ki), 800)}
"""Table 8, PI gains: ``{gain: (initial, random road, step road)}``; the
random-road gains are the defaults of ``models.parameters.ActiveParameters``
(Table 3 with the controller), spelled there only."""

PAPER_TABLES = {"table6_random": TABLE6, "table7_step": TABLE7,
                "table8_pi": TABLE8}
"""Tables 6-8 by name."""

OPTIMA = {"random": {v: float(TABLE6[v][1]) for v in DESIGN_VARIABLES},
          "step": {v: float(TABLE7[v][1]) for v in DESIGN_VARIABLES}}
"""The paper's optimal twin designs by road (Tables 6 and 7), ``{road: {variable: value}}``."""

PI_INITIAL = {g: float(TABLE8[g][0]) for g in PI_VARIABLES}
"""Table 8, the initial PI gains ``{gain: value}``."""

PI_GAINS = {"random": {g: float(TABLE8[g][1]) for g in PI_VARIABLES},
            "step": {g: float(TABLE8[g][2]) for g in PI_VARIABLES}}
"""Table 8, the tuned PI gains by road, ``{road: {gain: value}}``."""


def cost_formula(weights=None):
    """The normalised cost as the reports write it, e.g.
    ``"J = 0.5 ACC/ACC_ref + 0.45 DTL/DTL_ref + 0.05 SWS/SWS_ref"``.

    Parameters
    ----------
    weights : Weights, optional
        Table 4 (:data:`WEIGHTS`) by default.
    """
    w = WEIGHTS if weights is None else weights
    return f"J = {w.acc:g} ACC/ACC_ref + {w.dtl:g} DTL/DTL_ref + {w.sws:g} SWS/SWS_ref"

RANDOM = Scenario("random", road_class="D", speed=20.0, f0=0.0, seeds=(1,), horizon=20.0,
                  dt=1e-3)
"""The random-road scenario: ISO 8608 class D at 20 m/s (eq. 10, f0 = 0), 20 s at
1 ms, seed 1."""

STEP = Scenario("step", horizon=10.0, dt=1e-3, height=0.02, step_time=2.0)
"""The step scenario: 0.02 m at t = 2 s, 10 s at 1 ms."""


def twin_problem(scenario=RANDOM, stationary=False, **kw):
    """The twin-accumulator design problem of Table 5 on ``scenario``.

    Parameters
    ----------
    scenario : Scenario
    stationary : bool
        The exact stationary problem (random road) instead of simulations.
    **kw
        Passed to the problem (``variables``, ``bounds``, ``weights``,
        ``objective``, ``constraints``, ``N``, ...).
    """
    kw.setdefault("weights", WEIGHTS)
    kw.setdefault("variables", DESIGN_VARIABLES)
    kw.setdefault("bounds", TABLE5_BOUNDS)
    return design_problem(twin(), scenario, stationary, **kw)


def pi_problem(scenario, twin_params, stationary=False, fmax=None, actuator=None, **kw):
    """The PI gains (kp, ki) on the active twin-accumulator with ``twin_params``.

    Parameters
    ----------
    scenario : Scenario
    twin_params : TwinParameters or mapping
        The (optimised) passive network the controller acts on.
    stationary : bool
        The skyhook realisation and the stationary cost (random road).
    fmax : float, optional
        An actuator-force limit ``|Fa| <= fmax`` (N): the saturated, nonlinear
        closed loop, in the time domain only.
    actuator : mapping, optional
        ``bandwidth``, ``delay``, ``pade_order`` of a realisable actuator
        (:func:`models.actuator.actuated_pi`); None: the ideal loop.
    **kw
        Passed to the problem (``bounds`` default :data:`PI_BOUNDS`, ...).
    """
    kw.setdefault("weights", WEIGHTS)
    if stationary and fmax is not None:
        raise ValueError(f"fmax = {fmax!r}: a saturated actuator has no stationary "
                         "(Lyapunov) cost; use the time domain (stationary=False)")
    kw.setdefault("variables", PI_VARIABLES)
    kw.setdefault("bounds", PI_BOUNDS)
    limit = {} if fmax is None else {"fmax": fmax}
    kw.setdefault("params", ActiveParameters.from_twin(twin_params, **limit))
    act = dict(actuator or {})
    model = active_pi("skyhook", **act) if stationary else \
        active_pi(saturated=fmax is not None, **act)
    return design_problem(model, scenario, stationary, **kw)
