"""A stand-in command source (an autopilot, a mission): gait/command at a steady rate, on the node's clock.

``python -m tests.integration.commander --ros-args -p frequency:=1.0 ...``; the failsafe tests SIGKILL it.
"""

from __future__ import annotations

import sys
from typing import Any

from shark_backend import Node, message, run_node
from shark_control.commands import COMMAND_QOS

GaitCommand = message('shark_interfaces/msg/GaitCommand')


class Commander(Node):
    """Sends the same gait command ``rate`` times a second."""

    def __init__(self) -> None:
        super().__init__('commander')
        self.declare_parameter('rate', 10.0)
        self.declare_parameter('frequency', 1.0)
        self.declare_parameter('pectoral_fin_angle', 0.0)
        self._publisher = self.create_publisher(GaitCommand, 'gait/command', COMMAND_QOS)
        self.create_timer(1.0 / float(self.get_parameter('rate').value), self._send)

    def _send(self) -> None:
        command: Any = GaitCommand(frequency=float(self.get_parameter('frequency').value), offset=0.0,
                                   pectoral_fin_angle=float(self.get_parameter('pectoral_fin_angle').value),
                                   enable=True)
        command.header.stamp = self.get_clock().now().to_msg()
        self._publisher.publish(command)


if __name__ == '__main__':
    sys.exit(run_node(Commander))
