"""Faults injected into the real graph over DDS: a SAS, gust node or scheduler process killed
with SIGKILL and a new one started; departure; actuator limits. Each test measures and prints
detection time, recovery time and steps lost."""

from __future__ import annotations

import signal
import sys
import time

import numpy as np
import pytest

pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from node_graph import DT_NS, PacedGraph
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from ros_helpers import child_processes, request_reader_gids, spin_until
from std_srvs.srv import Trigger

from fsw_plant.plant_node import PlantNode
from fsw_sas.sas_node import SasNode

X0 = [0.0, 8.73 / 1000.0, 0.0, 0.0, 0.0, 0.0]
RELOAD = "/fsw_gain_scheduler/reload"


def _argv(module: str, *params: str) -> list[str]:
    argv = [sys.executable, "-m", module, "--ros-args"]
    for p in params:
        argv += ["-p", p]
    return argv


class Local:
    """Nodes of this process in one executor, with a /diagnostics listener."""

    def __init__(self, context, *nodes: Node) -> None:
        self.nodes = list(nodes)
        self.listener = Node("fault_listener", context=context)
        self.statuses: list[tuple[float, DiagnosticStatus]] = []
        self.listener.create_subscription(
            DiagnosticArray, "/diagnostics",
            lambda m: self.statuses.extend((time.monotonic(), s) for s in m.status), 100)
        self.executor = SingleThreadedExecutor(context=context)
        for node in (*self.nodes, self.listener):
            self.executor.add_node(node)

    def until(self, predicate, timeout: float) -> bool:
        return spin_until(self.executor, predicate, timeout, 0.005)

    def errors(self, node: str) -> list[DiagnosticStatus]:
        return [s for _, s in self.statuses
                if s.hardware_id == node and s.level == DiagnosticStatus.ERROR]

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=1.0)
        for node in (self.listener, *self.nodes):
            node.destroy_node()


def test_sas_killed_failsafe_then_new_sas_resumes(ros_context, capsys):
    plant = PlantNode(ros_context, parameter_overrides=[
        Parameter("initial_state", value=X0), Parameter("lockstep_timeout", value=0.2),
        Parameter("failsafe", value="neutral")])
    local = Local(ros_context, plant)
    with child_processes() as start:
        try:
            sas = start(_argv("fsw_sas.sas_node"))
            assert local.until(lambda: plant.protocol.k > 300, 30.0), "the loop did not run"
            sas.send_signal(signal.SIGKILL)
            killed, k_killed = time.monotonic(), plant.protocol.k
            assert local.until(lambda: plant.protocol.failsafe_active, 5.0), "no failsafe"
            detected = time.monotonic() - killed
            assert np.all(plant.plant.v_held[:2] == 0.0)  # neutral surfaces
            assert local.until(lambda: any(
                "failsafe" in s.message for s in local.errors("fsw_plant")), 2.0)
            error = local.errors("fsw_plant")[-1]
            assert "failsafe neutral" in error.message and "no surfaces" in error.message
            k_stopped = plant.protocol.k
            local.until(lambda: False, 0.5)
            assert plant.protocol.k == k_stopped, "advanced without a SAS"
            assert plant.protocol.timeouts >= 2, "timeouts are reported, not a hang"

            spawned = time.monotonic()
            start(_argv("fsw_sas.sas_node"))
            assert local.until(lambda: plant.protocol.k > k_stopped, 30.0), "no resume"
            resumed = time.monotonic()
            assert not plant.protocol.failsafe_active
            discovered = plant.protocol.recoveries[-1]
            assert local.until(lambda: plant.protocol.k > k_stopped + 300, 10.0)
        finally:
            local.close()
    with capsys.disabled():
        print(f"\nSAS SIGKILL at step {k_killed}: failsafe after {detected * 1e3:.0f} ms "
              f"(lockstep_timeout 200 ms), stopped at step {k_stopped}, {plant.protocol.timeouts} "
              f"timeouts reported; new SAS resumed the loop {resumed - spawned:.2f} s after its "
              f"spawn (process start included), failsafe held {discovered:.2f} s; steps lost 0 "
              f"(lockstep does not advance without an answer)")
    assert detected < 0.5


