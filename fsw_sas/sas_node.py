"""The SAS node ``fsw_sas``: the sampled output-feedback law of fsw_sas.sampled_data.

For each ``/fsw/measurements`` sample (or ``/fsw/state`` with ``feedback = state``, the
state-feedback variant) it publishes ``/fsw/surfaces`` (JointState, ``gains.surfaces`` in rad)
stamped with that sample's time. If a ``/fsw/pitch_rate_command`` publisher exists, it first
waits for the command with the same stamp (theta_c = ``twist.angular.y``, rad/s); otherwise
theta_c = 0.

Gains are parameters (paper's sign u = +G y, paper's units; converted from the SI topics in
fsw_plant.contract.units): ``gains.surfaces`` and ``gains.measurements`` (names), ``gains.G_y``
(surfaces x measurements, row-major), ``gains.G_thetac`` (surfaces), ``gains.feedthrough``
(measurements x surfaces, row-major, the design model's D used to solve the algebraic loop;
empty = none), ``gains.description``. They are validated together in the on-set callback
(finite, shapes, known names, solvable loop), so set them atomically. Default: the paper's
design point (1000 ft/s, rho = 25, canard, rigid design through u0, n_z, theta, q).
``velocity_ft_s`` (ft/s) is the airspeed the gains are for, set by the scheduler together
with them.

Reliability:

- Bad ``/fsw/measurements`` (or ``/fsw/state``) and ``/fsw/pitch_rate_command`` samples (NaN
  or inf, arrays that do not match ``name``, unknown, duplicate or missing names, a command
  frame other than ``base_link_frd``, malformed stamps, stamps before the last accepted sample
  or more than ``future_horizon`` s after it) are rejected before they touch the law's state,
  counted by topic and kind and reported as WARN with the reason. The first sample may carry
  any stamp >= 0 (a SAS may join a running plant).
- Command loss: a sample waiting for its command longer than ``command_timeout`` s (wall) is
  answered with theta_c = 0 and the SAS stops waiting for commands until one arrives (WARN).
- Actuators: ``limits.position`` (rad) and ``limits.rate`` (rad/s), order (flaperon, canard)
  as the plant's; commands beyond them are counted and reported as saturation (WARN); with
  ``limits.enabled`` they are clipped exactly as the plant clips them (fsw_plant.actuators), so
  the held u_{k-1} is what the plant applied.
- Bumpless gain changes: new gains with the same names are blended linearly from the old ones
  over ``blend_time`` s of sample time (fsw_sas.blend); a blend whose path passes through an
  unstable frozen closed loop (flexible model at ``velocity_ft_s``) is refused in the on-set
  callback. Before the first sample, and for gains with other names, the switch is immediate.
"""

from __future__ import annotations

import math
import time
from functools import lru_cache

import control
import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistStamped
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from fsw_plant.actuators import (
    DEFAULT_LIMITS,
    ActuatorLimits,
    apply_limits,
    limit_values_problem,
)
from fsw_plant.contract.checks import (
    NS_PER_S,
    Rejection,
    RejectionLog,
    StampPolicy,
    check_finite,
    check_joint_arrays,
    check_names,
    classify_stamp,
    stamp_to_ns,
)
from fsw_plant.contract.runtime import DATA_QOS, OK, WARN, StopFlag, diagnostic_array, status
from fsw_plant.contract.units import from_si, to_si
from fsw_plant.contract.wire import (
    JointSample,
    JointStateReader,
    JointStateWriter,
    VectorReader,
    WireError,
)
from fsw_plant.model import SURFACES, VELOCITY_RANGE, linearize
from fsw_sas.blend import BlendRefusedError, blend_fraction, require_stable_blend
from fsw_sas.gain_sets import KNOWN_SIGNALS, KNOWN_SURFACES, design_gain_set
from fsw_sas.implementation import ImplementationError, OutputFeedbackLaw
from fsw_sas.sampled_data import DiscreteLaw, discrete_law

GAIN_PARAMETERS = ("gains.surfaces", "gains.measurements", "gains.G_y", "gains.G_thetac",
                   "gains.feedthrough", "gains.description")
FEEDBACK = {"output": "/fsw/measurements", "state": "/fsw/state"}
COMMAND_TOPIC = "/fsw/pitch_rate_command"
COMMAND_FRAME = "base_link_frd"
#: Most commands kept for samples not yet received.
MAX_COMMANDS = 1000


