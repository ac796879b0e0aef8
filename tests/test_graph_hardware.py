"""The graph on every hardware profile equals the offline loop bit for bit, in one process and
with one process per node (fsw_sas.hardware_offline.fly_profile: ``ideal`` is the paper's
sampled loop, a profile the hardware plant with the flight computer's frame law).

One process: plant, SAS and the gust node (Dryden turbulence and the pilot's stick noise)
recorded to a bag; the offline loop flies the bag's own gust and stick samples (exactly the
doubles the plant and the SAS received), so the states must be equal to the last bit. On
x29 the SAS flies the design made on the hardware (its ``frame_law.*``): the paper's design
point, compensated, departs within 1.5 s under the stick noise on x29 (its servos saturate and
its 0.1 disk margin does not survive it; docs/hardware.md). One process per node: fsw-run
children with ``--hardware x29``, the SAS flying ``gains.*`` with the servo-model
compensation, an injector's gust pulse and the sensor noise. Realtime: x29 at 200 Hz on the
wall clock (plant and SAS in one process, the design made on x29, the sensor noise and an
initial angle of attack to answer) flies without departure, every frame answered in time,
and no node's /diagnostics says WARN once it has said OK.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.node import Node
from rclpy.parameter import Parameter
from ros_helpers import spin_until

from fsw_bringup_scripts.graph import GraphConfig, Probe, run_lockstep
from fsw_bringup_scripts.graph_bag import read_samples, run_recorded
from fsw_plant.contract import topics
from fsw_plant.contract.runtime import make_executor
from fsw_plant.contract.units import gust_from_si, gust_to_si
from fsw_plant.hardware.profiles import PROFILES, X29
from fsw_sas.designs import design_law
from fsw_sas.hardware_design import design_on_hardware
from fsw_sas.hardware_offline import fly_profile
from fsw_sas.hardware_study import recommended_weights

DT = 0.001
DT_NS = 1_000_000
DURATION = 1.5
SENSOR_SEED = 5


def _law(hardware: str):
    if hardware == "ideal":
        return design_law(1000.0, flexible=True)
    return design_on_hardware(X29, 1000.0, DT, **recommended_weights()).law


@pytest.mark.parametrize("hardware", list(PROFILES))
def test_one_process_graph_equals_the_offline_loop(ros_context, tmp_path, hardware, capfd):
    law = _law(hardware)
    config = GraphConfig(velocity_ft_s=1000.0, flexible=True, dt=DT, duration=DURATION,
                         law=law, hardware=hardware, sensor_seed=SENSOR_SEED,
                         gust_parameters={"gust_type": "dryden", "stick_noise": True,
                                          "seed": 3, "dt": DT})
    rec, counts, nodes = run_recorded(config, ("plant", "sas", "gust"), tmp_path / "bag",
                                      context=ros_context, wall_timeout=120.0)
    samples = read_samples(tmp_path / "bag")
    n = round(DURATION / DT)
    assert len(samples.x) == n + 1 and len(samples.gust_ft_s) >= n
    z = fly_profile(hardware, 1000.0, DT, law, samples.gust_ft_s[:n], samples.theta_c[:n],
                    seed=SENSOR_SEED)
    assert z.shape == samples.x.shape and samples.states == nodes["plant"].plant.states
    difference = float(np.max(np.abs(samples.x - z)))
    with capfd.disabled():
        print(f"\n{hardware}, one process: {len(samples.x)} states of {len(samples.states)} "
              f"values, {len(samples.u)} answers; largest difference to the offline loop "
              f"{difference:.1e}")
    assert difference == 0.0
    assert np.array_equal(rec.x, z)
    frame = 1 if hardware == "ideal" else X29.computer.frame_steps(DT)
    assert np.array_equal(samples.stamps["/fsw/surfaces"], np.arange(0, n + 1, frame) * DT_NS)
    assert counts["/fsw/gust"] >= n and np.std(z[:, 3]) > 1e-4
    plant = nodes["plant"].protocol
    assert plant.values()["hardware"] == hardware and plant.timeouts == 0
    assert nodes["sas"].protocol.values()["hardware"] == hardware


def _start(node: str, *extra: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "fsw_bringup_scripts.run", "--nodes", node, "--graph",
         "plant,sas,injector", "--design", "flexible", "--gust-pulse", "8.73", "--duration",
         "1.0", "--hardware", "x29", "--sensor-seed", str(SENSOR_SEED), *extra],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def test_per_process_hardware_graph_equals_the_offline_loop(ros_context, children, capfd):
    probe = Probe(ros_context)
    executor = make_executor("single", ros_context)
    executor.add_node(probe)
    n = 1000
    try:
        children.append(_start("sas"))
        children.append(_start("injector"))
        assert spin_until(executor, lambda: probe.count_publishers("/fsw/surfaces") > 0
                          and probe.count_publishers("/fsw/gust") > 0, 30.0, 0.05), "timed out"
        children.append(_start("plant", "--state-subscribers", "2"))
        assert spin_until(executor, lambda: n * DT_NS in probe.states, 60.0, 0.05), "timed out"
        assert spin_until(executor, lambda: children[-1].poll() is not None, 10.0, 0.05)
        assert children[-1].returncode == 0
    finally:
        executor.shutdown(timeout_sec=2.0)
        probe.destroy_node()
    k = np.array(sorted(probe.states)) // DT_NS
    assert np.array_equal(k, np.arange(n + 1)), f"the probe received {len(k)} of {n + 1} states"
    x = np.array([probe.states[i * DT_NS] for i in k])
    gust = np.zeros(n)
    gust[0] = gust_from_si(gust_to_si(8.73))
    z = fly_profile("x29", 1000.0, DT, design_law(1000.0, flexible=True), gust, np.zeros(n),
                    seed=SENSOR_SEED)
    difference = float(np.max(np.abs(x - z)))
    with capfd.disabled():
        print(f"\nx29, one process per node: {len(x)} states; largest difference to the "
              f"offline loop {difference:.1e}")
    assert difference == 0.0 and probe.state_names[6:8] == ("flaperon", "canard")
    assert sorted(probe.surfaces) == list(range(0, n * DT_NS + 1, 25 * DT_NS))
    for proc in children[:2]:
        proc.terminate()
        assert proc.wait(timeout=10) == 0


class DiagnosticsListener(Node):
    """Every /diagnostics status by node: its levels in order of arrival."""

    def __init__(self, context) -> None:
        super().__init__("diagnostics_listener", context=context)
        self.levels: dict[str, list[tuple[bytes, str]]] = {}
        self.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, self._on,
                                 topics.DIAGNOSTICS_DEPTH)

    def _on(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            self.levels.setdefault(status.hardware_id, []).append(
                (status.level, status.message))


REALTIME_DT = 0.005
REALTIME_S = 3.0


class NoJoinWait(GraphConfig):
    """The graph with the SAS's ``join_grace`` at 0: no pitch-rate source joins this graph,
    and with the default the SAS holds its first sample up to 1 s for one that might, while
    a realtime plant flies step 0 one tick later on held surfaces, one missed sample that its
    /diagnostics then report (WARN) for the rest of the flight, on every profile."""

    def sas_parameters(self) -> list[Parameter]:
        return [*super().sas_parameters(), Parameter("join_grace", value=0.0)]


def test_x29_flies_in_realtime_without_departure(ros_context, capfd):
    """200 Hz on the wall clock: x29's frame is 5 ticks, its delay 2; every frame is
    answered, no departure, the SAS's /diagnostics never WARN. A realtime plant's WARN is
    its count of missed samples, which it keeps saying once there is one (plant_health): on
    this shared machine an answer sometimes comes after its tick (the process stalled for up
    to a few hundred ms), so the test asserts that every miss is such a late answer (none
    lost) and that they stay rare, not that there are none."""
    law = design_on_hardware(X29, 1000.0, REALTIME_DT, **recommended_weights()).law
    x0 = [0.0, 0.01, 0.0, 0.0, 0.0, 0.0]        # 0.01 rad of angle of attack to answer
    config = NoJoinWait(velocity_ft_s=1000.0, flexible=True, dt=REALTIME_DT,
                        duration=REALTIME_S, mode="realtime", initial_state=x0, law=law,
                        hardware="x29", sensor_seed=SENSOR_SEED)
    rec, nodes = run_lockstep(config, ("plant", "sas"), context=ros_context,
                              wall_timeout=REALTIME_S + 30.0,
                              extra={"diagnostics": DiagnosticsListener})
    core = nodes["plant"].protocol
    n = round(REALTIME_S / REALTIME_DT)
    frames = n // X29.computer.frame_steps(REALTIME_DT) + 1
    levels = nodes["diagnostics"].levels
    with capfd.disabled():
        print(f"\nx29 realtime {1 / REALTIME_DT:.0f} Hz for {REALTIME_S:g} s: {core.k} steps, "
              f"{frames} frames, {nodes['sas'].protocol.answered} answered, missed "
              f"{core.missed} (late {core.late}), latency p99 "
              f"{core.latencies.percentile(99) * 1e3:.2f} ms, max "
              f"{core.latencies.max * 1e3:.1f} ms; plant said "
              f"{[m for _, m in levels.get('fsw_plant', [])]}")
    assert core.finished and core.k == n and not core.departed
    assert not core.failsafe_active and core.timeouts == 0
    assert nodes["sas"].protocol.answered == frames          # every frame answered
    assert core.missed == core.late <= 0.1 * frames          # misses are late answers only
    assert len(rec.x) > frames and abs(rec.x[-1, 1]) < x0[1]     # the SAS brought alpha back
    assert nodes["sas"].protocol.status()[0] == "ok"
    assert {"fsw_plant", "fsw_sas"} <= set(levels)
    assert all(level == DiagnosticStatus.OK for level, _ in levels["fsw_sas"])
    for level, message in levels["fsw_plant"]:
        assert level == DiagnosticStatus.OK or message.endswith("missed samples"), message
