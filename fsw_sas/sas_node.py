"""The SAS node ``fsw_sas``: the sampled output-feedback law of fsw_sas.sampled_data.

For each ``/fsw/measurements`` sample (or ``/fsw/state`` with ``feedback = state``, the
state-feedback variant) it publishes ``/fsw/surfaces`` (JointState, ``gains.surfaces`` in rad)
stamped with that sample's time. If a ``/fsw/pitch_rate_command`` publisher exists, it first
waits for the command with the same stamp (theta_c = ``twist.angular.y``, rad/s); otherwise
theta_c = 0.

Gains are parameters (paper's sign u = +G y, paper's units; converted from the SI topics in
fsw_plant.ros_units): ``gains.surfaces`` and ``gains.measurements`` (names), ``gains.G_y``
(surfaces x measurements, row-major), ``gains.G_thetac`` (surfaces), ``gains.feedthrough``
(measurements x surfaces, row-major, the design model's D used to solve the algebraic loop;
empty = none), ``gains.description``. They are validated together in the on-set callback
(finite, shapes, known names, solvable loop), so set them atomically. Default: the paper's
design point (1000 ft/s, rho = 25, canard, rigid design through u0, n_z, theta, q).
"""

from __future__ import annotations

import math

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistStamped
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from fsw_plant.ros_runtime import DATA_QOS, OK, WARN, StopFlag, diagnostic_array, status
from fsw_plant.ros_units import from_si, stamp_ns, to_si
from fsw_sas.gain_sets import KNOWN_SIGNALS, KNOWN_SURFACES, design_gain_set
from fsw_sas.sampled_data import DiscreteLaw, discrete_law

GAIN_PARAMETERS = ("gains.surfaces", "gains.measurements", "gains.G_y", "gains.G_thetac",
                   "gains.feedthrough", "gains.description")
FEEDBACK = {"output": "/fsw/measurements", "state": "/fsw/state"}
COMMAND_TOPIC = "/fsw/pitch_rate_command"


def law_from_values(values: dict[str, object]) -> tuple[DiscreteLaw, tuple[str, ...],
                                                        tuple[str, ...]]:
    """Check ``gains.*`` values and build the sampled law; ValueError with the reason."""
    surfaces = tuple(values["gains.surfaces"] or ())
    names = tuple(values["gains.measurements"] or ())
    if not surfaces or not names:
        raise ValueError("gains.surfaces and gains.measurements must not be empty")
    unknown = [s for s in surfaces if s not in KNOWN_SURFACES] + [
        y for y in names if y not in KNOWN_SIGNALS]
    if unknown:
        raise ValueError(f"unknown names: {', '.join(unknown)}")
    if len(set(surfaces)) != len(surfaces) or len(set(names)) != len(names):
        raise ValueError("duplicate names in gains.surfaces or gains.measurements")
    m, p = len(surfaces), len(names)
    G_y = np.asarray(values["gains.G_y"] or [], dtype=float)
    G_c = np.asarray(values["gains.G_thetac"] or [], dtype=float)
    D_m = np.asarray(values["gains.feedthrough"] or np.zeros(m * p), dtype=float)
    for label, array, size in (("G_y", G_y, m * p), ("G_thetac", G_c, m),
                               ("feedthrough", D_m, p * m)):
        if array.size != size:
            raise ValueError(f"gains.{label} needs {size} values for {m} surfaces x "
                             f"{p} measurements, got {array.size}")
        if not np.all(np.isfinite(array)):
            raise ValueError(f"gains.{label} has non-finite values")
    law = discrete_law(G_y.reshape(m, p), G_c, D_m.reshape(p, m))
    return law, surfaces, names


