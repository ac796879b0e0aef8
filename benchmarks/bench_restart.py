"""A restarted SAS resuming a running lockstep loop, per layout: the time from its spawn.

    python benchmarks/bench_restart.py [--restarts 5] [--layouts alone,gust,hosts]

Layouts, every node its own process (``python -m``, this checkout on ``PYTHONPATH``, the
nodes' defaults but the ones named):

- ``alone``: the plant and the SAS (no gust node: the SAS flies theta_c = 0);
- ``gust``: the plant (``expect_gust``), the SAS and the gust node (Dryden gust and stick);
- ``hosts``: the three on three namespaced hosts (``tests/host_graph.py``; needs root): UDPv4
  over the links, multicast discovery.

Once the loop runs, the SAS is killed (SIGKILL); 1.5 s later (and once the observer has had no
newer state for 0.5 s: it has caught up with the stalled loop), the plant in its lockstep
timeout holding its failsafe, a new SAS is spawned. The restart time is from that spawn until
an observer on the plant's host receives the state after the one the loop stalled at (the
plant advanced on the new SAS's first answer): the new process's Python start and imports,
discovery, the plant's republished step and the SAS's join. ``--restarts`` restarts per
layout, one graph each; min, median and max are printed, and with ``--markdown`` a table.

In the two local layouts the restarted SAS runs under a probe (``TIMELINE``, the node's
``main`` with marks) and where its time goes is printed, the median from the spawn of each
mark: the interpreter up, rclpy and the node's imports, the rclpy context, the node created
(its endpoints, then the default gains' synthesis), its first sample and its first answer.

In the two local layouts the observer also records the measurements, the commands and the
surfaces, and checks the pairing: every answer of the restarted SAS that it saw, the first
included, equals the law on that step's measurements, the command of that stamp (theta_c = 0
without a gust node) and the SAS's previous answer (zero for its first).
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT))

from geometry_msgs.msg import TwistStamped  # noqa: E402
from rclpy.node import Node  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from fsw_plant.contract import topics  # noqa: E402
from fsw_plant.contract.runtime import init_context, make_executor  # noqa: E402
from fsw_plant.contract.units import from_si  # noqa: E402
from fsw_sas.designs import design_law  # noqa: E402

DOMAIN = 18
#: Wall time between killing the SAS and spawning the new one, s.
GAP_S = 1.5
#: The observer has caught up with a stalled loop once no newer state came for this long, s.
CAUGHT_UP_S = 0.5
GUST = ("gust_type:=dryden", "seed:=4")
#: The restarted SAS: the node's ``main`` with monotonic marks (one clock for every process),
#: written as JSON to the file named by ``$RESTART_MARKS`` at its first answer.
TIMELINE = """
import json, os, sys, time
marks = {"interpreter up": time.monotonic()}
import rclpy
marks["rclpy imported"] = time.monotonic()
from fsw_plant.contract import runtime
from fsw_sas import sas_node
from fsw_sas.sas_protocol import Answer
marks["node module imported"] = time.monotonic()
init_context = runtime.init_context
def timed_init(*args, **kwargs):
    context = init_context(*args, **kwargs)
    marks["rclpy context"] = time.monotonic()
    return context
runtime.init_context = timed_init
class Timed(sas_node.SasNode):
    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        marks["node created"] = time.monotonic()
    def _on_sample(self, data):
        marks.setdefault("first sample", time.monotonic())
        super()._on_sample(data)
    def _do(self, actions):
        super()._do(actions)
        if "first answer" not in marks and any(isinstance(a, Answer) for a in actions):
            marks["first answer"] = time.monotonic()
            with open(os.environ["RESTART_MARKS"], "w") as f:
                json.dump(marks, f)
sas_node.SasNode = Timed
sys.argv = ["sas_node", "--ros-args"]
raise SystemExit(sas_node.main())
"""


def stamp(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


class Observer(Node):
    """Every state's arrival (monotonic time) and the samples the pairing check needs."""

    def __init__(self, context) -> None:
        super().__init__("restart_observer", context=context)
        self.arrival: dict[int, float] = {}
        #: When the newest stamp so far arrived (monotonic s).
        self.newest_at = time.monotonic()
        self.measurements: dict[int, dict[str, float]] = {}
        self.commands: dict[int, float] = {}
        self.surfaces: list[tuple[int, np.ndarray]] = []
        qos = topics.DATA_QOS
        self.create_subscription(JointState, topics.STATE, self._on_state, qos)
        self.create_subscription(JointState, topics.MEASUREMENTS, self._on_measurement, qos)
        self.create_subscription(JointState, topics.SURFACES, self._on_surfaces, qos)
        self.create_subscription(TwistStamped, topics.PITCH_RATE_COMMAND, self._on_command,
                                 qos)

    def _on_state(self, msg: JointState) -> None:
        k = stamp(msg)
        if k > self.last():
            self.newest_at = time.monotonic()
        self.arrival.setdefault(k, time.monotonic())

    def _on_measurement(self, msg: JointState) -> None:
        values = from_si(msg.name, msg.position)
        self.measurements[stamp(msg)] = dict(zip(msg.name, values.tolist(), strict=True))

    def _on_command(self, msg: TwistStamped) -> None:
        self.commands[stamp(msg)] = msg.twist.angular.y

    def _on_surfaces(self, msg: JointState) -> None:
        self.surfaces.append((stamp(msg), from_si(msg.name, msg.position)))

    def last(self) -> int:
        return max(self.arrival, default=-1)


