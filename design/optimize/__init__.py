"""Single-objective optimisers behind one :func:`minimize`.

* :mod:`~design.optimize.methods`: :func:`minimize`, its method registry
  (:data:`METHODS`, :func:`register`), the comparison of two optima (:func:`agreement`,
  :func:`diagnose`, :func:`explain`);
* :mod:`~design.optimize.result`: :class:`OptimizeResult` (and
  :class:`FrontResult`), the one result family of every optimiser, and
  :func:`best_result`, the one rule for the best of several runs;
* :mod:`~design.optimize.es`: the (mu, lambda) evolution strategy and the one
  generation loop of every evolution strategy;
* :mod:`~design.optimize.nlp`: the IPOPT transcription (shooting or stationary);
* :mod:`~design.optimize.multistart`: several local runs of one problem, the best
  run (feasible first);
* :mod:`~design.optimize.verify`: results placed against a bound, the one check
  (:func:`~design.optimize.verify.check_bound`) and its refusal;
* :mod:`~design.optimize.limits`: the LQ limit of active suspension, its Riccati
  and Lyapunov equations in :mod:`~design.optimize.riccati`;
* :mod:`~design.optimize.convergence`, :mod:`~design.optimize.landscape`,
  :mod:`~design.optimize.movement`: reading an optimiser's history and the
  cost around an optimum.
"""

from design.optimize.methods import (METHODS, agreement, diagnose, explain,
                                     minimize, optimize_result, register)
from design.optimize.result import FrontResult, OptimizeResult, best_result

__all__ = ["minimize", "register", "optimize_result", "METHODS", "OptimizeResult", "FrontResult", "best_result", "agreement",
           "diagnose", "explain"]
