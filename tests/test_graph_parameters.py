"""Plant parameters: run-time velocity change re-discretizes and keeps the state; bad values
are rejected with a reason; the scheduler's follow mode reads the plant's airspeed."""

from __future__ import annotations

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


def test_scheduler_follows_the_plant(ros_context):
    plant = PlantNode(ros_context, parameter_overrides=[Parameter("velocity_ft_s", value=1250.0)])
    sas = SasNode(ros_context)
    scheduler = GainSchedulerNode(
        ros_context, local_nodes={"fsw_sas": sas, "fsw_plant": plant},
        parameter_overrides=[Parameter("follow", value=True)])
    try:
        from std_srvs.srv import Trigger
        reply = scheduler._on_reload(Trigger.Request(), Trigger.Response())
        assert reply.success and "1250 ft/s" in reply.message, reply.message
        assert "1250 ft/s" in sas.get_parameter("gains.description").value
    finally:
        for node in (scheduler, sas, plant):
            node.destroy_node()


def test_the_scheduler_builds_the_structural_mode_design(ros_context):
    """The recommended structural-mode design (flaperon, Z_T_dot weight 0.2) from the
    scheduler's own schedule, pushed into the SAS by a reload."""
    from std_srvs.srv import Trigger

    from fsw_sas.designs import design_law

    sas = SasNode(ros_context)
    scheduler = GainSchedulerNode(ros_context, local_nodes={"fsw_sas": sas}, parameter_overrides=[
        Parameter(k, value=v) for k, v in {
            "grid_ft_s": [900.0, 1000.0, 1100.0], "flexible_design": True, "gamma": 1.0,
            "beta": 0.0, "z_t_dot_weight": 0.2, "velocity_ft_s": 1000.0}.items()])
    try:
        reply = scheduler._on_reload(Trigger.Request(), Trigger.Response())
        assert reply.success and "Z_T_dot weight 0.2" in reply.message, reply.message
        expected = design_law(1000.0, flexible=True, gamma=1.0, beta=0.0, z_t_dot_weight=0.2)
        np.testing.assert_allclose(sas.get_parameter("gains.G_y").value,
                                   expected.G_y.ravel(), rtol=1e-8)
        assert list(sas.get_parameter("gains.surfaces").value) == ["flaperon"]
    finally:
        for node in (scheduler, sas):
            node.destroy_node()
