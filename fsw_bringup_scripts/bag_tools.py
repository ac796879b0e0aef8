"""Inspect and plot rosbag2 bags (MCAP or sqlite3) with rosbags; no ROS installation needed.

``bag_info(path)`` lists topics, types, message counts and the time span, and whether the run
the bag holds was cut short (``partial``, from the metadata's custom data); ``field_series(path,
topic, field)`` extracts one field as a time series; ``plot_field`` draws it to an image file.

Fields: for ``sensor_msgs/msg/JointState`` topics a joint name (``alpha`` on ``/fsw/state``
is ``position[name.index('alpha')]``), optionally ``velocity.NAME`` or ``effort.NAME``; for
any other type a dotted attribute path such as ``vector.z`` or ``twist.angular.y``. The time
axis is the message's ``header.stamp`` (simulation time) when it has one, else the receive
time, in seconds.

``recover(path)`` rebuilds a bag whose recorder was killed (SIGKILL, crash): it has a storage
file but no metadata.yaml, and an MCAP file then ends without summary and footer, possibly in
the middle of a record. The torn tail is cut at the last complete record, a data-end record
and a footer (no summary) are appended, a sqlite3 file's hot journal is rolled back, and the
messages are copied through rosbags' writer into an indexed file of the same storage, which
replaces the original together with a new metadata.yaml.

CLI: ``fsw-bag info BAG``, ``fsw-bag plot BAG --topic T --field F --output FILE.png`` and
``fsw-bag recover BAG``.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sqlite3
import struct
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.rosbag2 import Reader, ReaderError, StoragePlugin, Writer, WriterError
from rosbags.typesys import Stores, get_typestore

from fsw_bringup_scripts.cli import (
    PARTIAL_KEY,
    OneLineArgumentParser,
    one_line,
    output_file,
    staged_file,
    stoppable,
)

JOINT_STATE = "sensor_msgs/msg/JointState"
#: MCAP magic (file start and end) and the opcodes used by the repair.
MCAP_MAGIC = b"\x89MCAP0\r\n"
MCAP_FOOTER, MCAP_DATA_END = 0x02, 0x0F
#: Storage file suffix -> rosbags storage plugin.
STORAGE_SUFFIXES = {".mcap": StoragePlugin.MCAP, ".db3": StoragePlugin.SQLITE3}


class BagToolError(Exception):
    """A problem with the user's input (bag, topic, field), reported as one line; ``argument``
    names the command-line option it is about ('' for the bag itself)."""

    def __init__(self, message: str, argument: str = "") -> None:
        super().__init__(message)
        self.argument = argument


@dataclass(frozen=True)
class TopicInfo:
    """One topic of a bag."""

    topic: str
    msgtype: str
    count: int


@dataclass(frozen=True)
class BagInfo:
    """Topics and time span (receive time, ns since the epoch; None for a bag without
    messages) of a bag; ``partial``: why the run it holds was cut short, as its writer noted
    in the metadata's custom data (PARTIAL_KEY; '' for a complete run)."""

    path: Path
    topics: tuple[TopicInfo, ...]
    start_ns: int | None
    end_ns: int | None
    partial: str = ""

    @property
    def duration_s(self) -> float:
        """Time span of the bag, s (0 without messages)."""
        if self.start_ns is None or self.end_ns is None:
            return 0.0
        return (self.end_ns - self.start_ns) * 1e-9

    @property
    def message_count(self) -> int:
        """Total number of messages."""
        return sum(t.count for t in self.topics)


def _reader(path: str | Path) -> AnyReader:
    path = Path(path)
    if not (path / "metadata.yaml").is_file():
        hint = ""
        if path.is_dir() and (any(path.glob("*.mcap")) or any(path.glob("*.db3"))):
            hint = "; if its recorder was killed, run: fsw-bag recover " + str(path)
        raise BagToolError(f"{path} is not a rosbag2 bag (no metadata.yaml){hint}")
    return AnyReader([path], default_typestore=get_typestore(Stores.ROS2_JAZZY))


def _custom_data(reader: Reader) -> dict[str, str]:
    """The custom data of an open rosbag2 reader's metadata (rosbags 0.11 keeps it in the
    storage's metadata; rosbags has no public accessor for it)."""
    metadata = getattr(getattr(reader, "storage", None), "metadata", None)
    return dict(getattr(metadata, "custom", None) or {})


def bag_info(path: str | Path) -> BagInfo:
    """Topics (sorted by name) with type and count, and the time span of the bag at ``path``."""
    with _reader(path) as reader:
        counts: dict[tuple[str, str], int] = {}
        for c in reader.connections:
            key = (c.topic, c.msgtype)
            counts[key] = counts.get(key, 0) + c.msgcount
        topics = tuple(TopicInfo(t, m, n) for (t, m), n in sorted(counts.items()))
        partial = "; ".join(note for r in reader.readers
                            if (note := _custom_data(r).get(PARTIAL_KEY, "")))
        if not sum(counts.values()):  # rosbags' span of no messages is (2**63 - 1, 0)
            return BagInfo(Path(path), topics, None, None, partial)
        return BagInfo(Path(path), topics, int(reader.start_time), int(reader.end_time),
                       partial)


