"""The CDR bytes of the simulation samples on the /fsw topics, without rclpy message objects.

The nodes publish and take their per-step samples as serialized messages (rclpy's
``publish(bytes)`` and ``create_subscription(..., raw=True)``): building and parsing the
Python message objects costs about three times what DDS itself costs per message (see
benchmarks/bench_graph.py). On the wire nothing changes: the bytes are the standard CDR
encoding (XCDR1, as every ROS 2 rmw and rosbag2 use it) of the standard types, so
``ros2 topic echo``, ``ros2 bag record`` and typed subscribers see ordinary messages.

Encoding: little-endian CDR with its 4-byte encapsulation header; every primitive is aligned
to its size (doubles to 8) relative to the end of that header; strings are a uint32 length
(with the terminating NUL) and the bytes plus NUL; sequences a uint32 count and the elements.
Decoding reads little- and big-endian CDR; any other encapsulation is handed to rclpy's
deserializer. Bytes that are not a valid encoding raise ``WireError``.

Layouts (``builtin_interfaces/Time`` = int32 sec, uint32 nanosec):

- ``sensor_msgs/JointState``: stamp, frame_id, name[], position[], velocity[], effort[];
- ``geometry_msgs/Vector3Stamped``: stamp, frame_id, vector (3 doubles);
- ``geometry_msgs/TwistStamped``: stamp, frame_id, linear (3 doubles), angular (3 doubles);
- ``rosgraph_msgs/Clock``: clock (a Time).
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from typing import NamedTuple

CDR_LE = b"\x00\x01\x00\x00"
CDR_BE = b"\x00\x00\x00\x00"
_HEADER = 4
#: Where the body's bytes after the stamp (the header's frame_id first) start in a message.
_AFTER_STAMP = _HEADER + 8
_STAMP = struct.Struct("<iI")
_UINT32 = struct.Struct("<I")
_CLOCK = struct.Struct("<4siI")
#: A NamedTuple built from a tuple without its Python-level ``__new__`` (per sample: cheaper).
_new_tuple = tuple.__new__


class WireError(ValueError):
    """Bytes that are not the CDR encoding of the expected message type."""


class JointSample(NamedTuple):
    """A decoded ``sensor_msgs/JointState``: stamp (sec, nanosec), frame_id and the arrays."""

    sec: int
    nanosec: int
    frame_id: str
    name: tuple[str, ...]
    position: tuple[float, ...]
    velocity: tuple[float, ...]
    effort: tuple[float, ...]


class VectorSample(NamedTuple):
    """A decoded ``Vector3Stamped`` (``values`` = x, y, z) or ``TwistStamped`` (``values`` =
    linear x, y, z, angular x, y, z)."""

    sec: int
    nanosec: int
    frame_id: str
    values: tuple[float, ...]


def _pad(offset: int, size: int) -> int:
    """Padding bytes before a primitive of ``size`` bytes at body ``offset``."""
    return -offset % size


def _string(text: str, offset: int) -> bytes:
    """A CDR string starting at body ``offset`` (padding included)."""
    data = text.encode() + b"\x00"
    return b"\x00" * _pad(offset, 4) + _UINT32.pack(len(data)) + data


def _header_tail(frame_id: str) -> bytes:
    """The ``std_msgs/Header`` bytes after the stamp: the frame_id string at body offset 8."""
    return _string(frame_id, 8)


class JointStateWriter:
    """Encodes JointState samples with fixed ``names`` and ``frame_id``: ``encode`` packs a
    stamp and one position per name (SI, the topic's units) into CDR bytes."""

    def __init__(self, names: Sequence[str], frame_id: str = "") -> None:
        self.names = tuple(names)
        body = _header_tail(frame_id)
        offset = 8 + len(body)
        body += b"\x00" * _pad(offset, 4) + _UINT32.pack(len(self.names))
        for name in self.names:
            body += _string(name, 8 + len(body))
        offset = 8 + len(body)
        count = b"\x00" * _pad(offset, 4) + _UINT32.pack(len(self.names))
        pad = b"\x00" * _pad(offset + len(count), 8) if self.names else b""
        self._before = body + count + pad
        after = 8 + len(self._before) + 8 * len(self.names)
        # velocity and effort: empty sequences.
        self._after = b"\x00" * _pad(after, 4) + _UINT32.pack(0) + _UINT32.pack(0)
        self._pack = struct.Struct(
            f"<4siI{len(self._before)}s{len(self.names)}d{len(self._after)}s").pack

    def encode(self, sec: int, nanosec: int, position: Sequence[float]) -> bytes:
        """CDR bytes of the sample stamped (sec, nanosec) with ``position`` (one per name)."""
        return self._pack(CDR_LE, sec, nanosec, self._before, *position, self._after)


class VectorWriter:
    """Encodes ``Vector3Stamped`` (3 values) or ``TwistStamped`` (6 values) samples with a
    fixed ``frame_id``."""

    def __init__(self, size: int, frame_id: str) -> None:
        if size not in (3, 6):
            raise ValueError(f"a Vector3Stamped has 3 values and a TwistStamped 6, not {size}")
        tail = _header_tail(frame_id)
        self._before = tail + b"\x00" * _pad(8 + len(tail), 8)
        self._pack = struct.Struct(f"<4siI{len(self._before)}s{size}d").pack

    def encode(self, sec: int, nanosec: int, values: Sequence[float]) -> bytes:
        """CDR bytes of the sample stamped (sec, nanosec) with ``values``."""
        return self._pack(CDR_LE, sec, nanosec, self._before, *values)


def encode_clock(sec: int, nanosec: int) -> bytes:
    """CDR bytes of a ``rosgraph_msgs/Clock`` at (sec, nanosec)."""
    return _CLOCK.pack(CDR_LE, sec, nanosec)


class _Reader:
    """Cursor over a CDR body: aligned primitives, strings and sequences; errors -> WireError."""

    def __init__(self, data: bytes, big_endian: bool) -> None:
        self.data, self.offset = data, _HEADER
        self.order = ">" if big_endian else "<"

    def _align(self, size: int) -> None:
        self.offset += _pad(self.offset - _HEADER, size)

    def unpack(self, code: str, count: int = 1) -> tuple:
        size = struct.calcsize(code)
        if count:
            self._align(size)
        fmt = f"{self.order}{count}{code}"
        try:
            values = struct.unpack_from(fmt, self.data, self.offset)
        except struct.error as exc:
            raise WireError(f"message ends at byte {len(self.data)} inside a field "
                            f"starting at byte {self.offset}") from exc
        self.offset += size * count
        return values

    def count(self) -> int:
        (n,) = self.unpack("I")
        if n > len(self.data):
            raise WireError(f"a sequence of {n} elements in a message of {len(self.data)} bytes")
        return n

    def string(self) -> str:
        n = self.count()
        raw = self.data[self.offset:self.offset + n]
        if n == 0 or len(raw) != n or raw[-1] != 0:
            raise WireError(f"malformed string at byte {self.offset}")
        self.offset += n
        try:
            return raw[:-1].decode()
        except UnicodeDecodeError as exc:
            raise WireError(f"string at byte {self.offset - n} is not UTF-8") from exc

    def stamp(self) -> tuple[int, int]:
        (sec,) = self.unpack("i")
        (nanosec,) = self.unpack("I")
        return sec, nanosec


def _reader(data: bytes) -> _Reader | None:
    """A reader for plain CDR (little- or big-endian), None for another encapsulation."""
    head = bytes(data[:_HEADER])
    if head == CDR_LE:
        return _Reader(data, big_endian=False)
    if head == CDR_BE:
        return _Reader(data, big_endian=True)
    return None


class JointStateReader:
    """Decodes JointState bytes. A stream whose frame_id and names repeat (every /fsw sample
    topic) is decoded, after its first message, with one precomputed layout (stamp, name
    count, values, the empty velocity and effort) without parsing the names again (while the
    message has no velocity or effort values)."""

    def __init__(self) -> None:
        self._prefix = b""
        self._names: tuple[str, ...] = ()
        self._frame_id = ""
        self._layout: struct.Struct | None = None

    def decode(self, data: bytes) -> JointSample:
        """The sample in ``data``; raises WireError for bytes that are not a JointState."""
        layout = self._layout
        if (layout is not None and data.startswith(self._prefix, _AFTER_STAMP)
                and data.startswith(CDR_LE) and len(data) >= layout.size):
            fields = layout.unpack_from(data)  # sec, nanosec, n, n values, 0, 0
            if fields[2] == len(self._names) and fields[-2] == 0 and fields[-1] == 0:
                return _new_tuple(JointSample, (fields[0], fields[1], self._frame_id,
                                                self._names, fields[3:-2], (), ()))
        reader = _reader(data)
        if reader is None:
            return _joint_sample_from_rclpy(data)
        sec, nanosec = reader.stamp()
        frame_id = reader.string()
        names = tuple(reader.string() for _ in range(reader.count()))
        if reader.order == "<":
            self._remember(bytes(data[_AFTER_STAMP:reader.offset]), frame_id, names)
        return JointSample(sec, nanosec, frame_id, names,
                           *(reader.unpack("d", reader.count()) for _ in range(3)))

    def _remember(self, prefix: bytes, frame_id: str, names: tuple[str, ...]) -> None:
        """The layout (offsets in the body) of a stream with this frame_id and these names."""
        self._prefix, self._frame_id, self._names = prefix, frame_id, names
        body = 8 + len(prefix)
        count = body + _pad(body, 4)
        values = count + 4 + (_pad(count + 4, 8) if names else 0)
        tail = values + 8 * len(names)
        self._layout = struct.Struct(
            f"<{_HEADER}xiI{count - 8}xI{values - count - 4}x{len(names)}d{_pad(tail, 4)}xII")


class VectorReader:
    """Decodes ``Vector3Stamped`` (``size`` 3) or ``TwistStamped`` (``size`` 6) bytes; a
    stream whose frame_id repeats is decoded with one precomputed layout after its first
    message."""

    def __init__(self, size: int) -> None:
        if size not in (3, 6):
            raise ValueError(f"a Vector3Stamped has 3 values and a TwistStamped 6, not {size}")
        self.size = size
        self._prefix = b""
        self._frame_id = ""
        self._layout: struct.Struct | None = None

    def decode(self, data: bytes) -> VectorSample:
        """The sample in ``data``; raises WireError for bytes that are not one."""
        layout = self._layout
        if (layout is not None and data.startswith(self._prefix, _AFTER_STAMP)
                and data.startswith(CDR_LE) and len(data) >= layout.size):
            fields = layout.unpack_from(data)  # sec, nanosec, values
            return _new_tuple(VectorSample, (fields[0], fields[1], self._frame_id, fields[2:]))
        reader = _reader(data)
        if reader is None:
            return _vector_sample_from_rclpy(data, self.size)
        sec, nanosec = reader.stamp()
        frame_id = reader.string()
        values = reader.unpack("d", self.size)
        if reader.order == "<":
            end = _AFTER_STAMP + 4 + len(frame_id.encode()) + 1
            self._prefix = bytes(data[_AFTER_STAMP:end])
            self._frame_id = frame_id
            values_at = reader.offset - 8 * self.size
            self._layout = struct.Struct(f"<{_HEADER}xiI{values_at - _AFTER_STAMP}x{self.size}d")
        return VectorSample(sec, nanosec, frame_id, values)


def decode_stamp(data: bytes) -> tuple[int, int]:
    """The leading stamp (sec, nanosec) of any stamped message or Clock; raises WireError."""
    if data.startswith(CDR_LE) and len(data) >= _AFTER_STAMP:
        return _STAMP.unpack_from(data, _HEADER)
    reader = _reader(data)
    if reader is None:
        sample = _joint_sample_from_rclpy(data)
        return sample.sec, sample.nanosec
    return reader.stamp()


def _deserialize(data: bytes, message_type: type) -> object:
    from rclpy.serialization import deserialize_message
    try:
        return deserialize_message(bytes(data), message_type)
    except Exception as exc:  # rclpy raises a bare RuntimeError-like _rclpy error
        raise WireError(f"not a {message_type.__name__}: {exc}") from exc


def _joint_sample_from_rclpy(data: bytes) -> JointSample:
    from sensor_msgs.msg import JointState
    msg = _deserialize(data, JointState)
    return JointSample(msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id,
                       tuple(msg.name), tuple(msg.position), tuple(msg.velocity),
                       tuple(msg.effort))


def _vector_sample_from_rclpy(data: bytes, size: int) -> VectorSample:
    from geometry_msgs.msg import TwistStamped, Vector3Stamped
    if size == 3:
        msg = _deserialize(data, Vector3Stamped)
        v = msg.vector
        values: tuple[float, ...] = (v.x, v.y, v.z)
    else:
        msg = _deserialize(data, TwistStamped)
        lin, ang = msg.twist.linear, msg.twist.angular
        values = (lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
    return VectorSample(msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id,
                        values)
