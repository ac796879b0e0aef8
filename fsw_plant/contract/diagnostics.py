"""The diagnostics every node publishes: one ``DiagnosticStatus`` per node on /diagnostics.

A node's health is (level, message, key/values), level ``ok`` | ``warn`` | ``error``, as its
pure protocol object reports it; ``diagnostic_array`` stamps it with the node's clock and names
it after the node (``name`` = fully qualified node name, ``hardware_id`` = node name).
``MessageCounts`` counts the messages a node received and published on each topic, for its
report (a soak run compares them across the nodes: nothing lost).
"""

from __future__ import annotations

from collections import defaultdict

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node

LEVELS = {"ok": DiagnosticStatus.OK, "warn": DiagnosticStatus.WARN,
          "error": DiagnosticStatus.ERROR}


def diagnostic_array(node: Node, level: str, message: str,
                     values: dict[str, object]) -> DiagnosticArray:
    """One status of ``node`` (``level`` a key of LEVELS) with its key/values as strings."""
    status = DiagnosticStatus(
        level=LEVELS[level], name=node.get_fully_qualified_name(), message=message,
        hardware_id=node.get_name(),
        values=[KeyValue(key=k, value=str(v)) for k, v in values.items()])
    array = DiagnosticArray(status=[status])
    array.header.stamp = node.get_clock().now().to_msg()
    return array


class MessageCounts:
    """Messages a node received (every one its callback was given, rejected ones included) and
    published, per topic; ``values`` are diagnostic keys ``received_<topic>`` and
    ``published_<topic>`` (the topic's slashes as underscores: ``received_fsw_surfaces``)."""

    def __init__(self) -> None:
        self._received: defaultdict[str, int] = defaultdict(int)
        self._published: defaultdict[str, int] = defaultdict(int)

    def received(self, topic: str) -> None:
        """One message came in on ``topic``."""
        self._received[topic] += 1

    def published(self, topic: str) -> None:
        """One message went out on ``topic``."""
        self._published[topic] += 1

    def values(self) -> dict[str, int]:
        """The counts as diagnostic key/values, received first, topics in first-seen order."""
        return {**{f"received{t.replace('/', '_')}": n for t, n in self._received.items()},
                **{f"published{t.replace('/', '_')}": n for t, n in self._published.items()}}
