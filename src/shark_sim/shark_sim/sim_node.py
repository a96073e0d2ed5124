"""sim_node: steps the shark's dynamics and publishes its sensors, joints and pose.

Paced to the wall clock (``real_time``), or free-running as fast as it can while
publishing ``/clock`` for nodes with ``use_sim_time``. Subscribes to the tail and
fin setpoints (sensor_msgs/JointState) and the barycenter weight's state;
publishes the STM32 sensor suite, joint states, ground-truth odometry and tf.
All ROS output is REP-103 (ENU world ``odom``, FLU body ``base_link``).

The seabed is the ``terrain`` parameter's (a seeded reef by default), latched on
``sim/terrain`` as the JSON spec that rebuilds it; collisions with it are counted
on ``sim/collisions``. The robot's firmware runs here as on its STM32: it watches
``gait/command`` and ``barycenter/command`` (the command watchdog), the depth
meter and the battery (``battery/state``, sensor_msgs/BatteryState at 1 Hz), and
on a failsafe surfaces the robot itself, said once on /rosout and on
``failsafe/status`` (shark_interfaces/FailsafeStatus, latched).
"""

from __future__ import annotations

import sys
import time
from typing import Any

from shark_backend import (
    DurabilityPolicy,
    FloatingPointRange,
    IntegerRange,
    Node,
    ParameterDescriptor,
    QoSProfile,
    SetParametersResult,
    Time,
    message,
    qos_profile_sensor_data,
    request_stop,
    run_node,
)
from shark_backend.counting import PublishCounts
from shark_control.commands import COMMAND_QOS
from shark_description.joints import FIN_JOINTS, TAIL_JOINTS
from shark_description.parameters import ROBOT_PARAMETERS_DESCRIPTION, SharkParameters, load_parameter_string
from shark_sim import servo
from shark_sim.failsafe import FailsafeConfig
from shark_sim.outputs import Clock
from shark_sim.pacing import LockstepGate, Pacing
from shark_sim.setpoints import servo_setpoint, weight_position
from shark_sim.simulation import Simulation, SimulationConfig, Topic
from shark_sim.status import count_message
from shark_sim.terrain import TerrainError, TerrainSpec

Imu = message('sensor_msgs/msg/Imu')
MagneticField = message('sensor_msgs/msg/MagneticField')
FluidPressure = message('sensor_msgs/msg/FluidPressure')
Range = message('sensor_msgs/msg/Range')
JointState = message('sensor_msgs/msg/JointState')
OdometryMsg = message('nav_msgs/msg/Odometry')
PoseWithCovarianceStamped = message('geometry_msgs/msg/PoseWithCovarianceStamped')
TFMessage = message('tf2_msgs/msg/TFMessage')
ClockMsg = message('rosgraph_msgs/msg/Clock')
Duration = message('builtin_interfaces/msg/Duration')
BarycenterState = message('shark_interfaces/msg/BarycenterState')
BatteryState = message('sensor_msgs/msg/BatteryState')
FailsafeStatus = message('shark_interfaces/msg/FailsafeStatus')
UInt32 = message('std_msgs/msg/UInt32')
String = message('std_msgs/msg/String')
GaitCommand = message('shark_interfaces/msg/GaitCommand')
BarycenterCommand = message('shark_interfaces/msg/BarycenterCommand')
AutopilotSetpoint = message('shark_interfaces/msg/AutopilotSetpoint')
PoseStamped = message('geometry_msgs/msg/PoseStamped')
# The last state of what changes rarely reaches a late subscriber (a recorder, a tool).
LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)

_NS = 1_000_000_000
# Each simulator topic: its ROS name, type and QoS (REP-2003: sensor data best effort; state reliable).
_TOPICS = {
    Topic.IMU: ('imu/data', Imu, qos_profile_sensor_data),
    Topic.MAGNETIC_FIELD: ('imu/mag', MagneticField, qos_profile_sensor_data),
    Topic.FLUID_PRESSURE: ('depth/pressure', FluidPressure, qos_profile_sensor_data),
    Topic.DEPTH: ('depth/pose', PoseWithCovarianceStamped, qos_profile_sensor_data),
    Topic.RANGE: ('altimeter/range', Range, qos_profile_sensor_data),
    Topic.JOINT_STATES: ('joint_states', JointState, 10),
    Topic.ODOMETRY: ('odom', OdometryMsg, 10),
    Topic.TF: ('/tf', TFMessage, 100),
    Topic.BATTERY: ('battery/state', BatteryState, 10),
    Topic.FAILSAFE: ('failsafe/status', FailsafeStatus, LATCHED),
    Topic.COLLISIONS: ('sim/collisions', UInt32, LATCHED),
}


