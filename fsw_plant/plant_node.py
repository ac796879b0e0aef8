"""The plant node ``fsw_plant``: the linear FSW aircraft stepped exactly (ZOH) at dt.

Topics (SI, REP 103; conversions in fsw_plant.contract.units), every message stamped with the sim
time t_k = k dt of its sample:

- publishes ``/clock`` (t_k), ``/fsw/state`` (JointState, name = state names, position = x_k),
  ``/fsw/measurements`` (JointState, all model outputs y_k: u0, n_z, theta, q [, Z_T, Z_T_dot]),
  ``/diagnostics`` (1 Hz wall and at every lockstep timeout);
- subscribes ``/fsw/surfaces`` (JointState, flaperon/canard rad) and ``/fsw/gust``
  (Vector3Stamped, z = vertical gust m/s, positive up).

Sampled-data convention: ``y_k = C x_k + D v_{k-1}``, the surfaces and gust still held from the
previous step when t_k is sampled; the sample v_k received for t_k is held over [t_k, t_k+1).

Lockstep protocol (``mode = lockstep``): the plant publishes clock, state and measurements of
step k, then advances to k+1 only when surfaces stamped t_k have arrived and, if any
``/fsw/gust`` publisher exists at that moment, the gust stamped t_k. Messages with other stamps
are ignored. Step 0 is published ``start_delay`` s after a ``/fsw/measurements`` subscriber and a
``/fsw/surfaces`` publisher (and, with ``expect_gust``, a ``/fsw/gust`` publisher) are
discovered. If nothing arrives within ``lockstep_timeout`` s of wall time the plant logs it,
publishes an ERROR on /diagnostics and republishes step k (a late peer can still answer).

Realtime (``mode = realtime``): once the same peers are discovered (and ``start_delay`` has
passed), a wall timer at dt advances with whatever surfaces/gust were last received; a step
whose surfaces were not back before the next tick counts as missed, a reply arriving after that
as late; measurement-to-surface latency is reported on /diagnostics.

Parameters: ``velocity_ft_s`` (ft/s, the paper's unit, settable at run time: re-linearizes and
re-discretizes, the state is kept), ``flexible``, ``dt`` (s), ``mode``, ``duration`` (s of sim
time, 0 = forever), ``initial_state`` (paper's units in state order, empty = trim),
``lockstep_timeout`` (s wall), ``expect_gust``, ``min_state_subscribers``, ``start_delay``
(s wall), ``exit_at_end``,
``aircraft_file`` / ``parameters_file`` (JSON; empty = the packaged data; a bad file stops the
node at start-up with one line naming file and field).

Reliability:

- Bad samples on ``/fsw/surfaces`` and ``/fsw/gust`` (NaN/inf, arrays that do not match
  ``name``, unknown, duplicate or no names, malformed stamps, stamps other than the current
  lockstep step) are rejected before they touch the state, counted by topic and kind and
  reported as WARN with the reason (fsw_plant.contract.checks).
- Watchdog: no surfaces for ``lockstep_timeout`` s (lockstep) or for ``watchdog_steps``
  consecutive ticks (realtime) is a silent SAS: ERROR on /diagnostics, the ``failsafe``
  surfaces (``hold`` the last applied, or ``neutral`` = 0 rad) are held, lockstep republishes
  step k every ``lockstep_timeout`` s without advancing, and resumes when a SAS answers.
- Gust loss: the surfaces of step k arrived but no gust for ``gust_timeout`` s (a killed gust
  node's publisher outlives it in discovery): the step is flown with no gust and the plant stops
  waiting for gusts until one arrives again (WARN).
- Actuators: with ``limits.enabled`` the applied surfaces are clipped to ``limits.rate``
  (rad/s) and then ``limits.position`` (rad), order (flaperon, canard) (fsw_plant.actuators);
  limited steps are counted and reported (WARN).
- Departure: a state beyond ``departure.alpha`` (rad), ``departure.q`` (rad/s),
  ``departure.z_t`` (-) or non-finite stops the integration (ERROR, one log line); that state
  is not published.
"""

from __future__ import annotations

