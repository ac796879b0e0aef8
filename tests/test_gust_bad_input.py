"""Malformed /fsw/state samples injected into the real gust node over DDS.

In-process: every kind of bad sample is rejected without output, counted by kind, reported in
/diagnostics as WARN with the reason, and a good sample afterwards gets exactly the expected
gust and command. As a process: hypothesis sends random malformed samples between good ones
and checks after each that the process is alive and the good sample is served exactly.
"""

from __future__ import annotations

import math
import time

import pytest

pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import TwistStamped, Vector3Stamped
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from ros_helpers import (
    DT,
    NAMES,
    child_processes,
    gust_node_argv,
    spin_until,
    stamp_ns,
    state_msg,
    step_ns,
    until_answered,
)
from sensor_msgs.msg import JointState

from fsw_gust.gust_node import GustNode
from fsw_gust.gust_params import default_config
from fsw_gust.signals import SignalSource
from fsw_plant.contract.checks import KINDS, NS_PER_S

QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
SIGNALS = {
    "gust_type": "dryden", "dryden_sigma": 2.0, "seed": 7, "stick_noise": True,
    "command_type": "doublet", "command_amplitude": 0.1, "command_start": 0.05,
    "doublet_width": 0.05, "dt": DT,  # the stamps the tests publish
}
REFERENCE = SignalSource(default_config(**SIGNALS))
HORIZON_NS = NS_PER_S  # the node's default future_horizon, 1 s


class Probe:
    """Publishes /fsw/state, collects /fsw/gust, /fsw/pitch_rate_command and /diagnostics."""

    def __init__(self, node: Node) -> None:
        self.gusts: list[Vector3Stamped] = []
        self.commands: list[TwistStamped] = []
        self.diagnostics: list[DiagnosticArray] = []
        node.create_subscription(Vector3Stamped, "/fsw/gust", self.gusts.append, QOS)
        node.create_subscription(
            TwistStamped, "/fsw/pitch_rate_command", self.commands.append, QOS
        )
        node.create_subscription(DiagnosticArray, "/diagnostics", self.diagnostics.append, 10)
        self.state = node.create_publisher(JointState, "/fsw/state", QOS)
        self.node = node
        self.repeats_in_flight = False

    def connected(self) -> bool:
        return (self.state.get_subscription_count() > 0
                and self.node.count_publishers("/fsw/gust") > 0
                and self.node.count_publishers("/fsw/pitch_rate_command") > 0)

    def handshake(self, executor, timeout: float) -> int:
        """State 0 until its gust and command come back (``until_answered``); how many times
        it was sent (0: never answered). ``serve`` then passes over the answers to repeats of
        state 0 still on their way."""
        sent = until_answered(executor, lambda: self.state.publish(state_msg(0)),
                              lambda: bool(self.gusts) and bool(self.commands), timeout)
        self.repeats_in_flight = sent > 1
        return sent

    def serve(self, executor, t_ns: int, timeout: float = 5.0) -> tuple[float, float]:
        """Publish a good state at ``t_ns``; the (gust, command) that comes back for it.

        Asserts that the next output is the one for ``t_ns`` (nothing was published between;
        after a handshake, answers to its repeats of state 0 may come first).
        """
        n = len(self.gusts)
        self.state.publish(state_msg(t_ns))

        def answer(outputs: list) -> int | None:
            stamps = [stamp_ns(m) for m in outputs[n:]]
            return n + stamps.index(t_ns) if t_ns in stamps else None

        assert spin_until(
            executor, lambda: answer(self.gusts) is not None and answer(self.commands) is not None,
            timeout), f"no output for the good sample at {t_ns} ns"
        i, j = answer(self.gusts), answer(self.commands)
        skipped = [stamp_ns(m) for m in self.gusts[n:i] + self.commands[n:j]]
        assert skipped == [] or (self.repeats_in_flight and set(skipped) == {0}), skipped
        self.repeats_in_flight = False
        return self.gusts[i].vector.z, self.commands[j].twist.angular.y


def expected(t_ns: int) -> tuple[float, float]:
    return REFERENCE.sample(t_ns * 1e-9)


def status_values(status: DiagnosticStatus) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


def malformed(kind: str, last_ns: int) -> JointState:
    """One bad sample of each kind, relative to the last accepted stamp."""
    next_ns = last_ns + step_ns(1)
    msg = state_msg(next_ns)
    if kind == "nan":
        msg.position = [0.0, math.nan, 0.0, 0.0]
    elif kind == "inf_velocity":
        msg.velocity = [0.0, 0.0, math.inf, 0.0]
    elif kind == "short_position":
        msg.position = [0.0]
    elif kind == "nanosec_overflow":
        msg.header.stamp.nanosec = NS_PER_S
    elif kind == "negative":
        msg.header.stamp.sec = -1
    elif kind == "already_served":
        msg = state_msg(last_ns - step_ns(1))
    elif kind == "far_future":
        msg = state_msg(last_ns + HORIZON_NS + 1)
    elif kind == "year_2038":
        msg.header.stamp.sec = 2**31 - 1
    return msg


