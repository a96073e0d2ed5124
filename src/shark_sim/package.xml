<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>shark_sim</name>
  <version>0.1.0</version>
  <description>Simulator of the robotic shark: pure 6-DOF dynamics core (Fossen), batch sweeps, the reproduction of the paper and the simulator node.</description>
  <maintainer email="dev@shark.example">Shark digital twin team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>shark_description</exec_depend>
  <exec_depend>shark_backend</exec_depend>
  <exec_depend>shark_types</exec_depend>
  <exec_depend>shark_interfaces</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>shark_control</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- dask[distributed] (batches on a cluster): rosdistro's rosdep/python.yaml has no key for dask or
       distributed (checked at 8468e88c, 2026-08-22); pyproject.toml installs it from PyPI. -->
  <!-- launch/shark.launch.py: its actions, the share directory, and `ros2 bag record -s mcap` -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>ros2bag</exec_depend>
  <exec_depend>rosbag2_storage_mcap</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
