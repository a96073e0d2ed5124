"""autopilot_node: depth, altitude and heading hold and waypoints, from the robot's sensors alone.

Reads the depth meter (``depth/pose``, depth from pressure), the echo sounder
(``altimeter/range``) and the IMU (``imu/data`` orientation and rates; ``imu/mag``
for a magnetic heading), never ``odom``. Takes its setpoint on
``autopilot/setpoint`` (shark_interfaces/AutopilotSetpoint: depth or altitude,
heading, speed) and waypoints on ``autopilot/path`` (nav_msgs/Path) or
``autopilot/goal`` (geometry_msgs/PoseStamped), in the ``odom`` frame. Drives the
gait (``gait/command``: frequency for the speed, offset for the turns, fin angle
for the depth) and the barycenter weight (``barycenter/command``), and publishes
its dead-reckoned pose on ``autopilot/pose``. The control laws are
:mod:`shark_control.autopilot`; this node translates messages, parameters and time.

A setpoint or path that is out of range or not finite is refused on arrival with a
log line naming the field and the limit, and the last valid one stays. A valid one
takes effect at the first tick at or after its header stamp, as the commands do
(``shark_control.commands``). Until it has a setpoint and a depth and an attitude
reading the node sends nothing, so another command source keeps the robot; once
active it sends a gait command every tick (firmware command timeouts see it alive).

Each tick's commands are stamped a nanosecond after the tick, so the gait and
barycenter nodes apply them at their first frame after it, never at a frame of the
same instant that may have run before the command arrived; the tick's
``autopilot/pose`` goes out last, stamped with the tick, and tells a lockstepped
simulator (``lockstep_autopilot_rate``) that the tick is done. With ``lockstep`` a
tick also waits for the sensor samples sent by its time, so it never runs on a
partial set. The command and the next frame's /clock still come from different
writers, so a lockstepped gait_node and barycenter_node hold each frame until the
``autopilot/pose`` of the last tick before it (``shark_control.commands.AutopilotTicks``);
it is transient local, so a controller matched late still learns of the first tick.

Waypoints need a position, and the robot has no position or velocity sensor: the
node dead-reckons from the speed the gait law gives at the commanded frequency (the
calibrated speed map below) and the IMU's heading, from ``initial_x``,
``initial_y`` in odom. The error grows with distance; see ``autopilot/pose``.
"""

from __future__ import annotations

import math
import sys
from dataclasses import replace
from typing import Any

from shark_backend import (
    FloatingPointRange,
    Node,
    ParameterDescriptor,
    SetParametersResult,
    Time,
    message,
    qos_profile_sensor_data,
    run_node,
)
from shark_backend.counting import PublishCounts
from shark_control.autopilot import (
    FIN_DRAG_SHARE,
    SPEED_MAP_FREQUENCIES,
    SPEED_MAP_SPEEDS,
    SPEED_OFFSET_LOSS,
    SPEED_TIME_CONSTANT,
    SWAY_PER_YAW_RATE,
    UPDATE_RATE,
    Autopilot,
    Command,
    Gains,
    Limits,
    Mode,
    SensorGrid,
    Setpoint,
    SpeedMap,
    euler_from_quaternion,
    magnetic_heading,
)
from shark_control.commands import AUTOPILOT_POSE_QOS, COMMAND_QOS, CommandQueue
from shark_description.parameters import ROBOT_PARAMETERS_DESCRIPTION, load_parameter_string

AutopilotSetpoint = message('shark_interfaces/msg/AutopilotSetpoint')
GaitCommand = message('shark_interfaces/msg/GaitCommand')
BarycenterCommand = message('shark_interfaces/msg/BarycenterCommand')
Imu = message('sensor_msgs/msg/Imu')
MagneticField = message('sensor_msgs/msg/MagneticField')
Range = message('sensor_msgs/msg/Range')
PoseWithCovarianceStamped = message('geometry_msgs/msg/PoseWithCovarianceStamped')
PoseStamped = message('geometry_msgs/msg/PoseStamped')
Path = message('nav_msgs/msg/Path')

# The weight's target goes out when it has moved this far (or a second has passed): 0.2 mm is 160
# microsteps of the screw and 0.03 deg of trim, and a stepper retargeted every tick for less only chatters.
WEIGHT_DEADBAND = 2e-4  # m

