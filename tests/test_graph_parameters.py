"""Plant parameters: run-time velocity change re-discretizes and keeps the state; bad values
are rejected with a reason; the following scheduler pushes as the airspeed moves."""

from __future__ import annotations

import time

import numpy as np
import pytest

pytest.importorskip("rclpy")

from rclpy.parameter import Parameter

from fsw_plant.model import linearize
from fsw_plant.plant_node import PlantNode
from fsw_plant.sampled_plant import discretize
from fsw_sas.sas_node import SasNode
from fsw_sas.scheduler_node import GainSchedulerNode


def test_velocity_change_rediscretizes_and_keeps_state(ros_context):
    x0 = [0.0, 0.01, 0.0, 0.0, 0.0, 0.0]
    plant = PlantNode(ros_context, parameter_overrides=[Parameter("initial_state", value=x0)])
    try:
        result = plant.set_parameters([Parameter("velocity_ft_s", value=1400.0)])[0]
        assert result.successful
        model = linearize(1400.0, flexible=True)
        Ad, _ = discretize(model.A, model.B, 0.001)
        np.testing.assert_array_equal(plant.plant.Ad, Ad)
        np.testing.assert_array_equal(plant.plant.x, x0)
        bad = plant.set_parameters([Parameter("velocity_ft_s", value=5000.0)])[0]
        assert not bad.successful and "velocity_ft_s" in bad.reason
        assert plant.plant.velocity_ft_s == 1400.0
    finally:
        plant.destroy_node()


def test_the_scheduler_follows_the_airspeed_past_its_threshold(ros_context):
    """Airspeed samples over DDS: the first is pushed at once, a change within the threshold
    is not, one past it is; a reload pushes the last airspeed heard."""
    from geometry_msgs.msg import TwistStamped
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from std_srvs.srv import Trigger

    from fsw_plant.contract import topics
    from fsw_plant.contract.units import airspeed_to_si

    sas = SasNode(ros_context)
    scheduler = GainSchedulerNode(
        ros_context, local_nodes={"fsw_sas": sas},
        parameter_overrides=[Parameter("follow", value=True),
                             Parameter("follow_threshold_ft_s", value=10.0)])
    source = Node("airspeed_source", context=ros_context)
    pub = source.create_publisher(TwistStamped, topics.AIRSPEED, topics.DATA_QOS)
    executor = SingleThreadedExecutor(context=ros_context)
    for node in (sas, scheduler, source):
        executor.add_node(node)

    def fly(v_ft_s: float, pushes: int) -> None:
        msg = TwistStamped()
        msg.twist.linear.x = airspeed_to_si(v_ft_s)
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline and scheduler.follow.heard_ft_s != pytest.approx(v_ft_s):
            pub.publish(msg)
            executor.spin_once(timeout_sec=0.05)
        assert scheduler.follow.heard_ft_s == pytest.approx(v_ft_s, rel=1e-12)
        assert scheduler.follow.pushes == pushes

    try:
        reply = scheduler._on_reload(Trigger.Request(), Trigger.Response())
        assert not reply.success and "no /fsw/airspeed sample heard yet" in reply.message
        fly(1250.0, 1)
        assert "1250 ft/s" in sas.get_parameter("gains.description").value
        fly(1259.0, 1)
        fly(1261.0, 2)
        assert "1261 ft/s" in sas.get_parameter("gains.description").value
        assert sas.get_parameter("velocity_ft_s").value == pytest.approx(1261.0)
        fly(1265.0, 2)
        reply = scheduler._on_reload(Trigger.Request(), Trigger.Response())
        assert reply.success and "1265 ft/s" in reply.message, reply.message
    finally:
        executor.shutdown(timeout_sec=1.0)
        for node in (source, scheduler, sas):
            node.destroy_node()


def test_the_scheduler_builds_the_structural_mode_design(ros_context):
    """The recommended structural-mode design (fsw_sas.structural.RECOMMENDED) from the
    scheduler's own schedule, pushed into the SAS by a reload."""
    from std_srvs.srv import Trigger

    from fsw_plant.paper import DESIGN_WEIGHTS
    from fsw_sas.structural import RECOMMENDED, recommended_law

    family, weight = RECOMMENDED
    gamma, beta = DESIGN_WEIGHTS[family]
    sas = SasNode(ros_context)
    scheduler = GainSchedulerNode(ros_context, local_nodes={"fsw_sas": sas}, parameter_overrides=[
        Parameter(k, value=v) for k, v in {
            "grid_ft_s": [900.0, 1000.0, 1100.0], "flexible_design": True, "gamma": gamma,
            "beta": beta, "z_t_dot_weight": weight, "velocity_ft_s": 1000.0}.items()])
    try:
        reply = scheduler._on_reload(Trigger.Request(), Trigger.Response())
        assert reply.success and f"Z_T_dot weight {weight:g}" in reply.message, reply.message
        expected = recommended_law(1000.0)
        np.testing.assert_allclose(sas.get_parameter("gains.G_y").value,
                                   expected.G_y.ravel(), rtol=1e-8)
        assert tuple(sas.get_parameter("gains.surfaces").value) == expected.surfaces
    finally:
        for node in (scheduler, sas):
            node.destroy_node()
