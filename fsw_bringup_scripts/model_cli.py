"""``fsw-model``: eigenvalue tables, model export, the open-loop velocity root locus, margins.

    fsw-model eig --velocity 500 1000 1400 2000 [--rigid]
    fsw-model export --velocity 1000 [--rigid] [--hardware x29 [--dt 0.001]]
                     --output model.json|.npz|.mat
    fsw-model locus --from 500 --to 2000 --points 300 --output fig1.png [--rigid]
    fsw-model margins --velocity 1400 [--design-velocity 1000] --design rigid|canard|flaperon|both
                      [--z-t-dot-weight 0] [--rigid] [--dt 0.001] [--delay 0] [--json]
                      [--hardware x29 [--law compensated|printed|designed] [--rho 25]
                       [--rate-weight 0]]

Velocities in ft/s. Export writes A, B (surfaces flaperon, canard), B_gust, C, D (surfaces),
D_gust with the state, input, disturbance and output names (paper's units: ft, slug, s,
rad; the gust in ft/s). Margins (fsw_sas.margins) are those at the actuator inputs of the
design's output-feedback loop at --velocity with gains designed at --design-velocity (default
the paper's 1000 ft/s; give --velocity again for scheduled gains), on the flexible aircraft
(--rigid: the rigid design on the rigid aircraft), continuous or the graph's sampled law at
--dt s with an input delay of --delay s; --z-t-dot-weight adds Z_T_dot^2 to the cost of a
flexible design (fsw_sas.structural). Per loop the balanced disk margin and its gain (dB)
and phase (deg) margins, the classical margins, and the multiloop disk margin. In --json,
an unbounded margin is the string "inf" and one that does not apply is null. Errors print
one line on stderr and exit with status 2 (bad arguments) or 1 (the work failed); SIGINT and
SIGTERM one line and 130/143. A file is written under a temporary name and renamed onto
--output when complete.

``--hardware NAME`` (a profile other than ``ideal``, docs/hardware.md): ``export`` writes the
augmented model (the servo and filter states, the commands as inputs, the surfaces and their
rates as outputs, the flight computer's timing and the exact frame form at plant steps of
--dt s; fsw_plant.hardware.augmented.export_document); ``margins`` takes the margins at the
servo inputs of the flight computer's frame loop (fsw_sas.hardware_margins, the same keys):
the design flown with the servo-model compensation (``--law compensated``, what the SAS
flies from its gains), as printed, or designed on the hardware with the design's surfaces,
--rho, --z-t-dot-weight and --rate-weight (``designed``, fsw_sas.hardware_design).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from fsw_bringup_scripts.cli import output_file, staged_file, stoppable
from fsw_plant.hardware.profiles import PROFILES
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
    export.add_argument("--output", type=output_file, required=True, help="FILE.json|.npz|.mat")
    _hardware_options(export)
    locus = sub.add_parser("locus", help="open-loop velocity root locus (Fig. 1) as PNG")
    locus.add_argument("--from", dest="v_from", type=velocity, default=500.0, help="ft/s")
    locus.add_argument("--to", dest="v_to", type=velocity, default=2000.0, help="ft/s")
    locus.add_argument("--points", type=_points, default=300)
    locus.add_argument("--rigid", action="store_true", help="rigid 4-state model")
    locus.add_argument("--output", type=output_file, required=True, help="FILE.png")
    margins = sub.add_parser("margins", help="disk and classical margins at the actuator inputs")
    margins.add_argument("--velocity", type=velocity, required=True, help="ft/s")
    margins.add_argument("--design-velocity", type=velocity, default=None,
                         help="ft/s the gains are designed at (default 1000)")
    margins.add_argument("--design", choices=("rigid", "canard", "flaperon", "both"),
                         required=True)
    margins.add_argument("--z-t-dot-weight", type=_weight, default=0.0,
                         help="weight on Z_T_dot in the cost (canard, flaperon, both only)")
    margins.add_argument("--rigid", action="store_true",
                         help="rigid aircraft (only with --design rigid)")
    margins.add_argument("--dt", type=_seconds(False), default=None,
                         help="sample time of the graph's sampled law, s (default: continuous)")
    margins.add_argument("--delay", type=_seconds(True), default=0.0,
                         help="pure delay at the actuator inputs, s (needs --dt)")
    margins.add_argument("--json", action="store_true", help="machine-readable output")
    _hardware_options(margins)
    margins.add_argument("--law", choices=("compensated", "printed", "designed"),
                         default="compensated", help="with --hardware: the design with the "
                         "servo-model compensation, as printed, or designed on the hardware")
    margins.add_argument("--rho", type=_weight, default=25.0,
                         help="with --law designed: the control weight rho")
    margins.add_argument("--rate-weight", type=_weight, default=0.0,
                         help="with --law designed: the weight on each servo's rate")
    return parser


def _hardware_options(sub: argparse.ArgumentParser) -> None:
    sub.add_argument("--hardware", choices=tuple(PROFILES), default="ideal",
                     help="hardware profile (default ideal: the paper's model)")
    if "--dt" not in sub._option_string_actions:
        sub.add_argument("--dt", type=_seconds(False), default=None,
                         help="with --hardware: the plant step, s (default 0.001)")


def _seconds(zero_ok: bool):
    """argparse type: a time in s, > 0 (or >= 0 with ``zero_ok``) and at most 1 s."""
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
        if not (value >= 0.0 if zero_ok else value > 0.0) or not value <= 1.0:
            bound = ">= 0" if zero_ok else "> 0"
            raise argparse.ArgumentTypeError(f"must be {bound} and <= 1 s, got {text}")
        return value
    return parse


def _weight(text: str) -> float:
    """argparse type: a cost weight, finite and >= 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not 0.0 <= value < float("inf"):
        raise argparse.ArgumentTypeError(f"must be finite and >= 0, got {text}")
    return value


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
        raise CliError(f"fsw-model: error: argument --output: must end with one of "
                       f"{', '.join(EXPORT_FORMATS)}, got {str(args.output)!r}", status=2)
    if args.hardware == "ideal":
        if args.dt is not None:
            raise CliError("fsw-model: error: argument --dt: needs --hardware (the paper's "
                           "model is continuous)", status=2)
        doc = model_document(args.velocity, flexible=not args.rigid)
    else:
        from fsw_plant.hardware.augmented import export_document
        from fsw_plant.hardware.profiles import profile

        doc = export_document(args.velocity, profile(args.hardware), _plant_step(args),
                              flexible=not args.rigid)
    with staged_file(args.output) as temp:
        write_model(doc, temp)


