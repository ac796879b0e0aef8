<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile of the FSW graph, applied by fsw_plant.contract.runtime to every node process
  unless FASTRTPS_DEFAULT_PROFILES_FILE is already set (point it at your own file to override).
  Only timing is set here; every endpoint's ROS QoS (reliability, history, durability) comes
  from the code. Measurements behind the numbers: docs/hosts.md.

  participant: a process announces itself every 0.1 s (Fast DDS default: 3 s) and is dropped by
  its peers 2 s after its last message (Fast DDS default: 20 s; any message from a participant
  renews its lease). A process that starts is discovered by the running ones at once, but
  discovers each of them only at its next announcement: the announcement period is how long a
  restarted SAS waits to see the plant and the gust node, and how long a plant started last
  waits to see an observer that was already running (fsw_plant/contract/discovery.py). A
  killed node's endpoints disappear in about 2 s, which is how the plant and the SAS tell a
  dead gust node or SAS (no matched publisher) from a late sample (publisher still matched):
  see docs/faults.md.

  data_writer: a reliable writer sends a heartbeat every 10 ms while a reader has not
  acknowledged a sample (Fast DDS default: 3 s) and resends at once on a NACK (default: 5 ms);
  data_reader: a reader answers a heartbeat at once (default: 5 ms). A sample lost on the wire
  (or sent just before its reader matched) is repaired only on the NACK that a heartbeat asks
  for; in lockstep nothing else comes until the step completes, so the heartbeat period is
  what a lost packet costs: across hosts with 20 % of the packets lost the loop flies about
  60 steps/s with 10 ms, 36 with 10 ms and the default response delays, about 6 with 100 ms.
  On one host the heartbeats cost nothing measurable.
-->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <participant profile_name="fsw_participant" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>2</sec></leaseDuration>
            <leaseAnnouncement><nanosec>100000000</nanosec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
    <data_writer profile_name="fsw_data_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>10000000</nanosec></heartbeatPeriod>
        <nackResponseDelay><sec>0</sec><nanosec>0</nanosec></nackResponseDelay>
      </times>
    </data_writer>
    <data_reader profile_name="fsw_data_reader" is_default_profile="true">
      <times>
        <heartbeatResponseDelay><sec>0</sec><nanosec>0</nanosec></heartbeatResponseDelay>
      </times>
    </data_reader>
  </profiles>
</dds>
