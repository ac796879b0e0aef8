"""Malformed samples injected into the real plant and SAS over DDS, between lockstep steps.

Every bad /fsw/surfaces, /fsw/gust (plant), /fsw/measurements and /fsw/pitch_rate_command
(SAS) sample is rejected without touching the loop, counted by topic and kind, and reported
as WARN with the reason; no callback raises (the nodes spin in this test's executor, so an
exception would end the test), and the loop afterwards is exactly the offline sampled loop.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import TwistStamped, Vector3Stamped
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from node_graph import DT_NS, PacedGraph, stamp
from ros_helpers import spin_until
from sensor_msgs.msg import JointState

from fsw_plant.contract.checks import NS_PER_S
from fsw_plant.contract.wire import JointStateWriter, VectorWriter

TOPICS = ("/fsw/surfaces", "/fsw/gust", "/fsw/measurements", "/fsw/pitch_rate_command")
MEASUREMENTS = ["u0", "n_z", "theta", "q", "Z_T", "Z_T_dot"]
BAD_VALUES = [math.nan, math.inf, -math.inf]


@st.composite
def bad_sample(draw):
    """(topic, message, place): ``place(k)`` stamps the message so that it must be rejected
    while the plant waits at step k (k >= 2). The draws do not depend on k (hypothesis
    replays them)."""
    topic = draw(st.sampled_from(TOPICS))
    # Stamps the receivers must refuse: before step k-1 (the SAS may not have seen step k
    # yet), after step k (plant), more than 1 s ahead (SAS), or malformed.
    ahead = NS_PER_S + draw(st.integers(1, 10 * NS_PER_S))
    back = draw(st.floats(0.0, 1.0))
    stamp_fault = draw(st.sampled_from(["past", "far", "nanosec", "negative", None]))
    fault = stamp_fault or draw(st.sampled_from(["value", "length", "name"]))
    if topic in ("/fsw/surfaces", "/fsw/measurements"):
        msg = JointState()
        msg.name = ["flaperon", "canard"] if topic == "/fsw/surfaces" else list(MEASUREMENTS)
        msg.position = [0.001] * len(msg.name)
        if fault == "value":
            field = draw(st.sampled_from(["position", "velocity", "effort"]))
            values = [0.0] * len(msg.name)
            values[draw(st.integers(0, len(values) - 1))] = draw(st.sampled_from(BAD_VALUES))
            setattr(msg, field, values)
        elif fault == "length":
            sizes = [n for n in range(1, 9) if n != len(msg.name)]
            msg.position = [0.0] * draw(st.sampled_from(sizes))
        elif fault == "name":
            choice = draw(st.sampled_from(["unknown", "duplicate", "empty", "missing"]))
            if choice == "unknown":
                msg.name[0] = "elevator"
            elif choice == "duplicate":
                msg.name[1] = msg.name[0]
            elif choice == "empty":
                msg.name, msg.position = [], []
            else:  # the SAS's q, the plant's: an empty surface set is the empty case
                msg.name, msg.position = msg.name[:-3], msg.position[:-3]
                if topic == "/fsw/surfaces":
                    msg.name, msg.position = ["rudder"], [0.0]
        offset = DT_NS if topic == "/fsw/surfaces" else 2 * DT_NS
    elif topic == "/fsw/gust":
        msg = Vector3Stamped()
        msg.header.frame_id = "base_link"
        if fault == "value":
            setattr(msg.vector, draw(st.sampled_from("xyz")), draw(st.sampled_from(BAD_VALUES)))
        else:
            msg.header.frame_id = draw(st.sampled_from(["map", "base_link_frd", "odom"]))
        offset = 0
    else:
        msg = TwistStamped()
        msg.header.frame_id = "base_link_frd"
        if fault == "value":
            part = getattr(msg.twist, draw(st.sampled_from(["linear", "angular"])))
            setattr(part, draw(st.sampled_from("xyz")), draw(st.sampled_from(BAD_VALUES)))
        else:
            msg.header.frame_id = draw(st.sampled_from(["base_link", "", "map"]))
        offset = 0
    nanosec = draw(st.integers(NS_PER_S, 2**32 - 1))
    sec = draw(st.integers(-(2**31), -1))

    def place(k: int):
        now = k * DT_NS
        t_ns = {"past": round(back * (now - DT_NS - 1)), "far": now + ahead}.get(
            stamp_fault, now + offset)
        stamp(msg, t_ns)
        if stamp_fault == "nanosec":
            msg.header.stamp.nanosec = nanosec
        elif stamp_fault == "negative":
            msg.header.stamp.sec = sec
        return msg

    return topic, place


def _rejected(graph: PacedGraph) -> int:
    return graph.plant.protocol.rejections.total + graph.sas.protocol.rejections.total


@pytest.fixture
def graph(ros_context):
    g = PacedGraph(ros_context)
    try:
        yield g
    finally:
        g.close()


def test_random_bad_samples_change_nothing(graph):
    graph.start()
    for k in range(3):
        graph.step(k)
    run = {"k": 3, "sent": 0}
    by_topic = dict.fromkeys(TOPICS, 0)

    @settings(max_examples=50, deadline=None, database=None,
              suppress_health_check=[HealthCheck.function_scoped_fixture,
                                     HealthCheck.too_slow])
    @given(data=st.data())
    def bad_then_good(data):
        k = run["k"]
        for _ in range(data.draw(st.integers(1, 3))):
            topic, place = data.draw(bad_sample())
            graph.publishers[topic].publish(place(k))
            run["sent"] += 1
            by_topic[topic] += 1
        graph.step(k)
        run["k"] = k + 1
        assert spin_until(graph.executor, lambda: _rejected(graph) == run["sent"], 5.0), (
            _rejected(graph), run["sent"], graph.plant.protocol.rejections.last,
            graph.sas.protocol.rejections.last)

    started = time.monotonic()
    bad_then_good()
    elapsed = time.monotonic() - started
    n = run["k"] + 5
    for k in range(run["k"], n):
        graph.step(k)
    print(f"\n{run['sent']} bad samples in {elapsed:.2f} s ({by_topic}); "
          f"{graph.plant.protocol.rejections.values()}; {graph.sas.protocol.rejections.values()}")
    ref = graph.reference(n)
    rec = graph.recorded(n)
    assert np.max(np.abs(rec - ref.x)) / np.max(np.abs(ref.x)) < 1e-9
    assert graph.plant.protocol.timeouts == 0 and graph.plant.protocol.k == n

    def warned(node) -> list[DiagnosticStatus]:
        return [s for s in graph.diagnostics if s.hardware_id == node
                and s.level == DiagnosticStatus.WARN and "rejected" in s.message]

    assert spin_until(graph.executor, lambda: warned("fsw_plant") and warned("fsw_sas"), 2.5)
    plant_warn = warned("fsw_plant")[-1]
    assert "/fsw/" in plant_warn.message and ": " in plant_warn.message
    values = {kv.key: kv.value for kv in graph.diagnostics[-1].values}
    assert "rejected_samples" in values


def test_each_kind_is_counted_with_its_reason(graph):
    graph.start()
    graph.step(0)
    graph.step(1)
    k = 2
    cases = []
    surfaces = JointState(name=["canard"], position=[math.nan])
    cases.append(("/fsw/surfaces", surfaces, "non_finite", "position[0] is nan"))
    surfaces = JointState(name=["canard", "elevator"], position=[0.0, 0.0])
    cases.append(("/fsw/surfaces", surfaces, "malformed", "unknown names ['elevator']"))
    late = JointState(name=["canard"], position=[0.0])
    cases.append(("/fsw/surfaces", late, "past", "before the current step"))
    gust = Vector3Stamped()
    gust.header.frame_id = "base_link"
    gust.vector.z = math.inf
    cases.append(("/fsw/gust", gust, "non_finite", "vector[2] is inf"))
    meas = JointState(name=["u0", "n_z", "theta"], position=[0.0, 0.0, 0.0])
    cases.append(("/fsw/measurements", meas, "malformed", "missing names ['q'"))
    far = JointState(name=list(MEASUREMENTS), position=[0.0] * 6)
    cases.append(("/fsw/measurements", far, "future", "after the last accepted"))
    command = TwistStamped()
    command.header.frame_id = "base_link"
    cases.append(("/fsw/pitch_rate_command", command, "malformed", "is not base_link_frd"))
    # Bytes that are no message of the topic's type (a raw publisher's garbage): cut short.
    for topic, good in (
            ("/fsw/surfaces", JointStateWriter(("canard",)).encode(0, 0, [0.0])),
            ("/fsw/gust", VectorWriter(3, "base_link").encode(0, 0, [0.0] * 3)),
            ("/fsw/measurements", JointStateWriter(MEASUREMENTS).encode(0, 0, [0.0] * 6)),
            ("/fsw/pitch_rate_command", VectorWriter(6, "base_link_frd").encode(0, 0, [0.0] * 6))):
        for cut, reason in ((2, "not a "), (30, "byte"), (len(good) - 3, "byte")):
            cases.append((topic, good[:cut], "malformed", reason))
    for topic, msg, kind, reason in cases:
        t_ns = {"past": (k - 1) * DT_NS}.get(kind, k * DT_NS)
        if not isinstance(msg, bytes):
            stamp(msg, 100 * NS_PER_S if msg is far else t_ns)
        before = _rejected(graph)
        graph.publishers[topic].publish(msg)
        assert spin_until(graph.executor, lambda b=before: _rejected(graph) == b + 1, 5.0), topic
        node = graph.plant if topic in ("/fsw/surfaces", "/fsw/gust") else graph.sas
        log = node.protocol.rejections
        assert log.last.startswith(f"{topic} {kind}: ") and reason in log.last, log.last
        assert log.counts[(topic, kind)] >= 1
        graph.step(k)
        k += 1
    ref = graph.reference(k)
    assert np.max(np.abs(graph.recorded(k) - ref.x)) / np.max(np.abs(ref.x)) < 1e-9
