"""The plant, SAS and scheduler executables exit with code 0 within 2 s of SIGINT or SIGTERM
while the plant and the SAS run the lockstep loop at full rate; the exit time of each is
measured from its signal and printed."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

pytest.importorskip("rclpy")

from ament_index_python.packages import get_package_prefix
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from ros_helpers import SIGNALS, child_processes

from fsw_bringup_scripts.graph import Probe

PROGRAMS = {"plant_node": "fsw_plant", "sas_node": "fsw_sas", "gain_scheduler": "fsw_sas"}


def _executable(name: str) -> str:
    package = PROGRAMS[name]
    return str(Path(get_package_prefix(package)) / "lib" / package / name)


@pytest.mark.serial
@pytest.mark.parametrize("signum", SIGNALS, ids=lambda s: s.name)
def test_nodes_exit_within_two_seconds_under_load(ros_context, signum, capsys):
    probe = Probe(ros_context)
    watcher = Node("exit_watcher", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(probe)
    executor.add_node(watcher)
    times: dict[str, tuple[int | None, float]] = {}
    with child_processes() as start:
        try:
            procs = {name: start([_executable(name)]) for name in PROGRAMS}
            names = {"fsw_plant", "fsw_sas", "fsw_gain_scheduler"}
            deadline = time.monotonic() + 60.0
            while (not names <= set(watcher.get_node_names()) or len(probe.states) < 500) and (
                    time.monotonic() < deadline):
                executor.spin_once(timeout_sec=0.01)
            assert len(probe.states) >= 500, "the lockstep loop is not running"
            running = len(probe.states)
            for proc in procs.values():
                assert proc.poll() is None
            sent = {}
            for name, proc in procs.items():
                proc.send_signal(signum)
                sent[name] = time.monotonic()
            while any(p.poll() is None for p in procs.values()) and (
                    time.monotonic() - min(sent.values()) < 5.0):
                executor.spin_once(timeout_sec=0.001)
                for name, proc in procs.items():
                    if name not in times and proc.poll() is not None:
                        times[name] = (proc.returncode, time.monotonic() - sent[name])
            errors = {name: proc.communicate(timeout=5)[1] for name, proc in procs.items()}
        finally:
            executor.shutdown(timeout_sec=1.0)
            watcher.destroy_node()
            probe.destroy_node()
    with capsys.disabled():
        print(f"\n{signum.name} with the loop at step {running}: " + ", ".join(
            f"{name} exit {rc} after {t * 1e3:.0f} ms" for name, (rc, t) in times.items()))
    for name in PROGRAMS:
        assert name in times, f"{name} still running 5 s after {signum.name}"
        rc, elapsed = times[name]
        assert rc == 0, (name, errors[name])
        assert elapsed < 2.0, name
        assert "Traceback" not in errors[name]
