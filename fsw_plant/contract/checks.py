"""Checks of incoming simulation samples: stamps and value arrays (pure, no ROS import).

Any node that consumes stamped simulation samples (the gust node's ``/fsw/state``; the plant's
``/fsw/surfaces``, the SAS's ``/fsw/measurements`` may reuse it) can run these checks before it
touches its state. Every check returns ``None`` for a good input or a ``Rejection`` that says
what is wrong, so a caller can count rejections by kind and report the reason.

Time is handled in integer nanoseconds, as ``builtin_interfaces/Time`` carries it
(``sec`` int32, ``nanosec`` uint32), so no rounding enters the comparisons.

What "past" and "future" mean for a lockstep consumer (``StampPolicy``): the consumer serves
one sample per simulation step, its output a pure function of the stamp. Relative to the last
accepted stamp ``last``:

* ``t == last``: a re-request of the current step (the producer re-sent it, for example after a
  timeout). It is accepted and served again; the output is the same numbers as the first time,
  so determinism is kept. ``classify_stamp`` reports it as ``repeat`` so the caller can count it.
* ``t < last``: the past. Rejected (kind ``past``) if ``last - t > past_tolerance_ns``; with the
  default tolerance 0 every earlier stamp is rejected, including already-served ones. A
  positive tolerance lets a producer step back by up to that much (a re-run of recent steps).
* ``t > last + future_horizon_ns``: the far future, rejected (kind ``future``): one corrupt
  stamp would otherwise move ``last`` so far ahead that every good sample after it is "past".
* Before the first accepted sample ``last`` is ``None`` and the reference is time 0 (the
  simulation starts at t = 0: sample k is at k dt), so the first stamp must lie in
  ``[0, future_horizon_ns]``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

NS_PER_S = 1_000_000_000
#: Rejection kinds, in the order a message is checked.
KINDS = ("malformed", "non_finite", "negative_time", "past", "future")


@dataclass(frozen=True)
class Rejection:
    """Why a sample was rejected: ``kind`` (one of ``KINDS``) and a human-readable reason."""

    kind: str
    reason: str


@dataclass(frozen=True)
class StampPolicy:
    """How far a stamp may lie behind and ahead of the last accepted one, ns (both >= 0)."""

    past_tolerance_ns: int = 0
    future_horizon_ns: int = NS_PER_S

    @classmethod
    def from_seconds(cls, past_tolerance: float, future_horizon: float) -> StampPolicy:
        """A policy from a past tolerance and a future horizon in seconds (finite, >= 0)."""
        for name, value in (("past_tolerance", past_tolerance), ("future_horizon", future_horizon)):
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} must be a finite number >= 0 s, got {value}")
        return cls(round(past_tolerance * NS_PER_S), round(future_horizon * NS_PER_S))


def stamp_to_ns(sec: int, nanosec: int) -> int | Rejection:
    """``sec`` s + ``nanosec`` ns as integer ns, or a Rejection for a malformed or negative stamp.

    ``nanosec`` must lie in [0, 1e9) (a normalized ``builtin_interfaces/Time``); the total must
    not be negative (simulation time starts at 0).
    """
    if not (isinstance(sec, int) and isinstance(nanosec, int)):
        return Rejection("malformed", f"stamp fields must be integers, got {sec!r}, {nanosec!r}")
    if not 0 <= nanosec < NS_PER_S:
        return Rejection("malformed", f"stamp nanosec {nanosec} is outside [0, 1e9)")
    total = sec * NS_PER_S + nanosec
    if total < 0:
        return Rejection("negative_time", f"stamp {format_ns(total)} s is negative")
    return total


def classify_stamp(t_ns: int, last_ns: int | None, policy: StampPolicy) -> str | Rejection:
    """``"new"``, ``"repeat"`` (t == last) or a Rejection, for stamp ``t_ns`` (ns, >= 0).

    ``last_ns`` is the last accepted stamp (ns) or None before the first; see the module
    docstring for the rules.
    """
    reference = 0 if last_ns is None else last_ns
    if last_ns is not None and t_ns == last_ns:
        return "repeat"
    if t_ns < reference and reference - t_ns > policy.past_tolerance_ns:
        return Rejection(
            "past",
            f"stamp {format_ns(t_ns)} s is {format_ns(reference - t_ns)} s before the last "
            f"accepted {format_ns(reference)} s "
            f"(tolerance {format_ns(policy.past_tolerance_ns)} s)",
        )
    if t_ns - reference > policy.future_horizon_ns:
        return Rejection(
            "future",
            f"stamp {format_ns(t_ns)} s is {format_ns(t_ns - reference)} s after the last "
            f"accepted {format_ns(reference)} s (horizon {format_ns(policy.future_horizon_ns)} s)",
        )
    return "new"


def check_finite(name: str, values: Sequence[float]) -> Rejection | None:
    """A Rejection naming the first NaN or infinite entry of ``values`` (field ``name``)."""
    if math.isfinite(sum(values, 0.0)):  # a NaN or an infinity makes the sum non-finite
        return None
    for i, value in enumerate(values):
        if not math.isfinite(value):
            return Rejection("non_finite", f"{name}[{i}] is {value}")
    return None  # finite values whose sum overflowed


def check_joint_arrays(
    names: Sequence[str],
    position: Sequence[float],
    velocity: Sequence[float],
    effort: Sequence[float],
) -> Rejection | None:
    """Check a JointState's arrays: position one value per name; velocity and effort empty
    or one per name; every value finite. Units are the producer's (SI on /fsw topics)."""
    n = len(names)
    arrays = (("position", position), ("velocity", velocity), ("effort", effort))
    for field, values in arrays:
        if len(values) != n and (field == "position" or len(values) != 0):
            return Rejection("malformed", f"{field} has {len(values)} values for {n} names")
    for field, values in arrays:
        problem = check_finite(field, values) if len(values) else None
        if problem is not None:
            return problem
    return None


