<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>amos_studies</name>
  <version>0.1.0</version>
  <description>Studies of the AMOS controller: the offline closed loop, gait check, gait table and arena runs (no ROS), and the batch sweeps and science studies over the experiment (Dask).</description>
  <maintainer email="maintainers@amos-ros.org">amos-ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>amos_common</exec_depend>
  <exec_depend>amos_description</exec_depend>
  <exec_depend>amos_preprocess</exec_depend>
  <exec_depend>amos_learning</exec_depend>
  <exec_depend>amos_cpg</exec_depend>
  <exec_depend>amos_sim_bridge</exec_depend>
  <exec_depend>amos_recorder</exec_depend>
  <exec_depend>amos_experiment</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-distributed-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
