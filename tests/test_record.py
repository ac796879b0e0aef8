"""Bag recording from real publishers over DDS, read back by independent readers.

MCAP bags are read by rosbags' AnyReader and by the ``mcap`` + ``mcap-ros2-support`` packages;
sqlite3 bags by AnyReader and by the standard library's sqlite3 with rclpy's own CDR
deserializer. The fsw-record CLI is run as a process and stopped by SIGINT and SIGTERM.
"""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("rclpy")

import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Vector3Stamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from ros_helpers import spin_until, stop_and_time
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from fsw_bringup_scripts.bag_tools import bag_info, field_series
from fsw_bringup_scripts.bag_tools import main as bag_main
from fsw_bringup_scripts.record import BagRecorder, open_writer

N = 25
STATE_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
GUST_QOS = QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT)
LATCHED_QOS = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)
EXPECTED_TYPES = {
    "/clock": "rosgraph_msgs/msg/Clock",
    "/fsw/state": "sensor_msgs/msg/JointState",
    "/fsw/gust": "geometry_msgs/msg/Vector3Stamped",
    "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
    "/parameter_events": "rcl_interfaces/msg/ParameterEvent",
}


class FakePlant:
    """Publishes /clock, /fsw/state, /fsw/gust, /diagnostics and one unrelated topic."""

    def __init__(self, node: Node) -> None:
        self.clock = node.create_publisher(Clock, "/clock", 10)
        self.state = node.create_publisher(JointState, "/fsw/state", STATE_QOS)
        self.gust = node.create_publisher(Vector3Stamped, "/fsw/gust", GUST_QOS)
        self.diagnostics = node.create_publisher(DiagnosticArray, "/diagnostics", LATCHED_QOS)
        self.unrelated = node.create_publisher(JointState, "/not_fsw/state", 10)

    def publish(self, k: int) -> None:
        sec, nanosec = divmod(k * 10_000_000, 1_000_000_000)
        clock = Clock()
        clock.clock.sec, clock.clock.nanosec = sec, nanosec
        self.clock.publish(clock)
        state = JointState()
        state.header.stamp = clock.clock
        state.name = ["u0", "alpha", "theta", "q"]
        state.position = [0.0, 0.001 * k, -0.002 * k, 0.5]
        self.state.publish(state)
        self.unrelated.publish(state)
        gust = Vector3Stamped()
        gust.header.stamp = clock.clock
        gust.header.frame_id = "base_link"
        gust.vector.z = 0.1 * k
        self.gust.publish(gust)
        diag = DiagnosticArray()
        diag.header.stamp = clock.clock
        diag.status = [DiagnosticStatus(name="fake", message=f"step {k}", hardware_id="test")]
        self.diagnostics.publish(diag)


