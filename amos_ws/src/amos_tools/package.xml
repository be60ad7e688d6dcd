<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>amos_tools</name>
  <version>0.1.0</version>
  <description>Tools around the AMOS node graph: a ros2 topic echo stand-in and the parameter documentation generator.</description>
  <maintainer email="maintainers@amos-ros.org">amos-ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>amos_common</exec_depend>
  <exec_depend>amos_preprocess</exec_depend>
  <exec_depend>amos_learning</exec_depend>
  <exec_depend>amos_cpg</exec_depend>
  <exec_depend>amos_sim_bridge</exec_depend>
  <exec_depend>amos_description</exec_depend>
  <exec_depend>amos_recorder</exec_depend>
  <exec_depend>amos_hardware</exec_depend>
  <exec_depend>rclpy</exec_depend>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <test_depend>sensor_msgs</test_depend>
  <test_depend>std_msgs</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
