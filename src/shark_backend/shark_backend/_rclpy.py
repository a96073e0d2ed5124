"""The seam's names, from rclpy (a ROS 2 Jazzy machine)."""

from __future__ import annotations

import importlib
import inspect
import time
from collections.abc import Sequence
from types import SimpleNamespace
from typing import Any

import rclpy
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.clock_type import ClockType
from rclpy.duration import Duration
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.exceptions import InvalidParameterValueException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node as RclpyNode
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
from rclpy.timer import Timer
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


class Node(RclpyNode):
    """rclpy's Node, its timers and message-info callbacks made safe for rclpy 7.1.11's events executor.

    Two faults of that executor (``spinning_executor``) are met where the entities are made, so that
    they hold under any executor, for entities made once spinning too (the recorder subscribes then):

    - It hands a callback that takes the message info the (message, info) pair as one argument.
      Such a callback is wrapped in :class:`_TakesMessageInfo`, which takes both forms.
    - It looks at a ROS-time timer again on each clock jump, and a jump that comes while an earlier
      one still waits in its queue sends the timer off twice: the second call comes before the
      timer is due, runs the callback again at that time, and moves the timer a period further, so
      its next period is skipped. /clock from another process arrives whenever it arrives: a
      follower of a lockstepped clock source ran its frames at 20, 40, 40 ms and then never again.
      Such a timer's callback is wrapped in :class:`_DueCallsOnly`, on sim time only: each early
      call's re-arm is a reset, and each reset queues the executor's look at its timers once more;
      on the clock of free-running sim_node, whose step timer (period 0) is always due, each such
      look queues the step timer again, which queues another look, and the loops so started never
      end. Under that load its watchdog timer was sent off tens of thousands of times a second.
    """

    def create_subscription(self, *args: Any, **kwargs: Any) -> Subscription:
        subscription = super().create_subscription(*args, **kwargs)
        if subscription._callback_type == Subscription.CallbackType.WithMessageInfo:  # rclpy's executors read it
            subscription.callback = _TakesMessageInfo(subscription.callback)
        return subscription

    def create_timer(self, *args: Any, **kwargs: Any) -> Timer:
        timer = super().create_timer(*args, **kwargs)
        if _on_sim_time(self, timer):
            timer.callback = _DueCallsOnly(timer, timer.callback)
        return timer


def _on_sim_time(node: RclpyNode, timer: Timer) -> bool:
    """Whether ``timer`` runs on ``node``'s sim time (a ROS-time clock with use_sim_time), with a period."""
    return bool(timer.clock.clock_type == ClockType.ROS_TIME and timer.timer_period_ns > 0
                and node.get_parameter('use_sim_time').value)


class _TakesMessageInfo:
    """A subscription callback taking (message, info), called as rclpy's executors call it: with the two, or
    (the events executor) with the pair as one argument."""

    def __init__(self, callback: Any) -> None:
        self._callback = callback
        self.__signature__ = inspect.signature(callback)  # what rclpy inspects to pass the info

    def __call__(self, *args: Any) -> Any:
        return self._callback(*args[0]) if len(args) == 1 else self._callback(*args)


class _DueCallsOnly:
    """A sim-time timer's callback that runs on due calls only, and puts the timer back where a call came early.

    A call before the time the previous call left the timer due at is the events executor's second
    dispatch (class Node): the callback does not run, and the timer is re-armed for that time, which
    rclpy's reset (now plus the period) reaches with the period shortened for the one reset. A clock
    that went back (a restarted simulation) starts the count again. Under SingleThreadedExecutor
    every call is due.
    """

    def __init__(self, timer: Timer, callback: Any) -> None:
        self._timer = timer
        self._callback = callback
        self._last_ns: int | None = None  # the clock at the last due call
        self._due_ns = 0  # when that call left the timer due next

    def __call__(self) -> Any:
        timer = self._timer
        now_ns = timer.clock.now().nanoseconds
        if self._last_ns is not None and self._last_ns <= now_ns < self._due_ns:
            period_ns = timer.timer_period_ns
            timer.timer_period_ns = self._due_ns - now_ns
            timer.reset()
            timer.timer_period_ns = period_ns
            return None
        left_ns = timer.time_until_next_call()  # None: cancelled since rclpy called the timer
        self._last_ns = now_ns
        self._due_ns = now_ns + (left_ns or 0)
        return self._callback()


def spinning_executor(nodes: Sequence[RclpyNode] = (), context: Any = None) -> Any:
    """The executor run_nodes (the nodes' main) and ros.spin spin ``nodes`` on: rclpy's EventsExecutor where
    it serves them.

    SingleThreadedExecutor gathers every entity of every node into a new wait set, in Python, on each
    spin. sim_node has 15 publishers, each with its QoS event handlers, and the parameter services:
    that gathering was 62 % of a free-running sim_node (py-spy), and with the tasks around each
    callback four fifths of the mission node, which only follows /clock and two topics. The events
    executor is told by the middleware what is ready (docs/benchmarks.md has the figures). It is
    experimental in Jazzy; the seam's Node meets its two faults (class Node). It takes no guard
    conditions, so a process where a node has one, or where a node's sim-time timer or message-info
    callback was made without the seam's Node, gets SingleThreadedExecutor, as do all processes where
    this Jazzy lacks the events executor.
    """
    if EventsExecutor is None or not all(_events_executor_serves(node) for node in nodes):
        return SingleThreadedExecutor(context=context)
    return EventsExecutor(context=context)


def _events_executor_serves(node: RclpyNode) -> bool:
    """Whether rclpy 7.1.11's EventsExecutor runs ``node`` as SingleThreadedExecutor does (spinning_executor)."""
    message_only = Subscription.CallbackType.MessageOnly
    return not (any(True for _ in node.guards)
                or any(subscription._callback_type != message_only
                       and not isinstance(subscription.callback, _TakesMessageInfo)
                       for subscription in node.subscriptions)
                or any(_on_sim_time(node, timer) and not isinstance(timer.callback, _DueCallsOnly)
                       for timer in node.timers))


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


def spin(node: RclpyNode, executor: Any = None) -> None:
    """rclpy.spin, ending between callbacks on Ctrl-C or request_stop() with the context still valid; without an
    executor, on the one spinning_executor picks."""
    own = executor is None
    executor = spinning_executor([node], context=node.context) if own else executor
    executor.add_node(node)
    try:
        GATE.spin(lambda: executor.spin_once(timeout_sec=_SPIN_WAIT_S))
    finally:
        executor.remove_node(node)
        if own:
            executor.shutdown()


def spin_once(node: RclpyNode, *, executor: Any = None, timeout_sec: float | None = None) -> None:
    """rclpy.spin_once, its wait bounded so that a pending Ctrl-C is seen; raised after the callbacks."""
    # Without rclpy's own handlers nothing wakes an unbounded wait on a signal.
    bounded = _SPIN_WAIT_S if timeout_sec is None or timeout_sec < 0 else min(timeout_sec, _SPIN_WAIT_S)
    with GATE.callbacks():
        rclpy.spin_once(node, executor=executor, timeout_sec=bounded)


def spin_until_future_complete(node: RclpyNode, future: Any, executor: Any = None,
                               timeout_sec: float | None = None) -> None:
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
