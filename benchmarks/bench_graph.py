"""Lockstep throughput of the node graph against a bare rclpy ceiling; realtime latency.

    python benchmarks/bench_graph.py [--steps 20000] [--repeats 3] [--realtime-seconds 30]
                                     [--executor events] [--hardware x29]

Ceiling: a bare 3-hop JointState chain plant -> injector -> controller -> plant
(one message per hop, no model, a new message object per hop), same executor, in one process
and in three processes. Beside it, for reference, the same chain relaying serialized messages
(raw subscriptions, bytes published as received): what the transport alone costs, the floor
under the graph's own serialized samples (fsw_plant.contract.wire). Each lockstep figure is
the median of ``--repeats`` runs, ceiling and graph interleaved. Graph: fsw_plant +
fsw_gust_injector + fsw_sas (flexible plant, six measurements, lockstep), in one process and
one process per node. Steps/s are counted by the plant from its first published step to the
last (start-up excluded). Realtime: plant + SAS in one process at 500 Hz; the plant measures
measurement-to-surface latency and missed samples. Its ceilings, measured in the same run for
the same length at the same rate: a bare rclpy timer node whose JointState is echoed by a
second node in the same executor (a tick is missed when the echo of the previous tick is not
back), and a bare Python loop sleeping to the same deadlines (no ROS: how often this machine
wakes a thread more than a period late, which no program on it can beat without a real-time
kernel). ``--hardware NAME`` adds the same graph on that hardware profile (the augmented
plant, the SAS answering the flight computer's frames), interleaved with the ideal graph in
the same runs, and the ratio of the two lockstep rates. Prints tables.
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import sys
import time

import rclpy
from rclpy.context import Context
from rclpy.node import Node
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from fsw_bringup_scripts.graph import GraphConfig, make_factories
from fsw_bringup_scripts.injector import calm
from fsw_plant.contract.runtime import StopFlag, init_context, make_executor, spin_until
from fsw_plant.contract.topics import DATA_QOS
from fsw_plant.hardware.profiles import PROFILES
from fsw_sas.designs import design_law

HOPS = ("/bench/state", "/bench/command", "/bench/surfaces")


class ChainNode(Node):
    """One hop of the bare chain: relays JointState from one topic to the next; the 'plant'
    hop starts the chain and counts round trips."""

    def __init__(self, context: Context, role: str, steps: int, raw: bool = False) -> None:
        super().__init__(f"bench_{role}", context=context)
        self.role, self.steps, self.k, self.raw = role, steps, 0, raw
        self.t0 = self.t1 = 0.0
        source, sink = {"plant": (HOPS[2], HOPS[0]), "injector": (HOPS[0], HOPS[1]),
                        "controller": (HOPS[1], HOPS[2])}[role]
        self.pub = self.create_publisher(JointState, sink, DATA_QOS)
        self.create_subscription(JointState, source, self._relay, DATA_QOS, raw=raw)
        if role == "plant":
            self._starter = self.create_timer(0.05, self._start)

    def _start(self) -> None:
        if self.count_subscribers(HOPS[0]) and self.count_publishers(HOPS[2]):
            self._starter.cancel()
            time.sleep(0.3)
            self.t0 = time.monotonic()
            first = JointState(name=["q"], position=[0.0])
            self._send(serialize_message(first) if self.raw else first)

    def _send(self, msg: JointState | bytes) -> None:
        if self.raw:
            self.pub.publish(msg)
            return
        out = JointState(name=list(msg.name), position=list(msg.position))
        out.header.stamp = msg.header.stamp
        self.pub.publish(out)

    def _relay(self, msg: JointState) -> None:
        if self.role != "plant":
            self._send(msg)
            return
        self.k += 1
        if self.k >= self.steps:
            self.t1 = time.monotonic()
            return
        self._send(msg)

    @property
    def rate(self) -> float:
        return self.k / (self.t1 - self.t0) if self.t1 else float("nan")


class TickNode(Node):
    """The bare realtime ceiling: a timer at ``dt`` publishes a JointState; an echo node answers
    it; a tick before the answer to the previous tick counts as missed."""

    def __init__(self, context: Context, dt: float, ticks: int) -> None:
        super().__init__("bench_ticker", context=context)
        self.dt, self.ticks, self.k, self.missed, self.answered = dt, ticks, 0, 0, True
        self.pub = self.create_publisher(JointState, HOPS[0], DATA_QOS)
        self.sub = self.create_subscription(JointState, HOPS[1], self._on_echo, DATA_QOS)

    def start(self) -> None:
        self._timer = self.create_timer(self.dt, self._on_tick)

    def _on_tick(self) -> None:
        if self.k >= self.ticks:
            self._timer.cancel()
            return
        if not self.answered:
            self.missed += 1
        self.answered = False
        self.k += 1
        msg = JointState(name=["q"], position=[float(self.k)])
        self.pub.publish(msg)

    def _on_echo(self, msg: JointState) -> None:
        if msg.position[0] == float(self.k):
            self.answered = True


class EchoNode(Node):
    def __init__(self, context: Context) -> None:
        super().__init__("bench_echo", context=context)
        self.pub = self.create_publisher(JointState, HOPS[1], DATA_QOS)
        self.create_subscription(JointState, HOPS[0], self.pub.publish, DATA_QOS)


def realtime_ceiling(seconds: float, dt: float, executor_kind: str) -> tuple[int, int]:
    """(ticks, missed) of the bare timer + echo pair at ``dt`` for ``seconds`` s."""
    context = init_context()
    executor = make_executor(executor_kind, context)
    echo = EchoNode(context)
    ticker = TickNode(context, dt, round(seconds / dt))
    executor.add_node(echo)
    executor.add_node(ticker)
    try:
        spin_nodes([ticker, echo], executor, lambda: (ticker.pub.get_subscription_count()
                                                      and ticker.sub.get_publisher_count()), 10.0)
        time.sleep(0.3)
        ticker.start()
        spin_nodes([ticker, echo], executor, lambda: ticker.k >= ticker.ticks, seconds + 30.0)
        return ticker.k, ticker.missed
    finally:
        executor.shutdown(timeout_sec=2.0)
        ticker.destroy_node()
        echo.destroy_node()
        rclpy.shutdown(context=context)


def sleep_jitter(seconds: float, dt: float) -> dict[str, float]:
    """A bare loop sleeping to deadlines k dt: wake-up lateness median, p99, max (s) and the
    count of wake-ups later than 0.9 dt."""
    n = round(seconds / dt)
    start = time.perf_counter()
    late = []
    for k in range(1, n + 1):
        wait = start + k * dt - time.perf_counter()
        if wait > 0.0:
            time.sleep(wait)
        late.append(time.perf_counter() - (start + k * dt))
    late.sort()
    return {"median": late[n // 2], "p99": late[int(0.99 * n)], "max": late[-1],
            "over": sum(value > 0.9 * dt for value in late)}


def spin_nodes(nodes: list[Node], executor, done, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while not done() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)


def chain_one_process(steps: int, executor_kind: str, raw: bool = False) -> float:
    context = init_context()
    executor = make_executor(executor_kind, context)
    nodes = [ChainNode(context, role, steps, raw)
             for role in ("plant", "injector", "controller")]
    for node in nodes:
        executor.add_node(node)
    try:
        spin_nodes(nodes, executor, lambda: nodes[0].t1 > 0, 120.0)
        return nodes[0].rate
    finally:
        executor.shutdown(timeout_sec=2.0)
        for node in nodes:
            node.destroy_node()
        rclpy.shutdown(context=context)


def chain_role(role: str, steps: int, executor_kind: str, raw: bool) -> None:
    """Child process of the three-process chain; the plant prints its rate."""
    context = init_context()
    executor = make_executor(executor_kind, context)
    node = ChainNode(context, role, steps, raw)
    executor.add_node(node)
    try:
        spin_nodes([node], executor, lambda: node.t1 > 0, 120.0)
        if role == "plant":
            print(f"RATE {node.rate}", flush=True)
    finally:
        executor.shutdown(timeout_sec=2.0)
        node.destroy_node()
        rclpy.shutdown(context=context)


def chain_processes(steps: int, executor_kind: str, raw: bool = False) -> float:
    me = [sys.executable, __file__, "--steps", str(steps), "--executor", executor_kind,
          *(["--raw-chain"] if raw else [])]
    others = [subprocess.Popen([*me, "--chain-role", r]) for r in ("injector", "controller")]
    try:
        out = subprocess.run([*me, "--chain-role", "plant"], capture_output=True, text=True,
                             timeout=180).stdout
    finally:
        for proc in others:
            proc.kill()
            proc.wait()
    match = re.search(r"RATE (\S+)", out)
    return float(match.group(1)) if match else float("nan")


def graph_config(steps: int, executor_kind: str, mode: str = "lockstep", dt: float = 0.001,
                 duration: float | None = None, hardware: str = "ideal") -> GraphConfig:
    return GraphConfig(flexible=True, dt=dt, mode=mode,
                       duration=steps * dt if duration is None else duration,
                       law=design_law(1000.0, flexible=True),
                       injection=calm if mode == "lockstep" else None,
                       executor=executor_kind, lockstep_timeout=5.0, hardware=hardware)


def graph_one_process(steps: int, executor_kind: str, nodes=("plant", "sas", "injector"),
                      **kw) -> Node:
    config = graph_config(steps, executor_kind, **kw)
    context = init_context()
    executor = make_executor(executor_kind, context)
    stop = StopFlag()
    made = [f(context, stop) for f in make_factories(config, nodes)]
    for node in made:
        executor.add_node(node)
    plant = made[0]
    try:
        spin_until(executor, stop, 600.0, shutdown=False)
        return plant
    finally:
        executor.shutdown(timeout_sec=2.0)
        for node in made:
            node.destroy_node()
        rclpy.shutdown(context=context)


def graph_processes(steps: int, executor_kind: str, hardware: str = "ideal") -> float:
    out = subprocess.run(
        [sys.executable, "-m", "fsw_bringup_scripts.run", "--nodes", "plant,sas,injector",
         "--processes", "per-node", "--design", "flexible", "--executor", executor_kind,
         "--duration", str(steps * 0.001), "--hardware", hardware], capture_output=True,
        text=True, timeout=300,
        cwd=os.path.join(os.path.dirname(__file__), ".."))
    match = re.search(r"\((\d+) steps/s\)", out.stdout + out.stderr)
    return float(match.group(1)) if match else float("nan")


def main() -> int:
    p = argparse.ArgumentParser(description="node-graph benchmark")
    p.add_argument("--steps", type=int, default=20000)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--realtime-seconds", type=float, default=30.0)
    p.add_argument("--executor", choices=("events", "single"), default="events")
    p.add_argument("--hardware", choices=tuple(PROFILES), default="ideal",
                   help="also fly the graph on this hardware profile, in the same runs")
    p.add_argument("--chain-role", help=argparse.SUPPRESS)
    p.add_argument("--raw-chain", action="store_true", help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.chain_role:
        chain_role(args.chain_role, args.steps, args.executor, args.raw_chain)
        return 0
    if args.steps < 1 or args.repeats < 1 or args.realtime_seconds <= 0.0:
        p.error("--steps and --repeats must be >= 1 and --realtime-seconds > 0")
    hardware = args.hardware
    layouts = {
        "one process": (lambda raw: chain_one_process(args.steps, args.executor, raw),
                        lambda hw: graph_one_process(
                            args.steps, args.executor, hardware=hw).protocol.steps_per_second),
        "one process per node": (lambda raw: chain_processes(args.steps, args.executor, raw),
                                 lambda hw: graph_processes(args.steps, args.executor, hw)),
    }
    rows = []
    for name, (chain, graph) in layouts.items():
        runs = []
        for r in range(args.repeats):
            print(f"lockstep {name}: run {r + 1} of {args.repeats}", file=sys.stderr, flush=True)
            on_hardware = graph(hardware) if hardware != "ideal" else float("nan")
            runs.append((chain(False), graph("ideal"), chain(True), on_hardware))
        rows.append((name, *(statistics.median(column) for column in zip(*runs, strict=True))))
    print(f"\nlockstep, executor = {args.executor}, {args.steps} steps, median of "
          f"{args.repeats}")
    print(f"  {'':22s} {'ceiling (3-hop)':>16s} {'graph':>10s} {'ratio':>7s}   "
          f"{'raw-bytes chain':>16s} {'ratio':>6s}"
          + (f"   {'on ' + hardware:>10s} {'/ ideal':>8s}" if hardware != "ideal" else ""))
    for name, ceiling, ours, raw, on_hardware in rows:
        print(f"  {name:22s} {ceiling:13.0f}/s {ours:8.0f}/s {ours / ceiling:7.2f}   "
              f"{raw:13.0f}/s {ours / raw:6.2f}"
              + (f"   {on_hardware:8.0f}/s {on_hardware / ours:8.2f}" if hardware != "ideal"
                 else ""))
    seconds, dt = args.realtime_seconds, 0.002
    rt = graph_one_process(0, args.executor, nodes=("plant", "sas"), mode="realtime",
                           dt=dt, duration=seconds)
    v = rt.protocol.values()
    ticks, bare_missed = realtime_ceiling(seconds, dt, args.executor)
    jitter = sleep_jitter(seconds, dt)
    print(f"\nrealtime 500 Hz, {seconds:g} s, executor = {args.executor}")
    print(f"  {'':34s} {'steps':>7s} {'missed':>7s} {'latency median':>15s} {'p99':>8s} "
          f"{'max':>8s}")
    print(f"  {'graph: plant + SAS, one process':34s} {v['step']:7d} {v['missed_samples']:7d} "
          f"{float(v['latency_median_s']) * 1e6:12.0f} us {float(v['latency_p99_s']) * 1e6:5.0f}"
          f" us {float(v['latency_max_s']) * 1e6:5.0f} us")
    print(f"  {'ceiling: bare timer + echo':34s} {ticks:7d} {bare_missed:7d}")
    print(f"  {'machine: sleep loop, no ROS':34s} {round(seconds / dt):7d} {jitter['over']:7d} "
          f"{jitter['median'] * 1e6:12.0f} us {jitter['p99'] * 1e6:5.0f} us "
          f"{jitter['max'] * 1e6:5.0f} us   (wake-up lateness; missed = later than 0.9 dt)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
