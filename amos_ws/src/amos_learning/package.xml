<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>amos_learning</name>
  <version>0.1.0</version>
  <description>ICO (input correlation) learning of AMOS: the learner neuron v = rho0*u0 + rho1*u1.</description>
  <maintainer email="maintainers@amos-ros.org">amos-ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>amos_common</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-numpy</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
