"""``fsw-demo``: the design-point closed loop through the node graph, like the paper's Fig. 12.

1000 ft/s, flexible aircraft, the integrated flexible canard design (rho = 25) flown through the
six measurements (u0, n_z, theta, q, Z_T, Z_T_dot), lockstep at dt = 1 ms, the sharp 8.73 ft/s
gust, recorded to a rosbag2 bag (MCAP by default) by a ``BagRecorder`` in the same executor
(fsw_bringup_scripts.graph_bag). The summary and the figure are computed FROM THE BAG.

The sharp gust (``--gust``, see fsw_sas.responses.sharp_gust_response):

- ``step`` (default): a sharp-edged gust, the aircraft entering air that rises at 8.73 ft/s
  from t = 0, sent by fsw_gust's gust node through /fsw/gust (``gust_type`` sharp with a pulse
  width covering the whole run). The plant's alpha is kinematic; relative to the rising air
  it is alpha + w/U, which starts at 8.73/U (0.5 deg) and returns to zero.
- ``initial``: its initial-condition equivalent, x(0) = (0, 8.73/U, 0, 0, 0, 0), no gust input.
  For the inertial measurements both give the same q within 0.5 % (tested).
- ``pulse``: a one-sample pulse of 8.73 ft/s (an impulse of 8.73 dt ft) from the gust node.

The step gust's feedthrough into n_z reaches the SAS one sample late (the plant measures
y_k = C x_k + D v_{k-1}), so q differs from the continuous loop by an O(dt) transient over the
first ~0.1 s; the summary gives the difference over the run and from ``SETTLE_S`` on.

References computed with the core: the graph's own sampled-data recursion offline
(fsw_sas.offline.sampled_loop, same gust sequence; should agree to rounding) and the
continuous-time closed loop (initial-condition equivalent, or the impulse for ``pulse``).

The bag and the figure are written into a staging directory and moved into ``--output`` when
both are complete (``fsw_bringup_scripts.cli.staged_directory``): a run that is interrupted
or times out writes nothing there.

Exit codes: 0 when the run was flown to ``--duration``; 2 for a bad argument (one line on
stderr, before anything starts); 3 when the aircraft departed first (the summary of what was
flown is printed, and one line on stderr says where it departed); 1 when the graph did not
finish within its wall-time bound; 130/143 on SIGINT/SIGTERM (one line).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

import numpy as np

from fsw_bringup_scripts.cli import (
    EXIT_DEPARTED,
    OneLineArgumentParser,
    number,
    output_dir,
    staged_directory,
    stoppable,
)
from fsw_plant.paper import DESIGN_VELOCITY, SHARP_GUST_FT_S

if TYPE_CHECKING:
    from fsw_bringup_scripts.graph import GraphConfig
    from fsw_sas.control_law import ControlLaw
    from fsw_sas.offline import Reference

GUSTS = ("step", "initial", "pulse")
#: What fsw-demo writes into its --output directory: the bag and the figure.
BAG, FIGURE = "fsw_demo_bag", "fsw_demo_fig12.png"
#: Start of the second window of the comparison with continuous time, s: the step gust's
#: feedthrough into n_z reaches the SAS one sample late (y_k = C x_k + D v_{k-1}), an O(dt)
#: transient of the first ~0.1 s (about 10 % of peak q at dt = 1 ms, 1 % at 0.1 ms).
SETTLE_S = 0.1
#: Longest run the step gust covers (the gust node's pulse_width limit is 10 s), s.
MAX_STEP_DURATION = 9.9
#: Longest run of any gust, s of sim time.
MAX_DURATION = 30.0
#: Wall time a run may take besides its steps, s, and per step (at least 500 steps/s), s.
WALL_BASE_S, WALL_PER_STEP_S = 60.0, 2e-3


class Samples(Protocol):
    """What the summary needs: t (s), states x, surfaces u (rad), their names."""

    x: np.ndarray
    u: np.ndarray
    states: tuple[str, ...]
    surfaces: tuple[str, ...]

    @property
    def t(self) -> np.ndarray: ...


def settling_time(t: np.ndarray, signal: np.ndarray, fraction: float = 0.05) -> float:
    """Last time |signal| exceeds ``fraction`` of its peak, s (0 for a signal of zeros)."""
    above = np.nonzero(np.abs(signal) > fraction * np.max(np.abs(signal)))[0]
    return float(t[above[-1]]) if len(above) else 0.0


def gust_sequence(gust: str, n: int) -> np.ndarray:
    """Vertical gust per step k = 0..n-1, ft/s, positive up, for the ``--gust`` choice."""
    w = np.zeros(n)
    if gust == "step":
        w[:] = SHARP_GUST_FT_S
    elif gust == "pulse":
        w[0] = SHARP_GUST_FT_S
    return w


def describe_gust(gust: str, velocity_ft_s: float, pulse_width: float) -> str:
    """One line saying how the sharp gust is modelled in this run."""
    a0 = np.degrees(SHARP_GUST_FT_S / velocity_ft_s)
    return {
        "step": f"sharp-edged gust: a step of {SHARP_GUST_FT_S} ft/s through /fsw/gust from t = 0 "
                f"(fsw_gust sharp, pulse width {pulse_width:g} s covering the run); alpha "
                f"relative to the air = alpha + w/U, {a0:.3f} deg at t = 0",
        "initial": f"sharp-edged gust as its initial-condition equivalent: alpha(0) = "
                   f"{SHARP_GUST_FT_S}/U = {a0:.3f} deg, no gust input",
        "pulse": f"one-sample pulse of {SHARP_GUST_FT_S} ft/s through /fsw/gust (an impulse of "
                 f"{SHARP_GUST_FT_S} dt ft)",
    }[gust]


def summary(rec: Samples, velocity_ft_s: float, gains: ControlLaw, gust: str,
            dt: float) -> tuple[dict[str, float], Reference]:
    """Peaks, settling time, RMS surfaces, differences from the offline responses; and the
    continuous-time reference (alpha relative to the air for the step gust). ``rec`` holds the
    samples flown, every ``dt`` s from t = 0: the whole run, or a departed run up to its last
    sample (a difference over a window the run did not reach is NaN)."""
    from fsw_sas.offline import continuous_impulse, continuous_initial, sampled_loop

    n = len(rec.t) - 1
    w = gust_sequence(gust, n)
    x0 = rec.x[0] if gust == "initial" else None
    offline = sampled_loop(velocity_ft_s, True, gains, dt, n, x0=x0, gust_ft_s=w)
    i = {name: rec.states.index(name) for name in ("alpha", "q", "Z_T")}
    alpha_air = rec.x[:, i["alpha"]] + (SHARP_GUST_FT_S / velocity_ft_s if gust == "step" else 0.0)
    if gust == "pulse":
        cont = continuous_impulse(velocity_ft_s, True, gains, rec.t, SHARP_GUST_FT_S * dt)
    else:
        x_eq = np.zeros(len(rec.states))
        x_eq[i["alpha"]] = SHARP_GUST_FT_S / velocity_ft_s
        cont = continuous_initial(velocity_ft_s, True, gains, rec.t, x_eq)
    values = {
        "peak |q| (deg/s)": float(np.degrees(np.max(np.abs(rec.x[:, i["q"]])))),
        "peak |alpha| relative to the air (deg)": float(np.degrees(np.max(np.abs(alpha_air)))),
        "peak |Z_T| (tip/semispan)": float(np.max(np.abs(rec.x[:, i["Z_T"]]))),
        "q settling time, 5 % (s)": settling_time(rec.t, rec.x[:, i["q"]]),
    }
    for j, name in enumerate(rec.surfaces):
        values[f"RMS {name} over the run (deg)"] = float(
            np.degrees(np.sqrt(np.mean(rec.u[:, j] ** 2))))
    values["max rel. diff. from offline sampled loop"] = float(
        np.max(np.abs(rec.x - offline.x)) / np.max(np.abs(offline.x)))
    q_scale = np.max(np.abs(cont.x[:, i["q"]]))
    values["max rel. diff. of q from continuous time"] = _largest(
        rec.x[2:, i["q"]] - cont.x[2:, i["q"]]) / q_scale
    later = rec.t >= SETTLE_S
    values[f"  the same from t = {SETTLE_S:g} s on"] = _largest(
        rec.x[later, i["q"]] - cont.x[later, i["q"]]) / q_scale
    values["max rel. diff. of alpha (air) from continuous time"] = _largest(
        alpha_air[2:] - cont.x[2:, i["alpha"]]) / np.max(np.abs(cont.x[:, i["alpha"]]))
    return values, cont


def _largest(values: np.ndarray) -> float:
    """max |values|, NaN for none (a window a departed run did not reach)."""
    return float(np.max(np.abs(values))) if values.size else float("nan")


def plot(rec: Samples, cont: Reference, path: str, velocity_ft_s: float,
         alpha_offset: float = 0.0) -> None:
    """Pitch rate (deg/s) and alpha relative to the air (deg; the recorded alpha plus
    ``alpha_offset`` rad) vs time: graph (from the bag) and continuous-time reference."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(6, 5))
    for ax, name, label, offset in zip(axes, ("q", "alpha"),
                                       ("q (deg/s)", "alpha rel. to the air (deg)"),
                                       (0.0, alpha_offset), strict=True):
        j = rec.states.index(name)
        ax.plot(rec.t, np.degrees(rec.x[:, j] + offset), label="node graph (lockstep, bag)")
        ax.plot(cont.t, np.degrees(cont.x[:, j]), "--", label="continuous time")
        ax.set_ylabel(label)
        ax.grid(True)
    axes[0].legend()
    axes[0].set_title(f"Flexible aircraft, integrated canard design, {velocity_ft_s:g} ft/s")
    axes[1].set_xlabel("t (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def demo_config(gains: ControlLaw | None, gust: str, duration: float,
                dt: float, executor: str = "events") -> tuple[GraphConfig, tuple[str, ...]]:
    """The lockstep graph of one demo run at 1000 ft/s (flexible aircraft) and its nodes."""
    from fsw_bringup_scripts.graph import GraphConfig
    from fsw_plant.contract.units import gust_to_si

    x0 = [0.0] * 6
    if gust == "initial":
        x0[1] = SHARP_GUST_FT_S / DESIGN_VELOCITY
    width = duration + dt if gust == "step" else dt
    gust_node = {"dt": dt, "gust_type": "sharp", "gust_amplitude": gust_to_si(SHARP_GUST_FT_S),
                 "pulse_width": width, "stick_noise": False}
    config = GraphConfig(velocity_ft_s=DESIGN_VELOCITY, flexible=True, dt=dt, duration=duration,
                         initial_state=x0 if gust == "initial" else [], law=gains,
                         gust_parameters={} if gust == "initial" else gust_node,
                         executor=executor)
    nodes = ("plant", "sas") if gust == "initial" else ("plant", "sas", "gust")
    return config, nodes


