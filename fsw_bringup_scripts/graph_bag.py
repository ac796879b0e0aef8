"""Fly the lockstep graph with a bag recorder in the same executor, and read its samples back.

``run_recorded`` adds a ``BagRecorder`` (fsw_bringup_scripts.record) to the executor of
``graph.run_lockstep``, created before the graph's nodes and subscribed to the graph's sample
topics (``GRAPH_TOPICS``) at once, so the bag holds every sample from step 0 (the plant starts
once the graph is known complete, ``fsw_plant.plant_start``, and the recorder, in the same
process, is matched by then like every other subscriber). The executor serves the recorder's
callbacks in turn with the graph's, so the lockstep waits for nothing and the recorder cannot
fall behind.

``read_samples`` reads the sample topics of a bag with rosbags' AnyReader, by header stamp, in
the paper's units (conversions of fsw_plant.contract.units).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from rclpy.context import Context
from rclpy.node import Node
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from fsw_bringup_scripts.graph import GraphConfig, Recording, run_lockstep
from fsw_bringup_scripts.record import GRAPH_TOPICS, BagRecorder, open_writer
from fsw_plant.contract import topics
from fsw_plant.contract.units import airspeed_from_si, from_si, gust_from_si, stamp_ns
from fsw_sas.law_record import RecordedChange, read_change


@dataclass(frozen=True)
class BagSamples:
    """The sample topics of a recorded run, in bag order, paper's units.

    ``stamps`` holds every sample topic's header stamps (ns) in bag order, each stamp once: a
    sample the plant published again (a step re-sent while it waited for an answer) and the
    answers to it are counted in ``repeats`` and kept once, the first. ``x`` (states, rows by
    /fsw/state message), ``u`` (surfaces, rad), ``gust_ft_s`` (ft/s, positive up) and
    ``theta_c`` (rad/s) hold the values of /fsw/state, /fsw/surfaces, /fsw/gust and
    /fsw/pitch_rate_command, ``airspeed_ft_s`` (ft/s) /fsw/airspeed's, ``law_changes`` the
    SAS's /fsw/gain_changes (each stamped with the first sample it flew); ``types`` the message
    type of each topic in the bag.
    """

    stamps: dict[str, np.ndarray]
    types: dict[str, str]
    states: tuple[str, ...]
    x: np.ndarray
    surfaces: tuple[str, ...]
    u: np.ndarray
    gust_ft_s: np.ndarray
    theta_c: np.ndarray
    repeats: dict[str, int]
    airspeed_ft_s: np.ndarray
    law_changes: tuple[RecordedChange, ...]

    @property
    def t(self) -> np.ndarray:
        """Sample times of /fsw/state, s."""
        return self.stamps["/fsw/state"] * 1e-9

    def state(self, name: str) -> np.ndarray:
        """One state's history (paper's units)."""
        return self.x[:, self.states.index(name)]


def run_recorded(config: GraphConfig, nodes: tuple[str, ...], bag: str | Path, *,
                 storage: str = "mcap", context: Context | None = None,
                 wall_timeout: float = 60.0,
                 progress: Callable[[float], None] | None = None,
                 ) -> tuple[Recording, dict[str, int], dict[str, Node]]:
    """Run the lockstep graph (``graph.run_lockstep``) and record it to a new bag at ``bag``.

    Returns the probe's recording, the recorder's message counts by topic and the
    (destroyed) nodes by kind; the bag is closed (valid) however the run ends.
    """
    writer = open_writer(bag, storage)
    try:
        rec, made = run_lockstep(
            config, nodes, context=context, wall_timeout=wall_timeout, progress=progress,
            extra={"recorder": lambda ctx: BagRecorder(
                writer, expected_topics=GRAPH_TOPICS, context=ctx)})
    finally:
        writer.close()
    return rec, dict(made["recorder"].counts), made


def read_samples(bag: str | Path) -> BagSamples:
    """The sample topics of the bag at ``bag`` (see ``BagSamples``), read with AnyReader."""
    stamps: dict[str, list[int]] = {topic: [] for topic in GRAPH_TOPICS}
    values: dict[str, list] = {topic: [] for topic in GRAPH_TOPICS}
    names: dict[str, tuple[str, ...]] = {}
    seen: dict[str, set[int]] = {topic: set() for topic in GRAPH_TOPICS}
    repeats = dict.fromkeys(GRAPH_TOPICS, 0)
    with AnyReader([Path(bag)], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        connections = [c for c in reader.connections if c.topic in GRAPH_TOPICS]
        for connection, _, raw in reader.messages(connections=connections):
            msg = reader.deserialize(raw, connection.msgtype)
            topic = connection.topic
            stamp = stamp_ns(msg.header.stamp.sec, msg.header.stamp.nanosec)
            if stamp in seen[topic]:
                repeats[topic] += 1
                continue
            seen[topic].add(stamp)
            stamps[topic].append(stamp)
            if topic in ("/fsw/state", "/fsw/surfaces"):
                names[topic] = tuple(msg.name)
                values[topic].append(from_si(msg.name, msg.position))
            elif topic == "/fsw/gust":
                values[topic].append(gust_from_si(msg.vector.z))
            elif topic == "/fsw/pitch_rate_command":
                values[topic].append(msg.twist.angular.y)
            elif topic == topics.AIRSPEED:
                values[topic].append(airspeed_from_si(msg.twist.linear.x))
            elif topic == topics.GAIN_CHANGES:
                status = msg.status[0]
                values[topic].append(read_change(stamp, status.message, {
                    kv.key: kv.value for kv in status.values}))
    return BagSamples(
        stamps={topic: np.array(s, dtype=np.int64) for topic, s in stamps.items()},
        types=types, states=names.get("/fsw/state", ()),
        x=np.array(values["/fsw/state"]), surfaces=names.get("/fsw/surfaces", ()),
        u=np.array(values["/fsw/surfaces"]), gust_ft_s=np.array(values["/fsw/gust"]),
        theta_c=np.array(values["/fsw/pitch_rate_command"]), repeats=repeats,
        airspeed_ft_s=np.array(values[topics.AIRSPEED]),
        law_changes=tuple(values[topics.GAIN_CHANGES]))