@lru_cache(maxsize=16)
def _frozen_plant(velocity_ft_s: float) -> control.StateSpace:
    return linearize(velocity_ft_s, flexible=True)


def continuous_law(values: dict[str, object]) -> OutputFeedbackLaw:
    """The continuous law u = G_y y + G_thetac theta_c of checked ``gains.*`` values."""
    surfaces = tuple(values["gains.surfaces"])
    names = tuple(values["gains.measurements"])
    G_y = np.asarray(values["gains.G_y"], dtype=float).reshape(len(surfaces), len(names))
    return OutputFeedbackLaw(G_y=G_y, G_thetac=np.asarray(values["gains.G_thetac"], dtype=float),
                             surfaces=surfaces, outputs=names)


def blended_discrete_law(old: dict[str, object], new: dict[str, object], fraction: float
                         ) -> DiscreteLaw:
    """The sampled law of (1 - s) old + s new gains and feedthrough (same names; s in [0, 1])."""
    m, p = len(new["gains.surfaces"]), len(new["gains.measurements"])

    def mix(key: str, size: int) -> np.ndarray:
        a = np.asarray(old[key] or np.zeros(size), dtype=float)
        b = np.asarray(new[key] or np.zeros(size), dtype=float)
        return (1.0 - fraction) * a + fraction * b

    return discrete_law(mix("gains.G_y", m * p).reshape(m, p), mix("gains.G_thetac", m),
                        mix("gains.feedthrough", m * p).reshape(p, m))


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
        self.declare_parameter("velocity_ft_s", 1000.0, ParameterDescriptor(
            description="airspeed the gains are for, ft/s (set with the gains by the "
                        "scheduler); the frozen-loop check of a blend uses the model there"))
        self.declare_parameter("blend_time", 0.5, ParameterDescriptor(
            description="time over which new gains are blended in, s of sample time; 0 = "
                        "switch at once"))
        self.declare_parameter("command_timeout", 0.5, ParameterDescriptor(
            description="wall time a sample waits for its pitch-rate command, s"))
        self.declare_parameter("future_horizon", 1.0, ParameterDescriptor(
            description="reject samples stamped more than this after the last accepted one, s"))
        self.declare_parameter("dt", 0.001, ParameterDescriptor(
            description="the plant's sample time, s (for the rate limits)", read_only=True))
        self.declare_parameter("limits.enabled", False, ParameterDescriptor(
            description="clip the commands to limits.rate and limits.position as the plant does"))
        self.declare_parameter("limits.position", DEFAULT_LIMITS.position.tolist(),
                               ParameterDescriptor(description=(
                                   "surface position limits +-, rad (flaperon, canard)")))
        self.declare_parameter("limits.rate", DEFAULT_LIMITS.rate.tolist(), ParameterDescriptor(
            description="surface rate limits +-, rad/s (flaperon, canard)"))
        feedback = self.get_parameter("feedback").value
        if feedback not in FEEDBACK:
            raise ValueError(f"feedback must be one of {tuple(FEEDBACK)}, got {feedback!r}")
        self.rejections = 0
        self.last_rejection = ""
        self.answered = 0
        self.samples = RejectionLog((FEEDBACK[feedback], COMMAND_TOPIC))
        self.command_lost = False
        self.command_losses = 0
        self.saturated = 0
        self._saturated_since_report = 0
        self.blends = 0
        self.refused_blends = 0
        self._blend: tuple[dict[str, object], dict[str, object]] | None = None
        self._blend_start_ns: int | None = None
        self._last_ns: int | None = None
        self._pending_since = 0.0
        self._configure()
        self._values = {key: self.get_parameter(key).value for key in GAIN_PARAMETERS}
        self._install(self._values)
        self.add_on_set_parameters_callback(self._validate)
        self.add_post_set_parameters_callback(self._apply)
        self._commands: dict[int, float] = {}
        self._pending: tuple[int, JointSample] | None = None
        self._samples_reader = JointStateReader()
        self._command_reader = VectorReader(6)
        self._index_cache: tuple[tuple[str, ...], list[int]] | None = None

        self._pub = self.create_publisher(JointState, "/fsw/surfaces", DATA_QOS)
        self._pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.samples_topic = FEEDBACK[feedback]
        self.create_subscription(JointState, FEEDBACK[feedback], self._on_sample, DATA_QOS,
                                 raw=True)
        self._command_sub = self.create_subscription(TwistStamped, COMMAND_TOPIC,
                                                     self._on_command, DATA_QOS, raw=True)
        self.create_timer(1.0, self._publish_diagnostics)
        self.create_timer(0.02, self._on_command_watchdog)

    def _configure(self) -> None:
        p = self.get_parameter
        self.dt = float(p("dt").value)
        if not (math.isfinite(self.dt) and self.dt > 0.0):
            raise ValueError(f"dt must be a finite time > 0 s, got {self.dt!r}")
        self.limits_enabled = bool(p("limits.enabled").value)
        self.limits = ActuatorLimits(position=np.array(p("limits.position").value, dtype=float),
                                     rate=np.array(p("limits.rate").value, dtype=float))
        self._policy = StampPolicy.from_seconds(0.0, float(p("future_horizon").value))

    # -- gains --------------------------------------------------------------------------------
    def _install(self, values: dict[str, object]) -> None:
        law, surfaces, names = law_from_values(values)
        previous = dict(zip(getattr(self, "surfaces", ()), getattr(self, "u_prev", ()),
                            strict=True))
        self.law, self.surfaces, self.names = law, surfaces, names
        self.u_prev = np.array([previous.get(s, 0.0) for s in surfaces])
        self.description = str(values["gains.description"])
        self._index_cache = None
        self._checked_names: tuple[str, ...] | None = None
        self._surfaces_writer = JointStateWriter(surfaces)
        self._surface_limits = self._limits_of(surfaces)

    def _limits_of(self, surfaces: tuple[str, ...]) -> ActuatorLimits:
        """The actuator limits of ``surfaces`` (the law's rows)."""
        cols = [SURFACES.index(name) for name in surfaces]
        return ActuatorLimits(position=self.limits.position[cols], rate=self.limits.rate[cols])

    def _merged(self, params: list[Parameter]) -> dict[str, object]:
        values = {key: self.get_parameter(key).value for key in GAIN_PARAMETERS}
        values.update({p.name: p.value for p in params if p.name in GAIN_PARAMETERS})
        return values

    def _validate(self, params: list[Parameter]) -> SetParametersResult:
        for param in params:
            reason = _parameter_problem(param.name, param.value)
            if reason:
                self.rejections += 1
                self.last_rejection = reason
                self.get_logger().warning(f"rejected parameter: {reason}")
                return SetParametersResult(successful=False, reason=reason)
        if not any(p.name in GAIN_PARAMETERS for p in params):
            return SetParametersResult(successful=True)
        try:
            values = self._merged(params)
            law_from_values(values)
            if self._blends(values):
                velocity = next((float(p.value) for p in params if p.name == "velocity_ft_s"),
                                float(self.get_parameter("velocity_ft_s").value))
                require_stable_blend(_frozen_plant(velocity),
                                     continuous_law(self._current_values()),
                                     continuous_law(values))
        except BlendRefusedError as err:
            self.refused_blends += 1
            self.rejections += 1
            self.last_rejection = f"{err} (at {velocity:g} ft/s)"
            self.get_logger().warning(f"rejected gains: {self.last_rejection}")
            return SetParametersResult(successful=False, reason=self.last_rejection)
        except (ValueError, TypeError, ImplementationError) as err:
            self.rejections += 1
            self.last_rejection = str(err)
            self.get_logger().warning(f"rejected gains: {err}")
            return SetParametersResult(successful=False, reason=str(err))
        return SetParametersResult(successful=True)

    def _blends(self, values: dict[str, object]) -> bool:
        """Whether a change to ``values`` is blended in (else it switches at once)."""
        return (float(self.get_parameter("blend_time").value) > 0.0 and self.answered > 0
                and tuple(values["gains.surfaces"]) == self.surfaces
                and tuple(values["gains.measurements"]) == self.names)

    def _apply(self, params: list[Parameter]) -> None:
        self._configure()
        self._surface_limits = self._limits_of(self.surfaces)
        if any(p.name in GAIN_PARAMETERS for p in params):
            values = {key: self.get_parameter(key).value for key in GAIN_PARAMETERS}
            if self._blends(values):
                old = self._current_values()
                self._blend, self._blend_start_ns = (old, values), None
                self.blends += 1
                self._values = values
                self.description = str(values["gains.description"])
                self.get_logger().info(f"blending over {self.get_parameter('blend_time').value}"
                                       f" s to: {self.description}")
                return
            self._blend = None
            self._values = values
            self._install(values)
            self.get_logger().info(f"gains now: {self.description}")

    def _current_values(self) -> dict[str, object]:
        """The gains in force now (mid-blend: the blend at its current fraction)."""
        if self._blend is None:
            return dict(self._values)
        old, new = self._blend
        s = self._fraction(self._last_ns or 0)
        out = dict(new)
        for key in ("gains.G_y", "gains.G_thetac", "gains.feedthrough"):
            size = len(new["gains.G_y"]) if key != "gains.G_thetac" else len(new["gains.surfaces"])
            a = np.asarray(old[key] or np.zeros(size), dtype=float)
            b = np.asarray(new[key] or np.zeros(size), dtype=float)
            out[key] = ((1.0 - s) * a + s * b).tolist()
        return out

    def _fraction(self, t_ns: int) -> float:
        if self._blend_start_ns is None:
            return 0.0
        return blend_fraction((t_ns - self._blend_start_ns) / NS_PER_S,
                              float(self.get_parameter("blend_time").value))

    def _law_at(self, t_ns: int) -> DiscreteLaw:
        """The law for the sample at ``t_ns``: the blend's, or the installed one."""
        if self._blend is None:
            return self.law
        if self._blend_start_ns is None:
            self._blend_start_ns = t_ns
        s = self._fraction(t_ns)
        old, new = self._blend
        if s >= 1.0:
            self._blend = None
            self._install(new)
            self.get_logger().info(f"gains now: {self.description}")
            return self.law
        return blended_discrete_law(old, new, s)

    # -- samples ------------------------------------------------------------------------------
    def _indices(self, names: tuple[str, ...]) -> list[int]:
        if self._index_cache is None or self._index_cache[0] != names:
            missing = [y for y in self.names if y not in names]
            if missing:
                raise KeyError(f"input has no {', '.join(missing)}")
            self._index_cache = (names, [names.index(y) for y in self.names])
        return self._index_cache[1]

    def _reject(self, topic: str, rejection: Rejection) -> None:
        line = self.samples.add(topic, rejection)
        self.get_logger().warning(f"rejected {line}", throttle_duration_sec=1.0)

    def _check_stamp(self, sec: int, nanosec: int) -> tuple[int, str] | Rejection:
        t_ns = stamp_to_ns(sec, nanosec)
        if isinstance(t_ns, Rejection):
            return t_ns
        if self._last_ns is None:
            return t_ns, "new"
        verdict = classify_stamp(t_ns, self._last_ns, self._policy)
        return verdict if isinstance(verdict, Rejection) else (t_ns, verdict)

    def _on_command(self, data: bytes) -> None:
        try:
            msg = self._command_reader.decode(data)
        except WireError as exc:
            self._reject(COMMAND_TOPIC, Rejection("malformed", str(exc)))
            return
        problem = check_finite("twist", msg.values)
        if problem is None and msg.frame_id != COMMAND_FRAME:
            problem = Rejection("malformed", f"frame_id {msg.frame_id!r} is not {COMMAND_FRAME}")
        verdict = self._check_stamp(msg.sec, msg.nanosec)
        if problem is None and isinstance(verdict, Rejection):
            problem = verdict
        if problem is not None:
            self._reject(COMMAND_TOPIC, problem)
            return
        stamp = verdict[0]
        if self.command_lost:
            self.command_lost = False
            self.get_logger().info("pitch-rate commands are back")
        if len(self._commands) >= MAX_COMMANDS:
            self._commands.pop(min(self._commands))
        self._commands[stamp] = msg.values[4]
        pending = self._pending
        if pending is not None and pending[0] == stamp:
            self._pending = None
            self._answer(pending[1], pending[0], self._commands.pop(stamp))

    def _on_sample(self, data: bytes) -> None:
        topic = self.samples_topic
        try:
            msg = self._samples_reader.decode(data)
        except WireError as exc:
            self._reject(topic, Rejection("malformed", str(exc)))
            return
        problem = check_joint_arrays(msg.name, msg.position, msg.velocity, msg.effort)
        if problem is None and msg.name is not self._checked_names:
            problem = check_names(msg.name, KNOWN_SIGNALS, self.names)
            if problem is None:
                self._checked_names = msg.name
        verdict = problem or self._check_stamp(msg.sec, msg.nanosec)
        if isinstance(verdict, Rejection):
            self._reject(topic, verdict)
            return
        stamp = verdict[0]
        self._last_ns = stamp
        for old in [s for s in self._commands if s < stamp]:
            del self._commands[old]
        theta_c = self._commands.pop(stamp, None)
        if theta_c is None:
            if not self.command_lost and self._command_source():
                self._pending = (stamp, msg)
                self._pending_since = time.monotonic()
                return
            theta_c = 0.0
        self._pending = None
        self._answer(msg, stamp, theta_c)

    def _command_source(self) -> bool:
        """Whether a pitch-rate command publisher exists: matched to our subscription (cheap,
        every sample), or, before the match, discovered in the graph."""
        return (self._command_sub.get_publisher_count() > 0
                or self.count_publishers(COMMAND_TOPIC) > 0)

    def _on_command_watchdog(self) -> None:
        if self._pending is None:
            return
        waited = time.monotonic() - self._pending_since
        if waited < float(self.get_parameter("command_timeout").value):
            return
        stamp, msg = self._pending
        self._pending = None
        self.command_lost = True
        self.command_losses += 1
        self.get_logger().warning(f"no pitch-rate command for t = {stamp * 1e-9:.6f} s after "
                                  f"{waited:.3f} s: theta_c = 0 until commands arrive")
        self._answer(msg, stamp, 0.0)

    def _answer(self, msg: JointSample, stamp: int, theta_c: float) -> None:
        index = self._indices(msg.name)
        y = from_si(self.names, [msg.position[i] for i in index])
        law = self._law_at(stamp)
        u = law.command(y, self.u_prev, theta_c)
        u = self._limit(u)
        self.u_prev = u
        self._pub.publish(self._surfaces_writer.encode(msg.sec, msg.nanosec,
                                                     to_si(self.surfaces, u).tolist()))
        self.answered += 1

    def _limit(self, u: np.ndarray) -> np.ndarray:
        """Count (and with limits.enabled clip) commands beyond the actuator limits."""
        result = apply_limits(u, self.u_prev, self.dt, self._surface_limits)
        if result.saturated:
            self.saturated += 1
            self._saturated_since_report += 1
        return result.applied if self.limits_enabled else u

    def _publish_diagnostics(self) -> None:
        level, message = OK, f"gains: {self.description}"
        if self.samples.since_report:
            level = WARN
            message = (f"rejected {self.samples.since_report} samples since the last report; "
                       f"last: {self.samples.last}")
        elif self._saturated_since_report:
            level = WARN
            message = f"surface saturation on {self._saturated_since_report} commands"
        elif self.command_lost:
            level, message = WARN, "no pitch-rate commands: theta_c = 0"
        elif self.rejections:
            level = WARN
        self.samples.reported()
        self._saturated_since_report = 0
        self._pub_diag.publish(diagnostic_array(self, [status(self, level, message, {
            "active_gain_set": self.description, "answered": self.answered,
            "velocity_ft_s": self.get_parameter("velocity_ft_s").value,
            "blending": self._blend is not None, "blends": self.blends,
            "refused_blends": self.refused_blends, "saturated_commands": self.saturated,
            "limits_enabled": self.limits_enabled, "command_lost": self.command_lost,
            "command_losses": self.command_losses,
            "command_publishers": self._command_sub.get_publisher_count(),
            "rejected_gain_sets": self.rejections, "last_rejection": self.last_rejection,
            **self.samples.values()})]))


def _parameter_problem(name: str, value: object) -> str:
    """Why ``value`` is not acceptable for the non-gain parameter ``name`` ('' if it is)."""
    if name == "velocity_ft_s" and not (isinstance(value, float)
                                        and VELOCITY_RANGE[0] <= value <= VELOCITY_RANGE[1]):
        return (f"velocity_ft_s must be a float in [{VELOCITY_RANGE[0]:g}, "
                f"{VELOCITY_RANGE[1]:g}] ft/s, got {value!r}")
    if name in ("blend_time", "command_timeout", "future_horizon"):
        low_ok = value >= 0.0 if name == "blend_time" else value > 0.0
        if not (isinstance(value, float) and math.isfinite(value) and low_ok):
            return f"{name} must be a finite float {'>=' if name == 'blend_time' else '>'} 0 s"
    if name == "limits.enabled" and not isinstance(value, bool):
        return "limits.enabled must be a bool"
    if name in ("limits.position", "limits.rate"):
        return limit_values_problem(name, value, len(SURFACES))
    return ""


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run fsw_sas sas_node``."""
    from fsw_plant.contract.runtime import run
    return run([lambda ctx, stop: SasNode(ctx, stop)], args=args)


if __name__ == "__main__":
    raise SystemExit(main())
