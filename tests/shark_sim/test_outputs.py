"""The simulator's messages, preallocated CDR (shark_types.wire), are rosbags' serialize_cdr of the same message."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from shark_description.joints import FIN_JOINTS, TAIL_JOINTS, WEIGHT_JOINT
from shark_description.parameters import SharkParameters
from shark_description.urdf import default_urdf_file
from shark_sim import servo
from shark_sim.frames import R_enu_flu, axis_angle_matrix
from shark_sim.joint_tree import JointTree, read_joints
from shark_sim.model.vehicle import Vehicle
from shark_sim.outputs import Clock, Odometry, SensorMessages
from shark_sim.sensors import ImuSample, SensorSuite
from shark_types import typestore

STORE = typestore()
NS = 12_345_678_901
T = STORE.types


def _header(frame: str) -> Any:
    return T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](sec=12, nanosec=345_678_901),
                                     frame_id=frame)


def _vector(v: Any) -> Any:
    return T['geometry_msgs/msg/Vector3'](x=float(v[0]), y=float(v[1]), z=float(v[2]))


def _quaternion(q: Any) -> Any:
    return T['geometry_msgs/msg/Quaternion'](x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3]))


def _point(v: Any) -> Any:
    return T['geometry_msgs/msg/Point'](x=float(v[0]), y=float(v[1]), z=float(v[2]))


def _rotation(q: Any) -> np.ndarray:
    """The rotation matrix of unit quaternion (x, y, z, w)."""
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _cdr(msg: Any) -> bytes:
    return bytes(STORE.serialize_cdr(msg, msg.__msgtype__))


def test_sensor_messages(params: SharkParameters) -> None:
    sensors = SensorSuite(params, 3)
    messages = SensorMessages(params, sensors)
    sample = ImuSample(np.array([0.1, -0.2, 9.8]), np.array([0.01, 0.02, -0.03]), np.array([2e-5, -1e-6, 4e-5]),
                       np.array([0.1, 0.2, 0.3, 0.927]))
    imu, mag = messages.imu(NS, sample)
    orientation, rate, force, field = sensors.imu_variances()
    eye = np.eye(3).ravel()
    assert imu == _cdr(T['sensor_msgs/msg/Imu'](
        header=_header('imu_link'), orientation=_quaternion(sample.orientation),
        orientation_covariance=eye * orientation,
        angular_velocity=_vector(sample.angular_rate), angular_velocity_covariance=eye * rate,
        linear_acceleration=_vector(sample.specific_force), linear_acceleration_covariance=eye * force))
    assert mag == _cdr(T['sensor_msgs/msg/MagneticField'](
        header=_header('imu_link'), magnetic_field=_vector(sample.magnetic_field),
        magnetic_field_covariance=eye * field))
    pressure, pose = messages.depth(NS, 151_325.0, 5.0)
    assert pressure == _cdr(T['sensor_msgs/msg/FluidPressure'](
        header=_header('depth_link'), fluid_pressure=151_325.0, variance=sensors.pressure_variance()))
    covariance = np.zeros(36)
    covariance[14] = sensors.depth_variance()
    assert pose == _cdr(T['geometry_msgs/msg/PoseWithCovarianceStamped'](
        header=_header('odom'), pose=T['geometry_msgs/msg/PoseWithCovariance'](
            pose=T['geometry_msgs/msg/Pose'](position=_point([0, 0, -5.0]), orientation=_quaternion([0, 0, 0, 1])),
            covariance=covariance)))
    sonar = params.altimeter
    for distance in (12.34, np.inf, -np.inf):
        assert messages.range(NS, distance) == _cdr(T['sensor_msgs/msg/Range'](
            header=_header('altimeter_link'), radiation_type=0, field_of_view=sonar.beam_width,
            min_range=sonar.range_min, max_range=sonar.range_max, range=distance, variance=0.0))


def _transform(parent: str, child: str, xyz: Any, q: Any) -> Any:
    return T['geometry_msgs/msg/TransformStamped'](
        header=_header(parent), child_frame_id=child,
        transform=T['geometry_msgs/msg/Transform'](translation=_vector(xyz), rotation=_quaternion(q)))


def _joint_transforms_hold(decoded: Any, names: tuple[str, ...], positions: np.ndarray) -> None:
    """Each moving joint's transform in /tf (after odom -> base_link) is its URDF origin moved by its position."""
    moving = [j for j in read_joints(default_urdf_file()) if j.kind != 'fixed']
    for joint, stamped in zip(moving, decoded.transforms[1:], strict=True):
        q = names.index(joint.name) if joint.name in names else None
        position = 0.0 if q is None else float(positions[q])
        t, r = stamped.transform.translation, stamped.transform.rotation
        rotation = _rotation([r.x, r.y, r.z, r.w])
        if joint.kind == 'prismatic':
            np.testing.assert_allclose([t.x, t.y, t.z], joint.xyz + joint.rotation @ joint.axis * position,
                                       rtol=0, atol=1e-15)
            np.testing.assert_allclose(rotation, joint.rotation, rtol=0, atol=1e-12)
        else:
            np.testing.assert_array_equal([t.x, t.y, t.z], joint.xyz)
            np.testing.assert_allclose(rotation, joint.rotation @ axis_angle_matrix(joint.axis, position),
                                       rtol=0, atol=1e-12)


