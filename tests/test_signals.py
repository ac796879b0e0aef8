"""Every command stops cleanly on SIGINT and SIGTERM, as real processes.

Each case starts a command, waits on its output for a bounded point of its progress (the
plant's "lockstep loop started", a command's first line of work, a blocked read), sends the
signal and checks what docs/running.md (errors and exit codes) says:

- a bounded job (fsw-demo, fsw-envelope, fsw-offdesign, fsw-paper, fsw-fit, fsw-model,
  fsw-bag) exits 128 + the signal's number (130 for SIGINT, 143 for SIGTERM) with one line,
  ``PROG: interrupted by SIG...``, and leaves its outputs as they were: nothing of the
  interrupted run under a final name, no temporary entry left behind;
- fsw-run, which runs until stopped, exits 0; stopped before its --duration it says where in
  one line and its bag is closed, readable and marked partial (``fsw-bag info``);
- no traceback, no WARN/ERROR/FATAL line; the children of a per-node run are gone.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rclpy")

from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from fsw_bringup_scripts.bag_tools import bag_info
from fsw_bringup_scripts.graph_bag import read_samples

ROOT = Path(__file__).resolve().parents[1]
#: Longest wait for the bounded point, and for the exit after the signal, s.
READY_TIMEOUT_S, EXIT_TIMEOUT_S = 120.0, 30.0
#: The plant's log line when step 0 is taken: the graph is flying.
FLYING = r"lockstep loop started"
#: Lines that must never appear.
BAD = re.compile(r"Traceback|KeyboardInterrupt|\[(WARN|ERROR|FATAL)\]")


@dataclass
class Stopped:
    """A process stopped by a signal: exit code, its output, the stderr lines after the signal
    (progress and INFO log lines left out), and the pids of its children before the signal."""

    code: int
    stdout: str
    stderr: str
    after: list[str]
    children: list[int]

    def shown(self) -> str:
        return f"exit {self.code}\nstderr:\n{self.stderr[-3000:]}\nstdout:\n{self.stdout[-1500:]}"


def _children(pid: int) -> list[int]:
    """The pids whose parent is ``pid`` (from /proc)."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                found.append(int(entry.name))
    return found


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def stop_at(argv: list[str], ready: Callable[[list[str], int], bool], signum: int
            ) -> Stopped:
    """Run ``argv`` (this checkout's modules), wait until ``ready(lines, pid)`` holds for the
    lines seen so far on stdout and stderr and the process's pid (asked on every line and every
    0.05 s), send ``signum`` and wait for the exit."""
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})
    seen: list[str] = []
    streams: dict[str, list[str]] = {"out": [], "err": []}
    lock, event = threading.Lock(), threading.Event()

    def pump(stream, name: str) -> None:
        for raw in iter(lambda: stream.readline(), b""):
            for line in re.split(r"[\r\n]", raw.decode(errors="replace")):
                with lock:
                    streams[name].append(line)
                    seen.append(line)
                    if ready(seen, proc.pid):
                        event.set()

    def is_ready() -> bool:
        with lock:
            return event.is_set() or ready(seen, proc.pid)

    pumps = [threading.Thread(target=pump, args=(proc.stdout, "out"), daemon=True),
             threading.Thread(target=pump, args=(proc.stderr, "err"), daemon=True)]
    for t in pumps:
        t.start()
    try:
        deadline = time.monotonic() + READY_TIMEOUT_S
        while not is_ready():
            event.wait(0.05)
            assert proc.poll() is None, (
                f"exited {proc.returncode} before the point:\n" + "\n".join(seen[-40:]))
            assert time.monotonic() < deadline, "\n".join(seen[-40:])
        children = _children(proc.pid)
        with lock:
            before = len(streams["err"])
        proc.send_signal(signum)
        code = proc.wait(timeout=EXIT_TIMEOUT_S)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    for t in pumps:
        t.join(timeout=10)
    after = [line for line in streams["err"][before:]
             if line.strip() and "[INFO]" not in line and not line.startswith("  ")]
    return Stopped(code, "\n".join(streams["out"]), "\n".join(streams["err"]), after, children)


