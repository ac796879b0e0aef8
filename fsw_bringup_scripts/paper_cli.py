"""``fsw-paper --output DIR``: the paper's tables and figures reproduced side by side
(fsw_bringup_scripts.paper_report) into DIR: report.md, tables.json and the figures.

The arguments are parsed, and DIR probed, before the reproduction and its imports
(python-control, matplotlib): ``--help`` and a bad argument answer at once. Exit codes: 0
written; 2 a bad argument (one line on stderr); 1 a bad data file.
"""

from __future__ import annotations

import sys

from fsw_bringup_scripts.cli import OneLineArgumentParser, output_dir
from fsw_plant.aircraft import DataFileError


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``fsw-paper`` console script; returns the exit status."""
    parser = OneLineArgumentParser(prog="fsw-paper", description=__doc__.split("\n\n")[0])
    parser.add_argument("--output", type=output_dir, required=True,
                        help="directory to write into (created with its parents if missing)")
    args = parser.parse_args(argv)
    from fsw_bringup_scripts.paper_report import reproduce  # the model: after the arguments

    try:
        doc = reproduce(args.output)
    except DataFileError as err:
        print(f"fsw-paper: error: {err}", file=sys.stderr)
        return 1
    failed = [c for c in doc["claims"] if not c["holds"]]
    print(f"{len(doc['claims']) - len(failed)} of {len(doc['claims'])} figure claims hold"
          + (": not " + "; ".join(c["figure"] for c in failed) if failed else ""))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
