# Node parameters of the emulated robot, as ROS 2 params files write them. The Jazzy
# launch file and the launcher without ROS (shark-launch) both pass this file. Keys
# are /**/<node> so they apply in any namespace: a bare "sim_node" key means
# /sim_node only, and a namespaced node would silently get none of this file.
/**/sim_node:
  ros__parameters:
    rate_hz: 1000.0
    real_time: true
    seed: 1
    seabed_depth: 20.0
    initial_depth: 5.0
    joint_state_rate: 50.0
/**/gait_node:
  ros__parameters:
    frequency: 0.0
    offset: 0.0
    pectoral_fin_angle: 0.0
    enable: false
/**/barycenter_node:
  ros__parameters:
    initial_position: 0.0
