"""The plant node ``fsw_plant``: the ROS adapter of ``fsw_plant.plant_protocol``.

Publishes ``/clock``, ``/fsw/state`` (x_k) and ``/fsw/measurements`` (y_k = C x_k + D v_{k-1})
stamped t_k = k dt, and ``/diagnostics``; takes ``/fsw/surfaces`` and ``/fsw/gust``
(fsw_plant.contract.topics; SI on the topics, the paper's units inside, converted in
fsw_plant.contract.units). The stepping rules (lockstep and realtime start, timeouts,
failsafe, gust loss, missed and late samples, departure) are the protocol object's; this node
checks the form of each sample (decoding, names, arrays, frame), turns messages and timers into
the protocol's events and carries out its actions. Parameters: ``SPECS`` (``--help`` lists
them); ``velocity_ft_s`` re-linearizes and re-discretizes at run time, the state kept.
"""

from __future__ import annotations

import time
from functools import partial

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from fsw_plant.actuators import DEFAULT_LIMITS, ActuatorLimits, limit_values_problem
from fsw_plant.aircraft import load_aircraft
from fsw_plant.contract import params, topics
from fsw_plant.contract.checks import Rejection, check_finite, check_joint_arrays, check_names
from fsw_plant.contract.diagnostics import diagnostic_array
from fsw_plant.contract.params import ParamSpec
from fsw_plant.contract.runtime import StopFlag, node_main
from fsw_plant.contract.units import from_si, gust_from_si, split_ns, to_si
from fsw_plant.contract.wire import (
    JointStateReader,
    JointStateWriter,
    VectorReader,
    WireError,
    encode_clock,
)
from fsw_plant.envelope import DepartureBounds
from fsw_plant.model import SURFACES, VELOCITY_RANGE
from fsw_plant.parameters import load_parameters
from fsw_plant.plant_protocol import (
    FAILSAFES,
    MODES,
    Finished,
    Log,
    PlantProtocol,
    PlantSettings,
    Publish,
    Report,
    StartTicker,
    StopTimers,
)
from fsw_plant.sampled_plant import SampledPlant

NODE_NAME = "fsw_plant"
_BOUNDS = DepartureBounds()
SPECS = (
    ParamSpec("velocity_ft_s", 1000.0, "true airspeed (the paper's unit); settable at run "
              "time: re-linearized, state kept", "ft/s", *VELOCITY_RANGE),
    ParamSpec("flexible", True, "true: 6-state model with wing bending; false: rigid 4-state",
              read_only=True),
    ParamSpec("dt", 0.001, "sample time", "s", 1e-5, 0.1, read_only=True),
    ParamSpec("mode", "lockstep", "lockstep (advance when the SAS answered) or realtime "
              "(wall timer)", choices=MODES, read_only=True),
    ParamSpec("duration", 0.0, "sim time after which the plant stops stepping; 0 = forever",
              "s", 0.0, 1e6),
    ParamSpec("initial_state", [], "x_0 in the paper's units, state order; empty = trim",
              kind="float[]", read_only=True),
    ParamSpec("lockstep_timeout", 1.0, "wall time without an answer before a lockstep "
              "timeout (failsafe, step republished)", "s", 0.01, 3600.0),
    ParamSpec("expect_gust", False, "do not publish step 0 before a /fsw/gust publisher "
              "exists", read_only=True),
    ParamSpec("min_state_subscribers", 0, "do not publish step 0 before /fsw/state has this "
              "many subscribers (observers such as a recorder miss nothing)", "", 0, 100,
              read_only=True),
    ParamSpec("start_delay", 0.2, "wall time between discovering the peers and step 0, so "
              "that every discovered endpoint is matched", "s", 0.0, 60.0, read_only=True),
    ParamSpec("exit_at_end", True, "ask the process to exit when duration is reached",
              read_only=True),
    ParamSpec("aircraft_file", "", "aircraft JSON (Table 1 data); empty = the packaged file",
              read_only=True),
    ParamSpec("parameters_file", "", "fitted model-parameter JSON; empty = the packaged file",
              read_only=True),
    ParamSpec("gust_timeout", 0.5, "lockstep: wall time the plant waits for the gust once the "
              "surfaces are in; then it flies on with no gust until one arrives", "s",
              0.001, 3600.0),
    ParamSpec("watchdog_steps", 3, "realtime: consecutive ticks without surfaces before the "
              "failsafe", "", 1, 1_000_000),
    ParamSpec("failsafe", "hold", "surfaces while the SAS is silent: hold (last applied) or "
              "neutral (0)", choices=FAILSAFES),
    ParamSpec("limits.enabled", False, "clip the applied surfaces to limits.rate, then "
              "limits.position"),
    ParamSpec("limits.position", DEFAULT_LIMITS.position.tolist(), "surface position limits "
              "+- (flaperon, canard)", "rad",
              check=partial(limit_values_problem, "limits.position")),
    ParamSpec("limits.rate", DEFAULT_LIMITS.rate.tolist(), "surface rate limits +- "
              "(flaperon, canard)", "rad/s",
              check=partial(limit_values_problem, "limits.rate")),
    ParamSpec("departure.alpha", _BOUNDS.alpha, "|alpha| beyond which the plant stops "
              "integrating", "rad", 1e-6, 1e6),
    ParamSpec("departure.q", _BOUNDS.q, "|q| beyond which the plant stops integrating",
              "rad/s", 1e-6, 1e6),
    ParamSpec("departure.z_t", _BOUNDS.z_t, "|Z_T| (tip over semispan) beyond which the plant "
              "stops integrating", "", 1e-6, 1e6),
)