class SasNode(Node):
    """Thin ROS adapter around fsw_sas.sampled_data; see the module docstring."""

    def __init__(self, context: Context | None = None, stop: StopFlag | None = None,
                 name: str = "fsw_sas", **kwargs) -> None:
        super().__init__(name, context=context, **kwargs)
        default = design_gain_set(1000.0).parameters()
        descriptions = {
            "gains.surfaces": "surface names of the law's rows (flaperon, canard)",
            "gains.measurements": "signal names of the law's columns (as on the input topic)",
            "gains.G_y": "output gains, rad per unit (paper's units), surfaces x measurements "
                         "row-major, u = +G_y y",
            "gains.G_thetac": "stick gains, rad per rad/s of commanded pitch rate",
            "gains.feedthrough": "design-model surface feedthrough D_m, measurements x "
                                 "surfaces row-major (empty: no loop solving)",
            "gains.description": "which gain set this is (for diagnostics)",
        }
        for key in GAIN_PARAMETERS:
            self.declare_parameter(key, default[key],
                                   ParameterDescriptor(description=descriptions[key]))
        self.declare_parameter("feedback", "output", ParameterDescriptor(
            description="output: /fsw/measurements; state: /fsw/state (state feedback)",
            read_only=True, additional_constraints="one of: output, state"))
        feedback = self.get_parameter("feedback").value
        if feedback not in FEEDBACK:
            raise ValueError(f"feedback must be one of {tuple(FEEDBACK)}, got {feedback!r}")
        self.rejections = 0
        self.last_rejection = ""
        self.answered = 0
        self._install({key: self.get_parameter(key).value for key in GAIN_PARAMETERS})
        self.add_on_set_parameters_callback(self._validate)
        self.add_post_set_parameters_callback(self._apply)
        self._commands: dict[int, float] = {}
        self._pending: JointState | None = None
        self._index_cache: tuple[tuple[str, ...], list[int]] | None = None

        self._pub = self.create_publisher(JointState, "/fsw/surfaces", DATA_QOS)
        self._pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.create_subscription(JointState, FEEDBACK[feedback], self._on_sample, DATA_QOS)
        self.create_subscription(TwistStamped, COMMAND_TOPIC, self._on_command, DATA_QOS)
        self.create_timer(1.0, self._publish_diagnostics)

    # -- gains --------------------------------------------------------------------------------
    def _install(self, values: dict[str, object]) -> None:
        law, surfaces, names = law_from_values(values)
        previous = dict(zip(getattr(self, "surfaces", ()), getattr(self, "u_prev", ()),
                            strict=True))
        self.law, self.surfaces, self.names = law, surfaces, names
        self.u_prev = np.array([previous.get(s, 0.0) for s in surfaces])
        self.description = str(values["gains.description"])
        self._index_cache = None

    def _merged(self, params: list[Parameter]) -> dict[str, object]:
        values = {key: self.get_parameter(key).value for key in GAIN_PARAMETERS}
        values.update({p.name: p.value for p in params if p.name in GAIN_PARAMETERS})
        return values

    def _validate(self, params: list[Parameter]) -> SetParametersResult:
        if not any(p.name in GAIN_PARAMETERS for p in params):
            return SetParametersResult(successful=True)
        try:
            law_from_values(self._merged(params))
        except (ValueError, TypeError) as err:
            self.rejections += 1
            self.last_rejection = str(err)
            self.get_logger().warning(f"rejected gains: {err}")
            return SetParametersResult(successful=False, reason=str(err))
        return SetParametersResult(successful=True)

    def _apply(self, params: list[Parameter]) -> None:
        if any(p.name in GAIN_PARAMETERS for p in params):
            self._install({key: self.get_parameter(key).value for key in GAIN_PARAMETERS})
            self.get_logger().info(f"gains now: {self.description}")

    # -- samples ------------------------------------------------------------------------------
    def _indices(self, names: tuple[str, ...]) -> list[int]:
        if self._index_cache is None or self._index_cache[0] != names:
            missing = [y for y in self.names if y not in names]
            if missing:
                raise KeyError(f"input has no {', '.join(missing)}")
            self._index_cache = (names, [names.index(y) for y in self.names])
        return self._index_cache[1]

    def _on_command(self, msg: TwistStamped) -> None:
        stamp = stamp_ns(msg.header.stamp.sec, msg.header.stamp.nanosec)
        self._commands[stamp] = msg.twist.angular.y
        pending = self._pending
        if pending is not None and stamp_ns(pending.header.stamp.sec,
                                            pending.header.stamp.nanosec) == stamp:
            self._pending = None
            self._answer(pending, self._commands.pop(stamp))

    def _on_sample(self, msg: JointState) -> None:
        stamp = stamp_ns(msg.header.stamp.sec, msg.header.stamp.nanosec)
        for old in [s for s in self._commands if s < stamp]:
            del self._commands[old]
        theta_c = self._commands.pop(stamp, None)
        if theta_c is None:
            if self.count_publishers(COMMAND_TOPIC) > 0:
                self._pending = msg
                return
            theta_c = 0.0
        self._answer(msg, theta_c)

    def _answer(self, msg: JointState, theta_c: float) -> None:
        try:
            index = self._indices(tuple(msg.name))
        except KeyError as err:
            self.get_logger().error(str(err), throttle_duration_sec=1.0)
            return
        names = self.names
        y = from_si(names, [msg.position[i] for i in index])
        if not math.isfinite(theta_c) or not np.all(np.isfinite(y)):
            self.get_logger().error("non-finite input ignored", throttle_duration_sec=1.0)
            return
        u = self.law.command(y, self.u_prev, theta_c)
        self.u_prev = u
        out = JointState(name=list(self.surfaces), position=to_si(self.surfaces, u).tolist())
        out.header.stamp = msg.header.stamp
        self._pub.publish(out)
        self.answered += 1

    def _publish_diagnostics(self) -> None:
        level = WARN if self.rejections else OK
        message = f"gains: {self.description}"
        self._pub_diag.publish(diagnostic_array(self, [status(self, level, message, {
            "active_gain_set": self.description, "answered": self.answered,
            "rejected_gain_sets": self.rejections, "last_rejection": self.last_rejection})]))


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run fsw_sas sas_node``."""
    from fsw_plant.ros_runtime import run
    return run([lambda ctx, stop: SasNode(ctx, stop)], args=args)


if __name__ == "__main__":
    raise SystemExit(main())
