"""The diagnostics every node publishes: one ``DiagnosticStatus`` per node on /diagnostics.

A node's health is (level, message, key/values), level ``ok`` | ``warn`` | ``error``, as its
pure protocol object reports it; ``diagnostic_array`` stamps it with the node's clock and names
it after the node (``name`` = fully qualified node name, ``hardware_id`` = node name).
"""

from __future__ import annotations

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
