"""Lockstep throughput of the node graph against a bare rclpy ceiling; realtime latency.

    python benchmarks/bench_graph.py [--steps 5000] [--realtime-seconds 30] [--executor events]

Ceiling: a bare 3-hop JointState chain plant -> injector -> controller -> plant (one message
per hop, no model), same executor, in one process and in three processes. Graph: fsw_plant +
fsw_gust_injector + fsw_sas (flexible plant, six measurements, lockstep), in one process and
one process per node. Steps/s are counted by the plant from its first published step to the
last (start-up excluded). Realtime: plant + SAS in one process at 500 Hz; the plant measures
measurement-to-surface latency and missed samples. Prints a table.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import time

import rclpy
from rclpy.context import Context
from rclpy.node import Node
from sensor_msgs.msg import JointState

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from fsw_bringup_scripts.graph import GraphConfig, make_factories
from fsw_bringup_scripts.injector import calm
from fsw_plant.ros_runtime import DATA_QOS, StopFlag, make_executor, spin_until
from fsw_sas.gain_sets import design_gain_set

HOPS = ("/bench/state", "/bench/command", "/bench/surfaces")


class ChainNode(Node):
    """One hop of the bare chain: relays JointState from one topic to the next; the 'plant'
    hop starts the chain and counts round trips."""

    def __init__(self, context: Context, role: str, steps: int) -> None:
        super().__init__(f"bench_{role}", context=context)
        self.role, self.steps, self.k = role, steps, 0
        self.t0 = self.t1 = 0.0
        source, sink = {"plant": (HOPS[2], HOPS[0]), "injector": (HOPS[0], HOPS[1]),
                        "controller": (HOPS[1], HOPS[2])}[role]
        self.pub = self.create_publisher(JointState, sink, DATA_QOS)
        self.create_subscription(JointState, source, self._relay, DATA_QOS)
        if role == "plant":
            self._starter = self.create_timer(0.05, self._start)

    def _start(self) -> None:
        if self.count_subscribers(HOPS[0]) and self.count_publishers(HOPS[2]):
            self._starter.cancel()
            time.sleep(0.3)
            self.t0 = time.monotonic()
            self._send(JointState(name=["q"], position=[0.0]))

    def _send(self, msg: JointState) -> None:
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


def spin_nodes(nodes: list[Node], executor, done, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while not done() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)


def chain_one_process(steps: int, executor_kind: str) -> float:
    context = Context()
    rclpy.init(context=context)
    executor = make_executor(executor_kind, context)
    nodes = [ChainNode(context, role, steps) for role in ("plant", "injector", "controller")]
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


def chain_role(role: str, steps: int, executor_kind: str) -> None:
    """Child process of the three-process chain; the plant prints its rate."""
    context = Context()
    rclpy.init(context=context)
    executor = make_executor(executor_kind, context)
    node = ChainNode(context, role, steps)
    executor.add_node(node)
    try:
        spin_nodes([node], executor, lambda: node.t1 > 0, 120.0)
        if role == "plant":
            print(f"RATE {node.rate}", flush=True)
    finally:
        executor.shutdown(timeout_sec=2.0)
        node.destroy_node()
        rclpy.shutdown(context=context)


def chain_processes(steps: int, executor_kind: str) -> float:
    me = [sys.executable, __file__, "--steps", str(steps), "--executor", executor_kind]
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
                 duration: float | None = None) -> GraphConfig:
    return GraphConfig(flexible=True, dt=dt, mode=mode,
                       duration=steps * dt if duration is None else duration,
                       gains=design_gain_set(1000.0, flexible=True), injection=calm,
                       executor=executor_kind, lockstep_timeout=5.0)


def graph_one_process(steps: int, executor_kind: str, nodes=("plant", "sas", "injector"),
                      **kw) -> Node:
    config = graph_config(steps, executor_kind, **kw)
    context = Context()
    rclpy.init(context=context)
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


def graph_processes(steps: int, executor_kind: str) -> float:
    out = subprocess.run(
        [sys.executable, "-m", "fsw_bringup_scripts.run", "--nodes", "plant,sas,injector",
         "--processes", "per-node", "--design", "flexible", "--executor", executor_kind,
         "--duration", str(steps * 0.001)], capture_output=True, text=True, timeout=300,
        cwd=os.path.join(os.path.dirname(__file__), ".."))
    match = re.search(r"\((\d+) steps/s\)", out.stdout + out.stderr)
    return float(match.group(1)) if match else float("nan")


def main() -> int:
    p = argparse.ArgumentParser(description="node-graph benchmark")
    p.add_argument("--steps", type=int, default=5000)
    p.add_argument("--realtime-seconds", type=float, default=30.0)
    p.add_argument("--executor", choices=("events", "single"), default="events")
    p.add_argument("--chain-role", help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.chain_role:
        chain_role(args.chain_role, args.steps, args.executor)
        return 0
    rows = []
    ceiling_1 = chain_one_process(args.steps, args.executor)
    plant = graph_one_process(args.steps, args.executor)
    graph_1 = plant.steps_per_second
    rows.append(("one process", ceiling_1, graph_1))
    ceiling_n = chain_processes(args.steps, args.executor)
    graph_n = graph_processes(args.steps, args.executor)
    rows.append(("one process per node", ceiling_n, graph_n))
    print(f"\nlockstep, executor = {args.executor}, {args.steps} steps")
    print(f"  {'':22s} {'ceiling (3-hop)':>16s} {'graph':>10s} {'ratio':>7s}")
    for name, ceiling, graph in rows:
        print(f"  {name:22s} {ceiling:13.0f}/s {graph:8.0f}/s {graph / ceiling:7.2f}")
    rt = graph_one_process(0, args.executor, nodes=("plant", "sas"), mode="realtime",
                           dt=0.002, duration=args.realtime_seconds)
    v = rt.diagnostics_values()
    print(f"\nrealtime 500 Hz, plant + SAS in one process, {args.realtime_seconds:g} s:")
    print(f"  steps {v['step']}, missed {v['missed_samples']}, late {v['late_samples']}, "
          f"latency median {float(v['latency_median_s']) * 1e6:.0f} us, "
          f"p99 {float(v['latency_p99_s']) * 1e6:.0f} us")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
