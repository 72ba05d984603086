"""What is designed and how it is judged.

* :mod:`~design.problem.problem`: :class:`Problem` and its evaluators
  (:class:`TimeDomainProblem`, :class:`StationaryProblem`, :class:`MeanProblem`;
  :func:`design_problem`: the one or the other), constraints and the one bounds check;
* :mod:`~design.problem.scenario`: :class:`Scenario`, a road and its sampling;
* :mod:`~design.problem.cost`: :class:`Weights` and the normalised weighted cost;
* :mod:`~design.problem.network_box`: the box and start of a network strut's elements.

Nothing here holds the paper's numbers: :mod:`design.paper` gives them.
"""

from design.problem.cost import Weights, weighted_cost
from design.problem.problem import (Constraint, MeanProblem, Problem, StationaryProblem,
                                    TimeDomainProblem, check_bounds, design_problem)
from design.problem.scenario import Scenario

__all__ = ["Problem", "TimeDomainProblem", "StationaryProblem", "MeanProblem", "design_problem", "Constraint",
           "check_bounds", "Scenario", "Weights", "weighted_cost"]
