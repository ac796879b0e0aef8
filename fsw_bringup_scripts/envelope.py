"""``fsw-envelope``: accelerate through the speed envelope twice, fixed gains and scheduled.

    fsw-envelope [--output fsw_envelope] [--design flaperon] [--start 600] [--end 2400]
                 [--acceleration 30] [--fixed 1000] [--threshold 10] [--processes one]
                 [--hardware ideal|x29]

Both flights fly the same ramp (``fsw_bringup_scripts.envelope_flight``) in Dryden turbulence
with the pilot's stick noise: ``fixed`` with the design's gains at ``--fixed`` ft/s,
``scheduled`` with the gain scheduler following the airspeed. Each goes to a bag
(``OUTPUT/fixed``, ``OUTPUT/scheduled``); ``OUTPUT/envelope.png`` overlays them (airspeed, q,
alpha, Z_T, both surfaces, the gains' velocity) and ``OUTPUT/summary.json`` holds the numbers
printed: where the fixed-gain flight departs beside the linear boundary of its sampled loop,
the scheduled flight's surface RMS and saturation per speed band, and how closely each bag
matches its replay offline. Everything is written into a staging directory and moved into
OUTPUT when complete (``fsw_bringup_scripts.cli.staged_directory``): a flight that fails or is
interrupted writes nothing there. Exit 0 when both flights were flown and each matches its
replay to 1e-9 (a departure is a reported outcome), 1 when one does not or a flight could not
be flown (a node failed, the graph stalled), 2 on a bad argument, 130/143 on SIGINT/SIGTERM
(one line).

``--hardware x29`` flies both flights on the hardware profile (docs/hardware.md): the design
made on the hardware with the design's surfaces (default ``both``: the recommended design),
scheduled by the gain scheduler's hardware option, fixed at ``--fixed``; the saturated share
is then the steps with a servo limit active, the boundary the fixed frame loop's.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

from fsw_bringup_scripts.cli import (
    Interrupted,
    OneLineArgumentParser,
    output_dir,
    staged_directory,
    stoppable,
)
from fsw_plant.hardware.profiles import PROFILES

#: Largest state difference between a bag and its offline replay (relative to the largest
#: state) for the graph to count as the offline loop: lockstep is exact, so only the rounding
#: of the gust's SI conversion is left (about 1e-16).
REPLAY_TOLERANCE = 1e-9
#: Where the bags, the figure and the summary go without --output (the current directory).
DEFAULT_OUTPUT = "fsw_envelope"
#: The figure and the summary in the output directory (besides a bag per flight).
FIGURE, SUMMARY = "envelope.png", "summary.json"


def _positive(text: str) -> float:
    value = float(text)
    if not (math.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text}")
    return value


def _speed(text: str) -> float:
    value = _positive(text)
    if not 100.0 <= value <= 3000.0:
        raise argparse.ArgumentTypeError(f"must lie in the model's 100..3000 ft/s, got {text}")
    return value


def _threshold(text: str) -> float:
    value = float(text)
    if not (math.isfinite(value) and 0.0 <= value <= 1000.0):
        raise argparse.ArgumentTypeError(f"must lie in 0..1000 ft/s, got {text}")
    return value


def _blend(text: str) -> float:
    value = float(text)
    if not (math.isfinite(value) and 0.0 <= value <= 3600.0):
        raise argparse.ArgumentTypeError(f"must lie in 0..3600 s, got {text}")
    return value


def _seed(text: str) -> int:
    value = int(text)
    if not 0 <= value <= 2**31 - 2:
        raise argparse.ArgumentTypeError(f"must lie in 0..{2**31 - 2}, got {text}")
    return value


def parser() -> argparse.ArgumentParser:
    p = OneLineArgumentParser(prog="fsw-envelope", description=__doc__.split("\n\n")[0])
    p.add_argument("--output", type=output_dir, default=None, help="directory of the bags, "
                   f"figure and summary (default {DEFAULT_OUTPUT}; created if missing, in an "
                   "existing parent)")
    p.add_argument("--overwrite", action="store_true", help="replace bags already there")
    p.add_argument("--design", choices=("rigid", "canard", "flaperon", "both"),
                   default=None, help="the design flown, fixed and scheduled: the rigid "
                   "design (4 measurements) or a flexible Table 5 design (6); default "
                   "flaperon, with --hardware both (the recommended design on the hardware)")
    p.add_argument("--hardware", choices=tuple(PROFILES), default="ideal",
                   help="hardware profile of the plant, the SAS and the schedule")
    p.add_argument("--start", type=_speed, default=600.0, help="ramp start, ft/s")
    p.add_argument("--end", type=_speed, default=2400.0, help="ramp end, ft/s")
    p.add_argument("--acceleration", type=_positive, default=30.0, help="ft/s^2")
    p.add_argument("--fixed", type=_speed, default=1000.0,
                   help="velocity of the fixed gains, ft/s")
    p.add_argument("--threshold", type=_threshold, default=None,
                   help="the scheduler pushes when the airspeed has moved this much, ft/s "
                   "(default 10; with --hardware 1)")
    p.add_argument("--blend-time", type=_blend, default=None,
                   help="the SAS blends each new law in over this sample time, s (default "
                   "0.5; with --hardware 0: at once)")
    p.add_argument("--dt", type=_positive, default=0.001, help="sample time, s")
    p.add_argument("--seed", type=_seed, default=0,
                   help="Dryden (seed) and stick (seed + 1) noise")
    p.add_argument("--no-stick-noise", dest="stick_noise", action="store_false",
                   help="fly without the pilot's stick noise")
    p.add_argument("--processes", choices=("one", "per-node"), default="one",
                   help="the graph in this process, or one process per node")
    p.add_argument("--flights", default="fixed,scheduled",
                   help="comma list of the flights to fly (fixed, scheduled)")
    p.add_argument("--child", help=argparse.SUPPRESS)
    p.add_argument("--flight", help=argparse.SUPPRESS)
    return p


def _scenario(args: argparse.Namespace, p: argparse.ArgumentParser):
    from fsw_bringup_scripts.envelope_scenario import FOLLOWING, Scenario

    if args.start == args.end:
        p.error("argument --end: must differ from --start")
    if not 1e-5 <= args.dt <= 0.1:
        p.error(f"argument --dt: must lie in 1e-05..0.1 s, got {args.dt:g}")
    try:
        ideal = args.hardware == "ideal"
        threshold, blend = FOLLOWING["ideal" if ideal else "hardware"]
        design = args.design or ("flaperon" if ideal else "both")
        scenario = Scenario(design=design, start_ft_s=args.start, end_ft_s=args.end,
                            acceleration=args.acceleration, fixed_ft_s=args.fixed,
                            threshold_ft_s=threshold if args.threshold is None
                            else args.threshold, dt=args.dt, seed=args.seed,
                            stick_noise=args.stick_noise, hardware=args.hardware,
                            blend_time=blend if args.blend_time is None else args.blend_time)
    except ValueError as err:
        p.error(f"argument --fixed: {err}")
    from fsw_plant.plant_params import timing_problem

    if args.hardware != "ideal" and timing_problem(args.hardware, args.dt):
        p.error(f"argument --dt: {args.dt:g} s does not fit hardware {args.hardware} (its "
                "frame and delay must be whole numbers of steps)")
    from fsw_plant.plant_params import SPECS

    duration = next(spec for spec in SPECS if spec.name == "duration")
    reason = duration.problem(scenario.steps * scenario.dt)
    if reason:
        p.error(f"argument --acceleration: the ramp is too long for the plant: {reason}")
    return scenario


def _child(scenario, node: str, flight: str) -> int:
    """One node of a per-node flight. The plant waits for its two /fsw/state observers in
    other processes: the gust node and the caller's recorder."""
    from fsw_bringup_scripts.graph import make_factories
    from fsw_plant.contract.runtime import run

    config = scenario.config(flight, min_state_subscribers=2)
    try:
        return run(make_factories(config, (node,), {}), args=[])
    except Interrupted:  # stopped before the node ran: the parent reports the interruption
        return 0