def test_joints_tf_odometry_clock() -> None:
    names = ('tail_joint_1', 'tail_joint_2', 'tail_joint_3', 'pectoral_fin_port_joint',
             'pectoral_fin_starboard_joint', 'barycenter_joint')
    tree = JointTree(default_urdf_file(), names)
    positions, rates = np.array([0.1, -0.2, 0.3, 0.05, 0.05, 0.02]), np.array([1.0, -2.0, 3.0, 0.0, 0.0, 0.0])
    bank = servo.at_rest(servo.N_BANK)
    bank[:, servo.S_ANGLE], bank[:, servo.S_RATE] = positions[:-1], rates[:-1]
    x = np.array([1.0, 2.0, 3.0, 0.1, -0.2, 0.3, 1.0, 0.1, -0.1, 0.01, 0.02, 0.03])
    odometry = Odometry()
    states, odom, tf = tree.ground_truth(NS, x, bank, float(positions[-1]), odometry)
    assert states == _cdr(T['sensor_msgs/msg/JointState'](
        header=_header(''), name=list(names), position=positions, velocity=rates, effort=np.zeros(0)))
    numbers = odometry.numbers(x)
    position, quaternion = numbers[0:3], numbers[3:7]
    np.testing.assert_array_equal(position, [2.0, 1.0, -3.0])
    np.testing.assert_allclose(_rotation(quaternion), R_enu_flu(0.1, -0.2, 0.3), rtol=0, atol=1e-15)
    twist = T['geometry_msgs/msg/TwistWithCovariance'](twist=T['geometry_msgs/msg/Twist'](
        linear=_vector([1.0, -0.1, 0.1]), angular=_vector([0.01, -0.02, -0.03])), covariance=np.zeros(36))
    want_odom = _cdr(T['nav_msgs/msg/Odometry'](
        header=_header('odom'), child_frame_id='base_link', pose=T['geometry_msgs/msg/PoseWithCovariance'](
            pose=T['geometry_msgs/msg/Pose'](position=_point(position), orientation=_quaternion(quaternion)),
            covariance=np.zeros(36)), twist=twist))
    assert odom == want_odom
    assert odometry.message(NS, numbers) == want_odom
    joints = read_joints(default_urdf_file())
    moving = [j for j in joints if j.kind != 'fixed']
    decoded = STORE.deserialize_cdr(tf, 'tf2_msgs/msg/TFMessage')
    assert [(t.header.frame_id, t.child_frame_id) for t in decoded.transforms] == [
        ('odom', 'base_link'), *((j.parent, j.child) for j in moving)]
    assert tf == _cdr(T['tf2_msgs/msg/TFMessage'](transforms=[
        _transform(t.header.frame_id, t.child_frame_id,
                   [t.transform.translation.x, t.transform.translation.y, t.transform.translation.z],
                   [t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z, t.transform.rotation.w])
        for t in decoded.transforms]))
    assert decoded.transforms[0].transform.translation.z == position[2]
    _joint_transforms_hold(decoded, names, positions)
    fixed = [j for j in joints if j.kind == 'fixed']
    assert tree.tf_static(NS) == _cdr(T['tf2_msgs/msg/TFMessage'](
        transforms=[_transform(j.parent, j.child, j.xyz, j.quaternion) for j in fixed]))
    assert Clock().message(NS) == _cdr(T['rosgraph_msgs/msg/Clock'](
        clock=T['builtin_interfaces/msg/Time'](sec=12, nanosec=345_678_901)))


