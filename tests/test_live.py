"""fsw-live over the real socket and real DDS: a Foxglove client watches a real flight.

``fsw-live`` runs as its own process; a client speaking Foxglove's protocol (``live_client``,
subprotocol foxglove.sdk.v1) subscribes to every topic before the graph starts; ``fsw-run``
flies the one-process graph with a reliable recorder in its executor. The client must see the
flight's samples in order, decoded from the advertised schemas, byte for byte the samples the
recorder wrote, decimated to at most one per tick, with the simulation time as log time; the
flight must finish with no lockstep timeout. A best-effort reader is not an observer the plant waits
for before step 0. Bad arguments are one line and exit code 2; SIGINT/SIGTERM stop it with 0.
"""

from __future__ import annotations

import re
import select
import signal
import socket
import subprocess
import sys
import time
from itertools import pairwise
from pathlib import Path

import pytest

pytest.importorskip("rclpy")
pytest.importorskip("foxglove")

import rclpy.node
from live_client import foxglove_client
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from ros_helpers import child_processes, recorder_argv, spin_until
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from sensor_msgs.msg import JointState

from fsw_bringup_scripts.live_child import without_live_options
from fsw_bringup_scripts.live_settings import ALL_TOPICS, DEFAULT_TOPICS, NODE_NAME
from fsw_plant.contract import topics
from fsw_plant.plant_node import PlantNode

RATE_HZ = 30.0
DURATION_S = 6.0
STEPS = round(DURATION_S / 0.001)
SAMPLE_TOPICS = (topics.CLOCK, topics.STATE, topics.MEASUREMENTS, topics.SURFACES, topics.GUST,
                 topics.PITCH_RATE_COMMAND, topics.AIRSPEED)


def live_argv(*args: str) -> list[str]:
    return [sys.executable, "-m", "fsw_bringup_scripts.live", *args]


def read_url(proc: subprocess.Popen, timeout: float = 60.0) -> str:
    """The WebSocket URL in fsw-live's start line (read within ``timeout`` s)."""
    ready, _, _ = select.select([proc.stdout], [], [], timeout)
    assert ready, "fsw-live printed no start line"
    line = proc.stdout.readline()
    found = re.search(r"on (ws://\S+)$", line.strip())
    assert found, line
    return found.group(1)


def stamp_ns(msg) -> int:
    stamp = msg.header.stamp if hasattr(msg, "header") else msg.clock
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def bag_messages(bag: Path) -> tuple[dict[str, dict[int, tuple[bytes, object]]], list]:
    """The bag's sample-stamped messages (topic -> stamp -> (CDR bytes, message), the first
    of each stamp) and its /diagnostics messages."""
    samples: dict[str, dict[int, tuple[bytes, object]]] = {}
    diagnostics = []
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for connection, _, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            if connection.topic == topics.DIAGNOSTICS:
                diagnostics.append(msg)
            elif connection.topic in ALL_TOPICS:
                samples.setdefault(connection.topic, {}).setdefault(stamp_ns(msg), (raw, msg))
    return samples, diagnostics


def same_cdr(relayed: bytes, recorded: bytes) -> bool:
    """The same CDR message: equal bytes, but for up to 3 zero bytes of padding at the end
    (a serialized message that crossed processes is padded to a multiple of 4 bytes; one
    delivered inside the recording process is not)."""
    short, long = sorted((relayed, recorded), key=len)
    tail = long[len(short):]
    return long[:len(short)] == short and len(tail) < 4 and not any(tail)


def plant_values(diagnostics: list) -> dict[str, str]:
    """The key/values of the plant's last status among ``diagnostics``."""
    statuses = [s for msg in diagnostics for s in msg.status if s.hardware_id == "fsw_plant"]
    assert statuses, "no plant diagnostics in the bag"
    return {kv.key: kv.value for kv in statuses[-1].values}


