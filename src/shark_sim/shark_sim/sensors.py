"""The STM32 sensor suite: 9-DOF IMU with fusion, pressure depth meter, echo sounder.

Each model takes the true state and returns what the part would report: white
noise from its noise density over its output bandwidth (half the output rate),
a bias drawn at power-up that then random-walks, quantization to its resolution,
saturation at its range, and, for the echo sounder, beam geometry and dropouts.
One seeded generator drives them all, so a seed reproduces a run. Outputs are in
the ROS frames (FLU body, ENU world); inputs are the model's NED/FRD state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from shark_description.parameters import SharkParameters
from shark_sim.frames import R_enu_flu, quaternion_from_matrix
from shark_sim.jit import cached_njit
from shark_sim.model.dynamics import R_zyx, specific_force
from shark_sim.terrain import HeightMap

FloatArray = NDArray[np.float64]

# Geomagnetic field in NED, T: about 48 uT total at 60 deg inclination, no declination
# (a mid-latitude figure; the IGRF varies from 25 to 65 uT over the globe).
EARTH_FIELD_NED = np.array([24e-6, 0.0, 41.6e-6])
BEAM_RINGS = 4  # rings of rays sampling the echo sounder's beam (:func:`beam_rays`)


def _quantized(value: float, step: float) -> float:
    """``value`` to the nearest multiple of ``step`` (ties to even, as numpy rounds); as it is for step <= 0.

    On a Python float: numpy's round and clip on one number took 8 us each, a sample's cost.
    """
    return float(round(value / step) * step) if step > 0.0 and math.isfinite(value) else value


@dataclass(frozen=True)
class ImuSample:
    """One IMU output, FLU body frame: m/s^2, rad/s, T, and the ENU<-FLU quaternion (x, y, z, w)."""

    specific_force: FloatArray
    angular_rate: FloatArray
    magnetic_field: FloatArray
    orientation: FloatArray


# _imu_sample's constants, in order.
(_C_ACCEL_WALK, _C_GYRO_WALK, _C_ACCEL_NOISE, _C_GYRO_NOISE, _C_MAG_NOISE, _C_ORIENTATION_NOISE, _C_ACCEL_STEP,
 _C_GYRO_STEP, _C_MAG_STEP, _C_ACCEL_RANGE, _C_GYRO_RANGE, _C_MAG_RANGE, _C_X, _C_Z, _C_G) = range(15)


@cached_njit(nogil=True, error_model='numpy')
def _read(value: float, noise: float, step: float, limit: float) -> float:
    """A reading: value plus its noise, quantized to the resolution ``step`` (round half even), saturated."""
    value = value + noise
    if step > 0.0:
        value = np.rint(value / step) * step
    return min(max(value, -limit), limit)


# Where _imu_sample puts a sample's numbers: Imu's (orientation, rate, force) then MagneticField's, the order of
# the messages' fields (:class:`shark_sim.outputs.SensorMessages`), then the walked biases.
IMU_ORIENTATION, IMU_RATE, IMU_FORCE, IMU_FIELD = slice(0, 4), slice(4, 7), slice(7, 10), slice(10, 13)
_IMU_BIAS = slice(13, 19)


@cached_njit(nogil=True, error_model='numpy')
def _imu_sample(x: FloatArray, nu_dot: FloatArray, z: FloatArray, bias: FloatArray, c: FloatArray) -> FloatArray:
    """One IMU sample from 18 standard normal draws ``z``: (19,) of the ENU<-FLU quaternion (x, y, z, w), FLU rate
    (rad/s), specific force (m/s^2) and field (T), then the walked accelerometer and gyroscope biases (FRD)
    of ``bias`` (6,), the accelerometer's first.

    The biases random-walk first (draws 0-5), then white noise of the output bandwidth adds to each axis
    (accelerometer 6-8, gyroscope 9-11, magnetometer 12-14); the fusion's orientation jitters by 15-17 on
    the Euler angles. Each scale multiplies a standard draw as numpy's normal(0, scale) does.
    """
    out = np.empty(19)
    force = specific_force(x, nu_dot, c[_C_X], 0.0, c[_C_Z], c[_C_G])
    rot = R_zyx(x[3], x[4], x[5])
    sign = (1.0, -1.0, -1.0)  # FRD -> FLU
    for axis in range(3):
        accel_b = bias[axis] + c[_C_ACCEL_WALK] * z[axis]
        gyro_b = bias[3 + axis] + c[_C_GYRO_WALK] * z[3 + axis]
        out[13 + axis], out[16 + axis] = accel_b, gyro_b
        field = (rot[0, axis] * EARTH_FIELD_NED[0] + rot[1, axis] * EARTH_FIELD_NED[1]
                 + rot[2, axis] * EARTH_FIELD_NED[2])  # R^T b: the field in the body
        out[7 + axis] = sign[axis] * _read(force[axis] + accel_b, c[_C_ACCEL_NOISE] * z[6 + axis], c[_C_ACCEL_STEP],
                                           c[_C_ACCEL_RANGE])
        out[4 + axis] = sign[axis] * _read(x[9 + axis] + gyro_b, c[_C_GYRO_NOISE] * z[9 + axis], c[_C_GYRO_STEP],
                                           c[_C_GYRO_RANGE])
        out[10 + axis] = sign[axis] * _read(field, c[_C_MAG_NOISE] * z[12 + axis], c[_C_MAG_STEP], c[_C_MAG_RANGE])
    jitter = c[_C_ORIENTATION_NOISE]
    out[0:4] = quaternion_from_matrix(R_enu_flu(x[3] + jitter * z[15], x[4] + jitter * z[16],
                                                x[5] + jitter * z[17]))
    return out


@cached_njit(nogil=True, error_model='numpy')
def imu_walked(x: FloatArray, nu_dot: FloatArray, z: FloatArray, bias: FloatArray, c: FloatArray) -> FloatArray:
    """:func:`_imu_sample`'s numbers (13,) from the draws ``z`` (18,), the biases ``bias`` (6,) walked in place:
    one IMU sample as :meth:`SensorSuite.imu_numbers` takes it, for compiled callers too."""
    out = _imu_sample(x, nu_dot, z, bias, c)
    for k in range(_IMU_BIAS.stop - _IMU_BIAS.start):
        bias[k] = out[_IMU_BIAS.start + k]
    return out[:_IMU_BIAS.start]


class SensorSuite:
    """All three sensors of one robot, driven by one seeded generator."""

    def __init__(self, params: SharkParameters, seed: int) -> None:
        self._p = params
        self._rng = np.random.default_rng(seed)
        imu = params.imu
        accel_bias = self._rng.normal(0.0, imu.accel_bias, 3)
        self._imu_bias = np.concatenate([accel_bias, self._rng.normal(0.0, imu.gyro_bias, 3)])  # FRD, m/s^2, rad/s
        self._depth_bias = float(self._rng.normal(0.0, params.depth_sensor.bias))
        self._beam = beam_rays(params.altimeter.beam_width)
        self._depth_point = np.array([params.depth_sensor.x, 0.0, params.depth_sensor.z])  # body FRD, m
        self._sonar_point = np.array([params.altimeter.x, 0.0, params.altimeter.z])
        bandwidth, dt = imu.rate / 2.0, 1.0 / imu.rate
        self._imu_constants = np.array([
            imu.accel_bias_random_walk * math.sqrt(dt), imu.gyro_bias_random_walk * math.sqrt(dt),
            imu.accel_noise_density * math.sqrt(bandwidth), imu.gyro_noise_density * math.sqrt(bandwidth),
            imu.mag_noise, imu.orientation_noise, imu.accel_resolution, imu.gyro_resolution, imu.mag_resolution,
            imu.accel_range, imu.gyro_range, imu.mag_range, imu.x, imu.z, params.environment.g])

    def imu(self, x: FloatArray, nu_dot: FloatArray) -> ImuSample:
        """Sample the IMU for state ``x`` (12,) and body acceleration ``nu_dot`` (6,)."""
        numbers = self.imu_numbers(x, nu_dot)
        return ImuSample(numbers[IMU_FORCE], numbers[IMU_RATE], numbers[IMU_FIELD], numbers[IMU_ORIENTATION])

    def imu_numbers(self, x: FloatArray, nu_dot: FloatArray) -> FloatArray:
        """:meth:`imu`'s sample as its numbers (13,), laid out as :data:`IMU_ORIENTATION`, :data:`IMU_RATE`,
        :data:`IMU_FORCE` and :data:`IMU_FIELD` say: what the simulator's messages take, with no sample object."""
        return imu_walked(x, nu_dot, self.imu_draws(), self._imu_bias, self._imu_constants)

    def imu_draws(self) -> FloatArray:
        """One IMU sample's 18 standard normal draws, in the order the model uses them: the two bias walks, then
        the accelerometer, gyroscope, magnetometer and orientation noise (three axes each)."""
        return self._rng.standard_normal(18)

    @property
    def imu_noise(self) -> tuple[FloatArray, FloatArray]:
        """The IMU's biases (6,), FRD (m/s^2, then rad/s), which each sample walks in place, and the constants
        (15,) of its noise, resolution and range: with :meth:`imu_draws`, what :func:`imu_walked` takes."""
        return self._imu_bias, self._imu_constants

    def imu_variances(self) -> tuple[float, float, float, float]:
        """Per-axis variances of orientation (rad^2), rate, specific force and field: the noise drawn above."""
        imu = self._p.imu
        bandwidth = imu.rate / 2.0
        return (imu.orientation_noise**2, imu.gyro_noise_density**2 * bandwidth,
                imu.accel_noise_density**2 * bandwidth, imu.mag_noise**2)

    def pressure_variance(self) -> float:
        """Variance of a pressure reading, Pa^2: the noise drawn in :meth:`pressure`."""
        return self._p.depth_sensor.noise**2

    def depth_variance(self) -> float:
        """Variance of the depth derived from a pressure, m^2."""
        env = self._p.environment
        return (self._p.depth_sensor.noise / (env.rho * env.g))**2

    def _point_depth(self, x: FloatArray, r: FloatArray) -> float:
        return float(x[2] + (R_zyx(x[3], x[4], x[5]) @ r)[2])

    def pressure(self, x: FloatArray) -> float:
        """Absolute pressure at the depth sensor, Pa (surface pressure above the water)."""
        sensor = self._p.depth_sensor
        env = self._p.environment
        depth = max(self._point_depth(x, self._depth_point), 0.0)
        value = env.surface_pressure + env.rho * env.g * depth + self._depth_bias
        value += float(self._rng.normal(0.0, sensor.noise))
        return min(max(_quantized(value, sensor.resolution), 0.0), sensor.range_max)

    def depth_from_pressure(self, pressure: float) -> float:
        """Depth (m, positive down) the robot's firmware derives from a pressure (Pa)."""
        return self._p.environment.depth_from_pressure(pressure)

    def altitude(self, x: FloatArray, seabed: float | HeightMap) -> float:
        """Echo-sounder range (m) to the seabed: flat at depth ``seabed`` (m), or a height map.

        The nearest seabed point inside the beam returns first. Over a flat seabed
        that is straight below when the beam's axis is within half the beam width of
        vertical, else along the beam's nearest edge; over a height map it is the
        shortest of the rays that sample the beam (:func:`beam_rays`). +inf for no
        echo (a dropout, past the maximum range, beam above the horizon, transducer
        out of the water), -inf below the minimum range (REP-117).
        """
        sonar = self._p.altimeter
        if self._rng.random() < sonar.dropout_probability:
            return math.inf
        rot = R_zyx(x[3], x[4], x[5])
        transducer = x[:3] + rot @ self._sonar_point
        if isinstance(seabed, HeightMap):
            if transducer[2] < 0.0:
                return math.inf
            distance = seabed.nearest_range(transducer, self._beam @ rot.T, sonar.range_max)
            if not math.isfinite(distance):
                return math.inf
        else:
            height = seabed - float(transducer[2])
            tilt = math.acos(min(max(float(rot[2, 2]), -1.0), 1.0))
            beyond = max(tilt - sonar.beam_width / 2.0, 0.0)
            if height <= 0.0 or beyond >= math.pi / 2:
                return math.inf
            distance = height / math.cos(beyond)
        distance += float(self._rng.normal(0.0, sonar.noise_fraction * distance))
        if distance > sonar.range_max:
            return math.inf
        if distance < sonar.range_min:
            return -math.inf
        return _quantized(distance, sonar.resolution)


def beam_rays(beam_width: float) -> FloatArray:
    """Unit rays (61, 3), body FRD, that sample a conical beam about body +z (down).

    The axis and four rings out to the beam's edge, 6, 12, 18 and 24 rays: no point of
    the cone is more than about 2 deg from a ray (for a 30 deg beam), which over the
    reef's bottom and coral heads keeps the shortest ray within a few millimetres
    per metre of the nearest echo anywhere in the cone.
    """
    rays = [np.array([0.0, 0.0, 1.0])]
    for ring in range(1, BEAM_RINGS + 1):
        off_axis = beam_width / 2.0 * ring / BEAM_RINGS
        count = 6 * ring
        for k in range(count):
            azimuth = 2.0 * math.pi * k / count
            rays.append(np.array([math.sin(off_axis) * math.cos(azimuth), math.sin(off_axis) * math.sin(azimuth),
                                  math.cos(off_axis)]))
    return np.array(rays)
