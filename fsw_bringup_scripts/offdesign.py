"""``fsw-offdesign``: the plant at 1400 ft/s with the 1000 ft/s design-point gains, then the
gain scheduler's /fsw_gain_scheduler/reload, and the difference (cf. the paper's Fig. 13).

Both runs: flexible aircraft, the sharp 8.73 ft/s gust as its initial-condition equivalent,
lockstep, one process. ``--design rigid`` (default, the paper's Figs. 4/5 case): the rigid-model
canard design flown through (u0, n_z, theta, q); ``--design flexible`` (Figs. 12/13): the
integrated flexible design through six measurements. The second run's gains come from the
scheduler's schedule of the same kind at 1400 ft/s, pushed into the running SAS with
SetParametersAtomically through the reload service.

With the flexible design-point gains the *sampled* loop at 1400 ft/s diverges although the
continuous loop is stable: the SAS removes the canard's feedthrough into n_z with the 1000 ft/s
model, and the mismatch left at 1400 ft/s closes a one-sample loop of gain about -1.4
(fsw_sas.sampled_data); the rigid design's is about -0.8. That run departs (the plant stops
integrating at its departure bounds): a departure is an outcome, reported with the summary of
what was flown up to it (a difference over a window the run did not reach is nan).

Exit codes: 0 when the second run, on the scheduled gains, flies to the end (whatever the
first did: its departure is what the comparison shows); 3 when the second run departed too;
2 for a bad argument (one line on stderr, before anything starts: the velocity must lie in
the range of the scheduler's grid, the duration in (0, 30] s); 1 when the graph or the reload
failed; 130/143 on SIGINT/SIGTERM (one line; the command writes no files).
"""

from __future__ import annotations

import sys
import time
from typing import TYPE_CHECKING

from fsw_bringup_scripts.cli import EXIT_DEPARTED, SIGNALS, OneLineArgumentParser, number, stoppable
from fsw_bringup_scripts.demo import WALL_BASE_S, WALL_PER_STEP_S, summary
from fsw_plant.paper import DESIGN_VELOCITY, SHARP_GUST_FT_S

if TYPE_CHECKING:
    from fsw_bringup_scripts.graph import Recording
    from fsw_sas.control_law import ControlLaw
    from fsw_sas.sas_node import SasNode

#: Longest run, s of sim time.
MAX_DURATION = 30.0
#: The plant's sample time, s (GraphConfig's default).
DT = 0.001


class FlightError(RuntimeError):
    """The graph did not fly a run (a timeout, a failed reload): one line, exit code 1."""


def _spin_until(executor, done, timeout: float, what: str) -> None:
    """Spin until ``done()`` (FlightError after ``timeout`` s; Interrupted on a signal)."""
    deadline = time.monotonic() + timeout
    while not done() and time.monotonic() < deadline:
        SIGNALS.raise_if_received()
        executor.spin_once(timeout_sec=0.05)
    SIGNALS.raise_if_received()
    if not done():
        raise FlightError(f"timed out after {timeout:g} s waiting for {what}")


def _law_of(sas: SasNode) -> ControlLaw:
    from fsw_sas.control_law import GAIN_PARAMETERS, ControlLaw

    return ControlLaw.from_parameters({k: sas.get_parameter(k).value for k in GAIN_PARAMETERS})


def fly_with_reload(velocity_ft_s: float, duration: float, reload: bool, executor_kind: str,
                    flexible_design: bool = False) -> tuple[Recording, ControlLaw, str, str]:
    """One lockstep run at ``velocity_ft_s`` for ``duration`` s; with ``reload``, call the
    scheduler first. Returns the samples flown, the law flown, what happened to the gains and
    the plant's departure ('' if it flew to the end); FlightError if the graph did not fly."""
    # The graph is imported here, not at the top: --help and argument errors answer at once.
    import rclpy
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from std_srvs.srv import Trigger

    from fsw_bringup_scripts.graph import GraphConfig, Probe
    from fsw_plant.contract.runtime import init_context, make_executor
    from fsw_plant.plant_node import PlantNode
    from fsw_sas.designs import design_law
    from fsw_sas.sas_node import SasNode
    from fsw_sas.scheduler_node import GainSchedulerNode

    with SIGNALS.deferred():  # a signal ends the spinning; the graph is torn down first
        context = init_context()
        executor = make_executor(executor_kind, context)
        nodes: list[Node] = []
        try:
            config = GraphConfig(velocity_ft_s=velocity_ft_s, duration=duration, dt=DT,
                                 law=design_law(DESIGN_VELOCITY, flexible=flexible_design),
                                 initial_state=[0.0, SHARP_GUST_FT_S / velocity_ft_s,
                                                0.0, 0.0, 0.0, 0.0])
            sas = SasNode(context, parameter_overrides=config.sas_parameters())
            scheduler = GainSchedulerNode(
                context, local_nodes={"fsw_sas": sas}, parameter_overrides=[
                    Parameter("flexible_design", value=flexible_design),
                    Parameter("velocity_ft_s", value=float(velocity_ft_s))])
            client_node = Node("fsw_offdesign_client", context=context)
            probe = Probe(context)
            nodes += [sas, scheduler, client_node, probe]
            for node in nodes:
                executor.add_node(node)
            message = "design-point gains kept"
            if reload:
                client = client_node.create_client(Trigger, "/fsw_gain_scheduler/reload")
                _spin_until(executor, client.service_is_ready, 10.0, "the reload service")
                future = client.call_async(Trigger.Request())
                _spin_until(executor, future.done, 30.0, "the reload reply")
                reply = future.result()
                if not reply.success:
                    raise FlightError(f"the reload failed: {reply.message}")
                message = f"reload: success={reply.success}: {reply.message}"
            plant = PlantNode(context, parameter_overrides=config.plant_parameters())
            nodes.append(plant)
            executor.add_node(plant)
            _spin_until(executor, lambda: plant.protocol.finished,
                        WALL_BASE_S + round(duration / DT) * WALL_PER_STEP_S, "the plant")
            n = plant.protocol.k
            _spin_until(executor, lambda: len(probe.states) > n and len(probe.surfaces) >= n, 5.0,
                        "the last samples")
            return probe.recording(), _law_of(sas), message, plant.protocol.departed
        finally:
            executor.shutdown(timeout_sec=2.0)
            for node in nodes:
                node.destroy_node()
            rclpy.shutdown(context=context)