# Each gain's range: wide enough to tune, narrow enough to refuse a typo (a sign, a factor 1000).
GAIN_RANGES: dict[str, tuple[float, float, str]] = {
    'depth_p': (0.0, 10.0, 'fin angle per metre of depth error, rad/m'),
    'depth_i': (0.0, 5.0, 'fin angle per metre-second of depth error, rad/(m s)'),
    'depth_d': (0.0, 50.0, 'fin angle per m/s of depth rate error, rad/(m/s)'),
    'pitch_d': (0.0, 10.0, 'fin angle per rad/s of pitch rate, rad/(rad/s)'),
    'max_pitch': (0.05, 1.2, 'pitch beyond which the fins push the nose back, rad'),
    'pitch_p': (0.0, 20.0, 'fin angle per rad of pitch beyond max_pitch, rad/rad'),
    'fin_trim': (-0.3, 0.3, 'fin angle of no demand (the zero-lift angle), rad'),
    'fin_range': (0.01, 0.5236, 'fin travel either side of the trim, rad; the weight is at full travel there'),
    'weight_time_constant': (0.05, 60.0, 'low-pass on the weight command, s'),
    'heading_p': (0.0, 20.0, 'offset per rad of heading error, rad/rad'),
    'heading_i': (0.0, 5.0, 'offset per rad-second of heading error, rad/(rad s)'),
    'heading_d': (0.0, 50.0, 'offset per rad/s of yaw rate, rad/(rad/s)'),
    'seabed_alpha': (0.01, 1.0, 'alpha-beta filter on the seabed depth: position gain'),
    'seabed_beta': (0.0, 1.0, 'alpha-beta filter on the seabed depth: rate gain'),
    'depth_filter_alpha': (0.01, 1.0, 'alpha-beta filter on the depth: position gain'),
    'depth_filter_beta': (0.0, 1.0, 'alpha-beta filter on the depth: rate gain'),
    'lookahead': (0.5, 100.0, 'line-of-sight lookahead, m'),
    'acceptance_radius': (0.1, 50.0, 'a waypoint counts as reached within this distance, m'),
    'nominal_speed': (0.1, 2.0, 'speed the gains are set for (they scale with its square), m/s'),
}


def _range(low: float, high: float, text: str) -> Any:
    return ParameterDescriptor(description=text, floating_point_range=[
        FloatingPointRange(from_value=low, to_value=high, step=0.0)])


def yaw_to_psi(yaw: float) -> float:
    """REP-103 yaw (ENU, from east, counterclockwise) to NED heading psi (from north, clockwise), rad."""
    return math.atan2(math.cos(yaw), math.sin(yaw))


def setpoint_of(msg: Any) -> Setpoint | str:
    """The setpoint an AutopilotSetpoint message asks for, or why its mode is refused."""
    try:
        mode = Mode(int(msg.mode))
    except ValueError:
        return (f'mode {msg.mode}: expected MODE_DEPTH ({Mode.DEPTH.value}) or MODE_ALTITUDE '
                f'({Mode.ALTITUDE.value})')
    heading = float(msg.heading)
    return Setpoint(mode, float(msg.value), yaw_to_psi(heading) if math.isfinite(heading) else heading,
                    float(msg.speed))


