<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>shark_types</name>
  <version>0.1.0</version>
  <description>ROS 2 type information of the shark, for both backends and the bag tools, without rclpy or cyclonedds: rosbags' Jazzy typestore with shark_interfaces registered, RIHS01 type hashes as rosidl computes them, ros2msg schema text, and messages as preallocated CDR bytes filled from numpy.</description>
  <maintainer email="dev@shark.example">Shark digital twin team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>shark_description</exec_depend>
  <exec_depend>shark_interfaces</exec_depend>
  <!-- rosbags is on PyPI only: rosdistro's pip key (rosdep/python.yaml) -->
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
