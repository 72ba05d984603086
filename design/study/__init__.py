"""What the study scripts in ``studies/`` share: their command line and their reports.

* :mod:`design.study.cli`: the command line in one namespace, gathered from
  one module per concept: :mod:`~design.study.errors` (exit codes),
  :mod:`~design.study.arguments` (the parser, argument types),
  :mod:`~design.study.flags` (the shared flags, declared once),
  :mod:`~design.study.checks`, :mod:`~design.study.groups` (flags added
  together), :mod:`~design.study.folders` (the output folder),
  :mod:`~design.study.progress` and :mod:`~design.study.entry` (``main``,
  signals);
* :mod:`design.study.design_flags`: the goal flags ``--bounds``,
  ``--objective``, ``--constraint``;
* :mod:`design.study.report`: numbers, Markdown tables, verdict lines, the
  inputs and timing JSON files; :mod:`design.study.timing`: what benchmarks
  measure;
* :mod:`design.study.figures`: the palette of the three systems, units,
  saving a figure with its data;
* :mod:`design.study.html`: a study's outputs as one HTML page.

A study's own question, setup and report live in its script (code two
studies share: a private module of ``studies/``, e.g. ``studies/_crosscheck.py``).
A study writes into the project's ``results/`` unless ``--out`` says
otherwise; the folder is the study's to name (``cli.output_dir``), since an
installed library does not know where the project lies (installed outside
it, ``./results``: ``cli.results_folder``).
"""
