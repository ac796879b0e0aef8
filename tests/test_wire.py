"""The CDR codec of the /fsw samples (fsw_plant.contract.wire) against rclpy's serializer, and
over DDS.

Padding bytes are not compared (rclpy leaves them uninitialized); every field is, both ways:
our bytes deserialized by rclpy, and rclpy's bytes decoded by ours.
"""

from __future__ import annotations

import math
import struct
import time

import pytest
from geometry_msgs.msg import TwistStamped, Vector3Stamped
from hypothesis import given, settings
from hypothesis import strategies as st
from rclpy.node import Node
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from fsw_plant.contract.runtime import make_executor
from fsw_plant.contract.topics import DATA_QOS
from fsw_plant.contract.wire import (
    JointStateReader,
    JointStateWriter,
    VectorReader,
    VectorWriter,
    WireError,
    decode_stamp,
    encode_clock,
)

names = st.lists(st.text(st.characters(exclude_characters="\x00", exclude_categories=("Cs",)),
                         max_size=12), max_size=8)
frames = st.text(st.characters(exclude_characters="\x00", exclude_categories=("Cs",)),
                 max_size=20)
secs = st.integers(-(2**31), 2**31 - 1)
nanosecs = st.integers(0, 2**32 - 1)
values = st.floats(allow_nan=True, allow_infinity=True)


def same(a, b) -> bool:
    """Equal float sequences, NaN equal to NaN."""
    return len(a) == len(b) and all(x == y or (math.isnan(x) and math.isnan(y))
                                    for x, y in zip(a, b, strict=True))


def joint_state(sec, nanosec, frame_id, name, position, velocity=(), effort=()) -> JointState:
    msg = JointState(name=list(name), position=list(position), velocity=list(velocity),
                     effort=list(effort))
    msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id = sec, nanosec, frame_id
    return msg


@settings(max_examples=200, deadline=None)
@given(sec=secs, nanosec=nanosecs, frame_id=frames, name=names, data=st.data())
def test_joint_state_writer_is_read_by_rclpy(sec, nanosec, frame_id, name, data):
    position = data.draw(st.lists(values, min_size=len(name), max_size=len(name)))
    msg = deserialize_message(JointStateWriter(name, frame_id).encode(sec, nanosec, position),
                              JointState)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (sec, nanosec)
    assert msg.header.frame_id == frame_id and list(msg.name) == name
    assert same(msg.position, position)
    assert len(msg.velocity) == 0 and len(msg.effort) == 0


@settings(max_examples=200, deadline=None)
@given(sec=secs, nanosec=nanosecs, frame_id=frames, name=names, data=st.data())
def test_rclpy_joint_state_is_read_by_ours(sec, nanosec, frame_id, name, data):
    n = len(name)
    position = data.draw(st.lists(values, min_size=n, max_size=n))
    velocity = data.draw(st.sampled_from([[], [1.5] * n, [0.0] * (n + 1)]))
    effort = data.draw(st.lists(values, max_size=3))
    reader = JointStateReader()
    raw = serialize_message(joint_state(sec, nanosec, frame_id, name, position, velocity,
                                        effort))
    for _ in range(2):  # the second decode takes the stream's fast path where it applies
        sample = reader.decode(raw)
        assert (sample.sec, sample.nanosec, sample.frame_id) == (sec, nanosec, frame_id)
        assert sample.name == tuple(name)
        assert same(sample.position, position) and same(sample.velocity, velocity)
        assert same(sample.effort, effort)


def test_reader_notices_a_stream_that_changes():
    reader = JointStateReader()
    a = JointStateWriter(("u0", "q")).encode(1, 2, [0.5, 1.5])
    b = JointStateWriter(("u0", "qq")).encode(3, 4, [2.5, 3.5])
    c = serialize_message(joint_state(5, 6, "", ("u0", "q"), [1.0, 2.0], [3.0, 4.0], [5.0]))
    d = serialize_message(joint_state(7, 8, "", ("u0", "q"), [1.0]))
    assert reader.decode(a).position == (0.5, 1.5)
    assert reader.decode(a).name == ("u0", "q")
    assert reader.decode(b).name == ("u0", "qq") and reader.decode(b).sec == 3
    assert reader.decode(a).name == ("u0", "q")
    sample = reader.decode(c)
    assert sample.velocity == (3.0, 4.0) and sample.effort == (5.0,)
    assert reader.decode(d).position == (1.0,)  # fewer values than names: decoded as sent


@pytest.mark.parametrize("cut", [0, 3, 11, 20, 40])
def test_truncated_bytes_raise(cut):
    raw = JointStateWriter(("flaperon", "canard")).encode(1, 2, [0.1, 0.2])
    reader = JointStateReader()
    reader.decode(raw)
    with pytest.raises(WireError):
        reader.decode(raw[:cut] if cut else b"")
    with pytest.raises(WireError):
        VectorReader(3).decode(raw[:cut])


