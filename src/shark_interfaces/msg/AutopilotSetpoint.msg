# Setpoint of the autopilot (shark_control autopilot_node): a vertical target, a heading and a speed.
# A setpoint outside the limits (or not finite) is refused with a log line naming the field and the
# limit; the last valid setpoint stays in force.

std_msgs/Header header

# What value means.
uint8 MODE_DEPTH=0
uint8 MODE_ALTITUDE=1
uint8 mode

# MODE_DEPTH: depth of the pressure sensor below the surface, m, positive down; valid [0, max_depth]
# (an autopilot parameter). MODE_ALTITUDE: range of the echo sounder to the seabed, m; valid within
# the echo sounder's range [0.5, 30] m.
float64 value

# Heading, rad: REP-103 yaw of base_link in the odom frame (0 = east, counterclockwise positive).
# Ignored while the autopilot follows a path (autopilot/path, autopilot/goal).
float64 heading

# Speed through the water, m/s; valid [0, the gait's speed at its top frequency, about 1.21 m/s].
# 0 stops the tail.
float64 speed