def line_on(pattern: str) -> Callable[[list[str], int], bool]:
    """``ready``: a line matching ``pattern`` has been printed."""
    regex = re.compile(pattern)
    return lambda lines, _pid: any(regex.search(line) for line in lines)


def module(name: str, *args: str) -> list[str]:
    return [sys.executable, "-m", f"fsw_bringup_scripts.{name}", *args]


def assert_interrupted(stopped: Stopped, prog: str, signum: int) -> str:
    """The bounded job's contract: 128 + signum, one line naming the signal, nothing bad."""
    name = signal.Signals(signum).name
    assert stopped.code == 128 + signum, stopped.shown()
    assert not BAD.search(stopped.stderr + stopped.stdout), stopped.shown()
    assert len(stopped.after) == 1, stopped.shown()
    (line,) = stopped.after
    assert line.startswith(f"{prog}: interrupted by {name}"), stopped.shown()
    return line


def assert_left_as_it_was(directory: Path, before: dict[str, bytes]) -> None:
    """``directory`` holds exactly the files it held before, unchanged, and nothing hidden."""
    assert {p.name: p.read_bytes() for p in directory.iterdir()} == before


def test_fsw_demo_sigint_keeps_the_previous_outputs(tmp_path):
    out = tmp_path / "demo"
    out.mkdir()
    (out / "fsw_demo_fig12.png").write_bytes(b"the previous figure")
    stopped = stop_at(module("demo", "--output", str(out)), line_on(FLYING), signal.SIGINT)
    line = assert_interrupted(stopped, "fsw-demo", signal.SIGINT)
    assert f"nothing written to {out} (left as it was)" in line
    assert_left_as_it_was(out, {"fsw_demo_fig12.png": b"the previous figure"})


def test_fsw_envelope_per_node_sigterm_stops_its_children(tmp_path):
    out = tmp_path / "envelope"
    stopped = stop_at(module("envelope", "--processes", "per-node", "--start", "900", "--end",
                             "1300", "--acceleration", "20", "--output", str(out)),
                      line_on(FLYING), signal.SIGTERM)
    line = assert_interrupted(stopped, "fsw-envelope", signal.SIGTERM)
    assert f"nothing written to {out}" in line
    assert not out.exists()  # created by the run, removed with its staging directory
    assert len(stopped.children) == 3  # plant, SAS, gust node (the fixed flight)
    assert not [pid for pid in stopped.children if _alive(pid)]


def test_fsw_offdesign_sigint(tmp_path):
    stopped = stop_at(module("offdesign", "--duration", "30"), line_on(FLYING), signal.SIGINT)
    assert_interrupted(stopped, "fsw-offdesign", signal.SIGINT)


def test_fsw_paper_sigterm_writes_nothing(tmp_path):
    out = tmp_path / "paper"
    out.mkdir()
    (out / "report.md").write_text("the previous report\n")
    # The reproduction's own first progress line: past the imports, computing.
    stopped = stop_at(module("paper_cli", "--output", str(out)),
                      lambda lines, _pid: len([x for x in lines if x.strip()]) >= 2, signal.SIGTERM)
    line = assert_interrupted(stopped, "fsw-paper", signal.SIGTERM)
    assert f"nothing written to {out} (left as it was)" in line
    assert_left_as_it_was(out, {"report.md": b"the previous report\n"})


def test_fsw_fit_sigint_leaves_the_file(tmp_path):
    output = tmp_path / "parameters.json"
    output.write_text("{}\n")
    stopped = stop_at(module("fit_cli", "--output", str(output)), line_on(r"^fitting "),
                      signal.SIGINT)
    line = assert_interrupted(stopped, "fsw-fit", signal.SIGINT)
    assert f"{output} left as it was" in line
    assert_left_as_it_was(tmp_path, {"parameters.json": b"{}\n"})


