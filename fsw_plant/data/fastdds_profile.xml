<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS profile of the FSW graph's processes (docs/hosts.md). Every node process points
  FASTRTPS_DEFAULT_PROFILES_FILE at this file before rclpy.init unless the variable (or
  FASTDDS_DEFAULT_PROFILES_FILE) is already set; set it to your own file, or to an empty
  value for Fast DDS's built-in defaults. Only timing is changed; the ROS QoS of every
  publisher and subscription (reliability, history, depth, durability) still comes from the
  code. The numbers are measured choices (docs/hosts.md has the measurements).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="fsw_participant" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <!-- A participant silent for 2 s is gone (default 20 s): a killed node's
                 endpoints and services leave the graph 2 s after the kill, so a client that
                 waits for a restarted service waits for the live one. Any message from a
                 participant renews its lease, so a live, busy one does not expire. -->
            <leaseDuration><sec>2</sec><nanosec>0</nanosec></leaseDuration>
            <!-- Announce every 0.5 s (default 3 s): an idle participant's lease survives 3
                 lost announcements in a row. -->
            <leaseAnnouncement><sec>0</sec><nanosec>500000000</nanosec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
    <data_writer profile_name="fsw_data_writer" is_default_profile="true">
      <times>
        <!-- A reliable sample lost on the wire is repaired on the reader's NACK, which only a
             heartbeat asks for; in lockstep no later sample comes before the repair, so the
             step waits for the next heartbeat: 10 ms here (default 3 s). -->
        <heartbeatPeriod><sec>0</sec><nanosec>10000000</nanosec></heartbeatPeriod>
        <!-- Resend at once on a NACK (default 5 ms). -->
        <nackResponseDelay><sec>0</sec><nanosec>0</nanosec></nackResponseDelay>
      </times>
    </data_writer>
    <data_reader profile_name="fsw_data_reader" is_default_profile="true">
      <times>
        <!-- Answer a heartbeat at once (default 5 ms). -->
        <heartbeatResponseDelay><sec>0</sec><nanosec>0</nanosec></heartbeatResponseDelay>
      </times>
    </data_reader>
  </profiles>
</dds>
