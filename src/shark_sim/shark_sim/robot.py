"""robot: sim_node, gait_node and barycenter_node in one process, spun by one executor.

The emulated robot as one program: the simulator and the two controllers that run on
the robot's STM32. Each node keeps its name, parameters, topics and services
(``ros2 node list`` shows all three), and a node elsewhere in the graph sees no
difference. What changes is the cost of lockstep: each servo frame's /clock and the
setpoints that answer it pass within one process, where three processes wake one
another for each and, on a machine with few cores, wait for a core to do so.

Parameters as for three processes: each node reads its own section of a
``--params-file``; a ``-p`` rule reaches all three, so give one node's own value in a
file section (``shark-launch --one-process`` writes one).
"""

from __future__ import annotations

import sys

from shark_backend import run_nodes
from shark_control.barycenter_node import BarycenterNode
from shark_control.gait_node import GaitNode
from shark_sim.sim_node import SimNode

# The simulator first: within a spin it steps before the controllers answer the frame it reached.
NODES = (SimNode, GaitNode, BarycenterNode)


def main(args: list[str] | None = None) -> int:
    """Console entry point (``ros2 run shark_sim robot``)."""
    return run_nodes(NODES, args)


if __name__ == '__main__':
    sys.exit(main())
