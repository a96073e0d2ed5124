# Node parameters of the emulated robot, as ROS 2 params files write them. The Jazzy
# launch file and the launcher without ROS (shark-launch) both pass this file. Keys
# are /**/<node> so they apply in any namespace: a bare "sim_node" key means
# /sim_node only, and a namespaced node would silently get none of this file.
/**/sim_node:
  ros__parameters:
    rate_hz: 1000.0
    real_time: true
    seed: 1
    # The seabed: a seeded reef whose mean bottom lies at terrain_depth under the start; flat uses
    # seabed_depth; a grid file (.npy, .csv, .png, .tif) is the third choice.
    terrain: reef
    terrain_seed: 1
    terrain_depth: 12.0
    seabed_depth: 20.0
    initial_depth: 5.0
    # The firmware's failsafes (ArduSub's as the model): command_timeout 0 and depth_limit 0 are off.
    command_timeout: 0.0
    depth_limit: 0.0
    battery_low_fraction: 0.2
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