import math
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.context import Context
from rclpy.exceptions import ParameterUninitializedException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from fsw_plant.actuators import (
    DEFAULT_LIMITS,
    ActuatorLimits,
    apply_limits,
    limit_values_problem,
)
from fsw_plant.aircraft import load_aircraft
from fsw_plant.contract.checks import (
    Rejection,
    RejectionLog,
    check_finite,
    check_joint_arrays,
    check_names,
    lockstep_stamp,
    stamp_to_ns,
)
from fsw_plant.contract.runtime import DATA_QOS, ERROR, OK, WARN, StopFlag, diagnostic_array, status
from fsw_plant.contract.units import from_si, gust_from_si, split_ns, to_si
from fsw_plant.contract.wire import (
    JointSample,
    JointStateReader,
    JointStateWriter,
    VectorReader,
    WireError,
    encode_clock,
)
from fsw_plant.discrete import discretize
from fsw_plant.envelope import DepartureBounds, departure
from fsw_plant.latency import LatencyHistogram
from fsw_plant.model import INPUTS, SURFACES, VELOCITY_RANGE, linearize
from fsw_plant.parameters import load_parameters

MODES = ("lockstep", "realtime")
FAILSAFES = ("hold", "neutral")
TOPICS = ("/fsw/surfaces", "/fsw/gust")
_BOUNDS = DepartureBounds()
_GUST = INPUTS.index("gust")
_SURFACE_COLUMNS = {name: INPUTS.index(name) for name in SURFACES}


def _descriptor(text: str, low: float | None = None, high: float | None = None,
                read_only: bool = False) -> ParameterDescriptor:
    ranges = [FloatingPointRange(from_value=low, to_value=high)] if low is not None else []
    return ParameterDescriptor(description=text, floating_point_range=ranges,
                               read_only=read_only)


