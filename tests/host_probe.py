"""An observer process on one test host: every /fsw/state sample and the plant's diagnostics.

    python tests/host_probe.py --output FILE.json [--timeout 120] [--progress 100]

Subscribes to /fsw/state (the graph's QoS, serialized samples decoded by the contract's wire
codec) and /diagnostics. Every ``--progress`` distinct states it prints ``state K T`` (K the
step, T the receive time, s of CLOCK_MONOTONIC, which every process on the machine shares) to
stdout, and for every /diagnostics status of another node ``diag NODE JSON`` (its key/values).
It ends when the plant reports ``finished`` on /diagnostics, on SIGINT/SIGTERM or after
``--timeout`` s, and writes FILE.json: ``states`` ([t_ns, [x...], receive time]) in arrival
order (repeats included), ``plant`` (the plant's last diagnostic values) and ``plant_reports``
([receive time, level, message]). Exit code 0 when the plant finished, 1 otherwise. Floats
round-trip exactly through JSON (repr), so the test compares the states bit for bit.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import time
from pathlib import Path

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.context import Context
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import JointState

from fsw_plant.contract import topics
from fsw_plant.contract.runtime import StopFlag, apply_dds_profile, make_executor, spin_until
from fsw_plant.contract.units import from_si, stamp_ns
from fsw_plant.contract.wire import JointStateReader


class HostProbe(Node):
    """Keeps every state sample and the plant's diagnostics; sets ``stop`` when the plant
    reports that it finished."""

    def __init__(self, context: Context, stop: StopFlag, progress: int) -> None:
        super().__init__("fsw_host_probe", context=context)
        self.stop, self.progress = stop, progress
        self.states: list[tuple[int, list[float], float]] = []
        self.seen: set[int] = set()
        self.plant: dict[str, str] = {}
        self.reports: list[tuple[float, str, str]] = []
        self._reader = JointStateReader()
        self.create_subscription(JointState, topics.STATE, self._on_state, topics.DATA_QOS,
                                 raw=True)
        self.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, self._on_diagnostics,
                                 topics.DIAGNOSTICS_DEPTH)

    def _on_state(self, data: bytes) -> None:
        now = time.monotonic()
        msg = self._reader.decode(data)
        t_ns = stamp_ns(msg.sec, msg.nanosec)
        self.states.append((t_ns, from_si(msg.name, msg.position).tolist(), now))
        if t_ns not in self.seen:
            self.seen.add(t_ns)
            if len(self.seen) % self.progress == 0:
                print(f"state {len(self.seen) - 1} {now:.6f}", flush=True)

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        now = time.monotonic()
        for status in msg.status:
            if status.hardware_id != "fsw_plant":
                values = {kv.key: kv.value for kv in status.values}
                print(f"diag {status.hardware_id} {json.dumps(values)}", flush=True)
                continue
            self.plant = {kv.key: kv.value for kv in status.values}
            level = {0: "ok", 1: "warn", 2: "error"}.get(int.from_bytes(status.level), "stale")
            self.reports.append((now, level, status.message))
            if self.plant.get("finished") == "True":
                self.stop.set()


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--output", type=Path, required=True)
    p.add_argument("--timeout", type=float, default=120.0, help="s wall")
    p.add_argument("--progress", type=int, default=100, help="print every this many states")
    args = p.parse_args()
    apply_dds_profile()
    context = Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    stop = StopFlag()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.set())
    probe = HostProbe(context, stop, args.progress)
    executor = make_executor("events", context)
    executor.add_node(probe)
    print("probe up", flush=True)
    try:
        spin_until(executor, stop, args.timeout)
    finally:
        probe.destroy_node()
        rclpy.shutdown(context=context)
    args.output.write_text(json.dumps({"states": probe.states, "plant": probe.plant,
                                       "plant_reports": probe.reports}))
    return 0 if probe.plant.get("finished") == "True" else 1


if __name__ == "__main__":
    sys.exit(main())
