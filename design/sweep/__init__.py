"""Many designs on many roads.

* :mod:`~design.sweep.designs`: design tables (:func:`grid`, :func:`latin_hypercube`)
  and scenario lists (:func:`scenario_grid`);
* :mod:`~design.sweep.run`: :func:`sweep`, batched, on threads or Dask, resumable;
  its progress lines;
* :mod:`~design.sweep.store`: the result file (written whole, locked, resumed row
  by row);
* :mod:`~design.sweep.robust`: the mean and spread of the cost per design, the
  mean problem over scenarios, the optima of a sweep's problem.
"""

from design.sweep.designs import grid, latin_hypercube, scenario_grid
from design.sweep.robust import (OPTIMA_METHODS, grid_slice, read_optima, robust_cost,
                                 robust_problem, sweep_optima)
from design.sweep.run import (DASK_HINT, ProgressPrinter, SweepProgress, check_scheduler,
                              dask_client, sweep)
from design.sweep.store import SPEC_COLUMN, SweepFileBusy, read_csv_exact, read_sweep_csv

__all__ = ["grid", "latin_hypercube", "scenario_grid", "sweep", "SweepProgress",
           "ProgressPrinter", "dask_client", "check_scheduler", "DASK_HINT", "SweepFileBusy",
           "read_sweep_csv", "read_csv_exact", "SPEC_COLUMN", "robust_cost", "grid_slice",
           "robust_problem", "read_optima", "sweep_optima", "OPTIMA_METHODS"]
