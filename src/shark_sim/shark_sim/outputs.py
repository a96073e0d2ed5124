"""The simulator's sensor and ground-truth messages, built as CDR bytes (:mod:`shark_types.wire`).

:class:`SensorMessages` turns sensor samples into Imu, MagneticField, FluidPressure,
PoseWithCovarianceStamped (depth from pressure) and Range, each covariance from the
formula of the noise the sensor model draws (:class:`shark_sim.sensors.SensorSuite`);
:class:`Odometry` and :class:`Clock` are ground truth and sim time. The joints and
/tf are :mod:`shark_sim.joint_tree`'s. All in ROS frames (ENU ``odom``, FLU ``base_link``).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from shark_description.parameters import SharkParameters
from shark_sim.fill import stamp_into, write_into
from shark_sim.frames import odometry_numbers
from shark_sim.jit import cached_njit
from shark_sim.model.vehicle import Vehicle, bank_nu_dot
from shark_sim.sensors import IMU_FIELD, IMU_FORCE, IMU_ORIENTATION, IMU_RATE, ImuSample, SensorSuite, imu_walked
from shark_types.wire import Template, Writer

FloatArray = NDArray[np.float64]
ULTRASOUND = 0  # sensor_msgs/Range radiation_type
_XYZ, _XYZW = ('x', 'y', 'z'), ('x', 'y', 'z', 'w')


def _paths(prefix: str, names: tuple[str, ...]) -> list[str]:
    return [f'{prefix}.{n}' for n in names]


def compiled_writes(template: Template, writer: Writer) -> tuple[np.ndarray, ...]:
    """What a compiled call stores a message through: the writer's target and index, the stamps' words and slots."""
    return (writer.target, writer.index, *template.stamp_words())


@cached_njit(nogil=True, error_model='numpy')
def _imu_messages(x: FloatArray, prm: FloatArray, mask: FloatArray, bank: FloatArray, x_w: float, z: FloatArray,
                  bias: FloatArray, constants: FloatArray, ns: int,
                  imu_values: FloatArray, imu_index: np.ndarray, imu_words: np.ndarray, imu_slots: np.ndarray,
                  mag_values: FloatArray, mag_index: np.ndarray, mag_words: np.ndarray, mag_slots: np.ndarray) -> None:
    """One IMU sample of state ``x`` on the servo ``bank`` and the weight at ``x_w`` (m), into the Imu and
    MagneticField messages stamped ``ns``: the body accelerations, the sample from the draws ``z`` (the biases
    walked in place), the messages' numbers and stamps, in one call. The numbers are
    :meth:`shark_sim.sensors.SensorSuite.imu_numbers`' of :meth:`Vehicle.nu_dot`, bit for bit."""
    numbers = imu_walked(x, bank_nu_dot(x, prm, mask, bank, x_w), z, bias, constants)
    write_into(imu_values, imu_index, numbers, IMU_ORIENTATION.start)
    write_into(mag_values, mag_index, numbers, IMU_FIELD.start)
    stamp_into(imu_words, imu_slots, ns)
    stamp_into(mag_words, mag_slots, ns)