def test_gust_node_and_scheduler_killed_loop_flies_on(ros_context, capsys):
    plant = PlantNode(ros_context, parameter_overrides=[
        Parameter("initial_state", value=X0), Parameter("lockstep_timeout", value=5.0),
        Parameter("gust_timeout", value=0.2), Parameter("expect_gust", value=True)])
    sas = SasNode(ros_context, parameter_overrides=[Parameter("command_timeout", value=0.2)])
    client = Node("reload_client", context=ros_context)
    local = Local(ros_context, plant, sas, client)
    gust_params = ("dt:=0.001", "gust_type:=dryden", "seed:=3", "future_horizon:=100000.0")
    with child_processes() as start:
        try:
            gust = start(_argv("fsw_gust.gust_node", *gust_params))
            scheduler = start(_argv("fsw_sas.scheduler_node", "grid_ft_s:=[800.0,1000.0,1200.0]",
                                    "velocity_ft_s:=1100.0"))
            assert local.until(lambda: plant.protocol.k > 300, 30.0), "the loop did not run"
            assert not plant.protocol.gust_lost
            assert local.until(lambda: bool(request_reader_gids(client, RELOAD)), 30.0)
            stale = request_reader_gids(client, RELOAD)
            gains = list(sas.get_parameter("gains.G_y").value)
            gust.send_signal(signal.SIGKILL)
            scheduler.send_signal(signal.SIGKILL)
            killed, k_killed, timeouts = time.monotonic(), plant.protocol.k, plant.protocol.timeouts
            assert local.until(lambda: plant.protocol.gust_lost and sas.protocol.command_lost, 5.0)
            detected = time.monotonic() - killed
            k_lost = plant.protocol.k
            assert local.until(lambda: plant.protocol.k > k_lost + 300, 10.0), "did not fly on"
            # No lockstep timeout: the plant did not hang.
            assert plant.protocol.timeouts == timeouts
            assert list(sas.get_parameter("gains.G_y").value) == gains  # the last gains

            spawned = time.monotonic()
            start(_argv("fsw_gust.gust_node", *gust_params))
            start(_argv("fsw_sas.scheduler_node", "grid_ft_s:=[800.0,1000.0,1200.0]",
                        "velocity_ft_s:=1100.0"))
            assert local.until(lambda: not plant.protocol.gust_lost
                               and not sas.protocol.command_lost, 30.0)
            resumed = time.monotonic()
            k_back = plant.protocol.k
            assert local.until(lambda: plant.protocol.k > k_back + 200, 10.0)
            assert not plant.protocol.gust_lost and plant.protocol.gust_losses >= 1
            # The killed scheduler's service outlives it in discovery (until its lease
            # expires) and a request sent to it alone is never answered: call once the
            # restarted scheduler's service is discovered (tests/test_reload_restart.py).
            assert local.until(lambda: request_reader_gids(client, RELOAD) - stale, 30.0)
            reload = client.create_client(Trigger, RELOAD)
            assert local.until(reload.service_is_ready, 10.0)
            future = reload.call_async(Trigger.Request())
            assert local.until(future.done, 10.0), "the reload was not answered"
            reply = future.result()
            assert reply is not None and reply.success, reply
            assert local.until(lambda: "1100 ft/s" in sas.protocol.description, 2.0)
        finally:
            local.close()
    with capsys.disabled():
        print(f"\ngust node + scheduler SIGKILL at step {k_killed}: no gust/command detected "
              f"after {detected * 1e3:.0f} ms (timeouts 200 ms); the loop flew on on the last "
              f"gains, steps {k_killed}..{k_back} ({k_back - k_killed}) with no gust and "
              f"theta_c = 0; restarted nodes back {resumed - spawned:.2f} s after spawn; "
              f"reload after restart (one request): {reply.message}")