def _extract(msg: object, msgtype: str, field: str) -> float:
    if msgtype == JOINT_STATE:
        array, _, name = field.rpartition(".")
        array = array or "position"
        if array not in ("position", "velocity", "effort"):
            raise BagToolError(f"must be NAME, velocity.NAME or effort.NAME, got {field}",
                               "--field")
        names = list(msg.name)
        if name not in names:
            raise BagToolError(f"no joint {name!r} in JointState; names are {', '.join(names)}",
                               "--field")
        values = getattr(msg, array)
        if len(values) != len(names):
            raise BagToolError(f"JointState {array}: {len(values)} values for {len(names)} names",
                               "--field")
        return float(values[names.index(name)])
    value: object = msg
    for part in field.split("."):
        if not hasattr(value, part):
            raise BagToolError(f"{msgtype} has no field {field!r}", "--field")
        value = getattr(value, part)
    try:
        return float(value)
    except (TypeError, ValueError):
        raise BagToolError(f"field {field!r} of {msgtype} is not a number", "--field") from None


def field_series(path: str | Path, topic: str, field: str) -> tuple[np.ndarray, np.ndarray]:
    """``(t, values)`` of ``field`` on ``topic``: t in s (header stamp, else receive time)."""
    with _reader(path) as reader:
        connections = [c for c in reader.connections if c.topic == topic]
        if not connections:
            topics = ", ".join(sorted({c.topic for c in reader.connections}))
            raise BagToolError(f"topic {topic} is not in the bag; it has {topics}", "--topic")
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
        with staged_file(output) as temp:
            fig.savefig(temp)
    except (OSError, ValueError) as error:
        raise BagToolError(f"cannot write {output}: {error}", "--output") from None
    finally:
        plt.close(fig)
    return output


@dataclass(frozen=True)
class RecoveryReport:
    """What ``recover`` did: messages and topics kept, bytes of a torn MCAP tail cut off."""

    path: Path
    message_count: int
    topic_count: int
    dropped_bytes: int


def repair_mcap(path: Path) -> int:
    """Make an MCAP file whose writer died readable; returns the bytes cut off its tail.

    A file that ends with the MCAP magic is left alone (0). Otherwise the records after the
    header are walked (opcode u8, length u64 LE, body); the file is cut after the last
    complete one and a data-end record and a footer without summary are appended, so readers
    fall back to scanning the records.
    """
    size = path.stat().st_size
    with path.open("r+b") as f:
        if f.read(8) != MCAP_MAGIC:
            raise BagToolError(f"{path} is not an MCAP file (bad magic)")
        f.seek(max(8, size - 8))
        if size >= 8 + 9 + 37 and f.read(8) == MCAP_MAGIC:
            return 0
        end = 8
        while end + 9 <= size:
            f.seek(end)
            _, length = struct.unpack("<BQ", f.read(9))
            if end + 9 + length > size:
                break
            end += 9 + length
        f.truncate(end)
        f.seek(end)
        f.write(struct.pack("<BQI", MCAP_DATA_END, 4, 0))
        f.write(struct.pack("<BQQQI", MCAP_FOOTER, 20, 0, 0, 0))
        f.write(MCAP_MAGIC)
    return size - end


def rollback_sqlite(path: Path) -> None:
    """Open a sqlite3 bag read-write once, so sqlite rolls back a hot journal of a killed writer."""
    connection = sqlite3.connect(path)
    try:
        connection.execute("SELECT count(*) FROM messages").fetchone()
    except sqlite3.DatabaseError as error:
        raise BagToolError(f"{path}: {error}") from None
    finally:
        connection.close()


