"""Pure stamp and array checks (fsw_plant.contract.checks), without ROS."""

from __future__ import annotations

import math

import pytest

from fsw_plant.contract.checks import (
    NS_PER_S,
    Rejection,
    StampPolicy,
    check_joint_arrays,
    check_joint_state,
    classify_stamp,
    format_ns,
    stamp_to_ns,
)
from fsw_plant.contract.wire import JointSample

POLICY = StampPolicy(past_tolerance_ns=0, future_horizon_ns=NS_PER_S)


def kind(result) -> str:
    return result.kind if isinstance(result, Rejection) else result


def test_stamp_to_ns_normalized_non_negative_only():
    assert stamp_to_ns(3, 5) == 3 * NS_PER_S + 5
    assert stamp_to_ns(0, 0) == 0
    assert kind(stamp_to_ns(0, NS_PER_S)) == "malformed"
    assert kind(stamp_to_ns(0, -1)) == "malformed"
    assert kind(stamp_to_ns(-1, 999_999_999)) == "negative_time"
    assert kind(stamp_to_ns(-(2**31), 0)) == "negative_time"


@pytest.mark.parametrize(
    ("t", "last", "expected"),
    [
        (0, None, "new"),
        (NS_PER_S, None, "new"),  # at the horizon from time 0
        (NS_PER_S + 1, None, "future"),
        (10, 10, "repeat"),
        (9, 10, "past"),
        (11, 10, "new"),
        (10 + NS_PER_S, 10, "new"),
        (11 + NS_PER_S, 10, "future"),
    ],
)
def test_classify_stamp(t, last, expected):
    assert kind(classify_stamp(t, last, POLICY)) == expected


def test_past_tolerance_admits_recent_steps_only():
    policy = StampPolicy.from_seconds(past_tolerance=0.05, future_horizon=1.0)
    last = 2 * NS_PER_S
    assert classify_stamp(last - 50_000_000, last, policy) == "new"
    rejection = classify_stamp(last - 50_000_001, last, policy)
    assert rejection.kind == "past" and "tolerance 0.050000000 s" in rejection.reason
    with pytest.raises(ValueError, match="past_tolerance"):
        StampPolicy.from_seconds(math.nan, 1.0)
    with pytest.raises(ValueError, match="future_horizon"):
        StampPolicy.from_seconds(0.0, -1.0)


def test_joint_arrays():
    names = ["a", "b"]
    assert check_joint_arrays(names, [1.0, 2.0], [], []) is None
    assert check_joint_arrays(names, [1.0, 2.0], [0.0, 0.0], [0.0, 0.0]) is None
    assert check_joint_arrays(names, [1.0], [], []).kind == "malformed"
    assert check_joint_arrays(names, [1.0, 2.0], [0.0], []).kind == "malformed"
    bad = check_joint_arrays(names, [1.0, 2.0], [], [0.0, -math.inf])
    assert bad.kind == "non_finite" and bad.reason == "effort[1] is -inf"
    assert check_joint_arrays(names, [math.nan, 2.0], [], []).reason == "position[0] is nan"


def test_check_joint_state_order_and_result():
    def msg(sec, nanosec, position):
        return JointSample(sec, nanosec, "", ("a",), tuple(position), (), ())

    assert check_joint_state(msg(1, 0, [0.0]), None, POLICY) == (NS_PER_S, "new")
    assert check_joint_state(msg(1, 0, [0.0]), NS_PER_S, POLICY) == (NS_PER_S, "repeat")
    # Arrays are checked before the stamp: a NaN sample with a bad stamp is "non_finite".
    assert check_joint_state(msg(-1, 0, [math.nan]), None, POLICY).kind == "non_finite"
    assert check_joint_state(msg(-1, 0, [0.0]), None, POLICY).kind == "negative_time"


def test_format_ns_exact():
    assert format_ns(1_000_000_001) == "1.000000001"
    assert format_ns(-5) == "-0.000000005"
