"""gait_node: joint setpoints from the sinusoidal gait law, and fin setpoints.

Publishes ``tail/setpoint`` and ``fins/setpoint`` (sensor_msgs/JointState, position
and velocity) at the tail's and the fins' servo frame rates, which the robot
parameters hold (``joint_servo.update_rate``, ``fin_servo.update_rate``). Takes ``gait/command``
(shark_interfaces/GaitCommand); a command outside the limits (frequency, offset,
fin angle, or anything not finite) is rejected on arrival with a log line naming
the field and the limit, and the last valid command stays in force. A valid one
takes effect at the first tick at or after its header stamp (at once when stamped
0), so on sim time a command acts at the same tick however late it was seen
(``shark_control.commands``). With ``lockstep_autopilot_rate`` (a lockstepped free run
with the autopilot) each frame also waits for ``autopilot/pose`` of the autopilot's last
tick before it, so the autopilot's commands act at the same frame in every run
(``commands.AutopilotTicks``).
"""

from __future__ import annotations

import math
import sys
from typing import Any

import numpy as np

from shark_backend import (
    FloatingPointRange,
    Node,
    ParameterDescriptor,
    SetParametersResult,
    Time,
    message,
    run_node,
)
from shark_backend.counting import PublishCounts
from shark_control import gait
from shark_control.commands import AUTOPILOT_POSE_QOS, COMMAND_QOS, AutopilotTicks, CommandQueue, HeldFrames
from shark_description.joints import FIN_JOINTS, TAIL_JOINTS
from shark_description.parameters import ROBOT_PARAMETERS_DESCRIPTION, load_parameter_string
from shark_types.wire import Template

GaitCommand = message('shark_interfaces/msg/GaitCommand')
JointState = message('sensor_msgs/msg/JointState')
PoseStamped = message('geometry_msgs/msg/PoseStamped')


def joint_setpoint(joints: tuple[str, ...]) -> Template:
    """A JointState setpoint for ``joints``, positions and rates (rad, rad/s), as CDR bytes to fill each frame."""
    count = len(joints)
    return Template('sensor_msgs/msg/JointState',
                    {'name': list(joints), 'position': np.zeros(count), 'velocity': np.zeros(count)})


def command_error(frequency: float, offset: float, fin_angle: float, max_frequency: float, max_offset: float,
                  max_fin: float) -> str | None:
    """Why a gait command is refused (field, value and limit), or None if it is valid."""
    for name, value in (('frequency', frequency), ('offset', offset), ('pectoral_fin_angle', fin_angle)):
        if not math.isfinite(value):
            return f'{name} is {value}'
    if not 0.0 <= frequency <= max_frequency:
        return f'frequency {frequency:g} Hz outside [0, {max_frequency:g}] Hz'
    if abs(offset) > max_offset + 1e-12:
        return f'offset {offset:g} rad beyond +-{max_offset:.4f} rad (+-{math.degrees(max_offset):g} deg)'
    if abs(fin_angle) > max_fin + 1e-12:
        return f'pectoral_fin_angle {fin_angle:g} rad beyond +-{max_fin:.4f} rad (+-{math.degrees(max_fin):g} deg)'
    return None


