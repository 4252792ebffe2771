<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS defaults for every vbench process (loaded through FASTRTPS_DEFAULT_PROFILES_FILE by
  vbench_ros.middleware, unless the user has set that variable to a profile of their own).

  Participant, discovery: a participant that starts after another has finished its initial
  announcements is only found at the other's next periodic announcement, 3 s by default. The
  runner starts five processes within about a second, so the last one waited up to 3 s for its
  matches. A 0.25 s announcement period (and more initial shots) brings startup to the first
  sample under 5 s; the extra discovery traffic is a few small packets per second on localhost.

  Data writer, heartbeat: a RELIABLE reader that misses one sample (its shared-memory port
  overflowed while its process was starved of CPU) holds back every later sample of that
  writer until the writer's next heartbeat lets it ask for the missing one. With the default
  3 s period, repairs came only with heartbeats piggybacked on the data, and one stream stood
  still at the supervisor for up to 0.66 s while the others flowed: a staleness trip (limit
  0.5 s) on a healthy bench. A 50 ms period bounds the hold to about 50 ms; it costs one small
  message per writer and reader every 50 ms (tests/bench/bench_stream_holds.py).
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
  <data_writer profile_name="vbench_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
