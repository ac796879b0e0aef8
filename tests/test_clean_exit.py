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
    stamp_ns,
    state_msg,
    step_ns,
    stop_and_time,
    until_answered,
)
from sensor_msgs.msg import JointState

from fsw_bringup_scripts.bag_tools import bag_info

pytestmark = pytest.mark.serial  # exit times are bounded (2 s): run alone (scripts/test.sh)
QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
LOAD_S = 1.0


class Peer:
    """Publishes /fsw/state; in lockstep mode it waits (briefly) for each step's gust."""

    def __init__(self, node: Node, executor, lockstep: bool) -> None:
        self.executor, self.lockstep = executor, lockstep
        #: Stamps (ns) of the gusts received: one per state answered.
        self.served: set[int] = set()
        self.gust = node.create_subscription(Vector3Stamped, "/fsw/gust", self._on_gust, QOS)
        self.state = node.create_publisher(JointState, "/fsw/state", QOS)
        self.k = 0

    def _on_gust(self, msg: Vector3Stamped) -> None:
        self.served.add(stamp_ns(msg))

    def handshake(self, timeout: float) -> bool:
        """State 0 until its gust comes back (``until_answered``), at most ``timeout`` s; the
        next step is 1."""
        self.k = 1
        return until_answered(self.executor, lambda: self.state.publish(state_msg(step_ns(0))),
                              lambda: step_ns(0) in self.served, timeout) > 0

    def answered(self) -> bool:
        """Every state sent so far has had its gust."""
        return all(step_ns(k) in self.served for k in range(self.k))

    def step(self) -> None:
        """One step at full rate: publish, then (lockstep) wait up to 20 ms for the answer."""
        self.state.publish(state_msg(step_ns(self.k)))
        self.k += 1
        if self.lockstep:
            spin_until(self.executor, lambda: len(self.served) >= self.k, 0.02)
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
                assert peer.handshake(10.0), "the gust node never answered state 0"
            first, started = peer.k, time.monotonic()
            while time.monotonic() - started < LOAD_S:
                peer.step()
            rate = (peer.k - first) / (time.monotonic() - started)
            if program == "gust_node":
                # A step waits 20 ms for its gust and then goes on: a gust node stalled for
                # longer (this machine under load) is behind by a few gusts at the end of the
                # load; every state must still be answered, each with its own stamp.
                assert spin_until(executor, peer.answered, 5.0), (
                    f"the lockstep peer was not being served: {len(peer.served)} of {peer.k} "
                    "states answered")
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
