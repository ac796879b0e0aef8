"""Soak: a million lockstep steps with one process per node; resident memory and message counts.

    python benchmarks/soak.py [--steps 1000000] [--progress 15] [--max-growth-mb 20]

Starts ``sas_node``, ``gust_node`` (the pilot's stick noise: its default) and ``plant_node``
(flexible, lockstep, dt = 1 ms, ``duration`` = steps dt, ``exit_at_end`` false so that its
process is still there to be measured at the end), each in its own process from this
checkout, on a domain of their own. A monitor node in this process reads /diagnostics only (it
subscribes to no per-step topic, so it does not pace the loop). Printed:

- progress every ``--progress`` s of wall time: step, steps/s since the last line, each
  process's resident memory (VmRSS of /proc/PID/status, MB);
- each process's resident memory when the loop has started (the plant's first report past
  step 0), halfway and at the end (after the plant's last step, every node's counts final);
- every node's message counts from its /diagnostics (``received_<topic>``, ``published_<topic>``:
  fsw_plant.contract.diagnostics.MessageCounts) and the loop's loss counters.

Passes (exit code 0) when the plant flew every step with no lockstep timeout, gust loss,
rejected sample or departure, the SAS lost no command, every message a node published on
/fsw/state, /fsw/measurements, /fsw/surfaces, /fsw/gust and /fsw/pitch_rate_command was
received by the node reading it (equal counts across the processes), and no process grew by
``--max-growth-mb`` MB or more from the loop's start to the end; exit code 1 otherwise. Each
process's WARN and ERROR log lines are counted and the first ones shown. Wall time: the
one-process-per-node rate (about 2,000 steps/s on 2 cores, docs/benchmarks.md), so about
8 minutes for a million steps.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("ROS_DOMAIN_ID", str(201 + os.getpid() % 30))
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rclpy.node import Node  # noqa: E402

from fsw_plant.contract import topics  # noqa: E402
from fsw_plant.contract.runtime import init_context, make_executor, stop_processes  # noqa: E402

DT = 0.001
#: The processes, their node names on /diagnostics and modules, in start order.
NODES = {"sas": ("/fsw_sas", "fsw_sas.sas_node"), "gust": ("/fsw_gust", "fsw_gust.gust_node"),
         "plant": ("/fsw_plant", "fsw_plant.plant_node")}
#: Each per-step topic: (publishing process, reading process).
ROUTES = {topics.STATE: ("plant", "gust"), topics.MEASUREMENTS: ("plant", "sas"),
          topics.SURFACES: ("sas", "plant"), topics.GUST: ("gust", "plant"),
          topics.PITCH_RATE_COMMAND: ("gust", "sas")}
#: Counters that must stay 0 over the run: (process, diagnostic key).
LOSSES = (("plant", "lockstep_timeouts"), ("plant", "gust_losses"),
          ("plant", "rejected_samples"), ("plant", "missed_samples"),
          ("sas", "command_losses"), ("sas", "rejected_samples"),
          ("gust", "rejected_samples"))
#: Wall time the other nodes are given after the plant's last step to report final counts, s.
SETTLE_S = 5.0


def rss_mb(pid: int) -> float:
    """Resident memory of process ``pid`` (VmRSS of /proc/PID/status), MB (2**20 bytes)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    raise RuntimeError(f"no VmRSS for process {pid}")


class Monitor(Node):
    """The latest /diagnostics key/values of each node, by node name (``/fsw_plant``)."""

    def __init__(self, context) -> None:
        super().__init__("fsw_soak_monitor", context=context)
        self.latest: dict[str, dict[str, str]] = {}
        self.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, self._on_diagnostics,
                                 topics.DIAGNOSTICS_DEPTH)

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            self.latest[status.name] = {kv.key: kv.value for kv in status.values}

    def value(self, process: str, key: str, default: str = "0") -> str:
        return self.latest.get(NODES[process][0], {}).get(key, default)

    def count(self, process: str, key: str) -> int:
        return int(self.value(process, key))


def count_key(direction: str, topic: str) -> str:
    """The MessageCounts key of ``topic`` (``received_fsw_state``)."""
    return f"{direction}{topic.replace('/', '_')}"


