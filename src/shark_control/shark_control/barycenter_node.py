"""barycenter_node: drives the movable weight's stepper to commanded positions.

Homes at start-up, then takes ``barycenter/command`` (shark_interfaces/
BarycenterCommand) and publishes ``barycenter/state`` at the device's update rate
(the robot parameter ``barycenter.update_rate``). A target beyond the travel, not
finite, or sent while homing is rejected with a log line naming the limit; the
last valid target stays. A valid target takes effect at the first tick at or after
its header stamp (at once when stamped 0), as ``shark_control.commands`` explains.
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
    message,
    run_node,
)
from shark_backend.counting import PublishCounts
from shark_control import stepper
from shark_control.commands import COMMAND_QOS, CommandQueue
from shark_description.parameters import ROBOT_PARAMETERS_DESCRIPTION, load_parameter_string

BarycenterCommand = message('shark_interfaces/msg/BarycenterCommand')
BarycenterState = message('shark_interfaces/msg/BarycenterState')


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
        self.add_on_set_parameters_callback(self._on_parameters)
        self._config = stepper.StepperConfig.from_parameters(bary)
        self._state = stepper.power_up(self._config, float(self.get_parameter('initial_position').value))
        self._after_homing: float | None = None
        self._queued = CommandQueue()  # valid targets until their stamp
        self._dt = 1.0 / bary.update_rate  # the device's control loop: the robot's rate, not the node's
        self._pub = self.create_counted_publisher(BarycenterState, 'barycenter/state', 10)
        self.create_subscription(BarycenterCommand, 'barycenter/command', self._on_command, COMMAND_QOS)
        self.create_timer(self._dt, self._tick)
        self.get_logger().info('homing the movable weight')

    def _on_parameters(self, params: list[Any]) -> Any:
        for param in params:
            if param.name in ('robot_parameters', 'initial_position') and hasattr(self, '_state'):
                return SetParametersResult(successful=False, reason=f'{param.name}: read at start-up only')
        return SetParametersResult(successful=True)

    def _on_command(self, msg: Any) -> None:
        target = float(msg.position)
        if not math.isfinite(target) or abs(target) > self._config.travel:
            self.get_logger().warning(f'barycenter/command rejected: position {target} m outside the travel '
                                      f'+-{self._config.travel:g} m; keeping the last valid target')
            return
        self._queued.put(msg.header.stamp, target)

    def _tick(self) -> None:
        now = self.get_clock().now()
        for target in self._queued.due(now.nanoseconds):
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
        msg = BarycenterState()
        msg.header.stamp = now.to_msg()
        msg.position = self._state.position_m(self._config)
        msg.target = self._state.target / self._config.steps_per_meter
        msg.velocity = self._state.velocity / self._config.steps_per_meter
        msg.moving = self._state.moving()
        msg.at_limit = self._state.at_limit(self._config)
        msg.homed = self._state.mode is stepper.StepperMode.READY
        self._pub.publish(msg)


def main(args: list[str] | None = None) -> int:
    """Console entry point (``ros2 run shark_control barycenter_node``)."""
    return run_node(BarycenterNode, args)


if __name__ == '__main__':
    sys.exit(main())
