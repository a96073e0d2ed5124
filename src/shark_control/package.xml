<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>shark_control</name>
  <version>0.1.0</version>
  <description>Controllers of the robotic shark: the sinusoidal gait law and the barycenter stepper model, and their nodes.</description>
  <maintainer email="dev@shark.example">Shark digital twin team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>shark_description</exec_depend>
  <exec_depend>shark_backend</exec_depend>
  <exec_depend>shark_interfaces</exec_depend>
  <exec_depend>shark_types</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
