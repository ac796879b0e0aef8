"""The SAS node ``fsw_sas``: the ROS adapter of ``fsw_sas.sas_protocol``.

For each ``/fsw/measurements`` sample (or ``/fsw/state`` with ``feedback = state``) it
publishes ``/fsw/surfaces`` stamped with that sample's time, paired with the
``/fsw/pitch_rate_command`` of the same stamp (theta_c = ``twist.angular.y``, rad/s). The
pairing, command timeout, blending and limiting are the protocol object's; this node checks
the form of each sample (decoding, names, arrays, frame), maps messages and timers to events
and publishes the answers.

The law (``fsw_sas.control_law``) is in the ``gains.*`` parameters (paper's sign u = +G y,
paper's units, row-major): set them atomically (the scheduler does, with ``velocity_ft_s``).
Each law that takes effect (the first at the first sample) is published on
``/fsw/gain_changes``, stamped with the first sample it flies (``fsw_sas.law_record``).
The on-set callback refuses gains that make no law, and a blend whose frozen continuous closed
loop (flexible model at ``velocity_ft_s``) is unstable anywhere on its path
(``fsw_sas.blend``). Default: the paper's design point (1000 ft/s, rho = 25, canard, rigid
design through u0, n_z, theta, q). Parameters: ``specs()`` (``--help`` lists them).
"""

from __future__ import annotations

import time
from functools import lru_cache

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import TwistStamped
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from fsw_plant.contract import params, topics
from fsw_plant.contract.checks import (
    Rejection,
    StampPolicy,
    check_finite,
    check_joint_arrays,
    check_names,
)
from fsw_plant.contract.diagnostics import MessageCounts, diagnostic_array
from fsw_plant.contract.param_spec import ParamSpec
from fsw_plant.contract.runtime import StopFlag, node_main
from fsw_plant.contract.units import from_si, to_si
from fsw_plant.contract.wire import JointStateReader, JointStateWriter, VectorReader, WireError
from fsw_plant.linear_model import LinearModel, linear_model
from fsw_plant.model import VELOCITY_RANGE
from fsw_plant.plant_params import LIMIT_VALUE_SPECS, limit_values
from fsw_sas.blend import BlendRefusedError, require_stable_blend
from fsw_sas.control_law import GAIN_PARAMETERS, KNOWN_SIGNALS, ControlLaw, LawError
from fsw_sas.designs import design_law
from fsw_sas.implementation import ImplementationError
from fsw_sas.law_record import law_values
from fsw_sas.sas_protocol import Answer, LawChange, SasProtocol, SasSettings

NODE_NAME = "fsw_sas"
FEEDBACK = {"output": topics.MEASUREMENTS, "state": topics.STATE}


@lru_cache(maxsize=1)
def specs() -> tuple[ParamSpec, ...]:
    """The SAS's parameters (the default gains are the design-point law, synthesized once)."""
    default = design_law(1000.0).parameters()
    return (
        ParamSpec("gains.surfaces", default["gains.surfaces"], "surface names of the law's "
                  "rows (flaperon, canard)", kind="str[]"),
        ParamSpec("gains.measurements", default["gains.measurements"], "signal names of the "
                  "law's columns (as on the input topic)", kind="str[]"),
        ParamSpec("gains.G_y", default["gains.G_y"], "output gains, surfaces x measurements "
                  "row-major, u = +G_y y (paper's units)", "rad per unit", kind="float[]"),
        ParamSpec("gains.G_thetac", default["gains.G_thetac"], "stick gains per surface",
                  "rad per rad/s", kind="float[]"),
        ParamSpec("gains.feedthrough", default["gains.feedthrough"], "design-model surface "
                  "feedthrough D_m, measurements x surfaces row-major (empty: none)",
                  kind="float[]"),
        ParamSpec("gains.description", default["gains.description"], "which law this is"),
        ParamSpec("feedback", "output", "output: /fsw/measurements; state: /fsw/state (state "
                  "feedback)", choices=tuple(FEEDBACK), read_only=True),
        ParamSpec("velocity_ft_s", 1000.0, "airspeed the gains are for (set with them by the "
                  "scheduler); a blend's frozen-loop check uses the model there", "ft/s",
                  *VELOCITY_RANGE),
        ParamSpec("blend_time", 0.5, "sample time over which new gains are blended in; 0 = "
                  "switch at once", "s", 0.0, 3600.0),
        ParamSpec("command_timeout", 0.5, "wall time a sample waits for its pitch-rate "
                  "command", "s", 1e-3, 3600.0),
        ParamSpec("join_grace", 1.0, "wall time the first sample waits for a pitch-rate "
                  "command publisher to appear, so that a gust node started with the SAS "
                  "commands from the first step", "s", 0.0, 60.0),
        ParamSpec("future_horizon", 1.0, "refuse samples stamped more than this after the "
                  "last accepted one", "s", 1e-6, 1e6),
        ParamSpec("dt", 0.001, "the plant's sample time (for the rate limits)", "s", 1e-5,
                  0.1, read_only=True),
        ParamSpec("limits.enabled", False, "clip the commands to limits.rate and "
                  "limits.position as the plant does"),
        *LIMIT_VALUE_SPECS,
    )


