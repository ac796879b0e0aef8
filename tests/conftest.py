"""Shared test fixtures: ROS traffic isolation.

Every test process gets its own ROS_DOMAIN_ID (derived from the pid, so parallel runs on one
machine do not cross-talk) and LOCALHOST discovery. Tests that need rclpy create their own
``rclpy.Context`` through the ``ros_context`` fixture, which is shut down afterwards.
"""

from __future__ import annotations

import importlib.util
import os
import sys

import pytest

#: Domain ids 1..200 are used; 0 (the default) is left to interactive use.
_DOMAIN = 1 + os.getpid() % 200
os.environ["ROS_DOMAIN_ID"] = str(_DOMAIN)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.pop("ROS_LOCALHOST_ONLY", None)
# The project installs its ament index into the interpreter's prefix (the venv).
os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)
# The graph's Fast DDS profile, as every node process uses it (the child processes inherit it).
if importlib.util.find_spec("rclpy") is not None:
    from fsw_plant.contract.runtime import apply_dds_profile

    apply_dds_profile()


@pytest.fixture
def ros_domain() -> int:
    """The ROS_DOMAIN_ID of this test process (also set in os.environ for children)."""
    return _DOMAIN


@pytest.fixture
def ros_context():
    """A fresh, initialized rclpy Context for one test, shut down afterwards."""
    rclpy = pytest.importorskip("rclpy")
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=_DOMAIN)
    try:
        yield context
    finally:
        if context.ok():
            rclpy.shutdown(context=context)
