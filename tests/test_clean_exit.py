"""The gust node and the recorder exit with code 0 within 2 s of SIGINT or SIGTERM under load.

A peer in this process keeps publishing at full rate while the signal is sent and until the
process is gone: for the gust node a lockstep peer (state k, wait for its gust, state k+1),
for the recorder a flood of /fsw/state. The exit time is measured from the signal and printed.
"""

from __future__ import annotations

import time

import pytest

pytest.importorskip("rclpy")

from geometry_msgs.msg import Vector3Stamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from ros_helpers import (
    SIGNALS,
    child_processes,
    gust_node_argv,
    recorder_argv,
    spin_until,
    state_msg,
    step_ns,
    stop_and_time,
)
from sensor_msgs.msg import JointState

from fsw_bringup_scripts.bag_tools import bag_info

QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
LOAD_S = 1.0


class Peer:
    """Publishes /fsw/state; in lockstep mode it waits (briefly) for each step's gust."""

    def __init__(self, node: Node, executor, lockstep: bool) -> None:
        self.executor, self.lockstep = executor, lockstep
        self.gusts = 0
        node.create_subscription(Vector3Stamped, "/fsw/gust", self._on_gust, QOS)
        self.state = node.create_publisher(JointState, "/fsw/state", QOS)
        self.k = 0

    def _on_gust(self, msg: Vector3Stamped) -> None:
        self.gusts += 1

    def step(self) -> None:
        """One step at full rate: publish, then (lockstep) wait up to 20 ms for the answer."""
        self.state.publish(state_msg(step_ns(self.k)))
        self.k += 1
        if self.lockstep:
            spin_until(self.executor, lambda: self.gusts >= self.k, 0.02)
        else:
            self.executor.spin_once(timeout_sec=0.0)


@pytest.mark.parametrize("signum", SIGNALS, ids=lambda s: s.name)
@pytest.mark.parametrize("program", ["gust_node", "recorder"])
def test_exit_within_two_seconds_under_load(ros_context, tmp_path, program, signum, capsys):
    bag = tmp_path / "bag"
    node = Node("peer", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    peer = Peer(node, executor, lockstep=program == "gust_node")
    with child_processes() as start:
        argv = gust_node_argv() if program == "gust_node" else recorder_argv(bag)
        proc = start(argv)
        try:
            assert spin_until(executor, lambda: peer.state.get_subscription_count() > 0, 20.0)
            if program == "gust_node":
                assert spin_until(executor, lambda: node.count_publishers("/fsw/gust") > 0, 10.0)
            spin_until(executor, lambda: False, 0.3)
            started = time.monotonic()
            while time.monotonic() - started < LOAD_S:
                peer.step()
            rate = peer.k / (time.monotonic() - started)
            if program == "gust_node":
                assert peer.gusts >= peer.k - 1, "the lockstep peer was not being served"
            sent_before = peer.k
            rc, elapsed = stop_and_time(proc, signum, timeout=5.0, while_waiting=peer.step)
            out, err = proc.communicate(timeout=5)
        finally:
            executor.shutdown(timeout_sec=1.0)
            node.destroy_node()
    recorded = ""
    if rc == 0 and program == "recorder":
        # A flood outruns the publisher's KEEP_LAST history (depth 100): some samples may be
        # overwritten before the recorder gets them, so the bag holds at most what was sent.
        counts = {t.topic: t.count for t in bag_info(bag).topics}
        recorded = f"; bag holds {counts['/fsw/state']} of {peer.k} /fsw/state sent"
        assert 0 < counts["/fsw/state"] <= peer.k
        assert out.startswith("wrote ")
    with capsys.disabled():
        print(f"\n{program} {signum.name}: {rate:.0f} steps/s from the peer, exit code {rc} "
              f"after {elapsed * 1e3:.0f} ms ({peer.k - sent_before} steps sent meanwhile)"
              f"{recorded}")
    assert rc == 0, err
    assert elapsed < 2.0
    assert "Traceback" not in err