CASES = {
    "nan": "non_finite", "inf_velocity": "non_finite", "short_position": "malformed",
    "nanosec_overflow": "malformed", "negative": "negative_time", "already_served": "past",
    "far_future": "future", "year_2038": "future",
}


@pytest.fixture
def local_graph(ros_context):
    """A GustNode and a Probe in one SingleThreadedExecutor (exceptions would reach the test)."""
    overrides = [Parameter(k, value=v) for k, v in SIGNALS.items()]
    overrides.append(Parameter("diagnostics_period", value=0.1))
    gust = GustNode(context=ros_context, parameter_overrides=overrides)
    node = Node("probe", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(gust)
    executor.add_node(node)
    try:
        probe = Probe(node)
        assert spin_until(executor, probe.connected, 10.0)
        yield gust, probe, executor
    finally:
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
        gust.destroy_node()


def test_each_bad_sample_is_rejected_counted_and_reported(local_graph):
    gust, probe, executor = local_graph
    last = 0
    for k in range(5):
        last = step_ns(k)
        assert probe.serve(executor, last) == expected(last)
    counts = dict.fromkeys(KINDS, 0)
    for case, kind in CASES.items():
        before = len(probe.diagnostics)
        probe.state.publish(malformed(case, last))
        counts[kind] += 1
        assert spin_until(executor, lambda: gust.rejections.by_kind("/fsw/state") == counts, 5.0), (
            case, gust.rejections.by_kind("/fsw/state"))
        assert gust.stamps.last_ns == last  # state untouched
        # The next report says WARN with the reason.
        assert spin_until(executor, lambda b=before: len(probe.diagnostics) > b, 5.0)
        status = probe.diagnostics[-1].status[0]
        values = status_values(status)
        assert status.level == DiagnosticStatus.WARN, (case, status.message)
        assert values["last_sample_rejection"].startswith(f"/fsw/state {kind}: ")
        assert values["last_sample_rejection"] in status.message
        assert values[f"rejected_samples_fsw_state_{kind}"] == str(counts[kind])
        # The good sample of the next step is served exactly, nothing came out for the bad one.
        last += step_ns(1)
        assert probe.serve(executor, last) == expected(last)
    assert sum(counts.values()) == len(CASES)

    # Once good samples flow again, the next report is OK and still carries the totals.
    before = len(probe.diagnostics)
    assert spin_until(executor, lambda: len(probe.diagnostics) > before + 1, 5.0)
    status = probe.diagnostics[-1].status[0]
    assert status.level == DiagnosticStatus.OK, status.message
    assert status_values(status)["rejected_samples"] == str(len(CASES))


def test_repeat_of_the_current_step_is_served_again_identically(local_graph):
    gust, probe, executor = local_graph
    for k in range(12):
        probe.serve(executor, step_ns(k))
    first = probe.serve(executor, step_ns(11))
    again = probe.serve(executor, step_ns(11))
    assert first == again == expected(step_ns(11))
    assert gust.stamps.repeats == 2
    assert sum(gust.rejections.by_kind("/fsw/state").values()) == 0
    # A step back (already served) is not a repeat: rejected.
    probe.state.publish(state_msg(step_ns(10)))
    assert spin_until(executor, lambda: gust.rejections.by_kind("/fsw/state")["past"] == 1, 5.0)
    assert probe.serve(executor, step_ns(12)) == expected(step_ns(12))


def test_past_tolerance_and_future_horizon_are_parameters(local_graph):
    gust, probe, executor = local_graph
    for k in range(20):
        probe.serve(executor, step_ns(k))
    result = gust.set_parameters([Parameter("past_tolerance", value=0.05)])[0]
    assert result.successful
    assert probe.serve(executor, step_ns(14)) == expected(step_ns(14))  # 5 steps back: allowed
    probe.state.publish(state_msg(step_ns(14) - 50_000_001))
    assert spin_until(executor, lambda: gust.rejections.by_kind("/fsw/state")["past"] == 1, 5.0)
    assert gust.set_parameters([Parameter("future_horizon", value=0.02)])[0].successful
    probe.state.publish(state_msg(step_ns(17)))
    assert spin_until(executor, lambda: gust.rejections.by_kind("/fsw/state")["future"] == 1, 5.0)
    assert probe.serve(executor, step_ns(16)) == expected(step_ns(16))
    short = gust.set_parameters([Parameter("future_horizon", value=0.0005)])[0]
    assert not short.successful and "shorter than one sample dt" in short.reason


# --- property-based: random malformed samples against the gust node as a process ---------

FINITE_POSITION = st.lists(st.floats(-10, 10), min_size=4, max_size=4)
NON_FINITE = st.sampled_from([math.nan, math.inf, -math.inf])


#: Latest stamp a builtin_interfaces/Time can carry, ns.
MAX_STAMP_NS = (2**31 - 1) * NS_PER_S + NS_PER_S - 1


@st.composite
def bad_samples(draw) -> tuple[str, JointState, dict]:
    """(kind, message template, fault): a random sample the node must reject.

    The draw does not depend on the node's state (hypothesis needs that); ``place`` turns it
    into a concrete message relative to the last accepted stamp.
    """
    kind = draw(st.sampled_from(sorted(set(CASES.values()))))
    msg = state_msg(0, draw(FINITE_POSITION))
    fault: dict = {}
    if kind == "non_finite":
        field = draw(st.sampled_from(["position", "velocity", "effort"]))
        values = draw(FINITE_POSITION)
        values[draw(st.integers(0, 3))] = draw(NON_FINITE)
        setattr(msg, field, values)
    elif kind == "malformed":
        if draw(st.booleans()):
            fault["nanosec"] = draw(st.integers(NS_PER_S, 2**32 - 1))
        else:
            field = draw(st.sampled_from(["position", "velocity", "effort"]))
            sizes = [n for n in range(9) if n != len(NAMES) and (field == "position" or n)]
            setattr(msg, field, [0.0] * draw(st.sampled_from(sizes)))
    elif kind == "negative_time":
        fault["sec"] = draw(st.integers(-(2**31), -1))
        fault["nanosec"] = draw(st.integers(0, NS_PER_S - 1))
    elif kind == "past":
        fault["back_fraction"] = draw(st.floats(0.0, 1.0))
    else:  # future
        fault["ahead"] = draw(st.integers(HORIZON_NS + 1, MAX_STAMP_NS))
    return kind, msg, fault


def place(msg: JointState, fault: dict, last_ns: int) -> JointState:
    """Stamp the drawn bad sample relative to ``last_ns`` (the last accepted stamp, > 0)."""
    t_ns = last_ns + step_ns(1)
    if "back_fraction" in fault:  # 1 ns .. last_ns before the last accepted stamp
        t_ns = last_ns - 1 - round(fault["back_fraction"] * (last_ns - 1))
    elif "ahead" in fault:
        t_ns = min(last_ns + fault["ahead"], MAX_STAMP_NS)
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t_ns, NS_PER_S)
    if "sec" in fault:
        msg.header.stamp.sec = fault["sec"]
    if "nanosec" in fault:
        msg.header.stamp.nanosec = fault["nanosec"]
    return msg


