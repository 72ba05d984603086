"""A one-page HTML report of a study's results, to open in a browser.

Gathers what study ``--study NAME`` wrote in ``--out DIR`` (default
``results/``) into ``DIR/NAME.html``: its inputs (``NAME_inputs.json``, or
the ``inputs`` of ``NAME.json``), its Markdown reports, its figures (linked
by relative path, so keep the page beside them), its CSV tables (at most
``--max-rows`` rows each, with a link to the file) and its other JSON records
(:mod:`design.study.html`). The study must have been run into ``DIR`` first;
nothing is recomputed.

Examples, from the project root::

    python studies/html_report.py --study optimize_random
    python studies/optimize_random.py --quick --out quick_results
    python studies/html_report.py --study optimize_random --out quick_results

Bad arguments (a missing folder, a study without results there) give a
one-line error on stderr and exit code 2.
"""

import sys
from pathlib import Path

from design.study import cli, html
from design.study.report import shown

RESULTS = Path(__file__).resolve().parents[1] / "results"
"""The default folder, ``results/`` of the project."""


def build_parser():
    """The command-line parser."""
    p = cli.Parser(prog="html_report.py",
                   description="Write DIR/NAME.html, a one-page report of the tables, "
                               "figures and inputs that study NAME wrote in DIR.")
    p.add_argument("--study", required=True, metavar="NAME",
                   help="the study, the prefix of its files (e.g. optimize_random, "
                        "pareto_twin)")
    p.add_argument("--max-rows", type=cli.positive_int, default=html.MAX_ROWS,
                   help="rows shown of each CSV table (the page links the whole file)")
    cli.add_output(p, default="results/ of the project, ./results when installed outside it; "
                              "also the folder the study wrote its results to, read here")
    return p


def _run(args, argv):
    folder = Path(args.out) if args.out is not None else cli.results_folder(RESULTS)
    if not folder.is_dir():
        raise cli.UsageError(f"--out {folder}: no such folder; give the folder the study "
                             "wrote its results to")
    html.study_files(folder, args.study)  # refuse a study without results before writing
    cli.output_file(str(folder / f"{args.study}.html"), "--out", ".html")  # locked for the run
    path = html.write(folder, args.study, args.max_rows)
    cli.progress(args.quiet)(f"wrote {shown(path)}")
    return 0


main = cli.entry(build_parser, _run)
"""``main(argv=None)``: run the command line ``argv``; return the exit code."""

if __name__ == "__main__":
    sys.exit(main())
