"""Bad parameter values sent through the real parameter services of the plant, the SAS and the
scheduler are refused with the reason in SetParametersResult.reason; the old value stays.
Reasons follow one convention: a value outside a range declared in the parameter's descriptor
is refused by rclpy ("out of range Min: ..., Max: ..."), every other rule by the node's spec
table or its cross-parameter check, naming the parameter. A reload that cannot give gains (no
schedule for the velocity, Riccati not solvable) answers success = false with the reason and
the SAS keeps its gains."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("rclpy")

from rcl_interfaces.srv import SetParameters
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_srvs.srv import Trigger

from fsw_plant.plant_node import PlantNode
from fsw_sas.sas_node import SasNode
from fsw_sas.scheduler_node import GainSchedulerNode

GRID = [800.0, 1000.0, 1200.0, 1400.0]


def _wait(executor, future, timeout: float = 10.0):
    executor.spin_until_future_complete(future, timeout_sec=timeout)
    assert future.done(), "no answer"
    return future.result()


@pytest.fixture
def nodes(ros_context):
    plant = PlantNode(ros_context)
    sas = SasNode(ros_context)
    scheduler = GainSchedulerNode(ros_context, local_nodes={"fsw_sas": sas}, parameter_overrides=[
        Parameter("grid_ft_s", value=GRID), Parameter("velocity_ft_s", value=1200.0)])
    client = Node("param_client", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    for node in (plant, sas, scheduler, client):
        executor.add_node(node)
    try:
        yield plant, sas, scheduler, client, executor
    finally:
        executor.shutdown(timeout_sec=1.0)
        for node in (client, scheduler, sas, plant):
            node.destroy_node()


BAD = [
    ("fsw_plant", "velocity_ft_s", 5000.0, "out of range Min: 100.0, Max: 3000.0"),
    ("fsw_plant", "velocity_ft_s", math.nan, "out of range"),
    ("fsw_plant", "dt", -0.001, "read-only"),
    ("fsw_plant", "velocity_profile", [0.0, 600.0, 1.0, 700.0], "read-only"),
    ("fsw_plant", "lockstep_timeout", 0.0, "lockstep_timeout out of range"),
    ("fsw_plant", "failsafe", "eject", "failsafe must be one of hold, neutral"),
    ("fsw_plant", "watchdog_steps", 0, "watchdog_steps out of range"),
    ("fsw_plant", "limits.position", [0.3], "limits.position needs 2 finite values > 0"),
    ("fsw_plant", "limits.rate", [1.0, math.inf], "limits.rate[1] must be finite"),
    ("fsw_plant", "departure.alpha", -1.0, "departure.alpha out of range"),
    ("fsw_plant", "departure.q", math.inf, "departure.q"),
    ("fsw_sas", "gains.G_y", [1.0, 2.0], "gains.G_y needs 4 values"),
    ("fsw_sas", "gains.G_thetac", [math.inf], "gains.G_thetac[0] must be finite"),
    ("fsw_sas", "gains.surfaces", ["elevator"], "unknown names: elevator"),
    ("fsw_sas", "velocity_ft_s", 50.0, "velocity_ft_s out of range Min: 100.0, Max: 3000.0"),
    ("fsw_sas", "blend_time", -1.0, "blend_time out of range"),
    ("fsw_sas", "limits.rate", [1.0, -1.0], "limits.rate needs 2 finite values > 0"),
    ("fsw_gain_scheduler", "rho", 0.0, "rho must be > 0"),
    ("fsw_gain_scheduler", "rho", -25.0, "rho must be > 0"),
    ("fsw_gain_scheduler", "tau_n", math.inf, "tau_n must be finite"),
    ("fsw_gain_scheduler", "velocity_ft_s", 4000.0, "out of range Min: 100.0, Max: 3000.0"),
    ("fsw_gain_scheduler", "beta", 0.0, "gamma and beta must not both be 0"),
]


def test_bad_values_are_refused_with_the_reason(nodes):
    plant, sas, scheduler, client, executor = nodes
    by_name = {n.get_name(): n for n in (plant, sas, scheduler)}
    for node_name, name, value, reason in BAD:
        node = by_name[node_name]
        before = node.get_parameter(name).value
        srv = client.create_client(SetParameters, f"/{node_name}/set_parameters")
        assert srv.wait_for_service(timeout_sec=5.0)
        request = SetParameters.Request(parameters=[Parameter(name, value=value)
                                                    .to_parameter_msg()])
        result = _wait(executor, srv.call_async(request)).results[0]
        client.destroy_client(srv)
        assert not result.successful, (node_name, name, value)
        assert reason in result.reason, (node_name, name, result.reason)
        after = node.get_parameter(name).value
        assert np.array_equal(np.asarray(after), np.asarray(before)) or after == before, name


def _reload(executor, client: Node) -> Trigger.Response:
    srv = client.create_client(Trigger, "/fsw_gain_scheduler/reload")
    assert srv.wait_for_service(timeout_sec=5.0)
    reply = _wait(executor, srv.call_async(Trigger.Request()))
    client.destroy_client(srv)
    return reply


def test_failed_reload_keeps_the_sas_gains(nodes):
    _, sas, scheduler, client, executor = nodes
    good = _reload(executor, client)
    assert good.success, good.message
    kept = {k: sas.get_parameter(k).value for k in ("gains.G_y", "gains.description")}
    assert "1200 ft/s" in kept["gains.description"]

    # No schedule for the velocity: inside the model's envelope, outside the grid.
    assert scheduler.set_parameters([Parameter("velocity_ft_s", value=2500.0)])[0].successful
    reply = _reload(executor, client)
    assert not reply.success and "outside the schedule [800, 1400]" in reply.message

    # Synthesis fails: at rho = 1e-12 the Hamiltonian has no stabilizing solution.
    assert scheduler.set_parameters([Parameter("velocity_ft_s", value=1000.0),
                                     Parameter("rho", value=1e-12)])[0].successful
    reply = _reload(executor, client)
    assert not reply.success and "Riccati equation not solvable" in reply.message, reply.message
    now = {k: sas.get_parameter(k).value for k in kept}
    assert np.array_equal(np.asarray(now["gains.G_y"]), np.asarray(kept["gains.G_y"]))
    assert now["gains.description"] == kept["gains.description"]

    # A workable rho again: the reload synthesizes and pushes the new design.
    assert scheduler.set_parameters([Parameter("rho", value=10.0)])[0].successful
    reply = _reload(executor, client)
    assert reply.success and "rho 10" in reply.message, reply.message
    assert sas.get_parameter("velocity_ft_s").value == 1000.0


def test_a_plant_on_a_profile_refuses_a_fixed_velocity(ros_context):
    plant = PlantNode(ros_context, parameter_overrides=[
        Parameter("velocity_profile", value=[0.0, 600.0, 10.0, 900.0])])
    try:
        assert plant.plant.velocity_ft_s == 600.0
        result = plant.set_parameters([Parameter("velocity_ft_s", value=1200.0)])[0]
        assert not result.successful
        assert "velocity_ft_s cannot change while velocity_profile" in result.reason
        assert plant.plant.velocity_ft_s == 600.0
    finally:
        plant.destroy_node()
    for values, reason in (([0.0, 600.0, 1.0], "needs pairs"),
                           ([0.0, 600.0, 5.0, 5000.0], "100..3000 ft/s, got 600..5000")):
        with pytest.raises(ValueError, match=reason):
            PlantNode(ros_context, parameter_overrides=[
                Parameter("velocity_profile", value=values)])