@lru_cache(maxsize=16)
def _frozen_plant(velocity_ft_s: float) -> LinearModel:
    return linear_model(velocity_ft_s, flexible=True)


def _settings(v: dict[str, object]) -> SasSettings:
    return SasSettings(command_timeout=v["command_timeout"], join_grace=v["join_grace"],
                       blend_time=v["blend_time"],
                       dt=v["dt"], limits=limit_values(v),
                       clip=v["limits.enabled"], future_horizon=v["future_horizon"])


class SasNode(Node):
    """Thin ROS adapter around ``SasProtocol``; see the module docstring."""

    def __init__(self, context: Context | None = None, stop: StopFlag | None = None,
                 name: str = NODE_NAME, **kwargs) -> None:
        super().__init__(name, context=context, **kwargs)
        self.specs = specs()
        params.declare(self, self.specs)
        v = params.read_all(self, self.specs)
        try:
            law = ControlLaw.from_parameters(v)
        except LawError as err:
            raise ValueError(f"parameter gains: {err}") from None
        self.samples_topic = FEEDBACK[v["feedback"]]
        self.protocol = SasProtocol(law, _settings(v), self.samples_topic,
                                    topics.PITCH_RATE_COMMAND, time.monotonic,
                                    self._command_source, v["velocity_ft_s"])
        self.refused_gain_sets = self.refused_blends = 0
        self.last_refusal = ""
        self.add_on_set_parameters_callback(params.on_set(self.specs, self._check_gains,
                                                          self._refused))
        self.add_post_set_parameters_callback(self._apply)
        self._samples_reader, self._command_reader = JointStateReader(), VectorReader(6)
        self.messages = MessageCounts()
        self._writers: dict[tuple[str, ...], JointStateWriter] = {}
        self._checked: tuple[tuple[str, ...], tuple[str, ...]] | None = None
        qos = topics.DATA_QOS
        self._pub = self.create_publisher(JointState, topics.SURFACES, qos)
        self._pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS,
                                               topics.DIAGNOSTICS_DEPTH)
        self._pub_changes = self.create_publisher(DiagnosticArray, topics.GAIN_CHANGES, qos)
        self.create_subscription(JointState, self.samples_topic, self._on_sample, qos, raw=True)
        self._command_sub = self.create_subscription(
            TwistStamped, topics.PITCH_RATE_COMMAND, self._on_command, qos, raw=True)
        self.create_timer(1.0, self._publish_diagnostics)
        self.create_timer(0.02, lambda: self._do(self.protocol.on_tick()))

    # -- parameters ------------------------------------------------------------------------
    def _refused(self, reason: str) -> None:
        self.refused_gain_sets += 1
        self.last_refusal = reason
        self.get_logger().warning(f"rejected parameter change: {reason}")

    def _check_gains(self, changes: dict[str, object]) -> str:
        """Why the gains after ``changes`` cannot be flown ('' if they can)."""
        if not any(name in GAIN_PARAMETERS for name in changes):
            return ""
        values = {**params.read_all(self, self.specs), **changes}
        try:
            law = ControlLaw.from_parameters(values)
            if self.protocol.would_blend(law):
                require_stable_blend(_frozen_plant(values["velocity_ft_s"]),
                                     self.protocol.law_in_force(), law)
        except BlendRefusedError as err:
            self.refused_blends += 1
            return f"{err} (at {values['velocity_ft_s']:g} ft/s)"
        except (LawError, ImplementationError) as err:
            return str(err)
        return ""

    def _apply(self, parameters: list[Parameter]) -> None:
        v = params.read_all(self, self.specs)
        self.protocol.settings = _settings(v)
        self.protocol.stamps.policy = StampPolicy.from_seconds(0.0, v["future_horizon"])
        if any(p.name in GAIN_PARAMETERS for p in parameters):
            self._do(self.protocol.change_law(ControlLaw.from_parameters(v),
                                              v["velocity_ft_s"]))

    # -- samples ---------------------------------------------------------------------------
    def _reject(self, topic: str, rejection: Rejection) -> None:
        self._do(self.protocol.reject(topic, rejection))

    def _on_sample(self, data: bytes) -> None:
        self.messages.received(self.samples_topic)
        try:
            msg = self._samples_reader.decode(data)
        except WireError as exc:
            return self._reject(self.samples_topic, Rejection("malformed", str(exc)))
        problem = check_joint_arrays(msg.name, msg.position, msg.velocity, msg.effort)
        required = self.protocol.law.measurements
        if problem is None and self._checked != (msg.name, required):
            problem = check_names(msg.name, KNOWN_SIGNALS, required)
            if problem is None:
                self._checked = (msg.name, required)
        if problem is not None:
            return self._reject(self.samples_topic, problem)
        self._do(self.protocol.on_sample(msg.sec, msg.nanosec, msg.name,
                                         from_si(msg.name, msg.position)))
        return None

    def _on_command(self, data: bytes) -> None:
        self.messages.received(topics.PITCH_RATE_COMMAND)
        try:
            msg = self._command_reader.decode(data)
        except WireError as exc:
            return self._reject(topics.PITCH_RATE_COMMAND, Rejection("malformed", str(exc)))
        problem = check_finite("twist", msg.values)
        if problem is None and msg.frame_id != topics.COMMAND_FRAME:
            problem = Rejection("malformed", f"frame_id {msg.frame_id!r} is not "
                                             f"{topics.COMMAND_FRAME}")
        if problem is not None:
            return self._reject(topics.PITCH_RATE_COMMAND, problem)
        self._do(self.protocol.on_command(msg.sec, msg.nanosec, msg.values[4]))
        return None

    def _command_source(self) -> bool:
        """Whether a pitch-rate command publisher exists: matched to our subscription (cheap,
        every sample), or, before the match, discovered in the graph."""
        return (self._command_sub.get_publisher_count() > 0
                or self.count_publishers(topics.PITCH_RATE_COMMAND) > 0)

    # -- actions ---------------------------------------------------------------------------
    def _do(self, actions: list) -> None:
        for action in actions:
            if type(action) is Answer:
                writer = self._writers.get(action.surfaces)
                if writer is None:
                    writer = self._writers[action.surfaces] = JointStateWriter(action.surfaces)
                self._pub.publish(writer.encode(action.sec, action.nanosec,
                                                to_si(action.surfaces, action.u).tolist()))
                self.messages.published(topics.SURFACES)
            elif type(action) is LawChange:
                self._publish_change(action)
            elif action.level == "warning":
                self.get_logger().warning(action.text, throttle_duration_sec=1.0)
            elif action.level == "debug":
                self.get_logger().debug(action.text)
            else:
                self.get_logger().info(action.text)

    def _publish_change(self, change: LawChange) -> None:
        status = DiagnosticStatus(
            level=DiagnosticStatus.OK, name=self.get_fully_qualified_name(),
            message=change.law.description, hardware_id=self.get_name(),
            values=[KeyValue(key=k, value=v) for k, v in law_values(
                change.law, change.velocity_ft_s, change.blend_time).items()])
        array = DiagnosticArray(status=[status])
        array.header.stamp.sec, array.header.stamp.nanosec = change.sec, change.nanosec
        self._pub_changes.publish(array)

    def _publish_diagnostics(self) -> None:
        level, message = self.protocol.status()
        if level == "ok" and self.refused_gain_sets:
            level = "warn"
        self._pub_diag.publish(diagnostic_array(self, level, message, {
            **self.protocol.values(),
            "velocity_ft_s": float(self.get_parameter("velocity_ft_s").value),
            "refused_blends": self.refused_blends,
            "command_publishers": self._command_sub.get_publisher_count(),
            "rejected_gain_sets": self.refused_gain_sets, "last_rejection": self.last_refusal,
            **self.messages.values()}))


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run fsw_sas sas_node``."""
    return node_main(lambda ctx, stop: SasNode(ctx, stop), NODE_NAME, "sas_node", specs(), args)


if __name__ == "__main__":
    raise SystemExit(main())
