"""A stand-in for the gust node until fsw_gust's node is merged: node ``fsw_gust_injector``.

Same protocol as the gust node: for every ``/fsw/state`` received it publishes exactly one
``/fsw/gust`` (Vector3Stamped, z = vertical gust m/s, positive up, frame ``base_link``) and one
``/fsw/pitch_rate_command`` (TwistStamped, angular.y rad/s, frame ``base_link_frd``), both
stamped with that state's stamp. What it injects is a plain function of the sample index and
time, so the gust model can be swapped (e.g. for fsw_gust's models) without touching the node.
"""

from __future__ import annotations

from collections.abc import Callable

from geometry_msgs.msg import TwistStamped, Vector3Stamped
from rclpy.context import Context
from rclpy.node import Node
from sensor_msgs.msg import JointState

from fsw_plant.ros_runtime import DATA_QOS
from fsw_plant.ros_units import gust_to_si, stamp_ns

#: (sample index k, sim time t_k s) -> (vertical gust ft/s positive up, theta_c rad/s).
Injection = Callable[[int, float], tuple[float, float]]


def calm(_k: int, _t: float) -> tuple[float, float]:
    """No gust, no stick."""
    return 0.0, 0.0


def pulse(amplitude_ft_s: float, samples: int = 1) -> Injection:
    """A gust of ``amplitude_ft_s`` over the first ``samples`` samples, then calm."""
    def injection(k: int, _t: float) -> tuple[float, float]:
        return (amplitude_ft_s if k < samples else 0.0), 0.0
    return injection


class InjectorNode(Node):
    """Answers each /fsw/state with one gust and one pitch-rate command sample."""

    def __init__(self, context: Context | None = None, injection: Injection = calm,
                 dt: float = 0.001, name: str = "fsw_gust_injector", **kwargs) -> None:
        super().__init__(name, context=context, **kwargs)
        self.injection = injection
        self.dt_ns = round(dt * 1e9)
        self._command_msg = TwistStamped()
        self._command_msg.header.frame_id = "base_link_frd"
        self._gust_msg = Vector3Stamped()
        self._gust_msg.header.frame_id = "base_link"
        self._gust = self.create_publisher(Vector3Stamped, "/fsw/gust", DATA_QOS)
        self._command = self.create_publisher(TwistStamped, "/fsw/pitch_rate_command", DATA_QOS)
        self.create_subscription(JointState, "/fsw/state", self._on_state, DATA_QOS)

    def _on_state(self, msg: JointState) -> None:
        t_ns = stamp_ns(msg.header.stamp.sec, msg.header.stamp.nanosec)
        gust_ft_s, theta_c = self.injection(t_ns // self.dt_ns, t_ns * 1e-9)
        command, gust = self._command_msg, self._gust_msg
        command.header.stamp = msg.header.stamp
        command.twist.angular.y = float(theta_c)
        gust.header.stamp = msg.header.stamp
        gust.vector.z = gust_to_si(gust_ft_s)
        self._command.publish(command)
        self._gust.publish(gust)
