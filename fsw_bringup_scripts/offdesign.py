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
(fsw_sas.sampled_data); the rigid design's is about -0.8. The run then stops with the
plant's lockstep timeout (the SAS refuses non-finite measurements).
"""

from __future__ import annotations

import argparse
import time
from typing import TYPE_CHECKING

from fsw_bringup_scripts.demo import summary
from fsw_plant.paper import SHARP_GUST_FT_S

if TYPE_CHECKING:
    from fsw_sas.control_law import ControlLaw
    from fsw_sas.sas_node import SasNode


def _spin_until(executor, done, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not done() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    if not done():
        raise TimeoutError(f"timed out waiting for {what}")


def _law_of(sas: SasNode) -> ControlLaw:
    from fsw_sas.control_law import GAIN_PARAMETERS, ControlLaw

    return ControlLaw.from_parameters({k: sas.get_parameter(k).value for k in GAIN_PARAMETERS})


def fly_with_reload(velocity_ft_s: float, duration: float, reload: bool, executor_kind: str,
                    flexible_design: bool = False):
    """One lockstep run at ``velocity_ft_s``; with ``reload``, call the scheduler first."""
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

    context = init_context()
    executor = make_executor(executor_kind, context)
    nodes: list[Node] = []
    try:
        config = GraphConfig(velocity_ft_s=velocity_ft_s, duration=duration,
                             law=design_law(1000.0, flexible=flexible_design),
                             initial_state=[0.0, SHARP_GUST_FT_S / velocity_ft_s,
                                            0.0, 0.0, 0.0, 0.0])
        sas = SasNode(context, parameter_overrides=config.sas_parameters())
        scheduler = GainSchedulerNode(context, local_nodes={"fsw_sas": sas}, parameter_overrides=[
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
            message = f"reload: success={reply.success}: {reply.message}"
        plant = PlantNode(context, parameter_overrides=config.plant_parameters())
        nodes.append(plant)
        executor.add_node(plant)
        _spin_until(executor, lambda: plant.protocol.finished, 60.0, "the plant")
        n = plant.protocol.k
        _spin_until(executor, lambda: len(probe.states) > n and len(probe.surfaces) >= n, 5.0,
                    "the last samples")
        return probe.recording(), _law_of(sas), message
    finally:
        executor.shutdown(timeout_sec=2.0)
        for node in nodes:
            node.destroy_node()
        rclpy.shutdown(context=context)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--velocity", type=float, default=1400.0, help="plant airspeed, ft/s")
    p.add_argument("--duration", type=float, default=3.0, help="s")
    p.add_argument("--executor", choices=("events", "single"), default="events")
    p.add_argument("--design", choices=("rigid", "flexible"), default="rigid")
    args = p.parse_args(argv)
    results = []
    for reload in (False, True):
        rec, gains, message = fly_with_reload(args.velocity, args.duration, reload,
                                              args.executor, args.design == "flexible")
        print(message)
        values, _ = summary(rec, args.velocity, gains, "initial")
        results.append((gains.description, values))
    (name_a, a), (name_b, b) = results
    print(f"\nplant at {args.velocity:g} ft/s\n  A: {name_a}\n  B: {name_b}")
    print(f"  {'':45s} {'A':>12s} {'B':>12s} {'B - A':>12s}")
    for key in a:
        print(f"  {key:45s} {a[key]:12.6g} {b[key]:12.6g} {b[key] - a[key]:12.4g}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