def velocity_problem(velocity_ft_s: float) -> str:
    """Why the plant cannot fly at ``velocity_ft_s`` with a reload ('' if it can): the plant's
    velocity range, and the range of the scheduler's default grid (any velocity inside it is
    interpolated; a reload outside it fails)."""
    from fsw_plant.plant_params import SPECS as PLANT_SPECS
    from fsw_sas.scheduler_params import SPECS as SCHEDULER_SPECS

    plant_range = next(spec for spec in PLANT_SPECS if spec.name == "velocity_ft_s")
    reason = plant_range.problem(velocity_ft_s)
    if reason:
        return f"argument --velocity: {reason} (plant node)"
    grid = next(spec for spec in SCHEDULER_SPECS if spec.name == "grid_ft_s").default
    if not min(grid) <= velocity_ft_s <= max(grid):
        return (f"argument --velocity: {velocity_ft_s:g} ft/s is outside the gain schedule's "
                f"grid [{min(grid):g}, {max(grid):g}] ft/s, so the reload would fail")
    return ""


def outcome(departed: str, duration: float) -> str:
    """One phrase for how a run ended."""
    return f"DEPARTED: {departed}" if departed else f"flown to the end ({duration:g} s)"


@stoppable("fsw-offdesign")
def main(argv: list[str] | None = None) -> int:
    """Entry point of ``fsw-offdesign``; the exit code (see the module docstring)."""
    p = OneLineArgumentParser(prog="fsw-offdesign", description=__doc__.split("\n\n")[0])
    p.add_argument("--velocity", type=number(unit="ft/s"), default=1400.0,
                   help="plant airspeed, ft/s (inside the range of the scheduler's grid)")
    p.add_argument("--duration", type=number(high=MAX_DURATION, above=0.0, unit="s"),
                   default=3.0, help=f"sim time of each run, s (at most {MAX_DURATION:g})")
    p.add_argument("--executor", choices=("events", "single"), default="events")
    p.add_argument("--design", choices=("rigid", "flexible"), default="rigid")
    args = p.parse_args(argv)
    problem = velocity_problem(args.velocity)
    if problem:
        p.error(problem)
    results = []
    try:
        for reload in (False, True):
            rec, gains, message, departed = fly_with_reload(
                args.velocity, args.duration, reload, args.executor, args.design == "flexible")
            print(message)
            values, _ = summary(rec, args.velocity, gains, "initial", DT)
            results.append((gains.description, values, departed, len(rec.t) - 1))
    except FlightError as err:
        print(f"fsw-offdesign: error: {err}", file=sys.stderr)
        return 1
    (name_a, a, departed_a, steps_a), (name_b, b, departed_b, steps_b) = results
    print(f"\nplant at {args.velocity:g} ft/s\n  A: {name_a}\n     {steps_a} steps, "
          f"{outcome(departed_a, args.duration)}\n  B: {name_b}\n     {steps_b} steps, "
          f"{outcome(departed_b, args.duration)}")
    print(f"  {'':45s} {'A':>12s} {'B':>12s} {'B - A':>12s}")
    for key in a:
        print(f"  {key:45s} {a[key]:12.6g} {b[key]:12.6g} {b[key] - a[key]:12.4g}")
    if departed_b:
        print(f"fsw-offdesign: the aircraft departed on the scheduled gains too: {departed_b}",
              file=sys.stderr)
        return EXIT_DEPARTED
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