def _range(low: float, high: float, text: str) -> Any:
    return ParameterDescriptor(description=text, floating_point_range=[FloatingPointRange(
        from_value=low, to_value=high, step=0.0)])


class SimNode(PublishCounts, Node):
    """The simulator of one shark: the ROS shell around :class:`shark_sim.simulation.Simulation`."""

    def __init__(self) -> None:
        super().__init__('sim_node')
        self._declare_parameters()
        self.add_on_set_parameters_callback(self._refuse_runtime_changes)

        params_file = str(self.get_parameter('robot_parameters').value)
        self._params: SharkParameters = load_parameter_string(params_file)
        dt = 1.0 / float(self.get_parameter('rate_hz').value)
        real_time = bool(self.get_parameter('real_time').value)
        # A free-running spin covers one servo frame, the finest step the actuators take a setpoint on.
        free_tick = Pacing.free_tick
        self._pacing = Pacing(dt, real_time, wall_start=time.monotonic() + float(self.get_parameter(
            'start_delay').value), max_factor=float(self.get_parameter('max_real_time_factor').value),
            ticks_per_spin=max(1, round(1.0 / self._params.joint_servo.update_rate / free_tick)))
        self._duration = float(self.get_parameter('duration').value)
        self._lockstep_timeout = float(self.get_parameter('lockstep_timeout').value)
        start_ns = 0 if not real_time else self.get_clock().now().nanoseconds
        autopilot_rate = float(self.get_parameter('lockstep_autopilot_rate').value)
        self._gate: LockstepGate | None = None
        if bool(self.get_parameter('lockstep').value):
            if real_time:
                self.get_logger().warning('lockstep applies to a free-running sim only (real_time false); ignored')
            else:
                # The controllers' timers run on sim time from 0 (rcl's schedule), so each sends the input for
                # t at sim time t, stamped t: the gate waits at each input's next period.
                periods = {'tail': 1.0 / self._params.joint_servo.update_rate,
                           'fins': 1.0 / self._params.fin_servo.update_rate,
                           'weight': 1.0 / self._params.barycenter.update_rate}
                if autopilot_rate > 0.0:
                    periods['autopilot'] = 1.0 / autopilot_rate
                self._gate = LockstepGate(periods, start_ns / _NS)
        self._topic_publishers = {topic: self.create_counted_publisher(kind, name, qos)
                            for topic, (name, kind, qos) in _TOPICS.items()}
        static_qos = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self._tf_static_pub = self.create_counted_publisher(TFMessage, '/tf_static', static_qos)
        self._clock_pub = None if real_time else self.create_counted_publisher(
            ClockMsg, '/clock', QoSProfile(depth=1, reliability=qos_profile_sensor_data.reliability))
        self._clock_message = Clock()
        self._simulation = Simulation(self._params, self._config(dt), self._emit, start_ns,
                                      notify=self.get_logger().warning)
        self._diverged_logged = False
        self._terrain_pub = self.create_counted_publisher(String, 'sim/terrain', LATCHED)
        self._terrain_pub.publish(self._simulation.terrain_message())
        self._topic_publishers[Topic.FAILSAFE].publish(self._simulation.failsafe_status())
        self._topic_publishers[Topic.COLLISIONS].publish(count_message(0))
        # The firmware's command watchdog: any command from the autopilot or the mission counts.
        self.create_subscription(GaitCommand, 'gait/command', self._on_command, COMMAND_QOS)
        self.create_subscription(BarycenterCommand, 'barycenter/command', self._on_command, COMMAND_QOS)

        self._age_pub = self.create_publisher(Duration, '~/setpoint_age', 100) if self.get_parameter(
            'publish_setpoint_age').value else None
        self._inputs = {'tail': self.create_subscription(JointState, 'tail/setpoint', self._on_tail, 10),
                        'fins': self.create_subscription(JointState, 'fins/setpoint', self._on_fins, 10),
                        'weight': self.create_subscription(BarycenterState, 'barycenter/state', self._on_weight, 10)}
        if self._gate is not None and autopilot_rate > 0.0:
            # The autopilot's pose closes each of its ticks; its setpoint's source (a survey, a test) is part of
            # the graph too: a run that started before it would fly its first seconds on no setpoint.
            self._inputs['autopilot'] = self.create_subscription(PoseStamped, 'autopilot/pose',
                                                                 self._on_autopilot_pose, 10)
            self._inputs['setpoint'] = self.create_subscription(AutopilotSetpoint, 'autopilot/setpoint',
                                                                self._on_autopilot_setpoint, COMMAND_QOS)
        self._tf_static_pub.publish(self._simulation.static_tf())
        # Paced: a 1 kHz tick steps as far as the wall clock has gone. Free: step every spin.
        self._step_timer = self.create_timer(self._pacing.paced_period if real_time else 0.0, self._tick)
        if self._gate is not None:
            # While held (at t = 0 for the graph, at a frame for its inputs) the step timer is off, so spinning
            # idles on the wait set (a busy loop would take the very core the controllers need); this one
            # looks for the graph and bounds the wait for a frame.
            self.create_timer(self._lockstep_timeout / 4, self._lockstep_watchdog)
            self._waiting_logged = False
            self._graph_seen_at: float | None = None  # wall time every input was first seen with a publisher
        terrain = self._simulation.terrain
        self.get_logger().info(
            f'simulating at {1 / dt:g} Hz, {"paced to the wall clock" if real_time else "free-running"}, '
            f'seabed {terrain.kind.value} (shallowest {self._simulation.seabed.shallowest:.2f} m, '
            f'{self._simulation.seabed.depth_ned(0.0, 0.0):.2f} m under the start)')

    def _config(self, dt: float) -> SimulationConfig:
        """The simulation's settings from the parameters; a terrain that cannot be built stops the node."""
        value = self.get_parameter
        try:
            terrain = TerrainSpec.from_parameter(
                str(value('terrain').value), seed=int(value('terrain_seed').value),
                depth=float(value('terrain_depth').value), seabed_depth=float(value('seabed_depth').value),
                resolution=float(value('terrain_resolution').value),
                height_range=float(value('terrain_height_range').value))
        except TerrainError as err:
            self.get_logger().error(str(err))
            raise
        capacity = float(value('battery_capacity').value)
        return SimulationConfig(
            dt=dt, seed=int(value('seed').value), seabed_depth=float(value('seabed_depth').value),
            initial_depth=float(value('initial_depth').value),
            joint_state_rate=float(value('joint_state_rate').value), terrain=terrain,
            failsafe=FailsafeConfig(command_timeout=float(value('command_timeout').value),
                                    depth_limit=float(value('depth_limit').value) or float('inf'),
                                    low_fraction=float(value('battery_low_fraction').value),
                                    surfacing_frequency=float(value('failsafe_frequency').value)),
            battery_capacity=capacity * 3600.0 if capacity > 0.0 else None,
            battery_initial_fraction=float(value('battery_initial_charge').value),
            setpoint_timeout=float(value('setpoint_timeout').value))


    def _declare_parameters(self) -> None:
        self.declare_parameter('rate_hz', 1000.0, _range(100.0, 10000.0, 'integration rate, Hz'))
        self.declare_parameter('real_time', True, ParameterDescriptor(
            description='pace to the wall clock; false free-runs and publishes /clock'))
        self.declare_parameter('seed', 1, ParameterDescriptor(
            description='sensor noise seed', integer_range=[IntegerRange(from_value=0, to_value=2**31 - 1, step=1)]))
        self.declare_parameter('seabed_depth', 20.0, _range(0.5, 1000.0, 'flat seabed depth, m (terrain flat)'))
        self.declare_parameter('terrain', 'reef', ParameterDescriptor(
            description='the seabed: reef (a seeded procedural reef), flat (at seabed_depth), or a grid file: '
            '.npy/.csv (elevation m, up positive, first row north), .tif (GeoTIFF elevation, its cell size), '
            '.png (grey heightmap: black at terrain_depth, white terrain_height_range m above)'))
        self.declare_parameter('terrain_seed', 1, ParameterDescriptor(
            description='the reef\'s seed', integer_range=[IntegerRange(from_value=0, to_value=2**31 - 1, step=1)]))
        self.declare_parameter('terrain_depth', 12.0, _range(
            0.5, 1000.0, 'reef: the mean bottom\'s depth at the origin, m; image heightmap: depth of black, m'))
        self.declare_parameter('terrain_resolution', 0.5, _range(0.01, 100.0, 'cell size of .npy/.csv/.png grids, m'))
        self.declare_parameter('terrain_height_range', 3.0, _range(
            0.0, 1000.0, 'image heightmap: height of white above black, m'))
        self.declare_parameter('command_timeout', 0.0, _range(
            0.0, 3600.0, 'firmware failsafe: surface after this long without gait/command or barycenter/command '
            '(after the first), s; 0 off (an open-loop mission sends commands seconds apart)'))
        self.declare_parameter('depth_limit', 0.0, _range(
            0.0, 1000.0, 'firmware failsafe: surface when the depth meter reads deeper, m; 0 off'))
        self.declare_parameter('battery_low_fraction', 0.2, _range(
            0.0, 1.0, 'firmware failsafe: surface below this state of charge; 0 off'))
        self.declare_parameter('failsafe_frequency', 1.0, _range(
            0.1, 1.2, 'firmware failsafe: tail-beat frequency while surfacing, Hz'))
        self.declare_parameter('battery_capacity', 0.0, _range(
            0.0, 1000.0, 'battery capacity, A h; 0 for the robot description\'s'))
        self.declare_parameter('battery_initial_charge', 1.0, _range(0.0, 1.0, 'state of charge at start, 0 to 1'))
        self.declare_parameter('setpoint_timeout', 0.5, _range(
            0.02, 60.0, 'sim seconds without a tail or fin setpoint before saying that they stopped'))
        self.declare_parameter('initial_depth', 2.0, _range(0.0, 1000.0, 'start depth of the CG, m'))
        self.declare_parameter('duration', 0.0, _range(0.0, 1e7, 'stop after this much sim time, s (0: never)'))
        self.declare_parameter('max_real_time_factor', 0.0, _range(
            0.0, 1000.0, 'free-running: at most this many sim seconds per wall second (0: unlimited), so a '
            'loaded machine cannot leave the controllers behind'))
        self.declare_parameter('start_delay', 0.0, _range(
            0.0, 60.0, 'free-running: wall seconds to hold sim time at 0 before the first step, so that '
            'recorders and tools have found the topics'))
        self.declare_parameter('lockstep', False, ParameterDescriptor(
            description='free-running: hold sim time at t = 0 until tail/setpoint, fins/setpoint and '
            'barycenter/state each have a publisher, then at each servo frame until the tail and fin setpoints '
            'for it arrive and at each barycenter period until the weight state for it arrives, so a run is the '
            'same however loaded the machine (the periods are the robot parameters\' servo and barycenter '
            'update rates)'))
        self.declare_parameter('lockstep_autopilot_rate', 0.0, _range(
            0.0, 200.0, 'lockstep with an autopilot in the graph: its update_rate, Hz; sim time then also holds '
            'at t = 0 until autopilot/pose and autopilot/setpoint have a publisher, and at each of the '
            'autopilot\'s ticks until its autopilot/pose for that tick arrives (0: no autopilot)'))
        self.declare_parameter('lockstep_timeout', 1.0, _range(
            0.01, 60.0, 'lockstep: wall seconds to wait for a frame\'s inputs before running on without them'))
        self.declare_parameter('joint_state_rate', 50.0, _range(1.0, 1000.0, 'joint_states, odom and tf rate, Hz'))
        self.declare_parameter('robot_parameters', '', ParameterDescriptor(
            description=ROBOT_PARAMETERS_DESCRIPTION))
        self.declare_parameter('publish_setpoint_age', False, ParameterDescriptor(
            description='publish ~/setpoint_age: how old each tail setpoint is on arrival (a latency probe)'))

    def _refuse_runtime_changes(self, params: list[Any]) -> Any:
        for param in params:
            if param.name not in ('use_sim_time',) and hasattr(self, '_simulation'):
                return SetParametersResult(successful=False,
                                           reason=f'{param.name}: read at start-up only; restart the node')
        return SetParametersResult(successful=True)

    @property
    def sim_time(self) -> float:
        """Simulated time since start, s."""
        return self._simulation.sim_time

    # inputs
    def _on_tail(self, msg: Any) -> None:
        if self._age_pub is not None:
            age = self.get_clock().now().nanoseconds - (msg.header.stamp.sec * _NS + msg.header.stamp.nanosec)
            self._age_pub.publish(Duration(sec=age // _NS, nanosec=age % _NS))
        self._take_setpoint(msg, 'tail', servo.TAIL, TAIL_JOINTS, self._params.joint_servo.angle_limit)

    def _on_fins(self, msg: Any) -> None:
        self._take_setpoint(msg, 'fins', servo.FINS, FIN_JOINTS, self._params.fin_servo.angle_limit)

    def _take_setpoint(self, msg: Any, group: str, rows: slice, names: tuple[str, ...], limit: float) -> None:
        """A valid setpoint goes to its servos, and lockstep notes which frame it is for."""
        command = servo_setpoint(msg.name, msg.position, msg.velocity, names, limit)
        if isinstance(command, str):
            self.get_logger().warning(f'{group}/setpoint rejected: {command}')
            return
        self._simulation.set_setpoint(rows, command[0], command[1])
        self._note_input(group, msg)

    def _on_weight(self, msg: Any) -> None:
        reason = weight_position(msg.position, self._params.barycenter.travel)
        if reason is not None:
            self.get_logger().warning(f'barycenter/state rejected: {reason}')
            return
        self._simulation.set_weight(float(msg.position), bool(msg.moving))
        self._note_input('weight', msg)

    def _on_autopilot_pose(self, msg: Any) -> None:
        self._note_input('autopilot', msg)

    def _on_autopilot_setpoint(self, _msg: Any) -> None:
        """Nothing to do: the autopilot takes its setpoints; lockstep needs only this topic's publisher."""

    def _on_command(self, _msg: Any) -> None:
        self._simulation.note_command()

    def _note_input(self, name: str, msg: Any) -> None:
        """Lockstep: the input ``name`` is in for the sim time of its stamp; resume if that was awaited."""
        if self._gate is None:
            return
        self._gate.note(name, Time.from_msg(msg.header.stamp).nanoseconds / _NS)
        if self._gate.resumes(self.sim_time, self._pacing.dt):
            self._step_timer.reset()

    # stepping
    def _tick(self) -> None:
        if self._pacing.real_time:
            if self._simulation.diverged is None:
                behind = (self.get_clock().now().nanoseconds - self._simulation.stamp_ns) / _NS
                self._step(self._pacing.paced_steps(behind))
            return
        # Free-running: a spin's ticks, each ending on its /clock; the controllers' inputs come in between spins.
        for _ in range(self._pacing.ticks_per_spin):
            steps = self._free_steps()
            if steps == 0 or not self._step(steps):
                return

    def _free_steps(self) -> int:
        """A free-running tick's steps: none before the start or ahead of the factor, fewer where lockstep holds
        (and then the step timer stops until the inputs come)."""
        steps = self._pacing.free_steps(self.sim_time, time.monotonic())
        if steps and self._gate is not None:
            steps = self._gate.steps_allowed(self.sim_time, self._pacing.dt, steps, time.monotonic())
            if steps == 0:
                self._step_timer.cancel()
        return steps

    def _step(self, steps: int) -> bool:
        """Advance ``steps`` steps and publish /clock; whether stepping goes on (not diverged, duration not over)."""
        if self._simulation.diverged is not None:
            return False
        self._simulation.advance(steps)
        if self._simulation.diverged is not None:
            self.get_logger().error(f'state diverged at t = {self.sim_time:.3f} s ({self._simulation.diverged}): '
                                    'stepping and publishing stopped')
            return False
        if self._clock_pub is not None:
            self._clock_pub.publish(self._clock_message.message(self._simulation.stamp_ns))
        if self._duration and self.sim_time >= self._duration:
            self.get_logger().info(f'reached the duration of {self._duration:g} s of sim time; stopping')
            request_stop()
            return False
        return True

    def _emit(self, topic: Topic, payload: bytes) -> None:
        self._topic_publishers[topic].publish(payload)

    def _lockstep_watchdog(self) -> None:
        assert self._gate is not None
        if not self._gate.graph_complete:
            self._wait_for_graph()
            return
        late = self._gate.timed_out(self.sim_time, time.monotonic(), self._lockstep_timeout)
        if late is None:
            return
        # A controller stopped: run on, and lock again once every input is back.
        self.get_logger().warning(
            f'lockstep: no {", ".join(self._inputs[name].topic_name for name in late)} for the frame at '
            f'{self.sim_time:.3f} s within {self._lockstep_timeout:g} s; running on without them')
        self._step_timer.reset()

    def _wait_for_graph(self) -> None:
        """Hold at t = 0 until every input has a publisher, then lock on the frame at 0."""
        assert self._gate is not None
        missing = [sub.topic_name for sub in self._inputs.values() if sub.get_publisher_count() == 0]
        if missing:
            if not self._waiting_logged:
                self.get_logger().info(f'lockstep: holding at t = 0 until {", ".join(missing)} have a publisher')
                self._waiting_logged = True
            self._graph_seen_at = None
            return
        if self._graph_seen_at is None:
            # This reader has matched every writer, but discovery runs both ways: give the writers (and
            # the controllers' /clock readers) one more watchdog period to match us before the first frame.
            self._graph_seen_at = time.monotonic()
            return
        self.get_logger().info('lockstep: every input has a publisher; stepping')
        self._gate.lock_on_graph()
        self._step_timer.reset()


def main(args: list[str] | None = None) -> int:
    """Console entry point (``ros2 run shark_sim sim_node``)."""
    return run_node(SimNode, args)


if __name__ == '__main__':
    sys.exit(main())
