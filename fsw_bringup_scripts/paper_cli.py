"""``fsw-paper --output DIR``: the paper's tables and figures reproduced side by side
(fsw_bringup_scripts.paper_report) into DIR: report.md, tables.json, beyond_paper.json and the
figures (the list: docs/running.md, checked against what this command writes).

The arguments are parsed, and DIR probed, before the reproduction and its imports
(python-control, matplotlib): ``--help`` and a bad argument answer at once. DIR may exist (the
files of the same names are replaced) or not (it is created; its parent must exist). The files
are written into a staging directory and moved into DIR when all are complete
(``fsw_bringup_scripts.cli.staged_directory``): an interrupted run writes nothing there. Exit
codes: 0 written; 2 a bad argument (one line on stderr); 1 a bad data file; 130/143 on
SIGINT/SIGTERM (one line).
"""

from __future__ import annotations

import sys
from pathlib import Path

from fsw_bringup_scripts.cli import OneLineArgumentParser, output_dir, staged_directory, stoppable


@stoppable("fsw-paper")
def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``fsw-paper`` console script; returns the exit status."""
    parser = OneLineArgumentParser(prog="fsw-paper", description=__doc__.split("\n\n")[0])
    parser.add_argument("--output", type=output_dir, required=True,
                        help="directory to write into (created if missing, in an existing "
                             "parent)")
    args = parser.parse_args(argv)
    print(f"reproducing the paper into {args.output} ...", flush=True)
    # The model and the figures: after the arguments.
    from fsw_bringup_scripts.paper_report import reproduce
    from fsw_plant.aircraft import DataFileError

    try:
        with staged_directory(args.output, "fsw-paper") as staging:
            doc = reproduce(staging, progress=_progress(staging, args.output))
            written = sorted(entry.name for entry in staging.iterdir())
    except DataFileError as err:
        print(f"fsw-paper: error: {err}", file=sys.stderr)
        return 1
    failed = [c for c in doc["claims"] if not c["holds"]]
    print(f"{len(doc['claims']) - len(failed)} of {len(doc['claims'])} figure claims hold"
          + (": not " + "; ".join(c["figure"] for c in failed) if failed else ""))
    print(f"wrote {len(written)} files into {args.output}: {', '.join(written)}")
    return 0


def _progress(staging: Path, final: Path):
    """The reproduction's progress printer, naming the final directory, not the staging one."""
    def show(text: str) -> None:
        print(text.replace(str(staging), str(final)), flush=True)
    return show


if __name__ == "__main__":
    raise SystemExit(main())
