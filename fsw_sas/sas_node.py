"""The SAS node ``fsw_sas``: the ROS adapter of ``fsw_sas.sas_protocol``.

For each ``/fsw/measurements`` sample (or ``/fsw/state`` with ``feedback = state``) it
publishes ``/fsw/surfaces`` stamped with that sample's time, paired with the
``/fsw/pitch_rate_command`` of the same stamp (theta_c = ``twist.angular.y``, rad/s). The
pairing, command timeout, blending and limiting are the protocol object's; this node checks
the form of each sample (``fsw_plant.contract.intake``), maps messages, timers and what it
sees of the graph (whether a command publisher exists, looked at on the 20 ms watchdog timer,
never per sample) to events and publishes the answers.

The law (``fsw_sas.control_law``) is in the ``gains.*`` parameters (paper's sign u = +G y,
paper's units, row-major): set them atomically (the scheduler does, with ``velocity_ft_s``).
On a ``hardware`` profile it is the flight computer's frame law (``fsw_sas.sas_frame``: the
``gains.*`` law with the servo-model compensation, or ``frame_law.*``), answering the frame
instants only; a blend is checked on the frozen frame loop.
Each law that takes effect (the first at the first sample) is published on
``/fsw/gain_changes``, stamped with the first sample it flies (``fsw_sas.law_record``).
The on-set callback refuses gains that make no law, and a blend whose frozen continuous closed
loop (flexible model at ``velocity_ft_s``) is unstable anywhere on its path
(``fsw_sas.blend``). Parameters: ``sas_params.SPECS`` (``--help`` lists them).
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
from fsw_plant.contract.actions import Log, log, unknown_action
from fsw_plant.contract.checks import Rejection
from fsw_plant.contract.diagnostics import MessageCounts, diagnostic_array
from fsw_plant.contract.intake import JointIntake, VectorIntake
from fsw_plant.contract.runtime import StopFlag, node_main
from fsw_plant.contract.units import from_si_values, to_si_values
from fsw_plant.contract.wire import JointStateWriter
from fsw_plant.hardware.profiles import profile
from fsw_plant.linear_model import LinearModel, linear_model
from fsw_sas import sas_params
from fsw_sas.blend import BlendRefusedError, require_stable_blend
from fsw_sas.control_law import GAIN_PARAMETERS, KNOWN_SIGNALS, LawError
from fsw_sas.frame_law import FrameLaw
from fsw_sas.implementation import ImplementationError
from fsw_sas.law_record import law_values
from fsw_sas.sas_frame import FRAME_LAW_PARAMETERS, require_stable_frame_blend
from fsw_sas.sas_protocol import Answer, LawChange, SasGraph, SasProtocol

#: The parameters that make the law.
LAW_PARAMETERS = frozenset(GAIN_PARAMETERS + FRAME_LAW_PARAMETERS)

#: The input topic of each ``feedback``.
FEEDBACK = {"output": topics.MEASUREMENTS, "state": topics.STATE}


@lru_cache(maxsize=16)
def _frozen_plant(velocity_ft_s: float) -> LinearModel:
    return linear_model(velocity_ft_s, flexible=True)


class SasNode(Node):
    """Thin ROS adapter around ``SasProtocol``; see the module docstring."""

    def __init__(self, context: Context | None = None, stop: StopFlag | None = None,
                 name: str = sas_params.NODE_NAME, **kwargs) -> None:
        started = time.monotonic()
        super().__init__(name, context=context, **kwargs)
        # The endpoints first, the default gains (synthesized: 0.3-0.4 s, scipy's import
        # most of it) after them: discovery matches the endpoints meanwhile, and a plant
        # whose loop stalled publishes its step again to the new reader, which holds it until
        # the node spins.
        params.declare(self, [spec for spec in sas_params.SPECS if spec.lazy_default is None])
        self.samples_topic = FEEDBACK[self.get_parameter("feedback").value]
        qos = topics.DATA_QOS
        self._pub = self.create_publisher(JointState, topics.SURFACES, qos)
        self._pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS,
                                               topics.DIAGNOSTICS_DEPTH)
        self._pub_changes = self.create_publisher(DiagnosticArray, topics.GAIN_CHANGES, qos)
        self.create_subscription(JointState, self.samples_topic, self._on_sample, qos, raw=True)
        self._command_sub = self.create_subscription(
            TwistStamped, topics.PITCH_RATE_COMMAND, self._on_command, qos, raw=True)
        params.declare(self, [spec for spec in sas_params.SPECS if spec.lazy_default])
        v = params.read_all(self, sas_params.SPECS)
        try:
            law = sas_params.make_law(v)
        except LawError as err:
            raise ValueError(f"parameter gains: {err}") from None
        self.protocol = SasProtocol(law, sas_params.settings(v), self.samples_topic,
                                    topics.PITCH_RATE_COMMAND, time.monotonic,
                                    v["velocity_ft_s"], started)
        self.refused_blends = 0
        self.refusals = params.Refusals(self.get_logger().warning)
        self.add_on_set_parameters_callback(params.on_set(sas_params.SPECS, self._check_gains,
                                                          self.refusals))
        self.add_post_set_parameters_callback(self._apply)
        self._samples_in = JointIntake(self.samples_topic, self._reject, known=KNOWN_SIGNALS)
        self._command_in = VectorIntake(topics.PITCH_RATE_COMMAND, self._reject, 6,
                                        (topics.COMMAND_FRAME,))
        self.messages = MessageCounts()
        self._writers: dict[tuple[str, ...], JointStateWriter] = {}
        self.create_timer(1.0, self._publish_diagnostics)
        self.create_timer(0.02, self._on_watchdog)

    # -- parameters ------------------------------------------------------------------------
    def _check_gains(self, changes: dict[str, object]) -> str:
        """Why the gains after ``changes`` cannot be flown ('' if they can)."""
        if LAW_PARAMETERS.isdisjoint(changes):
            return ""
        values = {**params.read_all(self, sas_params.SPECS), **changes}
        try:
            law = sas_params.make_law(values)
            if self.protocol.would_blend(law) and isinstance(law, FrameLaw):
                require_stable_frame_blend(profile(values["hardware"]), values["velocity_ft_s"],
                                           self.protocol.law_in_force(), law, values["dt"])
            elif self.protocol.would_blend(law):
                require_stable_blend(_frozen_plant(values["velocity_ft_s"]),
                                     self.protocol.law_in_force(), law, values["dt"])
        except BlendRefusedError as err:
            self.refused_blends += 1
            return f"{err} (at {values['velocity_ft_s']:g} ft/s)"
        except (LawError, ImplementationError) as err:
            return str(err)
        return ""

    def _apply(self, parameters: list[Parameter]) -> None:
        v = params.read_all(self, sas_params.SPECS)
        self._do(self.protocol.update_settings(sas_params.settings(v)))
        if any(p.name in LAW_PARAMETERS for p in parameters):
            self._do(self.protocol.change_law(sas_params.make_law(v), v["velocity_ft_s"]))

    # -- events ----------------------------------------------------------------------------
    def _reject(self, topic: str, rejection: Rejection) -> None:
        self._do(self.protocol.reject(topic, rejection))

    def _on_sample(self, data: bytes) -> None:
        self.messages.received(self.samples_topic)
        msg = self._samples_in.take(data, self.protocol.law.measurements)
        if msg is not None:
            self._do(self.protocol.on_sample(msg.sec, msg.nanosec, msg.name,
                                             from_si_values(msg.name, msg.position)))

    def _on_command(self, data: bytes) -> None:
        self.messages.received(topics.PITCH_RATE_COMMAND)
        msg = self._command_in.take(data)
        if msg is not None:
            self._do(self.protocol.on_command(msg.sec, msg.nanosec, msg.values[4]))

    def _on_watchdog(self) -> None:
        """Whether a command publisher exists (the protocol's graph event), then its command
        watchdog."""
        source = (self._command_sub.get_publisher_count() > 0
                  or self.count_publishers(topics.PITCH_RATE_COMMAND) > 0)
        self._do(self.protocol.on_graph(SasGraph(command_source=source)))
        self._do(self.protocol.on_tick())

    # -- actions ---------------------------------------------------------------------------
    def _do(self, actions: list) -> None:
        for action in actions:
            match action:
                case Answer(sec=sec, nanosec=nanosec, surfaces=surfaces, u=u):
                    writer = self._writers.get(surfaces)
                    if writer is None:
                        writer = self._writers[surfaces] = JointStateWriter(surfaces)
                    self._pub.publish(writer.encode(sec, nanosec, to_si_values(surfaces, u)))
                    self.messages.published(topics.SURFACES)
                case LawChange():
                    self._publish_change(action)
                case Log():
                    log(self.get_logger(), action)
                case _:
                    unknown_action(action)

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
        if level == "ok" and self.refusals.count:
            level = "warn"
        self._pub_diag.publish(diagnostic_array(self, level, message, {
            **self.protocol.values(),
            "velocity_ft_s": float(self.get_parameter("velocity_ft_s").value),
            "refused_blends": self.refused_blends,
            "command_publishers": self._command_sub.get_publisher_count(),
            **self.refusals.values(), **self.messages.values()}))
        self.protocol.reported()


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run fsw_sas sas_node``."""
    return node_main(lambda ctx, stop: SasNode(ctx, stop), sas_params.NODE_NAME, "sas_node",
                     sas_params.SPECS, args)


if __name__ == "__main__":
    raise SystemExit(main())
