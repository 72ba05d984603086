"""What every study script in ``studies/`` shares.

* :mod:`design.study.cli`: the command line (one-line errors, the shared
  flags and their checks, the output folder, the exit codes);
* :mod:`design.study.design_flags`: the goal flags ``--bounds``,
  ``--objective``, ``--constraint``;
* :mod:`design.study.report`: numbers, Markdown tables, verdict lines, the
  inputs and timing JSON files;
* :mod:`design.study.figures`: the palette of the three systems, units,
  saving a figure with its data;
* :mod:`design.study.crosscheck`: an ES run and its IPOPT cross-check of one
  problem, their agreement and report (``optimize_random.py``,
  ``optimize_step.py``, ``tune_pi.py``).

A study writes into the project's ``results/`` unless ``--out`` says
otherwise; the folder is the study's to name (``cli.output_dir``), since an
installed library does not know where the project lies (installed outside
it, ``./results``: ``cli.results_folder``).
"""
