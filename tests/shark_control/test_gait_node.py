"""gait_node in-process: parameters validated when declared and when set, and acted on."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from shark_backend import InvalidParameterValueException, Parameter
from shark_description.joints import TAIL_JOINTS
from shark_types import typestore


def decoded(payload: bytes) -> Any:
    """A setpoint gait_node published: CDR bytes, under either backend."""
    return typestore().deserialize_cdr(payload, 'sensor_msgs/msg/JointState')


def make(ros_init: Callable[..., None], *args: str) -> Any:
    from shark_control.gait_node import GaitNode

    ros_init(*args)
    return GaitNode()


def test_a_setpoint_is_the_cdr_of_its_joint_state() -> None:
    from shark_control.gait_node import joint_setpoint

    store = typestore()
    setpoint = joint_setpoint(TAIL_JOINTS)
    setpoint.stamp(12_345_678_901)
    setpoint.writer(['position', 'velocity'])([0.1, -0.2, 0.3, 1.5, -2.5, 3.5])
    types = store.types
    expected = types['sensor_msgs/msg/JointState'](
        header=types['std_msgs/msg/Header'](stamp=types['builtin_interfaces/msg/Time'](sec=12, nanosec=345_678_901),
                                            frame_id=''),
        name=list(TAIL_JOINTS), position=np.array([0.1, -0.2, 0.3]), velocity=np.array([1.5, -2.5, 3.5]),
        effort=np.zeros(0))
    assert setpoint.payload() == bytes(store.serialize_cdr(expected, 'sensor_msgs/msg/JointState'))


def test_declared_overrides_are_validated(ros_init: Callable[..., None]) -> None:
    with pytest.raises(InvalidParameterValueException,
                       match=r'Reason: Parameter frequency out of range Min: 0.0, Max: 1.2, value: 1.5'):
        make(ros_init, '-p', 'frequency:=1.5')


def test_set_parameters_refuse_with_a_reason_and_act(ros_init: Callable[..., None]) -> None:
    node = make(ros_init)
    try:
        (bad,) = node.set_parameters([Parameter('offset', value=0.5)])
        assert not bad.successful
        assert bad.reason.startswith('Parameter offset out of range Min: -0.209')
        (nan,) = node.set_parameters([Parameter('pectoral_fin_angle', value=math.nan)])
        assert not nan.successful
        results = node.set_parameters([Parameter('frequency', value=0.8), Parameter('enable', value=True)])
        assert all(r.successful for r in results)
        setpoints: list[Any] = []
        node._tail_pub.publish = lambda payload: setpoints.append(decoded(payload))
        for _ in range(60):  # 0.6 s of ticks: the beat integrates the time that passes
            node._tick(node._now_ns())
            time.sleep(0.01)
        assert max(abs(p) for msg in setpoints for p in msg.position) > math.radians(20), 'the tail beats'
        (frozen,) = node.set_parameters([Parameter('robot_parameters', value='other.yaml')])
        assert not frozen.successful
        assert frozen.reason == 'robot_parameters: read at start-up only'
    finally:
        node.destroy_node()


def test_phase_follows_the_time_that_passed(ros_init: Callable[..., None]) -> None:
    # Ticks that come late (a loaded machine, a free-running sim) still advance the beat by 2 pi f dt.
    from shark_control import gait

    node = make(ros_init, '-p', 'frequency:=1.0', '-p', 'enable:=true')
    try:
        node._tail_pub.publish = lambda msg: None
        node._tick(node._now_ns())
        start = node._state[gait.S_PHASE]
        before = time.monotonic_ns()
        time.sleep(0.15)
        node._tick(node._now_ns())
        elapsed = (time.monotonic_ns() - before) * 1e-9
        advanced = (node._state[gait.S_PHASE] - start) % (2 * math.pi)
        assert advanced == pytest.approx(2 * math.pi * elapsed, abs=2 * math.pi * 0.01)
    finally:
        node.destroy_node()


def test_a_command_acts_from_the_tick_at_its_stamp_and_one_stamped_0_at_once(
        ros_init: Callable[..., None]) -> None:
    from shark_backend import message

    node = make(ros_init)
    try:
        node._tail_pub.publish = lambda msg: None
        later = message('shark_interfaces/msg/GaitCommand')(frequency=1.0, enable=True)
        later.header.stamp.sec = node.get_clock().now().seconds_nanoseconds()[0] + 3600
        node._on_command(later)
        node._tick(node._now_ns())
        assert node._command[2] == 0.0, 'stamped an hour ahead: not yet'
        now = message('shark_interfaces/msg/GaitCommand')(frequency=0.5, enable=True)
        node._on_command(now)
        node._tick(node._now_ns())
        assert list(node._command) == [0.5, 0.0, 1.0], 'stamped 0: at the next tick'
        bad = message('shark_interfaces/msg/GaitCommand')(frequency=1.5, enable=True)
        bad.header.stamp.sec = later.header.stamp.sec
        node._on_command(bad)
        assert node.rejected == 1, 'a bad command is refused on arrival, whatever its stamp'
    finally:
        node.destroy_node()


def test_with_an_autopilot_a_frame_waits_for_its_tick_and_takes_its_command(ros_init: Callable[..., None]) -> None:
    # The autopilot's command for its tick at 50 ms (stamped 1 ns on) may come after the /clock of the frame
    # at 60 ms: the frame waits for the tick's autopilot/pose, which the autopilot sends after its commands.
    from shark_backend import Time, message

    node = make(ros_init, '-p', 'lockstep_autopilot_rate:=20.0')
    try:
        sent: list[Any] = []
        node._tail_pub.publish = lambda payload: sent.append(decoded(payload))
        node._fin_pub.publish = lambda msg: None
        ms = 1_000_000
        node._frames.fire('tail', 60 * ms)
        assert sent == [], 'held for the tick at 50 ms'
        command = message('shark_interfaces/msg/GaitCommand')(frequency=1.0, enable=True)
        command.header.stamp = Time(nanoseconds=50 * ms + 1).to_msg()
        node._on_command(command)
        pose = message('geometry_msgs/msg/PoseStamped')()
        pose.header.stamp = Time(nanoseconds=50 * ms).to_msg()
        node._on_autopilot_pose(pose)
        assert [msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec for msg in sent] == [60 * ms]
        assert list(node._command) == [1.0, 0.0, 1.0], "the tick's command is in force at the frame"
        (frozen,) = node.set_parameters([Parameter('lockstep_autopilot_rate', value=10.0)])
        assert not frozen.successful
    finally:
        node.destroy_node()
