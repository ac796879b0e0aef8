"""The four executables' bring-up, many times in a row, beside a busy process: 0 failures?

    python benchmarks/stress_bringup.py [--runs 30] [--steps 1500] [--order random|plant-last]

Each run starts ``plant_node``, ``sas_node``, ``gain_scheduler`` and ``gust_node`` (resolved
through the ament index, each with its defaults, each in its own process) in the given order
(``random``: a fresh random order per run; ``plant-last``: the other three, then the plant),
beside one Python process spinning at 100 % for the whole stress. A probe in this process
records /fsw/state and the nodes' logs are read. A run passes when

- the probe receives ``--steps`` states with increasing stamps k dt and they equal the offline
  sampled loop driven by the gust node's default stick sequence to 1e-9 (relative to their
  range): lockstep is reproducible under load, whatever the start order;
- no process logged a WARN or an ERROR (a normal bring-up is quiet);
- every process exits with 0 within 2 s of SIGINT.

Prints one line per run (with the time from the last process's spawn to the probe's first
state: that process's Python start, discovery and the plant's start gate) and the summary
(that time's median and range); exit code 1 if any run failed. With ``STRESS_LOGS=1``
in the environment a failed run's line carries every process's whole log.
"""

from __future__ import annotations

import argparse
import itertools
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)

from ament_index_python.packages import get_package_prefix  # noqa: E402
from rclpy.node import Node  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from fsw_gust.stick import stick_noise  # noqa: E402
from fsw_plant.contract import topics  # noqa: E402
from fsw_plant.contract.runtime import init_context, make_executor  # noqa: E402
from fsw_plant.contract.units import from_si  # noqa: E402
from fsw_plant.paper import STICK_VARIANCE  # noqa: E402
from fsw_plant.parameters import load_parameters  # noqa: E402
from fsw_sas.designs import design_law  # noqa: E402
from fsw_sas.offline import sampled_loop  # noqa: E402

EXECUTABLES = {"plant_node": "fsw_plant", "sas_node": "fsw_sas", "gain_scheduler": "fsw_sas",
               "gust_node": "fsw_gust"}
DT = 0.001
DT_NS = 1_000_000


def executable(name: str) -> str:
    return str(Path(get_package_prefix(EXECUTABLES[name])) / "lib" / EXECUTABLES[name] / name)


