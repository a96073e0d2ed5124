"""The seam's names, from rclpy (a ROS 2 Jazzy machine)."""

from __future__ import annotations

import importlib
import time
from collections.abc import Sequence
from types import SimpleNamespace
from typing import Any

import rclpy
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.duration import Duration
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.exceptions import InvalidParameterValueException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_sensor_data,
    qos_profile_system_default,
)
from rclpy.signals import SignalHandlerOptions
from rclpy.subscription import Subscription
from rclpy.time import Time
from rclpy.utilities import remove_ros_args

from shark_backend.interrupts import GATE

try:
    # rclpy's executor in C++, backported to Jazzy as experimental (rclpy 7.1); older Jazzy syncs lack it.
    from rclpy.experimental import EventsExecutor
except ImportError:
    EventsExecutor = None

_SPIN_WAIT_S = 0.05  # the longest a pending Ctrl-C waits for spin to notice it


def message(typename: str) -> type:
    """The rosidl class of ``pkg/msg/Name``."""
    package, kind, name = typename.split('/')
    return getattr(importlib.import_module(f'{package}.{kind}'), name)


def init(*, args: list[str] | None = None, context: Any = None, domain_id: int | None = None,
         signal_handler_options: Any = None) -> None:
    """rclpy.init, with the seam's signal handling in place of rclpy's (see shark_backend.interrupts)."""
    rclpy.init(args=args, context=context, domain_id=domain_id,
               signal_handler_options=SignalHandlerOptions.NO if signal_handler_options is None
               else signal_handler_options)
    if signal_handler_options is None:
        GATE.install()


def spinning_executor(nodes: Sequence[Node] = (), context: Any = None) -> Any:
    """The executor run_nodes (the nodes' main) spins ``nodes`` on: rclpy's EventsExecutor where it serves them.

    SingleThreadedExecutor gathers every entity of every node into a new wait set, in Python, on each
    spin. sim_node has 15 publishers, each with its QoS event handlers, and the parameter services:
    that gathering was 62 % of a free-running sim_node (py-spy). The events executor is told by the
    middleware what is ready (docs/benchmarks.md has the figures). It is experimental in Jazzy and
    does not serve every node, so these get SingleThreadedExecutor: all nodes where this Jazzy lacks
    it, and all nodes of a process where one of them has a subscription whose callback takes the
    message info (a SystemError at its first message), has a guard condition (it takes none), or runs
    on sim time with its /clock from another process (below). A node that subscribes once spinning,
    as the recorder does, spins on ros.spin's SingleThreadedExecutor instead.

    rclpy 7.1.11's events executor looks at a sim-time timer again on each /clock jump, and one jump
    that comes while an earlier one waits in its queue sends the timer off twice: it runs again at
    the same time and skips its next period. /clock from another process arrives whenever it
    arrives, and gait_node's setpoints then missed sim_node's lockstep frames. /clock from a node of
    the same executor is delivered while that node's callback runs, and the clock subscription
    keeps one message (depth 1), so each callback makes one jump; lockstep holds the clock at each
    frame until the frame's timers have run. So a process with its own clock source, as the
    one-process robot is, spins on the events executor.
    """
    clock_here = any(_publishes_clock(node) for node in nodes)
    if EventsExecutor is None or not all(_events_executor_serves(node, clock_here) for node in nodes):
        return SingleThreadedExecutor(context=context)
    return EventsExecutor(context=context)


def _publishes_clock(node: Node) -> bool:
    """Whether ``node`` publishes the /clock that the process's nodes on sim time follow."""
    return any(publisher.topic_name == '/clock' for publisher in node.publishers)


def _events_executor_serves(node: Node, clock_here: bool) -> bool:
    """Whether rclpy 7.1.11's EventsExecutor runs ``node`` as SingleThreadedExecutor does (spinning_executor);
    ``clock_here``: a node of the same executor publishes /clock."""
    message_only = Subscription.CallbackType.MessageOnly  # rclpy's executors read _callback_type too
    on_remote_clock = node.get_parameter('use_sim_time').value and not clock_here
    return not (on_remote_clock or any(True for _ in node.guards)
                or any(subscription._callback_type != message_only for subscription in node.subscriptions))


def take_waiting(subscription: Subscription, limit: int) -> list[tuple[Any, dict[str, int]]]:
    """What else waits on ``subscription``, taken now, at most ``limit``: (message, message info) pairs, each
    message as the subscription's callback gets it (CDR bytes where it is raw).

    For a callback that takes a topic's backlog at once: rclpy's SingleThreadedExecutor hands a callback
    one message per pass of its wait loop, with a task around each (about 0.1 ms a message under rclpy 7.1.11).
    """
    taken: list[tuple[Any, dict[str, int]]] = []
    with subscription.handle:
        while len(taken) < limit:
            got = subscription.handle.take_message(subscription.msg_type, subscription.raw)
            if got is None:
                break
            taken.append((got[0], got[1]))
    return taken


def spin(node: Node, executor: Any = None) -> None:
    """rclpy.spin, ending between callbacks on Ctrl-C or request_stop() with the context still valid."""
    own = executor is None
    executor = SingleThreadedExecutor(context=node.context) if own else executor
    executor.add_node(node)
    try:
        GATE.spin(lambda: executor.spin_once(timeout_sec=_SPIN_WAIT_S))
    finally:
        executor.remove_node(node)
        if own:
            executor.shutdown()


def spin_once(node: Node, *, executor: Any = None, timeout_sec: float | None = None) -> None:
    """rclpy.spin_once, its wait bounded so that a pending Ctrl-C is seen; raised after the callbacks."""
    # Without rclpy's own handlers nothing wakes an unbounded wait on a signal.
    bounded = _SPIN_WAIT_S if timeout_sec is None or timeout_sec < 0 else min(timeout_sec, _SPIN_WAIT_S)
    with GATE.callbacks():
        rclpy.spin_once(node, executor=executor, timeout_sec=bounded)


def spin_until_future_complete(node: Node, future: Any, executor: Any = None, timeout_sec: float | None = None) -> None:
    """rclpy.spin_until_future_complete, in bounded waits so that a pending Ctrl-C is seen."""
    end = None if timeout_sec is None or timeout_sec < 0 else time.monotonic() + timeout_sec
    while not future.done():
        left = _SPIN_WAIT_S if end is None else end - time.monotonic()
        if left <= 0.0:
            return
        spin_once(node, executor=executor, timeout_sec=min(left, _SPIN_WAIT_S))


ros = SimpleNamespace(init=init, ok=rclpy.ok, shutdown=rclpy.shutdown, try_shutdown=rclpy.try_shutdown,
                      spin=spin, spin_once=spin_once, spin_until_future_complete=spin_until_future_complete,
                      spinning_executor=spinning_executor, take_waiting=take_waiting,
                      remaining_args=lambda args=None: remove_ros_args(args))

__all__ = [
    'DurabilityPolicy', 'Duration', 'ExternalShutdownException', 'FloatingPointRange', 'HistoryPolicy',
    'IntegerRange', 'InvalidParameterValueException', 'Node', 'Parameter', 'ParameterDescriptor', 'QoSProfile',
    'ReliabilityPolicy', 'SetParametersResult', 'SingleThreadedExecutor', 'SubscriptionEventCallbacks', 'Time',
    'message', 'qos_profile_sensor_data',
    'qos_profile_system_default', 'ros',
]
