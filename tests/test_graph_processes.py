"""One process per node (subprocesses over real DDS): same response as the offline loop, and
every node process exits 0 on SIGINT and SIGTERM."""

from __future__ import annotations

import signal
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("rclpy")

from rclpy.node import Node
from ros_helpers import spin_until, wait_for

from fsw_bringup_scripts.graph import Probe
from fsw_plant.contract.runtime import make_executor
from fsw_sas.designs import design_law
from fsw_sas.offline import sampled_loop

DURATION = 1.0
GRAPH = "plant,sas,injector"


def _start(node: str, *extra: str, graph: str = GRAPH) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "fsw_bringup_scripts.run", "--nodes", node, "--graph", graph,
         "--design", "flexible", "--gust-pulse", "8.73", "--duration", str(DURATION), *extra],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def test_per_process_graph_matches_offline(ros_context, children, capfd):
    probe = Probe(ros_context)
    executor = make_executor("single", ros_context)
    executor.add_node(probe)
    try:
        children.append(_start("sas"))
        children.append(_start("injector"))
        assert spin_until(executor, lambda: probe.count_publishers("/fsw/surfaces") > 0
                          and probe.count_publishers("/fsw/gust") > 0, 30.0, 0.05), "timed out"
        # The plant waits for both /fsw/state subscribers (injector and this probe) before
        # step 0, so the probe misses nothing even when discovery is slow on a busy machine.
        children.append(_start("plant", "--state-subscribers", "2"))
        n = round(DURATION / 0.001)
        assert spin_until(executor, lambda: n * 1_000_000 in probe.states, 60.0, 0.05), (
            "timed out")
        assert spin_until(executor, lambda: children[-1].poll() is not None, 10.0, 0.05), (
            "timed out")
        assert children[-1].returncode == 0
    finally:
        executor.shutdown(timeout_sec=2.0)
        probe.destroy_node()
    k = np.array(sorted(probe.states)) // 1_000_000
    assert np.array_equal(k, np.arange(n + 1)), f"the probe received {len(k)} of {n + 1} states"
    x = np.array([probe.states[i * 1_000_000] for i in k])
    gust = np.zeros(n)
    gust[0] = 8.73
    gains = design_law(1000.0, flexible=True)
    ref = sampled_loop(1000.0, True, gains, 0.001, n, gust_ft_s=gust)
    error = np.max(np.abs(x - ref.x[k])) / np.max(np.abs(ref.x))
    with capfd.disabled():
        print(f"\none process per node: graph vs offline sampled loop, max relative error "
              f"x {error:.1e}")
    assert error < 1e-9
    for proc in children[:2]:
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=10) == 0


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
@pytest.mark.parametrize("executor", ["events", "single"])
def test_node_processes_exit_cleanly(ros_context, children, signum, executor):
    for node in ("plant", "sas", "scheduler"):
        children.append(_start(node, "--executor", executor, graph=f"{GRAPH},scheduler"))
    # Signal once every node is up (a signal during the imports ends a process by default):
    # a process installs its handlers before it creates its node, so a node in the graph is
    # one whose process stops cleanly on a signal.
    watcher = Node("test_watcher", context=ros_context)
    names = {"fsw_plant", "fsw_sas", "fsw_gain_scheduler"}
    try:
        assert wait_for(lambda: names <= set(watcher.get_node_names()), 60.0), (
            watcher.get_node_names())
    finally:
        watcher.destroy_node()
    for proc in children:
        assert proc.poll() is None, proc.communicate()[0]
        proc.send_signal(signum)
    for proc in children:
        assert proc.wait(timeout=10) == 0
