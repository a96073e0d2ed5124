"""Column decoding: the same numbers rosbags' deserializer gives, however the layout varies."""

from __future__ import annotations

import numpy as np
import pytest

from shark_bag.columns import decode_columns, header_seconds
from shark_types import typestore
from tests.shark_bag import build

IMU = 'sensor_msgs/msg/Imu'
ODOM = 'nav_msgs/msg/Odometry'


def imu(rng: np.random.Generator, frame: str = 'imu_link') -> bytes:
    msg = build.new(IMU)
    msg.header.frame_id = frame
    msg.header.stamp.sec, msg.header.stamp.nanosec = int(rng.integers(0, 2**31)), int(rng.integers(0, 10**9))
    msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = rng.normal(size=4)
    msg.orientation_covariance = rng.normal(size=9)
    msg.angular_velocity.z = rng.normal()
    msg.linear_acceleration.x = rng.normal()
    return build.serialize(msg, IMU)


def reference(raws: list[bytes], typename: str, path: str) -> np.ndarray:
    store = typestore()
    values = []
    for raw in raws:
        value = store.deserialize_cdr(raw, typename)
        for part in path.split('.'):
            value = getattr(value, part)
        values.append(value)
    return np.array(values)


PATHS = ['header.stamp.sec', 'header.stamp.nanosec', 'orientation.z', 'orientation_covariance',
         'angular_velocity.z', 'linear_acceleration.x']


@pytest.mark.parametrize('frames', [['imu_link'], ['imu_link', 'imu', 'a_much_longer_frame_name']])
def test_imu_columns_equal_the_deserializer(rng: np.random.Generator, frames: list[str]) -> None:
    raws = [imu(rng, frames[i % len(frames)]) for i in range(200)]
    columns = decode_columns(typestore(), IMU, raws, PATHS)
    for path in PATHS:
        np.testing.assert_array_equal(columns[path], reference(raws, IMU, path), err_msg=path)
    assert columns['orientation_covariance'].shape == (200, 9)
    assert columns['header.stamp.sec'].dtype == np.int32
    assert columns['header.stamp.nanosec'].dtype == np.uint32


def test_two_strings_and_nested_covariances(rng: np.random.Generator) -> None:
    raws = []
    for i in range(50):
        msg = build.new(ODOM)
        msg.header.frame_id, msg.child_frame_id = 'odom', 'base_link' if i % 7 else 'base'
        msg.pose.pose.position.x, msg.pose.pose.orientation.w = rng.normal(size=2)
        msg.pose.covariance = rng.normal(size=36)
        msg.twist.twist.linear.y, msg.twist.twist.angular.z = rng.normal(size=2)
        raws.append(build.serialize(msg, ODOM))
    paths = ['pose.pose.position.x', 'pose.pose.orientation.w', 'pose.covariance', 'twist.twist.linear.y',
             'twist.twist.angular.z']
    for subset in (raws, [r for i, r in enumerate(raws) if i % 7]):  # mixed child frames, then one layout
        columns = decode_columns(typestore(), ODOM, subset, paths)
        for path in paths:
            np.testing.assert_array_equal(columns[path], reference(subset, ODOM, path), err_msg=path)


def test_sequences_before_the_field_fall_back_to_the_deserializer() -> None:
    typename = 'sensor_msgs/msg/JointState'
    raws = []
    for n in (1, 3):
        msg = build.new(typename)
        msg.name = [f'j{i}' for i in range(n)]
        msg.position = np.arange(n, dtype=np.float64)
        msg.header.stamp.sec = n
        raws.append(build.serialize(msg, typename))
    columns = decode_columns(typestore(), typename, raws, ['header.stamp.sec'])
    np.testing.assert_array_equal(columns['header.stamp.sec'], [1, 3])


def test_unknown_field_is_named(rng: np.random.Generator) -> None:
    with pytest.raises(KeyError, match='no numeric field'):
        decode_columns(typestore(), IMU, [imu(rng)], ['orientation.q'])


def test_header_seconds_are_the_stamps_in_seconds(rng: np.random.Generator) -> None:
    raws = [imu(rng) for _ in range(50)]
    columns = decode_columns(typestore(), IMU, raws, ['header.stamp.sec', 'header.stamp.nanosec'])
    expected = [float(s) + float(n) * 1e-9 for s, n in zip(reference(raws, IMU, 'header.stamp.sec'),
                                                           reference(raws, IMU, 'header.stamp.nanosec'), strict=True)]
    np.testing.assert_array_equal(header_seconds(columns), expected)
