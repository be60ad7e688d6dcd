<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>amos_description</name>
  <version>0.1.0</version>
  <description>The AMOS robot description: the URDF generated from one robot table, its frames, and a state publisher.</description>
  <maintainer email="maintainers@amos-ros.org">amos-ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>amos_common</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>

  <exec_depend>builtin_interfaces</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