def problems(monitor: Monitor, steps: int) -> list[str]:
    """Why the run is not complete and lossless ('' each: none)."""
    out = []
    if monitor.count("plant", "step") != steps or monitor.value("plant", "finished") != "True":
        out.append(f"the plant is at step {monitor.value('plant', 'step')} of {steps}")
    if monitor.value("plant", "departed", "no") != "no":
        out.append(f"departed: {monitor.value('plant', 'departed')}")
    out += [f"{process} {key} = {monitor.value(process, key)}" for process, key in LOSSES
            if monitor.count(process, key)]
    for topic, (writer, reader) in ROUTES.items():
        sent = monitor.count(writer, count_key("published", topic))
        got = monitor.count(reader, count_key("received", topic))
        if sent < steps + 1 or got != sent:
            out.append(f"{topic}: {writer} published {sent}, {reader} received {got}")
    return out


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--steps", type=int, default=1_000_000, help="lockstep steps to fly")
    p.add_argument("--progress", type=float, default=15.0, help="s of wall time per line")
    p.add_argument("--max-growth-mb", type=float, default=20.0,
                   help="largest resident-memory growth per process that passes, MB")
    args = p.parse_args()
    if args.steps < 10 or not args.progress > 0 or not args.max_growth_mb > 0:
        p.error("--steps must be >= 10, --progress and --max-growth-mb > 0")
    steps = args.steps
    parameters = {"plant": [f"duration:={steps * DT!r}", "exit_at_end:=false",
                            "expect_gust:=true"], "sas": [], "gust": []}
    logs = Path(tempfile.mkdtemp(prefix="fsw_soak_"))
    print(f"soak: {steps} lockstep steps, one process per node, domain "
          f"{os.environ['ROS_DOMAIN_ID']}; logs in {logs}", flush=True)
    context = init_context()
    monitor = Monitor(context)
    executor = make_executor("single", context)
    executor.add_node(monitor)
    procs: dict[str, subprocess.Popen] = {}

    def spin(seconds: float) -> None:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)

    def rss_line() -> str:
        return ", ".join(f"{name} {rss_mb(proc.pid):6.1f} MB" for name, proc in procs.items())

    rss: dict[str, dict[str, float]] = {}
    failed: list[str] = []
    started = finished = 0.0
    try:
        for name, (_, module) in NODES.items():
            argv = [sys.executable, "-m", module, "--ros-args"]
            for item in parameters[name]:
                argv += ["-p", item]
            with (logs / f"{name}.log").open("w") as log:
                procs[name] = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT,
                                               cwd=ROOT)
            spin(0.5)
        deadline = time.monotonic() + 60.0
        while monitor.count("plant", "step") == 0 and time.monotonic() < deadline:
            spin(0.05)
        if monitor.count("plant", "step") == 0:
            raise RuntimeError("the loop did not start within 60 s")
        started = time.monotonic()
        rss["start"] = {name: rss_mb(proc.pid) for name, proc in procs.items()}
        print(f"loop started: RSS {rss_line()}", flush=True)
        last_t, last_k = started, monitor.count("plant", "step")
        while monitor.value("plant", "finished") != "True":
            gone = [f"{n} ({proc.returncode})" for n, proc in procs.items()
                    if proc.poll() is not None]
            if gone:
                raise RuntimeError(f"a node exited: {', '.join(gone)}")
            spin(min(args.progress, 1.0))
            now, k = time.monotonic(), monitor.count("plant", "step")
            if "middle" not in rss and k >= steps // 2:
                rss["middle"] = {name: rss_mb(proc.pid) for name, proc in procs.items()}
            if now - last_t >= args.progress:
                print(f"  step {k:8d} of {steps} ({100.0 * k / steps:5.1f} %), "
                      f"{(k - last_k) / (now - last_t):6.0f} steps/s; RSS {rss_line()}",
                      flush=True)
                last_t, last_k = now, k
        finished = time.monotonic()
        deadline = finished + SETTLE_S
        while problems(monitor, steps) and time.monotonic() < deadline:
            spin(0.2)
        spin(1.5)  # one more report of each node: the counts are final
        rss["end"] = {name: rss_mb(proc.pid) for name, proc in procs.items()}
        failed = problems(monitor, steps)
    finally:
        stop_processes(procs.values(), signal.SIGINT, 5.0)
        executor.shutdown(timeout_sec=1.0)
        monitor.destroy_node()
        context.try_shutdown()

    flown = monitor.count("plant", "step")
    wall = max(finished - started, 1e-9)
    print(f"\n{flown} steps in {wall:.1f} s of wall time from the loop's start: "
          f"{flown / wall:.0f} steps/s")
    print(f"\n  {'process':8s} {'RSS start':>10s} {'halfway':>10s} {'end':>10s} {'growth':>10s}")
    for name in procs:
        start, end = rss["start"][name], rss["end"][name]
        middle = rss.get("middle", {}).get(name, float("nan"))
        print(f"  {name:8s} {start:7.1f} MB {middle:7.1f} MB {end:7.1f} MB "
              f"{end - start:+7.1f} MB")
        if not end - start < args.max_growth_mb:
            failed.append(f"{name} grew by {end - start:.1f} MB (limit {args.max_growth_mb:g})")
    print(f"\n  {'topic':26s} {'published':>19s} {'received':>19s}")
    for topic, (writer, reader) in ROUTES.items():
        print(f"  {topic:26s} {monitor.count(writer, count_key('published', topic)):10d} by "
              f"{writer:5s} {monitor.count(reader, count_key('received', topic)):10d} by "
              f"{reader:5s}")
    print(f"  SAS answered {monitor.value('sas', 'answered')}, gust node published "
          f"{monitor.value('gust', 'samples_published')} samples; "
          + ", ".join(f"{proc} {key} {monitor.value(proc, key)}" for proc, key in LOSSES))
    for name in procs:
        text = (logs / f"{name}.log").read_text()
        noisy = [line for line in text.splitlines() if "[WARN]" in line or "[ERROR]" in line]
        print(f"  {name} log: {len(noisy)} WARN/ERROR lines" + "".join(
            f"\n    {line[:200]}" for line in noisy[:3]))
    print("\nPASS: nothing lost, memory bounded" if not failed else
          "\nFAIL: " + "; ".join(failed))
    return 0 if not failed else 1


if __name__ == "__main__":
    raise SystemExit(main())
