"""The one backend seam: rclpy where it imports, else ROS 2 over Cyclone DDS.

Nodes import everything ROS from here and stay unaware of the backend::

    from shark_backend import ros, Node, QoSProfile, message
    Imu = message('sensor_msgs/msg/Imu')

``ros`` offers rclpy's init / spin / spin_once / spin_until_future_complete / ok / shutdown /
try_shutdown, with one way of ending under both backends (:mod:`shark_backend.interrupts`):
Ctrl-C and SIGTERM end spin() between callbacks, and a node that is done calls
:func:`request_stop`. ``ros.spinning_executor(nodes)`` is the executor run_nodes and
ros.spin spin nodes on: rclpy's EventsExecutor where it serves them; under rclpy ``Node``
is rclpy's Node with two faults of that executor met where its timers and subscriptions are
made (``shark_backend._rclpy.Node``).
``ros.take_waiting(subscription, limit)`` takes what else waits on a subscription, for a
callback that takes a backlog at once. ``message('pkg/srv/Name')`` gives a service class
with ``Request`` and ``Response``, for ``Node.create_service`` and ``Node.create_client``.
Set ``SHARK_BACKEND=dds`` to use the DDS backend even where rclpy exists.
"""

from __future__ import annotations

import atexit
import gc
import os
from collections.abc import Callable, Sequence
from typing import Any

from shark_backend.interrupts import GATE, request_stop

if os.environ.get('SHARK_BACKEND', '') != 'dds':
    try:
        import rclpy as _probe  # noqa: F401
    except ImportError:
        BACKEND = 'dds'
    else:
        BACKEND = 'rclpy'
else:
    BACKEND = 'dds'

if BACKEND == 'rclpy':
    from shark_backend._rclpy import (
        DurabilityPolicy,
        Duration,
        ExternalShutdownException,
        FloatingPointRange,
        HistoryPolicy,
        IntegerRange,
        InvalidParameterValueException,
        Node,
        Parameter,
        ParameterDescriptor,
        QoSProfile,
        ReliabilityPolicy,
        SetParametersResult,
        SingleThreadedExecutor,
        SubscriptionEventCallbacks,
        Time,
        message,
        qos_profile_sensor_data,
        qos_profile_system_default,
        ros,
    )
else:
    from shark_backend._dds import (  # type: ignore[assignment]  # Node: each backend has its own class
        DurabilityPolicy,
        Duration,
        ExternalShutdownException,
        FloatingPointRange,
        HistoryPolicy,
        IntegerRange,
        InvalidParameterValueException,
        Node,
        Parameter,
        ParameterDescriptor,
        QoSProfile,
        ReliabilityPolicy,
        SetParametersResult,
        SingleThreadedExecutor,
        SubscriptionEventCallbacks,
        Time,
        message,
        qos_profile_sensor_data,
        qos_profile_system_default,
        ros,
    )



def run_node(factory: Callable[[], Any], args: list[str] | None = None) -> int:
    """The Jazzy main(): init, build the node, spin until Ctrl-C, request_stop() or shutdown, then clean up.

    The node is destroyed while the context is still valid, so what it logs on the way
    out reaches /rosout. Returns the process exit status (0), so a node's main() is
    ``return run_node(MyNode, args)``.
    """
    return run_nodes([factory], args)


def run_nodes(factories: Sequence[Callable[[], Any]], args: list[str] | None = None) -> int:
    """:func:`run_node` for several nodes in one process: built in order, spun by one executor.

    Each node reads its own section of a ``--params-file`` (and every ``-p`` rule), as it
    would in a process of its own; a request_stop() from any of them ends them all. The
    nodes are destroyed last to first. Ctrl-C while they are built (a kernel compiling on a
    cold cache) is held until they are, as during a callback, and then ends the process
    cleanly: cut short inside numba's compiler it would fail the compile instead.
    """
    # At exit the interpreter's last garbage collection walks every object still alive (numba's and the
    # typestore's: 0.3 to 0.5 s of each node's exit, after everything that needed doing has been done, the
    # nodes destroyed and the context shut down). Frozen objects are left to the process's end instead.
    # atexit runs before that collection; unregistering first keeps one registration per process.
    atexit.unregister(gc.freeze)
    atexit.register(gc.freeze)
    ros.init(args=args)
    nodes: list[Any] = []
    executor = None
    try:
        with GATE.callbacks():
            for factory in factories:
                nodes.append(factory())
        executor = ros.spinning_executor(nodes)
        for node in nodes[1:]:
            executor.add_node(node)
        ros.spin(nodes[0], executor)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if executor is not None:
            executor.shutdown()
        for node in reversed(nodes):
            node.destroy_node()
        ros.try_shutdown()
    return 0


__all__ = [
    'BACKEND',
    'DurabilityPolicy',
    'Duration',
    'ExternalShutdownException',
    'FloatingPointRange',
    'HistoryPolicy',
    'IntegerRange',
    'InvalidParameterValueException',
    'Node',
    'Parameter',
    'ParameterDescriptor',
    'QoSProfile',
    'ReliabilityPolicy',
    'SetParametersResult',
    'SingleThreadedExecutor',
    'SubscriptionEventCallbacks',
    'Time',
    'message',
    'qos_profile_sensor_data',
    'qos_profile_system_default',
    'request_stop',
    'ros',
    'run_node',
    'run_nodes',
]
