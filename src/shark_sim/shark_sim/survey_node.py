"""survey_node: flies a lawnmower survey through the autopilot, then prints how it went.

Sends the plan (:class:`shark_sim.survey.SurveyPlan`) to autopilot_node as an
altitude setpoint on ``autopilot/setpoint`` and the lanes as a path on
``autopilot/path`` (odom frame), and publishes the plan itself as JSON on
``survey/plan`` (reliable, transient local) so a bag carries it. It watches ground
truth (``odom``) and the seabed (``sim/terrain``, the simulator's terrain spec) to
judge the survey, and the battery (``battery/state``) for the energy used; the
autopilot sees none of these. When the robot has flown past the end of the last
lane (or ``timeout`` s of ROS time have passed) it prints the figures
(:func:`shark_sim.survey.summary`) and ends, and the launcher stops the graph.
"""

from __future__ import annotations

import itertools
import math
import sys
from typing import Any

import numpy as np

from shark_backend import (
    DurabilityPolicy,
    FloatingPointRange,
    IntegerRange,
    Node,
    ParameterDescriptor,
    QoSProfile,
    ReliabilityPolicy,
    Time,
    message,
    request_stop,
    run_node,
)
from shark_control.autopilot import Mode
from shark_control.commands import COMMAND_QOS
from shark_description.parameters import load_parameters
from shark_sim.survey import SurveyPlan, assess, clearance, on_lanes, summary
from shark_sim.terrain import HeightMap, TerrainError, TerrainSpec, load_terrain

AutopilotSetpoint = message('shark_interfaces/msg/AutopilotSetpoint')
Path = message('nav_msgs/msg/Path')
PoseStamped = message('geometry_msgs/msg/PoseStamped')
Odometry = message('nav_msgs/msg/Odometry')
String = message('std_msgs/msg/String')
BatteryState = message('sensor_msgs/msg/BatteryState')

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def _range(low: float, high: float, text: str) -> Any:
    return ParameterDescriptor(description=text, floating_point_range=[
        FloatingPointRange(from_value=low, to_value=high, step=0.0)])


def battery_energy(samples: list[tuple[float, float, float]]) -> float:
    """Energy (J) drawn over (stamp s, voltage V, current A, negative discharging) samples; NaN under two."""
    if len(samples) < 2:
        return math.nan
    t, voltage, current = np.array(samples).T
    return float(np.trapezoid(voltage * np.maximum(-current, 0.0), t))


