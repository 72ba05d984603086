"""One script per question (docs/studies.md).

Each module is a command line with a ``main(argv=None) -> exit code``, run as
``python studies/<name>.py`` inside the project, as ``python -m studies.<name>``
or as the console script ``suspension-<name>`` (``_`` written ``-``) once the
project is installed; outside the project the default output folder is
``./results`` (:func:`design.study.cli.results_folder`).
"""