def test_fsw_model_sigterm_between_tables():
    velocities = [str(v) for v in range(500, 2001)]
    stopped = stop_at(module("model_cli", "eig", "--velocity", *velocities),
                      line_on(r"Open-loop flexible aircraft, 500 ft/s"), signal.SIGTERM)
    assert_interrupted(stopped, "fsw-model", signal.SIGTERM)
    assert "2000 ft/s" not in stopped.stdout


def test_fsw_bag_sigint_while_reading(tmp_path):
    """fsw-bag plot signalled inside its read: once its process holds the bag's storage file
    open (/proc/PID/fd), reading the 200,000 messages of the bag."""
    bag = tmp_path / "bag"
    typestore = get_typestore(Stores.ROS2_JAZZY)
    msgtype = "sensor_msgs/msg/JointState"
    msg = typestore.types[msgtype](
        header=typestore.types["std_msgs/msg/Header"](
            stamp=typestore.types["builtin_interfaces/msg/Time"](sec=0, nanosec=0), frame_id=""),
        name=["alpha"], position=np.array([0.01]), velocity=np.zeros(0), effort=np.zeros(0))
    raw = typestore.serialize_cdr(msg, msgtype)
    writer = Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    connection = writer.add_connection("/fsw/state", msgtype, typestore=typestore)
    for k in range(200_000):
        writer.write(connection, k * 1_000_000, raw)
    writer.close()

    def reading(_lines: list[str], pid: int) -> bool:
        fds = Path(f"/proc/{pid}/fd")
        try:
            return any(os.readlink(fd).endswith(".mcap") for fd in fds.iterdir())
        except OSError:  # a descriptor closed while listed
            return False

    png = tmp_path / "alpha.png"
    stopped = stop_at(module("bag_tools", "plot", str(bag), "--topic", "/fsw/state", "--field",
                             "alpha", "--output", str(png)), reading, signal.SIGINT)
    assert_interrupted(stopped, "fsw-bag", signal.SIGINT)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bag"]  # no figure, no temporary


def test_fsw_run_sigint_marks_its_bag_partial(tmp_path):
    bag = tmp_path / "run"
    stopped = stop_at(module("run", "--nodes", "plant,sas,gust", "--design", "flexible",
                             "--duration", "30", "--bag", str(bag)),
                      line_on(FLYING), signal.SIGINT)
    assert stopped.code == 0, stopped.shown()
    assert not BAD.search(stopped.stderr + stopped.stdout), stopped.shown()
    assert len(stopped.after) == 1, stopped.shown()
    match = re.fullmatch(r"fsw-run: stopped at t = (\S+) s of --duration 30 s \((\d+) steps\); "
                         rf"the bag {re.escape(str(bag))} is marked partial", stopped.after[0])
    assert match, stopped.shown()
    info = bag_info(bag)  # closed and readable
    assert info.partial.startswith(f"stopped at t = {match[1]} s of --duration 30 s")
    # Every state from step 0 on, in order, up to the plant's last: k + 1 of them, or k when
    # the recorder's drain (runtime.DRAIN_LIMIT_S after the signal, the graph flying on
    # meanwhile) ended with the last one still on its way.
    stamps = read_samples(bag).stamps["/fsw/state"]
    k = int(match[2])
    assert k + 1 - len(stamps) in (0, 1), (k, len(stamps))
    assert np.array_equal(stamps, np.arange(len(stamps)) * 1_000_000)


def test_fsw_run_per_node_sigterm_stops_every_child():
    stopped = stop_at(module("run", "--nodes", "plant,sas,gust", "--processes", "per-node",
                             "--design", "flexible", "--duration", "30"),
                      line_on(FLYING), signal.SIGTERM)
    assert stopped.code == 0, stopped.shown()
    assert not BAD.search(stopped.stderr + stopped.stdout), stopped.shown()
    assert len(stopped.after) == 1 and re.fullmatch(
        r"fsw-run: stopped at t = \S+ s of --duration 30 s \(\d+ steps\)", stopped.after[0]), (
        stopped.shown())
    assert len(stopped.children) == 3
    assert not [pid for pid in stopped.children if _alive(pid)]