def module_argv(module: str, *params: str) -> list[str]:
    argv = [sys.executable, "-m", module, "--ros-args"]
    for p in params:
        argv += ["-p", p]
    return argv


def spin(executor, until, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while not until() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.005)
    return until()


def local(layout: str, restarts: int, marks_file: Path
          ) -> tuple[list[float], list[str], list[dict[str, float]]]:
    """Restart times (s), pairing problems and the restarted SAS's marks (s from its spawn)
    of the ``alone`` or ``gust`` layout."""
    os.environ["ROS_DOMAIN_ID"] = str(DOMAIN)
    env = {**os.environ, "PYTHONPATH": str(ROOT), "RESTART_MARKS": str(marks_file)}
    context = init_context()
    executor = make_executor("events", context)
    observer = Observer(context)
    executor.add_node(observer)
    gust = layout == "gust"
    procs: list[subprocess.Popen] = []

    def start(argv: list[str]) -> subprocess.Popen:
        procs.append(subprocess.Popen(argv, env=env, stdout=subprocess.DEVNULL,
                                      stderr=subprocess.DEVNULL))
        return procs[-1]

    times, problems, timelines = [], [], []
    try:
        if gust:
            start(module_argv("fsw_gust.gust_node", *GUST))
        sas = start(module_argv("fsw_sas.sas_node"))
        start(module_argv("fsw_plant.plant_node", f"expect_gust:={str(gust).lower()}"))
        if not spin(executor, lambda: observer.last() > 1000, 60.0):
            raise SystemExit(f"bench_restart: the {layout} loop did not run")
        for _ in range(restarts):
            sas.send_signal(signal.SIGKILL)
            sas.wait()
            spin(executor, lambda: False, GAP_S)
            # The step the loop stalled at: the newest state once no newer one has come for
            # CAUGHT_UP_S (an observer behind the plant on a loaded machine catches up first).
            spin(executor, lambda: time.monotonic() - observer.newest_at >= CAUGHT_UP_S, 30.0)
            stalled = observer.last()
            spawned = time.monotonic()
            marks_file.unlink(missing_ok=True)
            sas = start([sys.executable, "-c", TIMELINE])
            if not spin(executor, lambda s=stalled: observer.last() > s, 30.0):
                raise SystemExit(f"bench_restart: no resume in the {layout} layout")
            times.append(observer.arrival[min(k for k in observer.arrival if k > stalled)]
                         - spawned)
            spin(executor, lambda s=stalled: observer.last() > s + 500_000_000, 30.0)
            problems += pairing(observer, stalled, gust)
            marks = json.loads(marks_file.read_text())
            timelines.append({name: t - spawned for name, t in marks.items()})
    finally:
        for proc in procs:
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
        for proc in procs:
            try:
                proc.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        executor.shutdown(timeout_sec=1.0)
        observer.destroy_node()
        context.try_shutdown()
    return times, problems, timelines


def pairing(observer: Observer, stalled: int, gust: bool) -> list[str]:
    """What the restarted SAS (its first answer is to ``stalled``) answered otherwise than
    its law on the measurements, the command and its previous answer."""
    law = design_law(1000.0)
    answers: dict[int, np.ndarray] = {}
    for k, u in observer.surfaces:
        if k >= stalled:
            answers.setdefault(k, u)
    problems = []
    for k in sorted(answers)[:200]:
        previous = np.zeros(len(law.surfaces)) if k == stalled else answers.get(k - 1_000_000)
        y = observer.measurements.get(k)
        theta_c = observer.commands.get(k) if gust else 0.0
        if previous is None or y is None or theta_c is None:
            continue
        u = law.command(np.array([y[name] for name in law.measurements]), previous, theta_c)
        if not np.allclose(u, answers[k], rtol=1e-12, atol=1e-15):
            problems.append(f"step {k // 1_000_000}: answered {answers[k]}, the law says {u}")
    if stalled not in answers:
        problems.append(f"the observer missed the first answer (step {stalled // 1_000_000})")
    return problems