class SensorMessages:
    """The sensor topics' messages, stamped at measurement."""

    def __init__(self, params: SharkParameters, sensors: SensorSuite) -> None:
        self._sensors = sensors
        orientation, rate, force, field = sensors.imu_variances()
        diagonal = np.eye(3).ravel()
        self._imu = Template('sensor_msgs/msg/Imu', {
            'header.frame_id': 'imu_link', 'orientation_covariance': diagonal * orientation,
            'angular_velocity_covariance': diagonal * rate, 'linear_acceleration_covariance': diagonal * force})
        # In the order of the IMU sample's numbers (shark_sim.sensors.IMU_ORIENTATION and on), so each message
        # takes one slice of them.
        self._imu_values = self._imu.writer([*_paths('orientation', _XYZW), *_paths('angular_velocity', _XYZ),
                                             *_paths('linear_acceleration', _XYZ)])
        self._imu_slice = slice(IMU_ORIENTATION.start, IMU_FORCE.stop)
        self._mag = Template('sensor_msgs/msg/MagneticField', {
            'header.frame_id': 'imu_link', 'magnetic_field_covariance': diagonal * field})
        self._mag_values = self._mag.writer(_paths('magnetic_field', _XYZ))
        self._imu_writes = (*compiled_writes(self._imu, self._imu_values),
                            *compiled_writes(self._mag, self._mag_values))
        self._pressure = Template('sensor_msgs/msg/FluidPressure', {
            'header.frame_id': 'depth_link', 'variance': sensors.pressure_variance()})
        self._pressure_value = self._pressure.writer(['fluid_pressure'])
        covariance = np.zeros(36)
        covariance[14] = sensors.depth_variance()  # z, z
        self._pose = Template('geometry_msgs/msg/PoseWithCovarianceStamped', {
            'header.frame_id': 'odom', 'pose.pose.orientation.w': 1.0, 'pose.covariance': covariance})
        self._pose_z = self._pose.writer(['pose.pose.position.z'])
        sonar = params.altimeter
        self._range = Template('sensor_msgs/msg/Range', {
            'header.frame_id': 'altimeter_link', 'radiation_type': ULTRASOUND, 'field_of_view': sonar.beam_width,
            'min_range': sonar.range_min, 'max_range': sonar.range_max})
        self._range_value = self._range.writer(['range'])

    def imu(self, ns: int, sample: ImuSample) -> tuple[bytes, bytes]:
        """Imu and MagneticField of one IMU sample taken at ``ns``."""
        numbers = np.empty(IMU_FIELD.stop)
        numbers[IMU_ORIENTATION], numbers[IMU_RATE] = sample.orientation, sample.angular_rate
        numbers[IMU_FORCE], numbers[IMU_FIELD] = sample.specific_force, sample.magnetic_field
        return self.imu_numbers(ns, numbers)

    def imu_numbers(self, ns: int, numbers: FloatArray) -> tuple[bytes, bytes]:
        """Imu and MagneticField of the IMU sample taken at ``ns`` whose numbers (13,) these are
        (:meth:`shark_sim.sensors.SensorSuite.imu_numbers`)."""
        self._imu.stamp(ns)
        self._imu_values(numbers[self._imu_slice])
        self._mag.stamp(ns)
        self._mag_values(numbers[IMU_FIELD])
        return self._imu.payload(), self._mag.payload()

    def imu_of_state(self, ns: int, x: FloatArray, vehicle: Vehicle, bank: FloatArray,
                     x_w: float) -> tuple[bytes, bytes]:
        """Imu and MagneticField of the IMU sampled at ``ns`` from state ``x`` (the vehicle's), its accelerations
        on the servo ``bank`` with the weight at ``x_w`` (m): :meth:`imu_numbers` of the sensor suite's sample,
        in one compiled call (the simulator's at 100 Hz)."""
        prm, mask = vehicle.packed
        bias, constants = self._sensors.imu_noise
        _imu_messages(x, prm, mask, bank, x_w, self._sensors.imu_draws(), bias, constants, ns, *self._imu_writes)
        return self._imu.payload(), self._mag.payload()

    def depth(self, ns: int, pressure: float, depth: float) -> tuple[bytes, bytes]:
        """FluidPressure, and the depth derived from it as an ENU pose (z up)."""
        self._pressure.stamp(ns)
        self._pressure_value([pressure])
        self._pose.stamp(ns)
        self._pose_z([-depth])
        return self._pressure.payload(), self._pose.payload()

    def range(self, ns: int, distance: float) -> bytes:
        """Range of one echo (+-inf as REP-117 has them)."""
        self._range.stamp(ns)
        self._range_value([distance])
        return self._range.payload()


class Odometry:
    """Ground truth: the model's NED/FRD state as ENU pose and FLU twist of base_link in odom."""

    def __init__(self) -> None:
        self._odom = Template('nav_msgs/msg/Odometry', {'header.frame_id': 'odom', 'child_frame_id': 'base_link'})
        self._values = self._odom.writer([*_paths('pose.pose.position', _XYZ), *_paths('pose.pose.orientation', _XYZW),
                                          *_paths('twist.twist.linear', _XYZ), *_paths('twist.twist.angular', _XYZ)])
        # For a compiled call that writes the message itself (shark_sim.joint_tree.JointTree.ground_truth):
        # the numbers' target and index, then the stamp's words and slots.
        self.compiled_writes = compiled_writes(self._odom, self._values)

    @staticmethod
    def numbers(x: FloatArray) -> FloatArray:
        """Odometry's numbers (13,) of state ``x`` (12,): ENU position (m), ENU<-FLU quaternion (x, y, z, w),
        FLU linear (m/s) and angular (rad/s) velocity; /tf's odom -> base_link is the first seven."""
        return odometry_numbers(x)

    def message(self, ns: int, numbers: FloatArray) -> bytes:
        """Odometry of the state whose :meth:`numbers` these are."""
        self._odom.stamp(ns)
        self._values(numbers)
        return self._odom.payload()

    def payload(self) -> bytes:
        """The message as the last write left it: :meth:`message`'s, or a compiled call's (:attr:`compiled_writes`)."""
        return self._odom.payload()


class Clock:
    """rosgraph_msgs/Clock."""

    def __init__(self) -> None:
        self._clock = Template('rosgraph_msgs/msg/Clock', {})

    def message(self, ns: int) -> bytes:
        self._clock.stamp(ns)
        return self._clock.payload()
