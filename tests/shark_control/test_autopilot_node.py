"""autopilot_node in-process: setpoints and paths refused with the field and the limit, gains as parameters."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import pytest

from shark_backend import InvalidParameterValueException, Parameter, message

AutopilotSetpoint = message('shark_interfaces/msg/AutopilotSetpoint')
Path = message('nav_msgs/msg/Path')
PoseStamped = message('geometry_msgs/msg/PoseStamped')


def make(ros_init: Callable[..., None], *args: str) -> Any:
    from shark_control.autopilot_node import AutopilotNode

    ros_init(*args)
    return AutopilotNode()


def test_gains_are_parameters_with_ranges(ros_init: Callable[..., None]) -> None:
    with pytest.raises(InvalidParameterValueException, match=r'Parameter depth_p out of range Min: 0.0, Max: 10.0'):
        make(ros_init, '-p', 'depth_p:=-1.0')


def test_gains_change_while_running_and_the_rest_is_read_at_start_up(ros_init: Callable[..., None]) -> None:
    node = make(ros_init)
    try:
        (ok,) = node.set_parameters([Parameter('heading_p', value=3.0)])
        assert ok.successful
        assert node._pilot.gains.heading_p == 3.0
        (bad,) = node.set_parameters([Parameter('heading_d', value=80.0)])
        assert not bad.successful
        assert bad.reason.startswith('Parameter heading_d out of range')
        (frozen,) = node.set_parameters([Parameter('update_rate', value=10.0)])
        assert frozen.reason == 'update_rate: read at start-up only'
    finally:
        node.destroy_node()


def test_bad_setpoints_and_paths_are_refused_logged_and_the_node_keeps_running(
        ros_init: Callable[..., None]) -> None:
    node = make(ros_init)
    logged: list[str] = []
    node.get_logger().warning = logged.append  # type: ignore[method-assign]
    try:
        node._on_setpoint(AutopilotSetpoint(mode=0, value=50.0, heading=0.0, speed=0.5))
        node._on_setpoint(AutopilotSetpoint(mode=7, value=2.0, heading=0.0, speed=0.5))
        node._on_setpoint(AutopilotSetpoint(mode=1, value=2.0, heading=math.nan, speed=0.5))
        path = Path()
        path.header.frame_id = 'map'
        path.poses = [PoseStamped()]
        node._on_path(path)
        goal = PoseStamped()
        goal.header.frame_id = 'odom'
        goal.pose.position.x = math.inf
        node._on_goal(goal)
        assert logged == [
            'autopilot/setpoint rejected: value 50 m (depth) outside [0, 20] m; keeping the last valid setpoint',
            'autopilot/setpoint rejected: mode 7: expected MODE_DEPTH (0) or MODE_ALTITUDE (1); '
            'keeping the last valid setpoint',
            'autopilot/setpoint rejected: heading is nan; keeping the last valid setpoint',
            'autopilot/path rejected: frame_id \'map\': waypoints must be in "odom"; keeping the last valid path',
            'autopilot/goal rejected: waypoint 0 position (inf, 0.0) is not finite; keeping the last valid path',
        ]
        assert node.rejected == 5
        good = AutopilotSetpoint(mode=1, value=2.0, heading=math.pi / 2.0, speed=0.5)
        node._on_setpoint(good)
        node._on_timer()
        setpoint = node._pilot.setpoint
        assert setpoint is not None
        assert setpoint.value == 2.0
        assert setpoint.heading == pytest.approx(0.0), 'REP-103 yaw pi/2 (north) is NED heading 0'
    finally:
        node.destroy_node()


def test_nothing_is_commanded_before_a_setpoint_and_the_sensors(ros_init: Callable[..., None]) -> None:
    node = make(ros_init)
    sent: list[Any] = []
    node._gait_pub.publish = sent.append
    try:
        node._on_timer()
        node._on_setpoint(AutopilotSetpoint(mode=0, value=3.0, heading=0.0, speed=0.5))
        node._on_timer()
        assert sent == [], 'no depth or attitude yet: another command source keeps the robot'
        node._pilot.on_depth(0.0, 3.0)
        node._pilot.on_attitude(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        node._on_timer()
        assert len(sent) == 1
        assert sent[0].enable
        assert sent[0].frequency == pytest.approx(node._pilot._speed_map.frequency(0.5))
    finally:
        node.destroy_node()


def test_robot_parameters_set_the_limits_the_setpoints_meet(ros_init: Callable[..., None], tmp_path: Any) -> None:
    import yaml

    from shark_description.parameters import default_parameter_file

    overlay = tmp_path / 'sonar.yaml'
    overlay.write_text(yaml.safe_dump({'provenance': {'tool': 'test'}, 'altimeter': {'range_max': {
        'value': 12.0, 'unit': 'm', 'source': 'a shorter-range echo sounder'}}}), encoding='utf-8')
    node = make(ros_init, '-p', f'robot_parameters:={default_parameter_file()}:{overlay}')
    logged: list[str] = []
    node.get_logger().warning = logged.append  # type: ignore[method-assign]
    try:
        node._on_setpoint(AutopilotSetpoint(mode=1, value=15.0, heading=0.0, speed=0.5))
        assert node._pilot.setpoint is None
        assert any('outside [0.5, 12] m' in line for line in logged), logged
        (frozen,) = node.set_parameters([Parameter('robot_parameters', value='other.yaml')])
        assert frozen.reason == 'robot_parameters: read at start-up only'
    finally:
        node.destroy_node()


def test_in_lockstep_a_tick_waits_for_every_sample_sent_by_its_time(ros_init: Callable[..., None]) -> None:
    from shark_backend import Time

    node = make(ros_init, '-p', 'lockstep:=true')
    poses: list[Any] = []
    node._pose_pub.publish = poses.append

    def stamped(typename: str, ns: int, **fields: object) -> Any:
        msg = message(typename)(**fields)
        msg.header.stamp = Time(nanoseconds=ns).to_msg()
        return msg

    imu = 'sensor_msgs/msg/Imu'
    try:
        # The tick at 0.1 s: the simulator has sent the IMU sample of 0.09 s (10 ms latency), the depth of
        # 0.05 s (40 ms) and the echo of 0 s (50 ms; the next, of 0.1 s, goes out at 0.15 s).
        node._waiting_tick = Time(nanoseconds=100_000_000)
        node._on_range(stamped('sensor_msgs/msg/Range', 0, range=3.0))
        node._on_depth(stamped('geometry_msgs/msg/PoseWithCovarianceStamped', 50_000_000))
        for ms in range(0, 90, 10):
            node._on_imu(stamped(imu, ms * 1_000_000))
        assert poses == [], 'the IMU sample of 0.09 s is still out'
        node._on_imu(stamped(imu, 90_000_000))
        assert [Time.from_msg(p.header.stamp).nanoseconds for p in poses] == [100_000_000]
        assert node._waiting_tick is None
    finally:
        node.destroy_node()
