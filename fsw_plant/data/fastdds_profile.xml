<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile of the FSW graph, applied by fsw_plant.contract.runtime to every node process
  unless FASTRTPS_DEFAULT_PROFILES_FILE is already set (point it at your own file to override).

  participant: a process announces itself every 0.5 s and is dropped by its peers 2 s after its
  last announcement (Fast DDS default: 20 s). A killed node's endpoints then disappear in about
  2 s, which is how the plant and the SAS tell a dead gust node or SAS (no matched publisher)
  from a late sample (publisher still matched): see docs/faults.md.

  data_writer: a reliable writer sends a heartbeat every 100 ms (Fast DDS default: 3 s), so a
  sample a reader missed (for example one sent just before that reader matched the writer) is
  repaired within about 100 ms; in lockstep nothing else would trigger the repair until the step
  completes.
-->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <participant profile_name="fsw_participant" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>2</sec></leaseDuration>
            <leaseAnnouncement><nanosec>500000000</nanosec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
    <data_writer profile_name="fsw_data_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
