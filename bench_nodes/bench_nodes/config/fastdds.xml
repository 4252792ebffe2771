<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS participant defaults for the vbench processes (set through
  FASTRTPS_DEFAULT_PROFILES_FILE by bench_nodes.runner).

  Why: a participant that starts after another has finished its initial announcements is only
  found at the other's next periodic announcement, 3 s by default. The runner starts five
  processes within about a second, so the last one waited up to 3 s for its matches. A 0.25 s
  announcement period (and more initial shots) brings startup to the first sample under 5 s;
  the extra discovery traffic is a few small packets per second on localhost.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="vbench_participant" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <leaseDuration><sec>20</sec></leaseDuration>
          <leaseAnnouncement><sec>0</sec><nanosec>250000000</nanosec></leaseAnnouncement>
          <initialAnnouncements>
            <count>10</count>
            <period><sec>0</sec><nanosec>50000000</nanosec></period>
          </initialAnnouncements>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
</profiles>
