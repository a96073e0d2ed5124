"""One simulated shark: the model stepped at the integration rate and its outputs as CDR payloads.

The ROS-free heart of sim_node. :class:`Simulation` owns the vehicle, the servo
bank, the movable weight, the sensor suite and the output schedule; between two
events (an output due, a sample's latency over) it advances the model in one
compiled chunk, so the node's 1 kHz physics costs no Python per step. The most
frequent outputs (the IMU at 100 Hz, the ground truth at 50 Hz) make their numbers
and their messages' bytes in one compiled call each. Each output goes to the
``emit`` callback as (:class:`Topic`, payload bytes), in ROS frames, stamped at
measurement, released after its part's latency.

After each chunk the hull is kept out of the seabed (:mod:`shark_sim.contact`), the
battery is drained by that chunk's loads (:mod:`shark_sim.battery`), and setpoints
that stopped coming are noticed. The robot's firmware runs here too
(:mod:`shark_sim.failsafe`), as the STM32 would: it watches the depth meter's
readings, the battery and the command stream, and while a failsafe holds it
drives the servos and the weight itself, ignoring the controllers' setpoints.
What a person should hear (a failsafe, a collision, setpoints that stopped) goes
to the ``notify`` callback, once.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import Enum

import numpy as np
from numpy.typing import NDArray

from shark_description.joints import FIN_JOINTS, TAIL_JOINTS, WEIGHT_JOINT
from shark_description.parameters import SharkParameters
from shark_description.urdf import default_urdf_file
from shark_sim import failsafe, servo
from shark_sim.battery import LipoPack, TailLoad, supply_power
from shark_sim.contact import ContactLog, hull_points, reach, resolve
from shark_sim.failsafe import FailsafeConfig, Monitor, SurfacingDrive
from shark_sim.joint_tree import JointTree
from shark_sim.model import dynamics as dyn
from shark_sim.model.vehicle import Vehicle, divergence, diverging
from shark_sim.outputs import Odometry, SensorMessages
from shark_sim.schedule import OutputSchedule
from shark_sim.sensors import SensorSuite
from shark_sim.status import BatteryMessage, count_message, failsafe_message, text_message
from shark_sim.terrain import HeightMap, TerrainKind, TerrainSpec, load_terrain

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
    BATTERY = 'battery'
    FAILSAFE = 'failsafe'
    COLLISIONS = 'collisions'

    # Members are singletons compared by identity: hashed by identity in C, as a key of the transport's table of
    # publishers on every message (Enum's own __hash__ is Python code, a fifth of a microsecond a lookup).
    __hash__ = object.__hash__


BATTERY_RATE = 1.0  # Hz of sensor_msgs/BatteryState, a fuel gauge's usual report
# Hz of the seabed contact check: at 1 m/s the hull gets at most 1 cm into the seabed before it is lifted out.
CONTACT_RATE = 100.0
# Published only when something happens (a failsafe changes, a collision): a quiet run has none of them.
EVENT_TOPICS = frozenset({Topic.FAILSAFE, Topic.COLLISIONS})


@dataclass(frozen=True)
class SimulationConfig:
    """The run's settings.

    Attributes:
        dt: Integration step, s.
        seed: Sensor noise seed.
        seabed_depth: Depth of the flat seabed used when ``terrain`` is None, m.
        initial_depth: Start depth of the CG, m.
        joint_state_rate: joint_states, odometry and tf rate, Hz.
        terrain: The seabed; None for a flat one at ``seabed_depth``.
        failsafe: The firmware's failsafe thresholds and surfacing configuration.
        battery_capacity: The pack's capacity, C; None for the robot's rated one.
        battery_initial_fraction: State of charge at the start, 0 to 1.
        setpoint_timeout: Sim seconds without a tail or fin setpoint before the simulator says they stopped.

    """

    dt: float = 0.001
    seed: int = 1
    seabed_depth: float = 20.0
    initial_depth: float = 2.0
    joint_state_rate: float = 50.0
    terrain: TerrainSpec | None = None
    failsafe: FailsafeConfig = field(default_factory=FailsafeConfig)
    battery_capacity: float | None = None
    battery_initial_fraction: float = 1.0
    setpoint_timeout: float = 0.5


Emit = Callable[[Topic, bytes], None]
Notify = Callable[[str], None]
Sampler = Callable[[FloatArray, int], FloatArray]
_GROUPS = {'tail': servo.TAIL, 'fins': servo.FINS}


class Simulation:
    """The shark, its servos, weight and sensors, stepped from t = 0 and published through ``emit``.

    Args:
        params: The robot's parameter set.
        config: The run's settings.
        emit: Receives each message as it is due: its topic and CDR payload.
        start_ns: ROS time of sim time 0, ns (0 on sim time; the wall clock's now when paced).
        state: Initial [eta, nu] (12,); at rest at ``config.initial_depth`` when omitted.
        notify: Receives what the robot or the simulator would say once (a failsafe, a collision).

    """

    def __init__(self, params: SharkParameters, config: SimulationConfig, emit: Emit, start_ns: int = 0,
                 state: FloatArray | None = None, notify: Notify | None = None) -> None:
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
        self._weight_moving = False
        self._steps = 0
        self._started = False  # whether the outputs of t = 0 went out (the first advance)
        # One step's messages, sent together once its outputs are all taken: back-to-back writes cost the
        # transport less than the same writes spread between the samples' computations.
        self._outbox: list[tuple[Topic, bytes]] = []
        self.diverged: str | None = None  # why stepping stopped, once the state left the physical
        self._notify: Notify = notify if notify is not None else (lambda _text: None)
        self.terrain = config.terrain or TerrainSpec(kind=TerrainKind.FLAT, seabed_depth=config.seabed_depth)
        self.seabed = load_terrain(self.terrain)
        # A flat seabed keeps the echo sounder's exact geometry; a height map is ranged along its beam.
        self._echo_seabed: float | HeightMap = (self.terrain.seabed_depth if self.terrain.kind is TerrainKind.FLAT
                                                else self.seabed)
        self._hull = hull_points(params)
        self._hull_reach = reach(self._hull)
        self.contacts = ContactLog()
        self.pack = LipoPack(params.battery, config.battery_capacity, config.battery_initial_fraction)
        self._battery_message = BatteryMessage(params, self.pack.capacity)
        self.monitor = Monitor()
        self._drive: SurfacingDrive | None = None
        self._depth_reading = math.nan  # the depth meter's latest, m: what the firmware sees
        self._arrivals: dict[str, float | None] = dict.fromkeys(_GROUPS)
        self._stale: set[str] = set()
        self._tail_load = TailLoad(params, params.tail.link_length, 1.0 / params.joint_servo.update_rate)
        self._sensor_messages = SensorMessages(params, self._sensors)
        self._joint_tree = JointTree(default_urdf_file(), TAIL_JOINTS + FIN_JOINTS + (WEIGHT_JOINT,))
        self._odometry = Odometry()
        # Held items are one sample's messages together: one release time to work out and queue, not one each.
        # The scheduled outputs are their samplers, in the order they run at one step: each takes the state and
        # the ROS time stamp (ns), and returns the state the step's later outputs see (the seabed's contact, which
        # comes first, moves it). The ground truth is joint_states, odometry and tf; the firmware's servo frame is
        # the battery's drain and the failsafe's drive.
        self._schedule: OutputSchedule[Sampler, tuple[tuple[Topic, bytes], ...]] = OutputSchedule(self._dt)
        for sampler, rate in ((self._sample_contact, CONTACT_RATE), (self._sample_imu, params.imu.rate),
                              (self._sample_depth, params.depth_sensor.rate),
                              (self._sample_altitude, params.altimeter.rate),
                              (self._sample_ground_truth, config.joint_state_rate),
                              (self._sample_battery, BATTERY_RATE),
                              (self._firmware_frame, params.joint_servo.update_rate)):
            self._schedule.add(sampler, 1.0 / rate)
        # Compile (or load) every kernel the outputs use now, on throwaway copies: inside the first chunk a
        # compile would stall the node's first callback for seconds (and a signal with it).
        spare = Vehicle(params, state=state)
        spare.advance(servo.at_rest(servo.N_BANK), self._servo_limits, 0.0, self._dt, 1)
        TailLoad(params, params.tail.link_length, self._tail_load.frame).shaft_power(np.zeros(3))
        SensorMessages(params, SensorSuite(params, config.seed)).imu_of_state(0, state, spare,
                                                                              servo.at_rest(servo.N_BANK), 0.0)
        JointTree(default_urdf_file(), TAIL_JOINTS + FIN_JOINTS + (WEIGHT_JOINT,)).ground_truth(
            0, state, servo.at_rest(servo.N_BANK), 0.0, Odometry())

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
        return self._ros_time(self.sim_time)

    def _ros_time(self, time: float) -> int:
        """The ROS time stamp (ns) of sim time ``time`` (s)."""
        return self._start_ns + round(time * _NS)

    @property
    def state(self) -> FloatArray:
        """A copy of the vehicle's [eta, nu] (12,), NED/FRD, SI."""
        return self._vehicle.state

    @property
    def servos(self) -> FloatArray:
        """A copy of the servo bank (N_BANK, servo.N_COLUMNS): angle, rate, acceleration, target, target rate, age."""
        return self._servos.copy()

    @property
    def weight(self) -> float:
        """The movable weight's position, m, forward positive."""
        return self._weight

    def set_setpoint(self, rows: slice, position: FloatArray, velocity: FloatArray) -> None:
        """New setpoints for the servo ``rows`` (:data:`servo.TAIL` or :data:`servo.FINS`): rad and rad/s.

        While a failsafe holds, the firmware drives the servos and the setpoint is only noted.
        """
        group = 'tail' if rows == servo.TAIL else 'fins'
        self._arrivals[group] = self.sim_time
        if group in self._stale:
            self._stale.discard(group)
            self._notify(f'{group}/setpoint: setpoints arrive again at t = {self.sim_time:.3f} s')
        if not self.monitor.active:
            self._servos = servo.with_setpoint(self._servos, rows, position, velocity)

    def set_weight(self, position: float, moving: bool = False) -> None:
        """The movable weight's position (m) from the barycenter device's state, and whether it moves."""
        if not self.monitor.active:
            self._weight = position
            self._weight_moving = moving

    def note_command(self) -> None:
        """A command (gait or weight) from the autopilot or the mission arrived now: the firmware's watchdog."""
        self.monitor = failsafe.commanded(self.monitor, self.sim_time)

    def terrain_message(self) -> bytes:
        """std_msgs/String: the seabed's spec as JSON, what a bag needs to redraw it."""
        return text_message(self.terrain.to_json())

    def failsafe_status(self, reason: str = 'failsafe: none triggered') -> bytes:
        """shark_interfaces/FailsafeStatus now."""
        return failsafe_message(self.stamp_ns, self.monitor, reason)

    def static_tf(self) -> bytes:
        """/tf_static of the URDF's fixed joints, stamped now."""
        return self._joint_tree.tf_static(self.stamp_ns)

    def advance(self, steps: int) -> None:
        """Take ``steps`` steps, in compiled chunks that end where an output is due or a sample is released.

        Inputs hold between calls, so a chunk runs the same steps as one step at a time;
        outputs and releases then happen at the same steps, in the same order. Stops at
        the first step whose state diverges and sets :attr:`diverged`; no output after it.
        """
        if not self._started and self.diverged is None:
            self._started = True
            x = self._vehicle.state
            if diverging(x):  # a start that is already beyond the physical publishes nothing
                self.diverged = divergence(x)
                return
            self._publish_due(x)  # the outputs of t = 0; after a chunk, its own call publishes what is due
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
        """Sample the outputs due now from state ``x`` (an output may correct it: the seabed's contact), then
        send this step's messages, those made now and the samples whose latency is over, in that order."""
        outbox = self._outbox
        time = self.sim_time
        stamp = self._ros_time(time)
        for sample in self._schedule.due(time):
            x = sample(x, stamp)
        for messages in self._schedule.released(time):
            outbox += messages
        if outbox:
            emit = self._emit
            try:
                for topic, payload in outbox:
                    emit(topic, payload)
            finally:
                outbox.clear()

    def _send(self, topic: Topic, payload: bytes) -> None:
        """Queue a message of this step, to go out with the step's others (:meth:`_publish_due`)."""
        self._outbox.append((topic, payload))

    def _sample_contact(self, x: FloatArray, _stamp: int) -> FloatArray:
        """Keep the hull out of the seabed; a new collision is said once and counted. The corrected state."""
        corrected, contact = resolve(x, self._hull, self.seabed, self._hull_reach)
        if contact is None:
            self.contacts.note(self.sim_time, touching=False)
            return x
        self._vehicle.place(corrected)
        if self.contacts.note(self.sim_time, touching=True):
            self._notify(f'collision {self.contacts.collisions} with the seabed at t = {self.sim_time:.3f} s: north '
                         f'{contact.point[0]:.2f} m, east {contact.point[1]:.2f} m, depth {contact.point[2]:.2f} m '
                         f'({100 * contact.penetration:.1f} cm in before the correction)')
            self._send(Topic.COLLISIONS, count_message(self.contacts.collisions))
        return corrected

    def _firmware_frame(self, x: FloatArray, _stamp: int) -> FloatArray:
        """The firmware's servo frame: the battery's drain over it, setpoints that stopped, and while a failsafe
        holds, the drive's gait, fins and weight to the actuators."""
        frame = self._tail_load.frame
        shaft = self._tail_load.shaft_power(self._servos[servo.TAIL, servo.S_ANGLE])
        self.pack.draw(supply_power(self._params.electrical, shaft, self._weight_moving), frame)
        for group, arrival in self._arrivals.items():
            if (arrival is not None and group not in self._stale
                    and self.sim_time - arrival > self._config.setpoint_timeout):
                self._stale.add(group)
                self._notify(f'{group}/setpoint: none since t = {arrival:.3f} s; the servos hold where the last '
                             'one took them')
        if self._drive is not None:
            position, velocity = self._drive.tail(self.monitor.mode, frame)
            self._servos = servo.with_setpoint(self._servos, servo.TAIL, position, velocity)
            self._servos = servo.with_setpoint(self._servos, servo.FINS, self._drive.fins, np.zeros(2))
            self._weight, self._weight_moving = self._drive.weight(frame)
        return x

    def _check_failsafe(self) -> None:
        """The firmware's checks on each depth reading: command watchdog, depth limit, battery."""
        update = failsafe.step(self.monitor, self._config.failsafe, self.sim_time, self._depth_reading,
                               self.pack.fraction)
        if update.monitor.active and self._drive is None:
            self._drive = SurfacingDrive(self._params, self._config.failsafe,
                                         self._servos[servo.TAIL, servo.S_TARGET].copy(), self._weight)
        self.monitor = update.monitor
        for text in update.reports:
            self._notify(text)
        if update.changed:
            self._send(Topic.FAILSAFE, failsafe_message(self.stamp_ns, self.monitor, '; '.join(update.reports)))

    def _step_chunk(self, steps: int) -> int:
        """``steps`` steps of servos and vehicle, in one compiled call; the steps taken (fewer on divergence)."""
        return self._vehicle.advance(self._servos, self._servo_limits, self._weight, self._dt, steps)

    def _sample_imu(self, x: FloatArray, stamp: int) -> FloatArray:
        imu, mag = self._sensor_messages.imu_of_state(stamp, x, self._vehicle, self._servos, self._weight)
        self._hold(self._params.imu.latency, (Topic.IMU, imu), (Topic.MAGNETIC_FIELD, mag))
        return x

    def _sample_depth(self, x: FloatArray, stamp: int) -> FloatArray:
        pressure = self._sensors.pressure(x)
        self._depth_reading = self._sensors.depth_from_pressure(pressure)
        fluid, pose = self._sensor_messages.depth(stamp, pressure, self._depth_reading)
        self._hold(self._params.depth_sensor.latency, (Topic.FLUID_PRESSURE, fluid), (Topic.DEPTH, pose))
        self._check_failsafe()
        return x

    def _sample_altitude(self, x: FloatArray, stamp: int) -> FloatArray:
        echo = self._sensor_messages.range(stamp, self._sensors.altitude(x, self._echo_seabed))
        self._hold(self._params.altimeter.latency, (Topic.RANGE, echo))
        return x

    def _sample_ground_truth(self, x: FloatArray, stamp: int) -> FloatArray:
        states, odometry, tf = self._joint_tree.ground_truth(stamp, x, self._servos, self._weight, self._odometry)
        self._send(Topic.JOINT_STATES, states)
        self._send(Topic.ODOMETRY, odometry)
        self._send(Topic.TF, tf)
        return x

    def _sample_battery(self, x: FloatArray, stamp: int) -> FloatArray:
        self._send(Topic.BATTERY, self._battery_message.message(stamp, self.pack.reading()))
        return x

    def _hold(self, latency: float, *messages: tuple[Topic, bytes]) -> None:
        """Release ``messages`` (stamped at measurement) once the part's latency (s) of sim time has passed."""
        self._schedule.hold(self.sim_time + latency, messages)