def _bank(rng: np.random.Generator) -> np.ndarray:
    return rng.normal(size=(servo.N_BANK, servo.N_COLUMNS))


def test_the_compiled_imu_output_is_the_sample_and_messages_of_the_python_path(params: SharkParameters) -> None:
    rng = np.random.default_rng(8)
    vehicle = Vehicle(params)
    reference, compiled = SensorSuite(params, 5), SensorSuite(params, 5)
    reference_messages, compiled_messages = SensorMessages(params, reference), SensorMessages(params, compiled)
    for k in range(50):  # consecutive samples: the biases walk, and both suites draw the same stream
        x = rng.normal(scale=0.3, size=12)
        vehicle.place(x)
        bank, weight = _bank(rng), float(rng.normal(scale=0.01))
        ns = NS + k * 10_000_000
        want = reference_messages.imu_numbers(ns, reference.imu_numbers(x, vehicle.nu_dot(bank, weight)))
        assert compiled_messages.imu_of_state(ns, x, vehicle, bank, weight) == want, f'sample {k}'
    np.testing.assert_array_equal(compiled.imu_noise[0], reference.imu_noise[0])


def test_the_ground_truth_of_random_states_is_their_joint_states_odometry_and_tf() -> None:
    rng = np.random.default_rng(9)
    names = TAIL_JOINTS + FIN_JOINTS + (WEIGHT_JOINT,)
    tree = JointTree(default_urdf_file(), names)
    reference_odometry, odometry = Odometry(), Odometry()
    for k in range(50):  # one tree and one odometry for all: each call must rewrite every changing number
        x, bank, weight = rng.normal(size=12), _bank(rng), float(rng.normal(scale=0.01))
        ns = int(rng.integers(0, 2**31 * 1_000_000_000))
        positions = np.append(bank[:, servo.S_ANGLE], weight)
        rates = np.append(bank[:, servo.S_RATE], 0.0)
        states, odom, tf = tree.ground_truth(ns, x, bank, weight, odometry)
        stamp = T['builtin_interfaces/msg/Time'](sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
        assert states == _cdr(T['sensor_msgs/msg/JointState'](
            header=T['std_msgs/msg/Header'](stamp=stamp, frame_id=''), name=list(names), position=positions,
            velocity=rates, effort=np.zeros(0))), f'sample {k}'
        numbers = reference_odometry.numbers(x)
        assert odom == reference_odometry.message(ns, numbers), f'sample {k}'
        decoded = STORE.deserialize_cdr(tf, 'tf2_msgs/msg/TFMessage')
        assert all((t.header.stamp.sec, t.header.stamp.nanosec) == (stamp.sec, stamp.nanosec)
                   for t in decoded.transforms)
        base = decoded.transforms[0].transform
        assert [base.translation.x, base.translation.y, base.translation.z, base.rotation.x, base.rotation.y,
                base.rotation.z, base.rotation.w] == numbers[0:7].tolist(), f'sample {k}'
        _joint_transforms_hold(decoded, names, positions)


def test_the_compiled_ground_truth_needs_the_banks_joints_and_the_weights() -> None:
    tree = JointTree(default_urdf_file(), TAIL_JOINTS)
    with pytest.raises(ValueError, match='3 joint names for 5 servos and the weight'):
        tree.ground_truth(NS, np.zeros(12), servo.at_rest(servo.N_BANK), 0.0, Odometry())