def fly(config: GraphConfig, nodes: tuple[str, ...], bag: Path, storage: str = "mcap",
        quiet: bool = False) -> tuple[dict[str, int], str]:
    """Run the lockstep graph once in this process, recorded to ``bag``; returns the
    recorder's message counts by topic and the plant's departure ('' if it flew to the end)."""
    from fsw_bringup_scripts.graph_bag import run_recorded

    steps = round(config.duration / config.dt)

    def progress(t: float) -> None:
        if not quiet:
            print(f"\r  sim t = {t:6.3f} / {config.duration:g} s", end="", file=sys.stderr,
                  flush=True)

    try:
        _, counts, made = run_recorded(config, nodes, bag, storage=storage, progress=progress,
                                       wall_timeout=WALL_BASE_S + steps * WALL_PER_STEP_S)
    finally:
        if not quiet:  # end the progress line, however the run ended
            print(file=sys.stderr)
    return counts, made["plant"].protocol.departed


@stoppable("fsw-demo")
def main(argv: list[str] | None = None) -> int:
    """Entry point of ``fsw-demo``; the exit code (see the module docstring)."""
    p = OneLineArgumentParser(prog="fsw-demo",
                              description="Design-point closed loop through the node graph")
    p.add_argument("--gust", choices=GUSTS, default="step",
                   help="sharp gust as a step through /fsw/gust (default), its "
                        "initial-condition equivalent, or a one-sample pulse")
    p.add_argument("--duration", type=number(high=MAX_DURATION, above=0.0, unit="s"),
                   default=3.0, help=f"sim time, s (at most {MAX_STEP_DURATION:g} for the step "
                                     f"gust, {MAX_DURATION:g} else)")
    p.add_argument("--dt", type=number(above=0.0, unit="s"), default=0.001, help="s")
    p.add_argument("--executor", choices=("events", "single"), default="events")
    p.add_argument("--storage", choices=("mcap", "sqlite3"), default="mcap")
    p.add_argument("--output", type=output_dir, default=Path("."),
                   help=f"directory for {FIGURE} and the bag {BAG} (replaced; created if "
                        "missing, in an existing parent)")
    args = p.parse_args(argv)
    if args.gust == "step" and not args.duration <= MAX_STEP_DURATION:
        p.error(f"argument --duration: must be in (0, {MAX_STEP_DURATION:g}] s for the step "
                f"gust, got {args.duration:g}")
    from fsw_bringup_scripts.graph import parameter_problems
    from fsw_sas.designs import design_law

    config, nodes = demo_config(None, args.gust, args.duration, args.dt, args.executor)
    for node, name, reason in parameter_problems(config, nodes):  # dt comes before pulse_width
        p.error(f"argument {'--duration' if name == 'duration' else '--dt'}: {reason} "
                f"({node} node)")
    gains = config.law = design_law(DESIGN_VELOCITY, flexible=True)  # once the values are good
    print(f"gains: {gains.description}; measurements {', '.join(gains.measurements)}")
    print(f"gust: {describe_gust(args.gust, DESIGN_VELOCITY, args.duration + args.dt)}")
    print(f"recording to {args.output / BAG} ({args.storage})")
    try:
        with staged_directory(args.output, "fsw-demo") as staging:
            return fly_and_summarize(config, nodes, args, staging)
    except TimeoutError as err:  # the graph did not fly (nothing is written)
        print(f"fsw-demo: error: {err}", file=sys.stderr)
        return 1