def test_garbage_raises():
    with pytest.raises(WireError):
        JointStateReader().decode(b"\x00\x01\x00\x00" + b"\xff" * 40)
    with pytest.raises(WireError):  # not CDR at all: rclpy's deserializer says no
        JointStateReader().decode(b"\x07\x07" + b"\x00" * 30)
    with pytest.raises(WireError):  # a string that is not UTF-8
        JointStateReader().decode(b"\x00\x01\x00\x00" + struct.pack("<iII", 0, 0, 2) + b"\xff\x00")


def test_big_endian_cdr_is_read():
    body = struct.pack(">iII", 7, 9, 10) + b"base_link\x00" + b"\x00" * 2
    body += struct.pack(">3d", 1.0, -2.0, 0.25)
    sample = VectorReader(3).decode(b"\x00\x00\x00\x00" + body)
    assert (sample.sec, sample.nanosec, sample.frame_id) == (7, 9, "base_link")
    assert sample.values == (1.0, -2.0, 0.25)


@settings(max_examples=100, deadline=None)
@given(sec=secs, nanosec=nanosecs, frame_id=frames,
       xyz=st.lists(values, min_size=6, max_size=6))
def test_vectors_both_ways(sec, nanosec, frame_id, xyz):
    vector = Vector3Stamped()
    vector.header.stamp.sec, vector.header.stamp.nanosec = sec, nanosec
    vector.header.frame_id = frame_id
    vector.vector.x, vector.vector.y, vector.vector.z = xyz[:3]
    twist = TwistStamped()
    twist.header = vector.header
    twist.twist.linear.x, twist.twist.linear.y, twist.twist.linear.z = xyz[:3]
    twist.twist.angular.x, twist.twist.angular.y, twist.twist.angular.z = xyz[3:]
    for size, msg in ((3, vector), (6, twist)):
        reader = VectorReader(size)
        for _ in range(2):
            sample = reader.decode(serialize_message(msg))
            assert (sample.sec, sample.nanosec, sample.frame_id) == (sec, nanosec, frame_id)
            assert same(sample.values, xyz[:size])
        ours = deserialize_message(VectorWriter(size, frame_id).encode(sec, nanosec, xyz[:size]),
                                   type(msg))
        assert ours.header.frame_id == frame_id and ours.header.stamp.sec == sec
        got = ((ours.vector.x, ours.vector.y, ours.vector.z) if size == 3 else
               (ours.twist.linear.x, ours.twist.linear.y, ours.twist.linear.z,
                ours.twist.angular.x, ours.twist.angular.y, ours.twist.angular.z))
        assert same(got, xyz[:size])
        assert decode_stamp(serialize_message(msg)) == (sec, nanosec)


def test_clock():
    clock = deserialize_message(encode_clock(12, 345), Clock)
    assert (clock.clock.sec, clock.clock.nanosec) == (12, 345)
    assert decode_stamp(serialize_message(clock)) == (12, 345)
    with pytest.raises(ValueError, match="3 values"):
        VectorWriter(4, "base_link")


def test_over_dds_typed_and_raw_peers(ros_context):
    """Our bytes on a typed publisher reach a typed subscriber as the message; a typed
    publisher's message reaches a raw subscriber as bytes our reader decodes."""
    node = Node("wire_test", context=ros_context)
    typed: list[JointState] = []
    raw: list[bytes] = []
    pub = node.create_publisher(JointState, "/wire_test", DATA_QOS)
    node.create_subscription(JointState, "/wire_test", typed.append, DATA_QOS)
    node.create_subscription(JointState, "/wire_test", raw.append, DATA_QOS, raw=True)
    executor = make_executor("events", ros_context)
    executor.add_node(node)
    writer = JointStateWriter(("u0", "n_z", "theta", "q"))
    try:
        deadline = time.monotonic() + 5.0
        while pub.get_subscription_count() < 2 and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        pub.publish(writer.encode(3, 500, [0.1, -0.2, 0.3, math.inf]))
        pub.publish(joint_state(4, 0, "f", ("a",), [2.0], [1.0]))
        deadline = time.monotonic() + 5.0
        while (len(typed) < 2 or len(raw) < 2) and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
    finally:
        executor.shutdown(timeout_sec=2.0)
        node.destroy_node()
    assert list(typed[0].name) == ["u0", "n_z", "theta", "q"]
    assert list(typed[0].position) == [0.1, -0.2, 0.3, math.inf]
    assert typed[0].header.stamp.nanosec == 500
    reader = JointStateReader()
    first, second = reader.decode(raw[0]), reader.decode(raw[1])
    assert first.position == (0.1, -0.2, 0.3, math.inf) and first.sec == 3
    assert (second.frame_id, second.name, second.velocity) == ("f", ("a",), (1.0,))