def _plant_step(args) -> float:
    """The plant step of a hardware command, s (CliError if the profile's timing does not fit)."""
    from fsw_plant.plant_params import timing_problem

    dt = 0.001 if args.dt is None else args.dt
    if timing_problem(args.hardware, dt):
        raise CliError(f"fsw-model: error: argument --dt: {dt:g} s does not fit hardware "
                       f"{args.hardware} (its frame and delay must be whole numbers of steps)",
                       status=2)
    return dt


def _locus(args) -> None:
    if args.output.suffix.lower() != ".png":
        raise CliError(f"fsw-model: error: argument --output: must end with .png, got "
                       f"{str(args.output)!r}", status=2)
    if args.v_to <= args.v_from:
        raise CliError("fsw-model: error: argument --to: must be greater than --from", status=2)
    # Imported here: matplotlib is needed (and slow to import) only for this command.
    from fsw_bringup_scripts.locus_figure import open_loop_locus_figure

    fig = open_loop_locus_figure(args.v_from, args.v_to, args.points, flexible=not args.rigid)
    with staged_file(args.output) as temp:
        fig.savefig(temp, dpi=120)


def _plain(value):
    """JSON-safe: inf as the string "inf", NaN as null, recursively."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, float) and not np.isfinite(value):
        return None if np.isnan(value) else ("inf" if value > 0 else "-inf")
    return value


def margins_document(args) -> dict:
    """The margins of the ``margins`` verb as a document (see the module doc)."""
    from fsw_plant.paper import DESIGN_VELOCITY
    from fsw_sas.cases import CASES, case_margins
    from fsw_sas.margins import (
        REQUIRED_DISK_MARGIN,
        REQUIRED_GAIN_MARGIN_DB,
        REQUIRED_PHASE_MARGIN_DEG,
    )

    name = "rigid/rigid" if args.rigid else args.design
    case = CASES[name].weighted(args.z_t_dot_weight) if args.z_t_dot_weight else CASES[name]
    design_velocity = DESIGN_VELOCITY if args.design_velocity is None else args.design_velocity
    if args.hardware != "ideal":
        return _hardware_margins(args, case, design_velocity)
    margins = case_margins(case, [args.velocity], design_velocity, dt=args.dt, delay=args.delay)
    return {
        "velocity_ft_s": args.velocity, "design_velocity_ft_s": design_velocity,
        "design": args.design, "z_t_dot_weight": args.z_t_dot_weight, "case": case.label,
        "aircraft": "flexible" if case.plant_flexible else "rigid",
        "outputs": list(case.outputs), "dt_s": args.dt, "delay_s": args.delay,
        **margins.row(0),
        "requirement": {"gain_margin_db": REQUIRED_GAIN_MARGIN_DB,
                        "phase_margin_deg": REQUIRED_PHASE_MARGIN_DEG,
                        "disk_margin": REQUIRED_DISK_MARGIN},
    }


def _hardware_margins(args, case, design_velocity: float) -> dict:
    """The ``margins`` document of the frame loop on ``args.hardware`` (see the module doc)."""
    from fsw_plant.hardware.profiles import profile
    from fsw_sas.frame_law import FrameLaw
    from fsw_sas.hardware_design import design_on_hardware
    from fsw_sas.hardware_margins import frame_loop_arrays, frame_margins
    from fsw_sas.margins import (
        REQUIRED_DISK_MARGIN,
        REQUIRED_GAIN_MARGIN_DB,
        REQUIRED_PHASE_MARGIN_DEG,
    )
    from fsw_sas.saturated import fixed_law

    hardware, dt = profile(args.hardware), _plant_step(args)
    if args.law == "designed":
        law = design_on_hardware(hardware, design_velocity, dt, flexible=case.plant_flexible,
                                 rho=args.rho, gamma=case.gamma, beta=case.beta,
                                 z_t_dot_weight=args.z_t_dot_weight,
                                 rate_weight=args.rate_weight).law
    else:
        paper = fixed_law(case, design_velocity)
        law = (FrameLaw.compensated(paper, hardware, dt) if args.law == "compensated"
               else FrameLaw.literal(paper))
    margins = frame_margins(frame_loop_arrays(hardware, [args.velocity], law, dt,
                                              flexible=case.plant_flexible))
    return {
        "velocity_ft_s": args.velocity, "design_velocity_ft_s": design_velocity,
        "design": args.design, "z_t_dot_weight": args.z_t_dot_weight, "case": case.label,
        "aircraft": "flexible" if case.plant_flexible else "rigid",
        "outputs": list(law.measurements), "dt_s": dt, "delay_s": hardware.computer.delay_s,
        "hardware": hardware.name, "frame_s": hardware.computer.frame(dt), "law": args.law,
        "law_description": law.description, **margins.row(0),
        "requirement": {"gain_margin_db": REQUIRED_GAIN_MARGIN_DB,
                        "phase_margin_deg": REQUIRED_PHASE_MARGIN_DEG,
                        "disk_margin": REQUIRED_DISK_MARGIN},
    }


def _num(value, fmt: str) -> str:
    """``value`` in ``fmt`` ('W.Pf'); '-' for NaN and 'inf' in the same width."""
    width = int(fmt.split(".")[0])
    if np.isnan(value):
        return f"{'-':>{width}}"
    return f"{'inf':>{width}}" if np.isinf(value) else format(value, fmt)


def margins_table(doc: dict) -> str:
    """The margins document as a readable table."""
    sampled = f"sampled, dt = {doc['dt_s']:g} s" if doc["dt_s"] else "continuous"
    if doc["delay_s"]:
        sampled += f", input delay {doc['delay_s']:g} s"
    if "hardware" in doc:
        sampled = (f"on {doc['hardware']} ({doc['law']}: {doc['law_description']}), frame "
                   f"{doc['frame_s']:g} s, delay {doc['delay_s']:g} s, plant step "
                   f"{doc['dt_s']:g} s; at the servo inputs")
    lines = [f"Margins at the actuator inputs: {doc['case']}, {doc['velocity_ft_s']:g} ft/s, "
             f"gains designed at {doc['design_velocity_ft_s']:g} ft/s, {sampled}",
             f"closed loop {'stable' if doc['stable'] else 'UNSTABLE (every margin 0)'}",
             f"{'loop':10s} {'disk':>6s} {'DGM dB':>7s} {'DPM deg':>8s} {'at rad/s':>9s} | "
             f"{'GM up dB':>8s} {'GM dn dB':>8s} {'PM deg':>7s} {'at rad/s':>9s} "
             f"{'delay s':>8s}"]
    for surface, loop in doc["loops"].items():
        c = loop["classical"]
        lines.append(f"{surface:10s} {_num(loop['disk_margin'], '6.3f')} "
                     f"{_num(loop['gain_margin_db'], '7.2f')} "
                     f"{_num(loop['phase_margin_deg'], '8.1f')} "
                     f"{_num(loop['disk_frequency_rad_s'], '9.1f')} | "
                     f"{_num(c['gain_margin_up_db'], '8.2f')} "
                     f"{_num(c['gain_margin_down_db'], '8.2f')} "
                     f"{_num(c['phase_margin_deg'], '7.1f')} "
                     f"{_num(c['crossover_frequency_rad_s'], '9.1f')} "
                     f"{_num(c['delay_margin_s'], '8.4f')}")
    ml = doc["multiloop"]
    lines.append(f"{'multiloop':10s} {_num(ml['disk_margin'], '6.3f')} "
                 f"{_num(ml['gain_margin_db'], '7.2f')} {_num(ml['phase_margin_deg'], '8.1f')} "
                 f"{_num(ml['frequency_rad_s'], '9.1f')}")
    req, ok = doc["requirement"], doc["meets_mil_f_9490d"]
    lines.append(f"MIL-F-9490D ({req['gain_margin_db']:g} dB, {req['phase_margin_deg']:g} deg): "
                 f"classical loop at a time {'met' if ok['classical'] else 'NOT met'}; "
                 f"multiloop disk >= {req['disk_margin']:.3f} "
                 f"{'met' if ok['disk'] else 'NOT met'}")
    return "\n".join(lines)


def _margins(args) -> None:
    if args.rigid and args.design != "rigid":
        raise CliError("fsw-model: error: argument --rigid: the rigid aircraft flies only "
                       "--design rigid", status=2)
    if args.z_t_dot_weight and args.design == "rigid":
        raise CliError("fsw-model: error: argument --z-t-dot-weight: the rigid design has no "
                       "bending state (use canard, flaperon or both)", status=2)
    if args.delay and args.dt is None:
        raise CliError("fsw-model: error: argument --delay: needs --dt (the delay of the "
                       "continuous loop is its delay margin)", status=2)
    if args.hardware != "ideal" and args.delay:
        raise CliError("fsw-model: error: argument --delay: the hardware profile has its "
                       "own computation delay", status=2)
    given = [name for name, value, default in (("--law", args.law, "compensated"),
                                               ("--rho", args.rho, 25.0),
                                               ("--rate-weight", args.rate_weight, 0.0))
             if value != default]
    if given and (args.hardware == "ideal" or (args.law != "designed" and given != ["--law"])):
        needs = "--hardware" if args.hardware == "ideal" else "--law designed"
        raise CliError(f"fsw-model: error: argument {given[0]}: needs {needs}", status=2)
    doc = margins_document(args)
    print(json.dumps(_plain(doc), indent=1) if args.json else margins_table(doc))


@stoppable("fsw-model")
def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``fsw-model`` console script; returns the exit status."""
    try:
        args = build_parser().parse_args(argv)
        {"eig": _eig, "export": _export, "locus": _locus,
         "margins": _margins}[args.command](args)
    except CliError as err:
        print(err, file=sys.stderr)
        return err.status
    except OSError as err:
        print(f"fsw-model: error: cannot write {getattr(args, 'output', '')}: "
              f"{err.strerror or err}", file=sys.stderr)
        return 1
    except ValueError as err:
        print(f"fsw-model: error: {err}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
