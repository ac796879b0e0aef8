"""``fsw-model``: eigenvalue tables, model export and the open-loop velocity root locus.

    fsw-model eig --velocity 500 1000 1400 2000 [--rigid]
    fsw-model export --velocity 1000 [--rigid] --output model.json|.npz|.mat
    fsw-model locus --from 500 --to 2000 --points 300 --output fig1.png [--rigid]

Velocities in ft/s. Export writes A, B (surfaces flaperon, canard), B_gust, C, D (surfaces),
D_gust with the state, input, disturbance and output names (paper's units: ft, slug, s,
rad; the gust in ft/s). Errors print one line on stderr and exit with status 2 (bad
arguments) or 1 (the work failed).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from fsw_plant.model import DISTURBANCES, SURFACES, VELOCITY_RANGE, linearize
from fsw_plant.names import indices

EXPORT_FORMATS = (".json", ".npz", ".mat")


class CliError(Exception):
    """A user-facing error: printed as one line, exit status ``status``."""

    def __init__(self, message: str, status: int = 1):
        super().__init__(message)
        self.status = status


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):
        raise CliError(f"{self.prog}: error: {message}", status=2)


def velocity(text: str) -> float:
    """argparse type: a velocity in ft/s inside the model's range."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    lo, hi = VELOCITY_RANGE
    if not lo <= value <= hi:
        raise argparse.ArgumentTypeError(
            f"velocity {text} ft/s is outside the model's range [{lo:g}, {hi:g}] ft/s")
    return value


def _points(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value < 2:
        raise argparse.ArgumentTypeError(f"need at least 2 points, got {value}")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="fsw-model", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    eig = sub.add_parser("eig", help="damp-style eigenvalue tables with mode labels")
    eig.add_argument("--velocity", type=velocity, nargs="+", required=True, help="ft/s")
    eig.add_argument("--rigid", action="store_true", help="rigid 4-state model")
    export = sub.add_parser("export", help="write the model matrices at one velocity")
    export.add_argument("--velocity", type=velocity, required=True, help="ft/s")
    export.add_argument("--rigid", action="store_true", help="rigid 4-state model")
    export.add_argument("--output", type=Path, required=True, help="FILE.json|.npz|.mat")
    locus = sub.add_parser("locus", help="open-loop velocity root locus (Fig. 1) as PNG")
    locus.add_argument("--from", dest="v_from", type=velocity, default=500.0, help="ft/s")
    locus.add_argument("--to", dest="v_to", type=velocity, default=2000.0, help="ft/s")
    locus.add_argument("--points", type=_points, default=300)
    locus.add_argument("--rigid", action="store_true", help="rigid 4-state model")
    locus.add_argument("--output", type=Path, required=True, help="FILE.png")
    return parser


def model_document(velocity_ft_s: float, *, flexible: bool) -> dict:
    """The named matrices of the model at one velocity (see the module doc)."""
    plant = linearize(velocity_ft_s, flexible=flexible)
    s = indices(plant.input_labels, SURFACES, "input")
    w = indices(plant.input_labels, DISTURBANCES, "input")
    return {
        "velocity_ft_s": velocity_ft_s,
        "states": list(plant.state_labels), "inputs": list(SURFACES),
        "disturbances": list(DISTURBANCES), "outputs": list(plant.output_labels),
        "A": plant.A, "B": plant.B[:, s], "B_gust": plant.B[:, w],
        "C": plant.C, "D": plant.D[:, s], "D_gust": plant.D[:, w],
        "units": "ft, slug, s, rad; u0 = u/U; Z_T = tip displacement / semispan; gust ft/s",
    }


def write_model(doc: dict, path: Path) -> None:
    """Write ``doc`` as JSON (matrices as lists of rows), NumPy .npz or MATLAB .mat."""
    suffix = path.suffix.lower()
    if suffix == ".json":
        plain = {k: v.tolist() if isinstance(v, np.ndarray) else v for k, v in doc.items()}
        path.write_text(json.dumps(plain, indent=1) + "\n")
    elif suffix == ".npz":
        with path.open("wb") as fh:
            np.savez(fh, **{k: np.asarray(v) for k, v in doc.items()})
    else:
        import scipy.io  # on use: --help stays fast

        scipy.io.savemat(path, {k: np.array(v, dtype=object) if isinstance(v, list) else v
                                for k, v in doc.items()})


def _eig(args) -> None:
    from fsw_sas.eigen import eigen_table, format_table

    model = "rigid" if args.rigid else "flexible"
    for v in args.velocity:
        plant = linearize(v, flexible=not args.rigid)
        table = eigen_table(plant.A, tuple(plant.state_labels))
        print(format_table(table, f"Open-loop {model} aircraft, {v:g} ft/s, sea level"))
        print()


def _export(args) -> None:
    if args.output.suffix.lower() not in EXPORT_FORMATS:
        raise CliError(f"fsw-model: error: --output must end with one of "
                       f"{', '.join(EXPORT_FORMATS)}, got {str(args.output)!r}", status=2)
    write_model(model_document(args.velocity, flexible=not args.rigid), args.output)


def _locus(args) -> None:
    if args.output.suffix.lower() != ".png":
        raise CliError(f"fsw-model: error: --output must end with .png, got "
                       f"{str(args.output)!r}", status=2)
    if args.v_to <= args.v_from:
        raise CliError("fsw-model: error: --to must be greater than --from", status=2)
    # Imported here: matplotlib is needed (and slow to import) only for this command.
    from fsw_bringup_scripts.locus_figure import open_loop_locus_figure

    fig = open_loop_locus_figure(args.v_from, args.v_to, args.points, flexible=not args.rigid)
    fig.savefig(args.output, dpi=120)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``fsw-model`` console script; returns the exit status."""
    try:
        args = build_parser().parse_args(argv)
        {"eig": _eig, "export": _export, "locus": _locus}[args.command](args)
    except CliError as err:
        print(err, file=sys.stderr)
        return err.status
    except OSError as err:
        name = err.filename if err.filename is not None else ""
        print(f"fsw-model: error: cannot write {name}: {err.strerror or err}", file=sys.stderr)
        return 1
    except ValueError as err:
        print(f"fsw-model: error: {err}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