class AutopilotNode(PublishCounts, Node):
    """The autopilot on the sensor topics."""

    def __init__(self) -> None:
        super().__init__('autopilot_node')
        self.declare_parameter('robot_parameters', '', ParameterDescriptor(description=ROBOT_PARAMETERS_DESCRIPTION))
        robot = load_parameter_string(str(self.get_parameter('robot_parameters').value))
        fins = robot.pectoral_fins
        defaults = Gains()
        self.declare_parameter('update_rate', UPDATE_RATE, _range(1.0, 200.0, 'control rate, Hz'))
        self.declare_parameter('lockstep', False, ParameterDescriptor(
            description='a lockstepped free-running simulator (its lockstep_autopilot_rate): each tick waits '
            'until every sensor sample the simulator has sent by its time has come (their rates and latencies '
            'from the robot parameters), so the run does not depend on the order DDS delivers topics in'))
        self.declare_parameter('max_depth', 20.0, _range(0.5, 300.0, 'deepest depth setpoint accepted, m'))
        self.declare_parameter('heading_source', 'orientation', ParameterDescriptor(
            description='heading from the IMU\'s fused "orientation" or the tilt-compensated "magnetometer"'))
        self.declare_parameter('initial_x', 0.0, _range(-1e6, 1e6, 'dead reckoning: start position east in odom, m'))
        self.declare_parameter('initial_y', 0.0, _range(-1e6, 1e6, 'dead reckoning: start position north in odom, m'))
        self.declare_parameter('speed_map_frequencies', list(SPEED_MAP_FREQUENCIES), ParameterDescriptor(
            description='speed map: tail-beat frequencies, Hz, increasing'))
        self.declare_parameter('speed_map_speeds', list(SPEED_MAP_SPEEDS), ParameterDescriptor(
            description='speed map: steady speed at each frequency, m/s, increasing'))
        self.declare_parameter('speed_time_constant', SPEED_TIME_CONSTANT, _range(
            0.1, 60.0, 'dead reckoning: surge lag toward the steady speed, s'))
        self.declare_parameter('speed_offset_loss', SPEED_OFFSET_LOSS, _range(
            0.0, 20.0, 'dead reckoning: fractional speed lost per rad^2 of offset'))
        self.declare_parameter('sway_per_yaw_rate', SWAY_PER_YAW_RATE, _range(
            0.0, 5.0, 'dead reckoning: outward sway in a turn per yaw rate, m/rad'))
        self.declare_parameter('fin_drag_share', FIN_DRAG_SHARE, _range(
            0.001, 1e6, "dead reckoning: the hull's drag in units of the fins' drag coefficient"))
        for name, (low, high, text) in GAIN_RANGES.items():
            self.declare_parameter(name, float(getattr(defaults, name)), _range(low, high, text))
        self.add_on_set_parameters_callback(self._on_parameters)

        source = str(self.get_parameter('heading_source').value)
        if source not in ('orientation', 'magnetometer'):
            msg = f'heading_source {source!r}: expected "orientation" or "magnetometer"'
            raise ValueError(msg)
        self._magnetic = source == 'magnetometer'
        speed_map = SpeedMap(tuple(float(v) for v in self.get_parameter('speed_map_frequencies').value),
                             tuple(float(v) for v in self.get_parameter('speed_map_speeds').value),
                             float(self.get_parameter('speed_time_constant').value),
                             float(self.get_parameter('speed_offset_loss').value),
                             float(self.get_parameter('sway_per_yaw_rate').value),
                             (fins.drag_quadratic, fins.drag_linear, fins.drag_at_zero),
                             float(self.get_parameter('fin_drag_share').value))
        limits = Limits(max_frequency=robot.gait.max_frequency, max_offset=robot.gait.max_offset,
                        max_fin=robot.fin_servo.angle_limit, travel=robot.barycenter.travel,
                        max_speed=speed_map.speed(robot.gait.max_frequency),
                        max_depth=float(self.get_parameter('max_depth').value),
                        min_altitude=robot.altimeter.range_min, max_altitude=robot.altimeter.range_max)
        gains = replace(defaults, **{name: float(self.get_parameter(name).value) for name in GAIN_RANGES})
        self._pilot = Autopilot(gains, limits, speed_map)
        self._pilot.set_origin(float(self.get_parameter('initial_y').value),
                               float(self.get_parameter('initial_x').value))
        self._queued = CommandQueue()  # valid setpoints and paths until their stamp
        self._attitude: tuple[float, float, float] | None = None
        self._rates = (0.0, 0.0)  # the gyro's last pitch and yaw rates, FRD, rad/s
        self._weight_sent: tuple[float, int] | None = None  # position, ns

        self._gait_pub = self.create_counted_publisher(GaitCommand, 'gait/command', COMMAND_QOS)
        self._weight_pub = self.create_counted_publisher(BarycenterCommand, 'barycenter/command', COMMAND_QOS)
        self._pose_pub = self.create_counted_publisher(PoseStamped, 'autopilot/pose', AUTOPILOT_POSE_QOS)
        sensors = qos_profile_sensor_data
        self.create_subscription(PoseWithCovarianceStamped, 'depth/pose', self._on_depth, sensors)
        self.create_subscription(Range, 'altimeter/range', self._on_range, sensors)
        self.create_subscription(Imu, 'imu/data', self._on_imu, sensors)
        if self._magnetic:  # 100 callbacks a second for nothing otherwise: the node must keep up with the sim
            self.create_subscription(MagneticField, 'imu/mag', self._on_mag, sensors)
        self.create_subscription(AutopilotSetpoint, 'autopilot/setpoint', self._on_setpoint, COMMAND_QOS)
        self.create_subscription(Path, 'autopilot/path', self._on_path, COMMAND_QOS)
        self.create_subscription(PoseStamped, 'autopilot/goal', self._on_goal, COMMAND_QOS)
        self.rejected = 0
        # Lockstep: each sensor's sample grid, the stamp (ns) of its latest sample, and a tick waiting for them.
        self._grids: dict[str, SensorGrid] = {}
        if self.get_parameter('lockstep').value:
            self._grids = {'depth': SensorGrid.of(robot.depth_sensor.rate, robot.depth_sensor.latency),
                           'range': SensorGrid.of(robot.altimeter.rate, robot.altimeter.latency),
                           'imu': SensorGrid.of(robot.imu.rate, robot.imu.latency)}
            if self._magnetic:
                self._grids['mag'] = self._grids['imu']
        self._latest: dict[str, int] = {}
        self._waiting_tick: Time | None = None
        self.create_timer(1.0 / float(self.get_parameter('update_rate').value), self._on_timer)

    def _on_parameters(self, params: list[Any]) -> Any:
        """Gains may change while running (the descriptors' ranges apply); the rest is read at start-up."""
        if not hasattr(self, '_pilot'):
            return SetParametersResult(successful=True)
        changed = {}
        for param in params:
            if param.name in GAIN_RANGES:
                changed[param.name] = float(param.value)
            elif param.name != 'use_sim_time':
                return SetParametersResult(successful=False, reason=f'{param.name}: read at start-up only')
        self._pilot.gains = replace(self._pilot.gains, **changed)
        return SetParametersResult(successful=True)

    # sensors
    @staticmethod
    def _seconds(stamp: Any) -> float:
        return float(stamp.sec) + float(stamp.nanosec) * 1e-9

    def _on_depth(self, msg: Any) -> None:
        self._pilot.on_depth(self._seconds(msg.header.stamp), -float(msg.pose.pose.position.z))
        self._sample_in('depth', msg.header.stamp)

    def _on_range(self, msg: Any) -> None:
        self._pilot.on_range(self._seconds(msg.header.stamp), float(msg.range))
        self._sample_in('range', msg.header.stamp)

    def _on_imu(self, msg: Any) -> None:
        self._imu(msg)
        self._sample_in('imu', msg.header.stamp)

    def _imu(self, msg: Any) -> None:
        q = msg.orientation
        phi, theta, psi = euler_from_quaternion(q.x, q.y, q.z, q.w)
        self._attitude = (phi, theta, psi)
        rate = msg.angular_velocity  # FLU: FRD's q and r are its -y and -z
        self._rates = (-float(rate.y), -float(rate.z))
        if not self._magnetic:  # else the heading comes with the next magnetometer sample
            self._pilot.on_attitude(self._seconds(msg.header.stamp), phi, theta, psi, *self._rates)

    def _on_mag(self, msg: Any) -> None:
        self._mag(msg)
        self._sample_in('mag', msg.header.stamp)

    def _mag(self, msg: Any) -> None:
        if self._attitude is None:
            return
        phi, theta, _ = self._attitude
        field = msg.magnetic_field  # FLU to FRD
        psi = magnetic_heading((field.x, -field.y, -field.z), phi, theta)
        q, r = self._rates
        self._pilot.on_attitude(self._seconds(msg.header.stamp), phi, theta, psi, q, r)

    # setpoints
    def _refuse(self, topic: str, reason: str, what: str) -> None:
        self.rejected += 1
        self.get_logger().warning(f'{topic} rejected: {reason}; keeping the last valid {what}')

    def _on_setpoint(self, msg: Any) -> None:
        setpoint = setpoint_of(msg)
        reason = setpoint if isinstance(setpoint, str) else self._pilot.check(setpoint)
        if reason is not None:
            self._refuse('autopilot/setpoint', reason, 'setpoint')
            return
        self._queued.put(msg.header.stamp, setpoint)

    def _waypoints(self, topic: str, frame: str, poses: list[Any]) -> list[tuple[float, float]] | None:
        if frame not in ('', 'odom'):
            self._refuse(topic, f'frame_id {frame!r}: waypoints must be in "odom"', 'path')
            return None
        points = [(float(p.position.y), float(p.position.x)) for p in poses]  # ENU to (north, east)
        for i, (north, east) in enumerate(points):
            if not (math.isfinite(north) and math.isfinite(east)):
                self._refuse(topic, f'waypoint {i} position ({east}, {north}) is not finite', 'path')
                return None
        return points

    def _on_path(self, msg: Any) -> None:
        frames = {msg.header.frame_id, *(p.header.frame_id for p in msg.poses)} - {''}
        points = self._waypoints('autopilot/path', next(iter(frames)) if len(frames) == 1 else
                                 ('' if not frames else ', '.join(sorted(frames))), [p.pose for p in msg.poses])
        if points is not None:
            self._queued.put(msg.header.stamp, points)

    def _on_goal(self, msg: Any) -> None:
        points = self._waypoints('autopilot/goal', msg.header.frame_id, [msg.pose])
        if points is not None:
            self._queued.put(msg.header.stamp, points)

    # the loop
    def _sample_in(self, sensor: str, stamp: Any) -> None:
        """Lockstep: note the sensor's latest stamp, and run a waiting tick once its samples are all in."""
        if not self._grids:
            return
        self._latest[sensor] = Time.from_msg(stamp).nanoseconds
        if self._waiting_tick is not None and self._samples_in(self._waiting_tick):
            tick, self._waiting_tick = self._waiting_tick, None
            self._tick(tick)

    def _samples_in(self, now: Time) -> bool:
        """Whether every sample the simulator has sent by ``now`` has come."""
        for sensor, grid in self._grids.items():
            due = grid.last_sent(now.nanoseconds)
            if due is not None and self._latest.get(sensor, -1) < due:
                return False
        return True

    def _on_timer(self) -> None:
        now = self.get_clock().now()
        if self._waiting_tick is not None:
            # The simulator ran on without this tick (its lockstep timed out): run it late rather than never.
            tick, self._waiting_tick = self._waiting_tick, None
            self._tick(tick)
        if self._grids and not self._samples_in(now):
            self._waiting_tick = now
            return
        self._tick(now)

    def _tick(self, now: Time) -> None:
        for item in self._queued.due(now.nanoseconds):
            if isinstance(item, Setpoint):
                self._pilot.set_setpoint(item)
            else:
                self._pilot.set_path(item)
        command = self._pilot.update(now.nanoseconds * 1e-9)
        self._send(command, now)
        estimate = self._pilot.estimate
        pose = PoseStamped()
        pose.header.stamp = now.to_msg()
        pose.header.frame_id = 'odom'
        pose.pose.position.x, pose.pose.position.y = estimate.east, estimate.north
        pose.pose.position.z = -estimate.depth if math.isfinite(estimate.depth) else math.nan
        yaw = math.pi / 2.0 - estimate.heading if math.isfinite(estimate.heading) else 0.0
        pose.pose.orientation.z, pose.pose.orientation.w = math.sin(yaw / 2.0), math.cos(yaw / 2.0)
        self._pose_pub.publish(pose)

    def _send(self, command: Command, now: Time) -> None:
        """The tick's gait and weight commands, for the frames after ``now``."""
        if self._pilot.setpoint is None or not self._pilot.ready():
            return
        stamp = Time(nanoseconds=now.nanoseconds + 1).to_msg()
        gait = GaitCommand(frequency=command.frequency, offset=command.offset,
                           pectoral_fin_angle=command.fin_angle, enable=command.frequency > 0.0)
        gait.header.stamp = stamp
        self._gait_pub.publish(gait)
        # The weight's target only when it has moved (a stepper retargeted 20 times a second for
        # nothing), and at least once a second.
        last = self._weight_sent
        if last is None or abs(command.weight - last[0]) >= WEIGHT_DEADBAND or now.nanoseconds - last[1] >= 1e9:
            weight = BarycenterCommand(position=command.weight)
            weight.header.stamp = stamp
            self._weight_pub.publish(weight)
            self._weight_sent = (command.weight, now.nanoseconds)


def main(args: list[str] | None = None) -> int:
    """Console entry point (``ros2 run shark_control autopilot_node``)."""
    return run_node(AutopilotNode, args)


if __name__ == '__main__':
    sys.exit(main())

