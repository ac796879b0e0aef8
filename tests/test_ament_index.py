"""The ament index resolves every executable as ``ros2 run`` does, and gust_node really runs.

Resolution follows ros2run: the package prefix from ``ament_index_python.get_package_prefix``
(the marker ``share/ament_index/resource_index/packages/<pkg>`` on AMENT_PREFIX_PATH), then
the executable files under ``<prefix>/lib/<pkg>`` whose name is the executable's, exactly one.
"""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

import pytest

pytest.importorskip("rclpy")

from ament_index_python.packages import get_package_prefix, get_package_share_directory
from geometry_msgs.msg import TwistStamped, Vector3Stamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from ros_helpers import stamp_ns, until_answered
from sensor_msgs.msg import JointState

EXECUTABLES = [
    ("fsw_plant", "plant_node"),
    ("fsw_sas", "sas_node"),
    ("fsw_sas", "gain_scheduler"),
    ("fsw_gust", "gust_node"),
]
QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)


def resolve_executable(package: str, executable: str) -> Path:
    """The one executable file named ``executable`` under ``<prefix>/lib/<package>``."""
    base = Path(get_package_prefix(package)) / "lib" / package
    matches = [
        Path(root) / name
        for root, dirs, files in os.walk(base)
        for name in files
        if name == executable and os.access(Path(root) / name, os.X_OK)
        and not any(part.startswith(".") for part in Path(root).relative_to(base).parts)
    ]
    assert len(matches) == 1, f"{package} {executable}: found {matches}"
    return matches[0]


@pytest.mark.parametrize(("package", "executable"), EXECUTABLES)
def test_executable_resolves_like_ros2_run(package: str, executable: str):
    path = resolve_executable(package, executable)
    assert path.is_file() and os.access(path, os.X_OK)
    assert path.stat().st_mode & 0o111 == 0o111
    assert path.read_text().startswith("#!/bin/sh\n")
    share = Path(get_package_share_directory(package))
    assert f"<name>{package}</name>" in (share / "package.xml").read_text()


def wait_until(executor: SingleThreadedExecutor, predicate, timeout: float) -> bool:
    """Spin ``executor`` until ``predicate()`` holds or ``timeout`` s pass; returns predicate()."""
    deadline = time.monotonic() + timeout
    while not predicate() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    return predicate()


@pytest.fixture
def gust_process():
    """Start ``lib/fsw_gust/gust_node`` with --ros-args; killed in the finalizer if still alive."""
    processes: list[subprocess.Popen] = []

    def start(*params: str) -> subprocess.Popen:
        argv = [str(resolve_executable("fsw_gust", "gust_node")), "--ros-args"]
        for p in params:
            argv += ["-p", p]
        proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        processes.append(proc)
        return proc

    yield start
    for proc in processes:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=5)


@pytest.mark.serial
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_gust_node_runs_publishes_and_exits_cleanly(ros_context, gust_process, signum):
    proc = gust_process("gust_type:=sharp", "gust_amplitude:=3.0", "pulse_width:=0.02",
                        "command_type:=step", "command_amplitude:=0.05", "command_start:=0.01",
                        "stick_noise:=false", "dt:=0.01")   # the 10 ms stamps sent below
    node = Node("probe", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    gusts: list[Vector3Stamped] = []
    commands: list[TwistStamped] = []
    node.create_subscription(Vector3Stamped, "/fsw/gust", gusts.append, QOS)
    node.create_subscription(TwistStamped, "/fsw/pitch_rate_command", commands.append, QOS)
    state_pub = node.create_publisher(JointState, "/fsw/state", QOS)
    try:
        assert wait_until(
            executor,
            lambda: state_pub.get_subscription_count() > 0
            and node.count_publishers("/fsw/gust") > 0
            and node.count_publishers("/fsw/pitch_rate_command") > 0,
            20.0,
        ), "gust_node did not come up"
        # State 0 until it is answered: the node's writers have then matched the probe's
        # readers too; answers to repeats of state 0 (the same numbers) come first.
        sent = until_answered(executor, lambda: state_pub.publish(JointState()),
                              lambda: bool(gusts) and bool(commands), 20.0)
        assert sent, "gust_node never answered the state at t = 0"
        for k in range(1, 4):
            msg = JointState()
            msg.header.stamp.nanosec = k * 10_000_000
            state_pub.publish(msg)
        assert wait_until(executor, lambda: [stamp_ns(m) for m in gusts[-1:] + commands[-1:]]
                          == [30_000_000] * 2, 10.0)
        repeats = len(gusts) - 3
        assert 1 <= repeats <= sent and len(commands) == len(gusts)
        assert [m.vector.z for m in gusts] == [3.0] * repeats + [3.0, 0.0, 0.0]
        assert [m.twist.angular.y for m in commands] == [0.0] * repeats + [0.05, 0.05, 0.05]
        assert [stamp_ns(m) for m in gusts] == [0] * repeats + [10_000_000, 20_000_000,
                                                              30_000_000]
        assert proc.poll() is None
        sent = time.monotonic()
        proc.send_signal(signum)
        rc = proc.wait(timeout=5)
        elapsed = time.monotonic() - sent
        _, stderr = proc.communicate(timeout=5)
        assert rc == 0, stderr
        assert elapsed < 2.0
        assert "Traceback" not in stderr
    finally:
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()


@pytest.mark.parametrize(
    ("param", "message"),
    [("gust_type:=bogus", "gust_type must be one of"), ("dt:=5.0", "dt")],
)
def test_gust_node_bad_parameter_exits_with_one_line_error(gust_process, param, message):
    proc = gust_process(param)
    _, stderr = proc.communicate(timeout=30)
    assert proc.returncode == 2
    assert message in stderr
    assert "Traceback" not in stderr
