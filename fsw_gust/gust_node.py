"""The gust node ``fsw_gust``: injects the vertical gust and the pilot's pitch-rate command.

Publishes ``/fsw/gust`` (geometry_msgs/Vector3Stamped, m/s, frame ``base_link``, ``vector.z``
= vertical gust, positive up; x and y are 0) and ``/fsw/pitch_rate_command``
(geometry_msgs/TwistStamped, frame ``base_link_frd``, ``twist.angular.y`` = commanded pitch
rate, rad/s, positive nose-up), and ``/diagnostics``.

Lockstep (default): the plant is the clock master. For every accepted ``/fsw/state`` sample
the node publishes exactly one gust and one command, both stamped with that state's stamp and
computed for that time (``fsw_gust.signals``): the output depends only on the parameters and
the stamp, so a run is reproducible and the plant can wait for the samples of step k.
Stamps (``fsw_plant.contract.checks.StampTracker``): the first may be any valid stamp (the
node can join a running plant); later ones more than ``past_tolerance`` s before the last
accepted or more than ``future_horizon`` s after it are refused; a repeat of the last is
served again (the same numbers). Malformed states (NaN/inf, arrays that do not match
``name``) are refused; nothing is published for them, and they are counted by kind.

Realtime (``realtime:=true``): the node uses ``/clock`` (``use_sim_time`` is switched on) and
publishes one sample pair per ``dt`` of ROS time from a timer, stamped with the timer's time.

Parameters (SI): ``SPECS`` (``--help`` lists them); the signal parameters are checked together
(``fsw_gust.signals.validate``) in the on-set callback.
"""

from __future__ import annotations

from dataclasses import MISSING, fields

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistStamped, Vector3Stamped
from rclpy.clock import Clock, ClockType
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from fsw_gust.gusts import DRYDEN_HIGH_ALTITUDE_LENGTH_FT
from fsw_gust.signals import COMMAND_TYPES, GUST_TYPES, SignalConfig, SignalSource, validate
from fsw_plant.contract import params, topics
from fsw_plant.contract.checks import (
    NS_PER_S,
    Rejection,
    RejectionLog,
    StampPolicy,
    StampTracker,
    check_joint_arrays,
    format_ns,
)
from fsw_plant.contract.diagnostics import MessageCounts, diagnostic_array
from fsw_plant.contract.param_spec import ParamSpec
from fsw_plant.contract.runtime import StopFlag, node_main
from fsw_plant.contract.units import M_PER_FT, gust_to_si
from fsw_plant.contract.wire import JointStateReader, VectorWriter, WireError
from fsw_plant.paper import DESIGN_VELOCITY, SHARP_GUST_FT_S, STICK_VARIANCE
from fsw_plant.parameters import load_parameters

NODE_NAME = "fsw_gust"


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