def check_joint_state(
    sample: object, last_ns: int | None, policy: StampPolicy
) -> tuple[int, str] | Rejection:
    """Check a decoded ``sensor_msgs/JointState`` sample (duck-typed, as
    fsw_plant.contract.wire.JointSample: ``sec``, ``nanosec``, ``name``, ``position``, ``velocity``,
    ``effort``).

    Returns ``(stamp ns, "new" | "repeat")`` for a good sample, else the first Rejection found:
    arrays first, then the stamp, then its place relative to ``last_ns`` (ns or None).
    """
    problem = check_joint_arrays(sample.name, sample.position, sample.velocity, sample.effort)
    if problem is not None:
        return problem
    t_ns = stamp_to_ns(sample.sec, sample.nanosec)
    if isinstance(t_ns, Rejection):
        return t_ns
    verdict = classify_stamp(t_ns, last_ns, policy)
    if isinstance(verdict, Rejection):
        return verdict
    return t_ns, verdict


def format_ns(t_ns: int) -> str:
    """Integer ns as seconds with 9 decimals (exact, no float rounding)."""
    sign = "-" if t_ns < 0 else ""
    sec, nanosec = divmod(abs(t_ns), NS_PER_S)
    return f"{sign}{sec}.{nanosec:09d}"


def check_names(names: Sequence[str], known: Iterable[str],
                required: Iterable[str] = ()) -> Rejection | None:
    """A ``malformed`` Rejection for an empty, duplicated, unknown or missing name."""
    if not names:
        return Rejection("malformed", "name is empty")
    if len(set(names)) != len(names):
        return Rejection("malformed", f"duplicate names in {list(names)}")
    known = set(known)
    unknown = [n for n in names if n not in known]
    if unknown:
        return Rejection("malformed", f"unknown names {unknown}")
    missing = [n for n in required if n not in names]
    if missing:
        return Rejection("malformed", f"missing names {missing}")
    return None


def lockstep_stamp(t_ns: int, current_ns: int) -> Rejection | None:
    """A Rejection unless ``t_ns`` is the current lockstep step ``current_ns`` (both ns)."""
    if t_ns < current_ns:
        return Rejection("past", f"stamp {format_ns(t_ns)} s is before the current step "
                                 f"{format_ns(current_ns)} s")
    if t_ns > current_ns:
        return Rejection("future", f"stamp {format_ns(t_ns)} s is after the current step "
                                   f"{format_ns(current_ns)} s")
    return None


class StampTracker:
    """The stamps a lockstep consumer accepts, relative to the last one it accepted.

    The first valid stamp (normalized, >= 0) is accepted whatever it is, so a consumer can
    join a producer that is already running; later stamps are classified against the last
    accepted one by ``classify_stamp`` with a ``StampPolicy`` of ``past_tolerance`` and
    ``future_horizon`` (s). ``repeats`` counts accepted repeats of the last stamp.
    """

    def __init__(self, future_horizon: float, past_tolerance: float = 0.0) -> None:
        self.policy = StampPolicy.from_seconds(past_tolerance, future_horizon)
        self.last_ns: int | None = None
        self.repeats = 0

    def check(self, sec: int, nanosec: int) -> int | Rejection:
        """The stamp in ns if it would be accepted now, else why not (nothing changes)."""
        t_ns = stamp_to_ns(sec, nanosec)
        if isinstance(t_ns, Rejection) or self.last_ns is None:
            return t_ns
        verdict = classify_stamp(t_ns, self.last_ns, self.policy)
        return verdict if isinstance(verdict, Rejection) else t_ns

    def accept(self, sec: int, nanosec: int) -> int | Rejection:
        """``check``, and remember an accepted stamp as the last one."""
        t_ns = self.check(sec, nanosec)
        if not isinstance(t_ns, Rejection):
            self.repeats += t_ns == self.last_ns
            self.last_ns = t_ns
        return t_ns


class RejectionLog:
    """Counts rejected samples by ``topic`` and kind and keeps the last reason (no ROS).

    ``since_report`` counts rejections since the last ``reported()`` call, so a node can say
    WARN in the report that follows a rejection and OK once good samples flow again.
    """

    def __init__(self, topics: Iterable[str]) -> None:
        self.counts = {(topic, kind): 0 for topic in topics for kind in KINDS}
        self.since_report = 0
        self.last = ""

    def add(self, topic: str, rejection: Rejection) -> str:
        """Count one rejection; returns the line to log ("<topic> <kind>: <reason>")."""
        self.counts[(topic, rejection.kind)] += 1
        self.since_report += 1
        self.last = f"{topic} {rejection.kind}: {rejection.reason}"
        return self.last

    def by_kind(self, topic: str) -> dict[str, int]:
        """Rejections on ``topic`` so far, by kind (every kind of ``KINDS``)."""
        return {kind: self.counts[(topic, kind)] for kind in KINDS}

    @property
    def total(self) -> int:
        """All rejections so far."""
        return sum(self.counts.values())

    def reported(self) -> None:
        """Start a new report interval."""
        self.since_report = 0

    def summary(self) -> str:
        """The diagnostics message for the rejections since the last report."""
        return f"rejected {self.since_report} samples since the last report; last: {self.last}"

    def values(self) -> dict[str, object]:
        """Diagnostic key/values: total, per topic and kind (non-zero only), last reason."""
        out: dict[str, object] = {"rejected_samples": self.total,
                                  "last_sample_rejection": self.last}
        for (topic, kind), count in self.counts.items():
            if count:
                out[f"rejected_samples{topic.replace('/', '_')}_{kind}"] = count
        return out
