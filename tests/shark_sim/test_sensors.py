"""Frames at the ROS boundary, sensor models and servos."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shark_description.parameters import SharkParameters
from shark_sim import servo
from shark_sim.frames import (
    R_enu_flu,
    axis_angle_matrix,
    axis_angle_quaternion,
    frd_to_flu,
    ned_to_enu,
    quaternion_from_matrix,
    quaternion_multiply,
    rpy_matrix,
)
from shark_sim.sensors import SensorSuite


def test_ned_frd_to_enu_flu() -> None:
    np.testing.assert_array_equal(ned_to_enu(np.array([1.0, 2.0, 3.0])), [2.0, 1.0, -3.0])
    np.testing.assert_array_equal(frd_to_flu(np.array([1.0, 2.0, 3.0])), [1.0, -2.0, -3.0])
    # Heading north, level: FLU x points to ENU y (north), FLU y (left) to west.
    np.testing.assert_allclose(R_enu_flu(0.0, 0.0, 0.0), [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-15)
    # Heading east (psi = 90 deg in NED): FLU x points to ENU x.
    np.testing.assert_allclose(R_enu_flu(0.0, 0.0, math.pi / 2) @ [1, 0, 0], [1, 0, 0], atol=1e-15)
    # Nose up in NED (theta > 0): FLU x has a positive ENU z.
    assert (R_enu_flu(0.0, 0.2, 0.0) @ [1, 0, 0])[2] == pytest.approx(math.sin(0.2))


def test_quaternion_round_trip(rng: np.random.Generator) -> None:
    for _ in range(50):
        rot = R_enu_flu(*rng.uniform(-1.5, 1.5, 3))
        x, y, z, w = quaternion_from_matrix(rot)
        back = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                         [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                         [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        np.testing.assert_allclose(back, rot, atol=1e-12)


def test_quaternion_product_composes_rotations(rng: np.random.Generator) -> None:
    for _ in range(20):
        origin = rpy_matrix(*rng.uniform(-1, 1, 3))
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        angle = float(rng.uniform(-2, 2))
        composed = quaternion_multiply(quaternion_from_matrix(origin), axis_angle_quaternion(axis, angle))
        expected = quaternion_from_matrix(origin @ axis_angle_matrix(axis, angle))
        np.testing.assert_allclose(composed * np.sign(composed[3]), expected, atol=1e-12)


def at(depth: float, theta: float = 0.0) -> np.ndarray:
    x = np.zeros(12)
    x[2], x[4] = depth, theta
    return x


def test_imu_at_rest(params: SharkParameters) -> None:
    suite = SensorSuite(params, seed=3)
    samples = [suite.imu(at(5.0), np.zeros(6)) for _ in range(400)]
    force = np.mean([s.specific_force for s in samples], axis=0)
    np.testing.assert_allclose(force, [0.0, 0.0, params.environment.g], atol=0.2)
    rate = np.mean([s.angular_rate for s in samples], axis=0)
    np.testing.assert_allclose(rate, 0.0, atol=5 * params.imu.gyro_bias)
    step = params.imu.accel_resolution
    assert all(np.allclose(np.round(s.specific_force / step) * step, s.specific_force) for s in samples)


def test_same_seed_same_run(params: SharkParameters) -> None:
    a, b = SensorSuite(params, seed=11), SensorSuite(params, seed=11)
    for _ in range(20):
        np.testing.assert_array_equal(a.imu(at(5.0), np.zeros(6)).specific_force,
                                      b.imu(at(5.0), np.zeros(6)).specific_force)
        assert a.pressure(at(5.0)) == b.pressure(at(5.0))
    assert SensorSuite(params, seed=12).pressure(at(5.0)) != a.pressure(at(5.0))


def test_pressure_gives_depth(params: SharkParameters) -> None:
    suite = SensorSuite(params, seed=5)
    depths = [suite.depth_from_pressure(suite.pressure(at(7.0))) for _ in range(200)]
    assert np.mean(depths) == pytest.approx(7.0, abs=0.15)
    resolution = params.depth_sensor.resolution
    value = suite.pressure(at(7.0))
    assert value / resolution == pytest.approx(round(value / resolution))


def test_echo_sounder_geometry(params: SharkParameters) -> None:
    sonar = params.altimeter
    clean = params.__class__(**{**params.__dict__, 'altimeter': sonar.__class__(
        **{**sonar.__dict__, 'noise_fraction': 0.0, 'dropout_probability': 0.0})})
    suite = SensorSuite(clean, seed=1)
    assert suite.altitude(at(5.0), 20.0) == pytest.approx(20.0 - 5.0 - sonar.z, abs=0.01)
    # Tilted within half the beam: the seabed straight below still answers first.
    assert suite.altitude(at(5.0, math.radians(10)), 20.0) == pytest.approx(
        20.0 - 5.0 - sonar.z * math.cos(math.radians(10)) + sonar.x * math.sin(math.radians(10)), abs=0.02)
    tilted = suite.altitude(at(5.0, math.radians(40)), 20.0)
    assert tilted > 15.0
    assert suite.altitude(at(5.0), 5.2) == -math.inf, 'inside the minimum range'
    assert suite.altitude(at(5.0), 60.0) == math.inf, 'beyond the maximum range'


def test_dropouts_are_infinite(params: SharkParameters) -> None:
    suite = SensorSuite(params, seed=2)
    ranges = np.array([suite.altitude(at(5.0), 20.0) for _ in range(2000)])
    share = np.mean(np.isinf(ranges))
    assert share == pytest.approx(params.altimeter.dropout_probability, abs=0.015)


def test_servo_lags_and_slews(params: SharkParameters) -> None:
    joint = params.joint_servo
    lim = servo.limits(joint, 1)
    bank = servo.with_setpoint(servo.at_rest(1), slice(0, 1), np.array([0.5]), np.array([0.0]))
    angles = []
    for _ in range(400):
        bank = servo.servo_step(bank, lim, 1e-3)
        angles.append(bank[0, servo.S_ANGLE])
    rates = np.diff(angles) / 1e-3
    assert rates.max() == pytest.approx(joint.rate_limit), 'slews at the limit first'
    assert angles[-1] == pytest.approx(0.5, abs=1e-3)
    # Away from the slew limit the lag is first order: 63 % of a small step after one tau.
    bank = servo.with_setpoint(servo.at_rest(1), slice(0, 1), np.array([0.01]), np.array([0.0]))
    for _ in range(round(joint.time_constant / 1e-3)):
        bank = servo.servo_step(bank, lim, 1e-3)
    assert bank[0, servo.S_ANGLE] == pytest.approx(0.01 * (1 - math.exp(-1)), rel=0.02)
    bank = servo.with_setpoint(servo.at_rest(1), slice(0, 1), np.array([2.0]), np.array([0.0]))
    for _ in range(2000):
        bank = servo.servo_step(bank, lim, 1e-3)
    assert bank[0, servo.S_ANGLE] == pytest.approx(joint.angle_limit)


def test_servo_tracks_a_moving_setpoint_without_lag(params: SharkParameters) -> None:
    # With the setpoint's rate fed forward, a ramp sent once a frame is followed exactly once caught up.
    lim = servo.limits(params.joint_servo, 1)
    frame = round(1.0 / (params.joint_servo.update_rate * 1e-3))
    bank = servo.at_rest(1)
    for k in range(300):
        if k % frame == 0:
            bank = servo.with_setpoint(bank, slice(0, 1), np.array([0.5 * k * 1e-3]), np.array([0.5]))
        bank = servo.servo_step(bank, lim, 1e-3)
    assert bank[0, servo.S_ANGLE] == pytest.approx(0.5 * 0.3, rel=1e-6)
    assert bank[0, servo.S_RATE] == pytest.approx(0.5)


def test_servo_holds_where_the_last_frame_took_it_when_setpoints_stop(params: SharkParameters) -> None:
    # The run-away: a stroke's last setpoint (position, rate) and then nothing. The target moves
    # on for one frame only, so the joint settles there and stays, far inside its end stop.
    joint = params.joint_servo
    lim = servo.limits(joint, 1)
    frame_s = 1.0 / joint.update_rate
    position, rate = 0.2, 3.0  # rad, rad/s: joint 3 mid-stroke at 1.2 Hz (29 deg x 2 pi x 1.2 Hz is 3.7 rad/s)
    bank = servo.with_setpoint(servo.at_rest(1), slice(0, 1), np.array([position]), np.array([rate]))
    bank[0, servo.S_ANGLE] = position  # caught up
    angles = []
    for _ in range(2000):
        bank = servo.servo_step(bank, lim, 1e-3)
        angles.append(bank[0, servo.S_ANGLE])
    held = position + rate * frame_s
    assert bank[0, servo.S_TARGET] == pytest.approx(held, abs=1e-12)
    assert max(angles) <= held + 1e-9, 'no overshoot past the frame the setpoint covered'
    assert angles[-1] == pytest.approx(held, abs=1e-6)
    assert abs(angles[-1]) < joint.angle_limit - 0.3
    assert bank[0, servo.S_RATE] == pytest.approx(0.0, abs=1e-6)


def test_depth_from_pressure_inverts_the_hydrostatic_pressure(params: SharkParameters) -> None:
    env = params.environment
    depths = np.array([0.0, 1.5, 10.0, 42.0])
    pressures = env.surface_pressure + env.rho * env.g * depths
    np.testing.assert_allclose(env.depth_from_pressure(pressures), depths, rtol=0, atol=1e-9)
    assert env.depth_from_pressure(float(pressures[2])) == pytest.approx(10.0, abs=1e-9)
