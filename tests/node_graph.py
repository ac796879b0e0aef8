"""A plant and a SAS spun in the test's own executor, with a probe node that is the gust and
stick source: the test paces the lockstep loop step by step and can inject anything between
steps. Shared by the fault tests of the plant and the SAS."""

from __future__ import annotations

import math

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import TwistStamped, Vector3Stamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from ros_helpers import spin_until
from sensor_msgs.msg import JointState

from fsw_plant.contract.units import from_si, gust_to_si
from fsw_plant.plant_node import PlantNode
from fsw_sas.designs import design_law
from fsw_sas.offline import sampled_loop
from fsw_sas.sas_node import SasNode

QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
DT = 0.001
DT_NS = 1_000_000
VELOCITY = 1000.0
X0 = [0.0, 8.73 / VELOCITY, 0.0, 0.0, 0.0, 0.0]
GAINS = design_law(VELOCITY, flexible=True)


def gust_ft_s(k: int) -> float:
    """The probe's gust at step k, ft/s."""
    return 0.5 * math.sin(0.3 * k)


def theta_c(k: int) -> float:
    """The probe's pitch-rate command at step k, rad/s."""
    return 0.01 * math.cos(0.2 * k)


def stamp(msg, t_ns: int) -> None:
    """Set ``msg.header.stamp`` to ``t_ns`` ns (>= 0)."""
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t_ns, 1_000_000_000)


def stamp_of(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


class PacedGraph:
    """Plant + SAS + probe (gust and stick source, recorder, bad-input publisher)."""

    def __init__(self, context, plant_overrides: dict | None = None,
                 sas_overrides: dict | None = None, signals: bool = True) -> None:
        """``signals``: the probe sends gust_ft_s(k) and theta_c(k); else zeros."""
        self.signals = signals
        plant_values = {"velocity_ft_s": VELOCITY, "dt": DT, "initial_state": X0,
                        "expect_gust": True, "lockstep_timeout": 5.0, "gust_timeout": 5.0,
                        "start_delay": 0.1, **(plant_overrides or {})}
        sas_values = {**GAINS.parameters(), **(sas_overrides or {})}
        self.plant = PlantNode(context, parameter_overrides=[
            Parameter(k, value=v) for k, v in plant_values.items()])
        self.sas = SasNode(context, parameter_overrides=[
            Parameter(k, value=v) for k, v in sas_values.items()])
        self.probe = Node("fault_probe", context=context)
        self.states: dict[int, np.ndarray] = {}
        self.surfaces: dict[int, np.ndarray] = {}
        self.diagnostics: list[DiagnosticStatus] = []
        p = self.probe
        p.create_subscription(JointState, "/fsw/state", self._on_state, QOS)
        p.create_subscription(JointState, "/fsw/surfaces", self._on_surfaces, QOS)
        p.create_subscription(DiagnosticArray, "/diagnostics",
                              lambda m: self.diagnostics.extend(m.status), 100)
        self.gust = p.create_publisher(Vector3Stamped, "/fsw/gust", QOS)
        self.command = p.create_publisher(TwistStamped, "/fsw/pitch_rate_command", QOS)
        self.bad_surfaces = p.create_publisher(JointState, "/fsw/surfaces", QOS)
        self.bad_measurements = p.create_publisher(JointState, "/fsw/measurements", QOS)
        self.executor = SingleThreadedExecutor(context=context)
        for node in (self.plant, self.sas, self.probe):
            self.executor.add_node(node)

    def _on_state(self, msg: JointState) -> None:
        self.states[stamp_of(msg)] = from_si(msg.name, msg.position)

    def _on_surfaces(self, msg: JointState) -> None:
        """Record the SAS's answers (the test's own bad surfaces have other shapes)."""
        surfaces = list(self.sas.protocol.law.surfaces)
        if list(msg.name) == surfaces and len(msg.position) == len(msg.name):
            self.surfaces.setdefault(stamp_of(msg), from_si(msg.name, msg.position))

    @property
    def publishers(self) -> dict[str, object]:
        return {"/fsw/surfaces": self.bad_surfaces, "/fsw/gust": self.gust,
                "/fsw/measurements": self.bad_measurements,
                "/fsw/pitch_rate_command": self.command}

    def start(self, timeout: float = 10.0) -> None:
        """Wait for step 0 (the plant discovered everyone) and a little for matching."""
        assert spin_until(self.executor, lambda: 0 in self.states, timeout, 0.005), "no step 0"
        spin_until(self.executor, lambda: False, 0.1, 0.005)

    def answer(self, k: int) -> None:
        """Publish the good gust and command of step k."""
        gust = Vector3Stamped()
        gust.header.frame_id = "base_link"
        gust.vector.z = gust_to_si(gust_ft_s(k)) if self.signals else 0.0
        stamp(gust, k * DT_NS)
        command = TwistStamped()
        command.header.frame_id = "base_link_frd"
        command.twist.angular.y = theta_c(k) if self.signals else 0.0
        stamp(command, k * DT_NS)
        self.command.publish(command)
        self.gust.publish(gust)

    def step(self, k: int, timeout: float = 5.0) -> None:
        """Answer step k and wait for state k + 1."""
        self.answer(k)
        assert spin_until(self.executor, lambda: (k + 1) * DT_NS in self.states, timeout,
                          0.005), (
            f"no state for step {k + 1}")

    def reference(self, n: int):
        """The offline sampled loop over n steps with the probe's gust and command."""
        scale = 1.0 if self.signals else 0.0
        return sampled_loop(VELOCITY, True, GAINS, DT, n, x0=np.array(X0),
                            gust_ft_s=scale * np.array([gust_ft_s(k) for k in range(n)]),
                            theta_c=scale * np.array([theta_c(k) for k in range(n)]))

    def recorded(self, n: int) -> np.ndarray:
        return np.array([self.states[k * DT_NS] for k in range(n + 1)])

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=1.0)
        for node in (self.probe, self.sas, self.plant):
            node.destroy_node()