class PlantNode(Node):
    """Thin ROS adapter around fsw_plant.model/discrete; see the module docstring."""

    def __init__(self, context: Context | None = None, stop: StopFlag | None = None,
                 name: str = "fsw_plant", **kwargs) -> None:
        super().__init__(name, context=context, **kwargs)
        self._stop = stop
        self.declare_parameter("velocity_ft_s", 1000.0, _descriptor(
            "true airspeed, ft/s (the paper's unit); settable at run time", *VELOCITY_RANGE))
        self.declare_parameter("flexible", True, ParameterDescriptor(
            description="true: 6-state model with wing bending; false: rigid 4-state",
            read_only=True))
        self.declare_parameter("dt", 0.001, _descriptor("sample time, s", 1e-5, 0.1, True))
        self.declare_parameter("mode", "lockstep", ParameterDescriptor(
            description="lockstep (advance when the SAS answered) or realtime (wall timer)",
            read_only=True, additional_constraints="one of: lockstep, realtime"))
        self.declare_parameter("duration", 0.0, _descriptor(
            "sim time after which the plant stops stepping, s; 0 = run forever", 0.0, 1e6))
        self.declare_parameter("initial_state", Parameter.Type.DOUBLE_ARRAY, ParameterDescriptor(
            description="x_0 in the paper's units, state order; empty = zeros (trim)",
            type=ParameterType.PARAMETER_DOUBLE_ARRAY, read_only=True))
        self.declare_parameter("lockstep_timeout", 1.0, _descriptor(
            "wall time without an answer before a lockstep timeout is reported, s", 0.01, 3600.0))
        self.declare_parameter("expect_gust", False, ParameterDescriptor(
            description="do not publish step 0 before a /fsw/gust publisher exists",
            read_only=True))
        self.declare_parameter("min_state_subscribers", 0, ParameterDescriptor(
            description="do not publish step 0 before /fsw/state has this many "
            "subscribers (observers such as a recorder or a test probe miss nothing)",
            integer_range=[IntegerRange(from_value=0, to_value=100, step=1)], read_only=True))
        self.declare_parameter("start_delay", 0.2, _descriptor(
            "wall time between discovering the peers and publishing step 0, so "
            "that every discovered endpoint is matched, s", 0.0, 60.0, True))
        self.declare_parameter("exit_at_end", True, ParameterDescriptor(
            description="ask the process to exit when duration is reached", read_only=True))
        self.declare_parameter("aircraft_file", "", ParameterDescriptor(
            description="aircraft JSON (Table 1 data); empty = the packaged file",
            read_only=True))
        self.declare_parameter("parameters_file", "", ParameterDescriptor(
            description="fitted model-parameter JSON; empty = the packaged file",
            read_only=True))
        self.declare_parameter("gust_timeout", 0.5, _descriptor(
            "lockstep: wall time the plant waits for the gust once the surfaces are in; then "
            "it flies on with no gust until a gust arrives again, s", 0.001, 3600.0))
        self.declare_parameter("watchdog_steps", 3, ParameterDescriptor(
            description="realtime: consecutive ticks without surfaces before the failsafe"))
        self.declare_parameter("failsafe", "hold", ParameterDescriptor(
            description="surfaces while the SAS is silent: hold (last applied) or neutral (0)",
            additional_constraints="one of: hold, neutral"))
        self.declare_parameter("limits.enabled", False, ParameterDescriptor(
            description="clip the applied surfaces to limits.rate and limits.position"))
        self.declare_parameter("limits.position", DEFAULT_LIMITS.position.tolist(),
                               ParameterDescriptor(description=(
                                   "surface position limits +-, rad (flaperon, canard)")))
        self.declare_parameter("limits.rate", DEFAULT_LIMITS.rate.tolist(), ParameterDescriptor(
            description="surface rate limits +-, rad/s (flaperon, canard)"))
        for key, value, text in (("alpha", _BOUNDS.alpha, "|alpha| bound, rad"),
                                 ("q", _BOUNDS.q, "|q| bound, rad/s"),
                                 ("z_t", _BOUNDS.z_t, "|Z_T| bound (tip over semispan)")):
            self.declare_parameter(f"departure.{key}", value, _descriptor(
                f"departure: {text}; beyond it the plant stops integrating", 1e-6, 1e6))
        self.add_on_set_parameters_callback(self._validate)
        self.add_post_set_parameters_callback(self._apply)

        p = self.get_parameter
        self.aircraft = load_aircraft(p("aircraft_file").value or None)
        self.model_parameters = load_parameters(p("parameters_file").value or None)
        self._configure_reliability()
        self.mode = p("mode").value
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {self.mode!r}")
        self.flexible = bool(p("flexible").value)
        self.dt_ns = round(float(p("dt").value) * 1e9)
        self.dt = self.dt_ns * 1e-9
        self._relinearize(float(p("velocity_ft_s").value))
        try:
            x0 = np.array(p("initial_state").value, dtype=float)
        except ParameterUninitializedException:
            x0 = np.zeros(len(self.states))
        if x0.shape != (len(self.states),) or not np.all(np.isfinite(x0)):
            raise ValueError(f"initial_state needs {len(self.states)} finite values "
                             f"({', '.join(self.states)})")
        self.x = x0
        self.v_held = np.zeros(len(INPUTS))
        self.k = 0
        self.finished = False
        self.started = False
        self.started_at = time.monotonic()
        self.timeouts = 0
        self.missed = 0
        self.late = 0
        self.latencies = LatencyHistogram()
        self._surfaces: np.ndarray | None = None
        self._gust: float | None = None
        self._published_at: dict[int, float] = {}
        self._last_publish = time.monotonic()
        self._created = time.monotonic()
        self._ready_since: float | None = None
        self._timeout_reason = ""
        self.rejections = RejectionLog(TOPICS)
        self.failsafe_active = False
        self.failsafe_since: float | None = None
        self.recoveries: list[float] = []
        self.gust_lost = False
        self.gust_losses = 0
        self.departed = ""
        self.limited_position = 0
        self.limited_rate = 0
        self._limited_since_report = 0
        self._missed_in_row = 0

        self._state_writer = JointStateWriter(self.states)
        self._meas_writer = JointStateWriter(self.outputs)
        self._surfaces_reader = JointStateReader()
        self._gust_reader = VectorReader(3)
        self._surface_names: tuple[str, ...] | None = None
        self._pub_clock = self.create_publisher(Clock, "/clock", DATA_QOS)
        self._pub_state = self.create_publisher(JointState, "/fsw/state", DATA_QOS)
        self._pub_meas = self.create_publisher(JointState, "/fsw/measurements", DATA_QOS)
        self._pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.create_subscription(JointState, "/fsw/surfaces", self._on_surfaces, DATA_QOS,
                                 raw=True)
        self._gust_sub = self.create_subscription(Vector3Stamped, "/fsw/gust", self._on_gust,
                                                  DATA_QOS, raw=True)
        self.create_timer(1.0, self._publish_diagnostics)
        timeout = float(p("lockstep_timeout").value)
        self._watchdog = self.create_timer(min(0.05, timeout / 4.0), self._on_watchdog)

    # -- model ------------------------------------------------------------------------------
    def _configure_reliability(self) -> None:
        p = self.get_parameter
        self.limits_enabled = bool(p("limits.enabled").value)
        self.limits = ActuatorLimits(position=np.array(p("limits.position").value, dtype=float),
                                     rate=np.array(p("limits.rate").value, dtype=float))
        self.bounds = DepartureBounds(alpha=float(p("departure.alpha").value),
                                      q=float(p("departure.q").value),
                                      z_t=float(p("departure.z_t").value))
        self.duration_ns = round(float(p("duration").value) * 1e9)

    def _relinearize(self, velocity_ft_s: float) -> None:
        plant = linearize(velocity_ft_s, flexible=self.flexible, aircraft=self.aircraft,
                          parameters=self.model_parameters)
        self.velocity_ft_s = velocity_ft_s
        self.states = tuple(plant.state_labels)
        self.outputs = tuple(plant.output_labels)
        self.C, self.D = np.asarray(plant.C), np.asarray(plant.D)
        self.Ad, self.Bd = discretize(plant.A, plant.B, self.dt)

    def _validate(self, params: list[Parameter]) -> SetParametersResult:
        for param in params:
            if param.name == "velocity_ft_s":
                v = param.value
                if not isinstance(v, float) or not VELOCITY_RANGE[0] <= v <= VELOCITY_RANGE[1]:
                    return SetParametersResult(successful=False, reason=(
                        f"velocity_ft_s must be a float in [{VELOCITY_RANGE[0]:g}, "
                        f"{VELOCITY_RANGE[1]:g}] ft/s, got {v!r}"))
            elif param.name == "duration" and not (isinstance(param.value, float)
                                                   and 0.0 <= param.value < math.inf):
                return SetParametersResult(successful=False,
                                           reason="duration must be a float >= 0 s")
            elif param.name == "lockstep_timeout" and not (isinstance(param.value, float)
                                                           and param.value > 0.0):
                return SetParametersResult(successful=False,
                                           reason="lockstep_timeout must be a float > 0 s")
            else:
                reason = _reliability_problem(param.name, param.value)
                if reason:
                    return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    def _apply(self, params: list[Parameter]) -> None:
        for param in params:
            if param.name == "velocity_ft_s" and hasattr(self, "Ad"):
                self._relinearize(float(param.value))
        if hasattr(self, "limits"):
            self._configure_reliability()

    # -- stepping ---------------------------------------------------------------------------
    @property
    def t_ns(self) -> int:
        """Sim time of the current sample k, ns."""
        return self.k * self.dt_ns

    def measurement(self) -> np.ndarray:
        """y_k = C x_k + D v_{k-1} in the paper's units (all outputs)."""
        return self.C @ self.x + self.D @ self.v_held

    def _publish_sample(self) -> None:
        sec, nanosec = split_ns(self.t_ns)
        if self._pub_clock.get_subscription_count() > 0:
            self._pub_clock.publish(encode_clock(sec, nanosec))
        y = to_si(self.outputs, self.measurement()).tolist()
        meas = self._meas_writer.encode(sec, nanosec, y)
        state = self._state_writer.encode(sec, nanosec, to_si(self.states, self.x).tolist())
        self._last_publish = time.monotonic()
        self._published_at[self.k] = time.perf_counter()
        self._pub_meas.publish(meas)
        self._pub_state.publish(state)

    def _limited(self, surfaces: np.ndarray) -> np.ndarray:
        """The surfaces (rad, INPUTS order) after the actuator limits, counting active ones."""
        if not self.limits_enabled:
            return surfaces
        cols = list(_SURFACE_COLUMNS.values())
        out = surfaces.copy()
        result = apply_limits(surfaces[cols], self.v_held[cols], self.dt, self.limits)
        out[cols] = result.applied
        self.limited_position += int(np.any(result.position_limited))
        self.limited_rate += int(np.any(result.rate_limited))
        self._limited_since_report += int(result.saturated)
        return out

    def _advance(self, surfaces: np.ndarray, gust_ft_s: float) -> None:
        v = self._limited(surfaces)
        v[_GUST] = gust_ft_s
        x_next = self.Ad @ self.x + self.Bd @ v
        reason = departure(self.states, x_next, self.bounds)
        if reason is not None:
            self._depart(f"departure at t = {(self.t_ns + self.dt_ns) * 1e-9:.6f} s "
                         f"(step {self.k + 1}): {reason}; integration stopped")
            return
        self.x = x_next
        self.v_held = v
        self._published_at.pop(self.k - 1, None)
        self.k += 1
        if self.duration_ns > 0 and self.t_ns >= self.duration_ns:
            self.finished = True
        self._publish_sample()
        if self.finished:
            self._finish()

    def _depart(self, reason: str) -> None:
        self.departed = reason
        self.finished = True
        self.get_logger().error(reason)
        for timer in (getattr(self, "_ticker", None), getattr(self, "_watchdog", None)):
            if timer is not None:
                timer.cancel()
        self._publish_diagnostics()

    def _finish(self) -> None:
        self.finished_at = time.monotonic()
        wall = self.finished_at - self.started_at
        self.get_logger().info(f"duration reached at t = {self.t_ns * 1e-9:.6f} s, "
                               f"{self.k} steps in {wall:.3f} s wall "
                               f"({self.k / wall:.0f} steps/s)")
        for timer in (getattr(self, "_ticker", None), getattr(self, "_watchdog", None)):
            if timer is not None:
                timer.cancel()
        self._publish_diagnostics()
        if self._stop is not None and self.get_parameter("exit_at_end").value:
            self._stop.set()

    def _reject(self, topic: str, rejection: Rejection) -> None:
        line = self.rejections.add(topic, rejection)
        self.get_logger().warning(f"rejected {line}", throttle_duration_sec=1.0)

    def _check_stamp(self, sec: int, nanosec: int, current: bool) -> int | Rejection:
        """The stamp in ns, or why it is not usable (lockstep: it must be step k's)."""
        t_ns = stamp_to_ns(sec, nanosec)
        if isinstance(t_ns, Rejection) or not current:
            return t_ns
        problem = lockstep_stamp(t_ns, self.t_ns)
        return t_ns if problem is None else problem

    def _surface_vector(self, msg: JointSample) -> np.ndarray | Rejection:
        if msg.name is not self._surface_names:
            problem = check_names(msg.name, SURFACES)
            if problem is not None:
                return problem
            self._surface_names = msg.name
        problem = check_joint_arrays(msg.name, msg.position, msg.velocity, msg.effort)
        if problem is not None:
            return problem
        u = self.v_held.copy()
        u[_GUST] = 0.0
        for name, value in zip(msg.name, from_si(msg.name, msg.position), strict=True):
            u[_SURFACE_COLUMNS[name]] = value
        return u

    def _on_surfaces(self, data: bytes) -> None:
        try:
            msg = self._surfaces_reader.decode(data)
        except WireError as exc:
            self._reject("/fsw/surfaces", Rejection("malformed", str(exc)))
            return
        t_ns = self._check_stamp(msg.sec, msg.nanosec, False)
        if not isinstance(t_ns, Rejection):
            k_reply = t_ns // self.dt_ns if t_ns % self.dt_ns == 0 else -1
            sent = self._published_at.get(k_reply)
            if sent is not None:
                self.latencies.add(time.perf_counter() - sent)
        if self.finished:
            return
        if self.mode == "realtime":
            u = self._surface_vector(msg)
            if isinstance(u, Rejection):
                self._reject("/fsw/surfaces", u)
            elif isinstance(t_ns, Rejection):
                self._reject("/fsw/surfaces", t_ns)
            elif t_ns // self.dt_ns != self.k or t_ns % self.dt_ns:
                self.late += 1
            else:
                self._surfaces = u
            return
        if not self.started:
            return
        verdict = self._check_stamp(msg.sec, msg.nanosec, True)
        u = verdict if isinstance(verdict, Rejection) else self._surface_vector(msg)
        if isinstance(u, Rejection):
            self._reject("/fsw/surfaces", u)
            return
        if self.failsafe_active:
            self._recover()
        self._surfaces = u
        self._try_advance()

    def _recover(self) -> None:
        took = time.monotonic() - (self.failsafe_since or time.monotonic())
        self.recoveries.append(took)
        self.failsafe_active = False
        self.failsafe_since = None
        self._missed_in_row = 0
        self.get_logger().info(f"surfaces back at step {self.k} after {took:.3f} s of failsafe")

    def _on_gust(self, data: bytes) -> None:
        if self.finished:
            return
        try:
            msg = self._gust_reader.decode(data)
        except WireError as exc:
            self._reject("/fsw/gust", Rejection("malformed", str(exc)))
            return
        problem = check_finite("vector", msg.values)
        if problem is None and msg.frame_id not in ("base_link", ""):
            problem = Rejection("malformed", f"frame_id {msg.frame_id!r} is not base_link")
        verdict = self._check_stamp(msg.sec, msg.nanosec,
                                    self.mode == "lockstep" and self.started)
        if problem is None and isinstance(verdict, Rejection):
            problem = verdict
        if problem is not None:
            self._reject("/fsw/gust", problem)
            return
        if self.gust_lost:
            self.gust_lost = False
            self.get_logger().info(f"gust back at step {self.k}")
        if self.mode == "realtime":
            self._gust = gust_from_si(msg.values[2])
            return
        if self.started:
            self._gust = gust_from_si(msg.values[2])
            self._try_advance()

    def _try_advance(self) -> None:
        if self._surfaces is None:
            return
        if self._gust is None:
            if not self.gust_lost and self._gust_source():
                return
            self._gust = 0.0
        surfaces, gust = self._surfaces, self._gust
        self._surfaces, self._gust = None, None
        self._advance(surfaces, gust)

    def _gust_source(self) -> bool:
        """Whether a /fsw/gust publisher exists: matched to our subscription (cheap, every
        step), or, before the match, discovered in the graph."""
        return self._gust_sub.get_publisher_count() > 0 or self.count_publishers("/fsw/gust") > 0

    def _on_tick(self) -> None:
        if self.finished:
            return
        if self._surfaces is None:
            self.missed += 1
            self._missed_in_row += 1
            if self._missed_in_row >= int(self.get_parameter("watchdog_steps").value):
                self._enter_failsafe(f"SAS silent: {self._missed_in_row} ticks without surfaces")
            surfaces = self.v_held.copy()
        else:
            if self.failsafe_active:
                self._recover()
            self._missed_in_row = 0
            surfaces = self._surfaces
        gust = self._gust if self._gust is not None else 0.0
        self._surfaces = None
        self._advance(surfaces, gust)

    # -- lockstep watchdog and diagnostics --------------------------------------------------
    def _missing_peers(self) -> list[str]:
        missing = []
        if self.count_subscribers("/fsw/measurements") == 0:
            missing.append("a /fsw/measurements subscriber")
        if self.count_publishers("/fsw/surfaces") == 0:
            missing.append("a /fsw/surfaces publisher")
        if self.get_parameter("expect_gust").value and self.count_publishers("/fsw/gust") == 0:
            missing.append("a /fsw/gust publisher (expect_gust)")
        wanted = int(self.get_parameter("min_state_subscribers").value)
        if self.count_subscribers("/fsw/state") < wanted:
            missing.append(f"{wanted} /fsw/state subscribers (min_state_subscribers)")
        return missing

    def _on_watchdog(self) -> None:
        if self.finished:
            return
        now = time.monotonic()
        if not self.started:
            missing = self._missing_peers()
            if missing:
                self._ready_since = None
            elif self._ready_since is None:
                self._ready_since = now
            if not missing and now - self._ready_since >= float(
                    self.get_parameter("start_delay").value):
                self.started = True
                self.started_at = time.monotonic()
                if self.mode == "realtime":
                    self._watchdog.cancel()
                    self._ticker = self.create_timer(self.dt, self._on_tick)
                self._publish_sample()
                return
            if not missing:
                return
            waited, what = now - self._created, " and ".join(missing)
        else:
            waited = now - self._last_publish
            what = "surfaces" if self._surfaces is None else "gust"
            if what == "gust" and waited >= float(self.get_parameter("gust_timeout").value):
                self.gust_lost = True
                self.gust_losses += 1
                self.get_logger().warning(
                    f"no gust for t = {self.t_ns * 1e-9:.6f} s after {waited:.3f} s: flying on "
                    "with no gust until one arrives")
                self._try_advance()
                return
        if waited < float(self.get_parameter("lockstep_timeout").value):
            return
        self.timeouts += 1
        if self.started:
            self._timeout_reason = (f"lockstep timeout: no {what} for t = "
                                    f"{self.t_ns * 1e-9:.6f} s (step {self.k}) after "
                                    f"{waited:.3f} s")
        else:
            self._timeout_reason = (f"{self.mode} start timeout: step 0 is still waiting for "
                                    f"{what} after {waited:.3f} s")
        self.get_logger().error(self._timeout_reason)
        if self.started and what == "surfaces":
            self._enter_failsafe(self._timeout_reason)
        self._publish_diagnostics()
        if self.started:
            self._publish_sample()
        else:
            self._created = now

    def _enter_failsafe(self, reason: str) -> None:
        """Hold the failsafe surfaces (``failsafe`` parameter) until a SAS answers again."""
        if not self.failsafe_active:
            self.failsafe_active = True
            self.failsafe_since = time.monotonic()
            mode = self.get_parameter("failsafe").value
            if mode == "neutral":
                self.v_held[list(_SURFACE_COLUMNS.values())] = 0.0
            self.get_logger().error(f"{reason}; failsafe {mode}")
        self._timeout_reason = reason

    @property
    def steps_per_second(self) -> float:
        """Steps per wall-clock second from step 0 to the end (NaN before the end)."""
        if not self.finished:
            return math.nan
        return self.k / (self.finished_at - self.started_at)

    def diagnostics_values(self) -> dict[str, object]:
        lat = self.latencies
        return {
            "mode": self.mode, "step": self.k, "sim_time_s": f"{self.t_ns * 1e-9:.9f}",
            "velocity_ft_s": self.velocity_ft_s, "flexible": self.flexible,
            "lockstep_timeouts": self.timeouts, "missed_samples": self.missed,
            "late_samples": self.late, "latency_median_s": f"{lat.percentile(50):.6g}",
            "latency_p99_s": f"{lat.percentile(99):.6g}", "latency_max_s": f"{lat.max:.6g}",
            "latency_count": lat.count,
            "finished": self.finished, "failsafe_active": self.failsafe_active,
            "failsafe_recoveries": len(self.recoveries), "gust_lost": self.gust_lost,
            "gust_losses": self.gust_losses, "departed": self.departed or "no",
            "limits_enabled": self.limits_enabled,
            "position_limited_steps": self.limited_position,
            "rate_limited_steps": self.limited_rate,
            **self.rejections.values(),
        }

    def _publish_diagnostics(self) -> None:
        if self.departed:
            level, message = ERROR, self.departed
        elif self.failsafe_active:
            level, message = ERROR, f"failsafe {self.get_parameter('failsafe').value}: " \
                                    f"{self._timeout_reason}"
        elif self.timeouts and not self.recoveries:
            level, message = ERROR, self._timeout_reason
        elif self.rejections.since_report:
            level = WARN
            message = (f"rejected {self.rejections.since_report} samples since the last "
                       f"report; last: {self.rejections.last}")
        elif self._limited_since_report:
            level = WARN
            message = f"actuator limits active on {self._limited_since_report} steps"
        elif self.gust_lost:
            level, message = WARN, "no gust source: flying with no gust"
        elif self.missed:
            level, message = WARN, f"{self.missed} missed samples"
        else:
            level, message = OK, "finished" if self.finished else "running"
        self.rejections.reported()
        self._limited_since_report = 0
        self._pub_diag.publish(diagnostic_array(self, [
            status(self, level, message, self.diagnostics_values())]))


def _reliability_problem(name: str, value: object) -> str:
    """Why ``value`` is not acceptable for the reliability parameter ``name`` ('' if it is)."""
    if name == "gust_timeout" and not (isinstance(value, float) and 0.0 < value < math.inf):
        return "gust_timeout must be a float > 0 s"
    if name == "watchdog_steps" and not (isinstance(value, int) and value >= 1):
        return f"watchdog_steps must be an integer >= 1, got {value!r}"
    if name == "failsafe" and value not in FAILSAFES:
        return f"failsafe must be one of {', '.join(FAILSAFES)}, got {value!r}"
    if name == "limits.enabled" and not isinstance(value, bool):
        return "limits.enabled must be a bool"
    if name in ("limits.position", "limits.rate"):
        return limit_values_problem(name, value, len(SURFACES))
    if name.startswith("departure.") and not (isinstance(value, float)
                                              and 0.0 < value < math.inf):
        return f"{name} must be a finite float > 0"
    return ""


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run fsw_plant plant_node``."""
    from fsw_plant.contract.runtime import run
    return run([lambda ctx, stop: PlantNode(ctx, stop)], args=args)


if __name__ == "__main__":
    raise SystemExit(main())