class GaitNode(PublishCounts, Node):
    """Runs the gait law for the tail and holds the fins."""

    def __init__(self) -> None:
        super().__init__('gait_node')
        self.declare_parameter('robot_parameters', '', ParameterDescriptor(
            description=ROBOT_PARAMETERS_DESCRIPTION))
        self._robot = load_parameter_string(str(self.get_parameter('robot_parameters').value))
        limits = self._robot.gait
        self._max_fin = self._robot.fin_servo.angle_limit

        def bounded(low: float, high: float, text: str) -> Any:
            return ParameterDescriptor(description=text, floating_point_range=[
                FloatingPointRange(from_value=low, to_value=high, step=0.0)])

        self.declare_parameter('frequency', 0.0, bounded(0.0, limits.max_frequency, 'tail-beat frequency, Hz'))
        self.declare_parameter('offset', 0.0, bounded(-limits.max_offset, limits.max_offset, 'offset, rad'))
        self.declare_parameter('pectoral_fin_angle', 0.0,
                               bounded(-self._max_fin, self._max_fin, 'fin angle, rad (+ dives)'))
        self.declare_parameter('enable', False, ParameterDescriptor(description='run the gait'))
        self.declare_parameter('lockstep_autopilot_rate', 0.0, bounded(
            0.0, 200.0, 'lockstep with an autopilot: its update_rate, Hz; each frame waits for autopilot/pose '
            'of the autopilot\'s last tick before it (0: no autopilot); read at start-up'))
        self.add_on_set_parameters_callback(self._on_parameters)

        self._law = gait.law_vector(limits, self._robot.joint_servo)
        self._state = np.zeros(gait.N_GAIT_STATE)
        self._command = np.array([float(self.get_parameter('frequency').value),
                                  float(self.get_parameter('offset').value),
                                  1.0 if self.get_parameter('enable').value else 0.0])
        self._fin = float(self.get_parameter('pectoral_fin_angle').value)
        # Valid commands until their stamp: the gait's for the tail's frames, the fin angle for the fins',
        # so each servo group takes a command at its own first frame at or after the stamp.
        self._queued_gait = CommandQueue()
        self._queued_fin = CommandQueue()
        # The setpoints go out at the servos' own frame rates: the robot's, not the node's to choose.
        self._dt = 1.0 / self._robot.joint_servo.update_rate
        # Compile (or load) the gait law now: inside the first tick it would stall the setpoints for a second.
        gait.gait_update(self._state, self._command, self._law, self._dt)
        # Each frame's setpoint is written into preallocated CDR bytes, which both backends publish as they
        # are: a JointState built and serialized took 33 us a message, this 2 us (docs/benchmarks.md).
        self._tail_setpoint = joint_setpoint(TAIL_JOINTS)
        self._tail_values = self._tail_setpoint.writer(['position', 'velocity'])
        self._fin_setpoint = joint_setpoint(FIN_JOINTS)
        self._fin_angles = self._fin_setpoint.writer(['position'])
        self._tail_pub = self.create_counted_publisher(JointState, 'tail/setpoint', 10)
        self._fin_pub = self.create_counted_publisher(JointState, 'fins/setpoint', 10)
        self.create_subscription(GaitCommand, 'gait/command', self._on_command, COMMAND_QOS)
        autopilot_rate = float(self.get_parameter('lockstep_autopilot_rate').value)
        self._frames = HeldFrames({'tail': self._tick, 'fins': self._fin_tick},
                                  AutopilotTicks(autopilot_rate) if autopilot_rate > 0.0 else None)
        if autopilot_rate > 0.0:
            self.create_subscription(PoseStamped, 'autopilot/pose', self._on_autopilot_pose, AUTOPILOT_POSE_QOS)
        self.create_timer(self._dt, lambda: self._frames.fire('tail', self._now_ns()))
        self.create_timer(1.0 / self._robot.fin_servo.update_rate, lambda: self._frames.fire('fins', self._now_ns()))
        self.rejected = 0
        self._last_tick: int | None = None

    def _on_parameters(self, params: list[Any]) -> Any:
        """Refuse robot_parameters once running; frequency, offset, fin and enable act like a command."""
        if not hasattr(self, '_dt'):
            return SetParametersResult(successful=True)  # declaration: the descriptors' ranges apply
        frequency, offset, enable = self._command
        fin = self._fin
        for param in params:
            if param.name in ('robot_parameters', 'lockstep_autopilot_rate'):
                return SetParametersResult(successful=False, reason=f'{param.name}: read at start-up only')
            if param.name == 'frequency':
                frequency = float(param.value)
            elif param.name == 'offset':
                offset = float(param.value)
            elif param.name == 'pectoral_fin_angle':
                fin = float(param.value)
            elif param.name == 'enable':
                enable = 1.0 if param.value else 0.0
        limits = self._robot.gait
        reason = command_error(frequency, offset, fin, limits.max_frequency, limits.max_offset, self._max_fin)
        if reason:
            return SetParametersResult(successful=False, reason=reason)
        self._command = np.array([frequency, offset, enable])
        self._fin = fin
        return SetParametersResult(successful=True)

    def _on_command(self, msg: Any) -> None:
        limits = self._robot.gait
        reason = command_error(msg.frequency, msg.offset, msg.pectoral_fin_angle, limits.max_frequency,
                               limits.max_offset, self._max_fin)
        if reason:
            self.rejected += 1
            self.get_logger().warning(f'gait/command rejected: {reason}; keeping the last valid command')
            return
        self._queued_gait.put(msg.header.stamp, np.array([msg.frequency, msg.offset, 1.0 if msg.enable else 0.0]))
        self._queued_fin.put(msg.header.stamp, float(msg.pectoral_fin_angle))

    def _now_ns(self) -> int:
        return int(self.get_clock().now().nanoseconds)

    def _on_autopilot_pose(self, msg: Any) -> None:
        self._frames.tick_done(Time.from_msg(msg.header.stamp).nanoseconds)

    def _tick(self, now_ns: int) -> None:
        due = self._queued_gait.due(now_ns)
        if due:
            self._command = due[-1]  # of those due, the last stamped is in force
        # Integrate the phase over the time that really passed: a timer that fell behind (a loaded
        # machine, a free-running sim) skips ticks, and a fixed dt would then slow and skew the beat.
        dt = self._dt if self._last_tick is None else (now_ns - self._last_tick) * 1e-9
        self._last_tick = now_ns
        if dt <= 0.0:
            return
        self._state, kin = gait.gait_update(self._state, self._command, self._law, dt)
        self._tail_setpoint.stamp(now_ns)
        self._tail_values(kin[:6])  # the joints' angles, then their rates
        self._tail_pub.publish(self._tail_setpoint.payload())

    def _fin_tick(self, now_ns: int) -> None:
        due = self._queued_fin.due(now_ns)
        if due:
            self._fin = due[-1]
        self._fin_setpoint.stamp(now_ns)
        self._fin_angles((self._fin, self._fin))  # their rates stay 0: the fins hold the angle
        self._fin_pub.publish(self._fin_setpoint.payload())


def main(args: list[str] | None = None) -> int:
    """Console entry point (``ros2 run shark_control gait_node``)."""
    return run_node(GaitNode, args)


if __name__ == '__main__':
    sys.exit(main())
