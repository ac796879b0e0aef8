"""The gust node ``fsw_gust``: injects the vertical gust and the pilot's pitch-rate command.

Publishes
    ``/fsw/gust`` (geometry_msgs/Vector3Stamped): gust velocity in m/s, frame ``base_link``
    (REP 103 FLU), only ``vector.z`` is used: the vertical gust, positive up (an updraft raises
    the angle of attack); x and y are 0.
    ``/fsw/pitch_rate_command`` (geometry_msgs/TwistStamped): frame ``base_link_frd``,
    ``twist.angular.y`` = commanded pitch rate, rad/s, positive nose-up; the rest 0.
    ``/diagnostics`` (diagnostic_msgs/DiagnosticArray) every ``diagnostics_period`` s (wall time).

Lockstep (default): the plant is the clock master. For every accepted ``/fsw/state``
(sensor_msgs/JointState) message, the node publishes exactly one gust and one command
message, both stamped with that state's ``header.stamp`` and computed for that time
(``fsw_gust.signals``). The output depends only on the parameters and the stamp, so a run is
deterministic and the plant can wait for the samples of step k before it integrates.

Bad input (``fsw_plant.contract.checks``): a state with NaN or infinite values, arrays that do not
match ``name``, a non-normalized or negative stamp, a stamp more than ``past_tolerance`` s
before the last accepted one, or more than ``future_horizon`` s after it (the first sample may
carry any stamp, so a gust node can join a running plant), is rejected: nothing is published,
the node's state is unchanged, the rejection is
counted by kind and reported in ``/diagnostics`` (level WARN with the reason, in the first
report after it). A repeat of the last accepted stamp is served again (same numbers).

Realtime (``realtime:=true``): the node uses ``/clock`` (``use_sim_time`` is switched on) and
publishes one sample pair per ``dt`` of ROS time from a timer, stamped with the timer's time.

Parameters are SI (see ``PARAMETERS``); bad values are rejected in the on-set callback with a
reason. ``dt`` and ``realtime`` are read-only after start. The node exits with code 0 on SIGINT
or SIGTERM.
"""

from __future__ import annotations

import signal
import sys
from dataclasses import MISSING, dataclass, fields, replace
from types import FrameType

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import TwistStamped, Vector3Stamped
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import JointState

from fsw_gust.gusts import DRYDEN_HIGH_ALTITUDE_LENGTH_FT
from fsw_gust.signals import COMMAND_TYPES, GUST_TYPES, SignalConfig, SignalSource, validate
from fsw_plant.contract.checks import (
    KINDS,
    NS_PER_S,
    Rejection,
    StampPolicy,
    check_joint_state,
    format_ns,
    stamp_to_ns,
)
from fsw_plant.contract.units import M_PER_FT, gust_to_si
from fsw_plant.contract.wire import JointStateReader, VectorWriter, WireError
from fsw_plant.paper import DESIGN_VELOCITY, SHARP_GUST_FT_S, STICK_VARIANCE
from fsw_plant.parameters import load_parameters

NODE_NAME = "fsw_gust"
GUST_TOPIC = "/fsw/gust"
COMMAND_TOPIC = "/fsw/pitch_rate_command"
STATE_TOPIC = "/fsw/state"
GUST_FRAME = "base_link"
COMMAND_FRAME = "base_link_frd"
#: Lockstep traffic: reliable, deep enough that no sample is dropped while the plant waits.
LOCKSTEP_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)


@dataclass(frozen=True)
class ParameterSpec:
    """One declared parameter: description, numeric range (lo, hi) or None, read-only flag."""

    description: str
    limits: tuple[float, float] | None = None
    read_only: bool = False


