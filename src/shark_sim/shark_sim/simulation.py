"""One simulated shark: the model stepped at the integration rate and its outputs as CDR payloads.

The ROS-free heart of sim_node. :class:`Simulation` owns the vehicle, the servo
bank, the movable weight, the sensor suite and the output schedule; between two
events (an output due, a sample's latency over) it advances the model in one
compiled chunk, so the node's 1 kHz physics costs no Python per step. Each
output goes to the ``emit`` callback as (:class:`Topic`, payload bytes), in ROS
frames, stamped at measurement, released after its part's latency.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum

import numpy as np
from numpy.typing import NDArray

from shark_description.joints import FIN_JOINTS, TAIL_JOINTS, WEIGHT_JOINT
from shark_description.parameters import SharkParameters
from shark_description.urdf import default_urdf_file
from shark_sim import servo
from shark_sim.joint_tree import JointTree
from shark_sim.model import dynamics as dyn
from shark_sim.model.vehicle import Vehicle, divergence, diverging
from shark_sim.outputs import Odometry, SensorMessages
from shark_sim.schedule import OutputSchedule
from shark_sim.sensors import SensorSuite

FloatArray = NDArray[np.float64]
_NS = 1_000_000_000


class Topic(Enum):
    """What the simulator publishes."""

    IMU = 'imu'
    MAGNETIC_FIELD = 'magnetic_field'
    FLUID_PRESSURE = 'fluid_pressure'
    DEPTH = 'depth'
    RANGE = 'range'
    JOINT_STATES = 'joint_states'
    ODOMETRY = 'odometry'
    TF = 'tf'


class _Output(Enum):
    """The scheduled outputs, each on its own rate; one output may make several topics' messages."""

    IMU = 'imu'
    DEPTH = 'depth'
    ALTITUDE = 'altitude'
    GROUND_TRUTH = 'ground_truth'  # joint_states, odometry and tf


@dataclass(frozen=True)
class SimulationConfig:
    """The run's settings: integration step (s), noise seed, seabed and start depth (m), ground-truth rate (Hz)."""

    dt: float = 0.001
    seed: int = 1
    seabed_depth: float = 20.0
    initial_depth: float = 2.0
    joint_state_rate: float = 50.0


Emit = Callable[[Topic, bytes], None]


