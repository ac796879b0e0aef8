"""``fsw-fit [--output FILE]``: fit the model parameters that Table 1 does not pin to the
paper's own numbers (fsw_bringup_scripts.fit) and write them (default: the packaged file).

The arguments are parsed, and the output probed, before the fit and its imports (scipy,
python-control): ``--help`` and a bad argument answer at once. Exit codes: 0 written; 2 a bad
argument (one line on stderr); 1 a bad data file or a failed write; 130/143 on SIGINT/SIGTERM
(one line; the file is written under a temporary name and renamed onto FILE when complete, so
an interrupted fit leaves FILE as it was).
"""

from __future__ import annotations

import datetime
import sys
from pathlib import Path

from fsw_bringup_scripts.cli import OneLineArgumentParser, output_file, staged_file, stoppable
from fsw_plant.aircraft import DataFileError
from fsw_plant.parameters import default_parameter_path, write_parameters


@stoppable("fsw-fit")
def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``fsw-fit`` console script; returns the exit status."""
    parser = OneLineArgumentParser(prog="fsw-fit", description=__doc__.split("\n\n")[0])
    parser.add_argument("--output", type=output_file, default=None,
                        help="parameter file to write (default: the packaged one)")
    args = parser.parse_args(argv)
    output: Path = args.output or default_parameter_path()
    print(f"fitting the model parameters to the paper's targets for {output} ...", flush=True)
    try:
        with staged_file(output) as temp:
            from fsw_bringup_scripts.fit import fit  # scipy and the model: after the arguments

            result = fit()
            print(f"{'target':48s} {'rel. error':>11s}")
            for key, value in result.residuals.items():
                print(f"{key:48s} {value:+11.2e}")
            for name in result.at_bounds:
                print(f"WARNING: {name} landed on a bound")
            write_parameters(
                temp, result.params,
                description="Model parameters fitted by fsw_bringup_scripts.fit to the paper's "
                            "targets",
                fitted_on=datetime.date.today().isoformat(),
                stages=result.stages,
                residuals=result.residuals,
                at_bounds=result.at_bounds,
            )
    except DataFileError as err:
        print(f"fsw-fit: error: {err}", file=sys.stderr)
        return 1
    except OSError as err:
        print(f"fsw-fit: error: cannot write {output}: {err.strerror}", file=sys.stderr)
        return 1
    print(f"wrote {output}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
