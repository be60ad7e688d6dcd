<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>amos_experiment</name>
  <version>0.1.0</version>
  <description>The AMOS predator-recognition learning experiment: the run (experiment.run, ExperimentConfig) and its command line, node processes, the emulated-robot run, metrics, figure and video.</description>
  <maintainer email="maintainers@amos-ros.org">amos-ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>amos_common</exec_depend>
  <exec_depend>amos_description</exec_depend>
  <exec_depend>amos_preprocess</exec_depend>
  <exec_depend>amos_learning</exec_depend>
  <exec_depend>amos_cpg</exec_depend>
  <exec_depend>amos_sim_bridge</exec_depend>
  <exec_depend>amos_recorder</exec_depend>
  <!-- the emulated robot (robot emulated) runs hardware_bridge_node and bus_emulator -->
  <exec_depend>amos_hardware</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-imageio-ffmpeg-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