def _specs() -> tuple[ParamSpec, ...]:
    d = signal_defaults()
    return (
        ParamSpec("gust_type", d["gust_type"], "gust model", choices=GUST_TYPES),
        ParamSpec("gust_amplitude", d["gust_amplitude"], "sharp pulse height / 1-cosine peak, "
                  "positive up (paper: 8.73 ft/s = 2.661 m/s)", "m/s", -100.0, 100.0),
        ParamSpec("gust_start", d["gust_start"], "simulation time the gust starts", "s",
                  0.0, 1e6),
        ParamSpec("pulse_width", d["pulse_width"], "width of the sharp gust's rectangular "
                  "pulse (impulse area = amplitude * width)", "s", 1e-4, 10.0),
        ParamSpec("gust_length", d["gust_length"], "total length L of the 1-cosine gust", "m",
                  0.1, 1e5),
        ParamSpec("velocity", d["velocity"], "airspeed U for the 1-cosine and Dryden gusts",
                  "m/s", 1.0, 2000.0),
        ParamSpec("dryden_sigma", d["dryden_sigma"], "RMS vertical Dryden gust sigma_w", "m/s",
                  0.0, 100.0),
        ParamSpec("dryden_length", d["dryden_length"], "Dryden vertical scale length L_w", "m",
                  0.1, 1e5),
        ParamSpec("seed", d["seed"], "seed of the Dryden (seed) and stick (seed + 1) noise",
                  "", 0, 2**31 - 2),
        ParamSpec("stick_noise", d["stick_noise"], "add the Gauss-Markov pilot stick noise to "
                  "the command"),
        ParamSpec("stick_variance", d["stick_variance"], "stationary variance V of the stick "
                  "noise", "(rad/s)^2", 0.0, 10.0),
        ParamSpec("stick_tau", d["stick_tau"], "correlation time tau_n of the stick noise "
                  "(default: the fitted one)", "s", 1e-3, 100.0),
        ParamSpec("command_type", d["command_type"], "deterministic command",
                  choices=COMMAND_TYPES),
        ParamSpec("command_amplitude", d["command_amplitude"], "step/doublet pitch-rate "
                  "amplitude, positive nose-up", "rad/s", -10.0, 10.0),
        ParamSpec("command_start", d["command_start"], "simulation time the step/doublet "
                  "starts", "s", 0.0, 1e6),
        ParamSpec("doublet_width", d["doublet_width"], "duration of each half of the doublet",
                  "s", 1e-3, 100.0),
        ParamSpec("dt", d["dt"], "simulation sample interval (sample k is time k dt)", "s",
                  1e-4, 1.0, read_only=True),
        ParamSpec("realtime", False, "publish on a dt timer from /clock time instead of in "
                  "lockstep with /fsw/state", read_only=True),
        ParamSpec("diagnostics_period", 1.0, "period of /diagnostics (wall time)", "s", 0.05,
                  60.0, read_only=True),
        ParamSpec("past_tolerance", 0.0, "accept /fsw/state stamps up to this far before the "
                  "last accepted one (0: only a repeat of the last stamp)", "s", 0.0, 1e6),
        ParamSpec("future_horizon", 1.0, "refuse /fsw/state stamps more than this after the "
                  "last accepted one (>= dt)", "s", 1e-4, 1e6),
    )


SPECS = _specs()
SIGNAL_FIELDS = SignalConfig.field_names()


