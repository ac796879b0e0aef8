"""The node executables on PATH as console scripts (pyproject [project.scripts]), beside the
ament-index executables that ``ros2 run`` finds (tests/test_ament_index.py).

Each console script answers ``--help`` (the ament executable's text under its own name) and a
bad argument (exit 2, one line naming it); the four, each its own process with its defaults,
fly the design point in lockstep: the states equal the offline sampled loop under the gust
node's default stick sequence, the plant exits 0 at its duration and the others within 2 s of
SIGTERM.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from references import STICK
from ros_helpers import child_processes, spin_until, stamp_ns
from sensor_msgs.msg import JointState
from test_ament_index import resolve_executable

from fsw_gust.stick import stick_noise
from fsw_plant.contract.units import from_si
from fsw_sas.designs import design_law
from fsw_sas.offline import sampled_loop

#: Console script -> (ament package, ament executable, a bad -p NAME:=VALUE and its name).
SCRIPTS = {
    "fsw-plant-node": ("fsw_plant", "plant_node", "velocity_ft_s:=50"),
    "fsw-sas-node": ("fsw_sas", "sas_node", "feedback:=magic"),
    "fsw-gust-node": ("fsw_gust", "gust_node", "gust_type:=hurricane"),
    "fsw-gain-scheduler": ("fsw_sas", "gain_scheduler", "rho:=0"),
}
#: The console scripts sit beside the interpreter of the installation (its bin/).
BIN = Path(sys.executable).parent
DT_NS, STEPS = 1_000_000, 1000
QOS = QoSProfile(depth=STEPS + 100, reliability=ReliabilityPolicy.RELIABLE)


def script(name: str) -> str:
    path = BIN / name
    assert path.is_file(), f"{name} is not installed in {BIN} (pip install .)"
    return str(path)


def run(argv: list[str]) -> subprocess.CompletedProcess:
    return subprocess.run(argv, capture_output=True, text=True, timeout=60)


def bad_argv(name: str, bad: str) -> list[str]:
    """A bad parameter value or an unknown option for console script ``name``."""
    return ["--ros-args", "-p", SCRIPTS[name][2]] if bad == "parameter" else ["--bogus"]


@pytest.fixture(scope="module")
def answers() -> dict[tuple[str, str], subprocess.CompletedProcess]:
    """Every script's answer to --help (and the ament executable's) and to the bad arguments,
    the processes run four at a time (each is mostly a Python start)."""
    argvs = {}
    for name, (package, executable, _) in SCRIPTS.items():
        argvs[(name, "help")] = [script(name), "--help"]
        argvs[(name, "ament help")] = [str(resolve_executable(package, executable)), "--help"]
        for bad in ("parameter", "option"):
            argvs[(name, bad)] = [script(name), *bad_argv(name, bad)]
    with ThreadPoolExecutor(4) as pool:
        return dict(zip(argvs, pool.map(run, argvs.values()), strict=True))


@pytest.mark.parametrize("name", SCRIPTS)
def test_console_script_answers_help_like_the_ament_executable(name, answers):
    ours, ament = answers[(name, "help")], answers[(name, "ament help")]
    assert ours.returncode == 0 and ament.returncode == 0, ours.stderr + ament.stderr
    assert ours.stdout.startswith(f"usage: {name} [--ros-args")
    assert ours.stdout == ament.stdout.replace(SCRIPTS[name][1], name, 1)


@pytest.mark.parametrize("name", SCRIPTS)
@pytest.mark.parametrize("bad", ["parameter", "option"])
def test_console_script_refuses_a_bad_argument_in_one_line(name, bad, answers):
    done = answers[(name, bad)]
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert done.returncode == 2, done.stderr
    assert len(lines) == 1 and "Traceback" not in done.stderr + done.stdout, done.stderr
    assert lines[0].startswith(f"{name}: error:")
    assert bad_argv(name, bad)[-1].split(":=")[0] in lines[0]


def test_the_four_console_scripts_fly_the_design_point(ros_context):
    probe = Node("console_probe", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(probe)
    states: dict[int, np.ndarray] = {}
    sas_commands: list[int] = []
    probe.create_subscription(
        JointState, "/fsw/state",
        lambda msg: states.setdefault(stamp_ns(msg), from_si(msg.name, msg.position)), QOS)
    probe.create_subscription(DiagnosticArray, "/diagnostics", lambda msg: sas_commands.extend(
        int(kv.value) for s in msg.status if s.hardware_id == "fsw_sas"
        for kv in s.values if kv.key == "command_publishers"), 100)
    with child_processes() as start:
        try:
            peers = {name: start([script(name)]) for name in SCRIPTS if name != "fsw-plant-node"}

            def peers_up() -> bool:
                services = {name for name, _ in probe.get_service_names_and_types()}
                return ("/fsw_gain_scheduler/reload" in services
                        and probe.count_subscribers("/fsw/state") >= 2
                        and probe.count_publishers("/fsw/surfaces") >= 1
                        and probe.count_publishers("/fsw/gust") >= 1
                        and bool(sas_commands) and sas_commands[-1] >= 1)

            assert spin_until(executor, peers_up, 60.0), "the peers did not come up"
            # The plant waits for both /fsw/state observers (the gust node and this probe).
            plant = start([script("fsw-plant-node"), "--ros-args", "-p",
                           f"duration:={STEPS * DT_NS * 1e-9}", "-p", "min_state_subscribers:=2"])
            assert spin_until(executor, lambda: plant.poll() is not None, 60.0), "no finish"
            assert plant.returncode == 0, plant.communicate()[1][-2000:]
            assert spin_until(executor, lambda: len(states) == STEPS + 1, 5.0), len(states)
            sent = time.monotonic()
            for proc in peers.values():
                proc.send_signal(signal.SIGTERM)
            for name, proc in peers.items():
                while proc.poll() is None and time.monotonic() < sent + 2.0:
                    executor.spin_once(timeout_sec=0.01)
                assert proc.poll() == 0, (name, proc.poll())
        finally:
            executor.shutdown(timeout_sec=1.0)
            probe.destroy_node()
    k = np.array(sorted(states)) // DT_NS
    assert np.array_equal(k, np.arange(STEPS + 1))
    x = np.array([states[t] for t in sorted(states)])
    ref = sampled_loop(1000.0, True, design_law(1000.0), 0.001, STEPS,
                       theta_c=stick_noise(STEPS, 0.001, **STICK, seed=1))
    assert np.std(x[:, 3]) > 1e-3  # the stick noise moves q
    assert np.max(np.abs(x - ref.x)) / np.max(np.abs(ref.x)) < 1e-9