def test_departure_stops_integration(ros_context):
    """Open loop (zero gains): the pitch divergence takes q past 5 rad/s in about 0.66 s."""
    plant = PlantNode(ros_context, parameter_overrides=[Parameter("initial_state", value=X0)])
    sas = SasNode(ros_context, parameter_overrides=[
        Parameter("gains.G_y", value=[0.0] * 4), Parameter("gains.G_thetac", value=[0.0])])
    by_stamp: dict[int, np.ndarray] = {}
    local = Local(ros_context, plant, sas)
    from node_graph import QOS, stamp_of
    from sensor_msgs.msg import JointState
    # One state per step (a step published again while the plant waited counts once).
    local.listener.create_subscription(
        JointState, "/fsw/state",
        lambda m: by_stamp.setdefault(stamp_of(m), np.array(m.position)), QOS)
    states = by_stamp.values()
    try:
        assert local.until(lambda: bool(plant.protocol.departed), 30.0), "no departure"
        k = plant.protocol.k
        assert local.until(lambda: local.errors("fsw_plant") and len(states) == k + 1, 3.0)
        local.until(lambda: False, 0.3)
    finally:
        local.close()
    assert "departure at t =" in plant.protocol.departed and "exceeds" in plant.protocol.departed
    assert plant.protocol.k == k and len(states) == k + 1
    assert all(np.all(np.isfinite(x)) for x in states)
    last = by_stamp[max(by_stamp)]
    assert abs(last[1]) <= np.radians(30.0) and abs(last[3]) <= 5.0
    assert local.errors("fsw_plant")[-1].message == plant.protocol.departed


def test_actuator_limits_enforced_and_reported(ros_context):
    """Rate limits 60 deg/s: the initial-condition start asks the canard for 1 deg in 1 ms.
    The plant clips what it applies; the SAS reports the saturation and, once its own limits
    are enabled, sends only commands within them."""
    graph = PacedGraph(ros_context, plant_overrides={"limits.enabled": True})
    canard = 1  # column of the canard in the plant's inputs (flaperon, canard, gust)
    try:
        graph.start()
        graph.step(0)
        asked = graph.surfaces[0][0]
        assert abs(asked) > np.radians(1.0) * 0.9
        held = graph.plant.plant.v_held[canard]
        assert held == pytest.approx(np.sign(asked) * np.radians(60) * 1e-3)
        assert graph.plant.protocol.rate_limited_steps == 1 and graph.sas.protocol.saturated >= 1
        assert graph.sas.set_parameters([Parameter("limits.enabled", value=True)])[0].successful
        for k in range(1, 60):
            graph.step(k)
        u = np.array([graph.surfaces[k * DT_NS][0] for k in range(1, 60)])
        rate = np.abs(np.diff(u)) / 1e-3
        assert np.max(rate) <= np.radians(60.0) * (1 + 1e-9)

        def warned(node: str) -> bool:
            return any(s.hardware_id == node and s.level == DiagnosticStatus.WARN
                       and ("limits active" in s.message or "saturation" in s.message)
                       for s in graph.diagnostics)

        assert spin_until(graph.executor, lambda: warned("fsw_plant") and warned("fsw_sas"),
                           2.5)
    finally:
        graph.close()


@pytest.mark.serial
def test_realtime_watchdog_counts_missed_ticks(ros_context, capsys):
    """Realtime at 200 Hz: the SAS goes away; after watchdog_steps ticks without surfaces the
    plant holds the failsafe (ERROR); a new SAS ends it."""
    plant = PlantNode(ros_context, parameter_overrides=[
        Parameter("mode", value="realtime"), Parameter("dt", value=0.005),
        Parameter("initial_state", value=X0), Parameter("watchdog_steps", value=3)])
    sas = SasNode(ros_context)
    local = Local(ros_context, plant, sas)
    try:
        assert local.until(lambda: plant.protocol.k > 100 and plant.protocol.latencies, 10.0)
        local.executor.remove_node(sas)
        sas.destroy_node()
        gone, missed = time.monotonic(), plant.protocol.missed
        assert local.until(lambda: plant.protocol.failsafe_active, 2.0)
        detected = time.monotonic() - gone
        assert plant.protocol.missed - missed >= 3
        assert local.until(lambda: any("failsafe hold" in s.message
                                       for s in local.errors("fsw_plant")), 2.0)
        sas = SasNode(ros_context)
        local.nodes.append(sas)
        local.executor.add_node(sas)
        back = time.monotonic()
        assert local.until(lambda: not plant.protocol.failsafe_active, 5.0)
        recovered = time.monotonic() - back
    finally:
        local.close()
    with capsys.disabled():
        print(f"\nrealtime SAS gone: failsafe after {detected * 1e3:.0f} ms "
              f"(3 ticks of 5 ms), new SAS recovered in {recovered * 1e3:.0f} ms")
