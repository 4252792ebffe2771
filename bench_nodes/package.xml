<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>bench_nodes</name>
  <version>0.1.0</version>
  <description>vbench bench side: ISO 8608 road signal, safety, recording and CLI orchestration.</description>
  <maintainer email="vbench@example.org">vbench developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>  <!-- replay's /clock -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- the recorder's and replay's MCAP (with its zstd and lz4 chunk codecs), the bridges'
       Rerun and Foxglove SDKs: pip packages, pinned in requirements.lock -->
  <exec_depend>python3-mcap-pip</exec_depend>
  <exec_depend>python3-zstandard</exec_depend>
  <exec_depend>python3-lz4</exec_depend>
  <exec_depend>python3-rerun-sdk-pip</exec_depend>
  <exec_depend>python3-foxglove-sdk-pip</exec_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
