"""Pareto fronts of a :class:`~design.problem.Problem`.

* :mod:`~design.fronts.dominance`: dominance, non-dominated sorting, crowding,
  hypervolume, the gap of a design to a front (no solver);
* :mod:`~design.fronts.points`: a front's objectives and the table of its points;
* :mod:`~design.fronts.epsilon`: the epsilon-constraint fronts (every IPOPT
  front: :func:`ipopt_front`, and :func:`~design.fronts.epsilon.minimize_front`
  with any optimiser);
* :mod:`~design.fronts.pareto`: :func:`front` (either or both methods) and the
  evolutionary front :func:`es_front`;
* :mod:`~design.fronts.moes`: the multi-objective evolution strategy.
"""

from design.fronts.dominance import dominates, front_gap, hypervolume, nondominated
from design.fronts.epsilon import ipopt_front
from design.fronts.pareto import es_front, front

__all__ = ["front", "ipopt_front", "es_front", "dominates", "nondominated", "hypervolume",
           "front_gap"]
