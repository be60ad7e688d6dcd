<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>amos_recorder</name>
  <version>0.1.0</version>
  <description>The AMOS recorder: recorder_node records every topic of the graph to a rosbag2 bag (a CDR fast path for the per-tick topics) and one row per tick to timeseries.csv.</description>
  <maintainer email="maintainers@amos-ros.org">amos-ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>amos_common</exec_depend>
  <exec_depend>amos_description</exec_depend>
  <exec_depend>amos_sim_bridge</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>

  <exec_depend>tf2_msgs</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>builtin_interfaces</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