def record_bag(ros_context, path: Path, storage: str) -> dict[str, int]:
    """Record N steps of the fake plant to ``path``; returns the recorder's counts."""
    writer = open_writer(path, storage)
    source = Node("fake_plant", context=ros_context)
    plant = FakePlant(source)
    recorder = BagRecorder(writer, context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(source)
    executor.add_node(recorder)
    try:
        wanted = ("/clock", "/fsw/state", "/fsw/gust", "/diagnostics")
        assert spin_until(
            executor,
            lambda: all(recorder.connections.get(t) for t in wanted)
            and all(p.get_subscription_count() > 0
                    for p in (plant.clock, plant.state, plant.gust, plant.diagnostics)),
            10.0,
        ), f"recorder saw {sorted(recorder.connections)}"
        spin_until(executor, lambda: False, 0.3, 0.02)  # let matching settle both ways
        for k in range(N):
            plant.publish(k)
            executor.spin_once(timeout_sec=0.005)
        assert spin_until(
            executor, lambda: all(recorder.counts[t] >= N for t in wanted), 10.0
        ), recorder.counts
        counts = dict(recorder.counts)
    finally:
        recorder.stop()
        executor.shutdown(timeout_sec=1.0)
        recorder.destroy_node()
        source.destroy_node()
        writer.close()
    return counts


def read_anyreader(path: Path) -> dict[str, list]:
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        for topic, msgtype in EXPECTED_TYPES.items():
            if topic != "/parameter_events":
                assert types[topic] == msgtype
        assert "/not_fsw/state" not in types
        out: dict[str, list] = {}
        for connection, _, raw in reader.messages():
            out.setdefault(connection.topic, []).append(
                reader.deserialize(raw, connection.msgtype)
            )
    return out


def check_contents(states, gusts, clocks) -> None:
    assert len(states) == len(gusts) == len(clocks) == N
    for k, (s, g, c) in enumerate(zip(states, gusts, clocks, strict=True)):
        assert list(s.name) == ["u0", "alpha", "theta", "q"]
        assert list(s.position) == [0.0, 0.001 * k, -0.002 * k, 0.5]
        assert (s.header.stamp.sec, s.header.stamp.nanosec) == divmod(k * 10_000_000, 10**9)
        assert g.vector.z == 0.1 * k and g.header.frame_id == "base_link"
        assert (c.clock.sec, c.clock.nanosec) == divmod(k * 10_000_000, 10**9)


def check_metadata(path: Path, storage: str) -> None:
    meta = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9
    assert meta["storage_identifier"] == storage
    topics = {t["topic_metadata"]["name"]: t for t in meta["topics_with_message_count"]}
    for topic in ("/clock", "/fsw/state", "/fsw/gust", "/diagnostics"):
        assert topics[topic]["message_count"] == N
    assert meta["message_count"] == sum(t["message_count"] for t in topics.values())

    def offered(topic: str) -> list[dict]:
        qos = topics[topic]["topic_metadata"]["offered_qos_profiles"]
        return yaml.safe_load(qos) if isinstance(qos, str) else qos

    assert [q["reliability"] for q in offered("/fsw/gust")] == ["best_effort"]
    assert [q["reliability"] for q in offered("/fsw/state")] == ["reliable"]
    diag = offered("/diagnostics")
    assert [(q["reliability"], q["durability"]) for q in diag] == [("reliable", "transient_local")]


def test_record_mcap_read_by_two_readers(ros_context, tmp_path):
    bag = tmp_path / "run_mcap"
    counts = record_bag(ros_context, bag, "mcap")
    assert "/not_fsw/state" not in counts
    check_metadata(bag, "mcap")
    msgs = read_anyreader(bag)
    check_contents(msgs["/fsw/state"], msgs["/fsw/gust"], msgs["/clock"])

    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    (mcap_file,) = bag.glob("*.mcap")
    by_topic: dict[str, list] = {}
    schemas: dict[str, str] = {}
    with mcap_file.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            by_topic.setdefault(channel.topic, []).append(decoded)
            schemas[channel.topic] = schema.name
            assert message.log_time > 0
    assert schemas["/fsw/state"] == "sensor_msgs/msg/JointState"
    assert schemas["/fsw/gust"] == "geometry_msgs/msg/Vector3Stamped"
    check_contents(by_topic["/fsw/state"], by_topic["/fsw/gust"], by_topic["/clock"])
    assert [d.status[0].message for d in by_topic["/diagnostics"]] == [
        f"step {k}" for k in range(N)
    ]


def test_record_sqlite3_read_by_two_readers(ros_context, tmp_path):
    bag = tmp_path / "run_sqlite"
    record_bag(ros_context, bag, "sqlite3")
    check_metadata(bag, "sqlite3")
    msgs = read_anyreader(bag)
    check_contents(msgs["/fsw/state"], msgs["/fsw/gust"], msgs["/clock"])

    (db,) = bag.glob("*.db3")
    classes = {"/fsw/state": JointState, "/fsw/gust": Vector3Stamped, "/clock": Clock}
    with sqlite3.connect(db) as connection:
        topics = dict(connection.execute("SELECT name, id FROM topics"))
        types = dict(connection.execute("SELECT name, type FROM topics"))
        decoded = {}
        for name, cls in classes.items():
            assert types[name] == EXPECTED_TYPES[name]
            rows = connection.execute(
                "SELECT data FROM messages WHERE topic_id = ? ORDER BY timestamp, id",
                (topics[name],),
            ).fetchall()
            decoded[name] = [deserialize_message(bytes(row[0]), cls) for row in rows]
    check_contents(decoded["/fsw/state"], decoded["/fsw/gust"], decoded["/clock"])


def test_bag_tools_info_and_plot(ros_context, tmp_path, capsys):
    bag = tmp_path / "tools"
    record_bag(ros_context, bag, "mcap")
    info = bag_info(bag)
    by_topic = {t.topic: t for t in info.topics}
    assert by_topic["/fsw/state"].count == N
    assert by_topic["/fsw/gust"].msgtype == "geometry_msgs/msg/Vector3Stamped"
    assert 0 < info.duration_s < 30
    t, alpha = field_series(bag, "/fsw/state", "alpha")
    assert list(alpha) == [0.001 * k for k in range(N)]
    assert t[1] - t[0] == pytest.approx(0.01)
    _, wz = field_series(bag, "/fsw/gust", "vector.z")
    assert list(wz) == [0.1 * k for k in range(N)]

    assert bag_main(["info", str(bag)]) == 0
    out = capsys.readouterr().out
    assert "/fsw/state" in out and "sensor_msgs/msg/JointState" in out and str(N) in out
    png = tmp_path / "alpha.png"
    assert bag_main(["plot", str(bag), "--topic", "/fsw/state", "--field", "alpha",
                     "--output", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

    for argv, fragment in [
        (["info", str(tmp_path / "missing")], "not a rosbag2 bag"),
        (["plot", str(bag), "--topic", "/nope", "--field", "x", "--output", str(png)],
         "topic /nope is not in the bag"),
        (["plot", str(bag), "--topic", "/fsw/state", "--field", "beta", "--output", str(png)],
         "no joint 'beta'"),
        (["plot", str(bag), "--topic", "/fsw/gust", "--field", "vector.w", "--output", str(png)],
         "has no field"),
    ]:
        assert bag_main(argv) == 2
        err = capsys.readouterr().err
        assert fragment in err and err.count("\n") == 1, err


def run_cli(*args: str, **kwargs) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "fsw_bringup_scripts.record", *args],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kwargs,
    )


@pytest.mark.serial
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_fsw_record_cli_stops_cleanly_on_signal(ros_context, tmp_path, signum):
    bag = tmp_path / f"cli_{int(signum)}"
    proc = run_cli("-o", str(bag), "--storage", "mcap")
    source = Node("fake_plant", context=ros_context)
    plant = FakePlant(source)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(source)
    try:
        assert spin_until(executor, lambda: plant.state.get_subscription_count() > 0
                          and plant.gust.get_subscription_count() > 0, 20.0), "no recorder"
        spin_until(executor, lambda: False, 0.5, 0.02)
        for k in range(N):
            plant.publish(k)
            spin_until(executor, lambda: False, 0.01, 0.02)
        spin_until(executor, lambda: False, 0.5, 0.02)
        rc, elapsed = stop_and_time(proc, signum)
        out, err = proc.communicate(timeout=10)
        assert rc == 0, err
        assert elapsed < 2.0, f"fsw-record took {elapsed:.2f} s to exit"
        assert "Traceback" not in err
        assert out.startswith("wrote ") and str(bag) in out
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=5)
        executor.shutdown(timeout_sec=1.0)
        source.destroy_node()
    info = {t.topic: t.count for t in bag_info(bag).topics}
    assert info["/fsw/state"] == N and info["/clock"] == N
    assert "/not_fsw/state" not in info


def test_fsw_record_cli_bad_input(tmp_path):
    existing = tmp_path / "exists"
    existing.mkdir()
    for args, fragment in [
        (["-o", str(existing)], "exists already"),
        (["-o", str(tmp_path / "b"), "--storage", "rosbag1"], "invalid choice"),
        (["-o", str(tmp_path / "c"), "--duration", "-1"], "argument --duration: must be > 0 s"),
    ]:
        proc = run_cli(*args, env={**os.environ})
        _, err = proc.communicate(timeout=30)
        assert proc.returncode == 2
        assert fragment in err and err.count("\n") == 1, err