def fly_and_summarize(config: GraphConfig, nodes: tuple[str, ...], args: argparse.Namespace,
                      staging: Path) -> int:
    """Fly the demo into ``staging`` (the bag, then the figure from it), print the summary;
    the exit code (0, or EXIT_DEPARTED with one line on stderr)."""
    from fsw_bringup_scripts.graph_bag import read_samples

    gains = config.law
    start = time.monotonic()
    counts, departed = fly(config, nodes, staging / BAG, args.storage)
    wall = time.monotonic() - start
    rec = read_samples(staging / BAG)
    steps = len(rec.t) - 1
    print(f"{steps} lockstep steps in {wall:.2f} s wall ({steps / wall:.0f} steps/s incl. "
          f"start-up); bag: " + ", ".join(f"{t} {n}" for t, n in sorted(counts.items())))
    print(f"outcome: {'DEPARTED: ' + departed if departed else 'flown to the end'}")
    print("summary (from the bag):")
    values, cont = summary(rec, DESIGN_VELOCITY, gains, args.gust, args.dt)
    for key, value in values.items():
        print(f"  {key:52s} {value:.6g}")
    plot(rec, cont, str(staging / FIGURE), DESIGN_VELOCITY,
         SHARP_GUST_FT_S / DESIGN_VELOCITY if args.gust == "step" else 0.0)
    print(f"figure: {args.output / FIGURE}")
    if departed:
        print(f"fsw-demo: the aircraft departed after {steps} steps: {departed}",
              file=sys.stderr)
        return EXIT_DEPARTED
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
