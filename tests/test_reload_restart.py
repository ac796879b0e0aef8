"""A reload sent while a restarted scheduler's old service is still in discovery is answered
the first time.

A SIGKILLed scheduler's participant stays in discovery until its lease expires (Fast DDS's
default 20 s; 2 s with the packaged profile), and so do its service endpoints: a Trigger
client's ``wait_for_service`` returns at once on them. The old scheduler here runs with Fast
DDS's defaults, so its stale service is certainly still listed while the restarted one (with
the packaged profile) comes up. Measured facts this test pins down:

- a request sent before the restarted scheduler's request reader is discovered goes to the
  dead reader alone; the request topic is volatile, so the restarted server, matched later,
  never receives it (no answer, the new scheduler logs no reload);
- a request sent once the restarted server's request reader is discovered is answered the
  first time, although the old service is still listed beside it.
"""

from __future__ import annotations

import signal
import sys
import time

import pytest

pytest.importorskip("rclpy")

from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from ros_helpers import child_processes, request_reader_gids, spin_until
from std_srvs.srv import Trigger

from fsw_sas.sas_node import SasNode

SERVICE = "/fsw_gain_scheduler/reload"
SCHEDULER = [sys.executable, "-m", "fsw_sas.scheduler_node", "--ros-args",
             "-p", "grid_ft_s:=[800.0,1000.0,1200.0]", "-p", "velocity_ft_s:=1100.0"]


def test_reload_after_scheduler_restart_answered_first_time(ros_context, capsys):
    sas = SasNode(ros_context)
    caller = Node("reload_caller", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    for node in (sas, caller):
        executor.add_node(node)
    with child_processes() as start:
        try:
            # The old scheduler with Fast DDS's defaults: a 20 s lease.
            old = start(SCHEDULER, env={"FASTRTPS_DEFAULT_PROFILES_FILE": ""})
            client = caller.create_client(Trigger, SERVICE)
            assert spin_until(executor, client.service_is_ready, 30.0)
            first = client.call_async(Trigger.Request())
            assert spin_until(executor, first.done, 10.0) and first.result().success
            stale = request_reader_gids(caller, SERVICE)
            assert len(stale) == 1

            old.send_signal(signal.SIGKILL)
            old.wait(timeout=5.0)
            killed = time.monotonic()
            # Sent before any live server exists: the dead reader alone is matched.
            lost = client.call_async(Trigger.Request())
            new = start(SCHEDULER)
            spawned = time.monotonic()
            assert spin_until(executor, lambda: request_reader_gids(caller, SERVICE) - stale,
                              30.0, 0.005), "the restarted scheduler's service was not found"
            discovered = time.monotonic()
            listed = request_reader_gids(caller, SERVICE)
            assert stale <= listed, "the old service left discovery: the case is not tested"

            # A new caller, as a user's tool started now, waits for the service and calls once.
            fresh = caller.create_client(Trigger, SERVICE)
            assert spin_until(executor, fresh.service_is_ready, 10.0)
            sent = time.monotonic()
            reply = fresh.call_async(Trigger.Request())
            assert spin_until(executor, reply.done, 10.0), "the first request was not answered"
            answered = time.monotonic()
            # The existing client, called again once: answered too.
            again = client.call_async(Trigger.Request())
            assert spin_until(executor, again.done, 10.0)
            assert not lost.done(), "a request sent to the dead server alone was answered"
            assert new.poll() is None
        finally:
            executor.shutdown(timeout_sec=1.0)
            caller.destroy_node()
            sas.destroy_node()
    assert reply.result().success, reply.result().message
    assert again.result().success, again.result().message
    with capsys.disabled():
        print(f"\nscheduler SIGKILL, restarted at once: its service discovered "
              f"{discovered - spawned:.2f} s after the spawn ({discovered - killed:.2f} s after "
              f"the kill, old service still listed: {len(listed)} request readers); first "
              f"request answered in {(answered - sent) * 1e3:.0f} ms: "
              f"{reply.result().message}; the request sent to the dead server alone: never "
              f"answered ({answered - killed:.1f} s)")