def recover(path: str | Path) -> RecoveryReport:
    """Rebuild the bag at ``path`` from its storage file (see the module docstring)."""
    path = Path(path)
    if (path / "metadata.yaml").is_file():
        raise BagToolError(f"{path} has a metadata.yaml; nothing to recover")
    files = [f for f in sorted(path.glob("*")) if f.suffix in STORAGE_SUFFIXES] if (
        path.is_dir()) else []
    if len(files) != 1:
        raise BagToolError(f"{path}: expected one .mcap or .db3 file, found {len(files)}")
    (storage,) = files
    plugin = STORAGE_SUFFIXES[storage.suffix]
    dropped = repair_mcap(storage) if plugin == StoragePlugin.MCAP else 0
    if plugin == StoragePlugin.SQLITE3:
        rollback_sqlite(storage)
    staging = path.parent / f".{path.name}.recovering"
    shutil.rmtree(staging, ignore_errors=True)
    rebuilt = staging / path.name
    typestore = get_typestore(Stores.ROS2_JAZZY)
    count = 0
    try:
        with Reader(storage) as reader:
            writer = Writer(rebuilt, version=9, storage_plugin=plugin)
            writer.open()
            try:
                mapping = {}
                for c in reader.connections:
                    if c.msgtype not in typestore.fielddefs:
                        raise BagToolError(f"{c.topic}: type {c.msgtype} is not a Jazzy type")
                    mapping[c.id] = writer.add_connection(
                        c.topic, c.msgtype, typestore=typestore,
                        serialization_format=c.ext.serialization_format,
                        offered_qos_profiles=c.ext.offered_qos_profiles,
                    )
                for connection, timestamp, data in reader.messages():
                    writer.write(mapping[connection.id], timestamp, data)
                    count += 1
            finally:
                writer.close()
            topics = len(mapping)
        target = path / f"{path.name}{storage.suffix}"  # the name metadata.yaml lists
        os.replace(rebuilt / target.name, target)
        if storage != target:
            storage.unlink()
        os.replace(rebuilt / "metadata.yaml", path / "metadata.yaml")
    except (ReaderError, WriterError) as error:
        raise BagToolError(f"cannot recover {path}: {error}") from None
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return RecoveryReport(path, count, topics, dropped)


def format_info(info: BagInfo) -> str:
    """Human-readable summary of ``info`` (a bag without messages has no time span)."""
    width = max([len(t.topic) for t in info.topics] + [5])
    lines = [f"bag:      {info.path}", f"messages: {info.message_count}"]
    if info.partial:
        lines.append(f"partial:  {info.partial}")
    if info.start_ns is None or info.end_ns is None:
        lines.append("duration: 0 s (the bag holds no messages)")
    else:
        lines += [f"duration: {info.duration_s:.3f} s",
                  f"start:    {info.start_ns * 1e-9:.9f} s",
                  f"end:      {info.end_ns * 1e-9:.9f} s"]
    lines.append("topics:")
    lines += [f"  {t.topic:<{width}}  {t.count:>8}  {t.msgtype}" for t in info.topics]
    return "\n".join(lines)


@stoppable("fsw-bag")
def main(argv: list[str] | None = None) -> int:
    """CLI entry point ``fsw-bag``; one-line errors and exit code 2 for bad input, one line and
    130/143 on SIGINT/SIGTERM."""
    parser = OneLineArgumentParser(prog="fsw-bag", description="Inspect and plot rosbag2 bags.")
    commands = parser.add_subparsers(dest="command", required=True)
    info_cmd = commands.add_parser("info", help="topics, types, counts and time span")
    info_cmd.add_argument("bag")
    plot_cmd = commands.add_parser("plot", help="plot one field of one topic against time")
    plot_cmd.add_argument("bag")
    plot_cmd.add_argument("--topic", required=True)
    plot_cmd.add_argument("--field", required=True)
    plot_cmd.add_argument("--output", required=True, type=image_file,
                          help="image file, e.g. alpha.png (a format matplotlib writes)")
    recover_cmd = commands.add_parser(
        "recover", help="rebuild metadata.yaml and the index of a bag whose recorder was killed"
    )
    recover_cmd.add_argument("bag")
    args = parser.parse_args(argv)
    try:
        if args.command == "info":
            print(format_info(bag_info(args.bag)))
        elif args.command == "recover":
            report = recover(args.bag)
            print(f"recovered {report.message_count} messages on {report.topic_count} topics "
                  f"in {report.path} (cut {report.dropped_bytes} bytes of a torn tail)")
        else:
            print(plot_field(args.bag, args.topic, args.field, args.output))
    except BagToolError as error:
        where = f"argument {error.argument}: " if error.argument else ""
        print(f"fsw-bag: error: {where}{one_line(error)}", file=sys.stderr)
        return 2
    except (AnyReaderError, ReaderError, OSError) as error:
        print(f"fsw-bag: error: {args.bag}: cannot read the bag (damaged or truncated?): "
              f"{one_line(error)}", file=sys.stderr)
        return 2
    return 0


def image_file(text: str) -> Path:
    """argparse type: an image file to write, in a format matplotlib writes (by its suffix)."""
    from matplotlib.backend_bases import FigureCanvasBase

    path = output_file(text)
    formats = FigureCanvasBase.get_supported_filetypes()
    if path.suffix.lower().lstrip(".") not in formats:
        raise argparse.ArgumentTypeError(f"{text}: the suffix names no image format; use one "
                                         f"of {', '.join(sorted(formats))}")
    return path


if __name__ == "__main__":
    sys.exit(main())
