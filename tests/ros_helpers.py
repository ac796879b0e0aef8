"""Helpers shared by the reliability tests: bounded spinning, state messages, child processes."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

from sensor_msgs.msg import JointState

NAMES = ["u0", "alpha", "theta", "q"]
#: Sample interval the tests publish /fsw/state at, s (10 ms; the gust node indexes by its dt).
DT = 0.01


def spin_until(executor, predicate: Callable[[], bool], timeout: float,
               poll: float = 0.01) -> bool:
    """Spin ``executor`` until ``predicate()`` holds or ``timeout`` s pass; returns it.

    ``poll`` (s) bounds each idle wait, so it is also how long ``lambda: False`` spins at least.
    """
    deadline = time.monotonic() + timeout
    while not predicate() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=poll)
    return predicate()


def until_answered(executor, send: Callable[[], None], answered: Callable[[], bool],
                   timeout: float, period: float = 0.1) -> int:
    """Call ``send()`` every ``period`` s, spinning ``executor``, until ``answered()`` holds
    (at most ``timeout`` s); returns how many times it sent, 0 if no answer came.

    A reader that has matched a remote writer (``get_publisher_count``, ``count_publishers``)
    does not mean the writer has matched the reader, and a volatile writer drops what it
    publishes before it has: an answer to a request is the proof that the way back is open.
    The node asked must serve a repeated request again (the gust node serves a repeated
    stamp with the same numbers); answers to repeats still on their way arrive before the
    answer to the next request (one writer, reliable, in order).
    """
    deadline = time.monotonic() + timeout
    sent = 0
    while time.monotonic() < deadline:
        send()
        sent += 1
        if spin_until(executor, answered, min(period, max(deadline - time.monotonic(), 0.0))):
            return sent
    return 0


def wait_for(predicate: Callable[[], bool], timeout: float, poll: float = 0.05) -> bool:
    """Poll ``predicate()`` (no executor: e.g. a graph query) every ``poll`` s until it holds
    or ``timeout`` s pass; returns it."""
    deadline = time.monotonic() + timeout
    while not predicate() and time.monotonic() < deadline:
        time.sleep(poll)
    return predicate()


def step_ns(k: int) -> int:
    """Simulation time of step k, ns (k dt)."""
    return round(k * DT * 1e9)


def state_msg(t_ns: int, position: Sequence[float] = (0.0, 0.0, 0.0, 0.0)) -> JointState:
    """A well-formed /fsw/state message stamped ``t_ns`` (ns, >= 0)."""
    msg = JointState()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t_ns, 1_000_000_000)
    msg.name = list(NAMES)
    msg.position = [float(x) for x in position]
    return msg


def stamp_ns(msg) -> int:
    """``msg.header.stamp`` as integer ns."""
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def gust_node_argv(*params: str) -> list[str]:
    """Command line of the gust node as a process with ``--ros-args -p`` for each param; its
    ``dt`` is the tests' DT (the stamps they publish), unless a param sets it."""
    argv = [sys.executable, "-m", "fsw_gust.gust_node", "--ros-args", "-p", f"dt:={DT}"]
    for p in params:
        argv += ["-p", p]
    return argv


def recorder_argv(bag: Path, *extra: str) -> list[str]:
    """Command line of ``fsw-record -o BAG`` as a process."""
    return [sys.executable, "-m", "fsw_bringup_scripts.record", "-o", str(bag), *extra]


@contextmanager
def child_processes() -> Iterator[Callable[..., subprocess.Popen]]:
    """Yield ``start(argv, env=None)``; every process started is SIGKILLed and reaped on exit."""
    processes: list[subprocess.Popen] = []

    def start(argv: list[str], env: dict[str, str] | None = None) -> subprocess.Popen:
        proc = subprocess.Popen(
            argv,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=None if env is None else {**os.environ, **env},
            cwd=Path(__file__).resolve().parents[1],
        )
        processes.append(proc)
        return proc

    try:
        yield start
    finally:
        for proc in processes:
            if proc.poll() is None:
                proc.kill()
            try:
                proc.communicate(timeout=5)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.communicate(timeout=5)


def stop_and_time(
    proc: subprocess.Popen, signum: int, timeout: float = 5.0,
    while_waiting: Callable[[], None] | None = None,
) -> tuple[int | None, float]:
    """Send ``signum`` and wait up to ``timeout`` s; returns (exit code or None, seconds).

    ``while_waiting`` is called repeatedly while waiting (e.g. to keep a peer publishing).
    """
    sent = time.monotonic()
    proc.send_signal(signum)
    while proc.poll() is None and time.monotonic() - sent < timeout:
        if while_waiting is None:
            time.sleep(0.005)
        else:
            while_waiting()
    return proc.poll(), time.monotonic() - sent


SIGNALS = [signal.SIGINT, signal.SIGTERM]


def request_reader_gids(node, service: str) -> set[bytes]:
    """GIDs of the request readers of ``service`` (e.g. ``/fsw_gain_scheduler/reload``) that
    ``node``'s participant has discovered: one per server, a killed server's until its
    participant's lease expires."""
    topic = f"rq{service}Request"  # the DDS topic of the requests (rmw_fastrtps naming)
    return {bytes(info.endpoint_gid) for info in
            node.get_subscriptions_info_by_topic(topic, no_mangle=True)}
