"""One answer per step: a second SAS on the same domain is detected, reported at ERROR with
the publishers' names, and lockstep holds until one SAS is left."""

from __future__ import annotations

import signal
import sys
import time

import pytest

pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from ros_helpers import child_processes, spin_until

from fsw_plant.plant_node import PlantNode
from fsw_sas.designs import design_law


def _sas(*params: str) -> list[str]:
    argv = [sys.executable, "-m", "fsw_sas.sas_node", "--ros-args"]
    for p in params:
        argv += ["-p", p]
    return argv


def test_a_second_sas_holds_the_loop_until_one_is_left(ros_context, capsys):
    plant = PlantNode(ros_context, parameter_overrides=[
        Parameter("initial_state", value=[0.0, 0.00873, 0.0, 0.0, 0.0, 0.0]),
        Parameter("lockstep_timeout", value=0.5)])
    listener = Node("two_sources_listener", context=ros_context)
    errors: list[DiagnosticStatus] = []
    listener.create_subscription(DiagnosticArray, "/diagnostics", lambda m: errors.extend(
        s for s in m.status if s.hardware_id == "fsw_plant"
        and s.level == DiagnosticStatus.ERROR), 100)
    executor = SingleThreadedExecutor(context=ros_context)
    for node in (plant, listener):
        executor.add_node(node)
    other = [f"{0.9 * g:.6f}" for g in design_law(1000.0).G_y.ravel()]
    try:
        with child_processes() as start:
            first = start(_sas())
            assert spin_until(executor, lambda: plant.protocol.k > 200, 30.0), "no loop"
            start(_sas(f"gains.G_y:=[{','.join(other)}]"))
            assert spin_until(executor, lambda: bool(plant.protocol.ambiguous), 30.0)
            detected_at = plant.protocol.k
            assert spin_until(executor, lambda: bool(errors), 3.0)
            spin_until(executor, lambda: False, 1.5)
            assert plant.protocol.k <= detected_at + 1, "advanced on ambiguous answers"
            first.send_signal(signal.SIGKILL)
            killed = time.monotonic()
            assert spin_until(executor, lambda: not plant.protocol.ambiguous
                              and plant.protocol.k > detected_at + 100, 30.0), "no resume"
            resumed = time.monotonic() - killed
    finally:
        executor.shutdown(timeout_sec=1.0)
        listener.destroy_node()
        plant.destroy_node()
    message = errors[-1].message
    assert "two sources answer on /fsw/surfaces" in message and "fsw_sas, fsw_sas" in message
    with capsys.disabled():
        print(f"\nsecond SAS: detected at step {detected_at} ({message}); the loop held, and "
              f"went on {resumed:.2f} s after one SAS was killed")
