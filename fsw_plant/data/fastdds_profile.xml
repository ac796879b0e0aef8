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
            <!-- A participant silent for 5 s is gone (default 20 s): a killed node's
                 endpoints and services leave the graph in seconds. Any message from a
                 participant renews its lease, so a live, busy one never expires. -->
            <leaseDuration><sec>5</sec><nanosec>0</nanosec></leaseDuration>
            <!-- Announce every 1 s (default 3 s): a lease survives 4 lost announcements. -->
            <leaseAnnouncement><sec>1</sec><nanosec>0</nanosec></leaseAnnouncement>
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