@pytest.fixture
def gust_process(ros_context):
    """The gust node as a process (diagnostics every 0.1 s) and a connected Probe."""
    params = [f"{k}:={str(v).lower() if isinstance(v, bool) else v}" for k, v in SIGNALS.items()]
    with child_processes() as start:
        proc = start(gust_node_argv(*params, "diagnostics_period:=0.1"))
        node = Node("probe", context=ros_context)
        executor = SingleThreadedExecutor(context=ros_context)
        executor.add_node(node)
        try:
            probe = Probe(node)
            assert spin_until(executor, probe.connected, 20.0), "gust node did not come up"
            handshakes = probe.handshake(executor, 10.0)
            assert handshakes, "the gust node never answered the state at t = 0"
            yield proc, probe, executor, handshakes
        finally:
            executor.shutdown(timeout_sec=1.0)
            node.destroy_node()


def test_random_malformed_samples_never_hurt_the_gust_process(gust_process):
    proc, probe, executor, handshakes = gust_process
    sent = dict.fromkeys(KINDS, 0)
    run = {"k": 0, "examples": 0}
    assert probe.serve(executor, 0, timeout=10.0) == expected(0)

    @settings(max_examples=50, deadline=None, database=None,
              suppress_health_check=[HealthCheck.function_scoped_fixture])
    @given(data=st.data())
    def one_bad_then_one_good(data):
        last = step_ns(run["k"])
        kind, msg, fault = data.draw(bad_samples())
        probe.state.publish(place(msg, fault, last))
        sent[kind] += 1
        run["k"] += 1
        run["examples"] += 1
        good = step_ns(run["k"])
        assert probe.serve(executor, good) == expected(good)
        assert proc.poll() is None, proc.communicate(timeout=5)[1]

    started = time.monotonic()
    one_bad_then_one_good()
    elapsed = time.monotonic() - started
    total = sum(sent.values())
    print(f"\nhypothesis: {run['examples']} malformed samples in {elapsed:.2f} s, by kind {sent}")
    assert total == run["examples"] >= 20

    def reported() -> bool:
        statuses = [d.status[0] for d in probe.diagnostics]
        return bool(statuses) and status_values(statuses[-1])["rejected_samples"] == str(total)

    assert spin_until(executor, reported, 5.0)
    values = status_values(probe.diagnostics[-1].status[0])
    assert {k: int(values.get(f"rejected_samples_fsw_state_{k}", 0)) for k in KINDS} == sent
    # Every good state once, and state 0 once more for each repeat (the handshake's, then
    # the first serve's): every state this probe sent reached the node (its writer matched).
    assert values["repeated_samples"] == str(handshakes)
    assert values["samples_published"] == str(run["k"] + 1 + handshakes)
    assert any(d.status[0].level == DiagnosticStatus.WARN for d in probe.diagnostics)
    assert proc.poll() is None
