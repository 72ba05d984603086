"""The command line of a study, in one namespace: ``from design.study import cli``.

A study script needs a dozen helpers of its command line (a parser, shared
flags, their checks, its output folder, its ``main``); ``cli.flag``,
``cli.check_es``, ``cli.output_dir`` and ``cli.entry`` read as what they are
in the script, so the studies call them through this one name. Each lives in
the module of its concept, in the order the data flows:

* :mod:`~design.study.errors`: the exit codes, ``UsageError`` (2) and
  ``StudyError`` (1);
* :mod:`~design.study.arguments`: ``Parser`` (one-line errors) and the
  argument types;
* :mod:`~design.study.flags`: the shared flags, declared once (``FLAGS``,
  ``flag``, ``flag_table``, ``flag_or``);
* :mod:`~design.study.checks`: what argparse cannot check, and
  ``check_optimum``;
* :mod:`~design.study.groups`: flags added together (vehicle, road, ES,
  actuator, Dask, output) and the readers of their values;
* :mod:`~design.study.folders`: the output folder and files;
* :mod:`~design.study.progress`: progress lines on stderr;
* :mod:`~design.study.entry`: ``main``, exit codes, signals.

The library modules import from those modules, not from here.
"""

from design.study.arguments import (HelpFormatter, Parser, bound, constraint, criterion,
                                    criterion_names, finite_float, int_at_least,
                                    nonnegative_float, nonnegative_int, param_assignment,
                                    positive_float, positive_int)
from design.study.checks import (MAX_POINTS, MAX_SAMPLES, apply_params, check_count, check_es,
                                 check_needs,
                                 check_installed, check_optimum, check_reported,
                                 check_shooting, check_stable_step, check_stationary, check_step, check_x0,
                                 samples, semi_strut)
from design.study.entry import Terminated, entry, run_main
from design.study.errors import STUDY_FAILED, USAGE_ERROR, StudyError, UsageError, one_line
from design.study.flags import FLAGS, PER_STUDY, Flag, flag, flag_or, flag_table
from design.study.folders import (after_outputs, check_writable, output_dir, output_file,
                                  results_folder, study_outputs)
from design.study.groups import (ACTUATOR, DEFAULT_VEHICLE, actuator_from, add_actuator,
                                 add_dask, add_es, add_output, add_random_road, add_step_road,
                                 add_training_roads, add_vehicle, check_dask, on_vehicle,
                                 random_scenario, start_of, vehicle_of)
from design.study.progress import es_progress, library_progress, progress

__all__ = ["Flag", "FLAGS", "PER_STUDY", "flag", "flag_table", "flag_or", "Parser",
           "HelpFormatter", "UsageError", "StudyError", "Terminated", "one_line",
           "USAGE_ERROR", "STUDY_FAILED", "positive_float", "nonnegative_float", "finite_float",
           "positive_int", "nonnegative_int", "int_at_least", "param_assignment", "bound",
           "constraint", "criterion", "criterion_names", "DEFAULT_VEHICLE", "add_vehicle",
           "vehicle_of", "on_vehicle", "add_random_road", "random_scenario", "start_of",
           "add_step_road", "add_training_roads",
           "add_es", "ACTUATOR", "add_actuator", "actuator_from", "add_dask", "check_dask",
           "add_output", "check_es", "check_needs", "samples", "check_step", "check_stationary",
           "check_shooting", "check_installed", "check_count", "check_optimum", "check_reported",
           "check_stable_step", "check_x0", "semi_strut", "apply_params", "MAX_SAMPLES", "MAX_POINTS", "results_folder",
           "output_dir", "output_file", "check_writable", "study_outputs", "after_outputs", "progress", "es_progress",
           "library_progress", "entry", "run_main"]
