<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>softbo_common</name>
  <version>0.1.0</version>
  <description>The graph's contract in one module: topic and service names, QoS, status codes and field lists derived from softbo_msgs, imported by every softbo node, the bag and the tests.</description>
  <maintainer email="softbo@example.com">softbo developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>softbo_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
