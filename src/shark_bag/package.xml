<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>shark_bag</name>
  <version>0.1.0</version>
  <description>Runs of the emulated shark as rosbag2 MCAP bags: a recorder node for machines without ROS, repair of bags left by a killed recorder, analysis, replay, sweeps through the graph, and system identification from bags.</description>
  <maintainer email="dev@shark.example">Shark digital twin team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>shark_backend</exec_depend>
  <exec_depend>shark_types</exec_depend>
  <exec_depend>shark_sim</exec_depend>
  <exec_depend>shark_control</exec_depend>
  <exec_depend>shark_description</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- shark-identify: least squares -->
  <exec_depend>python3-scipy</exec_depend>
  <!-- No apt packages: rosdistro's pip keys (rosdep/python.yaml). mcap has no key of its own;
       mcap-ros2-support's pip package requires it, and the tests read bags with both. -->
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>mcap-ros2-support</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
