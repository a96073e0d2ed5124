"""barycenter_node: drives the movable weight's stepper to commanded positions.

Homes at start-up, then takes ``barycenter/command`` (shark_interfaces/
BarycenterCommand) and publishes ``barycenter/state`` at the device's update rate
(the robot parameter ``barycenter.update_rate``). A target beyond the travel, not
finite, or sent while homing is rejected with a log line naming the limit; the
last valid target stays. A valid target takes effect at the first tick at or after
its header stamp (at once when stamped 0), as ``shark_control.commands`` explains.
With ``lockstep_autopilot_rate`` each tick also waits for ``autopilot/pose`` of the
autopilot's last tick before it, as gait_node's frames do.
"""

from __future__ import annotations

import math
import sys
from typing import Any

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
from shark_control import stepper
from shark_control.commands import AUTOPILOT_POSE_QOS, COMMAND_QOS, AutopilotTicks, CommandQueue, HeldFrames
from shark_description.parameters import ROBOT_PARAMETERS_DESCRIPTION, load_parameter_string
from shark_types.wire import Template

BarycenterCommand = message('shark_interfaces/msg/BarycenterCommand')
BarycenterState = message('shark_interfaces/msg/BarycenterState')
PoseStamped = message('geometry_msgs/msg/PoseStamped')


class BarycenterNode(PublishCounts, Node):
    """The barycenter regulating device."""

    def __init__(self) -> None:
        super().__init__('barycenter_node')
        self.declare_parameter('robot_parameters', '', ParameterDescriptor(
            description=ROBOT_PARAMETERS_DESCRIPTION))
        bary = load_parameter_string(str(self.get_parameter('robot_parameters').value)).barycenter
        self.declare_parameter('initial_position', 0.0, ParameterDescriptor(
            description='where the weight sits at power-up (unknown to the device), m',
            floating_point_range=[FloatingPointRange(from_value=-bary.travel, to_value=bary.travel, step=0.0)]))
        self.declare_parameter('lockstep_autopilot_rate', 0.0, ParameterDescriptor(
            description='lockstep with an autopilot: its update_rate, Hz; each tick waits for autopilot/pose of '
                        'the autopilot\'s last tick before it (0: no autopilot); read at start-up',
            floating_point_range=[FloatingPointRange(from_value=0.0, to_value=200.0, step=0.0)]))
        self.add_on_set_parameters_callback(self._on_parameters)
        self._config = stepper.StepperConfig.from_parameters(bary)
        self._state = stepper.power_up(self._config, float(self.get_parameter('initial_position').value))
        self._after_homing: float | None = None
        self._queued = CommandQueue()  # valid targets until their stamp
        self._dt = 1.0 / bary.update_rate  # the device's control loop: the robot's rate, not the node's
        # Each tick's state is written into preallocated CDR bytes, as gait_node's setpoints are.
        self._message = Template('shark_interfaces/msg/BarycenterState', {})
        self._motion = self._message.writer(['position', 'target', 'velocity'])
        self._flags = self._message.writer(['moving', 'at_limit', 'homed'])
        self._pub = self.create_counted_publisher(BarycenterState, 'barycenter/state', 10)
        self.create_subscription(BarycenterCommand, 'barycenter/command', self._on_command, COMMAND_QOS)
        autopilot_rate = float(self.get_parameter('lockstep_autopilot_rate').value)
        self._frames = HeldFrames({'device': self._tick},
                                  AutopilotTicks(autopilot_rate) if autopilot_rate > 0.0 else None)
        if autopilot_rate > 0.0:
            self.create_subscription(PoseStamped, 'autopilot/pose', self._on_autopilot_pose, AUTOPILOT_POSE_QOS)
        self.create_timer(self._dt, lambda: self._frames.fire('device', self.get_clock().now().nanoseconds))
        self.get_logger().info('homing the movable weight')

    def _on_parameters(self, params: list[Any]) -> Any:
        for param in params:
            if param.name in ('robot_parameters', 'initial_position', 'lockstep_autopilot_rate') and hasattr(
                    self, '_state'):
                return SetParametersResult(successful=False, reason=f'{param.name}: read at start-up only')
        return SetParametersResult(successful=True)

    def _on_command(self, msg: Any) -> None:
        target = float(msg.position)
        if not math.isfinite(target) or abs(target) > self._config.travel:
            self.get_logger().warning(f'barycenter/command rejected: position {target} m outside the travel '
                                      f'+-{self._config.travel:g} m; keeping the last valid target')
            return
        self._queued.put(msg.header.stamp, target)

    def _on_autopilot_pose(self, msg: Any) -> None:
        self._frames.tick_done(Time.from_msg(msg.header.stamp).nanoseconds)

    def _tick(self, now_ns: int) -> None:
        for target in self._queued.due(now_ns):
            if self._state.mode is stepper.StepperMode.HOMING:
                self._after_homing = target
            else:
                self._state = stepper.with_target(self._state, self._config, target)
        was_homing = self._state.mode is stepper.StepperMode.HOMING
        self._state = stepper.update(self._state, self._config, self._dt)
        if was_homing and self._state.mode is stepper.StepperMode.READY:
            self.get_logger().info('homed')
            if self._after_homing is not None:
                self._state = stepper.with_target(self._state, self._config, self._after_homing)
        self._message.stamp(now_ns)
        self._motion((self._state.position_m(self._config), self._state.target / self._config.steps_per_meter,
                      self._state.velocity / self._config.steps_per_meter))
        self._flags((self._state.moving(), self._state.at_limit(self._config),
                     self._state.mode is stepper.StepperMode.READY))
        self._pub.publish(self._message.payload())


def main(args: list[str] | None = None) -> int:
    """Console entry point (``ros2 run shark_control barycenter_node``)."""
    return run_node(BarycenterNode, args)


if __name__ == '__main__':
    sys.exit(main())
