"""Bumpless gain changes in the real graph: the scheduler pushes new gains in flight and the
SAS blends them in over blend_time; the surface command then has no jump beyond a stated bound
(measured against the same reload with blend_time = 0). A blend through an unstable frozen
loop is refused and the gains stay."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("rclpy")

from node_graph import DT, DT_NS, PacedGraph
from rclpy.parameter import Parameter
from ros_helpers import spin_until
from std_srvs.srv import Trigger

from fsw_sas.scheduler_node import GainSchedulerNode

RELOAD_AT = 100
BLEND_S = 0.1
STEPS = 260


def _fly(context, blend_time: float) -> tuple[np.ndarray, PacedGraph]:
    """Surface commands (rad) of a paced run with a reload to the 1400 ft/s flexible design
    at step RELOAD_AT; returns them and the (closed) graph for inspection."""
    graph = PacedGraph(context, sas_overrides={"blend_time": blend_time}, signals=False)
    scheduler = GainSchedulerNode(context, local_nodes={"fsw_sas": graph.sas},
                                  parameter_overrides=[
                                      Parameter("grid_ft_s", value=[1000.0, 1200.0, 1400.0]),
                                      Parameter("flexible_design", value=True),
                                      Parameter("velocity_ft_s", value=1400.0)])
    graph.executor.add_node(scheduler)
    client = graph.probe.create_client(Trigger, "/fsw_gain_scheduler/reload")
    try:
        graph.start()
        for k in range(STEPS):
            if k == RELOAD_AT:
                assert spin_until(graph.executor, client.service_is_ready, 5.0)
                future = client.call_async(Trigger.Request())
                assert spin_until(graph.executor, future.done, 10.0)
                assert future.result().success, future.result().message
            graph.step(k)
        u = np.array([graph.surfaces[k * DT_NS][0] for k in range(STEPS)])
        return u, graph
    finally:
        graph.close()
        scheduler.destroy_node()


def test_reload_is_bumpless_and_bad_blends_are_refused(ros_context, capsys):
    immediate, _ = _fly(ros_context, 0.0)
    blended, graph = _fly(ros_context, BLEND_S)
    step_immediate = np.abs(np.diff(immediate))
    step_blended = np.abs(np.diff(blended))
    before = np.max(step_blended[RELOAD_AT - 50:RELOAD_AT - 1])
    jump = step_immediate[RELOAD_AT - 1]  # u_100 - u_99 with the switch at step 100
    n = round(BLEND_S / DT)
    # The stated bound: while blending, no step change larger than the largest of the 50
    # steps before the reload plus the immediate jump spread over the blend's n samples
    # (with 50 % margin for the trajectory's own change).
    bound = 1.5 * (before + jump / n)
    during = np.max(step_blended[RELOAD_AT - 1:RELOAD_AT + n + 1])
    with capsys.disabled():
        print(f"\nreload at step {RELOAD_AT}: immediate switch jumps {np.degrees(jump):.4f} deg "
              f"in one step; blended over {BLEND_S} s the largest step is "
              f"{np.degrees(during):.5f} deg (bound {np.degrees(bound):.5f} deg, largest "
              f"before the reload {np.degrees(before):.5f} deg)")
    assert jump > 5 * bound, "the reload must be a real jump for this test to mean anything"
    assert during <= bound
    assert graph.sas.protocol.blends == 1 and not graph.sas.protocol.blending
    assert "1400 ft/s" in graph.sas.protocol.description


def test_blend_through_an_unstable_frozen_loop_is_refused(ros_context):
    graph = PacedGraph(ros_context)
    try:
        graph.start()
        for k in range(5):
            graph.step(k)
        sas = graph.sas
        before = list(sas.get_parameter("gains.G_y").value)
        reversed_gains = [-g for g in before]
        result = sas.set_parameters_atomically([Parameter("gains.G_y", value=reversed_gains)])
        assert not result.successful and "blend refused" in result.reason, result.reason
        assert "at 1000 ft/s" in result.reason
        assert list(sas.get_parameter("gains.G_y").value) == before
        assert sas.refused_blends == 1
        for k in range(5, 10):
            graph.step(k)
        ref = graph.reference(10)
        assert np.max(np.abs(graph.recorded(10) - ref.x)) / np.max(np.abs(ref.x)) < 1e-9
    finally:
        graph.close()
