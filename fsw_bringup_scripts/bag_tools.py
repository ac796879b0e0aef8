"""Inspect and plot rosbag2 bags (MCAP or sqlite3) with rosbags; no ROS installation needed.

``bag_info(path)`` lists topics, types, message counts and the time span; ``field_series(path,
topic, field)`` extracts one field as a time series; ``plot_field`` draws it to an image file.

Fields: for ``sensor_msgs/msg/JointState`` topics a joint name (``alpha`` on ``/fsw/state``
is ``position[name.index('alpha')]``), optionally ``velocity.NAME`` or ``effort.NAME``; for
any other type a dotted attribute path such as ``vector.z`` or ``twist.angular.y``. The time
axis is the message's ``header.stamp`` (simulation time) when it has one, else the receive
time, in seconds.

CLI: ``fsw-bag info BAG`` and ``fsw-bag plot BAG --topic T --field F --output FILE.png``.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.rosbag2 import ReaderError
from rosbags.typesys import Stores, get_typestore

from fsw_bringup_scripts.cli import OneLineArgumentParser

JOINT_STATE = "sensor_msgs/msg/JointState"


class BagToolError(Exception):
    """A problem with the user's input (bag, topic, field), reported as one line."""


@dataclass(frozen=True)
class TopicInfo:
    """One topic of a bag."""

    topic: str
    msgtype: str
    count: int


@dataclass(frozen=True)
class BagInfo:
    """Topics and time span (receive time, ns since the epoch) of a bag."""

    path: Path
    topics: tuple[TopicInfo, ...]
    start_ns: int
    end_ns: int

    @property
    def duration_s(self) -> float:
        """Time span of the bag, s."""
        return (self.end_ns - self.start_ns) * 1e-9

    @property
    def message_count(self) -> int:
        """Total number of messages."""
        return sum(t.count for t in self.topics)


def _reader(path: str | Path) -> AnyReader:
    path = Path(path)
    if not (path / "metadata.yaml").is_file():
        raise BagToolError(f"{path} is not a rosbag2 bag (no metadata.yaml)")
    return AnyReader([path], default_typestore=get_typestore(Stores.ROS2_JAZZY))


def bag_info(path: str | Path) -> BagInfo:
    """Topics (sorted by name) with type and count, and the time span of the bag at ``path``."""
    with _reader(path) as reader:
        counts: dict[tuple[str, str], int] = {}
        for c in reader.connections:
            key = (c.topic, c.msgtype)
            counts[key] = counts.get(key, 0) + c.msgcount
        topics = tuple(TopicInfo(t, m, n) for (t, m), n in sorted(counts.items()))
        return BagInfo(Path(path), topics, int(reader.start_time), int(reader.end_time))


def _extract(msg: object, msgtype: str, field: str) -> float:
    if msgtype == JOINT_STATE:
        array, _, name = field.rpartition(".")
        array = array or "position"
        if array not in ("position", "velocity", "effort"):
            raise BagToolError(f"field must be NAME, velocity.NAME or effort.NAME: {field}")
        names = list(msg.name)
        if name not in names:
            raise BagToolError(f"no joint {name!r} in JointState; names are {', '.join(names)}")
        values = getattr(msg, array)
        if len(values) != len(names):
            raise BagToolError(f"JointState {array}: {len(values)} values for {len(names)} names")
        return float(values[names.index(name)])
    value: object = msg
    for part in field.split("."):
        if not hasattr(value, part):
            raise BagToolError(f"{msgtype} has no field {field!r}")
        value = getattr(value, part)
    try:
        return float(value)
    except (TypeError, ValueError):
        raise BagToolError(f"field {field!r} of {msgtype} is not a number") from None


def field_series(path: str | Path, topic: str, field: str) -> tuple[np.ndarray, np.ndarray]:
    """``(t, values)`` of ``field`` on ``topic``: t in s (header stamp, else receive time)."""
    with _reader(path) as reader:
        connections = [c for c in reader.connections if c.topic == topic]
        if not connections:
            topics = ", ".join(sorted({c.topic for c in reader.connections}))
            raise BagToolError(f"topic {topic} is not in the bag; it has {topics}")
        times, values = [], []
        for connection, timestamp, raw in reader.messages(connections=connections):
            msg = reader.deserialize(raw, connection.msgtype)
            stamp = getattr(getattr(msg, "header", None), "stamp", None)
            times.append(timestamp * 1e-9 if stamp is None else stamp.sec + stamp.nanosec * 1e-9)
            values.append(_extract(msg, connection.msgtype, field))
    return np.asarray(times), np.asarray(values)


def plot_field(path: str | Path, topic: str, field: str, output: str | Path) -> Path:
    """Plot ``field`` of ``topic`` against time to ``output`` (format from its suffix)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t, y = field_series(path, topic, field)
    if t.size == 0:
        raise BagToolError(f"topic {topic} has no messages")
    fig, ax = plt.subplots(figsize=(8, 4), layout="constrained")
    ax.plot(t - t[0], y, lw=1.0)
    ax.set_xlabel(f"time since {t[0]:.3f} s [s]")
    ax.set_ylabel(field)
    ax.set_title(f"{topic}: {field}")
    ax.grid(True, alpha=0.4)
    output = Path(output)
    try:
        fig.savefig(output)
    except (OSError, ValueError) as error:
        raise BagToolError(f"cannot write {output}: {error}") from None
    finally:
        plt.close(fig)
    return output


def format_info(info: BagInfo) -> str:
    """Human-readable summary of ``info``."""
    width = max([len(t.topic) for t in info.topics] + [5])
    lines = [
        f"bag:      {info.path}",
        f"messages: {info.message_count}",
        f"duration: {info.duration_s:.3f} s",
        f"start:    {info.start_ns * 1e-9:.9f} s",
        f"end:      {info.end_ns * 1e-9:.9f} s",
        "topics:",
    ]
    lines += [f"  {t.topic:<{width}}  {t.count:>8}  {t.msgtype}" for t in info.topics]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """CLI entry point ``fsw-bag``; one-line errors and exit code 2 for bad input."""
    parser = OneLineArgumentParser(prog="fsw-bag", description="Inspect and plot rosbag2 bags.")
    commands = parser.add_subparsers(dest="command", required=True)
    info_cmd = commands.add_parser("info", help="topics, types, counts and time span")
    info_cmd.add_argument("bag")
    plot_cmd = commands.add_parser("plot", help="plot one field of one topic against time")
    plot_cmd.add_argument("bag")
    plot_cmd.add_argument("--topic", required=True)
    plot_cmd.add_argument("--field", required=True)
    plot_cmd.add_argument("--output", required=True, help="image file, e.g. alpha.png")
    args = parser.parse_args(argv)
    try:
        if args.command == "info":
            print(format_info(bag_info(args.bag)))
        else:
            print(plot_field(args.bag, args.topic, args.field, args.output))
    except (BagToolError, AnyReaderError, ReaderError) as error:
        print(f"fsw-bag: error: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