class Simulation:
    """The shark, its servos, weight and sensors, stepped from t = 0 and published through ``emit``.

    Args:
        params: The robot's parameter set.
        config: The run's settings.
        emit: Receives each message as it is due: its topic and CDR payload.
        start_ns: ROS time of sim time 0, ns (0 on sim time; the wall clock's now when paced).
        state: Initial [eta, nu] (12,); at rest at ``config.initial_depth`` when omitted.

    """

    def __init__(self, params: SharkParameters, config: SimulationConfig, emit: Emit, start_ns: int = 0,
                 state: FloatArray | None = None) -> None:
        self._params = params
        self._config = config
        self._dt = config.dt
        self._emit = emit
        self._start_ns = start_ns
        if state is None:
            state = np.zeros(dyn.N_STATE)
            state[2] = config.initial_depth
        self._vehicle = Vehicle(params, state=state)
        self._sensors = SensorSuite(params, config.seed)
        self._servos = servo.at_rest(servo.N_BANK)
        self._servo_limits = servo.bank_limits(params)
        self._weight = 0.0
        self._steps = 0
        self.diverged: str | None = None  # why stepping stopped, once the state left the physical
        self._sensor_messages = SensorMessages(params, self._sensors)
        self._joint_tree = JointTree(default_urdf_file(), TAIL_JOINTS + FIN_JOINTS + (WEIGHT_JOINT,))
        self._odometry = Odometry()
        self._schedule: OutputSchedule[_Output, tuple[Topic, bytes]] = OutputSchedule(self._dt)
        for output, rate in ((_Output.IMU, params.imu.rate), (_Output.DEPTH, params.depth_sensor.rate),
                             (_Output.ALTITUDE, params.altimeter.rate),
                             (_Output.GROUND_TRUTH, config.joint_state_rate)):
            self._schedule.add(output, 1.0 / rate)
        # Compile (or load) every kernel the outputs use now, on throwaway copies: inside the first chunk a
        # compile would stall the node's first callback for seconds (and a signal with it).
        Vehicle(params, state=state).advance(servo.at_rest(servo.N_BANK), self._servo_limits, 0.0, self._dt, 1)
        self._vehicle.nu_dot(np.zeros(dyn.N_KIN), np.zeros(2), 0.0)
        SensorSuite(params, config.seed).imu(state, np.zeros(6))
        JointTree(default_urdf_file(), TAIL_JOINTS + FIN_JOINTS + (WEIGHT_JOINT,)).tf(
            0, *self._odometry.pose(state), np.zeros(servo.N_BANK + 1))

    @property
    def steps(self) -> int:
        """Integration steps taken."""
        return self._steps

    @property
    def sim_time(self) -> float:
        """Simulated time since start, s."""
        return self._steps * self._dt

    @property
    def stamp_ns(self) -> int:
        """The current sim time as a ROS time stamp, ns."""
        return self._start_ns + round(self.sim_time * _NS)

    @property
    def state(self) -> FloatArray:
        """A copy of the vehicle's [eta, nu] (12,), NED/FRD, SI."""
        return self._vehicle.state

    @property
    def servos(self) -> FloatArray:
        """A copy of the servo bank (N_BANK, 5): angle, rate, acceleration, target, target rate."""
        return self._servos.copy()

    @property
    def weight(self) -> float:
        """The movable weight's position, m, forward positive."""
        return self._weight

    def set_setpoint(self, rows: slice, position: FloatArray, velocity: FloatArray) -> None:
        """New setpoints for the servo ``rows`` (:data:`servo.TAIL` or :data:`servo.FINS`): rad and rad/s."""
        self._servos = servo.with_setpoint(self._servos, rows, position, velocity)

    def set_weight(self, position: float) -> None:
        """The movable weight's position from the barycenter device's state, m."""
        self._weight = position

    def static_tf(self) -> bytes:
        """/tf_static of the URDF's fixed joints, stamped now."""
        return self._joint_tree.tf_static(self.stamp_ns)

    def advance(self, steps: int) -> None:
        """Take ``steps`` steps, in compiled chunks that end where an output is due or a sample is released.

        Inputs hold between calls, so a chunk runs the same steps as one step at a time;
        outputs and releases then happen at the same steps, in the same order. Stops at
        the first step whose state diverges and sets :attr:`diverged`; no output after it.
        """
        if self.diverged is None:
            x = self._vehicle.state
            if diverging(x):  # a start that is already beyond the physical publishes nothing
                self.diverged = divergence(x)
                return
            self._publish_due(x)  # the outputs of t = 0 on the first call; none after
        end = self._steps + steps
        while self._steps < end and self.diverged is None:
            chunk = min(end, self._schedule.next_event(self._steps)) - self._steps
            self._steps += self._step_chunk(chunk)
            x = self._vehicle.state
            if diverging(x):  # compiled; the reason is worked out only when there is one
                self.diverged = divergence(x)
                return
            self._publish_due(x)

    def _publish_due(self, x: FloatArray) -> None:
        """Sample the outputs due now from state ``x``, then send the samples whose latency is over."""
        for output in self._schedule.due(self.sim_time):
            self._sample(output, x)
        for topic, payload in self._schedule.released(self.sim_time):
            self._emit(topic, payload)

    def _step_chunk(self, steps: int) -> int:
        """``steps`` steps of servos and vehicle, in one compiled call; the steps taken (fewer on divergence)."""
        return self._vehicle.advance(self._servos, self._servo_limits, self._weight, self._dt, steps)

    def _sample(self, output: _Output, x: FloatArray) -> None:
        stamp = self.stamp_ns
        if output is _Output.IMU:
            nu_dot = self._vehicle.nu_dot(self._tail_kinematics(), self._servos[servo.FINS, servo.S_ANGLE],
                                          self._weight)
            imu, mag = self._sensor_messages.imu(stamp, self._sensors.imu(x, nu_dot))
            self._hold(self._params.imu.latency, (Topic.IMU, imu), (Topic.MAGNETIC_FIELD, mag))
        elif output is _Output.DEPTH:
            pressure = self._sensors.pressure(x)
            fluid, pose = self._sensor_messages.depth(stamp, pressure, self._sensors.depth_from_pressure(pressure))
            self._hold(self._params.depth_sensor.latency, (Topic.FLUID_PRESSURE, fluid), (Topic.DEPTH, pose))
        elif output is _Output.ALTITUDE:
            echo = self._sensor_messages.range(stamp, self._sensors.altitude(x, self._config.seabed_depth))
            self._hold(self._params.altimeter.latency, (Topic.RANGE, echo))
        else:
            positions = np.append(self._servos[:, servo.S_ANGLE], self._weight)
            rates = np.append(self._servos[:, servo.S_RATE], 0.0)
            self._emit(Topic.JOINT_STATES, self._joint_tree.joint_states(stamp, positions, rates))
            position, quaternion = self._odometry.pose(x)
            self._emit(Topic.ODOMETRY, self._odometry.message(stamp, x, position, quaternion))
            self._emit(Topic.TF, self._joint_tree.tf(stamp, position, quaternion, positions))

    def _hold(self, latency: float, *messages: tuple[Topic, bytes]) -> None:
        """Release ``messages`` (stamped at measurement) once the part's latency (s) of sim time has passed."""
        for message in messages:
            self._schedule.hold(self.sim_time + latency, message)

    def _tail_kinematics(self) -> FloatArray:
        """Tail joint angles, rates and accelerations (9,) from the servos."""
        tail = self._servos[servo.TAIL]
        return np.concatenate([tail[:, servo.S_ANGLE], tail[:, servo.S_RATE], tail[:, servo.S_ACCELERATION]])
