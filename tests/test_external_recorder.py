"""A recorder in another process, started before the graph, records every sample of every
per-step topic: 10,000 lockstep steps of the one-process graph, beside a busy process.

How: the plant waits for the observer (``min_state_subscribers`` counts matched /fsw/state
subscribers in other processes: ``fsw-run --state-subscribers 1``); the per-step topics keep
every unacknowledged sample (reliable, keep-all); a stopping process waits for its readers to
acknowledge what it published, and the recorder, once stopped, takes what its subscriptions
still hold before it closes the bag.
"""

from __future__ import annotations

import signal
import sys
import time

import numpy as np
import pytest

pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from ros_helpers import child_processes, recorder_argv, spin_until

from fsw_bringup_scripts.graph_bag import read_samples
from fsw_bringup_scripts.record import GRAPH_TOPICS
from fsw_plant.contract.topics import STEP_TOPICS

STEPS = 10_000
DT_NS = 1_000_000
#: The busy process spins for at most this long (bounded load), s.
BUSY_S = 60.0


class RecorderWatch:
    """The recorder's own /diagnostics: how many messages of each topic it has written."""

    def __init__(self, context) -> None:
        self.node = Node("recorder_watch", context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.written: dict[str, int] = {}
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on, 10)

    def _on(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.hardware_id == "fsw_recorder":
                values = {kv.key: kv.value for kv in status.values}
                self.written = {topic: int(values.get(f"messages{topic.replace('/', '_')}", 0))
                                for topic in STEP_TOPICS}

    def until_recording(self, timeout: float) -> bool:
        """Wait until the recorder's subscriptions of every graph topic are discovered."""
        def subscribed() -> bool:
            return all(any(i.node_name == "fsw_recorder" for i in
                           self.node.get_subscriptions_info_by_topic(topic))
                       for topic in GRAPH_TOPICS)
        return spin_until(self.executor, subscribed, timeout, 0.05)

    def until(self, least: dict[str, int], timeout: float) -> bool:
        """Wait until the recorder has written at least ``least[topic]`` of each topic."""
        return spin_until(self.executor, lambda: all(
            self.written.get(topic, 0) >= n for topic, n in least.items()), timeout, 0.05)

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()


def test_an_external_recorder_gets_every_sample(ros_context, tmp_path, capsys):
    bag = tmp_path / "external"
    busy = [sys.executable, "-c", f"import time\nt = time.monotonic() + {BUSY_S}\n"
                                  "while time.monotonic() < t: pass"]
    run = [sys.executable, "-m", "fsw_bringup_scripts.run", "--nodes", "plant,sas,gust",
           "--duration", str(STEPS * DT_NS * 1e-9), "--design", "flexible",
           "--state-subscribers", "1"]
    watch = RecorderWatch(ros_context)
    with child_processes() as start:
        start(busy)
        recorder = start(recorder_argv(bag, "--graph-topics"))
        # The recorder is up first: its readers of every graph topic are in the graph.
        assert watch.until_recording(30.0), "the recorder did not subscribe"
        started = time.monotonic()
        graph = start(run)
        _, graph_err = graph.communicate(timeout=120)
        flown = time.monotonic() - started
        assert graph.returncode == 0, graph_err[-2000:]
        # A recorder behind a fast graph catches up while it runs; stop it once it has, on
        # every per-step topic (one answer fewer: the plant is done with the last state).
        least = {"/fsw/state": STEPS + 1, "/fsw/measurements": STEPS + 1,
                 "/fsw/surfaces": STEPS, "/fsw/gust": STEPS, "/fsw/pitch_rate_command": STEPS}
        caught_up = watch.until(least, 60.0)
        watch.close()
        recorder.send_signal(signal.SIGINT)
        _, err = recorder.communicate(timeout=60)
        assert recorder.returncode == 0, err[-2000:]
    assert caught_up, f"the recorder wrote {watch.written}"
    rec = read_samples(bag)
    expected = np.arange(STEPS + 1, dtype=np.int64) * DT_NS
    counts = {topic: len(stamps) for topic, stamps in rec.stamps.items()}
    with capsys.disabled():
        print(f"\nexternal recorder beside a busy process: {counts} for {STEPS} steps "
              f"(graph run {flown:.1f} s wall, start-up included)")
    for topic in ("/fsw/state", "/fsw/measurements"):
        np.testing.assert_array_equal(rec.stamps[topic], expected, err_msg=topic)
    np.testing.assert_array_equal(rec.stamps["/fsw/surfaces"], expected[:-1])
    for topic in ("/fsw/gust", "/fsw/pitch_rate_command"):
        # Every answer the gust node published; it may be stopped before answering the last
        # state (the plant has finished with it).
        stamps = np.asarray(rec.stamps[topic])
        assert len(stamps) >= STEPS, (topic, len(stamps))
        np.testing.assert_array_equal(stamps, expected[:len(stamps)], err_msg=topic)
