"""The plant node ``fsw_plant``: the ROS adapter of ``fsw_plant.plant_protocol``.

Publishes ``/clock``, ``/fsw/state`` (x_k) and ``/fsw/measurements`` (y_k = C x_k + D v_{k-1};
with a ``hardware`` profile the augmented state and, at the frame instants only, the sensors'
readings) stamped t_k = k dt, and ``/diagnostics``; takes ``/fsw/surfaces`` and ``/fsw/gust``
(fsw_plant.contract.topics; SI on the topics, the paper's units inside, converted in
fsw_plant.contract.units). The stepping rules and the sampled plant are the protocol
object's; this node checks the form of each sample (``fsw_plant.contract.intake``), turns
messages, timers and what it sees of the graph into the protocol's events and carries out its
actions. The graph is looked at on the watchdog timer, never per step: cheap matched and
discovered counts, the names and the missing peers only when a count changed (or a name was
not known yet). Parameters: ``plant_params.SPECS`` (``--help`` lists them); ``velocity_ft_s``
re-linearizes at run time, the state kept; ``velocity_profile`` flies an airspeed against sim
time instead (``fsw_plant.sampled_plant``), published on ``/fsw/airspeed`` while subscribed.
"""

from __future__ import annotations

import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistStamped, Vector3Stamped
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from fsw_plant import plant_params
from fsw_plant.contract import params, topics
from fsw_plant.contract.actions import (
    Finished,
    Log,
    Publish,
    Report,
    StartTicker,
    StopTimers,
    log,
    unknown_action,
)
from fsw_plant.contract.checks import Rejection
from fsw_plant.contract.diagnostics import MessageCounts, diagnostic_array
from fsw_plant.contract.intake import JointIntake, VectorIntake
from fsw_plant.contract.runtime import StopFlag, node_main
from fsw_plant.contract.units import airspeed_to_si, from_si, gust_from_si, split_ns, to_si
from fsw_plant.contract.wire import JointStateWriter, VectorWriter, encode_clock
from fsw_plant.model import SURFACES
from fsw_plant.plant_protocol import Plant, PlantGraph, PlantProtocol

#: The rmw's node name of an endpoint whose node is not discovered yet (looked at next tick).
UNKNOWN_NODE = "_NODE_NAME_UNKNOWN_"