class GustNode(Node):
    """Publishes gust and pitch-rate-command samples; see the module docstring."""

    def __init__(self, context: Context | None = None, stop: StopFlag | None = None,
                 name: str = NODE_NAME, **kwargs) -> None:
        super().__init__(name, context=context, **kwargs)
        params.declare(self, SPECS)
        v = params.read_all(self, SPECS)
        problems = self._together(v)
        if problems:
            raise ValueError(f"parameter {problems}")
        self.source = SignalSource(self._config(v))
        self.stamps = StampTracker(v["future_horizon"], v["past_tolerance"])
        self.published = 0
        self.refused_changes = 0
        self.last_refusal = ""
        self.rejections = RejectionLog((topics.STATE,))
        self.add_on_set_parameters_callback(params.on_set(SPECS, self._together, self._refused))
        self.add_post_set_parameters_callback(self._apply)
        self._gust_writer = VectorWriter(3, topics.GUST_FRAME)
        self._command_writer = VectorWriter(6, topics.COMMAND_FRAME)
        self._state_reader = JointStateReader()
        self.messages = MessageCounts()
        qos = topics.DATA_QOS
        self._gust_pub = self.create_publisher(Vector3Stamped, topics.GUST, qos)
        self._command_pub = self.create_publisher(TwistStamped, topics.PITCH_RATE_COMMAND, qos)
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS,
                                                      topics.DIAGNOSTICS_DEPTH)
        self.realtime = v["realtime"]
        if self.realtime:
            self.set_parameters([Parameter("use_sim_time", Parameter.Type.BOOL, True)])
            self.create_timer(v["dt"], self._on_timer)
        else:
            self.create_subscription(JointState, topics.STATE, self._on_state, qos, raw=True)
        self.create_timer(v["diagnostics_period"], self._publish_diagnostics,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))

    # -- parameters ------------------------------------------------------------------------
    @staticmethod
    def _config(v: dict[str, object]) -> SignalConfig:
        return SignalConfig(**{name: v[name] for name in SIGNAL_FIELDS})

    def _together(self, changes: dict[str, object]) -> str:
        """Rules across parameters after ``changes``: the signal configuration, and a future
        horizon of at least one sample."""
        v = {**params.read_all(self, SPECS), **changes}
        problems = validate(self._config(v))
        if v["future_horizon"] < v["dt"]:
            problems.append(f"future_horizon {v['future_horizon']} s is shorter than one "
                            f"sample dt {v['dt']} s")
        return "; ".join(problems)

    def _refused(self, reason: str) -> None:
        self.refused_changes += 1
        self.last_refusal = reason
        self.get_logger().warning(f"rejected parameter change: {reason}")

    def _apply(self, parameters: list[Parameter]) -> None:
        v = params.read_all(self, SPECS)
        if any(p.name in SIGNAL_FIELDS for p in parameters):
            self.source = SignalSource(self._config(v))
        self.stamps.policy = StampPolicy.from_seconds(v["past_tolerance"], v["future_horizon"])

    # -- samples ---------------------------------------------------------------------------
    def _publish(self, t_ns: int) -> None:
        gust, command = self.source.sample(t_ns * 1e-9)
        sec, nanosec = divmod(t_ns, NS_PER_S)
        self._gust_pub.publish(self._gust_writer.encode(sec, nanosec, (0.0, 0.0, gust)))
        self._command_pub.publish(self._command_writer.encode(
            sec, nanosec, (0.0, 0.0, 0.0, 0.0, command, 0.0)))
        self.published += 1
        self.messages.published(topics.GUST)
        self.messages.published(topics.PITCH_RATE_COMMAND)

    def _on_state(self, data: bytes) -> None:
        self.messages.received(topics.STATE)
        try:
            state = self._state_reader.decode(data)
        except WireError as exc:
            return self._reject(Rejection("malformed", str(exc)))
        verdict = check_joint_arrays(state.name, state.position, state.velocity, state.effort) \
            or self.stamps.accept(state.sec, state.nanosec)
        if isinstance(verdict, Rejection):
            return self._reject(verdict)
        self._publish(verdict)
        return None

    def _reject(self, rejection: Rejection) -> None:
        line = self.rejections.add(topics.STATE, rejection)
        self.get_logger().warning(f"rejected {line}", throttle_duration_sec=1.0)

    def _on_timer(self) -> None:
        now = self.get_clock().now()
        if now.nanoseconds > 0:
            self._publish(now.nanoseconds)

    def _publish_diagnostics(self) -> None:
        level, message = "ok", f"{self.published} samples published"
        if self.rejections.since_report:
            level, message = "warn", self.rejections.summary()
        elif self.published == 0:
            level = "warn"
            message = "waiting for /clock" if self.realtime else f"waiting for {topics.STATE}"
        self.rejections.reported()
        c = self.source.config
        last = "" if self.stamps.last_ns is None else format_ns(self.stamps.last_ns)
        self._diagnostics_pub.publish(diagnostic_array(self, level, message, {
            "mode": "realtime" if self.realtime else "lockstep", "gust_type": c.gust_type,
            "command_type": c.command_type, "stick_noise": c.stick_noise,
            "samples_published": self.published, "last_sample_time_s": last,
            "rejected_parameter_changes": self.refused_changes,
            "last_rejection": self.last_refusal, "repeated_samples": self.stamps.repeats,
            **self.rejections.values(), **self.messages.values()}))


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run fsw_gust gust_node``."""
    return node_main(lambda ctx, stop: GustNode(ctx, stop), NODE_NAME, "gust_node", SPECS, args)


if __name__ == "__main__":
    raise SystemExit(main())