PARAMETERS: dict[str, ParameterSpec] = {
    "gust_type": ParameterSpec(f"gust model: {', '.join(GUST_TYPES)}"),
    "gust_amplitude": ParameterSpec(
        "sharp pulse height / 1-cosine peak, m/s, positive up (paper: 8.73 ft/s = 2.661 m/s)",
        (-100.0, 100.0),
    ),
    "gust_start": ParameterSpec("simulation time the gust starts, s", (0.0, 1.0e6)),
    "pulse_width": ParameterSpec(
        "width of the sharp gust's rectangular pulse, s (impulse area = amplitude * width)",
        (1.0e-4, 10.0),
    ),
    "gust_length": ParameterSpec("total length L of the 1-cosine gust, m", (0.1, 1.0e5)),
    "velocity": ParameterSpec(
        "airspeed U for the 1-cosine and Dryden gusts, m/s", (1.0, 2000.0)
    ),
    "dryden_sigma": ParameterSpec("RMS vertical Dryden gust sigma_w, m/s", (0.0, 100.0)),
    "dryden_length": ParameterSpec("Dryden vertical scale length L_w, m", (0.1, 1.0e5)),
    "seed": ParameterSpec(
        "seed of the Dryden (seed) and stick (seed + 1) noise", (0, 2**31 - 2)
    ),
    "stick_noise": ParameterSpec("add Gauss-Markov pilot stick noise to the command"),
    "stick_variance": ParameterSpec(
        "stationary variance V of the stick noise, (rad/s)^2", (0.0, 10.0)
    ),
    "stick_tau": ParameterSpec("correlation time tau_n of the stick noise, s", (1.0e-3, 100.0)),
    "command_type": ParameterSpec(f"deterministic command: {', '.join(COMMAND_TYPES)}"),
    "command_amplitude": ParameterSpec(
        "step/doublet pitch-rate amplitude, rad/s, positive nose-up", (-10.0, 10.0)
    ),
    "command_start": ParameterSpec("simulation time the step/doublet starts, s", (0.0, 1.0e6)),
    "doublet_width": ParameterSpec("duration of each half of the doublet, s", (1.0e-3, 100.0)),
    "dt": ParameterSpec(
        "simulation sample interval, s (sample k is time k dt)", (1.0e-4, 1.0), read_only=True
    ),
    "realtime": ParameterSpec(
        "publish on a dt timer from /clock time instead of in lockstep with /fsw/state",
        read_only=True,
    ),
    "diagnostics_period": ParameterSpec(
        "period of /diagnostics, s (wall time)", (0.05, 60.0), read_only=True
    ),
    "past_tolerance": ParameterSpec(
        "accept /fsw/state stamps up to this far before the last accepted one, s "
        "(0: only a repeat of the last stamp)",
        (0.0, 1.0e6),
    ),
    "future_horizon": ParameterSpec(
        "reject /fsw/state stamps more than this far after the last accepted one, s (>= dt)",
        (1.0e-4, 1.0e6),
    ),
}
#: Defaults of the parameters that are not signal parameters (``SignalConfig``).
NODE_DEFAULTS: dict[str, object] = {
    "realtime": False,
    "diagnostics_period": 1.0,
    "past_tolerance": 0.0,
    "future_horizon": 1.0,
}


def signal_defaults() -> dict[str, object]:
    """Default of every ``SignalConfig`` field, SI: the dataclass's own, plus the paper's sharp
    gust and design velocity, the MIL-HDBK-1797 Dryden scale length, the paper's stick
    variance V and the fitted stick time constant (the stick the SAS is designed for)."""
    defaults = {f.name: f.default for f in fields(SignalConfig) if f.default is not MISSING}
    defaults.update(
        gust_amplitude=gust_to_si(SHARP_GUST_FT_S),
        velocity=DESIGN_VELOCITY * M_PER_FT,
        dryden_length=DRYDEN_HIGH_ALTITUDE_LENGTH_FT * M_PER_FT,
        stick_variance=STICK_VARIANCE,
        stick_tau=load_parameters().stick_time_constant,
    )
    return defaults


def default_config(**changes: object) -> SignalConfig:
    """The node's default ``SignalConfig`` (``signal_defaults``) with ``changes``."""
    return SignalConfig(**{**signal_defaults(), **changes})


def _descriptor(name: str, spec: ParameterSpec, default: object) -> ParameterDescriptor:
    descriptor = ParameterDescriptor(
        name=name, description=spec.description, read_only=spec.read_only
    )
    if spec.limits is not None:
        lo, hi = spec.limits
        if isinstance(default, int) and not isinstance(default, bool):
            descriptor.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=0)]
        else:
            descriptor.floating_point_range = [
                FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)
            ]
    return descriptor