def hosts(restarts: int) -> list[float]:
    """Restart times (s) with the plant, the SAS and the gust node on three hosts."""
    from host_graph import HostGraph
    from netns import TestNetwork, namespaces_unavailable

    reason = namespaces_unavailable()
    if reason:
        raise SystemExit(f"bench_restart: --layouts hosts: {reason}")
    net = TestNetwork(("plant", "sas", "gust"), tag="fswrst")
    times = []
    try:
        net.create()
        with tempfile.TemporaryDirectory() as tmp:
            graph = HostGraph(net, Path(tmp), DOMAIN)
            try:
                graph.start_peers(120.0 + restarts * 10.0)
                graph.start_plant("duration:=0.0")
                graph.wait(lambda: graph.progress() > 1000, 60.0, "the loop did not run")
                spawns = []
                for _ in range(restarts):
                    graph.kill("sas")
                    time.sleep(GAP_S)
                    spawns.append((graph.progress(), time.monotonic()))
                    graph.restart_sas()
                    graph.wait(lambda s=spawns[-1][0]: graph.progress() > s + 200, 30.0,
                               "no resume")
                graph.procs["probe"].send_signal(signal.SIGINT)
                flight = graph.finish(30.0, require_end=False)
            finally:
                graph.close()
    finally:
        net.delete()
    steps = sorted(flight.arrival)
    for _, spawned in spawns:
        before = [k for k in steps if flight.arrival[k] < spawned]
        after = [k for k in steps if k > before[-1]]
        times.append(flight.arrival[after[0]] - spawned)
    return times


LAYOUT_NAMES = {"alone": "plant alone", "gust": "with the gust node",
                "hosts": "across hosts (3 namespaces)"}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--restarts", type=int, default=5)
    p.add_argument("--layouts", default="alone,gust,hosts")
    p.add_argument("--markdown", action="store_true",
                   help="also print the results as docs/benchmarks.md's tables")
    args = p.parse_args()
    layouts = args.layouts.split(",")
    unknown = set(layouts) - set(LAYOUT_NAMES)
    if unknown or args.restarts < 1:
        p.error(f"--layouts: choose from alone, gust, hosts (got {sorted(unknown)}); "
                "--restarts >= 1")
    load = os.getloadavg()[0]
    print(f"restarted SAS, spawn to the loop's next state ({args.restarts} restarts, "
          f"{GAP_S:g} s after the kill; load average {load:.1f})")
    rows, timelines = [], {}
    with tempfile.TemporaryDirectory() as tmp:
        for layout in layouts:
            if layout == "hosts":
                times, problems = hosts(args.restarts), []
            else:
                times, problems, timelines[layout] = local(layout, args.restarts,
                                                           Path(tmp) / "marks.json")
            pairing_note = "" if layout == "hosts" else (
                "ok" if not problems else "BROKEN: " + problems[0])
            rows.append((layout, times, pairing_note))
            print(f"  {layout:6s} min {min(times):.2f} s  median {statistics.median(times):.2f}"
                  f" s  max {max(times):.2f} s   ({', '.join(f'{t:.2f}' for t in times)})"
                  + (f"; pairing {pairing_note}" if pairing_note else ""), flush=True)
            for name in timelines.get(layout, [{}])[0]:
                ts = [marks[name] for marks in timelines[layout]]
                print(f"         {name:22s} {statistics.median(ts):.3f} s "
                      f"({min(ts):.3f}-{max(ts):.3f})")
    load = max(load, os.getloadavg()[0])
    if args.markdown:
        print("\n| layout | median | range | restarts | pairing |\n|---|---|---|---|---|")
        for layout, times, note in rows:
            print(f"| {LAYOUT_NAMES[layout]} | {statistics.median(times):.2f} s | "
                  f"{min(times):.2f}-{max(times):.2f} s | {len(times)} | "
                  f"{note or 'not checked'} |")
        if timelines:
            names = list(next(iter(timelines.values()))[0])
            print("\n| from the spawn to | " + " | ".join(LAYOUT_NAMES[k] for k in timelines)
                  + " |\n" + "|---" * (len(timelines) + 1) + "|")
            for name in names:
                print(f"| {name} | " + " | ".join(
                    f"{statistics.median(m[name] for m in runs):.2f} s"
                    for runs in timelines.values()) + " |")
        print(f"\n(load average up to {load:.1f} during the run)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
