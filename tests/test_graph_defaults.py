"""The four executables, each in its own process with no arguments, fly the design point.

Resolved through the ament index as ros2run does (``get_package_prefix`` + lib/<pkg>/<exe>).
With their defaults: the plant (1000 ft/s, flexible, lockstep, dt = 1 ms, /clock), the SAS
(the rigid design-point gains through u0, n_z, theta, q), the scheduler (idle until a reload)
and the gust node, whose default is the pilot's stick noise (seed 0, V = 0.061 (rad/s)^2,
tau_n = 0.2 s, dt = 1 ms): without it the state would stay at trim. The states received
must carry increasing stamps k dt, move, and equal the offline sampled loop driven by the
same stick sequence; every process must exit 0 within 2 s of SIGINT. No node's
``/diagnostics`` may carry a standing WARN at this normal start (the gust node says WARN
"waiting for /fsw/state" until the plant, started last, publishes): once a node has said OK
it never says WARN, and its last report is OK. The SAS's limits are off, so the stick noise's
commands beyond the 60 deg/s rate limit (about half of them at 1 kHz) are a statistic
(``saturated_commands``, ``saturated_share``), not a warning.
"""

from __future__ import annotations

import itertools
import signal
import time

import numpy as np
import pytest

pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from references import STICK
from ros_helpers import child_processes, spin_until, stamp_ns
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from test_ament_index import EXECUTABLES, resolve_executable

from fsw_gust.stick import stick_noise
from fsw_plant.contract.units import from_si
from fsw_sas.designs import design_law
from fsw_sas.offline import sampled_loop

DT_NS = 1_000_000
STEPS = 1500
QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