def test_a_client_watches_a_real_flight(tmp_path, capsys):
    bag = tmp_path / "flight"
    with child_processes() as start:
        spawned = time.monotonic()
        live = start(live_argv("--port", "0", "--rate", str(RATE_HZ), "--topics",
                               ",".join(ALL_TOPICS)))
        with foxglove_client(read_url(live)) as client:
            client.wait_for_channels(list(ALL_TOPICS))
            client.subscribe(list(ALL_TOPICS))
            graph = start([sys.executable, "-m", "fsw_bringup_scripts.run", "--nodes",
                           "plant,sas,gust", "--duration", str(DURATION_S), "--design",
                           "flexible", "--bag", str(bag)])
            received = []
            while graph.poll() is None:
                received += client.receive(0.5)
            received += client.receive(1.0)           # what the last ticks still sent
        live.send_signal(signal.SIGTERM)
        _, live_err = live.communicate(timeout=10)
        lifetime = time.monotonic() - spawned
        _, graph_err = graph.communicate(timeout=10)
    assert graph.returncode == 0, graph_err[-2000:]
    assert live.returncode == 0, live_err[-2000:]
    assert "Traceback" not in live_err and "WARN" not in live_err, live_err
    recorded, diagnostics = bag_messages(bag)
    assert len(recorded[topics.STATE]) == STEPS + 1
    assert plant_values(diagnostics)["lockstep_timeouts"] == "0"

    by_topic: dict[str, list] = {}
    for item in received:
        by_topic.setdefault(item.topic, []).append(item)
    counts = {topic: len(items) for topic, items in by_topic.items()}
    with capsys.disabled():
        print(f"\nfsw-live at {RATE_HZ:g} Hz over {lifetime:.1f} s beside a {STEPS}-step "
              f"flight: {counts}")
    for topic in SAMPLE_TOPICS:
        items = by_topic.get(topic, [])
        stamps = [stamp_ns(item.message) for item in items]
        assert len(items) >= 3, (topic, counts)
        assert all(b > a for a, b in pairwise(stamps)), topic
        assert [item.log_time_ns for item in items] == stamps, topic
        for item, stamp in zip(items, stamps, strict=True):
            assert same_cdr(item.payload, recorded[topic][stamp][0]), (topic, stamp)
        # At most one sample per tick; far fewer than the steps flown.
        assert len(items) <= 1 + RATE_HZ * lifetime, (topic, len(items), lifetime)
        assert len(items) < STEPS / 10, (topic, len(items))
    states = by_topic[topics.STATE]
    for item in states:                               # decoded as the recorder's reader does
        _, msg = recorded[topics.STATE][stamp_ns(item.message)]
        assert list(item.message.name) == list(msg.name)
        assert list(item.message.position) == list(msg.position)
    assert stamp_ns(states[-1].message) >= 0.9 * DURATION_S * 1e9
    # The relay keeps up with the rate asked (a loose floor: the machine may be loaded).
    span = states[-1].arrived_s - states[0].arrived_s
    assert len(states) >= 0.25 * RATE_HZ * span, (len(states), span)
    assert client.times_ns == sorted(client.times_ns)
    assert client.times_ns[-1] == max(stamp_ns(item.message) for item in received
                                      if item.topic != topics.DIAGNOSTICS)
    plant_reports = [s for item in by_topic.get(topics.DIAGNOSTICS, [])
                     for s in item.message.status if s.hardware_id == "fsw_plant"]
    assert plant_reports, "no plant diagnostics relayed"
    changes = by_topic.get(topics.GAIN_CHANGES, [])
    assert changes, "the first law change was not relayed"
    first = changes[0]
    assert same_cdr(first.payload, recorded[topics.GAIN_CHANGES][stamp_ns(first.message)][0])


