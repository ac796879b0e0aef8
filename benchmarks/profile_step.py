"""Where a lockstep step's time goes, per node and per process: py-spy on the running graph.

    python benchmarks/profile_step.py [--steps 30000] [--window 6] [--rate 250]
                                      [--layout one|per-node|both]

Runs the bench graph (``fsw-run --nodes plant,sas,injector --design flexible``: flexible plant,
six measurements, the stand-in injector as gust source, lockstep, EventsExecutor) in one
process or one process per node, waits until the loop runs, then samples every process with
py-spy (``pip install py-spy``; it needs ptrace, i.e. root or ``kernel.yama.ptrace_scope =
0``) for ``--window`` s of wall time, at ``--rate`` samples/s, idle threads left out. Each
process's CPU time over the same window (``/proc/PID/stat``) is divided by the steps flown in
it (the plant's steps/s times the window). The main thread's, where the executor runs every
callback, is split by its samples: by node (the callback on the stack: ``PlantNode``,
``SasNode``, ``InjectorNode``; none: the executor's own work, waiting, taking the message and
calling back) and by what the node was doing:

- ``publish``: inside rclpy's ``Publisher.publish`` (rcl, rmw and Fast DDS; in one process
  that includes the delivery to the readers of the same participant);
- ``math``: the sampled plant, the control law, the limits and the departure check (numpy);
- ``intake``: decoding and checking the received bytes (``fsw_plant.contract.intake``);
- ``codec``: encoding the samples and the unit conversions;
- ``rules``: the rest of the protocol objects (stamps, pairing, actions);
- ``timers``: the watchdog timers' graph queries and the 1 Hz diagnostics;
- ``adapter``: the node's own code around them (dispatching actions, counting messages).

The other threads' CPU (Fast DDS's own: receiving from other processes, heartbeats,
discovery) is one row, ``DDS threads``. Prints one table per layout, microseconds of CPU per
step (the per-node layout's processes
run in parallel on two cores, so their sum is more than the step's wall time), and the
steps/s of the run. py-spy slows what it samples a little: compare the shares, not the
absolute figures, with the benchmarks.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
NODES = (("PlantNode.", "plant"), ("SasNode.", "SAS"), ("InjectorNode.", "injector"),
         ("GustNode.", "gust node"))
#: Categories in the order they are tried: the first whose pattern is on the stack wins.
CATEGORIES = (
    ("publish", ("Publisher.publish",)),
    ("math", ("SampledPlant.", "ControlLaw.", "apply_limits", "departure (")),
    ("intake", ("Intake.take", "decode_stamp")),
    ("codec", ("Writer.encode", "encode_clock", "to_si (", "from_si (", "gust_to_si",
               "gust_from_si")),
    ("timers", ("_on_watchdog", "_publish_diagnostics")),
    ("rules", ("Protocol.", "Stepper.", "PlantCore.", "StartGate.", "SourceArbiter.")),
)
COLUMNS = ("publish", "math", "intake", "codec", "rules", "timers", "adapter")
TICKS = os.sysconf("SC_CLK_TCK")


def classify(stack: str) -> tuple[str, str]:
    """(node, category) of one sampled stack (py-spy's raw format, frames outermost first)."""
    node = next((name for pattern, name in NODES if pattern in stack), "executor")
    if node == "executor":
        return node, "adapter"
    category = next((name for name, patterns in CATEGORIES
                     if any(p in stack for p in patterns)), "adapter")
    return node, category


def cpu_seconds(pid: int) -> tuple[float, float]:
    """User + system CPU time of process ``pid`` so far and of its main thread, s."""
    out = []
    for path in (f"/proc/{pid}/stat", f"/proc/{pid}/task/{pid}/stat"):
        fields = Path(path).read_text().rsplit(")", 1)[1].split()
        out.append((int(fields[11]) + int(fields[12])) / TICKS)
    return out[0], out[1]


def children(pid: int) -> list[int]:
    """The child processes of ``pid``."""
    out: list[int] = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        text = (task / "children").read_text().split()
        out += [int(c) for c in text]
    return out


def node_of(pid: int) -> str:
    """The --nodes argument of a fsw-run process."""
    argv = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
    return argv[argv.index(b"--nodes") + 1].decode()


def profile(layout: str, steps: int, window: int, rate: int, py_spy: str,
            markdown: bool = False) -> None:
    argv = [sys.executable, "-m", "fsw_bringup_scripts.run", "--nodes", "plant,sas,injector",
            "--processes", "one" if layout == "one" else "per-node", "--design", "flexible",
            "--duration", str(steps * 0.001)]
    run = subprocess.Popen(argv, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                           text=True)
    lines: list[str] = []
    started = threading.Event()

    def read() -> None:
        for line in run.stdout:
            lines.append(line)
            if "loop started" in line:
                started.set()

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    try:
        if not started.wait(120.0):
            raise SystemExit(f"profile_step: the loop did not start:\n{''.join(lines)}")
        time.sleep(1.0)
        pids = {"one process": run.pid} if layout == "one" else {
            node_of(child): child for child in children(run.pid)}
        with tempfile.TemporaryDirectory() as tmp:
            spies: dict[str, subprocess.Popen] = {}
            before: dict[str, tuple[float, float]] = {}
            for name, pid in pids.items():
                before[name] = cpu_seconds(pid)
                spies[name] = subprocess.Popen(
                    [py_spy, "record", "--threads", "--pid", str(pid), "--rate", str(rate),
                     "--duration", str(window), "--format", "raw", "--output",
                     f"{tmp}/{name}.txt"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            t0 = time.monotonic()
            for spy in spies.values():
                spy.wait(timeout=window + 60.0)
            elapsed = time.monotonic() - t0
            used = {name: tuple(now - then for now, then in zip(cpu_seconds(pid), before[name],
                                                                 strict=True))
                    for name, pid in pids.items()}
            samples = {name: read_samples(Path(f"{tmp}/{name}.txt")) for name in pids}
        run.wait(timeout=steps * 0.01 + 120.0)
    finally:
        if run.poll() is None:
            run.kill()
            run.wait()
    reader.join(timeout=5.0)
    match = re.search(r"\((\d+) steps/s\)", "".join(lines))
    if match is None:
        raise SystemExit(f"profile_step: no steps/s in the output:\n{''.join(lines)}")
    steps_per_s = float(match.group(1))
    print_table(layout, steps_per_s, elapsed, used, samples, markdown)


def read_samples(path: Path) -> Counter:
    """(node, category) -> samples of the main thread (where the executor runs every
    callback), from a py-spy raw file recorded with ``--threads``."""
    counts: Counter = Counter()
    if not path.exists():
        return counts
    for line in path.read_text().splitlines():
        stack, _, n = line.rpartition(" ")
        thread, _, stack = stack.partition(";")
        if thread.endswith("MainThread") and stack:
            counts[classify(stack)] += int(n)
    return counts


def print_table(layout: str, steps_per_s: float, elapsed: float,
                used: dict[str, tuple[float, float]], samples: dict[str, Counter],
                markdown: bool = False) -> None:
    """The main thread's CPU split by its samples, the other threads' (DDS's own: receiving,
    heartbeats, discovery) beside it; as text, or with ``markdown`` as a table for
    docs/benchmarks.md (with the load average)."""
    flown = steps_per_s * elapsed
    rows: list[tuple[str, str, list[float | None], float]] = []
    for process, counts in samples.items():
        total_samples = sum(counts.values()) or 1
        process_cpu, main_cpu = (seconds / flown * 1e6 for seconds in used[process])
        for node in sorted({n for n, _ in counts}, key=lambda n: -sum(
                v for (m, _), v in counts.items() if m == n)):
            row = [counts[(node, c)] / total_samples * main_cpu for c in COLUMNS]
            rows.append((process, node, row, sum(row)))
        rows.append((process, "DDS threads", [None] * len(COLUMNS), process_cpu - main_cpu))
        rows.append((process, "all", [None] * len(COLUMNS), process_cpu))
    title = (f"{'one process' if layout == 'one' else 'one process per node'}: "
             f"{steps_per_s:.0f} steps/s (whole run, py-spy attached for {elapsed:.1f} s; "
             f"load average {os.getloadavg()[0]:.1f}); CPU us per step")
    if markdown:
        print(f"\n{title}\n\n| process | node | " + " | ".join(COLUMNS) + " | total |\n"
              + "|---" * (len(COLUMNS) + 3) + "|")
        for process, node, row, total in rows:
            cells = ["" if v is None else f"{v:.1f}" for v in row]
            strong = "**" if node == "all" else ""
            print(f"| {process} | {node} | " + " | ".join(cells)
                  + f" | {strong}{total:.1f}{strong} |")
        return
    print(f"\n{title}")
    print(f"  {'process':12s} {'node':10s} " + " ".join(f"{c:>8s}" for c in COLUMNS)
          + f" {'total':>8s}")
    for process, node, row, total in rows:
        cells = " ".join(f"{'':>8s}" if v is None else f"{v:8.1f}" for v in row)
        print(f"  {process:12s} {node:10s} {cells} {total:8.1f}")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--steps", type=int, default=30000)
    p.add_argument("--window", type=int, default=6, help="s (whole seconds: py-spy's)")
    p.add_argument("--rate", type=int, default=250)
    p.add_argument("--layout", choices=("one", "per-node", "both"), default="both")
    p.add_argument("--markdown", action="store_true",
                   help="print the tables in markdown (docs/benchmarks.md)")
    args = p.parse_args()
    if args.steps < 1000 or args.window < 1 or args.rate < 1:
        p.error("--steps must be >= 1000, --window >= 1 and --rate >= 1")
    py_spy = shutil.which("py-spy") or str(Path(sys.executable).with_name("py-spy"))
    if not Path(py_spy).exists():
        p.error("py-spy is not installed (pip install py-spy)")
    for layout in (("one", "per-node") if args.layout == "both" else (args.layout,)):
        profile(layout, args.steps, args.window, args.rate, py_spy, args.markdown)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