class PlantNode(Node):
    """Thin ROS adapter around ``PlantProtocol``; see the module docstring."""

    def __init__(self, context: Context | None = None, stop: StopFlag | None = None,
                 name: str = plant_params.NODE_NAME, **kwargs) -> None:
        super().__init__(name, context=context, **kwargs)
        self._stop = stop
        params.declare(self, plant_params.SPECS)
        v = params.read_all(self, plant_params.SPECS)
        self.exit_at_end = v["exit_at_end"]
        self.min_state_subscribers = v["min_state_subscribers"]
        self.expect_gust = v["expect_gust"]
        self.protocol = PlantProtocol(plant_params.make_plant(v), plant_params.settings(v),
                                      time.monotonic, (topics.SURFACES, topics.GUST))
        self.refusals = params.Refusals(self.get_logger().warning)
        self.add_on_set_parameters_callback(params.on_set(plant_params.SPECS, self._together,
                                                          self.refusals))
        self.add_post_set_parameters_callback(self._apply)
        core = self.protocol.core
        self._state_names, self._meas_names, self._dt_ns = (
            core.state_names, core.measurement_names, core.dt_ns)
        self._state_writer = JointStateWriter(self._state_names)
        self._meas_writer = JointStateWriter(self._meas_names)
        self._airspeed_writer = VectorWriter(6, topics.AIRSPEED_FRAME)
        self._surfaces_in = JointIntake(topics.SURFACES, self._reject, known=SURFACES)
        self._gust_in = VectorIntake(topics.GUST, self._reject, 3, (topics.GUST_FRAME, ""))
        self.messages = MessageCounts()
        qos = topics.DATA_QOS
        self._pub_clock = self.create_publisher(Clock, topics.CLOCK, qos)
        self._pub_state = self.create_publisher(JointState, topics.STATE, qos)
        self._pub_meas = self.create_publisher(JointState, topics.MEASUREMENTS, qos)
        self._pub_airspeed = self.create_publisher(TwistStamped, topics.AIRSPEED, qos)
        self._pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS,
                                               topics.DIAGNOSTICS_DEPTH)
        self._surfaces_sub = self.create_subscription(JointState, topics.SURFACES,
                                                      self._on_surfaces, qos, raw=True)
        self._gust_sub = self.create_subscription(Vector3Stamped, topics.GUST, self._on_gust,
                                                  qos, raw=True)
        self._graph_counts: tuple[int, ...] = ()
        self._names_known = False
        self.create_timer(1.0, self._publish_diagnostics)
        period = min(0.05, v["lockstep_timeout"] / 4.0)
        self._watchdog = self.create_timer(period, self._on_watchdog)
        self._ticker = None

    @property
    def plant(self) -> Plant:
        """The protocol's sampled plant (read only)."""
        return self.protocol.plant

    # -- events ----------------------------------------------------------------------------
    def _together(self, changes: dict[str, object]) -> str:
        if "velocity_ft_s" in changes and self.plant.profile is not None:
            return "velocity_ft_s cannot change while velocity_profile sets the airspeed"
        v = {**params.read_all(self, plant_params.SPECS), **changes}
        return self.protocol.settings_problem(plant_params.settings(v))

    def _apply(self, _parameters: list[Parameter]) -> None:
        v = params.read_all(self, plant_params.SPECS)
        self._do(self.protocol.update_settings(plant_params.settings(v)))

    def _reject(self, topic: str, rejection: Rejection) -> None:
        self._do(self.protocol.reject(topic, rejection))

    def _on_surfaces(self, data: bytes) -> None:
        self.messages.received(topics.SURFACES)
        msg = self._surfaces_in.take(data)
        if msg is not None:
            self._do(self.protocol.on_surfaces(msg.sec, msg.nanosec, msg.name,
                                               from_si(msg.name, msg.position)))

    def _on_gust(self, data: bytes) -> None:
        self.messages.received(topics.GUST)
        msg = self._gust_in.take(data)
        if msg is not None:
            self._do(self.protocol.on_gust(msg.sec, msg.nanosec, gust_from_si(msg.values[2])))

    def _on_watchdog(self) -> None:
        """Look at the graph (an event when a count changed), then tick (lockstep, and
        realtime before its ticker runs)."""
        counts = (self._pub_meas.get_subscription_count(),
                  self.count_subscribers(topics.MEASUREMENTS),
                  self._surfaces_sub.get_publisher_count(), self.count_publishers(topics.SURFACES),
                  self._gust_sub.get_publisher_count(), self.count_publishers(topics.GUST),
                  self._pub_state.get_subscription_count(), self.count_subscribers(topics.STATE),
                  self._pub_airspeed.get_subscription_count(),
                  self.count_subscribers(topics.AIRSPEED))
        if counts != self._graph_counts or not self._names_known:
            self._graph_counts = counts
            graph = self._graph(counts)
            self._names_known = UNKNOWN_NODE not in repr((graph.peers, graph.publishers))
            self._do(self.protocol.on_graph(graph))
        if self._ticker is None:
            self._do(self.protocol.on_tick())

    def _graph(self, counts: tuple[int, ...]) -> PlantGraph:
        """The protocol's view of the graph from ``counts`` (see ``_on_watchdog``)."""
        measured, meas_found, answered, surfaces_found, gusts, gusts_found = counts[:6]
        missing = []
        if measured == 0 or measured < meas_found:
            missing.append(f"a matched {topics.MEASUREMENTS} subscriber (the SAS)")
        if answered == 0 or answered < surfaces_found:
            missing.append(f"a matched {topics.SURFACES} publisher (the SAS)")
        if (self.expect_gust and gusts == 0) or gusts < gusts_found:
            missing.append(f"a matched {topics.GUST} publisher (the gust node)")
        for topic, matched, found in ((topics.STATE, *counts[6:8]),
                                      (topics.MEASUREMENTS, measured, meas_found),
                                      (topics.AIRSPEED, *counts[8:10])):
            if matched < found:
                missing.append(f"the discovered {topic} subscribers matched ({matched} of "
                               f"{found}; an incompatible QoS never matches)")
        if (observers := self._observers()) < self.min_state_subscribers:
            missing.append(f"{self.min_state_subscribers} {topics.STATE} subscribers in other "
                           f"processes (min_state_subscribers; {observers} so far)")
        publishers = {topic: tuple(sorted(i.node_name for i in
                                          self.get_publishers_info_by_topic(topic)))
                      for topic in (topics.SURFACES, topics.GUST)}
        return PlantGraph(tuple(missing), gusts > 0 or gusts_found > 0, self._peers(),
                          publishers)

    def _observers(self) -> int:
        """Matched reliable /fsw/state subscribers outside this process (not fsw-live's; this
        node's participant: the first 12 bytes of an endpoint's GID are its GUID prefix)."""
        own = {bytes(info.endpoint_gid[:12])
               for info in self.get_publishers_info_by_topic(topics.STATE)
               if info.node_name == self.get_name()
               and info.node_namespace == self.get_namespace()}
        outside = sum(bytes(info.endpoint_gid[:12]) not in own
                      and info.qos_profile.reliability.name == "RELIABLE"
                      for info in self.get_subscriptions_info_by_topic(topics.STATE))
        return min(outside, self._pub_state.get_subscription_count())

    def _peers(self) -> str:
        """The nodes on the other ends of the loop's topics, for the start line."""
        names = []
        for topic, infos in ((topics.MEASUREMENTS, self.get_subscriptions_info_by_topic),
                             (topics.SURFACES, self.get_publishers_info_by_topic),
                             (topics.GUST, self.get_publishers_info_by_topic),
                             (topics.STATE, self.get_subscriptions_info_by_topic)):
            nodes = sorted({i.node_name for i in infos(topic) if i.node_name != self.get_name()})
            if nodes:
                names.append(f"{topic}: {', '.join(nodes)}")
        return "; ".join(names)

    # -- actions ---------------------------------------------------------------------------
    def _do(self, actions: list) -> None:
        for action in actions:
            match action:
                case Publish():
                    self._publish_sample(action)
                case Log():
                    log(self.get_logger(), action)
                case Report():
                    self._publish_diagnostics()
                case StartTicker(period_s=period):
                    self._ticker = self.create_timer(period,
                                                     lambda: self._do(self.protocol.on_tick()))
                case StopTimers():
                    for timer in (self._watchdog, self._ticker):
                        if timer is not None:
                            timer.cancel()
                case Finished():
                    if self.exit_at_end and self._stop is not None:
                        self._stop.set()
                case _:
                    unknown_action(action)

    def _publish_sample(self, sample: Publish) -> None:
        sec, nanosec = split_ns(sample.k * self._dt_ns)
        if self._pub_clock.get_subscription_count() > 0:
            self._pub_clock.publish(encode_clock(sec, nanosec))
        if self._pub_airspeed.get_subscription_count() > 0:
            self._pub_airspeed.publish(self._airspeed_writer.encode(
                sec, nanosec, (airspeed_to_si(sample.velocity_ft_s), 0.0, 0.0, 0.0, 0.0, 0.0)))
        if sample.measurements is not None:
            self._pub_meas.publish(self._meas_writer.encode(
                sec, nanosec, to_si(self._meas_names, sample.measurements).tolist()))
            self.messages.published(topics.MEASUREMENTS)
        self._pub_state.publish(self._state_writer.encode(
            sec, nanosec, to_si(self._state_names, sample.state).tolist()))
        self.messages.published(topics.STATE)

    def _publish_diagnostics(self) -> None:
        level, message = self.protocol.status()
        self._pub_diag.publish(diagnostic_array(self, level, message, {
            **self.protocol.values(), **self.refusals.values(), **self.messages.values()}))
        self.protocol.reported()


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run fsw_plant plant_node``."""
    return node_main(lambda ctx, stop: PlantNode(ctx, stop), plant_params.NODE_NAME, "plant_node",
                     plant_params.SPECS, args)


if __name__ == "__main__":
    raise SystemExit(main())