def _settings(v: dict[str, object]) -> PlantSettings:
    return PlantSettings(mode=v["mode"], lockstep_timeout=v["lockstep_timeout"],
                         gust_timeout=v["gust_timeout"], watchdog_steps=v["watchdog_steps"],
                         failsafe=v["failsafe"], start_delay=v["start_delay"],
                         duration_ns=round(v["duration"] * 1e9))


def _limits(v: dict[str, object]) -> ActuatorLimits | None:
    if not v["limits.enabled"]:
        return None
    return ActuatorLimits(position=np.array(v["limits.position"]),
                          rate=np.array(v["limits.rate"]))


def _bounds(v: dict[str, object]) -> DepartureBounds:
    return DepartureBounds(alpha=v["departure.alpha"], q=v["departure.q"],
                           z_t=v["departure.z_t"])


class PlantNode(Node):
    """Thin ROS adapter around ``PlantProtocol``; see the module docstring."""

    def __init__(self, context: Context | None = None, stop: StopFlag | None = None,
                 name: str = NODE_NAME, **kwargs) -> None:
        super().__init__(name, context=context, **kwargs)
        self._stop = stop
        params.declare(self, SPECS)
        v = params.read_all(self, SPECS)
        self.exit_at_end = v["exit_at_end"]
        self.min_state_subscribers = v["min_state_subscribers"]
        self.expect_gust = v["expect_gust"]
        dt_ns = round(v["dt"] * 1e9)
        self.plant = SampledPlant(
            v["velocity_ft_s"], dt_ns * 1e-9, flexible=v["flexible"],
            x0=np.array(v["initial_state"]) if v["initial_state"] else None,
            limits=_limits(v), bounds=_bounds(v),
            aircraft=load_aircraft(v["aircraft_file"] or None),
            parameters=load_parameters(v["parameters_file"] or None))
        self.protocol = PlantProtocol(self.plant, _settings(v), time.monotonic,
                                      self._missing_peers, self._gust_source)
        self.add_on_set_parameters_callback(params.on_set(SPECS))
        self.add_post_set_parameters_callback(self._apply)
        self._state_writer = JointStateWriter(self.plant.states)
        self._meas_writer = JointStateWriter(self.plant.outputs)
        self._surfaces_reader, self._gust_reader = JointStateReader(), VectorReader(3)
        self._surface_names: tuple[str, ...] | None = None
        qos = topics.DATA_QOS
        self._pub_clock = self.create_publisher(Clock, topics.CLOCK, qos)
        self._pub_state = self.create_publisher(JointState, topics.STATE, qos)
        self._pub_meas = self.create_publisher(JointState, topics.MEASUREMENTS, qos)
        self._pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS,
                                               topics.DIAGNOSTICS_DEPTH)
        self.create_subscription(JointState, topics.SURFACES, self._on_surfaces, qos, raw=True)
        self._gust_sub = self.create_subscription(Vector3Stamped, topics.GUST, self._on_gust,
                                                  qos, raw=True)
        self.create_timer(1.0, self._publish_diagnostics)
        period = min(0.05, v["lockstep_timeout"] / 4.0)
        self._step_timers = [self.create_timer(period, lambda: self._do(self.protocol.on_tick()))]

    # -- events ----------------------------------------------------------------------------
    def _apply(self, parameters: list[Parameter]) -> None:
        v = params.read_all(self, SPECS)
        if any(p.name == "velocity_ft_s" for p in parameters):
            self.plant.relinearize(v["velocity_ft_s"])
        self.plant.limits, self.plant.bounds = _limits(v), _bounds(v)
        self.protocol.settings = _settings(v)

    def _reject(self, topic: str, rejection: Rejection) -> None:
        self._do(self.protocol.reject(topic, rejection))

    def _on_surfaces(self, data: bytes) -> None:
        try:
            msg = self._surfaces_reader.decode(data)
        except WireError as exc:
            return self._reject(topics.SURFACES, Rejection("malformed", str(exc)))
        if msg.name is not self._surface_names:
            problem = check_names(msg.name, SURFACES)
            if problem is not None:
                return self._reject(topics.SURFACES, problem)
            self._surface_names = msg.name
        problem = check_joint_arrays(msg.name, msg.position, msg.velocity, msg.effort)
        if problem is not None:
            return self._reject(topics.SURFACES, problem)
        self._do(self.protocol.on_surfaces(msg.sec, msg.nanosec, msg.name,
                                           from_si(msg.name, msg.position)))
        return None

    def _on_gust(self, data: bytes) -> None:
        try:
            msg = self._gust_reader.decode(data)
        except WireError as exc:
            return self._reject(topics.GUST, Rejection("malformed", str(exc)))
        problem = check_finite("vector", msg.values)
        if problem is None and msg.frame_id not in (topics.GUST_FRAME, ""):
            problem = Rejection("malformed", f"frame_id {msg.frame_id!r} is not "
                                             f"{topics.GUST_FRAME}")
        if problem is not None:
            return self._reject(topics.GUST, problem)
        self._do(self.protocol.on_gust(msg.sec, msg.nanosec, gust_from_si(msg.values[2])))
        return None

    def _missing_peers(self) -> list[str]:
        missing = []
        if self.count_subscribers(topics.MEASUREMENTS) == 0:
            missing.append(f"a {topics.MEASUREMENTS} subscriber")
        if self.count_publishers(topics.SURFACES) == 0:
            missing.append(f"a {topics.SURFACES} publisher")
        if self.expect_gust and self.count_publishers(topics.GUST) == 0:
            missing.append(f"a {topics.GUST} publisher (expect_gust)")
        if self.count_subscribers(topics.STATE) < self.min_state_subscribers:
            missing.append(f"{self.min_state_subscribers} {topics.STATE} subscribers "
                           "(min_state_subscribers)")
        return missing

    def _gust_source(self) -> bool:
        """Whether a /fsw/gust publisher exists: matched to our subscription (cheap, every
        step), or, before the match, discovered in the graph."""
        return self._gust_sub.get_publisher_count() > 0 or self.count_publishers(topics.GUST) > 0

    # -- actions ---------------------------------------------------------------------------
    def _do(self, actions: list) -> None:
        for action in actions:
            if type(action) is Publish:
                self._publish_sample()
            elif type(action) is Log:
                self._log(action)
            elif type(action) is Report:
                self._publish_diagnostics()
            elif type(action) is StartTicker:
                self._stop_timers()
                self._step_timers = [self.create_timer(
                    action.period_s, lambda: self._do(self.protocol.on_tick()))]
            elif type(action) is StopTimers:
                self._stop_timers()
            elif type(action) is Finished and action.reason == "duration" \
                    and self.exit_at_end and self._stop is not None:
                self._stop.set()

    def _log(self, action: Log) -> None:
        # rclpy ties a severity to each call site: one call per level.
        if action.level == "error":
            self.get_logger().error(action.text)
        elif action.level == "warning":
            self.get_logger().warning(action.text, throttle_duration_sec=1.0)
        else:
            self.get_logger().info(action.text)

    def _stop_timers(self) -> None:
        for timer in self._step_timers:
            timer.cancel()
        self._step_timers = []

    def _publish_sample(self) -> None:
        sec, nanosec = split_ns(self.protocol.t_ns)
        if self._pub_clock.get_subscription_count() > 0:
            self._pub_clock.publish(encode_clock(sec, nanosec))
        plant = self.plant
        self._pub_meas.publish(self._meas_writer.encode(
            sec, nanosec, to_si(plant.outputs, plant.measure()).tolist()))
        self._pub_state.publish(self._state_writer.encode(
            sec, nanosec, to_si(plant.states, plant.x).tolist()))

    def _publish_diagnostics(self) -> None:
        level, message = self.protocol.status()
        self._pub_diag.publish(diagnostic_array(self, level, message, self.protocol.values()))


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run fsw_plant plant_node``."""
    return node_main(lambda ctx, stop: PlantNode(ctx, stop), NODE_NAME, "plant_node", SPECS,
                     args)


if __name__ == "__main__":
    raise SystemExit(main())
