# The robot firmware's failsafe state, published by the simulator on each change (reliable, transient
# local, depth 1, so a late subscriber gets the latest). Modelled on ArduSub's failsafes.

std_msgs/Header header

# NORMAL: the controllers drive the actuators. SURFACING: the firmware has taken them (tail beating
# straight, fins up, weight aft) and climbs. SURFACED: at the surface, tail stopped. The failsafe latches.
uint8 STATE_NORMAL=0
uint8 STATE_SURFACING=1
uint8 STATE_SURFACED=2
uint8 state

# Every trigger so far, a bit set: no command for command_timeout s, the depth limit, a low battery.
uint8 CAUSE_COMMAND_TIMEOUT=1
uint8 CAUSE_DEPTH_LIMIT=2
uint8 CAUSE_LOW_BATTERY=4
uint8 causes

# What the simulator logged on /rosout for the latest change.
string reason
