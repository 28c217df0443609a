<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS (rmw_fastrtps_cpp, ROS 2 Jazzy) participant profile for camera frames over 512 KB.

  Fast DDS's built-in shared-memory transport has a 512 KB segment per participant. A larger
  sample sent best effort (the sensor_data QoS of most camera drivers) loses fragments, and with
  them whole frames: measured here (scripts/bench_camera.py), 640x360 rgb8 frames (691 KB) at
  30 fps reached the camera node 25-58 times out of 300. The segment that matters is the
  PUBLISHER's: the camera driver's process must load this file; loading it everywhere is harmless.

      export FASTRTPS_DEFAULT_PROFILES_FILE=<this file>   # scripts/env.sh does this unless set

  The segment below holds 5 in-flight frames up to 1280x720 rgb8 (2.8 MB each); raise it for
  larger frames. UDPv4 stays for peers on other hosts (the robot PC, a camera PC).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>softbo_shm_large_frames</transport_id>
        <type>SHM</type>
        <segment_size>16777216</segment_size>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>softbo_udpv4</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="softbo_large_frames" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>softbo_shm_large_frames</transport_id>
          <transport_id>softbo_udpv4</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