def test_a_new_flight_starts_a_new_session(ros_context):
    """Stamps that go back (a plant started again) make the server start a new session: the
    client is told (a new ``serverInfo``) before the new flight's samples, which go out in
    order in that session, none of them in the old one. A publisher in this process stands in
    for the plant; ``u0`` carries the flight's number. (Which of the new flight's samples the
    decimated relay sends first depends on the ticks: its stamp may even equal the old
    flight's last, so only the flight's number tells the flights apart.)"""
    node = rclpy.node.Node("fake_plant", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    publisher = node.create_publisher(JointState, topics.STATE, topics.DATA_QOS)
    k = flight = 0

    def publish_until(client, enough) -> list:
        """Publish 20 steps, read for 50 ms, until ``enough(received)`` (at most 30 s)."""
        nonlocal k
        received: list = []
        deadline = time.monotonic() + 30.0
        while not enough(received) and time.monotonic() < deadline:
            for _ in range(20):
                sec, nanosec = divmod(k * 1_000_000, 1_000_000_000)
                msg = JointState(name=["u0", "alpha", "theta", "q"], position=[flight, k, 0, 0])
                msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
                publisher.publish(msg)
                k += 1
            received += client.receive(0.05)
        return received

    try:
        with child_processes() as start:
            live = start(live_argv("--port", "0", "--topics", topics.STATE))
            with foxglove_client(read_url(live)) as client:
                client.wait_for_channels([topics.STATE])
                client.subscribe([topics.STATE])
                assert spin_until(executor, lambda: publisher.get_subscription_count() == 1,
                                  60.0)
                first = publish_until(client, lambda got: len(got) >= 3)
                k, flight = 0, 1                        # the plant starts again
                second = publish_until(client, lambda got: sum(i.session == 1 for i in got) >= 3)
    finally:
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
    assert len(set(client.session_ids)) == 2, client.session_ids
    old = [stamp_ns(i.message) for i in first + second if i.session == 0]
    new = [stamp_ns(i.message) for i in second if i.session == 1]
    assert len(new) >= 3 and all(i.session == 0 for i in first)
    assert old == sorted(set(old)) and new == sorted(set(new))
    assert [i.message.position[0] for i in first + second] == [
        float(i.session) for i in first + second]       # each flight in its own session


def test_the_plant_does_not_wait_for_the_live_view(ros_context, tmp_path):
    """``min_state_subscribers`` counts reliable readers in other processes only: fsw-live's
    best-effort reader is matched and discovered but not counted; a recorder's is."""
    plant = PlantNode(ros_context, parameter_overrides=[
        Parameter("min_state_subscribers", value=1)])
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(plant)

    def readers(node_name: str) -> int:
        return sum(info.node_name == node_name
                   for info in plant.get_subscriptions_info_by_topic(topics.STATE))

    try:
        with child_processes() as start:
            start(live_argv("--port", "0", "--topics", topics.STATE))
            assert spin_until(executor, lambda: readers(NODE_NAME) == 1
                              and plant._pub_state.get_subscription_count() == 1, 60.0)
            assert plant._observers() == 0
            start(recorder_argv(tmp_path / "observer", "--graph-topics"))
            assert spin_until(executor, lambda: plant._observers() == 1, 60.0)
    finally:
        executor.shutdown(timeout_sec=1.0)
        plant.destroy_node()


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_stops_it_cleanly(signum):
    with child_processes() as start:
        live = start(live_argv("--port", "0"))
        with foxglove_client(read_url(live)) as client:
            client.wait_for_channels(list(DEFAULT_TOPICS))
            sent = time.monotonic()
            live.send_signal(signum)
            _, err = live.communicate(timeout=10)
            took = time.monotonic() - sent
    assert live.returncode == 0, err
    assert err.strip() == "", err
    assert took < 2.0, took


def busy_port() -> socket.socket:
    listener = socket.socket()
    listener.bind(("127.0.0.1", 0))
    listener.listen()
    return listener


@pytest.mark.parametrize(("args", "expected"), [
    (["--rate", "0"], "argument --rate: must be > 0 Hz, got 0"),
    (["--rate", "2000"], "argument --rate: 2000 Hz is outside [-inf, 1000] Hz"),
    (["--rate", "nan"], "argument --rate: must be finite, got nan"),
    (["--port", "-1"], "argument --port: -1 is outside [0, 65535]"),
    (["--port", "http"], "argument --port: 'http' is not an integer"),
    (["--host", "example.org"], "argument --host: 'example.org' is not an IP address"),
    (["--topics", "/fsw/nope"], "argument --topics: '/fsw/nope' is not a topic of the graph"),
    (["--topics", "/fsw/state,/fsw/state"], "argument --topics: /fsw/state named twice"),
    (["--topics", ","], "argument --topics: no topic named"),
    (["--colour"], "unrecognized arguments: --colour"),
    (["--port", "0", "--ros-args", "-p"], "cannot start:"),
])
def test_bad_arguments_are_one_line_and_exit_2(args, expected):
    done = subprocess.run(live_argv(*args), capture_output=True, text=True, timeout=60)
    assert done.returncode == 2, done
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("fsw-live: error: "), done.stderr
    assert expected in lines[0], lines[0]
    assert done.stdout == ""


def test_a_port_in_use_is_one_line_and_exit_2():
    listener = busy_port()
    try:
        port = listener.getsockname()[1]
        done = subprocess.run(live_argv("--port", str(port)), capture_output=True, text=True,
                              timeout=60)
    finally:
        listener.close()
    assert done.returncode == 2, done
    assert done.stderr.strip() == (f"fsw-live: error: cannot start: cannot listen on "
                                   f"127.0.0.1:{port}: Failed to bind port: Address already "
                                   "in use (os error 98)"), done.stderr


def test_fsw_run_live_starts_the_view_beside_the_graph_and_stops_it():
    with child_processes() as start:
        run = start([sys.executable, "-m", "fsw_bringup_scripts.run", "--nodes",
                     "plant,sas,gust", "--duration", "3", "--design", "flexible", "--live",
                     "--live-port", "0"])
        url = read_url(run)
        with foxglove_client(url) as client:
            client.wait_for_channels(list(DEFAULT_TOPICS))
            client.subscribe([topics.STATE])
            received = []
            deadline = time.monotonic() + 120.0               # the flight, then the stop
            while not client.closed and time.monotonic() < deadline:
                received += client.receive(0.5)
            closed = client.closed
        _, err = run.communicate(timeout=30)
    assert run.returncode == 0, err[-2000:]
    stamps = [stamp_ns(item.message) for item in received]
    assert len(stamps) >= 3 and stamps == sorted(set(stamps))
    assert closed                                               # the server went with fsw-run
    host, port = url.removeprefix("ws://").rsplit(":", 1)
    with pytest.raises(ConnectionRefusedError):                 # the view stopped with it
        socket.create_connection((host, int(port)), timeout=5).close()


def test_fsw_run_live_on_a_busy_port_is_one_line_and_exit_2():
    listener = busy_port()
    try:
        port = listener.getsockname()[1]
        done = subprocess.run([sys.executable, "-m", "fsw_bringup_scripts.run", "--live",
                               "--live-port", str(port), "--duration", "1"],
                              capture_output=True, text=True, timeout=120)
    finally:
        listener.close()
    assert done.returncode == 2, done
    assert done.stderr.strip() == (f"fsw-run: error: argument --live: cannot start: cannot "
                                   f"listen on 127.0.0.1:{port}: Failed to bind port: Address "
                                   "already in use (os error 98)"), done.stderr


def test_the_graphs_children_start_no_live_view():
    assert without_live_options(["--live", "--dt", "0.001", "--live-port", "9000", "--live",
                                 "--live-port=1", "--duration", "3"]) == [
        "--dt", "0.001", "--duration", "3"]
