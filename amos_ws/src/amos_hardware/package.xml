<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>amos_hardware</name>
  <version>0.1.0</version>
  <description>The real AMOS: a Dynamixel Protocol 2.0 servo-bus bridge with the simulator's topics, a wire-level bus emulator to test and dry-run it, and calibration.</description>
  <maintainer email="maintainers@amos-ros.org">amos-ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>amos_common</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-dynamixel-sdk-pip</exec_depend>
  <!-- Only the emulator's simulated physics (bus_emulator with physics "sim") uses the simulator. -->
  <exec_depend>amos_sim_bridge</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-serial</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
