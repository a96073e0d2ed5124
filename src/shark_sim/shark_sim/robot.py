"""robot: sim_node, gait_node and barycenter_node in one process, spun by one executor.

The emulated robot as one program: the simulator and its two onboard controllers, the
gait law and the barycenter stepper. Each node keeps its name, parameters, topics and services
(``ros2 node list`` shows all three), and a node elsewhere in the graph sees no
difference. What changes is the cost of lockstep: each servo frame's /clock and the
setpoints that answer it pass within one process, where three processes wake one
another for each and, on a machine with few cores, wait for a core to do so.

Parameters as for three processes: each node reads its own section of a
``--params-file``; a ``-p name:=value`` rule reaches all three, ``-p node:name:=value``
only that node (``shark-launch --one-process`` scopes each node's rules so)::

    ros2 run shark_sim robot --ros-args --params-file shark.yaml \\
        -p sim_node:real_time:=false -p sim_node:lockstep:=true \\
        -p gait_node:use_sim_time:=true -p barycenter_node:use_sim_time:=true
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
