"""Reload through /fsw_gain_scheduler/reload changes the SAS gains; the loop then matches the
offline loop with the new gains; bad requests fail with a reason."""

from __future__ import annotations

import threading

import numpy as np
import pytest
import ros_helpers

pytest.importorskip("rclpy")

from rclpy.node import Node
from rclpy.parameter import Parameter
from std_srvs.srv import Trigger

from fsw_bringup_scripts.graph import Probe
from fsw_plant.contract.runtime import StopFlag, make_executor, spin_until
from fsw_plant.plant_node import PlantNode
from fsw_sas.designs import scheduled_law
from fsw_sas.offline import sampled_loop
from fsw_sas.sas_node import SasNode
from fsw_sas.scheduler_node import GainSchedulerNode

GRID = [800.0, 1000.0, 1200.0, 1400.0, 1600.0]


def _reload(executor, client_node: Node) -> Trigger.Response:
    client = client_node.create_client(Trigger, "/fsw_gain_scheduler/reload")
    assert ros_helpers.spin_until(executor, client.service_is_ready, 5.0, 0.05), "timed out"
    future = client.call_async(Trigger.Request())
    assert ros_helpers.spin_until(executor, future.done, 10.0, 0.05), "timed out"
    client_node.destroy_client(client)
    return future.result()


@pytest.mark.parametrize("local", [True, False], ids=["local-call", "service-call"])
def test_reload_then_loop_matches_offline(ros_context, local):
    executor = make_executor("single", ros_context)
    sas = SasNode(ros_context)
    scheduler = GainSchedulerNode(
        ros_context, local_nodes={"fsw_sas": sas} if local else None,
        parameter_overrides=[Parameter("grid_ft_s", value=GRID),
                             Parameter("velocity_ft_s", value=1400.0)])
    client_node = Node("test_client", context=ros_context)
    nodes: list[Node] = [sas, scheduler, client_node]
    for node in nodes[1:]:
        executor.add_node(node)
    # Through the service, the SAS must spin elsewhere (here: its own executor and thread).
    sas_executor = make_executor("single", ros_context) if not local else executor
    sas_executor.add_node(sas)
    stop = StopFlag()
    worker = None
    if not local:
        worker = threading.Thread(target=spin_until, args=(sas_executor, stop), daemon=True)
        worker.start()
    try:
        before = np.array(sas.get_parameter("gains.G_y").value)
        reply = _reload(executor, client_node)
        assert reply.success, reply.message
        assert "1400 ft/s" in reply.message and "rigid" in reply.message
        assert "rho 25" in reply.message and "canard" in reply.message
        after = np.array(sas.get_parameter("gains.G_y").value)
        assert not np.allclose(before, after)

        scheduler.set_parameters([Parameter("velocity_ft_s", value=3000.0)])
        bad = _reload(executor, client_node)
        assert not bad.success and "outside the schedule" in bad.message

        x0 = [0.0, 8.73 / 1400.0, 0.0, 0.0, 0.0, 0.0]
        probe = Probe(ros_context)
        executor.add_node(probe)
        assert ros_helpers.spin_until(
            executor, lambda: probe.count_publishers("/fsw/surfaces") > 0, 5.0, 0.05), "timed out"
        plant = PlantNode(ros_context, parameter_overrides=[
            Parameter("velocity_ft_s", value=1400.0), Parameter("duration", value=0.5),
            Parameter("initial_state", value=x0)])
        nodes += [plant, probe]
        executor.add_node(plant)
        assert ros_helpers.spin_until(executor, lambda: plant.protocol.finished, 30.0, 0.05), \
            "timed out"
        assert ros_helpers.spin_until(
            executor, lambda: len(probe.states) > 500 and len(probe.surfaces) >= 500, 2.0,
            0.05), "timed out"
    finally:
        stop.set()
        if worker is not None:
            worker.join(timeout=5.0)
        executor.shutdown(timeout_sec=2.0)
        for node in nodes:
            node.destroy_node()
    rec = probe.recording()
    gains = scheduled_law(scheduler.schedule, 1400.0, "check")
    np.testing.assert_allclose(gains.G_y.ravel(), after, rtol=0, atol=0)
    ref = sampled_loop(1400.0, True, gains, 0.001, 500, x0=np.array(x0))
    assert np.max(np.abs(rec.x - ref.x)) / np.max(np.abs(ref.x)) < 1e-9


def test_sas_rejects_bad_gains(ros_context):
    sas = SasNode(ros_context)
    try:
        results = sas.set_parameters_atomically([Parameter("gains.G_y", value=[1.0, 2.0])])
        assert not results.successful and "needs 4 values" in results.reason
        results = sas.set_parameters_atomically([
            Parameter("gains.measurements", value=["u0", "n_z", "theta", "bogus"])])
        assert not results.successful and "unknown names: bogus" in results.reason
        nan = [float("nan")] * 4
        results = sas.set_parameters_atomically([Parameter("gains.G_y", value=nan)])
        assert not results.successful and "gains.G_y[0] must be finite" in results.reason
    finally:
        sas.destroy_node()