class SurveyNode(Node):
    """Sends the survey, watches it, and reports."""

    def __init__(self) -> None:
        super().__init__('survey_node')
        defaults = SurveyPlan()
        self.declare_parameter('lanes', defaults.lanes, ParameterDescriptor(
            description='number of lanes', integer_range=[IntegerRange(from_value=1, to_value=100, step=1)]))
        self.declare_parameter('leg_length', defaults.leg_length, _range(1.0, 1000.0, 'lane length in the area, m'))
        self.declare_parameter('spacing', defaults.spacing, _range(0.5, 100.0, 'distance between lanes, m'))
        self.declare_parameter('run_in', defaults.run_in, _range(0.0, 200.0, 'straight run before each lane, m'))
        self.declare_parameter('side', defaults.side, ParameterDescriptor(
            description='+1: later lanes to starboard of the first, -1: to port',
            integer_range=[IntegerRange(from_value=-1, to_value=1, step=2)]))
        self.declare_parameter('altitude', defaults.altitude, _range(0.5, 30.0, 'altitude setpoint, m'))
        self.declare_parameter('speed', defaults.speed, _range(0.05, 1.2, 'speed setpoint, m/s'))
        self.declare_parameter('swath_width', defaults.swath_width, _range(0.1, 50.0, 'imaged width, m'))
        self.declare_parameter('origin_x', 0.0, _range(-1e5, 1e5, 'first lane run-in start, east in odom, m'))
        self.declare_parameter('origin_y', 0.0, _range(-1e5, 1e5, 'first lane run-in start, north in odom, m'))
        self.declare_parameter('lane_yaw', math.pi / 2.0, _range(
            -2.0 * math.pi, 2.0 * math.pi, 'REP-103 yaw of the first lane in odom, rad (pi/2: north, the '
            "simulator's start heading)"))
        self.declare_parameter('start_delay', 3.0, _range(0.0, 600.0, 'ROS time before the survey starts, s'))
        self.declare_parameter('timeout', 0.0, _range(
            0.0, 1e6, 'end after this much ROS time from the start, s (0: 1.5 x the path at the speed, plus 60 s)'))
        lane_yaw = float(self.get_parameter('lane_yaw').value)
        self._plan = SurveyPlan(
            origin_north=float(self.get_parameter('origin_y').value),
            origin_east=float(self.get_parameter('origin_x').value),
            heading=math.atan2(math.cos(lane_yaw), math.sin(lane_yaw)),
            lanes=int(self.get_parameter('lanes').value), leg_length=float(self.get_parameter('leg_length').value),
            spacing=float(self.get_parameter('spacing').value), run_in=float(self.get_parameter('run_in').value),
            side=int(self.get_parameter('side').value), altitude=float(self.get_parameter('altitude').value),
            speed=float(self.get_parameter('speed').value), swath_width=float(self.get_parameter('swath_width').value))
        path = [(self._plan.origin_north, self._plan.origin_east), *self._plan.waypoints()]
        length = sum(math.dist(a, b) for a, b in itertools.pairwise(path))
        timeout = float(self.get_parameter('timeout').value)
        self._timeout = timeout or 1.5 * length / self._plan.speed + 60.0
        self._start_delay = float(self.get_parameter('start_delay').value)
        sonar = load_parameters().altimeter
        self._sonar = (sonar.x, sonar.z)

        self._setpoint = self.create_publisher(AutopilotSetpoint, 'autopilot/setpoint', COMMAND_QOS)
        self._path = self.create_publisher(Path, 'autopilot/path', COMMAND_QOS)
        self._plan_pub = self.create_publisher(String, 'survey/plan', LATCHED)
        self.create_subscription(Odometry, 'odom', self._on_odom, 100)  # every sample counts
        self.create_subscription(String, 'sim/terrain', self._on_terrain, LATCHED)
        self.create_subscription(BatteryState, 'battery/state', self._on_battery, 10)
        self._start: int | None = None  # ns, once sent
        self._terrain: TerrainSpec | None = None
        self._seabed: HeightMap | None = None
        self._seabed_name = 'a seabed not known to the survey (no sim/terrain)'
        self._poses: list[tuple[float, float, float, float, float, float, float]] = []  # ENU x y z, quaternion
        self._battery: list[tuple[float, float, float]] = []
        self._last_lane_seen = False
        self._waiting_logged = False
        self.create_timer(0.1, self._tick)

    def _on_terrain(self, msg: Any) -> None:
        # The spec only: building the seabed takes about a second of CPU, which here would hold back this
        # node's first tick, and with it the survey's start, while a free run goes on without it.
        try:
            spec = TerrainSpec.from_json(msg.data)
        except TerrainError as err:
            self.get_logger().warning(f'sim/terrain: {err}; the altitude error is not known')
            return
        self._terrain, self._seabed = spec, None  # the latest spec is the seabed

    def _seabed_map(self) -> HeightMap | None:
        """The seabed sim/terrain describes, built the first time the figures need it; None if not known."""
        spec = self._terrain
        if self._seabed is None and spec is not None:
            try:
                self._seabed = load_terrain(spec)
            except TerrainError as err:
                self.get_logger().warning(f'sim/terrain: {err}; the altitude error is not known')
                self._terrain = None  # said once
                return None
            self._seabed_name = f'the {spec.kind.value} seabed' + (f' (seed {spec.seed})'
                                                                    if spec.kind.value == 'reef' else '')
        return self._seabed

    def _on_battery(self, msg: Any) -> None:
        stamp = Time.from_msg(msg.header.stamp).nanoseconds * 1e-9
        self._battery.append((stamp, float(msg.voltage), float(msg.current)))

    def _on_odom(self, msg: Any) -> None:
        if self._start is None or Time.from_msg(msg.header.stamp).nanoseconds < self._start:
            return
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        self._poses.append((p.x, p.y, p.z, q.x, q.y, q.z, q.w))
        lane, _ = on_lanes(self._plan, np.array([[p.y, p.x]]))
        self._last_lane_seen |= int(lane[0]) == self._plan.lanes - 1

    def _ready(self) -> bool:
        unmatched = [p.topic_name for p in (self._setpoint, self._path) if p.get_subscription_count() == 0]
        if unmatched and not self._waiting_logged:
            self.get_logger().info(f'waiting for a subscriber on {", ".join(unmatched)}')
            self._waiting_logged = True
        return not unmatched

    def _send(self, now: int) -> None:
        origin = 0 if self.get_parameter('use_sim_time').value else now
        self._start = max(origin + round(self._start_delay * 1e9), now)
        stamp = Time(nanoseconds=self._start).to_msg()
        self._plan_pub.publish(String(data=self._plan.to_json()))
        path = Path()
        path.header.stamp = stamp
        path.header.frame_id = 'odom'
        for north, east in self._plan.waypoints():
            pose = PoseStamped()
            pose.header = path.header
            pose.pose.position.x, pose.pose.position.y = east, north
            pose.pose.orientation.w = 1.0
            path.poses.append(pose)
        self._path.publish(path)
        setpoint = AutopilotSetpoint(mode=Mode.ALTITUDE.value, value=self._plan.altitude,
                                     heading=math.pi / 2.0 - self._plan.heading, speed=self._plan.speed)
        setpoint.header.stamp = stamp
        self._setpoint.publish(setpoint)
        self.get_logger().info(f'survey from {self._start / 1e9:g} s: {len(path.poses)} waypoints, altitude '
                               f'{self._plan.altitude:g} m, {self._plan.speed:g} m/s; ends by '
                               f'{self._start / 1e9 + self._timeout:g} s at the latest')

    def _finished(self, now: int) -> bool:
        if self._start is None:
            return False
        if now - self._start >= self._timeout * 1e9:
            self.get_logger().warning(f'survey timed out after {self._timeout:g} s')
            return True
        if not self._last_lane_seen or not self._poses:
            return False
        x, y = self._poses[-1][:2]
        lane, _ = on_lanes(self._plan, np.array([[y, x]]))
        return int(lane[0]) < 0  # out of the area after the last lane: done

    def _tick(self) -> None:
        now = int(self.get_clock().now().nanoseconds)
        if self._start is None:
            if self._ready():
                self._send(now)
            return
        if not self._finished(now):
            return
        figures = self.figures()
        for line in summary(self._plan, figures, self._seabed_name, 'battery/state'):
            print(line, flush=True)
        request_stop()

    def figures(self) -> Any:
        """The survey's figures from what was seen so far."""
        poses = np.array(self._poses, dtype=np.float64).reshape(-1, 7)
        seabed = self._seabed_map()
        height = None if seabed is None else clearance(seabed, poses[:, :3], poses[:, 3:], *self._sonar)
        battery = [b for b in self._battery if self._start is not None and b[0] >= self._start * 1e-9]
        return assess(self._plan, poses[:, [1, 0]], height, battery_energy(battery))


def main(args: list[str] | None = None) -> int:
    """Console entry point (``ros2 run shark_sim survey_node``)."""
    return run_node(SurveyNode, args)


if __name__ == '__main__':
    sys.exit(main())
