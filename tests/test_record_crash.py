"""SIGKILL of the recorder: the bag written so far is recovered and at most 1 s is lost.

A publisher in this process sends /fsw/state at a known rate, numbered by its stamp; the
``fsw-record`` process is SIGKILLed at a known time while publishing goes on; ``fsw-bag
recover`` rebuilds the bag; the messages that survived must be exactly the first n published
(no gaps, no duplicates), and the loss (published before the kill minus survived) must be at
most one second's worth. The measured loss is printed.
"""

from __future__ import annotations

import signal
import time

import pytest

pytest.importorskip("rclpy")

from mcap.reader import make_reader
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from ros_helpers import child_processes, recorder_argv, spin_until, state_msg
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from sensor_msgs.msg import JointState

from fsw_bringup_scripts.bag_tools import bag_info, recover
from fsw_bringup_scripts.bag_tools import main as bag_main

RATE_HZ = 200.0
RUN_S = 2.0
QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)


def survived_stamps(bag) -> list[int]:
    """Stamps (ns) of the /fsw/state messages in the bag, in bag order."""
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        connections = [c for c in reader.connections if c.topic == "/fsw/state"]
        return [
            (m := reader.deserialize(raw, c.msgtype)).header.stamp.sec * 10**9
            + m.header.stamp.nanosec
            for c, _, raw in reader.messages(connections=connections)
        ]


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_sigkill_loses_at_most_one_second(ros_context, tmp_path, storage, capsys):
    bag = tmp_path / f"killed_{storage}"
    period_ns = round(1e9 / RATE_HZ)
    node = Node("publisher", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    state = node.create_publisher(JointState, "/fsw/state", QOS)
    with child_processes() as start:
        proc = start(recorder_argv(bag, "--storage", storage))
        try:
            assert spin_until(executor, lambda: state.get_subscription_count() > 0, 20.0)
            spin_until(executor, lambda: False, 0.5)  # matching settles both ways
            published_before_kill = 0
            k = 0
            t0 = time.monotonic()
            killed_at = None
            while time.monotonic() - t0 < RUN_S + 0.5:
                now = time.monotonic()
                if now - t0 >= k / RATE_HZ:
                    state.publish(state_msg(k * period_ns))
                    k += 1
                if killed_at is None and now - t0 >= RUN_S:
                    published_before_kill = k
                    proc.send_signal(signal.SIGKILL)
                    killed_at = now - t0
                executor.spin_once(timeout_sec=0.0005)
            assert proc.wait(timeout=5) == -signal.SIGKILL
        finally:
            executor.shutdown(timeout_sec=1.0)
            node.destroy_node()

    assert not (bag / "metadata.yaml").exists()  # the kill really cut the recorder short
    assert bag_main(["info", str(bag)]) == 2
    assert "fsw-bag recover" in capsys.readouterr().err
    assert bag_main(["recover", str(bag)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("recovered ")
    stamps = survived_stamps(bag)
    n = len(stamps)
    assert stamps == [i * period_ns for i in range(n)], "survivors are not the first n sent"
    lost = published_before_kill - n
    with capsys.disabled():
        print(f"\n{storage}: published {published_before_kill} /fsw/state at {RATE_HZ:.0f} Hz "
              f"in {killed_at:.3f} s before SIGKILL; survived {n}; lost {lost} = "
              f"{lost / RATE_HZ:.3f} s ({out.strip()})")
    assert 0 <= lost <= RATE_HZ * 1.0
    assert n > 0
    info = {t.topic: t.count for t in bag_info(bag).topics}
    assert info["/fsw/state"] == n
    if storage == "mcap":  # an independent reader accepts the rebuilt file too
        (mcap_file,) = bag.glob("*.mcap")
        with mcap_file.open("rb") as f:
            summary = make_reader(f).get_summary()
        assert summary is not None and sum(summary.statistics.channel_message_counts.values()) \
            == sum(info.values())
    assert bag_main(["recover", str(bag)]) == 2  # complete now: nothing to recover
    assert "nothing to recover" in capsys.readouterr().err


def test_recover_cuts_a_torn_mcap_tail(ros_context, tmp_path, capsys):
    """A file cut in the middle of a record (a kill during a write) is cut back and read."""
    bag = tmp_path / "torn"
    node = Node("publisher", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    state = node.create_publisher(JointState, "/fsw/state", QOS)
    with child_processes() as start:
        proc = start(recorder_argv(bag, "--flush-period", "0.1"))
        try:
            assert spin_until(executor, lambda: state.get_subscription_count() > 0, 20.0)
            spin_until(executor, lambda: False, 0.5)
            for k in range(50):
                state.publish(state_msg(k * 10_000_000))
                spin_until(executor, lambda: False, 0.01)
            spin_until(executor, lambda: False, 0.5)  # two flush periods: all 50 written
            proc.send_signal(signal.SIGKILL)
            proc.wait(timeout=5)
        finally:
            executor.shutdown(timeout_sec=1.0)
            node.destroy_node()
    (mcap_file,) = bag.glob("*.mcap")
    whole = mcap_file.read_bytes()
    mcap_file.write_bytes(whole + whole[8:40])  # a torn copy of the first records at the end
    report = recover(bag)
    assert report.dropped_bytes == 32
    assert survived_stamps(bag) == [k * 10_000_000 for k in range(50)]