class _Progress:
    """One line on stderr per second of wall time: sim time flown and airspeed."""

    def __init__(self, scenario, flight: str) -> None:
        self.scenario, self.flight = scenario, flight
        self.next = time.monotonic()

    def __call__(self, t: float) -> None:
        if time.monotonic() < self.next:
            return
        self.next = time.monotonic() + 1.0
        total = self.scenario.profile.duration
        print(f"  {self.flight}: t = {t:6.2f} of {total:.2f} s, "
              f"{self.scenario.profile.velocity(t):6.0f} ft/s", file=sys.stderr, flush=True)


def _report(scenario, results: dict, boundary) -> dict:
    """Print the tables; the summary's numbers."""
    summary: dict = {"scenario": {k: v for k, v in vars(scenario).items()
                                  if not k.startswith("_") and k != "schedule"}}
    print(f"\nfsw-envelope: {scenario.design} design, {scenario.start_ft_s:g} -> "
          f"{scenario.end_ft_s:g} ft/s at {scenario.acceleration:g} ft/s^2, dt "
          f"{scenario.dt:g} s, Dryden turbulence"
          f"{' and stick noise' if scenario.stick_noise else ''} (seed {scenario.seed})"
          f"{'' if scenario.hardware == 'ideal' else f', hardware {scenario.hardware}'}")
    print(f"  {'flight':10s} {'steps':>7s} {'wall s':>7s} {'departed at':>13s} "
          f"{'saturated':>10s} {'bag vs replay':>14s}")
    for name, r in results.items():
        departed = f"{r.departure_ft_s:8.1f} ft/s" if r.departure_ft_s else "no"
        print(f"  {name:10s} {len(r.replay.u):7d} {r.wall_s:7.1f} {departed:>13s} "
              f"{r.replay.saturated.mean():10.1%} {r.replay_error:14.1e}")
        summary[name] = {"steps": len(r.replay.u), "wall_s": r.wall_s,
                         "departure_ft_s": r.departure_ft_s, "departure": r.replay.departed,
                         "saturated_fraction": float(r.replay.saturated.mean()),
                         "replay_error": r.replay_error, "law_changes": len(r.replay.changes),
                         "bands": [vars(b) for b in r.bands()]}
    fixed = results.get("fixed")
    if fixed is not None:
        predicted = boundary.velocity
        summary["fixed_boundary"] = {"velocity_ft_s": predicted, "mode": boundary.mode}
        print(f"\n  fixed gains at {scenario.fixed_ft_s:g} ft/s: the sampled loop's first "
              f"instability above them (linear, {boundary.mode or 'none'}) at "
              f"{predicted:.1f} ft/s" if predicted else "\n  fixed gains: no linear "
              "instability on the ramp")
        if fixed.departure_ft_s and predicted:
            error = fixed.departure_ft_s / predicted - 1.0
            summary["fixed_boundary"]["departure_error"] = error
            print(f"  {'':12s} {'predicted':>10s} {'graph':>10s} {'rel. error':>11s}")
            print(f"  {'departure':12s} {predicted:10.1f} {fixed.departure_ft_s:10.1f} "
                  f"{error:+11.2%}   (ft/s)")
    scheduled = results.get("scheduled")
    if scheduled is not None:
        print(f"\n  scheduled flight: {len(scheduled.replay.changes)} law changes; surface RMS "
              "(deg) and saturated commands per speed band")
        print(f"  {'band ft/s':>12s} {'flaperon':>9s} {'canard':>9s} {'saturated':>10s}")
        for b in scheduled.bands():
            print(f"  {b.low:5.0f}-{b.high:<6.0f} {math.degrees(b.rms['flaperon']):9.3f} "
                  f"{math.degrees(b.rms['canard']):9.3f} {b.saturated:10.1%}")
    return summary


