"""Two graphs on two ROS_DOMAIN_IDs at once see only their own traffic.

Each domain has a gust-node process (Dryden, its own seed), a recorder process and a lockstep
probe in this process (its own rclpy Context on that domain). The domains run different step
counts; every probe must get exactly its own count of samples with its own seed's values,
and every bag must hold exactly its own domain's messages.
"""

from __future__ import annotations

import signal

import pytest

pytest.importorskip("rclpy")

import rclpy
from geometry_msgs.msg import Vector3Stamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from ros_helpers import (
    DT,
    child_processes,
    gust_node_argv,
    recorder_argv,
    spin_until,
    stamp_ns,
    state_msg,
    step_ns,
    stop_and_time,
)
from sensor_msgs.msg import JointState

from fsw_bringup_scripts.bag_tools import bag_info, field_series
from fsw_gust.gust_params import default_config
from fsw_gust.signals import SignalSource

QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)

class Domain:
    """One domain's probe: a Context, a node, its executor, a /fsw/state publisher."""

    def __init__(self, domain_id: int, seed: int, steps: int) -> None:
        self.domain_id, self.seed, self.steps = domain_id, seed, steps
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = Node(f"probe_{domain_id}", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.gusts: list[Vector3Stamped] = []
        self.node.create_subscription(Vector3Stamped, "/fsw/gust", self.gusts.append, QOS)
        self.state = self.node.create_publisher(JointState, "/fsw/state", QOS)
        self.reference = SignalSource(default_config(gust_type="dryden", dryden_sigma=2.0,
                                                     seed=seed, dt=DT))

    def ready(self) -> bool:
        """Gust node and recorder subscribe to /fsw/state; probe and recorder to /fsw/gust."""
        return (self.state.get_subscription_count() >= 2
                and self.node.count_publishers("/fsw/gust") >= 1
                and self.node.count_subscribers("/fsw/gust") >= 2)

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        if self.context.ok():
            rclpy.shutdown(context=self.context)


def test_two_domains_do_not_cross_talk(ros_domain, other_ros_domain, tmp_path):
    assert ros_domain != other_ros_domain
    domains = [Domain(ros_domain, seed=1, steps=40), Domain(other_ros_domain, seed=2, steps=57)]
    with child_processes() as start:
        try:
            recorders = {}
            for d in domains:
                env = {"ROS_DOMAIN_ID": str(d.domain_id)}
                start(gust_node_argv("gust_type:=dryden", "dryden_sigma:=2.0",
                                     f"seed:={d.seed}"), env=env)
                recorders[d.domain_id] = start(
                    recorder_argv(tmp_path / f"bag_{d.domain_id}"), env=env)
            for d in domains:
                assert spin_until(d.executor, d.ready, 20.0), f"domain {d.domain_id} not up"
            for d in domains:
                spin_until(d.executor, lambda: False, 0.3)
            # Lockstep in both domains, interleaved step by step.
            for k in range(max(d.steps for d in domains)):
                for d in domains:
                    if k < d.steps:
                        d.state.publish(state_msg(step_ns(k)))
                for d in domains:
                    if k < d.steps:
                        assert spin_until(d.executor, lambda d=d, k=k: len(d.gusts) > k, 5.0)
            for d in domains:
                spin_until(d.executor, lambda: False, 0.3)  # anything extra would arrive now
            for d in domains:
                rc, elapsed = stop_and_time(recorders[d.domain_id], signal.SIGINT)
                assert rc == 0 and elapsed < 2.0, (rc, elapsed)
        finally:
            for d in domains:
                d.close()

    for d in domains:
        assert len(d.gusts) == d.steps
        assert [stamp_ns(g) for g in d.gusts] == [step_ns(k) for k in range(d.steps)]
        assert [g.vector.z for g in d.gusts] == [d.reference.gust(step_ns(k) * 1e-9)
                                                 for k in range(d.steps)]
        bag = tmp_path / f"bag_{d.domain_id}"
        counts = {t.topic: t.count for t in bag_info(bag).topics}
        assert counts["/fsw/state"] == counts["/fsw/gust"] == d.steps, counts
        _, wz = field_series(bag, "/fsw/gust", "vector.z")
        assert list(wz) == [g.vector.z for g in d.gusts]
    first, second = (d.gusts for d in domains)
    assert [g.vector.z for g in first] != [g.vector.z for g in second[: len(first)]]