class GustNode(Node):
    """Publishes gust and pitch-rate-command samples; see the module docstring for the contract."""

    def __init__(self, **kwargs) -> None:
        super().__init__(NODE_NAME, **kwargs)
        defaults = {**signal_defaults(), **NODE_DEFAULTS}
        for name, spec in PARAMETERS.items():
            self.declare_parameter(name, defaults[name], _descriptor(name, spec, defaults[name]))
        config = self._current_config()
        problems = validate(config) + self._policy_problems({})
        if problems:
            raise ValueError("invalid parameters: " + "; ".join(problems))
        self._source = SignalSource(config)
        self._policy = self._current_policy()
        self._published = 0
        self._rejected = 0
        self._last_rejection = ""
        self._last_ns: int | None = None
        self._repeated_samples = 0
        self._sample_rejections = dict.fromkeys(KINDS, 0)
        self._rejected_since_report = 0
        self._last_sample_rejection = ""

        self._gust_writer = VectorWriter(3, GUST_FRAME)
        self._command_writer = VectorWriter(6, COMMAND_FRAME)
        self._state_reader = JointStateReader()
        self._gust_pub = self.create_publisher(Vector3Stamped, GUST_TOPIC, LOCKSTEP_QOS)
        self._command_pub = self.create_publisher(TwistStamped, COMMAND_TOPIC, LOCKSTEP_QOS)
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.add_on_set_parameters_callback(self._check_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)

        self.realtime = bool(self.get_parameter("realtime").value)
        if self.realtime:
            self.set_parameters([Parameter("use_sim_time", Parameter.Type.BOOL, True)])
            self._timer = self.create_timer(config.dt, self._on_timer)
        else:
            self._state_sub = self.create_subscription(
                JointState, STATE_TOPIC, self._on_state, LOCKSTEP_QOS, raw=True
            )
        self._diagnostics_timer = self.create_timer(
            float(self.get_parameter("diagnostics_period").value),
            self._publish_diagnostics,
            clock=Clock(clock_type=ClockType.STEADY_TIME),
        )

    def _current_config(self) -> SignalConfig:
        return SignalConfig(
            **{name: self.get_parameter(name).value for name in SignalConfig.field_names()}
        )

    def _current_policy(self) -> StampPolicy:
        return StampPolicy.from_seconds(
            float(self.get_parameter("past_tolerance").value),
            float(self.get_parameter("future_horizon").value),
        )

    def _policy_problems(self, changes: dict[str, object]) -> list[str]:
        """What is wrong with the stamp policy after ``changes`` (name -> value)."""
        def value(name: str) -> object:
            return changes[name] if name in changes else self.get_parameter(name).value

        horizon, dt = value("future_horizon"), value("dt")
        if horizon < dt:
            return [f"future_horizon {horizon} s is shorter than one sample dt {dt} s"]
        return []

    def _check_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        names = SignalConfig.field_names()
        changes = {p.name: p.value for p in parameters if p.name in names}
        problems = validate(replace(self._current_config(), **changes))
        problems += self._policy_problems({p.name: p.value for p in parameters})
        if problems:
            self._rejected += 1
            self._last_rejection = "; ".join(problems)
            self.get_logger().warning(f"rejected parameter change: {self._last_rejection}")
            return SetParametersResult(successful=False, reason=self._last_rejection)
        return SetParametersResult(successful=True)

    def _apply_parameters(self, parameters: list[Parameter]) -> None:
        if any(p.name in SignalConfig.field_names() for p in parameters):
            self._source = SignalSource(self._current_config())
        if any(p.name in ("past_tolerance", "future_horizon") for p in parameters):
            self._policy = self._current_policy()

    def _publish(self, t_ns: int) -> None:
        gust, command = self._source.sample(t_ns * 1e-9)
        sec, nanosec = divmod(t_ns, NS_PER_S)
        self._gust_pub.publish(self._gust_writer.encode(sec, nanosec, (0.0, 0.0, gust)))
        self._command_pub.publish(self._command_writer.encode(
            sec, nanosec, (0.0, 0.0, 0.0, 0.0, command, 0.0)))
        self._published += 1
        self._last_ns = t_ns

    def _on_state(self, data: bytes) -> None:
        # Before its first sample the node may be joining a plant that is already running, so
        # any finite, non-negative first stamp is new (judged against a reference 1 ns before
        # it), as in the SAS; every later stamp is judged against the last accepted one.
        try:
            state = self._state_reader.decode(data)
        except WireError as exc:
            self._reject_sample(Rejection("malformed", str(exc)))
            return
        last = self._last_ns
        if last is None:
            first = stamp_to_ns(state.sec, state.nanosec)
            last = None if isinstance(first, Rejection) or first == 0 else first - 1
        verdict = check_joint_state(state, last, self._policy)
        if isinstance(verdict, Rejection):
            self._reject_sample(verdict)
            return
        t_ns, kind = verdict
        if kind == "repeat":
            self._repeated_samples += 1
        self._publish(t_ns)

    def _reject_sample(self, rejection: Rejection) -> None:
        self._sample_rejections[rejection.kind] += 1
        self._rejected_since_report += 1
        self._last_sample_rejection = f"{rejection.kind}: {rejection.reason}"
        self.get_logger().warning(
            f"rejected /fsw/state sample: {self._last_sample_rejection}",
            throttle_duration_sec=1.0,
        )

    def _on_timer(self) -> None:
        now = self.get_clock().now()
        if now.nanoseconds > 0:
            self._publish(now.nanoseconds)

    @property
    def rejected_samples(self) -> dict[str, int]:
        """Rejected /fsw/state samples so far, by kind (``sample_checks.KINDS``)."""
        return dict(self._sample_rejections)

    def diagnostic_status(self) -> DiagnosticStatus:
        """Current health: mode, signal types, samples published, rejected parameter changes
        and rejected /fsw/state samples (WARN if any arrived since the last report)."""
        c = self._source.config
        level = DiagnosticStatus.OK
        if self._rejected_since_report:
            level = DiagnosticStatus.WARN
            message = (
                f"rejected {self._rejected_since_report} /fsw/state samples since the last "
                f"report; last: {self._last_sample_rejection}"
            )
        elif self._published == 0:
            level = DiagnosticStatus.WARN
            message = "waiting for /clock" if self.realtime else "waiting for /fsw/state"
        else:
            message = f"{self._published} samples published"
        last = "" if self._last_ns is None else format_ns(self._last_ns)
        values = {
            "mode": "realtime" if self.realtime else "lockstep",
            "gust_type": c.gust_type,
            "command_type": c.command_type,
            "stick_noise": str(c.stick_noise),
            "samples_published": str(self._published),
            "last_sample_time_s": last,
            "rejected_parameter_changes": str(self._rejected),
            "last_rejection": self._last_rejection,
            "repeated_samples": str(self._repeated_samples),
            "rejected_samples": str(sum(self._sample_rejections.values())),
            **{f"rejected_samples_{k}": str(n) for k, n in self._sample_rejections.items()},
            "last_sample_rejection": self._last_sample_rejection,
        }
        return DiagnosticStatus(
            level=level,
            name=f"{NODE_NAME}: gust and command injection",
            message=message,
            hardware_id=NODE_NAME,
            values=[KeyValue(key=k, value=v) for k, v in values.items()],
        )

    def _publish_diagnostics(self) -> None:
        array = DiagnosticArray()
        array.header.stamp = self.get_clock().now().to_msg()
        array.status = [self.diagnostic_status()]
        self._diagnostics_pub.publish(array)
        self._rejected_since_report = 0


def main(args: list[str] | None = None) -> int:
    """Run the gust node until SIGINT or SIGTERM; returns the process exit code."""
    stop = False

    def request_stop(signum: int, frame: FrameType | None) -> None:
        nonlocal stop
        stop = True

    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    signal.signal(signal.SIGINT, request_stop)
    signal.signal(signal.SIGTERM, request_stop)
    executor = SingleThreadedExecutor()
    node = None
    try:
        try:
            node = GustNode()
        except (ValueError, InvalidParameterValueException, InvalidParameterTypeException) as error:
            print(f"fsw_gust: {error}", file=sys.stderr)
            return 2
        executor.add_node(node)
        while not stop and rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    finally:
        executor.shutdown(timeout_sec=1.0)
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