class FlightError(RuntimeError):
    """A flight could not be flown (a node failed, the graph stalled): one line, exit 1."""


@stoppable("fsw-envelope")
def main(argv: list[str] | None = None) -> int:
    """Entry point of ``fsw-envelope``; the exit code (see the module docstring)."""
    p = parser()
    args = p.parse_args(argv)
    flights = [f for f in args.flights.split(",") if f]
    unknown = sorted(set(flights) - {"fixed", "scheduled"})
    if unknown or not flights:
        p.error(f"argument --flights: choose from fixed, scheduled, got {args.flights!r}")
    scenario = _scenario(args, p)
    if args.child:
        return _child(scenario, args.child, args.flight)
    output = args.output
    if output is None:  # the default, checked by the rule of every output
        try:
            output = output_dir(DEFAULT_OUTPUT)
        except argparse.ArgumentTypeError as err:
            p.error(f"argument --output: {err}")
    for flight in flights:
        if (output / flight).exists() and not args.overwrite:
            p.error(f"argument --output: {output / flight} exists (use --overwrite or another "
                    "--output)")
    try:
        with staged_directory(output, "fsw-envelope") as staging:
            return _fly_and_report(scenario, flights, args.processes, output, staging)
    except FlightError as err:
        print(f"fsw-envelope: {err}", file=sys.stderr)
        return 1


def _fly_and_report(scenario, flights: list[str], processes: str, output: Path,
                    staging: Path) -> int:
    """Fly each flight into ``staging`` (named by ``output``, where it will be), print the
    tables, draw the figure, write the summary; the exit code."""
    from fsw_bringup_scripts.envelope_figure import draw
    from fsw_bringup_scripts.envelope_flight import analyse, fixed_gain_boundary, fly

    results = {}
    for flight in flights:
        bag = staging / flight
        print(f"flying {flight} ({processes} process{'es' if processes != 'one' else ''}"
              f") -> {output / flight}", file=sys.stderr, flush=True)
        try:
            wall = fly(scenario, flight, bag, processes, _Progress(scenario, flight))
            results[flight] = analyse(scenario, flight, bag, wall)
        except (RuntimeError, TimeoutError, ValueError) as err:
            raise FlightError(f"the {flight} flight failed (nothing written to {output}): "
                               f"{err}") from None
    boundary = fixed_gain_boundary(scenario)
    summary = _report(scenario, results, boundary)
    draw(scenario, results, staging / FIGURE, boundary.velocity)
    (staging / SUMMARY).write_text(json.dumps(summary, indent=2, default=str))
    print(f"\n  figure {output / FIGURE}, summary {output / SUMMARY}")
    mismatched = [f for f, r in results.items() if not r.replay_error <= REPLAY_TOLERANCE]
    if mismatched:
        print(f"fsw-envelope: the graph differs from its replay in {', '.join(mismatched)} "
              f"(more than {REPLAY_TOLERANCE:g})", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
