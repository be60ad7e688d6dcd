<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>amos_bringup</name>
  <version>0.1.0</version>
  <description>Bringup of the AMOS node graph: the launch file that starts the four nodes with their params files, and the composed controller (the three controller nodes in one process).</description>
  <maintainer email="maintainers@amos-ros.org">amos-ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>amos_common</exec_depend>
  <exec_depend>amos_preprocess</exec_depend>
  <exec_depend>amos_learning</exec_depend>
  <exec_depend>amos_cpg</exec_depend>
  <exec_depend>amos_sim_bridge</exec_depend>
  <exec_depend>amos_hardware</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <exec_depend>amos_description</exec_depend>

  <exec_depend>ament_index_python</exec_depend>

  <exec_depend>robot_state_publisher</exec_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