def test_default_executables_fly_the_closed_loop(ros_context):
    probe = Node("defaults_probe", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(probe)
    states: dict[int, np.ndarray] = {}
    order: list[int] = []
    clocks: list[int] = []
    plant_diagnostics: list[dict[str, str]] = []

    resent: list[tuple[int, np.ndarray]] = []

    def on_state(msg: JointState) -> None:
        t = stamp_ns(msg)
        values = from_si(msg.name, msg.position)
        if t in states:
            resent.append((t, values))
        else:
            states[t] = values
        order.append(t)

    sas_diagnostics: list[dict[str, str]] = []
    last_status: dict[str, str] = {}
    warnings: list[str] = []
    said_ok: set[str] = set()
    levels: dict[str, int] = {}

    def on_diagnostics(msg: DiagnosticArray) -> None:
        for s in msg.status:
            if s.level == DiagnosticStatus.WARN and s.hardware_id in said_ok:
                warnings.append(f"{s.hardware_id}: {s.message}")
            if s.level == DiagnosticStatus.OK:
                said_ok.add(s.hardware_id)
            levels[s.hardware_id] = s.level
        plant_diagnostics.extend({kv.key: kv.value for kv in s.values}
                                 for s in msg.status if s.hardware_id == "fsw_plant")
        sas_diagnostics.extend({kv.key: kv.value for kv in s.values}
                               for s in msg.status if s.hardware_id == "fsw_sas")
        last_status.update({s.hardware_id: f"{s.message} {[(kv.key, kv.value) for kv in s.values]}"
                            for s in msg.status})

    probe.create_subscription(JointState, "/fsw/state", on_state, QOS)
    probe.create_subscription(
        Clock, "/clock", lambda m: clocks.append(m.clock.sec * 10**9 + m.clock.nanosec), QOS)
    probe.create_subscription(DiagnosticArray, "/diagnostics", on_diagnostics, 100)
    with child_processes() as start:
        try:
            procs = {exe: start([str(resolve_executable(pkg, exe))])
                     for pkg, exe in EXECUTABLES if exe != "plant_node"}
            # The plant last, once its peers are up: the scheduler has synthesized its
            # schedule (its service exists) and the peers' endpoints are discovered.
            def peers_up() -> bool:
                services = {name for name, _ in probe.get_service_names_and_types()}
                return ("/fsw_gain_scheduler/reload" in services
                        and probe.count_subscribers("/fsw/state") >= 2
                        and probe.count_subscribers("/fsw/measurements") >= 1
                        and probe.count_publishers("/fsw/surfaces") >= 1
                        and probe.count_publishers("/fsw/gust") >= 1
                        and probe.count_publishers("/fsw/pitch_rate_command") >= 1
                        # The SAS itself is matched to the gust node's commands: discovery is
                        # per pair of processes, so the probe seeing both says nothing of it.
                        and bool(sas_diagnostics)
                        and int(sas_diagnostics[-1]["command_publishers"]) >= 1)

            assert spin_until(executor, peers_up, 30.0)
            spin_until(executor, lambda: False, 0.5)
            procs["plant_node"] = start([str(resolve_executable("fsw_plant", "plant_node"))])
            assert spin_until(executor, lambda: len(order) >= STEPS, 30.0), len(order)
            assert spin_until(executor, lambda: bool(plant_diagnostics), 3.0)
            reports = len(sas_diagnostics)   # a report of the SAS after the start
            assert spin_until(executor, lambda: len(sas_diagnostics) > reports + 1, 3.0)
            for proc in procs.values():
                assert proc.poll() is None
            sent = time.monotonic()
            for proc in procs.values():
                proc.send_signal(signal.SIGINT)
            for exe, proc in procs.items():
                remaining = max(0.0, sent + 2.0 - time.monotonic())
                while proc.poll() is None and time.monotonic() < sent + 2.0:
                    executor.spin_once(timeout_sec=min(0.01, remaining))
                assert proc.poll() == 0, (exe, proc.poll(), time.monotonic() - sent)
        finally:
            executor.shutdown(timeout_sec=1.0)
            probe.destroy_node()

    # A step the plant re-sent after a lockstep timeout (protocol step 6; seen at step 0 when
    # a peer's endpoints match late on a loaded machine) arrives twice, consecutively, with
    # the same values; apart from that the stamps increase.
    distinct = [t for i, t in enumerate(order) if i == 0 or t != order[i - 1]]
    assert all(b > a for a, b in itertools.pairwise(distinct)), "stamps not increasing"
    for t, values in resent:
        assert np.array_equal(values, states[t])
    assert len(resent) == len(order) - len(distinct)
    assert int(plant_diagnostics[-1]["lockstep_timeouts"]) >= len(resent)
    assert not warnings, warnings
    assert set(levels) >= {"fsw_plant", "fsw_sas", "fsw_gust", "fsw_gain_scheduler"}
    assert all(level == DiagnosticStatus.OK for level in levels.values()), last_status
    assert int(sas_diagnostics[-1]["saturated_commands"]) > 0   # counted, not warned
    print(f"SAS: {sas_diagnostics[-1]['saturated_commands']} saturated commands of "
          f"{sas_diagnostics[-1]['answered']} (share {sas_diagnostics[-1]['saturated_share']}), "
          "no WARN")
    print(f"{len(order)} states, {len(resent)} re-sent after a lockstep timeout, plant "
          f"lockstep_timeouts {plant_diagnostics[-1]['lockstep_timeouts']}")
    assert all(t % DT_NS == 0 for t in distinct)
    assert clocks and all(b >= a for a, b in itertools.pairwise(clocks))
    assert len(clocks) - len(set(clocks)) <= len(resent)
    order = distinct
    k = np.array(order) // DT_NS
    x = np.array([states[t] for t in order])
    q = x[:, 3]
    assert np.std(q) > 1e-3 and len(np.unique(q)) > len(q) // 2, (
        f"the state does not move; last diagnostics: {last_status}")
    # The design point under the gust node's default stick sequence (its seed 0 + 1).
    n = int(k[-1])
    ref = sampled_loop(1000.0, True, design_law(1000.0), 0.001, n,
                       theta_c=stick_noise(n, 0.001, **STICK, seed=1))
    assert np.max(np.abs(x - ref.x[k])) / np.max(np.abs(ref.x)) < 1e-9