def one_run(order: list[str], steps: int, reference: np.ndarray, run_id: int) -> tuple[bool, str]:
    """One bring-up; (passed, what happened)."""
    os.environ["ROS_DOMAIN_ID"] = str(100 + run_id % 100)
    context = init_context()
    probe = Node("stress_probe", context=context)
    executor = make_executor("single", context)
    executor.add_node(probe)
    states: dict[int, np.ndarray] = {}
    order_seen: list[int] = []
    first_state: list[float] = []

    def on_state(msg: JointState) -> None:
        t = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        states.setdefault(t, from_si(msg.name, msg.position))
        order_seen.append(t)
        if not first_state:
            first_state.append(time.monotonic())

    probe.create_subscription(JointState, topics.STATE, on_state, topics.DATA_QOS)
    procs: dict[str, subprocess.Popen] = {}
    logs: dict[str, str] = {}
    try:
        for name in order:
            procs[name] = subprocess.Popen([executable(name)], stdout=subprocess.PIPE,
                                           stderr=subprocess.PIPE, text=True)
            last_spawn = time.monotonic()
            deadline = time.monotonic() + 0.3
            while time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.02)
        deadline = time.monotonic() + 60.0
        while len(states) < steps and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.02)
        sent = time.monotonic()
        for proc in procs.values():
            proc.send_signal(signal.SIGINT)
        slow = []
        for name, proc in procs.items():
            try:
                proc.wait(timeout=max(0.0, sent + 2.0 - time.monotonic()) + 0.05)
            except subprocess.TimeoutExpired:
                try:
                    proc.wait(timeout=8.0)
                    slow.append(f"{name} exited {time.monotonic() - sent:.1f} s after SIGINT")
                except subprocess.TimeoutExpired:
                    slow.append(f"{name} did not exit within 10 s")
    finally:
        for name, proc in procs.items():
            if proc.poll() is None:
                proc.kill()
            out, err = proc.communicate(timeout=10)
            logs[name] = out + err
        executor.shutdown(timeout_sec=1.0)
        probe.destroy_node()
        context.try_shutdown()
    problems = []
    if len(states) < steps:
        problems.append(f"only {len(states)} states")
    distinct = [t for i, t in enumerate(order_seen) if i == 0 or t != order_seen[i - 1]]
    if any(b <= a for a, b in itertools.pairwise(distinct)):
        problems.append("stamps not increasing")
    received = np.array(sorted(states)[:steps], dtype=np.int64) // DT_NS
    missing = sorted(set(range(len(received))) - set(received.tolist()))
    if missing:
        problems.append(f"the probe missed {len(missing)} of the first {len(received)} states "
                        f"(first missing: step {missing[0]})")
    elif len(states) >= steps:
        k = received
        x = np.array([states[t] for t in sorted(states)[:steps]])
        error = np.max(np.abs(x - reference[k])) / np.max(np.abs(reference))
        if not error < 1e-9:
            problems.append(f"differs from the offline loop by {error:.2e}")
    noisy = [f"{name}: {line.strip()[:160]}" for name, text in logs.items()
             for line in text.splitlines() if "[WARN]" in line or "[ERROR]" in line]
    problems += noisy[:3]
    if problems and os.environ.get("STRESS_LOGS"):
        problems += [f"\n--- {name}:\n{text}" for name, text in logs.items()]
    problems += [f"{what} (bound 2 s)" for what in slow]
    problems += [f"{name} exited {procs[name].returncode}" for name in procs
                 if procs[name].returncode not in (0, None)]
    start = (f"step 0 {first_state[0] - last_spawn:.2f} s after the last spawn; "
             if first_state else "")
    return not problems, start + ("; ".join(problems) or "ok")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=30)
    parser.add_argument("--steps", type=int, default=1500)
    parser.add_argument("--order", choices=("random", "plant-last"), default="random")
    parser.add_argument("--seed", type=int, default=0, help="of the random start orders")
    args = parser.parse_args()
    if args.runs < 1 or args.steps < 10:
        parser.error("--runs must be >= 1 and --steps >= 10")
    n = args.steps + 10
    stick = stick_noise(n, DT, variance=STICK_VARIANCE,
                        tau=load_parameters().stick_time_constant, seed=1)
    reference = sampled_loop(1000.0, True, design_law(1000.0), DT, n, theta_c=stick).x
    busy = subprocess.Popen([sys.executable, "-c", "import time\nt = time.monotonic() + "
                             f"{args.runs * 30}\nwhile time.monotonic() < t: pass"])
    rng = random.Random(args.seed)
    failures = 0
    starts: list[float] = []
    try:
        for run in range(1, args.runs + 1):
            order = list(EXECUTABLES)
            if args.order == "random":
                rng.shuffle(order)
            else:
                order = [*order[1:], order[0]]
            started = time.monotonic()
            passed, what = one_run(order, args.steps, reference, run)
            if what.startswith("step 0 "):
                starts.append(float(what.split()[2]))
            failures += not passed
            took = time.monotonic() - started
            print(f"run {run:3d}  {'pass' if passed else 'FAIL'}  {took:5.1f} s  order "
                  f"{','.join(order)}  {what}", flush=True)
    finally:
        busy.kill()
        busy.wait()
    print(f"\n{args.runs} bring-ups beside a busy process ({args.order} order): "
          f"{failures} failures")
    if starts:
        print(f"step 0 after the last spawn: median {np.median(starts):.2f} s, "
              f"{min(starts):.2f}-{max(starts):.2f} s")
    return 1 if failures else 0


if __name__ == "__main__":
    raise SystemExit(main())
